"""Multi-object table scenes: layouts drawn per scene, one look at them, candidates matched to objects.

Every chapter that puts several objects on the table -- the open-ended data set (chapter 6), the
natural scenes of cue integration (chapter 8), the task scenes of grasp transfer (chapter 9) and
the capstone (chapter 10) -- needs the same four things, and this module is their one home, as
:mod:`recoglib.views` is for single views.

**A scene** (:class:`TableScene`) is its objects (:class:`~recoglib.sim.ObjectSpec`), where each
stands (a :class:`Placement`: table position ``xy`` in metres, world frame, and ``yaw_deg`` about
the vertical) and the seed it was drawn with. :func:`draw_placements` draws the placements of a
scene inside a :class:`TableRegion`, object by object in the order given, each at a uniform
position and a uniform yaw in [0, 360) deg, until one is accepted or ``attempts`` draws failed
(the object is then left out). A draw is accepted when the object's bounding box lies inside the
region and its collision shape keeps the scene's least gap from every object placed before it,
measured by the simulator on the collision shapes themselves (pybullet's closest points in the
rig's world, as :meth:`recoglib.sim.Rig.add_object` measures a penetration), not on footprint
circles. The least gap is set by the ``clutter`` parameter, in [0, 1]:

.. math::

   g_{\\min} = (1 - \\mathrm{clutter})\\, G, \\qquad G = 0.04\\ \\mathrm{m},

(:data:`CLUTTER_GAP`), so that clutter 0 keeps every two objects 4 cm apart and clutter 1 lets them touch: objects may
touch and hide one another from the camera, but never interpenetrate (beyond the rig's
:data:`~recoglib.sim.rig.PENETRATION_TOLERANCE` of 1 mm, the contact solver's share, which
:meth:`~recoglib.sim.Rig.add_object` refuses; :func:`scene_rig` places every scene through it).

**The scene camera** (:class:`SceneCamera`) is the viewpoint (azimuth, elevation in deg and
distance in m toward a point on the table top, roll about the optical axis) together with the
sensor (a :class:`~recoglib.sim.camera.StereoCamera`: intrinsics, noise, light) and the backdrop.
:func:`look` moves the arm's eye-in-hand camera there (:meth:`~recoglib.sim.Rig.look_at`, from the
arm's rest posture, so a look depends on nothing before it) and, where the arm cannot reach the
viewpoint (:class:`~recoglib.sim.kinematics.ReachError`), renders the same viewpoint from the
free camera (:meth:`~recoglib.sim.Rig.free_camera_capture`), recording the reach failure (code
``out_of_reach`` of the ``kinematics`` domain) in :attr:`SceneLook.failure` and ``"free camera"``
in :attr:`SceneLook.source`. :func:`capture` builds the scene's rig, looks once and caches the
look.

**Candidates** (:func:`candidates`). The look is segmented by the table-top pipeline
(:func:`recoglib.tabletop.segment_tabletop`), and the candidates are matched to the scene's
objects by one rule: the one-to-one assignment of largest summed IoU between candidates and the
objects' visible pixels (:func:`recoglib.tabletop.score_segmentation` on the pixels they share,
:func:`recoglib.tabletop.pixel_overlaps`, the Hungarian method of
``scipy.optimize.linear_sum_assignment``); an assigned pair is a **match** when its IoU is at
least ``min_iou`` (:data:`MIN_IOU`, 0.5: the PASCAL VOC detection criterion, Everingham et al.
2010, under which no candidate can match two objects). One score vocabulary serves every chapter,
for a candidate ``C`` and the visible pixels ``T`` of its object (valid-depth pixels only):

.. math::

   \\mathrm{precision} = \\frac{|C \\cap T|}{|C|}, \\quad
   \\mathrm{recall} = \\frac{|C \\cap T|}{|T|}, \\quad
   \\mathrm{IoU} = \\frac{|C \\cap T|}{|C \\cup T|},

and **objects per candidate**, the number of scene objects each holding at least
:data:`OBJECT_SHARE` (10 %) of the candidate's pixels (above 1: objects merged into one
candidate), and its **majority** object, the one holding more than half of them (both from the
same shared pixels as the match). A look without a table plane gives no candidates and the
table-top pipeline's registered failure (:class:`~recoglib.tabletop.NoTableError`, code ``no_table_plane``) in
:attr:`SceneCandidates.failure`; wrong input still raises ``ValueError``.

**Selection policies.** What a chapter's robot does with the candidates (it has no ground truth)
is a named policy over the matched list (:func:`select`, :data:`POLICIES`):
``"nearest_optical_axis"``, the candidate whose centroid lies nearest the camera's optical axis
(the fixated object of a database view, chapter 8), and ``"nearest_point"``, the candidate whose
centroid lies nearest (in x and y) a given table point within ``max_offset`` (the object a
chapter placed there, chapter 9), and ``"highest_score"``, the candidate of highest score by a
chapter's own ranking (the first on a tie; the capstone's grasp order ``P(obcl, task) . C``,
chapter 10). Whether the chosen candidate is the object is read off its
match.

**Cache.** :func:`draw_placements` keeps each table's placements under
``cache_dir("placements")`` (JSON, named by a hash of the objects' content, the region, the seed
and the options; a seed given as a ``Generator`` draws afresh), as drawing them runs the simulator.
:func:`capture` keeps each look under ``cache_dir("scenes")`` as one ``.npz`` (colour,
depth, simulator segmentation, camera pose, source, failure, body ids), a
:mod:`recoglib.cache` entry named by a hash of its content (:func:`scene_key`): the table, every
object's spec *and* the SHA-256 of its visual mesh's arrays and of its texture image
(:func:`recoglib.views.object_digest`), the placements, the camera, the renderer, the seeds and
:data:`SCENE_CACHE_VERSION`; the bytes of every object's OBJ and texture files enter the entry's
digest too (:func:`scene_sources`), so that an edited generator or a repaired mesh file renders
the scene again.
"""

