"""One capstone episode end to end, many seeded episodes, and their outcome tables (chapter 10).

An episode (:func:`run_episode`) is one seeded table (:func:`recoglib.capstone.make_scene`) and
three requests:

1. the first look (pose 1): segment, categorise, the teacher names what was rejected and the
   open-ended memory learns it; request 1, ``"pouring"`` ("bring me something to pour with"):
   choose, grasp, weigh, remember;
2. the next view (pose 2): segment and categorise again; what the categoriser rejects is asked
   of the open-ended memory first; request 2, another of the five tasks (seeded), and request
   3, the first task again, both served from the second view, with what was learnt and recalled.

On each look, a candidate whose shape V4 cannot tell gets chapter 2's exploratory looks
(:func:`recoglib.capstone.explore_shape`, ``PipelineParams.v4_exploration``). They are taken of
the table as it was set (:class:`recoglib.capstone.TableAsSet`: :func:`recoglib.scenes.capture`, a
fresh simulation of the same table, cached), not in the episode's running world: there each
look's settling steps let a rolling object move on by millimetres (in episode 0 the exploration
of one look moved a screwdriver 3.5 mm), so the grasps after it would differ by chance, and
pybullet's ``saveState`` / ``restoreState`` around them does not give the same run back either
(episode 0's weighings then differ). So V4's exploration changes V4's answers and nothing else of an episode.

:func:`episode_tables` turns an episode into two tables: one row per object on the table and
look (segmentation, categorisation, unknown handling, V4 class; ``look_shape`` V4's answer from
the look alone and ``shape_moves`` the exploratory looks it took, :func:`recoglib.capstone.explore_shape`;
``mask_curvedness``, for a primitive-shaped object, the curvedness index of the simulator's own
mask of it in that look, known to the simulator only, as ``iou`` is, so that V4 can be scored on
the object's outline without the sensing and the segmentation: :func:`recoglib.capstone.v4_by_object`;
``moved_m`` and ``tilt_deg``, also the simulator's, how far the object stood from where the table
was set when the look was taken, :func:`table_moves`: on the next view, what the first request's
grasps did to the table) and one row per request; both
carry ``teacher``, whether a teacher answered (``PipelineParams.teacher``).
:func:`run_episodes` runs seeded episodes through :func:`recoglib.results.run_parallel` (joblib;
Dask under ``joblib.parallel_config(backend="dask")``) and :func:`episode_summary` gives each step's
rates. :func:`target_counts` gives, per episode, the counts behind the chapter's six target
rates and :func:`bootstrap_rates` their rates with a bootstrap interval over episodes;
:func:`request_losses` names the stage at which each request was lost (:data:`LOSS_STAGES`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from recoglib import rng
from recoglib.capstone.pipeline import (
    CapstoneLook,
    PipelineParams,
    RequestOutcome,
    TableAsSet,
    look_and_recognise,
    resolve_unknowns,
    search_and_serve,
)
from recoglib.capstone.robot import SHAPE_OF, RobotKnowledge, measured_curvedness, robot_knowledge
from recoglib.capstone.scene import CapstoneSceneParams, CapstoneTable, capstone_scene_rig, make_scene, scene_camera
from recoglib.evaluation import UNKNOWN, accuracy
from recoglib.geometry import check_pose
from recoglib.loc import EpisodicMemory
from recoglib.openended import OpenEndedRecogniser
from recoglib.results import run_parallel
from recoglib.tasknet import AFFORDS, TASKS

__all__ = [
    "ALONE_SEEDS",
    "LIVE_SEEDS",
    "LOSS_STAGES",
    "REPEAT_MISSES",
    "SEEDS",
    "TARGETS",
    "Episode",
    "best_category_by_object",
    "bootstrap_rates",
    "categorisation_at_threshold",
    "episode_tables",
    "repeat_misses",
    "request_losses",
    "run_episode",
    "run_episodes",
    "second_task",
    "episode_summary",
    "table_moves",
    "target_counts",
    "v4_outcomes",
]

#: The stored episodes' seeds (``python -m recoglib.capstone.reproduce``).
SEEDS = tuple(range(24))
#: The stored episodes run again with no teacher at all (what the robot does alone).
ALONE_SEEDS = tuple(range(4))
#: The episode the chapter re-runs live, its step-by-step example: the first seed, chosen before
#: any outcome was seen (its rows must equal the stored ones).
LIVE_SEEDS = (0,)

#: The six target measures of the chapter: name -> (numerator, denominator) columns of :func:`target_counts`.
TARGETS = {
    "taught objects named right %": ("taught_right", "taught"),
    "untaught objects rejected (first look) %": ("untaught_rejected", "untaught"),
    "teacher calls per untaught object %": ("teacher_calls", "untaught_on_table"),
    "V4 shape right, primitive-shaped objects %": ("shape_right", "shaped"),
    "task successful %": ("task_success", "requests"),
    "repeat request recalled %": ("recalled", "repeats"),
}

#: The stages at which a request can be lost, in the order they are met (:func:`request_losses`).
LOSS_STAGES = ("segmentation", "categorisation", "choice of object", "grasp", "lift", "task")


@dataclass(frozen=True)
class Episode:
    """One episode: the ``scene``, the two ``views`` (after unknowns were resolved), the teacher's
    answers per view (``taught``), the three ``requests``, and what the memories hold at the end:
    the open-ended memory's categories and views per category (``learnt``) and the episodic
    memory's encounters (``encounters``, one dict each); ``moved``, per view, how far each object
    stood from where the table was set when that look was taken (object name -> ``(offset m,
    tilt deg)``, :func:`table_moves`: known to the simulator only)."""

    scene: CapstoneTable
    views: tuple[CapstoneLook, CapstoneLook] = field(repr=False)
    taught: tuple[int, int]
    requests: tuple[RequestOutcome, ...]
    learnt: dict[str, int]
    encounters: list[dict]
    teacher: bool = True
    moved: tuple[dict, ...] = ()


def second_task(seed: int, first: str = "pouring") -> str:
    """The seeded second request's task: one of the other four."""
    others = [t for t in TASKS if t != first]
    return others[int(rng(np.random.SeedSequence([int(seed), 2])).integers(len(others)))]


