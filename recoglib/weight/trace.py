"""Reading the weight off the wrist sensor's force trace (thesis section 8.4.3).

The rig records the tared wrench at every simulation step of a grasp-lift
(:class:`recoglib.sim.grasp.ForceTrace`) and marks the phases: *tare* (the empty hand is read and
that reading becomes the zero), *approach*, *close*, *lift*, *settle* (the load swings and comes
to rest), *measure* (the window averaged for the estimate) and *release*. The weight is the
force along gravity in the measurement window: ``m = mean(F . g_hat) / g`` with ``g_hat`` the unit
vector of gravity in the sensor frame, which follows from the palm's orientation while it holds
the object (the lift is a straight vertical move, so it is the orientation of the planned grasp).

:func:`analyse_trace` splits a trace into those windows, recomputes the estimate from the window,
and finds when the load actually came to rest: the first moment after the lift from which the
force averaged over a sliding ``still_window`` stays within ``still_tol`` of the window's
estimate (an average, so that sensor noise alone does not hide the rest).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recoglib.sim.ft_sensor import GRAVITY
from recoglib.sim.grasp import WeighResult

__all__ = ["TraceAnalysis", "analyse_trace", "gravity_in_palm"]


@dataclass(frozen=True)
class TraceAnalysis:
    """A grasp's force trace, split into its windows.

    ``time`` (s) and ``force`` (N, the tared force along gravity, positive when the hand carries
    a load) per step; ``windows`` maps each phase to its ``(start, end)`` in s; ``mass`` (kg) the
    mean force in the measurement window over g, ``mass_sd`` (kg) the standard deviation of the
    single readings in that window over g, ``tare_sd`` (N) that of the force during the tare;
    ``still_at`` (s) when the load came to rest (the start of the sliding window; None if it never
    did before the measurement).
    """

    time: np.ndarray
    force: np.ndarray
    windows: dict
    mass: float
    mass_sd: float
    tare_sd: float
    still_at: float | None

    def window(self, phase: str) -> tuple[float, float]:
        """``(start, end)`` (s) of ``phase``; ValueError naming the phases for an unknown one."""
        if phase not in self.windows:
            raise ValueError(f"no phase {phase!r} in this trace; phases: {list(self.windows)}")
        return self.windows[phase]

    def in_window(self, phase: str) -> np.ndarray:
        """Boolean mask of the samples inside ``phase``'s window."""
        a, b = self.window(phase)
        return (self.time > a) & (self.time <= b + 1e-9)


def gravity_in_palm(T_world_palm) -> np.ndarray:
    """Unit gravity vector (world -z) in the palm (= sensor) frame of the pose ``T_world_palm``."""
    T = np.asarray(T_world_palm, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"T_world_palm must be a finite 4x4 pose, got shape {T.shape}")
    return T[:3, :3].T @ np.array([0.0, 0.0, -1.0])


def analyse_trace(
    result: WeighResult,
    still_tol: float = 0.1,
    still_window: float = 0.1,
    g: float = GRAVITY,
) -> TraceAnalysis:
    """Split the trace of a grasp-lift ``result`` into windows and re-read the weight (module docstring).

    ``still_tol`` (N) and ``still_window`` (s) define "at rest". Raises ValueError for a result
    without a measurement window (a grasp that was never attempted).
    """
    if not isinstance(result, WeighResult):
        raise ValueError(f"result must be a WeighResult, got {type(result).__name__}")
    if not (np.isfinite(still_tol) and still_tol > 0 and np.isfinite(still_window) and still_window > 0):
        raise ValueError(f"still_tol and still_window must be positive, got {float(still_tol)}, {float(still_window)}")
    tr = result.trace
    names = [name for name, _ in tr.phases]
    if "measure" not in names or tr.time.size == 0:
        raise ValueError("the trace has no measurement window (the grasp was not carried out)")
    starts = [t for _, t in tr.phases]
    ends = starts[1:] + [float(tr.time[-1])]
    windows = {name: (float(a), float(b)) for name, a, b in zip(names, starts, ends)}
    gdir = gravity_in_palm(result.plan.T_world_palm)
    force = tr.force_along(gdir)
    t = tr.time
    ana = TraceAnalysis(t, force, windows, 0.0, 0.0, 0.0, None)
    meas = ana.in_window("measure")
    tare = ana.in_window("tare")
    mass = float(force[meas].mean() / g)
    mass_sd = float(force[meas].std(ddof=1) / g) if meas.sum() > 1 else 0.0
    tare_sd = float(force[tare].std(ddof=1)) if tare.sum() > 1 else 0.0
    # rest: from then on the sliding mean stays within still_tol of the window's mean force
    lift_end = windows.get("settle", windows["measure"])[0]
    m_end = windows["measure"][1]
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    k = max(2, round(still_window / dt))
    idx = np.flatnonzero((t > lift_end) & (t <= m_end + 1e-9))
    still_at = None
    if idx.size >= k:
        means = np.lib.stride_tricks.sliding_window_view(force[idx], k).mean(axis=1)
        near = np.abs(means - mass * g) <= still_tol
        if near[-1]:
            far = np.flatnonzero(~near)
            first = 0 if far.size == 0 else far[-1] + 1
            still_at = float(t[idx[first]])
    return TraceAnalysis(t, force, windows, mass, mass_sd, tare_sd, still_at)
