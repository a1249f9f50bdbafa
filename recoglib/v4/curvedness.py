"""Curvedness index: the share of a contour's length that lies in curved features (thesis section 8.4.2).

The thesis's second representation for area V4 (section 8.4.2, tested in section 8.5.2 and Table
8.1) reduces an object's outline to one number, the curvedness index: the length of the
contour's curved features divided by the contour's total length. A box's silhouette is a
polygon (index near 0), a sphere's a circle (index 1), a cylinder's two straight sides joined
by two elliptical arcs (in between). The thesis does not say how a contour is split into
straight and curved features; this module does it as below. Every length is a fraction of the
contour length ``P`` (so the split does not change with image size), except one floor in pixels
against the pixel grid's staircase.

1. **Resampling and light smoothing.** The pixel contour is resampled at ``M = max(round(P), 128)``
   points equally spaced along its length and smoothed with a periodic Gaussian of standard
   deviation ``sigma_c = max(corner_smoothing * P, min_smoothing_px)``. This removes most of the
   staircase while keeping corners sharp. Lengths are measured on this curve.
2. **Turning.** From the tangent direction ``theta`` of the smoothed curve, the *turning* over a
   stretch is the change of ``theta`` along it (radians); a simple closed contour turns by
   ``2*pi`` in all.
3. **Corners.** A corner is turning packed into a short stretch between two nearly straight
   flanks. For a window of ``W`` samples the turning ``T`` inside it and the turnings ``F_l, F_r``
   of the two flanks (``W/2`` samples each, just outside) are computed at every point; a point
   is a corner if ``|T|`` is a local maximum, ``|T| >= corner_angle_deg`` and
   ``|T| >= concentration * (|T| + max(|F_l|, |F_r|))``. An arc longer than about ``2 W`` turns at
   the same rate in window and flanks, so the ratio stays near 2/3 and arcs fail the test
   (default ``concentration`` 0.9). Windows grow from ``corner_window * P`` to
   ``max_corner_span * P`` (both widened by the blur ``2 sigma_c`` on each side), so that two
   corners joined by a short box edge, or a slightly rounded corner, are found as one corner
   at a larger window. The turning of each corner is removed (its window takes the mean
   turning rate of its flanks).
4. **Curved points.** The turning left after step 3 is smoothed further (to a total
   ``smoothing * P``). A point is curved when the mean curvature over a window of
   ``window * P`` around it, times ``P``, reaches ``curvature_threshold`` (default ``pi``). A circle
   has curvature times perimeter ``2*pi`` everywhere, so the rule reads "curved means a radius
   of curvature below ``P / pi``", twice that of the circle with the same perimeter.
5. **Clean-up.** Curved runs shorter than ``min_run * P`` become straight, then straight runs
   shorter than that between curved ones become curved. Finally each curved run is shortened
   at both ends by the spread the window gives a step of curvature (half the window times
   ``1 - 2 * curvature_threshold / (k P)``, with ``k`` the run's mean curvature), so that a
   stadium's arcs end where its straight sides begin.

On rasterised test shapes (``tests/test_v4_curvedness.py``) a square gives 0, a circle 1 and a
stadium of diameter ``d`` and straight length ``L`` its exact curved fraction
``pi d / (pi d + 2 L)`` within 0.03 for contours of 300 pixels and more, at any rotation.

:func:`curvedness_split` returns the whole split (points, curved flags, corners) for
plotting; :func:`curvedness_index` returns the index only.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from types import MappingProxyType

import numpy as np
from scipy.ndimage import gaussian_filter1d, maximum_filter1d

from recoglib.validation import fraction, in_range, number, positive

__all__ = ["CurvednessParams", "ContourSplit", "curvedness_split", "curvedness_index", "DEFAULT_PARAMETERS"]


@dataclass(frozen=True)
class CurvednessParams:
    """Parameters of the straight/curved split (module docstring, steps 1-5). Lengths are fractions
    of the contour length ``P``.

    - ``smoothing``: total smoothing of the turning before curved points are found (step 4), in (0, 0.1].
    - ``corner_smoothing``: smoothing of the turning for corner detection (step 2), in (0, 0.1].
    - ``min_smoothing_px``: floor (pixels) of both smoothings, for small contours, in [0, 20].
    - ``corner_window``: window over which a corner's turning is summed (step 3), in (0, 0.2].
    - ``max_corner_span``: largest window a corner may grow to (step 3), in (0, 0.25].
    - ``corner_angle_deg``: smallest turning (deg) of a corner, in (0, 180).
    - ``concentration``: share of a window's turning its corner must concentrate, in (0, 1].
    - ``window``: window of the mean curvature of a curved point (step 4), in (0, 0.25].
    - ``curvature_threshold``: mean curvature times ``P`` at which a point is curved (pi: a radius of
      curvature below ``P / pi``), positive.
    - ``min_run``: shortest curved or straight run kept (step 5), in (0, 0.25].
    """

    smoothing: float = 0.01
    corner_smoothing: float = 0.004
    min_smoothing_px: float = 3.0
    corner_window: float = 0.03
    max_corner_span: float = 0.09
    corner_angle_deg: float = 5.0
    concentration: float = 0.9
    window: float = 0.04
    curvature_threshold: float = float(np.pi)
    min_run: float = 0.02

    def __post_init__(self):
        for name, upper in (
            ("smoothing", 0.1),
            ("corner_smoothing", 0.1),
            ("corner_window", 0.2),
            ("window", 0.25),
            ("max_corner_span", 0.25),
            ("min_run", 0.25),
            ("concentration", 1.0),
        ):
            object.__setattr__(self, name, fraction(name, getattr(self, name), upper))
        object.__setattr__(self, "corner_angle_deg", number("corner_angle_deg", self.corner_angle_deg))
        if not (0.0 < self.corner_angle_deg < 180.0):
            raise ValueError(f"corner_angle_deg must lie in (0, 180), got {self.corner_angle_deg}")
        object.__setattr__(self, "min_smoothing_px", in_range("min_smoothing_px", self.min_smoothing_px, 0.0, 20.0))
        object.__setattr__(self, "curvature_threshold", positive("curvature_threshold", self.curvature_threshold))


#: The default parameters as a read-only mapping (name -> value), in field order.
DEFAULT_PARAMETERS = MappingProxyType(asdict(CurvednessParams()))


@dataclass(frozen=True)
class ContourSplit:
    """A contour split into straight and curved parts.

    ``points`` are the ``M`` resampled, smoothed contour points ``(x, y)``; ``curved[i]`` says
    whether the piece from point ``i`` to point ``i + 1`` (cyclically) is curved; ``lengths[i]`` is
    that piece's length; ``corners`` are the indices of detected corners.
    """

    points: np.ndarray
    curved: np.ndarray
    lengths: np.ndarray
    corners: np.ndarray

    @property
    def perimeter(self) -> float:
        """Length of the smoothed contour, pixels."""
        return float(self.lengths.sum())

    @property
    def curvedness(self) -> float:
        """Curved length over total length: the curvedness index (thesis section 8.4.2)."""
        return float(self.lengths[self.curved].sum() / self.lengths.sum())

    def runs(self) -> list[tuple[int, int, bool]]:
        """Maximal runs ``(start, stop, curved)`` of equal label, ``stop`` exclusive, cyclic order.

        A run may wrap past the end: then ``stop`` is larger than ``len(points)`` and indices are
        taken modulo ``len(points)``.
        """
        return [(int(a), int(b), bool(v)) for a, b, v in _runs(self.curved)]

    def polylines(self) -> list[tuple[np.ndarray, bool]]:
        """Each run as a polyline of points (including its end point) and its label, for plotting."""
        m = len(self.points)
        out = []
        for a, b, v in self.runs():
            idx = np.arange(a, b + 1) % m
            out.append((self.points[idx], v))
        return out


def _runs(flags: np.ndarray) -> list[tuple[int, int, bool]]:
    """Cyclic runs of equal value: list of (start, stop, value) with start in [0, n)."""
    n = flags.size
    change = np.flatnonzero(flags != np.roll(flags, 1))
    if change.size == 0:
        return [(0, n, bool(flags[0]))]
    starts = change
    stops = np.append(change[1:], change[0] + n)
    return [(int(a), int(b), bool(flags[a])) for a, b in zip(starts, stops)]


def _cyclic_sum(values: np.ndarray, starts: np.ndarray, width: int) -> np.ndarray:
    """Sum of ``values[start:start + width]`` taken cyclically, for each start."""
    n = values.size
    width = int(min(max(width, 1), n))
    csum = np.concatenate([[0.0], np.cumsum(np.concatenate([values, values]))])
    a = np.mod(starts, n)
    return csum[a + width] - csum[a]


def _relabel_short(flags: np.ndarray, value: bool, min_len: int) -> np.ndarray:
    """Flip runs equal to ``value`` that are shorter than ``min_len`` (cyclic)."""
    out = flags.copy()
    runs = _runs(out)
    if len(runs) == 1:
        return out
    n = out.size
    for a, b, v in runs:
        if v == value and (b - a) < min_len:
            out[np.arange(a, b) % n] = not value
    return out


def _split_params(params: CurvednessParams | None, overrides: dict) -> CurvednessParams:
    """Return the parameters of :func:`curvedness_split`.

    ``params`` (default: the defaults) with single fields replaced by ``overrides``; ValueError
    for another type or an unknown field.
    """
    prm = CurvednessParams() if params is None else params
    if not isinstance(prm, CurvednessParams):
        raise ValueError(f"params must be CurvednessParams, got {type(prm).__name__}")
    if overrides:
        unknown = set(overrides) - set(DEFAULT_PARAMETERS)
        if unknown:
            raise ValueError(f"unknown curvedness parameter(s) {sorted(unknown)}; known: {list(DEFAULT_PARAMETERS)}")
        prm = replace(prm, **overrides)
    return prm


def _distinct_points(contour: np.ndarray) -> np.ndarray:
    """Return the contour as an ``(N, 2)`` float array with repeated points dropped.

    A closing point equal to the first is among those dropped; ValueError for another shape, NaN
    or fewer than 8 points.
    """
    c = np.asarray(contour)
    if c.ndim == 3 and c.shape[1] == 1:
        c = c[:, 0, :]
    if c.ndim != 2 or c.shape[1] != 2:
        raise ValueError(f"contour must be an (N, 2) array of (x, y) points, got shape {c.shape}")
    c = c.astype(np.float64)
    if not np.all(np.isfinite(c)):
        raise ValueError("contour contains NaN or infinite coordinates")
    step = np.roll(c, -1, axis=0) - c
    keep = np.hypot(step[:, 0], step[:, 1]) > 0
    c = c[keep]
    if len(c) < 8:
        raise ValueError(f"contour must have at least 8 distinct points, got {len(c)}")
    return c


def _find_corners(turn: np.ndarray, sigma_c: float, prm: CurvednessParams) -> tuple[np.ndarray, np.ndarray]:
    """Find the corners of a turning signal (step 3 of :func:`curvedness_split`).

    Corners are turning packed between two nearly straight flanks, at growing window sizes, in
    the turning signal ``turn`` blurred by ``sigma_c`` samples. Returns the sorted corner indices
    and the turning with each corner's turning replaced by its flanks' mean.
    """
    m = turn.size
    blur = int(np.ceil(2.0 * sigma_c))
    base = max(int(round(prm.corner_window * m)), 4) + 2 * blur
    widest = max(int(round(prm.max_corner_span * m)) + 2 * blur, base)
    sizes = sorted({base} | {int(v) for v in np.round(base * np.array([1.5, 2.0, 3.0, 4.0])) if v <= widest})
    idx = np.arange(m)
    excised = turn.copy()
    found: list[int] = []
    for wc in sizes:
        half = wc // 2
        flank = max(wc // 2, 2)
        t_c = _cyclic_sum(excised, idx - half, wc)
        f_left = _cyclic_sum(excised, idx - half - flank, flank)
        f_right = _cyclic_sum(excised, idx - half + wc, flank)
        mag = np.abs(t_c)
        f_max = np.maximum(np.abs(f_left), np.abs(f_right))
        neighbourhood = maximum_filter1d(mag, size=2 * half + 1, mode="wrap")
        is_corner = (
            (mag >= neighbourhood)
            & (mag >= np.deg2rad(prm.corner_angle_deg))
            & (mag >= prm.concentration * (mag + f_max))
        )
        candidates = np.flatnonzero(is_corner)
        candidates = candidates[np.argsort(-mag[candidates], kind="stable")]
        kept: list[int] = []
        for i in candidates:  # non-maximum suppression over a handful of candidates
            if all(min(abs(i - j), m - abs(i - j)) >= wc for j in kept):
                kept.append(int(i))
        for i in kept:  # a polygon has a handful of corners; the work per corner is vectorised
            excised[np.arange(i - half, i - half + wc) % m] = 0.5 * (f_left[i] + f_right[i]) / flank
        found.extend(kept)
    return np.array(sorted(found), dtype=np.int64), excised


def _trim_junctions(curved: np.ndarray, smooth_turn: np.ndarray, w: int, kappa: float) -> np.ndarray:
    """Undo the window's spread at curved/straight junctions (step 5 of :func:`curvedness_split`).

    Each curved run loses, at both ends, the part into which a window of ``w`` samples spread its
    curvature.
    """
    m = curved.size
    runs = _runs(curved)
    if len(runs) <= 1:
        return curved
    out = curved.copy()
    for a, b, v in runs:
        if not v:
            continue
        idx = np.arange(a, b) % m
        k_p = abs(smooth_turn[idx].sum()) * m / (b - a)
        trim = int(round(0.5 * w * max(0.0, 1.0 - 2.0 * kappa / k_p))) if k_p > 0 else 0
        trim = min(trim, (b - a) // 4)
        if trim:
            out[np.arange(a, a + trim) % m] = False
            out[np.arange(b - trim, b) % m] = False
    return out


def curvedness_split(contour: np.ndarray, params: CurvednessParams | None = None, **overrides) -> ContourSplit:
    """Split a closed contour into straight and curved parts (method in the module docstring).

    ``contour`` is an ``(N, 2)`` array of ``(x, y)`` points of a closed outline (pixel contours
    from :func:`recoglib.v4.segmentation.outer_contour`, or any sampled curve). ``params`` are the
    :class:`CurvednessParams` (default: the defaults); keyword ``overrides`` replace single fields
    (``curvedness_split(c, window=0.05)``). Raises ``ValueError`` for fewer than 8 distinct points,
    a contour of zero length, or parameters outside their ranges.
    """
    prm = _split_params(params, overrides)
    c = _distinct_points(contour)
    step = np.roll(c, -1, axis=0) - c
    seg = np.hypot(step[:, 0], step[:, 1])
    perimeter = float(seg.sum())

    # 1. Resample uniformly along the length; light periodic smoothing for corners and lengths.
    m = max(int(round(perimeter)), 128)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    closed = np.vstack([c, c[:1]])
    u = np.arange(m) * (perimeter / m)
    pts = np.column_stack([np.interp(u, s, closed[:, 0]), np.interp(u, s, closed[:, 1])])
    px_per_sample = perimeter / m
    sigma_c = max(prm.corner_smoothing * m, prm.min_smoothing_px / px_per_sample)
    pts = gaussian_filter1d(pts, sigma_c, axis=0, mode="wrap")

    # 2. Tangent direction and turning per point (point i lies between pieces i - 1 and i).
    d = np.roll(pts, -1, axis=0) - pts
    lengths = np.hypot(d[:, 0], d[:, 1])
    if not np.all(lengths > 0):
        raise ValueError("contour degenerates to repeated points after smoothing; it is too small")
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = np.angle(np.exp(1j * (heading - np.roll(heading, 1))))

    # 3. Corners.
    corners, excised = _find_corners(turn, sigma_c, prm)

    # The curvature test works on a more strongly smoothed turning signal (total blur sigma).
    sigma = max(prm.smoothing * m, sigma_c)
    extra = np.sqrt(max(sigma**2 - sigma_c**2, 0.0))
    smooth_turn = gaussian_filter1d(excised, extra, mode="wrap") if extra > 0.5 else excised

    # 4. Curved points: mean curvature over the window, times the perimeter.
    w = max(int(round(prm.window * m)), 3)
    t_w = _cyclic_sum(smooth_turn, np.arange(m) - w // 2, w)
    curved = np.abs(t_w) * m / w >= prm.curvature_threshold

    # 5. Clean-up of short runs, then the window-spread correction at curved/straight junctions.
    r = max(int(round(prm.min_run * m)), 1)
    curved = _relabel_short(curved, True, r)
    curved = _relabel_short(curved, False, r)
    curved = _trim_junctions(curved, smooth_turn, w, prm.curvature_threshold)
    return ContourSplit(points=pts, curved=curved, lengths=lengths, corners=corners)


def curvedness_index(contour: np.ndarray, params: CurvednessParams | None = None, **overrides) -> float:
    """Curvedness index of a closed contour: curved length / total length (thesis section 8.4.2).

    ``params`` and keyword ``overrides`` are those of :func:`curvedness_split`.
    """
    return curvedness_split(contour, params, **overrides).curvedness
