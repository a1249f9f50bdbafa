"""The capstone (chapter 10): "robot, bring me something to pour with", end to end.

- :mod:`recoglib.capstone.scene` -- the seeded cluttered tables (on :mod:`recoglib.scenes`) and the
  robot's training split.
- :mod:`recoglib.capstone.robot` -- what the robot knows beforehand: the chapter 8 categoriser,
  V4's shape classifier (chapter 2) and the chapter 9 task network.
- :mod:`recoglib.capstone.pipeline` -- the steps: look, categorise, learn what is unknown, serve a request.
- :mod:`recoglib.capstone.episodes` -- one episode end to end, many seeded ones, their tables and rates.
- :mod:`recoglib.capstone.figures` -- the chapter's figures.
- :mod:`recoglib.capstone.reproduce` -- ``python -m recoglib.capstone.reproduce``: the stored episodes.
"""

from recoglib.capstone.episodes import (
    ALONE_SEEDS,
    LIVE_SEEDS,
    LOSS_STAGES,
    SEEDS,
    TARGETS,
    Episode,
    bootstrap_rates,
    episode_summary,
    episode_tables,
    request_losses,
    run_episode,
    run_episodes,
    second_task,
    target_counts,
)
from recoglib.capstone.figures import (
    CATEGORY_COLOURS,
    draw_force_trace,
    draw_losses,
    draw_reject_curves,
    draw_view,
    scene_cloud_figure,
)
from recoglib.capstone.pipeline import (
    CAPSTONE_FAILURES,
    CapstoneCandidate,
    CapstoneLook,
    PipelineParams,
    RequestOutcome,
    grasp_model_of,
    grasp_scores,
    look_and_recognise,
    resolve_unknowns,
    serve_request,
)
from recoglib.capstone.robot import (
    SHAPE_OF,
    RejectRule,
    RobotKnowledge,
    operating_point,
    reject_curve,
    robot_knowledge,
    silhouette_curvedness,
    v4_learning_curve,
    v4_silhouettes,
)
from recoglib.capstone.scene import (
    CapstoneSceneParams,
    CapstoneTable,
    capstone_scene_rig,
    make_scene,
    scene_camera,
    tallest_object,
    training_objects,
    validation_scenes,
    view_margin,
)

__all__ = [
    "ALONE_SEEDS",
    "LOSS_STAGES",
    "TARGETS",
    "RejectRule",
    "bootstrap_rates",
    "grasp_scores",
    "operating_point",
    "reject_curve",
    "request_losses",
    "target_counts",
    "v4_learning_curve",
    "v4_silhouettes",
    "CAPSTONE_FAILURES",
    "CATEGORY_COLOURS",
    "LIVE_SEEDS",
    "SEEDS",
    "SHAPE_OF",
    "CapstoneCandidate",
    "Episode",
    "PipelineParams",
    "RequestOutcome",
    "RobotKnowledge",
    "CapstoneSceneParams",
    "CapstoneTable",
    "CapstoneLook",
    "draw_force_trace",
    "draw_losses",
    "draw_reject_curves",
    "draw_view",
    "episode_tables",
    "grasp_model_of",
    "look_and_recognise",
    "make_scene",
    "resolve_unknowns",
    "robot_knowledge",
    "run_episode",
    "run_episodes",
    "scene_camera",
    "scene_cloud_figure",
    "capstone_scene_rig",
    "second_task",
    "serve_request",
    "silhouette_curvedness",
    "episode_summary",
    "tallest_object",
    "training_objects",
    "validation_scenes",
    "view_margin",
]
