"""Grasp transfer to scene objects by category (Madry et al. 2012, Sec. IV-E 1-2, Figs. 12-13).

The network's ``pos`` lives in the object frame of the database models, divided by the model's
largest dimension (:mod:`recoglib.tasknet.grasps`). To use it on an object seen in a scene, the
object's cloud is filtered (statistical outlier removal), its *minimum bounding sphere* found
(:func:`minimum_bounding_sphere`), and, as in the paper, the sphere's diameter is taken as the
object's largest dimension and its centre as the object's centre; the orientation is assumed
known. Points are sampled on an ellipsoid centred on the object (:func:`ellipsoid_points`;
semi-axes from the category's grasp positions in the database, :func:`pos_ellipsoid`), each is given the
state of ``pos`` it falls into, and its likelihood as a grasp position is
``P(pos = state | obcl, task)`` (:func:`grasp_map`). Points behind the object, which the camera
does not see, get a likelihood as well: the map needs no model of the hidden side.

Which object first: :func:`grasp_order` ranks the scene's objects for a task by the paper's
``P(obcl, task) x C``, with ``obcl`` the category the categoriser assigns to the object and ``C``
the *scalar* confidence of that assignment, eq. 1's margin ``C(x) = D_{j*}(x) - max_{j != j*}
D_j(x)`` (for the integrated categoriser of chapter 8, the margin on the logarithms of eq. 2's
supports, :func:`margin_confidence`): the score of an object is ``P(obcl = j*, task) C``.
:func:`grasp_order_vector` is a variant, not the paper's: it weighs every category by eq. 2's
support vector ``S`` of the object, ``sum_c P(obcl = c, task) S_c``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from recoglib.tasknet.discretise import Discretiser
from recoglib.tasknet.grasps import FEATURE_COLUMNS, object_to_world
from recoglib.tasknet.labels import TASKS
from recoglib.tasknet.models import TASKNET_CATEGORIES
from recoglib.tasknet.network import TaskNetwork

__all__ = [
    "GraspMap",
    "ellipsoid_points",
    "filter_cloud",
    "grasp_map",
    "grasp_order",
    "grasp_order_vector",
    "margin_confidence",
    "minimum_bounding_sphere",
    "pos_ellipsoid",
    "size_confidence",
]


def minimum_bounding_sphere(points, iterations: int = 2000) -> tuple[np.ndarray, float]:
    """Centre and radius (m) of the minimum sphere enclosing ``points`` (N x 3).

    Badoiu-Clarkson iteration: from the centroid, move the centre toward the farthest point by
    ``1 / (k + 1)`` of the way at step ``k``; after ``k`` steps the radius is within a factor
    ``1 + 1/sqrt(k)`` of the optimum. The radius returned is the distance to the farthest point,
    so the sphere encloses every point.

    The squared distances of a step are summed over the three coordinate columns into one
    buffer, ``(dx^2 + dy^2) + dz^2``: the same additions, in the same order, as
    ``((pts - c) ** 2).sum(1)``, without its slow reduction over rows of three
    (``benchmarks/bench_grasp_map.py``).
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 1:
        raise ValueError(f"points must be an (N, 3) array with N >= 1, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("points must be finite")
    if not (isinstance(iterations, int | np.integer) and iterations >= 0):
        raise ValueError(f"iterations must be a non-negative integer, got {iterations!r}")
    c = pts.mean(0)
    columns = [np.ascontiguousarray(pts[:, j]) for j in range(3)]
    d2, term = np.empty(len(pts)), np.empty(len(pts))
    for k in range(1, iterations + 1):
        np.square(np.subtract(columns[0], c[0], out=d2), out=d2)
        for j in (1, 2):
            d2 += np.square(np.subtract(columns[j], c[j], out=term), out=term)
        far = pts[np.argmax(d2)]
        c = c + (far - c) / (k + 1)
    return c, float(np.sqrt(((pts - c) ** 2).sum(1).max()))


def filter_cloud(points, neighbours: int = 20, std_ratio: float = 2.0) -> np.ndarray:
    """Statistical outlier removal (as PCL's and Open3D's): drop the points whose mean distance
    to their ``neighbours`` nearest points exceeds the cloud's mean of it by ``std_ratio``
    standard deviations."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) <= neighbours:
        raise ValueError(f"points must be an (N, 3) array with N > {neighbours}, got shape {pts.shape}")
    d, _ = cKDTree(pts).query(pts, k=neighbours + 1)
    m = d[:, 1:].mean(1)
    return pts[m <= m.mean() + std_ratio * m.std()]


def ellipsoid_points(n: int, semi_axes, centre=(0.0, 0.0, 0.0)) -> np.ndarray:
    """``n`` points spread evenly over an axis-aligned ellipsoid (a Fibonacci lattice on the unit
    sphere, scaled by ``semi_axes``)."""
    a = np.asarray(semi_axes, dtype=float)
    if n < 1 or a.shape != (3,) or not np.all(a > 0):
        raise ValueError(f"need n >= 1 and three positive semi-axes, got n={n}, semi_axes={semi_axes!r}")
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z**2)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1) * a + np.asarray(centre, dtype=float)


def pos_ellipsoid(grasps: pd.DataFrame, category: str, quantile: float = 0.9) -> np.ndarray:
    """Semi-axes of the ellipsoid of ``category``'s grasp positions (normalised object frame,
    centred on the object): per axis the ``quantile`` of the absolute ``pos`` coordinate over the
    category's stable grasps (at least 0.3)."""
    if category not in TASKNET_CATEGORIES:
        raise ValueError(f"unknown category {category!r}; expected one of {list(TASKNET_CATEGORIES)}")
    g = grasps[(grasps["category"] == category) & grasps["lifted"].astype(bool)]
    if g.empty:
        raise ValueError(f"no stable grasps of category {category!r} in the table")
    pos = g[list(FEATURE_COLUMNS["pos"])].to_numpy(dtype=float)
    return np.maximum(np.quantile(np.abs(pos), quantile, axis=0), 0.3)