def run_episode(
    seed: int,
    knowledge: RobotKnowledge,
    scene_params: CapstoneSceneParams | None = None,
    params: PipelineParams | None = None,
) -> Episode:
    """Run episode ``seed`` (module docstring)."""
    scene_params = scene_params or CapstoneSceneParams()
    params = params or PipelineParams()
    scene = make_scene(seed, scene_params)
    cams = [scene_camera(scene_params, i) for i in range(2)]
    memory = OpenEndedRecogniser(classification_threshold=params.classification_threshold)
    episodic = EpisodicMemory(":memory:")
    try:
        with capstone_scene_rig(scene, scene_params) as (rig, bodies):
            set_poses = _object_poses(rig, bodies)
            outline = scene_params.outline
            # V4's exploratory looks, of the table as it was set
            look = dict(outline=outline, params=params, observe_again=TableAsSet(scene, scene_params))
            v1 = look_and_recognise(rig, bodies, cams[0], knowledge, seed=seed, **look)
            moved1 = table_moves(set_poses, _object_poses(rig, bodies))
            v1, asked1 = resolve_unknowns(v1, memory, first=True, params=params)
            served: dict = {}  # task -> ServedObject, the requests served so far
            # a request finds no object it believes affords the task: the robot looks again
            search = dict(memory=memory, params=params, served=served, outline=outline)
            r1 = search_and_serve(rig, bodies, v1, cams[0], knowledge, params.first_task, episodic, seed=seed, **search)
            v2 = look_and_recognise(rig, bodies, cams[1], knowledge, seed=seed + 1, **look)
            moved2 = table_moves(set_poses, _object_poses(rig, bodies))
            v2, asked2 = resolve_unknowns(v2, memory, first=False, params=params, earlier=v1)
            t2 = second_task(seed, params.first_task)
            r2 = search_and_serve(rig, bodies, v2, cams[1], knowledge, t2, episodic, seed=seed + 2, **search)
            r3 = search_and_serve(
                rig, bodies, v2, cams[1], knowledge, params.first_task, episodic, seed=seed + 3, **search
            )
        learnt = {str(c): int(memory.n_views(c)) for c in memory.categories}
        encounters = [
            {"label": e.label, "x": e.where[0], "y": e.where[1], "weight_kg": e.weight} for e in episodic.encounters()
        ]
    finally:
        memory.close()
        episodic.close()
    return Episode(
        scene, (v1, v2), (asked1, asked2), (r1, r2, r3), learnt, encounters, params.teacher, (moved1, moved2)
    )


