"""Natural scenes (Madry et al. 2012, section IV-D-2): cluttered tables of 10-15 objects under a
changed light, segmented by the table-top pipeline and categorised by the best classifier of the
database experiments.

A scene (:func:`scene_layout`) puts 10-15 test objects of a repetition (never a training object)
upright on the table, each at a place and turn drawn per scene inside :attr:`SceneParams.region_x`
and :attr:`SceneParams.region_y` by :func:`recoglib.scenes.draw_placements`, with the clutter of
:attr:`SceneParams.clutter`: objects stand close, may touch and hide each other from the camera,
and never interpenetrate. :func:`render_scene` takes one 640 x 480 view (:func:`recoglib.scenes.capture`:
the arm's eye-in-hand camera, the free camera at the same viewpoint if the arm cannot reach it),
with the database's depth noise and a light drawn from the database's distribution
(:func:`recoglib.cues.random_lighting`), so that training views and scenes share camera and light;
the scenes of the sensed world (:data:`SENSED_SCENES`) measure depth as that world's database
does, by the stereo head's semi-global matching (:data:`recoglib.cues.dataset.STEREO_HEAD`) on the
wood table (:data:`~recoglib.sim.scene.WOOD_TABLE`), in the overview and in every fixated view;
:func:`categorise_scene` segments it (:func:`recoglib.scenes.candidates`), describes every
candidate with the four descriptors, and categorises it with the trained single cues and an
integration. Each candidate is scored in the one vocabulary of :mod:`recoglib.scenes` (the
simulator's mask, used only to score): the object it is matched to (the IoU assignment, a match
at IoU :data:`recoglib.scenes.MIN_IOU` or more; ``None`` otherwise), its ``precision`` (the share
of its pixels that are that object's: below 1 when the segmentation merged the object with a
neighbour or with table), ``recall`` (the share of the object's visible pixels it holds: below 1
when the segmentation split it or lost part of it), ``iou`` and ``objects_per_candidate``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from recoglib import rng
from recoglib.cues.catalogue import CueObject
from recoglib.cues.dataset import (
    DESCRIPTORS,
    STEREO_HEAD,
    ViewParams,
    _view_source,
    camera_noise,
    check_depth_sensor,
    random_lighting,
)
from recoglib.cues.descriptors import DescriptorError, DescriptorParams, dense_sift, fpfh, hog, opponent_sift
from recoglib.cues.segmentation import SegmentationParams
from recoglib.scenes import (
    SceneCamera,
    TableRegion,
    TableScene,
    candidates,
    capture,
    draw_placements,
    look,
    scene_rig,
    select,
)
from recoglib.sim.camera import VIDERE_BASELINE_M, CameraIntrinsics, DepthSensor, StereoCamera
from recoglib.sim.rig import viewpoint_pose
from recoglib.sim.scene import SKY, TABLE, WOOD_TABLE, TableSpec
from recoglib.sim.sensors import StereoMatching
from recoglib.tabletop import TabletopParams
from recoglib.validation import ArgumentTypeError, real

__all__ = [
    "CueSceneParams",
    "SENSED_SCENES",
    "categorise_scene",
    "fixated_scene",
    "natural_scenes",
    "overview_working_range",
    "render_scene",
    "scene_layout",
    "scene_views",
]


@dataclass(frozen=True)
class CueSceneParams:
    """How a natural scene is made.

    - ``n_objects``: fewest and most objects on the table.
    - ``region_x``, ``region_y``: where on the table the objects stand (m, world): every object's
      bounding box lies inside.
    - ``clutter``: :func:`recoglib.scenes.draw_placements`'s clutter, in [0, 1]; 0.75 keeps 1 cm between
      two objects' collision shapes (objects stand closer than the pipeline's 15 mm cluster
      tolerance, so neighbours may merge, as on a cluttered table).
    - ``image_width``, ``image_height``, ``hfov_deg``: the camera image.
    - ``elevation_deg``, ``distance``: the camera's elevation (deg) over the table and distance (m) from the
      region's centre.
    - ``tabletop``: the table-top pipeline's parameters, its defaults: at the scene's distance the depth
      noise is about 4 mm, and the pipeline's 12 mm lowest object height keeps the table out of the
      objects (the database views, taken from closer, use 8 mm). The same under stereo matching
      (:data:`SENSED_SCENES`), for a physical reason: a matcher's depth error is
      :math:`\\sigma_z = z^2 \\sigma_d / (f_x b)`, with :math:`f_x b` = 686 px x 0.09 m = 61.8 px m
      for the 640-pixel image (7.9 mm per pixel of disparity error at 0.7 m), and the stereo head's
      disparity error on the wood top, against the exact depth of the same overview, has a robust
      standard deviation (1.4826 median absolute deviations) below the 0.5 px of the Gaussian depth
      (about 0.25 px, 2 mm; tested), so 12 mm keeps more than three standard deviations of the
      table's depth out of the objects. Its gross mismatches (under 3 % of the table's measured
      pixels off by more than 4 cm; tested) are no Gaussian that a height could clear without cutting the
      objects' lower parts off; they are left to the pipeline's least cluster size.
    - ``depth_sensor``: a :mod:`recoglib.sim.sensors` depth sensor that measures the depth of the
      overview and of every fixated view in place of the database's Gaussian depth noise, or None
      (the default: that Gaussian, the v1 world's scenes). The camera carries it, so the looks'
      cache keys name it only when it is set.
    - ``table``: the rig's table (:class:`~recoglib.sim.scene.TableSpec`; the default ``TABLE``
      has a flat-coloured top, :data:`~recoglib.sim.scene.WOOD_TABLE` a wood veneer, which a
      stereo head needs to see the table), in the overview and the fixated views; part of the
      looks' cache keys only when its top is textured.

    Raises ``ArgumentTypeError`` (a ``ValueError``) naming ``depth_sensor`` or ``table`` for one
    that is not a depth sensor (or None) or not a ``TableSpec``.
    """

    n_objects: tuple[int, int] = (10, 15)
    region_x: tuple[float, float] = (0.45, 0.92)
    region_y: tuple[float, float] = (-0.3, 0.3)
    clutter: float = 0.75
    image_width: int = 640
    image_height: int = 480
    hfov_deg: float = 50.0
    elevation_deg: float = 50.0
    distance: float = 0.7
    tabletop: TabletopParams = field(default_factory=TabletopParams)
    depth_sensor: DepthSensor | None = None
    table: TableSpec = TABLE

    def __post_init__(self):
        check_depth_sensor(self.depth_sensor)
        if not isinstance(self.table, TableSpec):
            raise ArgumentTypeError(f"table must be a recoglib.sim.scene.TableSpec, got {type(self.table).__name__}")

    @property
    def region(self) -> TableRegion:
        """The objects' :class:`~recoglib.scenes.TableRegion`."""
        return TableRegion(self.region_x, self.region_y)


