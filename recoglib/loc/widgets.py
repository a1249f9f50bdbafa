"""The LOC chapter's slider over the tolerance ``n`` of eq. 8.5.

:func:`tolerance_table` computes the correct / wrong / uncertain rates of eq. 8.5 for every feature
set and every ``n`` of a grid, from one cross-validated deviation matrix per feature set
(:func:`recoglib.loc.evaluation.rates_over_n`); :func:`tolerance_slider` is an ipywidgets slider
over that grid (:func:`recoglib.widgets.explore`) whose figure, the rates at the chosen ``n``
(:func:`recoglib.loc.figures.plot_tolerance`), is redrawn as it moves. The table is computed
before the slider is built, so moving it only redraws; the book, which has no kernel, shows the
same function at a few values of ``n`` and the rates against ``n``
(:func:`recoglib.loc.figures.plot_rates_over_n`).
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from recoglib.loc.evaluation import rates_over_n
from recoglib.loc.figures import plot_tolerance
from recoglib.loc.samples import FEATURE_SETS

__all__ = ["TOLERANCE_GRID", "tolerance_slider", "tolerance_table"]

TOLERANCE_GRID = tuple(float(n) for n in np.round(np.arange(1.0, 4.01, 0.25), 2))
"""The values of ``n`` the slider offers: 1 to 4 in steps of 0.25 (the thesis's 2 and 3 among them)."""


def tolerance_table(samples: pd.DataFrame, ns=TOLERANCE_GRID, feature_sets=None, folds: int = 5, seed: int = 0):
    """Long table ``(feature_set, n, C, W, U)``: eq. 8.5's rates (percent) for every feature set
    (default: the five of Table 8.2) and every ``n`` in ``ns``, cross-validated as Table 8.2."""
    feature_sets = FEATURE_SETS if feature_sets is None else dict(feature_sets)
    if not feature_sets:
        raise ValueError("feature_sets must name at least one feature set")
    parts = [
        rates_over_n(samples, feats, ns, folds, seed).assign(feature_set=name) for name, feats in feature_sets.items()
    ]
    return pd.concat(parts, ignore_index=True)[["feature_set", "n", "C", "W", "U"]]


def tolerance_slider(table: pd.DataFrame, value: float = 3.0):
    """A :func:`recoglib.widgets.explore` slider over the table's grid of ``n`` (evenly spaced)
    above :func:`recoglib.loc.figures.plot_tolerance` at the chosen ``n``, starting at ``value``."""
    import ipywidgets as widgets

    from recoglib.widgets import explore

    grid = np.array(sorted(float(n) for n in set(table["n"])))
    if len(grid) < 2 or not np.allclose(np.diff(grid), grid[1] - grid[0]):
        raise ValueError(f"the table's n must be at least two evenly spaced values, got {grid.tolist()}")
    if not np.isclose(grid, value).any():
        raise ValueError(f"value must be one of the table's n {grid.tolist()}, got {float(value)}")
    slider = widgets.FloatSlider(
        value=float(value), min=float(grid[0]), max=float(grid[-1]), step=float(grid[1] - grid[0]), description="n"
    )
    return explore(functools.partial(plot_tolerance, table), n=slider)
