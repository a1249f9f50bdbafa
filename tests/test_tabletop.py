"""The table-top pipeline: each step on constructed clouds, then the whole on a rendered scene."""

import numpy as np
import pytest

from recoglib.failures import MeasurementError
from recoglib.tabletop import (
    NoTableError,
    TabletopParams,
    crop_box,
    euclidean_clusters,
    fit_plane_ransac,
    pixel_overlaps,
    points_above_polygon,
    score_segmentation,
    segment_tabletop,
    voxel_grid,
)


def _table(n=20000, z=0.15, noise=0.002, seed=0):
    g = np.random.default_rng(seed)
    return np.column_stack([g.uniform(0.4, 1.0, n), g.uniform(-0.4, 0.4, n), z + g.normal(0, noise, n)])


def _box(centre, size, n=3000, seed=1):
    g = np.random.default_rng(seed)
    return np.asarray(centre) + (g.random((n, 3)) - 0.5) * np.asarray(size)


def test_crop_box_is_inclusive():
    P = np.array([[0, 0, 0], [1, 1, 1], [0.5, 0.5, 1.0001]])
    assert crop_box(P, (0, 0, 0), (1, 1, 1)).tolist() == [True, True, False]


def test_voxel_grid_means_and_inverse():
    P = np.array([[0.001, 0.001, 0.001], [0.003, 0.001, 0.001], [0.012, 0.0, 0.0], [0.011, 0.001, 0.002]])
    V, of = voxel_grid(P, 0.01)
    assert len(V) == 2
    np.testing.assert_allclose(V[of[0]], [0.002, 0.001, 0.001])
    np.testing.assert_allclose(V[of[2]], [0.0115, 0.0005, 0.001])
    assert of[0] == of[1] and of[2] == of[3] and of[0] != of[2]
    # independent of the input order
    V2, _ = voxel_grid(P[::-1], 0.01)
    np.testing.assert_allclose(V, V2)


def test_ransac_finds_the_table_and_turns_its_normal_up():
    P = np.vstack([_table(), _box((0.7, 0.0, 0.25), (0.06, 0.06, 0.2))])
    plane, inl = fit_plane_ransac(P, 0.02, 200, seed=3)
    np.testing.assert_allclose(plane[:3], [0, 0, 1], atol=0.01)
    assert abs(-plane[3] - 0.15) < 0.002
    assert inl[:20000].mean() > 0.999 and inl[20000:].mean() < 0.15
    again, _ = fit_plane_ransac(P, 0.02, 200, seed=3)
    np.testing.assert_array_equal(plane, again)


def test_ransac_tilt_limit_rejects_a_wall():
    g = np.random.default_rng(0)
    wall = np.column_stack([np.full(5000, 1.2), g.uniform(-0.5, 0.5, 5000), g.uniform(0, 1, 5000)])
    with pytest.raises(NoTableError, match="tilt"):
        fit_plane_ransac(wall, max_tilt_deg=30)
    plane, _ = fit_plane_ransac(wall)  # any plane: the wall
    assert abs(plane[0]) > 0.99


def test_prism_keeps_points_above_the_table_only():
    table = _table(noise=0.0)
    plane = np.array([0, 0, 1, -0.15])
    P = np.array([[0.7, 0.0, 0.20], [0.7, 0.0, 0.155], [1.2, 0.0, 0.20], [0.7, 0.0, 0.8], [0.7, 0.0, 0.10]])
    assert points_above_polygon(P, plane, table, 0.012, 0.45).tolist() == [True, False, False, False, False]


def test_clusters_by_size_and_gap():
    a = _box((0, 0, 0), (0.05, 0.05, 0.05), 500, 1)
    b = _box((0.2, 0, 0), (0.05, 0.05, 0.05), 300, 2)
    lone = np.array([[1.0, 1.0, 1.0]])
    labels = euclidean_clusters(np.vstack([b, a, lone]), tolerance=0.02, min_size=2)
    assert set(labels[300:800]) == {0} and set(labels[:300]) == {1} and labels[-1] == -1


