"""Figures of chapter 9: the network's structure (Fig. 3 of Madry et al. 2012), grasp maps in
front, top and back views (Fig. 12) and the scene maps for every task (Fig. 13)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import networkx as nx
import numpy as np
from matplotlib.patches import Rectangle

from recoglib.plotting import COLUMN_WIDTH_IN
from recoglib.tasknet.models import surface_samples
from recoglib.tasknet.transfer import GraspMap

__all__ = [
    "draw_box_fits",
    "draw_boxes",
    "draw_execution_rates",
    "draw_grasp_map_views",
    "draw_network",
    "draw_scene_maps",
]

_LAYOUT = {
    "task": (0.0, 1.0),
    "obcl": (-1.0, 0.55),
    "size": (-1.6, 0.0),
    "pshcv": (-0.8, 0.0),
    "pos": (0.2, 0.4),
    "dir": (1.1, 0.55),
    "coc": (0.0, -0.45),
    "fcon": (0.9, -0.45),
    "fvol": (1.6, 0.0),
}


def draw_network(edges, ax=None, title: str = ""):
    """Draw a network structure over the nine variables of Table I (fixed layout)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3.6))
    g = nx.DiGraph()
    g.add_nodes_from(_LAYOUT)
    g.add_edges_from(edges)
    nx.draw_networkx(
        g,
        pos=_LAYOUT,
        ax=ax,
        node_color="#dde6f0",
        node_size=900,
        font_size=9,
        arrowsize=12,
        edgecolors="#4a6a8a",
        connectionstyle="arc3,rad=0.08",
    )
    ax.set_title(title)
    ax.set_axis_off()
    return ax


def draw_grasp_map_views(gm: GraspMap, cloud, axes=None, vmax: float | None = None):
    """Front (seen from the camera, -x), top and back (seen from +x) views of a grasp map over the
    object's cloud; brighter points are likelier grasp positions. Returns the scatter of the last view."""
    if axes is None:
        _, axes = plt.subplots(1, 3, figsize=(9, 3.2))
    P, L, c = gm.points, gm.likelihood, gm.centre
    cloud = np.asarray(cloud)
    vmax = float(L.max()) if vmax is None else vmax
    views = [
        ("front (camera side)", P[:, 0] <= c[0], 1, 2, 1.0),
        ("top", np.ones(len(P), bool), 1, 0, 1.0),
        ("back (unseen)", P[:, 0] >= c[0], 1, 2, -1.0),
    ]
    sc = None
    for ax, (name, sel, h, v, flip) in zip(axes, views):
        ax.scatter(flip * cloud[:, h], cloud[:, v], s=1, c="0.6", label="segmented cloud")
        order = np.argsort(L[sel])
        sc = ax.scatter(
            flip * P[sel][order, h],
            P[sel][order, v],
            c=L[sel][order],
            s=14,
            cmap="inferno",
            vmin=0,
            vmax=vmax,
            edgecolors="0.3",
            linewidths=0.2,
            label="grasp-map points",
        )
        ax.set_aspect("equal")
        ax.set_title(name)
        ax.set_xlabel("-y (m)" if flip < 0 else "y (m)")
        ax.set_ylabel("x (m)" if v == 0 else "z (m)")
    axes[0].legend(fontsize=7, loc="lower left", markerscale=2)
    return sc


def draw_scene_maps(
    rgb,
    clouds,
    maps_by_task: dict,
    order_by_task: dict | None = None,
    figsize=(COLUMN_WIDTH_IN, 11.0),
    colour_label: str = "P(pos, obcl | task)",
):
    """The scene image and, for every task, the top view of all objects' grasp maps, each task on
    its own colour scale (from 0 to that task's highest likelihood, its colour bar beside it, so
    that a task whose maps are all low is not drawn dark by another's peak); with
    ``order_by_task`` the objects are numbered in grasp order. The legend stands below the panels.

    ``colour_label`` names what the maps' likelihoods are: the default fits maps made with
    ``grasp_map(..., joint=True)``; pass ``"P(pos | obcl, task)"`` for maps made without it.
    The panels stand two to a row, at the book's column width (``figsize``)."""
    tasks = list(maps_by_task)
    if not 1 <= len(tasks) <= 5:
        raise ValueError(f"maps_by_task must hold 1 to 5 tasks, got {len(tasks)}")
    fig, axes = plt.subplots(3, 2, figsize=figsize, layout="constrained")
    axes = axes.ravel()
    axes[0].imshow(rgb)
    axes[0].set_title("scene (camera view)")
    axes[0].set_xlabel("u (pixel)")
    axes[0].set_ylabel("v (pixel)")
    for j, (ax, task) in enumerate(zip(axes[1:], tasks)):
        vmax = max(float(m.likelihood.max()) for m in maps_by_task[task])
        for n, cl in enumerate(clouds):
            ax.scatter(cl[:, 1], cl[:, 0], s=0.5, c="0.7", label="segmented clouds" if n == 0 else None)
        for n, m in enumerate(maps_by_task[task]):
            k = np.argsort(m.likelihood)
            sc = ax.scatter(
                m.points[k, 1],
                m.points[k, 0],
                c=m.likelihood[k],
                s=5,
                cmap="inferno",
                vmin=0,
                vmax=vmax,
                label="grasp-map points" if n == 0 else None,
            )
        if order_by_task is not None:
            for rank, i in enumerate(order_by_task[task]):
                cx = maps_by_task[task][i].centre
                ax.annotate(str(rank + 1), (cx[1], cx[0]), color="tab:blue", fontsize=11, weight="bold", ha="center")
        ax.set_title(task)
        ax.set_aspect("equal")
        ax.invert_xaxis()
        ax.set_xlabel("y (m)")
        ax.set_ylabel("x (m)")
        fig.colorbar(sc, ax=ax, label=colour_label, shrink=0.85)
        if j == 0:
            handles, labels = ax.get_legend_handles_labels()
    for ax in axes[1 + len(tasks) :]:
        ax.axis("off")
    title = "blue numbers: grasp order" if order_by_task is not None else None
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=9, markerscale=4, title=title)
    return fig


