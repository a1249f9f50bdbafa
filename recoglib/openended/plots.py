"""Figures of the open-ended chapters: the simulated teacher's success curves (Kasaei et al. 2015, Figs. 11-12)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from recoglib.evaluation import UNKNOWN
from recoglib.openended.spin_image import SpinImageParams, spin_image_support
from recoglib.openended.teacher import TeachingRun
from recoglib.plotting import COLUMN_WIDTH_IN

__all__ = [
    "plot_session_distances",
    "plot_session_frame",
    "plot_session_frames",
    "plot_teaching_run",
    "spin_support_figure",
]


def plot_teaching_run(
    run: TeachingRun,
    threshold: float = 0.67,
    ax: plt.Axes | None = None,
    title: str | None = None,
    label_categories: bool = True,
) -> plt.Axes:
    """Success s against question/correction iterations, the threshold as a horizontal line and a
    dotted vertical line (named at the top) where each category after the first two came in."""
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 3.4))
    it = np.arange(1, run.iterations + 1)
    ax.plot(it, run.success, "-o", ms=2.5, lw=1.2, label="success s (window of 3n)")
    ax.axhline(threshold, color="k", ls="--", lw=1, label=f"threshold {threshold}")
    for i, (before, cat) in enumerate(run.introductions):
        if i < 2:
            continue
        ax.axvline(before + 0.5, color="grey", ls=":", lw=0.8)
        if label_categories:
            ax.text(
                before + 0.7,
                1.02,
                cat,
                rotation=90,
                fontsize=7,
                va="bottom",
                transform=ax.get_xaxis_transform(),
            )
    ax.set(
        xlabel="question/correction iteration",
        ylabel="success (F1)",
        ylim=(0, 1.05),
        xlim=(0, run.iterations + 1),
    )
    if title:
        ax.set_title(title, pad=38 if label_categories else 6)
    return ax


def plot_session_frame(ax: plt.Axes, frame, title: str | None = None, fontsize: float = 7) -> plt.Axes:
    """One frame of the replayed session: the camera image (the instructor's arm is a body in it),
    a box per track with its TID and the recogniser's answer, a gold box per candidate taken for
    the instructor's arm, and, when pointing, the tracked skeleton (shoulder, elbow, wrist,
    fingertip) with the pointing ray from the fingertip (dashed). ``fontsize`` (points) is the
    track labels'; the instructor's label is a point smaller, the title a point larger."""
    ax.imshow(frame.rgb)
    for tid, (u0, v0, u1, v1), ans in zip(frame.tids, frame.boxes, frame.answers, strict=True):
        colour = "tab:red" if ans == UNKNOWN else "tab:green"
        ax.add_patch(plt.Rectangle((u0, v0), u1 - u0, v1 - v0, fill=False, ec=colour, lw=1.5))
        ax.text(
            u0,
            v0 - 3,
            f"TID {tid}: {ans}",
            color="w",
            fontsize=fontsize,
            va="bottom",
            bbox={"fc": colour, "ec": "none", "pad": 1},
        )
    for u0, v0, u1, v1 in frame.instructor:
        ax.add_patch(plt.Rectangle((u0, v0), u1 - u0, v1 - v0, fill=False, ec="gold", lw=1.2))
        ax.text(
            u1,
            v1 + 3,
            "instructor",
            color="k",
            fontsize=fontsize - 1,
            va="top",
            ha="right",
            bbox={"fc": "gold", "ec": "none", "pad": 1},
        )
    if frame.arm_pixels is not None:
        px = np.asarray(frame.arm_pixels)
        ax.plot(px[:-1, 0], px[:-1, 1], "-o", color="gold", lw=1, ms=2)
        ax.plot(px[-2:, 0], px[-2:, 1], "--", color="gold", lw=1.2)
    h, w = frame.rgb.shape[:2]
    ax.set(xlim=(0, w), ylim=(h, 0), xticks=[], yticks=[])
    if title:
        ax.set_title(title, fontsize=fontsize + 1)
    return ax


def plot_session_frames(session, frames, ncols: int = 2, fontsize: float = 8) -> plt.Figure:
    """Frames of a replayed session (:func:`plot_session_frame`), ``ncols`` to a row, the book's
    column wide, each titled with its number counted from 1 and the first letters of its note.

    Parameters
    ----------
    session : sequence of frames
        The replayed session (``replay_session``), indexed from 0.
    frames : sequence of int
        Which frames to draw, counted from 0.
    ncols : int
        Panels per row.
    fontsize : float
        Size (points) of the track labels (:func:`plot_session_frame`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    frames = [int(i) for i in frames]
    if not frames:
        raise ValueError("frames must name at least one frame")
    bad = [i for i in frames if not 0 <= i < len(session)]
    if bad:
        raise ValueError(f"frames must be between 0 and {len(session) - 1}, got {bad}")
    if isinstance(ncols, bool) or not isinstance(ncols, int) or ncols < 1:
        raise ValueError(f"ncols must be a whole number of at least 1, got {ncols!r}")
    ncols = min(ncols, len(frames))
    nrows = -(-len(frames) // ncols)
    h, w = session[frames[0]].rgb.shape[:2]
    panel = COLUMN_WIDTH_IN / ncols
    fig, axes = plt.subplots(nrows, ncols, figsize=(COLUMN_WIDTH_IN, nrows * (panel * h / w + 0.3)), squeeze=False)
    for ax, i in zip(axes.flat, frames):
        plot_session_frame(ax, session[i], title=f"frame {i + 1} {session[i].note[:3]}", fontsize=fontsize)
    for ax in axes.flat[len(frames) :]:
        ax.axis("off")
    fig.tight_layout()
    return fig


def plot_session_distances(distances, probes, threshold: float, axes=None):
    """Left: the smallest normalised distance (eq. 6) of every track in every frame of the session
    (``session_distances``), one marker per object; right: the probes (``probe_objects``), one
    column per object. The classification threshold CT is the dashed line: below it, a category."""
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(12, 3.8), gridspec_kw={"width_ratios": [1.6, 1]})
    ax0, ax1 = axes
    d = distances.dropna(subset=["nd"])
    for name, g in d.groupby("object", sort=False):
        ax0.plot(g.frame, g.nd, "o", ms=5, label=name)
    ax0.axhline(threshold, color="k", ls="--", lw=1, label=f"CT = {threshold:g}")
    ax0.set(
        xlabel="frame of the session",
        ylabel="smallest normalised distance ND",
        ylim=(0, None),
        xlim=(0, int(distances.frame.max()) + 1),
    )
    ax0.legend(fontsize=7, loc="center left")  # the first frames have no distance yet: room there
    ax0.set_title("the session's objects", fontsize=9)
    names = list(dict.fromkeys(probes.object))
    for i, name in enumerate(names):
        g = probes[probes.object == name]
        ax1.plot(np.full(len(g), i), g.nd, "o", ms=5, color="tab:blue" if g.category.iloc[0] == "Mug" else "tab:grey")
    ax1.axhline(threshold, color="k", ls="--", lw=1)
    ax1.set_xticks(range(len(names)), names, rotation=45, fontsize=8)
    ax1.set(ylabel="smallest normalised distance ND", ylim=(0, None))
    ax1.set_title("other objects at the table centre (blue: mugs)", fontsize=9)
    return axes


def spin_support_figure(points, normals, keypoint: int, params: SpinImageParams | None = None, title: str = ""):
    """An interactive 3D figure (:func:`recoglib.plotting3d.cloud_figure`) of the support of one
    keypoint's spin image (chapter 6, eq. 1): the view's points, those that enter the spin image
    coloured by their height ``beta`` along the keypoint's normal, the keypoint, and its normal
    line drawn over the support length SL (``params``: :class:`SpinImageParams`, the defaults if None)."""
    from recoglib.plotting3d import cloud_figure

    params = SpinImageParams() if params is None else params
    pts = np.asarray(points, dtype=float)
    sup = spin_image_support(pts, normals, keypoint, params)
    rest = np.setdiff1d(np.arange(len(pts)), sup.indices)
    p, n = pts[sup.keypoint], np.asarray(normals, dtype=float)[sup.keypoint]
    line = p + np.linspace(-1.0, 1.0, 21)[:, None] * float(params.support_length) * n
    names = ("rest of the view", "spin-image support", "keypoint", "normal (+- SL)")
    clouds = dict(zip(names, (pts[rest], pts[sup.indices], p[None, :], line)))
    return cloud_figure(
        clouds,
        colours={names[0]: "#c7c7c7", names[2]: "#d62728", names[3]: "#d62728"},
        values={names[1]: sup.beta},
        value_label="beta (m)",
        marker_size={names[0]: 2, names[1]: 3, names[2]: 8, names[3]: 3},
        title=title,
    )
