"""Beyond the paper: carry out the grasp the network chooses for a task, and check the task.

For a scene object of known category, the candidate grasps are the database's stable grasps of
that category (:func:`transfer_candidates`): each one's target (the box it was planned on, in
the normalised object frame), approached face, approach tilt and preshape, transferred to the
object by scaling with the object's largest dimension as estimated from its cloud (the diameter
of the minimum bounding sphere). The task-aware choice takes the candidate with the highest
``P(pos, dir | obcl, task)`` at its discretised grasp position and approach, the network's
answer alone (of the candidates that tie in that state, the first); the variant with the *label
tie-break* takes, of those that tie, one whose own database grasp passed the task, which mixes
the database's task labels into the choice; the variant with the *opening rule*
(:mod:`recoglib.tasknet.opening`) takes, for hand-over, pouring and dishwashing, the first in the network's
order whose hand, planned at the grasp pose, keeps off the container's opening; the task-blind
baseline the candidate whose (pos, dir) states are the most frequent among the category's
stable grasps, whatever their task labels: where a robot that learnt only which grasps hold
would grasp (one choice per object, whatever the task). The chosen grasp is executed on the
object by :func:`recoglib.tasknet.grasps.execute_grasp` (the object alone, at the rig's grasping
spot, turned as the approach needs) and judged by :func:`task_success`.

:func:`scene_trials` does this for every task and every object of a seeded scene
(:func:`recoglib.tasknet.scenes.task_scene`) that affords the task, the three choices
(:data:`CHOICES`);
:func:`execution_trials` over several scenes (``recoglib.results.run_parallel``), which
``python -m recoglib.tasknet.reproduce`` stores as ``data/results/tasknet_execution.csv``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pandas as pd

from recoglib.failures import MeasurementError
from recoglib.results import load_manifest, load_results, run_parallel
from recoglib.tasknet.categorise import scene_confidences
from recoglib.tasknet.discretise import Discretiser
from recoglib.tasknet.grasps import (
    FEATURE_COLUMNS,
    GraspCandidate,
    GraspParams,
    execute_grasp,
    grasp_candidates,
)
from recoglib.tasknet.labels import AFFORDS, TASKS, task_rules
from recoglib.tasknet.models import TASKNET_CATEGORIES, GraspModel, grasp_model
from recoglib.tasknet.network import TaskNetwork
from recoglib.tasknet.opening import OPENING_TASKS, OpeningRule, covers_opening_planned
from recoglib.tasknet.scenes import TaskSceneParams, task_scene
from recoglib.tasknet.transfer import grasp_order, grasp_order_vector

__all__ = [
    "CHOICES",
    "EXECUTION_NAME",
    "ExecutionSummary",
    "TIE_BREAKS",
    "TRIAL_KEYS",
    "choose_grasp",
    "ranked_grasps",
    "tied_best",
    "execute_choice",
    "execution_summary",
    "execution_trials",
    "load_trials",
    "scene_trials",
    "task_success",
    "transfer_candidates",
]

EXECUTION_NAME = "tasknet_execution"
"""Name of the stored execution trials under ``data/results/``."""

TRIAL_KEYS = ["scene", "task", "object", "choice"]
"""The columns that identify a row of the execution trials (:func:`scene_trials`)."""

CHOICES = {
    "task-aware": (True, "first", False),
    "task-aware, label tie-break": (True, "labels", False),
    "task-aware, opening rule": (True, "first", True),
    "task-blind": (False, "first", False),
}
"""The grasp choices of the execution trials: ``choice`` -> (whether :func:`choose_grasp` is given
the task, its ``tie_break``, whether it is given the opening rule,
:class:`recoglib.tasknet.opening.OpeningRule`, with the object's estimated largest dimension)."""

TIE_BREAKS = ("first", "labels")
"""How :func:`choose_grasp` breaks a tie between candidates of one (pos, dir) state."""


@lru_cache(maxsize=128)
def _candidates_of(category: str, shape: int, factor: float) -> dict:
    m = grasp_model(category, shape, factor)
    return m, {c.label: c for c in grasp_candidates(m)}


def transfer_candidates(grasps: pd.DataFrame, category: str) -> pd.DataFrame:
    """The stable database grasps of ``category`` with their targets in the normalised object
    frame (``t_cx, t_cy, t_cz``: centre, ``t_ex, t_ey, t_ez``: extents, divided by the model's
    largest dimension), the hand's spread ``t_spread`` (rad) and the approach tilt
    ``t_elevation`` (deg)."""
    if category not in TASKNET_CATEGORIES:
        raise ValueError(f"unknown category {category!r}; expected one of {list(TASKNET_CATEGORIES)}")
    g = grasps[(grasps["category"] == category) & grasps["lifted"].astype(bool)].copy()
    targets = []
    for _, r in g.iterrows():
        m, cands = _candidates_of(category, int(r["shape"]), float(r["factor"]))
        c = cands[r["grasp"]]
        D = max(m.extents)
        targets.append([*(np.asarray(c.centre) / D), *(np.asarray(c.extents) / D), c.spread, c.elevation_deg])
    t = np.asarray(targets).reshape(-1, 8)
    for k, name in enumerate(("t_cx", "t_cy", "t_cz", "t_ex", "t_ey", "t_ez", "t_spread", "t_elevation")):
        g[name] = t[:, k]
    return g.reset_index(drop=True)


def _states(disc: Discretiser, candidates: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """The discretised ``(pos, dir)`` states of every candidate."""
    s_pos = disc.states_of("pos", candidates[list(FEATURE_COLUMNS["pos"])].to_numpy())
    s_dir = disc.states_of("dir", candidates[list(FEATURE_COLUMNS["dir"])].to_numpy())
    return s_pos, s_dir


def _state_scores(net: TaskNetwork, disc: Discretiser, candidates: pd.DataFrame, category: str, task: str):
    """``P(pos, dir | obcl, task)`` of every candidate at its discretised (pos, dir) state."""
    s_pos, s_dir = _states(disc, candidates)
    return net.query(["pos", "dir"], {"obcl": category, "task": task})[s_pos, s_dir]


def tied_best(net: TaskNetwork, disc: Discretiser, candidates: pd.DataFrame, category: str, task: str) -> np.ndarray:
    """Rows of ``candidates`` (in order) that share the highest ``P(pos, dir | obcl, task)``: the
    grasps the network cannot tell apart for ``task``, of which :func:`choose_grasp` takes the
    first (or, with the label tie-break, one whose database grasp passed the task)."""
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {list(TASKS)}")
    if candidates.empty:
        raise ValueError(f"no candidate grasps for category {category!r}")
    score = _state_scores(net, disc, candidates, category, task)
    return np.flatnonzero(score == score.max())


def choose_grasp(
    net: TaskNetwork,
    disc: Discretiser,
    candidates: pd.DataFrame,
    category: str,
    task: str | None,
    tie_break: str = "first",
    opening: OpeningRule | None = None,
    diameter: float | None = None,
) -> int:
    """Index (row of ``candidates``) of the grasp with the highest ``P(pos, dir | obcl, task)``;
    with ``task=None`` the task-blind choice of the module docstring.

    Many candidates share a (pos, dir) state and so tie. With ``tie_break="first"`` (the network's
    answer alone) a tie goes to the first row. With ``"labels"`` (a variant) the task-aware choice
    breaks a tie for a candidate whose own database grasp passed the task's rule
    (:func:`recoglib.tasknet.task_rules`), so that it never takes a grasp the database itself saw
    fail the task while one in the same state passed; this uses the database's task labels
    beside the network. The task-blind choice, which knows no task, and any tie left go to the
    first row.

    With an ``opening`` rule (:class:`recoglib.tasknet.opening.OpeningRule`; ``diameter``, the
    object's estimated largest dimension in m, is then needed) and a task of
    :data:`recoglib.tasknet.opening.OPENING_TASKS`, a candidate whose planned hand lies over the
    container's opening (:func:`recoglib.tasknet.opening.covers_opening_planned`) is ranked after
    every candidate that keeps it free, whatever their ``P``; among those kept, the order above.
    The first of :func:`ranked_grasps`.
    """
    return next(ranked_grasps(net, disc, candidates, category, task, tie_break, opening, diameter))


def ranked_grasps(
    net: TaskNetwork,
    disc: Discretiser,
    candidates: pd.DataFrame,
    category: str,
    task: str | None,
    tie_break: str = "first",
    opening: OpeningRule | None = None,
    diameter: float | None = None,
):
    """Every row of ``candidates`` (indices), best first, in :func:`choose_grasp`'s order: a
    generator, so that the opening rule plans a candidate's hand only when it is reached (the
    robot that finds its best grasp out of the arm's reach takes the next)."""
    if task is not None and task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {list(TASKS)}")
    if tie_break not in TIE_BREAKS:
        raise ValueError(f"tie_break must be one of {list(TIE_BREAKS)}, got {tie_break!r}")
    if candidates.empty:
        raise ValueError(f"no candidate grasps for category {category!r}")
    if task is None:
        s_pos, s_dir = _states(disc, candidates)
        pair = s_pos * len(disc.centres["dir"]) + s_dir
        counts = np.bincount(pair)[pair]
        # the most frequent state first (np.argmax's first on a tie)
        yield from (int(i) for i in np.lexsort((np.arange(len(candidates)), -counts)))
        return
    if opening is not None and not isinstance(opening, OpeningRule):
        raise ValueError(f"opening must be an OpeningRule or None, got {type(opening).__name__}")
    if opening is not None and diameter is None:
        raise ValueError("diameter (m) is needed with an opening rule")
    score = _state_scores(net, disc, candidates, category, task)
    if tie_break == "first":
        order = np.lexsort((np.arange(len(candidates)), -score))
    else:
        passed = np.array([task_rules(row)[task] for _, row in candidates.iterrows()], dtype=bool)
        # highest P first, then a grasp that passed the task in the database, then the first row
        order = np.lexsort((np.arange(len(candidates)), ~passed, -score))
    if opening is None or task not in OPENING_TASKS:
        yield from (int(i) for i in order)
        return
    # those whose planned hand keeps the opening free, in that order (planned lazily), then the rest
    covered = []
    for i in order:
        if covers_opening_planned(candidates.iloc[int(i)], diameter, opening):
            covered.append(int(i))
        else:
            yield int(i)
    yield from covered


def execute_choice(
    model: GraspModel, candidate: pd.Series, diameter: float, params: GraspParams | None = None, code: bool = False
) -> dict:
    """Execute the database grasp ``candidate`` (a row of :func:`transfer_candidates`) on
    ``model``, its target scaled by ``diameter`` (m, the estimated largest dimension). With
    ``code`` the outcome also holds the rig's failure code (``code``, "" when it held:
    :func:`recoglib.tasknet.grasps.execute_grasp`)."""
    params = params or GraspParams()
    if not (np.isfinite(diameter) and diameter > 0):
        raise ValueError(f"diameter must be positive, got {float(diameter)}")
    c = GraspCandidate(
        box=-1,
        face=candidate["face"],
        centre=tuple(float(candidate[k]) * diameter for k in ("t_cx", "t_cy", "t_cz")),
        extents=tuple(float(candidate[k]) * diameter for k in ("t_ex", "t_ey", "t_ez")),
        spread=float(candidate["t_spread"]),
        elevation_deg=float(candidate["t_elevation"]),
    )
    return execute_grasp(model, c, params, code=code)


def task_success(task: str, outcome) -> bool:
    """Whether an executed grasp's ``outcome`` (a row of :func:`execute_grasp`) serves ``task``.

    The checks are the task rules of :mod:`recoglib.tasknet.labels` (:func:`task_rules`) applied
    to the grasp as executed on the new object; every task needs the object lifted and held
    (stable, as the rig judges a lift) and of a category that affords the task, and then

    - ``hand-over``: at least half of the object's volume left free by the hand (``fvol >= 0.5``),
      a container's opening not covered and a tool's handle not held (left to the receiver);
    - ``pouring``: a mug or bottle, its opening not covered (no vertical ray into it meets the
      robot), the object upright in the hand (tilt at most 20 deg) and the hand not from above
      (a hand that came from above holds the rim with its palm over the opening, even where the
      palm is higher than the ray test reaches);
    - ``dishwashing``: a mug or bottle, the opening not covered and the contacts' centre in the
      object's lower half (``coc_z <= 0``), so the inside and the rim are free;
    - ``playing``: a ball or a car, held;
    - ``tool-use``: a screwdriver held by its handle (the contacts' centre in the handle box).
    """
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {list(TASKS)}")
    return bool(task_rules(outcome)[task])


_OUTCOME_COLUMNS = ("lifted", "reason", "covers_opening", "tilt_deg", "on_handle", "fvol", "coc_z")


def scene_trials(
    net: TaskNetwork,
    disc: Discretiser,
    grasps: pd.DataFrame,
    seed: int,
    tasks=TASKS,
    params: TaskSceneParams | None = None,
    categoriser=None,
) -> pd.DataFrame:
    """The executed trials of the scene ``seed``: for every task of ``tasks`` and every scene
    object whose category affords it (:data:`recoglib.tasknet.labels.AFFORDS`), the grasp of every
    choice of :data:`CHOICES` (module docstring) executed on the object, one row each (columns
    :data:`TRIAL_KEYS`, the category, the grasp, ``success`` by :func:`task_success` and the
    outcome's checks). A grasp chosen twice for an object is executed once (every execution
    starts from a fresh rig, so a second one would give the same row). With a ``categoriser``
    (:func:`recoglib.tasknet.categorise.task_categoriser`) each row also holds the object's
    ``rank`` in the task's grasp order by the paper's ``P(obcl, task) . C``
    (:func:`recoglib.tasknet.transfer.grasp_order`: the categoriser's best category and its
    scalar eq. 1 confidence) and ``rank_vector`` in the variant's order
    (:func:`recoglib.tasknet.transfer.grasp_order_vector`, eq. 2's supports from
    :func:`recoglib.tasknet.categorise.scene_confidences`); 1 = grasped first. Raises
    :class:`recoglib.failures.MeasurementError` where the scene cannot be segmented."""
    bad = [t for t in tasks if t not in TASKS]
    if bad:
        raise ValueError(f"unknown tasks {bad}; expected some of {list(TASKS)}")
    scene = task_scene(seed, params or TaskSceneParams())
    ranks = {}
    if categoriser is not None:
        S, answers = scene_confidences(scene, categoriser)
        best, conf = [a.best for a in answers], [a.confidence for a in answers]
        for task in tasks:
            order = grasp_order(net, best, conf, task)[0]
            order_v = grasp_order_vector(net, S, task)[0]
            ranks[task] = {
                int(i): {"rank": k + 1, "rank_vector": int(np.flatnonzero(order_v == i)[0]) + 1}
                for k, i in enumerate(order)
            }
    done: dict = {}
    rows = []
    for task in tasks:
        for j, (m, (_, r)) in enumerate(zip(scene.models, scene.spheres)):
            if AFFORDS[task] is not None and m.category not in AFFORDS[task]:
                continue
            cands = transfer_candidates(grasps, m.category)
            for mode, (uses_task, tie_break, opening) in CHOICES.items():
                t = task if uses_task else None
                rule = OpeningRule() if opening else None
                row = cands.iloc[choose_grasp(net, disc, cands, m.category, t, tie_break, rule, 2 * r)]
                key = (m.key, row["model"], row["grasp"])
                if key not in done:
                    done[key] = execute_choice(m, row, 2 * r)
                out = done[key]
                rows.append(
                    {
                        "scene": int(seed),
                        "task": task,
                        "object": m.key,
                        "category": m.category,
                        "choice": mode,
                        "grasp": f"{row['model']}:{row['grasp']}",
                        "success": task_success(task, out),
                        **{k: out[k] for k in _OUTCOME_COLUMNS},
                        **(ranks[task][j] if ranks else {}),
                    }
                )
    return pd.DataFrame(rows)


def _scene_job(job) -> pd.DataFrame | str:
    net, disc, grasps, seed, tasks, params, categoriser = job
    try:
        return scene_trials(net, disc, grasps, seed, tasks, params, categoriser)
    except MeasurementError as exc:
        return str(exc)


def execution_trials(
    net: TaskNetwork,
    disc: Discretiser,
    grasps: pd.DataFrame,
    seeds,
    tasks=TASKS,
    params: TaskSceneParams | None = None,
    categoriser=None,
    n_jobs: int = 1,
) -> tuple[pd.DataFrame, list[str]]:
    """:func:`scene_trials` of every scene in ``seeds`` (joblib, ``n_jobs`` processes), and the
    messages of the scenes skipped because the table-top pipeline missed an object."""
    jobs = [(net, disc, grasps, int(s), tuple(tasks), params, categoriser) for s in seeds]
    if not jobs:
        raise ValueError("no scene seeds given")
    results = run_parallel(_scene_job, jobs, n_jobs=n_jobs, desc="scenes")
    frames = [r for r in results if isinstance(r, pd.DataFrame)]
    skipped = [r for r in results if isinstance(r, str)]
    trials = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=TRIAL_KEYS)
    return trials, skipped


def load_trials(name: str = EXECUTION_NAME) -> tuple[pd.DataFrame, dict]:
    """The stored execution trials (failure reasons as strings, empty for stable grasps) and their manifest."""
    return load_results(name), load_manifest(name)


#: The end-to-end variants of :func:`execution_summary`: the choices whose grasp serves the object
#: an order puts first, and the two orders (the trials' rank columns: eq. C and the support vector).
END_TO_END_CHOICES = ("task-aware", "task-aware, label tie-break", "task-aware, opening rule")
END_TO_END_ORDERS = ("rank", "rank_vector")


@dataclass(frozen=True)
class ExecutionSummary:
    """What the execution trials (:func:`scene_trials`) say, per task and over all pairs.

    Attributes
    ----------
    rates : pandas.DataFrame
        Share of object-task pairs whose executed grasp passed the task's check (0 to 1): one row
        per task (in :data:`~recoglib.tasknet.labels.TASKS` order), one column per choice
        (:data:`CHOICES`), and ``"end to end"``: the task-aware grasp of the object the paper's
        order (``rank``) puts first, over the requests.
    overall : pandas.Series
        Success share of each choice over all pairs.
    requests : pandas.MultiIndex
        The requests ("a task, this scene"): the (scene, task) pairs with at least one trial.
    end_to_end : dict
        ``(choice, order) -> pandas.Series`` of successes (bool) over ``requests``: whether the
        object that ``order`` (``"rank"`` or ``"rank_vector"``) puts first was grasped by
        ``choice`` with success; a request whose first object does not afford the task, and so has
        no trial, counts as failed.
    same_grasp : float
        Share of the pairs in which the task-aware grasp is the task-blind one.
    """

    rates: pd.DataFrame
    overall: pd.Series
    requests: pd.MultiIndex
    end_to_end: dict
    same_grasp: float


def execution_summary(trials: pd.DataFrame) -> ExecutionSummary:
    """Summarise execution trials: success per task and choice, end to end, and shared grasps.

    Parameters
    ----------
    trials : pandas.DataFrame
        Rows of :func:`scene_trials` or :func:`load_trials` (columns ``scene``, ``task``,
        ``object``, ``choice``, ``success``, ``grasp``, ``rank``, ``rank_vector``), every choice of
        :data:`CHOICES` present.

    Returns
    -------
    ExecutionSummary
        The rates per task, the overall rates, the requests and their end-to-end successes, and
        the share of pairs whose task-aware grasp is the task-blind one.

    Raises
    ------
    ValueError
        If ``trials`` is not a non-empty DataFrame with those columns and choices.
    """
    needed = ["scene", "task", "object", "choice", "success", "grasp", *END_TO_END_ORDERS]
    if not isinstance(trials, pd.DataFrame) or trials.empty:
        raise ValueError("trials must be a non-empty DataFrame of execution trials (scene_trials, load_trials)")
    missing = [c for c in needed if c not in trials.columns]
    if missing:
        raise ValueError(f"trials lacks the columns {missing}")
    absent = sorted(set(CHOICES) - set(trials["choice"]))
    if absent:
        raise ValueError(f"trials has no rows of the choices {absent}")
    tasks = list(TASKS)
    rates = trials.pivot_table(index="task", columns="choice", values="success", aggfunc="mean").reindex(tasks)
    rates = rates[list(CHOICES)]
    requests = trials[trials["choice"] == "task-aware"].groupby(["scene", "task"]).size().index
    end_to_end = {
        (choice, order): trials[(trials["choice"] == choice) & (trials[order] == 1)]
        .set_index(["scene", "task"])["success"]
        .reindex(requests, fill_value=False)
        for choice in END_TO_END_CHOICES
        for order in END_TO_END_ORDERS
    }
    rates["end to end"] = end_to_end[("task-aware", "rank")].groupby(level="task").mean().reindex(tasks)
    by_pair = trials.pivot_table(index=["scene", "task", "object"], columns="choice", values="grasp", aggfunc="first")
    same_grasp = float((by_pair["task-aware"] == by_pair["task-blind"]).mean())
    overall = trials.groupby("choice")["success"].mean()
    return ExecutionSummary(rates, overall, requests, end_to_end, same_grasp)
