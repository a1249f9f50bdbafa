"""Grasp planning for the BarrettHand and weight estimation from the wrist force-torque sensor.

The thesis rig weighed each object by grasping and lifting it and reading the wrist sensor
(chapter section 8.4.3). This module holds the two computations behind that procedure; the
motions themselves run in :meth:`recoglib.sim.rig.Rig.grasp_lift_weigh`.

Planning. The hand approaches along a unit vector ``a`` (world frame, pointing from the hand
toward the object): straight down over the object's centre by default, horizontally from the
robot's side for tall objects (taller than :data:`TALL_OBJECT`). The palm frame is
``z = a``, ``y = d`` (the closing direction, across the object's narrower side: F3 closes toward
``+y``, F1 and F2 toward ``-y``), ``x = y x z``. The finger base plane is placed a *stand-off*
``s`` from the object's centre, back along ``a``. The planner sweeps the three fingers through
their coupled closing motion (:func:`recoglib.sim.hand.finger_points`) for increasing stand-offs
and keeps the smallest one at which every finger meets the object's side -- below its top face,
not on it -- before any finger point comes within 3 mm of the table. The smallest such
stand-off gives the deepest, most enveloping grasp.

Weighing. With the hand still and the object held clear of the table, the sensor (frame and
sign: :mod:`recoglib.sim.ft_sensor`) measures the weight of hand plus object; a tare taken
with the hand empty at the same orientation removes the hand's part. The object's mass is the
tared force's component along gravity divided by ``g``:
``m = (F - F_0) . g_hat / g``, averaged over a window of steps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

import recoglib
from recoglib.failures import Failure, MeasurementError, register_codes
from recoglib.sim.ft_sensor import GRAVITY
from recoglib.sim.hand import BH8_282, BarrettHandSpec, CloseResult, finger_points
from recoglib.sim.kinematics import REACH_FAILURES
from recoglib.sim.objects import ObjectSpec, check_body
from recoglib.validation import non_negative, positive, real

__all__ = [
    "DEFAULT_TIMING",
    "GRASP_FAILURES",
    "ForceTrace",
    "GraspChecks",
    "GraspRefused",
    "HoldObservation",
    "approach_direction",
    "check_graspable",
    "choose_standoff",
    "closing_direction",
    "default_approach_kind",
    "grasp_outcome",
    "grip_capacity",
    "hand_opening",
    "GraspPlan",
    "ObjectGeometry",
    "APPROACH_KINDS",
    "TALL_OBJECT",
    "WeighResult",
    "WeighTiming",
    "estimate_mass",
    "geometry_from_body",
    "DENSITY_RANGE",
    "SIZE_RANGES",
    "plan_grasp",
    "random_graspable_specs",
    "tripod_centre_offset",
]

TALL_OBJECT = 0.16
"""Objects taller than this (m) are grasped from the side by default (the fingers reach 0.12 m)."""

APPROACH_KINDS = ("top", "side")
"""The approach kinds a grasp can be asked for by name (:func:`approach_direction`)."""


def default_approach_kind(geometry: ObjectGeometry) -> str:
    """The approach kind of ``approach=None``: ``"side"`` for an object taller than
    :data:`TALL_OBJECT`, else ``"top"``."""
    return "side" if 2 * geometry.support((0, 0, 1)) > TALL_OBJECT else "top"


_SHAPES = ("box", "cylinder", "sphere", "mesh")


@dataclass(frozen=True)
class ObjectGeometry:
    """What the planner knows of an object: shape, size and pose.

    ``extents`` are the sizes (m) along the object frame's x, y, z axes (a cylinder's axis and a
    box's height along z; a sphere has three equal extents = its diameter); ``T_world_obj`` is the
    pose of its geometric centre. Meshes are treated as their bounding box.
    """

    shape: str
    extents: tuple[float, float, float]
    T_world_obj: np.ndarray

    def __post_init__(self):
        if self.shape not in _SHAPES:
            raise ValueError(f"shape must be one of {_SHAPES}, got {self.shape!r}")
        try:
            e = np.asarray(self.extents, dtype=float)
            T = np.asarray(self.T_world_obj, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"object extents must be three positive numbers (m) and T_world_obj a 4 x 4 pose, got "
                f"{self.extents!r}, {self.T_world_obj!r}"
            ) from None
        if e.shape != (3,) or not np.all(np.isfinite(e)) or np.any(e <= 0):
            raise ValueError(f"object extents must be three positive numbers (m), got {self.extents!r}")
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError(f"T_world_obj must be a finite 4 x 4 pose (m), got shape {T.shape}")

    @property
    def centre(self) -> np.ndarray:
        """The object's centre in the world (m), a copy of the pose's translation."""
        return self.T_world_obj[:3, 3].copy()

    def support(self, direction) -> float:
        """Half the object's extent along the world direction ``direction`` (m)."""
        d = np.asarray(direction, dtype=float)
        d = d / np.linalg.norm(d)
        local = self.T_world_obj[:3, :3].T @ d
        h = np.asarray(self.extents) / 2
        if self.shape == "sphere":
            return float(h[0])
        if self.shape == "cylinder":
            radial = np.hypot(local[0], local[1])
            return float(h[0] * radial + h[2] * abs(local[2]))
        return float(np.abs(local) @ h)

    @property
    def top_z(self) -> float:
        """World z of the object's top (m): its centre's z plus its :meth:`support` along +z."""
        return float(self.centre[2] + self.support((0.0, 0.0, 1.0)))

    def contains(self, points_world, inflate: float = 0.0) -> np.ndarray:
        """Boolean mask of the points (..., 3) inside the object grown by ``inflate`` (m)."""
        pts = np.asarray(points_world, dtype=float)
        local = (pts - self.T_world_obj[:3, 3]) @ self.T_world_obj[:3, :3]
        h = np.asarray(self.extents) / 2 + inflate
        if self.shape == "sphere":
            return np.linalg.norm(local, axis=-1) <= h[0]
        if self.shape == "cylinder":
            return (np.hypot(local[..., 0], local[..., 1]) <= h[0]) & (np.abs(local[..., 2]) <= h[2])
        return np.all(np.abs(local) <= h, axis=-1)

    def narrow_axis(self) -> np.ndarray:
        """World direction of the object's narrower horizontal side (its x or y axis)."""
        R = self.T_world_obj[:3, :3]
        ex, ey = R[:, 0], R[:, 1]
        return (ex if self.extents[0] <= self.extents[1] else ey).copy()


