"""Keypoints and spin images of an object view (Kasaei et al. 2015, section 4.3, eqs. 1-2).

An object view (a point cloud of one segmented object, N x 3, metres) is described by the spin
images of a few keypoints. Keypoints come from a voxel grid of size ``VS``: in every occupied
voxel the cloud point nearest the voxel's centre is kept (:func:`voxel_keypoints`). A spin image
describes the cloud around one keypoint ``p`` with normal ``n`` in the cylindrical coordinates of
eqs. 1-2::

    alpha = sqrt(|x - p|^2 - (n . (x - p))^2)      (distance from the normal line through p)
    beta  = n . (x - p)                             (signed height above the tangent plane)

accumulated into a 2-D histogram. :func:`spin_images` follows PCL's ``SpinImageEstimation``
(rectangular images, no angular variant), which the authors' system used. Its conventions:

1. **Neighbourhood.** The neighbours of a keypoint are the cloud points within the search radius
   ``SL`` (``support_length``, PCL's ``setRadiusSearch``) of it, the keypoint itself included.
   A keypoint with fewer than ``min_neighbours`` neighbours is an error (PCL throws); here a
   ``ValueError`` names it.
2. **Bins.** The image has ``IW + 1`` rows in alpha and ``2 IW + 1`` columns in beta (``IW`` =
   ``image_width``). The bin size is ``SL / (IW sqrt(2))``: PCL inscribes the cylinder of radius
   ``r`` and height ``2 r`` swept by the image in the search sphere of radius ``SL = sqrt(2) r``.
   Points with ``|beta| >= IW * bin`` or ``alpha >= IW * bin`` are outside the cylinder and
   dropped. Row ``i`` holds ``alpha`` near ``i * bin``, column ``j`` holds ``beta`` near
   ``(j - IW) * bin``.
3. **Bilinear interpolation.** A point with ``alpha / bin = i + a`` and ``beta / bin = (j - IW) +
   b`` (``i, j`` integers, ``0 <= a, b < 1``) adds ``(1-a)(1-b)``, ``a(1-b)``, ``(1-a) b`` and
   ``a b`` to bins ``(i, j)``, ``(i+1, j)``, ``(i, j+1)`` and ``(i+1, j+1)``; each point adds 1.
4. **Support angle.** A neighbour whose normal makes an angle larger than ``A``
   (``support_angle``) with the keypoint's normal is skipped, counter-directed normals allowed
   (the test is ``|n_x . n_p| < cos A``). It is applied only when ``cos A > 0``, as in PCL, so
   ``A = pi/2`` (the default; the paper gives no value for A) keeps every neighbour.
5. **The keypoint itself** (a neighbour at distance below ``10 eps``) contributes nothing.
6. **Normalisation.** Each image is divided by its sum, so its bins sum to 1. Where no neighbour
   fell in the cylinder the sum is 0: PCL would return NaNs, here the image stays all zeros.
7. **Layout.** The image is flattened row by row (alpha-major): feature ``i * (2 IW + 1) + j``,
   ``(IW + 1) (2 IW + 1)`` features (153 for ``IW = 8``), PCL's ``histogram`` layout.

Normals (:func:`estimate_normals`) are those of PCL's ``NormalEstimation``: the eigenvector of the
smallest eigenvalue of the covariance of the ``k`` nearest neighbours, flipped to face the
viewpoint (the camera position). Everything is computed for all keypoints at once: neighbour
pairs from a k-d tree, then array arithmetic and one ``bincount``; no per-point Python loop.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from recoglib.validation import CLOUD_MAX_EXTENT, as_cloud, count, real

__all__ = [
    "MAX_IMAGE_WIDTH",
    "MAX_SPIN_IMAGE_BYTES",
    "SpinImageParams",
    "SpinSupport",
    "ViewDescriptor",
    "check_cloud",
    "describe_view",
    "estimate_normals",
    "spin_image_shape",
    "spin_image_support",
    "spin_images",
    "voxel_keypoints",
]

_EPS = 10 * np.finfo(float).eps

MAX_IMAGE_WIDTH = 64
"""Largest ``image_width`` (IW): a 65 x 129 image, 8385 bins per keypoint (the paper: IW = 8)."""

MAX_SPIN_IMAGE_BYTES = 2**30
""":func:`spin_images` refuses to allocate more than this (1 GiB) for the images of one call."""


@dataclass(frozen=True)
class SpinImageParams:
    """Parameters of the view descriptor (Kasaei et al. 2015, sections 4.3 and 6.1).

    ``voxel_size``: VS, edge of the keypoint voxel grid (m); the paper's default 0.06.
    ``image_width``: IW, number of bins on the half-width of the image (``(IW+1) x (2 IW+1)`` bins).
    ``support_length``: SL, search radius around a keypoint (m); the paper's default 0.1.
    ``support_angle``: A, largest angle between the keypoint's normal and a neighbour's (rad); pi/2.
    ``normal_neighbours``: k nearest neighbours used to fit a normal.
    ``min_neighbours``: fewest neighbours (keypoint included) a keypoint may have within SL; PCL's
    default (1) accepts every keypoint, an isolated one getting an all-zero image.
    """

    voxel_size: float = 0.06
    image_width: int = 8
    support_length: float = 0.1
    support_angle: float = np.pi / 2
    normal_neighbours: int = 10
    min_neighbours: int = 1

    def __post_init__(self) -> None:
        for name in ("voxel_size", "support_length"):
            v = real(name, getattr(self, name), unit="m")
            if not 0 < v <= CLOUD_MAX_EXTENT:
                raise ValueError(
                    f"{name} must be a positive number of metres up to {CLOUD_MAX_EXTENT} (the table-top "
                    f"world), got {v!r}"
                )
        count("image_width", self.image_width, minimum=1, maximum=MAX_IMAGE_WIDTH, what="bins")
        if not 0 < real("support_angle", self.support_angle, unit="rad") <= np.pi:
            raise ValueError(f"support_angle must be in (0, pi] rad, got {float(self.support_angle)}")
        for name in ("normal_neighbours", "min_neighbours"):
            count(name, getattr(self, name), minimum=1, what="neighbours")
        if self.normal_neighbours < 3:
            raise ValueError(f"normal_neighbours must be at least 3 to fit a plane, got {self.normal_neighbours}")


@dataclass(frozen=True)
class ViewDescriptor:
    """The description of one object view: keypoint positions (K x 3, m), their normals (K x 3)
    and their spin images (K x F, F = (IW+1)(2 IW+1)), row k describing keypoint k."""

    keypoints: np.ndarray
    normals: np.ndarray
    images: np.ndarray


def check_cloud(points, what: str = "cloud", min_points: int = 1) -> np.ndarray:
    """``points`` as a float (N, 3) array, or a ``ValueError`` saying what is wrong with it
    (:func:`recoglib.validation.as_cloud`: also a cloud in millimetres, more than
    :data:`~recoglib.validation.CLOUD_MAX_EXTENT` m across)."""
    if hasattr(points, "points") and not isinstance(points, np.ndarray):  # an Open3D cloud
        points = np.asarray(points.points)
    return as_cloud(points, what, min_points=min_points)


def voxel_keypoints(points, voxel_size: float) -> np.ndarray:
    """Indices of the keypoints of a cloud: in each occupied voxel of a grid of edge ``voxel_size``
    (m, aligned with the origin), the point nearest the voxel's centre (ties: the lower index).
    Returned in increasing voxel order (lexicographic in x, y, z voxel index)."""
    pts = check_cloud(points)
    if not real("voxel_size", voxel_size, unit="m") > 0:
        raise ValueError(f"voxel_size must be a positive number of metres, got {float(voxel_size)}")
    cell = np.floor(pts / voxel_size).astype(np.int64)
    centre = (cell + 0.5) * voxel_size
    d2 = ((pts - centre) ** 2).sum(axis=1)
    # one sort by voxel (x, y, z index, lexicographic), distance to its centre, index
    order = np.lexsort((np.arange(len(pts)), d2, cell[:, 2], cell[:, 1], cell[:, 0]))
    sorted_cells = cell[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = (sorted_cells[1:] != sorted_cells[:-1]).any(axis=1)
    return order[first]


def estimate_normals(points, k: int = 10, viewpoint=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Unit surface normals (N x 3) by PCA of each point's ``k`` nearest neighbours (itself
    included), flipped to face ``viewpoint``: ``n`` dot ``viewpoint - x`` >= 0, as PCL's
    ``flipNormalTowardsViewpoint`` does."""
    pts = check_cloud(points, min_points=3)
    try:
        vp = np.asarray(viewpoint, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"viewpoint must be 3 finite numbers (m), got {viewpoint!r}") from None
    if vp.shape != (3,) or not np.isfinite(vp).all():
        raise ValueError(f"viewpoint must be 3 finite numbers (m), got {viewpoint!r}")
    k = int(min(count("k", k, minimum=3, what="neighbours"), len(pts)))
    _, idx = cKDTree(pts).query(pts, k=k)
    nb = pts[idx] - pts[idx].mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", nb, nb) / k
    _, vecs = np.linalg.eigh(cov)
    n = vecs[:, :, 0]
    flip = np.einsum("ni,ni->n", n, vp - pts) < 0
    n[flip] *= -1
    return n


