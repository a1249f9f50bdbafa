"""The capstone's stored run: ``python -m recoglib.capstone.reproduce [--jobs N] [--scheduler ADDRESS]``.

Also run by ``make reproduce``; the options are :func:`recoglib.results.reproduce_parser`'s.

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
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict, replace
from pathlib import Path

import pandas as pd

from recoglib.capstone.episodes import ALONE_SEEDS, SEEDS, run_episodes
from recoglib.capstone.pipeline import PipelineParams
from recoglib.capstone.robot import robot_knowledge
from recoglib.capstone.scene import CapstoneSceneParams
from recoglib.results import reproduce, reproduce_parser, write_results

__all__ = ["main", "parser"]


def parser() -> argparse.ArgumentParser:
    """The command line: :func:`recoglib.results.reproduce_parser`'s ``--jobs`` and ``--scheduler``."""
    return reproduce_parser(__doc__)


def _run(args: argparse.Namespace) -> list[Path]:
    scene_params, params = CapstoneSceneParams(), PipelineParams()
    t0 = time.time()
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
    """Run the :data:`~recoglib.capstone.episodes.SEEDS` episodes and store their tables; returns the CSV paths."""
    return reproduce(parser(), argv, _run)


if __name__ == "__main__":
    main()
