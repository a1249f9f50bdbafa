"""The dorsal chapter's figure helpers and the SOS/AOS spread table."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from recoglib.dorsal.cip import cip_activations, spread_table
from recoglib.dorsal.figures import plot_activation_plane, plot_dimension_errors, plot_stereo_outcomes


def teardown_function():
    plt.close("all")


def _survey():
    ok = [True, True, False, True]
    row = {"stereo_ok": ok, "cloud_ok": [True] * 4, "stereo_reason": ["ok", "ok", "not_three_faces", "ok"]}
    for m, scale in (("stereo", 0.01), ("cloud", 0.001)):
        for i in (1, 2, 3):
            row[f"{m}_err{i}"] = [scale * i, -scale, np.nan if m == "stereo" else 0.0, 0.0]
    return pd.DataFrame(row)


def test_dimension_errors_split_methods_and_fit_the_range():
    axes = plot_dimension_errors(_survey())
    assert len(axes) == 2 and axes[0].get_title() == "stereo corners: 3 views"
    assert axes[1].get_title() == "point cloud, matched depth: 4 views"
    lo, hi = axes[0].get_xlim()
    assert hi <= 3.5 and lo >= -3.5  # the range fits the 3 % worst error, not a fixed +-6 %
    assert axes[1].get_xlim()[1] <= 0.6  # each panel its own range: the cloud's 0.3 % is not squashed
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == ["D1", "D2", "D3"]
    with pytest.raises(ValueError, match="survey needs"):
        plot_dimension_errors(_survey().drop(columns="cloud_ok"))


def test_outcomes_have_whole_counts():
    ax = plot_stereo_outcomes(_survey())
    assert len(ax.patches) == 2 and ax.get_ylabel() == "stereo outcome"
    assert np.allclose(ax.get_xticks(), np.round(ax.get_xticks()))


def test_spread_table_and_plane():
    dims = {"bar": (200, 30, 30), "plate": (200, 200, 10), "cube": (50, 50, 50)}
    t = spread_table(dims, 0.01, n=200, seed=0)
    s, a = cip_activations((200, 30, 30))
    assert t.loc["bar", "SOS"] == pytest.approx(s) and t.loc["bar", "AOS"] == pytest.approx(a)
    assert t.loc["bar", "AOS mean"] < t.loc["bar", "AOS"]  # any error makes the square section less square
    assert (t["SOS std"] < 0.02).all() and set(t["nearest"]) <= set(dims)
    with pytest.raises(ValueError, match="at least two"):
        spread_table({"bar": (200, 30, 30)}, 0.01)
    ax = plot_activation_plane(dims, 0.01, n=50)
    assert [x.get_text() for x in ax.get_legend().get_texts()] == list(dims)


def test_plot_box_in_cip_plane_marks_the_box_among_the_named_ones():
    from recoglib.dorsal.figures import plot_box_in_cip_plane

    ax = plot_box_in_cip_plane({"cube": (50, 50, 50), "plate": (200, 200, 10)}, 30, 200, 30, noise_pct=2.0, n=50)
    sos, aos = cip_activations((200, 30, 30))
    star = [line for line in ax.lines if line.get_marker() == "*"][0]
    np.testing.assert_allclose(star.get_xydata()[0], [sos, aos])
    assert ax.get_title().startswith("200 x 30 x 30 mm: SOS 0.45, AOS 0.94 (printed eq. 8.2: -2.65)")
    assert len(ax.collections[0].get_offsets()) == 50 and [t.get_text() for t in ax.texts] == ["cube", "plate"]
    quiet = plot_box_in_cip_plane({"cube": (50, 50, 50)}, noise_pct=0.0)
    assert len(quiet.collections) == 0 and quiet.get_xlim() == (-0.55, 1.05)


def test_box_edge_points_lie_on_the_twelve_edges():
    from recoglib.dorsal.figures import box_edge_points

    pts = box_edge_points((0.3, 0.2, 0.1), (1.0, 0.0, 0.5), np.eye(3), per_edge=5)
    assert pts.shape == (60, 3)
    local = np.abs(pts - [1.0, 0.0, 0.5]) / [0.15, 0.1, 0.05]
    assert np.all(np.sum(np.isclose(local, 1.0), axis=1) >= 2)  # on an edge: two coordinates at a face


def test_stereo_box_figure_shows_the_measurement_in_3d():
    from recoglib.dorsal import measure_box_stereo, render_box_stereo
    from recoglib.dorsal.figures import stereo_box_figure

    view = render_box_stereo((0.12, 0.08, 0.05), centre=(0, 0, 0.025), yaw_deg=20, eye=(0.35, -0.35, 0.40))
    m = measure_box_stereo(view, body_id=1)
    fig = stereo_box_figure(view, m)
    names = [t.name for t in fig.data]
    assert names == ["depth points (left camera)", "true box", "fitted box", "triangulated corners"]
    assert len(fig.data[3].x) == len(m.corners_world) and fig.layout.title.text.startswith("Stereo measurement: 119.9")
    failed = measure_box_stereo(render_box_stereo((0.12, 0.08, 0.05), eye=(0.001, 0, 0.5)), body_id=1, strict=False)
    with pytest.raises(ValueError, match="the measurement failed"):
        stereo_box_figure(view, failed)


def test_the_chapters_figures_draw_what_they_are_given():
    from recoglib.dorsal.approach import plan_approach
    from recoglib.dorsal.figures import (
        plot_corners,
        plot_equation_sweeps,
        plot_refusal_map,
        plot_response_surfaces,
        plot_size_dependence,
        plot_top_grasp,
    )
    from recoglib.dorsal.stereo_box import measure_box_stereo
    from recoglib.dorsal.synthetic import render_box_stereo

    assert [len(ax.lines) for ax in plot_equation_sweeps()] == [3, 2]
    assert [len(ax.lines) for ax in plot_size_dependence()] == [3, 3]
    _, peaks = plot_response_surfaces()
    assert peaks["AOS printed (8.2)"] == (1.0, 1.0) and peaks["SOS (8.1)"][0] == 1.0
    view = render_box_stereo((0.12, 0.08, 0.05), centre=(0, 0, 0.025), yaw_deg=20, eye=(0.35, -0.35, 0.40))
    m = measure_box_stereo(view, body_id=1)
    axes = plot_corners(view, m)
    assert [ax.get_title() for ax in axes] == ["left image", "right image"] and len(axes[0].lines) == 3
    assert plot_top_grasp(view, plan_approach(m)).get_title() == "Top-down grasp across the 80 mm side"
    survey = _survey().assign(azimuth_deg=[0.0, 10, 40, 90], yaw_deg=0.0, elevation_deg=40.0)
    ax = plot_refusal_map(survey)
    assert sorted(t.get_text() for t in ax.get_legend().get_texts()) == ["not_three_faces", "ok"]
    with pytest.raises(ValueError, match="stereo_reason"):
        plot_refusal_map(survey.drop(columns="stereo_reason"))
