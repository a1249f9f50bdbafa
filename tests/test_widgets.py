"""Tests of recoglib.widgets: the notebooks' slider explorers."""

import functools

import ipywidgets as widgets
import matplotlib.pyplot as plt
import pytest

from recoglib.widgets import Explorer, explore, render_png

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def line(slope=1.0, colour="C0", points=3):
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot(range(points), [slope * i for i in range(points)], color=colour)
    ax.set(xlabel="x", ylabel="y", ylim=(-1, 20))
    return fig


def test_controls_from_abbreviations_start_at_the_defaults():
    ex = explore(line, slope=(0.0, 4.0, 0.5), colour=["C0", "C1"], points=(2, 8))
    assert isinstance(ex, Explorer) and list(ex.controls) == ["slope", "colour", "points"]
    assert isinstance(ex.controls["slope"], widgets.FloatSlider) and ex.controls["slope"].step == 0.5
    assert isinstance(ex.controls["points"], widgets.IntSlider)
    assert isinstance(ex.controls["colour"], widgets.Dropdown)
    assert ex.values == {"slope": 1.0, "colour": "C0", "points": 3}
    assert all(w.description == n for n, w in ex.controls.items())
    assert not ex.controls["slope"].continuous_update
    assert bytes(ex.image.value).startswith(PNG_MAGIC)


def test_moving_a_control_redraws_the_figure_and_leaves_no_open_figure():
    plt.close("all")
    calls = []

    def spy(slope=1.0, colour="C0"):
        calls.append((slope, colour))
        return line(slope, colour)

    ex = explore(functools.partial(spy, colour="C2"), slope=(0.0, 4.0, 0.5))
    first = ex.image.value
    ex.set(slope=3.0)
    assert calls == [(1.0, "C2"), (3.0, "C2")]
    assert bytes(ex.image.value) != bytes(first) and bytes(ex.image.value).startswith(PNG_MAGIC)
    ex.set(slope=1.0)
    assert bytes(ex.image.value) == bytes(first)  # the same values draw the same image
    assert plt.get_fignums() == []  # nothing left for the inline backend to show again


def test_text_form_is_deterministic_and_names_every_control():
    ex = explore(line, slope=(0.0, 4.0, 0.5), colour=["C0", "C1"])
    text = ex._repr_mimebundle_()["text/plain"]
    assert text == "explore(line): slope = 1.0 (0.0 to 4.0, step 0.5); colour = 'C0' (one of C0, C1)"
    assert text == repr(explore(line, slope=(0.0, 4.0, 0.5), colour=["C0", "C1"]))
    assert "model_id" not in text
    many = explore(line, slope=(0.0, 4.0, 0.5), colour=["C0", "C1", "C2", "C3", "C4", "C5"], points=(2, 80))
    assert many._repr_mimebundle_()["text/plain"] == repr(many) and len(repr(many)) > 110  # never cut short


def test_a_given_widget_is_used_as_is():
    slider = widgets.FloatSlider(value=2.0, min=0, max=5, description="gradient")
    ex = explore(line, slope=slider)
    assert ex.controls["slope"] is slider and slider.description == "gradient"
    slider.value = 4.0
    assert ex.values["slope"] == 4.0


def test_a_failing_redraw_is_shown_not_raised():
    def fragile(x=0.0):
        if x > 1:
            raise ValueError(f"x must be at most 1, got {x}")
        return line(slope=x)

    ex = explore(fragile, x=(0.0, 2.0, 0.5))
    before = ex.image.value
    ex.set(x=2.0)
    assert "ValueError: x must be at most 1, got 2.0" in ex.message.value and bytes(ex.image.value) == bytes(before)
    ex.set(x=0.5)
    assert ex.message.value == ""


def test_render_png_accepts_axes_and_closes_the_figure():
    plt.close("all")
    _, ax = plt.subplots()
    assert render_png(ax, dpi=50).startswith(PNG_MAGIC)
    assert plt.get_fignums() == []


@pytest.mark.parametrize(
    ("args", "controls", "message"),
    [
        (("not a function",), {"x": (0, 1)}, "plot_fn must be callable"),
        ((line,), {}, "at least one control"),
        ((line,), {"angle": (0, 90)}, r"\['angle'\] are not parameters of 'line'"),
        ((line,), {"slope": (1, 1)}, "min must be below its max"),
        ((line,), {"slope": (0, 1, 2, 3)}, r"\(min, max\) or \(min, max, step\)"),
        ((line,), {"slope": []}, "has no options"),
        ((line,), {"slope": object()}, "give a widget"),
        ((lambda slope=1: None,), {"slope": (0, 2)}, "must return a matplotlib Figure or Axes, got NoneType"),
    ],
)
def test_bad_input_is_refused(args, controls, message):
    with pytest.raises(ValueError, match=message):
        explore(*args, **controls)


def test_set_refuses_unknown_controls():
    with pytest.raises(ValueError, match=r"no control named \['tilt'\]"):
        explore(line, slope=(0.0, 2.0)).set(tilt=1)