def geometry_from_body(client_id: int, body: int, extents=None, shape: str | None = None) -> ObjectGeometry:
    """The :class:`ObjectGeometry` of a pybullet body, read from its collision shape.

    Boxes, cylinders and spheres are read exactly; for anything else pass ``extents`` (and
    ``shape``), e.g. an ``ObjectSpec``'s, or the body's world bounding box is used.
    """
    check_body(client_id, body)
    pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client_id)
    T = np.eye(4)
    T[:3, :3] = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
    T[:3, 3] = pos
    data = p.getCollisionShapeData(body, -1, physicsClientId=client_id)
    if len(data) == 1 and extents is None:
        _, _, gtype, dims, _, local_pos, local_orn = data[0]
        if gtype in (p.GEOM_BOX, p.GEOM_CYLINDER, p.GEOM_SPHERE):
            L = np.eye(4)
            L[:3, :3] = np.asarray(p.getMatrixFromQuaternion(local_orn)).reshape(3, 3)
            L[:3, 3] = local_pos
            T = T @ L
            if gtype == p.GEOM_BOX:
                return ObjectGeometry("box", tuple(float(v) for v in dims), T)
            if gtype == p.GEOM_CYLINDER:
                h, r = float(dims[0]), float(dims[1])
                return ObjectGeometry("cylinder", (2 * r, 2 * r, h), T)
            r = float(dims[0])
            return ObjectGeometry("sphere", (2 * r, 2 * r, 2 * r), T)
    if extents is not None:
        return ObjectGeometry(shape or "mesh", tuple(float(v) for v in extents), T)
    lo, hi = (np.asarray(v) for v in p.getAABB(body, -1, physicsClientId=client_id))
    T = np.eye(4)
    T[:3, 3] = (lo + hi) / 2
    return ObjectGeometry("mesh", tuple(float(v) for v in hi - lo), T)


