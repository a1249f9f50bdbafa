"""The object of one database view, segmented by the shared table-top pipeline (chapter 8; Madry
et al. 2012, section III-A, where an attention-driven segmentation separates object, supporting
plane and background).

The object is segmented from the depth image by :func:`recoglib.tabletop.segment_tabletop`
(region of interest, voxel grid, RANSAC table plane, prism above the table, Euclidean clusters;
through :func:`recoglib.scenes.candidates`), never from the simulator's ground-truth mask; of the
candidates, the one whose centroid lies closest to the camera's optical axis (the fixation, the
selection policy ``"nearest_optical_axis"`` of :func:`recoglib.scenes.select`) is the object. Its
pixels are the 2D mask and its points the 3D cloud. The pipeline misses what lies within
``min_height`` of the table (thin objects lose most of themselves) and whatever a gap wider than
the cluster tolerance cuts off, and takes in whatever touches the object: imperfect segmentations
happen, as in the paper.
:func:`segmentation_quality` scores a mask against the ground truth (for reporting only), in the
score vocabulary of :func:`recoglib.scenes.mask_scores`.

A view without an object gives an empty :class:`ObjectSegment` whose ``failure`` says why, with a
registered code (:mod:`recoglib.failures`): the table-top pipeline's ``no_table_plane``
(:data:`recoglib.tabletop.TABLETOP_FAILURES`) or ``no_object`` (:data:`OBJECT_SEGMENT_FAILURES`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from recoglib.failures import Failure, register_codes
from recoglib.scenes import candidates, mask_scores, select
from recoglib.tabletop import TabletopParams

__all__ = [
    "OBJECT_SEGMENT_FAILURES",
    "ObjectSegment",
    "SegmentationParams",
    "segment_view",
    "segmentation_quality",
    "true_segment",
]


#: Reason code of a database view in which the table-top pipeline found a table but no object
#: (see :mod:`recoglib.failures`); a view without a table has ``no_table_plane`` of
#: :data:`recoglib.tabletop.TABLETOP_FAILURES`.
OBJECT_SEGMENT_FAILURES = register_codes(
    "cues_segmentation", {"no_object": "the table-top pipeline found the table but no object candidate on it"}
)


@dataclass(frozen=True)
class SegmentationParams:
    """Parameters of :func:`segment_view`.

    tabletop : the table-top pipeline's parameters: its defaults (5 mm voxels, 20 mm and 200
        RANSAC iterations, 15 mm cluster tolerance) except an 8 mm lowest object height. One
        height serves every view, and no height serves all: the pipeline's 12 mm hides most of
        a lying mobile phone (8-20 mm thick), while 5 mm lets the table's depth noise in on the
        farther views (0.5 pixel of disparity noise is 2 mm of depth at 0.35 m, 5 mm at 0.55 m).
    imperfect_missing, imperfect_extra : a mask is *imperfect* when it misses more than this share
        of the object's true pixels, or more than this share of its pixels are not the object's.
    """

    tabletop: TabletopParams = field(default_factory=lambda: TabletopParams(min_height=0.008))
    imperfect_missing: float = 0.2
    imperfect_extra: float = 0.1


@dataclass(frozen=True)
class ObjectSegment:
    """The segmented object: 2D ``mask`` (H x W bool), its ``points`` (N x 3, world) and ``colours``
    (N x 3 uint8); empty when nothing was found, ``failure`` then says why (a
    :class:`~recoglib.failures.Failure` with code ``no_table_plane`` or ``no_object``)."""

    mask: np.ndarray
    points: np.ndarray
    colours: np.ndarray
    failure: Failure | None = None

    @property
    def empty(self) -> bool:
        """True when the mask holds no pixel (nothing was segmented)."""
        return not self.mask.any()

    @property
    def reason(self) -> str:
        """The failure's code, ``""`` when the object was found."""
        return "" if self.failure is None else self.failure.code


def _nothing(H: int, W: int, failure: Failure) -> ObjectSegment:
    return ObjectSegment(np.zeros((H, W), bool), np.zeros((0, 3)), np.zeros((0, 3), np.uint8), failure)


def segment_view(image, params: SegmentationParams = SegmentationParams(), seed: int = 0) -> ObjectSegment:
    """Segment the object nearest the optical axis in ``image`` (a rig ``CameraImage``): the
    candidates of :func:`recoglib.scenes.candidates`, chosen by the selection policy
    ``"nearest_optical_axis"`` (:func:`recoglib.scenes.select`)."""
    H, W = image.shape
    found = candidates(image, (), params.tabletop, seed)
    if found.failure is not None:
        return _nothing(H, W, found.failure)
    if not found.candidates:
        table = int(found.segmentation.table_mask.sum())
        return _nothing(H, W, Failure("no_object", f"no candidate above the table ({table} table points)"))
    c = select(found, "nearest_optical_axis")
    return ObjectSegment(c.mask, c.points, c.colours)


def true_segment(image, truth) -> ObjectSegment:
    """The object as the simulator's mask ``truth`` (H x W bool) gives it, in place of the table-top
    segmentation (an ablation, :class:`recoglib.cues.ViewParams` ``true_mask``): the mask itself
    and the points and colours of its pixels with a measured depth; empty, with ``no_object``,
    when none of them has a depth."""
    truth = np.asarray(truth)
    if truth.shape != image.shape or truth.dtype != bool:
        raise ValueError(
            f"truth must be a boolean mask of the image's shape {image.shape}, got {truth.dtype} {truth.shape}"
        )
    points = image.points_world(truth)
    if len(points) == 0:
        H, W = image.shape
        return _nothing(H, W, Failure("no_object", "no pixel of the object's true mask has a measured depth"))
    return ObjectSegment(truth.copy(), points, image.colours(truth))


def segmentation_quality(mask, truth, params: SegmentationParams = SegmentationParams()) -> dict:
    """The mask against the ground truth in the words of this chapter, from the one score vocabulary
    of :func:`recoglib.scenes.mask_scores`: ``missing`` = 1 - recall (the share of the true object
    pixels the mask misses), ``extra`` = 1 - precision (the share of mask pixels that are not the
    object's; 0 for an empty mask), ``iou``, and whether the mask is imperfect (class docstring)."""
    m = np.asarray(mask, bool)
    s = mask_scores(m, truth)
    missing = 1.0 - s["recall"]
    extra = 1.0 - s["precision"] if m.any() else 0.0
    imperfect = (not m.any()) or missing > params.imperfect_missing or extra > params.imperfect_extra
    return {
        "missing": float(missing),
        "extra": float(extra),
        "iou": float(s["iou"]),
        "imperfect": bool(imperfect),
    }
