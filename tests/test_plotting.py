import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
import pytest

from recoglib import plotting


def test_paper_vs_ours_skips_missing_paper_values():
    ax = plotting.paper_vs_ours(["a", "b", "c"], [10.0, np.nan, 30.0], [11.0, 20.0, 29.0])
    heights = sorted(round(p.get_height(), 6) for p in ax.patches)
    assert heights == [10.0, 11.0, 20.0, 29.0, 30.0]


def test_paper_vs_ours_rejects_mismatched_lengths():
    with pytest.raises(ValueError, match="same length"):
        plotting.paper_vs_ours(["a", "b"], [1.0], [1.0, 2.0])


def test_image_grid_shapes_and_errors():
    fig = plotting.image_grid([np.zeros((4, 6, 3), np.uint8)] * 5, ["t"] * 5, ncols=2)
    assert len(fig.axes) == 6
    with pytest.raises(ValueError, match="titles"):
        plotting.image_grid([np.zeros((4, 4))], ["a", "b"])
    with pytest.raises(ValueError, match="at least one"):
        plotting.image_grid([])


def test_use_style_sets_grid():
    plotting.use_style()
    assert matplotlib.rcParams["axes.grid"] is True


def test_a_table_for_readers_has_no_missing_values_and_shows_integers_as_integers():
    table = pd.DataFrame(
        {"n": [1.0, 2.0, np.nan], "x": [0.5, np.nan, 1.5], "s": ["a", None, "c"], "i": pd.array([1, None, 3], "Int64")},
        index=["p", "q", "r"],
    )
    shown = plotting.table_for_reader(table)
    assert (
        shown.loc["r", "n"] == "–" and shown.loc["p", "n"] == 1 and isinstance(shown.loc["p", "n"], (int, np.integer))
    )
    assert shown.loc["q", "x"] == "–" and shown.loc["q", "s"] == "–" and shown.loc["q", "i"] == "–"
    assert list(shown.index) == ["p", "q", "r"] and list(shown.columns) == ["n", "x", "s", "i"]
    assert not shown.isna().any().any() and table["x"].isna().sum() == 1  # the original is untouched
    series = plotting.table_for_reader(pd.Series([np.nan, 2.5], name="error (g)"), missing="not weighed")
    assert series.tolist() == ["not weighed", 2.5] and series.name == "error (g)"
    with pytest.raises(TypeError, match="table must be a pandas DataFrame"):
        plotting.table_for_reader([1, 2])
