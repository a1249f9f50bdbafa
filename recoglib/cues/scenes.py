"""Natural scenes (Madry et al. 2012, section IV-D-2): cluttered tables of 10-15 objects under a
changed light, segmented by the table-top pipeline and categorised by the best classifier of the
database experiments.

A scene (:func:`scene_layout`) puts 10-15 test objects of a repetition (never a training object)
upright on the table at random places and turns, at least ``gap`` apart at their footprints, so
that they stand close and hide each other from the camera; :func:`render_scene` takes one
640 x 480 view with the arm's eye-in-hand camera (:meth:`recoglib.sim.Rig.look_at`; the free
camera at the same viewpoint if the arm cannot reach it), with the database's depth noise and a
light drawn from the database's distribution (:func:`recoglib.cues.random_lighting`), so that
training views and scenes share camera and light; :func:`categorise_scene` segments it with
:func:`recoglib.tabletop.segment_tabletop`, describes every candidate with the four descriptors,
and categorises it with the trained single cues and an integration. Each candidate is matched to
the object whose pixels make most of it (the simulator's mask, used only to score); its
``purity`` is that object's share of the candidate's pixels (below 1 when the segmentation
merged the object with a neighbour or with table) and its ``coverage`` the share of the object's
visible pixels it holds (below 1 when the segmentation split it or lost part of it).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from recoglib import rng
from recoglib.cues.catalogue import CueObject
from recoglib.cues.descriptors import DescriptorError, DescriptorParams, dense_sift, fpfh, hog, opponent_sift
from recoglib.cues.segmentation import SegmentationParams
from recoglib.sim.kinematics import ReachError
from recoglib.tabletop import TabletopParams

__all__ = ["SceneParams", "categorise_scene", "fixated_scene", "natural_scenes", "render_scene", "scene_layout"]


@dataclass(frozen=True)
class SceneParams:
    """How a natural scene is made.

    - ``n_objects``: fewest and most objects on the table.
    - ``region_x``, ``region_y``: where on the table the objects stand (m, world).
    - ``gap``: least gap (m) between two objects' footprint circles.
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
    gap: float = 0.02
    image_width: int = 640
    image_height: int = 480
    hfov_deg: float = 50.0
    elevation_deg: float = 50.0
    distance: float = 0.7
    tabletop: TabletopParams = field(default_factory=TabletopParams)


def scene_layout(objects: list[CueObject], seed: int, params: SceneParams = SceneParams()):
    """``[(object, (x, y), yaw_rad), ...]``: 10-15 of ``objects`` placed without overlap (seeded).

    The footprint circles are centred on the objects' frames, not on their footprints, so an
    off-centre object (a tube, a root vegetable) may stand a centimetre inside its neighbour (5 of
    30 seeds drawn from the whole catalogue); the scenes are placed with ``check_penetration=False``
    and kept so for the stored results (issue 20)."""
    g = rng(seed)
    n = int(g.integers(params.n_objects[0], params.n_objects[1] + 1))
    order = g.permutation(len(objects))
    placed = []
    for i in order:
        if len(placed) == n:
            break
        o = objects[int(i)]
        r = 0.5 * float(np.hypot(*o.spec.extents[:2]))
        for _ in range(60):
            xy = np.array([g.uniform(*params.region_x), g.uniform(*params.region_y)])
            if all(np.linalg.norm(xy - q) >= r + rq + params.gap for _, q, _, rq in placed):
                placed.append((o, xy, float(g.uniform(0, 2 * np.pi)), r))
                break
    return [(o, tuple(float(v) for v in xy), yaw) for o, xy, yaw, _ in placed]


def _scene_camera(params: SceneParams, seed: int):
    """The overview camera: the rig's head at ``image_width x image_height`` with the database's
    depth and pixel noise and the scene's seeded light."""
    from recoglib.cues.dataset import ViewParams, random_lighting
    from recoglib.sim import CameraIntrinsics, SensorNoise, StereoCamera
    from recoglib.sim.scene import SKY

    views = ViewParams()
    intr = CameraIntrinsics.from_hfov(params.image_width, params.image_height, params.hfov_deg)
    return StereoCamera(
        intrinsics=intr,
        noise=SensorNoise.from_disparity_std(views.disparity_std_px, intr, pixel_std=views.pixel_std),
        lighting=random_lighting(seed),
        background_rgb=SKY["lab"],
    )


def _capture(rig, params: SceneParams, seed: int):
    """The overview image, from the arm (the free camera at the same viewpoint if out of reach)."""
    centre = (0.5 * sum(params.region_x), 0.5 * sum(params.region_y), rig.table_top_z)
    try:
        rig.look_at(centre, 0.0, params.elevation_deg, params.distance, seed=seed)
        return rig.capture(seed=seed, right=False).left
    except ReachError:
        return rig.free_camera_capture(centre, 0.0, params.elevation_deg, params.distance, seed=seed, right=False).left


def render_scene(layout, seed: int, params: SceneParams = SceneParams()):
    """Render the scene's overview image under a seeded light: ``(CameraImage, {body id: object})``."""
    from recoglib.sim import Rig

    with Rig(camera=_scene_camera(params, seed), background="lab") as rig:
        bodies = {rig.add_object(o.spec, xy, yaw=yaw, check_penetration=False).body: o for o, xy, yaw in layout}
        image = _capture(rig, params, seed)
    return image, bodies


