"""Ventral area V4: shape class (box, cylinder, sphere) from one view's silhouette (thesis section 8.4.2).

The pipeline of thesis sections 8.4.2 and 8.5.2, one module per step:

- :mod:`~recoglib.v4.segmentation` -- the light object on the black background and its outer
  contour (the V3 output the model feeds to V4);
- :mod:`~recoglib.v4.chain_code` -- the Freeman chain code {cite}`freeman1961`, a feature vector
  from it and a softmax classifier: the representation the thesis tried first and dropped;
- :mod:`~recoglib.v4.curvedness` -- the curvedness index, the curved share of the contour;
- :mod:`~recoglib.v4.classifier` -- memberships and percentages (thesis eqs. 8.3-8.4), the 70 %
  rule and the box/cylinder rule;
- :mod:`~recoglib.v4.explore` -- exploratory moves when the answer is "unclassified".

The chapter's experiment lives in :mod:`~recoglib.v4.catalogue` (objects),
:mod:`~recoglib.v4.views` (eye-in-hand views), :mod:`~recoglib.v4.evaluation`,
:mod:`~recoglib.v4.experiment`, :mod:`~recoglib.v4.protocol` (the protocol questions the thesis
leaves open: what "slant" means, the deviation floor), :mod:`~recoglib.v4.figures` and
:mod:`~recoglib.v4.stored` (the stored tables, which :mod:`~recoglib.v4.reproduce` writes
under ``make reproduce``); the chapter imports all of it from ``recoglib.v4``.
"""

from recoglib.v4.catalogue import V4_FIELDS as CATALOGUE_FIELDS
from recoglib.v4.catalogue import V4Object, load_v4_catalogue
from recoglib.v4.chain_code import (
    FREEMAN_STEPS,
    REJECT_LABEL,
    ChainCodeClassifier,
    chain_code,
    chain_code_features,
    contour_from_chain_code,
)
from recoglib.v4.classifier import CLASSES, CurvednessClassifier, decide, membership, percentages
from recoglib.v4.curvedness import (
    DEFAULT_PARAMETERS,
    ContourSplit,
    CurvednessParams,
    curvedness_index,
    curvedness_split,
)
from recoglib.v4.evaluation import OUTCOMES, score_views
from recoglib.v4.experiment import (
    count_comparison,
    explore_unclassified,
    measure_viewpoints,
    measure_views,
    rebuild_table_8_1,
    thesis_outcomes,
)
from recoglib.v4.explore import (
    ExplorationPolicy,
    ExplorationResult,
    ExplorationStep,
    Observation,
    Viewpoint,
    explore_viewpoints,
)
from recoglib.v4.figures import (
    plot_agreement,
    plot_confidence,
    plot_curvedness_histograms,
    plot_exploration,
    plot_grouped_bars,
    plot_membership_map,
    plot_slant_view,
    plot_split,
    plot_sweep,
    plot_table_grid,
    table_frame,
    thumbnail,
)
from recoglib.v4.protocol import (
    SLANT_READINGS,
    SlantReading,
    agreement_summary,
    cell_agreement,
    deviation_table,
    measure_reading,
    outcomes_by_class,
    rebuild_all,
)
from recoglib.v4.segmentation import (
    V4_SEGMENTATION_FAILURES,
    BorderContactError,
    ContourTooSmallError,
    EmptyMaskError,
    SegmentationError,
    Silhouette,
    grey_margins,
    outer_contour,
    segment,
    silhouette,
)
from recoglib.v4.stored import (
    VIEW_KEYS,
    VIEW_KINDS,
    load_views,
    measure_view_rows,
    readings_frame,
    remeasure,
    stored_cells,
    views_of,
)
from recoglib.v4.synthetic import validation_table
from recoglib.v4.views import (
    TEST_AZIMUTH_DEG,
    TEST_SLANTS_DEG,
    V4View,
    V4ViewSource,
    slant_viewpoints,
    training_viewpoints,
)

__all__ = [
    "CLASSES",
    "DEFAULT_PARAMETERS",
    "FREEMAN_STEPS",
    "OUTCOMES",
    "REJECT_LABEL",
    "SLANT_READINGS",
    "TEST_AZIMUTH_DEG",
    "TEST_SLANTS_DEG",
    "BorderContactError",
    "ChainCodeClassifier",
    "ContourSplit",
    "ContourTooSmallError",
    "CurvednessClassifier",
    "EmptyMaskError",
    "CurvednessParams",
    "curvedness_index",
    "curvedness_split",
    "ExplorationPolicy",
    "ExplorationResult",
    "ExplorationStep",
    "Observation",
    "Viewpoint",
    "explore_viewpoints",
    "CATALOGUE_FIELDS",
    "V4Object",
    "load_v4_catalogue",
    "V4_SEGMENTATION_FAILURES",
    "V4View",
    "V4ViewSource",
    "slant_viewpoints",
    "training_viewpoints",
    "grey_margins",
    "SegmentationError",
    "Silhouette",
    "SlantReading",
    "agreement_summary",
    "cell_agreement",
    "chain_code",
    "chain_code_features",
    "contour_from_chain_code",
    "count_comparison",
    "decide",
    "deviation_table",
    "explore_unclassified",
    "measure_reading",
    "measure_viewpoints",
    "measure_views",
    "membership",
    "outcomes_by_class",
    "outer_contour",
    "percentages",
    "plot_agreement",
    "plot_confidence",
    "plot_curvedness_histograms",
    "plot_exploration",
    "plot_grouped_bars",
    "plot_membership_map",
    "plot_slant_view",
    "plot_split",
    "plot_sweep",
    "plot_table_grid",
    "rebuild_all",
    "readings_frame",
    "rebuild_table_8_1",
    "score_views",
    "segment",
    "silhouette",
    "stored_cells",
    "VIEW_KEYS",
    "VIEW_KINDS",
    "load_views",
    "measure_view_rows",
    "remeasure",
    "views_of",
    "table_frame",
    "thesis_outcomes",
    "thumbnail",
    "validation_table",
]
