"""One capstone episode end to end, many seeded episodes, and their outcome tables (chapter 10).

An episode (:func:`run_episode`) is one seeded table (:func:`recoglib.capstone.make_scene`) and
three requests:

1. the first look (pose 1): segment, categorise, the teacher names what was rejected and the
   open-ended memory learns it; request 1, ``"pouring"`` ("bring me something to pour with"):
   choose, grasp, weigh, remember;
2. the next view (pose 2): segment and categorise again; what the categoriser rejects is asked
   of the open-ended memory first; request 2, another of the five tasks (seeded), and request
   3, the first task again, both served from the second view, with what was learnt and recalled.

:func:`episode_tables` turns an episode into two tables: one row per object on the table and
look (segmentation, categorisation, unknown handling, V4 class) and one row per request.
:func:`run_episodes` runs seeded episodes through :func:`recoglib.results.run_parallel` (joblib;
Dask under ``joblib.parallel_config(backend="dask")``) and :func:`summary` gives each step's
rates.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from recoglib import rng
from recoglib.capstone.pipeline import PipelineParams, RequestOutcome, View, look, resolve_unknowns, serve_request
from recoglib.capstone.robot import SHAPE_OF, RobotKnowledge, robot_knowledge
from recoglib.capstone.scene import SceneParams, TableScene, make_scene, scene_rig
from recoglib.evaluation import accuracy

__all__ = ["LIVE_SEEDS", "SEEDS", "Episode", "episode_tables", "run_episode", "run_episodes", "second_task", "summary"]

#: The stored episodes' seeds (``python -m recoglib.capstone.reproduce``).
SEEDS = tuple(range(8))
#: The episodes the chapter re-runs live (the first is its step-by-step example).
LIVE_SEEDS = (4, 1)


@dataclass(frozen=True)
class Episode:
    """One episode: the ``scene``, the two ``views`` (after unknowns were resolved), the teacher's
    answers per view (``taught``), the three ``requests``, and what the memories hold at the end:
    the open-ended memory's categories and views per category (``learnt``) and the episodic
    memory's encounters (``encounters``, one dict each)."""

    scene: TableScene
    views: tuple[View, View] = field(repr=False)
    taught: tuple[int, int]
    requests: tuple[RequestOutcome, ...]
    learnt: dict[str, int]
    encounters: list[dict]


def second_task(seed: int, first: str = "pouring") -> str:
    """The seeded second request's task: one of the other four."""
    from recoglib.tasknet import TASKS

    others = [t for t in TASKS if t != first]
    return others[int(rng(np.random.SeedSequence([int(seed), 2])).integers(len(others)))]


def run_episode(
    seed: int,
    knowledge: RobotKnowledge,
    scene_params: SceneParams | None = None,
    params: PipelineParams | None = None,
) -> Episode:
    """Run episode ``seed`` (module docstring)."""
    scene_params = scene_params or SceneParams()
    params = params or PipelineParams()
    from recoglib.loc import EpisodicMemory
    from recoglib.openended import OpenEndedRecogniser

    scene = make_scene(seed, scene_params)
    rig, bodies = scene_rig(scene, scene_params)
    memory = OpenEndedRecogniser(classification_threshold=params.classification_threshold)
    episodic = EpisodicMemory(":memory:")
    try:
        v1 = look(rig, bodies, scene_params.look_poses[0], knowledge, scene_params, seed=seed)
        v1, asked1 = resolve_unknowns(v1, memory, first=True, params=params)
        r1 = serve_request(rig, bodies, v1, knowledge, params.first_task, episodic, params, seed=seed)
        v2 = look(rig, bodies, scene_params.look_poses[1], knowledge, scene_params, seed=seed + 1)
        v2, asked2 = resolve_unknowns(v2, memory, first=False, params=params)
        t2 = second_task(seed, params.first_task)
        r2 = serve_request(rig, bodies, v2, knowledge, t2, episodic, params, seed=seed + 2)
        r3 = serve_request(rig, bodies, v2, knowledge, params.first_task, episodic, params, seed=seed + 3)
        learnt = {str(c): int(memory.n_views(c)) for c in memory.categories}
        encounters = [
            {"label": e.label, "x": e.where[0], "y": e.where[1], "weight_kg": e.weight} for e in episodic.encounters()
        ]
    finally:
        rig.close()
        memory.close()
        episodic.close()
    return Episode(scene, (v1, v2), (asked1, asked2), (r1, r2, r3), learnt, encounters)


