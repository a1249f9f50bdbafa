"""Scoring the LOC classifiers: correct / wrong / uncertain answers, Tables 8.2 and 8.3.

Protocol: stratified ``folds``-fold cross-validation with a seeded shuffle
(:class:`sklearn.model_selection.StratifiedKFold`); each classifier learns the objects' statistics
on the training folds and answers every held-out sample once. The thesis computed its objects'
means and deviations "on a training set including samples of all available objects" without
saying how samples were split; cross-validation uses every sample for testing exactly once.

:func:`recoglib.evaluation.answer_rates` turns answers into the C / W / U percentages of Table 8.2:
correct (the right object), wrong (another object) and uncertain (the reject answer, ``UNCERTAIN``,
the project's :data:`recoglib.evaluation.UNKNOWN`); Table 8.3's percent correct is
:func:`recoglib.evaluation.accuracy`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.base import clone
from sklearn.model_selection import StratifiedKFold

from recoglib import paper
from recoglib.evaluation import accuracy, answer_rates
from recoglib.loc.classifiers import TABLE_8_3_CLASSIFIERS, make_classifier
from recoglib.loc.linear import (
    UNCERTAIN,
    band_deviations,
    class_statistics,
    floored_sigma,
    tolerance_answers,
)
from recoglib.loc.samples import FEATURE_SETS, with_camera_error

__all__ = [
    "CAMERA_ERROR_SEEDS",
    "CAMERA_REL_SIGMAS",
    "CAMERA_SCALE_SIGMAS",
    "FITTED_ROWS",
    "camera_error_sweep",
    "confused_pairs",
    "cross_val_answers",
    "cross_val_deviations",
    "feature_matrix",
    "fit_camera_error",
    "rates_at",
    "rates_over_n",
    "table_8_2",
    "table_8_2_over_seeds",
    "table_8_3_over_seeds",
    "thesis_fit_target",
    "table_8_3",
]


def feature_matrix(samples: pd.DataFrame, features) -> tuple[np.ndarray, np.ndarray]:
    """``(X, y)`` of the samples that have every feature in ``features`` (rows with NaN dropped)."""
    features = list(features)
    missing = [f for f in features if f not in samples.columns]
    if missing:
        raise ValueError(f"unknown feature(s) {missing}; the samples have {list(samples.columns)}")
    ok = samples[features].notna().all(axis=1)
    if not ok.any():
        raise ValueError("no sample has all of the features " + ", ".join(features))
    return samples.loc[ok, features].to_numpy(float), samples.loc[ok, "object"].to_numpy(str)


def cross_val_answers(estimator, X, y, folds: int = 5, seed: int = 0) -> np.ndarray:
    """Each sample's answer from ``estimator`` trained on the other folds (protocol: module docstring)."""
    X, y = np.asarray(X, float), np.asarray(y)
    if len(X) != len(y) or len(X) == 0:
        raise ValueError(f"X and y must have the same non-zero length, got {len(X)} and {len(y)}")
    out = np.empty(len(y), dtype=object)
    for train, test in StratifiedKFold(folds, shuffle=True, random_state=seed).split(X, y):
        model = clone(estimator).fit(X[train], y[train])
        out[test] = model.predict(X[test])
    return out


