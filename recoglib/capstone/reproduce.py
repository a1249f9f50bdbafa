"""The capstone's stored run: ``python -m recoglib.capstone.reproduce [--stage S] [--jobs N] [--scheduler ADDRESS]``.

Also run by ``make reproduce`` (every stage); the options are :func:`recoglib.results.reproduce_parser`'s
and ``--stage``: ``knowledge``, ``recall``, ``episodes``, ``v4_ablation``, ``ties``, ``curve``,
``spread`` or ``all`` (the default, all seven in that order).

Every stage runs in the capstone's world, chapter 8's sensed world
(:attr:`recoglib.capstone.CapstoneSceneParams.world`: the v2 objects, depth by the stereo head on
the wood table), which the manifests record with the scene parameters.

**knowledge**: what the robot knows before it meets the table
(:func:`recoglib.capstone.knowledge_tables`), the tables of
:data:`~recoglib.capstone.robot.KNOWLEDGE_TABLES` -- ``capstone_vocabularies`` and
``capstone_encodings`` (the categoriser's first stage: one vocabulary per cue and the word counts
of every view of its 46 database objects, as chapter 8 stores its own), ``capstone_validation``
(the validation tables' candidates: histogram and category) and ``capstone_silhouettes`` (V4's) --,
their manifests recording :func:`recoglib.capstone.knowledge_params`.
:func:`recoglib.capstone.robot_knowledge` builds from them; the stage checks that what it builds
is the knowledge trained live (the same reject threshold and operating points, fusion weights,
SVMs' answers on the validation candidates and V4 class means), and the chapter recomputes a
seeded subset live (:func:`recoglib.capstone.live_knowledge`) and checks it against the stored rows.

**recall**: how far one object's candidate moves between the two look poses on the validation
tables (:func:`recoglib.capstone.look_pose_changes`), stored as ``capstone_look_changes``; the
stage checks that :attr:`recoglib.capstone.PipelineParams.dimension_tolerance` is what
:func:`recoglib.capstone.dimension_tolerance_rule` makes of them. Then step 2 on the same tables'
second looks, with and without finding the first look's objects again
(:func:`recoglib.capstone.validation_relabelling`), stored as ``capstone_relabelling``; the stage
checks that :attr:`recoglib.capstone.PipelineParams.object_rates` is what
:func:`recoglib.capstone.object_rates_rule` makes of it. The chapter recomputes one table of each live.

**episodes**:

:data:`~recoglib.capstone.episodes.SEEDS` episodes (:func:`recoglib.capstone.run_episode`) with
the teacher, and :data:`~recoglib.capstone.episodes.ALONE_SEEDS` again with no teacher at all,
through :func:`recoglib.results.run_parallel`, written to ``data/results/`` with manifests:
``capstone_objects`` (one row per object on the table and look) and ``capstone_requests`` (one
row per request), the column ``teacher`` telling the two runs apart. The tables are written
after every two episodes; the manifest names the episodes done. The manifests also record
the reject rule's operating point on each validation seed
(:attr:`recoglib.capstone.RobotKnowledge.operating_points`). The chapter re-runs the episodes
:data:`~recoglib.capstone.episodes.LIVE_SEEDS` within its time budget and checks that their rows
equal the stored ones.

**ties**: the task network's tied grasps for a mug and pouring, executed on a mug of the tables
(:func:`recoglib.capstone.tied_grasp_trials`), stored as ``capstone_mug_ties``; the chapter
executes a seeded subset again (:func:`recoglib.capstone.live_ties`).

**curve**: the categoriser's learning curve over its training tables
(:func:`recoglib.capstone.table_look_curve`: fitted on the database views and the table looks of
0, 1, 2, 3, 6 and 9 training-table seeds, each scored on the validation tables at its own
operating point), stored as ``capstone_table_curve``. The chapter recomputes the rows of 0 and 3
seeds (the database views alone and the robot's own categoriser, both from the stored tables)
live and checks them against the stored rows.

**spread**: the reject rule drawn anew (:func:`recoglib.capstone.threshold_spread`): its
operating point on the validation tables of each of :data:`recoglib.capstone.SPREAD_SEEDS` (the
robot's two seeds, read from the stored knowledge, and four more, rendered, segmented and
described) and the robot's threshold applied to each, stored as ``capstone_threshold_spread``.
The chapter recomputes the rows of the robot's two seeds (from the stored candidates) live and
checks them against the stored rows.

**v4_ablation**: V4 on the scene silhouettes of its held-out objects under four conditions
(:func:`recoglib.capstone.v4_scene_ablation`: the segmentation's mask on the stereo head's depth and
on the exact depth, the simulator's mask, the object alone), stored as ``capstone_v4_ablation``
with a manifest recording the scene parameters. The chapter recomputes one table
(:data:`recoglib.capstone.v4_ablation.LIVE_V4_ABLATION`) live and checks it against the stored rows.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pandas as pd

from recoglib.capstone.episodes import ALONE_SEEDS, SEEDS, run_episodes
from recoglib.capstone.pipeline import (
    LOOK_CHANGES_NAME,
    RELABELLING_NAME,
    PipelineParams,
    dimension_tolerance_rule,
    look_pose_changes,
    object_rates_rule,
    validation_relabelling,
)
from recoglib.capstone.robot import (
    KNOWLEDGE_TABLES,
    SPREAD_NAME,
    SPREAD_SEEDS,
    TABLE_CURVE_NAME,
    TABLE_CURVE_SEEDS,
    TABLE_CURVE_SIZES,
    RejectRule,
    knowledge_params,
    knowledge_tables,
    robot_knowledge,
    table_look_curve,
    threshold_spread,
)
from recoglib.capstone.scene import CapstoneSceneParams
from recoglib.capstone.ties import TIE_TABLE, TIES_NAME, tied_grasp_trials
from recoglib.capstone.v4_ablation import v4_scene_ablation
from recoglib.results import reproduce, reproduce_parser, write_results

__all__ = ["main", "parser"]


#: The stages of the run, in the order ``--stage all`` runs them.
STAGES = ("knowledge", "recall", "episodes", "v4_ablation", "ties", "curve", "spread")


def parser() -> argparse.ArgumentParser:
    """The command line: :func:`recoglib.results.reproduce_parser`'s ``--jobs`` and ``--scheduler``, and ``--stage``."""
    ap = reproduce_parser(__doc__)
    ap.add_argument("--stage", choices=(*STAGES, "all"), default="all", help="what to compute (default: all)")
    return ap


