"""The capstone's cluttered table (chapter 10): seeded scenes of catalogue objects, the robot's
training split, and the rig that holds a scene.

**Objects.** Every object comes from the cue catalogue (:func:`recoglib.cues.load_cue_catalogue`,
ten instances per category). The categoriser is taught the seven categories of the task network
(:data:`SceneParams.taught`, those of :mod:`recoglib.tasknet`) on instances 0-3, validates its
single cues on instance 4 and its integration on instance 5, and chooses its reject threshold with
instance 0 of four categories it is never taught and that never stand on the scene's table
(:data:`SceneParams.reject_validation`). A scene uses instances 6-9 only: no scene object was
ever seen in training.

**A scene** (:func:`make_scene`) holds ``n_taught`` objects of distinct taught categories, one of
them always a container to pour with (mug or bottle), and one or two objects of the categories
the robot was never taught (:data:`SceneParams.untaught`, can and citrus fruit, look-alikes of
mug and ball). They stand upright on seeded cells of a grid within the arm's reach, shifted by a
seeded jitter and turned by a seeded yaw. :func:`scene_rig` builds the rig (the lab background,
the stereo head at ``image_size``) with the scene's objects on the table.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from recoglib import rng
from recoglib.cues import CueObject, load_cue_catalogue
from recoglib.tasknet import CATEGORIES as TASK_CATEGORIES

__all__ = ["SceneParams", "TableScene", "make_scene", "scene_rig", "training_objects", "validation_scenes"]


@dataclass(frozen=True)
class SceneParams:
    """The capstone's scenes and the robot's training split.

    - ``taught``: the categories the categoriser is taught (the task network's seven).
    - ``untaught``: categories never taught that appear on the table.
    - ``reject_validation``: categories never taught, never on the table, whose instance 0 chooses
      the reject threshold.
    - ``train_instances``, ``val_single_instance``, ``val_integration_instance``: the instances of each
      taught category the categoriser learns from and validates on.
    - ``scene_instances``: the instances scene objects are drawn from.
    - ``n_taught``: objects of taught categories per scene; ``n_untaught``: fewest and most
      objects of untaught categories.
    - ``containers``: the categories one of which every scene holds (something to pour with).
    - ``cells``: table positions (m, world x and y) the objects stand on; ``jitter``: the largest seeded shift
      (m) from a cell.
    - ``image_size``: the camera image (pixels, width and height); ``hfov_deg``: its horizontal field of view.
    - ``look_target``: the point on the table (m, x and y) the arm camera looks at.
    - ``look_poses``: the arm camera's two viewpoints (azimuth, elevation in deg, distance in m): the
      first look and the next view.
    """

    taught: tuple[str, ...] = TASK_CATEGORIES
    untaught: tuple[str, ...] = ("can", "citrus")
    reject_validation: tuple[str, ...] = ("tube", "animal", "mobile", "tissue")
    train_instances: tuple[int, ...] = (0, 1, 2, 3)
    val_single_instance: int = 4
    val_integration_instance: int = 5
    scene_instances: tuple[int, ...] = (6, 7, 8, 9)
    n_taught: int = 4
    n_untaught: tuple[int, int] = (1, 2)
    containers: tuple[str, ...] = ("mug", "bottle")
    cells: tuple[tuple[float, float], ...] = (
        (0.45, -0.25),
        (0.45, 0.0),
        (0.45, 0.25),
        (0.7, -0.25),
        (0.7, 0.0),
        (0.7, 0.25),
    )
    jitter: float = 0.02
    image_size: tuple[int, int] = (640, 480)
    hfov_deg: float = 50.0
    look_target: tuple[float, float] = (0.575, 0.0)
    look_poses: tuple[tuple[float, float, float], ...] = ((0.0, 55.0, 0.75), (25.0, 45.0, 0.8))

    def __post_init__(self):
        n_max = self.n_taught + self.n_untaught[1]
        if not (1 <= self.n_untaught[0] <= self.n_untaught[1]) or n_max > len(self.cells):
            raise ValueError(
                f"a scene of {self.n_taught} taught and {self.n_untaught} untaught objects needs that many cells, "
                f"got {len(self.cells)}"
            )
        if set(self.untaught) & set(self.taught) or set(self.reject_validation) & (
            set(self.taught) | set(self.untaught)
        ):
            raise ValueError("taught, untaught and reject-validation categories must be disjoint")
        if not set(self.containers) <= set(self.taught):
            raise ValueError(f"containers must be taught categories, got {self.containers}")
        if len(self.look_poses) < 2:
            raise ValueError(f"need two look poses (the first look and the next view), got {len(self.look_poses)}")


@dataclass(frozen=True)
class TableScene:
    """One seeded scene: its objects, where they stand (m, world x and y) and their turn (rad)."""

    seed: int
    objects: tuple[CueObject, ...]
    xy: tuple[tuple[float, float], ...]
    yaw: tuple[float, ...]

    @property
    def categories(self) -> tuple[str, ...]:
        """The objects' categories, in the order of ``objects``."""
        return tuple(o.category for o in self.objects)


@functools.lru_cache(maxsize=1)
def _catalogue() -> dict[str, dict[int, CueObject]]:
    out: dict[str, dict[int, CueObject]] = {}
    for o in load_cue_catalogue():
        out.setdefault(o.category, {})[o.instance] = o
    return out


def training_objects(params: SceneParams = SceneParams()) -> dict[str, list[CueObject]]:
    """The categoriser's objects by role: ``train``, ``val_single``, ``val_integration`` and ``unknown``
    (module docstring)."""
    cat = _catalogue()
    return {
        "train": [cat[c][i] for c in params.taught for i in params.train_instances],
        "val_single": [cat[c][params.val_single_instance] for c in params.taught],
        "val_integration": [cat[c][params.val_integration_instance] for c in params.taught],
        "unknown": [cat[c][0] for c in params.reject_validation],
    }


def make_scene(seed: int, params: SceneParams = SceneParams()) -> TableScene:
    """The seeded scene ``seed`` (module docstring)."""
    g = rng(seed)
    cat = _catalogue()
    container = params.containers[int(g.integers(len(params.containers)))]
    others = [c for c in params.taught if c != container]
    taught = [container] + [others[int(i)] for i in g.choice(len(others), params.n_taught - 1, replace=False)]
    n_unknown = int(g.integers(params.n_untaught[0], params.n_untaught[1] + 1))
    untaught = [params.untaught[int(i)] for i in g.choice(len(params.untaught), n_unknown, replace=False)]
    cats = taught + untaught
    objects = [cat[c][int(params.scene_instances[int(g.integers(len(params.scene_instances)))])] for c in cats]
    cells = g.permutation(len(params.cells))[: len(objects)]
    xy = [
        tuple(float(v) for v in np.asarray(params.cells[int(k)]) + g.uniform(-params.jitter, params.jitter, 2))
        for k in cells
    ]
    yaw = [float(g.uniform(0.0, 2.0 * np.pi)) for _ in objects]
    return TableScene(int(seed), tuple(objects), tuple(xy), tuple(yaw))


def scene_rig(scene: TableScene, params: SceneParams = SceneParams()):
    """The rig with ``scene``'s objects on the table: ``(rig, {body id: CueObject})``. The caller closes the rig."""
    from recoglib.sim import CameraIntrinsics, Rig, SensorNoise, StereoCamera
    from recoglib.sim.scene import SKY  # not exported by recoglib.sim

    intr = CameraIntrinsics.from_hfov(params.image_size[0], params.image_size[1], params.hfov_deg)
    cam = StereoCamera(
        intrinsics=intr,
        noise=SensorNoise.from_disparity_std(0.25, intr, pixel_std=2.0),
        background_rgb=SKY["lab"],
    )
    rig = Rig(camera=cam, background="lab", seed=scene.seed)
    bodies = {}
    for o, xy, yaw in zip(scene.objects, scene.xy, scene.yaw):
        bodies[rig.add_object(o.spec, xy, yaw=yaw).body] = o
    rig.settle(0.3)
    return rig, bodies


def validation_scenes(params: SceneParams = SceneParams(), seed: int = 0) -> list[TableScene]:
    """Scenes of the categoriser's validation objects (both validation instances of every taught
    category) and of the reject-validation objects (instances 0 and 1 of the categories never
    taught and never on the capstone's tables), as many per table as there are cells: the views on
    which the reject threshold is chosen as the categoriser will be used, in a cluttered scene."""
    g = rng(seed)
    cat = _catalogue()
    objs = [cat[c][i] for c in params.taught for i in (params.val_single_instance, params.val_integration_instance)]
    objs += [cat[c][i] for c in params.reject_validation for i in (0, 1)]
    order = [objs[int(i)] for i in g.permutation(len(objs))]
    n = len(params.cells)
    scenes = []
    for k in range(0, len(order), n):
        group = tuple(order[k : k + n])
        cells = g.permutation(n)[: len(group)]
        xy = tuple(tuple(float(v) for v in params.cells[int(c)]) for c in cells)
        yaw = tuple(float(g.uniform(0.0, 2.0 * np.pi)) for _ in group)
        scenes.append(TableScene(10_000 + len(scenes), group, xy, yaw))
    return scenes
