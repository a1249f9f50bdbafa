"""Rendered views of objects from the eye-in-hand camera, cached on disk by content.

Every chapter that looks at objects -- V4's silhouettes, the LOC's and the open-ended learner's
recognition, the cue-integration views -- needs the same thing: an :class:`~recoglib.sim.ObjectSpec`
placed alone on the table and seen from a :class:`Viewpoint`. :class:`ViewSource` renders it
with the simulated rig and keeps it.

**Viewpoint.** Azimuth and elevation (deg) of the camera around the object's centre (azimuth 0:
the camera on the robot's side of the object; elevation 0: level with the table top, 90: from
above), the ``distance`` (m) from that centre to the camera (None: :func:`framing_distance`, the
distance at which every object spans about the same share of the image) and the ``roll_deg``
about the optical axis -- exactly what :meth:`recoglib.sim.Rig.look_at` takes.

**Arm or free camera.** For every view the object is placed afresh on the table (at ``xy``,
turned by ``yaw_deg``) and the arm put at its rest posture, so that a view depends on nothing
rendered before it. The view is first asked of the arm (:meth:`~recoglib.sim.Rig.look_at`); when
the arm cannot reach it (``ValueError``: out of reach, or the hand would touch the table) or
settles more than :attr:`ViewSource.max_position_error` / :attr:`ViewSource.max_angle_error_deg`
away from the requested camera pose, the same viewpoint is rendered from a free camera
(:meth:`~recoglib.sim.Rig.free_camera_capture`). Every :class:`View` records which (``source``).

**Cache.** Views are kept under ``cache_dir(<cache name>)`` (default ``"views"``), one
compressed ``.npz`` per view holding the part of the left image around the object (pixels
brighter than ``crop_level``; the rest is restored as the background colour 0) and, if asked
for, the depth image. The file name is a hash of everything that changes the rendered pixels
(:meth:`ViewSource.key`):

* the **scene**: the table, the backdrop, where and how the object stands (xy, yaw);
* the **object**: its spec (shape, size, colours, mass, friction ...), the SHA-256 of its
  visual mesh (vertices, faces, texture coordinates -- so an edited mesh file or generator
  re-renders) and of its texture image;
* the **camera** (intrinsics, clipping planes, noise, lighting, background) and the
  **renderer** (pybullet's TinyRenderer and pybullet's version);
* the **pose**: the viewpoint, the target point and the arm-acceptance tolerances;
* the **seed**.

**Per view** (keyword arguments of :meth:`ViewSource.view`, in the key only when given, so the
keys of the plain call do not change): ``xy``, where this object stands instead of
:attr:`ViewSource.xy`, and ``lighting``, a :class:`~recoglib.sim.camera.Lighting` replacing the
camera's for this view. With ``with_truth`` the file also keeps the camera pose and the
simulator's segmentation (the object's body id per pixel), so that a chapter can segment the view
with its own pipeline (:meth:`View.camera_image`) and score it against the truth (:attr:`View.truth`).

**The arm's joint solution**, with ``keep_arm_solutions``, is kept per requested camera pose,
object, place and seed: every view starts from the rest posture, so the inverse kinematics of one
requested pose always gives the same joints, and a turntable series (one camera pose, the object
turned) solves it once. The kept joints are those the arm settles at with the object standing
unturned (yaw 0): a view at yaw 0 is always solved afresh, and a view at any other yaw takes the
kept joints, solving the unturned pose first when they are not yet kept. So a view's pixels do
not depend on which views of its pose were rendered before, in this process or another. They are
stored in the cache beside the views (``arm/<digest>.npz``), so that every process and every
later run uses the same joints; a kept solution is used only if the robot then keeps
``collision_margin`` clear of the object as it now stands, otherwise the arm is asked afresh (and
when the unturned pose is out of the arm's reach, every view of the pose is solved afresh). A view
from kept joints puts the camera within about a micrometre of where a fresh solution would, not
bit for bit there. Without ``keep_arm_solutions`` (the default) every view is solved afresh, and a
view's pixels depend on its key alone.

Not in the key: the object's name (two objects of the same name but different shapes get
different views), and the source text of the simulator (editing a docstring does not re-render
every chapter's views; a change to rendering itself should bump :data:`VIEW_CACHE_VERSION`).

**Integrity.** Every view (and every kept arm solution) is a :mod:`recoglib.cache` entry: it is
written atomically beside the digest of its bytes and of what it was made from, the key and the
bytes of the cached files the object was rendered from (:meth:`ViewSource.sources`: its visual
OBJ, its collision OBJ, its texture PNG). A damaged view file, or one rendered from a mesh or
texture file whose bytes have changed since, is reported by a
:class:`~recoglib.cache.CacheWarning` naming it and rendered again. A missing file is rendered
again, so deleting the cache is safe; a run whose views are all cached never starts the
simulator.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import zlib
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from recoglib.cache import cached, read_entry, save_npz, write_entry
from recoglib.paths import cache_dir, safe_name
from recoglib.sim.camera import CameraImage, Lighting, SensorNoise, StereoCamera
from recoglib.sim.kinematics import ReachError
from recoglib.sim.objects import ObjectSpec, collision_obj_path, visual_obj_path
from recoglib.sim.rig import Rig, viewpoint_pose
from recoglib.sim.scene import TABLE, TableSpec
from recoglib.sim.textures import texture_path
from recoglib.validation import count

__all__ = [
    "VIEW_CACHE_VERSION",
    "ARM_SOLUTION_VERSION",
    "Viewpoint",
    "View",
    "ViewSource",
    "framing_distance",
    "content_digest",
    "object_digest",
]

#: Bumped when the way views are rendered changes in a way the key cannot see.
VIEW_CACHE_VERSION = "views-1"


@dataclass(frozen=True)
class Viewpoint:
    """Where the camera looks from: azimuth and elevation around the object (deg), distance (m)
    from the object's centre (None: :func:`framing_distance`) and roll about the optical axis
    (deg), the arguments of :meth:`recoglib.sim.Rig.look_at`."""

    azimuth_deg: float
    elevation_deg: float
    distance: float | None = None
    roll_deg: float = 0.0

    def __post_init__(self):
        for name in ("azimuth_deg", "elevation_deg", "roll_deg"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not np.isfinite(v):
                raise ValueError(f"viewpoint angles must be finite numbers, got {name}={v!r}")
            object.__setattr__(self, name, float(v))
        if not (0.0 <= self.elevation_deg <= 90.0):
            raise ValueError(f"elevation must lie in [0, 90] degrees, got {self.elevation_deg}")
        if self.distance is not None:
            d = float(self.distance)
            if not (np.isfinite(d) and 0.05 <= d <= 3.0):
                raise ValueError(f"distance must lie in [0.05, 3] m (the camera's clipping range), got {d}")
            object.__setattr__(self, "distance", d)

    def with_distance(self, distance: float) -> Viewpoint:
        """The same direction at ``distance`` metres."""
        return dataclasses.replace(self, distance=float(distance))


@dataclass(frozen=True)
class View:
    """One rendered left image: of which object (``name``), from where (``viewpoint``, its
    ``distance`` resolved), how (``source``: ``"arm"`` or ``"free camera"``), the RGB image
    (H, W, 3) uint8 and, if asked for, the depth image (m, NaN where nothing was hit).

    With ``with_truth``: ``T_world_cam`` (the left camera's pose), ``segmentation`` (the
    simulator's body id per pixel, -1 on the background), ``object_id`` (the object's body id)
    and ``camera`` (the :class:`~recoglib.sim.camera.StereoCamera` that took it)."""

    name: str
    viewpoint: Viewpoint
    distance: float
    source: str
    rgb: np.ndarray
    depth: np.ndarray | None = None
    T_world_cam: np.ndarray | None = None
    segmentation: np.ndarray | None = None
    object_id: int | None = None
    camera: Any = None

    @property
    def truth(self) -> np.ndarray:
        """The object's pixels by the simulator (H x W bool), for scoring a segmentation only."""
        if self.segmentation is None:
            raise ValueError("this view was rendered without with_truth: it holds no ground-truth segmentation")
        return self.segmentation == self.object_id

    def camera_image(self):
        """The view as a :class:`~recoglib.sim.camera.CameraImage` (colour, depth, truth segmentation,
        pose, intrinsics), what the table-top pipeline takes; the link index is unknown (-1)."""
        if self.depth is None or self.segmentation is None or self.T_world_cam is None:
            raise ValueError("camera_image needs a view rendered with with_depth and with_truth")
        cam = self.camera
        return CameraImage(
            self.rgb,
            self.depth,
            self.segmentation,
            np.full(self.segmentation.shape, -1, np.int64),
            cam.intrinsics,
            self.T_world_cam,
            cam.near,
            cam.far,
        )


