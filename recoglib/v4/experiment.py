"""The experiment of thesis section 8.5.2 end to end: views, measures, training, Table 8.1, exploration.

The chapter calls these functions; each is a short composition of the V4 modules:

* :func:`measure` -- one image to its silhouette's curvedness index and chain-code feature
  vector (or the reason it has none);
* :func:`measure_views` -- every view of a kind for a list of objects (``"train"``: the 19
  training viewpoints of the training objects; ``"slants"``: the Table 8.1 slants;
  ``"sweep"``: elevations 0-90 deg in 10 deg steps at the test azimuth, for the non-spheres), as
  a table with one row per view and the matching feature matrix;
* :func:`measure_viewpoints` -- the same for any viewpoints per object;
* :func:`rebuild_table_8_1` -- the scored slant views in the thesis's long format;
* :func:`thesis_outcomes` -- the thesis's own printed percentages scored by the same rules;
* :func:`explore_unclassified` -- the exploratory-movement loop from every unclassified view.

The chain code's scores are those of every chapter: :func:`recoglib.evaluation.confidence_scores`
and :func:`recoglib.evaluation.score_summary`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from recoglib.failures import Failure
from recoglib.progress import progress
from recoglib.v4.catalogue import V4Object
from recoglib.v4.chain_code import chain_code, chain_code_features
from recoglib.v4.classifier import CLASSES, decide
from recoglib.v4.curvedness import curvedness_index
from recoglib.v4.evaluation import LETTERS, OUTCOMES, outcome, outcome_from_percentages, score_views, thesis_mark
from recoglib.v4.explore import ExplorationPolicy, Viewpoint, explore_viewpoints
from recoglib.v4.segmentation import ContourTooSmallError, SegmentationError, segment
from recoglib.v4.views import TEST_AZIMUTH_DEG, V4ViewSource, slant_viewpoints, training_viewpoints

__all__ = [
    "N_FEATURE_SAMPLES",
    "SWEEP_ELEVATIONS_DEG",
    "Measurement",
    "count_comparison",
    "explore_unclassified",
    "measure",
    "measure_viewpoints",
    "measure_views",
    "rebuild_table_8_1",
    "view_kind_viewpoints",
    "thesis_outcomes",
]

#: Elevations of the slant sweep (deg).
SWEEP_ELEVATIONS_DEG = tuple(float(e) for e in range(0, 91, 10))
#: Resampled length of the chain-code feature vector (2 numbers per sample).
N_FEATURE_SAMPLES = 64


@dataclass(frozen=True)
class Measurement:
    """What V4 gets from one image: the curvedness index and chain-code features, or the
    ``failure`` (a code of :data:`recoglib.v4.segmentation.V4_SEGMENTATION_FAILURES`) that left none."""

    curvedness: float
    features: np.ndarray
    contour: np.ndarray | None
    failure: Failure | None = None

    @property
    def error(self) -> str:
        """``"<code>: <message>"`` of the failure, ``""`` for a measured view."""
        return "" if self.failure is None else str(self.failure)


def measure(rgb: np.ndarray) -> Measurement:
    """Silhouette, curvedness index and chain-code features of one image; NaNs and the failure
    when the image gives no usable silhouette (:class:`~recoglib.v4.segmentation.SegmentationError`),
    or an outline with fewer chain-code steps than the ``N_FEATURE_SAMPLES`` of the feature vector
    (``contour_too_small``). Wrong input (not an image) raises ``ValueError``."""
    try:
        sil = segment(rgb)
        code = chain_code(sil.contour)
        if len(code) < N_FEATURE_SAMPLES:
            raise ContourTooSmallError(
                f"the contour has {len(code)} chain-code steps, fewer than the {N_FEATURE_SAMPLES} samples of "
                "its feature vector",
                steps=len(code),
            )
    except SegmentationError as err:
        return Measurement(np.nan, np.full(2 * N_FEATURE_SAMPLES, np.nan), None, err.failure)
    c = curvedness_index(sil.contour)
    f = chain_code_features(code, N_FEATURE_SAMPLES)
    return Measurement(float(c), f, sil.contour)


def view_kind_viewpoints(obj: V4Object, kind: str) -> list[Viewpoint]:
    """The viewpoints of ``obj`` for a kind of :func:`measure_views` (``"train"``: the training
    viewpoints of a training object, none for a test object; ``"slants"``; ``"sweep"``: none for a
    sphere)."""
    if kind == "train":
        return training_viewpoints() if obj.set == "train" else []
    if kind == "slants":
        return slant_viewpoints(obj)
    if kind == "sweep":
        return [] if obj.shape_class == "sphere" else [Viewpoint(TEST_AZIMUTH_DEG, e) for e in SWEEP_ELEVATIONS_DEG]
    raise ValueError(f"kind must be 'train', 'slants' or 'sweep', got {kind!r}")


def measure_views(source: V4ViewSource, objects: Sequence[V4Object], kind: str) -> tuple[pd.DataFrame, np.ndarray]:
    """Render (or load) and measure every view of ``kind`` of ``objects``.

    Returns a table with one row per view -- ``number``, ``label``, ``set``, ``shape_class``,
    ``in_thesis_table``, ``azimuth_deg``, ``slant_deg`` (the elevation), ``source``,
    ``curvedness``, ``failure`` (the reason code of a view without a usable contour, ``""`` for a
    measured view) -- and the ``(n_views, 128)`` chain-code feature matrix (NaN rows where the view
    gave no contour). Shows a progress bar per object when run interactively
    (:func:`recoglib.progress.progress`; silenced by ``TQDM_DISABLE=1``, as the harness sets it).
    """
    for obj in objects:
        view_kind_viewpoints(obj, kind)  # a wrong kind fails before anything is rendered
    return measure_viewpoints(source, objects, lambda obj: view_kind_viewpoints(obj, kind), desc=f"{kind} views")


def measure_viewpoints(
    source: V4ViewSource,
    objects: Sequence[V4Object],
    viewpoints_of: Callable[[V4Object], Sequence[Viewpoint]],
    desc: str = "views",
    only: set | None = None,
) -> tuple[pd.DataFrame, np.ndarray]:
    """Render (or load) and measure the views ``viewpoints_of(obj)`` of each object.

    The table and the feature matrix are those of :func:`measure_views`; ``slant_deg`` is the
    camera elevation of the view. ``only``, a set of ``(number, azimuth_deg, elevation_deg)``,
    keeps those views alone (None: every view).
    """
    rows, feats = [], []
    for obj in progress(objects, desc=desc, unit="object"):
        vps = [
            vp for vp in viewpoints_of(obj) if only is None or (obj.number, vp.azimuth_deg, vp.elevation_deg) in only
        ]
        for view in source.views(obj, vps):
            m = measure(view.rgb)
            rows.append(
                {
                    "number": obj.number,
                    "label": obj.label,
                    "set": obj.set,
                    "shape_class": obj.shape_class,
                    "in_thesis_table": obj.in_thesis_table,
                    "azimuth_deg": view.viewpoint.azimuth_deg,
                    "slant_deg": view.viewpoint.elevation_deg,
                    "source": view.source,
                    "curvedness": m.curvedness,
                    "failure": "" if m.failure is None else m.failure.code,
                }
            )
            feats.append(m.features)
    df = pd.DataFrame(rows)
    return df, (np.array(feats) if feats else np.zeros((0, 2 * N_FEATURE_SAMPLES)))


def rebuild_table_8_1(slant_views: pd.DataFrame, classifier) -> pd.DataFrame:
    """Scored slant views (percentages, answer, outcome, mark) with the thesis's class letters.

    Columns: ``object`` (number), ``label``, ``set``, ``shape`` (B/C/S), ``slant_deg``, ``B``,
    ``C``, ``S`` (percent), ``answer``, ``outcome``, ``mark``, ``in_thesis_table``, ``source``.
    """
    scored = score_views(slant_views, classifier)
    out = scored.rename(columns={"number": "object"})
    out["shape"] = out["shape_class"].map(LETTERS)
    cols = [
        "object",
        "label",
        "set",
        "shape",
        "slant_deg",
        "B",
        "C",
        "S",
        "answer",
        "outcome",
        "mark",
        "in_thesis_table",
        "source",
        "curvedness",
    ]
    return out[cols].sort_values(["object", "slant_deg"], kind="stable").reset_index(drop=True)


def thesis_outcomes(thesis: pd.DataFrame) -> pd.DataFrame:
    """The thesis's Table 8.1 (``recoglib.paper.table("thesis_table_8_1")``) with outcomes by our rules.

    Adds ``answer`` and ``outcome`` (from the printed B, C, S and the thesis's object classes),
    ``mark_by_rule`` (what the rules would print) next to the thesis's own ``mark``, and a
    ``label`` such as ``"5 C"`` (number and class letter) for tables and plots.
    """
    need = {"object", "set", "shape_class", "slant_deg", "B", "C", "S", "mark"}
    if not need <= set(thesis.columns):
        raise ValueError(f"the thesis table needs columns {sorted(need)}, got {list(thesis.columns)}")
    out = thesis.copy()
    p = out[["B", "C", "S"]].to_numpy(dtype=float)
    out["answer"] = decide(p / p.sum(axis=1, keepdims=True), CLASSES)
    out["outcome"] = [outcome_from_percentages(r.shape_class, r.B, r.C, r.S) for r in out.itertuples()]
    out["mark_by_rule"] = [thesis_mark(o) for o in out["outcome"]]
    out["label"] = [f"{o} {k}" for o, k in zip(out["object"], out["shape_class"])]
    return out


def count_comparison(ours: pd.DataFrame, thesis: pd.DataFrame) -> pd.DataFrame:
    """Outcome counts per set, thesis beside ours, over the objects of Table 8.1 only.

    ``ours`` from :func:`rebuild_table_8_1`, ``thesis`` from :func:`thesis_outcomes`.
    """
    mine = ours[ours["in_thesis_table"]]
    cols = {}
    for s in ("train", "test"):
        for who, df in (("thesis", thesis), ("ours", mine)):
            cols[f"{s} ({who})"] = df[df["set"] == s]["outcome"].value_counts().reindex(list(OUTCOMES), fill_value=0)
    out = pd.DataFrame(cols)
    out.loc["total"] = out.sum()
    return out


def explore_unclassified(
    source: V4ViewSource,
    objects: Sequence[V4Object],
    scored: pd.DataFrame,
    classifier,
    policy: ExplorationPolicy | None = None,
) -> pd.DataFrame:
    """Run the exploratory-movement loop from every ``"unclassified"`` view of ``scored``.

    ``scored`` has ``number`` (or ``object``), ``azimuth_deg``, ``slant_deg`` and ``answer``
    (as from :func:`recoglib.v4.evaluation.score_views`). Returns one row per explored view:
    where it started, the moves made, the viewpoints visited, whether any needed the free
    camera, the final answer and its outcome.
    """
    policy = ExplorationPolicy() if policy is None else policy
    by_number = {o.number: o for o in objects}
    key = "number" if "number" in scored.columns else "object"
    rows = []
    for r in scored[scored["answer"] == "unclassified"].itertuples():
        obj = by_number[int(getattr(r, key))]
        res = explore_viewpoints(source.observer(obj), classifier, Viewpoint(r.azimuth_deg, r.slant_deg), policy)
        last = res.steps[-1]
        final = res.answer
        p = last.proba if last.proba is not None else np.full(3, 1 / 3)
        order = [list(classifier.classes_).index(k) for k in CLASSES]
        rows.append(
            {
                "number": obj.number,
                "label": obj.label,
                "shape_class": obj.shape_class,
                "start_slant_deg": r.slant_deg,
                "moves": res.n_moves,
                "path": " -> ".join(
                    f"({s.viewpoint.azimuth_deg:.0f}, {s.viewpoint.elevation_deg:.0f})" for s in res.steps
                ),
                "free_camera": any(s.source == "free camera" for s in res.steps),
                "answer": final,
                "outcome": outcome(obj.shape_class, final, np.asarray(p)[order]),
            }
        )
    return pd.DataFrame(
        rows,
        columns=[
            "number",
            "label",
            "shape_class",
            "start_slant_deg",
            "moves",
            "path",
            "free_camera",
            "answer",
            "outcome",
        ],
    )
