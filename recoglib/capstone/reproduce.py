"""The capstone's stored run: ``python -m recoglib.capstone.reproduce [--jobs N]`` (or ``make reproduce``).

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

from recoglib.results import write_results

from .episodes import SEEDS, run_episodes
from .pipeline import PipelineParams
from .scene import SceneParams

__all__ = ["main"]


def main(argv=None) -> None:
    """Run the :data:`~recoglib.capstone.episodes.SEEDS` episodes and store their tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=1, help="joblib workers (-1: all cores)")
    args = ap.parse_args(argv)
    scene_params, params = SceneParams(), PipelineParams()
    t0 = time.time()
    objects, requests = run_episodes(SEEDS, scene_params, params, n_jobs=args.jobs)
    elapsed = time.time() - t0
    manifest = {"scene": asdict(scene_params), "pipeline": asdict(params)}
    write_results("capstone_objects", objects, manifest, {"seeds": list(SEEDS)}, elapsed)
    write_results("capstone_requests", requests, manifest, {"seeds": list(SEEDS)}, elapsed)
    print(f"{len(SEEDS)} episodes in {elapsed:.0f} s: {len(objects)} object rows, {len(requests)} requests")


if __name__ == "__main__":
    main()
