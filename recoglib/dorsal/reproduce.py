"""Chapter 3's stored results: ``python -m recoglib.dorsal.reproduce`` (also run by ``make reproduce``).

Writes, each with its manifest (:func:`recoglib.results.write_results`):

- ``data/results/dorsal_survey.csv``: the seeded many-view survey of
  :func:`recoglib.dorsal.survey.run_survey` -- :data:`SURVEY_VIEWS` views of the catalogue boxes
  (:func:`~recoglib.dorsal.survey.sample_views` with seed :data:`SURVEY_SEED`), each measured by
  stereo (thesis section 8.4.3) and from the depth cloud; one row per ``view`` (its number);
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
from recoglib.dorsal.survey import load_boxes, run_survey, sample_views
from recoglib.results import run_parallel, write_results

__all__ = ["CIP_NAME", "SURVEY_NAME", "SURVEY_SEED", "SURVEY_VIEWS", "SURVEY_XY", "cip_table", "main", "survey_chunk"]

SURVEY_NAME = "dorsal_survey"
CIP_NAME = "dorsal_cip"
SURVEY_VIEWS = 180
SURVEY_SEED = 0
#: Where the survey places each box on the table (x, y in metres, world frame).
SURVEY_XY = (0.55, 0.0)
_CHUNK = 30


def survey_chunk(task: tuple[int, pd.DataFrame]) -> pd.DataFrame:
    """``run_survey`` of one chunk ``(first view number, views)`` in a fresh rig (``Rig(seed=0)``)."""
    from recoglib.sim import Rig

    start, views = task
    with Rig(seed=0) as rig:
        out = run_survey(rig, views, load_boxes(), xy=SURVEY_XY, seed=SURVEY_SEED + start)
    return out.assign(view=np.arange(start, start + len(out)))


def main(argv=None) -> list[Path]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=-1, help="joblib workers (-1: all cores)")
    args = ap.parse_args(argv)
    t0 = time.time()
    views = sample_views(load_boxes(), SURVEY_VIEWS, seed=SURVEY_SEED)
    chunks = [(s, views.iloc[s : s + _CHUNK].reset_index(drop=True)) for s in range(0, len(views), _CHUNK)]
    survey = pd.concat(run_parallel(survey_chunk, chunks, n_jobs=args.jobs, desc="survey"), ignore_index=True)
    survey = survey[["view", *[c for c in survey.columns if c != "view"]]]
    elapsed = time.time() - t0
    params = {"views": SURVEY_VIEWS, "xy": SURVEY_XY, "rig_seed": 0, "chunk": _CHUNK}
    seeds = {"views": SURVEY_SEED, "capture": "SURVEY_SEED + view"}
    paths = [
        write_results(SURVEY_NAME, survey, params, seeds, elapsed),
        write_results(CIP_NAME, cip_table(), {"aos": "corrected and printed"}, seeds=None, elapsed=0.0),
    ]
    for path in paths:
        print(f"wrote {path}")
    return paths


if __name__ == "__main__":
    main()