#: The natural scenes of chapter 8's sensed world ``v2_stereo`` (:data:`recoglib.cues.encodings.SENSED_WORLD`):
#: depth by the database's stereo head (:data:`recoglib.cues.dataset.STEREO_HEAD`, semi-global
#: matching, nearest depth 0.2 m) on the wood table, in the overview and in every fixated view.
#: Its 0.2 m covers the overview too: the nearest surface the overview camera can see, the top of
#: the tallest v2 object (0.33 m) at the region's near edge, lies 0.30 m from it along the optical
#: axis (:func:`overview_working_range`), and 0.2 m searches disparities up to 318 px, inside the
#: 640-pixel image; the fixated views are the database's camera at the database's distances.
SENSED_SCENES = CueSceneParams(depth_sensor=STEREO_HEAD, table=WOOD_TABLE)


def overview_working_range(params: CueSceneParams, max_height: float, sensor: StereoMatching | None = None) -> dict:
    """The depths (m, along the overview camera's optical axis) of the region's box up to
    ``max_height`` (m) above the table, against a stereo matcher's search (eq. :math:`d = f_x b / z`).

    Returns ``{"near_m": ..., "far_m": ..., "min_disparity_px": ..., "max_disparity_px": ...}``: the
    nearest and farthest corner of the box ``region_x x region_y x [0, max_height]`` seen from the
    overview camera (:func:`recoglib.sim.rig.viewpoint_pose`), and the disparities ``sensor``
    (default ``params.depth_sensor``) searches with the Videre head's baseline and the overview's
    focal length (None without a stereo matcher).
    """
    if not isinstance(params, CueSceneParams):
        raise ArgumentTypeError(f"params must be a CueSceneParams, got {type(params).__name__}")
    h = real("max_height", max_height, unit="m", low=0.0, high=1.0)
    sensor = params.depth_sensor if sensor is None else sensor
    T = viewpoint_pose((*params.region.centre, params.table.top_z), 0.0, params.elevation_deg, params.distance)
    corners = np.array(
        [(x, y, params.table.top_z + z) for x in params.region_x for y in params.region_y for z in (0.0, h)]
    )
    z = (corners - T[:3, 3]) @ T[:3, 2]
    out = {"near_m": float(z.min()), "far_m": float(z.max()), "min_disparity_px": None, "max_disparity_px": None}
    if isinstance(sensor, StereoMatching):
        intr = CameraIntrinsics.from_hfov(params.image_width, params.image_height, params.hfov_deg)
        lo, n = sensor.disparity_range(intr.fx, VIDERE_BASELINE_M)
        out.update(min_disparity_px=lo, max_disparity_px=lo + n)
    return out


