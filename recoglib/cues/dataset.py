"""The chapter's 2D-3D database (Madry et al. 2012, section IV-A): an RGB image and a point cloud
of each object from 16 views 22.5 deg apart, the object segmented by the shared table-top
pipeline (:mod:`recoglib.cues.segmentation` on :func:`recoglib.tabletop.segment_tabletop`), and
the four descriptors of every view, cached on disk.

**Views through the arm.** Every object stands at its own place on the rig's table, drawn once
per object (seeded by its name) anywhere in the region ``region_x x region_y`` -- so some stand
near the table's edges -- and turns by ``22.5 k`` deg about its vertical axis for view
``k = 0..15`` (a turntable, as the paper's objects were turned in front of the head). The PA10
puts its eye-in-hand camera (the rig's stereo head, left image and depth, ``image_width x
image_height`` pixels) on the robot's side of the object, ``elevation_deg`` above the table, at a
distance that makes the object span about the same share of the image, and looks at the object's
centre (:meth:`recoglib.sim.Rig.look_at` through :class:`recoglib.views.ViewSource`). **Rule for a
view the arm cannot reach** (out of reach, hand on the table, or the arm settling more than 3 mm /
0.5 deg off): :class:`~recoglib.views.ViewSource`'s own rule -- the same viewpoint from a free
camera, recorded per view (``quality["arm"]`` is False). It happens to small objects standing
near the robot, whose short camera distance would bring the wrist too close to the shoulder.

**Sensing.** Depth carries the noise of a stereo matcher (``disparity_std_px``; the depth error
grows with the square of the distance), colour a Gaussian pixel noise; each view is lit by its
own light (:func:`random_lighting`: direction, tint and strength drawn from the object and the
view), the same kind of light as the natural scenes'. For an ablation ``depth_sensor`` replaces
that depth by a modelled sensor's (:mod:`recoglib.sim.sensors`: ``IdealDepth`` the renderer's
exact depth, ``StereoMatching`` semi-global matching of the rendered pair, ``StructuredLight``);
``disparity_std_px`` is then not used, since the sensor models the depth error itself. Its
default, None, is the capture above, whose cache keys do not name the field.

**Cache.** The rendered views (colour, depth, camera pose, the simulator's segmentation) are kept
by :class:`~recoglib.views.ViewSource` under ``cache_dir("cues_rgbd")``, keyed by their content
(object spec, mesh and texture hashes, camera, light, place, pose, seed). The descriptors of an
object are kept in one compressed ``.npz`` under ``cache_dir("cues_views")`` whose name hashes
the 16 views' content keys, the segmentation and descriptor parameters and
:data:`DESCRIPTOR_VERSION` (bumped when the segmentation or descriptor algorithms change); it
holds every view's local descriptors (SIFT and opponentSIFT as uint8, HoG and FPFH as float16),
the segmentation's quality against the simulator's mask (for reporting), and a failure code per
view and descriptor. A missing file is rebuilt identically, whatever was rendered
before it: the arm's joints of a turntable pose are solved with the object unturned
(:class:`~recoglib.views.ViewSource`'s ``keep_arm_solutions``).
"""

from __future__ import annotations

import itertools
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from recoglib import rng
from recoglib.cache import cached, save_npz
from recoglib.cues.catalogue import CueObject
from recoglib.cues.descriptors import (
    DescriptorError,
    DescriptorParams,
    LocalDescriptors,
    dense_sift,
    fpfh,
    hog,
    opponent_sift,
)
from recoglib.cues.segmentation import SegmentationParams, segment_view, segmentation_quality, true_segment
from recoglib.paths import cache_dir, safe_name
from recoglib.sim import CameraIntrinsics, SensorNoise, StereoCamera
from recoglib.sim.camera import DepthSensor, Lighting
from recoglib.sim.scene import SKY, TABLE, WOOD_TABLE, TableSpec
from recoglib.sim.sensors import StereoMatching
from recoglib.validation import ArgumentTypeError
from recoglib.views import ARM_SOLUTION_VERSION, Viewpoint, ViewSource, content_digest

