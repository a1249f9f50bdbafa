"""The instructor's arm as a simulated body: a seated person's right arm that points at objects.

Kasaei et al. (2015, section 5.1) track the instructor's skeleton and take the direction of the
right forearm as the pointing direction. Here the instructor is a PyBullet body in the rig's
world, seen by the robot's camera like anything else on the table:

- **Body.** A fixed shoulder (a sphere, the body's base) and a planar chain: shoulder yaw (about
  the world's z axis), shoulder pitch and elbow (about the arm's horizontal axis), the upper arm
  and forearm as capsules, a box for the hand and a capsule for the stretched index finger, all
  in line with the forearm (the hand does not bend at the wrist). The URDF is written by
  :func:`instructor_urdf` from an :class:`InstructorSpec`; nothing is stored on disk but a
  temporary file that PyBullet loads.
- **Pointing** (:meth:`Instructor.point_at`). The arm is placed (joint states reset, no dynamics:
  the body has no collision shapes, so it never pushes an object) so that the forearm's line
  passes through the aim point and the fingertip stops ``standoff`` m short of it. Inverse
  kinematics is analytic: the yaw turns the arm's plane towards the aim, and the elbow is the
  lower of the two points at ``upper_arm`` m from the shoulder and ``forearm + hand + finger +
  standoff`` m from the aim (elbow down). A seeded angular error turns the aim off the target.
- **Observation** (:meth:`Instructor.pointing_ray`). What the skeleton tracker reports: the
  elbow and fingertip positions read back from the simulator (``getLinkState``), and the ray
  from the fingertip along the forearm (elbow to fingertip).
- :meth:`Instructor.retract` lets the arm hang at the instructor's side, beyond the table.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass

import numpy as np
import pybullet as p

from recoglib import rng as make_rng

__all__ = ["Instructor", "InstructorSpec", "instructor_urdf"]


@dataclass(frozen=True)
class InstructorSpec:
    """The instructor's right arm (lengths in m, world frame).

    Attributes
    ----------
    shoulder
        The shoulder joint's position: the instructor sits at the far side of the table (+x).
    upper_arm
        Shoulder to elbow.
    forearm
        Elbow to wrist.
    hand
        Wrist to the knuckles (the hand's box).
    finger
        Knuckles to the tip of the index finger.
    upper_radius, forearm_radius, finger_radius
        Radii of the upper-arm, forearm and finger capsules.
    hand_width, hand_thickness
        The hand box's width and thickness.
    standoff
        Distance from the fingertip to the aim point when pointing.
    colour
        RGBA of the skin (sleeves are not modelled).
    """

    shoulder: tuple[float, float, float] = (1.22, 0.24, 0.58)
    upper_arm: float = 0.30
    forearm: float = 0.26
    hand: float = 0.08
    finger: float = 0.07
    upper_radius: float = 0.045
    forearm_radius: float = 0.035
    finger_radius: float = 0.009
    hand_width: float = 0.08
    hand_thickness: float = 0.03
    standoff: float = 0.09
    colour: tuple[float, float, float, float] = (0.87, 0.68, 0.55, 1.0)

    def __post_init__(self) -> None:
        if len(self.shoulder) != 3 or not np.all(np.isfinite(self.shoulder)):
            raise ValueError(f"shoulder must be three finite numbers (m), got {self.shoulder!r}")
        for name in (
            "upper_arm",
            "forearm",
            "hand",
            "finger",
            "upper_radius",
            "forearm_radius",
            "finger_radius",
            "hand_width",
            "hand_thickness",
            "standoff",
        ):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0 < v < 1.0):
                raise ValueError(f"{name} must be a length in metres in (0, 1), got {float(v)}")

    @property
    def reach(self) -> float:
        """Elbow to fingertip: forearm, hand and finger in line."""
        return self.forearm + self.hand + self.finger


def _capsule_link(name: str, length: float, radius: float, rgba: str, mass: float = 1.0) -> str:
    """A link drawn as a capsule from its origin along +x (no collision shape)."""
    cyl = max(length - 2 * radius, 1e-3)
    return f"""  <link name="{name}">
    <inertial><origin xyz="{length / 2} 0 0"/><mass value="{mass}"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="{length / 2} 0 0" rpy="0 1.5707963 0"/>
      <geometry><capsule radius="{radius}" length="{cyl}"/></geometry>
      <material name="{name}_m"><color rgba="{rgba}"/></material></visual>
  </link>
"""


def _empty_link(name: str) -> str:
    return f"""  <link name="{name}">
    <inertial><mass value="0.01"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
"""


def _joint(name: str, kind: str, parent: str, child: str, xyz=(0.0, 0.0, 0.0), axis=(0, 0, 1)) -> str:
    lim = '<limit lower="-6.3" upper="6.3" effort="100" velocity="10"/>' if kind == "revolute" else ""
    return f"""  <joint name="{name}" type="{kind}">
    <parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}"/><axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>{lim}
  </joint>
