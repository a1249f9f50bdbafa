"""The object models of the grasp database and their box approximation (Madry et al. 2012, Sec. IV-E).

The paper's task-constraint network was trained on synthetic models of seven categories, four
shapes per category scaled to two sizes, each approximated by boxes with the BADGr toolbox
(Huebner 2012) on which grasps were planned. Here the shapes come from the rig's household
category generators (:mod:`recoglib.sim.shapes`): four seeded instances per category, each at
two scale factors (:data:`SIZE_FACTORS`).

Box decomposition (in the spirit of BADGr). Points sampled uniformly over the model's surface
(:func:`surface_samples`, object frame) start in one axis-aligned bounding box. A box is split
by a plane perpendicular to one of its axes: for every axis and every candidate cut (planes at 5
%, 10 %, ..., 95 % of the box's length along it), the points on each side get their own bounding
box, and the cut's *gain* is the fraction of volume it removes, ``g = 1 - (V_1 + V_2) / V``. The
box with the best cut is split while the gain is at least ``min_gain`` and both sides keep
``min_fraction`` of the box's points, up to ``max_boxes`` boxes. BADGr fits minimum-volume
oriented boxes; the models here stand in their natural pose with their axes along the object
frame's, so axis-aligned boxes suffice."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

import recoglib
from recoglib.sim.generators import GENERATORS, register_generator
from recoglib.sim.mesh import Mesh
from recoglib.sim.objects import MeshSpec, ObjectSpec, category_instance

__all__ = [
    "TASKNET_CATEGORIES",
    "SHAPES_PER_CATEGORY",
    "SIZE_FACTORS",
    "Box",
    "BoxParams",
    "GraspModel",
    "box_decomposition",
    "database_models",
    "grasp_model",
    "surface_samples",
]

TASKNET_CATEGORIES: tuple[str, ...] = ("ball", "bottle", "box", "car", "mug", "screwdriver", "toilet_paper")
"""The seven object categories (``obcl``), labels of :data:`recoglib.sim.shapes.HOUSEHOLD`: the
ones of the paper's Fig. 13 discussion (mug, bottle, screwdriver, car, ball) and two that afford
only hand-over (a box, and a toilet roll, shaped like a mug without its use)."""

SIZE_FACTORS: tuple[float, float] = (0.8, 1.2)
"""The two sizes of every shape: scale factors applied to the generated instance."""

SHAPES_PER_CATEGORY = 4
"""Shapes (seeded instances) per category, as in the paper."""


@register_generator("scaled_category")
def scaled_category(base: str, factor: float, seed: int = 0) -> Mesh:
    """The mesh of generator ``base`` drawn with ``seed``, scaled uniformly by ``factor``."""
    if base not in GENERATORS:
        raise ValueError(f"unknown mesh generator {base!r}")
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"scale factor must be positive, got {float(factor)}")
    return GENERATORS[base](seed=seed).scaled(float(factor))


@dataclass(frozen=True)
class BoxParams:
    """Parameters of :func:`box_decomposition`.

    ``max_boxes``: at most this many boxes; ``min_gain``: a split must remove at least this
    fraction of its box's volume; ``min_fraction``: each side of a split keeps at least this
    fraction of the box's points; ``quantiles``: number of candidate cuts per axis.
    """

    max_boxes: int = 3
    min_gain: float = 0.15
    min_fraction: float = 0.08
    quantiles: int = 19

    def __post_init__(self):
        if self.max_boxes < 1:
            raise ValueError(f"max_boxes must be at least 1, got {self.max_boxes}")
        if not 0 < self.min_gain < 1:
            raise ValueError(f"min_gain must be in (0, 1), got {float(self.min_gain)}")
        if not 0 < self.min_fraction < 0.5:
            raise ValueError(f"min_fraction must be in (0, 0.5), got {float(self.min_fraction)}")
        if self.quantiles < 1:
            raise ValueError(f"quantiles must be at least 1, got {self.quantiles}")


@dataclass(frozen=True)
class Box:
    """An axis-aligned box in the object frame: corners ``lo``, ``hi`` (m) and its point count."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    n_points: int

    @property
    def centre(self) -> np.ndarray:
        """Centre of the box (m, object frame)."""
        return (np.asarray(self.lo) + np.asarray(self.hi)) / 2

    @property
    def extents(self) -> np.ndarray:
        """Size of the box along x, y and z (m)."""
        return np.asarray(self.hi) - np.asarray(self.lo)

    @property
    def volume(self) -> float:
        """Volume of the box (m^3)."""
        return float(np.prod(self.extents))

    def contains(self, points, inflate: float = 0.0) -> np.ndarray:
        """Per point of ``points`` (..., 3), whether it is in the box grown by ``inflate`` (m) on every side."""
        pts = np.asarray(points, dtype=float)
        return np.all((pts >= np.asarray(self.lo) - inflate) & (pts <= np.asarray(self.hi) + inflate), axis=-1)


