"""The wrist force-torque sensor between the PA10's flange and the BarrettHand.

The sensor is a disc bolted to the flange; the hand is bolted to its tool face. In the URDF it is
the fixed joint ``ft_sensor_joint`` between the links ``ft_sensor`` and ``palm``, with
pybullet's joint force-torque sensing switched on (``enableJointForceTorqueSensor``).

Sensor frame: origin at the centre of the tool face (``thickness`` beyond the flange along the
flange axis), axes parallel to the flange frame (DH frame 7 of the PA10-7C), so ``z`` points
along the flange axis, out of the arm and into the hand.

Reading convention. :meth:`ForceTorqueSensor.read` returns the wrench that the load (the hand
and whatever it holds) exerts *on the sensor*, in newtons and newton-metres, in the sensor
frame, torque about the frame origin: a mass ``m`` hanging from a hand that points straight down
reads ``Fz = +m g``. Pybullet reports, for the joint, the wrench that the *parent* side (the
sensor) applies to the *child* side (the palm), in the child link's joint frame (which here
coincides with the sensor frame): the negative of our reading. That sign is pinned by a test
that hangs a known mass under the hand.

Pybullet's reaction forces come from the constraint solver of the step just taken, so single
readings jitter; :meth:`average` averages a window of steps. The hand's own weight is removed by
a *tare* (``set_baseline``): a reading taken with the hand empty at the orientation of the
measurement.

Two limits of pybullet's joint force sensing, found by weighing objects held only by friction,
and how the rig avoids them:

* with cone friction (``enableConeFriction``, pybullet's default) the friction forces of
  contacts on the hand are not all passed to the joint reaction: a weight carried by the
  fingers' friction read up to 27 % light. :class:`~recoglib.sim.rig.Rig` switches cone friction
  off (friction is then the two-direction pyramid), and the readings are exact;
* rolling friction at a contact adds a torque the joint reaction leaves out, and readings of
  held objects with a rolling-friction coefficient were off by tens of percent; the rig sets the
  held object's rolling friction to zero while it is in the hand (a held object does not roll)
  and restores it when it lets go.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as p
from scipy.stats import chi2

__all__ = ["FTSensorSpec", "ForceTorqueSensor", "WRIST_FT", "GRAVITY"]

GRAVITY = 9.81
"""Standard gravity used by the simulation and by weight estimates (m/s^2)."""


@dataclass(frozen=True)
class FTSensorSpec:
    """A disc-shaped six-axis F/T sensor: radius and thickness (m), mass (kg), URDF joint name."""

    radius: float = 0.040
    thickness: float = 0.030
    mass: float = 0.25
    joint_name: str = "ft_sensor_joint"

    def __post_init__(self):
        for name in ("radius", "thickness", "mass"):
            v = getattr(self, name)
            if not np.isfinite(v) or v <= 0:
                raise ValueError(f"FTSensorSpec.{name} must be positive, got {v!r}")

    @property
    def T_flange_sensor(self) -> np.ndarray:
        """4x4 pose of the sensor frame in the flange frame (a translation along the flange axis)."""
        T = np.eye(4)
        T[2, 3] = self.thickness
        return T


WRIST_FT = FTSensorSpec()
"""The rig's wrist sensor (a generic 6-axis sensor of the size fitted between PA10 and BarrettHand)."""


class ForceTorqueSensor:
    """Reads the wrist wrench of a pybullet body whose joint ``joint_index`` is the sensing joint.

    ``read()`` gives the tared wrench ``(Fx, Fy, Fz, Mx, My, Mz)`` in the sensor frame (N, N*m);
    ``read_raw()`` the untared one. See the module docstring for frame and sign.
    """

    def __init__(self, client_id: int, body: int, joint_index: int):
        self.client = client_id
        self.body = body
        self.joint = joint_index
        info = p.getJointInfo(body, joint_index, physicsClientId=client_id)
        if info[2] != p.JOINT_FIXED:
            raise ValueError(f"the F/T sensor joint must be a fixed joint, got joint type {info[2]} ({info[1]!r})")
        p.enableJointForceTorqueSensor(body, joint_index, True, physicsClientId=client_id)
        self.child_link = joint_index
        self.baseline = np.zeros(6)

    #: Standard deviation of the noise on each force axis of one reading (N): none for the
    #: simulator's exact joint reaction (a noisy sensor, :mod:`recoglib.weight.noise`, has its own).
    force_sigma: float = 0.0
    #: Independent readings per second: None for the exact sensor (one per simulation step).
    rate_hz: float | None = None

    def still_force_spread(self, seconds: float, confidence: float = 0.95) -> float:
        """The largest standard deviation (N) of one force axis that the sensor's noise alone gives
        over ``seconds`` with probability ``confidence``: 0 for the exact sensor; for a noisy one
        ``sigma * sqrt(chi2_q(k - 1) / (k - 1))`` over the ``k`` independent readings in the window
        (the upper quantile of a sample standard deviation of white Gaussian noise)."""
        if not (np.isfinite(seconds) and seconds > 0):
            raise ValueError(f"seconds must be positive, got {float(seconds)}")
        if not (0.0 < confidence < 1.0):
            raise ValueError(f"confidence must lie in (0, 1), got {float(confidence)}")
        if self.force_sigma == 0.0 or self.rate_hz is None:
            return 0.0
        k = max(2, int(np.floor(seconds * self.rate_hz + 1e-9)))
        return float(self.force_sigma * np.sqrt(chi2.ppf(confidence, k - 1) / (k - 1)))

    def read_raw(self) -> np.ndarray:
        """The wrench the load exerts on the sensor, sensor frame, without tare (N, N*m)."""
        reaction = np.asarray(p.getJointState(self.body, self.joint, physicsClientId=self.client)[2], dtype=float)
        return -reaction

    def read(self) -> np.ndarray:
        """The tared wrench: :meth:`read_raw` minus the baseline (N, N*m)."""
        return self.read_raw() - self.baseline

    def average(self, step: Callable[[], None], steps: int, raw: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Step the simulation ``steps`` times and average the readings: (mean, (steps, 6) samples)."""
        if steps < 1:
            raise ValueError(f"steps must be at least 1, got {steps}")
        samples = np.empty((steps, 6))
        for k in range(steps):
            step()
            samples[k] = self.read_raw() if raw else self.read()
        return samples.mean(axis=0), samples

    def set_baseline(self, wrench) -> None:
        """Use ``wrench`` (6 numbers, raw reading) as the tare subtracted by :meth:`read`."""
        w = np.asarray(wrench, dtype=float)
        if w.shape != (6,) or not np.all(np.isfinite(w)):
            raise ValueError(f"baseline wrench must be 6 finite numbers, got {wrench!r}")
        self.baseline = w.copy()

    def orientation(self) -> np.ndarray:
        """3x3 rotation of the sensor frame in the world (the palm link's frame)."""
        state = p.getLinkState(self.body, self.child_link, computeForwardKinematics=True, physicsClientId=self.client)
        return np.asarray(p.getMatrixFromQuaternion(state[5]), dtype=float).reshape(3, 3)

    def gravity_in_sensor(self) -> np.ndarray:
        """Unit vector of gravity (world -z) expressed in the sensor frame."""
        return self.orientation().T @ np.array([0.0, 0.0, -1.0])
