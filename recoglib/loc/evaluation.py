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

from recoglib.evaluation import accuracy, answer_rates
from recoglib.loc.classifiers import TABLE_8_3_CLASSIFIERS, make_classifier
from recoglib.loc.linear import UNCERTAIN, LinearToleranceClassifier, tolerance_answers
from recoglib.loc.samples import FEATURE_SETS, with_camera_error

__all__ = [
    "camera_error_sweep",
    "confused_pairs",
    "cross_val_answers",
    "cross_val_deviations",
    "feature_matrix",
    "rates_over_n",
    "table_8_2",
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
    classes = np.unique(y)
    dev = np.empty((len(y), len(classes)))
    for train, test in StratifiedKFold(folds, shuffle=True, random_state=seed).split(X, y):
        model = LinearToleranceClassifier(min_sigma=min_sigma).fit(X[train], y[train])
        if len(model.classes_) != len(classes):
            raise ValueError("every object needs samples in every training fold; use fewer folds")
        dev[test] = model.deviation(X[test])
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
            pred = cross_val_answers(LinearToleranceClassifier(n=n, several=several), X, y, folds, seed)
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


def camera_error_sweep(
    samples: pd.DataFrame,
    scale_sigmas,
    rel_sigmas,
    target=None,
    n: float = 3.0,
    seed: int = 0,
    folds: int = 5,
) -> pd.DataFrame:
    """Percent correct of eq. 8.5 with SOS, AOS and with D1-D3, for samples given a camera error.

    For every pair ``(scale_sigma, rel_sigma)`` the samples pass through
    :func:`recoglib.loc.samples.with_camera_error` (seed ``seed``) and are scored at tolerance
    ``n``. ``target`` (optional) is ``{"SOS, AOS": C, "D1, D2, D3": C}``; the column
    ``distance`` is then the root-mean-square gap to it (percentage points).
    """
    rows = []
    for sc in scale_sigmas:
        for rel in rel_sigmas:
            noisy = with_camera_error(samples, rel, sc, seed=seed)
            row = {"scale_sigma": float(sc), "rel_sigma": float(rel)}
            for name in ("SOS, AOS", "D1, D2, D3"):
                X, y = feature_matrix(noisy, FEATURE_SETS[name])
                row[name] = answer_rates(
                    y,
                    cross_val_answers(LinearToleranceClassifier(n=n), X, y, folds, seed),
                )["C"]
            if target is not None:
                row["distance"] = float(np.sqrt(np.mean([(row[k] - float(v)) ** 2 for k, v in target.items()])))
            rows.append(row)
    return pd.DataFrame(rows)
