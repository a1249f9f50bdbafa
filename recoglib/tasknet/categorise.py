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

:func:`scene_confidences` describes each scene object as the table-top pipeline segmented it in
the scene's camera image (its RGB pixels under the object's mask, its cloud, the camera centre)
and returns the categoriser's integrated supports ``S``, one row per object over
:data:`~recoglib.tasknet.models.TASKNET_CATEGORIES`: the scalar ``C`` of each row is eq. 1's
margin on their logarithms (:func:`recoglib.tasknet.transfer.margin_confidence`), and the row itself
is what the vector variant, not the paper's, weighs (:func:`recoglib.tasknet.transfer.grasp_order_vector`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recoglib.cues import CategoriserParams, ViewParams, fit_categoriser, load_cue_catalogue
from recoglib.tasknet.models import TASKNET_CATEGORIES
from recoglib.tasknet.scenes import Scene

__all__ = ["TaskCategoriserParams", "scene_confidences", "task_categoriser"]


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


def task_categoriser(params: TaskCategoriserParams = TaskCategoriserParams()):
    """The cue-integration categoriser trained on the seven task categories (module docstring);
    cached on disk."""
    objects = [o for o in load_cue_catalogue() if o.category in TASKNET_CATEGORIES]
    missing = sorted(set(TASKNET_CATEGORIES) - {o.category for o in objects})
    if missing:
        raise ValueError(f"the cue catalogue has no objects of the categories {missing}")

    def pick(instances):
        return [o for o in objects if o.instance in instances]

    cat_params = CategoriserParams(views=ViewParams(n_views=params.n_views))
    return fit_categoriser(pick(params.train), pick(params.val_single), pick(params.val_integration), params=cat_params)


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