from __future__ import annotations

import contextlib
import inspect
import json
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from recoglib import rng
from recoglib.cache import cached, save_npz
from recoglib.failures import Failure
from recoglib.paths import cache_dir, safe_name
from recoglib.sim.camera import CameraImage, StereoCamera
from recoglib.sim.kinematics import ReachError
from recoglib.sim.objects import ObjectSpec, collision_obj_path, visual_obj_path
from recoglib.sim.rig import PENETRATION_TOLERANCE, Rig
from recoglib.sim.scene import SKY, TABLE, TableSpec
from recoglib.sim.textures import texture_path
from recoglib.tabletop import NoTableError, TabletopParams, TabletopSegmentation, pixel_overlaps, segment_tabletop
from recoglib.validation import as_vector, choice, count, real
from recoglib.views import content_digest, object_digest

__all__ = [
    "SCENE_CACHE_VERSION",
    "CLUTTER_GAP",
    "MIN_IOU",
    "OBJECT_SHARE",
    "POLICIES",
    "Candidate",
    "Placement",
    "SceneCamera",
    "SceneCandidates",
    "SceneLook",
    "TableRegion",
    "TableScene",
    "candidates",
    "capture",
    "draw_placements",
    "look",
    "mask_scores",
    "scene_key",
    "scene_rig",
    "scene_sources",
    "select",
]

#: Bumped when the way a scene is built or rendered changes in a way :func:`scene_key` cannot see.
SCENE_CACHE_VERSION = "scenes-1"
#: The least gap (m) between two objects' collision shapes at clutter 0 (module docstring).
CLUTTER_GAP = 0.04
#: The least IoU of a candidate and an object's visible pixels for the pair to be a match.
MIN_IOU = 0.5
#: The least share of a candidate's pixels an object holds to count in the candidate's objects.
OBJECT_SHARE = 0.1
#: Seconds the world runs after a scene is placed, so that its objects come to rest.
SETTLE_S = 0.3

_TABLE_X, _TABLE_Y = TABLE.x_range, TABLE.y_range


def _table_xy(name: str, value) -> tuple[float, float]:
    """``value`` as a table position (m): two finite numbers on the rig's table top; millimetres refused."""
    xy = as_vector(value, 2, name)
    if np.any(np.abs(xy) > 10.0):
        raise ValueError(
            f"{name} must be a table position in metres, got {tuple(float(v) for v in xy)}: "
            "values that large look like millimetres"
        )
    if not TABLE.contains(xy):
        raise ValueError(
            f"{name} {tuple(round(float(v), 3) for v in xy)} m is off the table top "
            f"(x in [{_TABLE_X[0]:.2f}, {_TABLE_X[1]:.2f}], y in [{_TABLE_Y[0]:.2f}, {_TABLE_Y[1]:.2f}] m)"
        )
    return float(xy[0]), float(xy[1])


@dataclass(frozen=True)
class Placement:
    """Where one object of a scene stands.

    - ``xy``: table position of the object's frame (m, world frame), on the rig's table top.
    - ``yaw_deg``: its turn about the vertical (deg).
    """

    xy: tuple[float, float]
    yaw_deg: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "xy", _table_xy("xy", self.xy))
        object.__setattr__(self, "yaw_deg", real("yaw_deg", self.yaw_deg, unit="deg"))

    @property
    def yaw_rad(self) -> float:
        """``yaw_deg`` in radians, what :meth:`recoglib.sim.Rig.add_object` takes."""
        return float(np.radians(self.yaw_deg))


