"""The questions of the Table 8.1 protocol that the thesis leaves open, answered by running them (section 8.5.2).

**What "slant" means.** Table 8.1 gives percentages "for different slants" (0, 30, 60 and 90 deg)
without defining the word. The text speaks of cylinders "seen from a 0 deg angle", whose contour
carries little if any curvature, and of "extreme viewing angles" at which a cylinder's
silhouette is a rectangle or a circle: so the slant is a viewing angle, a rectangle at one end
and a circle at the other. A :class:`SlantReading` turns each printed slant into a camera
elevation over the table (the camera looks at the object's centre from azimuth
``azimuth_deg``); :data:`SLANT_READINGS` holds the readings the chapter runs:

* ``"elevation"`` -- slant = camera elevation: 0 deg an exact side view, 90 deg an exact top
  view (the chapter's reading, :data:`recoglib.v4.views.TEST_SLANTS_DEG`);
* ``"5 deg inside"`` and ``"10 deg inside"`` -- the same, but a "0 deg" view taken from slightly
  above the table and a "90 deg" view a few degrees off the vertical, as an eye-in-hand camera
  positioned by hand might be;
* ``"from the vertical"`` -- slant as the angle between the line of sight and the table's
  normal (the usual meaning of a surface's slant): 0 deg a top view, 90 deg a side view. At
  0 deg a cylinder is then a circle, whose contour is curved all round, which the thesis's
  remark on its 0 deg views rules out; it is run to show what that reading would give.

Spheres have one view in Table 8.1, at slant 0; every reading takes it at its own elevation
for slant 0.

**The deviation floor.** :class:`~recoglib.v4.classifier.CurvednessClassifier` raises every
class's deviation to at least ``sigma_floor``; :func:`deviation_table` shows the deviations
with and without it for every class.

**How many cells end as the thesis's.** :func:`cell_agreement` sets the outcome of each of the
66 cells of Table 8.1 beside the thesis's (scored by the same rules,
:func:`recoglib.v4.experiment.thesis_outcomes`), marking the six cells rebuilt from a garbled
transcription; :func:`agreement_summary` counts the agreements of several rebuilt tables.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from recoglib.evaluation import outcome_counts
from recoglib.v4.catalogue import V4Object
from recoglib.v4.evaluation import OUTCOMES
from recoglib.v4.experiment import measure_viewpoints, rebuild_table_8_1
from recoglib.v4.explore import Viewpoint
from recoglib.v4.views import TEST_AZIMUTH_DEG, TEST_SLANTS_DEG, V4ViewSource

__all__ = [
    "SLANT_READINGS",
    "SlantReading",
    "agreement_summary",
    "cell_agreement",
    "deviation_table",
    "measure_reading",
    "outcomes_by_class",
    "rebuild_all",
]


@dataclass(frozen=True)
class SlantReading:
    """One reading of Table 8.1's "slant" as camera viewpoints (module docstring).

    Fields:

    * ``name`` -- a short name for tables and plots;
    * ``elevations_deg`` -- the camera elevation over the table (deg, 0-90) used for each printed
      slant in :data:`~recoglib.v4.views.TEST_SLANTS_DEG` (0, 30, 60, 90), in that order;
    * ``meaning`` -- what the reading takes the word to mean, in one line;
    * ``azimuth_deg`` -- the azimuth of every test view (deg; the chapter's 30 deg by default).
    """

    name: str
    elevations_deg: tuple[float, ...]
    meaning: str
    azimuth_deg: float = TEST_AZIMUTH_DEG

    def __post_init__(self):
        e = np.asarray(self.elevations_deg, dtype=float)
        if e.shape != (len(TEST_SLANTS_DEG),):
            raise ValueError(
                f"elevations_deg needs one elevation per slant {TEST_SLANTS_DEG}, got {list(self.elevations_deg)}"
            )
        if not np.all(np.isfinite(e)) or e.min() < 0 or e.max() > 90:
            raise ValueError(f"elevations must lie in [0, 90] degrees, got {[float(v) for v in e]}")
        if len(set(e.tolist())) != e.size:
            raise ValueError(f"each slant needs its own elevation, got {[float(v) for v in e]}")
        if not np.isfinite(self.azimuth_deg):
            raise ValueError(f"azimuth_deg must be finite, got {float(self.azimuth_deg)}")

    def elevation(self, slant_deg: float) -> float:
        """Camera elevation (deg) of the printed slant ``slant_deg``."""
        slants = [float(s) for s in TEST_SLANTS_DEG]
        if float(slant_deg) not in slants:
            raise ValueError(f"slant must be one of {slants}, got {float(slant_deg)}")
        return float(self.elevations_deg[slants.index(float(slant_deg))])

    def slant(self, elevation_deg: float) -> float:
        """The printed slant whose view this reading takes at ``elevation_deg``."""
        elevations = [float(e) for e in self.elevations_deg]
        if float(elevation_deg) not in elevations:
            raise ValueError(f"this reading takes views at elevations {elevations}, got {float(elevation_deg)}")
        return float(TEST_SLANTS_DEG[elevations.index(float(elevation_deg))])

    def viewpoints(self, obj: V4Object) -> list[Viewpoint]:
        """The test viewpoints of ``obj``: one per slant, or the slant-0 view alone for a sphere."""
        slants = TEST_SLANTS_DEG[:1] if obj.shape_class == "sphere" else TEST_SLANTS_DEG
        return [Viewpoint(self.azimuth_deg, self.elevation(s)) for s in slants]


#: The readings of "slant" the chapter runs (module docstring), by name.
SLANT_READINGS = {
    r.name: r
    for r in (
        SlantReading("elevation", (0.0, 30.0, 60.0, 90.0), "camera elevation; exact side and top views"),
        SlantReading("5 deg inside", (5.0, 30.0, 60.0, 85.0), "camera elevation; extremes 5 deg inside 0 and 90"),
        SlantReading("10 deg inside", (10.0, 30.0, 60.0, 80.0), "camera elevation; extremes 10 deg inside 0 and 90"),
        SlantReading("from the vertical", (90.0, 60.0, 30.0, 0.0), "line of sight's angle from the table normal"),
    )
}


def measure_reading(
    source: V4ViewSource, objects: Sequence[V4Object], reading: SlantReading, only: set | None = None
) -> pd.DataFrame:
    """Measure the test views of ``objects`` under ``reading``, in the format of Table 8.1's slant views.

    The table is that of :func:`recoglib.v4.experiment.measure_views` with ``slant_deg`` the
    printed slant and ``elevation_deg`` the camera elevation actually used, so that
    :func:`recoglib.v4.experiment.rebuild_table_8_1` rebuilds the table from it. ``only`` keeps
    some views alone (:func:`~recoglib.v4.experiment.measure_viewpoints`).
    """
    if not isinstance(reading, SlantReading):
        raise TypeError(f"reading must be a SlantReading, got {reading!r}")
    df, _ = measure_viewpoints(source, objects, reading.viewpoints, desc=f"slant read as {reading.name}", only=only)
    df["elevation_deg"] = df["slant_deg"]
    df["slant_deg"] = [reading.slant(e) for e in df["elevation_deg"]]
    return df


def cell_agreement(ours: pd.DataFrame, thesis: pd.DataFrame) -> pd.DataFrame:
    """The outcome of every cell of Table 8.1, the thesis's beside ours.

    ``ours`` from :func:`~recoglib.v4.experiment.rebuild_table_8_1`, ``thesis`` from
    :func:`~recoglib.v4.experiment.thesis_outcomes`. Returns one row per thesis cell (object,
    slant) with ``outcome_thesis``, ``outcome_ours``, ``same`` and ``rebuilt`` (the thesis's
    cell was rebuilt from a garbled transcription, the ``reconstructed`` column of the paper
    table). Every thesis cell must have a view of ours.
    """
    need_ours = {"object", "slant_deg", "outcome", "in_thesis_table"}
    need_thesis = {"object", "slant_deg", "outcome", "reconstructed"}
    if not need_ours <= set(ours.columns) or not need_thesis <= set(thesis.columns):
        raise ValueError(
            f"ours needs columns {sorted(need_ours)} and thesis {sorted(need_thesis)}, "
            f"got {list(ours.columns)} and {list(thesis.columns)}"
        )
    mine = ours[ours["in_thesis_table"]][["object", "slant_deg", "outcome"]]
    theirs = thesis[["object", "slant_deg", "outcome", "reconstructed"]]
    cells = theirs.merge(mine, on=["object", "slant_deg"], how="left", suffixes=("_thesis", "_ours"))
    missing = cells[cells["outcome_ours"].isna()]
    if len(missing):
        raise ValueError(f"no view of ours for thesis cells {missing[['object', 'slant_deg']].values.tolist()}")
    cells["same"] = cells["outcome_thesis"] == cells["outcome_ours"]
    cells["rebuilt"] = cells.pop("reconstructed").astype(bool)
    return cells


def agreement_summary(tables: Mapping[str, pd.DataFrame], thesis: pd.DataFrame) -> pd.DataFrame:
    """For each rebuilt table: how many of the thesis's cells end the same, overall and per slant.

    Columns: ``cells as the thesis's`` (of all thesis cells), one ``same at S°`` count per slant,
    and the counts of our outcomes over those cells (:data:`~recoglib.v4.evaluation.OUTCOMES`).
    """
    rows = {}
    for name, table in tables.items():
        cells = cell_agreement(table, thesis)
        mine = table[table["in_thesis_table"]]
        row = {"cells as the thesis's": int(cells["same"].sum())}
        for s in TEST_SLANTS_DEG:
            row[f"same at {s:.0f}°"] = int(cells[cells["slant_deg"] == s]["same"].sum())
        for o in OUTCOMES:
            row[o] = int((mine["outcome"] == o).sum())
        rows[name] = row
    return pd.DataFrame.from_dict(rows, orient="index")


def deviation_table(train: pd.DataFrame, classifiers: Mapping[str, object]) -> pd.DataFrame:
    """Per class: training views, mean and sample deviation of the index, and the deviation each classifier uses.

    ``train`` has ``shape_class`` and ``curvedness`` (the training views); ``classifiers`` maps a
    name to a fitted :class:`~recoglib.v4.classifier.CurvednessClassifier`.
    """
    if not {"shape_class", "curvedness"} <= set(train.columns):
        raise ValueError(f"train needs columns 'shape_class' and 'curvedness', got {list(train.columns)}")
    g = train.groupby("shape_class")["curvedness"]
    out = pd.DataFrame({"views": g.size(), "mean": g.mean(), "deviation of the views": g.std(ddof=1)})
    for name, clf in classifiers.items():
        out[f"sigma used, {name}"] = pd.Series(np.asarray(clf.sigma_, dtype=float), index=list(clf.classes_))
    out.index.name = "class"
    return out


def outcomes_by_class(tables: Mapping[str, pd.DataFrame], objects: str = "thesis") -> pd.DataFrame:
    """Outcome counts per true class for each rebuilt table, side by side (rows: name and class).

    ``objects="thesis"`` counts only the objects of Table 8.1, ``"all"`` every object.
    """
    if objects not in ("thesis", "all"):
        raise ValueError(f"objects must be 'thesis' or 'all', got {objects!r}")
    parts = {}
    for name, table in tables.items():
        t = table[table["in_thesis_table"]] if objects == "thesis" else table
        parts[name] = outcome_counts(t, "shape", OUTCOMES).drop(columns="total")
    return pd.concat(parts, names=["classifier", "class"])


def rebuild_all(views: Mapping[str, pd.DataFrame], classifier) -> dict[str, pd.DataFrame]:
    """:func:`~recoglib.v4.experiment.rebuild_table_8_1` for each measured set of slant views."""
    return {name: rebuild_table_8_1(v, classifier) for name, v in views.items()}
