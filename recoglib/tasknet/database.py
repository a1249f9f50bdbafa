"""The synthetic grasp database: every model's candidates executed, and the stored table.

:func:`grasp_jobs` lists the (model, candidate) pairs of the database, :func:`run_grasps`
executes them (``recoglib.results.run_parallel``: joblib over processes; send them to Dask with
``joblib.parallel_config(backend="dask")``), :func:`load_grasps` reads the stored table
(``data/results/tasknet_grasps.csv``, written by ``python -m recoglib.tasknet.reproduce``) and
:func:`live_check` re-executes a seeded sample of its rows and asserts they equal the stored ones.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

import recoglib
from recoglib.results import assert_matches_stored, load_manifest, load_results, run_parallel
from recoglib.tasknet.grasps import GraspParams, execute_grasp, grasp_candidates
from recoglib.tasknet.models import BoxParams, database_models, grasp_model

__all__ = ["TASKNET_GRASPS_RESULTS", "grasp_jobs", "live_check", "load_grasps", "run_grasps"]

TASKNET_GRASPS_RESULTS = "tasknet_grasps"
"""Name of the stored grasp table under ``data/results/``."""


def grasp_jobs(seed: int = 0, params: GraspParams | None = None, box_params: BoxParams | None = None):
    """Every (model, candidate) pair of the database, model by model (default parameters for None)."""
    params, box_params = params or GraspParams(), box_params or BoxParams()
    jobs = []
    for m in database_models(seed, box_params):
        jobs += [(m, c) for c in grasp_candidates(m, params, seed)]
    return jobs


def _execute(job) -> dict:
    model, cand, params = job
    return execute_grasp(model, cand, params)


def run_grasps(jobs, params: GraspParams | None = None, n_jobs: int = 1) -> pd.DataFrame:
    """Execute ``jobs`` (from :func:`grasp_jobs`) and return the grasp table, one row per grasp."""
    params = params or GraspParams()
    rows = run_parallel(_execute, [(m, c, params) for m, c in jobs], n_jobs=n_jobs, desc="grasps")
    return pd.DataFrame(rows)


def load_grasps(name: str = TASKNET_GRASPS_RESULTS) -> tuple[pd.DataFrame, dict]:
    """The stored grasp table (failure reasons as strings, empty for stable grasps) and its manifest."""
    return load_results(name), load_manifest(name)


def live_check(
    stored: pd.DataFrame,
    n: int = 6,
    seed: int = 0,
    params: GraspParams | None = None,
    box_params: BoxParams | None = None,
    db_seed: int = 0,
) -> pd.DataFrame:
    """Re-execute ``n`` seeded rows of the stored table, assert that every column of each equals
    the stored row (``recoglib.results.assert_matches_stored``) and return the live rows."""
    params, box_params = params or GraspParams(), box_params or BoxParams()
    if n < 1 or n > len(stored):
        raise ValueError(f"sample size must be in [1, {len(stored)}], got {n}")
    pick = np.sort(recoglib.rng(seed).choice(len(stored), n, replace=False))
    rows = []
    for i in pick:
        s = stored.iloc[i]
        m = grasp_model(s["category"], int(s["shape"]), float(s["factor"]), db_seed, box_params)
        cand = next(c for c in grasp_candidates(m, params, db_seed) if c.label == s["grasp"])
        rows.append(execute_grasp(m, cand, params))
    live = pd.DataFrame(rows)
    assert_matches_stored(live, stored, keys=["model", "grasp"])
    return live
