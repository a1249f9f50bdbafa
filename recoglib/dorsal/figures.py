"""Figures of the dorsal chapter: stereo against point-cloud dimension errors, outcomes, the SOS/AOS plane.

Each function draws what it is given on matplotlib axes (made when not given) and returns them,
so the chapter's cells stay one call long. :func:`plot_box_in_cip_plane` is the chapter's
explorer (``recoglib.widgets.explore``); :func:`stereo_box_figure` is its interactive 3D figure
(``recoglib.plotting3d``).
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.ticker import MaxNLocator

from recoglib.dorsal.cip import (
    activation_spread,
    aos_activation,
    aos_activation_corrected,
    cip_activations,
    sos_activation,
)
from recoglib.dorsal.survey import face_angle_deg
from recoglib.dorsal.synthetic import BOX_SIGNS, box_corners

__all__ = [
    "METHOD_TITLES",
    "SIZE_SHAPES",
    "box_edge_points",
    "plot_equation_sweeps",
    "plot_response_surfaces",
    "plot_size_dependence",
    "plot_corners",
    "plot_refusal_map",
    "plot_top_grasp",
    "plot_activation_plane",
    "plot_box_in_cip_plane",
    "plot_dimension_errors",
    "plot_stereo_outcomes",
    "stereo_box_figure",
]

_DIMS = ("D1", "D2", "D3")


#: Panel titles of :func:`plot_dimension_errors` per survey method.
METHOD_TITLES = {
    "stereo": "stereo corners",
    "cloud": "point cloud, matched depth",
    "stereo_ideal": "stereo corners, rendered images",
    "cloud_ideal": "point cloud, exact depth",
}


def plot_dimension_errors(
    survey: pd.DataFrame, axes=None, percentile: float = 99.5, methods=("stereo", "cloud")
) -> np.ndarray:
    """Histograms of the relative dimension errors (%), one panel per method of ``methods``, per dimension.

    Each panel counts, per dimension D1-D3, the views its method measured (``<method>_ok``, errors
    ``<method>_err1..3`` from :func:`recoglib.dorsal.survey.run_survey`) on its own x range,
    symmetric about 0, that covers the ``percentile``-th percentile of its absolute errors (the
    methods' errors can differ a hundredfold). Returns the axes.
    """
    need = {f"{m}_{c}" for m in methods for c in ("ok", "err1", "err2", "err3")}
    if not need <= set(survey.columns):
        raise ValueError(f"survey needs columns {sorted(need)}, got {list(survey.columns)}")
    if axes is None:
        _, axes = plt.subplots(1, len(methods), figsize=(5.5 * len(methods), 3.6))
    errs = {
        m: 100 * survey.loc[survey[f"{m}_ok"].astype(bool), [f"{m}_err{i}" for i in (1, 2, 3)]].to_numpy(float)
        for m in methods
    }
    if not any(e.size for e in errs.values()):
        raise ValueError("no view was measured by any method")
    for ax, (method, e) in zip(np.atleast_1d(axes), errs.items()):
        half = max(0.25, float(np.ceil(4 * np.percentile(np.abs(e), percentile)) / 4)) if e.size else 0.25
        bins = np.linspace(-half, half, 41)
        for i, lab in enumerate(_DIMS):
            ax.hist(np.clip(e[:, i], -half, half), bins=bins, histtype="step", lw=1.6, label=lab)
        ax.set(
            xlabel="relative error (%)",
            ylabel="measured views",
            title=f"{METHOD_TITLES.get(method, method)}: {len(e)} views",
        )
        ax.legend(title="dimension", loc="upper right", frameon=True, facecolor="white", framealpha=0.9)
    return np.asarray(axes)


def plot_stereo_outcomes(survey: pd.DataFrame, ax=None) -> plt.Axes:
    """Horizontal bars: how many views ended in each stereo outcome (``ok`` or a failure reason)."""
    if "stereo_reason" not in survey.columns:
        raise ValueError(f"survey needs the column 'stereo_reason', got {list(survey.columns)}")
    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 3.2))
    counts = survey["stereo_reason"].value_counts().sort_values()
    ax.barh(counts.index, counts.to_numpy(), color=["#55a868" if r == "ok" else "#c44e52" for r in counts.index])
    for y, v in enumerate(counts.to_numpy()):
        ax.text(v + 0.5, y, f"{v}", va="center", fontsize=8)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set(xlabel="views", ylabel="stereo outcome", title="Stereo measurement: outcome of each view")
    return ax


def plot_activation_plane(
    named_dims: Mapping[str, object], rel_sigma, n: int = 400, seed: int = 0, ax=None
) -> plt.Axes:
    """Monte Carlo clouds of (R_SOS, corrected R_AOS) per box, noise-free points as crosses, in the SOS/AOS plane.

    Box ``i`` of ``named_dims`` (name -> dimensions in mm) is drawn with seed ``seed + i``, as in
    :func:`recoglib.dorsal.cip.spread_table`. The legend names the boxes.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 5))
    cmap = plt.get_cmap("tab10")
    for i, (name, dims) in enumerate(named_dims.items()):
        s, a = activation_spread(dims, rel_sigma, n=n, seed=seed + i)
        ax.scatter(s, a, s=4, alpha=0.35, color=cmap(i % 10))
        ax.plot(np.median(s), np.median(a), "x", color=cmap(i % 10), ms=9, mew=2, label=name)
    ax.set(xlabel="R_SOS (eq. 8.1)", ylabel="R_AOS (corrected eq. 8.2)")
    ax.legend(title="box", loc="center left", bbox_to_anchor=(1.01, 0.5))
    return ax


