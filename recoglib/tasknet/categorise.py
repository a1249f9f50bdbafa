"""The categoriser's confidence ``C`` in the grasp order (Madry et al. 2012, Sec. IV-E; chapter 8).

The paper ranks a scene's objects for a task by ``P(obcl, task) x C``
(:func:`recoglib.tasknet.transfer.grasp_order`), with ``C`` the object categorisation confidence
of its eq. 1: one number per object. Here it comes from the cue-integration chapter's
categoriser, :class:`recoglib.cues.CueCategoriser` (the single-cue chi-square SVMs of
opponentSIFT, HoG and FPFH fused by eq. 2's weighted product: one of the two integrations tied
best on counts of test views right in that chapter's v1 world, whose objects and sensing this
categoriser is taught in), trained small
so that the chapter stays within its time budget: on the cue-integration catalogue's objects of
the seven task categories only (:data:`recoglib.tasknet.models.TASKNET_CATEGORIES`), a few instances
per category for each role of that chapter's protocol (training, single-cue validation,
integration validation; :class:`TaskCategoriserParams`), each seen in a few views, and cached
on disk by :func:`recoglib.cues.fit_categoriser`. The catalogue's objects are other shapes than
the scene's (another seed), so the scene objects are new to the categoriser.

Its first stage is stored (``python -m recoglib.tasknet.reproduce --stage categoriser``,
:func:`categoriser_tables`): the vocabularies fitted on the training views and the word counts of
every view (:data:`CATEGORISER_TABLES`, the form chapter 8 stores its encodings in, their manifests
recording :func:`categoriser_manifest_params`). :func:`task_categoriser` fits the categoriser on
them when they are stored for its parameters -- the same categoriser, bit for bit, as the one fitted
on the rendered views (:func:`recoglib.cues.categoriser_from_encodings`) -- and chapter 9 renders,
describes and encodes the views of :data:`LIVE_CATEGORISER_OBJECTS` live
(:func:`live_categoriser_rows`) to check them against the stored counts.

:func:`scene_confidences` describes each scene object as the table-top pipeline segmented it in
the scene's camera image (its RGB pixels under the object's mask, its cloud, the camera centre)
and returns the categoriser's integrated supports ``S``, one row per object over
:data:`~recoglib.tasknet.models.TASKNET_CATEGORIES`: the scalar ``C`` of each row is eq. 1's
margin on their logarithms (:func:`recoglib.tasknet.transfer.margin_confidence`), and the row itself
is what the vector variant, not the paper's, weighs (:func:`recoglib.tasknet.transfer.grasp_order_vector`).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from recoglib.cues import (
    CategoriserParams,
    ViewParams,
    encode_database,
    encodings_from_tables,
    encodings_tables,
    fit_categoriser,
    load_cue_catalogue,
    object_views,
)
from recoglib.cues.categoriser import categoriser_encodings, categoriser_from_encodings
from recoglib.results import load_results_for
from recoglib.tasknet.models import TASKNET_CATEGORIES
from recoglib.tasknet.scenes import Scene

__all__ = [
    "CATEGORISER_TABLES",
    "LIVE_CATEGORISER_OBJECTS",
    "TaskCategoriserParams",
    "categoriser_manifest_params",
    "categoriser_tables",
    "live_categoriser_rows",
    "scene_confidences",
    "task_categoriser",
]

#: The stored first stage of :func:`task_categoriser` and the keys of their rows.
CATEGORISER_TABLES = {
    "tasknet_vocabularies": ("repetition", "descriptor", "word"),
    "tasknet_encodings": ("repetition", "object", "view", "descriptor"),
}
#: The training objects whose views chapter 9 renders, describes and encodes live (one of a
#: container category, one of a tool) to check them against the stored word counts.
LIVE_CATEGORISER_OBJECTS = ("mug_00", "screwdriver_01")


@dataclass(frozen=True)
class TaskCategoriserParams:
    """How the small categoriser of :func:`task_categoriser` is trained.

    - ``train``, ``val_single``, ``val_integration``: instance numbers (of the cue catalogue's
      ten per category) whose objects play each role, for every one of the seven categories;
    - ``n_views``: views per object, ``360 / n_views`` deg apart (chapter 8 uses 16).
    """

    train: tuple[int, ...] = (0, 1)
    val_single: tuple[int, ...] = (2,)
    val_integration: tuple[int, ...] = (3,)
    n_views: int = 4

    def __post_init__(self):
        groups = (self.train, self.val_single, self.val_integration)
        if any(not g for g in groups):
            raise ValueError("every role needs at least one instance, got an empty one")
        flat = [k for g in groups for k in g]
        if len(set(flat)) != len(flat) or not all(0 <= k < 10 for k in flat):
            raise ValueError(f"instances must be distinct numbers in [0, 10), got {flat}")
        if self.n_views < 1:
            raise ValueError(f"n_views must be at least 1, got {self.n_views}")


def _roles(params: TaskCategoriserParams) -> tuple[list, list, list]:
    """The catalogue objects of the seven categories in each role: ``(train, val_single, val_integration)``."""
    if not isinstance(params, TaskCategoriserParams):
        raise ValueError(f"params must be a TaskCategoriserParams, got {type(params).__name__}")
    objects = [o for o in load_cue_catalogue() if o.category in TASKNET_CATEGORIES]
    missing = sorted(set(TASKNET_CATEGORIES) - {o.category for o in objects})
    if missing:
        raise ValueError(f"the cue catalogue has no objects of the categories {missing}")

    def pick(instances):
        return [o for o in objects if o.instance in instances]

    return pick(params.train), pick(params.val_single), pick(params.val_integration)


def _cue_params(params: TaskCategoriserParams) -> CategoriserParams:
    return CategoriserParams(views=ViewParams(n_views=params.n_views))


def categoriser_manifest_params(params: TaskCategoriserParams = TaskCategoriserParams()) -> dict:
    """What the stored tables of :data:`CATEGORISER_TABLES` depend on, as their manifests record it:
    the roles and views (``params``) and the cue categoriser's parameters."""
    out = {"task_categoriser": asdict(params), "categoriser": asdict(_cue_params(params))}
    return json.loads(json.dumps(out, default=repr))