def framing_distance(spec, half_angle_deg: float = 11.0, limits: tuple[float, float] = (0.30, 0.60)) -> float:
    """Camera distance (m) at which ``spec`` fills about the same share of the image:
    ``R / tan(half_angle_deg)``, ``R`` half the diagonal of its bounding box, clipped to ``limits``."""
    radius = 0.5 * float(np.linalg.norm(spec.extents))
    return float(np.clip(radius / np.tan(np.radians(half_angle_deg)), *limits))


def _plain_data(value: Any) -> Any:
    """``value`` as JSON-able plain data (dataclasses by their fields, arrays as lists).

    A field marked ``metadata={"cache_key": "omit_if_default"}`` (the camera's sensor options) is
    left out while it holds its default, so that adding such an option keeps existing keys."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {
            "__type__": type(value).__name__,
            **{
                f.name: _plain_data(getattr(value, f.name))
                for f in dataclasses.fields(value)
                if not (f.metadata.get("cache_key") == "omit_if_default" and getattr(value, f.name) == f.default)
            },
        }
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): _plain_data(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain_data(v) for v in value]
    if isinstance(value, float):
        return round(value, 12)
    return value


def content_digest(*parts: Any) -> str:
    """SHA-256 (hex, 24 characters) of ``parts`` as plain data: dataclasses, arrays, numbers, strings."""
    text = json.dumps(_plain_data(list(parts)), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def object_digest(spec, seed: int = 0, appearance: bool = True) -> str:
    """Hash of what an object looks like and how it behaves on the table: its spec without the name,
    its visual mesh's arrays and its texture image's bytes (so an edited mesh or texture counts);
    with ``appearance=False`` the texture image is left out (its spec stays in), for what only
    simulates the object, so that its texture need not be made.

    The bytes are the cached PNG's (:func:`recoglib.sim.textures.texture_path`), not its pixels, and
    a view's cache key, which holds this digest, seeds the view's sensor noise
    (:meth:`ViewSource._render`): so the PNG encoder's settings (:func:`recoglib.sim.mesh.png_bytes`)
    are part of every stored result of a textured object, and changing them moves those results
    though every pixel stays the same (``tests/test_sim_appearance.py`` pins one such digest)."""
    mesh = spec.geometry
    h = hashlib.sha256()
    recipe = spec.to_dict()
    if spec.mesh is not None and spec.mesh.generator == "file":  # the files by name and content, not by folder
        recipe["mesh"] = {**recipe["mesh"], "params": dict(spec.mesh.portable_params())}
    h.update(json.dumps(_plain_data(recipe), sort_keys=True).encode())
    for name in ("vertices", "faces", "uv"):
        arr = getattr(mesh, name, None)
        if arr is not None:
            h.update(np.ascontiguousarray(arr).tobytes())
    if spec.texture is not None and appearance:
        h.update(texture_path(spec.texture, seed).read_bytes())
    return h.hexdigest()[:24]


def _crop(rgb: np.ndarray, level: int = 20, margin: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """The part of ``rgb`` holding every pixel brighter than ``level`` (plus ``margin``), and its origin."""
    bright = _channel_max(rgb) > level
    if not bright.any():
        return rgb[:0, :0].copy(), np.array([0, 0])
    rows, cols = np.flatnonzero(bright.any(axis=1)), np.flatnonzero(bright.any(axis=0))
    r0, r1 = max(rows[0] - margin, 0), min(rows[-1] + margin + 1, rgb.shape[0])
    c0, c1 = max(cols[0] - margin, 0), min(cols[-1] + margin + 1, rgb.shape[1])
    return rgb[r0:r1, c0:c1].copy(), np.array([r0, c0])


def _channel_max(rgb: np.ndarray) -> np.ndarray:
    """``rgb[..., :3].max(axis=2)``: the brightest of the three colour channels (the same values,
    with ``np.maximum`` over the channel planes, some 25 times faster than a reduction over the
    last axis of a uint8 image)."""
    return np.maximum(np.maximum(rgb[..., 0], rgb[..., 1]), rgb[..., 2])


def _uncrop(crop: np.ndarray, origin: np.ndarray, shape) -> np.ndarray:
    out = np.zeros(tuple(int(v) for v in shape), np.uint8)
    r0, c0 = int(origin[0]), int(origin[1])
    out[r0 : r0 + crop.shape[0], c0 : c0 + crop.shape[1]] = crop
    return out


def _load_view(path) -> tuple[np.ndarray, str, dict, int | None]:
    """The image, source, stored arrays and object id of the cached view ``path``."""
    with np.load(path, allow_pickle=False) as data:
        rgb = _uncrop(data["crop"], data["origin"], data["shape"])
        source = str(data["source"])
        stored = {k: data[k] for k in ("depth", "T_world_cam", "segmentation") if k in data.files}
        object_id = int(data["object_id"]) if "object_id" in data.files else None
    return rgb, source, stored, object_id


def _load_arm(path) -> np.ndarray:
    """The kept joints (rad) from ``path``."""
    with np.load(path, allow_pickle=False) as data:
        return np.asarray(data["q"], dtype=float)


ARM_SOLUTION_VERSION = "unturned-1"
"""Names how kept arm solutions are solved (module docstring: with the object unturned); part of
their cache digest and of the file name of every view rendered with ``keep_arm_solutions``
(:meth:`ViewSource.path`), so neither joints nor views made under an earlier rule are used. Not in
the view's key, which seeds the sensor noise."""


