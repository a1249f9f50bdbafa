"""Outlines of known shape, rasterised like a rendered silhouette, to check the V4 measures.

The curvedness index (thesis section 8.4.2) has exact values for simple outlines: 0 for a
polygon, 1 for a circle, ``pi d / (pi d + 2 L)`` for a stadium (two half-discs of diameter ``d``
joined by straight sides of length ``L``). These functions draw such outlines at any size and
rotation into a black image, filled with a light grey and without anti-aliasing -- the way a
simulated camera shows a light object on a black background -- so that the measures can be
tested on the same kind of pixel contour they meet in the chapter.
"""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd

from recoglib.v4.curvedness import curvedness_split
from recoglib.v4.segmentation import segment
from recoglib.validation import positive

__all__ = [
    "rectangle_outline",
    "circle_outline",
    "stadium_outline",
    "stadium_curved_fraction",
    "rasterise",
    "validation_table",
]


def _rotate(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return points @ np.array([[c, s], [-s, c]])


def rectangle_outline(width: float, height: float, angle_rad: float = 0.0) -> np.ndarray:
    """The 4 corners of a ``width`` x ``height`` rectangle centred at the origin, rotated by ``angle_rad`` rad."""
    w, h = positive("width", width) / 2, positive("height", height) / 2
    return _rotate(np.array([[-w, -h], [w, -h], [w, h], [-w, h]]), angle_rad)


def circle_outline(radius: float, n: int = 720) -> np.ndarray:
    """``n`` points of a circle of ``radius`` centred at the origin."""
    r = positive("radius", radius)
    t = np.linspace(0.0, 2 * np.pi, int(n), endpoint=False)
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def stadium_outline(diameter: float, length: float, angle_rad: float = 0.0, n: int = 2000) -> np.ndarray:
    """``n`` points, equally spaced in length, of a stadium: straight sides ``length``, end diameter ``diameter``."""
    d = positive("diameter", diameter)
    L = float(length)
    if not (np.isfinite(L) and L >= 0):
        raise ValueError(f"length must be non-negative and finite, got {length}")
    r = d / 2
    arc = np.pi * r
    s = np.linspace(0.0, 2 * L + 2 * arc, int(n), endpoint=False)
    x = np.empty_like(s)
    y = np.empty_like(s)
    bottom = s < L
    right = (s >= L) & (s < L + arc)
    top = (s >= L + arc) & (s < 2 * L + arc)
    left = s >= 2 * L + arc
    x[bottom], y[bottom] = -L / 2 + s[bottom], -r
    a = (s[right] - L) / r
    x[right], y[right] = L / 2 + r * np.sin(a), -r * np.cos(a)
    x[top], y[top] = L / 2 - (s[top] - L - arc), r
    a = (s[left] - 2 * L - arc) / r
    x[left], y[left] = -L / 2 - r * np.sin(a), r * np.cos(a)
    return _rotate(np.column_stack([x, y]), angle_rad)


def stadium_curved_fraction(diameter: float, length: float) -> float:
    """Exact curvedness of a stadium: ``pi d / (pi d + 2 L)``."""
    d = positive("diameter", diameter)
    return float(np.pi * d / (np.pi * d + 2 * float(length)))


def rasterise(
    points: np.ndarray, value: int = 200, margin: int = 20, offset: tuple[float, float] = (0.0, 0.0)
) -> np.ndarray:
    """Fill the polygon ``points`` (``(x, y)``, any origin) into a black uint8 image, no anti-aliasing.

    The image is just large enough to hold the shape with ``margin`` black pixels around it;
    ``offset`` shifts the shape by a fraction of a pixel, so tests can vary the pixel phase.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3 or not np.all(np.isfinite(p)):
        raise ValueError(f"points must be a finite (N >= 3, 2) array, got shape {p.shape}")
    if not (0 < int(value) <= 255) or int(margin) < 1:
        raise ValueError(f"value must lie in 1..255 and margin be at least 1, got {value}, {margin}")
    lo = p.min(axis=0)
    q = p - lo + int(margin) + np.asarray(offset, dtype=np.float64)
    size = np.ceil(q.max(axis=0)).astype(int) + int(margin) + 1
    img = np.zeros((size[1], size[0]), np.uint8)
    fixed = np.round(q * 16).astype(np.int32).reshape(-1, 1, 2)
    cv2.fillPoly(img, [fixed], int(value), lineType=cv2.LINE_8, shift=4)
    return img


def validation_table(scales=(60, 120, 240), angles_rad=(0.0, 0.5, 1.2), **params):
    """Curvedness index of rasterised outlines of known curved fraction, as a table.

    For every ``scale`` (pixels: the square's half side, the circle's radius, the stadium's end
    diameter) and rotation ``angle`` (rad): a square (exact index 0), a circle (1) and two
    stadiums (straight sides 1 and 3 times the diameter; exact ``pi d / (pi d + 2 L)``).
    Columns: ``shape``, ``scale_px``, ``angle_rad``, ``perimeter_px``, ``exact``, ``measured``,
    ``error``. Keyword ``params`` go to :func:`recoglib.v4.curvedness.curvedness_split`.
    """
    rows = []
    for scale in scales:
        for angle in angles_rad:
            shapes = [
                ("square", rectangle_outline(2 * scale, 2 * scale, angle), 0.0),
                ("circle", circle_outline(scale), 1.0),
            ]
            for ratio in (1.0, 3.0):
                shapes.append(
                    (
                        f"stadium L = {ratio:g} d",
                        stadium_outline(scale, ratio * scale, angle),
                        stadium_curved_fraction(scale, ratio * scale),
                    )
                )
            for name, pts, exact in shapes:
                split = curvedness_split(segment(rasterise(pts)).contour, **params)
                rows.append(
                    {
                        "shape": name,
                        "scale_px": scale,
                        "angle_rad": angle,
                        "perimeter_px": split.perimeter,
                        "exact": exact,
                        "measured": split.curvedness,
                        "error": split.curvedness - exact,
                    }
                )
    return pd.DataFrame(rows)
