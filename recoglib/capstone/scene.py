"""The capstone's cluttered table (chapter 10): seeded tables of catalogue objects, the robot's
training split, and the rig and camera that hold and see a table -- all on :mod:`recoglib.scenes`.

**The world.** The capstone runs in chapter 8's sensed world (:attr:`CapstoneSceneParams.world`,
default :data:`recoglib.cues.SENSED_WORLD`, through :func:`recoglib.cues.table2_setup`): its objects
are that world's cue database (:func:`recoglib.cues.cue_objects` of the v2 object world:
category-typical appearance and widened shapes, ten instances per category), the categoriser's
training views are taken as that world takes its views (:func:`capstone_views`: chapter 8's
:data:`recoglib.cues.SENSED_VIEWS`, depth by the stereo head :data:`recoglib.cues.STEREO_HEAD`,
semi-global matching of the rendered pair, on the wood table
:data:`~recoglib.sim.scene.WOOD_TABLE`), and every scene look takes its depth with the same head on
the same table (:func:`scene_camera`, :attr:`CapstoneSceneParams.table`).

**Objects.** The categoriser is taught the seven categories of the task network
(:data:`SceneParams.taught`, those of :mod:`recoglib.tasknet`) on instances 0-3, validates its
single cues on instance 4 and its integration on instance 5, and chooses its reject threshold on
validation tables that hold instances 4 and 5 and every instance of four categories it is never
taught and that never stand on the scene's table (:data:`SceneParams.reject_validation`,
:data:`SceneParams.reject_validation_instances`). A scene uses instances 6-9 only: no scene
object was ever seen in training or validation.

**A table** (:func:`make_scene`, a :class:`CapstoneTable`) holds ``n_taught`` objects of distinct
taught categories, one of them always a container to pour with (mug or bottle), and one or two
objects of the categories the robot was never taught (:data:`SceneParams.untaught`, can and
citrus fruit, look-alikes of mug and ball). Its :class:`recoglib.scenes.TableScene` is drawn by
:func:`recoglib.scenes.draw_placements` in :attr:`SceneParams.region` (the arm's reach) at
:attr:`SceneParams.clutter`, the container first so that it always stands; an object for which no
place is left is left out. :func:`capstone_scene_rig` builds the rig (:func:`recoglib.scenes.scene_rig`,
the lab background, the stereo head of :func:`scene_camera`) with the table's objects on it, and
:func:`scene_camera` is the :class:`recoglib.scenes.SceneCamera` of a look pose.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from recoglib import rng
from recoglib import scenes as table_scenes
from recoglib.cues import (
    SENSED_WORLD,
    TABLE2_WORLDS,
    CategoriserParams,
    CueObject,
    ViewParams,
    best_integration,
    cue_objects,
    table2_name,
    table2_setup,
)
from recoglib.cues.dataset import camera_noise, check_depth_sensor
from recoglib.results import load_results
from recoglib.scenes import SceneCamera, TableRegion, TableScene, draw_placements
from recoglib.sim import CameraIntrinsics, StereoCamera
from recoglib.sim.camera import DepthSensor
from recoglib.sim.rig import viewpoint_pose
from recoglib.sim.scene import SKY, TableSpec
from recoglib.tabletop import ColourRefinement
from recoglib.tasknet import TASKNET_CATEGORIES as TASK_CATEGORIES

__all__ = [
    "CapstoneTable",
    "CapstoneSceneParams",
    "make_scene",
    "scene_camera",
    "capstone_scene_rig",
    "capstone_views",
    "categoriser_params",
    "chapter8_integration",
    "tallest_object",
    "training_objects",
    "training_scenes",
    "validation_scenes",
    "view_margin",
]


@dataclass(frozen=True)
class CapstoneSceneParams:
    """The capstone's world, its tables and the robot's training split.

    - ``world``: the world of chapter 8 the capstone runs in (one of
      :data:`recoglib.cues.TABLE2_WORLDS`; default :data:`recoglib.cues.SENSED_WORLD`, the v2
      objects seen by the stereo head on the wood table): its objects and how its views are taken
      (:func:`recoglib.cues.table2_setup`), for the categoriser's training views
      (:func:`capstone_views`) and every scene look (:func:`scene_camera`).
    - ``taught``: the categories the categoriser is taught (the task network's seven).
    - ``untaught``: categories never taught that appear on the table.
    - ``reject_validation``: categories never taught, never on the table, whose objects stand on
      the validation tables the reject threshold is chosen on (:func:`validation_scenes`); their
      instance 0 is also the categoriser's unknown role (:func:`training_objects`).
    - ``reject_validation_instances``: the instances of each of them the validation tables hold:
      all ten, so that a validation seed's share of untaught candidates accepted rests on some
      fifty candidates. (It was instances 0 and 1: 10 or 12 untaught candidates a seed, 22 over
      both, of which the robot's threshold accepted 3, 14 % with an exact 95 % interval of 3-35 %;
      to show "at most 10 % accepted" takes at least 36 candidates with none accepted,
      :func:`recoglib.evaluation.rate_interval`.)
    - ``train_instances``, ``val_single_instance``, ``val_integration_instance``: the instances of each
      taught category the categoriser learns from and validates on.
    - ``scene_instances``: the instances scene objects are drawn from.
    - ``n_taught``: objects of taught categories per scene; ``n_untaught``: fewest and most
      objects of untaught categories.
    - ``containers``: the categories one of which every scene holds (something to pour with).
    - ``region``: where the objects' bounding boxes stand (:class:`recoglib.scenes.TableRegion`,
      m, world x and y; within the arm's reach); ``clutter``: the clutter of
      :func:`recoglib.scenes.draw_placements` (0.5: at least 2 cm between two objects).
    - ``image_size``: the camera image (pixels, width and height); ``hfov_deg``: its horizontal field of view.
    - ``look_target``: the point on the table (m, x and y) the arm camera looks at.
    - ``depth_sensor``: the depth sensor of the scene looks' camera, for ablations only
      (``IdealDepth()``: the renderer's exact depth); None, the default, is the world's
      (:attr:`sensor`; the sensed world's :data:`recoglib.cues.STEREO_HEAD`). The training views
      keep the world's.
    - ``outline``: how the robot cuts the outline V4 reads: the depth segmentation's mask of the
      candidate re-cut by colour (:class:`recoglib.tabletop.ColourRefinement`, the default: the
      thesis's V4 reads a 2D segmentation's outline, and Madry et al.'s robot segments with
      colour and disparity together), or None for the depth mask itself (an ablation). It is
      V4's alone: the candidates, their points, masks and scores stay the depth segmentation's.
    - ``look_poses``: the arm camera's two viewpoints (azimuth, elevation in deg, distance in m): the
      first look and the next view. Neither holds the whole ``region`` in the image
      (:func:`view_margin` < 0: an object near the region's sides can be cut by the border, and
      V4 cannot trace a cut outline). The reachable poses that do, (0, 50, 1.1) and
      (-25, 40, 1.2), were tried and measured on the validation tables (seed 0) of chapter 8's
      v1 world (v1 objects, Gaussian depth, flat table): from 1.1-1.2 m the categoriser's best
      category was right for 14 of 28 taught candidates, against 22 of 27 from these poses, so
      these stay (not measured again in the sensed world, whose tallest object, 31 cm, reaches a
      few pixels beyond the border from those poses too).

    Raises ``ValueError`` for a ``world`` chapter 8 does not define and ``ArgumentTypeError``
    for a ``depth_sensor`` that is neither None nor a depth sensor.
    """

    taught: tuple[str, ...] = TASK_CATEGORIES
    untaught: tuple[str, ...] = ("can", "citrus")
    reject_validation: tuple[str, ...] = ("tube", "animal", "mobile", "tissue")
    reject_validation_instances: tuple[int, ...] = tuple(range(10))
    train_instances: tuple[int, ...] = (0, 1, 2, 3)
    val_single_instance: int = 4
    val_integration_instance: int = 5
    scene_instances: tuple[int, ...] = (6, 7, 8, 9)
    n_taught: int = 4
    n_untaught: tuple[int, int] = (1, 2)
    containers: tuple[str, ...] = ("mug", "bottle")
    region: TableRegion = field(default_factory=lambda: TableRegion((0.38, 0.77), (-0.32, 0.32)))
    clutter: float = 0.5
    image_size: tuple[int, int] = (640, 480)
    hfov_deg: float = 50.0
    look_target: tuple[float, float] = (0.575, 0.0)
    look_poses: tuple[tuple[float, float, float], ...] = ((0.0, 55.0, 0.75), (25.0, 45.0, 0.8))
    world: str = SENSED_WORLD
    depth_sensor: DepthSensor | None = None
    outline: ColourRefinement | None = field(default_factory=ColourRefinement)

    def __post_init__(self):
        if self.world not in TABLE2_WORLDS:
            raise ValueError(f"world must be one of chapter 8's worlds {TABLE2_WORLDS}, got {self.world!r}")
        check_depth_sensor(self.depth_sensor)
        if self.outline is not None and not isinstance(self.outline, ColourRefinement):
            raise ValueError(
                f"outline must be a recoglib.tabletop.ColourRefinement or None, got {type(self.outline).__name__}"
            )
        if not (1 <= self.n_untaught[0] <= self.n_untaught[1]) or self.n_taught < 1:
            raise ValueError(f"a scene needs n_taught >= 1 and 1 <= n_untaught[0] <= n_untaught[1], got {self}")
        if set(self.untaught) & set(self.taught) or set(self.reject_validation) & (
            set(self.taught) | set(self.untaught)
        ):
            raise ValueError("taught, untaught and reject-validation categories must be disjoint")
        inst = self.reject_validation_instances
        if (
            not inst
            or len(set(inst)) != len(inst)
            or any(isinstance(i, bool) or not isinstance(i, int) or i < 0 for i in inst)
        ):
            raise ValueError(f"reject_validation_instances must be distinct instance numbers (ints >= 0), got {inst!r}")
        if not set(self.containers) <= set(self.taught):
            raise ValueError(f"containers must be taught categories, got {self.containers}")
        if not isinstance(self.region, TableRegion):
            raise ValueError(f"region must be a recoglib.scenes.TableRegion, got {type(self.region).__name__}")
        if not 0.0 <= float(self.clutter) <= 1.0:
            raise ValueError(f"clutter must lie in [0, 1], got {self.clutter}")
        if len(self.look_poses) < 2:
            raise ValueError(f"need two look poses (the first look and the next view), got {len(self.look_poses)}")

    @property
    def views(self) -> ViewParams:
        """How the world takes its views (:func:`recoglib.cues.table2_setup`; the sensed world's
        :data:`recoglib.cues.SENSED_VIEWS`)."""
        return table2_setup(self.world)[1]

    @property
    def sensor(self) -> DepthSensor | None:
        """The scene looks' depth sensor: ``depth_sensor``, else the world's (None: the world's
        Gaussian depth of :func:`recoglib.cues.dataset.camera_noise`)."""
        return self.views.depth_sensor if self.depth_sensor is None else self.depth_sensor

    @property
    def table(self) -> TableSpec:
        """The rig's table in every scene look and training view: the world's (the sensed world's
        wood table, :data:`~recoglib.sim.scene.WOOD_TABLE`)."""
        return self.views.table


@dataclass(frozen=True)
class CapstoneTable:
    """One seeded capstone table: the catalogue ``objects`` (:class:`recoglib.cues.CueObject`) and
    the :class:`recoglib.scenes.TableScene` of their specs, placements and seed (``scene``)."""

    objects: tuple[CueObject, ...]
    scene: TableScene

    def __post_init__(self):
        if tuple(o.spec for o in self.objects) != tuple(self.scene.objects):
            raise ValueError("a capstone table's objects must be its scene's objects, in its order")

    @property
    def seed(self) -> int:
        """The table's seed."""
        return self.scene.seed

    @property
    def categories(self) -> tuple[str, ...]:
        """The objects' categories, in the order of ``objects``."""
        return tuple(o.category for o in self.objects)

    @property
    def xy(self) -> tuple[tuple[float, float], ...]:
        """Where the objects stand (m, world x and y), in the order of ``objects``."""
        return tuple(p.xy for p in self.scene.placements)


@functools.lru_cache(maxsize=4)
def _world_catalogue(world: str) -> dict[str, dict[int, CueObject]]:
    out: dict[str, dict[int, CueObject]] = {}
    for o in cue_objects(table2_setup(world)[0]):
        out.setdefault(o.category, {})[o.instance] = o
    return out


def _catalogue(params: CapstoneSceneParams) -> dict[str, dict[int, CueObject]]:
    """The cue database of ``params.world``, by category and instance."""
    return _world_catalogue(params.world)


def capstone_views(params: CapstoneSceneParams = CapstoneSceneParams()) -> ViewParams:
    """How the categoriser's training views are taken: the world's views (``params.views``; the
    sensed world's :data:`recoglib.cues.SENSED_VIEWS`, stereo head and wood table) with the
    categoriser's number of views per object (:class:`recoglib.cues.CategoriserParams`, 8)."""
    return dataclasses.replace(params.views, n_views=CategoriserParams().views.n_views)


def chapter8_integration(world: str = SENSED_WORLD) -> tuple[tuple[str, ...], str]:
    """``(cues, rule)`` of chapter 8's best integration in the object world ``world``
    (:func:`recoglib.cues.best_integration` on the stored Table II rates of that world: the most
    test views right at Setup-50, summed over the repetitions; of tied ones, the fewest cues). In
    the sensed world, the capstone's, it is all four cues by eq. 2's weighted product."""
    return best_integration(load_results(table2_name("cues_rates", world)))


def categoriser_params(params: CapstoneSceneParams = CapstoneSceneParams()) -> CategoriserParams:
    """The categoriser's parameters: the cues and rule of chapter 8's best integration in the
    capstone's world (:func:`chapter8_integration` of ``params.world``), the training views of
    :func:`capstone_views` and otherwise :class:`recoglib.cues.CategoriserParams`' defaults."""
    cues, rule = chapter8_integration(params.world)
    return CategoriserParams(cues=tuple(cues), rule=rule, views=capstone_views(params))


def training_objects(params: CapstoneSceneParams = CapstoneSceneParams()) -> dict[str, list[CueObject]]:
    """The categoriser's objects by role: ``train``, ``val_single``, ``val_integration`` and ``unknown``
    (module docstring)."""
    cat = _catalogue(params)
    return {
        "train": [cat[c][i] for c in params.taught for i in params.train_instances],
        "val_single": [cat[c][params.val_single_instance] for c in params.taught],
        "val_integration": [cat[c][params.val_integration_instance] for c in params.taught],
        "unknown": [cat[c][0] for c in params.reject_validation],
    }


def _placed(objects: list[CueObject], seed: int, params: CapstoneSceneParams) -> CapstoneTable:
    """``objects`` placed by :func:`recoglib.scenes.draw_placements` (those it finds a place for)."""
    idx, placements = draw_placements(
        [o.spec for o in objects],
        params.region,
        np.random.SeedSequence([int(seed), 1]),
        clutter=params.clutter,
        restarts=20,
    )
    kept = tuple(objects[i] for i in idx)
    return CapstoneTable(kept, TableScene(tuple(o.spec for o in kept), placements, int(seed)))


def make_scene(seed: int, params: CapstoneSceneParams = CapstoneSceneParams()) -> CapstoneTable:
    """The seeded table ``seed`` (module docstring)."""
    g = rng(seed)
    cat = _catalogue(params)
    container = params.containers[int(g.integers(len(params.containers)))]
    others = [c for c in params.taught if c != container]
    taught = [container] + [others[int(i)] for i in g.choice(len(others), params.n_taught - 1, replace=False)]
    n_unknown = int(g.integers(params.n_untaught[0], params.n_untaught[1] + 1))
    untaught = [params.untaught[int(i)] for i in g.choice(len(params.untaught), n_unknown, replace=False)]
    objects = [
        cat[c][int(params.scene_instances[int(g.integers(len(params.scene_instances)))])] for c in taught + untaught
    ]
    return _placed(objects, seed, params)


def scene_camera(params: CapstoneSceneParams = CapstoneSceneParams(), pose: int = 0) -> SceneCamera:
    """The :class:`recoglib.scenes.SceneCamera` of look pose ``pose`` (an index of
    ``params.look_poses``): the stereo head at ``image_size`` and ``hfov_deg``, its depth measured
    by ``params.sensor`` (the sensed world's :data:`recoglib.cues.STEREO_HEAD`) and its noise the
    world's views' (:func:`recoglib.cues.dataset.camera_noise`: colour noise, and the Gaussian depth only
    when no sensor measures it), the lab background, looking at ``look_target``."""
    if not 0 <= int(pose) < len(params.look_poses):
        raise ValueError(f"pose must index params.look_poses (0..{len(params.look_poses) - 1}), got {pose}")
    intr = CameraIntrinsics.from_hfov(params.image_size[0], params.image_size[1], params.hfov_deg)
    stereo = StereoCamera(
        intrinsics=intr,
        noise=camera_noise(params.views, intr, params.sensor),
        background_rgb=SKY["lab"],
        depth_sensor=params.sensor,
    )
    az, el, dist = (float(v) for v in params.look_poses[int(pose)])
    return SceneCamera(params.look_target, az, el, dist, stereo=stereo, background="lab")


@contextlib.contextmanager
def capstone_scene_rig(
    table: CapstoneTable, params: CapstoneSceneParams = CapstoneSceneParams()
) -> Iterator[tuple[object, dict]]:
    """The rig with ``table``'s objects on it (:func:`recoglib.scenes.scene_rig`, a context
    manager) on ``params.table``: ``(rig, {body id: CueObject})``, the bodies in the order of the
    table's objects."""
    if not isinstance(table, CapstoneTable):
        raise ValueError(f"table must be a CapstoneTable (make_scene), got {type(table).__name__}")
    with table_scenes.scene_rig(table.scene, scene_camera(params), table=params.table) as (rig, bodies):
        yield rig, dict(zip(bodies, table.objects, strict=True))


def training_scenes(params: CapstoneSceneParams = CapstoneSceneParams(), seed: int = 0) -> list[CapstoneTable]:
    """Tables of the categoriser's training objects (every training instance of every taught
    category), six to a table, placed as the capstone's tables are
    (:func:`recoglib.scenes.draw_placements`, table seeds from 30 000 on, apart from the
    episodes' and the validation tables'): the looks whose candidates join the categoriser's
    training views (:mod:`recoglib.capstone.robot`), so that it learns from candidates cut out
    of a cluttered scene as it will be used. An object left out of its table for want of room
    is left out."""
    objs = training_objects(params)["train"]
    order = [objs[int(i)] for i in rng(np.random.SeedSequence([int(seed), 3])).permutation(len(objs))]
    n = params.n_taught + params.n_untaught[1]
    return [_placed(order[k : k + n], 30_000 + 100 * int(seed) + k // n, params) for k in range(0, len(order), n)]


def validation_scenes(params: CapstoneSceneParams = CapstoneSceneParams(), seed: int = 0) -> list[CapstoneTable]:
    """Tables of the categoriser's validation objects (both validation instances of every taught
    category) and of the reject-validation objects (the instances
    :attr:`CapstoneSceneParams.reject_validation_instances` of the categories never taught and
    never on the capstone's tables), six to a table, placed as the capstone's tables
    are (:func:`recoglib.scenes.draw_placements`, table seeds from 10 000 on, apart from the
    episodes'): the views on which the reject threshold is chosen as the categoriser will be used,
    in a cluttered scene. An object left out of its table for want of room is left out."""
    g = rng(seed)
    cat = _catalogue(params)
    objs = [cat[c][i] for c in params.taught for i in (params.val_single_instance, params.val_integration_instance)]
    missing = sorted(
        set(params.reject_validation_instances) - set.intersection(*(set(cat[c]) for c in params.reject_validation))
    )
    if missing:
        raise ValueError(
            f"reject_validation_instances {missing} are not instances of every reject-validation category "
            f"{params.reject_validation} in the catalogue"
        )
    objs += [cat[c][i] for c in params.reject_validation for i in params.reject_validation_instances]
    order = [objs[int(i)] for i in g.permutation(len(objs))]
    n = params.n_taught + params.n_untaught[1]
    return [_placed(order[k : k + n], 10_000 + 100 * int(seed) + k // n, params) for k in range(0, len(order), n)]


def tallest_object(params: CapstoneSceneParams = CapstoneSceneParams()) -> float:
    """The height (m) of the tallest object a capstone table can hold (scene instances of the
    taught and untaught categories)."""
    cat = _catalogue(params)
    return max(
        float(cat[c][i].spec.extents[2]) for c in params.taught + params.untaught for i in params.scene_instances
    )


def view_margin(
    params: CapstoneSceneParams = CapstoneSceneParams(), pose: int = 0, height: float | None = None
) -> float:
    """How far (pixels) the box of the table region -- its ``x`` and ``y`` ranges, from the table
    top up to ``height`` m (default :func:`tallest_object`) -- stays inside the image of look pose
    ``pose``: the least distance of any of its projected corners from the image border, negative
    when a corner falls outside it (an object there can be cut by the border). The pinhole
    projection ``u = fx x / z + cx``, ``v = fy y / z + cy`` of :mod:`recoglib.sim.camera` at the
    requested viewpoint (:func:`recoglib.sim.rig.viewpoint_pose`)."""
    cam = scene_camera(params, pose)
    K = cam.stereo.intrinsics
    h = tallest_object(params) if height is None else float(height)
    r = params.region
    z0 = params.table.top_z
    corners = np.array([[x, y, z0 + dz] for x in r.x for y in r.y for dz in (0.0, h)])
    T = viewpoint_pose((*cam.target, z0), cam.azimuth_deg, cam.elevation_deg, cam.distance, cam.roll_deg)
    pc = (corners - T[:3, 3]) @ T[:3, :3]
    u = K.fx * pc[:, 0] / pc[:, 2] + K.cx
    v = K.fy * pc[:, 1] / pc[:, 2] + K.cy
    return float(min(u.min(), K.width - 1 - u.max(), v.min(), K.height - 1 - v.max()))
