"""Figures of the V4 chapter: contour splits, curvedness histograms, membership map, Table 8.1 grids.

Every function draws on a given matplotlib ``Axes`` (or makes one) and returns it, with the class
colours of :data:`recoglib.plotting.CLASS_COLORS`, so the chapter's cells stay one call long.
``plot_grouped_bars`` is :func:`recoglib.plotting.plot_grouped_bars`, re-exported.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence

import cv2
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import MaxNLocator

from recoglib import rng
from recoglib.plotting import CLASS_COLORS, plot_grouped_bars  # noqa: F401  (re-exported for the chapter)
from recoglib.v4.classifier import CLASSES, decide
from recoglib.v4.curvedness import ContourSplit, curvedness_split
from recoglib.v4.explore import Viewpoint
from recoglib.v4.segmentation import segment
from recoglib.v4.views import TEST_AZIMUTH_DEG

__all__ = [
    "OUTCOME_SYMBOL",
    "REBUILT_SYMBOL",
    "plot_agreement",
    "plot_confidence",
    "plot_curvedness_histograms",
    "plot_exploration",
    "plot_grouped_bars",
    "plot_membership_map",
    "plot_slant_view",
    "plot_split",
    "plot_sweep",
    "plot_table_grid",
    "table_frame",
    "thumbnail",
]

STRAIGHT_COLOR = "#1f3b73"
CURVED_COLOR = "#d62728"


def _axes(ax, figsize=(5.0, 3.6)):
    if ax is None:
        _, ax = plt.subplots(figsize=figsize)
    return ax


def thumbnail(rgb: np.ndarray, size: int = 160, level: int = 40, margin: float = 0.12) -> np.ndarray:
    """A square crop of ``rgb`` around its bright pixels (the object), resized to ``size`` pixels."""
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"rgb must be an (H, W, 3) image, got shape {img.shape}")
    if int(size) < 8:
        raise ValueError(f"size must be at least 8 pixels, got {size}")
    bright = img.max(axis=2) > level
    if not bright.any():
        return cv2.resize(img, (int(size), int(size)), interpolation=cv2.INTER_AREA)
    rows, cols = np.flatnonzero(bright.any(axis=1)), np.flatnonzero(bright.any(axis=0))
    cy, cx = (rows[0] + rows[-1]) / 2, (cols[0] + cols[-1]) / 2
    half = (1 + 2 * margin) * max(rows[-1] - rows[0], cols[-1] - cols[0]) / 2 + 2
    pad = int(np.ceil(half)) + 1
    padded = np.pad(img, ((pad, pad), (pad, pad), (0, 0)))
    r0, c0 = int(round(cy - half)) + pad, int(round(cx - half)) + pad
    side = int(round(2 * half))
    crop = padded[r0 : r0 + side, c0 : c0 + side]
    return cv2.resize(crop, (int(size), int(size)), interpolation=cv2.INTER_AREA)


def plot_split(split: ContourSplit, ax=None, title: str | None = None) -> plt.Axes:
    """A contour's straight (dark blue) and curved (red) parts, corners as black dots, image axes."""
    ax = _axes(ax, (3.0, 3.0))
    for pts, curved in split.polylines():
        ax.plot(pts[:, 0], pts[:, 1], color=CURVED_COLOR if curved else STRAIGHT_COLOR, lw=2.2 if curved else 1.6)
    if len(split.corners):
        ax.plot(split.points[split.corners, 0], split.points[split.corners, 1], "o", color="black", ms=3.5)
    ax.set_aspect("equal")
    ax.invert_yaxis()
    ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)
    for spine in ax.spines.values():
        spine.set_visible(False)
    ax.set_title(title if title is not None else f"curvedness {split.curvedness:.2f}", fontsize=9)
    return ax