def spin_image_shape(image_width: int) -> tuple[int, int]:
    """(rows, columns) of a spin image: (IW + 1, 2 IW + 1)."""
    return int(image_width) + 1, 2 * int(image_width) + 1


def _cloud_with_normals(points, normals) -> tuple[np.ndarray, np.ndarray]:
    """The checked cloud and its normals: finite, of the cloud's shape, unit length."""
    pts = check_cloud(points)
    try:
        nrm = np.asarray(normals, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"normals must be a finite array of the cloud's shape {pts.shape}") from None
    if nrm.shape != pts.shape or not np.isfinite(nrm).all():
        raise ValueError(f"normals must be a finite array of the cloud's shape {pts.shape}, got shape {nrm.shape}")
    if not np.allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-5):
        raise ValueError("normals must be unit vectors")
    return pts, nrm


def _support_pairs(pts: np.ndarray, nrm: np.ndarray, kp: np.ndarray, params: SpinImageParams):
    """The (keypoint, neighbour) pairs that enter the keypoints' spin images: flat arrays of the
    keypoint's position in ``kp``, the neighbour's index into ``pts`` and its (alpha, beta)
    (eq. 1), after the support tests of the module docstring (sphere of radius SL, the keypoint
    itself left out, the support angle, the image's extent)."""
    iw, sl = params.image_width, float(params.support_length)
    # all (keypoint, neighbour) pairs within the support sphere, as flat arrays with their distances
    pairs = cKDTree(pts[kp]).sparse_distance_matrix(cKDTree(pts), sl, output_type="ndarray")
    i, j, norm = pairs["i"].astype(np.int64), pairs["j"].astype(np.int64), pairs["v"]
    keep = norm >= _EPS  # rule 5: the keypoint itself (and exact duplicates of it)
    counts = np.bincount(i[keep], minlength=len(kp)) + 1  # neighbours, the keypoint included
    few = counts < params.min_neighbours
    if few.any():
        raise ValueError(
            f"too few points for a spin image: {int(few.sum())} of {len(kp)} keypoints have fewer than "
            f"{params.min_neighbours} neighbours within support_length {sl} m (fewest: {int(counts.min())})"
        )
    n_p = nrm[kp][i]
    d = pts[j] - pts[kp][i]
    cos_a = float(np.cos(params.support_angle))
    cos_a = 0.0 if abs(cos_a) < 1e-12 else cos_a  # cos(pi/2) is 6e-17 in floating point: no test
    if cos_a > 0:
        keep &= np.abs(np.clip(np.einsum("ij,ij->i", nrm[j], n_p), -1, 1)) >= cos_a
    beta = np.einsum("ij,ij->i", d, n_p)
    alpha = np.sqrt(np.maximum(norm**2 - beta**2, 0.0))
    bin_size = sl / iw / np.sqrt(2.0)
    keep &= (np.abs(beta) < bin_size * iw) & (alpha < bin_size * iw)
    return i[keep], j[keep], alpha[keep], beta[keep]


