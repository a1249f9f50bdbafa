"""Distances between object views and categories (Kasaei et al. 2015, section 5, eqs. 3-7).

A view is a set of spin images (a q x F array, one row per keypoint). The distance from view U to
view V (eq. 3) averages, over U's spin images, the Euclidean distance to the nearest of V's::

    D(U, V) = (1/q) sum_l min_k |u_l - v_k|,

which is not symmetric. A category C is the set of its taught views; its intra-category distance
(eq. 4) is the mean of D over ordered pairs of different views, ICD(C) = sum_{U != V} D(U, V) /
(n (n - 1)); the object-category distance of a target T (eq. 5) is OCD(T, C) = min_{O in C} D(T, O);
the normalised distance (eq. 6) is ND(T, C) = OCD(T, C) / ICD(C); and T is *unknown* (the project's reject label
:data:`recoglib.evaluation.UNKNOWN`) when every ND exceeds the classification threshold CT,
otherwise it gets the category of smallest ND (eq. 7).

**Single-instance categories.** Eq. 4 is 0/0 for a category with one view. Rule used here: such a
category takes as its ICD the mean ICD of the categories that have two or more views. When no
category has two views there is no scale to normalise by: the target goes to the category of
smallest OCD (plain nearest neighbour) and is never unknown; its NDs are reported as NaN.

**Zero ICD.** A category whose views are identical has ICD 0: its ND is 0 for a target at distance
0 and +inf otherwise.

All view-to-view distances are computed as blocks of matrix products: the squared distances
between all spin images of a group of views and all spin images of the others come from one
``a @ b.T`` (BLAS); minima over each view's columns and sums over each view's rows are
``reduceat`` calls, never a loop over pairs of views.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from recoglib.evaluation import UNKNOWN, check_threshold, threshold_rule  # the project's reject label and eq. 7

__all__ = [
    "UNKNOWN",
    "category_icds",
    "check_view",
    "classify",
    "intra_category_distance",
    "normalised_distance",
    "object_category_distance",
    "stacked_distances",
    "view_distance",
    "view_distance_matrix",
]


def check_view(view, what: str = "view", n_features: int | None = None) -> np.ndarray:
    """A view's spin images as a float (q, F) array, or a ``ValueError`` saying what is wrong."""
    images = getattr(view, "images", view)
    a = np.asarray(images, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"{what} must be a non-empty q x F array of descriptors, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{what} has NaN or infinite descriptor values")
    if n_features is not None and a.shape[1] != n_features:
        raise ValueError(f"{what} has {a.shape[1]} features per descriptor, expected {n_features}")
    return a


def view_distance(u, v) -> float:
    """D(U, V) of eq. 3: the mean over U's descriptors of the distance to the nearest of V's."""
    U = check_view(u, "U")
    V = check_view(v, "V", U.shape[1])
    return float(view_distance_matrix([U], [V])[0, 0])


def _stack(views: Sequence, what: str, n_features: int | None) -> tuple[np.ndarray, np.ndarray]:
    arrays = [check_view(v, f"{what}[{i}]", n_features) for i, v in enumerate(views)]
    if not arrays:
        raise ValueError(f"{what} is empty: no views")
    f = arrays[0].shape[1]
    for i, a in enumerate(arrays):
        if a.shape[1] != f:
            raise ValueError(f"{what}[{i}] has {a.shape[1]} features per descriptor, expected {f}")
    sizes = np.array([len(a) for a in arrays])
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    return np.concatenate(arrays), starts


def _view_blocks(starts: np.ndarray, sizes: np.ndarray, block_rows: int) -> list[tuple[int, int]]:
    """Consecutive groups of whole views ``(first, last)`` of about ``block_rows`` descriptors each."""
    blocks, first = [], 0
    while first < len(starts):
        last = first + 1
        while last < len(starts) and starts[last] + sizes[last] - starts[first] <= block_rows:
            last += 1
        blocks.append((first, last))
        first = last
    return blocks


