"""The V4 chapter's figure helpers draw what they are given."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from recoglib.v4.classifier import CurvednessClassifier
from recoglib.v4.curvedness import curvedness_split
from recoglib.v4.figures import (
    plot_agreement,
    plot_confidence,
    plot_curvedness_histograms,
    plot_exploration,
    plot_grouped_bars,
    plot_membership_map,
    plot_split,
    plot_sweep,
    plot_table_grid,
    table_frame,
    thumbnail,
)
from recoglib.v4.segmentation import segment
from recoglib.v4.synthetic import rasterise, stadium_outline


@pytest.fixture
def clf():
    c = np.r_[np.linspace(0, 0.05, 10), np.linspace(0.45, 0.8, 10), np.ones(10)]
    return CurvednessClassifier().fit(c, ["box"] * 10 + ["cylinder"] * 10 + ["sphere"] * 10)


def teardown_function():
    plt.close("all")


def test_split_plot_has_both_colours():
    split = curvedness_split(segment(rasterise(stadium_outline(80, 120))).contour)
    ax = plot_split(split)
    assert len(ax.lines) == len(split.runs())


def test_histograms_and_membership_map(clf):
    ax = plot_curvedness_histograms([0.0, 0.5, 1.0], ["box", "cylinder", "sphere"], clf)
    assert len(ax.patches) > 0
    ax = plot_membership_map(clf)
    assert len(ax.lines) == 4  # three percentages and the threshold
    with pytest.raises(ValueError, match="match"):
        plot_curvedness_histograms([0.0], ["box", "box"])


def test_table_grid_and_sweep():
    df = pd.DataFrame(
        {
            "label": ["1 a", "1 a", "1 a"],
            "slant_deg": [0.0, 30.0, 60.0],
            "B": [80.0, 10.0, 58.0],
            "C": [15.0, 85.0, 38.0],
            "S": [5.0, 5.0, 4.0],
            "answer": ["box", "cylinder", "cylinder"],
            "outcome": ["correct", "wrong", "rescued"],
            "reconstructed": [False, False, True],
        }
    )
    ax = plot_table_grid(df)
    # the answered class's percentage, not the largest one, and one symbol per outcome
    assert [t.get_text() for t in ax.texts] == ["B 80", "C 85!", "C 38+*"]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "answer: unclassified" in labels and any("rebuilt" in t for t in labels)
    assert not any("printed mark" in t for t in labels)
    framed = df.assign(mark=["none", "none", "uncertain"], mark_by_rule=["none", "misclassified", "uncertain"])
    labels = [t.get_text() for t in plot_table_grid(framed).get_legend().get_texts()]
    assert any("printed mark" in t for t in labels)
    sweep = pd.DataFrame(
        {
            "label": ["1 a"] * 3 + ["2 b"] * 3,
            "slant_deg": [0.0, 10.0, 20.0] * 2,
            "curvedness": [0.0, 0.1, 0.3, 0.0, 0.0, 0.0],
            "shape_class": ["cylinder"] * 3 + ["box"] * 3,
            "set": ["train"] * 6,
        }
    )
    axes = plot_sweep(sweep)
    assert len(axes) == 2 and [len(ax.lines) for ax in axes] == [1, 1]
    assert [t.get_text() for t in axes[1].get_legend().get_texts()] == ["1 a (train)"]
    with pytest.raises(ValueError, match="need columns"):
        plot_table_grid(df.drop(columns="outcome"))


def test_table_frame_marks_outcomes_and_rebuilt_cells():
    df = pd.DataFrame(
        {
            "label": ["1 a", "1 a", "2 b"],
            "slant_deg": [0.0, 30.0, 0.0],
            "B": [80.0, 10.0, 1.0],
            "C": [15.0, 85.0, 2.0],
            "S": [5.0, 5.0, 97.0],
            "outcome": ["correct", "wrong", "correct"],
            "reconstructed": [True, False, False],
        }
    )
    t = table_frame(df)
    assert list(t.columns) == ["0°", "30°", "60°", "90°"] and list(t.index) == ["1 a", "2 b"]
    assert t.loc["1 a", "0°"] == "80.0 15.0 5.0 *" and t.loc["1 a", "30°"] == "10.0 85.0 5.0 !"
    assert t.loc["2 b", "30°"] == "-"
    with pytest.raises(ValueError, match="need columns"):
        table_frame(df.drop(columns="outcome"))


def test_agreement_plot():
    summary = pd.DataFrame(
        {"cells as the thesis's": [47, 50], "same at 0°": [11, 12], "same at 90°": [9, 12]},
        index=["elevation", "other"],
    )
    ax = plot_agreement(summary, 66)
    assert len(ax.patches) == 4 and [t.get_text() for t in ax.texts] == ["20", "24"]
    with pytest.raises(ValueError, match="same at"):
        plot_agreement(summary[["cells as the thesis's"]], 66)


def test_confidence_and_exploration_plots():
    ax = plot_confidence({"a": (np.array([0.9, 0.99]), np.array([True, False]))})
    assert "acc 50 %" in ax.texts[0].get_text()
    ex = pd.DataFrame(
        {"label": ["7 squat"], "start_slant_deg": [60.0], "moves": [1], "answer": ["cylinder"], "outcome": ["correct"]}
    )
    ax = plot_exploration(ex)
    assert len(ax.patches) == 1
    ticks = ax.get_yticks()
    assert np.allclose(ticks, np.round(ticks))  # whole moves only


def test_thumbnail():
    img = np.zeros((100, 120, 3), np.uint8)
    img[40:60, 30:90] = 200
    t = thumbnail(img, 64)
    assert t.shape == (64, 64, 3) and t.max() == 200
    with pytest.raises(ValueError, match="rgb"):
        thumbnail(np.zeros((10, 10)))


def test_grouped_bars():
    t = pd.DataFrame({"chain code": [100.0, 58.0], "curvedness": [100.0, 82.0]}, index=["train", "test"])
    ax = plot_grouped_bars(t)
    assert len(ax.patches) == 4 and [tx.get_text() for tx in ax.texts] == ["100", "58", "100", "82"]
    with pytest.raises(ValueError, match="non-empty"):
        plot_grouped_bars(pd.DataFrame())


class _Source:
    """A stand-in ViewSource: a stadium whose straight part shrinks as the slant grows."""

    def __init__(self):
        self.asked = []

    def view(self, obj, vp):
        from types import SimpleNamespace

        self.asked.append((obj.number, vp.azimuth_deg, vp.elevation_deg))
        grey = rasterise(stadium_outline(80, 200 * (1 - vp.elevation_deg / 90)))
        return SimpleNamespace(rgb=np.dstack([grey] * 3))


def test_plot_slant_view_draws_the_view_and_the_answer_at_the_threshold():
    from types import SimpleNamespace

    from recoglib.v4 import TEST_AZIMUTH_DEG, plot_slant_view

    clf = CurvednessClassifier().fit(
        [0.0, 0.02, 0.5, 0.6, 1.0, 1.0], ["box", "box", "cylinder", "cylinder", "sphere", "sphere"]
    )
    objects = [SimpleNamespace(number=14, label="14 bottle", shape_class="cylinder")]
    source = _Source()
    fig = plot_slant_view(source, objects, clf, number=14, slant_deg=90.0, threshold_pct=70.0)
    left, right = fig.axes[:2]
    assert source.asked == [(14, TEST_AZIMUTH_DEG, 90.0)]
    assert "slant 90°, c = 1.00" in left.get_title() and right.get_title() == "threshold 70 %: answer sphere"
    assert clf.threshold == 0.7  # the fitted classifier is left as it was
    strict = plot_slant_view(source, objects, clf, number=14, slant_deg=45.0, threshold_pct=95.0)
    assert strict.axes[1].get_title().startswith("threshold 95 %: answer ")
    with pytest.raises(ValueError, match=r"no object number 3; the objects are \[14\]"):
        plot_slant_view(source, objects, clf, number=3)
