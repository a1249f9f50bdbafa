"""Silhouette and outer contour of a light object on a black background (thesis sections 8.3, 8.5.1).

In the functional model of thesis section 8.3 area V4 receives from V3 a segmented two-dimensional
contour of the object. The experiments of section 8.5.1 make that segmentation easy on purpose:
light-coloured objects are shown over a black background. This module is that V3 output for the
simulated rig:

1. :func:`silhouette` -- a grey level is taken per pixel (the largest of the three colour
   channels, so that a saturated light colour such as yellow counts as bright as white) and
   thresholded. The default threshold is a *fixed* grey level of 40 (out of 255): the black
   background renders at 0-10 and shaded object faces rarely fall below 60, while Otsu's
   threshold, which splits the grey histogram into two classes of least within-class
   variance, can land inside the object's own shading range on an image that is nearly all
   background and cut away its dark side. ``threshold="otsu"`` is available for images with a
   less dark background; :func:`grey_margins` measures how far both sides are from the
   threshold. A morphological opening with a 3x3 square removes isolated noise pixels and a
   closing fills one-pixel cracks.
2. :func:`outer_contour` -- the outer boundary of the largest connected component, traced by
   OpenCV (``cv2.findContours`` with ``RETR_EXTERNAL`` and ``CHAIN_APPROX_NONE``), so that
   consecutive points are 8-neighbours, as the Freeman chain code needs. The contour is
   returned with a canonical start (the top-most, then left-most pixel) and a fixed direction
   of travel (counter-clockwise as seen on screen).

A view that gives no usable silhouette raises a :class:`SegmentationError`, the package's
:class:`~recoglib.failures.MeasurementError` (a ``ValueError``) with a reason code of
:data:`V4_SEGMENTATION_FAILURES`: :class:`EmptyMaskError` (``empty_mask``: no object pixels),
:class:`BorderContactError` (``border_contact``: the object touches the image border, so its
outline is not the object's), :class:`ContourTooSmallError` (``contour_too_small``: too few
pixels to classify). Wrong input (an image of the wrong shape) is a plain ``ValueError``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from recoglib.failures import MeasurementError, register_codes

__all__ = [
    "DEFAULT_THRESHOLD",
    "MIN_CONTOUR_POINTS",
    "MIN_AREA",
    "V4_SEGMENTATION_FAILURES",
    "SegmentationError",
    "EmptyMaskError",
    "BorderContactError",
    "ContourTooSmallError",
    "Silhouette",
    "grey_level",
    "silhouette",
    "outer_contour",
    "segment",
    "grey_margins",
]

#: Fixed grey-level threshold (0-255) separating a light object from the black background.
DEFAULT_THRESHOLD = 40
#: Smallest outer contour (in boundary pixels) that :func:`outer_contour` accepts.
MIN_CONTOUR_POINTS = 60
#: Smallest silhouette area (in pixels) that :func:`segment` accepts.
MIN_AREA = 200


#: Reason codes of a view that gives no usable silhouette (see :mod:`recoglib.failures`).
V4_SEGMENTATION_FAILURES = register_codes(
    "v4_segmentation",
    {
        "empty_mask": "no pixel of the image is brighter than the threshold",
        "border_contact": "the silhouette touches the image border: the object is cut and its outline is not its own",
        "contour_too_small": "the silhouette is too small for its contour to carry shape information",
    },
)


class SegmentationError(MeasurementError):
    """The image does not give a usable object silhouette; ``code`` is one of
    :data:`V4_SEGMENTATION_FAILURES` (each subclass has its own)."""

    domain = "v4_segmentation"
    code = ""

    def __init__(self, message: str, **details) -> None:
        super().__init__(self.code, message, **details)


class EmptyMaskError(SegmentationError):
    """No pixel of the image is brighter than the threshold (code ``empty_mask``)."""

    code = "empty_mask"


class BorderContactError(SegmentationError):
    """The silhouette touches the image border: the object is cut and its outline is not its own
    (code ``border_contact``)."""

    code = "border_contact"


class ContourTooSmallError(SegmentationError):
    """The silhouette is too small for its contour to carry shape information (code ``contour_too_small``)."""

    code = "contour_too_small"


@dataclass(frozen=True)
class Silhouette:
    """A segmented object: its mask, its outer contour and where the threshold was put.

    ``contour`` is an ``(N, 2)`` int array of pixel coordinates ``(x, y)`` (column, row),
    8-connected, closed (the last point neighbours the first), counter-clockwise on screen.
    """

    mask: np.ndarray
    contour: np.ndarray
    threshold: float

    @property
    def area(self) -> int:
        """Number of pixels of the kept component."""
        return int(self.mask.sum())

    @property
    def bbox(self) -> tuple[int, int, int, int]:
        """``(x0, y0, x1, y1)`` of the contour, inclusive."""
        x0, y0 = self.contour.min(axis=0)
        x1, y1 = self.contour.max(axis=0)
        return int(x0), int(y0), int(x1), int(y1)


def grey_level(image: np.ndarray) -> np.ndarray:
    """Per-pixel brightness used for thresholding: the largest colour channel, as uint8.

    Accepts an ``(H, W)`` grey image or an ``(H, W, 3)``/``(H, W, 4)`` colour one (alpha ignored).
    """
    img = np.asarray(image)
    if img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] not in (3, 4)):
        raise ValueError(f"image must be (H, W) or (H, W, 3|4), got shape {img.shape}")
    if img.shape[0] < 3 or img.shape[1] < 3:
        raise ValueError(f"image must be at least 3x3 pixels, got shape {img.shape}")
    if img.dtype != np.uint8:
        if not np.issubdtype(img.dtype, np.number) or not np.all(np.isfinite(img)):
            raise ValueError(f"image must be finite numbers, got dtype {img.dtype}")
        if img.min() < 0 or img.max() > 255:
            raise ValueError(f"image values must lie in [0, 255], got [{img.min()}, {img.max()}]")
        img = img.astype(np.uint8)
    if img.ndim == 3:
        # the largest of the three channels: np.maximum over the planes gives the values of
        # img[..., :3].max(axis=2) some 25 times faster than that reduction over a uint8 image
        return np.maximum(np.maximum(img[..., 0], img[..., 1]), img[..., 2])
    return img


def silhouette(image: np.ndarray, threshold: float | str = DEFAULT_THRESHOLD) -> tuple[np.ndarray, float]:
    """Binary mask of the light object on the black background, and the threshold used.

    ``threshold`` is a grey level in ``(0, 255)`` (pixels strictly brighter are object) or
    ``"otsu"``. The mask is cleaned by a 3x3 opening then a 3x3 closing.
    """
    grey = grey_level(image)
    if isinstance(threshold, str):
        if threshold != "otsu":
            raise ValueError(f"threshold must be a grey level or 'otsu', got {threshold!r}")
        level, _ = cv2.threshold(grey, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    else:
        level = float(threshold)
        if not (0.0 < level < 255.0):
            raise ValueError(f"threshold must lie strictly between 0 and 255, got {threshold}")
    mask = (grey > level).astype(np.uint8)
    kernel = np.ones((3, 3), np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, kernel)
    return mask.astype(bool), float(level)


def _canonical(contour: np.ndarray) -> np.ndarray:
    """Start at the top-most then left-most point; travel counter-clockwise on screen."""
    x = contour[:, 0].astype(np.float64)
    y = contour[:, 1].astype(np.float64)
    # Shoelace area in image coordinates (y down): positive means clockwise on screen.
    signed = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    if signed > 0:
        contour = contour[::-1]
    start = np.lexsort((contour[:, 0], contour[:, 1]))[0]
    return np.roll(contour, -start, axis=0)


def outer_contour(mask: np.ndarray, min_points: int = MIN_CONTOUR_POINTS, allow_border: bool = False) -> np.ndarray:
    """Outer contour of the largest connected component of ``mask`` as an ``(N, 2)`` int array.

    Points are ``(x, y)`` pixel coordinates, 8-connected (``CHAIN_APPROX_NONE``), closed
    (no repeated end point), starting at the top-most then left-most pixel and running
    counter-clockwise on screen. Raises :class:`EmptyMaskError` for an empty mask,
    :class:`BorderContactError` if the component touches the image border (unless
    ``allow_border``) and :class:`ContourTooSmallError` if it has fewer than ``min_points``
    boundary points.
    """
    m = np.asarray(mask)
    if m.ndim != 2:
        raise ValueError(f"mask must be a 2-D array, got shape {m.shape}")
    if int(min_points) < 8:
        raise ValueError(f"min_points must be at least 8, got {min_points}")
    m8 = (m != 0).astype(np.uint8)
    if not m8.any():
        raise EmptyMaskError(f"the mask of shape {m.shape} has no object pixel")
    contours, _ = cv2.findContours(m8, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    areas = np.array([cv2.contourArea(c) for c in contours]) + np.array([len(c) for c in contours]) * 1e-6
    best = contours[int(np.argmax(areas))].reshape(-1, 2).astype(np.int64)
    h, w = m8.shape
    if not allow_border:
        touches = (
            best[:, 0].min() == 0 or best[:, 1].min() == 0 or best[:, 0].max() == w - 1 or best[:, 1].max() == h - 1
        )
        if touches:
            x0, y0 = best.min(axis=0)
            x1, y1 = best.max(axis=0)
            raise BorderContactError(
                f"the object touches the image border (bbox x {x0}-{x1}, y {y0}-{y1} in a {w}x{h} image): "
                "its outline is cut, move the camera back or re-centre it"
            )
    if len(best) < int(min_points):
        raise ContourTooSmallError(
            f"the largest contour has {len(best)} points, fewer than the {int(min_points)} needed to classify"
        )
    return _canonical(best)


def segment(
    image: np.ndarray,
    threshold: float | str = DEFAULT_THRESHOLD,
    *,
    min_points: int = MIN_CONTOUR_POINTS,
    min_area: int = MIN_AREA,
) -> Silhouette:
    """Silhouette of the largest light object in ``image``: mask of that component and its contour.

    Combines :func:`silhouette` and :func:`outer_contour`; the kept mask is the filled outer
    contour (holes such as a handle's are filled, V4 here sees the outline only).
    """
    mask, level = silhouette(image, threshold)
    contour = outer_contour(mask, min_points=min_points)
    filled = np.zeros(mask.shape, np.uint8)
    cv2.drawContours(filled, [contour.reshape(-1, 1, 2).astype(np.int32)], -1, 1, thickness=cv2.FILLED)
    area = int(filled.sum())
    if area < int(min_area):
        raise ContourTooSmallError(f"the silhouette covers {area} pixels, fewer than the {int(min_area)} needed")
    return Silhouette(mask=filled.astype(bool), contour=contour, threshold=level)


def grey_margins(image: np.ndarray, mask: np.ndarray, border: int = 2, percentile: float = 1.0) -> tuple[float, float]:
    """How clearly ``mask`` stands out: the brightest background and a low percentile of the object.

    Returns ``(background_max, object_low)``: the largest grey level (:func:`grey_level`) outside
    the mask grown by ``border`` pixels, and the ``percentile``-th percentile inside the mask
    shrunk by ``border`` pixels (so that the anti-aliased rim counts on neither side). A fixed
    threshold works when it lies between the two.
    """
    grey = grey_level(image)
    m = np.asarray(mask, dtype=bool)
    if m.shape != grey.shape:
        raise ValueError(f"mask must have the image's shape {grey.shape}, got {m.shape}")
    if not (0.0 <= float(percentile) <= 100.0) or int(border) < 0:
        raise ValueError(f"percentile must lie in [0, 100] and border be >= 0, got {percentile}, {border}")
    kernel = np.ones((2 * int(border) + 1, 2 * int(border) + 1), np.uint8)
    inner = cv2.erode(m.astype(np.uint8), kernel).astype(bool)
    outer = ~cv2.dilate(m.astype(np.uint8), kernel).astype(bool)
    if not inner.any() or not outer.any():
        raise ValueError("the mask leaves no object or no background pixel once shrunk and grown")
    return float(grey[outer].max()), float(np.percentile(grey[inner], percentile))
