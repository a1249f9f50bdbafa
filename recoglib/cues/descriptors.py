"""The four visual descriptors of the single-cue systems (chapter 8, Madry et al. 2012, sections
III-B and IV-C), each computed by the library made for it.

- **SIFT** (appearance): OpenCV's SIFT descriptor (``cv2.SIFT_create().compute``) on keypoints
  of a dense grid over the segmented object, grey image.
- **opponentSIFT** (colour): the same SIFT on each opponent colour channel
  ``O1 = (R - G)/sqrt 2``, ``O2 = (R + G - 2B)/sqrt 6``, ``O3 = (R + G + B)/sqrt 3``, the three
  128-D descriptors of a keypoint concatenated (384-D).
- **HoG** (contour shape): OpenCV's ``cv2.HOGDescriptor`` on windows centred on Canny edge
  points (the paper samples HoG with the Canny edge detector).
- **FPFH** (3D shape): Open3D's Fast Point Feature Histogram on every point of the segmented,
  filtered cloud (voxel grid and statistical outlier removal, as with PCL in the paper).

The 2D descriptors come with each keypoint's position in the object patch (in [0, 1)^2), which
the spatial pyramid of :mod:`recoglib.cues.bow` needs. Every 2D descriptor sees the same
*object patch*: the bounding square of the segmentation mask, resized to
``DescriptorParams.patch_size`` pixels, with the pixels outside the mask set to black.

A view whose descriptor cannot be computed (an empty mask, too few cloud points for FPFH) raises
:class:`DescriptorError`, a :class:`~recoglib.failures.MeasurementError` with a code of
:data:`DESCRIPTOR_FAILURES`; wrong input (an image of the wrong shape or type) raises a plain
``ValueError``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import open3d as o3d

from recoglib.failures import MeasurementError, register_codes
from recoglib.validation import ArgumentTypeError, as_cloud, as_vector, count, real

__all__ = [
    "DESCRIPTOR_FAILURES",
    "DESCRIPTORS_2D",
    "DescriptorError",
    "DescriptorParams",
    "LocalDescriptors",
    "dense_sift",
    "fpfh",
    "hog",
    "object_patch",
    "opponent_channels",
    "opponent_sift",
]

#: Names of the 2D descriptors (the 3D one is ``"FPFH"``).
DESCRIPTORS_2D = ("SIFT", "opponentSIFT", "HoG")

#: Reason codes of a descriptor that could not be computed for a view (see :mod:`recoglib.failures`);
#: the database (:mod:`recoglib.cues.dataset`) stores them per view and descriptor, ``""`` for a
#: computed one.
DESCRIPTOR_FAILURES = register_codes(
    "cues_descriptors",
    {
        "empty_segmentation": "the segmentation found no object (empty mask)",
        "no_keypoints": "no keypoint (grid point or edge point) inside the mask",
        "too_few_points": "the cloud has too few points for FPFH",
    },
)


class DescriptorError(MeasurementError):
    """A descriptor could not be computed from a valid view; ``code`` is one of :data:`DESCRIPTOR_FAILURES`."""

    domain = "cues_descriptors"


@dataclass(frozen=True)
class DescriptorParams:
    """Parameters of the descriptors.

    patch_size : side (pixels) of the square object patch every 2D descriptor is computed on.
    grid_step : spacing (pixels) of the dense SIFT grid in the patch.
    sift_size : diameter (pixels) of a dense SIFT keypoint (its 4 x 4 cells span it).
    hog_window : side (pixels) of a HoG window (one block of 2 x 2 cells, 9 orientation bins: 36-D).
    hog_step : spacing (pixels) of the grid on which Canny edge points are sampled for HoG.
    canny_low, canny_high : hysteresis thresholds of the Canny edge detector (grey levels).
    voxel_size : voxel-grid filter of the cloud (m).
    outlier_neighbours, outlier_std : statistical outlier removal: neighbours and std ratio.
    normal_radius : radius (m) of the neighbourhood of a normal estimate.
    fpfh_radius : radius (m) of the FPFH neighbourhood (at most 50 neighbours).
    min_points : fewest cloud points FPFH is computed on (fewer raise :class:`DescriptorError`).
    """

    patch_size: int = 96
    grid_step: int = 6
    sift_size: float = 12.0
    hog_window: int = 16
    hog_step: int = 3
    canny_low: float = 50.0
    canny_high: float = 150.0
    voxel_size: float = 0.005
    outlier_neighbours: int = 20
    outlier_std: float = 2.0
    normal_radius: float = 0.012
    fpfh_radius: float = 0.025
    min_points: int = 30

    def __post_init__(self):
        for name in (
            "patch_size",
            "grid_step",
            "hog_window",
            "hog_step",
            "outlier_neighbours",
            "min_points",
        ):
            v = getattr(self, name)
            count(name, v, what="pixels" if name in ("patch_size", "grid_step", "hog_window", "hog_step") else "points")
            if v <= 0:
                raise ValueError(f"{name} must be a positive int, got {v!r}")
        if self.hog_window % 8:
            raise ValueError(
                f"hog_window must be a multiple of 8 pixels (2 x 2 cells of at least 4 pixels), got {self.hog_window}"
            )
        for name in (
            "sift_size",
            "canny_low",
            "canny_high",
            "voxel_size",
            "outlier_std",
            "normal_radius",
            "fpfh_radius",
        ):
            v = real(
                name, getattr(self, name), unit="m" if name in ("voxel_size", "normal_radius", "fpfh_radius") else ""
            )
            if not v > 0:
                raise ValueError(f"{name} must be positive, got {v}")


@dataclass(frozen=True)
class LocalDescriptors:
    """Local descriptors of one view: ``features`` (n x d, float32) and, for 2D descriptors, the
    keypoints' ``positions`` (n x 2, (x, y) in [0, 1) of the object patch; ``None`` for FPFH)."""

    features: np.ndarray
    positions: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.features.shape[0])