def plot_curvedness_histograms(
    values: Sequence[float], labels: Sequence[str], classifier=None, ax=None, bins: int = 40
) -> plt.Axes:
    """Histogram of curvedness indices per class, with each class's mean +- deviation if a classifier is given."""
    ax = _axes(ax, (6.4, 3.4))
    v = np.asarray(values, dtype=float)
    lab = np.asarray(labels)
    if v.shape != lab.shape:
        raise ValueError(f"values and labels must match, got {v.shape} and {lab.shape}")
    edges = np.linspace(0.0, 1.0, bins + 1)
    for k in CLASSES:
        sel = lab == k
        if sel.any():
            ax.hist(v[sel], bins=edges, color=CLASS_COLORS[k], alpha=0.75, label=f"{k} ({sel.sum()} views)")
    if classifier is not None:
        top = ax.get_ylim()[1]
        ax.set_ylim(0, top * 1.35)
        for k, mu, sd in zip(classifier.classes_, classifier.mu_, classifier.sigma_):
            ax.axvline(mu, color=CLASS_COLORS[k], lw=1.5)
            ax.axvspan(mu - sd, mu + sd, color=CLASS_COLORS[k], alpha=0.12)
            ax.text(
                float(np.clip(mu, 0.06, 0.94)),
                top * 1.32,
                f"μ = {mu:.2f}\nσ = {sd:.2f}",
                ha="center",
                va="top",
                fontsize=8,
            )
    ax.set_xlim(-0.02, 1.02)
    ax.set_xlabel("curvedness index c")
    ax.set_ylabel("training views")
    ax.legend(loc="center")
    return ax


def plot_membership_map(classifier, ax=None, n: int = 1001) -> plt.Axes:
    """Percentages p_B, p_C, p_S (thesis eq. 8.4) against c, with the answer band the rules give."""
    ax = _axes(ax, (6.4, 3.4))
    c = np.linspace(0.0, 1.0, int(n))
    p = classifier.predict_proba(c)
    for j, k in enumerate(classifier.classes_):
        ax.plot(c, 100 * p[:, j], color=CLASS_COLORS[k], label=f"$p_{{{k[0].upper()}}}$")
    ax.axhline(100 * classifier.threshold, color="black", lw=0.8, ls="--")
    ax.text(0.005, 100 * classifier.threshold + 1.5, f"{100 * classifier.threshold:.0f} %", fontsize=8)
    answers = decide(p, classifier.classes_, classifier.threshold, classifier.box_cylinder_rule)
    change = np.flatnonzero(answers[1:] != answers[:-1]) + 1
    starts = np.concatenate([[0], change])
    stops = np.concatenate([change, [len(c)]])
    for a, b in zip(starts, stops):
        ax.add_patch(Rectangle((c[a], 103), c[b - 1] - c[a], 6, color=CLASS_COLORS[answers[a]], clip_on=False))
    ax.set_ylim(0, 110)
    ax.set_xlim(0, 1)
    ax.set_xlabel("curvedness index c")
    ax.set_ylabel("class percentage (%)")
    handles = ax.get_legend_handles_labels()[0] + [
        Patch(color=CLASS_COLORS[k], label=f"answer: {k}") for k in (*CLASSES, "unclassified") if k in set(answers)
    ]
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return ax


def plot_slant_view(
    source,
    objects: Sequence,
    classifier,
    number: int = 14,
    slant_deg: float = 30.0,
    threshold_pct: float = 70.0,
    axes=None,
) -> plt.Figure:
    """One test view and the decision on it: the explorer of chapter 2 (``recoglib.widgets.explore``).

    Object ``number`` of ``objects`` seen by ``source`` (a :class:`~recoglib.v4.views.V4ViewSource`)
    from the test azimuth at elevation ``slant_deg``: its contour's straight/curved split (left)
    and, on the percentages of eq. 8.4 along the curvedness index, where the view falls and the
    answer the rules give with the class threshold ``threshold_pct`` (in percent, the thesis's
    70 %) in place of 70 %. ``classifier`` is a fitted
    :class:`~recoglib.v4.classifier.CurvednessClassifier`; it is not changed. ``axes``: two axes
    to draw on (default: a new figure). Returns the figure.
    """
    by_number = {o.number: o for o in objects}
    if number not in by_number:
        raise ValueError(f"no object number {number}; the objects are {sorted(by_number)}")
    obj = by_number[number]
    clf = copy.copy(classifier)
    clf.threshold = float(threshold_pct) / 100.0
    split = curvedness_split(segment(source.view(obj, Viewpoint(TEST_AZIMUTH_DEG, float(slant_deg))).rgb).contour)
    answer = str(clf.predict([split.curvedness])[0])
    if axes is None:
        axes = plt.subplots(1, 2, figsize=(10.5, 3.3), gridspec_kw={"width_ratios": [1, 2.4]})[1]
    left, right = axes
    plot_split(
        split, left, f"{obj.label} ({obj.shape_class})\nslant {float(slant_deg):.0f}°, c = {split.curvedness:.2f}"
    )
    plot_membership_map(clf, ax=right)
    right.axvline(split.curvedness, color="black", lw=1.5)
    right.set_title(f"threshold {float(threshold_pct):.0f} %: answer {answer}", fontsize=10, pad=14)
    return right.figure


