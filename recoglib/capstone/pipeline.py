"""The capstone's steps (chapter 10): look, categorise, learn what is unknown, serve a request.

1. :func:`look_and_recognise` -- the arm carries the eye-in-hand camera to a look pose and the left image is
   taken (:func:`recoglib.scenes.look`: from the arm's rest posture, the free camera where the arm
   cannot reach, ``out_of_reach`` recorded); it is segmented by the table-top pipeline and its
   candidates matched to the table's objects by the one rule of :func:`recoglib.scenes.candidates`
   (the optimal IoU assignment, a match at IoU 0.5 or more; an unmatched candidate is no object
   to the simulator and the teacher). Every candidate is categorised by the integrated categoriser
   of chapter 8 (:meth:`recoglib.cues.CueCategoriser.categorise`, with its confidence and reject
   option) and gets V4's shape class from its silhouette (chapter 2): its depth mask re-cut by
   colour (:func:`recoglib.tabletop.candidate_outlines`,
   :attr:`recoglib.capstone.CapstoneSceneParams.outline`). A candidate whose shape V4 cannot tell
   from the look gets chapter 2's exploratory looks, aimed at it (:func:`explore_shape`,
   ``PipelineParams.v4_exploration``).
2. :func:`resolve_unknowns` -- a candidate the categoriser rejects is *unknown*. The robot asks
   only about what it rejects: on the first look the simulated teacher names its category (the
   teacher knows what the object is: here the simulator's label of the object the candidate is)
   and the open-ended memory of chapter 6 (:class:`recoglib.openended.OpenEndedRecogniser`) learns
   its spin images under that name on the spot. On a later look a rejected candidate is first
   asked of that memory (eq. 7's unknown rule with its threshold CT); the teacher is called only
   when the memory does not know it. Before either, a later look finds the earlier look's objects
   again (:func:`match_looks`: the one-to-one pairing of least summed distance between places, within
   ``recall_radius`` and D1-D3 within ``dimension_tolerance``, the memories' rule) and an object
   found again keeps the teacher's name for it, or, when this look's categoriser rejects it, any
   name the earlier look gave it (``PipelineParams.reidentify``; chosen on the validation tables,
   :func:`validation_relabelling`, not on the episodes). Every call is counted; with
   ``PipelineParams.teacher=False`` there is no teacher, and a rejected candidate the memory does
   not know stays unknown.
3. :func:`serve_request` -- a request the robot has served before in the episode (the third, which
   repeats the first) goes first to the object that served it: the robot remembers, of every
   request it served, the object's category, place and dimensions (a :class:`ServedObject`), and
   the candidate of this look nearest that place (the ``"nearest_point"`` policy of
   :func:`recoglib.scenes.select`, within ``recall_radius``) whose D1-D3 agree within
   ``dimension_tolerance`` is chosen, under the remembered category
   (``PipelineParams.remember_served``; the choice is marked ``remembered``). Otherwise the task
   network of chapter 9 ranks the candidates for the task by
   the paper's ``P(obcl, task) . C`` (:func:`recoglib.tasknet.transfer.grasp_order`; on a later
   look weighted by the chance that the candidate is an object at all, which is higher for one
   found again from the earlier look: ``PipelineParams.object_rates``) and the best
   is chosen (the ``"highest_score"`` selection policy of :func:`recoglib.scenes.select`, the
   first on a tie), ``obcl`` the category the robot believes a candidate is and ``C`` the
   scalar confidence of eq. 1: for an accepted candidate the categoriser's confidence (its margin
   in nats), for a taught category
   the memory or the teacher named the categoriser's reject threshold (the robot trusts a label
   it was given as much as the least sure answer of its own it acts on), and a category the task
   network does not know has ``P = 0``. ``PipelineParams.confidence="vector"`` is the variant of
   :func:`recoglib.tasknet.transfer.grasp_order_vector`: eq. 2's support vector of an accepted
   candidate, the one-hot vector of a named one. The task is served only if the best
   candidate's category has ``P(obcl | task)`` at least ``PipelineParams.min_affordance``.
   The best candidate's grasp is the database grasp of highest ``P(pos, dir | obcl, task)``
   (:func:`recoglib.tasknet.taskgrasp.choose_grasp`: a tie goes to the first candidate), where
   the task needs a container's opening (hand-over, pouring, dishwashing) of those whose hand, planned on
   the grasp's target at the object's size, keeps the opening free (the opening rule,
   ``PipelineParams.opening``, :mod:`recoglib.tasknet.opening`; a grasp over the opening only
   when every candidate is), transferred to the object's size (its
   cloud's minimum bounding sphere) and executed by the PA10 and BarrettHand; a grasp whose plan
   finds it out of the arm's reach gives way to the next in that order
   (``PipelineParams.next_reachable``), and so does one that did not hold the object, up to
   three grasps made (``PipelineParams.grasp_attempts``)
   (:func:`recoglib.tasknet.taskgrasp.execute_choice`: the object alone at the grasping spot, as in
   chapter 9) and judged (:func:`recoglib.tasknet.taskgrasp.task_success`). Before it, the
   episodic memory of chapter 5 (:class:`recoglib.loc.recall.EpisodicMemory`) is asked for this
   very object: an encounter of the category stored within ``recall_radius`` of where the
   candidate stands whose dimensions D1-D3 (the LOC features, from the cloud) agree within
   ``dimension_tolerance`` -- then its weight is known before the grasp and the grip is set
   from it (:func:`recoglib.loc.recall.grip_force`). Otherwise the object is weighed where it
   stands in the scene (the rig's default approach, then the other kind when every approach of the
   first is out of reach among the neighbours, ``PipelineParams.weighing_approach``; after a grasp
   that lifted nothing, again, up to three grasps made, ``PipelineParams.weighing_attempts``): grasped, lifted
   and read by the wrist sensor with the noise of chapter
   4 (:func:`recoglib.weight.sensor_noise`, Robotiq FT 300), and the encounter (category,
   dimensions and weight, place) is stored. A request is served only when the task grasp serves
   the task and the object came off the table: a weighing grasp that fails among the neighbours
   loses it (``weighing_failed``), and only a served request is remembered (:class:`ServedObject`).
   The grasps act on the object the chosen candidate's cloud lies on: its match, or, for a
   candidate matched to none, the object holding more than half of its pixels
   (:attr:`recoglib.scenes.Candidate.majority`: half of an object the segmentation split in two
   is that object to the hand); a cluster on no object (the table's edge, the background) is a
   spurious choice, whose grasp closes on nothing. After a failure the robot senses
   (:data:`SENSED_FAILURES`: the spurious cluster's empty grasp, no task grasp that held, no
   weighing grasp that lifted), it takes the next candidate of the grasp order that it believes
   affords the task, up to three candidates (``PipelineParams.candidate_attempts``); when every
   one tried fails so, the request is told by the first, the robot's own choice. When the robot
   believes no candidate of the look affords the task, it looks again before it gives up
   (:func:`search_and_serve`, ``PipelineParams.search``: chapter 2's stated moves from the look's
   pose; the teacher is not asked about what those looks show).

Failures carry the reason codes of :data:`CAPSTONE_FAILURES`, and a look that cannot be made
those of the shared steps: ``out_of_reach`` (:data:`recoglib.sim.kinematics.REACH_FAILURES`, the
arm cannot take the look pose) and ``no_table_plane`` (:data:`recoglib.tabletop.TABLETOP_FAILURES`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd
from scipy.optimize import linear_sum_assignment

from recoglib.capstone.robot import RobotKnowledge, measured_curvedness, validation_looks
from recoglib.capstone.scene import CapstoneSceneParams, CapstoneTable
from recoglib.cues import CandidateCategory
from recoglib.evaluation import UNKNOWN
from recoglib.failures import Failure, register_codes
from recoglib.loc import grip_force
from recoglib.openended import OpenEndedRecogniser, SpinImageParams, describe_view
from recoglib.scenes import SceneCamera, SceneCandidates, capture, select
from recoglib.scenes import candidates as scene_candidates
from recoglib.scenes import look as scene_look
from recoglib.sim.kinematics import REACH_FAILURES
from recoglib.sim.scene import TABLE, TableSpec
from recoglib.tabletop import ColourRefinement, TabletopParams, candidate_outlines
from recoglib.tasknet import (
    AFFORDS,
    TASKNET_CATEGORIES,
    GraspModel,
    OpeningRule,
    box_decomposition,
    execute_choice,
    filter_cloud,
    grasp_order,
    grasp_order_vector,
    minimum_bounding_sphere,
    ranked_grasps,
    surface_samples,
    task_success,
    transfer_candidates,
)
from recoglib.v4 import ExplorationPolicy
from recoglib.validation import count
from recoglib.views import Viewpoint
from recoglib.weight import ROBOTIQ_FT300, other_approach_kind, sensor_noise

__all__ = [
    "CAPSTONE_FAILURES",
    "LOOK_CHANGES_NAME",
    "dimension_tolerance_rule",
    "look_pose_changes",
    "RELABELLING_NAME",
    "object_rates_rule",
    "validation_relabelling",
    "CapstoneCandidate",
    "PipelineParams",
    "RequestOutcome",
    "ServedObject",
    "CapstoneLook",
    "served_candidate",
    "grasp_model_of",
    "grasp_scores",
    "look_and_recognise",
    "explore_shape",
    "TableAsSet",
    "dimensions_agree",
    "match_looks",
    "resolve_unknowns",
    "serve_request",
    "search_and_serve",
]

CAPSTONE_FAILURES = register_codes(
    "capstone",
    {
        "no_task_object": "no candidate is believed to be of a category that affords the task",
        "spurious_choice": "the chosen candidate is not one of the objects on the table (a spurious cluster)",
        "task_grasp_failed": "the task grasp did not lift and hold the object",
        "task_failed": "the object was lifted, but not in a way that serves the task",
        "weighing_failed": "the weighing grasp in the scene failed (the rig's grasp code is in the details)",
    },
)
"""Reason codes of the capstone's steps (registered in :mod:`recoglib.failures`)."""


