"""Sensor noise of a real wrist force-torque sensor, put on the rig's noise-free one.

Pybullet's joint reaction is exact once the load hangs still (:mod:`recoglib.sim.ft_sensor`), so
a weight read in the simulator has none of the spread a real sensor gives. This module makes the
rig's sensor behave like a datasheet: :class:`NoisyForceTorqueSensor` samples the true wrench at
the sensor's output rate, adds white Gaussian noise of the stated standard deviation per axis,
rounds to the output resolution and holds that reading until the next sample (a real sensor
delivers a new value every ``1/rate`` s; the simulation steps at 240 Hz).

The figures (:data:`ROBOTIQ_FT300`) are those Robotiq publishes for its FT 300 six-axis wrist
sensor {cite:p}`robotiq_ft300`: signal noise (one standard deviation over a one-second record)
0.1 N on each force axis and 0.005 N m on each torque axis, a data stream at 100 Hz, forces sent
in hundredths of a newton and torques in thousandths of a newton-metre. The thesis does not name
its sensor; the FT 300 is a current sensor of the size that fits between an arm flange and a
BarrettHand.

:func:`sensor_noise` is a context manager that fits the noisy sensor to a rig and takes it off
again, so everything that reads ``rig.ft`` (tare, the recorded trace, the weighing window) sees
the same noisy readings.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np

import recoglib
from recoglib.sim.ft_sensor import ForceTorqueSensor

__all__ = [
    "NO_NOISE",
    "ROBOTIQ_FT300",
    "FTNoiseSpec",
    "NoisyForceTorqueSensor",
    "sensor_noise",
]


@dataclass(frozen=True)
class FTNoiseSpec:
    """Noise of a six-axis force-torque sensor.

    Fields
    ------
    name : what sensor the figures describe.
    force_sigma : standard deviation of the noise on each force axis (N).
    torque_sigma : standard deviation of the noise on each torque axis (N m).
    rate_hz : output rate (Hz); a reading is held between samples.
    force_step : output resolution of the forces (N); 0 for none.
    torque_step : output resolution of the torques (N m); 0 for none.
    source : where the figures come from.
    """

    name: str
    force_sigma: float
    torque_sigma: float
    rate_hz: float
    force_step: float = 0.0
    torque_step: float = 0.0
    source: str = ""

    def __post_init__(self):
        for field in ("force_sigma", "torque_sigma", "force_step", "torque_step"):
            v = float(getattr(self, field))
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"FTNoiseSpec.{field} must be >= 0, got {v}")
        if not (np.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ValueError(f"FTNoiseSpec.rate_hz must be positive, got {float(self.rate_hz)}")

    @property
    def sigma(self) -> np.ndarray:
        """Per-axis standard deviations (Fx, Fy, Fz, Mx, My, Mz)."""
        return np.r_[np.full(3, self.force_sigma), np.full(3, self.torque_sigma)]

    @property
    def step(self) -> np.ndarray:
        """Per-axis output resolution (0 = continuous)."""
        return np.r_[np.full(3, self.force_step), np.full(3, self.torque_step)]


ROBOTIQ_FT300 = FTNoiseSpec(
    name="Robotiq FT 300",
    force_sigma=0.1,
    torque_sigma=0.005,
    rate_hz=100.0,
    force_step=0.01,
    torque_step=0.001,
    source="Robotiq FT 300 datasheet and instruction manual: signal noise (1 sigma) 0.1 N and 0.005 N m, "
    "data stream 100 Hz, Fx*100 and Mx*1000 sent as integers",
)
"""The wrist sensor noise used by the weight and LOC chapters (see the module docstring)."""

NO_NOISE = FTNoiseSpec(
    name="noise-free",
    force_sigma=0.0,
    torque_sigma=0.0,
    rate_hz=240.0,
    source="the simulator's exact joint reaction",
)
"""No noise, sampled at the simulation rate: the rig's own sensor."""


class NoisyForceTorqueSensor(ForceTorqueSensor):
    """The rig's wrist sensor with the noise of ``spec`` (see the module docstring).

    ``clock`` is a callable giving the simulation time (s), e.g. ``lambda: rig.time``; readings
    taken within one sample period return the same held value, so reading twice per step (the
    rig's trace recorder and its averaging both read) gives the same number.
    """

    def __init__(
        self,
        sensor: ForceTorqueSensor,
        clock,
        spec: FTNoiseSpec = ROBOTIQ_FT300,
        seed=0,
    ):
        if not isinstance(sensor, ForceTorqueSensor):
            raise ValueError(f"sensor must be a ForceTorqueSensor, got {type(sensor).__name__}")
        if not isinstance(spec, FTNoiseSpec):
            raise ValueError(f"spec must be an FTNoiseSpec, got {type(spec).__name__}")
        # the joint's sensing is already on: copy the wrapped sensor's state instead of enabling it twice
        self.client, self.body, self.joint = sensor.client, sensor.body, sensor.joint
        self.child_link = sensor.child_link
        self.baseline = sensor.baseline.copy()
        self.spec = spec
        self.force_sigma = float(spec.force_sigma)
        self.rate_hz = float(spec.rate_hz)
        self.clock = clock
        self._gen = recoglib.rng(seed)
        self._tick: int | None = None
        self._held = np.zeros(6)
        # the spec's per-axis arrays, built once (read_raw runs at every simulation step)
        self._sigma, self._step = spec.sigma, spec.step
        self._stepped = self._step > 0

    def read_raw(self) -> np.ndarray:
        """The noisy wrench (N, N m; sensor frame, without tare): the true one plus Gaussian noise of
        ``spec.sigma``, rounded to ``spec.step``, held for one sample period of ``spec.rate_hz``."""
        tick = int(np.floor(self.clock() * self.spec.rate_hz + 1e-9))
        if tick != self._tick:
            true = super().read_raw()
            value = true + self._gen.standard_normal(6) * self._sigma
            step, q = self._step, self._stepped
            value[q] = np.round(value[q] / step[q]) * step[q]
            self._tick, self._held = tick, value
        return self._held.copy()


@contextlib.contextmanager
def sensor_noise(rig, spec: FTNoiseSpec = ROBOTIQ_FT300, seed=0):
    """Fit ``rig`` with a :class:`NoisyForceTorqueSensor` for the ``with`` block, then restore it."""
    original = rig.ft
    noisy = NoisyForceTorqueSensor(original, lambda: rig.time, spec, seed)
    rig.ft = noisy
    try:
        yield noisy
    finally:
        original.baseline = noisy.baseline.copy()
        rig.ft = original
