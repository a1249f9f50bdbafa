"""Weighing an object the way the robot must: look, measure, plan, grasp, lift, read, retry.

The thesis estimated each object's weight by grasping and lifting it and reading the wrist
force-torque sensor (section 8.4.3), with the grasp planned from the box pose found by stereo
vision. :func:`weigh_object` does the same on the rig:

1. the arm takes a viewpoint (:meth:`~recoglib.sim.rig.Rig.look_at`) and the box is measured
   in the stereo pair (:func:`recoglib.dorsal.measure_box_stereo`); a viewpoint the arm cannot
   reach or a view that cannot be measured is *refused* and the next viewpoint is taken;
2. the approach comes from the measured box (:func:`recoglib.dorsal.plan_approach`), and the
   grasp planner sees the *measured* box (:func:`measured_geometry`), never the simulator's true
   pose -- :func:`grasp_measured` hands that geometry to the rig;
3. the rig grasps, lifts and weighs (:meth:`~recoglib.sim.rig.Rig.grasp_lift_weigh`); a failed
   grasp carries the rig's reason code (:data:`recoglib.sim.grasp.GRASP_FAILURES`; an object wider
   than the hand opens is refused before the arm moves, ``too_wide``; its mass the robot does not
   know before the lift, so an object too heavy for the grip slips or drops in the lift); a
   reading whose force is not along gravity is refused (``load_not_hanging``, :func:`hanging_check`)
   and retried after a fresh look from the next viewpoint, with the other approach kind
   (from the side if it came from above, and the reverse), then the measured one again.

Every attempt is kept (:class:`WeighAttempt`), so a chapter can count how often a retry was
needed and why.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from recoglib.dorsal import BoxMeasurement, measure_box_stereo, plan_approach
from recoglib.failures import Failure, register_codes
from recoglib.sim.ft_sensor import GRAVITY
from recoglib.sim.grasp import GRASP_FAILURES, ObjectGeometry, WeighResult
from recoglib.sim.kinematics import REACH_FAILURES, ReachError
from recoglib.views import Viewpoint

__all__ = [
    "GRASP_FAILURES",
    "HANG_TILT_DEG",
    "HANG_Z",
    "LOOK_DISTANCE",
    "READING_FAILURES",
    "VIEW_REFUSALS",
    "Viewpoint",
    "WeighAttempt",
    "WeighOutcome",
    "grasp_failure_code",
    "grasp_measured",
    "hanging_check",
    "look_and_measure",
    "measured_geometry",
    "other_approach_kind",
    "refused_reading",
    "weigh_object",
]

VIEW_REFUSALS = REACH_FAILURES
"""Reason code of a viewpoint refused before any image: the arm cannot take it (``out_of_reach``
of :data:`recoglib.sim.kinematics.REACH_FAILURES`); measurement refusals use the stereo codes of
:data:`recoglib.dorsal.FAILURE_REASONS`."""

READING_FAILURES = register_codes(
    "weighing",
    {
        "load_not_hanging": "the force read is not along gravity: its sideways part exceeds what the sensor's noise "
        "and a small tilt explain, so something besides gravity acts on the held load and the reading is "
        "not its weight",
    },
)
"""Reason code of a lift whose reading is refused as a weight (:func:`hanging_check`)."""

HANG_TILT_DEG = 2.0
"""Largest angle (deg) between the mean force read and gravity that a freely hanging, still load
is allowed: the tare and the reading are taken at nearly, not exactly, the same orientation of
the hand, whose own weight then leaves a small sideways part. A stated tolerance, set once for
the procedure (not fitted to any result)."""

HANG_Z = 3.72
"""Multiple of the noise's standard error that the sideways force may reach by chance: the
99.9 % quantile of a Rayleigh variable (the length of a two-dimensional Gaussian error),
``sqrt(-2 ln 0.001)``."""


def hanging_check(result: WeighResult, sensor) -> Failure | None:
    r"""Is the lifted load hanging freely? None if so, else a ``load_not_hanging`` failure.

    A still load that hangs from the hand pulls the wrist only along gravity, so the mean tared
    force ``F`` (sensor frame) has no sideways part but noise. With ``W = m g`` the part along
    gravity (``m`` the estimate), the sideways part is ``L = sqrt(|F|^2 - W^2)``, and it is refused
    when

    .. math:: L > z\,\sigma \sqrt{1/k_w + 1/k_t} + \sin(\theta_{max})\,|F|

    with ``sigma`` the sensor's force noise per reading, ``k_w`` and ``k_t`` its independent
    readings in the window and in the tare, ``z`` :data:`HANG_Z` and ``theta_max``
    :data:`HANG_TILT_DEG`. Only what the robot reads is used (the wrench and its own sensor's
    datasheet), never the simulator's contacts.

    Parameters
    ----------
    result : WeighResult
        A lift of :meth:`~recoglib.sim.rig.Rig.grasp_lift_weigh` (one that did not lift passes).
        The tare's and the measuring window's lengths are read from its trace (its phases).
    sensor : ForceTorqueSensor
        The rig's wrist sensor that read it (``rig.ft``: its ``force_sigma`` and ``rate_hz``).

    Returns
    -------
    Failure or None
        ``load_not_hanging`` (details: ``sideways_N``, ``bound_N``) when the reading is refused.
    """
    if not isinstance(result, WeighResult):
        raise ValueError(f"result must be a WeighResult, got {type(result).__name__}")
    if not result.lifted or result.wrench is None:
        return None
    window, tare = _phase_seconds(result.trace, "measure"), _phase_seconds(result.trace, "tare")
    force = np.asarray(result.wrench, dtype=float)[:3]
    along = float(result.mass) * GRAVITY
    total = float(np.linalg.norm(force))
    sideways = float(np.sqrt(max(total**2 - along**2, 0.0)))
    sigma, rate = float(sensor.force_sigma), sensor.rate_hz
    se = 0.0
    if sigma > 0 and rate is not None:
        k_w, k_t = (max(1, int(np.floor(t * float(rate) + 1e-9))) for t in (window, tare))
        se = sigma * np.sqrt(1.0 / k_w + 1.0 / k_t)
    bound = HANG_Z * se + np.sin(np.radians(HANG_TILT_DEG)) * total
    if sideways <= bound:
        return None
    return Failure(
        "load_not_hanging",
        f"the force read leans {np.degrees(np.arctan2(sideways, along)):.1f} deg off gravity "
        f"({sideways:.2f} N sideways against at most {bound:.2f} N for a load hanging freely): not a weight",
        {"sideways_N": sideways, "bound_N": float(bound)},
    )


def _phase_seconds(trace, phase: str) -> float:
    """Length (s) of the trace's ``phase`` (to the next phase, or to the trace's end), as the rig
    recorded it: the tare and measuring windows are read off the trace, never assumed."""
    names = [name for name, _ in trace.phases]
    if phase not in names:
        raise ValueError(f"the force trace has no {phase!r} phase (phases: {names})")
    i = names.index(phase)
    start = trace.phases[i][1]
    end = trace.phases[i + 1][1] if i + 1 < len(names) else float(trace.time[-1])
    return float(end - start)


def refused_reading(result: WeighResult, failure: Failure) -> WeighResult:
    """``result`` as a lift that did not weigh the object, for ``failure``: no mass, no wrench."""
    return dataclasses.replace(result, lifted=False, failure=failure, mass=None, mass_se=None, wrench=None)


LOOK_DISTANCE = 0.5
"""Distance (m) from the object at which the camera looks when a viewpoint gives none."""


def grasp_failure_code(result: WeighResult) -> str | None:
    """The :data:`GRASP_FAILURES` code of a failed ``result`` (None if it succeeded)."""
    if not isinstance(result, WeighResult):
        raise ValueError(f"result must be a WeighResult, got {type(result).__name__}")
    return None if result.lifted else result.failure.code


def measured_geometry(measurement: BoxMeasurement) -> ObjectGeometry:
    """The grasp planner's view of a stereo-measured box: its measured size, orientation and centre."""
    if not isinstance(measurement, BoxMeasurement):
        raise ValueError(f"measurement must be a BoxMeasurement, got {type(measurement).__name__}")
    if not measurement.ok:
        raise ValueError(f"cannot build a geometry from a failed measurement ({measurement.reason})")
    R = np.asarray(measurement.rotation, dtype=float)
    if np.linalg.det(R) < 0:
        R = R * np.array([1.0, 1.0, -1.0])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = measurement.centre
    return ObjectGeometry("box", tuple(float(d) / 1000.0 for d in measurement.dims_mm), T)


