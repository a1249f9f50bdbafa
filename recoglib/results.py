"""Paper-scale runs: sweeps through joblib, stored results with a manifest, stored-vs-live checks.

A chapter notebook must execute in about 4 minutes on one core from an empty cache. Work beyond
that (a 96-run parameter sweep, thousands of rendered views, a grasp database) is a module
``recoglib/<pkg>/reproduce.py`` run by ``make reproduce``. This module is the one home of what
such a run stores:

- :data:`STORED_RESULTS`, the registry: every stored result's name, the module that produces
  it, the chapter that reads it and what it holds. ``make reproduce`` runs the registry's
  modules (``python -m recoglib.results --modules``), :func:`load_results` and
  :func:`write_results` refuse a name it does not know, and the results-at-a-glance page
  (:mod:`recoglib.book.glance`) lists the ones it reads from it.
- One command line for every reproduce module (:func:`reproduce_parser`, :func:`reproduce`):
  ``--jobs N`` (joblib workers, -1 = all cores, the default) and ``--scheduler ADDRESS`` (the
  tasks go to a Dask cluster under ``joblib.parallel_config(backend="dask")`` with a
  ``distributed.Client``), plus the module's own options; ``main(argv=None)`` returns the paths
  it wrote.
- :func:`run_parallel` runs the tasks (joblib, or the Dask cluster of the session).
- :func:`write_results` writes ``data/results/<name>.csv`` and ``<name>.manifest.json``
  atomically; the manifest records the parameters and seeds, the rows, columns and the sha256
  of the CSV's bytes, the code's commit (:func:`code_commit`), the workers and the backend, and
  the installed distributions of ``requirements.txt`` (:func:`package_versions`).
- :func:`load_results` reads a stored table and checks it against its manifest (a CSV edited,
  cut short or missing a column is refused with the file and the mismatch named). Each column is
  read as the kind the manifest records for it (``column_kinds``, from the written DataFrame's
  dtypes): a text column as text, an empty cell as ``""`` (never NaN), a number column as
  numbers (or ``True``/``False``), an empty cell as a missing number (NaN).

The chapter re-computes a named, seeded subset live and checks it with
:func:`assert_matches_stored`, so a stale stored result fails the chapter's test.
"""

from __future__ import annotations

import argparse
import contextlib
import contextvars
import hashlib
import io
import json
import math
import os
import platform
import re
import subprocess
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import joblib
import numpy as np
import pandas as pd
from joblib import Parallel, delayed

from recoglib.paths import DATA_DIR, REPO_DIR, safe_name, temporary_sibling
from recoglib.progress import progress
from recoglib.validation import plain

__all__ = [
    "COLUMN_KINDS",
    "NOT_RECORDED",
    "RESULTS_DIR",
    "STORED_RESULTS",
    "StoredResult",
    "assert_matches_stored",
    "code_commit",
    "load_manifest",
    "load_results",
    "load_results_for",
    "package_versions",
    "parallel_session",
    "reproduce",
    "reproduce_modules",
    "reproduce_times",
    "reproduce_parser",
    "result_paths",
    "run_parallel",
    "stored_result",
    "upgrade_manifests",
    "write_results",
]

#: Where stored results live (tracked by git, unlike the cache). ``RECOGLIB_RESULTS`` overrides it.
RESULTS_DIR = DATA_DIR / "results"

#: What a manifest says for a field the run that wrote it did not record.
NOT_RECORDED = "not recorded"

#: The kinds of column a manifest's ``column_kinds`` records (:func:`write_results`): ``"text"``
#: is read as text with an empty cell as ``""``, ``"number"`` as numbers (integers, floats or
#: ``True``/``False``) with an empty cell as a missing number (NaN).
COLUMN_KINDS = ("text", "number")

#: What :func:`pandas.api.types.infer_dtype` says of an object column whose values are all numbers.
_NUMBER_VALUES = frozenset({"integer", "floating", "mixed-integer-float", "decimal", "boolean"})


@dataclass(frozen=True)
class StoredResult:
    """One stored result of the registry :data:`STORED_RESULTS`.

    Attributes
    ----------
    name
        The file name without ``.csv``: ``data/results/<name>.csv`` and ``<name>.manifest.json``.
    module
        The module whose ``main`` writes it (``python -m <module>``).
    chapter
        The notebook (name without ``.ipynb``) that reads it and explains it.
    description
        What one row is and what the table holds.
    """

    name: str
    module: str
    chapter: str
    description: str