class ViewSource:
    """Renders views of any :class:`~recoglib.sim.ObjectSpec` with the simulated rig, through the cache.

    Use as a context manager, or call :meth:`close`. ``rendered`` and ``from_cache`` count views.

    Parameters
    ----------
    seed
        Seed of the rig (object placement) and, with the view, of the pixel noise.
    camera
        The rig's :class:`~recoglib.sim.camera.StereoCamera` (default: the Videre-like head with a
        black background and Gaussian pixel noise of ``pixel_noise`` grey levels).
    pixel_noise
        Standard deviation of the default camera's pixel noise (grey levels).
    background
        The rig's backdrop (``"black"``: the thesis's dark background).
    table
        The rig's :class:`~recoglib.sim.scene.TableSpec` (default ``TABLE``, the flat-coloured
        top; :data:`~recoglib.sim.scene.WOOD_TABLE` wears a wood veneer); part of the view key.
    xy
        Where every object is placed on the table (m, world frame).
    cache_name
        The folder under :func:`recoglib.paths.cache_dir`: a :func:`recoglib.paths.safe_name`
        (letters, digits, ``.``, ``_``, ``-``; ``"../x"`` raises ``ValueError``).
    crop_level
        Grey level (an integer in [-1, 254]) at or below which a pixel counts as background in the
        cached crop; with a non-black background use ``crop_level=-1`` (keep the whole image).
    with_depth
        Also keep the depth image of every view.
    max_position_error, max_angle_error_deg
        Largest camera pose error (m, deg) accepted from the arm; beyond it the free camera is used.
    with_truth
        Also keep every view's camera pose and the simulator's segmentation (module docstring).
    keep_arm_solutions
        Keep the arm's joint solution per camera pose (module docstring); False: solve every view afresh.
    collision_margin
        Clearance (m) the robot must keep from the object for a kept joint solution to be used again.
    compress
        Store the cached views compressed (False: faster to write, larger on disk).
    """

    def __init__(
        self,
        seed: int = 0,
        *,
        camera=None,
        pixel_noise: float = 2.0,
        background: str = "black",
        table: TableSpec = TABLE,
        xy: tuple[float, float] = (0.62, 0.0),
        cache_name: str = "views",
        crop_level: int = 20,
        with_depth: bool = False,
        max_position_error: float = 0.003,
        max_angle_error_deg: float = 0.5,
        with_truth: bool = False,
        collision_margin: float = 0.005,
        compress: bool = True,
        keep_arm_solutions: bool = False,
    ):

        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative int, got {seed!r}")
        self.seed = int(seed)
        if camera is None:
            camera = StereoCamera(noise=SensorNoise(pixel_std=float(pixel_noise)), background_rgb=(0, 0, 0))
        elif not isinstance(camera, StereoCamera):
            raise ValueError(f"camera must be a StereoCamera, got {type(camera).__name__}")
        self.camera = camera
        self.background = str(background)
        if not isinstance(table, TableSpec):
            raise ValueError(f"table must be a TableSpec, got {type(table).__name__}")
        self.table = table
        self.xy = (float(xy[0]), float(xy[1]))
        self.cache_name = safe_name(cache_name, what="cache_name")
        self.crop_level = count("crop_level", crop_level, minimum=-1, maximum=254, what="grey levels")
        self.with_depth = bool(with_depth)
        self.max_position_error = float(max_position_error)
        self.max_angle_error_deg = float(max_angle_error_deg)
        self.with_truth = bool(with_truth)
        self.collision_margin = float(collision_margin)
        self.compress = bool(compress)
        self.keep_arm_solutions = bool(keep_arm_solutions)
        self._arm_solutions: dict[str, np.ndarray | None] = {}
        self._rig = None
        self._digests: dict[tuple, Any] = {}
        self.rendered = 0
        self.from_cache = 0

    # -------------------------------------------------------------- rig
    @property
    def rig(self):
        """The rig, started on first use (a fully cached run never starts it)."""
        if self._rig is None:
            self._rig = Rig(gui=False, seed=self.seed, background=self.background, table=self.table, camera=self.camera)
        return self._rig

    def close(self) -> None:
        """Disconnect the rig if one was started (a later :attr:`rig` starts a new one)."""
        if self._rig is not None:
            self._rig.close()
            self._rig = None

    def __enter__(self) -> ViewSource:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def target(self, spec, xy=None) -> np.ndarray:
        """The point the camera looks at: the centre of the object's bounding box as it stands
        (at ``xy``, default :attr:`xy`)."""
        x, y = self.xy if xy is None else (float(xy[0]), float(xy[1]))
        return np.array([x, y, self.table.top_z + 0.5 * float(spec.extents[2])])

    # -------------------------------------------------------------- cache key
    def _object_memo(self, spec, kind: str, compute):
        """``compute(spec)``, memoised per object content (an edited mesh file is another object)."""
        memo = (kind, spec, "" if spec.mesh is None else spec.mesh.content())
        if memo not in self._digests:
            self._digests[memo] = compute(spec)
        return self._digests[memo]

    def _object_digest(self, spec) -> str:
        return self._object_memo(spec, "digest", lambda s: object_digest(s, self.seed))

    def key(self, spec, vp: Viewpoint, yaw_deg: float = 0.0, *, xy=None, lighting=None) -> str:
        """The cache key of a view: a hash of scene, object content, camera, renderer, pose and seed
        (``xy`` and ``lighting`` as in :meth:`view`)."""
        distance = vp.distance if vp.distance is not None else framing_distance(spec)
        extra = {}
        if lighting is not None:
            extra["lighting"] = lighting
        if self.with_truth:
            extra["truth"] = True
        place = self.xy if xy is None else (float(xy[0]), float(xy[1]))
        return content_digest(
            {
                **extra,
                "version": VIEW_CACHE_VERSION,
                "scene": {"table": self.table, "background": self.background, "xy": place, "yaw_deg": float(yaw_deg)},
                "object": self._object_digest(spec),
                "camera": self.camera,
                "renderer": {"pybullet": _pybullet().getAPIVersion(), "engine": "tiny_renderer"},
                "pose": {
                    "viewpoint": vp.with_distance(distance),
                    "target": self.target(spec, xy),
                    "max_position_error": self.max_position_error,
                    "max_angle_error_deg": self.max_angle_error_deg,
                },
                "seed": self.seed,
                "depth": self.with_depth,
                "crop_level": self.crop_level,
            }
        )

    def path(self, key: str):
        """The cache file of the view of ``key``: ``<key>.npz``, or with ``keep_arm_solutions``
        ``<key>.<ARM_SOLUTION_VERSION>.npz`` (the rule that solves the arm sets the pixels)."""
        stem = f"{key}.{ARM_SOLUTION_VERSION}" if self.keep_arm_solutions else key
        return cache_dir(self.cache_name) / f"{stem}.npz"

    # -------------------------------------------------------------- views
    def view(self, spec, vp: Viewpoint, yaw_deg: float = 0.0, *, xy=None, lighting=None) -> View:
        """The left image of ``spec`` from ``vp``: from the cache, or rendered (arm first, else free camera).

        ``xy`` (m, world) places this object elsewhere than :attr:`xy`; ``lighting`` (a
        :class:`~recoglib.sim.camera.Lighting`) lights this view instead of the camera's light."""
        if not isinstance(vp, Viewpoint):
            raise ValueError(f"vp must be a Viewpoint, got {vp!r}")
        if not isinstance(spec, ObjectSpec):
            raise ValueError(f"spec must be an ObjectSpec, got {type(spec).__name__}")
        if lighting is not None and not isinstance(lighting, Lighting):
            raise ValueError(f"lighting must be a Lighting or None, got {type(lighting).__name__}")
        distance = vp.distance if vp.distance is not None else framing_distance(spec)
        key = self.key(spec, vp, yaw_deg, xy=xy, lighting=lighting)
        path = self.path(key)
        built = []

        def build(tmp):
            rgb, image, object_id, source = self._render(spec, vp, distance, yaw_deg, key, xy, lighting)
            crop, origin = _crop(rgb, self.crop_level)
            stored = {"T_world_cam": np.asarray(image.T_world_cam, float)}
            if self.with_depth:
                stored["depth"] = np.asarray(image.depth, np.float32)
            if self.with_truth:
                stored["segmentation"] = np.asarray(image.segmentation, np.int16)
                stored["object_id"] = np.array(object_id)
            save_npz(
                tmp,
                {"crop": crop, "origin": origin, "shape": np.array(rgb.shape), "source": np.array(source), **stored},
                compress=self.compress,
            )
            built.append(True)

        rgb, source, stored, object_id = cached(
            path, {"view": key}, build, self._object_memo(spec, "sources", self.sources), load=_load_view
        )
        if built:
            self.rendered += 1
        else:
            self.from_cache += 1
        return self._view(spec, vp, distance, source, rgb, stored, object_id)

    def sources(self, spec) -> list:
        """The cached files a view of ``spec`` is rendered from (its visual OBJ, its collision OBJ if
        it is a mesh, its texture PNG if it has one): their bytes are part of every view's cache
        entry (:func:`recoglib.cache.made_from`), so a view rendered from a damaged file is not
        served once the file is rebuilt. Each is checked (and rebuilt if damaged) when this is
        called, once per object content in :meth:`view`; their digests enter every view's entry."""
        out = [visual_obj_path(spec)]
        if spec.shape == "mesh":
            out.append(collision_obj_path(spec))
        if spec.texture is not None:
            out.append(texture_path(spec.texture, self.seed))
        return out

    def _view(self, spec, vp, distance, source, rgb, stored: dict, object_id) -> View:
        truth = self.with_truth and "segmentation" in stored
        return View(
            spec.name,
            vp,
            distance,
            source,
            rgb,
            stored.get("depth") if self.with_depth else None,
            stored.get("T_world_cam"),
            stored["segmentation"].astype(np.int64) if truth else None,
            object_id if truth else None,
            self.camera if truth else None,
        )

    def _arm_memo(self, spec, target, vp: Viewpoint, distance: float, place) -> str:
        """The digest a kept joint solution is stored under: requested camera pose, object, place, seed."""
        T_req = viewpoint_pose(target, vp.azimuth_deg, vp.elevation_deg, distance, vp.roll_deg)
        return content_digest(
            {
                "rule": ARM_SOLUTION_VERSION,
                "pose": np.round(T_req, 9),
                "object": self._object_digest(spec),
                "xy": place,
            },
            self.seed,
        )

    def _look(self, rig, target, vp: Viewpoint, distance: float):
        """The arm's fresh solution for ``vp`` (a :class:`~recoglib.sim.rig.LookPose`), or None when
        it cannot reach the pose within the tolerances."""
        try:
            pose = rig.look_at(target, vp.azimuth_deg, vp.elevation_deg, distance, roll_deg=vp.roll_deg, seed=self.seed)
        except ReachError:
            return None
        if pose.position_error > self.max_position_error or pose.angle_error_deg > self.max_angle_error_deg:
            return None
        return pose

    def _keep(self, memo: str, q) -> None:
        """Keep ``q`` (None: the unturned pose is out of reach) in this process and, if solved, in the cache."""
        self._arm_solutions[memo] = None if q is None else np.asarray(q, dtype=float)
        stored = cache_dir(self.cache_name, "arm") / f"{memo}.npz"
        if q is not None and read_entry(stored, {"arm": memo}) is None:
            kept = self._arm_solutions[memo]
            write_entry(stored, {"arm": memo}, lambda tmp: save_npz(tmp, {"q": kept}, compress=False))

    def _kept_joints(self, rig, spec, place, target, vp: Viewpoint, distance: float):
        """The kept joints of the pose (module docstring), solving the unturned object's pose first
        when neither this process nor the cache keeps them; None when that pose is out of reach.
        Leaves the rig reset (no object, arm at rest)."""
        memo = self._arm_memo(spec, target, vp, distance, place)
        if memo not in self._arm_solutions:
            stored = cache_dir(self.cache_name, "arm") / f"{memo}.npz"
            kept = read_entry(stored, {"arm": memo}, load=_load_arm)
            if kept is not None:
                self._arm_solutions[memo] = kept
            else:
                rig.add_object(spec, place, yaw_rad=0.0, seed=self.seed)
                pose = self._look(rig, target, vp, distance)
                self._keep(memo, None if pose is None else pose.q)
                rig.reset()
        return self._arm_solutions[memo]

    def _arm_view(self, rig, body: int, target, vp: Viewpoint, distance: float, kept, memo) -> bool:
        """Put the camera at ``vp`` with the arm: the ``kept`` joints when given and clear of the
        object, else inverse kinematics (kept under ``memo`` when it is given); False when the arm
        cannot reach the pose within the tolerances."""
        if kept is not None:
            rig.set_arm(kept)
            rig.step(24)  # as look_at settles
            near = _pybullet().getClosestPoints(rig.robot, body, self.collision_margin, physicsClientId=rig.client)
            if not near:
                return True
            rig.set_arm(rig.home)
        pose = self._look(rig, target, vp, distance)
        if pose is not None and memo is not None:
            self._keep(memo, pose.q)
        return pose is not None

    def _render(self, spec, vp: Viewpoint, distance: float, yaw_deg: float, key: str, xy, lighting):
        """Place ``spec`` alone, at rest posture; render from the arm, or from a free camera
        (the view's cache ``key`` seeds the sensor noise)."""
        capture_seed = zlib.crc32(key.encode())
        rig = self.rig
        rig.reset()
        place = self.xy if xy is None else (float(xy[0]), float(xy[1]))
        target = self.target(spec, xy)
        kept = memo = None
        if self.keep_arm_solutions:
            if float(yaw_deg) % 360.0 == 0.0:  # the unturned view: solved afresh, its joints kept
                memo = self._arm_memo(spec, target, vp, distance, place)
            else:
                kept = self._kept_joints(rig, spec, place, target, vp, distance)
        body = rig.add_object(spec, place, yaw_rad=np.radians(yaw_deg), seed=self.seed).body
        if lighting is not None:
            rig.camera = dataclasses.replace(self.camera, lighting=lighting)
        try:
            if self._arm_view(rig, body, target, vp, distance, kept, memo):
                image = rig.capture(seed=capture_seed, right=False).left
                source = "arm"
            else:
                image = rig.free_camera_capture(
                    target,
                    vp.azimuth_deg,
                    vp.elevation_deg,
                    distance,
                    seed=capture_seed,
                    right=False,
                    roll_deg=vp.roll_deg,
                ).left
                source = "free camera"
        finally:
            rig.camera = self.camera
        rgb = np.ascontiguousarray(image.rgb, dtype=np.uint8)
        return rgb, image, body, source

    def views(self, spec, viewpoints: Iterable[Viewpoint], yaw_deg: float = 0.0, **kwargs) -> list[View]:
        """:meth:`view` for each viewpoint (keyword arguments as in :meth:`view`)."""
        return [self.view(spec, vp, yaw_deg, **kwargs) for vp in viewpoints]


def _pybullet():
    """pybullet, imported after :mod:`recoglib.sim` (imported above), which silences its banner."""
    import pybullet

    return pybullet
