"""The perceptual memory, the conceptualiser and the recogniser (Kasaei et al. 2015, section 5).

:class:`OpenEndedRecogniser` starts knowing no category. ``teach(view, label)`` is the
conceptualiser: the view's spin images go into the perceptual memory under the label (a new
category when the label is new), and the category's intra-category distance (eq. 4) is updated.
``recognise(view)`` / ``predict(views)`` is the recogniser: object-category distances (eq. 5),
normalised distances (eq. 6) and the unknown rule with the classification threshold CT (eq. 7),
with the single-instance rule of :mod:`recoglib.openended.distances`.

The memory is a :class:`recoglib.memory.MemoryStore` (SQLite): every taught view is one committed
record (its spin images as the array, its category as the label), so what was taught survives a
restart or a killed process, and a recogniser reopened on the same file gives the same answers.
The recogniser also keeps the matrix of view distances D between all views in memory, grown by
one row and one column (two blocked matrix products) per taught view.

It is a scikit-learn classifier: ``fit(X, y)`` empties the memory and teaches every (view, label);
a view is a q x F array of descriptors (a ``ViewDescriptor``, or a 1-D row: a view of one
descriptor, which is what a plain 2-D ``X`` holds). ``predict`` may return :data:`UNKNOWN`, the
reject label of :mod:`recoglib.evaluation` (``UNKNOWN``; for numeric labels one less than the
smallest class), which is not one of ``classes_``. ``predict_proba`` is not in the paper: it is a
softmax of minus the normalised distances over the known categories, a monotone score for ranking.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.exceptions import NotFittedError
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import column_or_1d, validate_data

from recoglib.evaluation import with_reject
from recoglib.memory import MemoryStore
from recoglib.openended.distances import (
    UNKNOWN,
    check_view,
    classify,
    fill_single_instance,
    intra_category_distance,
    stacked_distances,
)
from recoglib.openended.spin_image import ViewDescriptor

__all__ = ["OpenEndedRecogniser", "Recognition"]


@dataclass(frozen=True)
class Recognition:
    """The recogniser's answer for one view: ``label`` (a category or ``"unknown"``), the
    ``categories`` in teaching order with the view's ``ocd`` (eq. 5) and ``nd`` (eq. 6) to each
    (NaN when no ICD is defined yet), and the categories' ``icd`` (eq. 4, single-instance rule)."""

    label: object
    categories: tuple
    ocd: np.ndarray
    nd: np.ndarray
    icd: np.ndarray


def _is_view_list(X) -> bool:
    return (
        isinstance(X, (list, tuple))
        and len(X) > 0
        and all(isinstance(v, ViewDescriptor) or (isinstance(v, np.ndarray) and v.ndim == 2) for v in X)
    )