def scene_views(params: CueSceneParams = CueSceneParams(), views: ViewParams | None = None) -> ViewParams:
    """The database view parameters of the fixated views of scenes made with ``params``: ``views``
    (default ``ViewParams()``) with the scenes' depth sensor and table. A ``views`` whose own depth
    sensor or table differs from a set one of ``params`` is refused (ValueError naming ``views``)."""
    if not isinstance(params, CueSceneParams):
        raise ArgumentTypeError(f"params must be a CueSceneParams, got {type(params).__name__}")
    if views is None:
        return dataclasses.replace(ViewParams(), depth_sensor=params.depth_sensor, table=params.table)
    if not isinstance(views, ViewParams):
        raise ArgumentTypeError(f"views must be a recoglib.cues.ViewParams or None, got {type(views).__name__}")
    if (views.depth_sensor, views.table) != (params.depth_sensor, params.table):
        raise ValueError(
            "views must take its depth with the scenes' sensor on the scenes' table: got depth_sensor "
            f"{views.depth_sensor!r} and table top {views.table.top_texture!r} against the scene's "
            f"{params.depth_sensor!r} and {params.table.top_texture!r}"
        )
    return views


def scene_layout(objects: list[CueObject], seed: int, params: CueSceneParams = CueSceneParams()):
    """``(scene, placed)``: the :class:`~recoglib.scenes.TableScene` of 10-15 of ``objects``
    (seeded: how many, which, where and how turned; module docstring) and the placed
    :class:`~recoglib.cues.CueObject` of each of its objects, in order."""
    g = rng(seed)
    n = int(g.integers(params.n_objects[0], params.n_objects[1] + 1))
    pool = [objects[int(i)] for i in g.permutation(len(objects))]
    idx, placements = draw_placements(
        [o.spec for o in pool], params.region, int(g.integers(2**31)), clutter=params.clutter, n=n
    )
    placed = tuple(pool[i] for i in idx)
    return TableScene(tuple(o.spec for o in placed), placements, seed), placed


def _scene_camera(params: CueSceneParams, seed: int) -> SceneCamera:
    """The overview camera: the rig's head at ``image_width x image_height`` with the database's
    depth and pixel noise (the depth by ``params.depth_sensor`` when it is set, the pixel noise
    staying) and the scene's seeded light, looking at the region's centre."""
    intr = CameraIntrinsics.from_hfov(params.image_width, params.image_height, params.hfov_deg)
    stereo = StereoCamera(
        intrinsics=intr,
        noise=camera_noise(ViewParams(), intr, params.depth_sensor),
        lighting=random_lighting(seed),
        background_rgb=SKY["lab"],
        depth_sensor=params.depth_sensor,
    )
    return SceneCamera(
        params.region.centre, 0.0, params.elevation_deg, params.distance, stereo=stereo, background="lab"
    )


