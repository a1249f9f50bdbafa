"""The table-top 3D pipeline: from a depth camera's cloud to object candidates on the table.

This is the pre-processing of Kasaei et al. (2015, section 3), which the cue-integration chapter
(Madry et al. 2012) and the capstone share. Each step is a function of its own, and
:func:`segment_tabletop` runs them in order:

1. **Region of interest** (:func:`crop_box`): keep the points inside an axis-aligned box of the
   world frame around the table (Kasaei et al. crop a cube in front of the robot).
2. **Voxel grid** (:func:`voxel_grid`): one point per occupied cube of side ``voxel_size``, the
   mean of the points in it; every input point remembers its voxel, so that whatever is decided
   for a voxel (table, object *k*) is carried back to every pixel.
3. **Dominant plane by RANSAC** (:func:`fit_plane_ransac`): planes through random triples of
   voxels, ``plane_iterations`` of them (200 in the paper), scored all at once as one matrix
   product; the plane with most voxels within ``plane_distance`` (20 mm in the paper) wins, and
   is refitted by least squares to its inliers. Its normal is turned to point up (+z).
4. **Polygonal prism** (:func:`points_above_polygon`): the table's outline is the convex hull of
   its inliers in the plane; the objects are the points whose projection falls inside it and
   whose height above the plane lies in ``[min_height, max_height]``.
5. **Euclidean clustering** (:func:`euclidean_clusters`): voxels closer than
   ``cluster_tolerance`` are linked, and each connected group of ``min_cluster_size`` to
   ``max_cluster_size`` voxels is an object candidate.

6. **A candidate's outline by colour** (:class:`ColourRefinement`, :func:`refine_pixel_labels`;
   an option, not a step of Kasaei et al.'s pipeline): a stereo head's depth fattens occluding
   edges and leaves holes where matching fails, so a candidate's image mask, the pixels of its
   depth points, spills over its outline and misses its textureless parts. Madry et al.'s robot
   segments with colour and disparity together (their ref. [13], a multi-cue segmentation
   {cite}`bjorkman2010`), and the thesis's V4 reads the outline a 2D segmentation gives; here
   each candidate's mask seeds a colour model of object and surroundings that re-cuts it
   (GrabCut {cite}`rother2004`). The candidates themselves, their points and their scores stay
   the depth segmentation's.

:func:`score_segmentation` compares the candidates with the simulator's ground-truth masks
(precision, recall and IoU per object, from :func:`pixel_overlaps`, the pixels each object and
candidate share), which a real robot does not have and the book uses to show where the pipeline
fails.

RANSAC draws its triples from ``recoglib.rng(seed)``: the same cloud and seed give the same
segmentation. No step loops over points in Python.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy import sparse
from scipy.optimize import linear_sum_assignment
from scipy.spatial import ConvexHull, QhullError, cKDTree

from recoglib import rng as make_rng
from recoglib.failures import MeasurementError, register_codes
from recoglib.sim.scene import TABLE
from recoglib.validation import count, real

__all__ = [
    "TABLETOP_FAILURES",
    "ColourRefinement",
    "candidate_outlines",
    "NoTableError",
    "ObjectCandidate",
    "PixelOverlaps",
    "TabletopParams",
    "TabletopSegmentation",
    "crop_box",
    "euclidean_clusters",
    "fit_plane_ransac",
    "points_above_polygon",
    "pixel_overlaps",
    "refine_pixel_labels",
    "score_segmentation",
    "segment_tabletop",
    "voxel_grid",
]


#: Reason codes of a cloud the table-top pipeline cannot segment (see :mod:`recoglib.failures`).
TABLETOP_FAILURES = register_codes(
    "tabletop",
    {
        "no_table_plane": "no table plane was found in the cloud: too few points in the region of interest, "
        "no plane of the allowed tilt, or a degenerate outline",
    },
)


class NoTableError(MeasurementError):
    """No table plane could be found in the cloud (reason code ``"no_table_plane"`` of
    :data:`TABLETOP_FAILURES`): too few points in the region of interest, no plane of the allowed
    tilt, or a degenerate outline. A measurement failure, not bad input; a
    :class:`~recoglib.failures.MeasurementError`, so ``err.code`` and ``err.failure`` give the code."""

    domain = "tabletop"
    code = "no_table_plane"

    def __init__(self, message: str, **details) -> None:
        super().__init__(self.code, message, **details)


def _table_roi() -> tuple[tuple[float, float, float], tuple[float, float, float]]:

    (cx, cy), (sx, sy) = TABLE.centre, TABLE.size
    lower = (cx - sx / 2 - 0.05, cy - sy / 2 - 0.05, TABLE.height - 0.05)
    upper = (cx + sx / 2 + 0.05, cy + sy / 2 + 0.05, TABLE.height + 0.50)
    return lower, upper


_ROI_LOWER, _ROI_UPPER = _table_roi()


MAX_PLANE_ITERATIONS = 10_000
"""Most RANSAC hypotheses :func:`fit_plane_ransac` scores (the paper: 200): each block of 4096 points
is scored against all of them at once, 4096 x 10,000 distances (330 MB) at this bound."""


@dataclass(frozen=True)
class TabletopParams:
    """Parameters of :func:`segment_tabletop` (lengths in metres).

    Attributes
    ----------
    roi_lower, roi_upper
        Opposite corners of the region of interest, an axis-aligned box in the world frame.
        The default holds the rig's table with 5 cm to spare and 0.5 m of space above it.
    voxel_size
        Side of the voxel grid's cubes (5 mm).
    plane_distance
        RANSAC inlier distance to the plane (20 mm, Kasaei et al. 2015).
    plane_iterations
        Number of RANSAC hypotheses (200, Kasaei et al. 2015).
    max_tilt_deg
        Largest angle between the plane's normal and the world's z axis for a plane to count as
        the table (``None``: any plane, as in the paper; the default 30 deg keeps a wall from
        winning when the region of interest holds more wall than table).
    min_height, max_height
        The prism above the table: an object point lies between these heights above the plane.
        ``min_height`` (12 mm) clears the plane's inlier band of depth noise.
    cluster_tolerance
        Largest gap between two voxels of one object (Euclidean clustering), 15 mm.
    min_cluster_size, max_cluster_size
        Voxel counts an object candidate must have (smaller groups are noise, larger ones are
        not table-top objects).
    """

    roi_lower: tuple[float, float, float] = _ROI_LOWER
    roi_upper: tuple[float, float, float] = _ROI_UPPER
    voxel_size: float = 0.005
    plane_distance: float = 0.02
    plane_iterations: int = 200
    max_tilt_deg: float | None = 30.0
    min_height: float = 0.012
    max_height: float = 0.45
    cluster_tolerance: float = 0.015
    min_cluster_size: int = 20
    max_cluster_size: int = 50_000

    def __post_init__(self) -> None:
        lo = np.asarray(self.roi_lower, dtype=float)
        hi = np.asarray(self.roi_upper, dtype=float)
        if lo.shape != (3,) or hi.shape != (3,) or not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ValueError(
                f"roi_lower and roi_upper must be three finite numbers each, got {self.roi_lower!r}, {self.roi_upper!r}"
            )
        if not np.all(hi > lo):
            raise ValueError(f"roi_upper must exceed roi_lower on every axis, got {lo.tolist()} and {hi.tolist()}")
        for name in ("voxel_size", "plane_distance", "max_height", "cluster_tolerance"):
            value = real(name, getattr(self, name), unit="m")
            if value <= 0:
                raise ValueError(f"{name} must be a positive length in metres, got {value}")
        real("min_height", self.min_height, unit="m")
        if not 0 <= self.min_height < self.max_height:
            raise ValueError(
                f"min_height must be in [0, max_height), got {float(self.min_height)} and {float(self.max_height)}"
            )
        count("plane_iterations", self.plane_iterations, minimum=1, maximum=MAX_PLANE_ITERATIONS, what="hypotheses")
        if self.max_tilt_deg is not None:
            real("max_tilt_deg", self.max_tilt_deg, unit="deg", low=0.0, high=90.0, low_open=True)
        count("min_cluster_size", self.min_cluster_size, minimum=1, what="voxels")
        count("max_cluster_size", self.max_cluster_size, minimum=1, what="voxels")
        if not 1 <= self.min_cluster_size <= self.max_cluster_size:
            raise ValueError(
                "cluster sizes must satisfy 1 <= min_cluster_size <= max_cluster_size, "
                f"got {self.min_cluster_size} and {self.max_cluster_size}"
            )


def _check_points(points, what: str = "points") -> np.ndarray:
    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ValueError(f"{what} must be an (N, 3) array, got shape {np.shape(points)}")
    if not np.all(np.isfinite(P)):
        raise ValueError(
            f"{what} must be finite: {int(np.count_nonzero(~np.isfinite(P).all(axis=1)))} rows hold NaN or inf"
        )
    return P


def crop_box(points, lower, upper) -> np.ndarray:
    """Boolean mask of the points inside the axis-aligned box ``lower <= p <= upper``."""
    P = _check_points(points)
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    return np.all((P >= lo) & (P <= hi), axis=1)


def voxel_grid(points, voxel_size: float) -> tuple[np.ndarray, np.ndarray]:
    """Down-sample to one point per occupied voxel: ``(centroids (M, 3), voxel_of (N,))``.

    Voxels are the cubes ``floor(p / voxel_size)``; each output point is the mean of the input
    points in its voxel (PCL's ``VoxelGrid``), and ``voxel_of[i]`` is the row of ``centroids``
    that input point ``i`` went into. Voxels are ordered by their integer coordinates, so the
    result does not depend on the order of the input points.
    """
    P = _check_points(points)
    if not np.isfinite(voxel_size) or voxel_size <= 0:
        raise ValueError(f"voxel_size must be a positive length in metres, got {float(voxel_size)}")
    if len(P) == 0:
        return np.empty((0, 3)), np.empty(0, dtype=np.int64)
    keys = np.floor(P / voxel_size).astype(np.int64)
    keys -= keys.min(axis=0)
    span = keys.max(axis=0) + 1
    if float(span[0]) * float(span[1]) * float(span[2]) >= 2.0**62:
        raise ValueError(f"the cloud spans too many voxels of {float(voxel_size)} m to index")
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]  # lexicographic order of (i, j, k)
    _, voxel_of, counts = np.unique(flat, return_inverse=True, return_counts=True)
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, voxel_of, P)
    return sums / counts[:, None], voxel_of


def _plane_through(points: np.ndarray) -> np.ndarray:
    """Least-squares plane ``(n, d)`` with ``n . p + d = 0`` and ``|n| = 1`` through the points."""
    c = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - c, full_matrices=False)
    n = vt[-1]
    return np.append(n, -n @ c)


def fit_plane_ransac(
    points, distance: float = 0.02, iterations: int = 200, seed=0, max_tilt_deg: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The dominant plane by RANSAC: ``(plane (4,), inliers (N,) bool)``.

    ``plane = (a, b, c, d)`` with unit normal ``(a, b, c)`` pointing up (``c >= 0``) and
    ``a x + b y + c z + d = 0``. All ``iterations`` hypotheses (planes through three random
    points) are scored at once; the one with most points within ``distance`` wins (ties: the
    first drawn) and is refitted by least squares to its inliers. With ``max_tilt_deg`` only
    planes whose normal is within that angle of +z are considered.

    Raises :class:`NoTableError` when there are fewer than three points or no plane qualifies.
    """
    P = _check_points(points)
    iterations = count("iterations", iterations, minimum=1, maximum=MAX_PLANE_ITERATIONS, what="hypotheses")
    distance = real("distance", distance, unit="m", low=0.0, low_open=True)
    if max_tilt_deg is not None:
        max_tilt_deg = real("max_tilt_deg", max_tilt_deg, unit="deg", low=0.0, high=90.0, low_open=True)
    if len(P) < 3:
        raise NoTableError(f"a plane needs at least 3 points, got {len(P)}")
    gen = make_rng(seed)
    triples = P[gen.integers(0, len(P), size=(int(iterations), 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-12
    normals[ok] /= norms[ok, None]
    normals[normals[:, 2] < 0] *= -1
    if max_tilt_deg is not None:
        ok &= normals[:, 2] >= np.cos(np.radians(max_tilt_deg))
    if not np.any(ok):
        raise NoTableError("no RANSAC hypothesis gave a plane of the allowed tilt")
    offsets = -np.einsum("ij,ij->i", normals, triples[:, 0])
    # (N, 3) @ (3, H): distances of every point to every hypothesis, one BLAS call per block
    counts = np.zeros(len(normals), dtype=np.int64)
    Nt, lo, hi = normals[ok].T.copy(), offsets[ok] - distance, offsets[ok] + distance
    for start in range(0, len(P), 4096):  # blocks that stay in cache
        s = P[start : start + 4096] @ Nt  # n . p for every point and hypothesis
        counts[ok] += np.count_nonzero((s >= -hi) & (s <= -lo), axis=0)
    best = int(np.argmax(np.where(ok, counts, -1)))
    inliers = np.abs(P @ normals[best] + offsets[best]) <= distance
    plane = _plane_through(P[inliers])
    if plane[2] < 0:
        plane = -plane
    if max_tilt_deg is not None and plane[2] < np.cos(np.radians(max_tilt_deg)):
        raise NoTableError("the dominant plane is tilted beyond max_tilt_deg")
    inliers = np.abs(P @ plane[:3] + plane[3]) <= distance
    return plane, inliers


def _plane_basis(normal: np.ndarray) -> np.ndarray:
    """Two unit vectors spanning the plane with this normal, as a (3, 2) matrix."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(normal, helper)
    e1 /= np.linalg.norm(e1)
    return np.column_stack((e1, np.cross(normal, e1)))


def points_above_polygon(points, plane, polygon_points, min_height: float, max_height: float) -> np.ndarray:
    """The polygonal prism: mask of the points above the convex hull of ``polygon_points``.

    A point is kept when its height ``h = n . p + d`` above ``plane`` lies in
    ``[min_height, max_height]`` and its projection onto the plane falls inside the convex hull
    of the projected ``polygon_points`` (the table's inliers).
    """
    P = _check_points(points)
    Q = _check_points(polygon_points, "polygon_points")
    plane = np.asarray(plane, dtype=float)
    n, d = plane[:3], plane[3]
    basis = _plane_basis(n)
    try:
        hull = ConvexHull(Q @ basis)
    except (QhullError, ValueError) as exc:
        raise NoTableError(f"the table's outline is degenerate ({len(Q)} inlier points)") from exc
    h = P @ n + d
    uv = P @ basis
    inside = np.all(uv @ hull.equations[:, :2].T + hull.equations[:, 2] <= 1e-9, axis=1)
    return inside & (h >= min_height) & (h <= max_height)


def euclidean_clusters(points, tolerance: float, min_size: int = 1, max_size: int | None = None) -> np.ndarray:
    """Euclidean clustering: ``labels (N,)``, -1 for points in no kept cluster.

    Points closer than ``tolerance`` are linked (a k-d tree finds the pairs), and every
    connected component of ``min_size`` to ``max_size`` points is one cluster. Clusters are
    numbered by decreasing size, ties by their first point.
    """
    P = _check_points(points)
    labels = np.full(len(P), -1, dtype=np.int64)
    if len(P) == 0:
        return labels
    pairs = cKDTree(P).query_pairs(r=tolerance, output_type="ndarray")
    graph = sparse.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(P), len(P)))
    _, comp = sparse.csgraph.connected_components(graph, directed=False)
    sizes = np.bincount(comp)
    max_size = len(P) if max_size is None else max_size
    keep = np.nonzero((sizes >= min_size) & (sizes <= max_size))[0]
    first = np.full(len(sizes), len(P))
    np.minimum.at(first, comp, np.arange(len(P)))
    order = keep[np.lexsort((first[keep], -sizes[keep]))]
    remap = np.full(len(sizes), -1, dtype=np.int64)
    remap[order] = np.arange(len(order))
    return remap[comp]


@dataclass(frozen=True)
class ObjectCandidate:
    """One segmented object: its points (world frame) and where they came from.

    Attributes
    ----------
    points
        (N, 3) world-frame points of the object, at full resolution (every input point whose
        voxel belongs to the cluster).
    index
        (N,) rows of those points in the input cloud; for an image input, rows of
        ``CameraImage.points_world()`` (its valid pixels in row-major order).
    colours
        (N, 3) uint8 colours when the input had them, else ``None``.
    centroid
        Mean of ``points``.
    height
        Height of the highest point above the table plane.
    """

    points: np.ndarray = field(repr=False)
    index: np.ndarray = field(repr=False)
    colours: np.ndarray | None = field(repr=False)
    centroid: np.ndarray
    height: float

    @property
    def n_points(self) -> int:
        """Number of points of the candidate."""
        return len(self.points)

    def to_open3d(self):
        """The candidate as an ``open3d.geometry.PointCloud`` (coloured when colours are known)."""
        import open3d as o3d

        pcd = o3d.geometry.PointCloud()
        pcd.points = o3d.utility.Vector3dVector(self.points)
        if self.colours is not None:
            pcd.colors = o3d.utility.Vector3dVector(self.colours.astype(np.float64) / 255.0)
        return pcd


@dataclass(frozen=True)
class TabletopSegmentation:
    """What :func:`segment_tabletop` found.

    ``labels`` has one entry per input point: ``-2`` table, ``-1`` neither (outside the region,
    below or beside the table, noise), ``k >= 0`` object candidate ``k``. For an image input,
    ``pixel_labels`` is the same as an (H, W) map (-1 also where the image has no depth).
    """

    plane: np.ndarray
    labels: np.ndarray = field(repr=False)
    objects: tuple[ObjectCandidate, ...]
    params: TabletopParams = field(repr=False)
    image_shape: tuple[int, int] | None = None
    valid_mask: np.ndarray | None = field(default=None, repr=False)

    @property
    def table_mask(self) -> np.ndarray:
        """Per input point, whether it lies on the table (label ``-2``)."""
        return self.labels == -2

    @property
    def pixel_labels(self) -> np.ndarray:
        """``labels`` as an (H, W) map of the image, -1 where it has no depth; ValueError for a bare cloud."""
        if self.valid_mask is None:
            raise ValueError("pixel_labels needs a segmentation of a CameraImage, not of a bare cloud")
        out = np.full(self.valid_mask.shape, -1, dtype=np.int64)
        out[self.valid_mask] = self.labels
        return out

    def mask(self, k: int) -> np.ndarray:
        """(H, W) boolean mask of object candidate ``k`` (image input only)."""
        if not 0 <= k < len(self.objects):
            raise ValueError(f"object index must be in [0, {len(self.objects)}), got {k}")
        return self.pixel_labels == k


def segment_tabletop(source, params: TabletopParams = TabletopParams(), seed=0, colours=None) -> TabletopSegmentation:
    """Segment the objects standing on the table: the pipeline of the module docstring.

    ``source`` is a :class:`recoglib.sim.CameraImage` (its valid pixels, world frame, with their
    colours) or an (N, 3) array of world-frame points (optionally with ``colours`` (N, 3)).
    Raises :class:`NoTableError` when no table is found; bad input raises ``ValueError``.
    """
    if not isinstance(params, TabletopParams):
        raise ValueError(f"params must be a TabletopParams, got {type(params).__name__}")
    image_shape = valid = None
    if hasattr(source, "points_world") and hasattr(source, "valid"):
        valid = source.valid
        image_shape = valid.shape
        P = source.points_world()
        colours = source.colours()
    else:
        P = _check_points(source)
        if colours is not None:
            colours = np.asarray(colours)
            if colours.shape != P.shape:
                raise ValueError(f"colours must have the shape of the points {P.shape}, got {colours.shape}")
    if len(P) == 0:
        raise ValueError("the cloud is empty: nothing to segment")

    labels = np.full(len(P), -1, dtype=np.int64)
    roi = np.nonzero(crop_box(P, params.roi_lower, params.roi_upper))[0]
    if len(roi) < 3:
        raise NoTableError(f"only {len(roi)} points lie in the region of interest")
    voxels, voxel_of = voxel_grid(P[roi], params.voxel_size)
    plane, table_vox = fit_plane_ransac(
        voxels, params.plane_distance, params.plane_iterations, seed=seed, max_tilt_deg=params.max_tilt_deg
    )
    above_vox = points_above_polygon(voxels, plane, voxels[table_vox], params.min_height, params.max_height)
    vox_label = np.full(len(voxels), -1, dtype=np.int64)
    vox_label[table_vox & ~above_vox] = -2
    idx = np.nonzero(above_vox)[0]
    vox_label[idx] = euclidean_clusters(
        voxels[idx], params.cluster_tolerance, params.min_cluster_size, params.max_cluster_size
    )
    labels[roi] = vox_label[voxel_of]

    objects = []
    heights = P @ plane[:3] + plane[3]
    for k in range(int(vox_label.max(initial=-1)) + 1):
        rows = np.nonzero(labels == k)[0]
        objects.append(
            ObjectCandidate(
                points=P[rows],
                index=rows,
                colours=None if colours is None else colours[rows],
                centroid=P[rows].mean(axis=0),
                height=float(heights[rows].max()),
            )
        )
    return TabletopSegmentation(plane, labels, tuple(objects), params, image_shape, valid)


@dataclass(frozen=True)
class PixelOverlaps:
    """The valid pixels the true objects and the candidates of one segmentation share
    (:func:`pixel_overlaps`): the one count behind :func:`score_segmentation` and behind
    :class:`recoglib.scenes.Candidate`'s objects per candidate and majority object.

    - ``body_ids``: the objects' PyBullet ids, in the order given;
    - ``shared`` (objects x candidates): the valid pixels of object ``i`` that candidate ``k`` holds;
    - ``true_pixels`` (one per object) and ``found_pixels`` (one per candidate): their valid pixels.
    """

    body_ids: tuple[int, ...]
    shared: np.ndarray = field(repr=False)
    true_pixels: np.ndarray = field(repr=False)
    found_pixels: np.ndarray = field(repr=False)

    def iou(self) -> np.ndarray:
        """Intersection over union of every object and candidate (objects x candidates; 0 where neither has a pixel)."""
        union = self.true_pixels[:, None] + self.found_pixels[None, :] - self.shared
        return np.divide(self.shared, union, out=np.zeros_like(self.shared), where=union > 0)

    def objects_per_candidate(self, share: float) -> np.ndarray:
        """Per candidate, how many objects hold at least ``share`` (a fraction in (0, 1]) of its
        pixels; 0 for a candidate with no valid pixel."""
        share = real("share", share, low=0.0, high=1.0, low_open=True)
        found = self.found_pixels
        return (self.shared >= share * found[None, :]).sum(axis=0).astype(np.int64) * (found > 0)

    def majority(self) -> np.ndarray:
        """Per candidate, the index (into ``body_ids``) of the object holding more than half of its
        pixels, -1 where none does (the table, an even split, or no valid pixel)."""
        if not len(self.body_ids):
            return np.full(len(self.found_pixels), -1, dtype=np.int64)
        top = self.shared.argmax(axis=0)
        held = self.shared.max(axis=0) > 0.5 * self.found_pixels
        return np.where(held & (self.found_pixels > 0), top, -1).astype(np.int64)

    def scores(self) -> list[dict]:
        """The rows of :func:`score_segmentation`: true and found objects paired one to one so
        that the summed IoU is largest (Hungarian assignment), one row per object."""
        inter, true_n, found_n = self.shared, self.true_pixels, self.found_pixels
        iou = self.iou()
        n, K = inter.shape
        rows_, cols_ = linear_sum_assignment(-iou) if K and n else (np.array([], int), np.array([], int))
        pair = dict(zip(rows_.tolist(), cols_.tolist(), strict=True))
        out = []
        for i, b in enumerate(self.body_ids):
            k = pair.get(i, -1)
            if k >= 0 and inter[i, k] == 0:
                k = -1
            tp = inter[i, k] if k >= 0 else 0.0
            fn = found_n[k] if k >= 0 else 0.0
            out.append(
                {
                    "body": b,
                    "true_pixels": int(true_n[i]),
                    "candidate": int(k),
                    "found_pixels": int(fn),
                    "precision": float(tp / fn) if fn else 0.0,
                    "recall": float(tp / true_n[i]) if true_n[i] else 0.0,
                    "iou": float(iou[i, k]) if k >= 0 else 0.0,
                }
            )
        return out


def pixel_overlaps(segmentation: TabletopSegmentation, image, body_ids) -> PixelOverlaps:
    """The valid pixels each of ``body_ids`` (the PyBullet ids of the objects on the table, each
    once) shares with each candidate of ``segmentation``, by the simulator's segmentation mask
    of ``image`` (the :class:`~recoglib.sim.CameraImage` that was segmented): one ``bincount``
    over the pixels, no loop over objects."""
    if segmentation.valid_mask is None:
        raise ValueError("pixel_overlaps needs a segmentation of a CameraImage, not of a bare cloud")
    if image.valid.shape != segmentation.valid_mask.shape:
        raise ValueError(f"image of shape {image.valid.shape} is not the one segmented ({segmentation.image_shape})")
    ids = np.array([int(b) for b in body_ids], dtype=np.int64)
    if len(np.unique(ids)) != len(ids):
        raise ValueError(f"body_ids must name each object once, got {ids.tolist()}")
    found = np.asarray(segmentation.labels).ravel()
    n, K = len(ids), len(segmentation.objects)
    if n == 0:  # no objects to score: the simulator's mask is not read
        found_n = np.bincount(found[found >= 0], minlength=K).astype(float)
        return PixelOverlaps((), np.zeros((0, K)), np.zeros(0), found_n)
    if ids.min() < 0:
        raise ValueError(f"body_ids must be PyBullet body ids (0 or more), got {ids.tolist()}")
    truth = np.asarray(image.segmentation[segmentation.valid_mask]).ravel()
    # each pixel's object row plus one (0: background, table, robot, an object not asked about)
    top = int(ids.max()) + 1
    lut = np.zeros(top + 2, dtype=np.int64)
    lut[ids + 1] = np.arange(1, n + 1)
    row = lut[np.clip(truth, -1, top) + 1]
    # one count of (object row + 1, candidate + 1) pairs; row and column 0 hold what is neither
    col = np.maximum(found, -1) + 1
    pairs = np.bincount(row * (K + 1) + col, minlength=(n + 1) * (K + 1)).reshape(n + 1, K + 1)
    shared = pairs[1:, 1:].astype(float)
    true_n = pairs[1:, :].sum(axis=1).astype(float)
    found_n = pairs[:, 1:].sum(axis=0).astype(float)
    return PixelOverlaps(tuple(int(b) for b in ids), shared, true_n, found_n)


def score_segmentation(segmentation: TabletopSegmentation, image, body_ids) -> list[dict]:
    """Score the candidates against the simulator's ground truth, one row per true object.

    ``image`` is the :class:`~recoglib.sim.CameraImage` that was segmented and ``body_ids`` the
    PyBullet ids of the objects on the table (the pixels they share: :func:`pixel_overlaps`). True
    and found objects are paired one to one so that the summed IoU is largest (Hungarian
    assignment on the valid pixels). Each row holds
    ``body``, ``true_pixels``, ``candidate`` (index, or -1 when none overlaps), ``found_pixels``,
    ``precision`` (share of the candidate's pixels that are the object), ``recall`` (share of the
    object's visible pixels the candidate covers) and ``iou``.
    """
    return pixel_overlaps(segmentation, image, body_ids).scores()


@dataclass(frozen=True)
class ColourRefinement:
    """Step 6 of the module docstring: each depth candidate's image mask re-cut by colour.

    For candidate ``k`` (its mask ``M``, the pixels of its depth points) a GrabCut
    {cite}`rother2004` is seeded with ``M`` eroded by ``band_px`` as sure object, ``M`` itself as
    probable object, the ring out to ``M`` dilated by ``2 band_px`` as probable surroundings and
    everything beyond as sure surroundings; ``iterations`` rounds of its colour models and graph
    cut give the re-cut mask, of which the largest connected part is kept. The re-cut mask may
    take pixels without depth (a textureless face the stereo matcher left empty) and drop pixels
    that got the object's depth from a fattened edge. Candidates are re-cut nearest the camera
    last, so that an occluding candidate keeps the pixels two re-cut masks share.

    ``band_px`` (6) and ``iterations`` (4) are our choices, not fitted: the band is about the
    width by which the stereo head's 5 px block and its left-right check fatten an edge at the
    capstone's 0.75-0.8 m, and four rounds are GrabCut's usual few.
    """

    band_px: int = 6
    iterations: int = 4

    def __post_init__(self):
        count("band_px", self.band_px, minimum=1, maximum=50, what="pixels")
        count("iterations", self.iterations, minimum=1, maximum=20, what="GrabCut rounds")


def refine_pixel_labels(rgb, pixel_labels, order, refinement: ColourRefinement = ColourRefinement()) -> np.ndarray:
    """The candidates' masks of ``pixel_labels`` (H x W, ``k >= 0`` candidate ``k``) re-cut by
    colour in the image ``rgb`` (H x W x 3, uint8), in the candidates' ``order`` (later wins a
    shared pixel): an (H, W) label map, -1 elsewhere (:class:`ColourRefinement`). A candidate
    whose mask is too small to seed both colour models keeps its mask."""
    if not isinstance(refinement, ColourRefinement):
        raise ValueError(f"refinement must be a ColourRefinement, got {type(refinement).__name__}")
    labels = np.asarray(pixel_labels)
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[:2] != labels.shape or img.shape[2] < 3:
        raise ValueError(f"rgb must be an H x W x 3 image of the labels' shape {labels.shape}, got {img.shape}")
    bgr = np.ascontiguousarray(img[..., 2::-1]).astype(np.uint8)
    kernel = np.ones((3, 3), np.uint8)
    out = np.full(labels.shape, -1, dtype=np.int64)
    for k in order:
        m = (labels == int(k)).astype(np.uint8)
        inner = cv2.erode(m, kernel, iterations=refinement.band_px)
        outer = cv2.dilate(m, kernel, iterations=2 * refinement.band_px)
        cut = m.astype(bool)
        if inner.any() and outer.sum() > m.sum():
            gc = np.full(m.shape, cv2.GC_BGD, np.uint8)
            gc[outer > 0] = cv2.GC_PR_BGD
            gc[m > 0] = cv2.GC_PR_FGD
            gc[inner > 0] = cv2.GC_FGD
            cv2.setRNGSeed(0)
            cv2.grabCut(
                bgr, gc, None, np.zeros((1, 65)), np.zeros((1, 65)), refinement.iterations, cv2.GC_INIT_WITH_MASK
            )
            got = ((gc == cv2.GC_FGD) | (gc == cv2.GC_PR_FGD)).astype(np.uint8)
            n, part, stats, _ = cv2.connectedComponentsWithStats(got)
            if n > 1:
                cut = part == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        out[cut] = int(k)
    return out


def candidate_outlines(
    segmentation: TabletopSegmentation, image, refinement: ColourRefinement = ColourRefinement()
) -> np.ndarray:
    """The outlines of ``segmentation``'s candidates in the :class:`~recoglib.sim.CameraImage`
    ``image`` they were segmented from, each depth mask re-cut by colour
    (:func:`refine_pixel_labels`, the candidate nearest the camera last, so that an occluder keeps
    the pixels two outlines share): an (H, W) map, ``k`` inside candidate ``k``'s outline, -1
    elsewhere."""
    if segmentation.valid_mask is None:
        raise ValueError("candidate_outlines needs a segmentation of a CameraImage")
    cam = np.asarray(image.T_world_cam)[:3, 3]
    dist = [float(np.linalg.norm(o.centroid - cam)) for o in segmentation.objects]
    far_first = sorted(range(len(dist)), key=lambda k: -dist[k])
    return refine_pixel_labels(image.rgb, segmentation.pixel_labels, far_first, refinement)
