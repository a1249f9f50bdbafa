"""Grasps planned on a model's boxes, executed by the BarrettHand on the PA10, and the grasp
features of Madry et al. (2012), Table I.

Candidates. For every box of a model's decomposition (:mod:`recoglib.tasknet.models`) that is at
least :attr:`GraspParams.min_part` thick, the hand approaches each face but the bottom one, along
the face's inward normal: from the top (``+z`` face) with the preshapes of :attr:`GraspParams.top_spreads_deg` (the
two opposed-finger preshape, spread 0, the tripod, spread 60 deg, and between them spread 30
deg), and from the four sides, tilted down by each of :attr:`GraspParams.side_elevations_deg`
(a horizontal hand would strike the table beside objects this low), with the opposed preshape
(a spread finger would point at the table). A box longer than
:attr:`GraspParams.split_length` across the approach is targeted at its two halves as well, so
that a long part (a screwdriver's handle and shaft) is grasped at several positions.

Execution. Each grasp runs in a fresh :class:`recoglib.sim.Rig` (so its outcome depends on the
grasp alone and can be re-executed exactly): the model is placed on the table at
:attr:`GraspParams.xy`, turned about the vertical so that the approached face looks along the
approach (side grasps: the approach's azimuth is the first of :attr:`GraspParams.azimuths_deg`,
from the robot's radial direction, that the arm reaches) and grasped with
:meth:`Rig.grasp_lift_weigh` on the box (``geometry=``), with the preshape's spread. Stability
is judged as the rig judges a lift: the object rose with the hand (at least half of the 10 cm
lift), touches nothing but the hand, slid by at most 5 mm in the hand over the measurement
window and at least two fingers touch it. The settling and measuring times are shortened
(:class:`GraspParams`) since no weight is wanted; the object is left in the hand
(``place_back=False``) and the features are read there.

Features (object frame: origin at the model's bounding-box centre, axes the model's; lengths
divided by the model's largest dimension ``D`` where noted, so that they transfer to objects of
other sizes):

- ``size`` (3): the model's extents (m).
- ``dir`` (4): the palm orientation in the object frame as a unit quaternion ``(x, y, z, w)``,
  sign fixed by ``w >= 0``.
- ``pos`` (3): the palm origin in the object frame, divided by ``D``.
- ``fcon`` (7): the final hand joint angles (rad): spread, three proximal, three distal. The
  paper's hand (Armar's) has 11 joints, the BarrettHand 7.
- ``pshcv`` (3): the grasped box's extents along the approach, the closing direction and the
  third palm axis (m).
- ``coc`` (3): the mean of the hand-object contact points in the object frame, divided by ``D``.
- ``fvol`` (1): the fraction of the model's boxes' volume left free by the hand: grid points
  inside the boxes not within :attr:`GraspParams.hand_margin` of a hand link's bounding box.

Also stored: the candidate's ``spread_deg`` and ``elevation_deg`` (the approach's downward
tilt; 90 from the top) and, for the task rules (:mod:`recoglib.tasknet.labels`): the object's
tilt from upright after the lift, whether the hand covers a container's opening and whether the
contacts lie on a tool's handle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

import recoglib
from recoglib.sim import Rig
from recoglib.sim.grasp import ObjectGeometry, WeighTiming
from recoglib.sim.hand import FINGERS
from recoglib.sim.kinematics import transform
from recoglib.tasknet.models import GraspModel

__all__ = [
    "FEATURE_COLUMNS",
    "GraspCandidate",
    "GraspParams",
    "TASK_GRASP_TIMING",
    "execute_grasp",
    "grasp_candidates",
    "object_to_world",
    "world_to_object",
    "yaw_for_face",
]

FEATURE_COLUMNS: dict[str, tuple[str, ...]] = {
    "size": ("size_x", "size_y", "size_z"),
    "dir": ("dir_x", "dir_y", "dir_z", "dir_w"),
    "pos": ("pos_x", "pos_y", "pos_z"),
    "fcon": tuple(f"fcon_{k}" for k in range(7)),
    "pshcv": ("pshcv_0", "pshcv_1", "pshcv_2"),
    "coc": ("coc_x", "coc_y", "coc_z"),
    "fvol": ("fvol",),
}
"""The columns of every multivariate feature of Table I in the grasp table."""

_FACES = {
    "top": (0.0, 0.0, 1.0),
    "+x": (1.0, 0.0, 0.0),
    "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0),
    "-y": (0.0, -1.0, 0.0),
}


TASK_GRASP_TIMING = WeighTiming(settle=0.3, window=0.2, max_settle=0.5)
"""The database grasps' lean weighing timings (s): 0.3 s to settle, up to 0.5 s more, a 0.2 s
window. The grasp table records whether the object came up and how the hand holds it, not its mass,
so the rig's longer default (:data:`recoglib.sim.grasp.DEFAULT_TIMING`) would only cost time
(``benchmarks/bench_tasknet_grasp.py`` times the two)."""


@dataclass(frozen=True)
class GraspParams:
    """Parameters of grasp generation and execution.

    ``xy``: table position of the model (m); ``side_elevations_deg``: downward tilts (deg) of
    side approaches, one candidate each; ``top_spreads_deg``: the hand's spreads (deg) of top
    approaches, one candidate each; ``azimuths_deg``: the world azimuths tried for side approaches, from the radial
    direction, in order; ``min_part``: boxes thinner than this (m) across
    both non-long axes are not grasped; ``split_length``: boxes longer than this (m) across the
    approach are also grasped at their two halves; ``max_per_model``: at most this many
    candidates per model (a seeded subset); ``timing``: the rig's settling, measuring and extra
    settling times (:class:`~recoglib.sim.grasp.WeighTiming`, default :data:`TASK_GRASP_TIMING`);
    ``hand_margin``: distance (m) from a hand link's bounding box within which the object's volume
    counts as covered (``fvol``).
    """

    xy: tuple[float, float] = (0.6, 0.0)
    side_elevations_deg: tuple[float, ...] = (45.0, 30.0)
    top_spreads_deg: tuple[float, ...] = (0.0, 30.0, 60.0)
    azimuths_deg: tuple[float, ...] = (90.0, -90.0, 0.0)
    min_part: float = 0.008
    split_length: float = 0.1
    max_per_model: int = 36
    timing: WeighTiming = TASK_GRASP_TIMING
    hand_margin: float = 0.01

    def __post_init__(self):
        if not isinstance(self.timing, WeighTiming):
            raise ValueError(f"timing must be a WeighTiming, got {type(self.timing).__name__}")
        for name in ("min_part", "split_length", "hand_margin"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {float(getattr(self, name))}")
        if self.max_per_model < 1:
            raise ValueError(f"max_per_model must be at least 1, got {self.max_per_model}")
        if not self.side_elevations_deg or not all(0 < e < 90 for e in self.side_elevations_deg):
            got = [float(e) for e in self.side_elevations_deg]
            raise ValueError(f"side elevations must be in (0, 90) deg, got {got}")
        if not self.top_spreads_deg or not all(0 <= s <= 180 for s in self.top_spreads_deg):
            got = [float(s) for s in self.top_spreads_deg]
            raise ValueError(f"top spreads must be in [0, 180] deg, got {got}")


@dataclass(frozen=True)
class GraspCandidate:
    """A grasp planned on a box: ``box`` index, approached ``face``, target centre and extents of
    the (possibly halved) box in the object frame, the hand's ``spread`` (rad) and, for side
    approaches, the approach's downward tilt ``elevation_deg`` (ignored from the top)."""

    box: int
    face: str
    centre: tuple[float, float, float]
    extents: tuple[float, float, float]
    spread: float
    elevation_deg: float = 45.0

    @property
    def label(self) -> str:
        """A short name: box, face, centre (m, object x and y), spread (deg) and, from the side, elevation (deg)."""
        tilt = "" if self.face == "top" else f"/e{self.elevation_deg:.0f}"
        at = f"{self.centre[0]:+.3f},{self.centre[1]:+.3f}"
        return f"b{self.box}{self.face}@{at}/s{np.degrees(self.spread):.0f}{tilt}"


