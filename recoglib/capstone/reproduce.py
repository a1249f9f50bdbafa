"""The capstone's stored run: ``python -m recoglib.capstone.reproduce [--jobs N] [--scheduler ADDRESS]``.

Also run by ``make reproduce``; the options are :func:`recoglib.results.reproduce_parser`'s.

:data:`~recoglib.capstone.episodes.SEEDS` episodes (:func:`recoglib.capstone.run_episode`) through
:func:`recoglib.results.run_parallel`, written to ``data/results/`` with manifests:
``capstone_objects`` (one row per object on the table and look) and ``capstone_requests`` (one
row per request). The chapter re-runs the episodes
:data:`~recoglib.capstone.episodes.LIVE_SEEDS` within its time budget and checks that their rows
equal the stored ones.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict
from pathlib import Path

from recoglib.capstone.episodes import SEEDS, run_episodes
from recoglib.capstone.pipeline import PipelineParams
from recoglib.capstone.scene import SceneParams
from recoglib.results import reproduce, reproduce_parser, write_results

__all__ = ["main", "parser"]


def parser() -> argparse.ArgumentParser:
    """The command line: :func:`recoglib.results.reproduce_parser`'s ``--jobs`` and ``--scheduler``."""
    return reproduce_parser(__doc__)


def _run(args: argparse.Namespace) -> list[Path]:
    scene_params, params = SceneParams(), PipelineParams()
    t0 = time.time()
    objects, requests = run_episodes(SEEDS, scene_params, params, n_jobs=args.jobs)
    elapsed = time.time() - t0
    manifest = {"scene": asdict(scene_params), "pipeline": asdict(params)}
    print(f"{len(SEEDS)} episodes in {elapsed:.0f} s: {len(objects)} object rows, {len(requests)} requests")
    return [
        write_results("capstone_objects", objects, manifest, {"seeds": list(SEEDS)}, elapsed),
        write_results("capstone_requests", requests, manifest, {"seeds": list(SEEDS)}, elapsed),
    ]


def main(argv=None) -> list[Path]:
    """Run the :data:`~recoglib.capstone.episodes.SEEDS` episodes and store their tables; returns the CSV paths."""
    return reproduce(parser(), argv, _run)


if __name__ == "__main__":
    main()
