"""Chapter 2's stored results: ``python -m recoglib.v4.reproduce [--jobs N] [--scheduler ADDRESS] [--views-only]``.

Also run by ``make reproduce``; the options are :func:`recoglib.results.reproduce_parser`'s and
``--views-only`` (write ``v4_views`` alone).

Rebuilds the thesis's Table 8.1 (section 8.5.2) with the curvedness classifier of eqs. 8.3-8.4
under every reading of "slant" the chapter tests (:data:`recoglib.v4.SLANT_READINGS`) and with
and without the deviation floor, and writes

- ``data/results/v4_table_8_1.csv``: the table of the chapter's protocol (slant as the camera
  elevation, exact side and top views; deviation floor 0.05), one row per object and slant;
- ``data/results/v4_slant_readings.csv``: the same cells for each ``reading`` and ``floor``
  (``"floor 0.05"`` or ``"no floor"``), 8 tables in all;

- ``data/results/v4_views.csv``: every view the chapter measures, one row per kind and view
  (:mod:`recoglib.v4.stored`: its table row, chain-code features and grey margins), one task per
  kind of :data:`~recoglib.v4.stored.VIEW_KINDS`;

each with its manifest (:func:`recoglib.results.write_results`). The eight tables are
independent tasks of :func:`recoglib.results.run_parallel`, each with its own cached
:class:`~recoglib.v4.views.V4ViewSource`. Rendering is deterministic: a view's pixel noise (2 grey
levels) is drawn from a seed made from the view, and views are cached by content; chapter 2
rebuilds both tables live and re-measures a seeded subset of ``v4_views``, and asserts that they
equal the stored rows.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd

from recoglib.results import reproduce, reproduce_parser, run_parallel, write_results
from recoglib.v4.catalogue import load_v4_catalogue
from recoglib.v4.classifier import CurvednessClassifier
from recoglib.v4.experiment import measure_views, rebuild_table_8_1
from recoglib.v4.protocol import SLANT_READINGS, measure_reading
from recoglib.v4.stored import (
    FLOORS,
    READINGS_NAME,
    STORED_COLUMNS,
    TABLE_NAME,
    VIEW_KINDS,
    VIEWS_NAME,
    measure_view_rows,
    readings_frame,
    stored_cells,
)
from recoglib.v4.views import V4ViewSource

__all__ = [
    "FLOORS",
    "READINGS_NAME",
    "STORED_COLUMNS",
    "TABLE_NAME",
    "VIEWS_NAME",
    "main",
    "parser",
    "reading_table",
    "readings_frame",
    "stored_cells",
    "view_rows",
]


def reading_table(task: tuple[str, str]) -> pd.DataFrame:
    """Table 8.1 for ``(reading name, floor name)``: fit on the training views, score that reading's views."""
    reading, floor = task
    objects = load_v4_catalogue()
    source = V4ViewSource()
    try:
        train, _ = measure_views(source, objects, "train")
        clf = CurvednessClassifier(sigma_floor=FLOORS[floor]).fit(train["curvedness"], train["shape_class"])
        views = measure_reading(source, objects, SLANT_READINGS[reading])
        table = rebuild_table_8_1(views, clf)
    finally:
        source.close()
    return readings_frame({floor: {reading: table}})


def view_rows(kind: str) -> pd.DataFrame:
    """The stored rows of every view of ``kind`` (:func:`recoglib.v4.stored.measure_view_rows`)."""
    source = V4ViewSource()
    try:
        return measure_view_rows(source, load_v4_catalogue(), kind)
    finally:
        source.close()


def parser() -> argparse.ArgumentParser:
    """The command line: :func:`recoglib.results.reproduce_parser`'s ``--jobs`` and ``--scheduler``,
    and ``--views-only``."""
    ap = reproduce_parser(__doc__)
    ap.add_argument("--views-only", action="store_true", help="only the measured views (v4_views)")
    return ap


def _run(args: argparse.Namespace) -> list[Path]:
    t0 = time.time()
    rows = pd.concat(run_parallel(view_rows, list(VIEW_KINDS), n_jobs=args.jobs, desc="views"), ignore_index=True)
    views = write_results(VIEWS_NAME, rows, {"kinds": list(VIEW_KINDS)}, seeds={"source": 0}, elapsed=time.time() - t0)
    if args.views_only:
        return [views]
    t0 = time.time()
    tasks = [(r, f) for r in SLANT_READINGS for f in FLOORS]
    readings = pd.concat(run_parallel(reading_table, tasks, n_jobs=args.jobs, desc="Table 8.1"), ignore_index=True)
    elapsed = time.time() - t0
    chosen = readings[(readings["reading"] == "elevation") & (readings["floor"] == "floor 0.05")]
    params = {"readings": list(SLANT_READINGS), "floors": FLOORS, "classifier": "CurvednessClassifier"}
    return [
        write_results(TABLE_NAME, chosen.drop(columns=["reading", "floor"]), params, seeds=None, elapsed=elapsed),
        write_results(READINGS_NAME, readings, params, seeds=None, elapsed=elapsed),
        views,
    ]


def main(argv=None) -> list[Path]:
    """Rebuild the tables and store them; returns the CSV paths written."""
    return reproduce(parser(), argv, _run)


if __name__ == "__main__":
    main()
