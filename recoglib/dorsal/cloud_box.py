"""A second estimate of a box's dimensions: an oriented bounding box of its depth point cloud.

The stereo corners of :mod:`recoglib.dorsal.stereo_box` follow the thesis (section 8.4.3, Fig. 8.4).
The rig's depth image offers an independent check: back-project the object's pixels to world
points and fit an oriented bounding box (OBB). Only the faces turned towards the camera are
sampled, so the cloud is a shell of at most three faces; when three faces are visible they span
all three edges, and the box that bounds them is the object's box.

Two fits are offered:

``"upright"`` (default)
    Uses the table-plane constraint: a box resting on the table has one axis vertical. The
    horizontal rectangle is the minimum-area rectangle of the points projected on the table
    (``cv2.minAreaRect``, rotating calipers), and the height runs from the table top (when
    ``table_z`` is given) to the highest point. With the table known, even a view of the top
    face alone gives all three dimensions.
``"minimal_obb"``
    No constraint: open3d's ``get_minimal_oriented_bounding_box`` over the 3D points. It does
    not know which way is up, and with two faces or fewer visible it collapses an axis.

Both are extents of extreme points, so depth noise biases them outwards by about its spread;
an optional statistical outlier filter (open3d) removes isolated stray points first.
"""

from __future__ import annotations

import cv2
import numpy as np

from recoglib.dorsal.stereo_box import BoxMeasurement, BoxMeasurementError
from recoglib.geometry import rot_z
from recoglib.validation import as_cloud

__all__ = ["measure_box_cloud", "measure_box_cloud_capture"]


def _sorted(dims_m: np.ndarray, R: np.ndarray):
    order = np.argsort(-dims_m, kind="stable")
    Rs = R[:, order].copy()
    if np.linalg.det(Rs) < 0:
        Rs[:, 2] *= -1
    return dims_m[order] * 1000.0, Rs


def measure_box_cloud(
    points_world,
    table_z: float | None = None,
    method: str = "upright",
    min_points: int = 50,
    outlier_neighbours: int = 0,
    outlier_std: float = 2.5,
) -> BoxMeasurement:
    """Oriented bounding box of a box's visible surface points (world frame, metres).

    Returns a :class:`~recoglib.dorsal.stereo_box.BoxMeasurement` with ``dims_mm`` descending
    (D1 >= D2 >= D3), ``rotation`` (columns: axes of D1, D2, D3) and ``centre``; ``method`` is
    ``"upright"`` (table-plane constraint; ``table_z`` is the table-top height, or None to use the
    lowest point) or ``"minimal_obb"``. ``outlier_neighbours > 0`` first removes points further
    than ``outlier_std`` standard deviations from their neighbours' mean distance. Raises
    :class:`~recoglib.dorsal.stereo_box.BoxMeasurementError` (``not_visible``) for too few points,
    and ``ValueError`` for a cloud in millimetres (wider than the table-top world, see
    :func:`recoglib.validation.as_cloud`). Points with a missing coordinate (no depth) are left out.
    """
    X = np.asarray(points_world, dtype=float)
    if X.ndim != 2 or X.shape[1] != 3:
        raise ValueError(f"points must be an (N, 3) array, got shape {X.shape}")
    X = X[np.all(np.isfinite(X), axis=1)]
    if len(X):  # a cloud in millimetres is wrong input, not a measurement (missing depth is dropped above)
        as_cloud(X, "points_world")
    if method not in ("upright", "minimal_obb"):
        raise ValueError(f"method must be 'upright' or 'minimal_obb', got {method!r}")
    if table_z is not None and not np.isfinite(float(table_z)):
        raise ValueError(f"table_z must be finite, got {table_z!r}")
    if len(X) < min_points:
        raise BoxMeasurementError("not_visible", f"only {len(X)} surface points (minimum {min_points})")
    if outlier_neighbours > 0:
        import open3d as o3d

        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(X))
        _, keep = pc.remove_statistical_outlier(nb_neighbors=int(outlier_neighbours), std_ratio=float(outlier_std))
        X = X[np.asarray(keep, dtype=int)]
    if method == "upright":
        (cx, cy), (w, h), angle = cv2.minAreaRect(X[:, :2].astype(np.float32))
        # minAreaRect works in float32: recompute the extents in float64 along its axes
        R = rot_z(np.radians(angle))
        local = (X[:, :2] - (cx, cy)) @ R[:2, :2]
        lo, hi = local.min(axis=0), local.max(axis=0)
        centre_xy = np.array([cx, cy]) + R[:2, :2] @ ((lo + hi) / 2)
        z_top = X[:, 2].max()
        z_bottom = X[:, 2].min() if table_z is None else float(table_z)
        height = z_top - z_bottom
        if height <= 0:
            raise BoxMeasurementError(
                "not_visible", f"the points span no height above the table or lowest point ({height * 1000:.1f} mm)"
            )
        dims = np.array([hi[0] - lo[0], hi[1] - lo[1], height])
        centre = np.array([centre_xy[0], centre_xy[1], z_bottom + height / 2])
    else:
        import open3d as o3d

        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(X))
        obb = pc.get_minimal_oriented_bounding_box()
        dims = np.asarray(obb.extent, dtype=float)
        R = np.asarray(obb.R, dtype=float)
        centre = np.asarray(obb.center, dtype=float)
    if np.any(dims <= 0):
        raise BoxMeasurementError(
            "not_visible", f"the points span no volume (extents {np.round(dims * 1000, 1).tolist()} mm)"
        )
    dims_mm, Rs = _sorted(dims, R)
    return BoxMeasurement(
        ok=True, dims_mm=dims_mm, rotation=Rs, centre=centre, method=f"cloud_{method}", extras={"n_points": int(len(X))}
    )


def measure_box_cloud_capture(
    capture,
    body_id: int,
    table_z: float | None = None,
    method: str = "upright",
    strict: bool = True,
    erode_px: int = 0,
    **kwargs,
) -> BoxMeasurement:
    """:func:`measure_box_cloud` on the left depth image of a rig capture, for ``body_id``.

    ``strict=False`` returns ``ok=False`` with the reason instead of raising. A silhouette that
    touches the image border is reported as ``cut_by_border`` (the box is not all in view).
    ``erode_px`` (an ablation) leaves out the silhouette's outline: the points of the pixels within
    that many pixels of it (a 3 x 3 erosion repeated ``erode_px`` times), where a stereo matcher's
    window straddles the box and what lies behind it.
    """
    if isinstance(erode_px, bool) or not isinstance(erode_px, (int, np.integer)) or not 0 <= erode_px <= 50:
        raise ValueError(f"erode_px must be an int of pixels in [0, 50], got {erode_px!r}")
    image = capture.left
    mask = np.asarray(image.segmentation) == int(body_id)
    try:
        if mask.any():
            rows, cols = np.nonzero(mask)
            H, W = mask.shape
            if rows.min() == 0 or cols.min() == 0 or rows.max() == H - 1 or cols.max() == W - 1:
                raise BoxMeasurementError("cut_by_border", "the object's pixels touch the image border")
        if erode_px:
            mask = cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8), iterations=int(erode_px)).astype(bool)
        return measure_box_cloud(image.points_world(mask), table_z=table_z, method=method, **kwargs)
    except BoxMeasurementError as err:
        if strict:
            raise
        return BoxMeasurement.from_error(err, method=f"cloud_{method}")