def render_scene(scene: TableScene, seed: int, params: CueSceneParams = CueSceneParams()):
    """The scene's overview look under a seeded light (a :class:`~recoglib.scenes.SceneLook`, cached),
    on ``params.table`` with the depth of ``params.depth_sensor``."""
    return capture(scene, _scene_camera(params, seed), seed, table=params.table)


def _truth_row(c, placed) -> dict:
    """The one score vocabulary of a candidate (:class:`recoglib.scenes.Candidate`; scoring only)."""
    obj = placed[c.object] if c.matched else None
    return {
        "object": None if obj is None else obj.name,
        "category": None if obj is None else obj.category,
        "precision": float(c.precision),
        "recall": float(c.recall),
        "iou": float(c.iou),
        "objects_per_candidate": int(c.objects_per_candidate),
    }


def _categorise(rgb, mask, points, cam, models, method, descriptors: DescriptorParams) -> dict:
    """Describe one candidate with the four descriptors and categorise it with ``method``: the
    prediction, each single cue's own answer and the integrated support of every category."""
    fns = {"SIFT": dense_sift, "opponentSIFT": opponent_sift, "HoG": hog}
    cues, _ = method
    model = models["integrations"][method]
    evidence = {}
    for d in DESCRIPTORS:
        vocab = models["vocabularies"][d]
        try:
            local = fpfh(points, cam, descriptors) if d == "FPFH" else fns[d](rgb, mask, descriptors)
            h = vocab.encode(local) if len(local) else np.zeros(vocab.length)
        except DescriptorError:  # an empty mask or too few points: no words, as for a failed database view
            h = np.zeros(vocab.length)
        evidence[d] = models["classifiers"][d].predict_proba(h[None, :])
    E = np.hstack([evidence[c] for c in cues])
    row = {"predicted": str(model.predict(E)[0]), "n_points": len(points)}
    for d in DESCRIPTORS:  # what each single cue alone would answer
        clf = models["classifiers"][d]
        row[f"predicted_{d}"] = str(clf.classes_[int(np.argmax(evidence[d][0]))])
    if hasattr(model, "predict_proba"):
        row.update({f"support_{c}": float(v) for c, v in zip(model.classes_, model.predict_proba(E)[0])})
    return row


def categorise_scene(
    look,
    placed,
    models,
    method,
    segmentation: SegmentationParams | None = None,
    descriptors: DescriptorParams | None = None,
    seed: int = 0,
) -> list[dict]:
    """Segment, describe and categorise every candidate of a scene's ``look`` (a
    :class:`~recoglib.scenes.SceneLook`; ``placed``: the scene's objects, :func:`scene_layout`) with
    ``models`` (from :func:`recoglib.cues.run_repetition` with ``keep_models``) and the integration
    ``method`` (a key of ``models["integrations"]``), all from the one overview image. One dict per
    candidate: the object it is matched to (``None`` without a match), its precision, recall, IoU
    and objects per candidate, the prediction, each single cue's own answer (``predicted_<cue>``),
    and the integrated support of every category. A look without a table has no candidates."""
    segmentation = SegmentationParams() if segmentation is None else segmentation
    descriptors = DescriptorParams() if descriptors is None else descriptors
    found = candidates(look, params=segmentation.tabletop, seed=seed)
    cam = look.image.T_world_cam[:3, 3]
    out = []
    for c in found.candidates:
        row = {"candidate": c.index, **_truth_row(c, placed)}
        row.update(_categorise(look.image.rgb, c.mask, c.points, cam, models, method, descriptors))
        out.append(row)
    return out


