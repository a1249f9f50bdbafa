"""Weight from grasping (chapter 4): the wrist sensor's noise, the force trace and the weighing
procedure of thesis section 8.4.3.

- :mod:`recoglib.weight.noise` -- the noise of a real wrist F/T sensor (Robotiq FT 300 figures)
  fitted to the rig's exact one.
- :mod:`recoglib.weight.trace` -- tare, settling and measurement windows of a force trace, and the
  weight read from it.
- :mod:`recoglib.weight.weigh` -- look, measure, plan from the measured box, grasp, lift, weigh,
  retry from another approach; failures by reason code.
- :mod:`recoglib.weight.experiments` -- the chapter's repeated-grasp experiments, cached on disk,
  and the measured spread of the estimate.
- :mod:`recoglib.weight.stored` -- the chapter's sweeps of trials, stored by
  ``python -m recoglib.weight.reproduce``, and the subset re-simulated live.
- :mod:`recoglib.weight.figures` -- the force trace with its windows, whole and close up.

``Viewpoint`` is the shared :class:`recoglib.views.Viewpoint`; ``GRASP_FAILURES``,
``grip_capacity`` and ``hand_opening`` are the rig's (:mod:`recoglib.sim.grasp`), exported here
because the weighing chapter states the hand's limits with them.
"""

from recoglib.sim.grasp import grip_capacity, hand_opening
from recoglib.views import Viewpoint
from recoglib.weight.experiments import (
    CANONICAL_VIEWPOINTS,
    PLACE_XY,
    Trial,
    failure_counts,
    repeat_trials,
    run_trials,
    weigh_once,
    weigh_trial,
    weighing_spread,
)
from recoglib.weight.figures import plot_force_trace, plot_weighing
from recoglib.weight.noise import (
    NO_NOISE,
    ROBOTIQ_FT300,
    FTNoiseSpec,
    NoisyForceTorqueSensor,
    sensor_noise,
)
from recoglib.weight.stored import (
    LIVE_TRIALS,
    SWEEPS,
    WEIGHT_TRIALS_RESULTS,
    chapter_trials,
    check_live_subset,
    stored_sweep,
    sweep_table,
)
from recoglib.weight.trace import TraceAnalysis, analyse_trace, gravity_in_palm
from recoglib.weight.weigh import (
    GRASP_FAILURES,
    HANG_TILT_DEG,
    LOOK_DISTANCE,
    READING_FAILURES,
    VIEW_REFUSALS,
    WeighAttempt,
    WeighOutcome,
    grasp_failure_code,
    grasp_measured,
    hanging_check,
    look_and_measure,
    measured_geometry,
    other_approach_kind,
    weigh_object,
)

__all__ = [
    "LIVE_TRIALS",
    "SWEEPS",
    "WEIGHT_TRIALS_RESULTS",
    "chapter_trials",
    "check_live_subset",
    "stored_sweep",
    "sweep_table",
    "CANONICAL_VIEWPOINTS",
    "GRASP_FAILURES",
    "HANG_TILT_DEG",
    "LOOK_DISTANCE",
    "NO_NOISE",
    "PLACE_XY",
    "READING_FAILURES",
    "ROBOTIQ_FT300",
    "VIEW_REFUSALS",
    "FTNoiseSpec",
    "NoisyForceTorqueSensor",
    "TraceAnalysis",
    "Trial",
    "Viewpoint",
    "WeighAttempt",
    "WeighOutcome",
    "analyse_trace",
    "failure_counts",
    "grasp_failure_code",
    "grasp_measured",
    "gravity_in_palm",
    "grip_capacity",
    "hand_opening",
    "hanging_check",
    "look_and_measure",
    "measured_geometry",
    "other_approach_kind",
    "plot_force_trace",
    "plot_weighing",
    "repeat_trials",
    "run_trials",
    "sensor_noise",
    "weigh_object",
    "weigh_once",
    "weigh_trial",
    "weighing_spread",
]