def grasp_candidates(model: GraspModel, params: GraspParams = GraspParams(), seed: int = 0) -> list[GraspCandidate]:
    """The grasp candidates of ``model`` (module docstring), at most ``params.max_per_model``."""
    out = []
    for i, box in enumerate(model.boxes):
        e, c = box.extents, box.centre
        if np.sort(e)[1] < params.min_part:
            continue
        for face, normal in _FACES.items():
            n = np.asarray(normal)
            across = [ax for ax in range(3) if n[ax] == 0]
            targets = [(c, e)]
            for ax in across:
                if ax != 2 and e[ax] > params.split_length:
                    for sign in (-1, 1):
                        cc, ee = c.copy(), e.copy()
                        ee[ax] = e[ax] / 2
                        cc[ax] = c[ax] + sign * e[ax] / 4
                        targets.append((cc, ee))
            if face == "top":
                variants = [(float(np.radians(s)), 45.0) for s in params.top_spreads_deg]
            else:
                variants = [(0.0, float(el)) for el in params.side_elevations_deg]
            for cc, ee in targets:
                for s, el in variants:
                    centre, ext = tuple(float(v) for v in cc), tuple(float(v) for v in ee)
                    out.append(GraspCandidate(i, face, centre, ext, s, el))
    if len(out) > params.max_per_model:
        keep = np.sort(recoglib.rng(seed).choice(len(out), params.max_per_model, replace=False))
        out = [out[k] for k in keep]
    return out


