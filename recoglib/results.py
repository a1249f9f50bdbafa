"""Paper-scale runs: sweeps through joblib, stored results with a manifest, stored-vs-live checks.

A chapter notebook must execute in about 4 minutes on one core from an empty cache. Work beyond
that (a 96-run parameter sweep, thousands of rendered views, a grasp database) is a module
``recoglib/<pkg>/reproduce.py`` with a ``main()``, run by ``make reproduce`` (the Makefile's
``REPRODUCE`` list), which:

1. runs its tasks with :func:`run_parallel` -- joblib over all cores by default; the same call
   goes to a Dask cluster under ``joblib.parallel_config(backend="dask")`` with a
   ``distributed.Client`` open;
2. writes them with :func:`write_results` to ``data/results/<name>.csv`` plus
   ``<name>.manifest.json`` (parameters, seeds, package versions, elapsed seconds).

The chapter then reads them with :func:`load_results` (a clear error says to run
``make reproduce`` if they are missing), re-computes a named, seeded subset live, and checks it
with :func:`assert_matches_stored`, so a stale stored result fails the chapter's test.
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from recoglib.paths import DATA_DIR
from recoglib.progress import progress
from recoglib.validation import plain

__all__ = [
    "RESULTS_DIR",
    "run_parallel",
    "write_results",
    "load_results",
    "load_manifest",
    "assert_matches_stored",
    "package_versions",
]

#: Where stored results live (tracked by git, unlike the cache). ``RECOGLIB_RESULTS`` overrides it.
RESULTS_DIR = DATA_DIR / "results"

#: Packages whose versions every manifest records.
_PACKAGES = (
    "recoglib",
    "numpy",
    "scipy",
    "pandas",
    "scikit-learn",
    "pybullet",
    "open3d",
    "opencv-python",
    "pgmpy",
    "joblib",
)


def results_dir() -> Path:
    """The folder of stored results (``RECOGLIB_RESULTS`` if set, else ``data/results``)."""
    return Path(os.environ.get("RECOGLIB_RESULTS", RESULTS_DIR))


def run_parallel(
    func: Callable[[Any], Any], tasks: Iterable[Any], n_jobs: int = -1, desc: str | None = None
) -> list[Any]:
    """``[func(t) for t in tasks]``, computed by joblib on ``n_jobs`` workers (-1: all cores), in order.

    The backend is whatever ``joblib.parallel_config`` says (processes by default; ``"dask"`` sends
    the tasks to a Dask cluster). A progress bar with ``desc`` counts finished tasks when bars are
    on (:mod:`recoglib.progress`). ``func`` must be picklable (a module-level function) and each
    task should carry its own seed, so the results do not depend on which worker ran what.
    """
    from joblib import Parallel, delayed

    items = list(tasks)
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, (int, np.integer)) or n_jobs == 0 or n_jobs < -1:
        raise ValueError(f"n_jobs must be a positive int or -1 (all cores), got {n_jobs!r}")
    if not callable(func):
        raise ValueError(f"func must be callable, got {func!r}")
    if not items:
        return []
    runner = Parallel(n_jobs=int(n_jobs), return_as="generator")
    results = runner(delayed(func)(t) for t in items)
    return list(progress(results, desc=desc, total=len(items), unit="task"))


def package_versions(packages: Sequence[str] = _PACKAGES) -> dict[str, str]:
    """Installed versions of ``packages`` (``"not installed"`` for missing ones) and of Python."""
    out = {"python": platform.python_version()}
    for name in packages:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            if name == "recoglib":
                import recoglib

                out[name] = recoglib.__version__
            else:
                out[name] = "not installed"
    return out


def _check_name(name: str) -> str:
    from recoglib.paths import safe_name  # the one rule for names that become file names

    if not isinstance(name, str) or not name or not all(c.isalnum() or c in "_-" for c in name):
        raise ValueError(f"a result name must be letters, digits, '_' or '-', got {name!r}")
    return safe_name(name, what="result name")


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    return repr(value)


def write_results(name: str, df: pd.DataFrame, params: Mapping[str, Any], seeds: Any, elapsed: float) -> Path:
    """Write ``df`` to ``<results>/<name>.csv`` and its manifest to ``<name>.manifest.json``; return the CSV path.

    The manifest holds ``name``, ``rows``, ``columns``, ``params`` and ``seeds`` (as given, made
    JSON-able), ``elapsed_s`` (the run's wall time in seconds), ``versions``
    (:func:`package_versions`) and ``written`` (UTC time). Both files are written atomically.
    """
    _check_name(name)
    if not isinstance(df, pd.DataFrame) or df.empty:
        raise ValueError("df must be a non-empty DataFrame")
    if not isinstance(params, Mapping):
        raise ValueError(f"params must be a mapping of parameter names to values, got {type(params).__name__}")
    e = float(elapsed)
    if not (math.isfinite(e) and e >= 0):
        raise ValueError(f"elapsed must be a non-negative number of seconds, got {e}")
    folder = results_dir()
    folder.mkdir(parents=True, exist_ok=True)
    csv, manifest = folder / f"{name}.csv", folder / f"{name}.manifest.json"
    meta = {
        "name": name,
        "rows": int(len(df)),
        "columns": [str(c) for c in df.columns],
        "params": _jsonable(params),
        "seeds": _jsonable(seeds),
        "elapsed_s": round(e, 3),
        "versions": package_versions(),
        "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    for path, text in ((csv, df.to_csv(index=False)), (manifest, json.dumps(meta, indent=2) + "\n")):
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    return csv


def _missing(name: str, path: Path) -> FileNotFoundError:
    return FileNotFoundError(
        f"stored results {name!r} not found at {path}: run `make reproduce` (or "
        f"`python -m <module>` for the chapter's reproduce module) to compute them"
    )


def load_results(name: str) -> pd.DataFrame:
    """The stored table ``<results>/<name>.csv``; FileNotFoundError telling to run ``make reproduce`` if absent."""
    path = results_dir() / f"{_check_name(name)}.csv"
    if not path.is_file():
        raise _missing(name, path)
    return pd.read_csv(path)


def load_manifest(name: str) -> dict:
    """The manifest of the stored results ``name`` (see :func:`write_results`)."""
    path = results_dir() / f"{_check_name(name)}.manifest.json"
    if not path.is_file():
        raise _missing(name, path)
    return json.loads(path.read_text(encoding="utf-8"))


def assert_matches_stored(
    live_df: pd.DataFrame, stored_df: pd.DataFrame, keys: Sequence[str], rtol: float = 1e-9
) -> None:
    """Assert that every live row equals the stored row with the same ``keys``.

    Numbers must agree to ``rtol`` (relative; ``1e-12`` absolute near zero), everything else
    exactly, NaN matching NaN. Raises ``AssertionError`` listing the first rows and columns that
    differ, or live keys that the stored table lacks; ``ValueError`` for missing columns.
    """
    keys = list(keys)
    if not keys:
        raise ValueError("keys must name at least one column")
    cols = [c for c in live_df.columns if c not in keys]
    missing = [c for c in keys + cols if c not in stored_df.columns]
    if missing or any(k not in live_df.columns for k in keys):
        raise ValueError(
            f"columns {missing or keys} missing; live has {list(live_df.columns)}, stored has {list(stored_df.columns)}"
        )
    if live_df.duplicated(keys).any() or stored_df.duplicated(keys).any():
        raise ValueError(f"keys {keys} do not identify rows uniquely")
    merged = live_df.merge(stored_df[keys + cols], on=keys, how="left", suffixes=("", "__stored"), indicator=True)
    absent = merged[merged["_merge"] != "both"]
    if len(absent):
        raise AssertionError(
            f"{len(absent)} live rows are not in the stored results (stale?): {absent[keys].head(5).to_dict('records')}"
        )
    problems = []
    for c in cols:
        a, b = merged[c], merged[f"{c}__stored"]
        if pd.api.types.is_numeric_dtype(a) and pd.api.types.is_numeric_dtype(b):
            x, y = a.to_numpy(dtype=float), b.to_numpy(dtype=float)
            same = np.isclose(x, y, rtol=rtol, atol=1e-12) | (np.isnan(x) & np.isnan(y))
        else:
            same = (a.astype(str) == b.astype(str)).to_numpy()
        for i in np.flatnonzero(~same)[:3]:
            row = {k: plain(merged[k].iloc[i]) for k in keys}
            problems.append(f"{plain(row)} {c}: live {plain(a.iloc[i])!r} != stored {plain(b.iloc[i])!r}")
    if problems:
        raise AssertionError(
            "live rows differ from the stored results (re-run `make reproduce`?):\n" + "\n".join(problems[:10])
        )
