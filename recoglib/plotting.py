"""The book's shared figure style, so that every chapter's plots look alike.

Call :func:`use_style` once at the top of a chapter. Class colours are fixed across chapters
(:data:`CLASS_COLORS`: a box is always the same blue), and :func:`paper_vs_ours` draws the
"paper beside ours" bar charts that close most chapters, :func:`plot_grouped_bars` any table
of numbers as grouped bars (one group per row, one bar per column) and :func:`image_grid` a
grid of images.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

#: Colours of the V4 shape classes (box, cylinder, sphere) and of the reject answer.
CLASS_COLORS = {
    "box": "#1f77b4",
    "cylinder": "#ff7f0e",
    "sphere": "#2ca02c",
    "unclassified": "#7f7f7f",
}

#: Width (inches) of the book's page column at the style's 100 dpi (688 px at 1280 px screen width):
#: a figure this wide is shown at its natural size, so its 7-point labels render at about 10 px;
#: wider, the browser shrinks it (tests/test_browser.py fails a figure shown under 60 % of its width).
COLUMN_WIDTH_IN = 6.8

#: Colours of the two sides of every comparison with a source paper.
PAPER_COLOR = "#9e9e9e"
OURS_COLOR = "#c44e52"

_STYLE = {
    "figure.figsize": (6.4, 4.0),
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "legend.frameon": False,
    "image.cmap": "viridis",
    "font.family": "DejaVu Sans",
}


def use_style() -> None:
    """Set the book's matplotlib style (grid, no top/right spines, fixed sizes and font)."""
    mpl.rcParams.update(_STYLE)


def paper_vs_ours(
    labels: Sequence[str],
    paper: Sequence[float],
    ours: Sequence[float],
    *,
    ylabel: str = "%",
    title: str | None = None,
    ax: plt.Axes | None = None,
) -> plt.Axes:
    """Grouped bars: the source paper's value beside ours for each label.

    ``paper`` may contain NaN where the paper gives no number; that bar is left out.
    """
    paper_arr = np.asarray(paper, dtype=float)
    ours_arr = np.asarray(ours, dtype=float)
    if not (len(labels) == paper_arr.size == ours_arr.size):
        raise ValueError(
            f"labels, paper and ours must have the same length, got {len(labels)}, {paper_arr.size}, {ours_arr.size}"
        )
    if ax is None:
        _, ax = plt.subplots(figsize=(max(4.0, 0.9 * len(labels) + 2.0), 3.6))
    x = np.arange(len(labels))
    width = 0.38
    known = ~np.isnan(paper_arr)
    ax.bar(x[known] - width / 2, paper_arr[known], width, label="paper", color=PAPER_COLOR)
    ax.bar(x + width / 2, ours_arr, width, label="ours", color=OURS_COLOR)
    ax.set_xticks(x, labels, rotation=30 if max(map(len, labels), default=0) > 8 else 0, ha="right")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.legend()
    return ax


def image_grid(
    images: Sequence[np.ndarray], titles: Sequence[str] | None = None, *, ncols: int = 4, size: float = 2.4
) -> plt.Figure:
    """Show images in a grid without axes; ``titles`` (optional) label each panel."""
    if len(images) == 0:
        raise ValueError("image_grid needs at least one image")
    if titles is not None and len(titles) != len(images):
        raise ValueError(f"got {len(images)} images but {len(titles)} titles")
    if ncols < 1:
        raise ValueError(f"ncols must be at least 1, got {ncols}")
    ncols = min(ncols, len(images))
    nrows = int(np.ceil(len(images) / ncols))
    first = np.asarray(images[0])
    aspect = first.shape[0] / first.shape[1]
    fig, axes = plt.subplots(nrows, ncols, figsize=(size * ncols, size * aspect * nrows + 0.3 * nrows), squeeze=False)
    for i, ax in enumerate(axes.flat):
        ax.axis("off")
        if i < len(images):
            img = np.asarray(images[i])
            ax.imshow(img, cmap=None if img.ndim == 3 else "gray")
            if titles is not None:
                ax.set_title(titles[i], fontsize=9)
    fig.tight_layout()
    return fig


def plot_grouped_bars(
    table: pd.DataFrame, ax=None, ylabel: str = "%", title: str | None = None, colors: Sequence[str] | None = None
) -> plt.Axes:
    """Grouped bars: one group per row of ``table``, one bar per column, the value written on top.

    The y axis starts at 0 and reaches at least 100 (the tables are percentages); ``colors``
    (default: grey, red, blue, green -- the paper first, ours second) colours the columns.
    """
    if not isinstance(table, pd.DataFrame) or table.empty:
        raise ValueError("table must be a non-empty DataFrame")
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 3.4))
    n = table.shape[1]
    width = 0.8 / n
    x = np.arange(len(table))
    palette = list(colors) if colors is not None else ["#9e9e9e", "#c44e52", "#4c72b0", "#55a868"][:n]
    for j, col in enumerate(table.columns):
        vals = table[col].to_numpy(dtype=float)
        bars = ax.bar(x + (j - (n - 1) / 2) * width, vals, width, label=str(col), color=palette[j % len(palette)])
        for b, v in zip(bars, vals):
            ax.text(b.get_x() + b.get_width() / 2, v + 1, f"{v:.0f}", ha="center", va="bottom", fontsize=8)
    ax.set_xticks(x, [str(i) for i in table.index])
    ax.set_ylabel(ylabel)
    ax.set_ylim(0, max(100.0, float(np.nanmax(table.to_numpy(dtype=float)))) * 1.12)
    if title:
        ax.set_title(title)
    ax.legend(loc="lower left")
    return ax


def table_for_reader(table: pd.DataFrame | pd.Series, missing: str = "–") -> pd.DataFrame | pd.Series:
    """A copy of ``table`` as a chapter shows it: every missing value (NaN, None, ``pd.NA``, NaT)
    written as ``missing`` (a dash unless a word says more), and whole-number float columns shown
    as integers. Compute with the original; show this one."""
    if not isinstance(table, (pd.DataFrame, pd.Series)):
        raise TypeError(f"table must be a pandas DataFrame or Series, got {type(table).__name__}")
    if not isinstance(missing, str):
        raise TypeError(f"missing must be a string, got {type(missing).__name__}")
    frame = table.to_frame() if isinstance(table, pd.Series) else table
    out = {}
    for name, col in frame.items():
        values = col.dropna()
        if pd.api.types.is_float_dtype(col) and len(values) and np.all(np.equal(np.mod(values, 1), 0)):
            col = col.astype("Int64")
        out[name] = col.astype(object).where(col.notna(), missing)
    shown = pd.DataFrame(out, index=frame.index)
    shown.columns = frame.columns
    return shown.iloc[:, 0].rename(table.name) if isinstance(table, pd.Series) else shown
