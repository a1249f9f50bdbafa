"""The chapter's paper-scale runs: ``python -m recoglib.tasknet.reproduce [--stage grasps|categoriser|execution|all]``.

Also run by ``make reproduce``; ``--jobs`` and ``--scheduler`` are :func:`recoglib.results.reproduce_parser`'s.

``grasps``: executes every grasp of :func:`recoglib.tasknet.database.grasp_jobs` in PyBullet
(joblib over processes), round-robin over the models and in chunks, and writes
``data/results/tasknet_grasps.csv`` with its manifest after every chunk
(``recoglib.results.write_results``: parameters, seeds, package versions, elapsed seconds;
``params["planned_grasps"]`` against ``rows`` says whether the table is complete).

``categoriser``: the first stage of the cue-integration categoriser of the grasp order
(:func:`recoglib.tasknet.categorise.categoriser_tables`: its vocabularies and every view's word
counts), written to ``data/results/tasknet_vocabularies.csv`` and ``tasknet_encodings.csv``; the
stage checks that the categoriser fitted on them is the one fitted on the rendered views.

``execution``: from the stored grasp table, the chapter's network
(:func:`recoglib.tasknet.network.select_network` on the labelled cases) and the executed
task-aware and task-blind grasps of every task on the seeded scenes ``0 .. --scenes - 1``
(:func:`recoglib.tasknet.taskgrasp.execution_trials`), each object ranked in every task's grasp
order with the cue-integration categoriser's confidence
(:func:`recoglib.tasknet.categorise.task_categoriser`), written to
``data/results/tasknet_execution.csv``; scenes the table-top pipeline cannot segment are
skipped and listed in the manifest, which names the grasp table it was made from by that table's
digest (``grasp_table_digest``, the sha256 of its CSV: a byte-identical regeneration of the grasp
table keeps the link, a changed one breaks it).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from recoglib.results import reproduce, reproduce_parser, result_paths, write_results
from recoglib.tasknet.categorise import (
    CATEGORISER_TABLES,
    TaskCategoriserParams,
    categoriser_manifest_params,
    categoriser_tables,
    task_categoriser,
)
from recoglib.tasknet.database import TASKNET_GRASPS_RESULTS, grasp_jobs, load_grasps, run_grasps
from recoglib.tasknet.grasps import GraspParams
from recoglib.tasknet.labels import cases
from recoglib.tasknet.models import BoxParams
from recoglib.tasknet.network import select_network
from recoglib.tasknet.scenes import TaskSceneParams
from recoglib.tasknet.taskgrasp import EXECUTION_NAME, execution_trials


def run_params(params: GraspParams, box_params: BoxParams, planned: int) -> dict:
    """The manifest's parameters of a database run."""
    return {
        "grasp_params": dataclasses.asdict(params),
        "box_params": dataclasses.asdict(box_params),
        "planned_grasps": planned,
    }


def build_database(seed: int = 0, n_jobs: int = -1, chunk: int = 56, limit: int | None = None) -> pd.DataFrame:
    """Execute the grasp database (module docstring, stage ``grasps``) and store it."""
    params, box_params = GraspParams(), BoxParams()
    t0 = time.time()
    jobs = grasp_jobs(seed, params, box_params)
    if limit:
        jobs = jobs[:limit]
    # round-robin over the models, in chunks written as they finish: a partial table is usable
    rank = {}
    order = []
    for k, (m, _) in enumerate(jobs):
        rank[m.key] = rank.get(m.key, -1) + 1
        order.append((rank[m.key], k))
    jobs = [jobs[k] for _, k in sorted(order)]
    parts = []
    for start in range(0, len(jobs), chunk):
        parts.append(run_grasps(jobs[start : start + chunk], params, n_jobs=n_jobs))
        df = pd.concat(parts, ignore_index=True)
        elapsed = time.time() - t0
        write_results(TASKNET_GRASPS_RESULTS, df, run_params(params, box_params, len(jobs)), {"seed": seed}, elapsed)
        summary = {"grasps": len(df), "of": len(jobs), "stable": int(df["lifted"].sum()), "cases": len(cases(df))}
        print(json.dumps({**summary, "elapsed_s": round(elapsed, 1)}), flush=True)
    return df


