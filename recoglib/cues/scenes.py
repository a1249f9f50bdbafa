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
from recoglib.cues.dataset import DESCRIPTORS, ViewParams, _view_source, random_lighting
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
from recoglib.sim.camera import CameraIntrinsics, SensorNoise, StereoCamera
from recoglib.sim.scene import SKY
from recoglib.tabletop import TabletopParams

__all__ = ["CueSceneParams", "categorise_scene", "fixated_scene", "natural_scenes", "render_scene", "scene_layout"]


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
      objects (the database views, taken from closer, use 8 mm).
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

    @property
    def region(self) -> TableRegion:
        """The objects' :class:`~recoglib.scenes.TableRegion`."""
        return TableRegion(self.region_x, self.region_y)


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
    depth and pixel noise and the scene's seeded light, looking at the region's centre."""
    views = ViewParams()
    intr = CameraIntrinsics.from_hfov(params.image_width, params.image_height, params.hfov_deg)
    stereo = StereoCamera(
        intrinsics=intr,
        noise=SensorNoise.from_disparity_std(views.disparity_std_px, intr, pixel_std=views.pixel_std),
        lighting=random_lighting(seed),
        background_rgb=SKY["lab"],
    )
    return SceneCamera(
        params.region.centre, 0.0, params.elevation_deg, params.distance, stereo=stereo, background="lab"
    )


def render_scene(scene: TableScene, seed: int, params: CueSceneParams = CueSceneParams()):
    """The scene's overview look under a seeded light (a :class:`~recoglib.scenes.SceneLook`, cached)."""
    return capture(scene, _scene_camera(params, seed), seed)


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
    categorised. Rows as :func:`categorise_scene`'s, plus ``source`` (``"arm"`` or ``"free camera"``)."""
    views = ViewParams() if views is None else views
    close_cam = dataclasses.replace(_view_source(views).camera, lighting=random_lighting(seed))
    fov_half = np.arctan(0.5 * views.image_height / close_cam.intrinsics.fy)
    overview_cam = _scene_camera(params, seed)
    out = []
    with scene_rig(scene, overview_cam) as (rig, bodies):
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