def categoriser_tables(params: TaskCategoriserParams = TaskCategoriserParams()) -> dict[str, pd.DataFrame]:
    """The tables of :data:`CATEGORISER_TABLES`, computed from the rendered views (what ``python -m
    recoglib.tasknet.reproduce --stage categoriser`` stores): the vocabularies and every view's word
    counts (:func:`recoglib.cues.categoriser_encodings`, :func:`recoglib.cues.encodings_tables`)."""
    counts, vocabularies = encodings_tables(categoriser_encodings(*_roles(params), params=_cue_params(params)))
    return {"tasknet_vocabularies": vocabularies, "tasknet_encodings": counts}


def task_categoriser(params: TaskCategoriserParams = TaskCategoriserParams(), stored: bool | None = None):
    """The cue-integration categoriser trained on the seven task categories (module docstring):
    fitted on the stored first stage (``stored=True``; None, the default: when it is stored for
    ``params``) or on the rendered views (``stored=False``, or None without them; cached on disk).
    The two are the same categoriser, bit for bit."""
    if stored not in (None, True, False):
        raise ValueError(f"stored must be True, False or None, got {stored!r}")
    roles, cue_params = _roles(params), _cue_params(params)
    tables = None
    if stored is not False:
        command = "python -m recoglib.tasknet.reproduce --stage categoriser"
        want = categoriser_manifest_params(params)
        tables = load_results_for(CATEGORISER_TABLES, want, command, required=stored is True)
    if tables is None:
        return fit_categoriser(*roles, params=cue_params)
    objects = [o for role in roles for o in role]
    enc = encodings_from_tables(tables["tasknet_encodings"], tables["tasknet_vocabularies"], objects)
    return categoriser_from_encodings(enc, *roles, params=cue_params)


def live_categoriser_rows(categoriser, params: TaskCategoriserParams = TaskCategoriserParams()) -> pd.DataFrame:
    """The word counts of the views of :data:`LIVE_CATEGORISER_OBJECTS`, rendered, segmented and
    described now and encoded with ``categoriser``'s vocabularies, as rows of the stored
    ``tasknet_encodings`` (to check with :func:`recoglib.results.assert_matches_stored`)."""
    by_name = {o.name: o for role in _roles(params) for o in role}
    missing = [n for n in LIVE_CATEGORISER_OBJECTS if n not in by_name]
    if missing:
        raise ValueError(f"LIVE_CATEGORISER_OBJECTS {missing} are not objects of the categoriser's roles")
    views = _cue_params(params).views
    database = {n: object_views(by_name[n], views) for n in LIVE_CATEGORISER_OBJECTS}
    vocabs = dict(zip(categoriser.cues, categoriser.vocabularies))
    return encodings_tables(encode_database(database, vocabs, 0))[0]


def scene_confidences(scene: Scene, categoriser) -> tuple[np.ndarray, list]:
    """The categoriser's integrated supports ``S`` of every object of ``scene`` (n x 7, in
    :data:`~recoglib.tasknet.models.TASKNET_CATEGORIES` order; zero for a category it was not taught;
    eq. 1's scalar ``C`` of a row: :func:`recoglib.tasknet.transfer.margin_confidence`), and its
    answers (:class:`recoglib.cues.CandidateCategory`, one per object)."""
    if len(scene.masks) != len(scene.clouds):
        raise ValueError(f"the scene has {len(scene.clouds)} clouds but {len(scene.masks)} masks")
    viewpoint = np.asarray(scene.T_world_cam)[:3, 3]
    answers = [categoriser.categorise(scene.rgb, m, c, viewpoint) for m, c in zip(scene.masks, scene.clouds)]
    C = np.array([[a.support.get(c, 0.0) for c in TASKNET_CATEGORIES] for a in answers])
    return C, answers
