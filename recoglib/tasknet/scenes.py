"""Table-top scenes for grasp transfer: objects of the seven categories the database never saw,
their clouds from the rig's camera, and their size and position from the clouds.

A scene holds ``n_objects`` objects of distinct, seeded categories, each a new shape (instances
:data:`SCENE_SHAPES`, not among the database's) at a size between the database's two, standing
upright (the orientation the paper assumes known) on seeded cells of a grid on the table. The
camera renders the scene from the front (the robot's side); the table-top pipeline segments the
objects from the cloud (:func:`object_clouds`), and each object's cloud is filtered of outliers.
The scene keeps each object's image mask too, for the categoriser
(:mod:`recoglib.tasknet.categorise`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import recoglib
from recoglib.failures import MeasurementError, register_codes
from recoglib.sim import Rig
from recoglib.tasknet.models import CATEGORIES, GraspModel, grasp_model
from recoglib.tasknet.transfer import filter_cloud, minimum_bounding_sphere

__all__ = ["SCENE_FAILURES", "SCENE_SHAPES", "Scene", "SceneParams", "object_clouds", "task_scene"]

SCENE_FAILURES = register_codes(
    "tasknet_scene", {"object_not_segmented": "the table-top pipeline gave no cloud near a placed object"}
)
"""Reason codes of :func:`task_scene` (raised as :class:`recoglib.failures.MeasurementError`)."""

SCENE_SHAPES = (4, 5, 6, 7)
"""Instance numbers of the scene objects' shapes (the database uses 0-3)."""


@dataclass(frozen=True)
class SceneParams:
    """``n_objects`` per scene; ``factor``: the objects' scale; ``cells``: table positions (m)
    the objects are placed on; ``view``: the camera's azimuth, elevation (deg) and distance (m)
    toward ``target`` (table-top point, m)."""

    n_objects: int = 5
    factor: float = 1.0
    cells: tuple[tuple[float, float], ...] = (
        (0.5, -0.22),
        (0.5, 0.0),
        (0.5, 0.22),
        (0.68, -0.22),
        (0.68, 0.0),
        (0.68, 0.22),
    )
    view: tuple[float, float, float] = (0.0, 40.0, 0.95)
    target: tuple[float, float] = (0.59, 0.0)

    def __post_init__(self):
        if not 1 <= self.n_objects <= min(len(CATEGORIES), len(self.cells)):
            raise ValueError(f"n_objects must be in [1, {min(len(CATEGORIES), len(self.cells))}], got {self.n_objects}")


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


def object_clouds(capture, xy, seed: int = 0, max_offset: float = 0.08, masks: bool = False) -> list:
    """Each placed object's cloud (world, m) from the table-top pipeline
    (:func:`recoglib.tabletop.segment_tabletop` on the left image): the candidate whose centroid
    lies nearest the object's table position, within ``max_offset`` (m) of it; None where no
    candidate is that close (the object was missed or merged). With ``masks`` each found entry
    is a pair (cloud, the candidate's H x W image mask)."""
    from recoglib.tabletop import segment_tabletop

    seg = segment_tabletop(capture.left, seed=seed)
    cents = np.array([o.centroid[:2] for o in seg.objects]).reshape(-1, 2)
    out = []
    for p in np.asarray(xy, dtype=float).reshape(-1, 2):
        d = np.linalg.norm(cents - p, axis=1) if len(cents) else np.array([])
        k = int(np.argmin(d)) if d.size else -1
        if k >= 0 and d[k] <= max_offset:
            out.append((seg.objects[k].points, seg.mask(k)) if masks else seg.objects[k].points)
        else:
            out.append(None)
    return out


def task_scene(seed: int, params: SceneParams = SceneParams()) -> Scene:
    """Build, render and measure the scene of ``seed``. Raises :class:`MeasurementError`
    (``object_not_segmented``) when the table-top pipeline misses a placed object."""
    g = recoglib.rng(seed)
    cats = [CATEGORIES[i] for i in g.permutation(len(CATEGORIES))[: params.n_objects]]
    cells = [params.cells[i] for i in g.permutation(len(params.cells))[: params.n_objects]]
    shapes = g.choice(SCENE_SHAPES, params.n_objects)
    models = tuple(grasp_model(c, int(k), params.factor) for c, k in zip(cats, shapes))
    with Rig() as rig:
        for m, xy in zip(models, cells):
            # the cells are closer than two long objects: a screwdriver may stand up to 2 cm inside its
            # neighbour, which the simulation pushes out (issue 20); kept as it is for the stored results
            rig.add_object(m.spec, xy, check_penetration=False)
        rig.settle(0.3)
        az, el, dist = params.view
        cap = rig.free_camera_capture((*params.target, rig.table_top_z), az, el, dist, seed=seed, right=False)
        raw = object_clouds(cap, cells, seed=seed, masks=True)
    missed = [m.key for m, c in zip(models, raw) if c is None]
    if missed:
        raise MeasurementError(
            "object_not_segmented",
            f"scene {seed}: the table-top segmentation found no cloud for {missed}",
            missed=missed,
        )
    clouds = [filter_cloud(c) for c, _ in raw]
    spheres = tuple(minimum_bounding_sphere(c) for c in clouds)
    return Scene(
        seed=seed,
        models=models,
        xy=tuple(tuple(c) for c in cells),
        clouds=tuple(clouds),
        spheres=spheres,
        T_world_cam=cap.left.T_world_cam,
        rgb=cap.left.rgb,
        masks=tuple(mk for _, mk in raw),
    )