def object_to_world(points, T_world_obj, scale: float = 1.0) -> np.ndarray:
    """World coordinates of object-frame points (N x 3) given the object's pose and ``scale``
    (the factor the stored, size-normalised coordinates are multiplied by: the object's
    largest dimension, m): ``p_w = R (scale * p_o) + t``."""
    pts = np.asarray(points, dtype=float)
    T = np.asarray(T_world_obj, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"object pose must be a finite 4x4 matrix, got shape {T.shape}")
    if pts.shape[-1] != 3:
        raise ValueError(f"points must have 3 coordinates, got shape {pts.shape}")
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"scale must be positive, got {float(scale)}")
    return (scale * pts) @ T[:3, :3].T + T[:3, 3]


def world_to_object(points, T_world_obj, scale: float = 1.0) -> np.ndarray:
    """Inverse of :func:`object_to_world`."""
    pts = np.asarray(points, dtype=float)
    T = np.asarray(T_world_obj, dtype=float)
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"scale must be positive, got {float(scale)}")
    return ((pts - T[:3, 3]) @ T[:3, :3]) / scale


def yaw_for_face(face: str, azimuth: float) -> float:
    """Yaw (rad) that turns the object's face ``face`` to look back along a horizontal approach of
    world azimuth ``azimuth`` (rad), i.e. the face's normal to ``-(cos, sin)`` of it (top: 0)."""
    if face == "top":
        return 0.0
    n = np.asarray(_FACES[face])
    return float(azimuth + np.pi - np.arctan2(n[1], n[0]))


def _hand_boxes(rig: Rig, margin: float) -> np.ndarray:
    """(L, 2, 3) world bounding boxes of the palm and finger links, grown by ``margin``."""
    links = ["palm"] + [f"{f}_{k}" for f in FINGERS for k in ("knuckle", "proximal", "distal")]
    out = []
    for name in links:
        lo, hi = p.getAABB(rig.robot, rig.link_index[name], physicsClientId=rig.client)
        out.append((np.asarray(lo) - margin, np.asarray(hi) + margin))
    return np.asarray(out)