"""


def instructor_urdf(spec: InstructorSpec = InstructorSpec()) -> str:
    """The URDF (text) of the instructor's arm: links ``shoulder`` (base), ``yaw``,
    ``upper_arm``, ``forearm``, ``hand``, ``finger`` and ``fingertip``; revolute joints
    ``shoulder_yaw`` (z), ``shoulder_pitch`` and ``elbow`` (y); the rest fixed. Each arm link
    runs along its local +x axis."""
    skin = " ".join(f"{c:g}" for c in spec.colour)
    r = spec.upper_radius
    parts = [
        '<?xml version="1.0"?>\n<robot name="instructor">\n',
        f"""  <link name="shoulder">
    <inertial><mass value="1.0"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><sphere radius="{r * 1.1}"/></geometry>
      <material name="shoulder_m"><color rgba="{skin}"/></material></visual>
  </link>
""",
        _empty_link("yaw"),
        _capsule_link("upper_arm", spec.upper_arm, spec.upper_radius, skin),
        _capsule_link("forearm", spec.forearm, spec.forearm_radius, skin),
        f"""  <link name="hand">
    <inertial><origin xyz="{spec.hand / 2} 0 0"/><mass value="0.4"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="{spec.hand / 2} 0 0"/>
      <geometry><box size="{spec.hand} {spec.hand_width} {spec.hand_thickness}"/></geometry>
      <material name="hand_m"><color rgba="{skin}"/></material></visual>
  </link>
