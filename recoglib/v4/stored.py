"""Chapter 2's stored tables: their names, their columns and the frames they are written from
(shared by :mod:`recoglib.v4.reproduce`, which writes them, and the chapter, which rebuilds
them live and compares)."""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

__all__ = ["FLOORS", "READINGS_NAME", "STORED_COLUMNS", "TABLE_NAME", "readings_frame", "stored_cells"]

TABLE_NAME = "v4_table_8_1"
READINGS_NAME = "v4_slant_readings"

#: Deviation floors of the stored tables: name -> ``sigma_floor`` of :class:`CurvednessClassifier`
#: (the chapter's 0.05, and "no floor", where only a zero deviation is replaced by 1e-9).
FLOORS = {"floor 0.05": 0.05, "no floor": 1e-9}

#: The columns of :func:`~recoglib.v4.experiment.rebuild_table_8_1` that are stored.
STORED_COLUMNS = [
    "object",
    "label",
    "set",
    "shape",
    "in_thesis_table",
    "slant_deg",
    "B",
    "C",
    "S",
    "answer",
    "outcome",
    "curvedness",
]


def stored_cells(table: pd.DataFrame) -> pd.DataFrame:
    """The stored columns of a rebuilt Table 8.1 (:data:`STORED_COLUMNS`), in the stored order."""
    return table[STORED_COLUMNS].sort_values(["object", "slant_deg"], kind="stable").reset_index(drop=True)


def readings_frame(tables: Mapping[str, Mapping[str, pd.DataFrame]]) -> pd.DataFrame:
    """The rebuilt tables ``{floor name: {reading name: table}}`` as one frame, in the format of
    ``v4_slant_readings``: columns ``reading``, ``floor`` and :data:`STORED_COLUMNS`."""
    parts = [
        stored_cells(table).assign(reading=reading, floor=floor)
        for floor, by_reading in tables.items()
        for reading, table in by_reading.items()
    ]
    return pd.concat(parts, ignore_index=True)[["reading", "floor", *STORED_COLUMNS]]