__all__ = [
    "VIEW_CACHE",
    "database_views",
    "DESCRIPTORS",
    "ObjectViews",
    "ViewParams",
    "DESCRIPTOR_VERSION",
    "descriptor_key",
    "object_place",
    "SENSED_VIEWS",
    "STEREO_HEAD",
    "camera_noise",
    "check_depth_sensor",
    "object_views",
    "random_lighting",
    "render_cue_views",
    "view_keys",
    "view_segmentation",
    "view_yaw_deg",
]

#: The four descriptors, in the paper's order.
DESCRIPTORS = ("SIFT", "opponentSIFT", "HoG", "FPFH")
_DTYPES = {
    "SIFT": np.uint8,
    "opponentSIFT": np.uint8,
    "HoG": np.float16,
    "FPFH": np.float16,
}
#: Version of the segmentation and descriptor algorithms, part of the descriptor cache's key:
#: bumped when their code changes what they compute (their parameters are keyed by value).
DESCRIPTOR_VERSION = "cues-descriptors-2"


@dataclass(frozen=True)
class ViewParams:
    """How the database views are taken.

    - ``n_views``: views per object, ``360 / n_views`` deg apart (the paper: 16, 22.5 deg).
    - ``image_width``, ``image_height``, ``hfov_deg``: the camera image (pixels) and horizontal field of view (deg).
    - ``elevation_deg``: camera elevation over the table (deg).
    - ``fill``: share of the image's half height the object's bounding sphere spans (sets the distance).
    - ``min_distance``, ``max_distance``: camera distance limits (m).
    - ``region_x``, ``region_y``: where on the table objects may stand (m, world; the table spans
      x 0.35-1.05, y -0.45-0.45), one place per object (:func:`object_place`).
    - ``disparity_std_px``: disparity noise of the depth (pixels; 0.5, a block-matching stereo head's).
    - ``pixel_std``: colour noise (grey levels).
    - ``lighting``: light every view by its own :func:`random_lighting` (False: the camera's headlight).
    - ``segmentation``, ``descriptors``: parameters of the segmentation and of the descriptors.
    - ``depth_sensor``: a :mod:`recoglib.sim.sensors` depth sensor that measures each view's depth
      in place of the Gaussian of ``disparity_std_px`` (``IdealDepth()``: the exact depth; colour
      noise stays ``pixel_std``), or None (the default) for that Gaussian. Part of the views'
      cache keys only when set.
    - ``table``: the rig's table (:class:`~recoglib.sim.scene.TableSpec`; the default ``TABLE``
      has a flat-coloured top, :data:`~recoglib.sim.scene.WOOD_TABLE` a wood veneer, which a
      stereo head needs to see the table). Part of the views' cache keys only when its top is
      textured.
    - ``true_mask``: describe each view within the simulator's mask of the object (its pixels
      with a measured depth for FPFH) instead of the table-top segmentation's, for ablations
      only: what a descriptor gives on a sensor's depth when the segmentation is not the limit.
      Part of the descriptor cache key only when set.

    Raises ``ArgumentTypeError`` for a ``depth_sensor`` that is neither None nor a depth sensor.
    """

    n_views: int = 16
    image_width: int = 320
    image_height: int = 240
    hfov_deg: float = 50.0
    elevation_deg: float = 35.0
    fill: float = 0.75
    min_distance: float = 0.30
    max_distance: float = 0.80
    region_x: tuple[float, float] = (0.40, 1.02)
    region_y: tuple[float, float] = (-0.42, 0.42)
    disparity_std_px: float = 0.5
    pixel_std: float = 2.0
    lighting: bool = True
    segmentation: SegmentationParams = field(default_factory=SegmentationParams)
    descriptors: DescriptorParams = field(default_factory=DescriptorParams)
    depth_sensor: DepthSensor | None = None
    table: TableSpec = TABLE
    true_mask: bool = False

    def __post_init__(self):
        if not isinstance(self.table, TableSpec):
            raise ArgumentTypeError(f"table must be a recoglib.sim.scene.TableSpec, got {type(self.table).__name__}")
        if not isinstance(self.true_mask, bool):
            raise ArgumentTypeError(f"true_mask must be a bool, got {self.true_mask!r}")
        check_depth_sensor(self.depth_sensor)


