"""The CT explorer (recoglib.openended.widgets): decisions at any CT from one leave-one-out pass."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from recoglib.evaluation import open_set_counts, threshold_rule, threshold_sweep
from recoglib.openended import (
    UNKNOWN,
    ct_explorer,
    ct_figure,
    leave_one_out_nearest,
    leave_one_out_predictions,
    plot_ct_decisions,
)


@pytest.fixture
def database():
    g = np.random.default_rng(0)
    labels = np.array(["a"] * 6 + ["b"] * 6 + [UNKNOWN] * 3, dtype=object)
    centres = {"a": 0.0, "b": 1.0, UNKNOWN: 3.0}
    x = np.array([centres[lab] for lab in labels]) + g.normal(0, 0.2, len(labels))
    D = np.abs(x[:, None] - x[None, :])
    return D, labels


def test_decisions_at_any_ct_equal_algorithm1_predictions(database):
    D, labels = database
    nearest, nd = leave_one_out_nearest(D, labels)
    for ct in (0.3, 0.75, 1.0, 2.0, 10.0):
        assert list(threshold_rule(nearest, nd, ct)) == list(leave_one_out_predictions(D, labels, ct))
    scores = threshold_sweep(labels, nearest, nd, (0.75, 1.0, 10.0))
    for _, row in scores.iterrows():
        tp, fp, fn = open_set_counts(labels, leave_one_out_predictions(D, labels, row.CT))
        assert (row.TP, row.FP, row.FN) == (tp, fp, fn)
    assert scores["unknown answers"].is_monotonic_decreasing
    assert scores.iloc[-1]["unknown answers"] == 0  # CT 10 accepts everything here


def test_undefined_distance_is_never_unknown():
    assert list(threshold_rule(["a", "b"], [np.nan, 3.0], 1.0)) == ["a", UNKNOWN]


def test_explorer_redraws_when_the_slider_moves(database):
    D, labels = database
    nearest, nd = leave_one_out_nearest(D, labels)
    ex = ct_explorer(nearest, nd, labels, value=1.0)
    assert repr(ex) == "explore(ct_figure): threshold = 1.0 (0.25 to 2.5, step 0.05)"
    first = ex.image.value
    ex.set(threshold=0.5)
    assert ex.values == {"threshold": 0.5} and ex.image.value != first and ex.message.value == ""
    row = threshold_sweep(labels, nearest, nd, [0.5]).iloc[0]
    fig = ct_figure(nearest, nd, labels, 0.5)
    assert f"F1 {row.F1:.3f}" in fig.axes[0].get_title()
    ax = plot_ct_decisions(nearest, nd, labels, 0.5)
    assert ax.get_title() == "CT = 0.50"


def test_bad_input():
    with pytest.raises(ValueError, match="of one length"):
        plot_ct_decisions(["a"], [0.5, 1.0], ["a"], 1.0)
    with pytest.raises(ValueError, match="positive number"):
        plot_ct_decisions(["a"], [0.5], ["a"], 0.0)
    with pytest.raises(ValueError, match="low <= value <= high"):
        ct_explorer(["a"], [0.5], ["a"], value=3.0)