#: The registry of stored results, in the order ``make reproduce`` runs their modules.
STORED_RESULTS: tuple[StoredResult, ...] = (
    StoredResult(
        "v4_table_8_1",
        "recoglib.v4.reproduce",
        "02_v4_shape",
        "Table 8.1 by the chapter's protocol (slant as camera elevation, deviation floor 0.05), "
        "one row per object and slant",
    ),
    StoredResult(
        "v4_slant_readings",
        "recoglib.v4.reproduce",
        "02_v4_shape",
        "the cells of Table 8.1 under every reading of slant, with and without the deviation floor",
    ),
    StoredResult(
        "v4_views",
        "recoglib.v4.reproduce",
        "02_v4_shape",
        "every view chapter 2 measures (training, slant, sweep and each reading's views): its table row, "
        "chain-code features and grey margins; one row per kind and view",
    ),
    StoredResult(
        "dorsal_survey",
        "recoglib.dorsal.reproduce",
        "03_dorsal_cip",
        "seeded views of the catalogue boxes measured by stereo corners and from the depth cloud on the stereo "
        "head's recorded pair (image noise, depth by semi-global matching) and, as the ablation, on the exact "
        "rendered pair; one row per view",
    ),
    StoredResult(
        "dorsal_cip",
        "recoglib.dorsal.reproduce",
        "03_dorsal_cip",
        "every catalogue box: true dimensions, kind and its SOS and AOS responses (eqs. 8.1-8.2)",
    ),
    StoredResult(
        "weight_trials",
        "recoglib.weight.reproduce",
        "04_weight",
        "the weighing chapter's grasp-lift-weigh trials, one row per trial of its five sweeps (repeat, nine, "
        "by_mass, true_pose, motion)",
    ),
    StoredResult(
        "loc_samples",
        "recoglib.loc.reproduce",
        "05_loc",
        "samples of the nine LOC objects (a look, a stereo measurement and a grasp-lift-weigh each)",
    ),
    StoredResult(
        "openended_sweep",
        "recoglib.openended.reproduce",
        "06_open_ended",
        "the 96-run parameter sweep of Kasaei et al. Table 1, one row per (VS, IW, SL, CT)",
    ),
    StoredResult(
        "openended_transfer",
        "recoglib.openended.reproduce",
        "06_open_ended",
        "chapter 6's two memories, taught on the v2 objects, asked on never-seen objects of the v2, v1 and "
        "held-out object worlds, one row per (test world, memory, CT)",
    ),
    StoredResult(
        "openended_world_ablation",
        "recoglib.openended.reproduce",
        "06_open_ended",
        "Algorithm 1 in the paper's default setting on the 100 scenes of the v2 and of the v1 objects, "
        "one row per (world, CT)",
    ),
    StoredResult(
        "openended_sensor_ablation",
        "recoglib.openended.reproduce",
        "06_open_ended",
        "Algorithm 1 in the paper's default setting under each depth sensor on the data set's first 30 scenes, "
        "one row per (sensor, CT)",
    ),
    StoredResult(
        "openended_harder",
        "recoglib.openended.reproduce",
        "06_open_ended",
        "chapter 6's two memories asked on the harder variant's never-taught objects (60 scenes, and the "
        "6-scene subset the chapter recomputes), one row per (scenes, memory, CT)",
    ),
    StoredResult(
        "openended_teacher",
        "recoglib.openended.reproduce",
        "07_simulated_teacher",
        "Algorithm 2 for the five orders of Kasaei et al. Table 2, 50 seeds and four protocols, one row per run "
        "with the Table 3 measures",
    ),
    StoredResult(
        "openended_teacher_phases",
        "recoglib.openended.reproduce",
        "07_simulated_teacher",
        "the same runs split by introduction (the events of Fig. 11), one row per run and introduced category",
    ),
    StoredResult(
        "cues_segmentation",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "segmentation quality of every database view against the simulator's masks",
    ),
    StoredResult(
        "cues_rates",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "categorisation rate of every method, setup and repetition",
    ),
    StoredResult(
        "cues_predictions",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "the Setup-50 test predictions of every method, for confusion matrices",
    ),
    StoredResult(
        "cues_encodings",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "repetition 0's word counts of every view (the first stage of the repetition)",
    ),
    StoredResult(
        "cues_vocabularies",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "repetition 0's visual vocabularies",
    ),
    StoredResult(
        "cues_segmentation_v2",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "segmentation quality of every database view against the simulator's masks (the v2 objects)",
    ),
    StoredResult(
        "cues_rates_v2",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "categorisation rate of every method, setup and repetition (the v2 objects)",
    ),
    StoredResult(
        "cues_predictions_v2",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "the Setup-50 test predictions of every method (the v2 objects)",
    ),
    StoredResult(
        "cues_encodings_v2",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "repetition 0's word counts of every view (the v2 objects)",
    ),
    StoredResult(
        "cues_vocabularies_v2",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "repetition 0's visual vocabularies (the v2 objects)",
    ),
    StoredResult(
        "cues_segmentation_v2_stereo",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "segmentation quality of every database view against the simulator's masks (v2_stereo)",
    ),
    StoredResult(
        "cues_rates_v2_stereo",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "categorisation rate of every method, setup and repetition (v2_stereo)",
    ),
    StoredResult(
        "cues_predictions_v2_stereo",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "the Setup-50 test predictions of every method (v2_stereo)",
    ),
    StoredResult(
        "cues_encodings_v2_stereo",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "repetition 0's word counts of every view (v2_stereo)",
    ),
    StoredResult(
        "cues_vocabularies_v2_stereo",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "repetition 0's visual vocabularies (v2_stereo)",
    ),
    StoredResult(
        "cues_scenes",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "every candidate of the ten natural scenes, categorised by the best integration of repetition 0",
    ),
    StoredResult(
        "cues_sensor_ablation",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "the sensor ablation: depth measured, segmentation and test views right per depth sensor",
    ),
    StoredResult(
        "cues_variation",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "the mean within- and between-category descriptor distances and their ratio, per object world, "
        "descriptor and category",
    ),
    StoredResult(
        "cues_reduced_table2",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "the reduced Table II on the v1 and v2 objects, each method's test views right on its own world's test "
        "objects and on the held-out family",
    ),
    StoredResult(
        "cues_user_meshes",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "the sensed world's categoriser on the shipped user meshes, one row per mesh (16 views each)",
    ),
    StoredResult(
        "cues_sensed_heldout",
        "recoglib.cues.reproduce",
        "08_cue_integration",
        "the sensed world's categoriser on the held-out family, one row per object (two views each)",
    ),
    StoredResult(
        "tasknet_grasps",
        "recoglib.tasknet.reproduce",
        "09_task_grasping",
        "the grasp database: every planned grasp of every model executed in PyBullet",
    ),
    StoredResult(
        "tasknet_vocabularies",
        "recoglib.tasknet.reproduce",
        "09_task_grasping",
        "the grasp order's categoriser's visual vocabularies, one row per cue and word (float32 centres)",
    ),
    StoredResult(
        "tasknet_encodings",
        "recoglib.tasknet.reproduce",
        "09_task_grasping",
        "the word counts of every view of the grasp order's categoriser's 28 objects, one row per view and cue",
    ),
    StoredResult(
        "tasknet_execution",
        "recoglib.tasknet.reproduce",
        "09_task_grasping",
        "task-aware and task-blind grasps executed on the seeded scenes",
    ),
    StoredResult(
        "capstone_vocabularies",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "the capstone categoriser's visual vocabularies, one row per cue and word (float32 centres)",
    ),
    StoredResult(
        "capstone_encodings",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "the word counts of every view of the capstone categoriser's 46 database objects, one row per view and cue",
    ),
    StoredResult(
        "capstone_validation",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "the candidates of the reject rule's validation tables, one row per validation seed, table, look and "
        "candidate, with its category and histogram (%.17g)",
    ),
    StoredResult(
        "capstone_training_looks",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "the candidates of the categoriser's training tables, one row per training seed, table, look and "
        "candidate, with its category and histogram (%.17g)",
    ),
    StoredResult(
        "capstone_silhouettes",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "V4's silhouettes of the capstone's primitive-shaped training and validation objects, one row per object, "
        "spot and look pose, with the curvedness index (%.17g)",
    ),
    StoredResult(
        "capstone_v4_ablation",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "V4 on the scene silhouettes of the capstone's held-out primitive-shaped objects, one row per condition "
        "(segmentation's mask, simulator's mask, object alone), object, spot and look pose, with the curvedness "
        "index or V4's failure code",
    ),
    StoredResult(
        "capstone_look_changes",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "how far one object's candidate moves between the two look poses on the validation tables, one row per object",
    ),
    StoredResult(
        "capstone_relabelling",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "step 2 on the validation tables' second looks, with and without finding the first look's objects again",
    ),
    StoredResult(
        "capstone_table_curve",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "the capstone categoriser's learning curve over its training tables, one row per number of "
        "training-table seeds and validation seed, with the operating point's rates",
    ),
    StoredResult(
        "capstone_threshold_spread",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "the capstone's reject rule drawn anew, one row per validation seed: the operating point its "
        "tables choose and the robot's threshold applied to them",
    ),
    StoredResult(
        "capstone_mug_ties",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "the task network's tied grasps for a mug and pouring, each executed on a mug of the tables",
    ),
    StoredResult(
        "capstone_objects",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "the capstone's seeded episodes, one row per object on the table and look",
    ),
    StoredResult(
        "capstone_requests",
        "recoglib.capstone.reproduce",
        "10_capstone",
        "the capstone's seeded episodes, one row per request",
    ),
)