def spin_images(
    points,
    normals,
    keypoints,
    image_width: int = 8,
    support_length: float = 0.1,
    support_angle: float = np.pi / 2,
    min_neighbours: int = 1,
) -> np.ndarray:
    """Spin images (K x (IW+1)(2 IW+1)) of the keypoints ``points[keypoints]`` (eqs. 1-2).

    ``points`` (N x 3, m) is the surface, ``normals`` (N x 3, unit) its normals and ``keypoints``
    indices into it. The conventions (PCL's ``SpinImageEstimation``) are in the module docstring.
    """
    pts, nrm = _cloud_with_normals(points, normals)
    kp = np.asarray(keypoints)
    if kp.ndim != 1 or (kp.size and (not np.issubdtype(kp.dtype, np.integer) or kp.min() < 0 or kp.max() >= len(pts))):
        raise ValueError(f"keypoints must be a 1-D array of indices into the {len(pts)} points")
    if kp.size == 0:
        raise ValueError("no keypoints given")
    params = SpinImageParams(
        image_width=image_width,
        support_length=support_length,
        support_angle=support_angle,
        min_neighbours=min_neighbours,
    )
    iw = params.image_width
    rows, cols = spin_image_shape(iw)
    need = len(kp) * rows * cols * 8 * 2  # the images and one bincount at a time
    if need > MAX_SPIN_IMAGE_BYTES:
        raise ValueError(
            f"spin images of {len(kp)} keypoints at image_width {iw} need {need / 2**30:.1f} GiB, more than "
            f"the {MAX_SPIN_IMAGE_BYTES / 2**30:.0f} GiB allowed: fewer keypoints or a smaller image_width"
        )
    i, _, alpha, beta = _support_pairs(pts, nrm, kp, params)
    bin_size = float(params.support_length) / iw / np.sqrt(2.0)
    a_bin = np.floor(alpha / bin_size).astype(np.int64)
    b_bin = np.floor(beta / bin_size).astype(np.int64) + iw
    # PCL's border fix-ups (only reached through rounding)
    top = a_bin == iw
    a_bin[top] -= 1
    alpha[top] = bin_size * (a_bin[top] + 1) - np.finfo(float).eps
    side = b_bin == 2 * iw
    b_bin[side] -= 1
    beta[side] = bin_size * (b_bin[side] - iw + 1) - np.finfo(float).eps
    a = alpha / bin_size - a_bin
    b = beta / bin_size - (b_bin - iw)
    base = i * (rows * cols) + a_bin * cols + b_bin
    size = len(kp) * rows * cols
    # the four bilinear corners, one bincount each (one bincount of the four concatenated arrays
    # would copy them all first, which costs more than the counting)
    a1, b1 = 1.0 - a, 1.0 - b
    flat = np.bincount(base, weights=a1 * b1, minlength=size)
    flat += np.bincount(base + cols, weights=a * b1, minlength=size)
    flat += np.bincount(base + 1, weights=a1 * b, minlength=size)
    flat += np.bincount(base + cols + 1, weights=a * b, minlength=size)
    img = flat.astype(float, copy=False).reshape(len(kp), rows * cols)
    total = img.sum(axis=1, keepdims=True)
    return np.divide(img, total, out=np.zeros_like(img), where=total > 0)