def check_depth_sensor(sensor) -> None:
    """Refuse a ``depth_sensor`` that is neither None nor a :mod:`recoglib.sim.sensors` depth
    sensor (``ArgumentTypeError`` naming it): the check of :class:`ViewParams` and of the natural
    scenes' :class:`~recoglib.cues.CueSceneParams`."""
    if sensor is not None and not isinstance(sensor, DepthSensor):
        raise ArgumentTypeError(
            "depth_sensor must be a recoglib.sim.sensors depth sensor (IdealDepth, StereoMatching, "
            f"StructuredLight) or None, got {type(sensor).__name__}"
        )


def camera_noise(params: ViewParams, intrinsics: CameraIntrinsics, depth_sensor=None) -> SensorNoise:
    """The camera noise of views taken with ``params`` at ``intrinsics``: ``params.pixel_std`` grey
    levels of colour noise, and, when no ``depth_sensor`` measures the depth, the Gaussian depth of
    ``params.disparity_std_px`` (:meth:`~recoglib.sim.SensorNoise.from_disparity_std`); a sensor
    models the depth error itself. The database's views and the natural scenes' overview share it."""
    if depth_sensor is None:
        return SensorNoise.from_disparity_std(params.disparity_std_px, intrinsics, pixel_std=params.pixel_std)
    return SensorNoise(pixel_std=params.pixel_std)


#: The stereo head of chapter 8's sensed world: OpenCV's semi-global matcher on the rig's pair
#: (:class:`~recoglib.sim.sensors.StereoMatching`), its nearest depth 0.2 m from the database's
#: nearest surfaces (:func:`recoglib.cues.stereo_working_range`).
STEREO_HEAD = StereoMatching(min_depth_m=0.2)

#: The database views as Madry et al.'s robot took them: depth by stereo matching
#: (:data:`STEREO_HEAD`, in place of the Gaussian of ``disparity_std_px``) on a table with a wood
#: veneer top (:data:`~recoglib.sim.scene.WOOD_TABLE`), which a stereo head needs to see the table.
SENSED_VIEWS = ViewParams(depth_sensor=STEREO_HEAD, table=WOOD_TABLE)


def view_yaw_deg(k: int, params: ViewParams = ViewParams()) -> float:
    """The object's turn (deg) in view ``k``."""
    return 360.0 * k / params.n_views


def random_lighting(seed: int):
    """A seeded light as in the paper's changing conditions: direction anywhere above the table,
    a colour tint within about 8 % per channel, ambient 0.3-0.6, diffuse 0.35-0.6
    (:class:`recoglib.sim.camera.Lighting`, without cast shadows: the table-top pipeline works on
    depth, which a shadow does not change, and TinyRenderer's shadow pass would double the
    rendering time). The database views and the natural scenes draw their lights from this one
    distribution."""
    g = rng(seed)
    direction = (float(g.uniform(-1, 1)), float(g.uniform(-1, 1)), float(g.uniform(0.5, 1.5)))
    tint = tuple(float(c) for c in np.clip(1.0 + g.normal(0, 0.08, 3), 0.8, 1.15))
    return Lighting(
        direction=direction,
        colour=tint,
        ambient=float(g.uniform(0.3, 0.6)),
        diffuse=float(g.uniform(0.35, 0.6)),
    )


_SOURCES: dict = {}


#: the cache folder of the database's rendered views (:func:`recoglib.cache_dir`)
VIEW_CACHE = "cues_rgbd"


def _view_source(params: ViewParams):
    """One :class:`~recoglib.views.ViewSource` per process and camera setting (the rig starts once)."""
    sensor = params.depth_sensor
    key = (
        params.image_width,
        params.image_height,
        params.hfov_deg,
        params.disparity_std_px,
        params.pixel_std,
        sensor,
        params.table,
    )
    if key not in _SOURCES:
        intr = CameraIntrinsics.from_hfov(params.image_width, params.image_height, params.hfov_deg)
        noise = camera_noise(params, intr, sensor)
        cam = StereoCamera(intrinsics=intr, noise=noise, background_rgb=SKY["lab"], depth_sensor=sensor)
        _SOURCES[key] = ViewSource(
            camera=cam,
            background="lab",
            table=params.table,
            cache_name=VIEW_CACHE,
            crop_level=-1,
            with_depth=True,
            with_truth=True,
            compress=False,
            keep_arm_solutions=True,
        )
    return _SOURCES[key]