def stored_result(name: str) -> StoredResult:
    """The registry entry of ``name``; ``ValueError`` listing the known names if there is none."""
    _check_name(name)
    for entry in STORED_RESULTS:
        if entry.name == name:
            return entry
    known = ", ".join(e.name for e in STORED_RESULTS)
    raise ValueError(f"no stored result is named {name!r}; recoglib.results.STORED_RESULTS knows: {known}")


def reproduce_modules() -> list[str]:
    """The modules of :data:`STORED_RESULTS`, each once, in registry order (what ``make reproduce`` runs)."""
    return list(dict.fromkeys(e.module for e in STORED_RESULTS))


def results_dir() -> Path:
    """The folder of stored results (``RECOGLIB_RESULTS`` if set, else ``data/results``)."""
    return Path(os.environ.get("RECOGLIB_RESULTS", RESULTS_DIR))


def _check_name(name: str) -> str:
    if not isinstance(name, str) or not name or not all(c.isalnum() or c in "_-" for c in name):
        raise ValueError(f"a result name must be letters, digits, '_' or '-', got {name!r}")
    return safe_name(name, what="result name")  # the one rule for names that become file names


def result_paths(name: str) -> tuple[Path, Path]:
    """``(<results>/<name>.csv, <results>/<name>.manifest.json)`` of the registered result ``name``."""
    stored_result(name)
    folder = results_dir()
    return folder / f"{name}.csv", folder / f"{name}.manifest.json"


# --- running -------------------------------------------------------------------------------

#: The workers and backend of the running :func:`parallel_session`, which :func:`write_results` records.
_SESSION: contextvars.ContextVar[dict | None] = contextvars.ContextVar("recoglib_results_session", default=None)


def _n_jobs(n_jobs: Any, name: str = "n_jobs") -> int:
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, (int, np.integer)) or n_jobs == 0 or n_jobs < -1:
        raise ValueError(f"{name} must be a positive int or -1 (all cores), got {n_jobs!r}")
    return int(n_jobs)