@dataclass(frozen=True)
class GraspPlan:
    """A planned grasp: palm poses (world, 4x4), approach and closing directions, stand-off (m).

    ``kind`` is ``"top"``, ``"side"`` or ``"vector"``; ``T_world_palm`` the pose at which the hand
    closes, ``T_world_pregrasp`` the start of the straight approach, ``pregrasp_distance`` (m)
    back along ``approach``. ``feasible`` is False when no stand-off passed the sweep (the plan
    then puts the palm just clear of the object and the grasp is still tried); ``note`` says why.
    ``contact_deg`` are the sweep's predicted proximal angles at first contact, per finger;
    ``spread`` (rad) the F1/F2 spread the hand takes before the approach. ``turned`` says the hand
    is turned 180 deg about the approach from :func:`closing_direction`'s choice (``closing``
    negated: the palm's camera side, x, on the other side of the object; see :func:`plan_grasp`).
    """

    kind: str
    approach: np.ndarray
    closing: np.ndarray
    spread: float
    T_world_palm: np.ndarray
    T_world_pregrasp: np.ndarray
    standoff: float
    feasible: bool
    note: str = ""
    contact_deg: tuple[float, ...] = field(default=())
    pregrasp_distance: float = 0.10
    turned: bool = False


def tripod_centre_offset(spread: float, hand: BarrettHandSpec = BH8_282) -> float:
    """Palm-frame y (m) of the point the three fingers close toward at ``spread`` (rad).

    F3 closes along the palm y axis; F1 and F2, turned by the spread, close along lines that
    cross it at ``y = -x_1 cot(spread)`` (``x_1`` = 25 mm, the F1/F2 axis offset). At spread 0 the
    lines are parallel and the centre is midway between the knuckles, ``y = 0``.
    """
    if spread < 1e-6:
        return 0.0
    x1 = abs(hand.finger_positions[0][0])
    return float(-x1 / np.tan(spread))


def _palm_pose(a, d, fb_point, palm_length) -> np.ndarray:
    x = np.cross(d, a)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = x, d, a
    T[:3, 3] = fb_point - palm_length * a
    return T


class GraspRefused(MeasurementError):
    """The planner refuses an object the hand cannot take (code ``too_wide`` or ``too_heavy``),
    before the arm moves."""

    domain = "grasp"


def hand_opening(hand: BarrettHandSpec = BH8_282) -> float:
    """Widest object (m) the hand can close around: the span of the open hand, fingertip to
    fingertip, with the fingers stretched flat: ``2 (knuckle + proximal + distal)`` (0.34 m for
    the BH8-282). An object wider than this across the closing direction has sides no finger
    can reach."""
    return 2.0 * (hand.knuckle_length + hand.proximal_length + hand.distal_length)


def grip_capacity(friction: float, hand: BarrettHandSpec = BH8_282, g: float = GRAVITY) -> float:
    """Heaviest object (kg) the grip can hold by friction: an upper bound.

    Model: each of the three fingers presses with at most its proximal joint's torque acting at
    the end of the proximal link, ``F = tau_p / l_p`` (2.5 N m / 0.07 m = 36 N for the BH8-282);
    the contacts hold by Coulomb friction with the coefficient Bullet combines from the finger's
    and the object's (their product), so the grip carries at most ``mu * 3 F / g``. An object
    heavier than this slips out whatever the grasp; a lighter one may still slip.
    """
    mu = float(friction) * hand.finger_friction
    return mu * 3.0 * (hand.proximal_torque / hand.proximal_length) / g


def check_graspable(
    geometry: ObjectGeometry,
    closing,
    mass: float | None = None,
    friction: float | None = None,
    hand: BarrettHandSpec = BH8_282,
) -> None:
    """Raise :class:`GraspRefused` if the hand cannot take the object: ``too_wide`` when its width
    across ``closing`` exceeds :func:`hand_opening`, ``too_heavy`` when ``mass`` (kg) exceeds
    :func:`grip_capacity` for the object's ``friction`` (either check is skipped when None)."""
    if not isinstance(geometry, ObjectGeometry):
        raise ValueError(f"geometry must be an ObjectGeometry, got {type(geometry).__name__}")
    if mass is not None:
        mass = real("mass", mass, unit="kg", low=0.0, low_open=True)
    if friction is not None:
        friction = real("friction", friction, low=0.0)
    width = 2.0 * geometry.support(closing)
    opening = hand_opening(hand)
    if width > opening:
        raise GraspRefused(
            "too_wide",
            f"the object is {width * 1000:.0f} mm wide across the closing direction, "
            f"wider than the hand's {opening * 1000:.0f} mm opening",
            width_m=width,
            opening_m=opening,
        )
    if mass is not None and friction is not None:
        capacity = grip_capacity(friction, hand)
        if float(mass) > capacity:
            raise GraspRefused(
                "too_heavy",
                f"the object's {float(mass):.2f} kg exceed the {capacity:.2f} kg the grip "
                f"holds by friction (coefficient {float(friction) * hand.finger_friction:.2f})",
                mass_kg=float(mass),
                capacity_kg=capacity,
            )