def _same_knowledge(stored, live) -> None:
    """``AssertionError`` unless the knowledge built from the stored tables is the live one."""
    a, b = stored.categoriser, live.categoriser
    assert a.threshold_ == b.threshold_, f"threshold {a.threshold_} != {b.threshold_}"
    assert np.array_equal(a.fusion_.weights_, b.fusion_.weights_), "fusion weights differ"
    for s, curve in live.reject_curves.items():
        pd.testing.assert_frame_equal(stored.reject_curves[s], curve, check_exact=True)
    pd.testing.assert_frame_equal(stored.operating_points, live.operating_points, check_exact=True)
    pd.testing.assert_frame_equal(stored.silhouettes, live.silhouettes, check_exact=True)
    assert np.array_equal(stored.v4.mu_, live.v4.mu_), "V4 class means differ"
    for s, (X, y) in live.validation.items():
        Xs, ys = stored.validation[s]
        assert np.array_equal(X, Xs) and list(y) == list(ys), f"validation seed {s}: histograms or categories differ"
        for f in (a.predict_proba, a.confidence, a.predict):
            assert np.array_equal(f(X), getattr(b, f.__name__)(X)), f"validation seed {s}: {f.__name__} differs"


def _knowledge_stage(scene_params: CapstoneSceneParams, t0: float) -> list[Path]:
    tables = knowledge_tables(scene_params)
    params = knowledge_params(scene_params)
    seeds = {"validation_seeds": params["validation_seeds"]}
    kinds = {"capstone_silhouettes": {"curvedness": "number"}}  # written "%.17g", a number
    paths = [
        write_results(name, tables[name], params, seeds, time.time() - t0, kinds=kinds.get(name))
        for name in KNOWLEDGE_TABLES
    ]
    live = robot_knowledge(scene_params, stored=False)
    stored = robot_knowledge(scene_params, stored=True)
    _same_knowledge(stored, live)
    print(f"knowledge stored in {time.time() - t0:.0f} s; built from the stored tables it is the live one", flush=True)
    return paths


def _run(args: argparse.Namespace) -> list[Path]:
    scene_params = CapstoneSceneParams()
    t0 = time.time()
    paths = _knowledge_stage(scene_params, t0) if args.stage in ("knowledge", "all") else []
    if args.stage in ("recall", "all"):
        paths += _recall_stage(scene_params, t0)
    if args.stage in ("episodes", "all"):
        paths += _episodes_stage(args, scene_params, t0)
    if args.stage in ("v4_ablation", "all"):
        paths.append(_v4_ablation_stage(scene_params, t0))
    if args.stage in ("ties", "all"):
        t1 = time.time()
        rows = tied_grasp_trials(robot_knowledge(scene_params), scene_params)
        manifest = {"scene": asdict(scene_params), "table": TIE_TABLE, "task": "pouring"}
        paths.append(write_results(TIES_NAME, rows, manifest, {"grasps": "database seeds"}, time.time() - t1))
        print(f"tied grasps: {len(rows)} executed in {time.time() - t1:.0f} s", flush=True)
    if args.stage in ("curve", "all"):
        t1 = time.time()
        rows = table_look_curve(robot_knowledge(scene_params), scene_params)
        manifest = {"scene": asdict(scene_params), "sizes": list(TABLE_CURVE_SIZES)}
        seeds = {"training_table_seeds": list(TABLE_CURVE_SEEDS), "validation_seeds": [0, 1]}
        paths.append(write_results(TABLE_CURVE_NAME, rows, manifest, seeds, time.time() - t1))
        print(f"table-look curve: {len(rows)} rows in {time.time() - t1:.0f} s", flush=True)
    if args.stage in ("spread", "all"):
        t1 = time.time()
        rows = threshold_spread(robot_knowledge(scene_params), scene_params)
        manifest = {"scene": asdict(scene_params), "reject": asdict(RejectRule())}
        paths.append(
            write_results(SPREAD_NAME, rows, manifest, {"validation_seeds": list(SPREAD_SEEDS)}, time.time() - t1)
        )
        print(
            f"threshold spread: {len(SPREAD_SEEDS)} validation seeds and all pooled in {time.time() - t1:.0f} s",
            flush=True,
        )
    return paths


