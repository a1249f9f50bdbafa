"""The LOC linear classifier of thesis eq. 8.5, with incremental (Welford) learning.

Each known object ``i`` is described by the mean ``mu_i`` and standard deviation ``sigma_i`` of
its samples' features. A sample ``x`` *matches* object ``i`` when every feature lies within the
object's tolerance band (eq. 8.5):

    mu_i - n sigma_i <= x <= mu_i + n sigma_i

``n`` sets the tolerance: the thesis ran a "risky" ``n = 3`` (about a 99 % interval per feature)
and a "prudent" ``n = 2`` (about 95 %). The answer is:

* the matching object, when exactly one matches;
* *uncertain*, when none matches: the project's reject answer (:mod:`recoglib.evaluation`:
  :data:`~recoglib.evaluation.UNKNOWN` for string labels, one less than the smallest class for
  numeric ones);
* when several match, the thesis does not say. The rule here (``several="closest"``, the
  default) answers the matching object whose band the sample sits deepest in -- the smallest
  largest normalised deviation ``max_k |x_k - mu_ik| / sigma_ik`` -- because that is the object
  for which the sample would still match at the smallest ``n``: the answer eq. 8.5 itself gives
  when ``n`` is lowered until one object is left. Answering *uncertain* instead
  (``several="uncertain"``) is offered as the variant; the thesis's own numbers argue against it
  as its rule: with the SOS/AOS pair at ``n = 3`` it reports 26.8 % wrong and only 0.9 % uncertain
  answers, which overlapping classes (its Fig. 8.6) could not give if every multiple match were
  uncertain.

Learning keeps, per object, the count, mean and sum of squared deviations, updated one sample at
a time by Welford's recurrence {cite:p}`welford1962` (:meth:`LinearToleranceClassifier.partial_fit`),
so a sample that joins the memory changes its object's mean and variance at once and the result
equals the batch statistics of :meth:`~LinearToleranceClassifier.fit`. ``predict_proba`` turns
each object's deviation into a score whose largest entry is the object ``predict`` names.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import unique_labels
from sklearn.utils.validation import check_is_fitted, validate_data

from recoglib.evaluation import UNKNOWN, with_reject

__all__ = [
    "UNCERTAIN",
    "LinearToleranceClassifier",
    "band_deviations",
    "class_statistics",
    "floored_sigma",
    "tolerance_answers",
]

UNCERTAIN = UNKNOWN
"""The linear classifier's *uncertain* answer for string labels: the project's reject label."""


def tolerance_answers(deviation, classes, n: float, several: str = "closest", reject: bool = True) -> np.ndarray:
    """Eq. 8.5's answers from the deviations: sample ``s`` matches object ``i`` when
    ``deviation[s, i] <= n`` (module docstring for the rule when several match).

    ``deviation`` is :meth:`LinearToleranceClassifier.deviation` (n_samples, n_classes), ``classes``
    the fitted ``classes_``. The deviations do not depend on ``n``, so one matrix answers every
    tolerance: the chapter's slider over ``n`` and :func:`recoglib.loc.evaluation.rates_over_n` use that.
    """
    d = np.asarray(deviation, dtype=float)
    classes = np.asarray(classes)
    if d.ndim != 2 or d.shape[1] != len(classes) or len(classes) == 0:
        raise ValueError(f"deviation must be (n_samples, {len(classes)}) for {len(classes)} classes, got {d.shape}")
    if not (np.isfinite(n) and n > 0):
        raise ValueError(f"n must be positive, got {float(n)}")
    if several not in ("closest", "uncertain"):
        raise ValueError(f"several must be 'closest' or 'uncertain', got {several!r}")
    best = classes[np.argmin(d, axis=1)]
    if not reject:
        return best
    count = (d <= n).sum(axis=1)
    rejected = (count == 0) | ((count > 1) if several == "uncertain" else False)
    return with_reject(best, rejected, classes)


def class_statistics(X: np.ndarray, y: np.ndarray, classes: np.ndarray):
    """Batch statistics of eq. 8.5 per class: ``(count, mean, m2)``, the number of samples, the mean
    and the sum of squared deviations from it of every feature, one row per class of ``classes``
    (in that order), from the checked arrays ``X`` (n_samples, n_features) and labels ``y``."""
    k = len(classes)
    count, mean, m2 = np.zeros(k), np.zeros((k, X.shape[1])), np.zeros((k, X.shape[1]))
    for i, c in enumerate(classes):
        Xi = X[y == c]
        count[i] = len(Xi)
        mean[i] = Xi.mean(axis=0)
        m2[i] = ((Xi - mean[i]) ** 2).sum(axis=0)
    return count, mean, m2


def floored_sigma(count: np.ndarray, m2: np.ndarray, scale: np.ndarray, min_sigma: float) -> np.ndarray:
    """Per class and feature: the sample standard deviation (ddof = 1) ``sqrt(m2 / (count - 1))``,
    at least ``min_sigma`` times the feature's overall standard deviation ``scale`` (1 where that is 0)."""
    var = m2 / np.maximum(count - 1, 1)[:, None]
    floor = min_sigma * np.where(scale > 0, scale, 1.0)
    return np.maximum(np.sqrt(var), floor)