@dataclass(frozen=True)
class PipelineParams:
    """Parameters of the steps.

    - ``min_iou``: a candidate counts as having found its object when their IoU is at least this.
    - ``spin_images``: the open-ended memory's view descriptor (a keypoint voxel of 2 cm and a 5 cm
      support: table-top objects are 6-30 cm, smaller than the paper's restaurant objects).
    - ``classification_threshold``: CT of eq. 7 in the open-ended memory.
    - ``recall_radius``: how far (m) from a stored encounter's place an object may stand to be that object.
    - ``dimension_tolerance``: how far (m) each of D1-D3 may differ from the stored encounter's (the
      extents of a cloud seen from another pose differ by centimetres: its hidden side changes).
      Chosen on the validation tables, not on the episodes (:func:`look_pose_changes`,
      :func:`dimension_tolerance_rule`): the 95th percentile of one object's largest change of
      D1-D3 between the two look poses, rounded up to the centimetre (0.09 m, on the 74 objects of
      both validation seeds' tables found from both poses; the 4 cm used before would take 13 of
      them for other objects).
    - ``min_affordance``: the least ``P(obcl | task)`` the chosen candidate's category needs (below it
      the robot says no object on the table serves the task).
    - ``confidence``: ``"scalar"`` (the paper's eq. 1 ``C`` in the grasp order) or ``"vector"`` (the
      variant with eq. 2's supports; module docstring).
    - ``teacher``: whether a teacher answers the robot's questions about rejected candidates.
    - ``first_task``: the first request's task (the second request is another, seeded, and the third repeats the first).
    - ``remember_served``: whether a repeated request goes first to the object that served it
      (module docstring, step 3); False for the robot that ranks the candidates afresh every time.
    - ``opening``: the opening rule of the task grasp (:class:`recoglib.tasknet.OpeningRule`: for
      hand-over, pouring and dishwashing a grasp whose planned hand lies over the container's opening is
      ranked after those that keep it free; module docstring, step 3), or None for the network's
      answer alone.
    - ``reidentify``: whether a later look first finds the earlier look's objects among its
      candidates by place and D1-D3 (:func:`match_looks`, the memories' rule with ``recall_radius``
      and ``dimension_tolerance``) and keeps what was said of them: the teacher's name of an
      object, and any known name of an object this look's categoriser rejects (module docstring,
      step 2); False for the robot that asks the open-ended memory about every rejected candidate.
    - ``object_rates``: ``(found again, not found again)``: the share of a later look's candidates
      that are objects of the table (not spurious clusters), of those found again from the earlier
      look and of the others. On a later look, the grasp order's ``P(obcl, task) . C`` of each
      candidate is weighted by the share of its kind: the chance that it is an object at all.
      Fitted on the validation tables, not on the episodes (:func:`object_rates_rule` on
      :func:`validation_relabelling`: 72 of the 89 candidates found again are objects, 10 of the 87
      others). None: unweighted (the first look is never weighted).
    - ``next_reachable``: whether a task grasp the arm cannot reach at the grasping spot (its plan
      fails with a reach code, :data:`recoglib.sim.kinematics.REACH_FAILURES`, before the arm
      moves) gives way to the next in the grasp order (:func:`recoglib.tasknet.ranked_grasps`);
      False for the robot that stops at the network's first choice.
    - ``grasp_attempts``: how many grasps of the grasp order the arm makes at the grasping spot
      for one request: after a grasp that did not hold the object (the wrist sensor reads no load,
      the hand closed on empty air, the object slipped: any failed lift of
      :func:`recoglib.tasknet.taskgrasp.execute_choice`), the next in the order; a plan out of reach
      is not a grasp made. 3, as chapter 4's weighing (:func:`recoglib.weight.weigh_object`'s
      ``max_attempts``); 1 for the robot that stops at its first grasp.
    - ``v4_exploration``: the exploratory moves of chapter 2 (:class:`recoglib.v4.ExplorationPolicy`,
      its stated sequence: the elevation up to 20 deg a move closer to 40 deg, the azimuth swung +20,
      -20, +40 deg, at most three moves) for a candidate whose shape V4 cannot tell from a look (its answer
      ``"unclassified"``, or an outline it cannot trace: cut by the image border, too small): the
      arm camera looks again at the candidate's place from the next viewpoint until V4 answers
      (:func:`explore_shape`); None for the robot that keeps the look's answer.
    - ``weighing_approach``: how the weighing grasp in the scene is approached
      (:meth:`recoglib.sim.rig.Rig.grasp_lift_weigh`): ``"any"`` -- the rig's default kind (from
      the side for a tall object, else from the top), then the other when every approach of the
      first is out of reach or touches a neighbour; None for the default kind alone.
    - ``weighing_attempts``: how many weighing grasps the arm makes in the scene for one request:
      after a grasp that did not lift the object, the next comes from the other approach kind,
      chapter 4's retry (:func:`recoglib.weight.other_approach_kind`), or the same kind again when
      the other is out of reach among the neighbours (the rig's ``"any"`` approach takes the
      other kind only when the first is blocked, so it mostly is); a plan out of reach is not a
      grasp made. 3, as chapter 4's :func:`recoglib.weight.weigh_object` (``max_attempts``); 1
      for the robot that weighs once.
    - ``candidate_attempts``: how many candidates the robot tries for one request: after a failure
      it senses with the chosen one (:data:`SENSED_FAILURES`: a spurious cluster's grasp closes on
      nothing, no task grasp held it, no weighing grasp lifted it), the next of the grasp order that
      it believes affords the task. 3, as the grasps; 1 for the robot that stays with its first
      choice.
    - ``search``: the looks the robot takes of the table when it believes no candidate of the
      look affords the task (:func:`search_and_serve`): chapter 2's stated moves
      (:class:`recoglib.v4.ExplorationPolicy`, as ``v4_exploration``) from the look's pose, aimed
      where the look is; None for the robot that gives up at once.
    """

    min_iou: float = 0.5
    spin_images: SpinImageParams = field(default_factory=lambda: SpinImageParams(voxel_size=0.02, support_length=0.05))
    classification_threshold: float = 1.0
    recall_radius: float = 0.06
    dimension_tolerance: float = 0.09
    min_affordance: float = 0.02
    confidence: str = "scalar"
    teacher: bool = True
    first_task: str = "pouring"
    opening: OpeningRule | None = OpeningRule()
    remember_served: bool = True
    reidentify: bool = True
    next_reachable: bool = True
    object_rates: tuple[float, float] | None = (0.809, 0.115)
    weighing_approach: str | None = "any"
    grasp_attempts: int = 3
    weighing_attempts: int = 3
    candidate_attempts: int = 3
    search: ExplorationPolicy | None = field(default_factory=ExplorationPolicy)
    v4_exploration: ExplorationPolicy | None = field(default_factory=ExplorationPolicy)

    def __post_init__(self):
        if self.search is not None and not isinstance(self.search, ExplorationPolicy):
            raise ValueError(
                f"search must be a recoglib.v4.ExplorationPolicy or None, got {type(self.search).__name__}"
            )
        if self.v4_exploration is not None and not isinstance(self.v4_exploration, ExplorationPolicy):
            raise ValueError(
                "v4_exploration must be a recoglib.v4.ExplorationPolicy or None, got "
                f"{type(self.v4_exploration).__name__}"
            )
        for name in ("grasp_attempts", "weighing_attempts", "candidate_attempts"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{name} must be a whole number of attempts, at least 1, got {v!r}")
        if self.weighing_approach not in (None, "any"):
            raise ValueError(f"weighing_approach must be 'any' or None, got {self.weighing_approach!r}")
        if self.opening is not None and not isinstance(self.opening, OpeningRule):
            raise ValueError(f"opening must be an OpeningRule or None, got {type(self.opening).__name__}")
        if self.object_rates is not None:
            rates = tuple(self.object_rates)
            if len(rates) != 2 or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and 0.0 <= float(v) <= 1.0 for v in rates
            ):
                raise ValueError(
                    f"object_rates must be two shares in [0, 1] (found again, not found again) or None, "
                    f"got {self.object_rates!r}"
                )
        if self.confidence not in ("scalar", "vector"):
            raise ValueError(f"confidence must be 'scalar' or 'vector', got {self.confidence!r}")
        if not 0.0 <= float(self.min_affordance) < 1.0:
            raise ValueError(f"min_affordance must be a probability in [0, 1), got {self.min_affordance}")


