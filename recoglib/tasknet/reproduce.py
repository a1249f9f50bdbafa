"""Build the grasp database at the paper's scale: ``python -m recoglib.tasknet.reproduce``.

Executes every grasp of :func:`recoglib.tasknet.database.grasp_jobs` in PyBullet (joblib over
processes), round-robin over the models and in chunks, and writes ``data/results/tasknet_grasps.csv``
with its manifest after every chunk (``recoglib.results.write_results``: parameters, seeds,
package versions, elapsed seconds; ``params["planned_grasps"]`` against ``rows`` says whether the
table is complete).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import pandas as pd

from recoglib.results import write_results
from recoglib.tasknet.database import RESULTS_NAME, grasp_jobs, run_grasps
from recoglib.tasknet.grasps import GraspParams
from recoglib.tasknet.labels import cases
from recoglib.tasknet.models import BoxParams


def run_params(params: GraspParams, box_params: BoxParams, planned: int) -> dict:
    """The manifest's parameters of a database run."""
    return {
        "grasp_params": dataclasses.asdict(params),
        "box_params": dataclasses.asdict(box_params),
        "planned_grasps": planned,
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", "--n-jobs", dest="n_jobs", type=int, default=2, help="joblib processes")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--chunk", type=int, default=56, help="grasps per chunk written to the table")
    ap.add_argument("--limit", type=int, default=None, help="execute only the first LIMIT grasps (development)")
    args = ap.parse_args(argv)
    params, box_params = GraspParams(), BoxParams()
    t0 = time.time()
    jobs = grasp_jobs(args.seed, params, box_params)
    if args.limit:
        jobs = jobs[: args.limit]
    # round-robin over the models, in chunks written as they finish: a partial table is usable
    rank = {}
    order = []
    for k, (m, _) in enumerate(jobs):
        rank[m.key] = rank.get(m.key, -1) + 1
        order.append((rank[m.key], k))
    jobs = [jobs[k] for _, k in sorted(order)]
    parts = []
    for start in range(0, len(jobs), args.chunk):
        parts.append(run_grasps(jobs[start : start + args.chunk], params, n_jobs=args.n_jobs))
        df = pd.concat(parts, ignore_index=True)
        elapsed = time.time() - t0
        write_results(RESULTS_NAME, df, run_params(params, box_params, len(jobs)), {"seed": args.seed}, elapsed)
        summary = {"grasps": len(df), "of": len(jobs), "stable": int(df["lifted"].sum()), "cases": len(cases(df))}
        print(json.dumps({**summary, "elapsed_s": round(elapsed, 1)}), flush=True)


if __name__ == "__main__":
    main()
