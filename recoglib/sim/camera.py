"""The eye-in-hand stereo camera of the rig, rendered with PyBullet's software renderer.

The robot of the thesis chapter (section 8.4.1, "Robotic setup") carries a Videre Design stereo
head on the PA10-7C arm, in an eye-in-hand configuration. The chapter gives neither the model
nor the lens, so this module models a Videre STH-MDCS-like head: two 640 x 480 cameras with
square pixels, a horizontal field of view of 50 degrees (a mid-range lens for such a head; the
chapter names none, and any other choice is one :class:`CameraIntrinsics` away) and the 9 cm
baseline of the Videre STH heads.

Conventions
-----------
* Poses are 4 x 4 homogeneous matrices ``T_a_b`` that map coordinates in frame ``b`` to frame
  ``a``: ``p_a = T_a_b @ p_b``. ``T_world_cam`` is therefore the camera's pose in the world.
* Camera frames follow OpenCV: x to the right of the image, y down, z forward along the optical
  axis. Pixel ``(u, v)`` is column ``u``, row ``v``; integer coordinates are pixel centres, so a
  point in the camera frame lands at ``u = fx x / z + cx``, ``v = fy y / z + cy`` (the pinhole
  model) and the image spans ``[-0.5, W - 0.5] x [-0.5, H - 0.5]``.
* Depth is the metric z coordinate along the optical axis (not the range along the ray).

How the OpenCV camera becomes a PyBullet render
-----------------------------------------------
PyBullet takes an OpenGL view matrix (camera looking down its -z axis, y up) and an OpenGL
projection matrix, both flattened column-major. The view matrix is
``diag(1, -1, -1, 1) @ inv(T_world_cam)``. The projection matrix maps the pinhole model to
normalised device coordinates; its principal-point terms depend on where the renderer samples a
pixel. PyBullet's TinyRenderer rasterises at integer window coordinates (pixel corners, not
centres) and returns the rows top-down, so column ``u`` is sampled at window ``x = u`` and row
``v`` at window ``y = H - 1 - v``. :func:`opengl_projection` folds those offsets in, so that every
pixel of the returned image is sampled exactly at its OpenCV pixel centre (the tests pin this to
a fraction of a pixel with box edges placed at sub-pixel positions).

The depth buffer ``d`` in [0, 1] is nonlinear in z; it is converted to metric z-depth with
``z = far near / (far - (far - near) d)`` (the inverse of the OpenGL perspective depth mapping).
Pixels where nothing was hit hold ``d = 1`` (the far plane) and become NaN.

With ``ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX`` the segmentation buffer packs
``objectUid + ((linkIndex + 1) << 24)``; :func:`render` unpacks it into a body-id image and a
link-index image (base link -1), both -1 on the background.
"""

from __future__ import annotations

import abc
import functools
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np
import pybullet as p

from recoglib import rng
from recoglib.geometry import check_pose
from recoglib.geometry import invert_pose as _invert_pose
from recoglib.validation import as_vector as _as_vector

__all__ = [
    "CameraIntrinsics",
    "VIDERE_STH_MDCS",
    "VIDERE_BASELINE_M",
    "SensorNoise",
    "DepthSensor",
    "ImageSensor",
    "Lighting",
    "CameraImage",
    "StereoCapture",
    "StereoCamera",
    "look_at_pose",
    "opengl_view",
    "opengl_projection",
    "linearise_depth",
    "render",
]

#: Baseline of the Videre STH stereo heads, in metres.
VIDERE_BASELINE_M = 0.09

#: Window offsets (x, y) at which TinyRenderer samples pixel column 0 / row 0, relative to the
#: OpenCV pixel centre: see the module docstring. Measured with box edges at sub-pixel positions.
_TINY_RENDERER_SAMPLE_OFFSET = (0.0, 1.0)

#: Depth-buffer values at or above this are the far plane (no hit). TinyRenderer clears to 1.0
#: or to the float32 just below it, 1 - 2**-24. Since 1 - d = (1/z - 1/far) / (1/near - 1/far),
#: only surfaces within about 0.2 mm of the far plane (default 0.05-3 m range) read as no hit.
_FAR_PLANE_BUFFER = np.float32(1.0 - 1e-6)

_SEG_OBJECT_MASK = (1 << 24) - 1

#: Rows per block when clouds are moved between frames in place (see CameraImage.points_world).
_TRANSFORM_BLOCK_ROWS = 1 << 15