class OpenEndedRecogniser(ClassifierMixin, BaseEstimator):
    """Instance-based open-ended category learner (eqs. 3-7) with a persistent memory.

    Parameters
    ----------
    classification_threshold
        CT of eq. 7: a view whose smallest normalised distance exceeds it is unknown.
    memory
        Where the perceptual memory lives: ``":memory:"`` (default) or an SQLite file path.
        A file that already holds a collection is loaded: the recogniser knows what was taught.
    collection
        The memory collection holding this learner's views.
    """

    def __init__(
        self,
        classification_threshold: float = 1.0,
        memory: str = ":memory:",
        collection: str = "views",
    ):
        self.classification_threshold = classification_threshold
        self.memory = memory
        self.collection = collection

    # ---------------------------------------------------------------- memory
    def _open(self) -> None:
        if getattr(self, "_store", None) is not None:
            return
        ct = self.classification_threshold
        if isinstance(ct, bool) or not isinstance(ct, (int, float, np.number)) or not (np.isfinite(ct) and ct > 0):
            raise ValueError(f"classification_threshold must be a positive number, got {ct!r}")
        self._store = MemoryStore(self.memory)
        if self.memory == ":memory:" and getattr(self, "_views", None):
            # an unpickled in-memory recogniser: put its views back into a fresh store
            self._ids = self._store.add_many(self.collection, list(zip(self._labels, self._views, strict=True)))
        else:
            self._load()

    def _load(self) -> None:
        """Read the collection and rebuild the distance matrix view by view, in teaching order,
        exactly as :meth:`teach` grew it (so a reopened memory answers bit for bit the same)."""
        recs = self._store.records(self.collection)
        self._views, self._labels, self._ids, self._names = [], [], [], {}
        self._D = np.zeros((0, 0))
        for r in recs:
            V = np.asarray(r.array, dtype=float)
            self._grow(V)
            self._views.append(V)
            self._labels.append(r.label)
            self._ids.append(r.id)

    def close(self) -> None:
        """Close the memory store (everything taught is already committed)."""
        if getattr(self, "_store", None) is not None:
            self._store.close()
            self._store = None

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_store", None)
        return state

    @property
    def categories(self) -> list:
        """Known categories, in the order they were taught."""
        self._open()
        seen = dict.fromkeys(self._labels)
        return [self._names.get(c, c) for c in seen]

    @property
    def classes_(self) -> np.ndarray:
        """The known categories as an array: sorted as at the last :meth:`fit` if none came since, else in
        teaching order; AttributeError before anything is taught."""
        cats = self.categories
        if not cats:
            raise AttributeError("classes_: nothing has been taught")
        fitted = getattr(self, "_fit_classes", None)
        if fitted is not None and len(fitted) == len(cats):
            return fitted
        return np.array(cats)

    def n_views(self, label=None) -> int:
        """Views in memory (of one category if given)."""
        self._open()
        return len(self._labels) if label is None else sum(lab == str(label) for lab in self._labels)

    # ---------------------------------------------------------------- conceptualiser
    def teach(self, view, label, meta: dict | None = None) -> int:
        """Store ``view`` under ``label`` (creating the category if new); returns the record id."""
        self._open()
        if label is None or (isinstance(label, str) and (not label.strip() or label == UNKNOWN)):
            raise ValueError(f"label must be a non-empty category name other than {UNKNOWN!r}, got {label!r}")
        nf = self._views[0].shape[1] if self._views else None
        V = check_view(view, "view", nf)
        key = str(label)
        self._names.setdefault(key, label)
        rid = self._store.add(self.collection, key, V, meta)
        self._grow(V)
        self._views.append(V)
        self._labels.append(key)
        self._ids.append(rid)
        return rid

    def _grow(self, V: np.ndarray) -> None:
        """Add the distances of a new, checked view ``V`` to and from every view in memory to the
        matrix ``_D`` (eq. 3, :func:`~recoglib.openended.distances.view_distance_matrix`'s numbers),
        and ``V`` to the stacked descriptors the memory keeps for it (rows, first rows, squared norms)."""
        n = len(self._views)
        D = np.zeros((n + 1, n + 1))
        D[:n, :n] = self._D
        V = np.asarray(V, dtype=float)
        v_sq = (V**2).sum(axis=1)
        if n:
            M, starts, sq = self._stacked
            D[n, :n] = stacked_distances(V, np.zeros(1, dtype=np.int64), v_sq, M, starts, sq)[0]
            D[:n, n] = stacked_distances(M, starts, sq, V, np.zeros(1, dtype=np.int64), v_sq)[:, 0]
            self._stacked = (np.concatenate([M, V]), np.append(starts, len(M)), np.concatenate([sq, v_sq]))
        else:
            self._stacked = (V.copy(), np.zeros(1, dtype=np.int64), v_sq)
        self._D = D

    def icd(self) -> dict:
        """Intra-category distance (eq. 4) of every category; NaN for a single view."""
        self._open()
        labels = np.array(self._labels)
        return {
            self._names.get(c, c): intra_category_distance(self._D[np.ix_(labels == c, labels == c)])
            for c in dict.fromkeys(self._labels)
        }

    # ---------------------------------------------------------------- recogniser
    def _recognise_many(self, views: Sequence[np.ndarray]) -> list[Recognition]:
        self._open()
        if not self._labels:
            raise NotFittedError("the memory is empty: teach at least one category before asking")
        nf = self._views[0].shape[1]
        views = [check_view(v, f"view {i}", nf) for i, v in enumerate(views)]
        keys = list(dict.fromkeys(self._labels))
        labels = np.array(self._labels)
        sizes = np.array([len(v) for v in views])
        Q = np.concatenate(views)
        d = stacked_distances(Q, np.cumsum(sizes) - sizes, (Q**2).sum(axis=1), *self._stacked)
        ocd = np.stack([d[:, labels == c].min(axis=1) for c in keys], axis=1)
        icd = np.array([intra_category_distance(self._D[np.ix_(labels == c, labels == c)]) for c in keys])
        names, nd = classify(ocd, icd, keys, float(self.classification_threshold))
        icd_f = fill_single_instance(icd)
        cats = tuple(self._names.get(c, c) for c in keys)
        return [
            Recognition(
                label=UNKNOWN if lab == UNKNOWN else self._names.get(lab, lab),
                categories=cats,
                ocd=ocd[r],
                nd=nd[r],
                icd=icd_f,
            )
            for r, lab in enumerate(names)
        ]

    def recognise(self, view) -> Recognition:
        """Recognise one view: its category by eq. 7, or ``"unknown"``, with the distances."""
        return self._recognise_many([check_view(view)])[0]

    # ---------------------------------------------------------------- scikit-learn API
    def _views_of(self, X, fit: bool) -> list[np.ndarray]:
        """Views from ``X``: a list of q x F arrays / ViewDescriptors, or a 2-D table whose rows
        are one-descriptor views (checked by scikit-learn's ``validate_data``)."""
        if _is_view_list(X):
            views = [check_view(v, f"view {i}") for i, v in enumerate(X)]
            if fit:
                self.n_features_in_ = views[0].shape[1]
            return views
        A = validate_data(self, X, reset=fit)
        return [row[None, :] for row in A]

    def fit(self, X, y):
        """Empty the memory, then teach every view of ``X`` with its label in ``y``."""
        if y is None:
            raise ValueError("requires y to be passed, but the target y is None")
        views = self._views_of(X, fit=True)
        y = column_or_1d(y, warn=True)
        if len(y) != len(views):
            raise ValueError(f"y must hold one label per view: {len(views)} views, {len(y)} labels")
        check_classification_targets(y)
        self._open()
        self._store.clear(self.collection)
        self._load()
        for v, lab in zip(views, y, strict=True):
            self.teach(v, lab.item() if isinstance(lab, np.generic) else lab)
        self._fit_classes = np.unique(y)
        return self

    def _ask(self, X) -> list[Recognition]:
        if not getattr(self, "_labels", None) and self.memory == ":memory:":
            raise NotFittedError("the memory is empty: teach at least one category before asking")
        return self._recognise_many(
            self._views_of(X, fit=False) if hasattr(self, "n_features_in_") else [check_view(v) for v in X]
        )

    def predict(self, X) -> np.ndarray:
        """Category (or ``"unknown"``) of each view of ``X``."""
        out = [r.label for r in self._ask(X)]
        classes = self.classes_
        rejected = np.array([a == UNKNOWN for a in out], dtype=bool)
        answers = [classes[0] if r else a for a, r in zip(out, rejected, strict=True)]
        return with_reject(np.array(answers, dtype=object), rejected, classes)

    def decision_function(self, X) -> np.ndarray:
        """Minus the normalised distance (eq. 6) to each class of ``classes_`` (views x classes);
        minus OCD while no ICD is defined."""
        recs = self._ask(X)
        order = [list(recs[0].categories).index(c) for c in self.classes_.tolist()]
        nd = np.array([np.where(np.isnan(r.nd), r.ocd, r.nd) for r in recs])[:, order]
        return -nd if len(order) > 2 else (nd[:, 0] - nd[:, 1])

    def predict_proba(self, X) -> np.ndarray:
        """Softmax of minus the normalised distances over ``classes_`` (not in the paper; a ranking score)."""
        recs = self._ask(X)
        order = [list(recs[0].categories).index(c) for c in self.classes_.tolist()]
        s = -np.array([np.where(np.isnan(r.nd), r.ocd, r.nd) for r in recs])[:, order]
        s = np.where(np.isfinite(s), s, -1e300)
        e = np.exp(s - s.max(axis=1, keepdims=True))
        return e / e.sum(axis=1, keepdims=True)
