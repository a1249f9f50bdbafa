"""Summaries and figures of chapter 8 (Madry et al. 2012): Table II, Fig. 8 (rate against unknown
views), Fig. 9 (confusion matrices), Fig. 10 (cue combinations and integration methods), the learnt
weights of eq. 2, and segmentation overlays. Every function takes the stored (or live) result tables of
:mod:`recoglib.cues.reproduce`."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from recoglib.cues.catalogue import CUE_CATEGORIES
from recoglib.cues.dataset import DESCRIPTORS
from recoglib.evaluation import confusion_table

__all__ = [
    "confusion_matrix",
    "fusion_weights",
    "mask_overlay",
    "plot_confusions",
    "plot_integration_methods",
    "plot_rate_vs_unknown",
    "rate_summary",
]


def rate_summary(rates: pd.DataFrame, setup: int | None = 4) -> pd.DataFrame:
    """Mean and standard deviation over repetitions of each method's rate (at Setup-``setup``, or
    per setup when ``setup`` is None); columns ``rate``, ``sigma``, ``kind``, ``cues``, ``rule``."""
    df = rates if setup is None else rates[rates["setup"] == setup]
    keys = ["method"] if setup is not None else ["setup", "method"]
    g = df.groupby(keys, sort=False)
    out = g.agg(
        rate=("rate", "mean"),
        sigma=("rate", lambda r: float(np.std(r, ddof=0))),
        kind=("kind", "first"),
        cues=("cues", "first"),
        rule=("rule", "first"),
        repetitions=("rate", "size"),
    )
    return out


def fusion_weights(rates: pd.DataFrame, method: str, setup: int = 4) -> pd.DataFrame:
    """The weights :math:`w_i` of eq. 2 that a linear integration learnt in each repetition (the
    rates table's ``weights`` column, one weight per cue, searched on the integration validation
    set): one row per repetition (index ``repetition``), one column per cue of ``method``.

    The weights do not depend on the setup (they are fitted once per repetition); ``setup`` only
    picks the rows read.

    Raises
    ------
    ValueError
        If ``rates`` has no row of ``method`` at that setup, or ``method`` is not a linear
        integration (a single cue or an evidence SVM has no weights).
    """
    r = rates[(rates["method"] == method) & (rates["setup"] == setup)]
    if r.empty:
        raise ValueError(f"no rates of method {method!r} at setup {setup}")
    if (r["kind"] != "linear").any():
        raise ValueError(f"method must be a linear integration (one weight per cue), got {method!r}")
    cues = str(r["cues"].iloc[0]).split("+")
    w = [[float(x) for x in str(text).split()] for text in r["weights"]]
    if any(len(row) != len(cues) for row in w):
        raise ValueError(f"the weights of {method!r} do not give one weight per cue {cues}, got {list(r['weights'])}")
    return pd.DataFrame(np.array(w), index=pd.Index(r["repetition"].to_numpy(int), name="repetition"), columns=cues)


def plot_rate_vs_unknown(rates: pd.DataFrame, methods=DESCRIPTORS, ax=None, labels=None):
    """Fig. 8: mean rate (with one standard deviation) against the number of unknown test views."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 3.8))
    s = rate_summary(rates, None).reset_index()
    for i, m in enumerate(methods):
        r = s[s["method"] == m].sort_values("setup")
        ax.errorbar(
            r["setup"], r["rate"], yerr=r["sigma"], marker="o", capsize=3, label=m if labels is None else labels[i]
        )
    ax.set_xlabel("unknown test views (of 8)")
    ax.set_ylabel("categorisation rate (%)")
    ax.set_xticks(range(9))
    ax.legend(ncol=2)
    return ax


def confusion_matrix(predictions: pd.DataFrame, method: str, categories=CUE_CATEGORIES) -> pd.DataFrame:
    """Row-normalised confusion matrix (%) of ``method`` over all repetitions (rows: true category,
    columns: predicted category; :func:`recoglib.evaluation.confusion_table` with ``percent=True``)."""
    p = predictions[predictions["method"] == method]
    if p.empty:
        raise ValueError(f"no predictions of method {method!r}")
    cats = [c for c in categories if c in set(p["true"])]
    return confusion_table(p["true"], p["predicted"], labels=cats, reject=False, percent=True)


def plot_confusions(predictions: pd.DataFrame, methods, titles=None, categories=CUE_CATEGORIES):
    """Fig. 9: the confusion matrices of ``methods`` side by side."""
    n = len(methods)
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.9), squeeze=False)
    for i, (m, ax) in enumerate(zip(methods, axes[0])):
        cm = confusion_matrix(predictions, m, categories)
        im = ax.imshow(cm.to_numpy(), vmin=0, vmax=100, cmap="viridis")
        ax.set_xticks(range(len(cm)), [c.replace("_", " ") for c in cm.columns], rotation=90, fontsize=7)
        ax.set_yticks(range(len(cm)), [c.replace("_", " ") for c in cm.index] if i == 0 else [], fontsize=7)
        ax.set_title(m if titles is None else titles[i], fontsize=9)
        ax.set_xlabel("predicted category", fontsize=8)
        if i == 0:
            ax.set_ylabel("true category", fontsize=8)
        ax.grid(False)
    fig.colorbar(im, ax=list(axes[0]), shrink=0.8, label="share of the true category's views (%)")
    return fig


def plot_integration_methods(table: pd.DataFrame, ax=None, title=None):
    """Fig. 10: horizontal bars of mean rate (with sigma) for the rows of ``table`` (index: label)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 0.32 * len(table) + 1.2))
    y = np.arange(len(table))
    ax.barh(y, table["rate"], xerr=table["sigma"], capsize=2, color="#4c72b0")
    ax.set_yticks(y, table.index, fontsize=8)
    ax.invert_yaxis()
    lo = max(0.0, float((table["rate"] - table["sigma"]).min()) - 5.0)
    ax.set_xlim(lo, 100)
    ax.set_xlabel("categorisation rate at Setup-50 (%)")
    if title:
        ax.set_title(title)
    return ax


def mask_overlay(rgb: np.ndarray, mask: np.ndarray, truth: np.ndarray | None = None) -> np.ndarray:
    """The image with the segmentation's pixels tinted green, and (if ``truth`` is given) the
    object's pixels the segmentation missed tinted red and the pixels it took in that are not the
    object's tinted blue."""
    out = rgb.astype(float).copy()
    m = np.asarray(mask, bool)
    out[m] = 0.5 * out[m] + 0.5 * np.array([40, 200, 40])
    if truth is not None:
        t = np.asarray(truth, bool)
        out[t & ~m] = 0.4 * out[t & ~m] + 0.6 * np.array([230, 30, 30])
        out[m & ~t] = 0.4 * out[m & ~t] + 0.6 * np.array([30, 60, 230])
    return out.astype(np.uint8)