def fixated_scene(
    scene: TableScene, placed, models, method, seed: int, params: CueSceneParams = CueSceneParams(), views=None
) -> list[dict]:
    """Categorise ``scene`` (its objects ``placed``, :func:`scene_layout`) by looking at each object
    hypothesis in turn, as the paper's attention-driven system does: the overview look
    (:func:`render_scene`'s) is segmented by the table-top pipeline; for every candidate the arm
    then puts the camera where the database's camera stood for an object of that size -- the
    database's 320 x 240 camera, on the robot's side, ``views.elevation_deg`` above the table, at
    the framing distance of the candidate's bounding box -- looking at the candidate's centre
    (:func:`recoglib.scenes.look`: the free camera where the arm cannot reach); the fixated view is
    segmented as a database view is (the selection policy ``"nearest_optical_axis"``) and
    categorised. ``views``: the database's view parameters (default :func:`scene_views`' of
    ``params``: ``ViewParams()`` with the scenes' depth sensor and table). Rows as
    :func:`categorise_scene`'s, plus ``source`` (``"arm"`` or ``"free camera"``)."""
    views = scene_views(params, views)
    close_cam = dataclasses.replace(_view_source(views).camera, lighting=random_lighting(seed))
    fov_half = np.arctan(0.5 * views.image_height / close_cam.intrinsics.fy)
    overview_cam = _scene_camera(params, seed)
    out = []
    with scene_rig(scene, overview_cam, table=params.table) as (rig, bodies):
        overview = look(rig, overview_cam, seed, bodies)
        found = candidates(overview, params=params.tabletop, seed=seed)
        for c in found.candidates:
            k = c.index
            lo, hi = c.points.min(axis=0), c.points.max(axis=0)
            radius = 0.5 * float(np.linalg.norm(hi - lo))
            distance = float(np.clip(radius / np.tan(views.fill * fov_half), views.min_distance, views.max_distance))
            centre = 0.5 * (lo + hi)
            close = SceneCamera(
                (float(centre[0]), float(centre[1])),
                0.0,
                views.elevation_deg,
                distance,
                target_height=float(centre[2]) - rig.table_top_z,
                stereo=close_cam,
                background="lab",
            )
            fixed = look(rig, close, seed * 100 + k, bodies)
            near = candidates(fixed, params=views.segmentation.tabletop, seed=seed * 100 + k)
            chosen = select(near, "nearest_optical_axis")
            row = {"candidate": k, "source": fixed.source}
            if chosen is None:
                row.update(_truth_row(c, placed))
                row.update({"predicted": "", "n_points": 0})
            else:
                row.update(_truth_row(chosen, placed))
                cam = fixed.image.T_world_cam[:3, 3]
                row.update(
                    _categorise(fixed.image.rgb, chosen.mask, chosen.points, cam, models, method, views.descriptors)
                )
            out.append(row)
    return out


def natural_scenes(
    models,
    objects: list[CueObject],
    method,
    n_scenes: int = 10,
    seed: int = 0,
    params: CueSceneParams = CueSceneParams(),
    fixate: bool = False,
) -> list[dict]:
    """The ``n_scenes`` scenes of the test objects among ``objects`` (``models["split"].test``),
    categorised with ``method`` from the overview image (:func:`categorise_scene`) or, with
    ``fixate``, by looking at every candidate in turn (:func:`fixated_scene`): one row per
    candidate, with its scene number."""
    test = set(models["split"].test)
    pool = [o for o in objects if o.name in test]
    rows = []
    for s in range(n_scenes):
        scene, placed = scene_layout(pool, seed=1000 * seed + s, params=params)
        if fixate:
            found = fixated_scene(scene, placed, models, method, seed=1000 * seed + s, params=params)
        else:
            overview = render_scene(scene, seed=1000 * seed + s, params=params)
            seg = SegmentationParams(tabletop=params.tabletop)
            found = categorise_scene(overview, placed, models, method, segmentation=seg, seed=s)
        rows.extend({"scene": s, "objects_in_scene": len(placed), **r} for r in found)
    return rows