@dataclass(frozen=True)
class TableRegion:
    """The part of the table a scene's objects stand in: ``x`` and ``y`` ranges (m, world frame),
    each ``(low, high)`` on the rig's table top. Every object's bounding box lies inside it."""

    x: tuple[float, float]
    y: tuple[float, float]

    def __post_init__(self):
        for name in ("x", "y"):
            as_vector(getattr(self, name), 2, name)
        lo = _table_xy("region corner (x[0], y[0])", (self.x[0], self.y[0]))
        hi = _table_xy("region corner (x[1], y[1])", (self.x[1], self.y[1]))
        if not (lo[0] < hi[0] and lo[1] < hi[1]):
            raise ValueError(
                f"a table region needs x[0] < x[1] and y[0] < y[1] (m), got x {lo[0], hi[0]}, y {lo[1], hi[1]}"
            )
        object.__setattr__(self, "x", (lo[0], hi[0]))
        object.__setattr__(self, "y", (lo[1], hi[1]))

    @property
    def centre(self) -> tuple[float, float]:
        """The region's centre (m, world x and y)."""
        return (0.5 * (self.x[0] + self.x[1]), 0.5 * (self.y[0] + self.y[1]))


@dataclass(frozen=True)
class TableScene:
    """One table scene: its ``objects`` (:class:`~recoglib.sim.ObjectSpec`), one :class:`Placement`
    per object in ``placements``, and the ``seed`` the placements were drawn with."""

    objects: tuple[ObjectSpec, ...]
    placements: tuple[Placement, ...]
    seed: int = 0

    def __post_init__(self):
        objects, placements = tuple(self.objects), tuple(self.placements)
        for i, o in enumerate(objects):
            if not isinstance(o, ObjectSpec):
                raise ValueError(f"objects[{i}] must be an ObjectSpec, got {type(o).__name__}")
        for i, p in enumerate(placements):
            if not isinstance(p, Placement):
                raise ValueError(f"placements[{i}] must be a Placement, got {type(p).__name__}")
        if not objects:
            raise ValueError("a table scene needs at least one object, got none")
        if len(objects) != len(placements):
            raise ValueError(
                f"a scene needs one placement per object, got {len(objects)} objects and {len(placements)}"
            )
        object.__setattr__(self, "objects", objects)
        object.__setattr__(self, "placements", placements)
        object.__setattr__(self, "seed", count("seed", self.seed, what="a seed"))


@dataclass(frozen=True)
class SceneCamera:
    """Where a scene is seen from and with what.

    - ``target``: the point of the table top (m, world x and y) the camera looks at, and
      ``target_height`` how far above the table top (m; 0: on it).
    - ``azimuth_deg``, ``elevation_deg``, ``distance``: the viewpoint around ``target`` (deg, deg,
      m), as :meth:`recoglib.sim.Rig.look_at` takes it; ``roll_deg`` about the optical axis.
    - ``stereo``: the sensor, a :class:`~recoglib.sim.camera.StereoCamera` (intrinsics, noise,
      light, what it sees where nothing is hit).
    - ``background``: the rig's backdrop (``"black"`` or ``"lab"``).
    """

    target: tuple[float, float]
    azimuth_deg: float
    elevation_deg: float
    distance: float
    roll_deg: float = 0.0
    stereo: StereoCamera = field(default_factory=StereoCamera)
    background: str = "black"
    target_height: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "target", _table_xy("target", self.target))
        object.__setattr__(self, "azimuth_deg", real("azimuth_deg", self.azimuth_deg, unit="deg"))
        object.__setattr__(
            self, "elevation_deg", real("elevation_deg", self.elevation_deg, unit="deg", low=0.0, high=90.0)
        )
        object.__setattr__(self, "distance", real("distance", self.distance, unit="m", low=0.05, high=3.0))
        object.__setattr__(self, "roll_deg", real("roll_deg", self.roll_deg, unit="deg"))
        object.__setattr__(
            self, "target_height", real("target_height", self.target_height, unit="m", low=0.0, high=1.0)
        )
        if not isinstance(self.stereo, StereoCamera):
            raise ValueError(f"stereo must be a StereoCamera, got {type(self.stereo).__name__}")
        choice("background", self.background, sorted(SKY))


@dataclass(frozen=True)
class SceneLook:
    """One look at a scene: the left camera's ``image`` (a
    :class:`~recoglib.sim.camera.CameraImage`), who took it (``source``: ``"arm"`` or ``"free
    camera"``), the arm's ``failure`` when the free camera had to take it (code ``out_of_reach``),
    and ``bodies``, the simulator's body id of each scene object (in the order of the scene's
    objects; empty for a look not made by :func:`capture`)."""

    image: CameraImage = field(repr=False)
    source: str
    failure: Failure | None = None
    bodies: tuple[int, ...] = ()


# ------------------------------------------------------------------------------ layouts


def _move(rig: Rig, body: int, spec: ObjectSpec, xy, yaw_rad: float) -> None:
    """Put ``body`` where :func:`recoglib.sim.objects.spawn_on` would spawn ``spec`` at ``xy``, ``yaw_rad``."""
    pb = _pybullet()
    pos = (float(xy[0]), float(xy[1]), rig.table_top_z - float(spec.local_bounds[0, 2]))
    q = (0.0, 0.0, float(np.sin(yaw_rad / 2)), float(np.cos(yaw_rad / 2)))
    info = pb.getDynamicsInfo(body, -1, physicsClientId=rig.client)
    com_pos, com_orn = pb.multiplyTransforms(pos, q, info[3], info[4])
    pb.resetBasePositionAndOrientation(body, com_pos, com_orn, physicsClientId=rig.client)