""",
        _capsule_link("finger", spec.finger, spec.finger_radius, skin, mass=0.05),
        _empty_link("fingertip"),
        _joint("shoulder_yaw", "revolute", "shoulder", "yaw", axis=(0, 0, 1)),
        _joint("shoulder_pitch", "revolute", "yaw", "upper_arm", axis=(0, 1, 0)),
        _joint("elbow", "revolute", "upper_arm", "forearm", xyz=(spec.upper_arm, 0, 0), axis=(0, 1, 0)),
        _joint("wrist", "fixed", "forearm", "hand", xyz=(spec.forearm, 0, 0)),
        _joint("knuckle", "fixed", "hand", "finger", xyz=(spec.hand, 0, 0)),
        _joint("tip", "fixed", "finger", "fingertip", xyz=(spec.finger, 0, 0)),
        "</robot>\n",
    ]
    return "".join(parts)


def _planar_ik(spec: InstructorSpec, aim: np.ndarray) -> tuple[float, float, float]:
    """(shoulder yaw, shoulder pitch, elbow) placing the forearm's line through ``aim`` with the
    fingertip ``standoff`` short of it (module docstring); pitch and elbow are positive downwards."""
    s = np.asarray(spec.shoulder, dtype=float)
    v = aim - s
    yaw = float(np.arctan2(v[1], v[0]))
    # the arm's plane: horizontal coordinate r along the yaw direction, vertical z
    t = np.array([np.hypot(v[0], v[1]), v[2]])
    d = float(np.linalg.norm(t))
    L1, R = spec.upper_arm, spec.reach + spec.standoff
    if d >= L1 + R or d <= abs(L1 - R):  # out of reach (or too near): arm straight towards the aim
        e = t / d * L1
    else:
        a = (L1**2 - R**2 + d**2) / (2 * d)
        h = np.sqrt(max(L1**2 - a**2, 0.0))
        u = t / d
        perp = np.array([-u[1], u[0]])
        e1, e2 = a * u + h * perp, a * u - h * perp
        e = e1 if e1[1] < e2[1] else e2  # elbow down
    pitch = float(np.arctan2(-e[1], e[0]))
    f = t - e
    elbow = float(np.arctan2(-f[1], f[0]) - pitch)
    return yaw, pitch, elbow


class Instructor:
    """The instructor's arm in a rig's PyBullet world (module docstring).

    Parameters
    ----------
    client
        The PyBullet client id (``Rig.client``).
    spec
        The arm's dimensions and shoulder position.
    """

    def __init__(self, client: int, spec: InstructorSpec = InstructorSpec()):

        if not isinstance(spec, InstructorSpec):
            raise ValueError(f"spec must be an InstructorSpec, got {type(spec).__name__}")
        self.client = int(client)
        self.spec = spec
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix="instructor_")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(instructor_urdf(spec))
            self.body = p.loadURDF(path, basePosition=list(spec.shoulder), useFixedBase=True, physicsClientId=client)
        finally:
            os.unlink(path)
        names = {
            p.getJointInfo(self.body, j, physicsClientId=client)[1].decode(): j
            for j in range(p.getNumJoints(self.body, physicsClientId=client))
        }
        self._joints = [names["shoulder_yaw"], names["shoulder_pitch"], names["elbow"]]
        self._elbow_link, self._tip_link = names["elbow"], names["tip"]
        for link in range(-1, p.getNumJoints(self.body, physicsClientId=client)):
            p.setCollisionFilterGroupMask(self.body, link, 0, 0, physicsClientId=client)
        self.retract()

    def _set(self, q) -> None:

        for j, v in zip(self._joints, q, strict=True):
            p.resetJointState(self.body, j, float(v), 0.0, physicsClientId=self.client)
            p.setJointMotorControl2(
                self.body, j, p.POSITION_CONTROL, targetPosition=float(v), force=500, physicsClientId=self.client
            )

    def point_at(self, target, angle_error_deg: float = 0.0, seed: int = 0) -> np.ndarray:
        """Point the forearm at ``target`` (world, m) with an angular error of ``angle_error_deg``
        in a seeded random direction; returns the aim point actually used."""
        tgt = np.asarray(target, dtype=float)
        if tgt.shape != (3,) or not np.all(np.isfinite(tgt)):
            raise ValueError(f"target must be three finite numbers (m), got {target!r}")
        if not (np.isfinite(angle_error_deg) and 0 <= angle_error_deg < 45):
            raise ValueError(f"angle_error_deg must be in [0, 45), got {float(angle_error_deg)}")
        aim = tgt
        if angle_error_deg > 0:
            s = np.asarray(self.spec.shoulder, dtype=float)
            dirn = (tgt - s) / np.linalg.norm(tgt - s)
            err = make_rng(seed).normal(size=3)
            err -= (err @ dirn) * dirn
            err /= np.linalg.norm(err)
            # the error turns the ray about the elbow; approximated at the forearm's length from the aim
            aim = tgt + err * np.tan(np.radians(angle_error_deg)) * (self.spec.reach + self.spec.standoff)
        self._set(_planar_ik(self.spec, aim))
        return aim

    def retract(self) -> None:
        """Let the arm hang at the instructor's side, beyond the far edge of the table."""
        self._set((0.0, np.pi / 2 - 0.15, -0.9))

    def _link_position(self, link: int) -> np.ndarray:

        st = p.getLinkState(self.body, link, computeForwardKinematics=True, physicsClientId=self.client)
        return np.array(st[4], dtype=float)

    def joints(self) -> np.ndarray:
        """(shoulder, elbow, wrist, fingertip) world positions, as the skeleton tracker sees them."""
        s = np.asarray(self.spec.shoulder, dtype=float)
        e = self._link_position(self._elbow_link)
        f = self._link_position(self._tip_link)
        w = e + (f - e) / np.linalg.norm(f - e) * self.spec.forearm
        return np.stack([s, e, w, f])

    def pointing_ray(self) -> tuple[np.ndarray, np.ndarray]:
        """(origin, unit direction) of the pointing ray: from the fingertip, along elbow -> fingertip."""
        _, e, _, f = self.joints()
        d = f - e
        return f, d / np.linalg.norm(d)

    def remove(self) -> None:
        """Take the body out of the world."""
        p.removeBody(self.body, physicsClientId=self.client)
