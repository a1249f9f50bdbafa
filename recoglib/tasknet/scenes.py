"""Table-top scenes for grasp transfer: objects of the seven categories the database never saw,
their clouds from the rig's camera, and their size and position from the clouds.

A scene holds ``n_objects`` objects of distinct, seeded categories, each a new shape (instances
:data:`SCENE_SHAPES`, not among the database's) at a size between the database's two, standing
upright (the orientation the paper assumes known) at places and turns drawn per scene in a region
of the table (:func:`recoglib.scenes.draw_placements`, clutter :attr:`SceneParams.clutter`:
objects may stand close, never inside one another). The camera renders the scene from the front
(the robot's side; :func:`recoglib.scenes.capture`, the arm's camera or, out of its reach, the
free camera); the table-top pipeline segments the objects from the cloud
(:func:`recoglib.scenes.candidates`), each object's cloud is the candidate nearest its place
(:func:`object_clouds`, the selection policy ``"nearest_point"``) and is filtered of outliers.
The scene keeps each object's image mask too, for the categoriser
(:mod:`recoglib.tasknet.categorise`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import recoglib
from recoglib.failures import MeasurementError, register_codes
from recoglib.scenes import (
    SceneCamera,
    SceneCandidates,
    TableRegion,
    TableScene,
    candidates,
    capture,
    draw_placements,
    select,
)
from recoglib.sim.camera import StereoCamera
from recoglib.sim.scene import SKY
from recoglib.tasknet.models import TASKNET_CATEGORIES, GraspModel, grasp_model
from recoglib.tasknet.transfer import filter_cloud, minimum_bounding_sphere

__all__ = ["SCENE_FAILURES", "SCENE_SHAPES", "Scene", "TaskSceneParams", "object_clouds", "task_scene"]

SCENE_FAILURES = register_codes(
    "tasknet_scene",
    {
        "object_not_segmented": "the candidate nearest a placed object is not matched to it (none within the "
        "offset, or its IoU with the object is below recoglib.scenes.MIN_IOU: missed or merged)"
    },
)
"""Reason codes of :func:`task_scene` (raised as :class:`recoglib.failures.MeasurementError`)."""

SCENE_SHAPES = (4, 5, 6, 7)
"""Instance numbers of the scene objects' shapes (the database uses 0-3)."""


@dataclass(frozen=True)
class TaskSceneParams:
    """``n_objects`` per scene; ``factor``: the objects' scale; ``region_x``, ``region_y``: the part
    of the table (m, world) the objects stand in (their bounding boxes inside); ``clutter``:
    :func:`recoglib.scenes.draw_placements`'s, 0.5 keeps 2 cm between two objects' collision shapes
    (more than the pipeline's 15 mm cluster tolerance: close, but apart for the segmentation);
    ``view``: the camera's azimuth, elevation (deg) and distance (m) toward ``target`` (table-top
    point, m)."""

    n_objects: int = 5
    factor: float = 1.0
    region_x: tuple[float, float] = (0.4, 0.8)
    region_y: tuple[float, float] = (-0.32, 0.32)
    clutter: float = 0.5
    view: tuple[float, float, float] = (0.0, 40.0, 0.95)
    target: tuple[float, float] = (0.6, 0.0)

    def __post_init__(self):
        if not 1 <= self.n_objects <= len(TASKNET_CATEGORIES):
            raise ValueError(f"n_objects must be in [1, {len(TASKNET_CATEGORIES)}], got {self.n_objects}")

    @property
    def region(self) -> TableRegion:
        """The objects' :class:`~recoglib.scenes.TableRegion`."""
        return TableRegion(self.region_x, self.region_y)

    @property
    def camera(self) -> SceneCamera:
        """The scene camera: the rig's head, black background, at ``view`` toward ``target``."""
        return SceneCamera(self.target, *self.view, stereo=StereoCamera(background_rgb=SKY["black"]))


@dataclass(frozen=True)
class Scene:
    """A built scene: its models, where they stand, their filtered clouds (world, m), the
    clouds' minimum bounding spheres (centre, radius), the camera pose, the camera's RGB image
    and each object's segmented pixels (``masks``, H x W booleans)."""

    seed: int
    models: tuple[GraspModel, ...]
    xy: tuple[tuple[float, float], ...]
    clouds: tuple[np.ndarray, ...]
    spheres: tuple[tuple[np.ndarray, float], ...]
    T_world_cam: np.ndarray
    rgb: np.ndarray
    masks: tuple[np.ndarray, ...] = ()

    @property
    def categories(self) -> list[str]:
        """The models' categories, in the order of ``models``."""
        return [m.category for m in self.models]


def object_clouds(found: SceneCandidates, xy, max_offset: float = 0.08) -> list:
    """For each placed object (its table position in ``xy``, m, in the order of the scene's objects),
    the candidate of ``found`` (:func:`recoglib.scenes.candidates`) the robot takes for it -- the
    selection policy ``"nearest_point"``: the one whose centroid lies nearest the object's place,
    within ``max_offset`` (m) -- when that candidate is matched to the object (a
    :class:`recoglib.scenes.Candidate`), else None (the object was missed or merged)."""
    out = []
    for i, p in enumerate(np.asarray(xy, dtype=float).reshape(-1, 2)):
        c = select(found, "nearest_point", point=p, max_offset=max_offset)
        out.append(c if c is not None and c.matched and c.object == i else None)
    return out


def task_scene(seed: int, params: TaskSceneParams = TaskSceneParams()) -> Scene:
    """Build, render and measure the scene of ``seed``. Raises :class:`MeasurementError`
    (``object_not_segmented``) when the table-top pipeline misses a placed object, and ValueError
    when the region cannot hold the scene's objects at its clutter."""
    g = recoglib.rng(seed)
    cats = [TASKNET_CATEGORIES[i] for i in g.permutation(len(TASKNET_CATEGORIES))[: params.n_objects]]
    shapes = g.choice(SCENE_SHAPES, params.n_objects)
    models = tuple(grasp_model(c, int(k), params.factor) for c, k in zip(cats, shapes))
    idx, placements = draw_placements(
        [m.spec for m in models],
        params.region,
        int(g.integers(2**31)),
        clutter=params.clutter,
        attempts=200,
        largest_first=True,
        restarts=20,
    )
    if len(idx) < len(models):
        raise ValueError(
            f"scene {seed}: only {len(idx)} of {len(models)} objects fit in the region x {params.region_x}, "
            f"y {params.region_y} m at clutter {params.clutter}: widen the region or raise the clutter"
        )
    table = TableScene(tuple(m.spec for m in models), placements, seed)
    look = capture(table, params.camera, seed)
    found = candidates(look, seed=seed)
    xy = [p.xy for p in placements]
    raw = object_clouds(found, xy)
    missed = [m.key for m, c in zip(models, raw) if c is None]
    if missed:
        raise MeasurementError(
            "object_not_segmented",
            f"scene {seed}: the table-top segmentation found no candidate matched to {missed}",
            missed=missed,
        )
    clouds = [filter_cloud(c.points) for c in raw]
    spheres = tuple(minimum_bounding_sphere(c) for c in clouds)
    return Scene(
        seed=seed,
        models=models,
        xy=tuple(xy),
        clouds=tuple(clouds),
        spheres=spheres,
        T_world_cam=look.image.T_world_cam,
        rgb=look.image.rgb,
        masks=tuple(c.mask for c in raw),
    )