def test_segment_synthetic_scene_two_objects():
    objs = [_box((0.6, -0.1, 0.20), (0.06, 0.08, 0.10), 4000, 1), _box((0.8, 0.15, 0.21), (0.05, 0.05, 0.12), 2000, 2)]
    P = np.vstack([_table(), *objs])
    seg = segment_tabletop(P, seed=0)
    assert len(seg.objects) == 2
    assert seg.objects[0].n_points > seg.objects[1].n_points
    np.testing.assert_allclose(seg.objects[0].centroid[:2], [0.6, -0.1], atol=0.01)
    assert seg.table_mask[:20000].mean() > 0.99
    assert abs(seg.objects[1].height - 0.12) < 0.01
    with pytest.raises(ValueError, match="CameraImage"):
        seg.pixel_labels  # noqa: B018


@pytest.mark.parametrize(
    "points, message",
    [
        (np.zeros((0, 3)), "empty"),
        (np.zeros((10, 2)), r"\(N, 3\)"),
        (np.array([[0.7, 0, np.nan]]), "finite"),
    ],
)
def test_bad_clouds_are_refused(points, message):
    with pytest.raises(ValueError, match=message):
        segment_tabletop(points)


def test_no_table_in_the_region_is_a_measurement_failure():
    with pytest.raises(NoTableError, match="region of interest") as err:
        segment_tabletop(np.full((100, 3), 5.0))
    assert err.value.code == "no_table_plane" and err.value.failure.domain == "tabletop"
    assert isinstance(err.value, MeasurementError) and isinstance(err.value, ValueError)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"voxel_size": 0}, "voxel_size must be a positive"),
        ({"min_height": 0.5}, "min_height"),
        ({"roi_lower": (0, 0, 1), "roi_upper": (1, 1, 0)}, "roi_upper must exceed"),
        ({"plane_iterations": 0}, "plane_iterations"),
        ({"min_cluster_size": 10, "max_cluster_size": 5}, "cluster sizes"),
    ],
)
def test_bad_parameters(kwargs, message):
    with pytest.raises(ValueError, match=message):
        TabletopParams(**kwargs)


def test_rendered_scene_scored_against_ground_truth():
    from recoglib.sim import ObjectSpec, Rig

    with Rig(background="lab") as rig:
        bodies = [
            rig.add_object(ObjectSpec("box", "box", (0.06, 0.08, 0.10), mass=0.3), (0.62, -0.12)).body,
            rig.add_object(ObjectSpec("can", "cylinder", (0.033, 0.12), mass=0.3), (0.70, 0.05)).body,
            rig.add_object(ObjectSpec("ball", "sphere", (0.035,), mass=0.1), (0.58, 0.12)).body,
        ]
        rig.settle(0.5)
        rig.look_at((0.64, 0.0, rig.table_top_z + 0.05), azimuth_deg=0, elevation_deg=50, distance=0.6)
        image = rig.capture(right=False).left
        top_z = rig.table_top_z
    seg = segment_tabletop(image, seed=0)
    assert len(seg.objects) == 3
    assert seg.pixel_labels.shape == image.shape
    rows = score_segmentation(seg, image, bodies)
    assert sorted(r["candidate"] for r in rows) == [0, 1, 2]
    for r in rows:
        assert r["precision"] > 0.99 and r["recall"] > 0.9 and r["iou"] > 0.9
    np.testing.assert_allclose(-seg.plane[3], top_z, atol=0.003)


