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

from recoglib.dorsal.cip import activation_spread, aos_activation, cip_activations
from recoglib.dorsal.synthetic import BOX_SIGNS, box_corners

__all__ = [
    "box_edge_points",
    "plot_activation_plane",
    "plot_box_in_cip_plane",
    "plot_dimension_errors",
    "plot_stereo_outcomes",
    "stereo_box_figure",
]

_DIMS = ("D1", "D2", "D3")


def plot_dimension_errors(survey: pd.DataFrame, axes=None, percentile: float = 99.5) -> np.ndarray:
    """Histograms of the relative dimension errors (%), stereo (left) and point cloud (right), per dimension.

    Each panel counts, per dimension D1-D3, the views its method measured (``stereo_ok`` /
    ``cloud_ok``, errors ``<method>_err1..3`` from :func:`recoglib.dorsal.survey.run_survey`); both
    share an x range symmetric about 0 that covers the ``percentile``-th percentile of all
    absolute errors. Returns the two axes.
    """
    need = {f"{m}_{c}" for m in ("stereo", "cloud") for c in ("ok", "err1", "err2", "err3")}
    if not need <= set(survey.columns):
        raise ValueError(f"survey needs columns {sorted(need)}, got {list(survey.columns)}")
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharex=True)
    errs = {
        m: 100 * survey.loc[survey[f"{m}_ok"].astype(bool), [f"{m}_err{i}" for i in (1, 2, 3)]].to_numpy(float)
        for m in ("stereo", "cloud")
    }
    pooled = np.abs(np.concatenate([e.ravel() for e in errs.values()]))
    if pooled.size == 0:
        raise ValueError("no view was measured by either method")
    half = max(0.25, float(np.ceil(4 * np.percentile(pooled, percentile)) / 4))
    bins = np.linspace(-half, half, 41)
    for ax, (method, e) in zip(axes, errs.items()):
        for i, lab in enumerate(_DIMS):
            ax.hist(np.clip(e[:, i], -half, half), bins=bins, histtype="step", lw=1.6, label=lab)
        ax.set(
            xlabel="relative error (%)",
            ylabel="measured views",
            title=f"{'stereo corners' if method == 'stereo' else 'point cloud'}: {len(e)} views",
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
