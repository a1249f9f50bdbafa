"""Scoring classifiers the same way in every chapter: the reject label, scores and summary tables.

**Reject convention.** A classifier with a reject option (the V4 rules of thesis section 8.5.2,
the open-ended learner's "unknown", the LOC's "not recognised") answers :data:`UNKNOWN` --
the string ``"unclassified"``, also exported as :data:`REJECT_LABEL` -- when no class is sure
enough. It is a label like any other in ``predict``'s output, so answer arrays stay string
arrays, and the tables below count it in its own column. A classifier trained on numeric labels
(as scikit-learn's estimator checks do) answers one less than its smallest class instead, so
that answers never mix strings and numbers (:func:`reject_label_for`, :func:`with_reject`).

**Tables.** :func:`confidence_scores` turns a fitted probabilistic classifier and labelled data
into per-sample confidence and correctness; :func:`score_summary` condenses groups of those into
one row per group (views, accuracy, mean confidence, confidence when wrong);
:func:`outcome_counts` counts named outcomes per group; :func:`confusion_table` is the confusion
matrix as a DataFrame with the reject label as a column (counts, or % of each true class).
Percentages are 0-100.

**Scores.** :func:`accuracy` is the share of right answers; :func:`answer_rates` splits the
answers into correct, wrong and rejected (the C, W, U of thesis Tables 8.2-8.3).
:func:`open_set_counts` counts TP, FP and FN over a data set with unknown objects exactly as
Algorithm 1 of Kasaei et al. (2015) does (below); :func:`precision_recall_f1` turns counts into
scores; :func:`reject_scores` is both in one row, and :func:`class_scores` the same counts and
scores per class (one class against the rest).

**Algorithm 1** (Kasaei et al. 2015, section 6.1). With TC the true label and PC the answer:

- TC = PC = unknown: nothing counted;
- TC = PC (a class): TP + 1;
- TC unknown, PC a class: FP + 1;
- TC a class, PC unknown: FN + 1;
- TC and PC different classes: FP + 1 and FN + 1;

and precision = TP / (TP + FP), recall = TP / (TP + FN), F1 their harmonic mean (0 where a
denominator is 0).

**The threshold rule** (eq. 7 of Kasaei et al. 2015). A classifier that scores each sample's
nearest class by a distance (the normalised distance ND of eq. 6) answers that class when the
distance is at most the classification threshold CT and :data:`UNKNOWN` when it exceeds it; a
sample whose distance is undefined (NaN: no scale to normalise by) keeps its nearest class
(:func:`threshold_rule`). Since only CT changes, the answers and scores at many thresholds
follow from one pass: :func:`threshold_sweep`.

**How far a rate can be trusted.** :func:`rate_interval` is the exact (Clopper-Pearson)
interval of a rate of ``k`` in ``n``: the binomial proportions :math:`p` under which seeing ``k``
or fewer and seeing ``k`` or more both have a probability of at least :math:`\\alpha / 2`, with
:math:`\\alpha = 1 - \\mathrm{level}`; they lie between quantiles of the beta distribution:

.. math::

   p_\\mathrm{low} = B^{-1}\\!\\left(\\tfrac{\\alpha}{2}; k, n - k + 1\\right), \\quad
   p_\\mathrm{high} = B^{-1}\\!\\left(1 - \\tfrac{\\alpha}{2}; k + 1, n - k\\right),

with :math:`p_\\mathrm{low} = 0` for :math:`k = 0` and :math:`p_\\mathrm{high} = 1` for :math:`k = n`
(Clopper and Pearson 1934). It is what a handful of validation cases can vouch for.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.stats import beta
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import column_or_1d

from recoglib.validation import count, real

__all__ = [
    "rate_interval",
    "UNKNOWN",
    "REJECT_LABEL",
    "reject_label_for",
    "with_reject",
    "training_labels",
    "confidence_scores",
    "score_summary",
    "outcome_counts",
    "confusion_table",
    "accuracy",
    "answer_rates",
    "open_set_counts",
    "precision_recall_f1",
    "reject_scores",
    "class_scores",
    "check_threshold",
    "threshold_rule",
    "threshold_sweep",
]

#: The answer of a classifier that rejects: no class is sure enough.
UNKNOWN = "unclassified"
#: The same label under the name the V4 chapter uses.
REJECT_LABEL = UNKNOWN


def reject_label_for(classes) -> str | int | float:
    """The reject answer for a classifier with these ``classes_``: :data:`UNKNOWN` for string (or
    object) labels; for numeric labels one less than the smallest class, a number no class has
    (a string would mix label types)."""
    c = np.asarray(classes)
    if c.dtype.kind in "iuf":
        return c.dtype.type(c.min() - 1).item()
    return UNKNOWN


def training_labels(y, n_samples: int) -> np.ndarray:
    """``y`` checked as the training labels of ``n_samples`` samples for a classifier with a reject
    option: present, 1-D (a column vector is flattened with a warning), one per sample, of a
    classification type, at least two classes, and none equal to :data:`UNKNOWN`."""
    if y is None:
        raise ValueError("requires y to be passed, but the target y is None")
    labels = column_or_1d(y, warn=True)
    if labels.shape != (int(n_samples),):
        raise ValueError(f"y must have one label per sample (per row of X: {int(n_samples)}), got shape {labels.shape}")
    check_classification_targets(labels)
    if UNKNOWN in set(labels.tolist()):
        raise ValueError(f"{UNKNOWN!r} is the reject answer and cannot be a training label")
    classes = np.unique(labels)
    if classes.size < 2:
        raise ValueError(f"need at least two classes to fit, got 1 class: {classes.tolist()}")
    return labels


def with_reject(answers: np.ndarray, rejected: np.ndarray, classes) -> np.ndarray:
    """``answers`` (one class per sample) with the rejected samples set to the reject answer,
    in the dtype of ``classes`` (numeric labels stay numeric; string labels an object array)."""
    classes = np.asarray(classes)
    out = np.asarray(answers).astype(classes.dtype if classes.dtype.kind in "iuf" else object)
    out[np.asarray(rejected, dtype=bool)] = reject_label_for(classes)
    return out


def confidence_scores(model, features: np.ndarray, truth: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """Confidence (largest class probability) and correctness of the most probable class, per sample.

    ``model`` is a fitted classifier with ``predict_proba`` and ``classes_``; ``features`` an
    ``(n_samples, n_features)`` array and ``truth`` one label per sample.
    """
    f = np.asarray(features, dtype=float)
    t = np.asarray(truth)
    if f.ndim != 2 or len(f) != len(t):
        raise ValueError(f"features must be (n_views, n_features) with one truth per view, got {f.shape} and {t.shape}")
    p = model.predict_proba(f)
    return p.max(axis=1), np.asarray(model.classes_)[p.argmax(axis=1)] == t


def score_summary(groups: Mapping[str, tuple[np.ndarray, np.ndarray]]) -> pd.DataFrame:
    """Views, accuracy (%), mean confidence (%) and mean confidence of the wrong answers (%) per group.

    ``groups`` maps a group name to ``(confidence, correct)`` arrays as from
    :func:`confidence_scores`; values are rounded to 0.1.
    """
    rows = []
    for name, (conf, correct) in groups.items():
        conf = np.asarray(conf, dtype=float)
        correct = np.asarray(correct, dtype=bool)
        if conf.shape != correct.shape or conf.ndim != 1 or conf.size == 0:
            raise ValueError(
                f"group {name!r}: confidence and correct must be equal, non-empty 1-D arrays, "
                f"got shapes {conf.shape} and {correct.shape}"
            )
        rows.append(
            {
                "views": int(conf.size),
                "accuracy %": 100 * correct.mean(),
                "mean confidence %": 100 * conf.mean(),
                "confidence when wrong %": 100 * conf[~correct].mean() if (~correct).any() else np.nan,
            }
        )
    return pd.DataFrame(rows, index=list(groups)).round(1)


def outcome_counts(df: pd.DataFrame, by: str, outcomes: Sequence[str], column: str = "outcome") -> pd.DataFrame:
    """Number of rows per ``by`` value and outcome (columns in ``outcomes`` order, plus ``total``).

    Outcomes not in ``outcomes`` raise ``ValueError`` (a typo would otherwise vanish from the table).
    """
    if column not in df.columns or by not in df.columns:
        raise ValueError(f"need columns {column!r} and {by!r}, got {list(df.columns)}")
    unknown = set(df[column]) - set(outcomes)
    if unknown:
        raise ValueError(f"outcomes {sorted(map(str, unknown))} are not among {list(outcomes)}")
    t = pd.crosstab(df[by], df[column]).reindex(columns=list(outcomes), fill_value=0)
    t["total"] = t.sum(axis=1)
    t.columns.name = None
    return t


def _pair(truth, answers, what: str = "truth and answers") -> tuple[np.ndarray, np.ndarray]:
    """``truth`` and ``answers`` as two object arrays, 1-D, equal and non-empty, or a ``ValueError``."""
    t = np.asarray(truth, dtype=object)
    a = np.asarray(answers, dtype=object)
    if t.shape != a.shape or t.ndim != 1 or t.size == 0:
        raise ValueError(f"{what} must be non-empty 1-D arrays of equal length, got shapes {t.shape} and {a.shape}")
    return t, a


def confusion_table(
    truth: Sequence[str],
    answers: Sequence[str],
    labels: Sequence[str] | None = None,
    reject: bool | None = None,
    percent: bool = False,
) -> pd.DataFrame:
    """Confusion matrix: one row per true label, one column per answer (the reject label last).

    Parameters
    ----------
    truth, answers
        One true label and one answer per sample.
    labels
        The rows, in this order (default: the true labels, sorted); the columns are the same labels.
        Answers that are neither a label nor the reject label raise ``ValueError``.
    reject
        Whether the table has a reject column: ``None`` (default) when an answer is the reject
        label or ``labels`` are given, ``True`` always, ``False`` never (no answer may then be a reject).
    percent
        Counts (default) or, when True, each row as % of its true label's samples (0-100).

    Returns
    -------
    pandas.DataFrame
        Rows named ``truth``, columns named ``answer``.
    """
    t, a = _pair(truth, answers)
    rows = list(labels) if labels is not None else sorted(set(t.tolist()))
    has_reject = UNKNOWN in set(a.tolist())
    if reject is False and has_reject:
        raise ValueError(f"reject=False, but {int(np.sum(a == UNKNOWN))} answers are the reject label {UNKNOWN!r}")
    cols = rows + ([UNKNOWN] if reject or (reject is None and (has_reject or labels is not None)) else [])
    stray = set(a.tolist()) - set(cols) - ({UNKNOWN} if has_reject else set())
    missing = stray | (set(t.tolist()) - set(rows))
    if labels is not None and missing:
        raise ValueError(f"labels {rows} must hold every true label and answer, got also {sorted(map(str, missing))}")
    out = pd.crosstab(pd.Series(t, name="truth"), pd.Series(a, name="answer"))
    out = out.reindex(index=rows, columns=cols, fill_value=0)
    return 100.0 * out.div(out.sum(axis=1), axis=0) if percent else out


def accuracy(truth: Sequence[str], answers: Sequence[str], empty: float | None = None) -> float:
    """Share (%) of answers equal to the truth; a reject (or a missing answer) counts as not correct.

    No samples at all raise ``ValueError``, unless ``empty`` gives the value to return then
    (``np.nan`` for a rate over a subset that may be empty)."""
    if empty is not None and len(truth) == 0 and len(answers) == 0:
        return float(empty)
    t, a = _pair(truth, answers)
    return float(100.0 * np.mean(t == a))


def answer_rates(truth: Sequence, answers: Sequence, reject_label=UNKNOWN) -> dict[str, float]:
    """Shares (%) of the answers that are correct (``C``), wrong (``W``) and rejected (``U``,
    the answer ``reject_label``); they sum to 100 (thesis Tables 8.2-8.3)."""
    t, a = np.asarray(truth), np.asarray(answers)
    if t.shape != a.shape or t.ndim != 1 or t.size == 0:
        raise ValueError(f"truth and answers must be two equal non-empty 1-D arrays, got {t.shape}, {a.shape}")
    unc = a == reject_label
    cor = (a == t) & ~unc
    return {
        "C": float(100.0 * cor.mean()),
        "W": float(100.0 * (~cor & ~unc).mean()),
        "U": float(100.0 * unc.mean()),
    }


def open_set_counts(truth: Sequence[str], answers: Sequence[str]) -> tuple[int, int, int]:
    """(TP, FP, FN) counted exactly as Algorithm 1 of Kasaei et al. (2015) (module docstring):
    :data:`UNKNOWN` as a true label is an unknown object, as an answer a reject."""
    t, a = _pair(truth, answers, "true and predicted labels")
    t_unk, a_unk = t == UNKNOWN, a == UNKNOWN
    same = t == a
    tp = int(np.count_nonzero(same & ~t_unk))
    fp = int(np.count_nonzero(t_unk & ~a_unk) + np.count_nonzero(~t_unk & ~a_unk & ~same))
    fn = int(np.count_nonzero(~t_unk & a_unk) + np.count_nonzero(~t_unk & ~a_unk & ~same))
    return tp, fp, fn


def precision_recall_f1(tp: int, fp: int, fn: int) -> tuple[float, float, float]:
    """Precision TP / (TP + FP), recall TP / (TP + FN) and F1, their harmonic mean (0 where a
    denominator is 0)."""
    for name, v in (("tp", tp), ("fp", fp), ("fn", fn)):
        if v < 0:
            raise ValueError(f"{name} must be a non-negative count, got {v}")
    p = tp / (tp + fp) if tp + fp else 0.0
    r = tp / (tp + fn) if tp + fn else 0.0
    f = 2 * p * r / (p + r) if p + r else 0.0
    return float(p), float(r), float(f)


def reject_scores(truth: Sequence[str], answers: Sequence[str]) -> dict:
    """Algorithm 1's ``TP``, ``FP``, ``FN``, their ``precision``, ``recall`` and ``F1``, and the
    number of ``unknown answers`` (rejects), as one row."""
    tp, fp, fn = open_set_counts(truth, answers)
    p, r, f = precision_recall_f1(tp, fp, fn)
    n_unknown = int(np.count_nonzero(np.asarray(answers, dtype=object) == UNKNOWN))
    return {"TP": tp, "FP": fp, "FN": fn, "precision": p, "recall": r, "F1": f, "unknown answers": n_unknown}


def class_scores(truth: Sequence[str], answers: Sequence[str], labels: Sequence[str] | None = None) -> pd.DataFrame:
    """Per class (one against the rest): ``TP`` (answered it, is it), ``FP`` (answered it, is
    not), ``FN`` (is it, answered otherwise or rejected), ``precision``, ``recall``, ``F1``, and
    ``support`` (samples of the class). Rows: ``labels`` (default: the true labels other than
    :data:`UNKNOWN`, sorted)."""
    t, a = _pair(truth, answers)
    rows = list(labels) if labels is not None else sorted(set(t.tolist()) - {UNKNOWN})
    out = []
    for c in rows:
        tp = int(np.count_nonzero((t == c) & (a == c)))
        fp = int(np.count_nonzero((t != c) & (a == c)))
        fn = int(np.count_nonzero((t == c) & (a != c)))
        p, r, f = precision_recall_f1(tp, fp, fn)
        out.append({"TP": tp, "FP": fp, "FN": fn, "precision": p, "recall": r, "F1": f, "support": tp + fn})
    return pd.DataFrame(out, index=pd.Index(rows, name="class"))


def check_threshold(threshold: float) -> float:
    """The classification threshold CT as a float, or a ``ValueError`` unless a positive finite number."""
    try:
        ct = float(threshold)
    except (TypeError, ValueError):
        raise ValueError(f"classification threshold must be a positive number, got {threshold!r}") from None
    if not (np.isfinite(ct) and ct > 0):
        raise ValueError(f"classification threshold must be a positive number, got {ct}")
    return ct


def threshold_rule(nearest, distance, threshold: float) -> np.ndarray:
    """Eq. 7 of Kasaei et al. (2015) for every sample: its ``nearest`` class where its
    ``distance`` to that class (the normalised distance ND) is at most ``threshold`` (CT) or
    undefined (NaN), :data:`UNKNOWN` where it exceeds CT. Returns an object array of answers."""
    ct = check_threshold(threshold)
    nearest = np.asarray(nearest, dtype=object)
    d = np.asarray(distance, dtype=float)
    if nearest.shape != d.shape:
        raise ValueError(f"nearest and distance must have one shape, got {nearest.shape} and {d.shape}")
    return np.where(~np.isnan(d) & (d > ct), UNKNOWN, nearest).astype(object)


def threshold_sweep(truth, nearest, distance, thresholds: Sequence[float]) -> pd.DataFrame:
    """:func:`threshold_rule` at each threshold and the :func:`reject_scores` of its answers:
    one row per CT (columns ``CT``, ``TP``, ``FP``, ``FN``, ``precision``, ``recall``, ``F1``,
    ``unknown answers``)."""
    t = np.asarray(truth, dtype=object)
    if t.shape != np.shape(nearest) or t.ndim != 1 or t.size == 0:
        raise ValueError(
            f"truth, nearest and distance must be 1-D and of one length, got {t.shape}, {np.shape(nearest)}, "
            f"{np.shape(distance)}"
        )
    rows = [{"CT": float(ct), **reject_scores(t, threshold_rule(nearest, distance, ct))} for ct in thresholds]
    if not rows:
        raise ValueError("thresholds is empty: give at least one classification threshold")
    return pd.DataFrame(rows)


def rate_interval(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The exact (Clopper-Pearson) interval, in %, of a rate of ``k`` in ``n`` at confidence
    ``level`` (module docstring): ``(low %, high %)``. ``k`` and ``n`` are counts
    (``0 <= k <= n``, ``n >= 1``); ``level`` lies in (0, 1).

    >>> [round(v, 1) for v in rate_interval(1, 12)]
    [0.2, 38.5]
    """
    n = count("n", n, minimum=1, what="cases")
    k = count("k", k, minimum=0, maximum=n, what=f"cases of the n = {n}")
    level = real("level", level)
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must lie in (0, 1), got {level}")
    alpha = 1.0 - level
    low = 0.0 if k == 0 else float(beta.ppf(alpha / 2, k, n - k + 1))
    high = 1.0 if k == n else float(beta.ppf(1 - alpha / 2, k + 1, n - k))
    return 100.0 * low, 100.0 * high