def _view_seed(name: str, k: int) -> int:
    return zlib.crc32(f"{name}/{k}".encode())


def object_place(obj: CueObject, params: ViewParams = ViewParams()) -> tuple[float, float]:
    """Where ``obj`` stands on the table (m, world): drawn once per object from its name, uniform
    over ``region_x x region_y`` shrunk by the object's footprint radius plus 1 cm, so that it
    stands wholly on the table."""
    r = 0.5 * float(np.hypot(*obj.spec.extents[:2])) + 0.01
    g = rng(zlib.crc32(f"place/{obj.name}".encode()))
    (x0, x1), (y0, y1) = params.region_x, params.region_y
    return (float(g.uniform(x0 + r, x1 - r)), float(g.uniform(y0 + r, y1 - r)))


def _viewpoint(obj: CueObject, params: ViewParams):
    fov_half = np.arctan(0.5 * params.image_height / _view_source(params).camera.intrinsics.fy)
    radius = 0.5 * float(np.linalg.norm(obj.spec.extents))
    distance = float(np.clip(radius / np.tan(params.fill * fov_half), params.min_distance, params.max_distance))
    return Viewpoint(0.0, params.elevation_deg, distance)


def _view_args(obj: CueObject, k: int, params: ViewParams) -> dict:
    return {
        "spec": obj.spec,
        "vp": _viewpoint(obj, params),
        "yaw_deg": view_yaw_deg(k, params),
        "xy": object_place(obj, params),
        "lighting": random_lighting(_view_seed(obj.name, k) + 1) if params.lighting else None,
    }


def view_keys(obj: CueObject, params: ViewParams = ViewParams()) -> list[str]:
    """The content keys (:meth:`recoglib.views.ViewSource.key`) of the object's views; no rendering."""
    src = _view_source(params)
    return [src.key(**_view_args(obj, k, params)) for k in range(params.n_views)]


def database_views(obj: CueObject, params: ViewParams = ViewParams(), views=None):
    """The views of ``obj`` (:class:`recoglib.views.View`, with depth, camera pose and the
    simulator's segmentation) for the view indices ``views`` (default: all), through the cache."""
    src = _view_source(params)
    return [src.view(**_view_args(obj, k, params)) for k in (range(params.n_views) if views is None else views)]


def render_cue_views(obj: CueObject, params: ViewParams = ViewParams(), views=None):
    """The views of ``obj`` as ``(CameraImage, fixation point, object body id)`` per view index in
    ``views`` (default: all): :func:`database_views` as the rig's camera images (the fixation
    point is the object's centre, where the camera looks)."""
    out = []
    for view in database_views(obj, params, views):
        centre = _view_source(params).target(obj.spec, object_place(obj, params))
        out.append((view.camera_image(), centre, view.object_id))
    return out


def view_segmentation(obj: CueObject, k: int, params: ViewParams = ViewParams()):
    """View ``k`` of ``obj`` (from the view cache) segmented exactly as the database segments it:
    ``(view, segment, truth_mask, quality)``."""
    view = database_views(obj, params, views=[k])[0]
    seg = segment_view(view.camera_image(), params.segmentation, seed=_view_seed(obj.name, k))
    return view, seg, view.truth, segmentation_quality(seg.mask, view.truth, params.segmentation)


def descriptor_key(obj: CueObject, params: ViewParams = ViewParams()) -> str:
    """The descriptor cache key of ``obj``: a hash of its views' content keys (:func:`view_keys`), the
    rule that solves the arm's joints (:data:`recoglib.views.ARM_SOLUTION_VERSION`), the
    segmentation and descriptor parameters and :data:`DESCRIPTOR_VERSION`; no rendering."""
    key = {
        "version": DESCRIPTOR_VERSION,
        "views": view_keys(obj, params),
        "arm": ARM_SOLUTION_VERSION,
        "segmentation": params.segmentation,
        "descriptors": params.descriptors,
    }
    if params.true_mask:
        key["true_mask"] = True
    return content_digest(key)[:20]


