"""Keypoints, normals and spin images (Kasaei et al. 2015, section 4.3, eqs. 1-2; PCL conventions)."""

from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from recoglib.openended import (
    SpinImageParams,
    describe_view,
    estimate_normals,
    spin_image_support,
    spin_images,
    spin_support_figure,
    voxel_keypoints,
)

BUNNY = Path(__file__).parent / "data" / "bun0.pcd"


@pytest.fixture(scope="module")
def bunny():
    return np.asarray(o3d.io.read_point_cloud(str(BUNNY)).points, dtype=float)


def _rotation(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def test_spin_image_bins_match_hand_computation():
    # IW = 2 and SL = 0.2 sqrt(2): PCL's bin size SL / (IW sqrt 2) is 0.1 m; 3 x 5 bins.
    pts = np.array([[0, 0, 0], [0.05, 0, 0.05], [0, 0.15, -0.12], [0.25, 0, 0]], dtype=float)
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    img = spin_images(pts, normals, [0], image_width=2, support_length=0.2 * np.sqrt(2))[0].reshape(3, 5)
    expected = np.zeros((3, 5))
    # point 1: alpha = beta = 0.05 -> alpha bin 0 (a = 0.5), beta bin 0 + IW = 2 (b = 0.5)
    expected[0, 2] += 0.25
    expected[1, 2] += 0.25
    expected[0, 3] += 0.25
    expected[1, 3] += 0.25
    # point 2: alpha = 0.15 -> bin 1, a = 0.5; beta = -0.12 -> floor(-1.2) = -2 -> column 0, b = 0.8
    expected[1, 0] += 0.5 * 0.2
    expected[2, 0] += 0.5 * 0.2
    expected[1, 1] += 0.5 * 0.8
    expected[2, 1] += 0.5 * 0.8
    # point 3: alpha = 0.25 >= IW * bin = 0.2: outside the cylinder; the keypoint adds nothing
    expected /= expected.sum()
    np.testing.assert_allclose(img, expected, atol=1e-12)
    assert img.sum() == pytest.approx(1.0)


def test_support_angle_skips_tilted_normals_but_keeps_counter_directed_ones():
    pts = np.array([[0, 0, 0], [0.05, 0, 0.05], [0, 0.05, 0.05], [0.0, -0.05, 0.05]], dtype=float)
    normals = np.array([[0, 0, 1], [1, 0, 0], [0, 0, -1], [0, 0, 1]], dtype=float)
    wide = spin_images(pts, normals, [0], 2, 0.2 * np.sqrt(2), support_angle=np.pi / 2)[0]
    narrow = spin_images(pts, normals, [0], 2, 0.2 * np.sqrt(2), support_angle=np.pi / 4)[0]
    # A = pi/2: no test (PCL applies it only when cos A > 0): all three neighbours counted, each
    # at alpha = beta = 0.05. A = pi/4: the neighbour with the normal at 90 deg is skipped; the
    # others fall in the same four bins, so after normalisation the images agree.
    assert np.count_nonzero(wide) == np.count_nonzero(narrow) == 4
    np.testing.assert_allclose(wide, narrow)
    pts2 = pts.copy()
    pts2[1] = [
        0.15,
        0,
        0.05,
    ]  # move the tilted neighbour to other bins: now it shows in A = pi/2 only
    wide = spin_images(pts2, normals, [0], 2, 0.2 * np.sqrt(2), support_angle=np.pi / 2)[0]
    narrow = spin_images(pts2, normals, [0], 2, 0.2 * np.sqrt(2), support_angle=np.pi / 4)[0]
    assert np.count_nonzero(wide) == 6 and np.count_nonzero(narrow) == 4


def test_shape_layout_and_normalisation_on_the_bunny(bunny):
    d = describe_view(bunny, SpinImageParams(voxel_size=0.02, image_width=8, support_length=0.05))
    assert d.images.shape == (len(d.keypoints), 9 * 17)
    np.testing.assert_allclose(d.images.sum(axis=1), 1.0)
    assert (d.images >= 0).all()


def test_voxel_keypoints_take_the_point_nearest_each_voxel_centre():
    pts = np.array([[0.01, 0.01, 0.01], [0.05, 0.05, 0.05], [0.09, 0.09, 0.09], [0.15, 0.05, 0.05]])
    # voxel 0.1: points 0-2 share voxel (0,0,0) whose centre is (0.05,)*3 -> point 1; point 3 alone
    assert voxel_keypoints(pts, 0.1).tolist() == [1, 3]


def _keypoints_by_unique(pts, voxel_size):
    """The keypoints as numbered voxels (np.unique of the voxel indices): the reference."""
    cell = np.floor(pts / voxel_size).astype(np.int64)
    d2 = ((pts - (cell + 0.5) * voxel_size) ** 2).sum(axis=1)
    _, voxel = np.unique(cell, axis=0, return_inverse=True)
    order = np.lexsort((np.arange(len(pts)), d2, voxel.ravel()))
    first = np.r_[True, voxel.ravel()[order[1:]] != voxel.ravel()[order[:-1]]]
    return order[first]


@pytest.mark.parametrize("voxel_size", [0.003, 0.01, 0.02, 0.06])
def test_voxel_keypoints_are_those_of_numbered_voxels_in_lexicographic_order(bunny, voxel_size):
    g = np.random.default_rng(1)
    for cloud in (bunny, bunny - 0.05, np.round(g.uniform(-0.2, 0.2, (3000, 3)), 2)):  # negative, on voxel faces
        np.testing.assert_array_equal(voxel_keypoints(cloud, voxel_size), _keypoints_by_unique(cloud, voxel_size))


def test_a_views_normals_are_fitted_once_per_view(bunny, monkeypatch):
    from recoglib.openended import spin_image

    monkeypatch.setattr(spin_image, "_NORMALS", type(spin_image._NORMALS)())  # nothing kept yet
    fits = []
    real_fit = spin_image.estimate_normals
    monkeypatch.setattr(spin_image, "estimate_normals", lambda *a: fits.append(1) or real_fit(*a))
    vp = (0.0, 0.0, 1.0)
    d1 = describe_view(bunny, SpinImageParams(voxel_size=0.02), vp)
    d2 = describe_view(bunny.copy(), SpinImageParams(voxel_size=0.04, image_width=4), vp)
    assert len(fits) == 1  # the same view at another setting: its normals are reused
    np.testing.assert_array_equal(d1.normals, real_fit(bunny, 10, vp)[voxel_keypoints(bunny, 0.02)])
    np.testing.assert_array_equal(d2.normals, real_fit(bunny, 10, vp)[voxel_keypoints(bunny, 0.04)])
    describe_view(bunny, SpinImageParams(voxel_size=0.02), (0.0, 0.0, -1.0))
    describe_view(bunny[1:], SpinImageParams(voxel_size=0.02), vp)
    assert len(fits) == 3  # another viewpoint, another cloud: fitted anew


def test_normals_face_the_viewpoint():
    g = np.random.default_rng(0)
    plane = np.c_[g.uniform(-0.1, 0.1, (200, 2)), np.zeros(200)]
    n = estimate_normals(plane, viewpoint=(0, 0, 1))
    np.testing.assert_allclose(n, np.tile([0, 0, 1.0], (200, 1)), atol=1e-9)
    assert (estimate_normals(plane, viewpoint=(0, 0, -1))[:, 2] < -0.999).all()


def test_spin_images_are_invariant_to_rotation_and_translation(bunny):
    # The same keypoints (by index) and the viewpoint moved with the cloud: images agree to 1e-9.
    # (The voxel grid itself is axis-aligned, so the keypoints chosen would differ.)
    R, t = _rotation(1), np.array([0.4, -1.0, 2.0])
    moved = bunny @ R.T + t
    kp = voxel_keypoints(bunny, 0.02)
    a = spin_images(bunny, estimate_normals(bunny), kp, 8, 0.05)
    b = spin_images(moved, estimate_normals(moved, viewpoint=t), kp, 8, 0.05)
    np.testing.assert_allclose(a, b, atol=1e-9)


@pytest.mark.parametrize(
    "cloud, message",
    [
        (np.zeros((0, 3)), "empty"),
        (np.array([[0, 0, 0], [np.nan, 0, 0], [1, 1, 1]]), "NaN"),
        (np.zeros((5, 2)), "N x 3"),
    ],
)
def test_bad_clouds_give_clear_errors(cloud, message):
    with pytest.raises(ValueError, match=message):
        describe_view(cloud)


def test_too_few_points_for_a_spin_image():
    pts = np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [0.5, 0.5, 0.01]])
    with pytest.raises(ValueError, match="too few points for a spin image"):
        describe_view(pts, SpinImageParams(voxel_size=0.1, support_length=0.05, min_neighbours=3))
    # PCL's default accepts the isolated keypoints: their images are all zeros
    lone = describe_view(pts, SpinImageParams(voxel_size=0.1, support_length=0.05))
    assert (lone.images == 0).all()
    with pytest.raises(ValueError, match="at least 3"):
        describe_view(pts[:2])