def approach_direction(geometry: ObjectGeometry, approach=None) -> tuple[np.ndarray, str]:
    """The unit approach vector (world, hand toward object) and its kind (``"top"``, ``"side"``,
    ``"vector"``) for an ``approach`` of None (top, or side for tall objects), ``"top"``,
    ``"side"`` (horizontal, from the robot's base axis) or a 3-vector."""
    c = geometry.centre
    if approach is None:
        approach = default_approach_kind(geometry)
    if isinstance(approach, str):
        if approach not in APPROACH_KINDS:
            raise ValueError(f"approach must be None, 'top', 'side' or a 3-vector, got {approach!r}")
        if approach == "top":
            a = np.array([0.0, 0.0, -1.0])
        else:
            radial = np.array([c[0], c[1], 0.0])
            if np.linalg.norm(radial) < 1e-6:
                raise ValueError("a side approach needs the object away from the robot's base axis")
            a = radial / np.linalg.norm(radial)
    else:
        a = np.asarray(approach, dtype=float)
        if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) < 1e-9:
            raise ValueError(f"approach vector must be 3 finite numbers, not all zero, got {approach!r}")
        a = a / np.linalg.norm(a)
        if a[2] > 0.5:
            raise ValueError(
                f"approach vector {tuple(float(v) for v in np.round(a, 3))} points upward: the hand "
                "would come from under the table"
            )
    kind = "top" if a[2] < -0.999 else ("side" if abs(a[2]) < 0.1 else "vector")
    return a, kind


def closing_direction(geometry: ObjectGeometry, a: np.ndarray, kind: str) -> np.ndarray:
    """The unit closing direction (palm y): across the object's narrower side, perpendicular to
    ``a``, signed so the palm's camera side (x) faces the robot for top grasps and up for side ones."""
    c = geometry.centre
    if kind == "side" or abs(a[2]) < 0.9:
        d = np.cross(a, [0.0, 0.0, 1.0])
        if geometry.shape == "box":
            n = geometry.narrow_axis()
            n = n - (n @ a) * a
            if np.linalg.norm(n) > 0.5 and abs(n[2]) < 0.5:
                d = n
    else:
        d = geometry.narrow_axis() if geometry.shape == "box" else np.array([0.0, 1.0, 0.0])
        d = d - (d @ a) * a
    d = d / np.linalg.norm(d)
    x = np.cross(d, a)
    if kind == "top" or abs(a[2]) > 0.9:
        if x @ np.array([c[0], c[1], 0.0]) > 0:
            d = -d
    elif x[2] < 0:
        d = -d
    return d


def _sweep(geometry, a, d, y_c, s, pts_palm, angles, table_top_z, table_clearance, above, hand, reasons):
    """Close the fingers (``pts_palm`` at ``angles``) with the finger base plane ``s`` before the
    centre; the proximal angles at first contact, or None (the reason added to ``reasons``)."""
    c = geometry.centre
    T = _palm_pose(a, d, c - s * a - y_c * d, hand.palm_length)
    pts = pts_palm @ T[:3, :3].T + T[:3, 3]
    below = pts[..., 2] < table_top_z + table_clearance  # (T, 3, M)
    inside = geometry.contains(pts)
    first, heights = [], []
    for f in range(3):
        hit = np.flatnonzero(inside[:, f].any(axis=1))
        crash = np.flatnonzero(below[:, f].any(axis=1))
        if hit.size == 0:
            reasons.add("a finger closes without meeting the object")
            return None
        k = hit[0]
        if crash.size and crash[0] <= k:
            reasons.add("a finger would strike the table before meeting the object")
            return None
        contact_pts = pts[k, f][inside[k, f]]
        if np.min((contact_pts - c) @ a) < -geometry.support(a) + 0.005:  # depth along the approach
            reasons.add("a fingertip would land on the face the hand approaches")
            return None
        first.append(float(np.degrees(angles[k])))
        heights.append(float(np.mean(contact_pts[:, 2])))
    if above and np.mean(heights) < c[2] + 0.005:
        reasons.add("the fingers would meet the object below its centre")
        return None
    return tuple(first)


