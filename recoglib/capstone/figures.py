"""The capstone's figures (chapter 10): a look with its segmentation and labels, the wrist
sensor's force trace, the step rates, and the segmented scene cloud in 3D."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from recoglib.evaluation import UNKNOWN

__all__ = ["CATEGORY_COLOURS", "draw_force_trace", "draw_view", "scene_cloud_figure"]

#: One colour per category the chapter shows (taught and untaught), and grey for "unknown".
CATEGORY_COLOURS = {
    "ball": "#e41a1c",
    "bottle": "#377eb8",
    "box": "#4daf4a",
    "car": "#984ea3",
    "mug": "#ff7f00",
    "screwdriver": "#a65628",
    "toilet_paper": "#f781bf",
    "can": "#17becf",
    "citrus": "#bcbd22",
    UNKNOWN: "#7f7f7f",
}


def _colour(label: str) -> str:
    return CATEGORY_COLOURS.get(label, "#000000")


def draw_view(view, ax=None, what: str = "label", title: str = ""):
    """The look's camera image with every candidate's mask tinted by its category and a label:
    ``what="answer"`` the categoriser's best category and confidence (unknown if rejected),
    ``"label"`` what the robot believes after the look and who said so."""
    ax = ax or plt.subplots(figsize=(7, 5.2))[1]
    rgb = view.image.rgb.astype(float) / 255.0
    out = 0.55 * rgb
    for c in view.candidates:
        name = (UNKNOWN if c.answer.rejected else c.answer.best) if what == "answer" else c.label
        col = np.array([int(_colour(name)[i : i + 2], 16) / 255.0 for i in (1, 3, 5)])
        out[c.mask] = 0.45 * rgb[c.mask] + 0.55 * col
    ax.imshow(np.clip(out, 0, 1))
    for c in view.candidates:
        ys, xs = np.nonzero(c.mask)
        if what == "answer":
            text = f"{c.answer.best} {c.answer.confidence:.0f}" + (" (rejected)" if c.answer.rejected else "")
        else:
            text = f"{c.label} ({c.source})"
        ax.text(
            xs.mean(),
            ys.min() - 6,
            text,
            ha="center",
            va="bottom",
            fontsize=7,
            color="white",
            bbox={"facecolor": "black", "alpha": 0.6, "pad": 1.5, "edgecolor": "none"},
        )
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("image x (pixels)")
    ax.set_ylabel("image y (pixels)")
    return ax


def draw_force_trace(weighing, ax=None, title: str = ""):
    """The wrist sensor's force along gravity over the weighing grasp (tared, N), with its phases
    and the weight read (``weighing``: a :class:`recoglib.sim.grasp.WeighResult`)."""
    ax = ax or plt.subplots(figsize=(7, 3))[1]
    tr = weighing.trace
    f = -tr.force_along((0.0, 0.0, 1.0))
    ax.plot(tr.time, f, lw=0.8, color="0.2", label="force along gravity")
    for name, t0 in tr.phases:
        ax.axvline(t0, color="0.7", lw=0.6)
        ax.text(t0, ax.get_ylim()[1], name, rotation=90, va="top", fontsize=7, color="0.4")
    if weighing.mass is not None:
        ax.axhline(weighing.mass * 9.81, color="tab:red", lw=1, label=f"weight read: {1000 * weighing.mass:.0f} g")
    ax.axhline(
        weighing.true_mass * 9.81, color="tab:blue", lw=1, ls="--", label=f"true: {1000 * weighing.true_mass:.0f} g"
    )
    ax.set(xlabel="time from the tare (s)", ylabel="force (N)", title=title)
    ax.legend(fontsize=7, loc="lower right")
    return ax


def scene_cloud_figure(view, title: str = ""):
    """A plotly 3D figure of the look's segmented clouds, one trace per candidate, coloured by
    what the robot believes it is (:func:`recoglib.plotting3d.cloud_figure`)."""
    from recoglib.plotting3d import cloud_figure

    clouds, colours = {}, {}
    for c in view.candidates:
        name = f"{c.index}: {c.label}"
        clouds[name] = c.points
        colours[name] = _colour(c.label)
    return cloud_figure(clouds, colours, title=title, max_points=400, marker_size=3.0)