def _fits(rig: Rig, body: int, others: list[int], region: TableRegion, min_gap: float) -> bool:
    """Whether ``body``'s bounding box lies in ``region`` and its collision shape keeps
    ``min_gap`` (less the rig's penetration tolerance) from every body of ``others``."""
    pb = _pybullet()
    lo, hi = pb.getAABB(body, physicsClientId=rig.client)
    if lo[0] < region.x[0] or hi[0] > region.x[1] or lo[1] < region.y[0] or hi[1] > region.y[1]:
        return False
    least = min_gap - PENETRATION_TOLERANCE
    for other in others:
        pts = pb.getClosestPoints(body, other, max(min_gap, 0.0), physicsClientId=rig.client)
        if any(pt[8] < least for pt in pts):
            return False
    return True


def draw_placements(
    objects: Sequence[ObjectSpec],
    region: TableRegion,
    seed: int,
    *,
    clutter: float = 0.5,
    n: int | None = None,
    attempts: int = 60,
    largest_first: bool = False,
    restarts: int = 0,
) -> tuple[tuple[int, ...], tuple[Placement, ...]]:
    """Draw where ``objects`` stand in ``region`` (module docstring): ``(indices, placements)``, the
    indices into ``objects`` of those placed and their placements.

    Parameters
    ----------
    objects
        The candidates for the table, tried in this order.
    region
        Where their bounding boxes must lie (:class:`TableRegion`).
    seed
        Seed of the draws (:func:`recoglib.rng`): the same seed gives the same placements.
    clutter
        In [0, 1]: the least gap between two objects' collision shapes is ``(1 - clutter)``
        :data:`CLUTTER_GAP` (4 cm at 0; at 1 objects may touch, never interpenetrate).
    n
        Stop after ``n`` objects are placed (None: try them all).
    attempts
        Draws per object before it is left out.
    largest_first
        Try the objects in order of decreasing footprint (the area of their bounding box's base)
        instead of the order given, as random sequential packing fills a region best; the result
        stays in the order of ``objects``.
    restarts
        When fewer than ``n`` objects could be placed, draw the whole table again (the draws go
        on), up to this many times; the first table with ``n`` objects, else the fullest, is returned.

    Raises
    ------
    ValueError
        For an object that is not an :class:`~recoglib.sim.ObjectSpec`, a clutter outside [0, 1], a
        bad ``n`` or ``attempts``.
    """
    specs = list(objects)
    for i, o in enumerate(specs):
        if not isinstance(o, ObjectSpec):
            raise ValueError(f"objects[{i}] must be an ObjectSpec, got {type(o).__name__}")
    if not isinstance(region, TableRegion):
        raise ValueError(f"region must be a TableRegion, got {type(region).__name__}")
    clutter = real("clutter", clutter, low=0.0, high=1.0)
    n = len(specs) if n is None else count("n", n, minimum=0, maximum=len(specs), what="objects")
    attempts = count("attempts", attempts, minimum=1, maximum=10_000, what="draws")
    min_gap = (1.0 - clutter) * CLUTTER_GAP
    restarts = count("restarts", restarts, maximum=1000, what="tables")
    g = rng(seed)

    def draw() -> list[tuple[int, Placement]]:
        order = list(range(len(specs)))
        if largest_first:
            order.sort(key=lambda i: -float(specs[i].extents[0] * specs[i].extents[1]))
        best: list[tuple[int, Placement]] = []
        for _ in range(restarts + 1):
            table = _one_table(specs, order, region, g, min_gap, n, attempts)
            if len(table) > len(best):
                best = table
            if len(best) == n:
                break
        return sorted(best, key=lambda pair: pair[0])

    if isinstance(seed, np.random.Generator):  # a generator's state is not a key: draw afresh
        best = draw()
    else:
        best = _cached_placements(specs, region, seed, min_gap, n, attempts, largest_first, restarts, draw)
    return tuple(i for i, _ in best), tuple(p for _, p in best)