def _squared_distances(a_sq: np.ndarray, b_sq: np.ndarray, gram: np.ndarray) -> np.ndarray:
    """``|a|^2 + |b|^2 - 2 a.b`` for every row pair, ``(a_sq[:, None] + b_sq[None, :]) - 2 gram`` in
    that order (the same numbers), with one temporary: ``gram`` is overwritten."""
    d2 = np.add.outer(a_sq, b_sq)
    gram *= 2.0
    d2 -= gram
    return d2


def view_distance_matrix(views_a: Sequence, views_b: Sequence | None = None, block_rows: int = 2048) -> np.ndarray:
    """The matrix ``M[i, j] = D(A_i, B_j)`` (eq. 3) for two lists of views (B defaults to A).

    Rows of A are processed in blocks of whole views of about ``block_rows`` descriptors: for each
    block, the squared distances to all of B's descriptors are one matrix product, the minimum over
    each B view's columns one ``np.minimum.reduceat`` and the sum over each A view's rows one
    ``np.add.reduceat``. With B = A the squared distances are symmetric, so each pair of blocks
    is multiplied once and its product serves both: its minima over the second block's views
    (columns) give the first block's rows, those over the first block's views (rows) the
    second's -- half the products, the same numbers. Accuracy: about 1e-6 of the descriptors'
    norm (see the floor below).
    """
    A, a_starts = _stack(views_a, "views_a", None)
    a_sq = (A**2).sum(axis=1)
    if views_b is None:
        return stacked_distances(A, a_starts, a_sq, block_rows=block_rows)
    B, b_starts = _stack(views_b, "views_b", A.shape[1])
    return stacked_distances(A, a_starts, a_sq, B, b_starts, (B**2).sum(axis=1), block_rows)


def stacked_distances(
    A: np.ndarray,
    a_starts: np.ndarray,
    a_sq: np.ndarray,
    B: np.ndarray | None = None,
    b_starts: np.ndarray | None = None,
    b_sq: np.ndarray | None = None,
    block_rows: int = 2048,
) -> np.ndarray:
    """:func:`view_distance_matrix` of views already checked and stacked: ``A`` (all of A's
    descriptors, one row each), ``a_starts`` (each view's first row) and ``a_sq`` (each row's
    squared norm), and the same of B (None: B is A). For a memory that keeps its views stacked
    (:class:`~recoglib.openended.recogniser.OpenEndedRecogniser`), so that a new view is not
    checked and stacked with all the others again; the same numbers, bit for bit."""
    same = B is None
    if same:
        B, b_starts, b_sq = A, a_starts, a_sq
    a_sizes = np.diff(np.append(a_starts, len(A)))
    # |a|^2 + |b|^2 - 2 a.b cancels to rounding noise for (near) equal descriptors: squared
    # distances below 1e-12 of the largest squared norm are taken as 0 (identical views get D = 0)
    floor = 1e-12 * max(float(a_sq.max()), float(b_sq.max()))
    out = np.empty((len(a_starts), len(b_starts)))
    blocks = _view_blocks(a_starts, a_sizes, block_rows)

    def rows_of(first: int, last: int) -> tuple[int, int]:
        return a_starts[first], a_starts[last - 1] + a_sizes[last - 1]

    def view_means(m2: np.ndarray, first: int, last: int) -> np.ndarray:
        # m2: each row's smallest squared distance to each view (rows of views first..last-1)
        nearest = np.sqrt(np.where(m2 < floor, 0.0, m2))
        return np.add.reduceat(nearest, a_starts[first:last] - a_starts[first], axis=0) / a_sizes[first:last, None]

    if not same:
        for first, last in blocks:
            r0, r1 = rows_of(first, last)
            blk = A[r0:r1]
            d2 = _squared_distances(a_sq[r0:r1], b_sq, blk @ B.T)
            out[first:last] = view_means(np.minimum.reduceat(d2, b_starts, axis=1), first, last)
        return out
    for bi, (first, last) in enumerate(blocks):
        r0, r1 = rows_of(first, last)
        blk = A[r0:r1]
        for f2, l2 in blocks[bi:]:
            c0, c1 = rows_of(f2, l2)
            d2 = _squared_distances(a_sq[r0:r1], a_sq[c0:c1], blk @ A[c0:c1].T)
            out[first:last, f2:l2] = view_means(np.minimum.reduceat(d2, a_starts[f2:l2] - c0, axis=1), first, last)
            if f2 != first:
                # C order, as in the first case: a sum over a contiguous axis would be pairwise
                m2 = np.ascontiguousarray(np.minimum.reduceat(d2, a_starts[first:last] - r0, axis=0).T)
                out[f2:l2, first:last] = view_means(m2, f2, l2)
    return out