@dataclass(frozen=True)
class CapstoneCandidate:
    """One candidate of a look and what the robot made of it.

    - ``index``: the candidate's number in the segmentation; ``mask`` (H x W) and ``points`` (N x 3, world).
    - ``body``, ``name``, ``truth``: the object it is paired with (None for a spurious cluster) and its
      true category, known to the simulator and the teacher only.
    - ``iou``: the pair's intersection over union.
    - ``where``: the cloud's centroid on the table (m, x and y); ``dims``: D1-D3, its extents along the world
      axes, largest first (m).
    - ``answer``: the categoriser's answer; ``shape``: V4's class from the silhouette, ``curvedness`` its index;
      ``shape_moves``: the exploratory looks made for the shape (:func:`explore_shape`; 0 when
      the look's own silhouette told it, or without ``PipelineParams.v4_exploration``), and
      ``look_shape`` V4's answer from the look's own silhouette, before any exploration.
    - ``label``: what the robot believes it is after this look; ``source``: who said so
      (``"categoriser"``, ``"memory"``, ``"teacher"``, ``"earlier look"`` for an object found
      again whose name an earlier look gave (:func:`match_looks`), or ``"served"`` for the object
      a repeated request was served with before: :class:`ServedObject`).
    - ``found_again``: on a later look, whether it was found again from the earlier look
      (:func:`match_looks`); None on the first look or without ``PipelineParams.reidentify``.
    """

    index: int
    mask: np.ndarray = field(repr=False)
    points: np.ndarray = field(repr=False)
    body: int | None
    name: str | None
    truth: str | None
    iou: float
    where: tuple[float, float]
    dims: tuple[float, float, float]
    answer: CandidateCategory
    shape: str
    curvedness: float
    label: str = UNKNOWN
    source: str = ""
    found_again: bool | None = None
    shape_moves: int = 0
    look_shape: str = ""


@dataclass(frozen=True)
class CapstoneLook:
    """One look: the camera ``image``, the ``segmentation``, its ``scores`` (one row per object on
    the table, in the table's order: :attr:`recoglib.scenes.SceneCandidates.objects`) and the
    ``candidates``; ``failure``: ``no_table_plane`` when no table was found, ``out_of_reach``
    when the free camera took the look, else None; ``found``: the
    :class:`recoglib.scenes.SceneCandidates` the candidates were made of (one to one, same order)."""

    pose: tuple[float, float, float]
    image: object = field(repr=False)
    segmentation: object = field(repr=False)
    scores: list[dict]
    candidates: list[CapstoneCandidate]
    failure: Failure | None = None
    found: SceneCandidates | None = field(default=None, repr=False)


def cloud_dimensions(points: np.ndarray) -> np.ndarray:
    """D1-D3 of a candidate's cloud (N x 3, world frame, m): its extents along the world axes,
    largest first, as the memories compare them (:func:`served_candidate`, the episodic recall)."""
    return np.sort(np.ptp(np.asarray(points), axis=0))[::-1]


def dimensions_agree(a, b, params: PipelineParams) -> np.ndarray:
    """Whether D1-D3 ``a`` and ``b`` (m; ``(..., 3)`` arrays, broadcast against each other) are one
    object's as the memories judge it: every one of the three within ``params.dimension_tolerance``
    (:func:`served_candidate`, the episodic recall of step 3, :func:`match_looks`)."""
    return np.all(
        np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)) <= params.dimension_tolerance, axis=-1
    )


def _capstone_candidate(
    cand, obj, body, answer: CandidateCategory, shape: str, curvedness: float, shape_moves: int = 0
) -> CapstoneCandidate:
    """The :class:`CapstoneCandidate` of a :class:`recoglib.scenes.Candidate` paired with ``obj``
    (its catalogue object, None for a spurious cluster; ``body`` its body id), as step 1 leaves it."""
    return CapstoneCandidate(
        index=cand.index,
        mask=cand.mask,
        points=cand.points,
        body=body,
        name=None if obj is None else obj.name,
        truth=None if obj is None else obj.category,
        iou=float(cand.iou),
        where=(float(cand.centroid[0]), float(cand.centroid[1])),
        dims=tuple(float(v) for v in cloud_dimensions(cand.points)),
        answer=answer,
        shape=shape,
        curvedness=curvedness,
        label=answer.label,
        source="categoriser" if not answer.rejected else "",
        shape_moves=int(shape_moves),
        look_shape=shape,
    )


def _v4_answer(mask, knowledge: RobotKnowledge) -> tuple[str, float]:
    """V4's answer and curvedness index for a candidate's silhouette ``mask`` (H x W bool);
    ``"unclassified"`` and NaN for an outline V4 cannot trace (cut by the image border, too small)."""
    c, failed = measured_curvedness(mask)
    if failed:
        return UNKNOWN, c
    return str(knowledge.v4.predict([c])[0]), c


def _silhouette(found: SceneCandidates, image, cand, outline) -> np.ndarray:
    """The silhouette V4 reads for candidate ``cand`` of ``found``: its depth mask re-cut by colour
    with ``outline`` (:func:`recoglib.tabletop.candidate_outlines`), the mask itself with None."""
    if outline is None:
        return cand.mask
    return candidate_outlines(found.segmentation, image, outline) == cand.index


