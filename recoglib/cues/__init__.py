"""2D-3D cue integration for object categorisation: Madry, Song, Ek and Kragic (2012), sections III
and IV-A to IV-D (chapter 8, ``notebooks/08_cue_integration.ipynb``).

Modules: :mod:`~recoglib.cues.catalogue` (the 14 x 10 household objects),
:mod:`~recoglib.cues.segmentation` (the object of a view, by the shared table-top pipeline),
:mod:`~recoglib.cues.descriptors` (dense SIFT, opponentSIFT, HoG, FPFH),
:mod:`~recoglib.cues.bow` (vocabularies and spatial-pyramid bags of words),
:mod:`~recoglib.cues.kernels` (chi-square and histogram intersection),
:mod:`~recoglib.cues.classifiers` (one-against-all chi-square SVMs with eq. 1, eq. 2 fusion,
evidence SVMs), :mod:`~recoglib.cues.dataset` (the cached 16-view database),
:mod:`~recoglib.cues.protocol` (the 4:1:1:4 protocol and Setup-N),
:mod:`~recoglib.cues.categoriser` (the integrated categoriser as one estimator, with a reject option),
:mod:`~recoglib.cues.reproduce` (the paper-scale run).
"""

from __future__ import annotations

from .bow import Vocabulary, bag_of_words, pyramid_length
from .catalogue import (
    CATALOGUE_PATH,
    CATEGORIES,
    INSTANCES,
    CueObject,
    load_cue_catalogue,
    write_catalogue,
)
from .categoriser import (
    CandidateCategory,
    CategoriserParams,
    CueCategoriser,
    candidate_histograms,
    fit_categoriser,
)
from .classifiers import (
    NONLINEAR_KERNELS,
    RULES,
    ChiSquareSVM,
    EvidenceFusion,
    EvidenceSVM,
    confidence,
    fit_temperature,
    hyperplane_norm,
    simplex_grid,
)
from .dataset import (
    DESCRIPTORS,
    FAILURE_REASONS,
    ObjectViews,
    ViewParams,
    object_views,
    render_views,
    view_yaw_deg,
)
from .descriptors import (
    DescriptorParams,
    LocalDescriptors,
    dense_sift,
    fpfh,
    hog,
    object_patch,
    opponent_channels,
    opponent_sift,
)
from .kernels import (
    chi_square_distance,
    chi_square_kernel,
    histogram_intersection_kernel,
)
from .protocol import (
    ProtocolParams,
    Split,
    combinations,
    method_name,
    run_repetition,
    setup_views,
    split_objects,
)
from .segmentation import (
    ObjectSegment,
    SegmentationParams,
    segment_view,
    segmentation_quality,
)

__all__ = [
    "CATALOGUE_PATH",
    "CATEGORIES",
    "CandidateCategory",
    "CategoriserParams",
    "CueCategoriser",
    "DESCRIPTORS",
    "FAILURE_REASONS",
    "INSTANCES",
    "NONLINEAR_KERNELS",
    "RULES",
    "ChiSquareSVM",
    "CueObject",
    "DescriptorParams",
    "EvidenceFusion",
    "EvidenceSVM",
    "LocalDescriptors",
    "ObjectSegment",
    "ObjectViews",
    "ProtocolParams",
    "SegmentationParams",
    "Split",
    "ViewParams",
    "Vocabulary",
    "bag_of_words",
    "candidate_histograms",
    "chi_square_distance",
    "chi_square_kernel",
    "combinations",
    "confidence",
    "dense_sift",
    "fit_categoriser",
    "fit_temperature",
    "fpfh",
    "histogram_intersection_kernel",
    "hog",
    "hyperplane_norm",
    "load_cue_catalogue",
    "method_name",
    "object_patch",
    "object_views",
    "opponent_channels",
    "opponent_sift",
    "pyramid_length",
    "render_views",
    "run_repetition",
    "segment_view",
    "segmentation_quality",
    "setup_views",
    "simplex_grid",
    "split_objects",
    "view_yaw_deg",
    "write_catalogue",
]