def _check_image(rgb, mask) -> tuple[np.ndarray, np.ndarray]:
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] != 3 or img.shape[0] < 2 or img.shape[1] < 2:
        raise ValueError(f"image must be an H x W x 3 RGB array, got shape {img.shape}")
    if img.dtype != np.uint8:
        raise ValueError(f"image must be uint8 (0-255), got dtype {img.dtype}")
    m = np.asarray(mask)
    if m.shape != img.shape[:2]:
        raise ValueError(f"mask must have the image's shape {img.shape[:2]}, got {m.shape}")
    m = m.astype(bool)
    if not m.any():
        raise DescriptorError("empty_segmentation", "the segmentation mask is empty: no object pixels to describe")
    return img, m


def object_patch(rgb, mask, size: int = 96) -> tuple[np.ndarray, np.ndarray]:
    """The object patch: the bounding square of ``mask`` (centred on its box, clipped to the image,
    padded with black), resized to ``size`` x ``size``; pixels outside the mask black.

    Returns ``(patch_rgb uint8 size x size x 3, patch_mask bool size x size)``.
    """
    img, m = _check_image(rgb, mask)
    rows, cols = np.flatnonzero(m.any(axis=1)), np.flatnonzero(m.any(axis=0))
    r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    side = max(r1 - r0, c1 - c0)
    cr, cc = (r0 + r1) // 2, (c0 + c1) // 2
    top, left = cr - side // 2, cc - side // 2
    square = np.zeros((side, side, 3), np.uint8)
    smask = np.zeros((side, side), bool)
    sr0, sc0 = max(top, 0), max(left, 0)
    sr1, sc1 = min(top + side, img.shape[0]), min(left + side, img.shape[1])
    square[sr0 - top : sr1 - top, sc0 - left : sc1 - left] = img[sr0:sr1, sc0:sc1]
    smask[sr0 - top : sr1 - top, sc0 - left : sc1 - left] = m[sr0:sr1, sc0:sc1]
    square[~smask] = 0
    patch = cv2.resize(square, (size, size), interpolation=cv2.INTER_AREA)
    pmask = cv2.resize(smask.astype(np.uint8), (size, size), interpolation=cv2.INTER_NEAREST).astype(bool)
    patch[~pmask] = 0
    return patch, pmask