def cross_val_deviations(X, y, folds: int = 5, seed: int = 0, min_sigma: float = 1e-6):
    """Each sample's eq. 8.5 deviations from every object learnt on the other folds.

    Returns ``(deviation, classes)``: :meth:`~recoglib.loc.linear.LinearToleranceClassifier.deviation`
    of every held-out sample (n_samples, n_classes) and the classes in column order. The folds are
    those of :func:`cross_val_answers` (same ``folds`` and ``seed``), and
    :func:`~recoglib.loc.linear.tolerance_answers` turns the matrix into the answers for any ``n``:
    at ``n`` they equal ``cross_val_answers(LinearToleranceClassifier(n=n), X, y, folds, seed)``.
    """
    X, y = np.asarray(X, float), np.asarray(y)
    if len(X) != len(y) or len(X) == 0:
        raise ValueError(f"X and y must have the same non-zero length, got {len(X)} and {len(y)}")
    if X.ndim != 2 or not np.isfinite(X).all():
        raise ValueError(f"X must be a 2-D array of finite features, got shape {X.shape} with non-finite values")
    if not (np.isfinite(min_sigma) and min_sigma >= 0):
        raise ValueError(f"min_sigma must be >= 0, got {float(min_sigma)}")
    classes = np.unique(y)
    dev = np.empty((len(y), len(classes)))
    # the classifier's fit and deviation on the fold (the same operations, without re-validating
    # the arrays checked above for every fold: most of the time of the camera-error sweep's 2700 fits)
    for train, test in StratifiedKFold(folds, shuffle=True, random_state=seed).split(X, y):
        Xt, yt = X[train], y[train]
        if len(np.unique(yt)) != len(classes):
            raise ValueError("every object needs samples in every training fold; use fewer folds")
        count, mean, m2 = class_statistics(Xt, yt, classes)
        dev[test] = band_deviations(X[test], mean, floored_sigma(count, m2, Xt.std(axis=0), min_sigma))
    return dev, classes


def rates_over_n(samples: pd.DataFrame, features, ns, folds: int = 5, seed: int = 0, several: str = "closest"):
    """C, W and U of eq. 8.5 (percent, cross-validated as :func:`table_8_2`) for every tolerance in
    ``ns``, from one deviation matrix (:func:`cross_val_deviations`); one row per ``n``."""
    ns = [float(n) for n in np.atleast_1d(ns)]
    if not ns:
        raise ValueError("ns must hold at least one tolerance")
    X, y = feature_matrix(samples, features)
    dev, classes = cross_val_deviations(X, y, folds, seed)
    rows = [{"n": n, **answer_rates(y, tolerance_answers(dev, classes, n, several))} for n in ns]
    return pd.DataFrame(rows)


def rates_at(table: pd.DataFrame, n: float) -> pd.DataFrame:
    """Return the rows of :func:`recoglib.loc.widgets.tolerance_table` at tolerance ``n``.

    One row per feature set, rounded to 0.1 %.
    """
    if not {"feature_set", "n", "C", "W", "U"} <= set(table.columns):
        raise ValueError("table must be a tolerance_table (columns feature_set, n, C, W, U)")
    rows = table[np.isclose(table["n"], float(n))]
    if rows.empty:
        raise ValueError(f"n = {float(n)} is not in the table's grid {sorted(set(table['n']))}")
    return rows.set_index("feature_set")[["C", "W", "U"]].round(1)


def table_8_2(
    samples: pd.DataFrame,
    ns=(3.0, 2.0),
    folds: int = 5,
    seed: int = 0,
    several: str = "closest",
):
    """Rows ``(feature_set, n, C, W, U)`` of Table 8.2 for the eq. 8.5 classifier."""
    rows = []
    for n in ns:
        for name, feats in FEATURE_SETS.items():
            X, y = feature_matrix(samples, feats)
            # = cross_val_answers(LinearToleranceClassifier(n=n, several=several), X, y, folds, seed)
            pred = tolerance_answers(*cross_val_deviations(X, y, folds, seed), n, several)
            rows.append(
                {
                    "feature_set": name,
                    "n": int(n) if float(n).is_integer() else n,
                    **answer_rates(y, pred),
                }
            )
    return pd.DataFrame(rows)


def table_8_3(samples: pd.DataFrame, folds: int = 5, seed: int = 0) -> pd.DataFrame:
    """Percent correct of MLS, NM and ND (Table 8.3), one row per feature set."""
    rows = []
    for name, feats in FEATURE_SETS.items():
        X, y = feature_matrix(samples, feats)
        row = {"feature_set": name}
        for clf in TABLE_8_3_CLASSIFIERS:
            pred = cross_val_answers(make_classifier(clf), X, y, folds, seed)
            row[clf] = accuracy(y, pred)
        rows.append(row)
    return pd.DataFrame(rows)


