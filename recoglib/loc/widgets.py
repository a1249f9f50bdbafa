"""The LOC chapter's slider over the tolerance ``n`` of eq. 8.5.

:func:`tolerance_table` computes the correct / wrong / uncertain rates of eq. 8.5 for every feature
set and every ``n`` of a grid, from one cross-validated deviation matrix per feature set
(:func:`recoglib.loc.evaluation.rates_over_n`); :func:`tolerance_slider` is an ipywidgets slider
over that grid that shows the rates at the chosen ``n``. The table is computed before the slider
is built, so moving it costs nothing, and the book, which has no kernel, shows the same numbers
as a figure (:func:`recoglib.loc.figures.plot_rates_over_n`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from recoglib.loc.evaluation import rates_over_n
from recoglib.loc.samples import FEATURE_SETS

__all__ = ["TOLERANCE_GRID", "rates_at", "tolerance_slider", "tolerance_table"]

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


def rates_at(table: pd.DataFrame, n: float) -> pd.DataFrame:
    """The rows of :func:`tolerance_table` at tolerance ``n``, one per feature set, rounded to 0.1 %."""
    if not {"feature_set", "n", "C", "W", "U"} <= set(table.columns):
        raise ValueError("table must be a tolerance_table (columns feature_set, n, C, W, U)")
    rows = table[np.isclose(table["n"], float(n))]
    if rows.empty:
        raise ValueError(f"n = {float(n)} is not in the table's grid {sorted(set(table['n']))}")
    return rows.set_index("feature_set")[["C", "W", "U"]].round(1)


def tolerance_slider(table: pd.DataFrame, value: float = 3.0):
    """An ipywidgets box: a slider over the table's ``n`` and the :func:`rates_at` table below it,
    redrawn as the slider moves."""
    import ipywidgets as widgets

    grid = sorted(float(n) for n in set(table["n"]))
    if not any(np.isclose(value, grid)):
        raise ValueError(f"value must be one of the table's n {grid}, got {float(value)}")
    slider = widgets.SelectionSlider(
        options=[(f"{n:g}", n) for n in grid],
        value=grid[int(np.argmin(np.abs(np.asarray(grid) - value)))],
        description="n",
        continuous_update=True,
    )
    out = widgets.Output()

    def show(_change=None):
        out.outputs = ()
        out.append_display_data(rates_at(table, slider.value))

    slider.observe(show, names="value")
    show()
    return widgets.VBox([slider, out])
