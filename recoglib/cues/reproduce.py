"""The paper-scale run of chapter 8 (Madry et al. 2012, sections IV-B to IV-D):
``python -m recoglib.cues.reproduce [--jobs N] [--scheduler ADDRESS]
[--table2-only [--worlds v1 v2] | --scenes-only | --ablations-only | --meshes-only]`` (or ``make reproduce``;
``--jobs`` and ``--scheduler`` are :func:`recoglib.results.reproduce_parser`'s).

1. The database: every view of the 140 objects rendered, segmented and described once
   (:func:`recoglib.cues.object_views`, cached on disk), for the v1 objects (the committed
   catalogue) and for the v2 objects (category-typical appearance and wider shapes,
   :func:`recoglib.cues.cue_objects`).
2. The five repetitions of the protocol (:func:`recoglib.cues.run_repetition`) on each world
   through :func:`recoglib.results.run_parallel`, each worker reading the database from the cache.
3. Ten natural scenes (:mod:`recoglib.cues.scenes`) with the best integration of repetition 0 of
   the sensed world ``v2_stereo`` (:data:`recoglib.cues.encodings.SENSED_WORLD`: the v2 objects, depth by
   stereo matching on the wood table, :data:`recoglib.cues.scenes.SENSED_SCENES`).
4. The chapter's costly ablations (:mod:`recoglib.cues.ablations`): the sensor ablation and the
   reduced Table II on the v1 and v2 objects with held-out transfer, one task per sensor and per
   (world, method) (:func:`recoglib.cues.ablation_tasks`).
5. The sensed world's categoriser on objects it never saw (:func:`recoglib.cues.mesh_transfer_tables`):
   the shipped user meshes (16 views each) and the held-out family (two views each).

The chapter recomputes the segmentation rows and the encodings of
:data:`recoglib.cues.LIVE_OBJECTS` live, and the second stage of repetition 0 of each world from
its stored encodings (:mod:`recoglib.cues.encodings`).

Written to ``data/results/`` with manifests: ``cues_rates`` (rate of every method, setup and
repetition), ``cues_predictions`` (Setup-50 test predictions, for confusion matrices),
``cues_segmentation`` (segmentation quality of every view against the simulator's masks),
``cues_encodings`` and ``cues_vocabularies`` (repetition 0's vocabularies and the word counts of
every view: the first stage of the repetition, from which the chapter reruns the second), the
same five for the v2 objects with the suffix ``_v2`` (:func:`recoglib.cues.table2_name`),
``cues_scenes`` (every candidate of the ten natural scenes of the sensed world, categorised by the
best integration trained in its repetition 0); ``cues_sensor_ablation`` and ``cues_reduced_table2`` and
``cues_variation`` (the ablations' rows, of which the chapter recomputes one sensor's depth and
segmentation columns live; the reduced Table II and the variation ratios it does not rerun, for
their time: minutes with two workers); ``cues_user_meshes`` and ``cues_sensed_heldout`` (step 5,
of which the chapter recomputes :data:`recoglib.cues.LIVE_USER_MESHES` and
:data:`recoglib.cues.LIVE_HELDOUT` live).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict
from pathlib import Path

import pandas as pd

from recoglib.cues.ablations import (
    ABLATION_CATEGORIES,
    REDUCED_VIEWS,
    STORED_ABLATIONS,
    ablation_tables,
    ablation_task,
    ablation_tasks,
)
from recoglib.cues.catalogue import cue_objects
from recoglib.cues.dataset import ViewParams
from recoglib.cues.encodings import SENSED_WORLD, TABLE2_WORLDS, encodings_tables, table2_name, table2_setup
from recoglib.cues.experiments import N_SCENES, REPETITIONS, best_integration, database, segmentation_table
from recoglib.cues.mesh_evaluation import HELDOUT_VIEWS, mesh_transfer_tables
from recoglib.cues.protocol import ProtocolParams, classify_repetition, encode_repetition, run_repetition
from recoglib.cues.scenes import SENSED_SCENES, CueSceneParams, natural_scenes
from recoglib.cues.variation import VariationParams, variation_ratios
from recoglib.results import load_results, reproduce, reproduce_parser, result_paths, run_parallel, write_results

__all__ = ["SCENE_WORLDS", "VARIATION_NAME", "VARIATION_WORLDS", "ablations", "main", "meshes", "parser", "scenes"]

#: the stored within/between ratios of chapter 8 (written by :func:`ablations`)
VARIATION_NAME = "cues_variation"
VARIATION_WORLDS = ("v1", "v2")

#: The worlds the natural scenes can be made in, with their scene parameters: the sensed world
#: (stored as ``cues_scenes``) and v1, the scenes stored before it (the v1 objects, the Gaussian
#: depth, the flat table), kept for comparison and not stored.
SCENE_WORLDS = {SENSED_WORLD: SENSED_SCENES, "v1": CueSceneParams()}


def _repetition(task):
    """``(rows, predictions, models or None, encodings tables or None)`` of one repetition; the
    models and the stored first stage (:func:`recoglib.cues.encodings_tables`) of repetition 0 only."""
    categories, repetition, params, world = task
    enc = encode_repetition(database(categories, world=world), repetition, params)
    if repetition == 0:
        return (*classify_repetition(enc, params, keep_models=True), encodings_tables(enc))
    return (*classify_repetition(enc, params), None, None)


def table2(world: str, params: ProtocolParams, n_jobs: int = 1):
    """Steps 1-2 on the objects of ``world`` (:data:`recoglib.cues.TABLE2_WORLDS`): the database
    (rendered, segmented and described, cached) and the five repetitions, written as Table II's
    stored results of that world (:func:`recoglib.cues.table2_name`). Returns ``(paths, rates,
    repetition 0's models)``."""
    t0 = time.perf_counter()
    view_params = table2_setup(world)[1]
    db = database(None, view_params, n_jobs=n_jobs, world=world)
    seg = segmentation_table(db)
    t_db = time.perf_counter() - t0
    view_seeds = {"views": "zlib.crc32(name/view)", "world": world}
    paths = [write_results(table2_name("cues_segmentation", world), seg, asdict(view_params), view_seeds, t_db)]
    t1 = time.perf_counter()
    tasks = [(None, r, params, world) for r in range(REPETITIONS)]
    out = run_parallel(_repetition, tasks, n_jobs=n_jobs, desc=f"repetitions ({world})")
    rows = pd.DataFrame([r for rep_rows, *_ in out for r in rep_rows])
    preds = pd.DataFrame([p for _, rep_preds, *_ in out for p in rep_preds])
    elapsed = time.perf_counter() - t1
    seeds = {"protocol": params.seed, "repetitions": list(range(REPETITIONS)), "world": world}
    counts, vocabularies = out[0][3]
    first = {"protocol": params.seed, "repetitions": [0], "world": world}
    for name, table, s in (
        ("cues_rates", rows, seeds),
        ("cues_predictions", preds, seeds),
        ("cues_encodings", counts, first),
        ("cues_vocabularies", vocabularies, first),
    ):
        paths.append(write_results(table2_name(name, world), table, asdict(params), s, elapsed))
    print(f"{world}: database {t_db:.0f} s, repetitions {elapsed:.0f} s")
    return paths, rows, out[0][2]


def scenes(
    params: ProtocolParams, rows: pd.DataFrame | None = None, models=None, world: str = SENSED_WORLD
) -> pd.DataFrame:
    """The natural scenes of ``world`` (a key of :data:`SCENE_WORLDS`; default the sensed world)
    with its best integration (by its stored rates, :func:`recoglib.cues.table2_name`, if ``rows``
    is None), its models from repetition 0 (retrained from the world's database if ``models`` is
    None), its objects (:func:`recoglib.cues.table2_setup`) and its scene parameters, categorised
    from the overview image and by fixating every candidate (column ``view``). The sensed world's
    are written as ``cues_scenes`` (the manifest records the world); another world's are returned
    only, so that the stored scenes stay the sensed ones."""
    if world not in SCENE_WORLDS:
        raise ValueError(f"world must be one of {list(SCENE_WORLDS)}, got {world!r}")
    t = time.perf_counter()
    rows = load_results(table2_name("cues_rates", world)) if rows is None else rows
    if models is None:
        models = run_repetition(database(world=world), 0, params, keep_models=True)[2]
    best = best_integration(rows)
    objects = cue_objects(table2_setup(world)[0])
    scene_params = SCENE_WORLDS[world]
    out = pd.concat(
        [
            pd.DataFrame(
                natural_scenes(models, objects, best, n_scenes=N_SCENES, params=scene_params, fixate=fixate)
            ).assign(view=view)
            for view, fixate in (("overview", False), ("fixated", True))
        ],
        ignore_index=True,
    )
    if world == SENSED_WORLD:
        write_results(
            "cues_scenes",
            out,
            {
                "method": list(best),
                "n_scenes": N_SCENES,
                "world": world,
                **asdict(scene_params),
                "depth_sensor_model": type(scene_params.depth_sensor).__name__,
            },
            {"scenes": list(range(N_SCENES)), "models": "repetition 0", "world": world},
            time.perf_counter() - t,
        )
    return out


def ablations(n_jobs: int = 1) -> list[Path]:
    """The tasks of :func:`recoglib.cues.ablation_tasks` on ``n_jobs`` workers, written as
    :data:`recoglib.cues.STORED_ABLATIONS`; returns the CSV paths."""
    t = time.perf_counter()
    tasks = ablation_tasks()
    frames = run_parallel(ablation_task, tasks, n_jobs=n_jobs, desc="ablations")
    elapsed = time.perf_counter() - t
    params = {
        "categories": list(ABLATION_CATEGORIES),
        "reduced_views": REDUCED_VIEWS,
        "view_params": asdict(ViewParams()),
        "tasks": [list(task) for task in tasks],
    }
    seeds = {"views": "zlib.crc32(name/view)", "split": "instances by role (ABLATION_ROLES)"}
    tables = ablation_tables(tasks, frames)
    paths = [write_results(name, tables[name], params, seeds, elapsed) for name in STORED_ABLATIONS]
    # the within/between descriptor-distance ratios of the v1 and v2 objects (after the tasks, whose
    # renders it reuses from the cache)
    t = time.perf_counter()
    ratios = variation_ratios(VARIATION_WORLDS)
    ratio_params = {"worlds": list(VARIATION_WORLDS), "variation": asdict(VariationParams())}
    paths.append(write_results(VARIATION_NAME, ratios, ratio_params, seeds, time.perf_counter() - t))
    return paths


def meshes(world: str = SENSED_WORLD) -> list[Path]:
    """The sensed world's categoriser on objects it never saw (:func:`recoglib.cues.mesh_transfer_tables`:
    the shipped user meshes and the held-out family), written as ``cues_user_meshes`` and
    ``cues_sensed_heldout``; returns the CSV paths."""
    t = time.perf_counter()
    tables = mesh_transfer_tables(world)
    elapsed = time.perf_counter() - t
    params = {"world": world, "heldout_views": HELDOUT_VIEWS, "categoriser": "world_categoriser (repetition 0)"}
    seeds = {"views": "zlib.crc32(name/view)", "world": world}
    return [write_results(name, table, params, seeds, elapsed) for name, table in tables.items()]


def parser() -> argparse.ArgumentParser:
    """The command line: ``--jobs``, ``--scheduler`` (:func:`recoglib.results.reproduce_parser`),
    ``--table2-only`` (with ``--worlds``), ``--scenes-only``, ``--ablations-only`` and ``--meshes-only``."""
    ap = reproduce_parser(__doc__)
    only = ap.add_mutually_exclusive_group()
    only.add_argument(
        "--table2-only",
        action="store_true",
        help="only steps 1-2 (the database and the five repetitions: cues_segmentation, cues_rates, "
        "cues_predictions, cues_encodings, cues_vocabularies, with the suffix _v2 for the v2 objects)",
    )
    only.add_argument("--scenes-only", action="store_true", help="only the natural scenes (repetition 0 retrained)")
    only.add_argument("--ablations-only", action="store_true", help="only the ablations (recoglib.cues.ablations)")
    only.add_argument(
        "--meshes-only",
        action="store_true",
        help="only the sensed world's categoriser on the user meshes and the held-out family "
        "(cues_user_meshes, cues_sensed_heldout)",
    )
    ap.add_argument(
        "--worlds",
        nargs="+",
        choices=TABLE2_WORLDS,
        default=list(TABLE2_WORLDS),
        help=f"the object worlds of steps 1-2 (default: all); the scenes need {SENSED_WORLD}",
    )
    return ap


def _run(args: argparse.Namespace) -> list[Path]:
    params = ProtocolParams()
    if args.scenes_only:
        scenes(params)
        return [result_paths("cues_scenes")[0]]
    if args.ablations_only:
        return ablations(args.jobs)
    if args.meshes_only:
        return meshes()
    if not args.table2_only and SENSED_WORLD not in args.worlds:
        raise ValueError(
            f"worlds must include {SENSED_WORLD} unless --table2-only is given (the scenes use it), got {args.worlds}"
        )
    paths, sensed = [], None
    for world in dict.fromkeys(args.worlds):
        world_paths, rows, models = table2(world, params, args.jobs)
        paths += world_paths
        if world == SENSED_WORLD:
            sensed = (rows, models)
    if args.table2_only:
        return paths
    scenes(params, *sensed)
    return [*paths, result_paths("cues_scenes")[0], *ablations(args.jobs), *meshes()]


def main(argv=None) -> list[Path]:
    """Build the databases, run the repetitions, the scenes and the ablations, store their tables;
    returns the CSV paths."""
    return reproduce(parser(), argv, _run)


if __name__ == "__main__":
    main()
