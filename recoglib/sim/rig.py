"""The simulated rig: PA10-7C arm, wrist F/T sensor, BarrettHand and eye-in-hand stereo head.

:class:`Rig` builds a pybullet world with the scene of :mod:`recoglib.sim.scene` and the robot of
:mod:`recoglib.sim.urdf`, and offers what the later chapters need of the robot:

* *seeing*: :meth:`Rig.capture` renders the stereo pair from the camera on the arm
  (:mod:`recoglib.sim.camera`); :meth:`Rig.look_at` moves the arm, by inverse kinematics, so the
  camera looks at a point from a given azimuth, elevation and distance;
  :meth:`Rig.free_camera_capture` renders from a free-floating camera for views the arm cannot
  reach;
* *grasping and weighing*: :meth:`Rig.grasp_lift_weigh` grasps an object, lifts it 10 cm and
  estimates its mass from the wrist sensor, or reports why the grasp failed;
* *watching*: ``Rig(gui=True)`` opens pybullet's window framed on the arm and the table
  (:meth:`Rig.frame_viewer`), the scene filling the window (no side panels, no empty camera
  previews).

World frame: ``z`` up, the robot base at the origin, the table along +x. Metres, kilograms,
newtons, radians (degrees only in ``_deg`` names). The simulation steps at 1/240 s with position
motors on every joint, limited to the drive torques of the URDF.

Viewpoint convention (:func:`viewpoint_pose`): the camera sits at ``distance`` (m) from the
target, at ``elevation_deg`` above the horizontal plane through it, and at ``azimuth_deg``
measured about the world z axis from the world -x direction -- azimuth 0 puts the camera
between the robot and a target in front of it; positive azimuths go round toward -y
(counter-clockwise seen from above, i.e. clockwise as the robot sees it from behind the target).
The camera's optical axis passes through the target, image "up" is world up (rolled by
``roll_deg`` about the optical axis if asked).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np
import pybullet as p

import recoglib
from recoglib.failures import Failure
from recoglib.sim.camera import StereoCamera, StereoCapture, look_at_pose
from recoglib.sim.ft_sensor import GRAVITY, WRIST_FT, ForceTorqueSensor
from recoglib.sim.grasp import (
    APPROACH_KINDS,
    DEFAULT_TIMING,
    ForceTrace,
    GraspChecks,
    GraspRefused,
    HoldObservation,
    ObjectGeometry,
    WeighResult,
    WeighTiming,
    default_approach_kind,
    estimate_mass,
    geometry_from_body,
    grasp_outcome,
    plan_grasp,
)
from recoglib.sim.hand import BH8_282, FINGERS, BarrettHand
from recoglib.sim.kinematics import PA10, IKResult, ReachError, check_reach, pose_error, transform
from recoglib.sim.objects import object_pose, spawn_on
from recoglib.sim.scene import SKY, TABLE, SceneBodies, TableSpec, build_scene
from recoglib.sim.urdf import ARM_LINKS, CAMERA_MOUNT, URDF_PATH
from recoglib.validation import as_point, as_vector, real

__all__ = [
    "HANG_MASS_MAX",
    "HEAD_CLEARANCE",
    "HOME_DEG",
    "PENETRATION_TOLERANCE",
    "SETTLED_FORCE_STD",
    "SLIP_LIMIT",
    "VIEWER_ASPECT",
    "VIEWER_VFOV_DEG",
    "Rig",
    "SceneObject",
    "ViewPose",
    "ViewerCamera",
    "viewpoint_pose",
]

HOME_DEG = (0.0, -10.0, 0.0, 110.0, 0.0, 45.0, 0.0)
"""The ready posture (deg, S1..W2): elbow up, the hand raised above the near table edge
(palm about 0.5 m above the floor, clear of objects up to 0.3 m tall), pointing down and
forward at the table; also the posture the inverse kinematics pulls the redundant elbow toward."""

SETTLED_FORCE_STD = 0.01
"""The load counts as settled once the force along gravity varies by less than this (N, standard
deviation over 0.1 s: a gram's weight) plus what the sensor's own noise gives a still load
(:meth:`~recoglib.sim.ft_sensor.ForceTorqueSensor.still_force_spread`; none for the exact sensor)."""

DEFAULT_CHECKS = GraspChecks()
"""The outcome checks :meth:`Rig.grasp_lift_weigh` uses unless given others."""

SLIP_LIMIT = DEFAULT_CHECKS.slip_limit
"""A held object moving more than this (m) relative to the palm during the measurement window
is slipping out of the hand; the grasp is reported as failed (:class:`~recoglib.sim.grasp.GraspChecks`)."""

T_FLANGE_PALM = WRIST_FT.T_flange_sensor
"""Palm frame in the flange frame: the hand is bolted to the sensor's tool face."""

T_FLANGE_CAM = CAMERA_MOUNT.T_flange_cam
"""Left camera (OpenCV frame) in the flange frame: see :class:`recoglib.sim.urdf.CameraMount`."""

VIEWER_VFOV_DEG = 90.0
"""Vertical field of view (deg) of pybullet's window camera (read from its projection matrix)."""

VIEWER_ASPECT = 1024 / 768
"""Width over height of pybullet's window at its default size (1024 x 768 pixels)."""

HANG_MASS_MAX = 10.0
"""Heaviest calibration weight (kg) :meth:`Rig.hang_mass` hangs from the palm: the PA10-7C's rated
payload. A larger mass is a unit mistake (grams given as kilograms)."""

PENETRATION_TOLERANCE = 0.001
""":meth:`Rig.add_object` refuses an object that would reach deeper than this (m) into a body already
in the world (another object, the table): touching, and the contact solver's fraction of a
millimetre, stay allowed."""

HEAD_CLEARANCE = 0.02
"""A grasp whose stereo head (the URDF's ``camera`` link, bolted to the flange beside the palm, about
12 cm off the palm axis) comes closer than this (m) to the grasped object at the grasp pose is
planned again with the hand turned 180 deg about the approach (:meth:`Rig.grasp_lift_weigh`). The
head is the one rig part whose clearance to the grasped object nothing else checks: the planner's
collision check of the grasp pose ignores the grasped object (the fingers and palm must touch it),
so a head leaning on or over a tall object (a bottle in a 45 deg side grasp) passes the check; the
object then leans on the head (``leans_on_arm``) or the head covers its opening. 2 cm lies in the
gap the capstone's task grasps showed before the rule (issue 25): its 45 deg side grasps of bottles
put the head between 1.4 cm inside the bottle and 1.0 cm clear of it (12 to 14 cm clear turned),
every other task grasp at least 4 cm clear."""

VIEWER_MARGIN = 1.1
""":meth:`Rig.frame_viewer` leaves this factor of room around the framed bodies (1: none)."""


def _approach_kinds(approach, geom: ObjectGeometry) -> tuple:
    """The approaches :meth:`Rig.grasp_lift_weigh` tries in turn for ``approach``: ``"any"`` -- the
    default kind (:func:`~recoglib.sim.grasp.default_approach_kind` of ``geom``), then the other; a
    tuple or list of kinds (checked: distinct, each of :data:`~recoglib.sim.grasp.APPROACH_KINDS`)
    as given; anything else alone."""
    if isinstance(approach, str) and approach == "any":
        first = default_approach_kind(geom)
        return (first, *(k for k in APPROACH_KINDS if k != first))
    if not isinstance(approach, (tuple, list)) or not any(isinstance(a, str) for a in approach):
        return (approach,)
    if any(a not in APPROACH_KINDS for a in approach) or len(set(approach)) != len(approach):
        raise ValueError(
            f"approach as a sequence must hold distinct kinds of {APPROACH_KINDS}, got {tuple(approach)!r}"
        )
    return tuple(approach)


def _check_weigh_timing(lift: float, settle: float, window: float, max_settle: float, dt: float) -> None:
    """ValueError for a lift, settling time or window :meth:`Rig.grasp_lift_weigh` cannot use."""
    for name, v in (("lift", lift), ("settle", settle), ("window", window), ("max_settle", max_settle)):
        real(name, v, unit="m" if name == "lift" else "s")
    if not (np.isfinite(lift) and 0.02 <= lift <= 0.3):
        raise ValueError(f"lift must be between 0.02 and 0.3 m, got {float(lift)}")
    if not (np.isfinite(settle) and settle >= 0) or not (np.isfinite(window) and window >= 2 * dt):
        raise ValueError(f"settle must be >= 0 and window >= 2 time steps, got {float(settle)}, {float(window)}")
    if not (np.isfinite(max_settle) and max_settle >= 0):
        raise ValueError(f"max_settle must be >= 0 s, got {float(max_settle)}")


def _empty_hand(closed) -> Failure:
    """The failure of a grasp at a bare point: nothing touched, or something that is not an object."""
    if not closed.contact_bodies:
        return Failure("empty_grasp", "the hand closed on empty air: no finger touched anything")
    return Failure("empty_grasp", f"no object given; the fingers touched bodies {closed.contact_bodies}")


def viewpoint_pose(
    target, azimuth_deg: float, elevation_deg: float, distance: float, roll_deg: float = 0.0
) -> np.ndarray:
    """Camera pose ``T_world_cam`` (OpenCV frame) looking at ``target`` from a viewpoint.

    See the module docstring for the azimuth/elevation convention. At elevation +-90 deg (looking
    straight down or up) "image up" is the world +x direction (away from the robot).
    """
    t = as_point(target, "target")
    azimuth_deg, roll_deg = real("azimuth_deg", azimuth_deg, unit="deg"), real("roll_deg", roll_deg, unit="deg")
    elevation_deg, distance = real("elevation_deg", elevation_deg, unit="deg"), real("distance", distance, unit="m")
    if distance <= 0:
        raise ValueError(f"distance must be positive, got {distance}")
    if not -90.0 <= elevation_deg <= 90.0:
        raise ValueError(f"elevation_deg must be within [-90, 90], got {elevation_deg}")
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    direction = np.array([-np.cos(el) * np.cos(az), -np.cos(el) * np.sin(az), np.sin(el)])
    eye = t + distance * direction
    up = (1.0, 0.0, 0.0) if abs(elevation_deg) > 89.99 else (0.0, 0.0, 1.0)
    T = look_at_pose(eye, t, up=up)
    if roll_deg:
        c, s = np.cos(np.radians(roll_deg)), np.sin(np.radians(roll_deg))
        Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        T[:3, :3] = T[:3, :3] @ Rz
    return T


@dataclass(frozen=True)
class ViewPose:
    """Where :meth:`Rig.look_at` put the camera.

    ``q`` the arm's joint angles (rad); ``T_world_cam`` the camera pose reached (read back from
    the simulation) and ``T_requested`` the one asked for; ``position_error`` (m) and
    ``angle_error_deg`` between them; ``axis_miss`` (m) how far the target lies from the reached
    optical axis; the viewpoint parameters as given.
    """

    q: np.ndarray
    T_world_cam: np.ndarray
    T_requested: np.ndarray
    position_error: float
    angle_error_deg: float
    axis_miss: float
    target: np.ndarray
    azimuth_deg: float
    elevation_deg: float
    distance: float


@dataclass(frozen=True)
class ViewerCamera:
    """The window camera :meth:`Rig.frame_viewer` set, in the terms of pybullet's
    ``resetDebugVisualizerCamera``: it looks at ``target`` (m, world frame) from ``distance`` (m),
    turned ``yaw_deg`` about the world z axis and tilted ``pitch_deg`` (negative: from above)."""

    target: tuple[float, float, float]
    distance: float
    yaw_deg: float
    pitch_deg: float


@dataclass(frozen=True, eq=False)
class SceneObject:
    """An object in the rig's world: pybullet ``body``, its ``spec`` (None for a raw body), and
    where it was placed (``position`` m, ``orientation`` quaternion x y z w, ``yaw`` rad)."""

    body: int
    spec: object
    name: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    yaw_rad: float = 0.0

    def __repr__(self) -> str:
        return f"SceneObject({self.name!r}, body={self.body})"


class Rig:
    """The simulated robot and its world. Use as a context manager, or call :meth:`close`.

    ``gui`` opens pybullet's window; ``seed`` is the default seed of what the rig randomises
    (textures of added objects); ``background`` is ``"black"`` (the thesis setting) or ``"lab"``;
    ``camera`` a :class:`~recoglib.sim.camera.StereoCamera` (default: the Videre-like head with a
    9 cm baseline, seeing the background's :data:`~recoglib.sim.scene.SKY` where nothing is hit).
    """

    def __init__(
        self,
        gui: bool = False,
        seed: int = 0,
        background: str = "black",
        table: TableSpec = TABLE,
        camera: StereoCamera | None = None,
        time_step: float = 1.0 / 240.0,
    ):
        recoglib.rng(seed)  # validates the seed
        if not (np.isfinite(time_step) and 0 < time_step <= 0.01):
            raise ValueError(f"time_step must be in (0, 0.01] s, got {time_step!r}")
        if camera is not None and not isinstance(camera, StereoCamera):
            raise ValueError(f"camera must be a StereoCamera or None, got {type(camera).__name__}")
        self.seed = seed
        self.dt = float(time_step)
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        if self.client < 0:
            raise RuntimeError("could not connect to a pybullet server")
        self._closed = False
        self._background = background
        self._table = table
        if background not in SKY:
            raise ValueError(f"background must be one of {sorted(SKY)}, got {background!r}")
        self.camera = camera if camera is not None else StereoCamera(background_rgb=SKY[background])
        self.objects: dict[int, SceneObject] = {}
        self._recording: list | None = None
        self._build()
        if gui:
            # The scene fills the window: no side panels, no empty camera previews ("g" in the
            # window brings pybullet's panels back).
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=self.client)
            self.frame_viewer()

    # ------------------------------------------------------------------ world
    def _build(self) -> None:
        c = self.client
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0.0, 0.0, -GRAVITY, physicsClientId=c)
        p.setPhysicsEngineParameter(
            fixedTimeStep=self.dt, numSolverIterations=100, enableConeFriction=0, physicsClientId=c
        )
        self.scene: SceneBodies = build_scene(c, self._background, self._table)
        self.robot = p.loadURDF(
            str(URDF_PATH), useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c
        )
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {"base_link": -1}
        for j in range(p.getNumJoints(self.robot, physicsClientId=c)):
            info = p.getJointInfo(self.robot, j, physicsClientId=c)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        self.arm_joints = [self.joint_index[n] for n in PA10.names]
        self._hand_links = {self.link_index["palm"]} | {
            self.link_index[f"{f}_{k}"] for f in FINGERS for k in ("knuckle", "proximal", "distal")
        }
        self.arm_efforts = [link.effort for link in ARM_LINKS]
        for link in range(-1, p.getNumJoints(self.robot, physicsClientId=c)):
            p.changeDynamics(self.robot, link, linearDamping=0.0, angularDamping=0.0, physicsClientId=c)
        for f in FINGERS:
            for k in ("knuckle", "proximal", "distal"):
                p.changeDynamics(
                    self.robot,
                    self.link_index[f"{f}_{k}"],
                    lateralFriction=BH8_282.finger_friction,
                    spinningFriction=0.002,
                    frictionAnchor=1,
                    physicsClientId=c,
                )
        hand_joints = {"f1_spread": self.joint_index["f1_spread"], "f2_spread": self.joint_index["f2_spread"]}
        for f in FINGERS:
            for k in ("proximal", "distal"):
                hand_joints[f"{f}_{k}"] = self.joint_index[f"{f}_{k}"]
        self.hand = BarrettHand(c, self.robot, hand_joints, self.link_index, self.step, self.dt)
        self.ft = ForceTorqueSensor(c, self.robot, self.joint_index[WRIST_FT.joint_name])
        self.home = np.radians(HOME_DEG)
        self._arm_target = self.home.copy()
        self.set_arm(self.home)
        self.hand.set_angles(spread=0.0, proximal=0.0)
        self.time = 0.0

    def _link_name(self, index: int) -> str:
        for name, idx in self.link_index.items():
            if idx == index:
                return name
        return f"link index {index}"

    def step(self, n: int = 1) -> None:
        """Advance the simulation ``n`` time steps (``dt`` each), recording the sensor if asked."""
        for _ in range(int(n)):
            p.stepSimulation(physicsClientId=self.client)
            self.time += self.dt
            if self._recording is not None:
                self._recording.append((self.time, self.ft.read_raw()))

    def reset(self) -> None:
        """Remove every object, put the arm at home and open the hand."""
        for obj in list(self.objects.values()):
            self.remove_object(obj)
        self.set_arm(self.home)
        self.hand.set_angles(spread=0.0, proximal=0.0)
        self.ft.set_baseline(np.zeros(6))

    def close(self) -> None:
        """Disconnect from pybullet (idempotent)."""
        if not self._closed:
            p.disconnect(physicsClientId=self.client)
            self._closed = True

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` disconnected the rig from its simulation."""
        return self._closed

    def _require_open(self) -> None:
        """RuntimeError once the rig is closed (instead of pybullet's "Not connected to physics server")."""
        if self._closed:
            raise RuntimeError("the Rig is closed: its simulation was disconnected by close(); make a new Rig")

    def __enter__(self) -> Rig:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def frame_viewer(
        self, target=None, distance: float | None = None, yaw_deg: float = 65.0, pitch_deg: float = -35.0
    ) -> ViewerCamera:
        """Point the window camera (``gui=True``) at the arm and the table, and return it.

        By default the camera looks, from the front left and above (``yaw_deg``, ``pitch_deg``),
        at the robot and the table centred in the window, from the ``distance`` at which the
        bounding boxes of the robot's links and of the table just fit it (:data:`VIEWER_VFOV_DEG`,
        :data:`VIEWER_ASPECT`, with :data:`VIEWER_MARGIN` of room). In DIRECT mode nothing is
        shown; the camera is still computed and returned. In the window, drag to turn the view,
        scroll to zoom.
        """
        if not (np.isfinite(yaw_deg) and np.isfinite(pitch_deg) and -90.0 < pitch_deg < 90.0):
            raise ValueError(f"yaw_deg must be finite and pitch_deg within (-90, 90), got {yaw_deg!r}, {pitch_deg!r}")
        c = self.client
        boxes = [
            p.getAABB(self.robot, link, physicsClientId=c)
            for link in range(-1, p.getNumJoints(self.robot, physicsClientId=c))
        ]
        boxes.append(p.getAABB(self.scene.table, -1, physicsClientId=c))
        lo, hi = np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)
        corners = np.array(
            [
                [x, y, z, 1.0]
                for b_lo, b_hi in boxes
                for x in (b_lo[0], b_hi[0])
                for y in (b_lo[1], b_hi[1])
                for z in (b_lo[2], b_hi[2])
            ]
        )
        centre = (lo + hi) / 2 if target is None else as_point(target, "target")
        if distance is None:
            proj = np.reshape(p.computeProjectionMatrixFOV(VIEWER_VFOV_DEG, VIEWER_ASPECT, 0.01, 100.0), (4, 4), "F")

            def seen(d):  # view matrix from d, and where the corners land in the window (-1..1 across)
                view = np.reshape(
                    p.computeViewMatrixFromYawPitchRoll(centre, d, yaw_deg, pitch_deg, 0.0, 2), (4, 4), "F"
                )
                clip = corners @ (proj @ view).T
                return view, (np.full((1, 2), np.inf) if np.any(clip[:, 3] <= 0.01) else clip[:, :2] / clip[:, 3:])

            passes = 3 if target is None else 1
            for i in range(passes):  # fit the distance; between passes, move the target to centre the view
                near, far = 0.0, 1.0
                while np.abs(seen(far)[1]).max() > 1 / VIEWER_MARGIN:
                    near, far = far, 2 * far
                for _ in range(40):
                    mid = (near + far) / 2
                    near, far = (near, mid) if np.abs(seen(mid)[1]).max() <= 1 / VIEWER_MARGIN else (mid, far)
                distance = far
                view, xy = seen(distance)
                half_height = distance * np.tan(np.radians(VIEWER_VFOV_DEG) / 2)
                offset = (xy.max(axis=0) + xy.min(axis=0)) / 2 * (half_height * VIEWER_ASPECT, half_height)
                if i < passes - 1:
                    centre = centre + offset[0] * view[0, :3] + offset[1] * view[1, :3]
        elif not (np.isfinite(distance) and distance > 0):
            raise ValueError(f"distance must be a positive number of metres, got {distance!r}")
        camera = ViewerCamera(tuple(float(v) for v in centre), float(distance), float(yaw_deg), float(pitch_deg))
        if p.getConnectionInfo(physicsClientId=c)["connectionMethod"] == p.GUI:
            p.resetDebugVisualizerCamera(
                camera.distance, camera.yaw_deg, camera.pitch_deg, camera.target, physicsClientId=c
            )
        return camera

    @property
    def table(self) -> TableSpec:
        """The table's :class:`TableSpec` (where it stands, its size and height)."""
        return self.scene.table_spec

    @property
    def table_top_z(self) -> float:
        """Height of the table top above the floor (m)."""
        return self.scene.table_spec.top_z

    # ------------------------------------------------------------------ objects
    def add_object(
        self,
        spec,
        xy,
        yaw_rad: float = 0.0,
        seed: int | None = None,
        *,
        check_penetration: bool = True,
        textured: bool = True,
    ) -> SceneObject:
        """Place the object ``spec`` (an :class:`~recoglib.sim.objects.ObjectSpec`) upright on the table at ``xy``.

        ``xy`` (m, world frame) must lie on the table top, ``yaw_rad`` (rad) turns the object about the
        vertical. An object that would reach more than :data:`PENETRATION_TOLERANCE` into an
        object already placed (or into the table) raises ValueError naming both and the depth;
        touching is allowed. ``check_penetration=False`` skips that check (the simulation then
        pushes the bodies apart as it runs): only for reproducing a stored layout that overlaps.
        ``textured=False`` leaves the object's texture off, for a rig that only simulates (no
        image of it is taken): :func:`recoglib.scenes.draw_placements` tries its placements so.
        """
        self._require_open()
        try:
            xy_arr = as_vector(xy, 2, "xy")
        except ValueError:
            raise ValueError(f"xy must be two finite numbers (m), got {xy!r}") from None
        yaw_rad = real("yaw_rad", yaw_rad, unit="rad")
        if not self.table.contains(xy_arr):
            (x0, x1), (y0, y1) = self.table.x_range, self.table.y_range
            raise ValueError(
                f"xy {tuple(np.round(xy_arr, 3))} is off the table top "
                f"(x in [{x0:.2f}, {x1:.2f}], y in [{y0:.2f}, {y1:.2f}] m)"
            )
        body = spawn_on(
            self.client,
            spec,
            self.table.top_z,
            tuple(xy_arr),
            yaw_rad=float(yaw_rad),
            seed=self.seed if seed is None else seed,
            textured=textured,
        )
        name = getattr(spec, "name", f"body{body}")
        if check_penetration:
            try:
                self._check_no_penetration(body, name)
            except ValueError:
                p.removeBody(body, physicsClientId=self.client)
                raise
        return self._register(body, spec, name, yaw_rad)

    def _check_no_penetration(self, body: int, name: str) -> None:
        """ValueError when ``body`` reaches deeper than :data:`PENETRATION_TOLERANCE` into another
        object or the table (pybullet's closest points at zero distance: a negative distance is a
        penetration depth)."""
        others = [(o.name, b) for b, o in self.objects.items()] + [("table", self.scene.table)]
        for other, b in others:
            pts = p.getClosestPoints(body, b, 0.0, physicsClientId=self.client)
            depth = -min((pt[8] for pt in pts), default=0.0)
            if depth > PENETRATION_TOLERANCE:
                raise ValueError(
                    f"{name!r} would reach {depth * 1000:.1f} mm into {other!r} (more than the "
                    f"{PENETRATION_TOLERANCE * 1000:.0f} mm allowed): two bodies cannot share space; "
                    "place it further apart"
                )

    def _register(self, body: int, spec, name: str, yaw_rad: float) -> SceneObject:
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        obj = SceneObject(body=body, spec=spec, name=name, position=tuple(pos), orientation=tuple(orn), yaw_rad=yaw_rad)
        self.objects[body] = obj
        return obj

    def remove_object(self, obj: SceneObject) -> None:
        """Remove ``obj`` from the simulation and from ``objects``; ValueError if it is not in this world."""
        self._require(obj)
        p.removeBody(obj.body, physicsClientId=self.client)
        del self.objects[obj.body]

    def _require(self, obj: SceneObject) -> int:
        """The body of ``obj``; ValueError if it is not an object of this rig's world."""
        if not isinstance(obj, SceneObject):
            raise ValueError(f"not an object of this rig: expected a SceneObject, got {obj!r}")
        if obj.body not in self.objects:
            raise ValueError(
                f"{obj!r} is not an object of this rig: its body does not exist in this world: not in this rig "
                f"(removed, or from another rig); the rig's objects are bodies {sorted(self.objects)}"
            )
        return obj.body

    def object_pose(self, obj: SceneObject) -> np.ndarray:
        """Current 4x4 pose of ``obj``'s base frame in the world."""
        self._require(obj)
        pos, orn = p.getBasePositionAndOrientation(obj.body, physicsClientId=self.client)
        return transform(np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3), pos)

    def object_mass(self, obj: SceneObject) -> float:
        """Simulated mass of ``obj`` (kg)."""
        self._require(obj)
        return float(p.getDynamicsInfo(obj.body, -1, physicsClientId=self.client)[0])

    def settle(self, seconds: float = 0.5) -> None:
        """Let the world run ``seconds`` with the robot holding still (objects come to rest)."""
        self.step(int(round(seconds / self.dt)))

    # ------------------------------------------------------------------ arm
    @property
    def q(self) -> np.ndarray:
        """Current arm joint angles (rad, S1..W2)."""
        states = p.getJointStates(self.robot, self.arm_joints, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def _command_arm(self, q) -> None:
        self._arm_target = np.asarray(q, dtype=float).copy()
        p.setJointMotorControlArray(
            self.robot,
            self.arm_joints,
            p.POSITION_CONTROL,
            targetPositions=list(q),
            forces=self.arm_efforts,
            positionGains=[0.3] * 7,
            velocityGains=[1.0] * 7,
            physicsClientId=self.client,
        )

    def set_arm(self, q) -> None:
        """Put the arm at ``q`` (rad) at once, without simulating the motion, and hold it there."""
        q = np.asarray(q, dtype=float)
        PA10.check_limits(q)
        for j, v in zip(self.arm_joints, q):
            p.resetJointState(self.robot, j, float(v), 0.0, physicsClientId=self.client)
        self._command_arm(q)

    def move_arm(self, q, duration: float = 1.0) -> None:
        """Drive the arm to ``q`` (rad) in ``duration`` s along a smooth joint-space path."""
        q = np.asarray(q, dtype=float)
        PA10.check_limits(q)
        self.follow([self._arm_target, q], duration)

    def follow(self, path, duration: float) -> None:
        """Track a joint path (K, 7) in ``duration`` s: targets interpolated linearly between the
        waypoints, timed by a cosine (smooth start and stop) profile."""
        path = np.asarray(path, dtype=float)
        PA10.check_limits(path)
        if duration <= 0:
            raise ValueError(f"duration must be positive, got {duration}")
        steps = max(1, int(round(duration / self.dt)))
        s = 0.5 - 0.5 * np.cos(np.pi * np.arange(1, steps + 1) / steps)
        u = s * (len(path) - 1)
        k = np.minimum(u.astype(int), len(path) - 2) if len(path) > 1 else np.zeros(steps, int)
        for i in range(steps):
            if len(path) == 1:
                q = path[0]
            else:
                w = u[i] - k[i]
                q = (1 - w) * path[k[i]] + w * path[k[i] + 1]
            self._command_arm(q)
            self.step()

    def link_pose(self, link: str) -> np.ndarray:
        """World pose (4x4) of a URDF link's frame, e.g. ``"ft_sensor"`` (the flange), ``"palm"``, ``"camera"``."""
        if link not in self.link_index:
            raise ValueError(f"unknown link {link!r}; links: {sorted(self.link_index)}")
        idx = self.link_index[link]
        if idx < 0:  # pybullet reports the base's centre of mass; undo the inertial offset
            com_pos, com_orn = p.getBasePositionAndOrientation(self.robot, physicsClientId=self.client)
            info = p.getDynamicsInfo(self.robot, -1, physicsClientId=self.client)
            inv_pos, inv_orn = p.invertTransform(info[3], info[4])
            pos, orn = p.multiplyTransforms(com_pos, com_orn, inv_pos, inv_orn)
        else:
            st = p.getLinkState(self.robot, idx, computeForwardKinematics=True, physicsClientId=self.client)
            pos, orn = st[4], st[5]
        return transform(np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3), pos)

    def flange_pose(self) -> np.ndarray:
        """World pose (4x4) of the flange: the wrist force-torque sensor's frame, link ``"ft_sensor"``."""
        return self.link_pose("ft_sensor")

    def palm_pose(self) -> np.ndarray:
        """World pose (4x4) of the hand's ``"palm"`` link frame."""
        return self.link_pose("palm")

    def camera_pose(self) -> np.ndarray:
        """World pose of the left camera's optical frame (OpenCV: z forward, x right, y down)."""
        return self.link_pose("camera")

    def capture(self, seed: int = 0, right: bool = True) -> StereoCapture:
        """Render the stereo pair from the camera on the arm (left camera at :meth:`camera_pose`)."""
        self._require_open()
        return self.camera.capture(self.client, self.camera_pose(), seed=seed, right=right)

    # ------------------------------------------------------------------ inverse kinematics
    @contextlib.contextmanager
    def _arm_posed(self, q):
        """The arm's joints set to ``q`` (no simulation step) for the ``with`` block, then restored."""
        saved = self.q
        for j, v in zip(self.arm_joints, q):
            p.resetJointState(self.robot, j, float(v), 0.0, physicsClientId=self.client)
        try:
            yield
        finally:
            for j, v in zip(self.arm_joints, saved):
                p.resetJointState(self.robot, j, float(v), 0.0, physicsClientId=self.client)

    def _collides(self, q, margin: float = 0.0, ignore=()) -> list[str]:
        """Names of the scene bodies the robot would touch at ``q`` (the arm state is restored)."""
        hits = []
        others = [("table", self.scene.table), ("floor", self.scene.floor), ("backdrop", self.scene.backdrop)]
        others += [(o.name, b) for b, o in self.objects.items() if b not in ignore]
        with self._arm_posed(q):
            for name, body in others:
                pts = p.getClosestPoints(self.robot, body, margin, physicsClientId=self.client)
                if any(pt[3] >= 0 for pt in pts):  # the base link stands on the floor by design
                    hits.append(name)
        return hits

    def solve_ik(
        self,
        T_world_tool,
        tool=None,
        seed: int = 0,
        q0=None,
        restarts: int = 12,
        collision_margin: float = 0.005,
        ignore=(),
    ) -> IKResult:
        """A collision-free joint configuration placing ``tool`` (``T_flange_tool``) at ``T_world_tool``.

        Raises :class:`~recoglib.sim.kinematics.ReachError` (a ValueError) saying why when the pose
        is out of reach: the wrist-centre distance from the shoulder, the joint limits that block
        the best attempt, or the scene bodies every solution would hit.
        """
        tool = np.eye(4) if tool is None else np.asarray(tool, dtype=float)
        T_flange = np.asarray(T_world_tool, dtype=float) @ np.linalg.inv(tool)
        check_reach(T_flange)
        results = PA10.ik(T_flange, q0=self.q if q0 is None else q0, q_rest=self.home, seed=seed, restarts=restarts)
        converged = [r for r in results if r.converged]
        if not converged:
            best = results[0]
            limits = ", ".join(f"{n} at {np.degrees(best.q[PA10.names.index(n)]):+.0f} deg" for n in best.at_limits)
            raise ReachError(
                f"pose out of reach within the joint limits: the best attempt stays "
                f"{best.position_error * 1000:.1f} mm / {best.angle_error_deg:.1f} deg away"
                + (f", blocked by {limits}" if limits else "")
            )
        blocked = []
        for r in converged:
            hits = self._collides(r.q, collision_margin, ignore)
            if not hits:
                return r
            blocked.extend(hits)
        raise ReachError(f"pose reachable only with the robot touching the {', '.join(sorted(set(blocked)))}")

    def look_at(
        self,
        target,
        azimuth_deg: float,
        elevation_deg: float,
        distance: float,
        roll_deg: float = 0.0,
        seed: int = 0,
        settle_steps: int = 24,
    ) -> ViewPose:
        """Move the arm so the camera looks at ``target`` from the given viewpoint; returns the :class:`ViewPose`.

        The arm is placed at the IK solution (the joint-space path there is not simulated) and
        the world runs ``settle_steps`` steps; the pose reached is read back from the simulation.
        Raises ValueError for a target behind the robot (x <= 0) and
        :class:`~recoglib.sim.kinematics.ReachError` for a viewpoint out of reach.
        """
        t = as_point(target, "target")
        if t[0] <= 0.0:
            raise ValueError(f"target {tuple(np.round(t, 3))} is behind the robot (x <= 0); the workspace is in front")
        T_req = viewpoint_pose(t, azimuth_deg, elevation_deg, distance, roll_deg)
        sol = self.solve_ik(T_req, tool=T_FLANGE_CAM, seed=seed)
        self.set_arm(sol.q)
        self.step(settle_steps)
        T = self.camera_pose()
        dp, da = pose_error(T, T_req)
        v = t - T[:3, 3]
        miss = float(np.linalg.norm(v - (v @ T[:3, 2]) * T[:3, 2]))
        return ViewPose(
            q=self.q,
            T_world_cam=T,
            T_requested=T_req,
            position_error=float(dp),
            angle_error_deg=float(np.degrees(da)),
            axis_miss=miss,
            target=t,
            azimuth_deg=float(azimuth_deg),
            elevation_deg=float(elevation_deg),
            distance=float(distance),
        )

    def free_camera_capture(
        self,
        target,
        azimuth_deg: float,
        elevation_deg: float,
        distance: float,
        seed: int = 0,
        right: bool = True,
        hide_robot: bool = True,
        roll_deg: float = 0.0,
    ) -> StereoCapture:
        """Render the stereo pair from a free camera at the viewpoint (no arm motion).

        With ``hide_robot`` the robot is moved out of the world for the render, so it cannot occlude
        the view, and put back afterwards.
        """
        T = viewpoint_pose(target, azimuth_deg, elevation_deg, distance, roll_deg)
        if not hide_robot:
            return self.camera.capture(self.client, T, seed=seed, right=right)
        # (pybullet's base position is that of the base's centre of mass, not of its link frame)
        pos, orn = p.getBasePositionAndOrientation(self.robot, physicsClientId=self.client)
        p.resetBasePositionAndOrientation(self.robot, (pos[0], pos[1], pos[2] - 50.0), orn, physicsClientId=self.client)
        try:
            return self.camera.capture(self.client, T, seed=seed, right=right)
        finally:
            p.resetBasePositionAndOrientation(self.robot, pos, orn, physicsClientId=self.client)

    def hang_mass(self, mass: float, point=(0.0, 0.0, 0.3), settle: float = 1.5, window: float = 0.5):
        """Check the wrist sensor with a calibration weight: tare, hang ``mass`` (kg) from the palm, read.

        The weight is a 2 cm sphere pinned (point-to-point constraint) to the palm at ``point``
        (m, palm frame, default 0.3 m out along the palm axis); after ``settle`` s the tared
        reading is averaged over ``window`` s and the weight is removed again. Returns
        ``(wrench, gravity_in_sensor)``: the mean tared wrench (N, N*m, sensor frame) and the unit
        gravity direction in the sensor frame, so ``wrench[:3] @ gravity / GRAVITY`` is the mass read.
        A mass outside (0, :data:`HANG_MASS_MAX`] kg (grams given as kilograms) raises ValueError.
        """
        self._require_open()
        mass = real("mass", mass, unit="kg", low=0.0, high=HANG_MASS_MAX, low_open=True)
        pt = as_point(point, "point")
        settle = real("settle", settle, unit="s", low=0.0, high=60.0)
        window = real("window", window, unit="s", low=2 * self.dt, high=60.0)
        self.step(int(round(0.2 / self.dt)))
        tare, _ = self.ft.average(self.step, max(2, int(round(window / self.dt))), raw=True)
        self.ft.set_baseline(tare)
        c = self.client
        palm = self.palm_pose()
        start = palm[:3, :3] @ pt + palm[:3, 3]
        col = p.createCollisionShape(p.GEOM_SPHERE, radius=0.02, physicsClientId=c)
        body = p.createMultiBody(float(mass), col, basePosition=start.tolist(), physicsClientId=c)
        cid = p.createConstraint(
            self.robot,
            self.link_index["palm"],
            body,
            -1,
            p.JOINT_POINT2POINT,
            (0, 0, 0),
            pt.tolist(),
            (0, 0, 0),
            physicsClientId=c,
        )
        try:
            self.step(int(round(settle / self.dt)))
            wrench, _ = self.ft.average(self.step, max(2, int(round(window / self.dt))))
            return wrench, self.ft.gravity_in_sensor()
        finally:
            p.removeConstraint(cid, physicsClientId=c)
            p.removeBody(body, physicsClientId=c)
            self.step(int(round(0.2 / self.dt)))

    # ------------------------------------------------------------------ grasping
    def geometry(self, obj: SceneObject) -> ObjectGeometry:
        """The planner's view of ``obj``: shape, extents and the pose of its bounding-box centre.

        Objects with an ``ObjectSpec`` are described by the spec (meshes by their bounding box);
        raw bodies by their collision shape.
        """
        spec = obj.spec
        if spec is not None and hasattr(spec, "local_bounds"):
            pos, quat = object_pose(self.client, obj.body)
            T = transform(np.asarray(p.getMatrixFromQuaternion(quat)).reshape(3, 3), pos)
            lo, hi = np.asarray(spec.local_bounds)
            T[:3, 3] = T[:3, :3] @ ((lo + hi) / 2) + T[:3, 3]
            shape = spec.shape if spec.shape in ("box", "cylinder", "sphere") else "mesh"
            return ObjectGeometry(shape, tuple(float(v) for v in hi - lo), T)
        return geometry_from_body(self.client, obj.body)

    def _cartesian_path(self, T_from, T_to, q_start, steps: int) -> np.ndarray:
        """Joint waypoints moving the palm in a straight line (same orientation) from T_from to T_to."""
        qs = [q_start]
        q = q_start
        for k in range(1, steps + 1):
            T = T_from.copy()
            T[:3, 3] = T_from[:3, 3] + (T_to[:3, 3] - T_from[:3, 3]) * k / steps
            res = PA10.ik(T @ np.linalg.inv(T_FLANGE_PALM), q0=q, q_rest=self.home, restarts=0)
            best = res[0]
            if not best.converged:
                raise ReachError(
                    f"straight-line path leaves the arm's reach at {tuple(np.round(T[:3, 3], 3))} "
                    f"({best.position_error * 1000:.1f} mm off)"
                )
            q = best.q
            qs.append(q)
        return np.array(qs)

    def _head_clearance(self, q, body: int, reach: float = 0.2) -> float:
        """Distance (m) from the stereo head (link ``camera``) to ``body`` with the arm at ``q``,
        ``reach`` when farther (the arm state is restored)."""
        with self._arm_posed(q):
            pts = p.getClosestPoints(
                self.robot, body, reach, linkIndexA=self.link_index["camera"], physicsClientId=self.client
            )
        return float(min((pt[8] for pt in pts), default=reach))

    def _plan_reachable(
        self, geom: ObjectGeometry, approach, lift: float, seed: int, ignore, mass=None, friction=None, spread=None
    ):
        """A grasp plan with its joint paths: the pre-grasp configuration, the straight approach and
        the lift (:meth:`_plan_approaches`). With a grasped body (``ignore[0]``), the head-clearance
        rule: if the stereo head clears the body by less than :data:`HEAD_CLEARANCE` at the grasp
        pose, the grasp is planned again with the hand turned 180 deg about the approach
        (``plan_grasp(turned=True)``), and that plan is kept if the arm can execute it and the head
        then clears the body by more; otherwise the first plan stands."""
        out = self._plan_approaches(geom, approach, lift, seed, ignore, mass, friction, spread, False)
        if not ignore:
            return out
        body = ignore[0]
        clearance = self._head_clearance(out[2][-1], body)
        if clearance >= HEAD_CLEARANCE:
            return out
        try:
            alt = self._plan_approaches(geom, approach, lift, seed, ignore, mass, friction, spread, True)
        except ReachError:
            return out
        return alt if self._head_clearance(alt[2][-1], body) > clearance else out

    def _plan_approaches(
        self, geom: ObjectGeometry, approach, lift: float, seed: int, ignore, mass, friction, spread, turned: bool
    ):
        """A grasp plan (``turned`` as :func:`~recoglib.sim.grasp.plan_grasp` takes it) with its joint
        paths. For a default side grasp, horizontal approaches turned 0, -45, +45, -90 and +90 deg
        from the radial direction are tried in turn; the first the arm can execute is used. A tuple
        of approach kinds (e.g. ``("side", "top")``, :data:`~recoglib.sim.grasp.APPROACH_KINDS` each) or ``"any"``
        (:func:`_approach_kinds`) tries each in turn, a side one with its five directions. An
        object the hand cannot take raises :class:`~recoglib.sim.grasp.GraspRefused` first."""
        candidates, labels = [], []
        for kind in _approach_kinds(approach, geom):
            if kind is None:
                kind = default_approach_kind(geom)
            if isinstance(kind, str) and kind == "side":
                radial = np.arctan2(geom.centre[1], geom.centre[0])
                for da in (0.0, -45.0, 45.0, -90.0, 90.0):
                    a = radial + np.radians(da)
                    candidates.append(np.array([np.cos(a), np.sin(a), 0.0]))
                    labels.append(f"side approach turned {da:+.0f} deg")
            else:
                candidates.append(kind)
                labels.append(f"{kind} approach" if isinstance(kind, str) else "approach")
        errors = []
        for cand, label in zip(candidates, labels):
            plan = plan_grasp(
                geom, self.table.top_z, approach=cand, spread=spread, mass=mass, friction=friction, turned=turned
            )
            try:
                return (plan, *self._grasp_paths(plan, lift, seed, ignore))
            except ReachError as exc:
                if len(candidates) == 1:
                    raise
                errors.append(f"{label}: {exc}")
        raise ReachError("; ".join(errors))

    def _grasp_paths(self, plan, lift: float, seed: int, ignore):
        """Pre-grasp configuration, straight approach path and lift path of ``plan``; ReachError if
        the arm cannot follow them or the hand would hit the scene at the grasp pose."""
        pre = self.solve_ik(plan.T_world_pregrasp, tool=T_FLANGE_PALM, seed=seed, q0=self.home)
        path = self._cartesian_path(plan.T_world_pregrasp, plan.T_world_palm, pre.q, 12)
        T_lift = plan.T_world_palm.copy()
        T_lift[2, 3] += lift
        lift_path = self._cartesian_path(plan.T_world_palm, T_lift, path[-1], 10)
        hits = self._collides(path[-1], 0.0, ignore)
        if hits:
            raise ReachError("the hand would hit the " + ", ".join(hits) + " at the grasp pose")
        return pre.q, path, lift_path

    def _grasp_target(self, obj):
        """``(geometry, body, true mass, friction)`` of a scene object, or of a bare world point
        (a 4 cm sphere there, no body, mass and friction unknown)."""
        if isinstance(obj, SceneObject):
            self._require(obj)
            friction = float(p.getDynamicsInfo(obj.body, -1, physicsClientId=self.client)[1])
            return self.geometry(obj), obj.body, self.object_mass(obj), friction
        point = as_point(obj, "grasp target")
        return ObjectGeometry("sphere", (0.04, 0.04, 0.04), transform(None, point)), None, None, None

    def _heights(self, exclude: int) -> dict[int, float]:
        """Height (m) of every object's base frame but ``exclude``'s, by body."""
        return {b: float(self.object_pose(o)[2, 3]) for b, o in self.objects.items() if b != exclude}

    def _others_lifted(self, heights0: dict[int, float], threshold: float) -> tuple[str, ...]:
        """Names of the objects of ``heights0`` now ``threshold`` (m) higher and off the table."""
        up = []
        for b, z0 in heights0.items():
            if b not in self.objects:
                continue
            risen = self.object_pose(self.objects[b])[2, 3] - z0
            if risen >= threshold and not p.getContactPoints(b, self.scene.table, physicsClientId=self.client):
                up.append(self.objects[b].name)
        return tuple(up)

    def _hold_observation(
        self, obj, body: int, lift: float, rise: float, slip: float, mass: float, closed, others_lifted=()
    ) -> HoldObservation:
        """The contacts and motions that decide a grasp's outcome, read from the simulation."""
        scene_bodies = (self.scene.table, self.scene.floor, self.scene.backdrop)
        hand_on_scene = sorted(
            {
                self._link_name(c[3])
                for b in scene_bodies
                for c in p.getContactPoints(self.robot, b, physicsClientId=self.client)
            }
        )
        arm_links = sorted(
            {
                self._link_name(c[4])
                for c in p.getContactPoints(body, self.robot, physicsClientId=self.client)
                if c[4] not in self._hand_links
            }
        )
        return HoldObservation(
            lift=float(lift),
            rise=rise,
            finger_contacts=sum(bool(self.hand.contacts(f, other=body)) for f in FINGERS),
            fingers_stopped=closed.fingers_stopped,
            on_table=bool(p.getContactPoints(body, self.scene.table, physicsClientId=self.client)),
            robot_on_scene=tuple(hand_on_scene),
            arm_links=tuple(arm_links),
            slip=slip,
            mass=float(mass),
            others_lifted=tuple(others_lifted),
        )

    def _settle_load(self, settle: float, max_settle: float) -> None:
        """Let the world run ``settle`` s, then up to ``max_settle`` s more until the load hangs still:
        the force along gravity varies over 0.1 s by less than :data:`SETTLED_FORCE_STD` plus the
        spread the sensor's noise alone gives (95 % of still windows), so a noisy sensor does not
        wait out ``max_settle`` on a load that hangs still."""
        self.step(self._steps(settle))
        still = SETTLED_FORCE_STD + self.ft.still_force_spread(0.1)
        for _ in range(int(np.ceil(max_settle / 0.1))):
            _, block = self.ft.average(self.step, self._steps(0.1))
            if np.std(block[:, :3] @ self.ft.gravity_in_sensor()) < still:
                break

    def _steps(self, seconds: float) -> int:
        """Simulation steps in ``seconds`` (at least one)."""
        return max(1, int(round(seconds / self.dt)))

    def _close_on(self, body, plan):
        """Close the hand (TorqueSwitch); fingers predicted to meet the object later close slower."""
        speeds = None
        if plan.contact_deg:
            speeds = np.clip(np.asarray(plan.contact_deg) / max(plan.contact_deg), 0.2, 1.0)
        return self.hand.close(speeds=speeds)

    def _run_grasp(self, obj, body, plan, paths, lift, settle, window, max_settle, place_back, checks):
        """Tare, approach, close, lift, settle, measure, release; returns the record of it all as
        ``(trace, closed, mass, mass_se, mean wrench, observation or None)``."""
        pre_q, approach_path, lift_path = paths
        self.hand.set_angles(spread=plan.spread, proximal=0.0)
        self.set_arm(pre_q)
        self.step(self._steps(0.3))
        phases, rolling, obs = [], None, None
        self._recording = []
        try:
            t0 = self.time
            phases.append(("tare", 0.0))
            tare, _ = self.ft.average(self.step, self._steps(0.25), raw=True)
            self.ft.set_baseline(tare)
            z0 = None if body is None else self.object_pose(obj)[2, 3]
            heights0 = {} if body is None else self._heights(body)
            phases.append(("approach", self.time - t0))
            self.follow(approach_path, 0.6)
            self.step(self._steps(0.1))
            phases.append(("close", self.time - t0))
            if body is not None:
                # pybullet's joint force-torque sensing leaves out the torques of rolling-friction
                # contacts (see recoglib.sim.ft_sensor): the held object rolls without resistance
                rolling = p.getDynamicsInfo(body, -1, physicsClientId=self.client)[6]
                p.changeDynamics(body, -1, rollingFriction=0.0, physicsClientId=self.client)
            closed = self._close_on(body, plan)
            phases.append(("lift", self.time - t0))
            self.follow(lift_path, 1.0)
            phases.append(("settle", self.time - t0))
            self._settle_load(settle, max_settle)
            phases.append(("measure", self.time - t0))
            T_po0 = None if body is None else np.linalg.inv(self.palm_pose()) @ self.object_pose(obj)
            mean, samples = self.ft.average(self.step, self._steps(window))
            mass, mass_se = estimate_mass(samples, self.ft.gravity_in_sensor())
            if body is not None:
                T_po1 = np.linalg.inv(self.palm_pose()) @ self.object_pose(obj)
                slip = float(np.linalg.norm(T_po1[:3, 3] - T_po0[:3, 3]))
                rise = float(self.object_pose(obj)[2, 3] - z0)
                others = self._others_lifted(heights0, checks.min_rise_fraction * lift)
                obs = self._hold_observation(obj, body, lift, rise, slip, mass, closed, others)
            if place_back:
                phases.append(("release", self.time - t0))
                self._release(
                    obs is not None and obs.rise >= checks.min_rise_fraction * lift, pre_q, approach_path, lift_path
                )
        finally:
            rec = self._recording
            self._recording = None
            if body is not None and rolling is not None:
                p.changeDynamics(body, -1, rollingFriction=rolling, physicsClientId=self.client)
        times = np.array([r[0] for r in rec]) - t0
        wrench = np.array([r[1] for r in rec]) - self.ft.baseline
        return ForceTrace(times, wrench, tuple(phases)), closed, mass, mass_se, mean, obs

    def _release(self, held: bool, pre_q, approach_path, lift_path) -> None:
        """Put a held object back where it was, let go and withdraw along the approach; with nothing
        (or nothing useful) in the hand, let go where it is and withdraw."""
        if held:
            self.follow(lift_path[::-1], 1.0)
            self.hand.open()
            self.follow(approach_path[::-1], 0.5)
        else:
            self.hand.open()
            self.follow([lift_path[-1], pre_q], 0.5)

    def grasp_lift_weigh(
        self,
        obj,
        approach=None,
        lift: float = 0.10,
        timing: WeighTiming = DEFAULT_TIMING,
        place_back: bool = True,
        seed: int = 0,
        checks: GraspChecks = DEFAULT_CHECKS,
        geometry: ObjectGeometry | None = None,
        spread: float | None = None,
        known_mass: bool = True,
    ) -> WeighResult:
        """Grasp ``obj``, lift it ``lift`` m, and weigh it with the wrist sensor.

        ``obj`` is a :class:`SceneObject`, or a world point (3 numbers) to grasp at -- with nothing
        there the hand closes on empty air and the result says so. ``approach``: None (top-down
        over the centre; from the side for tall objects), ``"top"``, ``"side"``, a world vector, a
        tuple of kinds tried in turn until one is reachable (``("side", "top")``: the side
        approaches, then from the top), or ``"any"``: the default kind, then the other.

        Steps: the planner refuses an object the hand cannot take before the arm moves
        (``too_wide``, ``too_heavy``: :func:`~recoglib.sim.grasp.check_graspable`, from the object's
        size and its specified mass and friction), or one it cannot reach (``out_of_reach``). The
        plan of an object is turned 180 deg about the approach when the stereo head would come within
        :data:`HEAD_CLEARANCE` of it (the plan's ``turned``; :meth:`_plan_reachable`). The
        arm is placed at the pre-grasp pose (10 cm back along the approach) with the hand open;
        after 0.3 s the sensor is tared over 0.25 s; the palm moves straight in (0.6 s), the hand
        closes (TorqueSwitch, until contact), the palm rises ``lift`` m in 1 s, the world settles
        ``timing.settle`` s, and up to ``timing.max_settle`` s more until the load hangs still (the
        force along gravity steady to ``SETTLED_FORCE_STD`` over 0.1 s), and the sensor is averaged
        over ``timing.window`` s (:class:`~recoglib.sim.grasp.WeighTiming`). Whether the object was
        weighed is decided by :func:`~recoglib.sim.grasp.grasp_outcome` with ``checks``. With ``place_back`` a held
        object is then put down where it was and the hand withdrawn; if nothing came up, the hand
        opens where it is and withdraws.

        ``geometry`` plans the grasp on this :class:`ObjectGeometry` (world frame) instead of the
        object's bounding box, e.g. on one box of a box decomposition of the object (the grasp
        then closes on that part); ``spread`` (rad) sets the hand's preshape (None: the planner's
        choice, see :func:`~recoglib.sim.grasp.plan_grasp`). ``known_mass=False`` plans as a robot
        that has not yet lifted the object: the ``too_heavy`` check, which needs the object's mass, is
        skipped, and a load too heavy for the grip shows in the lift instead (it slips or drops).
        """
        self._require_open()
        if not isinstance(timing, WeighTiming):
            raise ValueError(f"timing must be a WeighTiming, got {type(timing).__name__}")
        _check_weigh_timing(lift, timing.settle, timing.window, timing.max_settle, self.dt)
        geom, body, true_mass, friction = self._grasp_target(obj)
        if geometry is not None:
            if not isinstance(geometry, ObjectGeometry):
                raise ValueError(f"geometry must be an ObjectGeometry, got {type(geometry).__name__}")
            geom = geometry
        empty = ForceTrace(np.zeros(0), np.zeros((0, 6)), ())
        self.hand.set_angles(spread=0.0, proximal=0.0)
        try:
            plan, *paths = self._plan_reachable(
                geom,
                approach,
                lift,
                seed,
                () if body is None else (body,),
                true_mass if known_mass else None,
                friction,
                spread,
            )
        except GraspRefused as exc:
            return WeighResult(
                lifted=False,
                failure=exc.failure,
                mass=None,
                mass_se=None,
                true_mass=true_mass,
                wrench=None,
                lift_height=0.0,
                plan=None,
                close=None,
                trace=empty,
            )
        except ReachError as exc:
            return WeighResult(
                lifted=False,
                failure=Failure("out_of_reach", f"grasp out of reach: {exc}"),
                mass=None,
                mass_se=None,
                true_mass=true_mass,
                wrench=None,
                lift_height=0.0,
                plan=plan_grasp(
                    geom,
                    self.table.top_z,
                    approach=_approach_kinds(approach, geom)[0],
                    spread=spread,
                ),
                close=None,
                trace=empty,
            )
        trace, closed, mass, mass_se, mean, obs = self._run_grasp(
            obj, body, plan, paths, lift, timing.settle, timing.window, timing.max_settle, place_back, checks
        )
        failure = _empty_hand(closed) if obs is None else grasp_outcome(obs, checks)
        weighed = failure is None
        return WeighResult(
            lifted=weighed,
            failure=failure,
            mass=mass if weighed else None,
            mass_se=mass_se if weighed else None,
            true_mass=true_mass,
            wrench=mean if weighed else None,
            lift_height=0.0 if obs is None else obs.rise,
            plan=plan,
            close=closed,
            trace=trace,
            slip=None if obs is None else obs.slip,
        )