@dataclass(frozen=True)
class ObjectViews:
    """The cached database entry of one object: per descriptor and view the local descriptors,
    per view the segmentation quality, per view and descriptor a failure code (one of
    :data:`recoglib.cues.descriptors.DESCRIPTOR_FAILURES`, ``""`` for a computed descriptor)."""

    obj: CueObject
    descriptors: dict[str, list[LocalDescriptors]]
    failures: dict[str, list[str]]
    quality: dict[str, np.ndarray]

    def view(self, descriptor: str, k: int) -> LocalDescriptors:
        """The local descriptors of kind ``descriptor`` of view ``k``."""
        return self.descriptors[descriptor][k]


def _compute(obj: CueObject, params: ViewParams) -> dict:
    data: dict[str, list] = {d: [] for d in DESCRIPTORS}
    fails: dict[str, list[str]] = {d: [] for d in DESCRIPTORS}
    qual: dict[str, list] = {
        "missing": [],
        "extra": [],
        "iou": [],
        "imperfect": [],
        "n_points": [],
    }
    fns = {"SIFT": dense_sift, "opponentSIFT": opponent_sift, "HoG": hog}
    qual["arm"] = []
    for k, view in enumerate(database_views(obj, params)):
        img = view.camera_image()
        if params.true_mask:
            seg = true_segment(img, view.truth)
        else:
            seg = segment_view(img, params.segmentation, seed=_view_seed(obj.name, k))
        q = segmentation_quality(seg.mask, view.truth, params.segmentation)
        for name, values in qual.items():
            if name == "n_points":
                values.append(len(seg.points))
            elif name == "arm":
                values.append(view.source == "arm")
            else:
                values.append(q[name])
        for name in DESCRIPTORS:
            reason, desc = "", None  # reason: a code of DESCRIPTOR_FAILURES, "" when computed
            try:
                if seg.empty:
                    reason = "empty_segmentation"
                elif name == "FPFH":
                    desc = fpfh(seg.points, img.T_world_cam[:3, 3], params.descriptors)
                else:
                    desc = fns[name](img.rgb, seg.mask, params.descriptors)
                    if len(desc) == 0:
                        reason = "no_keypoints"
            except DescriptorError as err:
                reason = err.code
            fails[name].append(reason)
            data[name].append(desc if not reason else None)
    return {"data": data, "fails": fails, "quality": qual}


def _save(path: Path, result: dict) -> None:
    arrays = {}
    for name in DESCRIPTORS:
        descs = result["data"][name]
        feats = [d.features for d in descs if d is not None]
        dim = feats[0].shape[1] if feats else 1
        counts = np.array([0 if d is None else len(d) for d in descs])
        arrays[f"{name}/features"] = (np.vstack(feats) if feats else np.zeros((0, dim))).astype(_DTYPES[name])
        arrays[f"{name}/counts"] = counts
        if name != "FPFH":
            pos = [d.positions for d in descs if d is not None]
            arrays[f"{name}/positions"] = (np.vstack(pos) if pos else np.zeros((0, 2))).astype(np.float32)
        arrays[f"{name}/failures"] = np.array(result["fails"][name])
    for q, values in result["quality"].items():
        arrays[f"quality/{q}"] = np.asarray(values)
    save_npz(path, arrays)


def _load(path: Path, obj: CueObject) -> ObjectViews:
    with np.load(path, allow_pickle=False) as z:
        descs, fails = {}, {}
        for name in DESCRIPTORS:
            feats = z[f"{name}/features"].astype(np.float32)
            counts = z[f"{name}/counts"]
            pos = z[f"{name}/positions"] if name != "FPFH" else None
            starts = np.concatenate([[0], np.cumsum(counts)])
            descs[name] = [
                LocalDescriptors(feats[a:b], None if pos is None else pos[a:b]) for a, b in itertools.pairwise(starts)
            ]
            fails[name] = [str(s) for s in z[f"{name}/failures"]]
        quality = {k.split("/", 1)[1]: z[k] for k in z.files if k.startswith("quality/")}
    return ObjectViews(obj, descs, fails, quality)


def object_views(obj: CueObject, params: ViewParams = ViewParams()) -> ObjectViews:
    """The database entry of ``obj``: from the cache, or rendered, segmented and described now."""
    path = cache_dir("cues_views") / f"{safe_name(obj.name, what='object name')}-{descriptor_key(obj, params)}.npz"
    build = lambda tmp: _save(tmp, _compute(obj, params))  # noqa: E731
    return cached(path, {"views": path.name}, build, load=lambda p: _load(p, obj))
