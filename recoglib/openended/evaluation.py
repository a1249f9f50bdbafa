"""Off-line evaluation: leave-one-out as Algorithm 1 counts it, and the 96-run sweep of Table 1
(Kasaei et al. 2015, section 6.1).

**Algorithm 1.** Every object candidate O of the database is taken out in turn, predicted with
the rest as memory, and put back; TP, FP and FN are counted from its true category and the
prediction as :func:`recoglib.evaluation.open_set_counts` counts them, and precision, recall and F1
follow (:func:`recoglib.evaluation.reject_scores`). Views labelled unknown are candidates
to predict but are never taught: the memory holds only categorised views.

**Vectorised leave-one-out** (:func:`leave_one_out_predictions`). From the matrix of view
distances D between all views (eq. 3, one blocked computation), leaving view i out needs no new
distance: its OCD to a category is the minimum of row i over that category's other views, and the
ICD of its own category without it is (S - row_i - column_i) / ((m - 1)(m - 2)) with S the sum of
the category's off-diagonal distances and m its size. The single-instance rule is that of
:mod:`recoglib.openended.distances`, eq. 7 :func:`recoglib.evaluation.threshold_rule`; a test
checks the result against a recogniser taught all views but one. Since eq. 7 compares one number
per view with CT, the scores at every CT of a descriptor setting follow from one leave-one-out
pass (:func:`recoglib.evaluation.threshold_sweep`).

**The sweep** (:func:`descriptor_sweep`). 4 voxel sizes x 2 image widths x 4 support lengths x 3
classification thresholds = 96 runs. Spin images and D depend only on (VS, IW, SL), so the 32
descriptor settings are computed once each, in parallel through joblib, and the three thresholds
are applied to the same D. :func:`table_1` averages F1 over the runs sharing a parameter value.

**Unseen objects** (:func:`holdout_scores`): the test views' objects are in no memory; each
memory is taught once per CT and scored on them (:func:`holdout_predictions`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Sequence

import numpy as np
import pandas as pd

from recoglib.cache import cached, save_npz
from recoglib.evaluation import UNKNOWN, reject_scores, threshold_rule, threshold_sweep
from recoglib.openended.distances import view_distance_matrix
from recoglib.openended.recogniser import OpenEndedRecogniser
from recoglib.openended.spin_image import SpinImageParams, describe_view
from recoglib.paths import cache_dir
from recoglib.results import load_manifest, load_results, run_parallel

__all__ = [
    "SWEEP_GRID",
    "best_run",
    "default_by_averages",
    "describe_views",
    "evaluate_setting",
    "SWEEP_NAME",
    "holdout_predictions",
    "holdout_scores",
    "leave_one_out_nearest",
    "leave_one_out_predictions",
    "load_sweep",
    "descriptor_sweep",
    "table_1",
    "teach_memory",
]

SWEEP_GRID = {
    "VS": (0.02, 0.04, 0.06, 0.08),
    "IW": (4, 8),
    "SL": (0.025, 0.05, 0.075, 0.1),
    "CT": (0.5, 0.75, 1.0),
}
"""The parameter values of the paper's 96 runs (Table 1)."""

SWEEP_NAME = "openended_sweep"
"""Name of the stored sweep in ``data/results`` (written by ``python -m recoglib.openended.reproduce``)."""


def load_sweep() -> tuple[pd.DataFrame, dict]:
    """The stored sweep and its manifest (``FileNotFoundError`` saying to run ``make reproduce`` if missing)."""
    return load_results(SWEEP_NAME), load_manifest(SWEEP_NAME)


def describe_views(views, params: SpinImageParams, cache_key: str | None = None) -> list[np.ndarray]:
    """Spin images of every view (``ObjectView``s: ``points`` and ``viewpoint``); cached on disk
    under ``cache_dir("openended", "descriptors")`` when ``cache_key`` names the view set."""
    if cache_key is None:
        return [describe_view(v.points, params, v.viewpoint).images for v in views]
    h = hashlib.sha1(json.dumps([cache_key, repr(params), 1]).encode()).hexdigest()[:16]

    def build(tmp) -> None:
        out = [describe_view(v.points, params, v.viewpoint).images for v in views]
        offsets = np.concatenate([[0], np.cumsum([len(a) for a in out])])
        save_npz(tmp, {"images": np.concatenate(out), "offsets": offsets}, compress=False)

    def load(path) -> list[np.ndarray]:
        with np.load(path, allow_pickle=False) as z:
            return np.split(z["images"], z["offsets"][1:-1])

    return cached(cache_dir("openended", "descriptors") / f"{h}.npz", {"descriptors": h}, build, load=load)


