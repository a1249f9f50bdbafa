"""Task labels of grasps: written rules that stand in for the human labeller of Madry et al. (2012).

In the paper a person labelled each generated grasp with the tasks it suits. Here a grasp
(one executed row of the grasp table, :func:`recoglib.tasknet.grasps.execute_grasp`) suits a
task when it was stable (lifted and held) and:

- ``hand-over``: it leaves at least half of the object free (``fvol >= 0.5``) for the receiver,
  does not cover a container's opening and leaves a tool's handle to the receiver;
- ``pouring``: the object is a container with an opening (mug, bottle), the hand does not cover
  the opening, the object stays upright in the hand (tilt at most 20 deg) and the hand did not
  come from above;
- ``dishwashing``: a container (mug, bottle) held from outside at its lower half (centre of
  contacts at or below the object's mid-height) without covering the opening, so the inside
  and the rim are free;
- ``playing``: the object is a toy (ball, car);
- ``tool-use``: the object is a tool (screwdriver) held by its handle.

A grasp suiting ``k`` tasks gives ``k`` cases of the database (task, object, grasp features).
"""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

__all__ = ["AFFORDS", "TASKS", "cases", "task_labels", "task_rules"]

TASKS: tuple[str, ...] = ("hand-over", "pouring", "dishwashing", "playing", "tool-use")
"""The five tasks of the paper."""

AFFORDS: dict[str, frozenset[str] | None] = {
    "hand-over": None,
    "pouring": frozenset({"mug", "bottle"}),
    "dishwashing": frozenset({"mug", "bottle"}),
    "playing": frozenset({"ball", "car"}),
    "tool-use": frozenset({"screwdriver"}),
}
"""The categories each task can be done with (None: any)."""

_REQUIRED = ("lifted", "category", "fvol", "covers_opening", "on_handle", "tilt_deg", "face", "coc_z")


def task_rules(grasp: Mapping) -> dict[str, bool]:
    """For every task of :data:`TASKS`, whether the executed grasp ``grasp`` passes the task's
    rule of the module docstring: stable, the category one :data:`AFFORDS` allows, and the rule's
    conditions on the grasp."""
    missing = [k for k in _REQUIRED if k not in grasp]
    if missing:
        raise ValueError(f"grasp lacks the fields {missing} the task rules read")
    cat = grasp["category"]
    covers, handle = bool(grasp["covers_opening"]), bool(grasp["on_handle"])
    rules = {
        "hand-over": float(grasp["fvol"]) >= 0.5 and not covers and not handle,
        "pouring": not covers and float(grasp["tilt_deg"]) <= 20.0 and grasp["face"] != "top",
        "dishwashing": not covers and float(grasp["coc_z"]) <= 0.0,
        "playing": True,
        "tool-use": handle,
    }
    lifted = bool(grasp["lifted"])
    return {t: lifted and rules[t] and (AFFORDS[t] is None or cat in AFFORDS[t]) for t in TASKS}


def task_labels(grasp: Mapping) -> tuple[str, ...]:
    """The tasks (in :data:`TASKS` order) the executed grasp ``grasp`` suits, by the module's rules."""
    return tuple(t for t, ok in task_rules(grasp).items() if ok)


def cases(grasps: pd.DataFrame) -> pd.DataFrame:
    """The database cases: one row per (grasp, task it suits), with a ``task`` column first."""
    rows = []
    for _, g in grasps.iterrows():
        for t in task_labels(g):
            rows.append({"task": t, **g.to_dict()})
    cols = ["task"] + list(grasps.columns)
    return pd.DataFrame(rows, columns=cols).reset_index(drop=True)