def test_pixel_overlaps_are_the_per_object_counts_and_refuse_a_body_named_twice():
    """pixel_overlaps' one bincount gives, on a random labelling with background, table and link
    ids among the truth, the shared, true and found pixels a loop over the objects counts; the
    scores read from them are those of score_segmentation; a body id given twice is refused."""
    from types import SimpleNamespace

    g = np.random.default_rng(3)
    shape, K = (40, 60), 5
    valid = g.random(shape) > 0.2
    labels = g.integers(-1, K, valid.sum())
    truth = g.choice([-1, 1, 4, 9, 12, 3 + (2 << 24)], size=shape)  # -1 background, 1 the table
    seg = SimpleNamespace(objects=[None] * K, labels=labels, valid_mask=valid, image_shape=shape)
    image = SimpleNamespace(segmentation=truth, valid=valid)
    bodies = [12, 4, 9, 30]  # 30 is not in view
    o = pixel_overlaps(seg, image, bodies)
    t = truth[valid]
    for i, b in enumerate(bodies):
        assert o.true_pixels[i] == np.count_nonzero(t == b)
        for k in range(K):
            assert o.shared[i, k] == np.count_nonzero((t == b) & (labels == k))
    assert o.found_pixels.tolist() == [np.count_nonzero(labels == k) for k in range(K)]
    rows = o.scores()
    assert rows == score_segmentation(seg, image, bodies)
    assert rows[3]["candidate"] == -1 and rows[3]["true_pixels"] == 0
    for r, i in zip(rows[:3], range(3), strict=True):
        k = r["candidate"]
        assert r["iou"] == pytest.approx(o.shared[i, k] / (o.true_pixels[i] + o.found_pixels[k] - o.shared[i, k]))
    with pytest.raises(ValueError, match="body_ids must name each object once"):
        pixel_overlaps(seg, image, [4, 9, 4])
    with pytest.raises(ValueError, match="PyBullet body ids"):
        pixel_overlaps(seg, image, [4, -1])
    with pytest.raises(ValueError, match="needs a segmentation of a CameraImage"):
        pixel_overlaps(SimpleNamespace(**{**vars(seg), "valid_mask": None}), image, bodies)
    with pytest.raises(ValueError, match="is not the one segmented"):
        pixel_overlaps(seg, SimpleNamespace(segmentation=truth, valid=valid[:10]), bodies)
    with pytest.raises(ValueError, match="share"):
        o.objects_per_candidate(0.0)
    empty = pixel_overlaps(seg, image, [])
    assert empty.scores() == [] and empty.majority().tolist() == [-1] * K
    assert empty.objects_per_candidate(0.1).tolist() == [0] * K


def test_colour_refinement_recuts_a_fattened_holed_mask_to_the_object():
    """A bright disc on a dark, noisy ground; its depth mask is fattened by 8 px and holed (as a
    stereo matcher leaves a textureless face): the colour cut gives the disc back."""
    from recoglib.tabletop import ColourRefinement, refine_pixel_labels

    g = np.random.default_rng(0)
    yy, xx = np.mgrid[:120, :160]
    disc = (yy - 60) ** 2 + (xx - 80) ** 2 <= 30**2
    rgb = (g.normal(40, 10, (120, 160, 3)).clip(0, 255)).astype(np.uint8)
    rgb[disc] = (220, 200, 60)
    fat = (yy - 60) ** 2 + (xx - 80) ** 2 <= 38**2
    hole = (yy - 55) ** 2 + (xx - 85) ** 2 <= 10**2
    labels = np.where(fat & ~hole, 0, -1)
    out = refine_pixel_labels(rgb, labels, [0])
    iou = lambda a, b: (a & b).sum() / (a | b).sum()  # noqa: E731
    assert iou(labels == 0, disc) < 0.65 and iou(out == 0, disc) > 0.95
    assert (out[hole] == 0).all()  # the hole, no depth there, is the object's again
    # a mask too small to seed both models is kept as it is
    tiny = np.full((120, 160), -1)
    tiny[60, 80] = 0
    assert (refine_pixel_labels(rgb, tiny, [0]) == tiny).all()
    with pytest.raises(ValueError, match="rgb must be"):
        refine_pixel_labels(rgb[:10], labels, [0])
    with pytest.raises(ValueError, match="refinement must be"):
        refine_pixel_labels(rgb, labels, [0], refinement=(6, 4))
    with pytest.raises(ValueError, match="band_px"):
        ColourRefinement(band_px=0)
