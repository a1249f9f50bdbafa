"""CPU timing shared by the side-by-side benchmarks (run as ``python benchmarks/bench_<what>.py``,
so this folder is on ``sys.path``): on a machine shared with other work, CPU seconds are the figure
to trust, not wall time."""

import time


def best_cpu_of(fn, repeats: int = 2):
    """The least CPU time (``time.process_time``, s) of ``repeats`` calls of ``fn`` and the last result."""
    if repeats < 1:
        raise ValueError(f"repeats must be at least 1, got {repeats}")
    times, out = [], None
    for _ in range(repeats):
        t = time.process_time()
        out = fn()
        times.append(time.process_time() - t)
    return min(times), out