@dataclass
class TableAsSet:
    """An ``observe(camera, seed)`` for :func:`explore_shape`: the look from ``camera`` of
    ``table`` as it was set (:func:`recoglib.scenes.capture` on ``params.table``: a fresh
    simulation of the same table, cached), not of a running episode's world, whose objects the
    looks' settling steps would move on (:func:`recoglib.capstone.run_episode`). Every look it
    takes is kept in ``looks``, in order."""

    table: CapstoneTable
    params: CapstoneSceneParams = field(default_factory=CapstoneSceneParams)
    looks: list = field(default_factory=list, repr=False)

    def __post_init__(self):
        if not isinstance(self.table, CapstoneTable):
            raise ValueError(f"table must be a CapstoneTable (make_scene), got {type(self.table).__name__}")

    def __call__(self, camera: SceneCamera, seed: int):
        """The :class:`recoglib.scenes.SceneLook` from ``camera`` (look seed ``seed``), kept in ``looks``."""
        look = capture(self.table.scene, camera, seed, cache_name="capstone", table=self.params.table)
        self.looks.append(look)
        return look


def explore_shape(
    observe,
    camera: SceneCamera,
    where,
    knowledge: RobotKnowledge,
    seed: int = 0,
    outline: ColourRefinement | None = None,
    params: PipelineParams = PipelineParams(),
    table: TableSpec = TABLE,
) -> tuple[str, float, int]:
    """V4's exploratory moves (chapter 2; thesis section 8.5.2: when no class reaches 70 %, look
    again from another viewpoint) for the candidate whose cloud's centroid is ``where`` (m, world
    x, y and z), seen first from ``camera``: ``(shape, curvedness, moves)``.

    The viewpoints are ``params.v4_exploration``'s (:meth:`recoglib.v4.ExplorationPolicy.viewpoints`
    from ``camera``'s azimuth and elevation) at ``camera``'s distance, aimed at ``where`` (its
    height above ``table``'s top, a place beyond the table's edge, where a spurious cluster may
    lie, brought to the edge), so the candidate stands at the image centre, whole.
    ``observe(camera, seed)`` takes each look (a :class:`recoglib.scenes.SceneLook`: the arm
    camera's, :func:`recoglib.scenes.look`, or :func:`recoglib.scenes.capture`'s; its seed drawn
    from ``seed`` and the move), which is segmented as the look is; the candidate is the one whose
    centroid lies nearest ``where`` on the table (x and y), within ``params.recall_radius``, and V4
    names its silhouette as in :func:`look_and_recognise`. It stops at the first answer that is a
    shape; a look that finds no candidate there, or whose outline V4 cannot trace, counts as
    unclassified and the next move is made. ``shape`` is ``"unclassified"`` (``curvedness`` NaN,
    or the last measured index) when every move fails; ``moves`` is the looks made."""
    policy = params.v4_exploration
    if policy is None:
        raise ValueError("params.v4_exploration is None: there is no exploration to make")
    if not isinstance(camera, SceneCamera):
        raise ValueError(f"camera must be a recoglib.scenes.SceneCamera, got {type(camera).__name__}")
    if not isinstance(table, TableSpec):
        raise ValueError(f"table must be a recoglib.sim.scene.TableSpec, got {type(table).__name__}")
    xyz = np.asarray(where, dtype=float)
    if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
        raise ValueError(f"where must be a finite world point (x, y, z) in metres, got {where!r}")
    seed = count("seed", seed, what="a seed")
    (x0, x1), (y0, y1) = table.x_range, table.y_range
    aim = (float(np.clip(xyz[0], x0, x1)), float(np.clip(xyz[1], y0, y1)))
    height = float(np.clip(xyz[2] - table.top_z, 0.0, 1.0))
    shape, c, moves = UNKNOWN, float("nan"), 0
    for k, vp in enumerate(policy.viewpoints(Viewpoint(camera.azimuth_deg, camera.elevation_deg))[1:], start=1):
        moves = k
        cam = replace(
            camera, target=aim, azimuth_deg=vp.azimuth_deg, elevation_deg=vp.elevation_deg, target_height=height
        )
        look_seed = int(np.random.SeedSequence([seed, 8, k]).generate_state(1)[0] >> 1)
        seen = observe(cam, look_seed)
        found = scene_candidates(seen, (), params=TabletopParams(), seed=look_seed)
        if found.segmentation is None or not found.candidates:
            continue
        gaps = [float(np.hypot(*(np.asarray(cd.centroid[:2]) - xyz[:2]))) for cd in found.candidates]
        j = int(np.argmin(gaps))
        if gaps[j] > params.recall_radius:
            continue
        shape, measured = _v4_answer(_silhouette(found, seen.image, found.candidates[j], outline), knowledge)
        if not math.isnan(measured):
            c = measured
        if shape != UNKNOWN:
            break
    return shape, c, moves


def look_and_recognise(
    rig,
    bodies: dict,
    camera,
    knowledge: RobotKnowledge,
    seed: int = 0,
    outline: ColourRefinement | None = None,
    params: PipelineParams = PipelineParams(),
    observe_again=None,
) -> CapstoneLook:
    """Step 1 (module docstring): look from ``camera`` (a :class:`recoglib.scenes.SceneCamera`,
    :func:`recoglib.capstone.scene_camera`) by :func:`recoglib.scenes.look`, find and match the
    candidates by :func:`recoglib.scenes.candidates`, categorise and shape-classify every
    candidate (V4 on its depth mask re-cut by colour with ``outline``,
    :attr:`recoglib.capstone.CapstoneSceneParams.outline` in the episodes; on the depth mask
    itself with None), and explore for the shape of every candidate V4 cannot tell
    (:func:`explore_shape`, with ``params.v4_exploration``; after the whole look is categorised,
    so the exploratory looks change nothing the look's other answers rest on; ``observe_again(camera,
    seed)`` takes them, by default the rig's arm camera, :func:`recoglib.scenes.look`; the episodes
    take them of the table as it was set, :func:`recoglib.capstone.run_episode`). ``bodies`` maps
    the table's body ids (in the order of its objects) to their catalogue objects."""
    if not isinstance(camera, SceneCamera):
        raise ValueError(f"camera must be a recoglib.scenes.SceneCamera, got {type(camera).__name__}")
    pose = (camera.azimuth_deg, camera.elevation_deg, camera.distance)
    seen = scene_look(rig, camera, seed, tuple(bodies))
    found = scene_candidates(seen, params=TabletopParams(), seed=seed)
    failure = found.failure or seen.failure
    if found.segmentation is None:
        return CapstoneLook(pose, seen.image, None, list(found.objects), [], failure, found)
    image, ids = seen.image, list(bodies)
    cam = image.T_world_cam[:3, 3]
    outlines = None if outline is None else candidate_outlines(found.segmentation, image, outline)
    cands = []
    for cand in found.candidates:
        answer = knowledge.categoriser.categorise(image.rgb, cand.mask, cand.points, cam)
        shape, c = _v4_answer(cand.mask if outlines is None else outlines == cand.index, knowledge)
        obj = bodies[ids[cand.object]] if cand.matched else None
        cands.append(_capstone_candidate(cand, obj, ids[cand.object] if cand.matched else None, answer, shape, c))
    unknown = [i for i, cc in enumerate(cands) if cc.shape == UNKNOWN]
    if params.v4_exploration is not None and unknown:
        if observe_again is None:

            def observe_again(cam, look_seed):
                return scene_look(rig, cam, look_seed, tuple(bodies))

        for i in unknown:
            cc = cands[i]
            centre = np.asarray(cc.points).mean(axis=0)
            shape, c, moves = explore_shape(observe_again, camera, centre, knowledge, seed, outline, params, rig.table)
            if shape == UNKNOWN and math.isnan(c):
                c = cc.curvedness
            cands[i] = replace(cc, shape=shape, curvedness=c, shape_moves=moves)
    return CapstoneLook(pose, image, found.segmentation, list(found.objects), cands, failure, found)