#: Symbols of the outcomes in the Table 8.1 grids and tables (``""`` for a clean answer).
OUTCOME_SYMBOL = {"correct": "", "rescued": "+", "unclassified": "?", "wrong": "!"}
#: Symbol of a thesis cell rebuilt from a garbled transcription.
REBUILT_SYMBOL = "*"
_LETTER = {"box": "B", "cylinder": "C", "sphere": "S"}


def _cell_text(r) -> str:
    """The answer's letter and percentage (the largest one when unclassified) and the outcome symbol."""
    pct = {k: r[_LETTER[k]] for k in CLASSES}
    if not np.all(np.isfinite(list(pct.values()))):
        return "no contour"
    shown = r["answer"] if r["answer"] in pct else max(pct, key=pct.get)
    return f"{_LETTER[shown]} {pct[shown]:.0f}{OUTCOME_SYMBOL[r['outcome']]}"


def table_frame(
    df: pd.DataFrame, slants: Sequence[float] = (0.0, 30.0, 60.0, 90.0), label: str = "label"
) -> pd.DataFrame:
    """Table 8.1 as a DataFrame for display: one row per object, one column per slant.

    Each cell reads ``"B C S"`` (percent) followed by the outcome's symbol (:data:`OUTCOME_SYMBOL`:
    ``!`` wrong, ``+`` rescued by the box/cylinder rule, ``?`` unclassified) and, for a thesis
    cell rebuilt from a garbled transcription (column ``reconstructed``), :data:`REBUILT_SYMBOL`;
    ``-`` where there is no view (spheres are seen once). ``df`` needs ``label``, ``slant_deg``,
    ``B``, ``C``, ``S`` and ``outcome``.
    """
    need = {label, "slant_deg", "B", "C", "S", "outcome"}
    if not need <= set(df.columns):
        raise ValueError(f"need columns {sorted(need)}, got {list(df.columns)}")
    rows = {}
    for name, g in df.groupby(label, sort=False):
        cells = {}
        for s in slants:
            row = g[g["slant_deg"] == s]
            if row.empty:
                cells[f"{s:.0f}°"] = "-"
                continue
            r = row.iloc[0]
            if not np.isfinite(r["B"]):
                cells[f"{s:.0f}°"] = "no contour"
                continue
            rebuilt = REBUILT_SYMBOL if bool(r.get("reconstructed", False)) else ""
            bcs = f"{r['B']:.1f} {r['C']:.1f} {r['S']:.1f}"
            cells[f"{s:.0f}°"] = f"{bcs} {OUTCOME_SYMBOL[r['outcome']]}{rebuilt}".strip()
        rows[str(name)] = cells
    out = pd.DataFrame.from_dict(rows, orient="index")
    out.index.name = "object"
    return out


