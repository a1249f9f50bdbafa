"""Chapter 3's stored results: ``python -m recoglib.dorsal.reproduce [--jobs N] [--scheduler ADDRESS]``.

Also run by ``make reproduce``; ``--jobs`` and ``--scheduler`` are :func:`recoglib.results.reproduce_parser`'s,
``--views N`` takes the first N views of the seeded survey only (a check; the chapter needs all).

Writes, each with its manifest (:func:`recoglib.results.write_results`):

- ``data/results/dorsal_survey.csv``: the seeded many-view survey of
  :func:`recoglib.dorsal.survey.run_survey` -- :data:`SURVEY_VIEWS` views of the catalogue boxes
  (:func:`~recoglib.dorsal.survey.sample_views` with seed :data:`SURVEY_SEED`), each measured by
  stereo corners (thesis section 8.4.3) and from the depth cloud on the pair as the thesis robot's
  stereo head records it (:mod:`recoglib.dorsal.head`: :data:`~recoglib.dorsal.head.IMAGE_NOISE`
  images, :data:`~recoglib.dorsal.head.DEPTH_SENSOR` depth by semi-global matching), and, as the
  ablation, by both methods on the same rendered pair with exact images and depth
  (``stereo_ideal``, ``cloud_ideal``); one row per ``view`` (its number);
- ``data/results/dorsal_cip.csv``: every catalogue box with its true dimensions D1-D3 (mm), its
  ``kind`` (flat, elongated, compact) and its SOS (eq. 8.1), corrected AOS and printed AOS
  (eq. 8.2) responses.

The survey runs in chunks of views through :func:`recoglib.results.run_parallel`, each chunk in
its own rig; view ``i`` is captured with seed ``SURVEY_SEED + i`` whichever chunk it falls in.
Chapter 3 runs the same survey live and asserts that it equals the stored rows.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

from recoglib.dorsal.cip import cip_table
from recoglib.dorsal.head import DEPTH_SENSOR, IMAGE_NOISE
from recoglib.dorsal.survey import load_boxes, run_survey, sample_views
from recoglib.results import reproduce, reproduce_parser, run_parallel, write_results
from recoglib.sim import Rig

__all__ = [
    "CIP_NAME",
    "SURVEY_NAME",
    "SURVEY_SEED",
    "SURVEY_VIEWS",
    "SURVEY_XY",
    "cip_table",
    "main",
    "parser",
    "survey_chunk",
]

SURVEY_NAME = "dorsal_survey"
CIP_NAME = "dorsal_cip"
SURVEY_VIEWS = 180
SURVEY_SEED = 0
#: Where the survey places each box on the table (x, y in metres, world frame).
SURVEY_XY = (0.55, 0.0)
_CHUNK = 30


def survey_chunk(task: tuple[int, pd.DataFrame]) -> pd.DataFrame:
    """``run_survey`` of one chunk ``(first view number, views)`` in a fresh rig (``Rig(seed=0)``)."""
    start, views = task
    with Rig(seed=0) as rig:
        out = run_survey(
            rig,
            views,
            load_boxes(),
            xy=SURVEY_XY,
            seed=SURVEY_SEED + start,
            depth_sensor=DEPTH_SENSOR,
            image_noise=IMAGE_NOISE,
            ablation=True,
        )
    return out.assign(view=np.arange(start, start + len(out)))


def parser() -> argparse.ArgumentParser:
    """The command line: ``--jobs``, ``--scheduler`` (:func:`recoglib.results.reproduce_parser`),
    ``--views`` and ``--chunk``."""
    ap = reproduce_parser(__doc__)
    ap.add_argument("--views", type=int, default=SURVEY_VIEWS, help="the first VIEWS views of the seeded survey")
    ap.add_argument("--chunk", type=int, default=_CHUNK, help="views per task (each task one rig)")
    return ap


def _run(args: argparse.Namespace) -> list[Path]:
    if not 1 <= args.views <= SURVEY_VIEWS or args.chunk < 1:
        raise ValueError(f"--views must be 1 to {SURVEY_VIEWS} and --chunk positive, got {args.views}, {args.chunk}")
    t0 = time.time()
    views = sample_views(load_boxes(), SURVEY_VIEWS, seed=SURVEY_SEED).iloc[: args.views]
    step = args.chunk
    chunks = [(s, views.iloc[s : s + step].reset_index(drop=True)) for s in range(0, len(views), step)]
    survey = pd.concat(run_parallel(survey_chunk, chunks, n_jobs=args.jobs, desc="survey"), ignore_index=True)
    survey = survey[["view", *[c for c in survey.columns if c != "view"]]]
    elapsed = time.time() - t0
    params = {
        "views": args.views,
        "xy": SURVEY_XY,
        "rig_seed": 0,
        "chunk": step,
        "depth_sensor": repr(DEPTH_SENSOR),
        "image_noise": repr(IMAGE_NOISE),
        "ablation": "stereo_ideal and cloud_ideal: the rendered pair, exact images and depth",
    }
    seeds = {"views": SURVEY_SEED, "capture": "SURVEY_SEED + view"}
    return [
        write_results(SURVEY_NAME, survey, params, seeds, elapsed),
        write_results(CIP_NAME, cip_table(), {"aos": "corrected and printed"}, seeds=None, elapsed=0.0),
    ]


def main(argv=None) -> list[Path]:
    """Run the survey, store it and the CIP table; returns the CSV paths written."""
    return reproduce(parser(), argv, _run)


if __name__ == "__main__":
    main()