def confused_pairs(y_true, y_pred, reject_label=UNCERTAIN) -> pd.DataFrame:
    """Pairs of objects mistaken for each other, both ways counted: ``a``, ``b``, ``mistakes``, most first."""
    y_true, y_pred = np.asarray(y_true).astype(str), np.asarray(y_pred).astype(str)
    if y_true.shape != y_pred.shape:
        raise ValueError(f"y_true and y_pred must have the same shape, got {y_true.shape}, {y_pred.shape}")
    wrong = (y_true != y_pred) & (y_pred != str(reject_label))
    pairs = pd.Series([tuple(sorted(p)) for p in zip(y_true[wrong], y_pred[wrong])], dtype=object)
    counts = pairs.value_counts()
    return pd.DataFrame(
        {
            "a": [p[0] for p in counts.index],
            "b": [p[1] for p in counts.index],
            "mistakes": counts.to_numpy(),
        }
    )


FITTED_ROWS = ("SOS, AOS", "D1, D2, D3")
"""The rows of Table 8.2 (at ``n = 3``) the camera error is fitted to (:func:`fit_camera_error`):
their correct rates are fits, every other cell of Tables 8.2 and 8.3 a prediction."""

CAMERA_ERROR_SEEDS = (0, 1, 2, 3, 4)
"""Seeds of the camera error's draws over which the fit and the tables are averaged."""

CAMERA_SCALE_SIGMAS = (0.0, 0.05, 0.10, 0.15, 0.20, 0.25)
"""The grid of range (scale) errors the fit tries: up to 25 % of the distance."""

CAMERA_REL_SIGMAS = (0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10)
"""The grid of per-dimension (corner) errors the fit tries: 2 % to 10 % of each dimension."""