def choose_standoff(geometry, a, d, spread, kind, table_top_z, table_clearance=0.003, hand=BH8_282):
    """The smallest stand-off (m) at which the finger sweep succeeds (module docstring), the
    contact angles, whether one was found and a note. A top grasp of anything but a sphere first
    asks for contacts above the centre of mass (else the object hangs like an inverted pendulum
    from the fingertips and tips over in the hand)."""
    y_c = tripod_centre_offset(spread, hand)
    # the open hand must clear the face it approaches: the knuckle links stand proud of the
    # finger base plane by 0.6 finger thicknesses
    s_min = geometry.support(a) + 0.6 * hand.finger_thickness + 0.004
    angles = np.radians(np.arange(0.0, 140.0 + 1e-9, 1.0))
    pts_palm = finger_points(hand, spread, angles)  # (T, 3, M, 3)
    want_above = kind == "top" and geometry.shape != "sphere"
    reasons: set[str] = set()
    for above in (True, False) if want_above else (False,):
        for s in s_min + np.arange(0.0, 0.15, 0.002):
            found = _sweep(geometry, a, d, y_c, s, pts_palm, angles, table_top_z, table_clearance, above, hand, reasons)
            if found is not None:
                below = want_above and not above
                note = "the fingers meet the object below its centre of mass (it may tip in the hand)" if below else ""
                return float(s), found, True, note
    return float(s_min), (), False, "no stand-off passed the finger sweep: " + "; ".join(sorted(reasons))


def plan_grasp(
    geometry: ObjectGeometry,
    table_top_z: float,
    approach=None,
    hand: BarrettHandSpec = BH8_282,
    pregrasp_distance: float = 0.10,
    table_clearance: float = 0.003,
    spread: float | None = None,
    mass: float | None = None,
    friction: float | None = None,
    turned: bool = False,
) -> GraspPlan:
    """Plan a grasp of ``geometry`` resting on a table whose top is at ``table_top_z`` (m).

    Steps: the approach direction (:func:`approach_direction`), the closing direction
    (:func:`closing_direction`), the refusal of an object the hand cannot take
    (:func:`check_graspable`: raises :class:`GraspRefused` with ``too_wide``, or ``too_heavy``
    when ``mass`` (kg) and ``friction`` are given), the spread, and the stand-off from the finger
    sweep (:func:`choose_standoff`). ``spread`` (rad): None chooses 60 deg for top grasps of
    cylinders and spheres (three fingers closing 120 deg apart, toward one point, which is put on
    the object's axis or centre) and 0 otherwise (F1 and F2 on one face, F3 on the opposite one;
    from the side, a spread finger would point at the table). ``turned=True`` plans the hand turned
    180 deg about the approach: the closing direction is :func:`closing_direction`'s negated, so
    the palm's x side (where the wrist's stereo head sits, next to the palm) faces away from the
    robot for top grasps and down for side ones; the approach is the same.
    """
    if not isinstance(geometry, ObjectGeometry):
        raise ValueError(f"geometry must be an ObjectGeometry, got {type(geometry).__name__}")
    table_top_z = real("table_top_z", table_top_z, unit="m", low=-5.0, high=5.0)
    pregrasp_distance = real("pregrasp_distance", pregrasp_distance, unit="m", low=0.0, high=1.0)
    table_clearance = real("table_clearance", table_clearance, unit="m", low=0.0, high=0.1)
    if spread is not None:
        spread = real("spread", spread, unit="rad")
    if not isinstance(turned, bool):
        raise ValueError(f"turned must be a bool (True or False), got {turned!r}")
    a, kind = approach_direction(geometry, approach)
    d = closing_direction(geometry, a, kind)
    if turned:
        d = -d
    check_graspable(geometry, d, mass, friction, hand)
    if spread is None:
        spread = np.radians(60.0) if kind == "top" and geometry.shape in ("cylinder", "sphere") else 0.0
    if not (np.isfinite(spread) and hand.spread_range[0] <= spread <= hand.spread_range[1]):
        raise ValueError(f"spread must be within [0, 180] deg, got {float(np.degrees(spread)):.1f} deg")
    standoff, contact_deg, feasible, note = choose_standoff(
        geometry, a, d, spread, kind, table_top_z, table_clearance, hand
    )
    T_palm = _palm_pose(a, d, geometry.centre - standoff * a - tripod_centre_offset(spread, hand) * d, hand.palm_length)
    T_pre = T_palm.copy()
    T_pre[:3, 3] -= pregrasp_distance * a
    return GraspPlan(
        kind=kind,
        approach=a,
        closing=d,
        spread=float(spread),
        T_world_palm=T_palm,
        T_world_pregrasp=T_pre,
        standoff=standoff,
        feasible=feasible,
        note=note,
        contact_deg=contact_deg,
        pregrasp_distance=pregrasp_distance,
        turned=turned,
    )