def _rows(value, n: int, name: str) -> tuple[np.ndarray, bool]:
    """``value`` as a finite float (N, n) array, and whether it was a single row ``(n,)``."""
    arr = np.asarray(value, dtype=np.float64)
    single = arr.ndim == 1
    arr = np.atleast_2d(arr)
    if arr.ndim != 2 or arr.shape[1] != n:
        raise ValueError(f"{name} must have shape (N, {n}) or ({n},), got {np.shape(value)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr, single


def _check_pose(T, name: str = "T_world_cam") -> np.ndarray:
    """:func:`recoglib.geometry.check_pose`, naming a camera pose by default."""
    return check_pose(T, name)


def _check_near_far(near, far) -> tuple[float, float]:
    near_f, far_f = float(near), float(far)
    if not (np.isfinite(near_f) and np.isfinite(far_f)) or near_f <= 0.0 or near_f >= far_f:
        raise ValueError(f"clipping planes must satisfy 0 < near < far, got near={near}, far={far}")
    return near_f, far_f


# --------------------------------------------------------------------------------------------
# Intrinsics
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of one camera: image size in pixels, focal lengths and principal point.

    ``K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` in the OpenCV convention (pixel centres at
    integer coordinates). The principal point need not be the image centre; the renderer honours
    any ``(cx, cy)``.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self):
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
                raise ValueError(f"image {name} must be a positive integer, got {value!r}")
            object.__setattr__(self, name, int(value))
        for name in ("fx", "fy"):
            value = getattr(self, name)
            if isinstance(value, bool) or not np.isfinite(float(value)) or float(value) <= 0.0:
                raise ValueError(f"focal length {name} must be positive and finite, got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in ("cx", "cy"):
            value = getattr(self, name)
            if isinstance(value, bool) or not np.isfinite(float(value)):
                raise ValueError(f"principal point {name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))

    @classmethod
    def from_fov(cls, width: int, height: int, fov_y_deg: float) -> CameraIntrinsics:
        """Square-pixel intrinsics with vertical field of view ``fov_y_deg`` and a centred principal
        point: ``fy = (H / 2) / tan(fov_y / 2)``, ``fx = fy``, ``(cx, cy) = ((W - 1) / 2, (H - 1) / 2)``.
        """
        fov = float(fov_y_deg)
        if not np.isfinite(fov) or not 0.0 < fov < 180.0:
            raise ValueError(f"fov_y_deg must lie strictly between 0 and 180 degrees, got {fov_y_deg!r}")
        probe = cls(width, height, 1.0, 1.0, 0.0, 0.0)  # validates the size
        f = 0.5 * probe.height / np.tan(np.radians(fov) / 2.0)
        return cls(probe.width, probe.height, f, f, (probe.width - 1) / 2.0, (probe.height - 1) / 2.0)

    @classmethod
    def from_hfov(cls, width: int, height: int, fov_x_deg: float) -> CameraIntrinsics:
        """Square-pixel intrinsics with horizontal field of view ``fov_x_deg`` (centred principal point)."""
        fov = float(fov_x_deg)
        if not np.isfinite(fov) or not 0.0 < fov < 180.0:
            raise ValueError(f"fov_x_deg must lie strictly between 0 and 180 degrees, got {fov_x_deg!r}")
        probe = cls(width, height, 1.0, 1.0, 0.0, 0.0)
        f = 0.5 * probe.width / np.tan(np.radians(fov) / 2.0)
        return cls(probe.width, probe.height, f, f, (probe.width - 1) / 2.0, (probe.height - 1) / 2.0)

    @property
    def K(self) -> np.ndarray:
        """The 3 x 3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)``, the shape of the images."""
        return (self.height, self.width)

    @property
    def fov_x_deg(self) -> float:
        """Horizontal field of view for a centred principal point, ``2 atan(W / (2 fx))``."""
        return float(np.degrees(2.0 * np.arctan(self.width / (2.0 * self.fx))))

    @property
    def fov_y_deg(self) -> float:
        """Vertical field of view for a centred principal point, ``2 atan(H / (2 fy))``."""
        return float(np.degrees(2.0 * np.arctan(self.height / (2.0 * self.fy))))

    def scaled(self, factor: float) -> CameraIntrinsics:
        """The same camera resampled to ``round(factor * size)`` pixels (e.g. 0.5 for quick renders).

        Pixel-centre coordinates scale as ``(u + 0.5) s - 0.5``, focal lengths as ``f s``.
        """
        s = float(factor)
        if not np.isfinite(s) or s <= 0.0:
            raise ValueError(f"scale factor must be positive and finite, got {factor!r}")
        w, h = max(1, int(round(self.width * s))), max(1, int(round(self.height * s)))
        sx, sy = w / self.width, h / self.height
        return CameraIntrinsics(
            w, h, self.fx * sx, self.fy * sy, (self.cx + 0.5) * sx - 0.5, (self.cy + 0.5) * sy - 0.5
        )


#: The default camera: 640 x 480, square pixels, 50 degree horizontal field of view (fx = fy
#: = 686.2 px, about 38.5 degrees vertically), principal point at the image centre.
VIDERE_STH_MDCS = CameraIntrinsics.from_hfov(640, 480, 50.0)


@functools.lru_cache(maxsize=16)
def _normalised_grid(intrinsics: CameraIntrinsics) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel normalised image coordinates ``x/z = (u - cx)/fx`` and ``y/z = (v - cy)/fy``.

    Cached per camera (the dataclass is frozen, hence hashable); the arrays are read-only.
    """
    xn = (np.arange(intrinsics.width, dtype=np.float64) - intrinsics.cx) / intrinsics.fx
    yn = (np.arange(intrinsics.height, dtype=np.float64) - intrinsics.cy) / intrinsics.fy
    gx = np.broadcast_to(xn[None, :], intrinsics.shape).copy()
    gy = np.broadcast_to(yn[:, None], intrinsics.shape).copy()
    gx.flags.writeable = False
    gy.flags.writeable = False
    return gx, gy


# --------------------------------------------------------------------------------------------
# Poses and OpenGL matrices
# --------------------------------------------------------------------------------------------


def look_at_pose(eye: Sequence[float], target: Sequence[float], up: Sequence[float] = (0.0, 0.0, 1.0)) -> np.ndarray:
    """Pose ``T_world_cam`` of an OpenCV camera at ``eye`` whose optical axis points at ``target``.

    The camera's z axis is ``(target - eye) / |target - eye|``; its x axis (image right) is
    ``z x up`` normalised, and y (image down) is ``z x x``, so ``up`` appears upwards in the image.
    There is no fallback for a view direction parallel to ``up`` (looking straight down at a
    table with the default up): the image roll would then be arbitrary, so a ValueError is
    raised and the caller states the roll by passing another ``up``, e.g. ``up=(1, 0, 0)`` to
    have world +x at the top of a top-down image.
    """
    eye_v = _as_vector(eye, 3, "eye")
    target_v = _as_vector(target, 3, "target")
    up_v = _as_vector(up, 3, "up")
    forward = target_v - eye_v
    dist = np.linalg.norm(forward)
    if dist < 1e-9:
        raise ValueError(
            f"eye and target must differ, got eye={tuple(eye_v.tolist())}, target={tuple(target_v.tolist())}"
        )
    up_norm = np.linalg.norm(up_v)
    if up_norm < 1e-12:
        raise ValueError(f"up must be a non-zero vector, got {tuple(up_v.tolist())}")
    z = forward / dist
    x = np.cross(z, up_v / up_norm)
    sin_angle = np.linalg.norm(x)
    if sin_angle < 1e-6:
        raise ValueError(
            f"view direction {tuple(np.round(z, 6).tolist())} is parallel to up {tuple(up_v.tolist())}; "
            "pass another up vector to fix the image roll (e.g. up=(1, 0, 0) for a top-down view)"
        )
    x /= sin_angle
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye_v
    return T


def opengl_view(T_world_cam) -> np.ndarray:
    """OpenGL view matrix (4 x 4, row-major here) for an OpenCV camera pose.

    OpenGL's camera looks down -z with y up, i.e. ``diag(1, -1, -1)`` applied to the OpenCV
    camera frame, so ``V = diag(1, -1, -1, 1) @ inv(T_world_cam)``. Pass ``V.T.ravel()`` (the
    column-major flattening) to PyBullet.
    """
    T = _check_pose(T_world_cam)
    return np.diag([1.0, -1.0, -1.0, 1.0]) @ _invert_pose(T)


def opengl_projection(
    intrinsics: CameraIntrinsics,
    near: float = 0.05,
    far: float = 3.0,
    sample_offset: tuple[float, float] = _TINY_RENDERER_SAMPLE_OFFSET,
) -> np.ndarray:
    """OpenGL projection matrix (4 x 4, row-major here) reproducing the pinhole camera ``K``.

    For an OpenGL eye-space point ``(x, y, z)`` (``z < 0`` in front), clip coordinates are
    ``x_c = (2 fx / W) x + (1 - 2 (cx + ox) / W) z``, ``y_c = (2 fy / H) y + (2 (cy + oy) / H - 1) z``,
    ``w_c = -z`` and the usual depth row ``z_c = -(f + n)/(f - n) z - 2 f n / (f - n)``.
    ``(ox, oy)`` are the renderer's sampling offsets: with them, window ``x = u + ox`` and
    ``y = H - v - oy`` for the OpenCV pixel ``(u, v)``; TinyRenderer samples column ``u`` at window
    ``x = u`` and row ``v`` at ``y = H - 1 - v``, hence the default ``(0, 1)``.
    """
    if not isinstance(intrinsics, CameraIntrinsics):
        raise ValueError(f"intrinsics must be a CameraIntrinsics, got {type(intrinsics).__name__}")
    n, f = _check_near_far(near, far)
    ox, oy = (float(v) for v in sample_offset)
    W, H = intrinsics.width, intrinsics.height
    P = np.zeros((4, 4))
    P[0, 0] = 2.0 * intrinsics.fx / W
    P[0, 2] = 1.0 - 2.0 * (intrinsics.cx + ox) / W
    P[1, 1] = 2.0 * intrinsics.fy / H
    P[1, 2] = 2.0 * (intrinsics.cy + oy) / H - 1.0
    P[2, 2] = -(f + n) / (f - n)
    P[2, 3] = -2.0 * f * n / (f - n)
    P[3, 2] = -1.0
    return P


def linearise_depth(buffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """Metric z-depth (float32) from an OpenGL depth buffer ``d`` in [0, 1]; NaN at the far plane.

    Inverts the perspective depth mapping ``d = (1/n - 1/z) / (1/n - 1/f)``:
    ``z = f n / (f - (f - n) d)``.
    """
    n, f = _check_near_far(near, far)
    d = np.asarray(buffer, dtype=np.float32)
    z = np.float32(f * n) / (np.float32(f) - np.float32(f - n) * d)
    z[d >= _FAR_PLANE_BUFFER] = np.nan
    return z


# --------------------------------------------------------------------------------------------
# Noise and lighting
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SensorNoise:
    """Seeded sensor noise for rendered images; all zero (the default) leaves images exact.

    Depth: a stereo head measures disparity ``δ = fx b / z``; a disparity error ``σ_δ`` pixels
    becomes a depth error ``σ_z = z² σ_δ / (fx b)``, growing with the square of the distance. The
    model adds ``N(0, (depth_std_m · z²)²)`` to each valid depth (z in metres), so ``depth_std_m``
    is the standard deviation at 1 m (:meth:`from_disparity_std` derives it from ``σ_δ``), clips
    the result to the clipping range, then rounds it to multiples of ``depth_quantisation_m``
    when that is non-zero. Colour: adds ``N(0, pixel_std²)`` (grey levels, 0-255) independently
    to each channel, rounds and clips to uint8. Missing depth (NaN) stays missing; segmentation
    is untouched.
    """

    depth_std_m: float = 0.0
    pixel_std: float = 0.0
    depth_quantisation_m: float = 0.0

    def __post_init__(self):
        for name in ("depth_std_m", "pixel_std", "depth_quantisation_m"):
            value = getattr(self, name)
            if isinstance(value, bool) or not np.isfinite(float(value)) or float(value) < 0.0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
            object.__setattr__(self, name, float(value))

    @classmethod
    def from_disparity_std(
        cls,
        disparity_std_px: float,
        intrinsics: CameraIntrinsics | None = None,
        baseline: float = VIDERE_BASELINE_M,
        **kwargs,
    ) -> SensorNoise:
        """Noise of a stereo matcher with disparity error ``disparity_std_px``: ``depth_std_m = σ_δ / (fx b)``."""
        sd = float(disparity_std_px)
        b = float(baseline)
        if not np.isfinite(sd) or sd < 0.0:
            raise ValueError(f"disparity_std_px must be a finite number >= 0, got {disparity_std_px!r}")
        if not np.isfinite(b) or b <= 0.0:
            raise ValueError(f"baseline must be positive, got {baseline!r}")
        cam = VIDERE_STH_MDCS if intrinsics is None else intrinsics
        return cls(depth_std_m=sd / (cam.fx * b), **kwargs)

    def depth_std_at(self, z) -> np.ndarray:
        """The depth noise's standard deviation (m) at depth ``z`` (m): ``depth_std_m · z²``
        (for :meth:`from_disparity_std`, :math:`\\sigma_z = z^2 \\sigma_\\delta / (f_x b)`)."""
        z = np.asarray(z, dtype=float)
        if not np.all(np.isfinite(z)) or np.any(z < 0.0):
            raise ValueError(f"z must be finite depths >= 0 m, got {z!r}")
        return self.depth_std_m * z**2

    @property
    def is_zero(self) -> bool:
        """True when every noise term is zero (no noise is added)."""
        return self.depth_std_m == 0.0 and self.pixel_std == 0.0 and self.depth_quantisation_m == 0.0

    def apply(self, rgb: np.ndarray, depth: np.ndarray, near: float, far: float, seed) -> tuple[np.ndarray, np.ndarray]:
        """Noisy copies of ``rgb`` (H, W, 3 uint8) and ``depth`` (H, W float32), drawn from ``seed``."""
        g = rng(seed)
        rgb_out, depth_out = rgb, depth
        if self.depth_std_m > 0.0:
            eps = g.standard_normal(depth.shape, dtype=np.float32)
            depth_out = depth + np.float32(self.depth_std_m) * depth * depth * eps
            np.clip(depth_out, near, far, out=depth_out)  # NaN stays NaN
        if self.depth_quantisation_m > 0.0:
            q = np.float32(self.depth_quantisation_m)
            depth_out = np.round(depth_out / q) * q
        if self.pixel_std > 0.0:
            # rint(rgb + pixel_std * eps) clipped to 0..255, computed in place in the draw's buffer
            noisy = g.standard_normal(rgb.shape, dtype=np.float32)
            np.multiply(np.float32(self.pixel_std), noisy, out=noisy)
            np.add(rgb.astype(np.float32), noisy, out=noisy)
            np.rint(noisy, out=noisy)
            np.clip(noisy, 0, 255, out=noisy)
            rgb_out = noisy.astype(np.uint8)
        return rgb_out, depth_out


class DepthSensor(abc.ABC):
    """What turns a rendered view into a measured depth image (base of :mod:`recoglib.sim.sensors`).

    An abstract base: a subclass that does not define :meth:`measure` cannot be constructed.

    A :class:`StereoCamera` with ``depth_sensor`` set calls :meth:`measure` once per capture and
    puts its result in the left image's ``depth`` (the renderer's exact depth stays reachable as
    ``CameraImage.ideal_depth``). ``needs_right``: the sensor matches the right image (the pair's
    right image is rendered even for ``capture(..., right=False)``). ``ideal``: the sensor returns
    the exact depth buffer unchanged (the capture then equals one without a sensor).
    """

    needs_right: bool = False
    ideal: bool = False

    @abc.abstractmethod
    def measure(self, left, right, baseline: float, seed, render_depth) -> np.ndarray:
        """The measured (H, W) float32 depth (m, NaN where missing) of the left image ``left``.

        ``right`` is the right image (or None when ``needs_right`` is False), ``baseline`` the
        pair's baseline (m), ``seed`` a generator or seed for the sensor's noise and
        ``render_depth(T_world_cam)`` renders the exact depth image of another camera pose with
        the left camera's intrinsics and clipping planes (a projector's view, for instance).
        """


class ImageSensor(abc.ABC):
    """What turns a rendered colour image into a recorded one (base of :class:`recoglib.sim.sensors.ImageNoise`).

    An abstract base: a subclass that does not define :meth:`apply` cannot be constructed.
    """

    @abc.abstractmethod
    def apply(self, rgb: np.ndarray, seed) -> np.ndarray:
        """The recorded (H, W, 3) uint8 image of the rendered ``rgb``, noise drawn from ``seed``."""


@dataclass(frozen=True)
class Lighting:
    """Directional light for TinyRenderer.

    ``direction`` points from the scene towards the light, in the world frame; ``None`` makes
    it a headlight: from the camera (``-z_cam``), raised by ``headlight_elevation_deg`` towards
    the image top, so that surfaces facing the camera, e.g. light objects on a black
    background, are evenly lit. TinyRenderer shades a surface of albedo ``a`` as
    ``a (ambient + diffuse max(0, n·l)) + specular s`` per channel of ``colour``, ``s`` being a
    Phong highlight; shadows are off unless ``shadow`` is set.
    """

    direction: tuple[float, float, float] | None = None
    colour: tuple[float, float, float] = (1.0, 1.0, 1.0)
    ambient: float = 0.5
    diffuse: float = 0.45
    specular: float = 0.0
    distance: float = 2.0
    shadow: bool = False
    headlight_elevation_deg: float = 20.0

    def __post_init__(self):
        if self.direction is not None:
            d = _as_vector(self.direction, 3, "light direction")
            if np.linalg.norm(d) < 1e-12:
                raise ValueError(f"light direction must be non-zero, got {self.direction!r}")
            object.__setattr__(self, "direction", tuple(float(v) for v in d))
        c = _as_vector(self.colour, 3, "light colour")
        if np.any(c < 0.0):
            raise ValueError(f"light colour must be non-negative, got {self.colour!r}")
        object.__setattr__(self, "colour", tuple(float(v) for v in c))
        for name in ("ambient", "diffuse", "specular"):
            value = float(getattr(self, name))
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"light {name} coefficient must be a finite number >= 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        if not np.isfinite(float(self.distance)) or float(self.distance) <= 0.0:
            raise ValueError(f"light distance must be positive, got {self.distance!r}")
        if not np.isfinite(float(self.headlight_elevation_deg)):
            raise ValueError(f"headlight_elevation_deg must be finite, got {self.headlight_elevation_deg!r}")

    def world_direction(self, T_world_cam: np.ndarray) -> np.ndarray:
        """The unit light direction in the world for a camera at ``T_world_cam``."""
        if self.direction is not None:
            d = np.asarray(self.direction)
        else:
            a = np.radians(self.headlight_elevation_deg)
            # towards the camera (-z) tilted towards the image top (-y), in the camera frame
            d = T_world_cam[:3, :3] @ np.array([0.0, -np.sin(a), -np.cos(a)])
        return d / np.linalg.norm(d)

    def fixed_for(self, T_world_cam: np.ndarray) -> Lighting:
        """The light with its direction resolved for ``T_world_cam`` (one light for a stereo pair)."""
        return Lighting(
            tuple(self.world_direction(T_world_cam)),
            self.colour,
            self.ambient,
            self.diffuse,
            self.specular,
            self.distance,
            self.shadow,
            self.headlight_elevation_deg,
        )

    def kwargs(self, T_world_cam: np.ndarray) -> dict:
        """Keyword arguments for ``pybullet.getCameraImage``."""
        return dict(
            lightDirection=self.world_direction(T_world_cam).tolist(),
            lightColor=list(self.colour),
            lightDistance=float(self.distance),
            shadow=int(bool(self.shadow)),
            lightAmbientCoeff=self.ambient,
            lightDiffuseCoeff=self.diffuse,
            lightSpecularCoeff=self.specular,
        )


# --------------------------------------------------------------------------------------------
# Images
# --------------------------------------------------------------------------------------------


@dataclass(eq=False)
class CameraImage:
    """One rendered view: colour, metric depth, segmentation, and the camera that took it.

    ``depth`` is z along the optical axis in metres (float32), NaN where no surface was hit (or,
    for a modelled :class:`DepthSensor`, where the sensor measured nothing); ``segmentation`` is
    the PyBullet body id per pixel and ``link_index`` the link (-1 for a body's base), both -1 on
    the background. ``ideal_depth`` is the renderer's exact depth when ``depth`` is a modelled
    sensor's measurement (for ablations), None otherwise; :attr:`exact_depth` gives either.
    """

    rgb: np.ndarray
    depth: np.ndarray
    segmentation: np.ndarray
    link_index: np.ndarray
    intrinsics: CameraIntrinsics
    T_world_cam: np.ndarray
    near: float = 0.05
    far: float = 3.0
    ideal_depth: np.ndarray | None = None

    def __post_init__(self):
        if not isinstance(self.intrinsics, CameraIntrinsics):
            raise ValueError(f"intrinsics must be a CameraIntrinsics, got {type(self.intrinsics).__name__}")
        self.T_world_cam = _check_pose(self.T_world_cam)
        self.near, self.far = _check_near_far(self.near, self.far)
        H, W = self.intrinsics.shape
        for name, shape in (("rgb", (H, W, 3)), ("depth", (H, W)), ("segmentation", (H, W)), ("link_index", (H, W))):
            arr = getattr(self, name)
            if not isinstance(arr, np.ndarray) or arr.shape != shape:
                got = getattr(arr, "shape", type(arr).__name__)
                raise ValueError(f"{name} must be an array of shape {shape} for a {W}x{H} camera, got {got}")
        if self.ideal_depth is not None and (
            not isinstance(self.ideal_depth, np.ndarray) or self.ideal_depth.shape != (H, W)
        ):
            got = getattr(self.ideal_depth, "shape", type(self.ideal_depth).__name__)
            raise ValueError(f"ideal_depth must be None or an array of shape {(H, W)}, got {got}")

    @property
    def exact_depth(self) -> np.ndarray:
        """The renderer's exact depth: ``ideal_depth`` when a sensor measured ``depth``, else ``depth``."""
        return self.depth if self.ideal_depth is None else self.ideal_depth

    def with_depth(self, depth: np.ndarray) -> CameraImage:
        """The same image with ``depth`` measured by a sensor, the exact depth kept as ``ideal_depth``."""
        return CameraImage(
            self.rgb,
            depth,
            self.segmentation,
            self.link_index,
            self.intrinsics,
            self.T_world_cam,
            self.near,
            self.far,
            self.exact_depth,
        )

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)`` of the images, from ``intrinsics``."""
        return self.intrinsics.shape

    @property
    def valid(self) -> np.ndarray:
        """Boolean (H, W): pixels with a measured depth."""
        return np.isfinite(self.depth)

    def _select(self, mask) -> np.ndarray:
        if mask is None:
            return self.valid
        m = np.asarray(mask)
        if m.shape != self.shape or m.dtype != bool:
            raise ValueError(
                f"mask must be a boolean array of shape {self.shape}, got {m.dtype} array of shape {m.shape}"
            )
        return m & self.valid

    def pixels(self, mask=None) -> np.ndarray:
        """(N, 2) pixel coordinates ``(u, v)`` of the valid pixels in ``mask``, in row-major order,
        the same order as :meth:`points_camera`."""
        v, u = np.nonzero(self._select(mask))
        return np.column_stack((u, v)).astype(np.float64)

    def points_camera(self, mask=None) -> np.ndarray:
        """(N, 3) back-projected points in the camera frame, for the valid pixels in ``mask``.

        Inverse pinhole model: ``X = z (u - cx) / fx``, ``Y = z (v - cy) / fy``, ``Z = z``;
        pixels in row-major order, those without depth left out.
        """
        sel = self._select(mask)
        gx, gy = _normalised_grid(self.intrinsics)
        pts = np.empty((int(np.count_nonzero(sel)), 3))
        z = pts[:, 2]
        z[:] = self.depth[sel]
        np.multiply(gx[sel], z, out=pts[:, 0])
        np.multiply(gy[sel], z, out=pts[:, 1])
        return pts

    def points_world(self, mask=None) -> np.ndarray:
        """(N, 3) back-projected points in the world frame: ``R X + t`` with ``T_world_cam = [R t]``.

        The camera-frame cloud is transformed in place, in blocks of rows, so that a full-image
        cloud costs one output array and no second one of the same size.
        """
        pts = self.points_camera(mask)
        RT = np.ascontiguousarray(self.T_world_cam[:3, :3].T)
        t = self.T_world_cam[:3, 3]
        block = np.empty((min(len(pts), _TRANSFORM_BLOCK_ROWS), 3))
        for start in range(0, len(pts), _TRANSFORM_BLOCK_ROWS):
            rows = pts[start : start + _TRANSFORM_BLOCK_ROWS]
            tmp = block[: len(rows)]
            tmp[:] = rows
            np.matmul(tmp, RT, out=rows)
            rows += t
        return pts

    def colours(self, mask=None) -> np.ndarray:
        """(N, 3) uint8 colours of the points of :meth:`points_camera` (same order)."""
        return self.rgb[self._select(mask)]

    def mask_of(self, body_id: int, link_index: int | None = None) -> np.ndarray:
        """Boolean (H, W) mask of the pixels showing ``body_id`` (and only ``link_index`` if given)."""
        if isinstance(body_id, bool) or not isinstance(body_id, (int, np.integer)):
            raise ValueError(f"body_id must be an integer PyBullet body id, got {body_id!r}")
        m = self.segmentation == int(body_id)
        if link_index is not None:
            if isinstance(link_index, bool) or not isinstance(link_index, (int, np.integer)):
                raise ValueError(f"link_index must be an integer (-1 for the base), got {link_index!r}")
            m &= self.link_index == int(link_index)
        return m

    def body_ids(self) -> np.ndarray:
        """The body ids present in the image (background excluded), sorted."""
        ids = np.unique(self.segmentation)
        return ids[ids >= 0]

    def pixel_to_ray(self, pixels, frame: str = "camera") -> np.ndarray:
        """Unit viewing directions through ``pixels`` ((N, 2) or (2,) ``(u, v)``).

        In the camera frame the direction is ``normalise((u - cx)/fx, (v - cy)/fy, 1)``; with
        ``frame="world"`` it is rotated into the world. Every ray starts at the camera centre,
        ``T_world_cam[:3, 3]``.
        """
        if frame not in ("camera", "world"):
            raise ValueError(f"frame must be 'camera' or 'world', got {frame!r}")
        uv, single = _rows(pixels, 2, "pixels")
        K = self.intrinsics
        d = np.column_stack(((uv[:, 0] - K.cx) / K.fx, (uv[:, 1] - K.cy) / K.fy, np.ones(len(uv))))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        if frame == "world":
            d = d @ self.T_world_cam[:3, :3].T
        return d[0] if single else d

    def project(self, points_world) -> tuple[np.ndarray, np.ndarray]:
        """Pixels and depths of world points: ``(uv (N, 2), z (N,))``.

        ``X = R^T (P - t)``, ``u = fx X/Z + cx``, ``v = fy Y/Z + cy``, ``z = Z``. Points behind or
        on the camera plane (``z <= 0``) are not imaged: their ``uv`` is NaN, and ``z`` shows why.
        Pixels outside the image are returned as computed; compare with the image size to clip.
        """
        P, single = _rows(points_world, 3, "points_world")
        R, t = self.T_world_cam[:3, :3], self.T_world_cam[:3, 3]
        Xc = (P - t) @ R
        z = Xc[:, 2]
        K = self.intrinsics
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.column_stack((K.fx * Xc[:, 0] / z + K.cx, K.fy * Xc[:, 1] / z + K.cy))
        uv[z <= 0.0] = np.nan
        return (uv[0], z[0]) if single else (uv, z)

    def projection_matrix(self) -> np.ndarray:
        """3 x 4 ``P = K [R^T | -R^T t]`` mapping homogeneous world points to pixels."""
        return self.intrinsics.K @ _invert_pose(self.T_world_cam)[:3, :]

    def to_open3d(self, mask=None, frame: str = "world"):
        """An ``open3d.geometry.PointCloud`` of the valid pixels in ``mask``, coloured from ``rgb``."""
        import open3d as o3d

        if frame not in ("camera", "world"):
            raise ValueError(f"frame must be 'camera' or 'world', got {frame!r}")
        pts = self.points_world(mask) if frame == "world" else self.points_camera(mask)
        pcd = o3d.geometry.PointCloud()
        pcd.points = o3d.utility.Vector3dVector(pts)
        pcd.colors = o3d.utility.Vector3dVector(self.colours(mask).astype(np.float64) / 255.0)
        return pcd


def _decode_segmentation(seg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split PyBullet's ``objectUid + ((linkIndex + 1) << 24)`` into body ids and link indices.

    Only -1 is the background: link indices of 127 and more set the sign bit of the int32
    value, so the fields are read from its unsigned 32-bit view.
    """
    seg = np.ascontiguousarray(seg, dtype=np.int32)
    background = seg == -1
    packed = seg.view(np.uint32)
    body = (packed & np.uint32(_SEG_OBJECT_MASK)).astype(np.int32)
    link = (packed >> np.uint32(24)).astype(np.int32)
    link -= 1
    body[background] = -1
    link[background] = -1
    return body, link


def _check_client(client_id) -> int:
    if isinstance(client_id, bool) or not isinstance(client_id, (int, np.integer)) or client_id < 0:
        raise ValueError(f"client_id must be a PyBullet physics client id (int >= 0), got {client_id!r}")
    if not p.isConnected(physicsClientId=int(client_id)):
        raise ValueError(f"PyBullet client {client_id} is not connected")
    return int(client_id)


def _check_background(background_rgb):
    if background_rgb is None:
        return None
    c = _as_vector(background_rgb, 3, "background_rgb")
    if np.any(c < 0) or np.any(c > 255):
        raise ValueError(f"background_rgb must be three values in 0..255, got {background_rgb!r}")
    return np.rint(c).astype(np.uint8)


def _tiny_render(client_id: int, intrinsics: CameraIntrinsics, T: np.ndarray, near: float, far: float, flags, extra):
    """PyBullet's ``getCameraImage`` with TinyRenderer for the OpenCV camera ``intrinsics`` at pose ``T``."""
    view = np.diag([1.0, -1.0, -1.0, 1.0]) @ _invert_pose(T)
    proj = opengl_projection(intrinsics, near, far)
    return p.getCameraImage(
        intrinsics.width,
        intrinsics.height,
        viewMatrix=view.T.ravel().tolist(),
        projectionMatrix=proj.T.ravel().tolist(),
        renderer=p.ER_TINY_RENDERER,
        flags=flags,
        physicsClientId=client_id,
        **extra,
    )


def _render_checked(
    client_id: int,
    intrinsics: CameraIntrinsics,
    T: np.ndarray,
    near: float,
    far: float,
    noise: SensorNoise | None,
    g,
    lighting: Lighting | None,
    background,
) -> CameraImage:
    extra = {} if lighting is None else lighting.kwargs(T)
    _, _, rgba, buf, seg = _tiny_render(
        client_id, intrinsics, T, near, far, p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX, extra
    )
    H, W = intrinsics.shape
    rgba = np.asarray(rgba, dtype=np.uint8).reshape(H, W, 4)
    depth = linearise_depth(np.asarray(buf, dtype=np.float32).reshape(H, W), near, far)
    body, link = _decode_segmentation(np.asarray(seg).reshape(H, W))
    rgb = np.ascontiguousarray(rgba[..., :3])
    if background is not None:
        rgb[body < 0] = background
    if noise is not None and not noise.is_zero:
        rgb, depth = noise.apply(rgb, depth, near, far, g)
    return CameraImage(rgb, depth, body, link, intrinsics, T, near, far)


def _render_depth_only(
    client_id: int, intrinsics: CameraIntrinsics, T: np.ndarray, near: float, far: float
) -> np.ndarray:
    """The exact metric depth image of camera pose ``T`` (no colour kept, no segmentation buffer)."""
    buf = _tiny_render(client_id, intrinsics, T, near, far, p.ER_NO_SEGMENTATION_MASK, {})[3]
    return linearise_depth(np.asarray(buf, dtype=np.float32).reshape(intrinsics.shape), near, far)


def render(
    client_id: int,
    intrinsics: CameraIntrinsics,
    T_world_cam,
    near: float = 0.05,
    far: float = 3.0,
    noise: SensorNoise | None = None,
    seed=0,
    lighting: Lighting | None = None,
    background_rgb: Sequence[int] | None = None,
) -> CameraImage:
    """Render one view of PyBullet client ``client_id`` with TinyRenderer.

    ``T_world_cam`` is the OpenCV camera pose; view and projection matrices are built as in the
    module docstring so that pixel ``(u, v)`` is sampled at its centre. ``noise`` (drawn from
    ``seed``) perturbs colour and depth; ``lighting=None`` keeps PyBullet's default light;
    ``background_rgb`` repaints the pixels where nothing was hit (TinyRenderer clears to white),
    e.g. ``(0, 0, 0)`` for the black background of the thesis experiments (Fig. 8.5).
    """
    cid = _check_client(client_id)
    if not isinstance(intrinsics, CameraIntrinsics):
        raise ValueError(f"intrinsics must be a CameraIntrinsics, got {type(intrinsics).__name__}")
    T = _check_pose(T_world_cam)
    n, f = _check_near_far(near, far)
    if noise is not None and not isinstance(noise, SensorNoise):
        raise ValueError(f"noise must be a SensorNoise or None, got {type(noise).__name__}")
    if lighting is not None and not isinstance(lighting, Lighting):
        raise ValueError(f"lighting must be a Lighting or None, got {type(lighting).__name__}")
    g = rng(seed)
    return _render_checked(cid, intrinsics, T, n, f, noise, g, lighting, _check_background(background_rgb))


# --------------------------------------------------------------------------------------------
# Stereo
# --------------------------------------------------------------------------------------------


def _baseline_transform(baseline: float) -> np.ndarray:
    T = np.eye(4)
    T[0, 3] = baseline
    return T


@dataclass(eq=False)
class StereoCapture:
    """A stereo pair: the left image, the right image (or None) and the baseline in metres.

    The right camera is the left one moved by ``+baseline`` along the left camera's x axis, with
    the same orientation and intrinsics, i.e. an ideal rectified pair: a point at depth ``z``
    has disparity ``u_left - u_right = fx baseline / z`` on the same row.
    """

    left: CameraImage
    right: CameraImage | None
    baseline: float

    @property
    def T_left_right(self) -> np.ndarray:
        """Pose of the right camera in the left camera frame (``p_left = T_left_right @ p_right``)."""
        return _baseline_transform(self.baseline)

    @property
    def P_left(self) -> np.ndarray:
        """3 x 4 projection matrix of the left camera, world frame (for ``cv2.triangulatePoints``)."""
        return self.left.projection_matrix()

    @property
    def P_right(self) -> np.ndarray:
        """3 x 4 projection matrix of the right camera, world frame."""
        if self.right is not None:
            return self.right.projection_matrix()
        T_world_right = self.left.T_world_cam @ self.T_left_right
        return self.left.intrinsics.K @ _invert_pose(T_world_right)[:3, :]

    def points_world(self, mask=None) -> np.ndarray:
        """(N, 3) world points from the left depth image (see :meth:`CameraImage.points_world`)."""
        return self.left.points_world(mask)

    def triangulate(self, uv_left, uv_right) -> np.ndarray:
        """(N, 3) world points from matched pixels with ``cv2.triangulatePoints`` (linear DLT)."""
        a = np.atleast_2d(np.asarray(uv_left, dtype=np.float64))
        b = np.atleast_2d(np.asarray(uv_right, dtype=np.float64))
        if a.ndim != 2 or a.shape[1] != 2 or a.shape != b.shape:
            raise ValueError(
                f"uv_left and uv_right must both have shape (N, 2), got {np.shape(uv_left)} and {np.shape(uv_right)}"
            )
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise ValueError("pixel correspondences must be finite")
        X = cv2.triangulatePoints(self.P_left, self.P_right, a.T, b.T)
        return (X[:3] / X[3]).T


@dataclass(frozen=True)
class StereoCamera:
    """The eye-in-hand stereo head: two identical cameras ``baseline`` metres apart.

    ``capture(client, T_world_left)`` renders the left camera at ``T_world_left`` and the right
    one at ``T_world_left @ T_left_right`` (``+baseline`` along the left x axis). Defaults model
    the Videre STH-MDCS of the thesis rig (section 8.4.1): :data:`VIDERE_STH_MDCS` and 9 cm.

    ``depth_sensor`` (a :mod:`recoglib.sim.sensors` model: ``IdealDepth``, ``StereoMatching``,
    ``StructuredLight``) measures the left image's depth; None (the default) or ``IdealDepth()``
    keeps the renderer's exact depth. ``image_noise`` (``recoglib.sim.sensors.ImageNoise``) records
    both colour images through a camera's noise model; None keeps them as rendered. Both leave a
    view cache's key unchanged while they are None.
    """

    intrinsics: CameraIntrinsics | None = None
    baseline: float = VIDERE_BASELINE_M
    near: float = 0.05
    far: float = 3.0
    noise: SensorNoise | None = None
    lighting: Lighting | None = None
    background_rgb: tuple[int, int, int] | None = field(default=None)
    depth_sensor: DepthSensor | None = field(default=None, metadata={"cache_key": "omit_if_default"})
    image_noise: ImageSensor | None = field(default=None, metadata={"cache_key": "omit_if_default"})

    def __post_init__(self):
        if self.intrinsics is None:
            object.__setattr__(self, "intrinsics", VIDERE_STH_MDCS)
        elif not isinstance(self.intrinsics, CameraIntrinsics):
            raise ValueError(f"intrinsics must be a CameraIntrinsics or None, got {type(self.intrinsics).__name__}")
        b = float(self.baseline)
        if not np.isfinite(b) or b <= 0.0:
            raise ValueError(f"baseline must be positive and finite, got {self.baseline!r}")
        object.__setattr__(self, "baseline", b)
        n, f = _check_near_far(self.near, self.far)
        object.__setattr__(self, "near", n)
        object.__setattr__(self, "far", f)
        if self.noise is not None and not isinstance(self.noise, SensorNoise):
            raise ValueError(f"noise must be a SensorNoise or None, got {type(self.noise).__name__}")
        if self.lighting is not None and not isinstance(self.lighting, Lighting):
            raise ValueError(f"lighting must be a Lighting or None, got {type(self.lighting).__name__}")
        bg = _check_background(self.background_rgb)
        object.__setattr__(self, "background_rgb", None if bg is None else tuple(int(v) for v in bg))
        if self.depth_sensor is not None:
            if not isinstance(self.depth_sensor, DepthSensor):
                raise ValueError(
                    "depth_sensor must be a recoglib.sim.sensors depth sensor (IdealDepth, StereoMatching, "
                    f"StructuredLight) or None, got {type(self.depth_sensor).__name__}"
                )
            if not self.depth_sensor.ideal and self.noise is not None and self.noise.depth_std_m > 0.0:
                raise ValueError(
                    "noise.depth_std_m must be 0 with a modelled depth_sensor: the sensor models the depth "
                    f"error itself (got depth_std_m={self.noise.depth_std_m} and {type(self.depth_sensor).__name__})"
                )
            check = getattr(self.depth_sensor, "check_camera", None)
            if check is not None:
                check(self.intrinsics, self.baseline)
        if self.image_noise is not None:
            if not isinstance(self.image_noise, ImageSensor):
                raise ValueError(
                    "image_noise must be a recoglib.sim.sensors.ImageNoise or None, "
                    f"got {type(self.image_noise).__name__}"
                )
            if self.noise is not None and self.noise.pixel_std > 0.0:
                raise ValueError(
                    "noise.pixel_std must be 0 with image_noise: choose one model of the pixel noise "
                    f"(got pixel_std={self.noise.pixel_std})"
                )

    @property
    def T_left_right(self) -> np.ndarray:
        """Pose of the right camera in the left camera frame: a translation of ``+baseline`` along x."""
        return _baseline_transform(self.baseline)

    def right_pose(self, T_world_left) -> np.ndarray:
        """``T_world_right = T_world_left @ T_left_right``."""
        return _check_pose(T_world_left, "T_world_left") @ self.T_left_right

    def capture(self, client_id: int, T_world_left, seed=0, right: bool = True) -> StereoCapture:
        """Render the left (and, if ``right``, the right) image from the left camera pose.

        Noise for both images is drawn from one generator made from ``seed``, left first. A
        headlight is aimed from the left camera and shared by both images (one light source).

        With ``image_noise`` the recorded colour of both images is drawn next (left first), and
        with a modelled ``depth_sensor`` the left image's ``depth`` is the sensor's measurement,
        drawn last from the same generator; the exact depth is kept as ``left.ideal_depth``. A
        sensor that matches the pair renders the right image even when ``right`` is False (it is
        then not returned).
        """
        cid = _check_client(client_id)
        T_left = _check_pose(T_world_left, "T_world_left")
        g = rng(seed)
        light = None if self.lighting is None else self.lighting.fixed_for(T_left)
        bg = None if self.background_rgb is None else np.asarray(self.background_rgb, dtype=np.uint8)
        left = _render_checked(cid, self.intrinsics, T_left, self.near, self.far, self.noise, g, light, bg)
        sensor = self.depth_sensor if self.depth_sensor is not None and not self.depth_sensor.ideal else None
        right_img = None
        if right or (sensor is not None and sensor.needs_right):
            right_img = _render_checked(
                cid, self.intrinsics, T_left @ self.T_left_right, self.near, self.far, self.noise, g, light, bg
            )
        if self.image_noise is not None:
            left.rgb = self.image_noise.apply(left.rgb, g)
            if right_img is not None:
                right_img.rgb = self.image_noise.apply(right_img.rgb, g)
        if sensor is not None:

            def render_depth(T):
                return _render_depth_only(cid, self.intrinsics, _check_pose(T), self.near, self.far)

            left = left.with_depth(sensor.measure(left, right_img, self.baseline, g, render_depth))
        return StereoCapture(left, right_img if right else None, self.baseline)
