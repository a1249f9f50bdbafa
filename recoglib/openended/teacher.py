"""On-line evaluation: the simulated teacher of Algorithm 2 (Kasaei et al. 2015, section 6.3).

The teacher follows the teaching protocol of Chauhan and Seabra Lopes with three actions:
*teach* (give a view with its category), *ask* (show a view the learner has not seen and ask its
category) and *correct* (after a wrong answer, teach that view with the right category).

1. Introduce the first category (teach one of its views); n = 1.
2. Introduce the next category; n = n + 1; k = 0; c = 1.
3. Question/correction iteration: ask about a randomly drawn, previously unseen view of category
   c; correct if the answer is not c (another category or "unknown"); c cycles through 1..n; k += 1.
4. Success s: the F-measure of the answers of the last 3n iterations since the last
   introduction (all of them while k < 3n); a wrong category counts a false positive and a false
   negative, an "unknown" answer a false negative, so s = 2 TP / (2 TP + FP + FN).
5. When s > the success threshold (0.67) and k >= n, go to 2 (if a category is left).

**"The user sees no improvement"** (not specified in the paper). Rule used here: the teacher
stops when ``patience`` (default 100) question/correction iterations have passed since the
last introduction without the condition of step 5 being met, or when the category to be asked
about has no unseen view left. The experiment also ends, as in the paper, when every category has
been introduced and the last one has passed step 5.

Measures (Table 3): question/correction iterations, categories learnt (introduced and passed
step 5), instances per category in memory at the end, global success (share of right answers
over all iterations) and average classification success (the mean of s over the iterations).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from recoglib import rng
from recoglib.openended.distances import UNKNOWN

__all__ = [
    "TeacherParams",
    "TeachingRun",
    "simulated_teacher",
    "table_3",
    "window_success",
]


@dataclass(frozen=True)
class TeacherParams:
    """Protocol parameters. ``success_threshold``: s must exceed it to move on (0.67);
    ``window_factor``: the window is ``window_factor * n`` iterations (3); ``patience``: iterations
    after an introduction before the teacher sees no improvement and stops (100);
    ``seed``: draws the views presented."""

    success_threshold: float = 0.67
    window_factor: int = 3
    patience: int = 100
    seed: int = 0

    def __post_init__(self) -> None:
        if not 0 < self.success_threshold < 1:
            raise ValueError(f"success_threshold must be in (0, 1), got {float(self.success_threshold)}")
        if isinstance(self.window_factor, bool) or not isinstance(self.window_factor, int) or self.window_factor < 1:
            raise ValueError(f"window_factor must be a positive int, got {self.window_factor!r}")
        if isinstance(self.patience, bool) or not isinstance(self.patience, int) or self.patience < 1:
            raise ValueError(f"patience must be a positive int, got {self.patience!r}")


@dataclass(frozen=True)
class TeachingRun:
    """One experiment: per question/correction iteration the ``asked`` category, the ``answer``,
    whether it was ``correct``, the success ``s`` after it and ``n`` categories known; the
    ``introductions`` (iteration index before which each category came in, category), the
    ``instances`` per category at the end and why it ``stopped``."""

    asked: tuple
    answer: tuple
    correct: tuple
    success: tuple
    n: tuple
    introductions: tuple
    instances: Mapping[str, int] = field(default_factory=dict)
    learnt: tuple = ()
    stopped: str = ""

    @property
    def iterations(self) -> int:
        """Number of question/correction iterations run."""
        return len(self.asked)

    def measures(self) -> dict:
        """The Table 3 measures of this run."""
        return {
            "iterations": self.iterations,
            "categories": len(self.learnt),
            "instances_per_category": float(np.mean(list(self.instances.values()))) if self.instances else 0.0,
            "global_success": float(np.mean(self.correct)) if self.correct else 0.0,
            "average_classification_success": float(np.mean(self.success)) if self.success else 0.0,
        }

    def frame(self) -> pd.DataFrame:
        """The iterations as a table (iteration from 1)."""
        return pd.DataFrame(
            {
                "iteration": np.arange(1, self.iterations + 1),
                "asked": self.asked,
                "answer": self.answer,
                "correct": self.correct,
                "success": self.success,
                "n": self.n,
            }
        )


def window_success(asked: Sequence, answers: Sequence) -> float:
    """F-measure of a window of answers (step 4): right = TP; wrong category = FP + FN; unknown = FN."""
    tp = fp = fn = 0
    for a, b in zip(asked, answers, strict=True):
        if a == b:
            tp += 1
        elif b == UNKNOWN:
            fn += 1
        else:
            fp += 1
            fn += 1
    return 2 * tp / (2 * tp + fp + fn) if tp + fp + fn else 0.0


def simulated_teacher(
    learner,
    views_by_category: Mapping[str, Sequence],
    sequence: Sequence[str],
    params: TeacherParams = TeacherParams(),
) -> TeachingRun:
    """Run Algorithm 2 on ``learner`` (anything with ``teach(view, label)`` and ``predict([view])``),
    drawing views from ``views_by_category`` and introducing categories in ``sequence``."""
    seq = list(sequence)
    if len(seq) < 2 or len(set(seq)) != len(seq):
        raise ValueError(f"the introduction sequence must hold at least two distinct categories, got {seq}")
    missing = [c for c in seq if c not in views_by_category or len(views_by_category[c]) == 0]
    if missing:
        raise ValueError(f"no views for categories {missing}")
    g = rng(params.seed)
    unseen = {c: list(g.permutation(len(views_by_category[c]))) for c in seq}
    taught = {c: 0 for c in seq}

    def draw(c):
        return views_by_category[c][unseen[c].pop()] if unseen[c] else None

    def teach(c, view):
        learner.teach(view, c)
        taught[c] += 1

    asked, answer, correct, success, ns, intro, learnt = [], [], [], [], [], [], []
    teach(seq[0], draw(seq[0]))
    intro.append((0, seq[0]))
    n, stopped = 1, ""
    while not stopped:
        if n == len(seq):
            stopped = "all categories introduced"
            break
        n += 1
        c_new = seq[n - 1]
        teach(c_new, draw(c_new))
        intro.append((len(asked), c_new))
        k, c = 0, 0
        start = len(asked)
        while True:
            cat = seq[c]
            view = draw(cat)
            if view is None:
                stopped = f"no unseen view of {cat} left"
                break
            ans = learner.predict([view])[0]
            ans = UNKNOWN if ans == UNKNOWN else ans
            asked.append(cat)
            answer.append(ans)
            correct.append(bool(ans == cat))
            if ans != cat:
                teach(cat, view)
            c = (c + 1) % n
            k += 1
            w = min(k, params.window_factor * n)
            s = window_success(asked[start:][-w:], answer[start:][-w:])
            success.append(s)
            ns.append(n)
            if s > params.success_threshold and k >= n:
                learnt = seq[:n]
                break
            if k >= params.patience:
                stopped = f"no improvement in {params.patience} iterations"
                break
    return TeachingRun(
        tuple(asked),
        tuple(answer),
        tuple(correct),
        tuple(success),
        tuple(ns),
        tuple(intro),
        {c: taught[c] for c in seq[:n]},
        tuple(learnt),
        stopped,
    )


def table_3(runs: Sequence[TeachingRun], threshold: float = 0.67) -> pd.DataFrame:
    """Table 3: one row per experiment (numbered from 1) with the measures of :meth:`TeachingRun.measures`."""
    return pd.DataFrame([{"experiment": i + 1, "threshold": threshold, **r.measures()} for i, r in enumerate(runs)])