def _cached_placements(specs, region, seed, min_gap, n, attempts, largest_first, restarts, draw):
    """:func:`draw_placements`' result from the cache (``cache_dir("placements")``, one JSON entry
    named by a hash of its content: every object's :func:`recoglib.views.object_digest` without its
    texture image (a placement is simulated, never rendered: its textures are not made), the
    region, the seed, the least gap and the draw options, the simulator's version; the bytes of the
    objects' collision OBJ files and of this module enter the entry's digest) or drawn by ``draw``."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(int(seed))
    key = content_digest(
        {
            "version": SCENE_CACHE_VERSION,
            "objects": [object_digest(o, appearance=False) for o in specs],
            "region": region,
            "seed": {"entropy": str(ss.entropy), "spawn_key": [int(k) for k in ss.spawn_key]},
            "min_gap": float(min_gap),
            "n": int(n),
            "attempts": int(attempts),
            "largest_first": bool(largest_first),
            "restarts": int(restarts),
            "pybullet": _pybullet().getAPIVersion(),
        }
    )
    sources = list(dict.fromkeys([collision_obj_path(o) for o in specs if o.shape == "mesh"] + [__file__]))

    def build(tmp) -> None:
        rows = [{"index": i, "xy": list(p.xy), "yaw_deg": p.yaw_deg} for i, p in draw()]
        tmp.write_text(json.dumps(rows, indent=1))

    def load(path) -> list[tuple[int, Placement]]:
        rows = json.loads(path.read_text())
        return [(int(r["index"]), Placement(tuple(r["xy"]), float(r["yaw_deg"]))) for r in rows]

    path = cache_dir("placements") / f"{key}.json"
    return cached(path, {"placements": key}, build, sources, load=load)


def _one_table(specs, order, region: TableRegion, g, min_gap: float, n: int, attempts: int):
    """One try of :func:`draw_placements`: ``[(index, placement), ...]`` in the order placed."""
    placed, bodies = [], []
    with Rig(seed=0) as rig:
        for i in order:
            if len(placed) == n:
                break
            spec, body = specs[i], None
            for _ in range(attempts):
                xy = (float(g.uniform(*region.x)), float(g.uniform(*region.y)))
                yaw_deg = float(g.uniform(0.0, 360.0))
                if body is None:
                    body = rig.add_object(
                        spec, xy, yaw_rad=np.radians(yaw_deg), check_penetration=False, textured=False
                    ).body
                else:
                    _move(rig, body, spec, xy, np.radians(yaw_deg))
                if _fits(rig, body, bodies, region, min_gap):
                    placed.append((i, Placement(xy, yaw_deg)))
                    bodies.append(body)
                    break
            else:
                rig.remove_object(rig.objects[body])
    return placed


# ------------------------------------------------------------------------------ rig and look


def _check_table(table) -> TableSpec:
    """``table`` if it is a :class:`~recoglib.sim.scene.TableSpec` with the rig's table's place and
    size (the scenes' positions are checked against ``TABLE``), else a ValueError naming it."""
    if not isinstance(table, TableSpec):
        raise ValueError(f"table must be a recoglib.sim.scene.TableSpec, got {type(table).__name__}")
    if (table.centre, table.size, table.height) != (TABLE.centre, TABLE.size, TABLE.height):
        raise ValueError(
            f"table must stand where the rig's table stands (centre {TABLE.centre}, size {TABLE.size}, "
            f"height {TABLE.height} m), got centre {table.centre}, size {table.size}, height {table.height} m"
        )
    return table


@contextlib.contextmanager
def scene_rig(
    scene: TableScene,
    camera: SceneCamera,
    *,
    texture_seed: int = 0,
    settle_s: float = SETTLE_S,
    table: TableSpec = TABLE,
) -> Iterator[tuple[Rig, tuple[int, ...]]]:
    """A rig holding ``scene`` (a context manager): ``(rig, bodies)``, the body id of each object.

    Every object is placed by :meth:`recoglib.sim.Rig.add_object`, which refuses one that would
    interpenetrate another (a ``ValueError`` naming the placement and both objects); the world then
    runs ``settle_s`` seconds. ``texture_seed`` seeds the objects' textures (the same for every
    scene, so an object looks the same on every table); ``table`` is the rig's
    :class:`~recoglib.sim.scene.TableSpec` (default ``TABLE``, the flat-coloured top;
    :data:`~recoglib.sim.scene.WOOD_TABLE` wears a wood veneer, which a stereo head needs)."""
    if not isinstance(scene, TableScene):
        raise ValueError(f"scene must be a TableScene, got {type(scene).__name__}")
    if not isinstance(camera, SceneCamera):
        raise ValueError(f"camera must be a SceneCamera, got {type(camera).__name__}")
    settle_s = real("settle_s", settle_s, unit="s", low=0.0, high=10.0)
    _check_table(table)
    with Rig(seed=texture_seed, camera=camera.stereo, background=camera.background, table=table) as rig:
        bodies = []
        for i, (spec, p) in enumerate(zip(scene.objects, scene.placements, strict=True)):
            try:
                bodies.append(rig.add_object(spec, p.xy, yaw_rad=p.yaw_rad).body)
            except ValueError as err:
                raise ValueError(f"scene {scene.seed}, placement {i} ({spec.name!r} at {p.xy} m): {err}") from None
        if settle_s:
            rig.settle(settle_s)
        yield rig, tuple(bodies)


def look(rig: Rig, camera: SceneCamera, seed: int = 0, bodies: Sequence[int] = ()) -> SceneLook:
    """One look at the rig's table from ``camera``: by the arm's eye-in-hand camera, from the rest
    posture, or by the free camera at the same viewpoint when the arm cannot reach it (the reach
    failure recorded, module docstring). ``seed`` seeds the inverse kinematics and the sensor
    noise; ``bodies`` (the scene objects' body ids) is kept in the look. The rig's camera is
    ``camera.stereo`` for the look and restored after it."""
    if not isinstance(camera, SceneCamera):
        raise ValueError(f"camera must be a SceneCamera, got {type(camera).__name__}")
    seed = count("seed", seed, what="a seed")
    target = (*camera.target, rig.table_top_z + camera.target_height)
    view = (camera.azimuth_deg, camera.elevation_deg, camera.distance)
    saved = rig.camera
    rig.camera = camera.stereo
    try:
        rig.set_arm(rig.home)
        try:
            rig.look_at(target, *view, roll_deg=camera.roll_deg, seed=seed)
        except ReachError as err:
            image = rig.free_camera_capture(target, *view, seed=seed, right=False, roll_deg=camera.roll_deg).left
            return SceneLook(image, "free camera", err.failure, tuple(int(b) for b in bodies))
        image = rig.capture(seed=seed, right=False).left
        return SceneLook(image, "arm", None, tuple(int(b) for b in bodies))
    finally:
        rig.camera = saved


def scene_sources(scene: TableScene, texture_seed: int = 0) -> list:
    """The cached files a look at ``scene`` is rendered from: every object's visual OBJ, its
    collision OBJ for a mesh, its texture PNG; their bytes enter the look's cache entry."""
    out = []
    for spec in scene.objects:
        out += [visual_obj_path(spec)] + ([collision_obj_path(spec)] if spec.shape == "mesh" else [])
        out += [texture_path(spec.texture, texture_seed)] if spec.texture is not None else []
    return list(dict.fromkeys(out))


def scene_key(
    scene: TableScene,
    camera: SceneCamera,
    seed: int = 0,
    *,
    texture_seed: int = 0,
    settle_s=SETTLE_S,
    table: TableSpec = TABLE,
) -> str:
    """The cache key of a look (module docstring): a hash of the table (``table``: its geometry,
    and its top's texture when it has one, so the flat ``TABLE`` keeps its keys), every object's
    content (:func:`recoglib.views.object_digest`: spec, mesh arrays, texture bytes), the
    placements, the camera (its depth sensor when it has one), the renderer, the settling time and
    the seeds."""
    return content_digest(
        {
            "version": SCENE_CACHE_VERSION,
            "table": _check_table(table),
            "objects": [object_digest(o, texture_seed) for o in scene.objects],
            "placements": scene.placements,
            "scene_seed": scene.seed,
            "camera": camera,
            "renderer": {"pybullet": _pybullet().getAPIVersion(), "engine": "tiny_renderer"},
            "settle_s": float(settle_s),
            "seed": int(seed),
            "texture_seed": int(texture_seed),
        }
    )


def capture(
    scene: TableScene,
    camera: SceneCamera,
    seed: int = 0,
    *,
    texture_seed: int = 0,
    settle_s: float = SETTLE_S,
    cache_name: str = "scenes",
    table: TableSpec = TABLE,
) -> SceneLook:
    """The :func:`look` at ``scene`` from ``camera`` in a fresh :func:`scene_rig` on ``table``
    (default ``TABLE``), from the cache or rendered (module docstring, **Cache**); ``cache_name``
    is the folder under :func:`recoglib.paths.cache_dir`."""
    if not isinstance(scene, TableScene):
        raise ValueError(f"scene must be a TableScene, got {type(scene).__name__}")
    if not isinstance(camera, SceneCamera):
        raise ValueError(f"camera must be a SceneCamera, got {type(camera).__name__}")
    key = scene_key(scene, camera, seed, texture_seed=texture_seed, settle_s=settle_s, table=table)
    path = cache_dir(safe_name(cache_name, what="cache_name")) / f"{key}.npz"

    def build(tmp) -> None:
        with scene_rig(scene, camera, texture_seed=texture_seed, settle_s=settle_s, table=table) as (rig, bodies):
            got = look(rig, camera, seed, bodies)
        im, failure = got.image, got.failure
        save_npz(
            tmp,
            {
                "rgb": im.rgb,
                "depth": im.depth,
                "segmentation": im.segmentation,
                "link_index": im.link_index,
                "T_world_cam": im.T_world_cam,
                "source": np.array(got.source),
                "failure": np.array(json.dumps(None if failure is None else [failure.code, failure.message])),
                "bodies": np.array(got.bodies, dtype=np.int64),
            },
        )

    def load(p) -> SceneLook:
        with np.load(p, allow_pickle=False) as z:
            cam = camera.stereo
            image = CameraImage(
                z["rgb"],
                z["depth"],
                z["segmentation"],
                z["link_index"],
                cam.intrinsics,
                z["T_world_cam"],
                cam.near,
                cam.far,
            )
            failure = json.loads(str(z["failure"]))
            return SceneLook(
                image,
                str(z["source"]),
                None if failure is None else Failure(failure[0], failure[1]),
                tuple(int(b) for b in z["bodies"]),
            )

    sources = scene_sources(scene, texture_seed) + ([texture_path(table.top_texture)] if table.top_texture else [])
    return cached(path, {"scene": key}, build, sources, load=load)


# ------------------------------------------------------------------------------ candidates


@dataclass(frozen=True)
class Candidate:
    """One object candidate of a look, scored against the scene's objects.

    - ``index``: its number in the segmentation (``TabletopSegmentation.objects``).
    - ``mask`` (H x W bool), ``points`` (N x 3, world, m), ``colours`` (N x 3 uint8), ``centroid``.
    - ``object``: the index (in the scene's objects) of the object it was assigned to, -1 for none;
      ``matched``: whether that pair's IoU reaches the minimum (module docstring).
    - ``precision``, ``recall``, ``iou``: against the assigned object (0 without one).
    - ``objects_per_candidate``: scene objects holding at least :data:`OBJECT_SHARE` of its pixels.
    - ``majority``: the index of the scene object holding more than half of its pixels, -1 for none
      (the table, the background or several objects hold the rest): the object a grasp planned on
      the candidate's cloud closes on, matched or not (a half of an object the segmentation split
      in two is that object to the hand).
    """

    index: int
    mask: np.ndarray = field(repr=False)
    points: np.ndarray = field(repr=False)
    colours: np.ndarray | None = field(repr=False)
    centroid: np.ndarray
    object: int
    matched: bool
    precision: float
    recall: float
    iou: float
    objects_per_candidate: int
    majority: int = -1


@dataclass(frozen=True)
class SceneCandidates:
    """What :func:`candidates` found in a look.

    - ``candidates``: every :class:`Candidate`, in the segmentation's order.
    - ``objects``: one score row per scene object (dict: ``object`` index, ``body``,
      ``true_pixels`` visible with depth, ``candidate`` assigned (-1 none), ``found_pixels``,
      ``precision``, ``recall``, ``iou``, ``matched``).
    - ``image``: the look's :class:`~recoglib.sim.camera.CameraImage`; ``segmentation``: the
      table-top pipeline's result (None without a table).
    - ``failure``: ``no_table_plane`` when the pipeline found no table, else None.
    - ``min_iou``: the least IoU of a match.
    """

    candidates: tuple[Candidate, ...]
    objects: tuple[dict, ...]
    image: CameraImage = field(repr=False)
    segmentation: TabletopSegmentation | None = field(repr=False)
    failure: Failure | None
    min_iou: float

    @property
    def matched(self) -> list[Candidate]:
        """The candidates matched to an object."""
        return [c for c in self.candidates if c.matched]

    def of_object(self, i: int) -> Candidate | None:
        """The candidate matched to scene object ``i``, None when it has none."""
        row = self.objects[count("i", i, maximum=len(self.objects) - 1, what="an object index")]
        return self.candidates[row["candidate"]] if row["matched"] else None

    def scores(self) -> dict[str, float]:
        """The one summary: ``recall`` (share of the objects matched), ``precision`` (share of the
        candidates matched), mean ``iou`` of the matches and mean ``objects_per_candidate``."""
        k = len(self.candidates)
        matched = self.matched
        return {
            "recall": len(matched) / len(self.objects) if self.objects else 0.0,
            "precision": len(matched) / k if k else 0.0,
            "iou": float(np.mean([c.iou for c in matched])) if matched else 0.0,
            "objects_per_candidate": float(np.mean([c.objects_per_candidate for c in self.candidates])) if k else 0.0,
        }


def mask_scores(mask, truth) -> dict[str, float]:
    """Precision, recall and IoU of one ``mask`` against the ``truth`` (both H x W bool; module
    docstring's equations, 0 where a denominator is empty)."""
    m, t = np.asarray(mask, bool), np.asarray(truth, bool)
    if m.shape != t.shape:
        raise ValueError(f"mask and truth must have one shape, got {m.shape} and {t.shape}")
    inter, nm, nt = float(np.count_nonzero(m & t)), np.count_nonzero(m), np.count_nonzero(t)
    union = np.count_nonzero(m | t)
    return {
        "precision": inter / nm if nm else 0.0,
        "recall": inter / nt if nt else 0.0,
        "iou": inter / union if union else 0.0,
    }


def candidates(
    source,
    bodies: Sequence[int] | None = None,
    params: TabletopParams | None = None,
    seed: int = 0,
    *,
    min_iou: float = MIN_IOU,
) -> SceneCandidates:
    """Segment a look and match its candidates to the scene's objects (module docstring).

    Parameters
    ----------
    source
        A :class:`SceneLook` (its image and bodies) or a :class:`~recoglib.sim.camera.CameraImage`.
    bodies
        The scene objects' body ids (default: the look's); empty: segment without matching.
    params
        The table-top pipeline's :class:`~recoglib.tabletop.TabletopParams` (default: its defaults).
    seed
        RANSAC's seed.
    min_iou
        The least IoU of a match, in (0, 1].

    Returns
    -------
    SceneCandidates
        With ``failure`` ``no_table_plane`` (and no candidates) when no table was found.
    """
    if isinstance(source, SceneLook):
        image = source.image
        bodies = source.bodies if bodies is None else bodies
    elif isinstance(source, CameraImage) or (hasattr(source, "points_world") and hasattr(source, "valid")):
        image = source  # a CameraImage, or anything that offers what the table-top pipeline reads
    else:
        raise ValueError(f"source must be a SceneLook or a CameraImage, got {type(source).__name__}")
    bodies = [int(b) for b in (bodies or ())]
    params = TabletopParams() if params is None else params
    min_iou = real("min_iou", min_iou, low=0.0, high=1.0, low_open=True)
    try:
        seg = segment_tabletop(image, params, seed=seed)
    except NoTableError as err:
        rows = [
            {
                "object": i,
                "body": b,
                "true_pixels": int(np.count_nonzero(image.valid & (image.segmentation == b))),
                "candidate": -1,
                "found_pixels": 0,
                "precision": 0.0,
                "recall": 0.0,
                "iou": 0.0,
                "matched": False,
            }
            for i, b in enumerate(bodies)
        ]
        return SceneCandidates((), tuple(rows), image, None, err.failure, min_iou)
    overlaps = pixel_overlaps(seg, image, bodies)
    rows = [
        {"object": i, **r, "matched": r["candidate"] >= 0 and r["iou"] >= min_iou}
        for i, r in enumerate(overlaps.scores())
    ]
    partner = {r["candidate"]: r for r in rows if r["candidate"] >= 0}
    per, majority = overlaps.objects_per_candidate(OBJECT_SHARE), overlaps.majority()
    cands = []
    for k, obj in enumerate(seg.objects):
        r = partner.get(k)
        cands.append(
            Candidate(
                index=k,
                mask=seg.mask(k),
                points=obj.points,
                colours=obj.colours,
                centroid=obj.centroid,
                object=-1 if r is None else r["object"],
                matched=bool(r is not None and r["matched"]),
                precision=0.0 if r is None else r["precision"],
                recall=0.0 if r is None else r["recall"],
                iou=0.0 if r is None else r["iou"],
                objects_per_candidate=int(per[k]),
                majority=int(majority[k]),
            )
        )
    return SceneCandidates(tuple(cands), tuple(rows), image, seg, None, min_iou)


# ------------------------------------------------------------------------------ selection policies


def _nearest_optical_axis(found: SceneCandidates) -> Candidate | None:
    """The candidate whose centroid lies nearest the look's optical axis (the fixated object)."""
    if not found.candidates:
        return None
    T = found.image.T_world_cam
    cam, axis = T[:3, 3], T[:3, 2]
    c = np.array([o.centroid for o in found.candidates]) - cam
    off_axis = np.linalg.norm(c - (c @ axis)[:, None] * axis[None, :], axis=1)
    return found.candidates[int(np.argmin(off_axis))]


def _nearest_point(found: SceneCandidates, point, max_offset: float) -> Candidate | None:
    """The candidate whose centroid lies nearest ``point`` (m, table x and y), None beyond ``max_offset`` (m)."""
    p = as_vector(point, 2, "point")
    max_offset = real("max_offset", max_offset, unit="m", low=0.0, high=1.0, low_open=True)
    if not found.candidates:
        return None
    d = np.linalg.norm(np.array([c.centroid[:2] for c in found.candidates]) - p, axis=1)
    k = int(np.argmin(d))
    return found.candidates[k] if d[k] <= max_offset else None


def _highest_score(found: SceneCandidates, scores) -> Candidate | None:
    """The candidate of highest ``scores`` (one a candidate, in their order), the first on a tie."""
    s = np.asarray(scores, dtype=float)
    if s.shape != (len(found.candidates),) or not np.all(np.isfinite(s)):
        raise ValueError(f"scores must hold one finite number per candidate ({len(found.candidates)}), got {s.shape}")
    return found.candidates[int(np.argmax(s))] if len(s) else None


POLICIES = {
    "nearest_optical_axis": _nearest_optical_axis,
    "nearest_point": _nearest_point,
    "highest_score": _highest_score,
}
"""The selection policies of :func:`select` by name (module docstring)."""


def select(found: SceneCandidates, policy: str, **options) -> Candidate | None:
    """The candidate of ``found`` that the selection ``policy`` picks (a name of :data:`POLICIES`),
    None when it picks none: ``"nearest_optical_axis"`` (no options), ``"nearest_point"``
    (``point``: table x and y in m, ``max_offset`` in m) or ``"highest_score"`` (``scores``: one
    number per candidate, e.g. the capstone's grasp order; the first on a tie)."""
    if not isinstance(found, SceneCandidates):
        raise ValueError(f"found must be the SceneCandidates of candidates(), got {type(found).__name__}")
    fn = POLICIES[choice("policy", policy, sorted(POLICIES))]
    try:
        inspect.signature(fn).bind(found, **options)
    except TypeError as err:
        raise ValueError(f"policy {policy!r} takes other options than {sorted(options)}: {err}") from None
    return fn(found, **options)


def _pybullet():
    """pybullet, imported after :mod:`recoglib.sim` (imported above), which silences its banner."""
    import pybullet

    return pybullet