def band_deviations(X: np.ndarray, mean: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Eq. 8.5's deviations ``max_k |x_k - mu_ik| / sigma_ik`` (n_samples, n_classes): the smallest
    tolerance ``n`` at which each sample of ``X`` matches each class."""
    z = np.abs(X[:, None, :] - mean[None]) / sigma[None]
    return z.max(axis=2)


class LinearToleranceClassifier(ClassifierMixin, BaseEstimator):
    """Thesis eq. 8.5: a sample matches an object when all features are within ``mu +- n sigma``.

    Parameters
    ----------
    n : tolerance in standard deviations (thesis: 2 "prudent", 3 "risky").
    several : ``"closest"`` (answer the matching object the sample is deepest in) or
        ``"uncertain"`` (reject) when several objects match; see the module docstring.
    reject : True (default) answers *uncertain* when no object matches (eq. 8.5); False answers
        the closest object instead, i.e. never rejects.
    min_sigma : floor on each standard deviation, as a fraction of that feature's overall
        standard deviation, so an object with identical samples still has a band (default 1e-6).

    Attributes after fitting: ``classes_``, ``n_features_in_``, ``count_`` (per class),
    ``mean_`` and ``m2_`` (per class and feature: mean and sum of squared deviations),
    ``sigma_`` (per class and feature, the sample standard deviation, ddof = 1, floored).
    """

    def __init__(
        self,
        n: float = 3.0,
        several: str = "closest",
        reject: bool = True,
        min_sigma: float = 1e-6,
    ):
        self.n = n
        self.several = several
        self.reject = reject
        self.min_sigma = min_sigma

    # ---------------------------------------------------------------- learning
    def _check_params(self):
        if not (np.isfinite(self.n) and self.n > 0):
            raise ValueError(f"n must be positive, got {float(self.n)}")
        if self.several not in ("closest", "uncertain"):
            raise ValueError(f"several must be 'closest' or 'uncertain', got {self.several!r}")
        if not (np.isfinite(self.min_sigma) and self.min_sigma >= 0):
            raise ValueError(f"min_sigma must be >= 0, got {float(self.min_sigma)}")

    def fit(self, X, y):
        """Batch statistics per object from the labelled samples ``X`` (n_samples, n_features), ``y``."""
        self._check_params()
        X, y = validate_data(self, X, y)
        self.classes_ = unique_labels(y)
        self.count_, self.mean_, self.m2_ = class_statistics(X, y, self.classes_)
        self._scale = X.std(axis=0)
        self._update_sigma()
        return self

    def partial_fit(self, X, y, classes=None):
        """Add labelled samples one at a time (Welford); a label not seen before starts a new object."""
        self._check_params()
        first = not hasattr(self, "classes_")
        X, y = validate_data(self, X, y, reset=first)
        if first:
            self.classes_ = unique_labels(y) if classes is None else unique_labels(np.asarray(classes))
            self.count_ = np.zeros(len(self.classes_))
            self.mean_ = np.zeros((len(self.classes_), X.shape[1]))
            self.m2_ = np.zeros((len(self.classes_), X.shape[1]))
            self._scale = X.std(axis=0) if len(X) > 1 else np.ones(X.shape[1])
        for x, label in zip(X, y):
            idx = np.flatnonzero(self.classes_ == label)
            if idx.size == 0:
                self._add_class(label, X.shape[1])
                idx = np.flatnonzero(self.classes_ == label)
            i = int(idx[0])
            self.count_[i] += 1
            delta = x - self.mean_[i]
            self.mean_[i] += delta / self.count_[i]
            self.m2_[i] += delta * (x - self.mean_[i])
        self._update_sigma()
        return self

    def _add_class(self, label, d):
        classes = np.concatenate([self.classes_, np.asarray([label], dtype=self.classes_.dtype)])
        order = np.argsort(classes, kind="stable")
        self.classes_ = classes[order]
        self.count_ = np.concatenate([self.count_, [0.0]])[order]
        self.mean_ = np.vstack([self.mean_, np.zeros((1, d))])[order]
        self.m2_ = np.vstack([self.m2_, np.zeros((1, d))])[order]

    def _update_sigma(self):
        self.sigma_ = floored_sigma(self.count_, self.m2_, self._scale, self.min_sigma)

    @property
    def variance_(self) -> np.ndarray:
        """Per class and feature: the sample variance (ddof = 1), before the floor."""
        check_is_fitted(self)
        return self.m2_ / np.maximum(self.count_ - 1, 1)[:, None]

    # ---------------------------------------------------------------- answering
    def deviation(self, X) -> np.ndarray:
        """``max_k |x_k - mu_ik| / sigma_ik`` per sample and object: the smallest n at which x matches i."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        return band_deviations(X, self.mean_, self.sigma_)

    def matches(self, X, n: float | None = None) -> np.ndarray:
        """Boolean (n_samples, n_classes): whether each sample falls in each object's band (eq. 8.5)."""
        n = self.n if n is None else n
        if not (np.isfinite(n) and n > 0):
            raise ValueError(f"n must be positive, got {float(n)}")
        return self.deviation(X) <= n

    def predict(self, X, n: float | None = None) -> np.ndarray:
        """The answer per sample (module docstring); ``n`` overrides the fitted tolerance."""
        n = self.n if n is None else n
        return tolerance_answers(self.deviation(X), self.classes_, n, self.several, self.reject)

    def predict_proba(self, X) -> np.ndarray:
        """Scores of the objects' bands: ``exp(-d_i^2 / 2)`` normalised over the objects, with ``d_i``
        the :meth:`deviation` (the smallest ``n`` at which the sample would match object ``i``);
        its argmax is the object :meth:`predict` answers when it answers one."""
        d = self.deviation(X)
        logit = -0.5 * (d - d.min(axis=1, keepdims=True)) ** 2
        p = np.exp(logit)
        return p / p.sum(axis=1, keepdims=True)