def estimate_mass(wrench_samples, gravity_in_sensor, g: float = GRAVITY) -> tuple[float, float]:
    """Mass (kg) and its standard error from tared wrench samples ``(N, 6)`` (sensor frame).

    ``gravity_in_sensor`` is the unit vector of gravity in the sensor frame. The load pulls the
    sensor along gravity, so the mass is the force component along it over ``g``.
    """
    w = np.asarray(wrench_samples, dtype=float)
    if w.ndim != 2 or w.shape[1] != 6 or w.shape[0] < 1:
        raise ValueError(f"wrench samples must have shape (N, 6) with N >= 1, got {w.shape}")
    gs = np.asarray(gravity_in_sensor, dtype=float)
    if gs.shape != (3,) or abs(np.linalg.norm(gs) - 1.0) > 1e-6:
        raise ValueError(f"gravity direction must be a unit 3-vector, got {gravity_in_sensor!r}")
    m = w[:, :3] @ gs / g
    se = float(m.std(ddof=1) / np.sqrt(m.size)) if m.size > 1 else 0.0
    return float(m.mean()), se


@dataclass(frozen=True)
class ForceTrace:
    """The wrist sensor over a grasp: time (s, from the tare), tared wrench ``(N, 6)`` and phases.

    ``phases`` lists ``(name, start_time_s)`` in order: tare, approach, close, lift, settle,
    measure, release.
    """

    time: np.ndarray
    wrench: np.ndarray
    phases: tuple[tuple[str, float], ...]

    def force_along(self, direction) -> np.ndarray:
        """The tared force along the unit vector of ``direction`` (sensor frame) at each sample (N)."""
        d = np.asarray(direction, dtype=float)
        return self.wrench[:, :3] @ (d / np.linalg.norm(d))


#: Reason codes of a grasp-lift-weigh that did not weigh the object (see :mod:`recoglib.failures`):
#: ``out_of_reach`` of :data:`recoglib.sim.kinematics.REACH_FAILURES` (no grasp pose, or straight
#: path to it, the arm can take), then the grasp domain's own.
GRASP_FAILURES = REACH_FAILURES + register_codes(
    "grasp",
    {
        "too_wide": "the object is wider than the BarrettHand can open around it",
        "too_heavy": "the object is heavier than the grip can hold by friction",
        "empty_grasp": "the hand closed without a finger touching the object",
        "not_lifted": "the object did not rise with the hand (it slipped out or was never held)",
        "still_on_table": "the object still touches the table after the lift",
        "robot_on_scene": "the robot touches the table or floor while weighing",
        "leans_on_arm": "the object leans on the arm above the sensor: its weight is not all measured",
        "slipping": "the object moved in the hand during the measurement",
        "one_finger": "the object is held by one finger only",
        "second_body_lifted": "another body came up with the hand: the sensor weighs both",
        "no_load": "the sensor measured no load",
    },
)


@dataclass(frozen=True)
class GraspChecks:
    """The checks that decide whether a grasp-lift-weigh weighed the object (:func:`grasp_outcome`).

    - ``min_rise_fraction``: the object must rise with the hand by at least this share of the lift.
    - ``slip_limit``: largest motion (m) of the object relative to the palm over the measurement
      window; more is slipping (5 mm over 0.5 s: 1 cm/s, far more than a held object settles).
    - ``min_fingers``: fewest fingers touching the object at the end of the measurement.
    - ``min_load``: smallest mass (kg) the sensor must read for a load to count as measured (10 g).
    """

    min_rise_fraction: float = 0.5
    slip_limit: float = 0.005
    min_fingers: int = 2
    min_load: float = 0.01

    def __post_init__(self):
        if not (0.0 < self.min_rise_fraction <= 1.0):
            raise ValueError(f"min_rise_fraction must lie in (0, 1], got {float(self.min_rise_fraction)}")
        if not (self.slip_limit > 0 and self.min_load > 0):
            raise ValueError(
                f"slip_limit and min_load must be positive, got {float(self.slip_limit)}, {float(self.min_load)}"
            )
        if self.min_fingers not in (1, 2, 3):
            raise ValueError(f"min_fingers must be 1, 2 or 3, got {self.min_fingers!r}")