def grasp_measured(rig, obj, measurement: BoxMeasurement, approach=None, **kwargs) -> WeighResult:
    """``rig.grasp_lift_weigh(obj, ...)`` with the grasp planned on the measured box.

    ``approach`` defaults to :func:`recoglib.dorsal.plan_approach`'s vector for the measurement;
    other keyword arguments go to ``grasp_lift_weigh``. The plan uses only what the robot knows
    before the lift: the measured box, not the simulator's mass (``known_mass=False``, so an object
    too heavy for the grip is found by lifting it, as the weight chapter shows).
    """
    geometry = measured_geometry(measurement)
    if approach is None:
        approach = plan_approach(measurement).approach
    kwargs.setdefault("known_mass", False)  # the robot weighs the object because it does not know its mass
    return rig.grasp_lift_weigh(obj, approach=approach, geometry=geometry, **kwargs)


def look_and_measure(rig, obj, target, viewpoints, seed: int = 0):
    """Take the viewpoints in order until one gives a stereo measurement of ``obj``.

    Returns ``(measurement, index, refusals)``: the measurement (``ok=False`` if every viewpoint
    was refused), the index of the viewpoint that gave it (None if none) and a list of
    ``(index, reason code)`` for the refused ones.
    """
    refusals = []
    last = None
    for i, vp in enumerate(viewpoints):
        try:
            distance = LOOK_DISTANCE if vp.distance is None else vp.distance
            rig.look_at(target, vp.azimuth_deg, vp.elevation_deg, distance, seed=seed)
        except ReachError as exc:
            refusals.append((i, exc.code))
            continue
        cap = rig.capture(seed=seed + i)
        m = measure_box_stereo(cap, body_id=obj.body, strict=False)
        if m.ok:
            return m, i, refusals
        refusals.append((i, m.reason))
        last = m
    if last is None:
        last = BoxMeasurement(ok=False, reason="not_visible", message="no viewpoint could be reached")
    return last, None, refusals