def _bbox(points: np.ndarray) -> Box:
    return Box(tuple(float(v) for v in points.min(0)), tuple(float(v) for v in points.max(0)), len(points))


def _best_cut(points: np.ndarray, params: BoxParams):
    """(gain, axis, value) of the best cut of the box around ``points`` (None if none qualifies)."""
    box = _bbox(points)
    vol = max(box.volume, 1e-12)
    n = len(points)
    fr = np.linspace(0, 1, params.quantiles + 2)[1:-1]
    best = None
    for axis in range(3):
        x = points[:, axis]
        cuts = box.lo[axis] + fr * (box.hi[axis] - box.lo[axis])
        left = x[None, :] <= cuts[:, None]  # (C, N)
        nl = left.sum(1)
        ok = (nl >= params.min_fraction * n) & (n - nl >= params.min_fraction * n)
        for c in np.flatnonzero(ok):
            a, b = points[left[c]], points[~left[c]]
            gain = 1 - (np.prod(np.ptp(a, 0)) + np.prod(np.ptp(b, 0))) / vol
            if best is None or gain > best[0]:
                best = (float(gain), axis, float(cuts[c]))
    return best


def box_decomposition(points, params: BoxParams = BoxParams()) -> tuple[Box, ...]:
    """Approximate a point set (N x 3, object frame) by at most ``params.max_boxes`` boxes.

    Greedy splitting by volume gain, see the module docstring. Returns the boxes, largest
    point count first.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 10:
        raise ValueError(f"points must be an (N, 3) array with N >= 10, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("points must be finite")
    groups = [pts]
    while len(groups) < params.max_boxes:
        cuts = [_best_cut(g, params) for g in groups]
        gains = [c[0] if c is not None else -np.inf for c in cuts]
        i = int(np.argmax(gains))
        if gains[i] < params.min_gain:
            break
        _, axis, value = cuts[i]
        g = groups.pop(i)
        groups += [g[g[:, axis] <= value], g[g[:, axis] > value]]
    boxes = [_bbox(g) for g in groups]
    return tuple(sorted(boxes, key=lambda b: -b.n_points))


@dataclass(frozen=True)
class GraspModel:
    """One object model of the database: its spec, category, shape index, size factor and boxes.

    The *object frame* of the database has its origin at the centre of the model's bounding
    box and its axes along the spec's (z up); ``boxes`` are in that frame. ``opening`` is, for
    containers (mug, bottle), the radius (m) of the opening at the top; ``handle`` the index in
    ``boxes`` of the part a tool is held by (the screwdriver's thickest box), else None.
    """

    spec: ObjectSpec
    category: str
    shape: int
    factor: float
    extents: tuple[float, float, float]
    boxes: tuple[Box, ...]
    opening: float | None
    handle: int | None

    @property
    def key(self) -> str:
        """The model's name ``<category>_<shape>_<size>``: size ``small``/``large``, or ``x<factor>`` otherwise."""
        size = {SIZE_FACTORS[0]: "small", SIZE_FACTORS[1]: "large"}.get(self.factor, f"x{self.factor:g}")
        return f"{self.category}_{self.shape}_{size}"

    @property
    def offset(self) -> np.ndarray:
        """The bounding-box centre in the spec's own frame (m): spec frame = object frame + offset."""
        lo, hi = np.asarray(self.spec.local_bounds)
        return (lo + hi) / 2


def surface_samples(mesh: Mesh, n: int = 4000, seed: int = 0) -> np.ndarray:
    """``n`` points drawn uniformly over the surface of ``mesh`` (area-weighted triangles, uniform
    barycentric coordinates), seeded."""
    if n < 1:
        raise ValueError(f"number of samples must be positive, got {n}")
    g = recoglib.rng(seed)
    v = np.asarray(mesh.vertices, dtype=float)
    tri = v[np.asarray(mesh.faces)]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    k = g.choice(len(tri), size=n, p=area / area.sum())
    r1, r2 = g.random(n), g.random(n)
    s1 = np.sqrt(r1)
    w = np.stack([1 - s1, s1 * (1 - r2), s1 * r2], 1)
    return np.einsum("nk,nkd->nd", w, tri[k])


def _opening_radius(v: np.ndarray) -> float:
    """Radius of a container's top opening, taken at the outer edge of the rim: the largest distance
    from the axis of the vertices within 4 mm of the top (at least 5 mm). The opening check casts
    its rays within 0.7 of this radius (:func:`recoglib.tasknet.grasps.execute_grasp`)."""
    top = v[v[:, 2] > v[:, 2].max() - 0.004]
    r = np.hypot(top[:, 0], top[:, 1])
    return float(max(r.max(), 0.005))


@lru_cache(maxsize=256)
def grasp_model(category: str, shape: int, factor: float, seed: int = 0, params: BoxParams = BoxParams()) -> GraspModel:
    """The database model of ``category`` (one of :data:`TASKNET_CATEGORIES`), shape ``shape`` at scale ``factor``.

    A model is a deterministic function of its arguments and immutable (frozen dataclasses and
    tuples), so each is built once per process and shared: the opening rule
    (:func:`recoglib.tasknet.opening.covers_opening_planned`) asks for a candidate's database
    model once per candidate grasp, some two hundred times for one mug
    (``benchmarks/bench_opening_rule.py`` times it)."""
    if category not in TASKNET_CATEGORIES:
        raise ValueError(f"unknown category {category!r}; expected one of {list(TASKNET_CATEGORIES)}")
    base = category_instance("household", category, int(shape), seed)
    mesh = MeshSpec("scaled_category", {"base": base.mesh.generator, "factor": float(factor)}, base.mesh.seed)
    spec = dataclasses.replace(base, name=f"{base.name}_x{factor:g}", mesh=mesh)
    lo, hi = np.asarray(spec.local_bounds)
    centre = (lo + hi) / 2
    v = np.asarray(spec.geometry.vertices) - centre
    boxes = box_decomposition(surface_samples(spec.geometry, seed=seed) - centre, params)
    opening = None
    if category in ("mug", "bottle"):
        axis_v = v[np.hypot(v[:, 0] - (boxes[0].centre[0]), v[:, 1] - boxes[0].centre[1]) < 0.08]
        opening = _opening_radius(axis_v - np.array([boxes[0].centre[0], boxes[0].centre[1], 0.0]))
    handle = None
    if category == "screwdriver" and len(boxes) > 1:
        cross = [np.prod(np.sort(b.extents)[:2]) for b in boxes]
        handle = int(np.argmax(cross))
    return GraspModel(
        spec=spec,
        category=category,
        shape=int(shape),
        factor=float(factor),
        extents=tuple(float(x) for x in hi - lo),
        boxes=boxes,
        opening=opening,
        handle=handle,
    )


def database_models(seed: int = 0, params: BoxParams = BoxParams()) -> list[GraspModel]:
    """All models of the database: every category x :data:`SHAPES_PER_CATEGORY` shapes x two sizes."""
    return [
        grasp_model(c, k, f, seed, params)
        for c in TASKNET_CATEGORIES
        for k in range(SHAPES_PER_CATEGORY)
        for f in SIZE_FACTORS
    ]