@dataclass(frozen=True)
class WeighTiming:
    """How long a grasp-lift-weigh waits and measures once the object is lifted, in seconds.

    The timing of :meth:`recoglib.sim.rig.Rig.grasp_lift_weigh`:

    - ``settle``: time the world runs after the lift before the load is checked for stillness
      (the swing of the lift dies out).
    - ``window``: time over which the wrist sensor is averaged for the mass estimate; the rig
      also asks for at least two of its time steps.
    - ``max_settle``: up to this much more time until the load hangs still (the force along
      gravity steady to :data:`recoglib.sim.rig.SETTLED_FORCE_STD` over 0.1 s); 0 measures
      right after ``settle``.

    The defaults are the weighing of chapters 1, 4 and 5: 1 s to settle, up to 2 s more, a 0.5 s window.
    """

    settle: float = 1.0
    window: float = 0.5
    max_settle: float = 2.0

    def __post_init__(self):
        non_negative("settle", self.settle)
        positive("window", self.window)
        non_negative("max_settle", self.max_settle)


DEFAULT_TIMING = WeighTiming()
"""The timing :meth:`recoglib.sim.rig.Rig.grasp_lift_weigh` uses unless given another."""


@dataclass(frozen=True)
class HoldObservation:
    """What the rig saw at the end of a grasp-lift-weigh of an object, as plain values.

    lift : the lift asked for (m). rise : how far the object rose (m). finger_contacts : fingers
    touching the object during the measurement. fingers_stopped : fingers that stopped on a
    contact while closing. on_table : whether the object still touches the table.
    robot_on_scene : robot links touching the table or floor. arm_links : arm links (above the
    sensor) the object touches. slip : the object's motion relative to the palm over the window
    (m). mass : the sensor's estimate (kg). others_lifted : names of other bodies of the world
    that rose with the hand (at least ``min_rise_fraction`` of the lift, off the table).
    """

    lift: float
    rise: float
    finger_contacts: int
    fingers_stopped: int
    on_table: bool
    robot_on_scene: tuple[str, ...]
    arm_links: tuple[str, ...]
    slip: float
    mass: float
    others_lifted: tuple[str, ...] = ()


def grasp_outcome(obs: HoldObservation, checks: GraspChecks = GraspChecks()) -> Failure | None:
    """Did the grasp-lift-weigh weigh the object? None if so, else the :class:`~recoglib.failures.Failure`.

    The checks, in this order: a finger touched the object (``empty_grasp``); it rose at least
    ``min_rise_fraction`` of the lift (``not_lifted``); it no longer touches the table
    (``still_on_table``); no other body came up with it (``second_body_lifted``: the sensor would
    weigh both); the robot touches neither table nor floor (``robot_on_scene``); it leans
    on no arm link above the sensor (``leans_on_arm``); it moved less than ``slip_limit`` in the
    hand (``slipping``); at least ``min_fingers`` hold it (``one_finger``); the sensor reads at
    least ``min_load`` (``no_load``). A pure function: no simulator involved.
    """
    if obs.finger_contacts == 0 and obs.fingers_stopped == 0:
        return Failure("empty_grasp", "the hand closed on empty air: no finger touched the object")
    if obs.rise < checks.min_rise_fraction * obs.lift:
        return Failure(
            "not_lifted",
            f"object not lifted: it rose {int(round(obs.rise * 1000))} mm of the "
            f"{obs.lift * 1000:.0f} mm lift (it slipped out of the hand or was never held)",
            {"rise_m": obs.rise, "lift_m": obs.lift},
        )
    if obs.on_table:
        return Failure("still_on_table", "object still touches the table after the lift")
    if obs.others_lifted:
        return Failure(
            "second_body_lifted",
            f"{', '.join(obs.others_lifted)} came up with the hand: the sensor weighs more than the object",
            {"others": list(obs.others_lifted)},
        )
    if obs.robot_on_scene:
        return Failure(
            "robot_on_scene", f"the robot touches the table or floor ({', '.join(obs.robot_on_scene)}) while weighing"
        )
    if obs.arm_links:
        return Failure(
            "leans_on_arm",
            f"object leans on the arm ({', '.join(obs.arm_links)}), above the sensor: its weight is not all measured",
        )
    if obs.slip > checks.slip_limit:
        return Failure(
            "slipping",
            f"object slipping in the hand: it moved {obs.slip * 1000:.1f} mm during the measurement",
            {"slip_m": obs.slip},
        )
    if obs.finger_contacts < checks.min_fingers:
        return Failure("one_finger", f"object held by {obs.finger_contacts} finger only")
    if obs.mass < checks.min_load:
        return Failure("no_load", f"no load measured ({obs.mass * 1000:.0f} g)", {"mass_kg": obs.mass})
    return None