def _object_poses(rig, bodies: dict) -> dict:
    """The simulator's pose (4x4, world) of every object on the table, by name."""
    return {o.name: rig.object_pose(rig.objects[b]) for b, o in bodies.items()}


def table_moves(before: dict, after: dict) -> dict:
    """How far each object of ``before`` (name -> 4x4 pose, :func:`_object_poses`) stands in
    ``after`` from where it stood: name -> ``(offset, tilt)``, the offset (m) of its origin on the
    table plane (x and y) and the tilt (deg) of its up axis from the earlier up axis. An object
    the robot's grasps knocked over tilts by about 90 deg."""
    if not isinstance(before, dict) or not isinstance(after, dict):
        raise ValueError("before and after must be dicts of object name -> 4x4 pose")
    missing = sorted(set(before) - set(after))
    if missing:
        raise ValueError(f"after has no pose of {missing}")
    out = {}
    for name, a in before.items():
        a, b = check_pose(a, f"before[{name!r}]"), check_pose(after[name], f"after[{name!r}]")
        up = float(np.clip(a[:3, 2] @ b[:3, 2], -1.0, 1.0))
        out[name] = (float(np.linalg.norm(b[:2, 3] - a[:2, 3])), float(np.degrees(np.arccos(up))))
    return out


def _mask_curvedness(view, score) -> float:
    """V4's curvedness index of the simulator's mask of the scored object (``score``, a row of
    :attr:`recoglib.scenes.SceneCandidates.objects`) in ``view``'s image; NaN when V4 cannot trace
    it (cut by the image border, too small, hidden) or the look has no image."""
    if view.image is None or score is None:
        return float("nan")
    c, _ = measured_curvedness(view.image.mask_of(int(score["body"])))
    return round(c, 4)