def episode_tables(ep: Episode, scene_params: SceneParams | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(objects, requests)``: one row per object on the table and look, one row per request (module docstring)."""
    scene_params = scene_params or SceneParams()
    obj_rows = []
    untaught = set(scene_params.untaught)
    for v_i, view in enumerate(ep.views, start=1):
        by_body = {c.body: c for c in view.candidates if c.body is not None}
        for o in ep.scene.objects:
            score = next((r for r in view.scores if _name(ep, r["body"]) == o.name), None)
            c = next((c for c in by_body.values() if c.name == o.name), None)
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
                "recalled": bool(r.recalled),
                "weight_before_kg": np.nan if r.weight_before is None else round(r.weight_before, 4),
                "grip_N": np.nan if r.grip_force is None else round(r.grip_force, 3),
                "measured_kg": np.nan if r.measured is None else round(r.measured, 4),
                "true_kg": np.nan if r.true_mass is None else round(r.true_mass, 4),
                "teacher_calls": ep.taught[0] if i == 1 else ep.taught[1],
                "failure": "" if r.failure is None else r.failure.code,
            }
        )
    return pd.DataFrame(obj_rows), pd.DataFrame(req_rows)


def _name(ep: Episode, body: int) -> str | None:
    view = ep.views[0]
    for c in view.candidates:
        if c.body == body:
            return c.name
    for v in ep.views:
        for c in v.candidates:
            if c.body == body:
                return c.name
    return None


_KNOWLEDGE: dict = {}


def _episode_task(task) -> tuple[pd.DataFrame, pd.DataFrame]:
    seed, scene_params, params = task
    key = scene_params
    if key not in _KNOWLEDGE:
        _KNOWLEDGE[key] = robot_knowledge(scene_params)
    return episode_tables(run_episode(seed, _KNOWLEDGE[key], scene_params, params), scene_params)


def run_episodes(
    seeds,
    scene_params: SceneParams | None = None,
    params: PipelineParams | None = None,
    n_jobs: int = 1,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The episodes ``seeds``, through :func:`recoglib.results.run_parallel`: ``(objects, requests)`` tables."""
    scene_params = scene_params or SceneParams()
    params = params or PipelineParams()
    from recoglib.results import run_parallel

    out = run_parallel(_episode_task, [(int(s), scene_params, params) for s in seeds], n_jobs=n_jobs, desc="episodes")
    return pd.concat([o for o, _ in out], ignore_index=True), pd.concat([r for _, r in out], ignore_index=True)


def summary(objects: pd.DataFrame, requests: pd.DataFrame) -> pd.Series:
    """Each step's outcome over the episodes (rates in %, weight error in g)."""
    v1 = objects[objects["view"] == 1]
    taught = objects[~objects["untaught"] & objects["found"]]
    unk1 = v1[v1["untaught"]]
    v2 = objects[(objects["view"] == 2) & objects["untaught"]]
    # An object without a primitive shape has an empty ``shape_truth``, which a table read back
    # from CSV holds as NaN: both mean "no shape to score".
    has_shape = objects["shape_truth"].fillna("").astype(str) != ""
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
            "untaught objects detected (first look) %": 100 * unk1["rejected"].mean(),
            "untaught objects learnt (first look)": int((unk1["source"] == "teacher").sum()),
            "learnt objects recognised in the next view %": 100
            * float(
                (
                    v2["object"].isin(unk1[unk1["source"] == "teacher"]["object"])
                    & (v2["label"] == v2["category"])
                    & (v2["source"] == "memory")
                ).sum()
            )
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