def run_execution(n_scenes: int = 24, seed: int = 0, n_jobs: int = -1) -> pd.DataFrame:
    """Execute the task-aware and task-blind grasps on the seeded scenes (stage ``execution``) and store them."""
    if n_scenes < 1:
        raise ValueError(f"number of scenes must be at least 1, got {n_scenes}")
    t0 = time.time()
    grasps, manifest = load_grasps()
    if manifest["rows"] != manifest["params"]["planned_grasps"]:
        raise ValueError(f"the grasp table is partial ({manifest['rows']} of {manifest['params']['planned_grasps']})")
    choice = select_network(cases(grasps), seed=seed)
    seeds = list(range(n_scenes))
    cat_params = TaskCategoriserParams()
    categoriser = task_categoriser(cat_params)
    trials, skipped = execution_trials(choice.net, choice.disc, grasps, seeds, categoriser=categoriser, n_jobs=n_jobs)
    params = {
        "scene_params": dataclasses.asdict(TaskSceneParams()),
        "categoriser_params": dataclasses.asdict(cat_params),
        "network": choice.chosen,
        "edges": [list(e) for e in choice.edges],
        "grasp_table_digest": manifest["digest"],
        "skipped_scenes": skipped,
    }
    elapsed = time.time() - t0
    write_results(EXECUTION_NAME, trials, params, {"discretiser": seed, "scenes": seeds}, elapsed)
    rates = trials.groupby(["task", "choice"])["success"].mean().round(3).unstack().to_dict()
    print(json.dumps({"trials": len(trials), "skipped": len(skipped), "elapsed_s": round(elapsed, 1), **rates}))
    return trials


def store_categoriser(params: TaskCategoriserParams | None = None) -> list[Path]:
    """The first stage of the chapter's categoriser (stage ``categoriser``,
    :func:`recoglib.tasknet.categorise.categoriser_tables`; default parameters for None), stored;
    returns the CSV paths."""
    params = params or TaskCategoriserParams()
    t0 = time.time()
    tables = categoriser_tables(params)
    elapsed = time.time() - t0
    manifest = categoriser_manifest_params(params)
    seeds = {"views": "zlib.crc32(name/view)", "vocabularies": "CategoriserParams.seed"}
    paths = [write_results(name, tables[name], manifest, seeds, elapsed) for name in CATEGORISER_TABLES]
    # what is stored fits the categoriser fitted on the rendered views, bit for bit
    stored, live = task_categoriser(params, stored=True), task_categoriser(params, stored=False)
    if stored.threshold_ != live.threshold_ or not np.array_equal(stored.fusion_.weights_, live.fusion_.weights_):
        raise AssertionError("the categoriser fitted on the stored tables is not the one fitted on the views")
    return paths


def parser() -> argparse.ArgumentParser:
    """The command line: ``--jobs``, ``--scheduler`` (:func:`recoglib.results.reproduce_parser`) and the
    stages' options."""
    ap = reproduce_parser(__doc__)
    ap.add_argument("--stage", choices=("grasps", "categoriser", "execution", "all"), default="all")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--chunk", type=int, default=56, help="grasps per chunk written to the table")
    ap.add_argument("--limit", type=int, default=None, help="execute only the first LIMIT grasps (development)")
    ap.add_argument("--scenes", type=int, default=24, help="seeded scenes of the execution stage")
    return ap


def _run(args: argparse.Namespace) -> list[Path]:
    paths = []
    if args.stage in ("grasps", "all"):
        build_database(args.seed, args.jobs, args.chunk, args.limit)
        paths.append(result_paths(TASKNET_GRASPS_RESULTS)[0])
    if args.stage in ("categoriser", "all"):
        paths += store_categoriser()
    if args.stage in ("execution", "all"):
        run_execution(args.scenes, args.seed, args.jobs)
        paths.append(result_paths(EXECUTION_NAME)[0])
    return paths


def main(argv=None) -> list[Path]:
    """Run the stages and store their tables; returns the CSV paths written."""
    return reproduce(parser(), argv, _run)


if __name__ == "__main__":
    main()
