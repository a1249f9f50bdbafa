"""Figures of the LOC chapter: the samples in feature space (thesis Fig. 8.6), eq. 8.5's answers against n."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from recoglib.loc.evaluation import rates_at

__all__ = ["object_colours", "plot_feature_space", "plot_rates_over_n", "plot_tolerance"]


def object_colours(labels) -> dict:
    """A fixed colour per object label (tab10, in sorted label order)."""
    cmap = plt.get_cmap("tab10")
    return {lab: cmap(i % 10) for i, lab in enumerate(sorted(set(labels)))}


def plot_feature_space(samples: pd.DataFrame, features=("SOS", "AOS"), ax=None, highlight=(), labels=None):
    """Scatter the samples in two or three features, one colour per object; objects in
    ``highlight`` are drawn larger with a black edge. ``labels`` maps a feature to its axis label."""
    features = list(features)
    if len(features) not in (2, 3):
        raise ValueError(f"plot_feature_space draws two or three features, got {features}")
    missing = [f for f in features if f not in samples.columns]
    if missing:
        raise ValueError(f"unknown feature(s) {missing}")
    labels = labels or {}
    data = samples.dropna(subset=features)
    colours = object_colours(data["object"])
    if ax is None:
        fig = plt.figure(figsize=(5, 4))
        ax = fig.add_subplot(projection="3d" if len(features) == 3 else None)
    for lab, grp in data.groupby("object"):
        big = lab in highlight
        kw = {
            "s": 30 if big else 12,
            "edgecolors": "k" if big else "none",
            "linewidths": 0.6,
            "color": colours[lab],
            "label": lab,
            "alpha": 0.9,
        }
        ax.scatter(*(grp[f].to_numpy(float) for f in features), **kw)
    ax.set_xlabel(labels.get(features[0], features[0]))
    ax.set_ylabel(labels.get(features[1], features[1]))
    if len(features) == 3:
        ax.set_zlabel(labels.get(features[2], features[2]))
    return ax


def plot_rates_over_n(table: pd.DataFrame, feature_sets=None, mark=(2.0, 3.0), axes=None):
    """Correct, wrong and uncertain answers of eq. 8.5 against the tolerance ``n``, one panel per
    rate, one line per feature set, from :func:`recoglib.loc.widgets.tolerance_table`; the
    tolerances in ``mark`` (the thesis's) are drawn as vertical lines."""
    if not {"feature_set", "n", "C", "W", "U"} <= set(table.columns):
        raise ValueError("table must be a tolerance_table (columns feature_set, n, C, W, U)")
    names = list(dict.fromkeys(table["feature_set"])) if feature_sets is None else list(feature_sets)
    if axes is None:
        _, axes = plt.subplots(1, 3, figsize=(12, 3.4), sharey=True)
    titles = {"C": "correct", "W": "wrong", "U": "uncertain"}
    for ax, rate in zip(axes, "CWU"):
        for name in names:
            rows = table[table["feature_set"] == name].sort_values("n")
            ax.plot(rows["n"], rows[rate], marker=".", label=name)
        for n in mark:
            ax.axvline(n, color="0.6", lw=0.8, ls=":")
        ax.set(xlabel="tolerance n (standard deviations)", title=titles[rate])
    axes[0].set_ylabel("% of samples")
    axes[0].legend(fontsize=7)
    return axes


def plot_tolerance(table: pd.DataFrame, n: float = 3.0, ax=None):
    """Correct, wrong and uncertain answers (%) of eq. 8.5 at tolerance ``n``, grouped bars per
    feature set, from :func:`recoglib.loc.widgets.tolerance_table`; returns the figure (the
    chapter's slider redraws it)."""
    rows = rates_at(table, n)
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 3.4))
    x = np.arange(len(rows))
    for j, (rate, colour, name) in enumerate(
        zip("CWU", ("#55a868", "#c44e52", "#8c8c8c"), ("correct", "wrong", "uncertain"))
    ):
        ax.bar(x + (j - 1) * 0.27, rows[rate], 0.27, color=colour, label=name)
    ax.set_xticks(x, rows.index, rotation=25, ha="right", fontsize=8)
    ax.set(ylim=(0, 100), ylabel="% of samples", title=f"eq. 8.5 at n = {float(n):g}")
    ax.legend(fontsize=7)
    return ax.figure
