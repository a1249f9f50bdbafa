"""What the robot knows before it meets the capstone's table (chapter 10): the parts the three
sources built, trained once.

- the integrated 2D-3D categoriser of chapter 8 (:func:`recoglib.cues.fit_categoriser`), taught the
  task network's seven categories (:func:`recoglib.capstone.training_objects`). Its reject threshold
  is then chosen anew (:meth:`recoglib.cues.CueCategoriser.fit_threshold`) on the candidates of
  validation scenes (:func:`recoglib.capstone.validation_scenes`: the validation objects and
  objects of four categories it is never taught, seen from the capstone's two look poses): the
  threshold chosen on the database views, which show one object near the camera, rejects most
  objects of a cluttered table seen from farther away, whose confidences are lower;
- V4's curvedness classifier of chapter 2 (:class:`recoglib.v4.CurvednessClassifier`), fitted on
  the silhouettes of the categoriser's training objects of the three primitive shapes (ball:
  sphere, box: box, toilet roll: cylinder), each seen from the two look poses of the capstone's
  camera (the simulator's mask gives the silhouette, as the black background does in chapter 2);
- the task network of chapter 9 (:mod:`recoglib.tasknet`), the one that chapter selects
  (:func:`recoglib.tasknet.selected_network`: the structure of
  :data:`recoglib.tasknet.SELECTED_STRUCTURE`, hill climbing with BDeu and the links of
  :data:`recoglib.tasknet.network.GRASP_QUESTION_EDGES` kept), discretiser, structure and
  parameters learnt on the stored grasp database ``data/results/tasknet_grasps.csv``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from recoglib.capstone.scene import SceneParams, TableScene, scene_rig, training_objects, validation_scenes
from recoglib.cues import CueCategoriser, fit_categoriser
from recoglib.v4 import CurvednessClassifier, curvedness_index, outer_contour

__all__ = ["SHAPE_OF", "RobotKnowledge", "robot_knowledge", "silhouette_curvedness"]

#: The V4 shape class of the categories whose objects are a primitive shape (others have none).
SHAPE_OF = {"ball": "sphere", "citrus": "sphere", "box": "box", "toilet_paper": "cylinder", "can": "cylinder"}
_V4_TRAIN = ("ball", "box", "toilet_paper")


@dataclass(frozen=True)
class RobotKnowledge:
    """The trained parts: ``categoriser`` (chapter 8), ``v4`` (chapter 2), the task network
    ``net`` with its discretiser ``disc`` and the stored ``grasps`` (chapter 9)."""

    categoriser: CueCategoriser
    v4: CurvednessClassifier
    net: object
    disc: object
    grasps: pd.DataFrame


def silhouette_curvedness(mask) -> float:
    """V4's curvedness index (chapter 2) of the outer contour of a candidate's mask (H x W bool)."""
    return float(curvedness_index(outer_contour(np.asarray(mask, dtype=bool))))


def _v4_training(params: SceneParams) -> tuple[np.ndarray, list[str]]:
    objs = [o for o in training_objects(params)["train"] if o.category in _V4_TRAIN]
    X, y = [], []
    for o in objs:
        scene = TableScene(0, (o,), (tuple(params.look_target),), (0.4,))
        rig, bodies = scene_rig(scene, params)
        try:
            body = next(iter(bodies))
            target = (*params.look_target, rig.table_top_z + 0.5 * float(o.spec.extents[2]))
            for az, el, dist in params.look_poses[:2]:
                cap = rig.free_camera_capture(target, az, el, dist, seed=0, right=False)
                X.append(silhouette_curvedness(cap.left.mask_of(body)))
                y.append(SHAPE_OF[o.category])
        finally:
            rig.close()
    return np.array(X), y


def _scene_validation(categoriser: CueCategoriser, params: SceneParams) -> tuple[np.ndarray, np.ndarray]:
    """Histograms and categories (UNKNOWN for untaught ones) of the validation scenes' candidates
    that found their object (IoU at least 0.5), from both look poses."""
    from recoglib.evaluation import UNKNOWN
    from recoglib.tabletop import TabletopParams, score_segmentation, segment_tabletop

    X, y = [], []
    for scene in validation_scenes(params):
        rig, bodies = scene_rig(scene, params)
        try:
            for v, (az, el, dist) in enumerate(params.look_poses[:2]):
                rig.look_at((*params.look_target, rig.table_top_z), az, el, dist, seed=v)
                image = rig.capture(seed=v, right=False).left
                seg = segment_tabletop(image, TabletopParams(), seed=v)
                cam = image.T_world_cam[:3, 3]
                for r in score_segmentation(seg, image, list(bodies)):
                    if r["candidate"] < 0 or r["iou"] < 0.5:
                        continue
                    k, obj = int(r["candidate"]), bodies[int(r["body"])]
                    x, _ = categoriser.histograms(image.rgb, seg.mask(k), seg.objects[k].points, cam)
                    X.append(x[0])
                    y.append(obj.category if obj.category in params.taught else UNKNOWN)
        finally:
            rig.close()
    return np.array(X), np.array(y, dtype=object)


def robot_knowledge(params: SceneParams | None = None) -> RobotKnowledge:
    """Train (or load from the caches) everything the robot knows (module docstring)."""
    params = params or SceneParams()
    from recoglib.tasknet import cases, load_grasps, selected_network

    roles = training_objects(params)
    categoriser = fit_categoriser(roles["train"], roles["val_single"], roles["val_integration"], roles["unknown"])
    X, y = _scene_validation(categoriser, params)
    categoriser.fit_threshold(X, y)
    X, y = _v4_training(params)
    v4 = CurvednessClassifier().fit(X, y)
    grasps, _ = load_grasps()
    db = cases(grasps)
    net, disc = selected_network(db, seed=0)
    return RobotKnowledge(categoriser, v4, net, disc, grasps)
