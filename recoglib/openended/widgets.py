"""The classification threshold CT explored interactively (Kasaei et al. 2015, eq. 7; chapter 6).

Eq. 7 compares one number per view with CT: the smallest normalised distance of the view to the
categories in memory. So once the leave-one-out nearest category and its normalised distance are
known for every view (:func:`recoglib.openended.evaluation.leave_one_out_nearest`), the decisions,
and Algorithm 1's counts, follow at any CT without a new distance:

- :func:`recoglib.evaluation.threshold_sweep` -- TP, FP, FN, precision, recall, F1 and the
  unknown answers at several CT (the decisions: :func:`recoglib.evaluation.threshold_rule`);
- :func:`plot_ct_decisions` -- every view's normalised distance against CT, coloured by what
  eq. 7 decides (right category, wrong category, unknown) and by what the view is;
- :func:`ct_figure` -- that figure at one CT, its title giving precision, recall and F1;
- :func:`ct_explorer` -- a slider for CT that redraws :func:`ct_figure` in a live notebook
  (:func:`recoglib.widgets.explore`).
"""

from __future__ import annotations

from functools import partial

import matplotlib.pyplot as plt
import numpy as np

from recoglib.evaluation import UNKNOWN, threshold_rule, threshold_sweep

__all__ = ["ct_explorer", "ct_figure", "plot_ct_decisions"]


def _check(nearest, nd, labels) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    nearest = np.asarray(nearest, dtype=object)
    nd = np.asarray(nd, dtype=float)
    labels = np.asarray(labels, dtype=object)
    if not (nearest.shape == nd.shape == labels.shape) or nd.ndim != 1 or len(nd) == 0:
        raise ValueError(
            f"nearest, nd and labels must be 1-D and of one length, got {nearest.shape}, {nd.shape}, {labels.shape}"
        )
    return nearest, nd, labels


def plot_ct_decisions(nearest, nd, labels, threshold: float, ax: plt.Axes | None = None) -> plt.Axes:
    """Every view's smallest normalised distance (views sorted by it; unknown objects below the
    axis as crosses), coloured by eq. 7's decision at ``threshold``: green a right category, red a
    wrong one or a category for an unknown object, grey unknown; CT is the dashed line."""
    nearest, nd, labels = _check(nearest, nd, labels)
    pred = threshold_rule(nearest, nd, threshold)
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 3.2))
    order = np.argsort(np.nan_to_num(nd, nan=0.0), kind="stable")
    x = np.arange(len(nd))
    colour = np.where(pred == UNKNOWN, "tab:grey", np.where(pred == labels, "tab:green", "tab:red"))[order]
    obj = labels[order] != UNKNOWN
    ax.scatter(x[obj], nd[order][obj], s=8, c=colour[obj], marker="o")
    ax.scatter(x[~obj], nd[order][~obj], s=22, c=colour[~obj], marker="x")
    ax.axhline(threshold, color="k", ls="--", lw=1)
    ax.plot([], [], "o", ms=3, color="k", label="views of the ten objects")
    ax.plot([], [], "x", color="k", label="unknown objects")
    for c, name in (("tab:green", "right category"), ("tab:red", "wrong category"), ("tab:grey", "unknown")):
        ax.plot([], [], "s", color=c, label=name)
    ax.set(
        xlabel="views, sorted by normalised distance",
        ylabel="smallest ND",
        ylim=(0, max(2.5, 1.1 * threshold)),
        title=f"CT = {threshold:.2f}",
    )
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    return ax


def ct_figure(nearest, nd, labels, threshold: float = 1.0) -> plt.Figure:
    """:func:`plot_ct_decisions` at ``threshold`` in a figure of its own, its title giving
    precision, recall and F1 (Algorithm 1's counts) at that CT."""
    nearest, nd, labels = _check(nearest, nd, labels)
    row = threshold_sweep(labels, nearest, nd, [threshold]).iloc[0]
    fig, ax = plt.subplots(figsize=(9, 3.2))
    plot_ct_decisions(nearest, nd, labels, threshold, ax=ax)
    ax.set_title(
        f"CT = {threshold:.2f}: precision {row.precision:.3f}, recall {row.recall:.3f}, F1 {row.F1:.3f} "
        f"({row['unknown answers']} unknown answers)",
        fontsize=9,
    )
    return fig


def ct_explorer(nearest, nd, labels, value: float = 1.0, low: float = 0.25, high: float = 2.5, step: float = 0.05):
    """A slider for CT (``low`` to ``high``, starting at ``value``) above :func:`ct_figure`,
    redrawn when the slider is released: a :class:`recoglib.widgets.Explorer`."""
    import ipywidgets as widgets

    from recoglib.widgets import explore

    nearest, nd, labels = _check(nearest, nd, labels)
    if not 0 < low <= value <= high:
        raise ValueError(f"need 0 < low <= value <= high, got {float(low)}, {float(value)}, {float(high)}")
    slider = widgets.FloatSlider(value=value, min=low, max=high, step=step, description="CT", readout_format=".2f")
    return explore(partial(ct_figure, nearest, nd, labels), threshold=slider)