def plot_table_grid(
    df: pd.DataFrame,
    ax=None,
    title: str | None = None,
    slants: Sequence[float] = (0.0, 30.0, 60.0, 90.0),
    label: str = "label",
    legend: bool = True,
) -> plt.Axes:
    """Table 8.1 as a coloured grid: a cell per object and slant, coloured by the answer the rules give.

    Each cell shows the answered class's letter and percentage (the largest class when the view
    is unclassified) and the outcome's symbol (:data:`OUTCOME_SYMBOL`); a thesis cell rebuilt from
    a garbled transcription (column ``reconstructed``) is hatched and marked
    :data:`REBUILT_SYMBOL`, and one whose printed mark differs from the rules' (column
    ``mark_by_rule`` beside ``mark``) gets a black frame. ``df`` needs ``label``, ``slant_deg``,
    ``B``, ``C``, ``S``, ``answer`` and ``outcome``. ``legend`` adds a key below the grid.
    """
    need = {label, "slant_deg", "B", "C", "S", "answer", "outcome"}
    if not need <= set(df.columns):
        raise ValueError(f"need columns {sorted(need)}, got {list(df.columns)}")
    names = list(dict.fromkeys(df[label]))
    ax = _axes(ax, (4.2, 0.32 * len(names) + 1.0))
    framed = rebuilt_any = False
    for i, name in enumerate(names):
        g = df[df[label] == name]
        for j, s in enumerate(slants):
            row = g[g["slant_deg"] == s]
            if row.empty:
                ax.add_patch(Rectangle((j, i), 1, 1, facecolor="white", edgecolor="#dddddd"))
                continue
            r = row.iloc[0]
            rebuilt = bool(r.get("reconstructed", False))
            ax.add_patch(
                Rectangle(
                    (j, i),
                    1,
                    1,
                    facecolor=CLASS_COLORS[r["answer"]],
                    alpha=0.55,
                    edgecolor="white",
                    hatch="///" if rebuilt else None,
                )
            )
            if "mark_by_rule" in r.index and r["mark_by_rule"] != r["mark"]:
                ax.add_patch(Rectangle((j + 0.04, i + 0.06), 0.92, 0.88, fill=False, edgecolor="black", lw=1.4))
                framed = True
            rebuilt_any |= rebuilt
            ax.text(
                j + 0.5,
                i + 0.5,
                _cell_text(r) + (REBUILT_SYMBOL if rebuilt else ""),
                ha="center",
                va="center",
                fontsize=8,
                fontweight="bold" if r["outcome"] == "wrong" else "normal",
            )
    ax.set_xlim(0, len(slants))
    ax.set_ylim(len(names), 0)
    ax.set_xticks(np.arange(len(slants)) + 0.5, [f"{s:.0f}°" for s in slants])
    ax.set_xlabel("slant (deg)")
    ax.set_yticks(np.arange(len(names)) + 0.5, names, fontsize=8)
    ax.tick_params(length=0)
    ax.grid(False)
    for side in ("top", "right", "left", "bottom"):
        ax.spines[side].set_visible(False)
    if title:
        ax.set_title(title)
    if legend:
        handles = [
            Patch(facecolor=CLASS_COLORS[k], alpha=0.55, label=f"answer: {k}") for k in (*CLASSES, "unclassified")
        ]
        handles += [
            Patch(facecolor="white", edgecolor="white", label=f"{sym}  {o}") for o, sym in OUTCOME_SYMBOL.items() if sym
        ]
        if rebuilt_any:
            handles.append(
                Patch(
                    facecolor="white",
                    edgecolor="grey",
                    hatch="///",
                    label=f"{REBUILT_SYMBOL}  rebuilt from a garbled transcription",
                )
            )
        if framed:
            handles.append(Patch(fill=False, edgecolor="black", label="printed mark differs from the rules'"))
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=2, fontsize=8, frameon=False)
    return ax


def plot_sweep(sweep: pd.DataFrame, classifier=None, axes=None) -> np.ndarray:
    """Curvedness against camera elevation, one panel per true class, one labelled curve per object.

    Training objects are solid lines, test objects dashed; the bands are the training classes'
    mean +- deviation (shaded in each class's colour, named in the first panel's legend).
    Returns the array of axes.
    """
    need = {"label", "slant_deg", "curvedness", "shape_class", "set"}
    if not need <= set(sweep.columns):
        raise ValueError(f"need columns {sorted(need)}, got {list(sweep.columns)}")
    classes = [k for k in CLASSES if k in set(sweep["shape_class"])]
    if axes is None:
        _, axes = plt.subplots(1, len(classes), figsize=(6.2 * len(classes), 4.0), sharey=True, squeeze=False)
        axes = axes[0]
    axes = np.atleast_1d(axes)
    for ax, k in zip(axes, classes):
        if classifier is not None:
            for kk, mu, sd in zip(classifier.classes_, classifier.mu_, classifier.sigma_):
                ax.axhspan(mu - sd, mu + sd, color=CLASS_COLORS[kk], alpha=0.12, label=f"{kk} band (μ ± σ)")
        part = sweep[sweep["shape_class"] == k]
        for n, (name, g) in enumerate(part.groupby("label", sort=False)):
            g = g.sort_values("slant_deg")
            ax.plot(
                g["slant_deg"],
                g["curvedness"],
                color=plt.get_cmap("tab10")(n % 10),
                ls="-" if g["set"].iloc[0] == "train" else "--",
                marker="o",
                ms=3,
                lw=1.4,
                label=f"{name} ({g['set'].iloc[0]})",
            )
        ax.set_xlabel("camera elevation (deg)")
        ax.set_xticks(np.arange(0, 91, 10))
        ax.set_ylim(-0.03, 1.05)
        ax.set_title(f"{k} objects")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=8, ncol=3)
    axes[0].set_ylabel("curvedness index c")
    return axes