@dataclass(frozen=True)
class WeighAttempt:
    """One try: the viewpoint index that measured the box, the approach kind used (``"top"`` or
    ``"side"``), the grasp's failure code (None when it weighed) and the estimate (kg or None)."""

    viewpoint: int
    approach: str
    code: str | None
    mass: float | None


@dataclass(frozen=True)
class WeighOutcome:
    """The result of :func:`weigh_object`.

    ``result`` the last grasp's :class:`WeighResult` (None if no grasp was tried);
    ``measurement`` the measurement it was planned from; ``attempts`` every grasp tried;
    ``refusals`` the ``(viewpoint index, reason code)`` of every view refused on the way.
    ``code`` is None when the object was weighed, else the last failure's code.
    """

    result: WeighResult | None
    measurement: BoxMeasurement | None
    attempts: tuple[WeighAttempt, ...]
    refusals: tuple[tuple[int, str], ...] = field(default=())

    @property
    def ok(self) -> bool:
        """True when a grasp lifted the object (it was weighed)."""
        return self.result is not None and self.result.lifted

    @property
    def mass(self) -> float | None:
        """The estimated mass (kg), None when the object was not weighed."""
        return self.result.mass if self.ok else None

    @property
    def code(self) -> str | None:
        """None when weighed, else the last grasp's failure code, else the last refusal's, else ``"not_visible"``."""
        if self.ok:
            return None
        if self.attempts:
            return self.attempts[-1].code
        return self.refusals[-1][1] if self.refusals else "not_visible"

    @property
    def retries(self) -> int:
        """Grasps tried after the first."""
        return max(0, len(self.attempts) - 1)


def other_approach_kind(kind: str) -> str:
    """The approach kind a retry after a failed grasp takes: from the side after one from the top,
    from the top after one from the side (module docstring, step 3)."""
    if kind not in ("top", "side"):
        raise ValueError(f"kind must be 'top' or 'side', got {kind!r}")
    return "side" if kind == "top" else "top"


def weigh_object(rig, obj, target, viewpoints, max_attempts: int = 3, seed: int = 0, **grasp_kwargs) -> WeighOutcome:
    """Look, measure, plan and weigh ``obj``, retrying failed grasps (module docstring).

    ``target`` is the world point the camera looks at (where the object stands); ``viewpoints``
    a sequence of :class:`recoglib.views.Viewpoint` (the shared viewpoint of every chapter; one
    without a distance is taken at :data:`LOOK_DISTANCE`), taken in order for the first look and
    for every retry's new look. ``grasp_kwargs`` go to ``grasp_lift_weigh`` (``lift``, ``timing``, ...).
    """
    viewpoints = list(viewpoints)
    if not viewpoints or not all(isinstance(v, Viewpoint) for v in viewpoints):
        raise ValueError("viewpoints must be a non-empty sequence of recoglib.views.Viewpoint")
    if int(max_attempts) < 1:
        raise ValueError(f"max_attempts must be at least 1, got {max_attempts}")
    attempts: list[WeighAttempt] = []
    refusals: list[tuple[int, str]] = []
    start = 0
    result = measurement = None
    while len(attempts) < int(max_attempts) and start < len(viewpoints):
        m, idx, refused = look_and_measure(rig, obj, target, viewpoints[start:], seed=seed + start)
        refusals.extend((start + i, r) for i, r in refused)
        if idx is None:
            break
        vp_index = start + idx
        start = vp_index + 1
        plan = plan_approach(m)
        kind = plan.kind
        if len(attempts) % 2 == 1:  # the retry after a failure comes the other way
            kind = other_approach_kind(plan.kind)
        approach = plan.approach if kind == plan.kind else kind
        measurement = m
        result = grasp_measured(rig, obj, m, approach=approach, seed=seed, **grasp_kwargs)
        leaning = hanging_check(result, rig.ft)
        if leaning is not None:
            result = refused_reading(result, leaning)
        attempts.append(WeighAttempt(vp_index, kind, grasp_failure_code(result), result.mass))
        if result.lifted:
            break
        rig.settle(0.5)
    return WeighOutcome(result, measurement, tuple(attempts), tuple(refusals))
