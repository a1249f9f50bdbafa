"""Chapter 2's stored tables: their names, their columns and the frames they are written from
(shared by :mod:`recoglib.v4.reproduce`, which writes them, and the chapter, which rebuilds
them live and compares).

**The measured views** (``v4_views``): every view the chapter measures -- the kinds of
:func:`~recoglib.v4.experiment.measure_views` (``"train"``, ``"slants"``, ``"sweep"``) and the
test views of every reading of "slant" (:data:`~recoglib.v4.protocol.SLANT_READINGS`, kind =
the reading's name) -- one row per kind and view, with the view's table row, its chain-code
feature vector (columns :data:`CHAIN_CODE_COLUMNS`, exact floats as text; NaN for a reading's view,
whose features no table reads) and, for the training and slant views, the grey margins of its
silhouette (:func:`~recoglib.v4.segmentation.grey_margins`). Rendering those 402 distinct views
costs minutes of CPU from an empty cache, so the chapter reads the rows
(:func:`load_views`, :func:`views_of`) and re-measures a seeded subset live (:func:`remeasure`), which must equal
the stored rows (:func:`recoglib.results.assert_matches_stored`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

import recoglib
from recoglib.results import load_results
from recoglib.v4.catalogue import V4Object
from recoglib.v4.experiment import N_FEATURE_SAMPLES, measure_viewpoints, view_kind_viewpoints
from recoglib.v4.explore import Viewpoint
from recoglib.v4.protocol import SLANT_READINGS, measure_reading
from recoglib.v4.segmentation import grey_margins, segment
from recoglib.v4.views import V4ViewSource
from recoglib.validation import count

__all__ = [
    "CHAIN_CODE_COLUMNS",
    "FLOORS",
    "MARGIN_COLUMNS",
    "MARGIN_KINDS",
    "READINGS_NAME",
    "STORED_COLUMNS",
    "TABLE_NAME",
    "VIEWS_NAME",
    "VIEW_KEYS",
    "VIEW_KINDS",
    "load_views",
    "measure_view_rows",
    "readings_frame",
    "remeasure",
    "stored_cells",
    "views_of",
]

TABLE_NAME = "v4_table_8_1"
READINGS_NAME = "v4_slant_readings"
VIEWS_NAME = "v4_views"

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

#: The kinds of stored views: those of :func:`~recoglib.v4.experiment.measure_views`, then the readings.
VIEW_KINDS = ("train", "slants", "sweep", *SLANT_READINGS)
#: The kinds whose rows hold the grey margins (the chapter's segmentation check reads those).
MARGIN_KINDS = ("train", "slants")
#: What identifies a stored view: its kind, the object and the camera's azimuth and elevation.
VIEW_KEYS = ["kind", "number", "azimuth_deg", "elevation_deg"]
#: The chain-code feature vector's columns.
CHAIN_CODE_COLUMNS = [f"f{i:03d}" for i in range(2 * N_FEATURE_SAMPLES)]
#: The grey margins' columns (background maximum, object's low percentile), NaN outside MARGIN_KINDS.
MARGIN_COLUMNS = ["background_max", "object_low"]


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


def _check_kind(kind: str) -> str:
    if kind not in VIEW_KINDS:
        raise ValueError(f"kind must be one of {list(VIEW_KINDS)}, got {kind!r}")
    return kind


def measure_view_rows(
    source: V4ViewSource, objects: Sequence[V4Object], kind: str, only: set | None = None
) -> pd.DataFrame:
    """The stored rows of the views of ``kind`` (module docstring), measured live.

    ``kind`` is one of :data:`VIEW_KINDS`; ``only``, a set of ``(number, azimuth_deg,
    elevation_deg)``, keeps those views alone (None: every view of the kind; ``ValueError`` when
    it keeps none). The table is
    :func:`~recoglib.v4.experiment.measure_views`'s (for a reading
    :func:`~recoglib.v4.protocol.measure_reading`'s, ``slant_deg`` the printed slant) with the
    columns ``kind``, ``elevation_deg``, :data:`CHAIN_CODE_COLUMNS` (NaN for a reading) and
    :data:`MARGIN_COLUMNS` (NaN outside :data:`MARGIN_KINDS`).
    """
    reading = SLANT_READINGS.get(_check_kind(kind))
    if only is not None:
        views = {
            (o.number, vp.azimuth_deg, vp.elevation_deg)
            for o in objects
            for vp in (reading.viewpoints(o) if reading is not None else view_kind_viewpoints(o, kind))
        }
        if not views & set(only):
            raise ValueError(f"no view of kind {kind!r} of these objects is in only={only!r}")
    if reading is not None:
        table = measure_reading(source, objects, reading, only)
        features = np.full((len(table), len(CHAIN_CODE_COLUMNS)), np.nan)  # no table reads a reading's features
    else:
        table, features = measure_viewpoints(
            source, objects, lambda obj: view_kind_viewpoints(obj, kind), desc=f"{kind} views", only=only
        )
        table["elevation_deg"] = table["slant_deg"]
    margins = np.full((len(table), 2), np.nan)
    if kind in MARGIN_KINDS:
        by = {o.number: o for o in objects}
        for i, (n, a, e) in enumerate(table[["number", "azimuth_deg", "elevation_deg"]].to_numpy()):
            rgb = source.view(by[int(n)], Viewpoint(a, e)).rgb  # from the cache: just measured
            margins[i] = grey_margins(rgb, segment(rgb).mask)
    return pd.concat(
        [
            table.assign(kind=kind),
            pd.DataFrame(features, columns=CHAIN_CODE_COLUMNS),
            pd.DataFrame(margins, columns=MARGIN_COLUMNS),
        ],
        axis=1,
    )


def load_views() -> pd.DataFrame:
    """The stored views (:func:`recoglib.results.load_results` of :data:`VIEWS_NAME`), the
    ``failure`` of a measured view ``""`` as :func:`measure_view_rows` gives it."""
    return load_results(VIEWS_NAME).copy()  # one block per dtype (the CSV reader gives one per column)


def views_of(stored: pd.DataFrame, kind: str) -> tuple[pd.DataFrame, np.ndarray, np.ndarray]:
    """The stored views of ``kind``, in their measured order: the table of
    :func:`~recoglib.v4.experiment.measure_views` (for a reading that of
    :func:`~recoglib.v4.protocol.measure_reading`), the ``(n, 128)`` feature matrix and the
    ``(n, 2)`` grey margins (NaN outside :data:`MARGIN_KINDS`; the features are NaN for a reading)."""
    rows = stored[stored["kind"] == _check_kind(kind)].reset_index(drop=True)
    if not len(rows):
        raise ValueError(f"the stored views hold no view of kind {kind!r}: re-run `python -m recoglib.v4.reproduce`")
    extra = {"kind", *CHAIN_CODE_COLUMNS, *MARGIN_COLUMNS}
    if kind not in SLANT_READINGS:
        extra.add("elevation_deg")
    table = rows[[c for c in rows.columns if c not in extra]].copy()
    return table, rows[CHAIN_CODE_COLUMNS].to_numpy(dtype=float), rows[MARGIN_COLUMNS].to_numpy(dtype=float)


def remeasure(
    source: V4ViewSource, objects: Sequence[V4Object], stored: pd.DataFrame, n: int = 12, seed: int = 0
) -> pd.DataFrame:
    """``n`` stored views drawn with ``seed`` (without replacement), measured live by
    :func:`measure_view_rows`: compare them with ``stored`` on :data:`VIEW_KEYS`."""
    n = count("n", n, minimum=1, maximum=len(stored), what="views")
    picked = stored.iloc[np.sort(recoglib.rng(seed).choice(len(stored), n, replace=False))]
    parts = []
    for kind in dict.fromkeys(picked["kind"]):
        keys = picked[picked["kind"] == kind][["number", "azimuth_deg", "elevation_deg"]].to_numpy()
        only = {(int(k), float(a), float(e)) for k, a, e in keys}
        parts.append(measure_view_rows(source, objects, kind, only))
    return pd.concat(parts, ignore_index=True)