def match_looks(
    earlier: CapstoneLook, later: CapstoneLook, params: PipelineParams = PipelineParams()
) -> dict[int, int]:
    """Which of ``earlier``'s candidates each of ``later``'s is (positions in their ``candidates``
    lists, later -> earlier): the one-to-one assignment of least summed distance between places
    (:attr:`CapstoneCandidate.where`) among the pairs the memories' rule admits -- places within
    ``params.recall_radius`` and every one of D1-D3 within ``params.dimension_tolerance``
    (:func:`served_candidate`, the episodic recall). A candidate with no admissible partner is
    left out."""
    for name, v in (("earlier", earlier), ("later", later)):
        if not isinstance(v, CapstoneLook):
            raise ValueError(f"{name} must be a CapstoneLook, got {type(v).__name__}")
    if not earlier.candidates or not later.candidates:
        return {}
    w1 = np.array([c.where for c in earlier.candidates], dtype=float)
    w2 = np.array([c.where for c in later.candidates], dtype=float)
    d1 = np.array([c.dims for c in earlier.candidates], dtype=float)
    d2 = np.array([c.dims for c in later.candidates], dtype=float)
    dist = np.linalg.norm(w2[:, None, :] - w1[None, :, :], axis=2)
    ok = (dist <= params.recall_radius) & dimensions_agree(d2[:, None, :], d1[None, :, :], params)
    if not ok.any():
        return {}
    cost = np.where(ok, dist, 1e6)
    rows, cols = linear_sum_assignment(cost)
    return {int(r): int(c) for r, c in zip(rows, cols) if ok[r, c]}


def resolve_unknowns(
    view: CapstoneLook,
    memory: OpenEndedRecogniser,
    first: bool,
    params: PipelineParams = PipelineParams(),
    earlier: CapstoneLook | None = None,
) -> tuple[CapstoneLook, int]:
    """Step 2 (module docstring): the view with every rejected candidate labelled, and the number
    of times the teacher was asked. On the ``first`` look the teacher names every rejected
    candidate; later the memory is asked first. A spurious cluster the teacher is asked about is
    "not an object" and stays unknown. Without a teacher (``params.teacher`` false) a rejected
    candidate the memory does not know stays unknown and no call is counted.

    ``earlier``: the episode's earlier look, already resolved. With ``params.reidentify`` its
    objects are found again first (:func:`match_looks`): a candidate found again keeps the name
    the teacher gave it, or, when this look's categoriser rejects it, any name the earlier look
    gave it (source ``"earlier look"``); neither the memory nor the teacher is asked about it."""
    if earlier is not None and first:
        raise ValueError("the first look has no earlier look: pass earlier only with first=False")
    cam = view.image.T_world_cam[:3, 3] if view.image is not None else np.zeros(3)
    again = match_looks(earlier, view, params) if earlier is not None and params.reidentify else {}
    out, asked = [], 0
    for pos, c in enumerate(view.candidates):
        if earlier is not None and params.reidentify:
            c = replace(c, found_again=pos in again)
        e = earlier.candidates[again[pos]] if pos in again else None
        if e is not None and e.label != UNKNOWN and (e.source == "teacher" or c.answer.rejected):
            out.append(replace(c, label=e.label, source="earlier look"))
            continue
        desc = describe_view(c.points, params.spin_images, viewpoint=cam)
        if not c.answer.rejected:
            if first:
                memory.teach(desc, c.label)
            out.append(c)
            continue
        if not first and memory.categories:
            answer = memory.recognise(desc).label
            if answer != UNKNOWN:
                out.append(replace(c, label=str(answer), source="memory"))
                continue
        if not params.teacher:
            out.append(c)
            continue
        asked += 1
        if c.truth is None:
            out.append(replace(c, label=UNKNOWN, source="teacher"))
            continue
        memory.teach(desc, c.truth)
        out.append(replace(c, label=c.truth, source="teacher"))
    return replace(view, candidates=out), asked


def grasp_model_of(obj):
    """The task network's :class:`recoglib.tasknet.models.GraspModel` of a catalogue object (a
    :class:`recoglib.cues.CueObject`): its spec, its box decomposition, and for a mug or a bottle
    the radius of its opening, by the rule of :func:`recoglib.tasknet.models.grasp_model` (the top
    ring of the vertices within 8 cm of the main box's axis, so that a mug's handle is not taken
    for the rim), and for a screwdriver its handle box (the thickest)."""
    spec = obj.spec
    lo, hi = np.asarray(spec.local_bounds)
    centre = (lo + hi) / 2
    boxes = box_decomposition(surface_samples(spec.geometry, seed=0) - centre)
    opening = handle = None
    if obj.category in ("mug", "bottle"):
        v = np.asarray(spec.geometry.vertices) - centre
        r = np.hypot(v[:, 0] - boxes[0].centre[0], v[:, 1] - boxes[0].centre[1])
        near, r = v[r < 0.08], r[r < 0.08]
        opening = float(max(r[near[:, 2] > near[:, 2].max() - 0.004].max(), 0.005))
    if obj.category == "screwdriver" and len(boxes) > 1:
        handle = int(np.argmax([np.prod(np.sort(b.extents)[:2]) for b in boxes]))
    return GraspModel(
        spec, obj.category, int(obj.instance), 1.0, tuple(float(x) for x in hi - lo), boxes, opening, handle
    )


@dataclass(frozen=True)
class ServedObject:
    """What the robot remembers of a request it served (module docstring, step 3): the ``task``,
    the category it took the object for (``label``), where the object stood (``where``, m, table x
    and y) and its D1-D3 (``dims``, m), as the look it was chosen in saw them."""

    task: str
    label: str
    where: tuple[float, float]
    dims: tuple[float, float, float]


@dataclass(frozen=True)
class RequestOutcome:
    """One request served (module docstring, step 3).

    - ``task``; ``candidate``: the chosen candidate's index (None when none was chosen); ``believed``: the
      category the robot took it for; ``name``, ``truth``: what it is; ``affords``: whether the true
      category affords the task; ``score``: its ``P(obcl, task) . C`` (``PipelineParams.confidence``).
    - ``grasp``: the database grasp executed; ``lifted``: whether it held; ``task_success``: whether the
      request was served -- the task grasp serves the task and the object came off the table (the
      weighing grasp in the scene lifted it, or its weight was recalled and none was made);
      ``grasp_reason``: the rig's reason when the task grasp did not hold (for people; empty otherwise);
      ``task_grasps``: the grasps the arm made at the grasping spot (``PipelineParams.grasp_attempts``).
    - ``remembered``: whether the object was chosen as the one that served this task before
      (:class:`ServedObject`), not by the grasp order;
      ``recalled``: whether the episodic memory knew this very object; ``weight_before``: the weight
      known before the grasp (kg, recalled) or None; ``grip_force``: the grip set from it (N).
    - ``measured``: the weight the wrist sensor read in this request (kg) or None; ``true_mass`` (kg).
    - ``weighing``: the rig's :class:`~recoglib.sim.grasp.WeighResult` of the last weighing grasp
      (None if none was made), with the force trace; ``weighings``: the weighing grasps made
      (``PipelineParams.weighing_attempts``).
    - ``candidates_tried``: the candidates the robot tried (``PipelineParams.candidate_attempts``;
      0 when it believed none affords the task); every field above describes the one that ended
      the request (served, or failed in a way the robot does not sense), or, when every one tried
      failed as the robot senses (:data:`SENSED_FAILURES`), the first, the robot's own choice;
      ``tried_failures``: the failure code of each candidate tried, in order ("" for one served).
    - ``search_looks``: the looks :func:`search_and_serve` took for it (0 when the look it was
      served from held a candidate believed to afford the task).
    - ``failure``: why the request was not served (:data:`CAPSTONE_FAILURES`), or None.
    """

    task: str
    candidate: int | None
    believed: str | None
    name: str | None
    truth: str | None
    affords: bool
    score: float
    grasp: str | None
    lifted: bool
    task_success: bool
    recalled: bool
    weight_before: float | None
    grip_force: float | None
    measured: float | None
    true_mass: float | None
    weighing: object = field(default=None, repr=False)
    failure: Failure | None = None
    grasp_reason: str = ""
    remembered: bool = False
    task_grasps: int = 0
    weighings: int = 0
    candidates_tried: int = 1
    tried_failures: tuple[str, ...] = ()
    search_looks: int = 0

    @property
    def weight(self) -> float | None:
        """The object's weight as the robot knows it after the request (kg)."""
        return self.weight_before if self.recalled else self.measured


