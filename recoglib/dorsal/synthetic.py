"""Synthetic stereo views of a box with known dimensions and pose.

Used to test the stereo box measurement (:mod:`recoglib.dorsal.stereo_box`) independently of
the simulated rig, and in the chapter to show the method on a view whose truth is exact. The
camera model is the rig's own (:mod:`recoglib.sim.camera`): OpenCV frame (x right, y down, z
forward), :class:`~recoglib.sim.CameraIntrinsics`, the pose from
:func:`~recoglib.sim.look_at_pose`, the right camera ``baseline`` metres along the left camera's
x axis (an ideal rectified pair, section 8.4.1 of the thesis: Videre stereo head, 9 cm); the
pair is a :class:`~recoglib.sim.StereoCapture` of :class:`~recoglib.sim.CameraImage` views, so a
synthetic and a rendered pair are interchangeable (``project`` returns pixels and depths). Each
visible face (a convex quadrilateral once projected) is filled with its own grey level
(Lambertian shading under a fixed light), sampling every pixel exactly at its centre with
vectorised half-plane tests, as the rig's renderer does;
the background is black, the depth image is exact, and the segmentation image holds
``body_id`` on the box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recoglib.geometry import invert_pose, rot_z, transform_points
from recoglib.sim.camera import VIDERE_STH_MDCS, CameraImage, CameraIntrinsics, StereoCapture, look_at_pose

__all__ = [
    "BOX_SIGNS",
    "box_corners",
    "SyntheticStereo",
    "render_box_stereo",
    "refused_views",
]

#: Sign vectors of the eight corners of a box in its own frame.
BOX_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)

# faces: (axis, sign) -> the four corner indices of BOX_SIGNS in cyclic order
_FACES = []
for _axis in range(3):
    for _sign in (-1.0, 1.0):
        idx = np.flatnonzero(BOX_SIGNS[:, _axis] == _sign)
        others = [a for a in range(3) if a != _axis]
        ang = np.arctan2(BOX_SIGNS[idx, others[1]], BOX_SIGNS[idx, others[0]])
        _FACES.append((_axis, _sign, idx[np.argsort(ang)]))


def box_corners(dims_m, centre, rotation=None) -> np.ndarray:
    """(8, 3) world corners of a box with edge lengths ``dims_m`` (x, y, z of its own frame)."""
    d = np.asarray(dims_m, float)
    if d.shape != (3,) or np.any(~np.isfinite(d)) or np.any(d <= 0):
        raise ValueError(f"box dimensions must be positive, got {tuple(np.ravel(d).tolist())}")
    R = np.eye(3) if rotation is None else np.asarray(rotation, float)
    return np.asarray(centre, float) + (BOX_SIGNS * d / 2) @ R.T


@dataclass(eq=False)
class SyntheticStereo(StereoCapture):
    """A rendered-like stereo pair of a box whose truth is known: a
    :class:`~recoglib.sim.StereoCapture` (``left``, ``right``: :class:`~recoglib.sim.CameraImage`,
    ``baseline``, ``P_left``, ``P_right``, ``project`` ...) plus the box's true edge lengths
    ``true_dims_m`` (x, y, z of its frame), centre and rotation (world)."""

    true_dims_m: np.ndarray = None
    true_centre: np.ndarray = None
    true_rotation: np.ndarray = None


def _convex_fill(shape, poly: np.ndarray) -> np.ndarray:
    """Boolean mask of the pixel centres (integer coordinates) inside a convex polygon."""
    H, W = shape
    v, u = np.mgrid[0:H, 0:W]
    p = np.stack([u, v], axis=-1).astype(np.float64)
    a = poly
    b = np.roll(poly, -1, axis=0)
    # cross((b - a), (p - a)) has one sign inside a convex polygon
    cross = (b[:, 0] - a[:, 0]) * (p[..., 1:2] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[..., 0:1] - a[:, 0])
    return np.all(cross >= 0, axis=-1) | np.all(cross <= 0, axis=-1)


def _render(intrinsics: CameraIntrinsics, T_world_cam, corners, light, body_id) -> CameraImage:
    """The box's visible faces filled with their shading, exact depth and ``body_id`` per pixel."""
    H, W = intrinsics.shape
    rgb = np.zeros((H, W, 3), np.uint8)
    seg = np.full((H, W), -1, np.int32)
    depth = np.full((H, W), np.nan, np.float32)
    T_cam_world = invert_pose(T_world_cam)
    Xc = transform_points(T_cam_world, corners)
    if np.any(Xc[:, 2] <= 0):
        raise ValueError("part of the box is behind the camera")
    K = intrinsics.K
    uv = (Xc @ K.T)[:, :2] / Xc[:, 2:3]
    v, u = np.mgrid[0:H, 0:W]
    rays = np.stack([(u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy, np.ones((H, W))], -1)
    eye = T_world_cam[:3, 3]
    centre = corners.mean(axis=0)
    for _axis, _sign, idx in _FACES:  # six faces
        fc = corners[idx].mean(axis=0)
        n = fc - centre
        n /= np.linalg.norm(n)
        if np.dot(n, fc - eye) >= 0:  # facing away
            continue
        grey = int(np.clip(70 + 170 * max(0.0, float(n @ light)), 0, 255))
        m = _convex_fill((H, W), uv[idx])  # sampled exactly at pixel centres, like the rig
        rgb[m] = grey
        seg[m] = body_id
        # depth where the pixel's ray meets the face's plane (n_c . X = n_c . X_face, X = Z ray)
        n_c, p_c = T_cam_world[:3, :3] @ n, Xc[idx].mean(axis=0)
        depth[m] = (n_c @ p_c) / (rays[m] @ n_c)
    return CameraImage(rgb, depth, seg, np.full((H, W), -1, np.int32), intrinsics, T_world_cam)


def render_box_stereo(
    dims_m,
    centre=(0.0, 0.0, 0.0),
    yaw_deg: float = 0.0,
    eye=(0.35, -0.35, 0.4),
    target=None,
    intrinsics: CameraIntrinsics | None = None,
    baseline: float = 0.09,
    light=(0.3, -0.5, 0.8),
    body_id: int = 1,
) -> SyntheticStereo:
    """Render a box (edge lengths ``dims_m`` along its x, y, z; rotated ``yaw_deg`` about world z
    and centred at ``centre``) from a left camera at ``eye`` looking at ``target`` (default: the
    box centre; pose by :func:`recoglib.sim.look_at_pose`), with the right camera ``baseline``
    metres to the right. ``intrinsics`` default to the rig's head (:data:`VIDERE_STH_MDCS`:
    640 x 480 pixels, 50 deg horizontal field of view)."""
    R = rot_z(np.radians(yaw_deg))
    corners = box_corners(dims_m, centre, R)
    intr = VIDERE_STH_MDCS if intrinsics is None else intrinsics
    if not isinstance(intr, CameraIntrinsics):
        raise ValueError(f"intrinsics must be a CameraIntrinsics, got {type(intr).__name__}")
    T_left = look_at_pose(eye, centre if target is None else target)
    T_right = T_left.copy()
    T_right[:3, 3] = T_left[:3, 3] + baseline * T_left[:3, 0]
    lvec = np.asarray(light, float)
    lvec /= np.linalg.norm(lvec)
    return SyntheticStereo(
        _render(intr, T_left, corners, lvec, body_id),
        _render(intr, T_right, corners, lvec, body_id),
        float(baseline),
        np.asarray(dims_m, float),
        np.asarray(centre, float),
        R,
    )


def refused_views(dims_m=(0.12, 0.08, 0.05)) -> dict[str, SyntheticStereo]:
    """Three synthetic views of a box on the ground (``dims_m``) that the stereo method must refuse:
    ``"top-down view"`` (one face in view), ``"face-on view"`` (a face seen in one image only) and
    ``"too close"`` (the box cut by the image border); chapter 3's failure examples."""
    centre = (0.0, 0.0, dims_m[2] / 2)
    return {
        "top-down view": render_box_stereo(dims_m, centre=centre, eye=(0.001, 0.0, 0.5)),
        "face-on view": render_box_stereo(dims_m, centre=centre, eye=(0.0, -0.4, 0.35)),
        "too close": render_box_stereo(dims_m, centre=centre, yaw_deg=20, eye=(0.08, -0.08, 0.12)),
    }