def leave_one_out_predictions(D, labels, threshold: float) -> np.ndarray:
    """Prediction (eq. 7, :func:`recoglib.evaluation.threshold_rule`) for each view with all the
    other categorised views as memory (module docstring)."""
    names, best_nd = leave_one_out_nearest(D, labels)
    return threshold_rule(names, best_nd, threshold)


def leave_one_out_nearest(D, labels) -> tuple[np.ndarray, np.ndarray]:
    """For each view, with all the other categorised views as memory: the category of smallest
    normalised distance (eq. 6) and that distance; NaN where no category has an ICD (the view
    then goes to the category of smallest OCD and is never unknown). Eq. 7 at any CT follows:
    the category where the distance is at most CT, unknown elsewhere."""
    D = np.asarray(D, dtype=float)
    labels = np.asarray(labels, dtype=object)
    n = len(labels)
    if D.shape != (n, n):
        raise ValueError(f"D must be {n} x {n} for {n} labels, got {D.shape}")
    cats = list(dict.fromkeys(lab for lab in labels if lab != UNKNOWN))
    if not cats:
        raise ValueError("no categorised view: nothing to learn")
    Dm = D.copy()
    np.fill_diagonal(Dm, np.inf)
    ocd = np.full((n, len(cats)), np.inf)
    icd = np.full((n, len(cats)), np.nan)
    for k, c in enumerate(cats):
        m = labels == c
        size = int(m.sum())
        ocd[:, k] = Dm[:, m].min(axis=1)
        block = D[np.ix_(m, m)]
        S = block.sum() - np.trace(block)
        if size >= 2:
            icd[~m, k] = S / (size * (size - 1))
        if size >= 3:
            icd[m, k] = (S - (block.sum(axis=1) - np.diag(block)) - (block.sum(axis=0) - np.diag(block))) / (
                (size - 1) * (size - 2)
            )
    # a category whose only view is the one left out is not in memory for that view
    onehot = labels[:, None] == np.array(cats, dtype=object)[None, :]
    alone = onehot & (onehot.sum(axis=0) == 1)[None, :]
    ocd[alone] = np.inf
    known = np.isfinite(icd)
    row_mean = np.divide(
        np.where(known, icd, 0).sum(axis=1),
        known.sum(axis=1),
        out=np.full(n, np.nan),
        where=known.sum(axis=1) > 0,
    )
    icd = np.where(known, icd, row_mean[:, None])
    with np.errstate(divide="ignore", invalid="ignore"):
        nd = np.where(icd == 0, np.where(ocd == 0, 0.0, np.inf), ocd / icd)
    no_scale = np.isnan(row_mean)
    best = np.where(no_scale, ocd.argmin(axis=1), np.nan_to_num(nd, nan=np.inf).argmin(axis=1))
    best_nd = np.where(no_scale, np.nan, nd[np.arange(n), best])
    return np.array(cats, dtype=object)[best], best_nd


def holdout_predictions(train, train_labels, test, threshold: float) -> np.ndarray:
    """Predictions (eq. 7) for the ``test`` views with the ``train`` views (all categorised) as
    memory: the harder variant, where the test objects were never seen in training."""
    rec = OpenEndedRecogniser(classification_threshold=threshold)
    rec.fit(list(train), np.asarray(train_labels, dtype=object))
    return np.asarray(rec.predict(list(test)), dtype=object)


def teach_memory(memory) -> OpenEndedRecogniser:
    """A recogniser taught ``memory``: ``(views, labels)`` (every view categorised), or an
    :class:`~recoglib.openended.recogniser.OpenEndedRecogniser`, returned as it is."""
    if isinstance(memory, OpenEndedRecogniser):
        return memory
    try:
        views, labels = memory
    except (TypeError, ValueError):
        raise ValueError(
            f"a memory must be (views, labels) or an OpenEndedRecogniser, got {type(memory).__name__}"
        ) from None
    rec = OpenEndedRecogniser()
    rec.fit(list(views), np.asarray(labels, dtype=object))
    return rec