def grasp_scores(view: CapstoneLook, knowledge: RobotKnowledge, task: str, params: PipelineParams = PipelineParams()):
    """Step 3's order of the ``view``'s candidates for ``task`` (module docstring): indices, best
    first, and each candidate's :math:`P(obcl, task) \\cdot C`, by ``params.confidence``; on a
    later look weighted by ``params.object_rates`` (the chance that the candidate is an object)."""
    order, score = _grasp_scores(view, knowledge, task, params)
    kinds = [c.found_again for c in view.candidates]
    if params.object_rates is None or all(k is None for k in kinds):
        return order, score
    w = np.array([1.0 if k is None else params.object_rates[0 if k else 1] for k in kinds])
    score = np.asarray(score, dtype=float) * w
    return np.argsort(-score, kind="stable"), score


def _grasp_scores(view: CapstoneLook, knowledge: RobotKnowledge, task: str, params: PipelineParams):
    if params.confidence == "vector":
        C = np.zeros((len(view.candidates), len(TASKNET_CATEGORIES)))
        for i, c in enumerate(view.candidates):
            if c.source == "categoriser":
                C[i] = [c.answer.support.get(k, 0.0) for k in TASKNET_CATEGORIES]
            elif c.label in TASKNET_CATEGORIES:
                C[i, TASKNET_CATEGORIES.index(c.label)] = 1.0
        return grasp_order_vector(knowledge.net, C, task)
    named = float(knowledge.categoriser.threshold_)
    conf = [c.answer.confidence if c.source == "categoriser" else named for c in view.candidates]
    return grasp_order(knowledge.net, [c.label for c in view.candidates], conf, task)


def serve_request(
    rig,
    bodies: dict,
    view: CapstoneLook,
    knowledge: RobotKnowledge,
    task: str,
    episodic,
    params: PipelineParams = PipelineParams(),
    seed: int = 0,
    served: dict | None = None,
) -> RequestOutcome:
    """Step 3 (module docstring): choose, recall, grasp, weigh and remember, for ``task``.

    ``served``: the episode's memory of served requests (task -> :class:`ServedObject`), or None
    for none; a request of a task it holds goes first to that object (``params.remember_served``),
    and a served request is written into it."""
    empty = dict(candidate=None, believed=None, name=None, truth=None, affords=False, score=0.0, grasp=None)
    none = dict(lifted=False, task_success=False, recalled=False, weight_before=None, grip_force=None)
    if not view.candidates:
        return RequestOutcome(
            task,
            **empty,
            **none,
            measured=None,
            true_mass=None,
            failure=Failure("no_task_object", "the view has no candidate"),
            candidates_tried=0,
        )
    if view.found is None:
        raise ValueError("view must come from look(): it holds no recoglib.scenes.SceneCandidates")
    if served is not None and not isinstance(served, dict):
        raise ValueError(f"served must be a dict of task -> ServedObject or None, got {type(served).__name__}")
    remembered = served_candidate(view, (served or {}).get(task) if params.remember_served else None, params)
    if remembered is not None:
        k, label = remembered
        view = replace(
            view, candidates=[replace(c, label=label, source="served") if c.index == k else c for c in view.candidates]
        )
    order, score = grasp_scores(view, knowledge, task, params)
    best = remembered[0] if remembered is not None else select(view.found, "highest_score", scores=score).index
    p_obcl = knowledge.net.distribution("obcl", {"task": task})
    if not _believed_to_afford(view.candidates[best], score[best], p_obcl, params):
        return RequestOutcome(
            task,
            **empty,
            **none,
            measured=None,
            true_mass=None,
            failure=Failure("no_task_object", f"no candidate is believed to afford {task}"),
            candidates_tried=0,
        )
    # after a failure the robot senses, the next candidate of the grasp order believed to afford the task
    tries = [best] + [
        int(k)
        for k in order
        if int(k) != best and _believed_to_afford(view.candidates[int(k)], score[int(k)], p_obcl, params)
    ]
    outcomes = []
    for j, k in enumerate(tries[: params.candidate_attempts]):
        cand_seed = seed if j == 0 else int(np.random.SeedSequence([seed, 11, j]).generate_state(1)[0] >> 1)
        first = remembered is not None and j == 0
        outcomes.append(
            _serve_candidate(rig, bodies, view, k, knowledge, task, episodic, params, cand_seed, score[k], first)
        )
        if outcomes[-1].failure is None or outcomes[-1].failure.code not in SENSED_FAILURES:
            break
    # the candidate that ended it, or when every one tried failed as the robot senses, its first choice
    sensed = outcomes[-1].failure is not None and outcomes[-1].failure.code in SENSED_FAILURES
    out = outcomes[0] if sensed else outcomes[-1]
    if out.task_success and served is not None:
        c = view.candidates[out.candidate]
        served[task] = ServedObject(task, c.label, c.where, c.dims)
    codes = tuple("" if o.failure is None else o.failure.code for o in outcomes)
    return replace(out, candidates_tried=len(outcomes), tried_failures=codes)


#: The failures after which the robot takes the next candidate (``PipelineParams.candidate_attempts``):
#: it senses each -- the hand closes on nothing, the wrist sensor reads no load.
SENSED_FAILURES = ("spurious_choice", "task_grasp_failed", "weighing_failed")


def search_and_serve(
    rig,
    bodies: dict,
    view: CapstoneLook,
    camera: SceneCamera,
    knowledge: RobotKnowledge,
    task: str,
    episodic,
    memory: OpenEndedRecogniser,
    params: PipelineParams = PipelineParams(),
    seed: int = 0,
    served: dict | None = None,
    outline: ColourRefinement | None = None,
) -> RequestOutcome:
    """:func:`serve_request` for ``task`` from ``view`` (taken from ``camera``); when the robot
    believes no candidate of it affords the task (``no_task_object``), it looks again
    (``params.search``: the policy's moves from ``camera``'s azimuth and elevation, at its distance,
    aimed where it is aimed; each look by :func:`look_and_recognise` in the running world, without
    V4's exploration, its seed drawn from ``seed`` and the move). Each look's candidates are named
    as a later look's are (:func:`resolve_unknowns`, ``earlier=view``: the objects of ``view``
    found again keep their names, and the open-ended ``memory`` is asked about a rejected one),
    but the teacher is not asked: the robot searches on its own. The request is served from the
    first look that holds a candidate believed to afford the task. The outcome's ``search_looks``
    counts the looks taken; when none holds one, the outcome is ``view``'s."""
    if not isinstance(camera, SceneCamera):
        raise ValueError(f"camera must be a recoglib.scenes.SceneCamera, got {type(camera).__name__}")
    out = serve_request(rig, bodies, view, knowledge, task, episodic, params, seed, served)
    if params.search is None or out.failure is None or out.failure.code != "no_task_object":
        return out
    quiet = replace(params, v4_exploration=None, teacher=False)
    moves = params.search.viewpoints(Viewpoint(camera.azimuth_deg, camera.elevation_deg))[1:]
    for k, vp in enumerate(moves, start=1):
        cam = replace(camera, azimuth_deg=vp.azimuth_deg, elevation_deg=vp.elevation_deg)
        look_seed = int(np.random.SeedSequence([seed, 12, k]).generate_state(1)[0] >> 1)
        seen = look_and_recognise(rig, bodies, cam, knowledge, seed=look_seed, outline=outline, params=quiet)
        seen, _ = resolve_unknowns(seen, memory, first=False, params=quiet, earlier=view)
        got = serve_request(rig, bodies, seen, knowledge, task, episodic, params, seed, served)
        if got.failure is None or got.failure.code != "no_task_object":
            return replace(got, search_looks=k)
    return replace(out, search_looks=len(moves))