def opponent_channels(rgb) -> np.ndarray:
    """The opponent colour space of van de Sande et al.: ``O1 = (R - G)/sqrt 2``,
    ``O2 = (R + G - 2B)/sqrt 6``, ``O3 = (R + G + B)/sqrt 3`` (H x W x 3 float, from RGB in 0-255)."""
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"image must be an H x W x 3 RGB array, got shape {img.shape}")
    f = img.astype(np.float64)
    r, g, b = f[..., 0], f[..., 1], f[..., 2]
    return np.stack(
        [
            (r - g) / np.sqrt(2.0),
            (r + g - 2.0 * b) / np.sqrt(6.0),
            (r + g + b) / np.sqrt(3.0),
        ],
        axis=-1,
    )


# the range of each opponent channel for RGB in [0, 255]: (low, high), used to map it onto 0-255
_OPPONENT_RANGE = (
    (-255 / np.sqrt(2), 255 / np.sqrt(2)),
    (-510 / np.sqrt(6), 510 / np.sqrt(6)),
    (0.0, 765 / np.sqrt(3)),
)


def _grid_keypoints(pmask: np.ndarray, step: int, size: float) -> list:
    n = pmask.shape[0]
    coords = np.arange(step // 2, n, step)
    yy, xx = np.meshgrid(coords, coords, indexing="ij")
    keep = pmask[yy, xx]
    return [cv2.KeyPoint(float(x), float(y), float(size)) for x, y in zip(xx[keep], yy[keep])]


def _positions(keypoints, n: int) -> np.ndarray:
    return np.array([kp.pt for kp in keypoints], dtype=np.float32).reshape(-1, 2) / np.float32(n)


_SIFT = None


def _sift():
    global _SIFT
    if _SIFT is None:
        _SIFT = cv2.SIFT_create()
    return _SIFT


def _sift_on(channel_u8: np.ndarray, keypoints: list) -> tuple[list, np.ndarray]:
    kps, desc = _sift().compute(channel_u8, keypoints)
    if desc is None:
        return [], np.zeros((0, 128), np.float32)
    return list(kps), desc.astype(np.float32)


def _empty(d: int) -> LocalDescriptors:
    return LocalDescriptors(np.zeros((0, d), np.float32), np.zeros((0, 2), np.float32))


def dense_sift(rgb, mask, params: DescriptorParams = DescriptorParams()) -> LocalDescriptors:
    """SIFT (128-D) on a dense grid of keypoints inside the mask of the object patch."""
    patch, pmask = object_patch(rgb, mask, params.patch_size)
    kps = _grid_keypoints(pmask, params.grid_step, params.sift_size)
    if not kps:
        return _empty(128)
    grey = cv2.cvtColor(patch, cv2.COLOR_RGB2GRAY)
    kps, desc = _sift_on(grey, kps)
    return LocalDescriptors(desc, _positions(kps, params.patch_size))


def opponent_sift(rgb, mask, params: DescriptorParams = DescriptorParams()) -> LocalDescriptors:
    """The opponentSIFT descriptor (384-D): SIFT on O1, O2 and O3 at the dense grid keypoints, concatenated."""
    patch, pmask = object_patch(rgb, mask, params.patch_size)
    kps = _grid_keypoints(pmask, params.grid_step, params.sift_size)
    if not kps:
        return _empty(384)
    opp = opponent_channels(patch)
    parts = []
    for c, (lo, hi) in enumerate(_OPPONENT_RANGE):
        chan = np.clip(np.rint((opp[..., c] - lo) * (255.0 / (hi - lo))), 0, 255).astype(np.uint8)
        # compute() keeps the keypoints it was given (dense keypoints are never dropped)
        kept, desc = _sift_on(chan, kps)
        parts.append(desc)
    return LocalDescriptors(np.hstack(parts), _positions(kept, params.patch_size))


def hog(rgb, mask, params: DescriptorParams = DescriptorParams()) -> LocalDescriptors:
    """HoG (36-D: one block of 2 x 2 cells, 9 bins) on windows centred on Canny edge points of the
    object patch, the edge points taken on a grid of ``hog_step`` pixels."""
    patch, _ = object_patch(rgb, mask, params.patch_size)
    grey = cv2.cvtColor(patch, cv2.COLOR_RGB2GRAY)
    edges = cv2.Canny(grey, params.canny_low, params.canny_high)
    edges = cv2.dilate(edges, np.ones((3, 3), np.uint8))
    n, w = params.patch_size, params.hog_window
    coords = np.arange(params.hog_step // 2, n, params.hog_step)
    yy, xx = np.meshgrid(coords, coords, indexing="ij")
    keep = edges[yy, xx] > 0
    xs, ys = xx[keep], yy[keep]
    if xs.size == 0:
        return _empty(36)
    half = w // 2
    padded = cv2.copyMakeBorder(grey, half, half, half, half, cv2.BORDER_CONSTANT, value=0)
    cell = w // 2
    descriptor = cv2.HOGDescriptor((w, w), (w, w), (cell, cell), (cell, cell), 9)
    # a window centred on (x, y) of the patch has its top-left corner at (x, y) of the padded image
    locations = [(int(x), int(y)) for x, y in zip(xs, ys)]
    desc = descriptor.compute(padded, winStride=(cell, cell), padding=(0, 0), locations=locations)
    desc = np.asarray(desc, np.float32).reshape(len(locations), -1)
    pos = np.column_stack([xs, ys]).astype(np.float32) / np.float32(n)
    return LocalDescriptors(desc, pos)


def filtered_cloud(points, params: DescriptorParams = DescriptorParams()) -> o3d.geometry.PointCloud:
    """The segmented cloud after a voxel-grid filter and statistical outlier removal (Open3D; the
    paper filters in the other order, which costs the outlier search on every raw point)."""
    if not isinstance(params, DescriptorParams):
        raise ArgumentTypeError(f"params must be a DescriptorParams, got {type(params).__name__}")
    P = as_cloud(points, "points")  # also refuses a cloud in millimetres
    if len(P) < params.min_points:
        raise DescriptorError(
            "too_few_points", f"FPFH needs at least {params.min_points} points, the cloud has {len(P)}", points=len(P)
        )
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(P)).voxel_down_sample(params.voxel_size)
    if len(pcd.points) <= params.outlier_neighbours:
        return pcd
    pcd, _ = pcd.remove_statistical_outlier(params.outlier_neighbours, params.outlier_std)
    return pcd


def fpfh(points, viewpoint=None, params: DescriptorParams = DescriptorParams()) -> LocalDescriptors:
    """FPFH (33-D) on every point of the filtered cloud (Open3D).

    Normals are estimated in a ``normal_radius`` ball and turned towards ``viewpoint`` (the camera
    centre, world frame) when it is given. Raises :class:`DescriptorError` (``too_few_points``) for a
    cloud with fewer than ``min_points`` points, before or after filtering.
    """
    pcd = filtered_cloud(points, params)
    if len(pcd.points) < params.min_points:
        raise DescriptorError(
            "too_few_points",
            f"FPFH needs at least {params.min_points} points, {len(pcd.points)} remain after filtering",
            points=len(pcd.points),
        )
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=params.normal_radius, max_nn=30))
    if viewpoint is not None:
        pcd.orient_normals_towards_camera_location(as_vector(viewpoint, 3, "viewpoint"))
    feat = o3d.pipelines.registration.compute_fpfh_feature(
        pcd, o3d.geometry.KDTreeSearchParamHybrid(radius=params.fpfh_radius, max_nn=50)
    )
    return LocalDescriptors(np.asarray(feat.data, dtype=np.float32).T.copy(), None)