def holdout_scores(memories, test, test_labels, thresholds: Sequence[float]) -> pd.DataFrame:
    """Precision, recall, F1 and the unknown answers (Algorithm 1's counts) of the ``test`` views
    for each memory and CT (the answers of :func:`holdout_predictions`; each memory is taught
    once and asked at every CT).

    Parameters
    ----------
    memories
        Memory name -> ``(views, labels)``, the categorised views to teach and their categories,
        or an :class:`~recoglib.openended.recogniser.OpenEndedRecogniser` already taught
        (:func:`teach_memory`; its threshold is set to each CT in turn).
    test, test_labels
        The views to predict and their true categories (:data:`UNKNOWN` for unknown objects).
    thresholds
        The classification thresholds CT.

    Returns
    -------
    pandas.DataFrame
        One row per memory and CT: ``memory``, ``views in memory``, ``CT``, ``precision``,
        ``recall``, ``F1``, ``unknown answers``.
    """
    rows = []
    for name, memory in memories.items():
        # one memory per name, asked once per CT: the same answers as holdout_predictions, which
        # would teach the memory anew for each CT (teaching, not asking, is the cost)
        rec = teach_memory(memory)
        for ct in thresholds:
            rec.set_params(classification_threshold=ct)
            answers = np.asarray(rec.predict(list(test)), dtype=object)
            scores = reject_scores(test_labels, answers)
            rows.append(
                {
                    "memory": name,
                    "views in memory": rec.n_views(),
                    "CT": ct,
                    **{k: scores[k] for k in ("precision", "recall", "F1", "unknown answers")},
                }
            )
    return pd.DataFrame(rows)


def evaluate_setting(
    views,
    labels,
    params: SpinImageParams,
    thresholds: Sequence[float],
    cache_key: str | None = None,
) -> list[dict]:
    """Algorithm 1 for one descriptor setting ``params`` (:class:`SpinImageParams`) and each
    threshold: one result row per CT, its setting under the paper's symbols of Table 1 (``VS``
    the voxel size, ``IW`` the image width, ``SL`` the support length)."""
    if not isinstance(params, SpinImageParams):
        raise ValueError(f"params must be a SpinImageParams, got {type(params).__name__}")
    VS, IW, SL = params.voxel_size, params.image_width, params.support_length
    desc = describe_views(views, params, cache_key)
    D = view_distance_matrix(desc)
    nearest, nd = leave_one_out_nearest(D, labels)
    scores = threshold_sweep(labels, nearest, nd, thresholds)
    keypoints = round(float(np.mean([len(d) for d in desc])), 3)
    return [
        {
            "VS": VS,
            "IW": IW,
            "SL": SL,
            "CT": row["CT"],
            **{k: int(row[k]) for k in ("TP", "FP", "FN")},
            **{k: round(float(row[k]), 6) for k in ("precision", "recall", "F1")},
            "keypoints_per_view": keypoints,
        }
        for row in scores.to_dict("records")
    ]


def _setting_task(task: tuple) -> list[dict]:
    return evaluate_setting(*task)


def descriptor_sweep(
    views, labels, grid: dict = SWEEP_GRID, cache_key: str | None = None, n_jobs: int = 1
) -> pd.DataFrame:
    """The 96 runs (or those of ``grid``): one row per (VS, IW, SL, CT), one joblib task per
    descriptor setting through :func:`recoglib.results.run_parallel`."""
    tasks = [
        (views, labels, SpinImageParams(voxel_size=vs, image_width=iw, support_length=sl), tuple(grid["CT"]), cache_key)
        for vs, iw, sl in itertools.product(grid["VS"], grid["IW"], grid["SL"])
    ]
    parts = run_parallel(_setting_task, tasks, n_jobs=n_jobs, desc="sweep")
    return pd.DataFrame([row for part in parts for row in part])


def table_1(results: pd.DataFrame) -> pd.DataFrame:
    """Average F1 per parameter value (the layout of Table 1): columns parameter, value, average_f1."""
    rows = []
    for par in ("VS", "IW", "SL", "CT"):
        for value, group in results.groupby(par, sort=True):
            rows.append(
                {
                    "parameter": par,
                    "value": float(value),
                    "average_f1": float(group["F1"].mean()),
                }
            )
    return pd.DataFrame(rows)


def best_run(results: pd.DataFrame) -> pd.Series:
    """The run of highest F1 (the first in grid order among ties)."""
    return results.loc[results["F1"].idxmax()]


def default_by_averages(results: pd.DataFrame) -> pd.Series:
    """The run the paper's rule selects as the default configuration (section 6.1): each of VS,
    IW, SL and CT at the value with the best average F1 in Table 1 (:func:`table_1`), then the run
    of the sweep with those four values. Ties go to the first value in the grid's order."""
    t1 = table_1(results)
    chosen = {par: float(g.loc[g["average_f1"].idxmax(), "value"]) for par, g in t1.groupby("parameter", sort=False)}
    run = results
    for par, value in chosen.items():
        run = run[np.isclose(run[par].astype(float), value)]
    if len(run) != 1:
        raise ValueError(f"the sweep has {len(run)} runs at the selected setting {chosen}, expected 1")
    return run.iloc[0]