@dataclass(frozen=True)
class GraspMap:
    """A grasp likelihood map: sample points (world, m), their ``pos`` states and likelihoods
    ``P(pos | obcl, task)``; the object's estimated centre and largest dimension."""

    points: np.ndarray
    states: np.ndarray
    likelihood: np.ndarray
    centre: np.ndarray
    diameter: float
    category: str
    task: str


def grasp_map(
    net: TaskNetwork,
    disc: Discretiser,
    grasps: pd.DataFrame,
    category: str,
    task: str,
    cloud,
    R_world_obj=None,
    n: int = 400,
    joint: bool = False,
) -> GraspMap:
    """The grasp map of a scene object of ``category`` for ``task`` from its (filtered) cloud.

    Size and position: the minimum bounding sphere of ``cloud`` (diameter = largest dimension);
    ``R_world_obj`` the object's known orientation (identity: upright, as the models). With
    ``joint`` the likelihood is ``P(pos, obcl | task) = P(pos | obcl, task) P(obcl | task)``, which
    also weighs how well the category affords the task (for maps of whole scenes).
    """
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {list(TASKS)}")
    semi = pos_ellipsoid(grasps, category)
    centre, radius = minimum_bounding_sphere(cloud)
    T = np.eye(4)
    T[:3, :3] = np.eye(3) if R_world_obj is None else np.asarray(R_world_obj, dtype=float)
    T[:3, 3] = centre
    local = ellipsoid_points(n, semi)
    states = disc.states_of("pos", local)
    p = net.query(["pos"], {"obcl": category, "task": task})
    if joint:
        p = p * net.distribution("obcl", {"task": task})[category]
    return GraspMap(
        points=object_to_world(local, T, 2 * radius),
        states=states,
        likelihood=p[states],
        centre=centre,
        diameter=2 * radius,
        category=category,
        task=task,
    )


def _p_obcl_task(net: TaskNetwork, task: str) -> np.ndarray:
    """``P(obcl = c, task)`` for every category ``c`` of :data:`TASKNET_CATEGORIES`, in that order."""
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {list(TASKS)}")
    joint = net.query(["obcl", "task"])  # P(obcl, task)
    cats = net.state_names["obcl"]
    p = joint[:, net.state_names["task"].index(task)]
    return np.array([p[cats.index(c)] for c in TASKNET_CATEGORIES])