def intra_category_distance(D_within) -> float:
    """ICD of eq. 4 from the n x n matrix of view distances within one category (diagonal ignored);
    NaN for a single view (see the module docstring for the rule used then)."""
    D = np.asarray(D_within, dtype=float)
    if D.ndim != 2 or D.shape[0] != D.shape[1] or D.shape[0] == 0:
        raise ValueError(f"D_within must be a non-empty square matrix, got shape {D.shape}")
    n = D.shape[0]
    if n == 1:
        return float("nan")
    return float((D.sum() - np.trace(D)) / (n * (n - 1)))


def category_icds(D, labels, categories) -> np.ndarray:
    """ICD of each of ``categories`` (eq. 4) from the full view-distance matrix ``D`` of the memory
    and the views' ``labels``, with the single-instance rule applied (NaN where no rule applies)."""
    D = np.asarray(D, dtype=float)
    labels = np.asarray(labels)
    icd = np.array([intra_category_distance(D[np.ix_(labels == c, labels == c)]) for c in categories])
    return fill_single_instance(icd)


def fill_single_instance(icd) -> np.ndarray:
    """Apply the single-instance rule: NaN ICDs take the mean of the defined ones (stay NaN if none)."""
    icd = np.asarray(icd, dtype=float).copy()
    known = np.isfinite(icd)
    if known.any():
        icd[~known] = icd[known].mean()
    return icd


def object_category_distance(d_to_views, labels, categories) -> np.ndarray:
    """OCD(T, C) of eq. 5 for each category: the smallest of the target's distances ``d_to_views``
    (one per memory view, D(T, O)) over the views labelled C. Accepts one target (1-D) or a
    matrix (targets x views)."""
    d = np.asarray(d_to_views, dtype=float)
    labels = np.asarray(labels)
    if d.shape[-1] != len(labels):
        raise ValueError(f"{d.shape[-1]} distances for {len(labels)} labelled views")
    cols = []
    for c in categories:
        m = labels == c
        if not m.any():
            raise ValueError(f"category {c!r} has no view in memory")
        cols.append(d[..., m].min(axis=-1))
    return np.stack(cols, axis=-1)


def normalised_distance(ocd, icd) -> np.ndarray:
    """ND(T, C) = OCD(T, C) / ICD(C) (eq. 6); 0/0 gives 0 and x/0 gives +inf (see the module docstring)."""
    ocd = np.asarray(ocd, dtype=float)
    icd = np.broadcast_to(np.asarray(icd, dtype=float), ocd.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        nd = ocd / icd
    nd = np.where((icd == 0) & (ocd == 0), 0.0, nd)
    return np.where((icd == 0) & (ocd > 0), np.inf, nd)


def classify(ocd, icd, categories, threshold: float = 1.0):
    """Eq. 7 for one target (``ocd`` 1-D) or many (targets x categories): the category of smallest
    ND, or :data:`UNKNOWN` when that ND exceeds ``threshold``; with no ICD defined at all, the
    nearest category by OCD (single-instance rule). Returns (labels, ND).

    The decision itself is :func:`recoglib.evaluation.threshold_rule` on the smallest ND."""
    check_threshold(threshold)
    categories = list(categories)
    ocd = np.asarray(ocd, dtype=float)
    one = ocd.ndim == 1
    ocd2 = np.atleast_2d(ocd)
    icd = fill_single_instance(icd)
    if np.isnan(icd).all():
        nd = np.full_like(ocd2, np.nan)
        best = ocd2.argmin(axis=1)
    else:
        nd = normalised_distance(ocd2, icd)
        best = nd.argmin(axis=1)
    nearest = np.array([categories[k] for k in best], dtype=object)
    labels = threshold_rule(nearest, nd[np.arange(len(best)), best], threshold)
    return (labels[0], nd[0]) if one else (labels, nd)
