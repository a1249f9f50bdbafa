"""Summaries and figures of chapter 8 (Madry et al. 2012): Table II, Fig. 8 (rate against unknown
views), Fig. 9 (confusion matrices), Fig. 10 (cue combinations and integration methods), the learnt
weights of eq. 2, segmentation overlays, and the natural scenes' rates by segmentation outcome and
by cue. Every function takes the stored (or live) result tables of
:mod:`recoglib.cues.reproduce`."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from recoglib.cues.catalogue import CUE_CATEGORIES
from recoglib.cues.dataset import DESCRIPTORS
from recoglib.evaluation import confusion_table

__all__ = [
    "CLEAN_PRECISION",
    "CLEAN_RECALL",
    "SEGMENT_OUTCOMES",
    "confusion_matrix",
    "fusion_weights",
    "mask_overlay",
    "plot_confusions",
    "plot_integration_methods",
    "plot_rate_vs_unknown",
    "plot_scene_rates",
    "rate_by_segment",
    "rate_summary",
    "scene_cue_rates",
    "segment_outcomes",
]

#: A scene candidate is "clean" when it holds one object, at least this share of its pixels are
#: the object's (precision) and it keeps at least :data:`CLEAN_RECALL` of the object's pixels.
CLEAN_PRECISION = 0.9
#: See :data:`CLEAN_PRECISION`.
CLEAN_RECALL = 0.7
#: What the segmentation made of a scored object (:func:`segment_outcomes`), first match wins.
SEGMENT_OUTCOMES = ("merged with a neighbour", "table included", "split or partly lost", "clean")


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


def segment_outcomes(candidates: pd.DataFrame) -> pd.Series:
    """What the segmentation made of each scored candidate of the natural scenes.

    Parameters
    ----------
    candidates
        Rows of ``cues_scenes`` matched to an object, with the score vocabulary of
        :mod:`recoglib.scenes`: ``objects_per_candidate``, ``precision``, ``recall``.

    Returns
    -------
    pandas.Series
        One of :data:`SEGMENT_OUTCOMES` per row, the first that holds: "merged with a neighbour"
        (more than one object in the candidate), "table included" (precision under
        :data:`CLEAN_PRECISION`), "split or partly lost" (recall under :data:`CLEAN_RECALL`), else
        "clean".
    """
    missing = sorted({"objects_per_candidate", "precision", "recall"} - set(candidates.columns))
    if missing:
        raise ValueError(f"candidates lacks the score columns {missing}")
    outcome = np.select(
        [
            candidates["objects_per_candidate"] > 1,
            candidates["precision"] < CLEAN_PRECISION,
            candidates["recall"] < CLEAN_RECALL,
        ],
        list(SEGMENT_OUTCOMES[:3]),
        SEGMENT_OUTCOMES[3],
    )
    return pd.Series(outcome, index=candidates.index, name="segment")


def rate_by_segment(found: pd.DataFrame) -> pd.DataFrame:
    """The fixated objects' categorisation rate by :func:`segment_outcomes`: columns ``objects``
    and ``rate`` (%, one decimal), one row per outcome that occurs (``found`` needs ``correct``)."""
    by = found.assign(segment=segment_outcomes(found)).groupby("segment")
    out = by.agg(objects=("correct", "size"), rate=("correct", "mean"))
    out["rate"] = (100 * out["rate"]).round(1)
    return out


def scene_cue_rates(scored: pd.DataFrame, view_rates: pd.Series, database: pd.Series) -> pd.DataFrame:
    """Each cue's rate (%) on the database and in the scenes, from one overview image and fixated.

    Parameters
    ----------
    scored
        The ``cues_scenes`` rows matched to an object, with ``view`` (``"overview"`` or
        ``"fixated"``), ``category`` and ``predicted_<cue>`` for each cue of ``DESCRIPTORS``.
    view_rates
        The best integration's rate (%) per view (index ``"overview"``, ``"fixated"``).
    database
        The database rates (%) at Setup-50: one per cue of ``DESCRIPTORS`` and ``"best integration"``.

    Returns
    -------
    pandas.DataFrame
        Index the cues and ``"best integration"``; columns ``"database, Setup-50"``, ``"scenes,
        overview image"``, ``"scenes, fixated"``; rounded to one decimal.
    """
    rows = [*DESCRIPTORS, "best integration"]
    missing = [r for r in rows if r not in database.index]
    if missing:
        raise ValueError(f"database lacks the rates of {missing}")
    columns = {"database, Setup-50": [float(database[r]) for r in rows]}
    for view, name in (("overview", "scenes, overview image"), ("fixated", "scenes, fixated")):
        g = scored[scored["view"] == view]
        per_cue = [100 * float((g[f"predicted_{d}"] == g["category"]).mean()) for d in DESCRIPTORS]
        columns[name] = [*per_cue, float(view_rates[view])]
    return pd.DataFrame(columns, index=rows).round(1)


def plot_scene_rates(by_segment: pd.DataFrame, cue_rates: pd.DataFrame):
    """Two panels: (a) the fixated rate by segmentation outcome (:func:`rate_by_segment`, each bar
    labelled with its number of objects), (b) each cue on the database and in the scenes
    (:func:`scene_cue_rates`). Returns the figure."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [1, 1.6]})
    ax1.barh(by_segment.index, by_segment["rate"], color="#4c72b0")
    for y, (n, r) in enumerate(zip(by_segment["objects"], by_segment["rate"])):
        ax1.text(r + 1, y, f"{n} object{'s' * (n != 1)}", va="center", fontsize=8)
    ax1.set_xlim(0, 118)
    ax1.set_xlabel("categorisation rate, fixated (%)")
    ax1.set_title("(a) by what the segmentation made of the object", fontsize=9)
    cue_rates.plot.bar(ax=ax2, rot=20, color=["#999999", "#dd8452", "#4c72b0"])
    ax2.set_ylabel("categorisation rate (%)")
    ax2.set_ylim(0, 100)
    ax2.legend(fontsize=8)
    ax2.set_title("(b) each cue on the database and in the scenes", fontsize=9)
    fig.tight_layout()
    return fig
