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

from dataclasses import dataclass, field

import numpy as np

from recoglib import rng
from recoglib.tabletop import TabletopParams

from .catalogue import CueObject
from .descriptors import DescriptorParams, dense_sift, fpfh, hog, opponent_sift
from .segmentation import SegmentationParams

__all__ = ["SceneParams", "categorise_scene", "natural_scenes", "render_scene", "scene_layout"]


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
    """``[(object, (x, y), yaw_rad), ...]``: 10-15 of ``objects`` placed without overlap (seeded)."""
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


def render_scene(layout, seed: int, params: SceneParams = SceneParams()):
    """Render the scene under a seeded light: ``(CameraImage, {body id: object})``."""
    from recoglib.sim import CameraIntrinsics, Rig, SensorNoise, StereoCamera
    from recoglib.sim.scene import SKY

    from .dataset import ViewParams, random_lighting

    views = ViewParams()
    intr = CameraIntrinsics.from_hfov(params.image_width, params.image_height, params.hfov_deg)
    cam = StereoCamera(
        intrinsics=intr,
        noise=SensorNoise.from_disparity_std(views.disparity_std_px, intr, pixel_std=views.pixel_std),
        lighting=random_lighting(seed),
        background_rgb=SKY["lab"],
    )
    with Rig(camera=cam, background="lab") as rig:
        bodies = {rig.add_object(o.spec, xy, yaw=yaw).body: o for o, xy, yaw in layout}
        centre = (0.5 * sum(params.region_x), 0.5 * sum(params.region_y), rig.table_top_z)
        try:
            rig.look_at(centre, 0.0, params.elevation_deg, params.distance, seed=seed)
            cap = rig.capture(seed=seed, right=False)
        except ValueError:  # out of reach: the same viewpoint from the free camera
            cap = rig.free_camera_capture(centre, 0.0, params.elevation_deg, params.distance, seed=seed, right=False)
    return cap.left, bodies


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
    (a key of ``models["integrations"]``). One dict per candidate: the object it is mostly made of
    (``None`` if it is mostly not an object), its share of that object's visible pixels, the
    prediction, and the integrated support of every category."""
    from recoglib.tabletop import segment_tabletop

    from .dataset import DESCRIPTORS

    segmentation = SegmentationParams() if segmentation is None else segmentation
    descriptors = DescriptorParams() if descriptors is None else descriptors

    seg = segment_tabletop(image, segmentation.tabletop, seed=seed)
    fns = {"SIFT": dense_sift, "opponentSIFT": opponent_sift, "HoG": hog}
    cam = image.T_world_cam[:3, 3]
    cues, how = method
    model = models["integrations"][method]
    out = []
    for k, cand in enumerate(seg.objects):
        mask = seg.mask(k)
        ids, counts = np.unique(image.segmentation[mask], return_counts=True)
        best = int(ids[np.argmax(counts)])
        obj = bodies.get(best)
        evidence = {}
        for d in DESCRIPTORS:
            try:
                local = fpfh(cand.points, cam, descriptors) if d == "FPFH" else fns[d](image.rgb, mask, descriptors)
                vocab = models["vocabularies"][d]
                h = vocab.encode(local) if len(local) else np.zeros(vocab.length)
            except ValueError:
                h = np.zeros(models["vocabularies"][d].length)
            evidence[d] = models["classifiers"][d].predict_proba(h[None, :])
        E = np.hstack([evidence[c] for c in cues])
        support = model.predict_proba(E)[0] if hasattr(model, "predict_proba") else None
        row = {
            "candidate": k,
            "object": None if obj is None else obj.name,
            "category": None if obj is None else obj.category,
            "coverage": float(counts.max() / max(1, np.count_nonzero(image.segmentation == best))),
            "purity": float(counts.max() / counts.sum()),
            "objects_in_candidate": int(
                sum(1 for i, c in zip(ids, counts) if int(i) in bodies and c >= 0.1 * counts.sum())
            ),
            "predicted": str(model.predict(E)[0]),
            "n_points": int(cand.n_points),
        }
        if support is not None:
            row.update({f"support_{c}": float(v) for c, v in zip(model.classes_, support)})
        out.append(row)
    return out


def natural_scenes(
    models, objects: list[CueObject], method, n_scenes: int = 10, seed: int = 0, params: SceneParams = SceneParams()
) -> list[dict]:
    """The ``n_scenes`` scenes of the test objects among ``objects`` (``models["split"].test``),
    categorised with ``method``: one row per candidate, with its scene number."""
    test = set(models["split"].test)
    pool = [o for o in objects if o.name in test]
    rows = []
    for s in range(n_scenes):
        layout = scene_layout(pool, seed=1000 * seed + s, params=params)
        image, bodies = render_scene(layout, seed=1000 * seed + s, params=params)
        seg = SegmentationParams(tabletop=params.tabletop)
        for r in categorise_scene(image, bodies, models, method, segmentation=seg, seed=s):
            rows.append({"scene": s, "objects_in_scene": len(layout), **r})
    return rows