def _believed_to_afford(c: CapstoneCandidate, score: float, p_obcl: pd.Series, params) -> bool:
    """Whether the robot believes candidate ``c`` (grasp-order ``score``) affords the task whose
    ``P(obcl | task)`` is ``p_obcl``: a category of the task network, a positive score and
    ``P(obcl | task)`` of at least ``params.min_affordance``."""
    return c.label in TASKNET_CATEGORIES and score > 0 and p_obcl[c.label] >= params.min_affordance


def _serve_candidate(
    rig,
    bodies,
    view: CapstoneLook,
    k: int,
    knowledge,
    task: str,
    episodic,
    params,
    seed: int,
    score: float,
    remembered: bool,
) -> RequestOutcome:
    """Step 3 for one candidate ``k`` of ``view`` (:func:`serve_request`): recall, task grasp,
    weighing. The object grasped is the one the candidate's cloud lies on: its match, or for a
    candidate matched to none the object holding more than half of its pixels
    (:attr:`recoglib.scenes.Candidate.majority`); a cluster no object holds the most of is a
    spurious choice, whose grasp closes on nothing (not simulated: the robot senses the empty
    hand)."""
    none = dict(lifted=False, task_success=False, recalled=False, weight_before=None, grip_force=None)
    c = view.candidates[k]
    body = c.body
    if body is None and view.found.candidates[k].majority >= 0:
        body = int(view.found.objects[view.found.candidates[k].majority]["body"])
    obj = bodies[body] if body is not None else None
    truth = c.truth if obj is None else obj.category
    allowed = AFFORDS[task]
    chosen = dict(
        candidate=c.index,
        believed=c.label,
        name=None if obj is None else obj.name,
        truth=truth,
        affords=truth is not None and (allowed is None or truth in allowed),
        score=float(score),
        remembered=remembered,
    )
    if body is None:
        return RequestOutcome(
            task,
            **chosen,
            grasp=None,
            **none,
            measured=None,
            true_mass=None,
            failure=Failure("spurious_choice", "the chosen candidate is a spurious cluster"),
        )
    enc = episodic.recall(c.label, c.where, radius=params.recall_radius)
    if enc is not None and dimensions_agree(enc.features[:3], c.dims, params):
        recalled, before, grip = True, float(enc.weight), grip_force(float(enc.weight))
    else:
        recalled, before, grip = False, None, None
    cands = transfer_candidates(knowledge.grasps, c.label)
    cloud = filter_cloud(c.points) if len(c.points) > 20 else c.points
    diameter = 2.0 * minimum_bounding_sphere(cloud)[1]
    row, outcome, made = _task_grasp(knowledge, cands, grasp_model_of(obj), c.label, task, diameter, params)
    ok = task_success(task, outcome)
    failure = None
    if not outcome["lifted"]:
        failure = Failure("task_grasp_failed", f"the task grasp did not hold: {outcome['reason']}")
    elif not ok:
        failure = Failure("task_failed", f"the grasp lifted the object but does not serve {task}")
    measured, weighing, weighings = None, None, 0
    true_mass = float(rig.object_mass(rig.objects[body]))
    if not recalled:
        weighing, weighings = _weigh_in_scene(rig, rig.objects[body], params, seed)
        if weighing.lifted:
            measured = float(weighing.mass)
            episodic.remember(c.label, np.array([*c.dims, measured]), c.where, measured)
        elif failure is None:
            failure = Failure("weighing_failed", "the weighing grasp failed", {"grasp_code": weighing.failure.code})
    # served only if the object also came off the table: an object the weighing grasp could not lift
    # out of the clutter does not reach the grasping spot, whatever its task grasp there would do
    ok = bool(ok) and (weighing is None or bool(weighing.lifted))
    return RequestOutcome(
        task,
        **chosen,
        grasp=str(row["grasp"]),
        lifted=bool(outcome["lifted"]),
        task_success=bool(ok),
        recalled=recalled,
        weight_before=before,
        grip_force=grip,
        measured=measured,
        true_mass=true_mass,
        weighing=weighing,
        failure=failure,
        grasp_reason=str(outcome["reason"]),
        task_grasps=made,
        weighings=weighings,
    )


def _weigh_in_scene(rig, obj, params: PipelineParams, seed: int):
    """``(WeighResult, weighing grasps made)``: ``obj`` grasped, lifted and read where it stands
    (step 3, ``params.weighing_approach``). After a grasp the arm made that lifted nothing, the next
    comes from the other approach kind (chapter 4's retry), or, when the planner finds that kind
    out of reach among the neighbours before the arm moves, the same kind again, up to
    ``params.weighing_attempts`` grasps made; a plan out of reach is not a grasp made. The result
    is the last grasp made (or the planner's refusal when none was made)."""
    approach, made, last = params.weighing_approach, 0, None
    while made < params.weighing_attempts:
        with sensor_noise(rig, ROBOTIQ_FT300, seed=seed + made):
            weighing = rig.grasp_lift_weigh(obj, approach=approach, seed=seed + made)
        plan, failure = weighing.plan, weighing.failure
        if plan is not None and failure is not None and failure.code in REACH_FAILURES:
            if last is None or approach == last.plan.kind:
                break  # nothing to fall back to: the first approach, or the same kind again
            approach = last.plan.kind  # the other kind is blocked: the same kind again
            continue
        if plan is None:
            break  # refused before the arm moved (too wide, too heavy)
        made, last = made + 1, weighing
        if weighing.lifted or plan.kind not in ("top", "side"):
            break
        approach = other_approach_kind(plan.kind)
    return (last if last is not None else weighing), made


def _task_grasp(knowledge: RobotKnowledge, cands: pd.DataFrame, model, label: str, task: str, diameter: float, params):
    """``(database grasp, outcome, grasps made)`` of the task grasp executed on ``model`` (step 3):
    the first of the grasp order, or with ``params.next_reachable`` the first whose plan is in
    reach; after one the arm made that did not hold, the next, up to ``params.grasp_attempts``
    grasps made (a plan out of reach is not one)."""
    ranked = ranked_grasps(knowledge.net, knowledge.disc, cands, label, task, opening=params.opening, diameter=diameter)
    made = 0
    for pick in ranked:
        row = cands.iloc[pick]
        outcome = execute_choice(model, row, diameter, code=True)
        # the plan tells that a grasp is out of the arm's reach before the arm moves: take the next
        if outcome["code"] in REACH_FAILURES:
            if not params.next_reachable:
                break
            continue
        made += 1
        if outcome["lifted"] or made >= params.grasp_attempts:
            break
    return row, outcome, made


def served_candidate(view: CapstoneLook, memo: ServedObject | None, params: PipelineParams) -> tuple[int, str] | None:
    """``(candidate index, remembered category)`` of the look's candidate that is ``memo``'s object
    (nearest its place within ``params.recall_radius``, D1-D3 within ``params.dimension_tolerance``),
    or None."""
    if memo is None:
        return None
    if not isinstance(memo, ServedObject):
        raise ValueError(f"served must map a task to a ServedObject, got {type(memo).__name__}")
    near = select(view.found, "nearest_point", point=memo.where, max_offset=params.recall_radius)
    if near is None:
        return None
    if not dimensions_agree(view.candidates[near.index].dims, memo.dims, params):
        return None
    return near.index, memo.label


#: The stored :func:`look_pose_changes` (``python -m recoglib.capstone.reproduce --stage recall``).
LOOK_CHANGES_NAME = "capstone_look_changes"


