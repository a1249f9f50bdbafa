"""Task-constrained grasping with a Bayesian network, and grasp transfer by category
(Madry, Song and Kragic, ICRA 2012, Sec. II and IV-E; chapter 9).

- :mod:`recoglib.tasknet.models` -- the seven categories' models and their box decomposition;
- :mod:`recoglib.tasknet.grasps` -- grasps planned on the boxes, executed, and the Table I features;
- :mod:`recoglib.tasknet.labels` -- the written task rules that label the grasps;
- :mod:`recoglib.tasknet.database` -- the grasp database (built by ``python -m recoglib.tasknet.reproduce``)
  and its loader;
- :mod:`recoglib.tasknet.discretise` -- k-means per feature into Table I's states;
- :mod:`recoglib.tasknet.network` -- structure learning, parameter estimation and checked inference;
- :mod:`recoglib.tasknet.transfer` -- bounding sphere, grasp maps and the grasp order;
- :mod:`recoglib.tasknet.scenes` -- scenes of unseen shapes segmented by the table-top pipeline;
- :mod:`recoglib.tasknet.opening` -- the opening rule: the planned hand kept off a container's opening
  for hand-over, pouring and dishwashing;
- :mod:`recoglib.tasknet.taskgrasp` -- executing the chosen task grasp, judging the task, and the
  task-aware against task-blind trials over seeded scenes;
- :mod:`recoglib.tasknet.categorise` -- the cue-integration categoriser's confidence for the grasp order;
- :mod:`recoglib.tasknet.figures` -- the chapter's figures;
- :mod:`recoglib.tasknet.reproduce` -- the paper-scale runs (not imported here: run it as a module).

The chapter imports everything it uses from ``recoglib.tasknet``.
"""

from __future__ import annotations

from recoglib.tasknet.categorise import (
    CATEGORISER_TABLES,
    LIVE_CATEGORISER_OBJECTS,
    TaskCategoriserParams,
    live_categoriser_rows,
    scene_confidences,
    task_categoriser,
)
from recoglib.tasknet.database import TASKNET_GRASPS_RESULTS, grasp_jobs, live_check, load_grasps, run_grasps
from recoglib.tasknet.discretise import STATES, Discretiser, fit_discretiser
from recoglib.tasknet.figures import (
    draw_box_fits,
    draw_boxes,
    draw_execution_rates,
    draw_grasp_map_views,
    draw_network,
    draw_scene_maps,
)
from recoglib.tasknet.grasps import (
    FEATURE_COLUMNS,
    GraspCandidate,
    GraspParams,
    execute_grasp,
    grasp_candidates,
    object_to_world,
    world_to_object,
)
from recoglib.tasknet.labels import AFFORDS, TASKS, cases, task_labels, task_rules
from recoglib.tasknet.models import (
    SHAPES_PER_CATEGORY,
    SIZE_FACTORS,
    TASKNET_CATEGORIES,
    Box,
    BoxParams,
    GraspModel,
    box_decomposition,
    database_models,
    grasp_model,
    surface_samples,
)
from recoglib.tasknet.network import (
    EXPERT_EDGES,
    GRASP_QUESTION_EDGES,
    SELECTED_STRUCTURE,
    STRUCTURE_METHODS,
    NetworkChoice,
    TaskNetwork,
    fit_network,
    learn_structure,
    log_likelihood,
    select_network,
    selected_network,
    structure_score,
)
from recoglib.tasknet.opening import OPENING_TASKS, OpeningRule, covers_opening_planned, planned_hand_points
from recoglib.tasknet.scenes import SCENE_FAILURES, SCENE_SHAPES, Scene, TaskSceneParams, object_clouds, task_scene
from recoglib.tasknet.taskgrasp import (
    CHOICES,
    EXECUTION_NAME,
    TIE_BREAKS,
    TRIAL_KEYS,
    ExecutionSummary,
    choose_grasp,
    execute_choice,
    execution_summary,
    execution_trials,
    load_trials,
    ranked_grasps,
    scene_trials,
    task_success,
    tied_best,
    transfer_candidates,
)
from recoglib.tasknet.transfer import (
    GraspMap,
    ellipsoid_points,
    filter_cloud,
    grasp_map,
    grasp_order,
    grasp_order_vector,
    margin_confidence,
    minimum_bounding_sphere,
    pos_ellipsoid,
    size_confidence,
)

__all__ = [
    "CHOICES",
    "TIE_BREAKS",
    "AFFORDS",
    "Box",
    "BoxParams",
    "TASKNET_CATEGORIES",
    "Discretiser",
    "EXECUTION_NAME",
    "ExecutionSummary",
    "EXPERT_EDGES",
    "FEATURE_COLUMNS",
    "GRASP_QUESTION_EDGES",
    "GraspCandidate",
    "GraspMap",
    "GraspModel",
    "GraspParams",
    "NetworkChoice",
    "OPENING_TASKS",
    "OpeningRule",
    "TASKNET_GRASPS_RESULTS",
    "SCENE_FAILURES",
    "SCENE_SHAPES",
    "SHAPES_PER_CATEGORY",
    "SIZE_FACTORS",
    "STATES",
    "SELECTED_STRUCTURE",
    "STRUCTURE_METHODS",
    "Scene",
    "TaskSceneParams",
    "TASKS",
    "TRIAL_KEYS",
    "TaskCategoriserParams",
    "TaskNetwork",
    "box_decomposition",
    "cases",
    "choose_grasp",
    "ranked_grasps",
    "covers_opening_planned",
    "tied_best",
    "database_models",
    "draw_box_fits",
    "draw_boxes",
    "draw_execution_rates",
    "draw_grasp_map_views",
    "draw_network",
    "draw_scene_maps",
    "ellipsoid_points",
    "execute_choice",
    "execute_grasp",
    "execution_summary",
    "execution_trials",
    "filter_cloud",
    "fit_discretiser",
    "fit_network",
    "grasp_candidates",
    "grasp_jobs",
    "grasp_map",
    "grasp_model",
    "grasp_order",
    "grasp_order_vector",
    "learn_structure",
    "live_check",
    "load_grasps",
    "load_trials",
    "log_likelihood",
    "minimum_bounding_sphere",
    "object_clouds",
    "object_to_world",
    "planned_hand_points",
    "pos_ellipsoid",
    "run_grasps",
    "scene_confidences",
    "scene_trials",
    "select_network",
    "selected_network",
    "margin_confidence",
    "size_confidence",
    "structure_score",
    "surface_samples",
    "task_categoriser",
    "CATEGORISER_TABLES",
    "LIVE_CATEGORISER_OBJECTS",
    "live_categoriser_rows",
    "task_labels",
    "task_rules",
    "task_scene",
    "task_success",
    "transfer_candidates",
    "world_to_object",
]
