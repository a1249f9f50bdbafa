"""Bag of words over local descriptors, with a spatial pyramid for the 2D ones (chapter 8, Madry
et al. 2012, section III-B; the pyramid of Lazebnik et al. 2006).

A :class:`Vocabulary` is scikit-learn's ``MiniBatchKMeans`` (seeded) fitted on a sample of the
training objects' local descriptors; a view is encoded by assigning each of its descriptors to
the nearest word. For the 2D descriptors the histogram is taken in every cell of a spatial
pyramid over the object patch (level ``l`` splits it into ``2^l x 2^l`` cells), the cells'
histograms concatenated and weighted as in the pyramid match kernel (top level ``L``: level 0
by ``1 / 2^L``, level ``l >= 1`` by ``1 / 2^(L - l + 1)``); FPFH uses level 0 only (a
plain bag of words). The whole vector is normalised to sum to one, so it is a histogram the
chi-square kernel can compare; a view with no descriptors raises ``ValueError``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.cluster import MiniBatchKMeans

from recoglib import rng
from recoglib.cues.descriptors import LocalDescriptors

__all__ = ["Vocabulary", "bag_of_words", "pyramid_histogram", "pyramid_length", "word_counts"]


def pyramid_length(n_words: int, levels: int) -> int:
    """Length of a pyramid histogram: ``n_words * sum_l 4^l`` over ``levels`` levels."""
    return int(n_words * sum(4**level for level in range(levels)))


def word_counts(
    words: np.ndarray,
    n_words: int,
    positions: np.ndarray | None = None,
    levels: int = 1,
) -> np.ndarray:
    """How often each word occurs in each cell of the pyramid's finest level: an int array of
    ``4^(levels - 1) x n_words`` (cells row by row from the patch's top left; one row when
    ``levels == 1``). The coarser levels are sums of these cells, so the counts hold the whole
    pyramid (:func:`pyramid_histogram`).

    ``words`` (n,) ints in ``[0, n_words)``; ``positions`` (n x 2) in [0, 1) when ``levels > 1``.
    """
    w = np.asarray(words)
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"a bag of words needs at least one descriptor, got {w.size}")
    if not np.issubdtype(w.dtype, np.integer):
        raise ValueError(f"word indices must be integers, got dtype {w.dtype}")
    if w.min() < 0 or w.max() >= n_words:
        raise ValueError(f"word indices must lie in [0, {n_words}), got [{int(w.min())}, {int(w.max())}]")
    if levels < 1:
        raise ValueError(f"levels must be at least 1, got {levels}")
    cells = 2 ** (levels - 1)
    if levels > 1:
        if positions is None:
            raise ValueError("a spatial pyramid needs the descriptors' positions")
        pos = np.asarray(positions, dtype=float)
        if pos.shape != (w.size, 2) or pos.min() < 0 or pos.max() >= 1:
            raise ValueError(f"positions must be {w.size} x 2 in [0, 1), got shape {pos.shape}")
        ij = np.floor(pos * cells).astype(int)
        cell = ij[:, 1] * cells + ij[:, 0]
    else:
        cell = np.zeros(w.size, dtype=int)
    return np.bincount(cell * n_words + w, minlength=cells * cells * n_words).reshape(cells * cells, n_words)


def pyramid_histogram(counts: np.ndarray, levels: int = 1) -> np.ndarray:
    """The pyramid bag of words from the finest level's :func:`word_counts`: per level ``l`` the
    counts of its ``2^l x 2^l`` cells (sums of finest cells), weighted as in the pyramid match
    kernel, concatenated (level 0 first) and normalised to sum to one."""
    c = np.asarray(counts)
    cells = 2 ** (levels - 1)
    if levels < 1:
        raise ValueError(f"levels must be at least 1, got {levels}")
    if c.ndim != 2 or c.shape[0] != cells * cells or not np.issubdtype(c.dtype, np.integer) or (c < 0).any():
        raise ValueError(f"counts must be {cells * cells} x n_words non-negative integers, got {c.dtype} {c.shape}")
    if c.sum() == 0:
        raise ValueError("a bag of words needs at least one descriptor, got none")
    n_words = c.shape[1]
    grid = c.reshape(cells, cells, n_words)
    parts = []
    top = levels - 1
    for level in range(levels):
        k = 2**level
        weight = 1.0 / 2 ** (top - level + 1) if level > 0 else 1.0 / 2**top
        s = cells // k
        hist = grid.reshape(k, s, k, s, n_words).sum(axis=(1, 3)).ravel().astype(float)
        parts.append(weight * hist)
    h = np.concatenate(parts)
    return h / h.sum()


def bag_of_words(
    words: np.ndarray,
    n_words: int,
    positions: np.ndarray | None = None,
    levels: int = 1,
) -> np.ndarray:
    """The (pyramid) bag of words of one view from its descriptors' word indices.

    ``words`` (n,) ints in ``[0, n_words)``; ``positions`` (n x 2) in [0, 1) when ``levels > 1``.
    Returns a vector of :func:`pyramid_length` entries summing to one:
    :func:`pyramid_histogram` of :func:`word_counts`.
    """
    return pyramid_histogram(word_counts(words, n_words, positions, levels), levels)


@dataclass(frozen=True)
class Vocabulary:
    """A visual vocabulary: ``n_words`` k-means centres and the pyramid ``levels`` it encodes with."""

    centres: np.ndarray
    levels: int = 1

    @property
    def n_words(self) -> int:
        """Number of visual words: the rows of ``centres``."""
        return int(self.centres.shape[0])

    @property
    def length(self) -> int:
        """Length of an encoded view's histogram: :func:`pyramid_length` of ``n_words`` and ``levels``."""
        return pyramid_length(self.n_words, self.levels)

    @classmethod
    def fit(
        cls,
        descriptors: list[LocalDescriptors],
        n_words: int,
        levels: int = 1,
        sample: int = 20000,
        seed: int = 0,
    ) -> Vocabulary:
        """k-means (``MiniBatchKMeans``, seeded) on at most ``sample`` descriptors drawn from ``descriptors``."""
        feats = [d.features for d in descriptors if len(d)]
        if not feats:
            raise ValueError("a vocabulary needs descriptors, got none")
        X = np.vstack(feats).astype(np.float32)
        if len(X) < n_words:
            raise ValueError(f"a vocabulary of {n_words} words needs at least as many descriptors, got {len(X)}")
        g = rng(seed)
        if len(X) > sample:
            X = X[np.sort(g.choice(len(X), sample, replace=False))]
        km = MiniBatchKMeans(
            n_clusters=n_words,
            random_state=int(g.integers(2**31)),
            n_init=3,
            batch_size=4096,
            max_iter=100,
        ).fit(X)
        return cls(km.cluster_centers_.astype(np.float32), levels)

    def words(self, features: np.ndarray) -> np.ndarray:
        """Index of the nearest centre of each descriptor (squared Euclidean distance)."""
        F = np.asarray(features, dtype=np.float32)
        if F.ndim != 2 or F.shape[1] != self.centres.shape[1]:
            raise ValueError(f"descriptors must be n x {self.centres.shape[1]}, got shape {F.shape}")
        d2 = (F * F).sum(1)[:, None] - 2.0 * F @ self.centres.T + (self.centres * self.centres).sum(1)[None, :]
        return np.argmin(d2, axis=1)

    def counts(self, descriptors: LocalDescriptors) -> np.ndarray:
        """The view's :func:`word_counts` (finest pyramid level); :meth:`encode` is their histogram."""
        if len(descriptors) == 0:
            raise ValueError("cannot encode a view without descriptors")
        return word_counts(
            self.words(descriptors.features),
            self.n_words,
            descriptors.positions if self.levels > 1 else None,
            self.levels,
        )

    def encode(self, descriptors: LocalDescriptors) -> np.ndarray:
        """The view's (pyramid) bag of words (sums to one)."""
        return pyramid_histogram(self.counts(descriptors), self.levels)
