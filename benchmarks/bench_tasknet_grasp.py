"""One database grasp executed with the chapter's lean timings (TASK_GRASP_TIMING: 0.3 s settling, 0.2 s
window, object left in the hand) against the rig's default grasp-lift-weigh timings (1 s settling,
0.5 s window, up to 2 s more settling), on the same model and candidate; both leave the object in the hand."""

import time

from recoglib.sim.grasp import DEFAULT_TIMING
from recoglib.tasknet.grasps import GraspParams, execute_grasp, grasp_candidates
from recoglib.tasknet.models import grasp_model


def best_of(fn, repeats=2):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def main():
    model = grasp_model("mug", 0, 1.2)
    cand = next(c for c in grasp_candidates(model) if c.face == "top")
    lean = GraspParams()
    default = GraspParams(timing=DEFAULT_TIMING)
    execute_grasp(model, cand, lean)  # warm the mesh caches
    t_lean, a = best_of(lambda: execute_grasp(model, cand, lean))
    t_def, b = best_of(lambda: execute_grasp(model, cand, default))
    print(
        f"database grasp, lean timings: {t_lean:.2f} s (lifted {a['lifted']}), rig default timings: {t_def:.2f} s "
        f"(lifted {b['lifted']}), ratio {t_lean / t_def:.2f}"
    )


if __name__ == "__main__":
    main()
