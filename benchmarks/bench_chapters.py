"""Each chapter notebook timed from an empty cache on one core, against the 4-minute budget.

CONTRIBUTING.md's rule is that a chapter executes in at most 4 minutes; ``make test`` runs every
chapter under nbval, so this is also what bounds the test loop. Every notebook runs here

- in a kernel of its own, one kernel at a time, pinned to one core (``os.sched_setaffinity``, which
  the kernel inherits) with the single-threaded, pinned-kernel environment of ``make test``;
- from a fresh, empty ``RECOGLIB_CACHE`` (a temporary folder, removed afterwards), so that the
  rendered views, meshes and descriptors a chapter needs are built as on a clean clone;
- through nbclient with ``record_timing``, whose per-cell timestamps give each cell's wall time,
  and with hooks around every cell that read the kernel process's CPU time (user + system, with
  the children it has waited for; psutil), so that a cell's CPU seconds are known even when the
  machine is shared and its wall time is not to be trusted.

Nothing is written back into the notebooks. The script prints one line per chapter (wall time,
budget, ratio) and the five slowest cells of the whole book, and, unlike the side-by-side
benchmarks, it takes about 20-25 minutes (run it alone: ``python benchmarks/bench_chapters.py``,
or a subset, ``python benchmarks/bench_chapters.py notebooks/02_v4_shape.ipynb``; ``--every-cell``
prints every code cell of each chapter too).
"""

import argparse
import os
import shutil
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import nbformat
import psutil
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
# CONTRIBUTING.md: a chapter executes in at most 4 minutes.
BUDGET_S = 240.0
# A cell over this is listed too (a quarter of the budget: a candidate for speeding up).
SLOW_CELL_S = 60.0
# What `make test` sets for its kernels (Makefile RUN_ENV, conftest.py).
RUN_ENV = {
    "TQDM_DISABLE": "1",
    "PYTHONHASHSEED": "0",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}


def cell_seconds(cell) -> float:
    """Wall time of one executed cell from nbclient's ``record_timing`` metadata.

    From the kernel's ``execute_input`` message to its ``execute_reply`` (the time the kernel spent
    on the cell, without the queueing before it).
    """
    timing = cell.get("metadata", {}).get("execution", {})
    start = timing.get("iopub.execute_input") or timing.get("shell.execute_request")
    end = timing.get("shell.execute_reply")
    if not (start and end):
        return float("nan")
    parse = datetime.fromisoformat
    return (parse(end.replace("Z", "+00:00")) - parse(start.replace("Z", "+00:00"))).total_seconds()


def kernel_cpu_seconds(client: NotebookClient) -> float:
    """CPU seconds the client's kernel process has used so far (user + system, and its waited-for children)."""
    pid = getattr(client.km.provisioner, "pid", None)
    if pid is None:
        return float("nan")
    t = psutil.Process(pid).cpu_times()
    return t.user + t.system + t.children_user + t.children_system


def time_notebook(path: Path, timeout: float) -> tuple[float, float, list[tuple[float, int, str, float]]]:
    """Execute one notebook from an empty cache.

    Returns its wall time, its CPU time (the sum over its cells) and ``(wall seconds, cell, first
    line, CPU seconds)`` per code cell. Cells are numbered as nbval numbers them (``Cell N``: the
    N-th code cell, counted from 0).
    """
    nb = nbformat.read(path, as_version=4)
    cache = tempfile.mkdtemp(prefix="recoglib-bench-cache-")
    saved = os.environ.get("RECOGLIB_CACHE")
    os.environ["RECOGLIB_CACHE"] = cache
    started: dict[int, float] = {}
    cpu: dict[int, float] = {}

    def before(cell, cell_index, **_):
        started[cell_index] = kernel_cpu_seconds(client)

    def after(cell, cell_index, **_):
        cpu[cell_index] = kernel_cpu_seconds(client) - started.get(cell_index, float("nan"))

    try:
        client = NotebookClient(
            nb,
            timeout=timeout,
            kernel_name="python3",
            record_timing=True,
            resources={"metadata": {"path": str(path.parent)}},
            on_cell_execute=before,
            on_cell_executed=after,
        )
        t0 = time.perf_counter()
        client.execute()
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(cache, ignore_errors=True)
        if saved is None:
            os.environ.pop("RECOGLIB_CACHE", None)
        else:
            os.environ["RECOGLIB_CACHE"] = saved
    index = {id(c): k for k, c in enumerate(nb.cells)}
    code = [c for c in nb.cells if c.cell_type == "code"]
    cells = [
        (cell_seconds(c), i, (c.source.strip().splitlines() or [""])[0][:60], cpu.get(index[id(c)], float("nan")))
        for i, c in enumerate(code)
    ]
    return wall, sum(c[3] for c in cells), cells


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("notebooks", nargs="*", type=Path, help="notebooks to time (default: every chapter)")
    parser.add_argument("--core", type=int, default=None, help="the core to pin to (default: the first allowed)")
    parser.add_argument("--timeout", type=float, default=1800.0, help="seconds a cell may run before it fails")
    parser.add_argument("--every-cell", action="store_true", help="also print every code cell's CPU and wall seconds")
    args = parser.parse_args(argv)
    paths = args.notebooks or sorted(NOTEBOOKS.glob("*.ipynb"))
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        parser.error(f"notebooks: no such file: {', '.join(missing)}")
    allowed = sorted(os.sched_getaffinity(0))
    core = allowed[0] if args.core is None else args.core
    if core not in allowed:
        parser.error(f"--core: {core} is not one of the allowed cores {allowed}")
    os.sched_setaffinity(0, {core})
    sys.path.insert(0, str(ROOT))
    from recoglib.numerics import pinned_environment

    os.environ.update(RUN_ENV)
    os.environ.update(pinned_environment())
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))

    print(f"chapters from an empty cache, one kernel at a time on core {core}; budget {BUDGET_S:.0f} s each")
    every_cell, total, total_cpu = [], 0.0, 0.0
    for path in paths:
        wall, cpu, cells = time_notebook(path.resolve(), args.timeout)
        total += wall
        total_cpu += cpu
        every_cell += [(s, path.name, i, line, c) for s, i, line, c in cells]
        print(
            f"{path.name:32s} {wall:7.1f} s ({cpu:.1f} s CPU), budget {BUDGET_S:.0f} s, ratio {wall / BUDGET_S:.2f}",
            flush=True,
        )
        if args.every_cell:
            for s, i, line, c in cells:
                print(f"  Cell {i:2d} {c:7.1f} s CPU {s:7.1f} s  {line}", flush=True)
    print(f"{'all chapters':32s} {total:7.1f} s ({total_cpu:.1f} s CPU)")
    print("five slowest cells (nbval's Cell N: the N-th code cell from 0; wall, then CPU seconds):")
    for s, name, i, line, c in sorted((c for c in every_cell if c[0] == c[0]), reverse=True)[:5]:
        print(f"  {s:7.1f} s  {c:7.1f} s CPU  {name} Cell {i}: {line}")
    slow = sorted((c for c in every_cell if c[0] > SLOW_CELL_S), reverse=True)
    print(f"cells over {SLOW_CELL_S:.0f} s: {len(slow)}")
    for s, name, i, line, c in slow[5:]:
        print(f"  {s:7.1f} s  {c:7.1f} s CPU  {name} Cell {i}: {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