def _truth_row(image, mask, bodies) -> dict:
    """What a candidate mask is made of, by the simulator's segmentation (scoring only)."""
    ids, counts = np.unique(image.segmentation[mask], return_counts=True)
    best = int(ids[np.argmax(counts)])
    obj = bodies.get(best)
    return {
        "object": None if obj is None else obj.name,
        "category": None if obj is None else obj.category,
        "coverage": float(counts.max() / max(1, np.count_nonzero(image.segmentation == best))),
        "purity": float(counts.max() / counts.sum()),
        "objects_in_candidate": int(
            sum(1 for i, c in zip(ids, counts) if int(i) in bodies and c >= 0.1 * counts.sum())
        ),
    }


def _categorise(rgb, mask, points, cam, models, method, descriptors: DescriptorParams) -> dict:
    """Describe one candidate with the four descriptors and categorise it with ``method``: the
    prediction, each single cue's own answer and the integrated support of every category."""
    from recoglib.cues.dataset import DESCRIPTORS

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
    image,
    bodies,
    models,
    method,
    segmentation: SegmentationParams | None = None,
    descriptors: DescriptorParams | None = None,
    seed: int = 0,
) -> list[dict]:
    """Segment, describe and categorise every candidate of a rendered scene with ``models`` (from
    :func:`recoglib.cues.run_repetition` with ``keep_models``) and the integration ``method``
    (a key of ``models["integrations"]``), all from the one overview image. One dict per
    candidate: the object it is mostly made of (``None`` if it is mostly not an object), its
    coverage and purity, the prediction, each single cue's own answer (``predicted_<cue>``), and
    the integrated support of every category."""
    from recoglib.tabletop import segment_tabletop

    segmentation = SegmentationParams() if segmentation is None else segmentation
    descriptors = DescriptorParams() if descriptors is None else descriptors
    seg = segment_tabletop(image, segmentation.tabletop, seed=seed)
    cam = image.T_world_cam[:3, 3]
    out = []
    for k, cand in enumerate(seg.objects):
        mask = seg.mask(k)
        row = {"candidate": k, **_truth_row(image, mask, bodies)}
        row.update(_categorise(image.rgb, mask, cand.points, cam, models, method, descriptors))
        out.append(row)
    return out


def fixated_scene(layout, models, method, seed: int, params: SceneParams = SceneParams(), views=None) -> list[dict]:
    """Categorise the scene ``layout`` by looking at each object hypothesis in turn, as the paper's
    attention-driven system does: the overview image (:func:`render_scene`'s) is segmented by the
    table-top pipeline; for every candidate the arm then puts the camera where the database's
    camera stood for an object of that size -- the database's 320 x 240 camera, on the robot's
    side, ``views.elevation_deg`` above the table, at the framing distance of the candidate's
    bounding box -- looking at the candidate's centre; the fixated view is segmented as a database
    view is (:func:`recoglib.cues.segment_view`, the candidate nearest the optical axis) and
    categorised. Rows as :func:`categorise_scene`'s, plus ``source`` (``"arm"`` or ``"free
    camera"``, the rule of :mod:`recoglib.views` for a view the arm cannot reach)."""
    from recoglib.cues.dataset import ViewParams, _view_source, random_lighting
    from recoglib.cues.segmentation import segment_view
    from recoglib.sim import Rig
    from recoglib.tabletop import segment_tabletop

    views = ViewParams() if views is None else views
    light = random_lighting(seed)
    close_cam = dataclasses.replace(_view_source(views).camera, lighting=light)
    fov_half = np.arctan(0.5 * views.image_height / close_cam.intrinsics.fy)
    out = []
    with Rig(camera=_scene_camera(params, seed), background="lab") as rig:
        bodies = {rig.add_object(o.spec, xy, yaw=yaw, check_penetration=False).body: o for o, xy, yaw in layout}
        overview = _capture(rig, params, seed)
        seg = segment_tabletop(overview, params.tabletop, seed=seed)
        rig.camera = close_cam
        for k, cand in enumerate(seg.objects):
            lo, hi = cand.points.min(axis=0), cand.points.max(axis=0)
            radius = 0.5 * float(np.linalg.norm(hi - lo))
            distance = float(np.clip(radius / np.tan(views.fill * fov_half), views.min_distance, views.max_distance))
            centre = 0.5 * (lo + hi)
            source = "arm"
            try:
                rig.set_arm(rig.home)
                rig.look_at(centre, 0.0, views.elevation_deg, distance, seed=seed)
                image = rig.capture(seed=seed * 100 + k, right=False).left
            except ReachError:
                source = "free camera"
                image = rig.free_camera_capture(
                    centre, 0.0, views.elevation_deg, distance, seed=seed * 100 + k, right=False
                ).left
            s2 = segment_view(image, views.segmentation, seed=seed * 100 + k)
            row = {"candidate": k, "source": source}
            if s2.empty:
                row.update(_truth_row(overview, seg.mask(k), bodies))
                row.update({"predicted": "", "n_points": 0})
            else:
                row.update(_truth_row(image, s2.mask, bodies))
                cam = image.T_world_cam[:3, 3]
                row.update(_categorise(image.rgb, s2.mask, s2.points, cam, models, method, views.descriptors))
            out.append(row)
    return out


def natural_scenes(
    models,
    objects: list[CueObject],
    method,
    n_scenes: int = 10,
    seed: int = 0,
    params: SceneParams = SceneParams(),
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
        layout = scene_layout(pool, seed=1000 * seed + s, params=params)
        if fixate:
            found = fixated_scene(layout, models, method, seed=1000 * seed + s, params=params)
        else:
            image, bodies = render_scene(layout, seed=1000 * seed + s, params=params)
            seg = SegmentationParams(tabletop=params.tabletop)
            found = categorise_scene(image, bodies, models, method, segmentation=seg, seed=s)
        rows.extend({"scene": s, "objects_in_scene": len(layout), **r} for r in found)
    return rows
