"""Principal dimensions and pose of a box from one stereo pair (thesis section 8.4.3, Fig. 8.4).

The thesis measures :math:`D_1 \\ge D_2 \\ge D_3` by detecting the box's principal corners in both
images of the stereo pair and triangulating them. This module does the same in the steps below.

1. **Silhouette.** The object's pixels: the segmentation image of the rig (``body_id``) or, on the
   black background of the experiments (section 8.5.1), a grey-level threshold.
2. **Outline corners.** When three faces are visible the outline of a box is a hexagon (Fig. 8.4).
   ``cv2.approxPolyDP`` on the convex hull of the silhouette gives approximate vertices (two
   vertices a few pixels apart, which the pixel hull leaves at a sharp tip, are merged into the
   meeting point of the neighbouring sides); six are required. Each side is then re-fitted as a
   straight line (``cv2.fitLine``, Huber loss) to the boundary pixels of its middle part, moved
   outwards by half a pixel (boundary pixel centres lie on average half a pixel inside the true
   edge), and consecutive lines are intersected; a second pass repeats the fit between the
   refined corners. The vertices are sub-pixel accurate without needing face shading, which the
   rig's headlight makes weak.
3. **Inner corner.** The corner where the three visible faces meet lies inside the hexagon.
   Under perspective each inner edge points at the vanishing point of the two hexagon sides
   parallel to it, so the inner corner is the least-squares meeting point of three lines, each
   joining an alternate hexagon vertex to a vanishing point (computed in homogeneous coordinates,
   so parallel sides are no special case). Alternating vertices can be chosen in two ways (the
   Necker ambiguity): one gives the visible corner, the other the hidden far corner. The two are
   told apart by the image: real face boundaries run along the visible corner's three inner
   edges, so the candidate whose inner edges carry the stronger grey-level gradient wins, if
   clearly (``junction_ratio``); otherwise the inner corner is left out and the six outline
   corners are used alone.
4. **Matching.** The six vertices of the left and right outlines are matched as a whole by
   trying the six cyclic shifts (both outlines run counter-clockwise) and keeping the one with
   the smallest epipolar distance, measured with the fundamental matrix of ``P_left, P_right``
   (for the rig's rectified pair that is just the row difference). The match is rejected if a
   vertex is further than ``epipolar_tol_px`` from its epipolar line.
5. **Triangulation and box fit.** ``cv2.triangulatePoints`` gives the 3D corners. Each outline
   side is a box edge, opposite sides belong to the same axis, so every corner ``X_i`` has a
   known sign vector ``s_i`` in ``{-1, +1}^3`` and ``X_i = c + M s_i`` is linear in the centre
   ``c`` and the half-edge matrix ``M``: a least-squares solve over all corners (each dimension is
   measured on two opposite sides). The dimensions are twice the column norms of ``M`` and the
   rotation the nearest rotation to ``M`` with unit columns (SVD). The fit is rejected when its
   residual or the non-orthogonality of ``M`` shows that the points are not the corners of one
   box (an occluded corner, two faces only, a wrong match).
6. **Reprojection refinement.** Independently triangulated corners carry the depth error of
   each disparity (about 6 mm per pixel at 0.6 m for the rig's head), so the linear fit is only a
   starting point: the rigid box (rotation, centre, three edge lengths) is refined by
   Levenberg-Marquardt on the pixel error of its projected corners in both images. On synthetic
   views this cuts the worst dimension error from about 9 % to under 1.5 %. This step goes beyond
   the thesis, which gives no detail of its fit.
7. **A corner with a shallow bend.** A thin box seen at a low yaw can project a short vertical
   edge almost in line with the neighbouring outline side: the outline bends by a degree or two
   there, approxPolyDP finds five corners (or a hexagon corner turns by less than
   ``min_turn_deg``), and the two nearly collinear lines cannot locate that corner. When the
   six-corner measurement fails for that reason (or on the epipolar check), the view is tried
   again without the corner: each of the five sides is in turn the one that hides it, which
   fixes the sign vectors of the five clear corners; left and right hypotheses are matched by
   cyclic shift on the common corners, triangulated and fitted (five corners of a box determine
   it). The refined box predicts the hidden corner, so the side that held it is split there and
   its two parts re-fitted separately, which corrects the two neighbouring corners for the bend,
   and the box is refined again. A hypothesis is accepted only if the box reprojects within
   ``max_reprojection_px``, its projected outline covers both silhouettes to within 1 px on
   average (the wrong labellings do not), and every dimension has a standard error (from the
   Jacobian of the refinement, at the larger of the reprojection rms and 0.3 px) of at most 2 %;
   a face seen truly edge-on leaves its dimension undetermined and the view is refused with the
   original reason. Accepted hypotheses that disagree by more than 2 % also refuse the view.
   ``extras["missing_corner"]`` marks such measurements (with ``corners_left/right`` of five
   rows and ``extras["relative_sd"]``).

Failures
--------
Every view that cannot be measured raises :class:`BoxMeasurementError` (the package's
:class:`~recoglib.failures.MeasurementError`, a ``ValueError``) whose ``reason`` (``code``) is
one of :data:`FAILURE_REASONS`; ``measure_box_stereo(..., strict=False)`` returns a
:class:`BoxMeasurement` with ``ok=False`` and the same ``reason`` and message instead, which is
what a survey over many views wants.

=====================  =============================================================================
reason                 meaning
=====================  =============================================================================
``not_visible``        no (or too small a) silhouette in one of the images
``cut_by_border``      the silhouette touches the image border: a corner may be out of view
``not_three_faces``    the outline does not have six corners: one or two faces visible, or occluded
``face_edge_on``       a face is seen almost edge-on: an outline side or corner is too small to fit
``epipolar_mismatch``  the left and right corners do not match along epipolar lines
``not_a_box``          the triangulated corners do not fit a box (residual or angle too large)
=====================  =============================================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from recoglib.failures import Failure, MeasurementError, register_codes
from recoglib.validation import positive

__all__ = [
    "FAILURE_REASONS",
    "StereoBoxParams",
    "BoxMeasurementError",
    "BoxMeasurement",
    "silhouette_mask",
    "hexagon_corners",
    "inner_corner",
    "match_corners",
    "fundamental_from_projections",
    "triangulate",
    "fit_box_to_corners",
    "refine_box_reprojection",
    "measure_box_from_images",
    "measure_box_stereo",
    "HEXAGON_SIGNS",
]

#: Reason codes of a view that cannot be measured (registered with :mod:`recoglib.failures`).
FAILURE_REASONS = register_codes(
    "stereo_box",
    {
        "not_visible": "no (or too small a) silhouette in one of the images",
        "cut_by_border": "the silhouette touches the image border: a corner may be out of view",
        "not_three_faces": "the outline does not have six corners: one or two faces visible, or occluded",
        "face_edge_on": "a face is seen almost edge-on: an outline side or corner is too small to fit",
        "epipolar_mismatch": "the left and right corners do not match along epipolar lines",
        "not_a_box": "the triangulated corners do not fit a box (residual or angle too large)",
    },
)

#: Sign vectors (box frame) of the six outline corners, in outline order. Consecutive corners
#: differ in one coordinate, opposite sides in the same one; the corner joined to entries 0, 2
#: and 4 by an edge is (-1, -1, -1), the one joined to entries 1, 3, 5 is (+1, +1, +1).
HEXAGON_SIGNS = np.array([[1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, 1, 1], [-1, -1, 1], [1, -1, 1]], dtype=float)


@dataclass(frozen=True)
class StereoBoxParams:
    """Tolerances of the stereo box measurement (module docstring, steps 1-7), in pixels, mm, deg.

    - ``epipolar_tol_px``: largest distance (px) of a matched corner from its epipolar line (step 4).
    - ``max_residual_mm``: largest rms residual (mm) of the corners' box fit (step 5).
    - ``max_skew_deg``: largest non-orthogonality (deg) of the fitted box's axes (step 5).
    - ``use_inner_corner``: add the inner corner to the fit when the image shows it (step 3).
    - ``refine``: refine the box by reprojection (step 6) and try five-corner outlines (step 7).
    - ``max_reprojection_px``: largest rms reprojection error (px) of the refined box (steps 6-7).
    - ``min_area_px``: smallest silhouette (px) measured (step 1).
    - ``approx_eps``, ``approx_px``: tolerance of ``cv2.approxPolyDP``, the larger of this share of the
      outline's perimeter and these pixels (step 2).
    - ``min_side_px``: shortest outline side (px) accepted (step 2).
    - ``min_turn_deg``: smallest turn (deg) of an outline corner (steps 2 and 7).
    - ``parallel_tol_deg``: largest angle (deg) between opposite outline sides (step 2).
    - ``junction_ratio``: how much stronger (x) the visible corner's inner edges must be than the
      hidden corner's for the inner corner to be used (step 3).
    - ``max_misfit_px``: largest mean misfit (px) of a five-corner box's outline to the silhouettes (step 7).
    - ``agree_tol``: largest disagreement (share of D1) between accepted five-corner boxes (step 7).
    - ``pixel_sigma_px``: smallest pixel noise (px) assumed for the dimensions' standard errors (step 7).
    - ``max_rel_sd``: largest relative standard error of a five-corner dimension (step 7).
    - ``linear_gate``: how many times the residual and skew limits the unrefined five-corner fit may
      exceed before it is refined (step 7).
    """

    epipolar_tol_px: float = 3.0
    max_residual_mm: float = 4.0
    max_skew_deg: float = 8.0
    use_inner_corner: bool = True
    refine: bool = True
    max_reprojection_px: float = 2.0
    min_area_px: int = 200
    approx_eps: float = 0.004
    approx_px: float = 2.0
    min_side_px: float = 6.0
    min_turn_deg: float = 6.0
    parallel_tol_deg: float = 35.0
    junction_ratio: float = 1.5
    max_misfit_px: float = 1.0
    agree_tol: float = 0.02
    pixel_sigma_px: float = 0.3
    max_rel_sd: float = 0.02
    linear_gate: float = 2.5

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type == "bool" or isinstance(v, bool):
                if not isinstance(v, (bool, np.bool_)):
                    raise ValueError(f"{f.name} must be true or false, got {v!r}")
                continue
            positive(f.name, v)


class BoxMeasurementError(MeasurementError):
    """A box could not be measured from a view: the package's :class:`~recoglib.failures.MeasurementError`
    whose ``code`` (also ``reason``) is one of :data:`FAILURE_REASONS`; ``str(err)`` is
    ``"<reason>: <message>"``."""

    domain = "stereo_box"

    def __init__(self, reason: str, message: str, **details):
        super().__init__(reason, message, **details)

    @property
    def reason(self) -> str:
        """The failure code, one of :data:`FAILURE_REASONS` (the same as ``code``)."""
        return self.code

    @property
    def detail(self) -> str:
        """The failure in words (the same as ``message``)."""
        return self.message

    def __str__(self) -> str:
        return f"{self.code}: {self.message}"


@dataclass(frozen=True)
class BoxMeasurement:
    """Result of a box measurement (stereo corners or point cloud).

    ``dims_mm`` are the principal dimensions ``(D1, D2, D3)`` in millimetres, descending;
    ``rotation`` is the world-from-box rotation whose columns are the unit axes of D1, D2, D3
    (right-handed); ``centre`` the box centre in the world, metres. With ``ok=False`` the numeric
    fields are None and ``reason``/``message`` say why.
    """

    ok: bool
    reason: str | None = None
    message: str = ""
    dims_mm: np.ndarray | None = None
    rotation: np.ndarray | None = None
    centre: np.ndarray | None = None
    residual_mm: float | None = None
    corners_world: np.ndarray | None = None
    corners_left: np.ndarray | None = None
    corners_right: np.ndarray | None = None
    inner_corner_used: bool = False
    method: str = "stereo"
    extras: dict = field(default_factory=dict)

    @property
    def D1(self) -> float:
        """The largest principal dimension (mm); only when ``ok``."""
        return float(self.dims_mm[0])

    @property
    def D2(self) -> float:
        """The middle principal dimension (mm); only when ``ok``."""
        return float(self.dims_mm[1])

    @property
    def D3(self) -> float:
        """The smallest principal dimension (mm); only when ``ok``."""
        return float(self.dims_mm[2])

    def relative_errors(self, true_dims_mm) -> np.ndarray:
        """Signed relative errors of (D1, D2, D3) against true dimensions (any order)."""
        truth = -np.sort(-np.asarray(true_dims_mm, dtype=float))
        if truth.shape != (3,) or np.any(truth <= 0):
            raise ValueError(f"true dimensions must be three positive numbers, got {true_dims_mm!r}")
        if not self.ok:
            raise ValueError(f"measurement failed ({self.reason}); it has no dimensions to compare")
        return (self.dims_mm - truth) / truth

    @property
    def failure(self) -> Failure | None:
        """The failure as a :class:`~recoglib.failures.Failure` value (None for a measurement made)."""
        return None if self.ok else Failure(self.reason, self.message)

    @classmethod
    def from_error(cls, err: BoxMeasurementError, method: str = "stereo") -> BoxMeasurement:
        """The failed measurement that ``err`` reports."""
        return cls(ok=False, reason=err.reason, message=err.detail, method=method)


# --------------------------------------------------------------------------------------------
# 1. silhouette
# --------------------------------------------------------------------------------------------


def silhouette_mask(rgb=None, segmentation=None, body_id: int | None = None, threshold: int = 40) -> np.ndarray:
    """Boolean silhouette of the object: ``segmentation == body_id`` or grey level > ``threshold``.

    With ``body_id`` the rig's segmentation image is used; without it, the object is whatever is
    brighter than ``threshold`` on the black background (section 8.5.1 of the thesis).
    """
    if body_id is not None:
        if segmentation is None:
            raise ValueError("a segmentation image is needed to select body_id")
        seg = np.asarray(segmentation)
        if seg.ndim != 2:
            raise ValueError(f"segmentation must be a 2D array, got shape {seg.shape}")
        return seg == int(body_id)  # a body absent from the image gives an empty mask: "not_visible"
    if rgb is None:
        raise ValueError("either rgb or (segmentation, body_id) must be given")
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise ValueError(f"rgb must be an (H, W, 3) uint8 image, got {img.dtype} array of shape {img.shape}")
    if not 0 <= int(threshold) < 255:
        raise ValueError(f"threshold must be a grey level in [0, 255), got {threshold!r}")
    return cv2.cvtColor(img, cv2.COLOR_RGB2GRAY) > int(threshold)


# --------------------------------------------------------------------------------------------
# 2. outline corners
# --------------------------------------------------------------------------------------------


def _line_intersections(lines: np.ndarray) -> np.ndarray:
    """Intersections of consecutive homogeneous lines (n, 3): point i = lines[i-1] x lines[i]."""
    pts = np.cross(np.roll(lines, 1, axis=0), lines)
    return pts[:, :2] / pts[:, 2:3]


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _merge_short_sides(poly: np.ndarray, max_len: float) -> np.ndarray:
    """Remove sides shorter than ``max_len`` while more than six remain.

    Near a sharp corner the pixel hull is cut short, and the polygon gets two close vertices
    instead of one; the pair is replaced by the meeting point of the neighbouring sides.
    """
    poly = np.asarray(poly, float)
    while len(poly) > 6:
        n = len(poly)
        side = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
        i = int(np.argmin(side))  # side i joins vertices i and i+1
        if side[i] > max_len:
            break
        a0, a1 = poly[(i - 1) % n], poly[i]  # previous side
        b0, b1 = poly[(i + 1) % n], poly[(i + 2) % n]  # next side
        la = np.cross(np.r_[a0, 1.0], np.r_[a1, 1.0])
        lb = np.cross(np.r_[b0, 1.0], np.r_[b1, 1.0])
        x = np.cross(la, lb)
        merged = x[:2] / x[2] if abs(x[2]) > 1e-9 else 0.5 * (poly[i] + poly[(i + 1) % n])
        keep = [j for j in range(n) if j not in (i, (i + 1) % n)]
        insert_at = i if (i + 1) % n != 0 else len(keep)
        poly = np.insert(poly[keep], min(insert_at, len(keep)), merged, axis=0)
    return poly


def _fit_sides(pts: np.ndarray, poly: np.ndarray, centroid: np.ndarray, band_px: float) -> np.ndarray:
    """Homogeneous lines (n, 3) fitted to the boundary pixels of each side of ``poly``.

    A side takes the boundary pixels within ``band_px`` of the segment, away from its ends; the
    fitted line (``cv2.fitLine``, Huber) is moved half a pixel outwards, because the centres of
    boundary pixels lie on average half a pixel inside the true edge.
    """
    n = len(poly)
    sides = np.roll(poly, -1, axis=0) - poly
    side_len = np.linalg.norm(sides, axis=1)
    rel = pts[None, :, :] - poly[:, None, :]  # (n, N, 2)
    t = np.einsum("snk,sk->sn", rel, sides) / side_len[:, None] ** 2
    normal = np.stack([-sides[:, 1], sides[:, 0]], axis=1) / side_len[:, None]
    dist = np.abs(np.einsum("snk,sk->sn", rel, normal))
    trim = np.clip(4.0 / side_len, 0.08, 0.3)[:, None]
    near = (t > trim) & (t < 1 - trim) & (dist < band_px)
    lines = np.empty((n, 3))
    for i in range(n):  # one fit per side, not a per-pixel loop
        sel = pts[near[i]]
        if len(sel) < 4:
            raise BoxMeasurementError("face_edge_on", f"outline side {i} has only {len(sel)} boundary pixels")
        vx, vy, x0, y0 = cv2.fitLine(sel.astype(np.float32), cv2.DIST_HUBER, 0, 0.01, 0.01).ravel()
        nrm = np.array([-vy, vx], dtype=np.float64)
        p0 = np.array([x0, y0], dtype=np.float64)
        if np.dot(p0 - centroid, nrm) < 0:
            nrm = -nrm
        p0 = p0 + 0.5 * nrm
        lines[i] = (nrm[0], nrm[1], -np.dot(nrm, p0))
    return lines


def hexagon_corners(
    mask: np.ndarray,
    min_area_px: int = 200,
    approx_eps: float = 0.004,
    approx_px: float = 2.0,
    min_side_px: float = 6.0,
    min_turn_deg: float = 6.0,
    parallel_tol_deg: float = 35.0,
) -> np.ndarray:
    """Sub-pixel corners of a box outline seen with three faces: (6, 2) ``(u, v)``, counter-clockwise.

    "Counter-clockwise" is as seen on screen (image y down): the signed area of the returned
    polygon in ``(u, v)`` is negative. Raises :class:`BoxMeasurementError` with reason
    ``not_visible``, ``cut_by_border``, ``not_three_faces`` or ``face_edge_on``; see the module
    docstring for the method (approxPolyDP, then line fits to each side's boundary pixels).
    """
    pts, approx = _outline_polygon(mask, min_area_px, approx_eps, approx_px)
    if len(approx) != 6:
        raise BoxMeasurementError(
            "not_three_faces",
            f"the outline has {len(approx)} corners, expected 6 (three faces visible; a face seen nearly edge-on "
            "or an occluder changes the count)",
        )
    side_len = np.linalg.norm(np.roll(approx, -1, axis=0) - approx, axis=1)
    if side_len.min() < min_side_px:
        raise BoxMeasurementError(
            "face_edge_on", f"an outline side is {side_len.min():.1f} px long (minimum {min_side_px} px)"
        )
    centroid = approx.mean(axis=0)
    # two passes: sides between the approximate vertices, then between the refined corners
    corners = _line_intersections(_fit_sides(pts, approx, centroid, band_px=2.5))
    corners = _line_intersections(_fit_sides(pts, corners, centroid, band_px=1.5))
    if not np.all(np.isfinite(corners)) or np.abs(corners - approx).max() > 0.1 * side_len.max() + 3:
        raise BoxMeasurementError("face_edge_on", "outline sides are nearly collinear; corners are ill-defined")
    # each corner must turn the outline by a clear angle, else two faces merge into one side
    d = np.roll(corners, -1, axis=0) - corners
    ang = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    turn = np.abs((np.diff(np.r_[ang, ang[0]]) + 180) % 360 - 180)
    if turn.min() < min_turn_deg:
        raise BoxMeasurementError("face_edge_on", f"an outline corner turns by only {turn.min():.1f} deg")
    # three faces: opposite sides are images of parallel edges, so nearly parallel in the image
    a = ang[:3] - ang[3:]
    off = np.abs((a + 90) % 180 - 90)
    if off.max() > parallel_tol_deg:
        raise BoxMeasurementError(
            "not_three_faces",
            f"opposite outline sides differ by {off.max():.0f} deg (> {parallel_tol_deg:.0f}): not a three-face view",
        )
    return corners


# --------------------------------------------------------------------------------------------
# 3. inner corner
# --------------------------------------------------------------------------------------------


def _homog(p: np.ndarray) -> np.ndarray:
    return np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1)


def _inner_candidate(corners: np.ndarray, parity: int) -> np.ndarray:
    """Meeting point of the three inner edges when corners ``parity, parity+2, parity+4`` join it."""
    P = _homog(corners)
    side = np.cross(P, np.roll(P, -1, axis=0))  # side i: corner i -> i+1
    lines = []
    for k in (parity, parity + 2, parity + 4):  # three inner edges
        # the inner edge from corner k is parallel (in 3D) to the sides k+1 -> k+2 and k+3 -> k+4
        # ... and to side k-2 -> k-1 (same axis); the two outline sides of that axis meet at its
        # vanishing point.
        s1 = side[(k + 1) % 6]
        s2 = side[(k + 4) % 6]
        vp = np.cross(s1, s2)
        lines.append(np.cross(P[k % 6], vp))
    L = np.array(lines)
    L = L / np.linalg.norm(L[:, :2], axis=1, keepdims=True)
    A, b = L[:, :2], -L[:, 2]
    return np.linalg.lstsq(A, b, rcond=None)[0]


def _edge_strength(grad_mag: np.ndarray, a: np.ndarray, b: np.ndarray, n: int = 40) -> float:
    """Mean gradient magnitude sampled along the segment a-b (ends trimmed), bilinear."""
    t = np.linspace(0.2, 0.8, n)[:, None]
    pts = (a[None, :] * (1 - t) + b[None, :] * t).astype(np.float32)
    vals = cv2.remap(grad_mag, pts[:, 0:1], pts[:, 1:2], cv2.INTER_LINEAR)
    return float(np.mean(vals))


def inner_corner(gray: np.ndarray, corners: np.ndarray, junction_ratio: float = 1.5):
    """The visible inner corner (where the three faces meet) and the parity of its neighbours.

    Returns ``(point (2,), parity)`` with ``parity`` 0 if outline corners 0, 2, 4 are joined to it
    by an edge (1 for corners 1, 3, 5), or ``(None, None)`` when the face boundaries are too weak
    to tell the visible corner from the hidden one (ratio of inner-edge gradients below
    ``junction_ratio``). See the module docstring, step 3.
    """
    g = np.asarray(gray)
    if g.ndim != 2:
        raise ValueError(f"gray must be a 2D image, got shape {g.shape}")
    gf = cv2.GaussianBlur(g.astype(np.float32), (3, 3), 0)
    gx = cv2.Sobel(gf, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(gf, cv2.CV_32F, 0, 1, ksize=3)
    mag = cv2.magnitude(gx, gy)
    scores, cands = [], []
    for parity in (0, 1):
        c = _inner_candidate(corners, parity)
        cands.append(c)
        if (
            not np.all(np.isfinite(c))
            or cv2.pointPolygonTest(corners.astype(np.float32), tuple(map(float, c)), False) <= 0
        ):
            scores.append(0.0)
            continue
        scores.append(np.mean([_edge_strength(mag, c, corners[(parity + 2 * j) % 6]) for j in range(3)]))
    best = int(np.argmax(scores))
    other = scores[1 - best]
    if scores[best] <= 0 or scores[best] < junction_ratio * max(other, 1e-6):
        return None, None
    return cands[best], best


# --------------------------------------------------------------------------------------------
# 4. matching
# --------------------------------------------------------------------------------------------


def fundamental_from_projections(P_left: np.ndarray, P_right: np.ndarray) -> np.ndarray:
    """Fundamental matrix ``F`` with ``x_r^T F x_l = 0``: ``F = [e_r]_x P_r P_l^+`` (Hartley-Zisserman 9.1)."""
    Pl = _check_P(P_left, "P_left")
    Pr = _check_P(P_right, "P_right")
    _, _, vt = np.linalg.svd(Pl)
    C = vt[-1]  # left camera centre (homogeneous), P_l C = 0
    e = Pr @ C
    ex = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
    F = ex @ Pr @ np.linalg.pinv(Pl)
    return F / np.linalg.norm(F)


def _check_P(P, name: str) -> np.ndarray:
    arr = np.asarray(P, dtype=float)
    if arr.shape != (3, 4) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite 3x4 projection matrix, got shape {arr.shape}")
    return arr


def _epipolar_distances(F: np.ndarray, xl: np.ndarray, xr: np.ndarray) -> np.ndarray:
    """Symmetric point-to-epipolar-line distance in pixels, per pair (max of the two sides)."""
    hl, hr = _homog(xl), _homog(xr)
    lr = hl @ F.T  # lines in the right image
    ll = hr @ F  # lines in the left image
    dr = np.abs(np.sum(lr * hr, axis=1)) / np.linalg.norm(lr[:, :2], axis=1)
    dl = np.abs(np.sum(ll * hl, axis=1)) / np.linalg.norm(ll[:, :2], axis=1)
    return np.maximum(dr, dl)


def match_corners(
    corners_left: np.ndarray, corners_right: np.ndarray, F: np.ndarray, epipolar_tol_px: float = 3.0
) -> tuple[np.ndarray, int, float]:
    """Match two counter-clockwise outlines by cyclic shift under the epipolar constraint.

    Returns ``(right corners reordered to follow the left ones, shift, worst epipolar distance)``.
    Raises :class:`BoxMeasurementError` (``epipolar_mismatch``) if the best shift leaves a corner
    more than ``epipolar_tol_px`` from its epipolar line.
    """
    cl = np.asarray(corners_left, float)
    cr = np.asarray(corners_right, float)
    if cl.shape != cr.shape or cl.ndim != 2 or cl.shape[1] != 2:
        raise ValueError(f"corner arrays must have equal (n, 2) shapes, got {cl.shape} and {cr.shape}")
    n = len(cl)
    idx = (np.arange(n)[None, :] + np.arange(n)[:, None]) % n  # shift k: right[(i + k) % n]
    worst = np.array([_epipolar_distances(F, cl, cr[idx[k]]).max() for k in range(n)])
    k = int(np.argmin(worst))
    if worst[k] > epipolar_tol_px:
        raise BoxMeasurementError(
            "epipolar_mismatch",
            f"best left/right corner match is {worst[k]:.1f} px off its epipolar line "
            f"(tolerance {epipolar_tol_px} px); "
            "the two outlines are made of different corners (a face seen in one image only?)",
        )
    return cr[idx[k]], k, float(worst[k])


# --------------------------------------------------------------------------------------------
# 5. triangulation and box fit
# --------------------------------------------------------------------------------------------


def triangulate(P_left, P_right, uv_left, uv_right) -> np.ndarray:
    """(N, 3) world points from matched pixels, ``cv2.triangulatePoints`` (linear DLT)."""
    Pl, Pr = _check_P(P_left, "P_left"), _check_P(P_right, "P_right")
    a = np.atleast_2d(np.asarray(uv_left, dtype=np.float64))
    b = np.atleast_2d(np.asarray(uv_right, dtype=np.float64))
    if a.shape != b.shape or a.shape[1] != 2:
        raise ValueError(f"uv_left and uv_right must both have shape (N, 2), got {a.shape} and {b.shape}")
    X = cv2.triangulatePoints(Pl, Pr, a.T, b.T)
    return (X[:3] / X[3]).T


def fit_box_to_corners(points: np.ndarray, signs: np.ndarray):
    """Least-squares box through corners with known sign vectors: ``X_i = c + M s_i``.

    Returns ``(dims (3,) in the units of points, R (3, 3) orthogonal with unit axis columns,
    centre (3,), rms residual, max axis non-orthogonality in degrees)``; the columns of ``R`` and
    the entries of ``dims`` follow the sign coordinates (not sorted). ``det R`` is -1 when the sign
    labelling is mirrored; flipping one column then gives the (symmetric) box a proper rotation.
    """
    X = np.asarray(points, float)
    S = np.asarray(signs, float)
    if X.ndim != 2 or X.shape[1] != 3 or S.shape != X.shape:
        raise ValueError(f"points and signs must both be (n, 3), got {X.shape} and {S.shape}")
    A = np.column_stack([np.ones(len(S)), S])
    if np.linalg.matrix_rank(A) < 4:
        raise ValueError("the corner sign vectors do not determine a box (rank < 4)")
    B, *_ = np.linalg.lstsq(A, X, rcond=None)
    c, M = B[0], B[1:].T  # M columns: half-edge vectors
    half = np.linalg.norm(M, axis=0)
    U, _, Vt = np.linalg.svd(M / half)
    R = U @ Vt  # nearest orthogonal matrix; det -1 when the sign labelling is mirrored
    model = c + (S * half) @ R.T
    rms = float(np.sqrt(np.mean(np.sum((X - model) ** 2, axis=1))))
    Mn = M / half
    cosines = np.abs(np.array([Mn[:, 0] @ Mn[:, 1], Mn[:, 0] @ Mn[:, 2], Mn[:, 1] @ Mn[:, 2]]))
    skew = float(np.degrees(np.arcsin(np.clip(cosines.max(), 0, 1))))
    return 2 * half, R, c, rms, skew


def _sorted_pose(dims: np.ndarray, R: np.ndarray):
    order = np.argsort(-dims, kind="stable")
    Rs = R[:, order]
    if np.linalg.det(Rs) < 0:
        Rs[:, 2] *= -1
    return dims[order], Rs


def refine_box_reprojection(P_left, P_right, uv_left, uv_right, signs, dims, R, centre, *, return_jacobian=False):
    """Refine a box by minimising the reprojection error of its corners in both images.

    Parameters are the rotation (a rotation vector), the centre and the log half-edges; the
    residuals are the pixel differences between the observed corners ``uv_left/right`` (n, 2)
    and the projections of ``centre + R diag(dims / 2) s_i``. Solved with
    ``scipy.optimize.least_squares`` (Levenberg-Marquardt) from the linear fit. This is the
    maximum-likelihood box under isotropic pixel noise, and it spreads the depth uncertainty of
    each corner over the rigid shape instead of fitting to independently triangulated points.
    Returns ``(dims, R, centre, rms reprojection error in px)``, and with ``return_jacobian`` also
    the Jacobian of the residuals at the solution (columns: rotation vector, centre, log half-edges).
    """
    S = np.asarray(signs, float).copy()
    R0 = np.asarray(R, float).copy()
    if np.linalg.det(R0) < 0:  # mirrored labelling: flip one axis of the frame and the signs
        R0[:, 2] *= -1
        S[:, 2] *= -1
    obs = np.vstack([np.asarray(uv_left, float), np.asarray(uv_right, float)])
    Ps = (np.asarray(P_left, float), np.asarray(P_right, float))
    n = len(S)

    def residual(x):
        Rm = Rotation.from_rotvec(x[:3]).as_matrix()
        X = x[3:6] + (S * np.exp(x[6:9])) @ Rm.T
        Xh = np.column_stack([X, np.ones(n)])
        proj = [Xh @ P.T for P in Ps]
        uv = np.vstack([p[:, :2] / p[:, 2:3] for p in proj])
        return (uv - obs).ravel()

    x0 = np.concatenate([Rotation.from_matrix(R0).as_rotvec(), centre, np.log(np.asarray(dims, float) / 2)])
    sol = least_squares(residual, x0, method="lm", xtol=1e-12, ftol=1e-12)
    x = sol.x
    rms = float(np.sqrt(np.mean(sol.fun.reshape(-1, 2) ** 2) * 2))
    if return_jacobian:
        return 2 * np.exp(x[6:9]), Rotation.from_rotvec(x[:3]).as_matrix(), x[3:6], rms, sol.jac
    return 2 * np.exp(x[6:9]), Rotation.from_rotvec(x[:3]).as_matrix(), x[3:6], rms


def _outline_corners(mask, side: str, prm: StereoBoxParams) -> np.ndarray:
    """:func:`hexagon_corners` of one image with the tolerances of ``prm``; errors name the image."""
    try:
        return hexagon_corners(
            mask,
            prm.min_area_px,
            prm.approx_eps,
            prm.approx_px,
            prm.min_side_px,
            prm.min_turn_deg,
            prm.parallel_tol_deg,
        )
    except BoxMeasurementError as e:
        raise BoxMeasurementError(e.reason, f"{side} image: {e.detail}") from None


def _measure_six(mask_left, mask_right, P_left, P_right, gray_left, gray_right, prm: StereoBoxParams) -> BoxMeasurement:
    """The six-corner measurement (steps 1-6 of the module docstring) with the tolerances ``prm``;
    the errors are those of :func:`measure_box_from_images`, its only caller."""
    Pl, Pr = _check_P(P_left, "P_left"), _check_P(P_right, "P_right")
    cl, cr = _outline_corners(mask_left, "left", prm), _outline_corners(mask_right, "right", prm)
    F = fundamental_from_projections(Pl, Pr)
    cr_matched, shift, epi = match_corners(cl, cr, F, prm.epipolar_tol_px)
    max_residual_mm, max_skew_deg, max_reprojection_px = prm.max_residual_mm, prm.max_skew_deg, prm.max_reprojection_px
    X = triangulate(Pl, Pr, cl, cr_matched)
    # the points must lie in front of both cameras
    depth_l = (_homog(X) @ Pl.T)[:, 2] * np.sign(np.linalg.det(Pl[:, :3]))
    depth_r = (_homog(X) @ Pr.T)[:, 2] * np.sign(np.linalg.det(Pr[:, :3]))
    if np.any(depth_l <= 0) or np.any(depth_r <= 0):
        raise BoxMeasurementError("epipolar_mismatch", "matched corners triangulate behind a camera")
    signs = HEXAGON_SIGNS.copy()
    inner_used = False
    inner_l = inner_r = None
    if prm.use_inner_corner and gray_left is not None and gray_right is not None:
        pl, parity_l = inner_corner(gray_left, cl, prm.junction_ratio)
        pr, parity_r = inner_corner(gray_right, cr_matched, prm.junction_ratio)
        if pl is not None and pr is not None and parity_l == parity_r:
            # sign template with corners parity, parity+2, parity+4 joined to (-1, -1, -1)
            signs = np.roll(HEXAGON_SIGNS, parity_l, axis=0)
            Xi = triangulate(Pl, Pr, pl[None], pr[None])
            X7 = np.vstack([X, Xi])
            S7 = np.vstack([signs, -np.ones((1, 3))])
            dims7, R7, c7, rms7, skew7 = fit_box_to_corners(X7, S7)
            if rms7 * 1000 <= max_residual_mm:
                inner_used, inner_l, inner_r = True, pl, pr
                X, signs = X7, S7
    dims, R, c, rms, skew = fit_box_to_corners(X, signs)
    rms_mm = rms * 1000.0
    if rms_mm > max_residual_mm or skew > max_skew_deg:
        raise BoxMeasurementError(
            "not_a_box",
            f"corners fit a box with {rms_mm:.1f} mm rms residual and {skew:.1f} deg non-orthogonal axes "
            f"(limits {max_residual_mm} mm, {max_skew_deg} deg)",
        )
    uv_l = cl if not inner_used else np.vstack([cl, inner_l])
    uv_r = cr_matched if not inner_used else np.vstack([cr_matched, inner_r])
    reproj = None
    if prm.refine:
        dims, R, c, reproj = refine_box_reprojection(Pl, Pr, uv_l, uv_r, signs, dims, R, c)
        if reproj > max_reprojection_px:
            raise BoxMeasurementError(
                "not_a_box",
                f"the refined box reprojects {reproj:.2f} px rms from the corners (limit {max_reprojection_px} px)",
            )
    dims_mm, Rs = _sorted_pose(dims * 1000.0, R)
    return BoxMeasurement(
        ok=True,
        dims_mm=dims_mm,
        rotation=Rs,
        centre=c,
        residual_mm=rms_mm,
        corners_world=X,
        corners_left=uv_l,
        corners_right=uv_r,
        inner_corner_used=inner_used,
        method="stereo",
        extras={"epipolar_px": epi, "skew_deg": skew, "shift": shift, "reprojection_px": reproj},
    )


# --------------------------------------------------------------------------------------------
# 7. five-corner outlines: one hexagon corner with a shallow bend
# --------------------------------------------------------------------------------------------

#: The 8 corner sign vectors of a box (for projecting a fitted box's silhouette).
_ALL_SIGNS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)


def _outline_polygon(mask: np.ndarray, min_area_px: int = 200, approx_eps: float = 0.004, approx_px: float = 2.0):
    """Boundary pixels of the silhouette and its approxPolyDP polygon (short sides merged,
    counter-clockwise on screen): steps 1-2 of the module docstring, shared by
    :func:`hexagon_corners` and the five-corner outlines."""
    m = np.asarray(mask)
    if m.ndim != 2 or m.dtype != bool:
        raise ValueError(f"mask must be a 2D boolean array, got {m.dtype} array of shape {m.shape}")
    H, W = m.shape
    contours, _ = cv2.findContours(m.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        raise BoxMeasurementError("not_visible", "the object has no pixels in the image")
    contour = max(contours, key=cv2.contourArea)
    area = cv2.contourArea(contour)
    if area < min_area_px:
        raise BoxMeasurementError("not_visible", f"silhouette of {area:.0f} px is below {min_area_px} px")
    pts = contour[:, 0, :].astype(np.float64)
    if pts[:, 0].min() <= 0 or pts[:, 1].min() <= 0 or pts[:, 0].max() >= W - 1 or pts[:, 1].max() >= H - 1:
        raise BoxMeasurementError("cut_by_border", "the silhouette touches the image border")
    hull = cv2.convexHull(contour)
    perimeter = cv2.arcLength(hull, True)
    approx = cv2.approxPolyDP(hull, max(approx_px, approx_eps * perimeter), True)[:, 0, :].astype(np.float64)
    approx = _merge_short_sides(approx, max(12.0, 0.03 * perimeter))
    if _signed_area(approx) > 0:
        approx = approx[::-1]
    return pts, approx


def _turns(corners: np.ndarray) -> np.ndarray:
    """Turning angle (deg) of the outline at each corner."""
    d = np.roll(corners, -1, axis=0) - corners
    ang = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    return np.abs((np.diff(np.r_[ang[-1], ang]) + 180) % 360 - 180)


def _refined_polygon(pts, poly, min_side_px: float, min_turn_deg: float) -> np.ndarray | None:
    """Corners of ``poly`` refined by the two-pass line fit, or None if a side or corner is ill-defined."""
    side_len = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
    if side_len.min() < min_side_px:
        return None
    centroid = poly.mean(axis=0)
    try:
        with np.errstate(divide="ignore", invalid="ignore"):
            c = _line_intersections(_fit_sides(pts, poly, centroid, band_px=2.5))
            c = _line_intersections(_fit_sides(pts, c, centroid, band_px=1.5))
    except BoxMeasurementError:
        return None
    if not np.all(np.isfinite(c)) or np.abs(c - poly).max() > 0.1 * side_len.max() + 3:
        return None
    if _turns(c).min() < min_turn_deg:
        return None
    return c


def _partial_outlines(mask: np.ndarray, prm: StereoBoxParams):
    """Boundary pixels and six-slot outline hypotheses (6, 2), counter-clockwise, with at most one missing corner (NaN).

    A hexagon whose corners are all clear gives itself. A five-corner outline (or a hexagon with
    one corner that turns by less than ``min_turn_deg``, which is then dropped) is a hexagon whose
    sixth corner lies on one of its five sides with too shallow a bend to be located; each of the
    five sides gives one hypothesis, with the missing corner left out (NaN). Which is right is
    decided by the box fit and the silhouette check in :func:`_measure_five`.
    """
    pts, approx = _outline_polygon(mask, prm.min_area_px, prm.approx_eps, prm.approx_px)
    min_side_px, min_turn_deg = prm.min_side_px, prm.min_turn_deg
    if len(approx) == 6:
        c6 = _refined_polygon(pts, approx, min_side_px, 0.0)
        if c6 is None:
            return pts, []
        turn = _turns(c6)
        weak = np.flatnonzero(turn < min_turn_deg)
        if len(weak) == 0:
            return pts, [c6]
        if len(weak) > 1:
            return pts, []
        approx = np.delete(approx, weak[0], axis=0)
    if len(approx) != 5:
        return pts, []
    c5 = _refined_polygon(pts, approx, min_side_px, min_turn_deg)
    if c5 is None:
        return pts, []
    return pts, [np.insert(c5, j + 1, np.nan, axis=0) for j in range(5)]


def _resplit(pts, corners6, present, P, dims, R, centre, signs_flip):
    """Present corners re-fitted with the missing one put where the box projects it, or None.

    The two outline sides at the missing corner are fitted separately (their meeting point
    itself stays out: at a shallow bend it is ill-conditioned), which corrects the neighbouring
    corners for the bend that a single line through both sides ignores.
    """
    full = np.array(corners6, float)
    miss = np.flatnonzero(~present)
    if len(miss) != 1:
        return None
    S = HEXAGON_SIGNS[miss[0]] * signs_flip
    uv = _homog(centre + (S * np.asarray(dims) / 2) @ np.asarray(R).T) @ P.T
    full[miss[0]] = uv[:2] / uv[2]
    try:
        lines = _fit_sides(pts, full, full.mean(axis=0), band_px=1.5)
    except BoxMeasurementError:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        c = _line_intersections(lines)
    if not np.all(np.isfinite(c[present])) or np.abs(c[present] - full[present]).max() > 3.0:
        return None
    return c[present]


def _silhouette_misfit_px(mask: np.ndarray, P: np.ndarray, dims, R, centre) -> float:
    """Mean distance (px) between the silhouette and the projected outline of a box: the area of
    their symmetric difference divided by the outline's perimeter."""
    X = centre + (_ALL_SIGNS * (np.asarray(dims) / 2)) @ np.asarray(R).T
    uv = _homog(X) @ P.T
    uv = uv[:, :2] / uv[:, 2:3]
    hull = cv2.convexHull(uv.astype(np.float32))
    model = np.zeros(mask.shape, np.uint8)
    cv2.fillConvexPoly(model, np.round((hull[:, 0, :] - 0.5) * 16).astype(np.int32), 1, lineType=cv2.LINE_8, shift=4)
    diff = int(np.count_nonzero(model.astype(bool) ^ mask))
    return diff / max(cv2.arcLength(hull, True), 1.0)


def _measure_five(mask_left, mask_right, Pl, Pr, prm: StereoBoxParams) -> BoxMeasurement:
    """Measure from outlines in which one hexagon corner may be missing (see :func:`_partial_outlines`).

    Every pairing of left and right hypotheses and cyclic shift that puts the five or six common
    corners on their epipolar lines is triangulated, fitted, refined by reprojection and checked
    against both silhouettes (:func:`_five_corner_box`): the projected box must cover the
    silhouette to within ``max_misfit_px`` on average, which the right hypothesis does and a
    wrongly labelled one does not. If accepted hypotheses disagree on the dimensions by more than
    ``agree_tol`` the view is refused as ambiguous.
    """
    (pts_l, cand_l), (pts_r, cand_r) = _partial_outlines(mask_left, prm), _partial_outlines(mask_right, prm)
    if not cand_l or not cand_r:
        raise BoxMeasurementError("not_three_faces", "no hexagon with at most one shallow corner in both outlines")
    F = fundamental_from_projections(Pl, Pr)
    idx = (np.arange(6)[None, :] + np.arange(6)[:, None]) % 6
    accepted = []
    rejected_sd = 0.0
    for cl in cand_l:
        for cr in cand_r:
            for k in range(6):
                box, sd = _five_corner_box(cl, cr[idx[k]], k, (pts_l, pts_r), (mask_left, mask_right), Pl, Pr, F, prm)
                rejected_sd = max(rejected_sd, sd)
                if box is not None:
                    accepted.append(box)
    if not accepted:
        raise _five_corner_refusal(rejected_sd, prm.max_rel_sd)
    accepted.sort(key=lambda a: a[0])
    mis, dims, R, c, rms, skew, reproj, X, uv_l, uv_r, k, rel_sd = accepted[0]
    d0 = np.sort(dims)
    for other in accepted[1:]:
        if np.abs(np.sort(other[1]) - d0).max() > prm.agree_tol * d0.max():
            raise BoxMeasurementError(
                "face_edge_on", "a shallow outline corner leaves two different boxes that fit both silhouettes"
            )
    rel_sd = rel_sd[np.argsort(-dims, kind="stable")]
    dims_mm, Rs = _sorted_pose(dims * 1000.0, R)
    return BoxMeasurement(
        ok=True,
        dims_mm=dims_mm,
        rotation=Rs,
        centre=c,
        residual_mm=rms * 1000.0,
        corners_world=X,
        corners_left=uv_l,
        corners_right=uv_r,
        inner_corner_used=False,
        method="stereo",
        extras={
            "skew_deg": skew,
            "shift": k,
            "reprojection_px": reproj,
            "missing_corner": True,
            "silhouette_misfit_px": mis,
            "relative_sd": rel_sd,
        },
    )


def _five_corner_box(cl, crk, k, points, masks, Pl, Pr, F, prm: StereoBoxParams):
    """Check one hypothesis of :func:`_measure_five`.

    Left corners ``cl`` against right corners ``crk`` (the right hypothesis shifted by ``k``),
    with the outline points and silhouettes of both views.

    Returns ``(box, rejected_sd)``: ``box`` is ``(misfit, dims, R, c, rms, skew, reprojection,
    X, uv_l, uv_r, k, rel_sd)`` if the box through the common corners passes every check, else
    None; ``rejected_sd`` is the largest relative standard error of a box refused for it (else 0).
    """
    (pts_l, pts_r), (mask_left, mask_right) = points, masks
    common = np.isfinite(cl[:, 0]) & np.isfinite(crk[:, 0])
    if common.sum() < 5 or common.all():
        return None, 0.0
    if _epipolar_distances(F, cl[common], crk[common]).max() > prm.epipolar_tol_px:
        return None, 0.0
    X = triangulate(Pl, Pr, cl[common], crk[common])
    if np.any((_homog(X) @ Pl.T)[:, 2] * np.sign(np.linalg.det(Pl[:, :3])) <= 0):
        return None, 0.0
    S = HEXAGON_SIGNS[common].copy()
    dims, R, c, rms, skew = fit_box_to_corners(X, S)
    # a loose gate only: a neighbour of the missing corner is still biased by the
    # bend here; the refined box is checked below against pixels and silhouettes
    if rms * 1000 > prm.linear_gate * prm.max_residual_mm or skew > prm.linear_gate * prm.max_skew_deg:
        return None, 0.0
    if np.linalg.det(R) < 0:  # mirrored labelling: a proper frame, signs to match
        R = R.copy()
        R[:, 2] *= -1
        S[:, 2] *= -1
    dims, R, c, reproj = refine_box_reprojection(Pl, Pr, cl[common], crk[common], S, dims, R, c)
    # the side that holds the missing corner was fitted as one line; split it at the
    # corner the box predicts and re-fit both parts, which moves its two neighbours
    flip = np.array([1.0, 1.0, S[0, 2] / HEXAGON_SIGNS[common][0, 2]])
    uv_l = _resplit(pts_l, cl, common, Pl, dims, R, c, flip)
    uv_r = _resplit(pts_r, crk, common, Pr, dims, R, c, flip)
    if uv_l is None or uv_r is None:
        uv_l, uv_r = cl[common], crk[common]
    X = triangulate(Pl, Pr, uv_l, uv_r)
    dims, R, c, reproj, J = refine_box_reprojection(Pl, Pr, uv_l, uv_r, S, dims, R, c, return_jacobian=True)
    if reproj > prm.max_reprojection_px:
        return None, 0.0
    # relative standard error of each dimension (the log half-edges are parameters)
    sigma = max(reproj, prm.pixel_sigma_px)
    try:
        rel_sd = sigma * np.sqrt(np.diag(np.linalg.inv(J.T @ J))[6:9])
    except np.linalg.LinAlgError:
        return None, 0.0
    if rel_sd.max() > prm.max_rel_sd:
        return None, rel_sd.max()
    mis = max(_silhouette_misfit_px(mask_left, Pl, dims, R, c), _silhouette_misfit_px(mask_right, Pr, dims, R, c))
    if mis > prm.max_misfit_px:
        return None, 0.0
    return (mis, dims, R, c, rms, skew, reproj, X, uv_l, uv_r, k, rel_sd), 0.0


def _five_corner_refusal(rejected_sd: float, max_rel_sd: float) -> BoxMeasurementError:
    """Return the error saying why :func:`_measure_five` accepted no box.

    A dimension too uncertain (``rejected_sd``, the largest relative standard error refused, if
    any), or no box that fits both silhouettes.
    """
    if rejected_sd > 0:
        return BoxMeasurementError(
            "face_edge_on",
            f"an outline corner bends too little to be located, and the other corners fix a "
            f"dimension only to {100 * rejected_sd:.1f} % (limit {100 * max_rel_sd:.1f} %): "
            "a face is seen nearly edge-on",
        )
    return BoxMeasurementError(
        "face_edge_on",
        "an outline corner bends too little to be located, and no box through the other five corners fits "
        "both silhouettes",
    )


def measure_box_from_images(
    mask_left: np.ndarray,
    mask_right: np.ndarray,
    P_left: np.ndarray,
    P_right: np.ndarray,
    gray_left: np.ndarray | None = None,
    gray_right: np.ndarray | None = None,
    params: StereoBoxParams | None = None,
    **overrides,
) -> BoxMeasurement:
    """Measure a box from left/right silhouettes and the rig's projection matrices (metres).

    ``gray_left/right`` (grey images) are needed only to locate the inner corner; without them
    the six outline corners alone are used. ``params`` are the tolerances
    (:class:`StereoBoxParams`, default the defaults); keyword ``overrides`` replace single fields
    (``epipolar_tol_px=2.0``). Raises :class:`BoxMeasurementError` when the view cannot be
    measured (see the module docstring for the reasons and thresholds).
    """
    prm = StereoBoxParams() if params is None else params
    if not isinstance(prm, StereoBoxParams):
        raise ValueError(f"params must be StereoBoxParams, got {type(prm).__name__}")
    if overrides:
        unknown = set(overrides) - {f.name for f in fields(StereoBoxParams)}
        if unknown:
            raise ValueError(f"unknown stereo-box parameter(s) {sorted(unknown)}; see StereoBoxParams")
        prm = replace(prm, **overrides)
    try:
        return _measure_six(mask_left, mask_right, P_left, P_right, gray_left, gray_right, prm)
    except BoxMeasurementError as err:
        if not prm.refine or err.reason not in ("not_three_faces", "face_edge_on", "epipolar_mismatch"):
            raise
        first = err
    Pl, Pr = _check_P(P_left, "P_left"), _check_P(P_right, "P_right")
    try:
        return _measure_five(np.asarray(mask_left, bool), np.asarray(mask_right, bool), Pl, Pr, prm)
    except BoxMeasurementError:
        raise first from None


def measure_box_stereo(
    capture, body_id: int | None = None, strict: bool = True, threshold: int = 40, **kwargs
) -> BoxMeasurement:
    """Measure the box seen in a rig :class:`~recoglib.sim.StereoCapture` (thesis section 8.4.3).

    ``body_id`` selects the object in the segmentation images; without it the object is the
    bright region on the black background (``threshold``). With ``strict=True`` a view that cannot
    be measured raises :class:`BoxMeasurementError`; with ``strict=False`` it returns a
    :class:`BoxMeasurement` with ``ok=False`` and the reason. ``params`` (a
    :class:`StereoBoxParams`) and extra keyword arguments go to :func:`measure_box_from_images`.
    """
    if getattr(capture, "right", None) is None:
        raise ValueError("the capture has no right image; stereo measurement needs both")
    left, right = capture.left, capture.right
    ml = silhouette_mask(left.rgb, left.segmentation, body_id, threshold)
    mr = silhouette_mask(right.rgb, right.segmentation, body_id, threshold)
    gl = cv2.cvtColor(np.ascontiguousarray(left.rgb), cv2.COLOR_RGB2GRAY)
    gr = cv2.cvtColor(np.ascontiguousarray(right.rgb), cv2.COLOR_RGB2GRAY)
    try:
        return measure_box_from_images(ml, mr, capture.P_left, capture.P_right, gl, gr, **kwargs)
    except BoxMeasurementError as err:
        if strict:
            raise
        return BoxMeasurement.from_error(err)