def look_pose_changes(
    params: CapstoneSceneParams | None = None,
    validation_seeds: tuple[int, ...] = (0, 1),
    only: tuple[int, int] | None = None,
) -> pd.DataFrame:
    """How far one object's candidate moves between the two look poses, on the validation tables
    (:func:`recoglib.capstone.validation_scenes` of each of ``validation_seeds``; never the
    episodes'): what the memories' match (:func:`served_candidate`, the episodic recall) must
    allow. The looks are those the reject threshold is chosen on
    (:func:`recoglib.capstone.robot.validation_looks`: cached, segmented as in step 1); one row per
    object whose candidate both looks found: ``validation seed``, ``table``, ``object``,
    ``offset (m)`` (between the two centroids on the table), ``dD1 (m)``, ``dD2 (m)``, ``dD3 (m)``
    (the changes of D1-D3, :func:`cloud_dimensions`) and ``nearest other (m)`` (from the first
    centroid to the second look's nearest other object). ``only=(seed, table)`` takes that one
    table (the chapter's live check)."""
    params = params or CapstoneSceneParams()
    rows = []
    for vseed in validation_seeds:
        tables = None if only is None or int(only[0]) != int(vseed) else (int(only[1]),)
        if only is not None and tables is None:
            continue
        per: dict = {}  # table -> [{object name: (centroid xy, D1-D3)} per pose]
        for t, table, _, _, found in validation_looks(params, int(vseed), tables):
            per.setdefault(t, []).append(
                {
                    table.objects[c.object].name: (np.asarray(c.centroid[:2], dtype=float), cloud_dimensions(c.points))
                    for c in found.matched
                }
            )
        for t, (first, second) in per.items():
            for name in [n for n in first if n in second]:
                (w1, d1), (w2, d2) = first[name], second[name]
                others = [float(np.linalg.norm(w1 - w)) for n, (w, _) in second.items() if n != name]
                change = np.abs(d1 - d2)
                rows.append(
                    {
                        "validation seed": int(vseed),
                        "table": t,
                        "object": name,
                        "offset (m)": float(np.linalg.norm(w1 - w2)),
                        "dD1 (m)": float(change[0]),
                        "dD2 (m)": float(change[1]),
                        "dD3 (m)": float(change[2]),
                        "nearest other (m)": min(others) if others else float("nan"),
                    }
                )
    return pd.DataFrame(rows)


def dimension_tolerance_rule(changes: pd.DataFrame, quantile: float = 0.95) -> float:
    """The ``dimension_tolerance`` the ``changes`` (:func:`look_pose_changes`) call for: the
    ``quantile`` of each object's largest change of D1-D3, rounded up to the centimetre (m)."""
    if not 0.0 < float(quantile) <= 1.0:
        raise ValueError(f"quantile must be in (0, 1], got {quantile}")
    cols = ["dD1 (m)", "dD2 (m)", "dD3 (m)"]
    if len(changes) == 0 or any(c not in changes.columns for c in cols):
        raise ValueError(f"changes must be look_pose_changes rows (columns {cols}), got {list(changes.columns)}")
    q = float(changes[cols].max(axis=1).quantile(float(quantile)))
    return math.ceil(round(100 * q, 6)) / 100


def object_rates_rule(relabelling: pd.DataFrame) -> tuple[float, float]:
    """The ``object_rates`` the ``relabelling`` (:func:`validation_relabelling`) calls for: of the
    second looks' candidates found again from the first look, and of the others, the share that
    are objects of the table (``object`` not empty), each rounded to three decimals."""
    cols = ["found again", "object"]
    if len(relabelling) == 0 or any(c not in relabelling.columns for c in cols):
        raise ValueError(
            f"relabelling must be validation_relabelling rows (columns {cols}), got {list(relabelling.columns)}"
        )
    again = relabelling["found again"].astype(bool)
    real = relabelling["object"].fillna("").astype(str) != ""
    if again.all() or not again.any():
        raise ValueError("relabelling needs candidates found again and candidates not found again")
    return round(float(real[again].mean()), 3), round(float(real[~again].mean()), 3)


#: The stored :func:`validation_relabelling` (``python -m recoglib.capstone.reproduce --stage recall``).
RELABELLING_NAME = "capstone_relabelling"


def _validation_look(knowledge: RobotKnowledge, table, seen, found: SceneCandidates) -> CapstoneLook:
    """A validation look as step 1 makes one, without V4 (the shape plays no part in step 2):
    every candidate categorised by ``knowledge``'s categoriser, paired with its object."""
    cam = seen.image.T_world_cam[:3, 3]
    cands = []
    for cand in found.candidates:
        x, failed = knowledge.categoriser.histograms(seen.image.rgb, cand.mask, cand.points, cam)
        answer = knowledge.categoriser.answer(x, failed)
        obj = table.objects[cand.object] if cand.matched else None
        cands.append(_capstone_candidate(cand, obj, cand.object if cand.matched else None, answer, UNKNOWN, math.nan))
    return CapstoneLook(
        (0.0, 0.0, 0.0), seen.image, found.segmentation, list(found.objects), cands, found.failure, found
    )


def validation_relabelling(
    knowledge: RobotKnowledge,
    params: CapstoneSceneParams | None = None,
    pipeline: PipelineParams | None = None,
    validation_seeds: tuple[int, ...] = (0, 1),
    only: tuple[int, int] | None = None,
) -> pd.DataFrame:
    """Step 2 on the validation tables (:func:`recoglib.capstone.validation_scenes` of each of
    ``validation_seeds``; never the episodes'), with and without re-identification: each table's
    first look is resolved with the teacher (:func:`resolve_unknowns`, ``first=True``; the
    looks are :func:`recoglib.capstone.robot.validation_looks`'), its second look once with
    ``pipeline.reidentify`` and once without, each from a fresh copy of what the first look taught
    the open-ended memory. One row per candidate of the second look: ``validation seed``,
    ``table``, ``candidate`` (its place among the look's candidates), ``object`` ("" for a
    spurious cluster), ``category`` (its true one, "" for a
    spurious cluster), ``rejected`` (by the categoriser), ``found again`` (whether
    :func:`match_looks` paired it with a candidate of the first look), ``same object`` (and that
    candidate is of the same object), then ``label`` and ``source`` with re-identification and
    ``label without`` and ``source without`` without it, and whether the teacher was asked about
    it (``asked``, ``asked without``: 1 or 0; spurious clusters are not matched to an object, so
    the teacher's "not an object" is their right answer). ``only=(seed, table)`` takes that one table (the
    chapter's live check)."""
    params = params or CapstoneSceneParams()
    pipeline = pipeline or PipelineParams()
    rows = []
    for vseed in validation_seeds:
        if only is not None and int(only[0]) != int(vseed):
            continue
        tables = None if only is None else (int(only[1]),)
        looks: dict = {}
        for t, table, _, seen, found in validation_looks(params, int(vseed), tables):
            looks.setdefault(t, []).append(_validation_look(knowledge, table, seen, found))
        for t, (look1, look2) in looks.items():
            outcome = {}
            for reid in (True, False):
                memory = OpenEndedRecogniser(classification_threshold=pipeline.classification_threshold)
                try:
                    resolved, _ = resolve_unknowns(look1, memory, first=True, params=pipeline)
                    p = replace(pipeline, reidentify=reid)
                    got, _ = resolve_unknowns(look2, memory, first=False, params=p, earlier=resolved)
                    outcome[reid] = got.candidates
                finally:
                    memory.close()
            again = match_looks(look1, look2, pipeline)
            for pos, c in enumerate(look2.candidates):
                w, wo = outcome[True][pos], outcome[False][pos]
                e = look1.candidates[again[pos]] if pos in again else None
                rows.append(
                    {
                        "validation seed": int(vseed),
                        "table": int(t),
                        "candidate": int(pos),
                        "object": c.name or "",
                        "category": c.truth or "",
                        "rejected": bool(c.answer.rejected),
                        "found again": e is not None,
                        "same object": e is not None and c.name is not None and e.name == c.name,
                        "label": w.label,
                        "source": w.source,
                        "asked": int(w.source == "teacher"),
                        "label without": wo.label,
                        "source without": wo.source,
                        "asked without": int(wo.source == "teacher"),
                    }
                )
    return pd.DataFrame(rows)