def _in_boxes(points: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    return np.any(np.all((points[:, None] >= boxes[None, :, 0]) & (points[:, None] <= boxes[None, :, 1]), -1), 1)


def execute_grasp(
    model: GraspModel, cand: GraspCandidate, params: GraspParams = GraspParams(), code: bool = False
) -> dict:
    """Execute one grasp candidate in a fresh rig; return its outcome and features as a flat row
    (with ``code``, also the rig's failure code under ``code``: "" when the grasp held; the
    database's rows leave it out)."""
    D = max(model.extents)
    row = {
        "model": model.key,
        "category": model.category,
        "shape": model.shape,
        "factor": model.factor,
        "grasp": cand.label,
        "box": cand.box,
        "face": cand.face,
        "spread_deg": round(float(np.degrees(cand.spread)), 1),
        "elevation_deg": 90.0 if cand.face == "top" else float(cand.elevation_deg),
    }
    radial = float(np.arctan2(params.xy[1], params.xy[0]))
    azimuths = [0.0] if cand.face == "top" else [radial + np.radians(a) for a in params.azimuths_deg]
    el = np.radians(cand.elevation_deg)
    for k, az in enumerate(azimuths):
        rig = Rig()
        obj = rig.add_object(model.spec, params.xy, yaw_rad=yaw_for_face(cand.face, az))
        T0 = rig.geometry(obj).T_world_obj
        part = ObjectGeometry("box", cand.extents, T0 @ transform(None, cand.centre))
        approach = (
            "top" if cand.face == "top" else np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), -np.sin(el)])
        )
        res = rig.grasp_lift_weigh(
            obj,
            approach=approach,
            geometry=part,
            spread=cand.spread,
            timing=params.timing,
            place_back=False,
        )
        if res.failure is None or res.failure.code != "out_of_reach" or k == len(azimuths) - 1:
            break
        rig.close()
    try:
        row["lifted"] = bool(res.lifted)
        # the stored table's ``reason`` is for people: the failure message's headline (the text before
        # its first colon); every decision reads the code, ``res.failure.code``
        row["reason"] = "" if res.failure is None else res.failure.message.split(":")[0]
        if code:
            row["code"] = "" if res.failure is None else res.failure.code
        T = rig.geometry(obj).T_world_obj
        T_op = np.linalg.inv(T) @ rig.palm_pose()
        q = Rotation.from_matrix(T_op[:3, :3]).as_quat()
        q = q if q[3] >= 0 else -q
        fcon = [p.getJointState(rig.robot, rig.joint_index["f1_spread"], physicsClientId=rig.client)[0]]
        for k in ("proximal", "distal"):
            fcon += [
                p.getJointState(rig.robot, rig.joint_index[f"{f}_{k}"], physicsClientId=rig.client)[0] for f in FINGERS
            ]
        contacts = [c[6] for c in p.getContactPoints(bodyA=rig.robot, bodyB=obj.body, physicsClientId=rig.client)]
        coc = world_to_object(np.mean(contacts, 0), T, D) if contacts else np.full(3, np.nan)
        a_o, d_o = T_op[:3, 2], T_op[:3, 1]
        x_o = np.cross(d_o, a_o)
        e = np.asarray(cand.extents)
        pshcv = [float(np.abs(v) @ e) for v in (a_o, d_o, x_o)]
        hand = _hand_boxes(rig, params.hand_margin)
        grid = []
        for b in model.boxes:
            axes = [np.linspace(lo, hi, 7) for lo, hi in zip(b.lo, b.hi)]
            grid.append(np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3))
        grid = np.concatenate(grid)
        fvol = 1.0 - float(_in_boxes(object_to_world(grid, T), hand).mean())
        tilt = float(np.degrees(np.arccos(np.clip(T[2, 2], -1, 1))))
        covers = False
        if model.opening is not None:
            # vertical rays from 3 cm above the rim down to 1 cm into the opening: covered if one
            # meets the robot
            top = max(b.hi[2] for b in model.boxes)
            rr, aa = np.meshgrid(np.linspace(0, 0.7 * model.opening, 4), np.linspace(0, 2 * np.pi, 12, endpoint=False))
            disc = np.stack(
                [
                    model.boxes[0].centre[0] + (rr * np.cos(aa)).ravel(),
                    model.boxes[0].centre[1] + (rr * np.sin(aa)).ravel(),
                    np.zeros(rr.size),
                ],
                1,
            )
            start = object_to_world(disc + [0, 0, top + 0.03], T)
            end = object_to_world(disc + [0, 0, top - 0.01], T)
            hits = p.rayTestBatch(start.tolist(), end.tolist(), physicsClientId=rig.client)
            covers = any(h[0] == rig.robot for h in hits)
        on_handle = False
        if model.handle is not None and contacts:
            on_handle = bool(model.boxes[model.handle].contains(coc * D, inflate=0.005))
    finally:
        rig.close()
    row.update(zip(FEATURE_COLUMNS["size"], model.extents))
    row.update(zip(FEATURE_COLUMNS["dir"], q))
    row.update(zip(FEATURE_COLUMNS["pos"], T_op[:3, 3] / D))
    row.update(zip(FEATURE_COLUMNS["fcon"], fcon))
    row.update(zip(FEATURE_COLUMNS["pshcv"], pshcv))
    row.update(zip(FEATURE_COLUMNS["coc"], coc))
    row["fvol"] = fvol
    row.update(tilt_deg=tilt, covers_opening=covers, on_handle=on_handle, n_contacts=len(contacts))
    return {k: (round(float(v), 6) if isinstance(v, (float, np.floating)) else v) for k, v in row.items()}
