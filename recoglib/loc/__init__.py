"""Recognition in LOC (chapter 5): individual objects from D1-D3, SOS/AOS and weight (thesis 8.5.3).

- :mod:`recoglib.loc.objects` -- the nine box-class objects (one material, one colour).
- :mod:`recoglib.loc.samples` -- the sample protocol and the five feature sets of Tables 8.2-8.3.
- :mod:`recoglib.loc.stored` -- the stored paper-scale sample set and its loader
  (``python -m recoglib.loc.reproduce`` writes it: :mod:`recoglib.loc.reproduce`).
- :mod:`recoglib.loc.linear` -- the linear classifier of eq. 8.5 with Welford learning.
- :mod:`recoglib.loc.classifiers` -- MLS, NM and ND (Table 8.3) as scikit-learn models.
- :mod:`recoglib.loc.evaluation` -- cross-validation, Tables 8.2-8.3; the correct / wrong / uncertain
  rates are :func:`recoglib.evaluation.answer_rates`, exported here too as ``answer_rates``.
- :mod:`recoglib.loc.incremental` -- learning while recognising; fixed and dynamic tolerance n.
- :mod:`recoglib.loc.recall` -- the episodic memory of individual objects (on recoglib.memory).
- :mod:`recoglib.loc.figures` -- the samples in feature space (Fig. 8.6), the rates against n.
- :mod:`recoglib.loc.widgets` -- the slider over the tolerance n of eq. 8.5.
"""

from recoglib.evaluation import answer_rates  # the shared C / W / U rates, under the name chapter 5 calls
from recoglib.loc.classifiers import TABLE_8_3_CLASSIFIERS, make_classifier
from recoglib.loc.evaluation import (
    CAMERA_ERROR_SEEDS,
    CAMERA_REL_SIGMAS,
    CAMERA_SCALE_SIGMAS,
    FITTED_ROWS,
    camera_error_sweep,
    confused_pairs,
    cross_val_answers,
    cross_val_deviations,
    feature_matrix,
    fit_camera_error,
    rates_at,
    rates_over_n,
    table_8_2,
    table_8_2_over_seeds,
    table_8_3,
    table_8_3_over_seeds,
    thesis_fit_target,
)
from recoglib.loc.figures import object_colours, plot_feature_space, plot_rates_over_n, plot_tolerance
from recoglib.loc.incremental import DynamicN, FixedN, incremental_run, stream_rates
from recoglib.loc.linear import UNCERTAIN, LinearToleranceClassifier, tolerance_answers
from recoglib.loc.objects import LOC_CATALOGUE, LocObject, load_loc_catalogue, loc_catalogue_digest
from recoglib.loc.recall import COLLECTION, Encounter, EpisodicMemory, grip_force
from recoglib.loc.samples import (
    FEATURE_SETS,
    FEATURES,
    SampleProtocol,
    collect_samples,
    sample_jobs,
    sample_record,
    sample_trial,
    take_samples,
    with_camera_error,
)
from recoglib.loc.stored import (
    LIVE_SUBSET,
    LOC_SAMPLES_RESULTS,
    SAMPLES_PER_OBJECT,
    load_samples,
    load_samples_manifest,
)
from recoglib.loc.widgets import TOLERANCE_GRID, tolerance_slider, tolerance_table

__all__ = [
    "COLLECTION",
    "FEATURES",
    "FEATURE_SETS",
    "LIVE_SUBSET",
    "LOC_CATALOGUE",
    "LOC_SAMPLES_RESULTS",
    "SAMPLES_PER_OBJECT",
    "TABLE_8_3_CLASSIFIERS",
    "TOLERANCE_GRID",
    "UNCERTAIN",
    "DynamicN",
    "Encounter",
    "EpisodicMemory",
    "FixedN",
    "LinearToleranceClassifier",
    "LocObject",
    "SampleProtocol",
    "answer_rates",
    "CAMERA_ERROR_SEEDS",
    "CAMERA_REL_SIGMAS",
    "CAMERA_SCALE_SIGMAS",
    "FITTED_ROWS",
    "camera_error_sweep",
    "collect_samples",
    "confused_pairs",
    "cross_val_answers",
    "cross_val_deviations",
    "feature_matrix",
    "fit_camera_error",
    "grip_force",
    "incremental_run",
    "load_loc_catalogue",
    "load_samples",
    "load_samples_manifest",
    "loc_catalogue_digest",
    "make_classifier",
    "object_colours",
    "plot_feature_space",
    "plot_rates_over_n",
    "plot_tolerance",
    "rates_at",
    "rates_over_n",
    "sample_jobs",
    "sample_record",
    "sample_trial",
    "stream_rates",
    "table_8_2",
    "table_8_2_over_seeds",
    "table_8_3_over_seeds",
    "thesis_fit_target",
    "table_8_3",
    "take_samples",
    "tolerance_answers",
    "tolerance_slider",
    "tolerance_table",
    "with_camera_error",
]
