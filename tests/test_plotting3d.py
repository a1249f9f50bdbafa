"""Tests of recoglib.plotting3d: the interactive point-cloud figures of the book."""

import json

import numpy as np
import pytest

from recoglib.plotting3d import PLOTLY_MIME, CloudFigure, cloud_figure, figure_html, figure_json, show_cloud_figure


def _cloud(n, seed=0):
    return np.random.default_rng(seed).normal(size=(n, 3))


def test_one_trace_per_cloud_with_names_and_colours():
    fig = cloud_figure({"a": _cloud(10), "b": _cloud(20, 1)}, colours={"a": "red"}, marker_size={"a": 5}, title="t")
    assert fig.data[0].marker.size == 5 and fig.data[1].marker.size == 2
    assert [t.name for t in fig.data] == ["a", "b"]
    assert len(fig.data[0].x) == 10 and len(fig.data[1].x) == 20
    assert fig.data[0].marker.color == "red"
    assert fig.layout.scene.aspectmode == "data"
    assert fig.layout.scene.xaxis.title.text == "x (m)" and fig.layout.scene.zaxis.title.text == "z (m)"
    np.testing.assert_allclose(fig.data[0].z, _cloud(10)[:, 2].astype(np.float32))


def test_subsampling_is_bounded_seeded_and_keeps_values_with_points():
    pts = _cloud(1000)
    vals = pts[:, 0] * 2
    a = cloud_figure({"c": pts}, values={"c": vals}, max_points=100, seed=3)
    b = cloud_figure({"c": pts}, values={"c": vals}, max_points=100, seed=3)
    c = cloud_figure({"c": pts}, values={"c": vals}, max_points=100, seed=4)
    assert len(a.data[0].x) == 100
    np.testing.assert_array_equal(a.data[0].x, b.data[0].x)
    assert not np.array_equal(a.data[0].x, c.data[0].x)
    np.testing.assert_allclose(a.data[0].marker.color, 2 * np.asarray(a.data[0].x), rtol=1e-6)
    assert a.data[0].marker.cmax == pytest.approx(vals.max())
    assert figure_html(a) == figure_html(b)


def test_html_has_a_stable_id_and_no_plotly_js():
    fig = cloud_figure({"c": _cloud(50)})
    html = figure_html(fig)
    assert html == figure_html(cloud_figure({"c": _cloud(50)}))
    assert 'id="plotly-' in html and "Plotly.newPlot" in html
    assert len(html) < 20_000 and "cdn.plot.ly" not in html
    other = figure_html(cloud_figure({"c": _cloud(50, 1)}))
    assert other.split('id="')[1][:20] != html.split('id="')[1][:20]
    assert show_cloud_figure(fig).html == html


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"clouds": {}}, "non-empty"),
        ({"clouds": {"a": np.zeros((4, 2))}}, "N x 3 array, got shape"),
        ({"clouds": {"a": np.zeros((0, 3))}}, "is empty"),
        ({"clouds": {"a": np.full((2, 3), np.nan)}}, "2 non-finite points"),
        ({"clouds": {"a": np.zeros((4, 3))}, "values": {"a": np.zeros(3)}}, r"must have shape \(4,\)"),
        ({"clouds": {"a": np.zeros((4, 3))}, "values": {"a": [0, 1, np.inf, 2]}}, "non-finite"),
        ({"clouds": {"a": np.zeros((4, 3))}, "colours": {"b": "red"}}, r"not given: \['b'\]"),
        ({"clouds": {"a": np.zeros((4, 3))}, "marker_size": {"b": 3}}, r"not given: \['b'\]"),
        ({"clouds": {"a": np.zeros((4, 3))}, "marker_size": -1}, "marker size of 'a' must be positive"),
        ({"clouds": {"a": np.zeros((4, 3))}, "max_points": 0}, "max_points must be at least 1"),
    ],
)
def test_bad_input_is_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        cloud_figure(**kwargs)


def test_notebook_output_has_plotly_json_for_jupyterlab_and_html_for_the_book():
    fig = cloud_figure({"box": _cloud(40), "corners": _cloud(8, 2)}, title="stereo box")
    bundle = show_cloud_figure(fig)._repr_mimebundle_()
    assert set(bundle) == {PLOTLY_MIME, "text/html", "text/plain"}
    assert bundle["text/html"] == figure_html(fig) and "plotly-graph-div" in bundle["text/html"]
    assert bundle["text/plain"] == "interactive 3D figure 'stereo box': 2 clouds (box, corners)"
    spec = bundle[PLOTLY_MIME]
    assert [t["name"] for t in spec["data"]] == ["box", "corners"] and spec["config"]["displaylogo"] is False
    assert spec["layout"]["scene"]["aspectmode"] == "data"
    text = json.dumps(spec, sort_keys=True)
    assert "uid" not in text and "plotly.min.js" not in text and "cdn.plot.ly" not in text
    again = cloud_figure({"box": _cloud(40), "corners": _cloud(8, 2)}, title="stereo box")
    assert figure_json(again) == spec  # the same figure gives the same JSON: nbval compares it


def test_cloud_figure_needs_a_plotly_figure():
    with pytest.raises(ValueError, match="needs a plotly Figure, got dict"):
        CloudFigure({"data": []})
