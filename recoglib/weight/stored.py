"""The weight chapter's stored trials: its sweeps, their stored records and the live-checked subset.

Chapter 4 weighs 61 trials in five sweeps (:func:`chapter_trials`): ``repeat`` (object 1 weighed
twelve times with the sensor noise and six without), ``nine`` (each object twice, turned by seeded
yaws), ``by_mass`` (object 1 at seven masses), ``true_pose`` (the grasp planned on the true pose)
and ``motion`` (three lift speeds by three settling times, no noise). Every trial runs in its own
seeded rig, so its record is a function of the trial alone, and a cell of the chapter would
spend 10-35 s of CPU re-simulating what a stored table holds. ``python -m recoglib.weight.reproduce``
(:mod:`recoglib.weight.reproduce`) writes them all to ``data/results/weight_trials.csv``, one
row per trial: :func:`run_trials`'s record with the ``sweep`` and the trial's index in it; the
chapter reads a sweep with :func:`stored_sweep` and re-simulates :data:`LIVE_TRIALS` live
(:func:`check_live_subset`), so a stale stored table fails the chapter.

Kept apart from the reproduce module (which reads the LOC catalogue, a higher layer's), so that
importing the package does not import the script that ``python -m`` runs.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from recoglib.results import assert_matches_stored, load_results
from recoglib.weight.experiments import Trial, repeat_trials, run_trials
from recoglib.weight.noise import NO_NOISE, ROBOTIQ_FT300

__all__ = [
    "LIVE_TRIALS",
    "MASSES",
    "SWEEPS",
    "WEIGHT_TRIALS_RESULTS",
    "chapter_trials",
    "check_live_subset",
    "stored_sweep",
    "sweep_table",
]

WEIGHT_TRIALS_RESULTS = "weight_trials"
"""Name of the stored table under ``data/results``."""

SWEEPS = ("repeat", "nine", "by_mass", "true_pose", "motion")
"""The chapter's sweeps, in the order of the stored table (module docstring)."""

MASSES = (0.1, 0.25, 0.5, 1.0, 2.0, 3.0, 5.0)
"""The masses (kg) object 1 is given in the ``by_mass`` sweep."""

LIVE_TRIALS = (("repeat", 0), ("nine", 0), ("true_pose", 0), ("motion", 8))
"""The trials the chapter re-simulates live, ``(sweep, trial)``: one with the sensor noise, one
with its own seeded yaw, one planned on the true pose and one without noise at the slowest lift."""


def _check_objects(objects) -> None:
    if not objects or not all(hasattr(o, "spec") and hasattr(o, "number") for o in objects):
        raise ValueError("objects must be a non-empty list of catalogue objects with .spec and .number")
    if 1 not in {o.number for o in objects}:
        raise ValueError("objects must include object number 1 (the sweeps' box)")


def chapter_trials(objects) -> dict[str, list[Trial]]:
    """The chapter's trials by sweep (:data:`SWEEPS`), for the LOC catalogue's ``objects``
    (:func:`recoglib.loc.load_loc_catalogue`, in its order; object 1 is the box of the sweeps).

    Yaws of the ``nine`` sweep: ``default_rng(7).uniform(0, 90)`` rounded to 0.1 deg, two per
    object (seeds ``200 + 10 i + k``); the ``true_pose`` sweep takes each object's first.
    """
    _check_objects(objects)
    box = next(o for o in objects if o.number == 1).spec
    yaws = np.random.default_rng(7).uniform(0, 90, size=(len(objects), 3)).round(1)[:, :2]
    return {
        "repeat": repeat_trials(box, ROBOTIQ_FT300) + repeat_trials(box, NO_NOISE, repeats=6),
        "nine": [
            Trial(o.spec, yaw_deg=float(yaws[i, k]), seed=200 + 10 * i + k)
            for i, o in enumerate(objects)
            for k in range(2)
        ],
        "by_mass": [Trial(dataclasses.replace(box, mass=m), yaw_deg=25.0, seed=300 + i) for i, m in enumerate(MASSES)],
        "true_pose": [
            Trial(o.spec, yaw_deg=float(yaws[i, 0]), seed=200 + 10 * i, planner="true") for i, o in enumerate(objects)
        ],
        "motion": [
            Trial(box, yaw_deg=25.0, seed=400, noise=NO_NOISE, lift=lift, settle=settle, max_settle=0.0)
            for lift in (0.05, 0.10, 0.20)
            for settle in (0.0, 0.25, 1.0)
        ],
    }


def sweep_table(trials: dict[str, list[Trial]], n_jobs: int = 1) -> pd.DataFrame:
    """Run ``trials`` (by sweep, as :func:`chapter_trials` gives them) with :func:`run_trials`
    and return the records with ``sweep`` and ``trial`` (the index in its sweep) first."""
    unknown = set(trials) - set(SWEEPS)
    if unknown:
        raise ValueError(f"unknown sweeps {sorted(unknown)}; the sweeps are {SWEEPS}")
    return _keyed_records(trials, [(s, k) for s in SWEEPS if s in trials for k in range(len(trials[s]))], n_jobs)


def _keyed_records(trials: dict[str, list[Trial]], keys, n_jobs: int = 1) -> pd.DataFrame:
    """The records of the trials ``keys`` (``(sweep, trial)`` pairs) with ``sweep`` and ``trial`` first."""
    df = run_trials([trials[s][k] for s, k in keys], n_jobs=n_jobs)
    df.insert(0, "trial", [k for _, k in keys])
    df.insert(0, "sweep", [s for s, _ in keys])
    return df


def stored_sweep(sweep: str) -> pd.DataFrame:
    """The stored records of one sweep, in trial order, as :func:`run_trials` returns them
    (:func:`recoglib.results.load_results` says how to make the table if it is missing)."""
    if sweep not in SWEEPS:
        raise ValueError(f"sweep must be one of {SWEEPS}, got {sweep!r}")
    df = load_results(WEIGHT_TRIALS_RESULTS)
    rows = df[df["sweep"] == sweep].sort_values("trial", kind="stable")
    return rows.drop(columns=["sweep", "trial"]).reset_index(drop=True)


def check_live_subset(objects, subset=LIVE_TRIALS) -> pd.DataFrame:
    """Re-simulate ``subset`` (``(sweep, trial)`` pairs) and assert that the records equal the
    stored ones (:func:`recoglib.results.assert_matches_stored`); returns the live records."""
    trials = chapter_trials(objects)
    for sweep, k in subset:
        if sweep not in trials or not 0 <= int(k) < len(trials[sweep]):
            raise ValueError(f"no trial {k!r} in sweep {sweep!r} ({ {s: len(t) for s, t in trials.items()} })")
    live = _keyed_records(trials, [(s, int(k)) for s, k in subset])
    assert_matches_stored(live, load_results(WEIGHT_TRIALS_RESULTS), keys=["sweep", "trial"])
    return live