def draw_boxes(model, ax=None, seed: int = 0):
    """Side view (x-z, object frame) of a model's surface samples and its box decomposition."""
    if ax is None:
        _, ax = plt.subplots(figsize=(3, 3))
    pts = surface_samples(model.spec.geometry, 3000, seed) - model.offset
    ax.scatter(pts[:, 0], pts[:, 2], s=0.5, c="0.6", label="surface samples")
    for i, b in enumerate(model.boxes):
        colour = "tab:red" if i == model.handle else f"C{i}"
        label = "handle box" if i == model.handle else f"box {i}"
        ax.add_patch(
            Rectangle((b.lo[0], b.lo[2]), b.extents[0], b.extents[2], fill=False, lw=1.6, ec=colour, label=label)
        )
    # a square window around the model on equal axes: a long, flat model is not squashed into a strip
    lo, hi = pts[:, [0, 2]].min(0), pts[:, [0, 2]].max(0)
    mid, half = (lo + hi) / 2, 0.6 * float(np.max(hi - lo))
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_aspect("equal")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, markerscale=8, frameon=False)
    ax.set_title(model.key.replace("_", " "))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    return ax


def draw_box_fits(models, ncols: int = 2, seed: int = 0) -> plt.Figure:
    """The box decompositions of several models (:func:`draw_boxes`), ``ncols`` to a row.

    Parameters
    ----------
    models : sequence of GraspModel
        The models to draw, in order (:func:`recoglib.tasknet.database_models`).
    ncols : int
        Panels per row; the figure is the book's column wide (:data:`COLUMN_WIDTH_IN`).
    seed : int
        Seed of the surface samples drawn in grey.

    Returns
    -------
    matplotlib.figure.Figure
    """
    models = list(models)
    if not models:
        raise ValueError("models must name at least one model")
    if isinstance(ncols, bool) or not isinstance(ncols, int) or ncols < 1:
        raise ValueError(f"ncols must be a whole number of at least 1, got {ncols!r}")
    ncols = min(ncols, len(models))
    nrows = -(-len(models) // ncols)
    width = COLUMN_WIDTH_IN
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(width, nrows * (width / ncols + 0.6)), squeeze=False, layout="constrained"
    )
    for ax, model in zip(axes.flat, models):
        draw_boxes(model, ax, seed=seed)
    for ax in axes.flat[len(models) :]:
        ax.axis("off")
    return fig


def draw_execution_rates(rates, ax=None):
    """Executed task success (%) per task, one bar per choice (``ExecutionSummary.rates``).

    Parameters
    ----------
    rates : pandas.DataFrame
        Shares 0 to 1, one row per task, the columns ``task-blind``, ``task-aware``,
        ``task-aware, label tie-break``, ``task-aware, opening rule`` and ``end to end``
        (:func:`recoglib.tasknet.execution_summary`).
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure the book's column wide if not given.

    Returns
    -------
    matplotlib.axes.Axes
    """
    columns = ["task-blind", "task-aware", "task-aware, label tie-break", "task-aware, opening rule", "end to end"]
    missing = [c for c in columns if c not in getattr(rates, "columns", [])]
    if missing:
        raise ValueError(f"rates lacks the columns {missing}")
    if ax is None:
        _, ax = plt.subplots(figsize=(COLUMN_WIDTH_IN, 4.2), layout="constrained")
    (100 * rates[columns]).plot.bar(rot=0, ax=ax, color=["0.6", "tab:blue", "tab:orange", "tab:purple", "tab:green"])
    ax.set(ylabel="executed task success (%)", xlabel="task", ylim=(0, 105))
    labels = [
        "task-blind grasp",
        "task-aware (network alone)",
        "task-aware, label tie-break",
        "task-aware, opening rule",
        "end to end (first by C)",
    ]
    ax.legend(labels, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2, fontsize=9, frameon=False)
    return ax