def margin_confidence(supports) -> np.ndarray:
    """Eq. 1's scalar confidence of each row of ``supports`` (n x M, M >= 2, every entry > 0):
    the margin of the best category over the runner-up on the supports' natural logarithms,
    ``log S_{j*} - max_{j != j*} log S_j`` (nats, >= 0), as the chapter-8 categoriser's
    confidence (:meth:`recoglib.cues.CueCategoriser.confidence`). A zero support is taken as
    ``1e-300``, so a one-hot row has a large but finite margin."""
    S = np.atleast_2d(np.asarray(supports, dtype=float))
    if S.ndim != 2 or S.shape[1] < 2 or not np.all(np.isfinite(S)) or np.any(S < 0):
        raise ValueError(f"supports must be non-negative and finite, shape (n, M >= 2), got shape {S.shape}")
    top2 = np.sort(np.log(np.maximum(S, 1e-300)), axis=1)[:, -2:]
    return top2[:, 1] - top2[:, 0]


def grasp_order(net: TaskNetwork, categories, confidence, task: str) -> tuple[np.ndarray, np.ndarray]:
    """The paper's grasp order for ``task`` (Sec. IV-E 2): indices of the objects, best first, and
    their scores ``P(obcl = k_i, task) . C_i``, with ``categories`` the category ``k_i`` the
    categoriser assigns to object ``i`` and ``confidence`` its scalar eq. 1 confidence ``C_i``
    (>= 0; :func:`margin_confidence`). A category the network does not know (not in
    :data:`TASKNET_CATEGORIES`, e.g. :data:`recoglib.evaluation.UNKNOWN`) has ``P = 0``. Ties keep the
    objects' order."""
    p = _p_obcl_task(net, task)
    k = np.asarray(categories, dtype=object).ravel()
    C = np.asarray(confidence, dtype=float).ravel()
    if k.shape != C.shape:
        raise ValueError(f"categories and confidence must be one per object, got {k.shape} and {C.shape}")
    if not np.all(np.isfinite(C)) or np.any(C < 0):
        raise ValueError(f"confidence must be finite and >= 0 (eq. 1's margin), got {C.tolist()}")
    score = np.array([p[TASKNET_CATEGORIES.index(c)] if c in TASKNET_CATEGORIES else 0.0 for c in k]) * C
    return np.argsort(-score, kind="stable"), score


def grasp_order_vector(net: TaskNetwork, supports, task: str) -> tuple[np.ndarray, np.ndarray]:
    """A variant of :func:`grasp_order`, not the paper's: the scores ``sum_c P(obcl = c, task) S_c``
    of every object (rows of ``supports``, n x 7, in :data:`TASKNET_CATEGORIES` order, each eq. 2's
    support vector or another non-negative confidence vector), and the indices best first."""
    p = _p_obcl_task(net, task)
    C = np.atleast_2d(np.asarray(supports, dtype=float))
    if C.shape[1] != len(TASKNET_CATEGORIES) or not np.all(np.isfinite(C)) or np.any(C < 0):
        raise ValueError(f"supports must be non-negative, shape (n, {len(TASKNET_CATEGORIES)}), got shape {C.shape}")
    score = C @ p
    return np.argsort(-score, kind="stable"), score


def size_confidence(net: TaskNetwork, disc: Discretiser, cloud) -> np.ndarray:
    """A confidence vector over :data:`TASKNET_CATEGORIES` from an object's size alone:
    ``P(obcl | size = s)`` by the network, ``s`` the state of the cloud's axis-aligned extents
    (world axes; the objects stand in the models' orientation)."""
    pts = np.asarray(cloud, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
        raise ValueError(f"cloud must be an (N, 3) array with N >= 2, got shape {pts.shape}")
    s = int(disc.states_of("size", np.ptp(pts, axis=0)[None])[0])
    p = net.query(["obcl"], {"size": s})
    cats = net.state_names["obcl"]
    return np.array([p[cats.index(c)] for c in TASKNET_CATEGORIES])
