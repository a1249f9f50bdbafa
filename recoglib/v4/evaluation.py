"""Scoring V4's answers and rebuilding Table 8.1 of the thesis (section 8.5.2).

Every test view ends in one of four **outcomes**:

* ``"correct"`` -- one class reached the 70 % threshold and it is the object's class;
* ``"rescued"`` -- no class reached 70 %, box and cylinder together did, the answer is cylinder
  and the object is a cylinder (the box/cylinder rule saved the view);
* ``"unclassified"`` -- no answer: the robot must look again (:mod:`recoglib.v4.explore`);
* ``"wrong"`` -- an answer that is not the object's class (including a box sent to the
  cylinder class by the box/cylinder rule, as the thesis counts its object 16 at 0 deg).

The thesis marks its Table 8.1 cells the same way in print: misclassified cells in bold red
(our ``"wrong"``), uncertain ones -- no single class at 70 % -- underlined (our ``"rescued"``
and ``"unclassified"``). :func:`thesis_mark` maps outcomes to those marks, and
:func:`outcome_from_percentages` applies the rules to any row of percentages, the thesis's
printed ones included, so both tables are scored by one rule. Counts of outcomes per group are
:func:`recoglib.evaluation.outcome_counts` with ``OUTCOMES``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from recoglib.evaluation import REJECT_LABEL
from recoglib.v4.classifier import CLASSES, decide

__all__ = [
    "OUTCOMES",
    "LETTERS",
    "outcome",
    "outcome_from_percentages",
    "thesis_mark",
    "score_views",
    "format_table",
]

#: The four outcomes, in reporting order.
OUTCOMES = ("correct", "rescued", "unclassified", "wrong")
#: Class names and the thesis's letters for them.
LETTERS = {"box": "B", "cylinder": "C", "sphere": "S"}
_FROM_LETTER = {v: k for k, v in LETTERS.items()}


def outcome(
    truth: str, answer: str, proba: Sequence[float], classes: Sequence[str] = CLASSES, threshold: float = 0.7
) -> str:
    """The outcome (module docstring) of ``answer`` for an object of class ``truth``."""
    names = list(classes)
    if truth not in names:
        raise ValueError(f"truth must be one of {names}, got {truth!r}")
    if answer != REJECT_LABEL and answer not in names:
        raise ValueError(f"answer must be one of {names} or {REJECT_LABEL!r}, got {answer!r}")
    p = np.asarray(proba, dtype=float)
    if p.shape != (len(names),) or not np.all(np.isfinite(p)):
        raise ValueError(f"proba must be {len(names)} finite numbers, got {proba!r}")
    if answer == REJECT_LABEL:
        return "unclassified"
    if answer != truth:
        return "wrong"
    return "correct" if p.max() >= threshold else "rescued"


def outcome_from_percentages(truth: str, B: float, C: float, S: float, threshold: float = 0.7) -> str:
    """Outcome of a row of percentages (0-100, e.g. the thesis's printed B, C, S) under the rules.

    ``truth`` may be a class name or its letter. The printed rows do not always sum to exactly
    100 (rounding); they are renormalised first.
    """
    truth = _FROM_LETTER.get(truth, truth)
    p = np.array([B, C, S], dtype=float)
    if not np.all(np.isfinite(p)) or np.any(p < 0) or p.sum() <= 0:
        raise ValueError(f"percentages must be finite, non-negative and not all zero, got {(B, C, S)}")
    p = p / p.sum()
    answer = decide(p, CLASSES, threshold=threshold)
    return outcome(truth, answer, p, CLASSES, threshold)


def thesis_mark(outcome_name: str) -> str:
    """The thesis's print mark for an outcome: ``"misclassified"``, ``"uncertain"`` or ``"none"``."""
    marks = {"correct": "none", "rescued": "uncertain", "unclassified": "uncertain", "wrong": "misclassified"}
    if outcome_name not in marks:
        raise ValueError(f"outcome must be one of {OUTCOMES}, got {outcome_name!r}")
    return marks[outcome_name]


def score_views(rows: pd.DataFrame, classifier) -> pd.DataFrame:
    """Percentages, answers and outcomes for measured views.

    ``rows`` needs the columns ``shape_class`` (the truth) and ``curvedness``; rows whose
    curvedness is NaN (the view could not be segmented) get NaN percentages and the answer
    ``"unclassified"``. Returns a copy with ``B``, ``C``, ``S`` (percent), ``answer``,
    ``outcome`` and ``mark`` added.
    """
    if not {"shape_class", "curvedness"} <= set(rows.columns):
        raise ValueError(f"rows need columns 'shape_class' and 'curvedness', got {list(rows.columns)}")
    out = rows.copy()
    order = [list(classifier.classes_).index(k) for k in CLASSES]
    c = out["curvedness"].to_numpy(dtype=float)
    ok = np.isfinite(c)
    pct = np.full((len(out), 3), np.nan)
    answers = np.full(len(out), REJECT_LABEL, dtype=object)
    if ok.any():
        proba = classifier.predict_proba(c[ok])[:, order]
        pct[ok] = 100.0 * proba
        answers[ok] = classifier.predict(c[ok])
    out["B"], out["C"], out["S"] = pct[:, 0], pct[:, 1], pct[:, 2]
    out["answer"] = answers
    outcomes = []
    threshold = float(getattr(classifier, "threshold", 0.7))
    for truth, ans, p, good in zip(out["shape_class"], answers, pct, ok):
        outcomes.append(outcome(truth, ans, p / 100.0, CLASSES, threshold) if good else "unclassified")
    out["outcome"] = outcomes
    out["mark"] = [thesis_mark(o) for o in outcomes]
    return out


def format_table(df: pd.DataFrame, slants: Sequence[float] = (0.0, 30.0, 60.0, 90.0), label: str = "label") -> str:
    """Table 8.1 as text: one row per object, per slant the B C S percentages and a mark.

    Marks follow the thesis's print: ``!`` misclassified (bold red there), ``?`` uncertain
    (underlined there), nothing for a clean answer; ``-`` where there is no view (spheres are
    seen once). ``df`` needs ``label``, ``slant_deg``, ``B``, ``C``, ``S`` and ``mark``.
    """
    need = {label, "slant_deg", "B", "C", "S", "mark"}
    if not need <= set(df.columns):
        raise ValueError(f"need columns {sorted(need)}, got {list(df.columns)}")
    sym = {"misclassified": "!", "uncertain": "?", "none": " "}
    width = 18
    lines = [f"{'object':<14}" + "".join(f"{int(s):>{width - 1}}° " for s in slants)]
    for name, g in df.groupby(label, sort=False):
        cells = []
        for s in slants:
            row = g[g["slant_deg"] == s]
            if row.empty:
                cells.append(f"{'-':>{width - 1}} ")
                continue
            r = row.iloc[0]
            if not np.isfinite(r["B"]):
                cells.append(f"{'no contour':>{width - 1}}{sym[r['mark']]}")
                continue
            cells.append(f"{r['B']:5.1f} {r['C']:5.1f} {r['S']:5.1f}{sym[r['mark']]}")
        lines.append(f"{str(name):<14}" + "".join(cells))
    return "\n".join(lines)