@dataclass(frozen=True)
class WeighResult:
    """Outcome of a grasp-lift-weigh.

    ``lifted`` says whether the object came up with the hand and stayed still in it (``plan`` is
    None when the planner refused the object before the arm moved); if not,
    ``failure`` says why (a :class:`~recoglib.failures.Failure` with a code of
    :data:`GRASP_FAILURES`; ``reason`` is its message) and ``mass`` is None. ``mass`` (kg) is
    the estimate, ``mass_se`` its standard error over the window, ``true_mass`` the simulated
    body's mass; ``wrench`` the mean tared wrench (N, N*m, sensor frame); ``lift_height`` how far
    the object rose (m); ``trace`` the sensor over the whole procedure; ``slip`` (m) how far the
    object moved relative to the palm during the measurement window.
    """

    lifted: bool
    failure: Failure | None
    mass: float | None
    mass_se: float | None
    true_mass: float | None
    wrench: np.ndarray | None
    lift_height: float
    plan: GraspPlan | None
    close: CloseResult | None
    trace: ForceTrace
    slip: float | None = None

    @property
    def reason(self) -> str:
        """What went wrong, in words ("" when the object was weighed)."""
        return "" if self.failure is None else self.failure.message

    @property
    def mass_error(self) -> float | None:
        """Relative error of the estimate, (estimate - true) / true, or None."""
        if self.mass is None or not self.true_mass:
            return None
        return (self.mass - self.true_mass) / self.true_mass


SIZE_RANGES = {
    # shape: per size parameter (low, high), metres; box (x, y, z), cylinder (radius, height), sphere (radius,)
    "box": ((0.045, 0.09), (0.045, 0.12), (0.05, 0.15)),
    "cylinder": ((0.022, 0.048), (0.06, 0.15)),
    "sphere": ((0.025, 0.055),),
}
"""Sizes of the objects :func:`random_graspable_specs` draws: what the BH8-282 takes from above."""

DENSITY_RANGE = (250.0, 3000.0)
"""Densities (kg/m^3) :func:`random_graspable_specs` accepts: from cardboard packs to stone."""


def random_graspable_specs(
    count: int, seed=0, mass_range=(0.1, 2.0), friction: float = 0.8, density_range=DENSITY_RANGE
):
    """``count`` seeded boxes, cylinders and spheres the BarrettHand can take from above.

    Shapes cycle box, cylinder, sphere. Each object's mass is uniform in ``mass_range`` (kg);
    its size parameters are drawn uniformly in :data:`SIZE_RANGES` until the density the mass
    implies lies in ``density_range`` (so a 2 kg object is a large one, as real 2 kg objects
    are). A box is at least as long (y) as it is wide (x): the hand closes across x. Returns a
    list of :class:`~recoglib.sim.objects.ObjectSpec` with friction coefficient ``friction``.
    """
    if count < 1:
        raise ValueError(f"count must be at least 1, got {count}")
    lo, hi = (float(v) for v in mass_range)
    if not (0 < lo <= hi):
        raise ValueError(f"mass_range must be two positive masses, low first, got {mass_range!r}")
    rho_lo, rho_hi = (float(v) for v in density_range)
    if not (0 < rho_lo < rho_hi):
        raise ValueError(f"density_range must be two positive densities, low first, got {density_range!r}")
    g = recoglib.rng(seed)
    shapes = ("box", "cylinder", "sphere")
    specs = []
    for i in range(count):
        shape = shapes[i % 3]
        mass = float(g.uniform(lo, hi))
        bounds = np.array(SIZE_RANGES[shape])
        for _ in range(10000):
            size = g.uniform(bounds[:, 0], bounds[:, 1])
            if shape == "box":
                size[:2] = np.sort(size[:2])
                volume = float(np.prod(size))
            elif shape == "cylinder":
                volume = float(np.pi * size[0] ** 2 * size[1])
            else:
                volume = float(4.0 / 3.0 * np.pi * size[0] ** 3)
            if rho_lo <= mass / volume <= rho_hi:
                break
        else:
            raise ValueError(
                f"no {shape} within the size ranges has a {mass:.2f} kg mass at a density in "
                f"[{rho_lo:.0f}, {rho_hi:.0f}] kg/m^3"
            )
        grey = float(g.uniform(0.6, 0.95))
        specs.append(
            ObjectSpec(
                f"{shape}_{i:02d}",
                shape=shape,
                size=tuple(float(v) for v in size),
                mass=mass,
                color=(grey, grey, grey * 0.95, 1.0),
                friction=friction,
                category=shape,
            )
        )
    return specs
