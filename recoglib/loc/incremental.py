"""Learning while recognising (thesis section 8.5.3), and the dynamic tolerance it proposed.

The thesis's incremental version of the LOC classifier adds every classified sample to the
classifier's memory at once, recomputing that object's mean and variance; unclassified samples
are ignored, unless a supervisor is there to label them. :func:`incremental_run` replays a
stream of samples that way with :class:`~recoglib.loc.linear.LinearToleranceClassifier`
(Welford updates, :meth:`~recoglib.loc.linear.LinearToleranceClassifier.partial_fit`): the
memory starts from ``initial_per_class`` labelled samples of every object, then each sample of
the stream, in a seeded random order, is answered and -- if it was classified -- learned under
the label the classifier gave it (right or wrong: a wrong answer teaches the wrong object), or,
if it was uncertain and ``supervisor`` is on, learned under its true label.

The thesis proposed, and did not build, a tolerance ``n`` that grows with the number of
classified samples, from cautious to bold. :class:`DynamicN` is that schedule: ``n`` rises
linearly from ``start`` to ``end`` as the count of samples classified so far goes from 0 to
``full_at``, and stays at ``end`` afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

import recoglib
from recoglib.loc.linear import UNCERTAIN, LinearToleranceClassifier

__all__ = ["DynamicN", "FixedN", "incremental_run", "stream_rates"]


@dataclass(frozen=True)
class FixedN:
    """A constant tolerance ``n``."""

    n: float

    def __post_init__(self):
        if not (np.isfinite(self.n) and self.n > 0):
            raise ValueError(f"n must be positive, got {float(self.n)}")

    def __call__(self, classified: int) -> float:
        """The tolerance ``n`` of eq. 8.5 after ``classified`` samples: always ``n``."""
        return float(self.n)

    @property
    def name(self) -> str:
        """A label for tables and plots, e.g. ``"n = 3"``."""
        return f"n = {self.n:g}"


@dataclass(frozen=True)
class DynamicN:
    """``n`` from ``start`` to ``end``, linearly over the first ``full_at`` classified samples.

    Fields: ``start`` (the cautious tolerance), ``end`` (the bold one), ``full_at`` (classified
    samples after which ``n`` stays at ``end``).
    """

    start: float = 2.0
    end: float = 3.5
    full_at: int = 100

    def __post_init__(self):
        if not (np.isfinite(self.start) and np.isfinite(self.end) and 0 < self.start <= self.end):
            raise ValueError(f"need 0 < start <= end, got {float(self.start)}, {float(self.end)}")
        if int(self.full_at) < 1:
            raise ValueError(f"full_at must be at least 1, got {self.full_at}")

    def __call__(self, classified: int) -> float:
        """The tolerance ``n`` of eq. 8.5 after ``classified`` samples: linear from ``start`` to ``end``,
        which it keeps from ``full_at`` on."""
        f = min(1.0, max(0, int(classified)) / int(self.full_at))
        return float(self.start + f * (self.end - self.start))

    @property
    def name(self) -> str:
        """A label for tables and plots, e.g. ``"dynamic n = 2 -> 3.5"``."""
        return f"dynamic n = {self.start:g} -> {self.end:g}"


def incremental_run(
    X, y, schedule, initial_per_class: int = 3, supervisor: bool = False, seed: int = 0
) -> pd.DataFrame:
    """Replay the samples ``X, y`` as a learning stream (module docstring); one row per streamed sample.

    Columns: ``step``, ``n`` (tolerance used), ``truth``, ``answer``, ``outcome`` (``"C"``,
    ``"W"`` or ``"U"``), ``learned`` (the label the sample was learned under, or ``""``).
    """
    X, y = np.asarray(X, float), np.asarray(y).astype(str)
    if X.ndim != 2 or len(X) != len(y) or len(X) == 0:
        raise ValueError(
            f"X must be (n_samples, n_features) with one label per sample, got {X.shape} and {len(y)} labels"
        )
    if int(initial_per_class) < 2:
        raise ValueError(
            f"initial_per_class must be at least 2 (a variance needs two samples), got {initial_per_class}"
        )
    g = recoglib.rng(seed)
    order = g.permutation(len(y))
    classes = np.unique(y)
    first = []
    for c in classes:
        idx = [i for i in order if y[i] == c][: int(initial_per_class)]
        if len(idx) < int(initial_per_class):
            raise ValueError(f"object {c!r} has fewer than {initial_per_class} samples")
        first.extend(idx)
    chosen = set(first)
    stream = [i for i in order if i not in chosen]
    clf = LinearToleranceClassifier(n=schedule(0)).fit(X[first], y[first])
    rows, classified = [], 0
    for step, i in enumerate(stream):
        n = schedule(classified)
        answer = str(clf.predict(X[i : i + 1], n=n)[0])
        if answer == UNCERTAIN:
            outcome = "U"
            learned = y[i] if supervisor else ""
        else:
            outcome = "C" if answer == y[i] else "W"
            learned = answer
            classified += 1
        if learned:
            clf.partial_fit(X[i : i + 1], [learned])
        rows.append(
            {
                "step": step,
                "n": n,
                "truth": y[i],
                "answer": answer,
                "outcome": outcome,
                "learned": learned,
            }
        )
    return pd.DataFrame(rows)


def stream_rates(run: pd.DataFrame, parts: int = 1) -> pd.DataFrame:
    """C / W / U percentages of a stream, over the whole (``parts=1``) or in ``parts`` equal stretches."""
    if int(parts) < 1 or len(run) < int(parts):
        raise ValueError(f"parts must be between 1 and the stream's length {len(run)}, got {parts}")
    rows = []
    outcome = run["outcome"].to_numpy(str)
    for k, chunk in enumerate(np.array_split(outcome, int(parts))):
        rows.append(
            {
                "part": k + 1,
                **{o: 100.0 * float(np.mean(chunk == o)) for o in ("C", "W", "U")},
            }
        )
    return pd.DataFrame(rows)
