"""The BarrettHand BH8-282: its geometry, and a controller that closes it like the real one.

Geometry (Barrett Technology's BH8-series specification and kinematic description; the
numbers are those of the BH8-282 data sheet, rounded to the millimetre):

* The *palm* is a cylinder between the wrist mounting face and the *finger base plane*, 76 mm
  further along the palm axis. The palm frame has its origin at the centre of the mounting face
  and ``z`` along the palm normal (the approach direction, pointing out of the palm).
* The three fingers stand on a 25 mm radius around the palm centre (the spec's palm radius):
  F1 at ``x = -25 mm`` and F2 at ``x = +25 mm`` turn about palm-normal *spread* axes, together
  and symmetrically (F1 counter-clockwise, F2 clockwise, 0-180 deg); F3 sits at the palm centre
  and does not spread. At spread 0, F1 and F2 lie side by side and oppose F3 across the palm's
  ``y`` axis (the hand's closing direction); at 90 deg F1 and F2 face each other (a "T"); at
  180 deg all three fingers curl the same way (a hook).
* Each finger is three links, as the spec lists them: a 50 mm *knuckle* link from the spread axis
  out to the proximal joint, a 70 mm *proximal* link and a 50 mm *distal* link (to the tip). At
  proximal 0 deg the finger lies flat in the finger base plane, pointing radially out; closing
  turns it toward the palm normal. Ranges: proximal 0-140 deg, distal 0-48 deg.
* Mass 0.98 kg: palm 0.56 kg (motors and electronics), each finger 0.14 kg.

Actuation. One motor drives each finger through the *TorqueSwitch*: while the proximal link is
free, the distal link follows it at about 1/3 of its angle (48/140); when the proximal link meets
an object and stalls, a clutch locks it in place (the worm drive is not back-drivable) and the
motor keeps closing the distal link alone until it too stalls or reaches its limit. The hand then
holds its grip. :class:`BarrettHand` reproduces this with position motors with limited torque
(the torques below give fingertip forces of 15-20 N, the order of the BH8-282's rated 15 N
active fingertip force): it advances the proximal target at the finger speed, with the distal
target coupled to it; a proximal joint that lags its target by more than a few degrees has
stalled on contact, is held squeezing with its full torque, and the distal target advances
alone; a stalled distal joint is held squeezing too.

Frames and units: radians, metres, N*m; angles of the hand's API are in radians unless the name
says ``_deg``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

__all__ = ["BH8_282", "BarrettHand", "BarrettHandSpec", "CloseResult", "FingerState", "FINGERS", "palm_points"]

FINGERS = ("f1", "f2", "f3")


@dataclass(frozen=True)
class BarrettHandSpec:
    """Dimensions (m), masses (kg), ranges (rad) and drive limits of a BarrettHand.

    Defaults are the BH8-282 (see the module docstring). ``finger_positions`` gives each
    finger's spread axis in the palm frame, on the finger base plane, and ``finger_directions``
    the palm-frame angle (rad about the palm normal) its knuckle link points at spread 0.
    """

    palm_length: float = 0.076
    palm_radius: float = 0.045
    finger_base_radius: float = 0.025
    knuckle_length: float = 0.050
    proximal_length: float = 0.070
    distal_length: float = 0.050
    finger_width: float = 0.025
    finger_thickness: float = 0.020
    spread_range: tuple[float, float] = (0.0, np.pi)
    proximal_range: tuple[float, float] = (0.0, np.radians(140.0))
    distal_range: tuple[float, float] = (0.0, np.radians(48.0))
    coupling_ratio: float = 48.0 / 140.0
    palm_mass: float = 0.56
    knuckle_mass: float = 0.05
    proximal_mass: float = 0.06
    distal_mass: float = 0.03
    proximal_torque: float = 2.5
    distal_torque: float = 1.0
    spread_torque: float = 3.0
    finger_speed: float = np.radians(140.0)
    spread_speed: float = np.radians(180.0)
    finger_friction: float = 1.2
    finger_positions: tuple[tuple[float, float], ...] = ((-0.025, 0.0), (0.025, 0.0), (0.0, 0.0))
    finger_directions: tuple[float, ...] = (np.pi / 2, np.pi / 2, -np.pi / 2)

    def __post_init__(self):
        for name in (
            "palm_length",
            "palm_radius",
            "knuckle_length",
            "proximal_length",
            "distal_length",
            "finger_width",
            "finger_thickness",
            "palm_mass",
            "knuckle_mass",
            "proximal_mass",
            "distal_mass",
            "proximal_torque",
            "distal_torque",
            "spread_torque",
            "finger_speed",
            "spread_speed",
            "finger_friction",
        ):
            v = getattr(self, name)
            if not np.isfinite(v) or v <= 0:
                raise ValueError(f"BarrettHandSpec.{name} must be positive, got {v!r}")

    @property
    def finger_mass(self) -> float:
        """Mass of one finger (kg): its knuckle, proximal and distal links."""
        return self.knuckle_mass + self.proximal_mass + self.distal_mass

    @property
    def mass(self) -> float:
        """Total hand mass (kg)."""
        return self.palm_mass + 3 * self.finger_mass

    @property
    def reach(self) -> float:
        """Length of a finger from its proximal joint to the tip (m)."""
        return self.proximal_length + self.distal_length


BH8_282 = BarrettHandSpec()
"""The BH8-282 (see the module docstring)."""


@dataclass(frozen=True)
class FingerState:
    """One finger after a close: joint angles (rad), why it stopped, and whether it touches anything.

    ``stop`` is ``"contact"`` (the distal link stalled against something after the proximal
    one did, or while coupled), ``"limit"`` (it reached the end of its range without stalling) or
    ``"timeout"``. ``proximal_stalled`` says whether the TorqueSwitch broke away.
    """

    proximal: float
    distal: float
    stop: str
    proximal_stalled: bool
    in_contact: bool


@dataclass(frozen=True)
class CloseResult:
    """Result of :meth:`BarrettHand.close`: one :class:`FingerState` per finger, the time taken (s),
    the bodies the fingers touch, and the closing motion: ``time`` (s, one entry per control
    step), ``proximal`` and ``distal`` angles (rad), shape ``(steps, 3)`` for F1, F2, F3."""

    fingers: dict[str, FingerState]
    duration: float
    contact_bodies: tuple[int, ...] = field(default=())
    time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    proximal: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    distal: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def fingers_in_contact(self) -> int:
        """Number of fingers (0 to 3) in contact when the closing stopped."""
        return sum(f.in_contact for f in self.fingers.values())

    @property
    def fingers_stopped(self) -> int:
        """Number of fingers (0 to 3) that stopped on a contact while closing (``stop ==
        "contact"``), whether or not they still touch anything when the closing ends (an object
        squeezed out of the hand leaves them stopped but touching nothing)."""
        return sum(f.stop == "contact" for f in self.fingers.values())

    @property
    def all_closed_empty(self) -> bool:
        """True when every finger ran to its limits without touching anything."""
        return all(f.stop == "limit" and not f.in_contact for f in self.fingers.values())


def _close_speeds(timeout: float, stall_deg: float, speeds) -> np.ndarray:
    """Return the per-finger speed scales of :meth:`BarrettHand.close` (default all 1).

    The arguments are checked first; ValueError names the bad one.
    """
    if not np.isfinite(timeout) or timeout <= 0:
        raise ValueError(f"timeout must be positive, got {timeout}")
    if not np.isfinite(stall_deg) or stall_deg <= 0:
        raise ValueError(f"stall_deg must be positive, got {stall_deg}")
    scale = np.ones(3) if speeds is None else np.asarray(speeds, dtype=float)
    if scale.shape != (3,) or not np.all(np.isfinite(scale)) or np.any(scale <= 0) or np.any(scale > 1):
        raise ValueError(f"speeds must be three numbers in (0, 1], got {speeds!r}")
    return scale


class BarrettHand:
    """Control of the simulated BH8-282 on a pybullet body.

    ``joints`` maps ``"f1_spread"``, ``"f2_spread"`` and ``"fN_proximal"``, ``"fN_distal"``
    (N = 1, 2, 3) to joint indices of ``body``; ``links`` maps the finger link names
    ``"fN_knuckle"``, ``"fN_proximal"``, ``"fN_distal"`` to link indices. ``step`` advances the
    simulation by one time step of ``dt`` seconds (the rig's :meth:`~recoglib.sim.rig.Rig.step`,
    so the arm's motors keep running while the hand moves).

    Gripping joints. A joint that stalled on contact is *gripping*: its motor keeps pressing it
    closed with the drive torque (target ``squeeze_deg`` = 15 deg past the angle where it stalled),
    so the grip force lasts while the arm moves, and a finger that loses its object closes at most
    that much further. The real hand's worm drives cannot be back-driven, so a
    single finger holds against two; the simulated motors are torque-limited and would give way,
    F1 and F2 together pushing the object through F3. A gripping F3 therefore presses with its
    drive torque times the push F1 and F2 exert along its closing direction,
    ``max(1, 2 cos(spread))``: twice at spread 0 (the pair straight opposite), once from 60 deg on
    (the three fingers closing 120 deg apart). Finger links carry pybullet friction anchors, which
    stop the slow creep of sticking contacts that an iterative contact solver otherwise shows.
    """

    def __init__(
        self,
        client_id: int,
        body: int,
        joints: dict[str, int],
        links: dict[str, int],
        step: Callable[[], None],
        dt: float,
        spec: BarrettHandSpec = BH8_282,
        squeeze_deg: float = 15.0,
    ):
        self.client = client_id
        self.body = body
        self.joints = dict(joints)
        self.links = dict(links)
        self.spec = spec
        self._step = step
        self.dt = float(dt)
        if not np.isfinite(squeeze_deg) or squeeze_deg <= 0:
            raise ValueError(f"squeeze_deg must be positive, got {squeeze_deg}")
        self.squeeze = np.radians(squeeze_deg)
        needed = ["f1_spread", "f2_spread"] + [f"{f}_{k}" for f in FINGERS for k in ("proximal", "distal")]
        missing = [n for n in needed if n not in self.joints]
        if missing:
            raise ValueError(f"BarrettHand needs joint indices for {missing}")
        self.finger_links = {f: [self.links[f"{f}_{k}"] for k in ("knuckle", "proximal", "distal")] for f in FINGERS}
        self.spread_target = 0.0
        self._targets: dict[str, float] = {name: 0.0 for name in needed}
        self._grip: dict[str, float] = {}  # gripping joint -> angle at which it stalled

    # ------------------------------------------------------------------ low level
    def _angle(self, name: str) -> float:
        return p.getJointState(self.body, self.joints[name], physicsClientId=self.client)[0]

    def _torque(self, name: str) -> float:
        s = self.spec
        if "spread" in name:
            return s.spread_torque
        tau = s.proximal_torque if "proximal" in name else s.distal_torque
        if name.startswith("f3") and name in self._grip:
            tau *= max(1.0, 2.0 * np.cos(self.spread_target))
        return tau

    def _upper(self, name: str) -> float:
        s = self.spec
        return (
            s.spread_range[1]
            if "spread" in name
            else (s.proximal_range[1] if "proximal" in name else s.distal_range[1])
        )

    def _command(self, name: str, target: float, torque: float | None = None, speed: float | None = None) -> None:
        self._targets[name] = float(target)
        kwargs = dict(
            targetPosition=float(target),
            force=float(self._torque(name) if torque is None else torque),
            positionGain=0.3,
            velocityGain=1.0,
        )
        if speed is not None:
            kwargs["maxVelocity"] = float(speed)
        p.setJointMotorControl2(self.body, self.joints[name], p.POSITION_CONTROL, physicsClientId=self.client, **kwargs)

    def _start_grip(self, name: str, angle: float) -> None:
        self._grip[name] = float(angle)
        self._command(name, min(angle + self.squeeze, self._upper(name)))

    def hold(self) -> None:
        """Re-issue the current motor targets (after a reset of the robot's joint states)."""
        for name, target in self._targets.items():
            self._command(name, target)

    @property
    def gripping(self) -> tuple[str, ...]:
        """Names of the joints currently gripping (stalled on contact and pressing)."""
        return tuple(self._grip)

    def angles(self) -> dict[str, float]:
        """Current joint angles (rad) by joint name."""
        return {name: self._angle(name) for name in self._targets}

    def set_angles(
        self,
        spread: float = 0.0,
        proximal: Sequence[float] | float = 0.0,
        distal: Sequence[float] | float | None = None,
    ) -> None:
        """Place the fingers at the given angles (rad) instantly (no simulation) and hold them there.

        ``distal`` defaults to the coupled value ``coupling_ratio * proximal``. Ends any grip.
        """
        s = self.spec
        self._check_range("spread", spread, s.spread_range)
        prox = np.broadcast_to(np.asarray(proximal, dtype=float), (3,))
        dist = prox * s.coupling_ratio if distal is None else np.broadcast_to(np.asarray(distal, dtype=float), (3,))
        for i, f in enumerate(FINGERS):
            self._check_range(f"{f} proximal", prox[i], s.proximal_range)
            self._check_range(f"{f} distal", dist[i], s.distal_range)
        values = {"f1_spread": spread, "f2_spread": spread}
        for i, f in enumerate(FINGERS):
            values[f"{f}_proximal"] = prox[i]
            values[f"{f}_distal"] = dist[i]
        self._grip.clear()
        for name, v in values.items():
            p.resetJointState(self.body, self.joints[name], float(v), 0.0, physicsClientId=self.client)
            self._targets[name] = float(v)
        self.spread_target = float(spread)
        self.hold()

    @staticmethod
    def _check_range(what: str, value: float, rng: tuple[float, float]) -> None:
        if not np.isfinite(value) or value < rng[0] - 1e-9 or value > rng[1] + 1e-9:
            raise ValueError(
                f"{what} angle must be within [{np.degrees(rng[0]):.0f}, {np.degrees(rng[1]):.0f}] deg, "
                f"got {np.degrees(value):.2f} deg"
            )

    def contacts(self, finger: str | None = None, other: int | None = None) -> list:
        """Contact points between the finger links (all fingers if None) and other bodies."""
        fingers = FINGERS if finger is None else (finger,)
        pts = []
        for f in fingers:
            for link in self.finger_links[f]:
                kwargs = dict(bodyA=self.body, linkIndexA=link, physicsClientId=self.client)
                if other is not None:
                    kwargs["bodyB"] = other
                pts.extend(c for c in p.getContactPoints(**kwargs) if c[2] != self.body)
        return pts

    # ------------------------------------------------------------------ commands
    def preshape(self, spread: float, timeout: float = 1.5) -> float:
        """Turn F1 and F2 to ``spread`` (rad, 0-pi) and wait until they are there; returns the time (s)."""
        self._check_range("spread", spread, self.spec.spread_range)
        s = self.spec
        for name in ("f1_spread", "f2_spread"):
            self._command(name, spread, speed=s.spread_speed)
        self.spread_target = float(spread)
        return self._wait(
            lambda: max(abs(self._angle(n) - spread) for n in ("f1_spread", "f2_spread")) < np.radians(0.5), timeout
        )

    def open(self, timeout: float = 1.5) -> float:
        """Release any grip and open every finger to 0 deg (flat); returns the time taken (s)."""
        s = self.spec
        self._grip.clear()
        for f in FINGERS:
            self._command(f"{f}_proximal", 0.0, speed=s.finger_speed)
            self._command(f"{f}_distal", 0.0, speed=s.finger_speed)
        names = [f"{f}_{k}" for f in FINGERS for k in ("proximal", "distal")]
        return self._wait(lambda: max(abs(self._angle(n)) for n in names) < np.radians(1.0), timeout)

    def _wait(self, done: Callable[[], bool], timeout: float) -> float:
        steps = int(round(timeout / self.dt))
        for k in range(steps):
            if done():
                return k * self.dt
            self._step()
        return steps * self.dt

    def _close_step(self, f: str, st: dict, pr: float, di: float, inc: float, stall: float, pmax: float, dmax: float):
        """Run one time step of finger ``f`` closing (:meth:`close`).

        At proximal and distal angles ``pr``, ``di``: advance its targets by ``inc``, or start
        gripping or stop on a stall (a joint lagging its target by more than ``stall``) or at the
        limits ``pmax``, ``dmax``. ``st`` is the finger's state (targets ``pt``, ``dt``,
        ``phase``, ``stalled``, ``stop``).
        """
        prox, dist = f"{f}_proximal", f"{f}_distal"
        if st["phase"] == "coupled":
            if st["pt"] - pr > stall:
                st.update(phase="distal", stalled=True, dt=di)
                self._start_grip(prox, pr)
                if dist in self._grip:
                    st["stop"] = "contact"
                return
            if st["pt"] >= pmax - 1e-9 and pmax - pr < np.radians(1.0):
                st.update(phase="distal", dt=di)
                return
            st["pt"] = min(st["pt"] + inc, pmax)
            self._command(prox, st["pt"])
            if dist not in self._grip:
                coupled = min(self.spec.coupling_ratio * st["pt"], dmax)
                if st["dt"] - di > stall:
                    self._start_grip(dist, di)
                else:
                    st["dt"] = coupled
                    self._command(dist, coupled)
            return
        # distal phase: the proximal joint is gripping (or at its limit), the distal closes alone
        if st["dt"] - di > stall:
            st["stop"] = "contact"
            self._start_grip(dist, di)
        elif st["dt"] >= dmax - 1e-9 and dmax - di < np.radians(1.0):
            st["stop"] = "contact" if st["stalled"] else "limit"
        else:
            st["dt"] = min(st["dt"] + inc, dmax)
            self._command(dist, st["dt"])

    def close(self, timeout: float = 2.5, stall_deg: float = 4.0, speeds=None) -> CloseResult:
        """Close the three fingers until each stalls on contact or reaches its limits (TorqueSwitch).

        Each finger: the proximal target advances at ``finger_speed`` with the distal target at
        ``coupling_ratio`` times it. A joint lagging its target by more than ``stall_deg`` has
        stalled on contact and starts gripping (class docstring). Once the proximal joint stalls
        (or reaches 140 deg) the distal target advances alone, until the distal joint stalls or
        reaches 48 deg. A distal joint blocked while the proximal still moves grips in place and
        the proximal goes on. Returns when every finger has stopped, or after ``timeout`` s.

        ``speeds`` scales each finger's speed (three numbers in (0, 1], F1 F2 F3; default all 1):
        the BH8-282 drives each finger with its own motor, so a grasp planner can time the
        fingers to meet the object together (a first finger would otherwise push a light or
        round object away before the others arrive).
        """
        scale = _close_speeds(timeout, stall_deg, speeds)
        s = self.spec
        stall = np.radians(stall_deg)
        incs = dict(zip(FINGERS, s.finger_speed * self.dt * scale))
        pmax, dmax = s.proximal_range[1], s.distal_range[1]
        state = {
            f: dict(
                pt=self._angle(f"{f}_proximal"),
                dt=self._angle(f"{f}_distal"),
                phase="coupled",
                stalled=False,
                stop=None,
            )
            for f in FINGERS
        }
        steps = int(round(timeout / self.dt))
        elapsed = steps * self.dt
        track = np.zeros((steps + 1, 2, 3))
        for k in range(steps):
            for i, f in enumerate(FINGERS):
                st = state[f]
                pr, di = self._angle(f"{f}_proximal"), self._angle(f"{f}_distal")
                track[k, 0, i], track[k, 1, i] = pr, di
                if st["stop"] is None:
                    self._close_step(f, st, pr, di, incs[f], stall, pmax, dmax)
            if all(state[f]["stop"] is not None for f in FINGERS):
                elapsed = k * self.dt
                break
            self._step()
        else:
            k = steps
            for i, f in enumerate(FINGERS):
                track[k, 0, i], track[k, 1, i] = self._angle(f"{f}_proximal"), self._angle(f"{f}_distal")
        track = track[: k + 1]
        fingers = {}
        bodies: set[int] = set()
        for f in FINGERS:
            st = state[f]
            pts = self.contacts(f)
            bodies.update(c[2] for c in pts)
            fingers[f] = FingerState(
                proximal=self._angle(f"{f}_proximal"),
                distal=self._angle(f"{f}_distal"),
                stop=st["stop"] or "timeout",
                proximal_stalled=st["stalled"],
                in_contact=bool(pts),
            )
        return CloseResult(
            fingers=fingers,
            duration=float(elapsed),
            contact_bodies=tuple(sorted(bodies)),
            time=np.arange(len(track)) * self.dt,
            proximal=track[:, 0].copy(),
            distal=track[:, 1].copy(),
        )


def palm_points(spec: BarrettHandSpec, rings: int = 4, levels: int = 5, around: int = 16) -> np.ndarray:
    """Points (N x 3, m) filling the palm's cylinder in the palm frame: ``rings`` radii from the
    axis to :attr:`BarrettHandSpec.palm_radius` times ``levels`` heights from 0 to
    ``palm_length``, each at ``around`` angles (the axis repeated). The palm's share of the hand
    where a planner asks what the hand at a pose occupies (with :func:`finger_points`)."""
    ring = np.linspace(0, 2 * np.pi, around, endpoint=False)
    rr, zz = np.meshgrid(np.linspace(0, spec.palm_radius, rings), np.linspace(0, spec.palm_length, levels))
    return np.stack(
        [
            (rr.ravel()[:, None] * np.cos(ring)).ravel(),
            (rr.ravel()[:, None] * np.sin(ring)).ravel(),
            np.repeat(zz.ravel(), ring.size),
        ],
        1,
    )


def finger_points(spec: BarrettHandSpec, spread: float, proximal, distal=None, samples: int = 8) -> np.ndarray:
    """Points on the three fingers' surfaces in the palm frame, for each closing angle (m).

    ``proximal`` is an array of proximal angles (rad, shape ``(T,)``); ``distal`` defaults to the
    coupled angles ``coupling_ratio * proximal``. Returns ``(T, 3, 3 * 2 * samples, 3)``: for each
    angle, finger (F1, F2, F3), points along the centre line and both faces (inner, toward the
    object, and outer) of the proximal and distal links, from joint to tip. Used by the grasp
    planner to sweep the closing fingers against the object and the table.
    """
    prox = np.atleast_1d(np.asarray(proximal, dtype=float))
    dist = prox * spec.coupling_ratio if distal is None else np.broadcast_to(np.asarray(distal, float), prox.shape)
    s = np.linspace(0.0, 1.0, samples)
    half_t = spec.finger_thickness / 2
    out = np.empty((prox.size, 3, 3 * 2 * samples, 3))
    z = np.array([0.0, 0.0, 1.0])
    for i in range(3):
        x0, y0 = spec.finger_positions[i]
        phi = spec.finger_directions[i] + (spread if i == 0 else (-spread if i == 1 else 0.0))
        u = np.array([np.cos(phi), np.sin(phi), 0.0])
        base = np.array([x0, y0, spec.palm_length]) + spec.knuckle_length * u
        pts = []
        joint = np.broadcast_to(base, (prox.size, 3))
        for length, angle in ((spec.proximal_length, prox), (spec.distal_length, prox + dist)):
            along = np.cos(angle)[:, None] * u + np.sin(angle)[:, None] * z  # (T, 3)
            inner = -np.sin(angle)[:, None] * u + np.cos(angle)[:, None] * z  # face toward the object
            centre = joint[:, None, :] + (length * s)[None, :, None] * along[:, None, :]
            for off in (0.0, half_t, -half_t):
                pts.append(centre + off * inner[:, None, :])
            joint = joint + length * along
        out[:, i] = np.concatenate(pts, axis=1)
    return out
