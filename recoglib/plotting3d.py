"""Interactive 3D figures of point clouds for the book (plotly), beside its static figures.

:func:`cloud_figure` draws named point clouds (a segmented scene's object candidates, a view
with its keypoints, a grasp-likelihood map coloured by likelihood, a box's triangulated
corners) as a plotly figure a reader can rotate and zoom; :func:`show_cloud_figure` shows it as
one notebook output with two forms of the same figure:

* ``application/vnd.plotly.v1+json``, plotly's own figure JSON, which a live JupyterLab (or
  Notebook 7, VS Code) draws with the plotly renderer that the plotly package installs, with no
  plotly.js in the output;
* ``text/html``, an HTML fragment without plotly.js, which the built book shows: it serves
  ``plotly.min.js`` once, as a static file (``book/_ext/recoglib_book.py`` copies it from the
  installed plotly package and loads it on the pages that hold a figure), so the book needs no
  network and no kernel; ``_config.yml`` (``nb_mime_priority_overrides``) makes the book
  prefer this form.

Both are the same text on every run -- the figure's ``div`` id is a hash of the figure itself
(plotly picks a random one otherwise), and the JSON has no random trace ids -- so
``pytest --nbval`` compares the stored output.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping

import numpy as np
import plotly.graph_objects as go

from recoglib import rng
from recoglib.validation import integer, positive

__all__ = [
    "PLOTLY_CONFIG",
    "PLOTLY_MIME",
    "CloudFigure",
    "cloud_figure",
    "figure_html",
    "figure_json",
    "show_cloud_figure",
]

#: Plotly's options for the figures in the book: no logo, no link to the plotly cloud.
PLOTLY_CONFIG = {"displaylogo": False, "responsive": True}

#: The MIME type of plotly's figure JSON, which JupyterLab's plotly renderer draws.
PLOTLY_MIME = "application/vnd.plotly.v1+json"


def _cloud(name: str, points) -> np.ndarray:
    arr = np.asarray(points, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"cloud {name!r} must be an N x 3 array, got shape {tuple(arr.shape)}")
    if len(arr) == 0:
        raise ValueError(f"cloud {name!r} is empty")
    if not np.isfinite(arr).all():
        raise ValueError(f"cloud {name!r} has {int((~np.isfinite(arr)).any(axis=1).sum())} non-finite points")
    return arr


def cloud_figure(
    clouds: Mapping[str, np.ndarray],
    colours: Mapping[str, str] | None = None,
    values: Mapping[str, np.ndarray] | None = None,
    *,
    title: str = "",
    value_label: str = "value",
    max_points: int = 3000,
    marker_size: float | Mapping[str, float] = 2.0,
    seed: int = 0,
) -> go.Figure:
    """A plotly 3D scatter figure of named point clouds, one legend entry (trace) per cloud.

    Parameters
    ----------
    clouds
        Name -> N x 3 array of points in metres (world frame); the names are the legend.
    colours
        Name -> a CSS colour for that cloud (plotly's default colour cycle for the others).
    values
        Name -> N values per point of that cloud (e.g. a grasp likelihood): the cloud is
        coloured by them on the viridis scale, with a colour bar titled ``value_label``.
    title
        The figure title.
    max_points
        At most this many points are drawn per cloud: larger clouds are subsampled uniformly
        at random without replacement (seeded by ``seed``, points kept in their order), which
        keeps the page's HTML small.
    marker_size
        Marker diameter in pixels, for all clouds or per name (2 for a name not given).
    seed
        Seed of the subsampling (:func:`recoglib.rng`); the same seed draws the same points.

    The axes are labelled in metres and have equal scale (``aspectmode="data"``).
    """
    if not isinstance(clouds, Mapping) or not clouds:
        raise ValueError("clouds must be a non-empty mapping of name -> N x 3 points")
    colours = dict(colours or {})
    values = dict(values or {})
    for kind, given in (("colours", colours), ("values", values)):
        unknown = sorted(set(given) - set(clouds))
        if unknown:
            raise ValueError(f"{kind} name clouds that are not given: {unknown}")
    sizes = dict(marker_size) if isinstance(marker_size, Mapping) else dict.fromkeys(clouds, marker_size)
    unknown = sorted(set(sizes) - set(clouds))
    if unknown:
        raise ValueError(f"marker_size names clouds that are not given: {unknown}")
    max_points = integer("max_points", max_points, minimum=1)
    gen = rng(seed)
    fig = go.Figure()
    for name, points in clouds.items():
        pts = _cloud(name, points)
        val = None
        if name in values:
            val = np.asarray(values[name], dtype=float)
            if val.shape != (len(pts),):
                raise ValueError(f"values of {name!r} must have shape ({len(pts)},), got {tuple(val.shape)}")
            if not np.isfinite(val).all():
                raise ValueError(f"values of {name!r} hold non-finite numbers")
        keep = np.sort(gen.choice(len(pts), max_points, replace=False)) if len(pts) > max_points else slice(None)
        pts = pts[keep].astype(np.float32)
        marker = {"size": positive(f"marker size of {name!r}", sizes.get(name, 2.0))}
        if val is not None:
            marker.update(
                color=val[keep].astype(np.float32),
                colorscale="Viridis",
                # the colour range in float32, as the colours: the last bits of a float64
                # extreme differ between runs of a multithreaded normal estimate
                cmin=float(np.float32(val.min())),
                cmax=float(np.float32(val.max())),
                colorbar={"title": {"text": value_label}, "len": 0.75},
            )
        elif name in colours:
            marker["color"] = colours[name]
        fig.add_trace(
            go.Scatter3d(x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], mode="markers", name=str(name), marker=marker)
        )
    fig.update_layout(
        title={"text": title},
        height=480,
        margin={"l": 0, "r": 0, "t": 40 if title else 10, "b": 0},
        legend={"x": 0, "y": 1, "itemsizing": "constant"},
        scene={
            "xaxis": {"title": {"text": "x (m)"}},
            "yaxis": {"title": {"text": "y (m)"}},
            "zaxis": {"title": {"text": "z (m)"}},
            "aspectmode": "data",
        },
    )
    return fig


def figure_html(fig: go.Figure) -> str:
    """The figure as an HTML fragment without plotly.js, under a ``div`` id hashed from the figure."""
    div_id = "plotly-" + hashlib.sha1(fig.to_json().encode()).hexdigest()[:12]
    return fig.to_html(full_html=False, include_plotlyjs=False, div_id=div_id, config=PLOTLY_CONFIG)


def figure_json(fig: go.Figure) -> dict:
    """The figure as plotly's JSON (``data``, ``layout`` and :data:`PLOTLY_CONFIG` as ``config``).

    Arrays are encoded as plotly's typed arrays (base64), so the JSON is compact and the same
    on every run.
    """
    return {**json.loads(fig.to_json()), "config": dict(PLOTLY_CONFIG)}


class CloudFigure:
    """A plotly figure shown in a notebook as plotly's JSON (live) and as HTML (the book).

    ``_repr_mimebundle_`` gives ``application/vnd.plotly.v1+json`` (:func:`figure_json`),
    ``text/html`` (:func:`figure_html`) and a one-line ``text/plain`` naming the figure and its
    traces.

    Attributes
    ----------
    figure
        The plotly ``Figure``.
    html
        Its HTML fragment (:func:`figure_html`).
    """

    def __init__(self, figure: go.Figure):
        if not isinstance(figure, go.Figure):
            raise ValueError(f"CloudFigure needs a plotly Figure, got {type(figure).__name__}")
        self.figure = figure
        self.html = figure_html(figure)

    def __repr__(self) -> str:
        title = self.figure.layout.title.text or "untitled"
        names = ", ".join(str(t.name) for t in self.figure.data)
        return f"interactive 3D figure {title!r}: {len(self.figure.data)} clouds ({names})"

    def _repr_mimebundle_(self, include=None, exclude=None) -> dict:
        return {PLOTLY_MIME: figure_json(self.figure), "text/html": self.html, "text/plain": repr(self)}


def show_cloud_figure(fig: go.Figure) -> CloudFigure:
    """Show ``fig`` in a notebook: the cell's output is the :class:`CloudFigure` of ``fig``.

    A live notebook draws it with plotly's renderer, the built book as :func:`figure_html`
    with the ``plotly.min.js`` it serves; neither output carries plotly.js.
    """
    return CloudFigure(fig)