def plot_confidence(groups: Mapping[str, tuple[np.ndarray, np.ndarray]], ax=None, seed: int = 0) -> plt.Axes:
    """Confidence (largest class probability) of each view, per group, green when right and red when wrong.

    ``groups`` maps a name to ``(confidence, correct)`` arrays; the accuracy and the mean
    confidence are written above each group. Horizontal jitter is drawn from ``seed``.
    """
    ax = _axes(ax, (6.4, 3.6))
    g = rng(seed)
    for i, (name, (conf, correct)) in enumerate(groups.items()):
        conf = np.asarray(conf, dtype=float)
        correct = np.asarray(correct, dtype=bool)
        if conf.shape != correct.shape:
            raise ValueError(f"group {name!r}: confidence and correct differ in shape")
        x = i + g.uniform(-0.25, 0.25, conf.size)
        ax.scatter(x[correct], 100 * conf[correct], s=12, color="#2ca02c", alpha=0.7, label="right" if i == 0 else None)
        ax.scatter(
            x[~correct], 100 * conf[~correct], s=16, color="#d62728", marker="x", label="wrong" if i == 0 else None
        )
        ax.text(
            i,
            103,
            f"acc {100 * correct.mean():.0f} %\nconf {100 * conf.mean():.0f} %",
            ha="center",
            va="bottom",
            fontsize=8,
        )
    ax.set_xticks(range(len(groups)), list(groups), fontsize=9)
    ax.set_ylim(30, 115)
    ax.set_ylabel("confidence of the answer, %")
    ax.legend(loc="lower left")
    return ax


def plot_exploration(explored: pd.DataFrame, ax=None) -> plt.Axes:
    """Moves made by each exploration, coloured by the final answer, the outcome written on the bar."""
    need = {"label", "start_slant_deg", "moves", "answer", "outcome"}
    if not need <= set(explored.columns):
        raise ValueError(f"need columns {sorted(need)}, got {list(explored.columns)}")
    ax = _axes(ax, (6.4, 3.2))
    names = [f"{r.label} @ {r.start_slant_deg:.0f}°" for r in explored.itertuples()]
    ax.bar(range(len(names)), explored["moves"], color=[CLASS_COLORS[a] for a in explored["answer"]])
    for i, r in enumerate(explored.itertuples()):
        ax.text(i, r.moves + 0.05, r.outcome, ha="center", va="bottom", fontsize=8, rotation=90)
    ax.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=8)
    ax.set_ylabel("exploratory moves")
    ax.set_xlabel("view left unclassified (object @ starting elevation)")
    ax.set_ylim(0, max(1, int(explored["moves"].max()) if len(explored) else 1) + 1.2)
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(
        handles=[Patch(color=CLASS_COLORS[k], label=k) for k in dict.fromkeys(explored["answer"])],
        title="final answer",
        loc="upper left",
    )
    return ax


def plot_agreement(summary: pd.DataFrame, total: int, ax=None) -> plt.Axes:
    """Cells of Table 8.1 that end as the thesis's, per slant, for each rebuilt table (stacked bars).

    ``summary`` from :func:`recoglib.v4.protocol.agreement_summary`; ``total`` is the number of
    thesis cells (66), drawn as a dotted line.
    """
    cols = [c for c in summary.columns if c.startswith("same at ")]
    if not cols:
        raise ValueError(f"summary needs 'same at ...' columns, got {list(summary.columns)}")
    ax = _axes(ax, (6.4, 3.4))
    left = np.zeros(len(summary))
    y = np.arange(len(summary))
    for j, c in enumerate(cols):
        vals = summary[c].to_numpy(dtype=float)
        ax.barh(y, vals, left=left, color=plt.get_cmap("Blues")(0.35 + 0.18 * j), label=c.replace("same at ", ""))
        left += vals
    for i, v in enumerate(left):
        ax.text(v + 0.6, i, f"{v:.0f}", va="center", fontsize=9)
    ax.axvline(total, color="black", ls=":", lw=1)
    ax.set_yticks(y, list(summary.index))
    ax.invert_yaxis()
    ax.set_xlim(0, total * 1.08)
    ax.set_xlabel(f"cells whose outcome is the thesis's (of {total})")
    ax.legend(title="slant", loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=len(cols))
    return ax