def episode_tables(ep: Episode, scene_params: CapstoneSceneParams | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(objects, requests)``: one row per object on the table and look, one row per request (module docstring)."""
    scene_params = scene_params or CapstoneSceneParams()
    obj_rows = []
    untaught = set(scene_params.untaught)
    for v_i, view in enumerate(ep.views, start=1):
        by_name = {c.name: c for c in view.candidates if c.name is not None}
        moved = ep.moved[v_i - 1] if ep.moved else {}
        for i, o in enumerate(ep.scene.objects):
            score = view.scores[i] if view.scores else None
            c = by_name.get(o.name)
            found = c is not None and c.iou >= 0.5
            obj_rows.append(
                {
                    "scene": ep.scene.seed,
                    "view": v_i,
                    "object": o.name,
                    "category": o.category,
                    "untaught": o.category in untaught,
                    "iou": round(0.0 if score is None else float(score["iou"]), 4),
                    "found": bool(found),
                    "predicted": c.answer.label if c else "",
                    "best": c.answer.best if c else "",
                    "confidence": round(c.answer.confidence, 3) if c else np.nan,
                    "rejected": bool(c.answer.rejected) if c else False,
                    "label": c.label if c else "",
                    "source": c.source if c else "",
                    "shape_truth": SHAPE_OF.get(o.category, ""),
                    "shape": c.shape if c else "",
                    "look_shape": c.look_shape if c else "",
                    "shape_moves": c.shape_moves if c else 0,
                    "mask_curvedness": _mask_curvedness(view, score) if o.category in SHAPE_OF else np.nan,
                    "moved_m": round(moved[o.name][0], 4) if o.name in moved else np.nan,
                    "tilt_deg": round(moved[o.name][1], 1) if o.name in moved else np.nan,
                }
            )
    req_rows = []
    for i, r in enumerate(ep.requests, start=1):
        req_rows.append(
            {
                "scene": ep.scene.seed,
                "request": i,
                "task": r.task,
                "chosen": r.name or "",
                "believed": r.believed or "",
                "truth": r.truth or "",
                "affords": bool(r.affords),
                "score": round(r.score, 4),
                "lifted": bool(r.lifted),
                "task_success": bool(r.task_success),
                "remembered": bool(r.remembered),
                "recalled": bool(r.recalled),
                "weight_before_kg": np.nan if r.weight_before is None else round(r.weight_before, 4),
                "grip_N": np.nan if r.grip_force is None else round(r.grip_force, 3),
                "measured_kg": np.nan if r.measured is None else round(r.measured, 4),
                "true_kg": np.nan if r.true_mass is None else round(r.true_mass, 4),
                "teacher_calls": ep.taught[0] if i == 1 else ep.taught[1],
                "grasp_reason": r.grasp_reason,
                "task_grasps": int(r.task_grasps),
                "weighings": int(r.weighings),
                "candidates_tried": int(r.candidates_tried),
                "tried_failures": ";".join(r.tried_failures),
                "search_looks": int(r.search_looks),
                "failure": "" if r.failure is None else r.failure.code,
                "weighing_code": "" if r.weighing is None or r.weighing.failure is None else r.weighing.failure.code,
            }
        )
    objects, requests = pd.DataFrame(obj_rows), pd.DataFrame(req_rows)
    objects["teacher"] = requests["teacher"] = bool(ep.teacher)
    return objects, requests


_KNOWLEDGE: dict = {}


def _episode_task(task) -> tuple[pd.DataFrame, pd.DataFrame]:
    seed, scene_params, params = task
    key = scene_params
    if key not in _KNOWLEDGE:
        _KNOWLEDGE[key] = robot_knowledge(scene_params)
    return episode_tables(run_episode(seed, _KNOWLEDGE[key], scene_params, params), scene_params)


def run_episodes(
    seeds,
    scene_params: CapstoneSceneParams | None = None,
    params: PipelineParams | None = None,
    n_jobs: int = 1,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The episodes ``seeds``, through :func:`recoglib.results.run_parallel`: ``(objects, requests)`` tables."""
    scene_params = scene_params or CapstoneSceneParams()
    params = params or PipelineParams()
    out = run_parallel(_episode_task, [(int(s), scene_params, params) for s in seeds], n_jobs=n_jobs, desc="episodes")
    return pd.concat([o for o, _ in out], ignore_index=True), pd.concat([r for _, r in out], ignore_index=True)


def episode_summary(objects: pd.DataFrame, requests: pd.DataFrame) -> pd.Series:
    """Each step's outcome over the episodes (rates in %, weight error in g). An untaught object
    the teacher named on the first look is *recognised in the next view* when the next look names
    it right from what was learnt: by the open-ended memory or by finding it again (sources
    ``"memory"`` and ``"earlier look"``)."""
    v1 = objects[objects["view"] == 1]
    taught = objects[~objects["untaught"] & objects["found"]]
    unk1 = v1[v1["untaught"]]
    v2 = objects[(objects["view"] == 2) & objects["untaught"]]
    # the untaught objects the teacher named on the first look of the same episode
    named1 = set(map(tuple, unk1.loc[unk1["source"] == "teacher", ["scene", "object"]].to_numpy().tolist()))
    learnt_v2 = pd.Series([k in named1 for k in zip(v2["scene"], v2["object"])], index=v2.index, dtype=bool)
    # an object without a primitive shape has none to score ("" in the table; NaN where a caller
    # read the stored CSV with pandas' own reader rather than recoglib.results.load_results)
    has_shape = objects["shape_truth"].fillna("") != ""
    shaped = objects[has_shape & objects["found"]]
    first = requests[requests["request"] == 1]
    later = requests[requests["request"] > 1]
    repeat = requests[requests["request"] == 3]
    weighed = requests.dropna(subset=["measured_kg"])
    return pd.Series(
        {
            "scenes": objects["scene"].nunique(),
            "objects on the tables": len(v1),
            "segmentation recall %": 100 * objects["found"].mean(),
            "segmentation mean IoU": objects["iou"].mean(),
            "taught objects categorised right %": accuracy(taught["category"], taught["predicted"], empty=np.nan),
            "taught objects, best category right %": accuracy(taught["category"], taught["best"], empty=np.nan),
            "taught objects rejected %": 100 * taught["rejected"].mean(),
            "untaught objects detected (first look) %": 100 * unk1.loc[unk1["found"], "rejected"].mean(),
            "untaught objects learnt (first look)": int((unk1["source"] == "teacher").sum()),
            "learnt objects recognised in the next view %": 100
            * float((learnt_v2 & (v2["label"] == v2["category"]) & v2["source"].isin(["memory", "earlier look"])).sum())
            / max(1, int((unk1["source"] == "teacher").sum())),
            "V4 shape right %": accuracy(shaped["shape_truth"], shaped["shape"], empty=np.nan),
            "task object affords the task %": 100 * requests["affords"].mean(),
            "task grasp lifted %": 100 * requests["lifted"].mean(),
            "task successful %": 100 * requests["task_success"].mean(),
            "first request successful %": 100 * first["task_success"].mean(),
            "weighings": len(weighed),
            "weight mean abs error g": 1000 * (weighed["measured_kg"] - weighed["true_kg"]).abs().mean(),
            "repeat request recalled %": 100 * repeat["recalled"].mean(),
            "later requests recalled %": 100 * later["recalled"].mean(),
            "teacher calls in the next view": int(later.drop_duplicates("scene")["teacher_calls"].sum()),
        }
    )


def v4_outcomes(objects: pd.DataFrame) -> pd.DataFrame:
    """V4's answers on the primitive-shaped objects found (object-looks of :func:`episode_tables`),
    from each look alone (``look_shape``) and after the exploratory looks (``shape``): one row per
    ``answer`` (``"look alone"``, ``"with exploration"``) and true ``shape`` (and ``"all"``), with
    ``object-looks``, ``right``, ``refused`` (``"unclassified"``), ``wrong`` (another shape) and
    ``right %``; and ``exploratory looks`` (``shape_moves`` summed over the rows counted)."""
    need = {"shape_truth", "found", "shape", "look_shape", "shape_moves"}
    if not need <= set(objects.columns):
        raise ValueError(f"objects must hold the columns {sorted(need)}, got {list(objects.columns)}")
    shaped = objects[(objects["shape_truth"].fillna("") != "") & objects["found"].astype(bool)]
    rows = []
    for answer, col in (("look alone", "look_shape"), ("with exploration", "shape")):
        for shape in [*sorted(shaped["shape_truth"].unique()), "all"]:
            r = shaped if shape == "all" else shaped[shaped["shape_truth"] == shape]
            right = int((r[col] == r["shape_truth"]).sum())
            refused = int((r[col] == UNKNOWN).sum())
            rows.append(
                {
                    "answer": answer,
                    "shape": shape,
                    "object-looks": len(r),
                    "right": right,
                    "refused": refused,
                    "wrong": len(r) - right - refused,
                    "right %": 100.0 * right / len(r) if len(r) else float("nan"),
                    "exploratory looks": int(r["shape_moves"].sum()) if col == "shape" else 0,
                }
            )
    return pd.DataFrame(rows)


def best_category_by_object(candidates: pd.DataFrame, best: str = "best") -> pd.DataFrame:
    """Per taught object, how often the categoriser's best category (column ``best``) is right:
    one row per object with its ``category``, ``looks`` (candidates counted), ``best right``,
    ``best right %`` and ``most often taken for`` (the commonest wrong best category, ``"none"``
    when there is none).

    ``candidates`` is either the episodes' object rows (:func:`episode_tables`; only the found
    objects of taught categories count) or the validation candidates' reject scores
    (:func:`recoglib.capstone.validation_scores`, with ``best="eq. 1 margin: best"``; the
    untaught candidates, category :data:`recoglib.evaluation.UNKNOWN`, do not count). Rows in the
    order of category, then object."""
    for col in ("object", "category", best):
        if col not in candidates:
            raise ValueError(f"candidates must have an {col!r} column, got {list(candidates.columns)}")
    keep = candidates["category"].astype(str) != UNKNOWN
    if "found" in candidates:
        keep &= candidates["found"].astype(bool)
    if "untaught" in candidates:
        keep &= ~candidates["untaught"].astype(bool)
    rows = []
    for (category, name), d in candidates[keep].groupby(["category", "object"], sort=True):
        right = d[best].astype(str) == category
        wrong = d.loc[~right, best].astype(str).value_counts()
        rows.append(
            {
                "object": name,
                "category": category,
                "looks": len(d),
                "best right": int(right.sum()),
                "best right %": 100.0 * float(right.mean()),
                "most often taken for": wrong.index[0] if len(wrong) else "none",
            }
        )
    if not rows:
        raise ValueError("candidates hold no found candidate of a taught category")
    return pd.DataFrame(rows)


def target_counts(objects: pd.DataFrame, requests: pd.DataFrame) -> pd.DataFrame:
    """Per episode (one row per ``scene``) the counts behind :data:`TARGETS`: taught objects found
    (both looks) and named right by the categoriser, untaught objects found on the first look and
    rejected (an object the segmentation did not find was never categorised, so it is counted
    neither way, as a taught object not found is not), teacher calls (both looks) and untaught
    objects on the table, primitive-shaped
    objects found and V4's shape right, requests and their task served, repeat requests and
    recalled."""
    o = objects.copy()
    taught = o[~o["untaught"].astype(bool) & o["found"].astype(bool)]
    unk1 = o[o["untaught"].astype(bool) & (o["view"] == 1)]
    unk1_found = unk1[unk1["found"].astype(bool)]
    shaped = o[(o["shape_truth"].fillna("") != "") & o["found"].astype(bool)]
    calls = requests[requests["request"] <= 2].groupby("scene")["teacher_calls"].sum()
    scenes = pd.Index(sorted(o["scene"].unique()), name="scene")

    def per(df, col=None):
        g = df.groupby("scene")
        return (g.size() if col is None else g[col].sum()).reindex(scenes, fill_value=0).astype(int)

    return pd.DataFrame(
        {
            "taught": per(taught),
            "taught_right": per(taught.assign(r=taught["predicted"] == taught["category"]), "r"),
            "untaught": per(unk1_found),
            "untaught_rejected": per(unk1_found.assign(r=unk1_found["rejected"].astype(bool)), "r"),
            "teacher_calls": calls.reindex(scenes, fill_value=0).astype(int),
            "untaught_on_table": per(unk1),
            "shaped": per(shaped),
            "shape_right": per(shaped.assign(r=shaped["shape"] == shaped["shape_truth"]), "r"),
            "requests": per(requests),
            "task_success": per(requests.assign(r=requests["task_success"].astype(bool)), "r"),
            "repeats": per(requests[requests["request"] == 3]),
            "recalled": per(requests[requests["request"] == 3].assign(r=lambda d: d["recalled"].astype(bool)), "r"),
        }
    )


def categorisation_at_threshold(objects: pd.DataFrame, threshold: float) -> pd.Series:
    """The two categorisation rates of :data:`TARGETS` had the episodes' looks (``objects``, the
    stored objects table) been judged at another reject ``threshold`` (nats) on their stored
    confidences: taught objects named right (found, both looks: eq. 1's margin at least
    ``threshold`` and the best category right) and untaught objects rejected on the first look
    (found: the margin below it), in %, with how many each is of (``taught``, ``untaught``). Only
    the categoriser's decision is judged again: every later step -- the teacher's calls, the
    memories, the requests -- followed from the robot's own threshold and is not run again. At the
    robot's threshold it gives :func:`target_counts`' rates. Raises ``ValueError`` for a threshold
    that is not a finite number of nats >= 0, or for a table without the columns it reads."""
    cols = ["view", "untaught", "found", "confidence", "best", "category"]
    if not isinstance(objects, pd.DataFrame) or any(c not in objects.columns for c in cols):
        raise ValueError(f"objects must be the episodes' objects table (columns {cols})")
    t = float(threshold)
    if not math.isfinite(t) or t < 0:
        raise ValueError(f"threshold must be a finite margin in nats >= 0, got {threshold!r}")
    found = objects[objects["found"].astype(bool)]
    untaught = found["untaught"].astype(bool)
    taught, first = found[~untaught], found[untaught & (found["view"] == 1)]
    named = (taught["confidence"] >= t) & (taught["best"] == taught["category"])
    return pd.Series(
        {
            "taught objects named right %": 100.0 * float(named.mean()),
            "untaught objects rejected (first look) %": 100.0 * float((first["confidence"] < t).mean()),
            "taught": len(taught),
            "untaught": len(first),
        }
    )


def bootstrap_rates(counts: pd.DataFrame, n_boot: int = 2000, seed: int = 0, level: float = 0.95) -> pd.DataFrame:
    """Each rate of :data:`TARGETS` (%, pooled: the sum of numerators over the sum of denominators)
    with a percentile bootstrap interval over episodes: ``n_boot`` seeded resamples of the rows of
    ``counts`` (:func:`target_counts`, one per episode) drawn with replacement; one row per
    measure (``rate %``, ``low %``, ``high %``, ``count``, ``of``)."""
    if counts.empty:
        raise ValueError("counts has no episode")
    if not 0 < float(level) < 1:
        raise ValueError(f"level must lie in (0, 1), got {level}")
    g = rng(seed)
    idx = g.integers(0, len(counts), size=(int(n_boot), len(counts)))
    rows = {}
    for name, (num, den) in TARGETS.items():
        a, b = counts[num].to_numpy(float), counts[den].to_numpy(float)
        with np.errstate(invalid="ignore", divide="ignore"):
            boot = 100 * a[idx].sum(1) / b[idx].sum(1)
        lo, hi = np.nanquantile(boot, [(1 - level) / 2, (1 + level) / 2])
        rows[name] = {
            "rate %": 100 * a.sum() / b.sum() if b.sum() else np.nan,
            "low %": lo,
            "high %": hi,
            "count": int(a.sum()),
            "of": int(b.sum()),
        }
    return pd.DataFrame(rows).T


def request_losses(objects: pd.DataFrame, requests: pd.DataFrame) -> pd.DataFrame:
    """The stage of :data:`LOSS_STAGES` at which each request was lost, ``"served"``, or
    ``"none on the table"`` when no object on the table is of a category that affords the task
    (the seeded second task may ask for a tool on a table without one: no stage could serve it).

    One row per request (``scene``, ``request``, ``task``, ``stage``, ``failure`` code, and
    ``detail``: for a request lost at the lift, the rig's code of the failed weighing grasp,
    ``weighing_code``, e.g. ``out_of_reach``; empty otherwise). The stages, the first that applies:

    - *segmentation*: an object that affords the task stands on the table, but none was found
      (IoU >= 0.5) in the look the request is served from nor chosen, or the chosen candidate is a
      spurious cluster (``spurious_choice``);
    - *categorisation*: such an object was found, but the chosen object was taken for a
      category it is not, or none was believed to afford the task (``no_task_object``);
    - *choice of object*: the chosen object, named right, does not afford the task;
    - *grasp*: the task grasp did not lift and hold it (``task_grasp_failed``);
    - *lift*: the task was served at the grasping spot, but the grasp and lift in the scene
      failed (``weighing_failed``);
    - *task*: the object was lifted, but not so that it serves the task (``task_failed``).
    """
    out = []
    found = objects[objects["found"].astype(bool)]
    for _, r in requests.iterrows():
        view = 1 if r["request"] == 1 else 2
        cats = set(found[(found["scene"] == r["scene"]) & (found["view"] == view)]["category"])
        on_table = set(objects[objects["scene"] == r["scene"]]["category"])
        allowed = AFFORDS[r["task"]]
        present = bool(cats if allowed is None else cats & set(allowed))
        exists = bool(on_table if allowed is None else on_table & set(allowed))
        code = r["failure"] if isinstance(r["failure"], str) else ""
        chosen = isinstance(r["chosen"], str) and r["chosen"] != ""
        present = present or (chosen and bool(r["affords"]))  # chosen, though found with a low IoU
        named_right = chosen and r["believed"] == r["truth"]
        if not exists:
            stage = "none on the table"
        elif code == "spurious_choice" or not present:
            stage = "segmentation"
        elif code == "no_task_object" or (chosen and not named_right and not bool(r["affords"])):
            stage = "categorisation"
        elif not bool(r["affords"]):
            stage = "choice of object"
        elif code == "task_grasp_failed":
            stage = "grasp"
        elif code == "weighing_failed":
            stage = "lift"
        elif code == "task_failed" or not bool(r["task_success"]):
            stage = "task"
        else:
            stage = "served"
        detail = r.get("weighing_code", "") if stage == "lift" else ""
        row = {"scene": r["scene"], "request": r["request"], "task": r["task"], "stage": stage, "failure": code}
        out.append(row | {"detail": detail if isinstance(detail, str) else ""})
    return pd.DataFrame(out)


#: Why a repeat request was not recalled (:func:`repeat_misses`), in the order tried.
REPEAT_MISSES = (
    "first request not served",
    "moved by the first request",
    "not found in the next view",
    "found, not matched",
)


def repeat_misses(objects: pd.DataFrame, requests: pd.DataFrame, recall_radius: float) -> pd.DataFrame:
    """The repeat requests (the third) the robot did not recall, each with why (one of
    :data:`REPEAT_MISSES`, the first that applies): the first request was not served, so there is
    nothing to recall; the object that served it stood more than ``recall_radius`` (m,
    ``PipelineParams.recall_radius``) from where the table was set when the next view was taken
    (``moved_m`` of :func:`episode_tables`: the first request's grasps moved it beyond the
    memories' match); the next view did not find it (IoU >= 0.5); or it was found, but the
    served-object memory did not match it (its place or D1-D3 as the two looks measured them).

    One row per repeat not recalled: ``scene``, ``first object`` (the object that served the first
    request, or ``""``), ``first failure`` (the first request's code, or ``""``), ``moved (cm)``
    and ``tilt (deg)`` (that object in the next view; NaN without one), ``repeat chose`` (the
    object the repeat request chose, or ``""``) and ``why``."""
    if isinstance(recall_radius, bool) or not isinstance(recall_radius, (int, float)) or not recall_radius > 0:
        raise ValueError(f"recall_radius must be a positive distance in m, got {recall_radius!r}")
    need_o = {"scene", "view", "object", "found", "moved_m", "tilt_deg"}
    need_r = {"scene", "request", "chosen", "task_success", "recalled", "failure"}
    if not need_o <= set(objects.columns):
        raise ValueError(f"objects must hold the columns {sorted(need_o)}, got {list(objects.columns)}")
    if not need_r <= set(requests.columns):
        raise ValueError(f"requests must hold the columns {sorted(need_r)}, got {list(requests.columns)}")

    def text(v) -> str:
        return v if isinstance(v, str) else ""

    rows = []
    for scene, r in requests.groupby("scene", sort=True):
        first, repeat = r[r["request"] == 1], r[r["request"] == 3]
        if len(first) != 1 or len(repeat) != 1 or bool(repeat["recalled"].iloc[0]):
            continue
        served = bool(first["task_success"].iloc[0])
        name = text(first["chosen"].iloc[0]) if served else ""
        seen = objects[(objects["scene"] == scene) & (objects["view"] == 2) & (objects["object"] == name)]
        moved = float(seen["moved_m"].iloc[0]) if len(seen) else float("nan")
        tilt = float(seen["tilt_deg"].iloc[0]) if len(seen) else float("nan")
        if not served:
            why = REPEAT_MISSES[0]
        elif moved > recall_radius:
            why = REPEAT_MISSES[1]
        elif not (len(seen) and bool(seen["found"].iloc[0])):
            why = REPEAT_MISSES[2]
        else:
            why = REPEAT_MISSES[3]
        rows.append(
            {
                "scene": int(scene),
                "first object": name,
                "first failure": "" if served else text(first["failure"].iloc[0]),
                "moved (cm)": round(100 * moved, 1),
                "tilt (deg)": round(tilt, 1),
                "repeat chose": text(repeat["chosen"].iloc[0]),
                "why": why,
            }
        )
    cols = ["scene", "first object", "first failure", "moved (cm)", "tilt (deg)", "repeat chose", "why"]
    return pd.DataFrame(rows, columns=cols)