def camera_error_sweep(
    samples: pd.DataFrame,
    scale_sigmas,
    rel_sigmas,
    target=None,
    n: float = 3.0,
    seeds=(0,),
    folds: int = 5,
) -> pd.DataFrame:
    """Percent correct of eq. 8.5 with SOS, AOS and with D1-D3, for samples given a camera error.

    For every pair ``(scale_sigma, rel_sigma)`` and every seed of ``seeds`` the samples pass
    through :func:`recoglib.loc.samples.with_camera_error` and are scored at tolerance ``n``; a
    row holds the mean over the seeds (columns ``"SOS, AOS"``, ``"D1, D2, D3"``) and the standard
    deviation across them (``"... sd"``, 0 for one seed). ``target`` (optional) is
    ``{"SOS, AOS": C, "D1, D2, D3": C}``; the column ``distance`` is then the root-mean-square gap
    of the means to it (percentage points).
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    rows = []
    for sc in scale_sigmas:
        for rel in rel_sigmas:
            rates = {name: [] for name in FITTED_ROWS}
            for seed in seeds:
                noisy = with_camera_error(samples, rel, sc, seed=seed)
                for name in FITTED_ROWS:
                    X, y = feature_matrix(noisy, FEATURE_SETS[name])
                    # = cross_val_answers(LinearToleranceClassifier(n=n), X, y, folds, seed)
                    pred = tolerance_answers(*cross_val_deviations(X, y, folds, seed), n)
                    rates[name].append(answer_rates(y, pred)["C"])
            row = {"scale_sigma": float(sc), "rel_sigma": float(rel)}
            row.update({name: float(np.mean(v)) for name, v in rates.items()})
            row.update({f"{name} sd": float(np.std(v, ddof=1)) if len(v) > 1 else 0.0 for name, v in rates.items()})
            if target is not None:
                row["distance"] = float(np.sqrt(np.mean([(row[k] - float(v)) ** 2 for k, v in target.items()])))
            rows.append(row)
    return pd.DataFrame(rows)


def thesis_fit_target() -> dict[str, float]:
    """The correct rates the camera error is fitted to: thesis Table 8.2, ``n = 3``, :data:`FITTED_ROWS`."""
    c = paper.table("thesis_table_8_2").query("n == 3").set_index("feature_set")["C"]
    return {k: float(c[k]) for k in FITTED_ROWS}


def fit_camera_error(
    samples: pd.DataFrame,
    target=None,
    scale_sigmas=CAMERA_SCALE_SIGMAS,
    rel_sigmas=CAMERA_REL_SIGMAS,
    seeds=CAMERA_ERROR_SEEDS,
):
    """The camera error whose mean correct rates over ``seeds`` come nearest ``target`` (a fit;
    None: :func:`thesis_fit_target`).

    Returns ``(camera, sweep, on_edge)``: ``camera`` the chosen ``{"rel_sigma", "scale_sigma"}``,
    ``sweep`` the table of :func:`camera_error_sweep`, and ``on_edge`` whether the optimum lies
    on the border of the grid (then the grid does not contain the best fit).
    """
    scale_sigmas, rel_sigmas = sorted(float(v) for v in scale_sigmas), sorted(float(v) for v in rel_sigmas)
    target = thesis_fit_target() if target is None else target
    if set(target) != set(FITTED_ROWS):
        raise ValueError(f"target must give the correct rates of {list(FITTED_ROWS)}, got {target!r}")
    sweep = camera_error_sweep(samples, scale_sigmas, rel_sigmas, target=target, seeds=seeds)
    best = sweep.loc[sweep["distance"].idxmin()]
    camera = {"rel_sigma": float(best.rel_sigma), "scale_sigma": float(best.scale_sigma)}
    on_edge = (camera["scale_sigma"] in (scale_sigmas[0], scale_sigmas[-1]) and camera["scale_sigma"] != 0.0) or camera[
        "rel_sigma"
    ] in (rel_sigmas[0], rel_sigmas[-1])
    return camera, sweep, bool(on_edge)


def _over_seeds(table, samples, camera, seeds, keys, columns) -> pd.DataFrame:
    """``table(noisy samples, seed)`` for every seed: the mean of ``columns`` and their standard
    deviation across the seeds (``"<column> sd"``), one row per ``keys``."""
    seeds = [int(s) for s in seeds]
    if len(seeds) < 2:
        raise ValueError(f"need at least two seeds for a spread, got {seeds}")
    both = pd.concat([table(with_camera_error(samples, seed=s, **camera), s) for s in seeds], ignore_index=True)
    grouped = both.groupby(keys, sort=False)[list(columns)]
    return grouped.mean().join(grouped.std(ddof=1).add_suffix(" sd")).reset_index()


def table_8_2_over_seeds(samples: pd.DataFrame, camera, seeds=CAMERA_ERROR_SEEDS, ns=(3.0, 2.0)) -> pd.DataFrame:
    """Table 8.2 (:func:`table_8_2`) for the samples given the camera error ``camera``, once per
    seed of ``seeds`` (the error's draws and the folds): the mean of C, W and U over the seeds and
    their standard deviation (``C sd``, ``W sd``, ``U sd``), and whether the cell's C is fitted
    (:data:`FITTED_ROWS` at ``n = 3``) or predicted (``C is``)."""
    out = _over_seeds(
        lambda s, seed: table_8_2(s, ns=ns, seed=seed), samples, camera, seeds, ["feature_set", "n"], "CWU"
    )
    out["C is"] = np.where(out["feature_set"].isin(FITTED_ROWS) & (out["n"] == 3), "fitted", "predicted")
    return out


def table_8_3_over_seeds(samples: pd.DataFrame, camera, seeds=CAMERA_ERROR_SEEDS) -> pd.DataFrame:
    """Table 8.3 (:func:`table_8_3`) for the samples given the camera error ``camera``, once per
    seed of ``seeds``: the mean percent correct of each classifier and its standard deviation
    across the seeds (``"MLS sd"``, ...); every cell is a prediction."""
    return _over_seeds(
        lambda s, seed: table_8_3(s, seed=seed), samples, camera, seeds, ["feature_set"], TABLE_8_3_CLASSIFIERS
    )