@pytest.mark.parametrize(
    "field, value",
    [
        ("voxel_size", 0.0),
        ("image_width", 0),
        ("support_length", -1.0),
        ("support_angle", 4.0),
    ],
)
def test_bad_parameters(field, value):
    with pytest.raises(ValueError, match=field):
        SpinImageParams(**{field: value})


def test_spin_image_support_holds_the_points_the_image_bins():
    # the hand-computed case above: points 1 and 2 enter the image, point 3 lies outside its cylinder
    pts = np.array([[0, 0, 0], [0.05, 0, 0.05], [0, 0.15, -0.12], [0.25, 0, 0]], dtype=float)
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    params = SpinImageParams(image_width=2, support_length=0.2 * np.sqrt(2))
    sup = spin_image_support(pts, normals, 0, params)
    assert sup.keypoint == 0 and sorted(sup.indices.tolist()) == [1, 2]
    order = np.argsort(sup.indices)
    np.testing.assert_allclose(sup.alpha[order], [0.05, 0.15], atol=1e-12)
    np.testing.assert_allclose(sup.beta[order], [0.05, -0.12], atol=1e-12)


def test_spin_image_support_of_a_real_view_is_what_its_image_counts(bunny):
    params = SpinImageParams(image_width=8, support_length=0.02)
    normals = estimate_normals(bunny, params.normal_neighbours)
    sup = spin_image_support(bunny, normals, 100, params)
    img = spin_images(bunny, normals, [100], params.image_width, params.support_length)[0]
    assert len(sup.indices) > 10 and img.sum() == pytest.approx(1.0)
    assert np.all(np.linalg.norm(bunny[sup.indices] - bunny[100], axis=1) <= params.support_length)
    fig = spin_support_figure(bunny, normals, 100, params)
    assert [t.name for t in fig.data] == ["rest of the view", "spin-image support", "keypoint", "normal (+- SL)"]
    assert len(fig.data[1].x) == len(sup.indices)


def test_spin_image_support_rejects_a_bad_keypoint():
    pts = np.zeros((3, 3)) + np.arange(3)[:, None]
    normals = np.tile([0.0, 0.0, 1.0], (3, 1))
    with pytest.raises(ValueError, match="keypoint must be an index"):
        spin_image_support(pts, normals, 3)
    with pytest.raises(ValueError, match="unit vectors"):
        spin_image_support(pts, 2 * normals, 0)