def _recall_stage(scene_params: CapstoneSceneParams, t0: float) -> list[Path]:
    t1 = time.time()
    rows = look_pose_changes(scene_params)
    tolerance = dimension_tolerance_rule(rows)
    path = write_results(
        LOOK_CHANGES_NAME,
        rows,
        {"scene": asdict(scene_params), "validation_seeds": [0, 1]},
        {"looks": "10000 + 100 * validation seed + table (+ pose)"},
        time.time() - t1,
    )
    if tolerance != PipelineParams().dimension_tolerance:
        raise AssertionError(
            f"the look-pose changes call for dimension_tolerance {tolerance} m, "
            f"PipelineParams has {PipelineParams().dimension_tolerance} m"
        )
    print(f"look-pose changes: {len(rows)} objects, dimension tolerance {tolerance} m, {time.time() - t0:.0f} s")
    t1 = time.time()
    pipeline = PipelineParams()
    rows = validation_relabelling(robot_knowledge(scene_params), scene_params, pipeline)
    paths = [path]
    paths.append(
        write_results(
            RELABELLING_NAME,
            rows,
            {"scene": asdict(scene_params), "pipeline": asdict(pipeline), "validation_seeds": [0, 1]},
            {"looks": "10000 + 100 * validation seed + table (+ pose)"},
            time.time() - t1,
        )
    )
    rates = object_rates_rule(rows)
    if rates != PipelineParams().object_rates:
        raise AssertionError(
            f"the relabelling calls for object_rates {rates}, PipelineParams has {PipelineParams().object_rates}"
        )
    print(f"relabelling: {len(rows)} candidates of the second looks, object rates {rates}, {time.time() - t0:.0f} s")
    return paths


def _v4_ablation_stage(scene_params: CapstoneSceneParams, t0: float) -> Path:
    t1 = time.time()
    rows = v4_scene_ablation(scene_params)
    path = write_results(
        "capstone_v4_ablation", rows, {"scene": asdict(scene_params)}, {"ransac_seed": 0}, time.time() - t1
    )
    print(f"V4 ablation: {len(rows)} rows stored in {time.time() - t0:.0f} s", flush=True)
    return path


def _episodes_stage(args: argparse.Namespace, scene_params: CapstoneSceneParams, t0: float) -> list[Path]:
    params = PipelineParams()
    knowledge = robot_knowledge(scene_params)  # fills the caches before the workers start
    manifest = {
        "scene": asdict(scene_params),
        "pipeline": asdict(params),
        "operating_points": knowledge.operating_points.to_dict(orient="records"),
    }
    alone = replace(params, teacher=False)
    # Two episodes at a time (the teacher's and the run alone interleaved at first), the tables
    # written after each pair: an interrupted run leaves the episodes done, named in the manifest.
    n = max(2, int(args.jobs) if args.jobs and args.jobs > 0 else 2)
    chunks = [(params, tuple(SEEDS[k : k + n])) for k in range(0, len(SEEDS), n)]
    chunks_alone = [(alone, tuple(ALONE_SEEDS[k : k + n])) for k in range(0, len(ALONE_SEEDS), n)]
    order = [c for pair in zip(chunks[: len(chunks_alone)], chunks_alone) for c in pair]
    order += chunks[len(chunks_alone) :]
    objects, requests, done = [], [], {"seeds": [], "alone_seeds": []}
    paths = []
    for run_params, seeds in order:
        o, r = run_episodes(seeds, scene_params, run_params, n_jobs=args.jobs)
        objects.append(o)
        requests.append(r)
        done["seeds" if run_params.teacher else "alone_seeds"] += list(seeds)
        elapsed = time.time() - t0
        paths = [
            write_results("capstone_objects", pd.concat(objects, ignore_index=True), manifest, done, elapsed),
            write_results("capstone_requests", pd.concat(requests, ignore_index=True), manifest, done, elapsed),
        ]
        print(f"{len(done['seeds'])} + {len(done['alone_seeds'])} episodes in {elapsed:.0f} s", flush=True)
    return paths


def main(argv=None) -> list[Path]:
    """Run the stages of ``--stage`` (module docstring) and store their tables; returns the CSV paths."""
    return reproduce(parser(), argv, _run)


if __name__ == "__main__":
    main()
