"""Dorsal stream: box dimensions from stereo and the CIP SOS/AOS activations (chapter 3).

- :mod:`recoglib.dorsal.cip` -- SOS and AOS transfer functions, thesis eqs. 8.1-8.2; later
  chapters use ``cip_activations(..., aos="corrected")`` (the default), see that module.
- :mod:`recoglib.dorsal.stereo_box` -- D1 >= D2 >= D3 and the pose of a box from the corners of
  its outline in a stereo pair (section 8.4.3, Fig. 8.4), with failures reported by reason.
- :mod:`recoglib.dorsal.cloud_box` -- the second estimate: an oriented bounding box of the depth
  point cloud (table-plane constraint, or open3d's minimal OBB).
- :mod:`recoglib.dorsal.approach` -- approach vector and palm orientation for grasping a measured
  box, in the format of ``rig.grasp_lift_weigh(obj, approach=...)``.
- :mod:`recoglib.dorsal.head` -- the thesis robot's stereo head: a rendered pair recorded with
  image noise and depth by semi-global matching, the chapter's default sensor.
- :mod:`recoglib.dorsal.examples` -- the chapter's example views, one arm view per box.
- :mod:`recoglib.dorsal.survey` -- seeded many-view accuracy survey in the rig.
- :mod:`recoglib.dorsal.synthetic` -- exact synthetic stereo views of a box, for tests and figures.
- :mod:`recoglib.dorsal.figures` -- the chapter's figures (dimension errors, stereo outcomes, the
  SOS/AOS plane, its explorer, the 3D view of a stereo measurement).
- :mod:`recoglib.dorsal.reproduce` -- the stored survey and SOS/AOS table of ``make reproduce``
  (not imported here: run it as a module).

The chapter imports all of it from ``recoglib.dorsal``.
"""

from recoglib.dorsal.approach import ApproachPlan, plan_approach
from recoglib.dorsal.cip import (
    HAND_OPENING_MM,
    activation_spread,
    aos_activation,
    aos_activation_corrected,
    cip_activations,
    cip_table,
    grid_differences,
    sort_dimensions,
    sos_activation,
    spread_table,
)
from recoglib.dorsal.cloud_box import measure_box_cloud, measure_box_cloud_capture
from recoglib.dorsal.examples import EXAMPLES, measure_examples
from recoglib.dorsal.figures import (
    box_edge_points,
    plot_activation_plane,
    plot_box_in_cip_plane,
    plot_corners,
    plot_dimension_errors,
    plot_equation_sweeps,
    plot_refusal_map,
    plot_response_surfaces,
    plot_size_dependence,
    plot_stereo_outcomes,
    plot_top_grasp,
    stereo_box_figure,
)
from recoglib.dorsal.head import DEPTH_SENSOR, IMAGE_NOISE, record_pair
from recoglib.dorsal.stereo_box import (
    FAILURE_REASONS,
    BoxMeasurement,
    BoxMeasurementError,
    StereoBoxParams,
    measure_box_from_images,
    measure_box_stereo,
)
from recoglib.dorsal.survey import (
    BoxItem,
    box_sensor_ablation,
    face_angle_deg,
    load_boxes,
    percent_table,
    run_survey,
    sample_views,
    success_by_angle,
    summarise,
    unchanged_by_sensor,
)
from recoglib.dorsal.synthetic import box_corners, refused_views, render_box_stereo

__all__ = [
    "DEPTH_SENSOR",
    "EXAMPLES",
    "FAILURE_REASONS",
    "HAND_OPENING_MM",
    "IMAGE_NOISE",
    "activation_spread",
    "aos_activation",
    "aos_activation_corrected",
    "ApproachPlan",
    "box_corners",
    "box_edge_points",
    "BoxItem",
    "BoxMeasurement",
    "BoxMeasurementError",
    "cip_activations",
    "cip_table",
    "face_angle_deg",
    "grid_differences",
    "load_boxes",
    "measure_box_cloud",
    "measure_box_cloud_capture",
    "measure_box_from_images",
    "measure_box_stereo",
    "measure_examples",
    "percent_table",
    "plan_approach",
    "plot_activation_plane",
    "plot_box_in_cip_plane",
    "plot_corners",
    "plot_dimension_errors",
    "plot_equation_sweeps",
    "plot_refusal_map",
    "plot_response_surfaces",
    "plot_size_dependence",
    "plot_stereo_outcomes",
    "plot_top_grasp",
    "record_pair",
    "refused_views",
    "render_box_stereo",
    "run_survey",
    "sample_views",
    "box_sensor_ablation",
    "sort_dimensions",
    "sos_activation",
    "spread_table",
    "stereo_box_figure",
    "StereoBoxParams",
    "success_by_angle",
    "summarise",
    "unchanged_by_sensor",
]