def run_parallel(
    func: Callable[[Any], Any], tasks: Iterable[Any], n_jobs: int = -1, desc: str | None = None
) -> list[Any]:
    """``[func(t) for t in tasks]``, computed by joblib on ``n_jobs`` workers (-1: all cores), in order.

    The backend is whatever ``joblib.parallel_config`` says (processes by default; ``"dask"``,
    as :func:`parallel_session` sets it for ``--scheduler``, sends the tasks to a Dask cluster).
    A progress bar with ``desc`` counts finished tasks when bars are on (:mod:`recoglib.progress`).
    ``func`` must be picklable (a module-level function) and each task should carry its own
    seed, so the results do not depend on which worker ran what.
    """
    items = list(tasks)
    n_jobs = _n_jobs(n_jobs)
    if not callable(func):
        raise ValueError(f"func must be callable, got {func!r}")
    if not items:
        return []
    runner = Parallel(n_jobs=n_jobs, return_as="generator")
    results = runner(delayed(func)(t) for t in items)
    return list(progress(results, desc=desc, total=len(items), unit="task"))


@contextlib.contextmanager
def parallel_session(jobs: int = -1, scheduler: str | None = None) -> Iterator[dict]:
    """Where :func:`run_parallel` runs inside the ``with`` block, and what :func:`write_results` records.

    Without ``scheduler``: joblib's processes on this machine, ``jobs`` of them (-1: all cores).
    With ``scheduler`` (a Dask scheduler's address, ``tcp://host:port``): a
    ``distributed.Client`` connected to it and ``joblib.parallel_config(backend="dask")``, so
    every task goes to the cluster's workers (which must import the same recoglib). Yields
    ``{"workers": n, "backend": text}``.
    """
    jobs = _n_jobs(jobs, "jobs")
    with contextlib.ExitStack() as stack:
        if scheduler is None:
            workers = joblib.cpu_count() if jobs == -1 else jobs
            backend = "joblib loky (processes)" if workers > 1 else "joblib sequential"
        else:
            if not isinstance(scheduler, str) or not scheduler.strip():
                raise ValueError(f"scheduler must be a Dask scheduler address (tcp://host:port), got {scheduler!r}")
            import distributed

            client = stack.enter_context(distributed.Client(scheduler))
            stack.enter_context(joblib.parallel_config(backend="dask"))
            cluster = sum(client.nthreads().values())
            workers = cluster if jobs == -1 else min(jobs, cluster)
            backend = f"dask distributed ({scheduler})"
        session = {"workers": int(workers), "backend": backend}
        token = _SESSION.set(session)
        try:
            yield session
        finally:
            _SESSION.reset(token)


def _jobs_option(text: str) -> int:
    try:
        return _n_jobs(int(text), "--jobs")
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"--jobs must be a positive integer or -1 (all cores), got {text!r}") from err


def reproduce_parser(doc: str) -> argparse.ArgumentParser:
    """The command line every ``recoglib/<pkg>/reproduce.py`` starts from: ``--jobs`` and ``--scheduler``.

    ``doc`` is the module's docstring (its first line describes the command). A module adds its
    own options to the parser it gets and passes it to :func:`reproduce`.
    """
    ap = argparse.ArgumentParser(
        description=doc.strip().splitlines()[0], formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    ap.add_argument("--jobs", type=_jobs_option, default=-1, help="joblib workers on this machine (-1: all cores)")
    ap.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="a Dask scheduler (tcp://host:port): run the tasks on its cluster (joblib's dask backend)",
    )
    return ap


def reproduce(
    parser: argparse.ArgumentParser, argv: Sequence[str] | None, run: Callable[[argparse.Namespace], Iterable[Path]]
) -> list[Path]:
    """Parse ``argv`` with ``parser`` (from :func:`reproduce_parser`), call ``run(args)`` inside the
    :func:`parallel_session` of ``--jobs`` and ``--scheduler``, print and return the paths it wrote.

    Every reproduce module's ``main(argv=None)`` is ``reproduce(parser(), argv, run)``.
    """
    args = parser.parse_args(argv)
    with parallel_session(args.jobs, args.scheduler):
        paths = [Path(p) for p in run(args)]
    for path in paths:
        print(f"wrote {path}")
    return paths


# --- what a manifest records -------------------------------------------------------------------


def _requirement_names(path: Path) -> list[str]:
    """The distributions of the first block of ``requirements.txt`` (what recoglib and its book use)."""
    names = []
    for line in path.read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            if names:
                break
            continue
        names.append(re.split(r"[\s=<>!~;\[]", line, maxsplit=1)[0])
    return names


def package_versions(packages: Sequence[str] | None = None) -> dict[str, str]:
    """Installed versions (:mod:`importlib.metadata`) of ``packages``, of recoglib and of Python.

    ``packages`` are distribution names as pip knows them; by default the first block of the
    repository's ``requirements.txt`` (the distributions recoglib and its book use, e.g.
    ``opencv-python-headless``), read when called. A missing one is ``"not installed"``.
    """
    if packages is None:
        requirements = REPO_DIR / "requirements.txt"
        packages = _requirement_names(requirements) if requirements.is_file() else []
    out = {"python": platform.python_version()}
    out["recoglib"] = metadata.version("recoglib")
    for name in packages:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def code_commit(repo: Path = REPO_DIR) -> str:
    """The commit of the code that runs: ``git rev-parse HEAD``, ``"<sha>-dirty"`` when tracked files
    outside ``data/results`` have uncommitted changes, ``"uncommitted"`` in a repository without a
    commit, ``"unknown"`` without git or outside a repository."""

    def git(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True, timeout=30)

    try:
        if git("rev-parse", "--is-inside-work-tree").returncode != 0:
            return "unknown"
        head = git("rev-parse", "--verify", "HEAD")
        if head.returncode != 0:
            return "uncommitted"
        status = git("status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)data/results")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    sha = head.stdout.strip()
    return f"{sha}-dirty" if status.stdout.strip() else sha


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