def plot_box_in_cip_plane(
    named_dims: Mapping[str, object],
    d1_mm: float = 200.0,
    d2_mm: float = 30.0,
    d3_mm: float = 30.0,
    noise_pct: float = 1.0,
    n: int = 200,
    seed: int = 0,
    ax=None,
) -> plt.Axes:
    """A box of ``d1_mm`` x ``d2_mm`` x ``d3_mm`` (any order) in the SOS/AOS plane, among ``named_dims``.

    The named boxes (name -> dimensions in mm) are grey crosses at their noise-free (R_SOS,
    corrected R_AOS); the given box is a red star, with ``n`` seeded Monte Carlo draws of its
    dimensions at a relative error of ``noise_pct`` percent per dimension
    (:func:`~recoglib.dorsal.cip.activation_spread`) around it. The title gives its SOS, corrected
    AOS and printed AOS (eqs. 8.1-8.2). Fixed axis limits keep the plane still while the box
    changes: the explorer of chapter 3.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 4.6))
    for name, dims in named_dims.items():
        s, a = cip_activations(dims)
        ax.plot(s, a, "x", color="0.45", ms=7, mew=1.5)
        ax.annotate(name, (s, a), textcoords="offset points", xytext=(4, 4), fontsize=8, color="0.3")
    dims = (float(d1_mm), float(d2_mm), float(d3_mm))
    sos, aos = cip_activations(dims)
    if noise_pct > 0:
        s, a = activation_spread(dims, float(noise_pct) / 100.0, n=n, seed=seed)
        ax.scatter(s, a, s=5, alpha=0.35, color="#d62728", label=f"{float(noise_pct):g} % dimension noise")
    ax.plot(sos, aos, "*", color="#d62728", ms=14, mec="black", label="this box")
    d = sorted(dims, reverse=True)
    ax.set_title(
        f"{d[0]:.0f} x {d[1]:.0f} x {d[2]:.0f} mm: SOS {float(sos):.2f}, AOS {float(aos):.2f} "
        f"(printed eq. 8.2: {float(aos_activation(dims)):.2f})",
        fontsize=10,
    )
    ax.set(xlabel="R_SOS (eq. 8.1)", ylabel="R_AOS (corrected eq. 8.2)", xlim=(-0.55, 1.05), ylim=(-0.9, 1.05))
    ax.legend(loc="lower left", fontsize=8)
    return ax


def box_edge_points(dims_m, centre, rotation, per_edge: int = 25) -> np.ndarray:
    """Points along the 12 edges of a box (``per_edge`` per edge, corners included), N x 3, metres.

    ``dims_m`` are the edge lengths along the columns of ``rotation`` (world-from-box), ``centre``
    the box centre: a wireframe for a point-cloud figure.
    """
    corners = box_corners(dims_m, centre, rotation)
    signs = np.asarray(BOX_SIGNS)
    t = np.linspace(0.0, 1.0, int(per_edge))[:, None]
    segments = [
        corners[i] + t * (corners[j] - corners[i])
        for i in range(8)
        for j in range(i + 1, 8)
        if np.count_nonzero(signs[i] != signs[j]) == 1
    ]
    return np.vstack(segments)


def stereo_box_figure(view, measurement, body_id: int = 1):
    """The 3D figure of a stereo box measurement: depth points, triangulated corners, fitted and true boxes.

    ``view`` is a :class:`~recoglib.dorsal.synthetic.SyntheticStereo` (its true box is known) and
    ``measurement`` the :class:`~recoglib.dorsal.stereo_box.BoxMeasurement` of it. Drawn: the
    left camera's depth points of the box's surface (pixels of ``body_id``), the corners
    triangulated from the two images, and the edges of the box fitted to them and of the true
    box. Returns a plotly figure (:func:`recoglib.plotting3d.cloud_figure`).
    """
    from recoglib.plotting3d import cloud_figure

    if not measurement.ok:
        raise ValueError(f"the measurement failed ({measurement.reason}); there is no fitted box to draw")
    surface = view.left.points_world(view.left.segmentation == body_id)
    fitted = box_edge_points(measurement.dims_mm / 1000.0, measurement.centre, measurement.rotation)
    true = box_edge_points(view.true_dims_m, view.true_centre, view.true_rotation)
    return cloud_figure(
        {
            "depth points (left camera)": surface,
            "true box": true,
            "fitted box": fitted,
            "triangulated corners": measurement.corners_world,
        },
        colours={
            "depth points (left camera)": "#9ecae1",
            "true box": "#2ca02c",
            "fitted box": "#d62728",
            "triangulated corners": "#000000",
        },
        marker_size={"depth points (left camera)": 1.5, "true box": 2.5, "fitted box": 2.5, "triangulated corners": 6},
        title=f"Stereo measurement: {' x '.join(f'{v:.1f}' for v in measurement.dims_mm)} mm",
        max_points=2500,
    )


def plot_equation_sweeps(axes=None) -> np.ndarray:
    """Left: a bar of 30 x 30 mm section stretched from 30 to 400 mm (printed and corrected AOS, SOS);
    right: a 200 x 200 mm slab thickened from 2 to 200 mm (SOS, corrected AOS). Returns the two axes."""
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    length, thickness = np.linspace(30, 400, 200), np.linspace(2, 200, 200)
    a1, a2 = axes
    a1.plot(length, aos_activation(length, 30.0, 30.0), label="AOS printed (8.2)")
    a1.plot(length, aos_activation_corrected(length, 30.0, 30.0), label="AOS corrected")
    a1.plot(length, sos_activation(length, 30.0, 30.0), label="SOS (8.1)")
    a1.set(xlabel="bar length D1 (mm), section 30 x 30 mm", ylabel="response", ylim=(-3, 1.1), title="Stretching a bar")
    a2.plot(thickness, sos_activation(200.0, 200.0, thickness), label="SOS (8.1)")
    a2.plot(thickness, aos_activation_corrected(200.0, 200.0, thickness), label="AOS corrected")
    a2.set(
        xlabel="slab thickness D3 (mm), face 200 x 200 mm", ylabel="response", ylim=(-1, 1.1), title="Thinning a slab"
    )
    a1.legend()
    a2.legend()
    return np.asarray(axes)


def plot_response_surfaces(d1_mm: float = 150.0, n: int = 120) -> tuple[plt.Figure, dict]:
    """SOS, printed AOS and corrected AOS over shape at a fixed longest side ``d1_mm``: horizontal the
    squareness D2/D1, vertical the flatness D3/D2 (each from 0.05 to 1 on ``n`` steps).

    Returns the figure and, per panel title, the (D2/D1, D3/D2) where the response peaks."""
    r21, r32 = np.meshgrid(np.linspace(0.05, 1, n), np.linspace(0.05, 1, n))
    dims = np.stack([d1_mm + 0 * r21, d1_mm * r21, d1_mm * r21 * r32], axis=-1)
    panels = {
        "SOS (8.1)": sos_activation(dims),
        "AOS printed (8.2)": aos_activation(dims),
        "AOS corrected": aos_activation_corrected(dims),
    }
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharey=True)
    for ax, (title, r) in zip(axes, panels.items()):
        levels = np.linspace(-1.5, 1, 26)
        cs = ax.contourf(r21, r32, np.clip(r, -1.5, 1), levels=levels, cmap="viridis")
        ax.set(title=title, xlabel="D2 / D1 (square face at 1)")
    axes[0].set_ylabel("D3 / D2 (flat at 0)")
    fig.colorbar(cs, ax=axes, label="response (clipped at -1.5)")
    peaks = {t: (float(r21.ravel()[r.argmax()]), float(r32.ravel()[r.argmax()])) for t, r in panels.items()}
    return fig, peaks


#: The shapes of :func:`plot_size_dependence` (name -> proportions D1 : D2 : D3).
SIZE_SHAPES = {"slab 1:1:0.25": (1, 1, 0.25), "bar 1:0.25:0.25": (1, 0.25, 0.25), "cube": (1, 1, 1)}


def plot_size_dependence(axes=None) -> np.ndarray:
    """SOS (left) and corrected AOS (right) of the :data:`SIZE_SHAPES` scaled from D1 = 40 mm to 1 m (log
    axis): the hand-opening term at work. Returns the two axes."""
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(10, 3.4), sharex=True)
    d1 = 200 * np.geomspace(0.2, 5, 200)
    a1, a2 = axes
    for name, ratio in SIZE_SHAPES.items():
        dims = d1[:, None] * np.array(ratio)
        a1.plot(d1, sos_activation(dims), label=name)
        a2.plot(d1, aos_activation_corrected(dims), label=name)
    for ax, t in ((a1, "SOS (8.1)"), (a2, "AOS corrected")):
        ax.set(xscale="log", xlabel="D1 (mm)", ylabel="response", title=t)
    a2.legend()
    return np.asarray(axes)


def plot_corners(view, measurement, crop=((100, 440), (340, 140)), axes=None) -> np.ndarray:
    """Both images of a synthetic pair (``view``, :func:`~recoglib.dorsal.synthetic.render_box_stereo`)
    with the true corners projected (cyan +), the outline corners found (red x) and the inner corner
    (yellow circle) of ``measurement``, cropped to ``crop`` = ((u from, to), (v from, to)) pixels."""
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(11, 4))
    truth = box_corners(view.true_dims_m, view.true_centre, view.true_rotation)
    m = measurement
    for ax, img, uv, side in (
        (axes[0], view.left, m.corners_left, "left"),
        (axes[1], view.right, m.corners_right, "right"),
    ):
        ax.imshow(img.rgb)
        ax.plot(*img.project(truth)[0].T, "c+", ms=10, label="true corners")
        ax.plot(*uv[:6].T, "rx", ms=8, label="outline corners")
        if m.inner_corner_used:
            ax.plot(*uv[6], "yo", mfc="none", ms=10, label="inner corner")
        ax.set(xlim=crop[0], ylim=crop[1], xlabel="u (px)", ylabel="v (px)", title=f"{side} image")
        ax.grid(False)
    axes[1].legend(loc="lower right", frameon=True, facecolor="white", framealpha=0.9)
    return np.asarray(axes)


def plot_refusal_map(survey: pd.DataFrame, method: str = "stereo", ax=None) -> plt.Axes:
    """Every survey view by its :func:`~recoglib.dorsal.survey.face_angle_deg` (horizontal) and
    elevation (vertical), coloured by the outcome of ``method`` (``ok`` or the refusal's reason)."""
    col = f"{method}_reason"
    if col not in survey.columns:
        raise ValueError(f"survey needs the column {col!r}, got {list(survey.columns)}")
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.6))
    angle = face_angle_deg(survey)
    for reason, grp in survey.groupby(col):
        ax.scatter(angle[grp.index], grp.elevation_deg, s=14, label=reason)
    ax.set(
        xlabel="angle between the view and the nearest face normal, in the table plane (deg)",
        ylabel="elevation (deg)",
        title="Where the stereo measurement fails",
    )
    ax.legend(title="stereo outcome", fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return ax


def plot_top_grasp(view, plan, ax=None) -> plt.Axes:
    """The footprint of a synthetic box (``view``) on the table and the closing direction of ``plan``'s
    fingers (red arrows, :func:`~recoglib.dorsal.approach.plan_approach`), seen from above."""
    if ax is None:
        _, ax = plt.subplots(figsize=(4.5, 4.5))
    c = box_corners(view.true_dims_m, view.true_centre, view.true_rotation)
    ax.fill(*c[[1, 3, 7, 5], :2].T, alpha=0.3, label="box footprint")
    ax.quiver(*plan.grasp_point[:2], *plan.closing[:2], scale=8, color="r", label="closing direction")
    ax.quiver(*plan.grasp_point[:2], *-plan.closing[:2], scale=8, color="r")
    width = f"{plan.grasp_width_mm:.0f}"
    ax.set(aspect="equal", xlabel="x (m)", ylabel="y (m)", title=f"Top-down grasp across the {width} mm side")
    ax.legend(loc="upper left")
    return ax
