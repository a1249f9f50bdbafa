"""The weight chapter's trials: one grasp-lift-weigh per call, in a fresh rig, cached on disk.

:func:`weigh_trial` places one object (at ``xy``, turned by ``yaw_deg``), fits the wrist sensor
with the noise of ``noise`` (:mod:`recoglib.weight.noise`), looks, measures, plans and weighs it
with retries (:func:`recoglib.weight.weigh.weigh_object`) and returns a flat record: the true and
estimated mass, the error, the failure code, the retries and refused views, and the measured box.
``planner="true"`` plans the grasp on the simulator's true pose instead of the measured one (the
approach vector still comes from the measurement), for the comparison of the two. Every trial
runs in its own :class:`~recoglib.sim.Rig` built with ``seed``, so a trial gives the same record
whenever and wherever it runs, and is cached by :func:`recoglib.weight.cache.cached_record`.

:func:`repeat_trials` and :func:`weighing_spread` are the chapter's measurement of the estimate's
spread (the same block, turned the same way, weighed again and again), the figure the LOC
chapter's weight feature carries.

:func:`run_trials` runs a list of trials (joblib through :func:`recoglib.results.run_parallel`, so a
sweep can go to a Dask cluster with ``joblib.parallel_config(backend="dask")``) and returns a DataFrame.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from recoglib.dorsal import plan_approach
from recoglib.failures import failure_table
from recoglib.results import run_parallel
from recoglib.sim import ObjectSpec, Rig
from recoglib.sim.grasp import DEFAULT_TIMING, WeighTiming
from recoglib.views import Viewpoint
from recoglib.weight.cache import cached_record
from recoglib.weight.noise import ROBOTIQ_FT300, FTNoiseSpec, sensor_noise
from recoglib.weight.weigh import (
    LOOK_DISTANCE,
    grasp_failure_code,
    hanging_check,
    look_and_measure,
    refused_reading,
    weigh_object,
)

__all__ = [
    "CANONICAL_VIEWPOINTS",
    "PLACE_XY",
    "Trial",
    "failure_counts",
    "repeat_trials",
    "run_trials",
    "weigh_once",
    "weigh_trial",
    "weighing_spread",
]

PLACE_XY = (0.55, 0.0)
"""Where objects stand on the table (m, world x, y): in front of the robot, within easy reach."""

CANONICAL_VIEWPOINTS = tuple(
    [Viewpoint(a, 40.0, LOOK_DISTANCE) for a in (0.0, 30.0, -30.0, 15.0, -15.0, 45.0, -45.0)]
    + [Viewpoint(a, 55.0, LOOK_DISTANCE) for a in (0.0, 30.0, -30.0)]
)
"""The viewpoints the arm takes in turn: seven azimuths over 90 degrees at 40 degrees of elevation
(the thesis's protocol, section 8.5.2), then three steeper ones; a refused view moves to the next."""


@dataclasses.dataclass(frozen=True)
class Trial:
    """One grasp-lift-weigh trial (fields as :func:`weigh_trial`'s arguments).

    ``settle``, ``max_settle`` and ``window`` are the fields of the weighing's
    :class:`~recoglib.sim.grasp.WeighTiming` (:attr:`timing`), flat here because the chapter
    sweeps them and the trial's cache key spells them so; their defaults are the rig's
    (:data:`recoglib.sim.grasp.DEFAULT_TIMING`).
    """

    spec: ObjectSpec
    yaw_deg: float = 20.0
    seed: int = 0
    noise: FTNoiseSpec = ROBOTIQ_FT300
    planner: str = "measured"
    lift: float = 0.10
    settle: float = DEFAULT_TIMING.settle
    max_settle: float = DEFAULT_TIMING.max_settle
    window: float = DEFAULT_TIMING.window
    first_view: int = 0
    xy: tuple = PLACE_XY

    @property
    def timing(self) -> WeighTiming:
        """The trial's weighing timings, as :meth:`recoglib.sim.rig.Rig.grasp_lift_weigh` takes them."""
        return WeighTiming(settle=self.settle, window=self.window, max_settle=self.max_settle)


def _spec_description(spec: ObjectSpec) -> dict:
    d = spec.to_dict()
    d["true_mass"] = float(spec.true_mass)
    return d


def _describe(trial: Trial) -> dict:
    d = dataclasses.asdict(trial)
    d["spec"] = _spec_description(trial.spec)
    d["noise"] = dataclasses.asdict(trial.noise)
    d["viewpoints"] = [dataclasses.asdict(v) for v in CANONICAL_VIEWPOINTS]
    return d


def _viewpoints(first: int) -> list[Viewpoint]:
    k = int(first) % len(CANONICAL_VIEWPOINTS)
    return list(CANONICAL_VIEWPOINTS[k:] + CANONICAL_VIEWPOINTS[:k])


def weigh_once(trial: Trial):
    """Run ``trial`` (measured planner) without the cache and return its full
    :class:`~recoglib.weight.weigh.WeighOutcome`, force trace included."""
    with Rig(seed=trial.seed) as rig:
        obj = rig.add_object(trial.spec, trial.xy, yaw_rad=np.radians(trial.yaw_deg))
        target = (trial.xy[0], trial.xy[1], rig.table_top_z + 0.06)
        with sensor_noise(rig, trial.noise, seed=trial.seed):
            return weigh_object(
                rig,
                obj,
                target,
                _viewpoints(trial.first_view),
                seed=trial.seed,
                **_grasp_kwargs(trial),
            )


def _grasp_kwargs(trial: Trial) -> dict:
    return {"lift": trial.lift, "timing": trial.timing}


def _run(trial: Trial) -> dict:
    if trial.planner not in ("measured", "true"):
        raise ValueError(f"planner must be 'measured' or 'true', got {trial.planner!r}")
    if trial.planner == "measured":
        out = weigh_once(trial)
        result, m = out.result, out.measurement
        attempts, refusals, code = len(out.attempts), len(out.refusals), out.code
    else:
        with Rig(seed=trial.seed) as rig:
            obj = rig.add_object(trial.spec, trial.xy, yaw_rad=np.radians(trial.yaw_deg))
            target = (trial.xy[0], trial.xy[1], rig.table_top_z + 0.06)
            with sensor_noise(rig, trial.noise, seed=trial.seed):
                m, _, refused = look_and_measure(rig, obj, target, _viewpoints(trial.first_view), seed=trial.seed)
                refusals, attempts, result = len(refused), 0, None
                code = m.reason if not m.ok else None
                if m.ok:
                    approach = plan_approach(m).approach
                    result = rig.grasp_lift_weigh(obj, approach=approach, seed=trial.seed, **_grasp_kwargs(trial))
                    leaning = hanging_check(result, rig.ft)
                    if leaning is not None:
                        result = refused_reading(result, leaning)
                    attempts, code = 1, grasp_failure_code(result)
    true_mass = float(trial.spec.true_mass)
    mass = None if result is None or not result.lifted else float(result.mass)
    rec = {
        "object": trial.spec.name,
        "true_mass": true_mass,
        "mass": mass,
        "error_g": None if mass is None else (mass - true_mass) * 1000.0,
        "code": code or "ok",
        "attempts": attempts,
        "refused_views": refusals,
        "yaw_deg": float(trial.yaw_deg),
        "seed": int(trial.seed),
        "planner": trial.planner,
        "noise": trial.noise.name,
        "lift": trial.lift,
        "settle": trial.settle,
        "max_settle": trial.max_settle,
        "D1": None,
        "D2": None,
        "D3": None,
    }
    if m is not None and m.ok:
        rec.update({f"D{i + 1}": float(m.dims_mm[i]) for i in range(3)})
    return rec


def weigh_trial(trial: Trial) -> dict:
    """The record of one trial (module docstring), from the cache or simulated."""
    if not isinstance(trial, Trial):
        raise ValueError(f"trial must be a Trial, got {type(trial).__name__}")
    return cached_record("weight_trials", _describe(trial), lambda: _run(trial))


def run_trials(trials, n_jobs: int = 1) -> pd.DataFrame:
    """Run ``trials`` (cached) and return one row per trial."""
    return pd.DataFrame(run_parallel(weigh_trial, trials, n_jobs=n_jobs, desc="trials"))


def failure_counts(trials: pd.DataFrame) -> pd.DataFrame:
    """The failed trials by reason code (:func:`recoglib.failures.failure_table`: count, share of all
    trials in %, domain and meaning); a trial whose code is ``ok`` counts in the total only."""
    if "code" not in trials.columns or trials.empty:
        raise ValueError("need a non-empty table of trial records with a 'code' column")
    return failure_table([None if c == "ok" else c for c in trials["code"]])


def repeat_trials(
    spec: ObjectSpec,
    noise: FTNoiseSpec = ROBOTIQ_FT300,
    repeats: int = 12,
    yaw_deg: float = 25.0,
    first_seed: int = 100,
) -> list[Trial]:
    """``repeats`` weighings of ``spec``, all turned by ``yaw_deg``, with seeds ``first_seed``,
    ``first_seed + 1``, ...: each has new camera and sensor noise, nothing else changes. The weight
    chapter measures the sensor noise's effect on the estimate with them (12 of object 1)."""
    if not isinstance(spec, ObjectSpec):
        raise ValueError(f"spec must be an ObjectSpec, got {type(spec).__name__}")
    if int(repeats) < 2:
        raise ValueError(f"need at least 2 repeats to measure a spread, got {repeats}")
    return [Trial(spec, yaw_deg=float(yaw_deg), seed=int(first_seed) + k, noise=noise) for k in range(int(repeats))]


def weighing_spread(trials: pd.DataFrame) -> float:
    """The spread of the weight estimate (g): the sample standard deviation of ``error_g`` over the
    trials that weighed (``code == "ok"``), as :func:`run_trials` returns them."""
    if not isinstance(trials, pd.DataFrame) or not {"code", "error_g"} <= set(trials.columns):
        raise ValueError("trials must be a DataFrame of trial records with 'code' and 'error_g' columns")
    errors = trials.loc[trials["code"] == "ok", "error_g"].astype(float)
    if len(errors) < 2:
        raise ValueError(f"need at least 2 weighed trials to measure a spread, got {len(errors)}")
    return float(errors.std(ddof=1))