@dataclass(frozen=True)
class SpinSupport:
    """The support of one keypoint's spin image: ``indices`` of the cloud's points that enter it
    and their cylindrical coordinates ``alpha`` (distance from the normal line, m) and ``beta``
    (height along the normal, m), eq. 1."""

    keypoint: int
    indices: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray


def spin_image_support(points, normals, keypoint: int, params: SpinImageParams = SpinImageParams()) -> SpinSupport:
    """The points that enter the spin image of ``points[keypoint]`` (eq. 1 and the support
    tests of the module docstring): what :func:`spin_images` bins, for drawing it."""
    if not isinstance(params, SpinImageParams):
        raise TypeError(f"params must be a SpinImageParams, got {type(params).__name__}")
    pts, nrm = _cloud_with_normals(points, normals)
    if isinstance(keypoint, bool) or not isinstance(keypoint, (int, np.integer)) or not 0 <= keypoint < len(pts):
        raise ValueError(f"keypoint must be an index into the {len(pts)} points, got {keypoint!r}")
    _, j, alpha, beta = _support_pairs(pts, nrm, np.array([int(keypoint)]), params)
    return SpinSupport(int(keypoint), j, alpha, beta)


_NORMALS: OrderedDict[bytes, np.ndarray] = OrderedDict()
_NORMALS_KEPT = 2048
"""How many views' normals :func:`_view_normals` keeps (about 24 kB each for a view of 1000 points)."""


def _view_normals(pts: np.ndarray, k: int, viewpoint) -> np.ndarray:
    """:func:`estimate_normals` of a checked view, kept in memory (read-only) for the last
    :data:`_NORMALS_KEPT` views by a digest of the points, ``k`` and the viewpoint: the normals do
    not depend on VS, IW or SL, so a sweep over descriptor settings fits each view's normals once."""
    try:
        vp = np.asarray(viewpoint, dtype=float)
    except (TypeError, ValueError):
        return estimate_normals(pts, k, viewpoint)  # which says what is wrong with it
    key = hashlib.blake2b(
        b"".join((pts.tobytes(), repr(pts.shape).encode(), str(int(k)).encode(), vp.tobytes())), digest_size=20
    ).digest()
    hit = _NORMALS.get(key)
    if hit is not None:
        _NORMALS.move_to_end(key)
        return hit
    normals = estimate_normals(pts, k, viewpoint)
    normals.setflags(write=False)
    _NORMALS[key] = normals
    while len(_NORMALS) > _NORMALS_KEPT:
        _NORMALS.popitem(last=False)
    return normals


def describe_view(points, params: SpinImageParams = SpinImageParams(), viewpoint=(0.0, 0.0, 0.0)) -> ViewDescriptor:
    """Keypoints (voxel grid VS), normals (facing ``viewpoint``) and spin images of one object view."""
    if not isinstance(params, SpinImageParams):
        raise TypeError(f"params must be a SpinImageParams, got {type(params).__name__}")
    pts = check_cloud(points, "object view", min_points=max(3, params.min_neighbours))
    normals = _view_normals(pts, params.normal_neighbours, viewpoint)
    kp = voxel_keypoints(pts, params.voxel_size)
    images = spin_images(
        pts,
        normals,
        kp,
        params.image_width,
        params.support_length,
        params.support_angle,
        params.min_neighbours,
    )
    return ViewDescriptor(keypoints=pts[kp], normals=normals[kp], images=images)
