"""The task network's tied grasps for a mug and pouring, executed on a mug of the capstone's tables (chapter 10).

Chapter 9's network ranks a category's database grasps by ``P(pos, dir | obcl, task)``; many share
its best state (:func:`recoglib.tasknet.tied_best`), and :func:`recoglib.tasknet.choose_grasp`
takes the first of them. :func:`tied_grasp_trials` executes every tied candidate for a mug and
pouring on the mug of the capstone's table 1 (:func:`tie_mug`) at the mug's own size
(:func:`recoglib.tasknet.execute_choice`, the object alone at the grasping spot, as in chapter 9),
so that the chapter can show what the network leaves to chance there. The trials are stored
(``python -m recoglib.capstone.reproduce --stage ties``, :data:`TIES_NAME`); the chapter executes
the seeded subset :func:`live_ties` again and checks it against the stored rows.
"""

from __future__ import annotations

import pandas as pd

from recoglib import rng
from recoglib.capstone.pipeline import grasp_model_of
from recoglib.capstone.robot import RobotKnowledge
from recoglib.capstone.scene import CapstoneSceneParams, make_scene
from recoglib.tasknet import execute_choice, task_success, tied_best, transfer_candidates

__all__ = ["LIVE_TIES", "TIES_NAME", "TIE_TABLE", "live_ties", "tie_mug", "tied_grasp_trials"]

#: The stored trials of :func:`tied_grasp_trials`.
TIES_NAME = "capstone_mug_ties"
#: The capstone table whose mug the tied grasps are executed on.
TIE_TABLE = 1
#: How many of the tied candidates the chapter executes live (:func:`live_ties`).
LIVE_TIES = 4


def tie_mug(params: CapstoneSceneParams | None = None):
    """The mug of the capstone's table :data:`TIE_TABLE` (a :class:`recoglib.cues.CueObject`)."""
    return next(o for o in make_scene(TIE_TABLE, params or CapstoneSceneParams()).objects if o.category == "mug")


def live_ties(ties) -> list[int]:
    """The tied candidates the chapter executes live: :data:`LIVE_TIES` of ``ties`` drawn with seed 0,
    in the order of ``ties``."""
    ties = [int(t) for t in ties]
    if len(ties) < LIVE_TIES:
        raise ValueError(f"ties must hold at least {LIVE_TIES} candidates, got {len(ties)}")
    keep = set(rng(0).choice(ties, LIVE_TIES, replace=False).tolist())
    return [t for t in ties if t in keep]


def tied_grasp_trials(knowledge: RobotKnowledge, params: CapstoneSceneParams | None = None, only=None) -> pd.DataFrame:
    """Every candidate tied at the network's best state for a mug and pouring, executed on
    :func:`tie_mug` at its largest extent: one row per candidate, ``candidate`` (its row in
    :func:`recoglib.tasknet.transfer_candidates` of the mug), ``grasp`` and ``model`` (the database
    grasp), ``lifted``, ``covers opening`` (the hand over the opening when held) and ``serves
    pouring`` (:func:`recoglib.tasknet.task_success`). ``only``: the candidates to execute (a
    subset of the ties, :func:`live_ties`); None executes them all."""
    model = grasp_model_of(tie_mug(params))
    grasps = transfer_candidates(knowledge.grasps, "mug")
    ties = [int(i) for i in tied_best(knowledge.net, knowledge.disc, grasps, "mug", "pouring")]
    if only is not None:
        unknown = sorted(set(int(i) for i in only) - set(ties))
        if unknown:
            raise ValueError(f"only must name tied candidates, got {unknown} (ties: {ties[:5]}, ...)")
        ties = [i for i in ties if i in {int(j) for j in only}]
    size = float(max(model.extents))
    rows = []
    for i in ties:
        row = grasps.iloc[i]
        held = execute_choice(model, row, size)
        rows.append(
            {
                "candidate": i,
                "grasp": str(row["grasp"]),
                "model": str(row["model"]),
                "lifted": bool(held["lifted"]),
                "covers opening": bool(held["covers_opening"]),
                "serves pouring": bool(task_success("pouring", held)),
            }
        )
    return pd.DataFrame(rows, columns=["candidate", "grasp", "model", "lifted", "covers opening", "serves pouring"])