def _digest(data: bytes) -> str:
    return "sha256:" + hashlib.sha256(data).hexdigest()


def _write_atomically(path: Path, data: bytes) -> None:
    tmp = temporary_sibling(path)
    try:
        tmp.write_bytes(data)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def _column_kind(column: pd.Series) -> str:
    """``"number"`` for a column of a numeric or boolean dtype, or of Python objects that are all
    numbers or booleans (missing values aside); ``"text"`` for anything else (strings, categories,
    dates, a mix, and an object column with no value at all)."""
    if pd.api.types.is_numeric_dtype(column.dtype):  # bool included
        return "number"
    if column.dtype == object and pd.api.types.infer_dtype(column, skipna=True) in _NUMBER_VALUES:
        return "number"
    return "text"


def write_results(
    name: str, df: pd.DataFrame, params: Mapping[str, Any], seeds: Any, elapsed: float, kinds: Mapping | None = None
) -> Path:
    """Write ``df`` to ``<results>/<name>.csv`` and its manifest to ``<name>.manifest.json``; return the CSV path.

    ``name`` must be registered in :data:`STORED_RESULTS`. The manifest holds ``name``, ``rows``,
    ``columns``, ``column_kinds`` (each column's kind, :data:`COLUMN_KINDS`, from ``df``'s dtypes:
    ``"number"`` for a numeric or boolean column, or an object column whose values are all numbers;
    ``"text"`` otherwise, so that :func:`load_results` reads an empty text cell back as ``""``),
    ``digest`` (``sha256:`` and the hex digest of the CSV's bytes), ``params`` and
    ``seeds`` (as given, made JSON-able), ``elapsed_s`` (the run's wall time in seconds),
    ``commit`` (:func:`code_commit`), ``workers`` and ``backend`` (of the running
    :func:`parallel_session`, :data:`NOT_RECORDED` outside one), ``versions``
    (:func:`package_versions`) and ``written`` (UTC time). Each file is written under a
    temporary name unique to this process and call (:func:`recoglib.paths.temporary_sibling`)
    and renamed, so concurrent writers never share a half-written file.

    ``kinds`` (column -> kind of :data:`COLUMN_KINDS`) overrides the kind inferred from the dtype,
    for a column that is written as formatted text but is a number (floats written with
    ``%.17g``, so that they read back bit for bit).
    """
    csv, manifest = result_paths(name)
    if not isinstance(df, pd.DataFrame) or df.empty:
        raise ValueError("df must be a non-empty DataFrame")
    columns = [str(c) for c in df.columns]
    if len(set(columns)) != len(columns):
        twice = sorted({c for c in columns if columns.count(c) > 1})
        raise ValueError(f"df must name each column once, got {twice} more than once")
    if not isinstance(params, Mapping):
        raise ValueError(f"params must be a mapping of parameter names to values, got {type(params).__name__}")
    e = float(elapsed)
    if not (math.isfinite(e) and e >= 0):
        raise ValueError(f"elapsed must be a non-negative number of seconds, got {e}")
    column_kinds = {c: _column_kind(df.iloc[:, i]) for i, c in enumerate(columns)}
    for c, k in dict(kinds or {}).items():
        if c not in column_kinds:
            raise ValueError(f"kinds names {c!r}, which is not a column of df: {columns}")
        if k not in COLUMN_KINDS:
            raise ValueError(f"kinds[{c!r}] must be one of {list(COLUMN_KINDS)}, got {k!r}")
        column_kinds[c] = k
    data = df.to_csv(index=False).encode("utf-8")
    session = _SESSION.get() or {"workers": NOT_RECORDED, "backend": NOT_RECORDED}
    meta = {
        "name": name,
        "rows": int(len(df)),
        "columns": columns,
        "column_kinds": column_kinds,
        "digest": _digest(data),
        "params": _jsonable(params),
        "seeds": _jsonable(seeds),
        "elapsed_s": round(e, 3),
        "commit": code_commit(),
        "workers": session["workers"],
        "backend": session["backend"],
        "versions": package_versions(),
        "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    csv.parent.mkdir(parents=True, exist_ok=True)
    _write_atomically(csv, data)
    _write_atomically(manifest, (json.dumps(meta, indent=2) + "\n").encode("utf-8"))
    return csv


# --- reading ----------------------------------------------------------------------------------


def _missing(name: str, path: Path) -> FileNotFoundError:
    module = stored_result(name).module
    return FileNotFoundError(
        f"stored results {name!r} not found at {path}: run `make reproduce` (or `python -m {module}`) to compute them"
    )


def load_manifest(name: str) -> dict:
    """The manifest of the stored results ``name`` (see :func:`write_results`)."""
    path = result_paths(name)[1]
    if not path.is_file():
        raise _missing(name, path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(f"the manifest {path} is not valid JSON ({err}): re-run `make reproduce`") from err


def _read_csv(path: Path, data: bytes, kinds: Mapping[str, str] | None = None) -> pd.DataFrame:
    """The CSV ``data`` (read from ``path``): the columns ``kinds`` names ``"text"`` as text with an
    empty cell as ``""``, every other column by pandas' number parser with only an empty cell
    missing (NaN). Without ``kinds`` every column goes to the number parser, so a column of text
    comes back as text with NaN for its empty cells (what :func:`_csv_kinds` classifies)."""
    text = [c for c, k in (kinds or {}).items() if k == "text"]
    try:
        df = pd.read_csv(io.BytesIO(data), keep_default_na=False, na_values=[""], nrows=0)
        numbers = [str(c) for c in df.columns if str(c) not in text]
        return pd.read_csv(
            io.BytesIO(data),
            dtype=dict.fromkeys(text, str),
            keep_default_na=False,
            na_values=dict.fromkeys(numbers, [""]),
        )
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise ValueError(f"the stored results {path} cannot be read as CSV ({err})") from err


def _csv_kinds(df: pd.DataFrame) -> tuple[dict[str, str], list[str]]:
    """Each column's kind as a stored CSV shows it (``df``, read by :func:`_read_csv` without
    kinds), and the columns empty in every row.

    A column is ``"text"`` if any non-empty cell is not a number (pandas' parser reads it as
    text), ``"number"`` otherwise; a column empty in every row shows no kind and is called
    ``"number"`` (a missing number in every row), which is why those columns are returned too.
    """
    kinds = {str(c): _column_kind(df[c]) for c in df.columns}
    return kinds, [str(c) for c in df.columns if df[c].isna().all()]


def _kinds_problem(meta: Mapping) -> str | None:
    """What is wrong with the manifest's ``column_kinds`` (None if it is right or absent)."""
    if "column_kinds" not in meta:
        return None
    kinds = meta["column_kinds"]
    if not isinstance(kinds, Mapping) or list(kinds) != list(meta.get("columns", [])):
        return "its manifest's column_kinds do not name its columns, in order"
    wrong = {c: k for c, k in kinds.items() if k not in COLUMN_KINDS}
    if wrong:
        return f"its manifest's column_kinds must be one of {list(COLUMN_KINDS)}, got {wrong}"
    return None


def _mismatch(path: Path, df: pd.DataFrame, data: bytes, meta: Mapping) -> str | None:
    """What in ``df`` (read from ``data``) disagrees with the manifest ``meta``, or None."""
    if "digest" not in meta:
        return "its manifest has no content digest (run `python -m recoglib.results --upgrade-manifests`)"
    problem = _kinds_problem(meta)
    if problem:
        return problem
    columns = [str(c) for c in df.columns]
    if columns != list(meta.get("columns", [])):
        missing = [c for c in meta.get("columns", []) if c not in columns]
        extra = [c for c in columns if c not in meta.get("columns", [])]
        return f"its columns differ from the manifest's (missing {missing}, not in the manifest {extra})"
    if len(df) != meta.get("rows"):
        return f"it has {len(df)} rows, its manifest says {meta.get('rows')}"
    if _digest(data) != meta["digest"]:
        return (
            f"its content digest {_digest(data)} is not the manifest's {meta['digest']} "
            "(a cell was changed or the file was cut short)"
        )
    return None


def load_results(name: str) -> pd.DataFrame:
    """The stored table ``<results>/<name>.csv``, checked against its manifest.

    Each column is read as the kind its manifest's ``column_kinds`` records (:data:`COLUMN_KINDS`):
    a text column as text, an empty cell as ``""`` (the CSV stores a missing text and an empty
    one alike), a number column as numbers, an empty cell as NaN. A manifest written before it
    recorded kinds still loads: each column's kind is then inferred from the CSV as
    ``python -m recoglib.results --upgrade-manifests`` would record it (text if any non-empty
    cell is not a number), which cannot tell a text column empty in every row from a number
    column (such a column reads as NaN until the upgrade names it text).

    ``name`` must be registered in :data:`STORED_RESULTS` (``ValueError`` listing the known names
    otherwise). ``FileNotFoundError`` telling to run ``make reproduce`` if the CSV or its manifest
    is absent; ``ValueError`` naming the file and the mismatch if the CSV's columns, number of
    rows or sha256 digest are not those of its manifest (a file edited, cut short or damaged), or
    its ``column_kinds`` do not name its columns.
    """
    path, manifest = result_paths(name)
    if not path.is_file():
        raise _missing(name, path)
    meta = load_manifest(name)
    data = path.read_bytes()
    kinds = meta.get("column_kinds") if _kinds_problem(meta) is None else None
    df = _read_csv(path, data, kinds if kinds is not None else _csv_kinds(_read_csv(path, data))[0])
    problem = _mismatch(path, df, data, meta)
    if problem:
        raise ValueError(f"the stored results {path} do not match {manifest.name}: {problem}; re-run `make reproduce`")
    return df


def load_results_for(names: Sequence[str], params: Mapping, command: str, required: bool) -> dict | None:
    """The stored tables ``names`` (:func:`load_results`) when every one is there and its manifest
    records ``params`` (plain JSON data, compared as stored); otherwise None, or with ``required``
    ``FileNotFoundError`` (telling to run ``command``) for a missing table and ``ValueError`` for one
    stored for other parameters. For results a module can rebuild live: its caller computes them
    when this returns None."""
    for name in names:
        csv, manifest = result_paths(name)
        if not (csv.is_file() and manifest.is_file()):
            if required:
                raise FileNotFoundError(f"stored results {name!r} not found at {csv}: run `{command}`")
            return None
        if load_manifest(name).get("params") != params:
            if required:
                raise ValueError(f"the stored {name} were computed for other parameters than {params}")
            return None
    return {name: load_results(name) for name in names}


def _upgrade_note(what: str) -> str:
    today = time.strftime("%Y-%m-%d", time.gmtime())
    return f"{what} on {today} by `python -m recoglib.results --upgrade-manifests`, without re-running"


def _digest_upgrade(meta: Mapping, data: bytes) -> tuple[dict, str]:
    """What a manifest without a digest gains: the digest, the fields the run did not record, the note."""
    missing = {k: NOT_RECORDED for k in ("commit", "workers", "backend") if k not in meta}
    note = _upgrade_note("digest of the stored CSV added (its rows and columns checked)")
    if missing:
        note += "; the run did not record " + ", ".join(missing)
    if meta.get("versions", {}).get("opencv-python") == "not installed":
        note += "; its versions come from a fixed list that did not name opencv-python-headless"
    return {"digest": _digest(data), **missing}, note


def _kinds_upgrade(manifest: Path, df: pd.DataFrame, text: Sequence[str]) -> tuple[dict, str]:
    """The column kinds of a manifest without them, from the stored table ``df`` (read without
    kinds), the columns of ``text`` recorded as text; and the note. Warns of a column empty in
    every row that ``text`` does not name (the CSV cannot show its kind)."""
    kinds, empty = _csv_kinds(df)
    kinds.update(dict.fromkeys(text, "text"))
    note = _upgrade_note("column kinds inferred from the stored CSV (text if a non-empty cell is not a number)")
    if text:
        note += f"; {list(text)} recorded as text as the upgrade was told (the CSV cannot show it)"
    guessed = [c for c in empty if c not in text]
    if guessed:
        note += f"; {guessed} empty in every row, recorded as number"
        warnings.warn(
            f"{manifest}: the columns {guessed} are empty in every row, so the CSV does not show their kind: "
            "recorded as number; if the code writes text there, upgrade with --text NAME:COLUMN",
            stacklevel=3,
        )
    return {"column_kinds": kinds}, note


def _text_columns(text: Mapping[str, Iterable[str]] | None) -> dict[str, list[str]]:
    if text is None:
        return {}
    if not isinstance(text, Mapping):
        raise ValueError(f"text must map result names to column names, got {type(text).__name__}")
    out = {}
    for name, columns in text.items():
        stored_result(name)
        columns = [columns] if isinstance(columns, str) else list(columns)
        if not all(isinstance(c, str) and c for c in columns):
            raise ValueError(f"text[{name!r}] must be column names, got {columns!r}")
        out[name] = columns
    return out


def upgrade_manifests(
    names: Iterable[str] | None = None, text: Mapping[str, Iterable[str]] | None = None
) -> list[Path]:
    """Add what a manifest written before it existed lacks (the content digest, the column
    kinds), from the stored CSVs as they are.

    For each registered result (or each of ``names``) whose CSV and manifest exist:

    - a manifest without ``digest``: checks that the CSV's rows and columns are the manifest's
      (``ValueError`` naming the file otherwise: a CSV that no longer matches is not blessed),
      records ``digest``, sets ``commit``, ``workers`` and ``backend`` to :data:`NOT_RECORDED`
      where missing;
    - a manifest without ``column_kinds`` (see :func:`write_results`): checks the CSV as above
      (and against its digest if the manifest has one), records each column's kind as the CSV
      shows it: ``"text"`` if any non-empty cell is not a number, ``"number"`` otherwise. A
      column empty in every row shows no kind: it is recorded as ``"number"`` (with a
      ``UserWarning`` naming it) unless ``text`` names it. ``text`` maps a result's name to the
      columns to record as ``"text"`` whatever the CSV shows (what the code that wrote them puts
      there); ``ValueError`` if it names a column the manifest does not list, or one a manifest
      that already records its kinds records as a number.

    Each upgrade is noted under ``upgraded`` (after any earlier note). Never touches a CSV.
    Returns the manifests it rewrote; a manifest that has both is left as it is.
    """
    text = _text_columns(text)
    done = []
    for name in names if names is not None else [e.name for e in STORED_RESULTS]:
        csv, manifest = result_paths(name)
        if not (csv.is_file() and manifest.is_file()):
            continue
        meta = load_manifest(name)
        named = text.get(name, [])
        unknown = [c for c in named if c not in meta.get("columns", [])]
        if unknown:
            raise ValueError(f"cannot upgrade {manifest}: it has no columns {unknown} to record as text")
        if "column_kinds" in meta:
            numbers = [c for c in named if meta["column_kinds"].get(c) != "text"]
            if numbers:
                module = stored_result(name).module
                raise ValueError(
                    f"{manifest} already records {numbers} as number columns: run `python -m {module}` "
                    "to store them anew"
                )
        if "digest" in meta and "column_kinds" in meta:
            continue
        data = csv.read_bytes()
        df = _read_csv(csv, data)
        problem = _mismatch(csv, df, data, {"digest": _digest(data), **meta})
        if problem or "rows" not in meta:
            raise ValueError(f"cannot upgrade {manifest}: {problem or 'it records no rows'}")
        add, notes = {}, [meta["upgraded"]] if "upgraded" in meta else []
        if "digest" not in meta:
            more, note = _digest_upgrade(meta, data)
            add.update(more)
            notes.append(note)
        if "column_kinds" not in meta:
            more, note = _kinds_upgrade(manifest, df, named)
            add.update(more)
            notes.append(note)
        head = {k: meta[k] for k in ("name", "rows", "columns") if k in meta}
        first = {k: add.pop(k, meta.get(k)) for k in ("column_kinds", "digest")}
        rest = {k: v for k, v in meta.items() if k not in (*head, *first, "upgraded")}
        new = {**head, **first, **rest, **add, "upgraded": "; ".join(notes)}
        _write_atomically(manifest, (json.dumps(new, indent=2) + "\n").encode("utf-8"))
        done.append(manifest)
    return done


def _as_text(column: pd.Series) -> pd.Series:
    """``column`` as text, a missing value as ``""`` (as a CSV stores it)."""
    return column.astype(object).where(column.notna(), "").astype(str)


def assert_matches_stored(
    live_df: pd.DataFrame, stored_df: pd.DataFrame, keys: Sequence[str], rtol: float = 1e-9
) -> None:
    """Assert that every live row equals the stored row with the same ``keys``.

    Numbers must agree to ``rtol`` (relative; ``1e-12`` absolute near zero), NaN matching NaN;
    everything else as text, exactly, a missing value (None or NaN) matching ``""`` (a CSV stores
    both alike, and :func:`load_results` reads them as ``""``). Raises ``AssertionError`` listing
    the first rows and columns that differ, or live keys that the stored table lacks;
    ``ValueError`` for missing columns.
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
            same = (_as_text(a) == _as_text(b)).to_numpy()
        for i in np.flatnonzero(~same)[:3]:
            row = {k: plain(merged[k].iloc[i]) for k in keys}
            problems.append(f"{plain(row)} {c}: live {plain(a.iloc[i])!r} != stored {plain(b.iloc[i])!r}")
    if problems:
        raise AssertionError(
            "live rows differ from the stored results (re-run `make reproduce`?):\n" + "\n".join(problems[:10])
        )


def reproduce_times() -> list[dict]:
    """What each module of ``make reproduce`` took when its stored results were written, from
    their manifests: one dict per module (registry order) with ``module``, ``results`` (how many
    tables it wrote), ``seconds`` (the sum of the distinct ``elapsed_s`` its manifests record: the
    tables a stage writes together record the stage's time, so times within 1 s of one another
    count once), ``workers`` (the most recorded) and
    ``written`` (the earliest and latest dates). The times were measured on whatever machine and
    day each table was last written; their sum is what a full ``make reproduce`` would take there."""
    out = []
    for module in reproduce_modules():
        manifests = [load_manifest(e.name) for e in STORED_RESULTS if e.module == module]
        elapsed: list[float] = []
        for t in sorted(float(m.get("elapsed_s", 0.0)) for m in manifests):
            if not elapsed or t - elapsed[-1] > 1.0:  # within 1 s of another table: the same stage's
                elapsed.append(t)
        dates = sorted(str(m.get("written", ""))[:10] for m in manifests)
        out.append(
            {
                "module": module,
                "results": len(manifests),
                "seconds": round(sum(elapsed), 1),
                "workers": max(int(m.get("workers", 1)) for m in manifests),
                "written": f"{dates[0]} to {dates[-1]}" if dates[0] != dates[-1] else dates[0],
            }
        )
    return out


def _main(argv: Sequence[str] | None = None) -> int:
    """``python -m recoglib.results --modules | --list | --times | --upgrade-manifests [--text NAME:COLUMN ...]``."""
    ap = argparse.ArgumentParser(prog="python -m recoglib.results", description="The registry of stored results.")
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--modules", action="store_true", help="the reproduce modules, in order (for make reproduce)")
    what.add_argument("--list", action="store_true", help="every stored result: name, module, chapter, description")
    what.add_argument(
        "--times",
        action="store_true",
        help="what each reproduce module took when its stored results were written (from the manifests)",
    )
    what.add_argument(
        "--upgrade-manifests",
        action="store_true",
        help="add the digest and the column kinds to manifests that lack them, from the CSVs as stored",
    )
    ap.add_argument(
        "--text",
        metavar="NAME:COLUMN",
        action="append",
        default=[],
        help="with --upgrade-manifests: record the column COLUMN of the result NAME as text (for a column the "
        "CSV leaves empty in every row, whose kind it cannot show)",
    )
    args = ap.parse_args(argv)
    text: dict[str, list[str]] = {}
    for item in args.text:
        name, sep, column = item.partition(":")
        if not (args.upgrade_manifests and sep and name and column):
            ap.error(f"--text takes NAME:COLUMN and goes with --upgrade-manifests, got {item!r}")
        text.setdefault(name, []).append(column)
    if args.modules:
        print(" ".join(reproduce_modules()))
    elif args.list:
        for e in STORED_RESULTS:
            print(f"{e.name}\t{e.module}\t{e.chapter}\t{e.description}")
    elif args.times:
        rows = reproduce_times()
        for r in rows:
            print(
                f"{r['module']}\t{r['results']} results\t{r['seconds']:.0f} s\t{r['workers']} workers\t{r['written']}"
            )
        print(f"all\t{sum(r['results'] for r in rows)} results\t{sum(r['seconds'] for r in rows):.0f} s")
    else:
        for path in upgrade_manifests(text=text):
            print(f"upgraded {path}")
    return 0


if __name__ == "__main__":
    sys.exit(_main())
