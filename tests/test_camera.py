"""Tests of the eye-in-hand stereo camera (recoglib.sim.camera) against known geometry."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from recoglib.sim.camera import (
    VIDERE_BASELINE_M,
    VIDERE_STH_MDCS,
    CameraImage,
    CameraIntrinsics,
    DepthSensor,
    ImageSensor,
    Lighting,
    SensorNoise,
    StereoCamera,
    linearise_depth,
    look_at_pose,
    opengl_projection,
    render,
)

# A non-square image with an off-centre principal point and unequal focal lengths: any slip in
# the OpenGL conversion (flipped axis, half-pixel shift, swapped fx/fy) shows up on it.
ODD_CAMERA = CameraIntrinsics(500, 300, 520.0, 560.0, 210.3, 171.8)
CAMERAS = pytest.mark.parametrize("K", [VIDERE_STH_MDCS, ODD_CAMERA], ids=["videre", "off-centre"])


@pytest.fixture
def client():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(physicsClientId=cid)


def add_box(cid, half_extents, position, orientation=(0.0, 0.0, 0.0, 1.0), colour=(0.8, 0.8, 0.8, 1.0)):
    vs = p.createVisualShape(p.GEOM_BOX, halfExtents=list(half_extents), rgbaColor=list(colour), physicsClientId=cid)
    return p.createMultiBody(
        0, -1, vs, basePosition=list(position), baseOrientation=list(orientation), physicsClientId=cid
    )


def rotation(quaternion):
    return np.array(p.getMatrixFromQuaternion(quaternion)).reshape(3, 3)


def box_sdf(points_box, h):
    """Signed distance of points (in the box frame) to the surface of a box of half extents h."""
    q = np.abs(points_box) - h
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


def camera_facing(target, distance, direction):
    d = np.asarray(direction, dtype=float)
    d /= np.linalg.norm(d)
    return look_at_pose(np.asarray(target) + distance * d, target)


# ---------------------------------------------------------------------------------------------
# Geometry of the rendered clouds
# ---------------------------------------------------------------------------------------------


@CAMERAS
def test_plane_cloud_lies_on_the_true_plane(client, K):
    # a 1 m x 1 m plate tilted 25 deg about x, its face 0.5 m in front of the camera
    q = p.getQuaternionFromEuler([np.radians(25.0), 0.0, 0.0])
    R = rotation(q)
    centre = np.array([0.6, 0.0, 0.2])
    thickness = 0.002
    body = add_box(client, (0.5, 0.5, thickness / 2), centre, q)
    normal = R[:, 2]
    face_point = centre + normal * thickness / 2
    T = look_at_pose(face_point + 0.5 * normal + np.array([0.0, 0.03, 0.0]), face_point)
    image = render(client, K, T)
    mask = image.mask_of(body)
    assert mask.mean() > 0.95  # the plate fills the view
    pts = image.points_world(mask)
    assert len(pts) == mask.sum()
    err = (pts - face_point) @ normal
    assert np.abs(err).max() < 2e-3
    # the depth along the optical axis at the principal point is about 0.5 m
    u0, v0 = int(round(K.cx)), int(round(K.cy))
    assert abs(float(image.depth[v0, u0]) - 0.5) < 0.02


@CAMERAS
def test_box_cloud_lies_on_the_box_faces_with_its_extents(client, K):
    h = np.array([0.05, 0.04, 0.03])  # 0.1 x 0.08 x 0.06 m
    q = p.getQuaternionFromEuler([0.2, -0.1, 0.5])
    centre = np.array([0.5, 0.05, 0.1])
    body = add_box(client, h, centre, q)
    R = rotation(q)
    # oblique view: three faces visible
    T = camera_facing(centre, 0.5, [-1.0, -0.6, 0.9])
    image = render(client, K, T)
    pts = image.points_world(image.mask_of(body))
    assert len(pts) > 5000
    in_box = (pts - centre) @ R
    assert np.abs(box_sdf(in_box, h)).max() < 2e-3
    extents = in_box.max(axis=0) - in_box.min(axis=0)
    np.testing.assert_allclose(extents, 2 * h, atol=2e-3)
    # the camera-frame cloud is the world cloud seen from the camera
    pc = image.points_camera(image.mask_of(body))
    np.testing.assert_allclose(pc @ T[:3, :3].T + T[:3, 3], pts, atol=1e-12)
    np.testing.assert_allclose(pc[:, 2], image.depth[image.mask_of(body)], atol=1e-6)


def signed_distance_to_convex_polygon(points, polygon):
    """Distance (px) of points inside a convex polygon to its boundary; negative outside."""
    centroid = polygon.mean(axis=0)
    a, b = polygon, np.roll(polygon, -1, axis=0)
    edge = b - a
    normal = np.c_[-edge[:, 1], edge[:, 0]] / np.linalg.norm(edge, axis=1, keepdims=True)
    normal *= np.sign(((centroid - a) * normal).sum(axis=1))[:, None]  # inward
    return ((points[:, None, :] - a[None]) * normal[None]).sum(axis=2).min(axis=1)


@CAMERAS
def test_projected_corners_bound_the_segmentation_mask(client, K):
    import cv2

    h = np.array([0.05, 0.04, 0.03])
    q = p.getQuaternionFromEuler([0.2, -0.1, 0.5])
    centre = np.array([0.5, 0.05, 0.1])
    body = add_box(client, h, centre, q)
    T = camera_facing(centre, 0.5, [-1.0, -0.6, 0.9])
    image = render(client, K, T)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    corners = centre + (signs * h) @ rotation(q).T
    uv, z = image.project(corners)
    assert np.all(z > 0.4) and np.all(z < 0.6)
    mask = image.mask_of(body)
    # the silhouette of a box is the convex hull of its projected corners: every pixel whose
    # centre lies inside it (beyond a tie margin) is the box, and no other pixel is
    hull = cv2.convexHull(uv.astype(np.float32))[:, 0, :].astype(np.float64)
    vv, uu = np.mgrid[0 : K.height, 0 : K.width]
    dist = signed_distance_to_convex_polygon(np.c_[uu.ravel(), vv.ravel()], hull).reshape(K.shape)
    assert np.all(mask[dist > 0.01])
    assert not np.any(mask[dist < -0.01])
    # and the mask's extents are those of the projected corners, within a pixel
    rows, cols = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    bbox_mask = np.array([cols.min(), rows.min(), cols.max(), rows.max()])
    inside = dist > 0.0
    r_in, c_in = np.nonzero(inside.any(axis=1))[0], np.nonzero(inside.any(axis=0))[0]
    np.testing.assert_array_equal(bbox_mask, [c_in.min(), r_in.min(), c_in.max(), r_in.max()])
    bbox_corners = np.r_[uv.min(axis=0), uv.max(axis=0)]
    assert np.all(bbox_mask[:2] >= bbox_corners[:2]) and np.all(bbox_mask[2:] <= bbox_corners[2:])
    # (a sharp vertex can poke into the next row or column without covering its pixel centre)
    assert np.abs(bbox_mask - bbox_corners).max() <= 1.5


@CAMERAS
def test_back_projection_and_projection_round_trip(client, K):
    body = add_box(client, (0.05, 0.04, 0.03), (0.5, 0.0, 0.05), p.getQuaternionFromEuler([0.0, 0.3, 0.7]))
    T = camera_facing((0.5, 0.0, 0.05), 0.45, [-1.0, 0.4, 1.0])
    image = render(client, K, T)
    mask = image.mask_of(body)
    uv, z = image.project(image.points_world(mask))
    np.testing.assert_allclose(uv, image.pixels(mask), atol=1e-6)
    np.testing.assert_allclose(z, image.depth[mask], rtol=1e-6)
    # the rays through the pixels point at the back-projected points
    rays = image.pixel_to_ray(image.pixels(mask), frame="world")
    to_points = image.points_world(mask) - T[:3, 3]
    np.testing.assert_allclose(rays, to_points / np.linalg.norm(to_points, axis=1, keepdims=True), atol=1e-9)
    assert np.allclose(np.linalg.norm(rays, axis=1), 1.0)
    # the 3x4 projection matrix agrees with project()
    X = np.c_[image.points_world(mask), np.ones(mask.sum())]
    x = X @ image.projection_matrix().T
    np.testing.assert_allclose(x[:, :2] / x[:, 2:], uv, atol=1e-6)


def test_pixels_are_sampled_at_their_centres(client):
    """A plate edge at a sub-pixel position u covers exactly the columns >= u (pixel centres at integers)."""
    K = ODD_CAMERA
    T = np.eye(4)  # camera frame = world frame: x right, y down, z forward
    z = 1.0
    for edge in (40.25, 40.5, 40.75, 41.25):
        x0, y0 = (edge - K.cx) * z / K.fx, (edge - K.cy) * z / K.fy
        body = add_box(client, (2.0, 2.0, 0.0005), (x0 + 2.0, y0 + 2.0, z + 0.0005))
        mask = render(client, K, T).mask_of(body)
        assert np.nonzero(mask.any(axis=0))[0].min() == int(np.ceil(edge)), edge
        assert np.nonzero(mask.any(axis=1))[0].min() == int(np.ceil(edge)), edge
        p.removeBody(body, physicsClientId=client)


def test_image_axes_follow_opencv(client):
    """A body at +x of the camera frame appears on the right, one at +y in the lower half."""
    T = np.eye(4)
    right_box = add_box(client, (0.02, 0.02, 0.02), (0.15, 0.0, 0.6))
    low_box = add_box(client, (0.02, 0.02, 0.02), (0.0, 0.15, 0.6))
    image = render(client, VIDERE_STH_MDCS, T)
    _, cols = np.nonzero(image.mask_of(right_box))
    rows, _ = np.nonzero(image.mask_of(low_box))
    assert cols.min() > VIDERE_STH_MDCS.cx + 100
    assert rows.min() > VIDERE_STH_MDCS.cy + 100


@pytest.mark.parametrize("distance", [0.3, 0.5, 1.0])
def test_depth_buffer_is_linearised_to_metric_z(client, distance):
    K = ODD_CAMERA
    T = look_at_pose((0.0, 0.0, 1.5), (0.0, 0.0, 0.0), up=(1.0, 0.0, 0.0))  # looking straight down
    face_z = 1.5 - distance
    body = add_box(client, (0.1, 0.1, 0.005), (0.0, 0.0, face_z - 0.005))
    image = render(client, K, T, near=0.05, far=3.0)
    mask = image.mask_of(body)
    assert 100 < mask.sum() < mask.size  # plate and background both in view
    np.testing.assert_allclose(image.depth[mask], distance, atol=1e-4)
    assert np.all(np.isnan(image.depth[~mask]))
    assert np.all(image.segmentation[~mask] == -1) and np.all(image.link_index[~mask] == -1)


def test_linearise_depth_inverts_the_opengl_depth_mapping():
    n, f = 0.05, 3.0
    z = np.array([0.06, 0.3, 0.5, 1.0, 2.5])
    P = opengl_projection(VIDERE_STH_MDCS, n, f)
    clip = P @ np.vstack([np.zeros((2, z.size)), -z, np.ones(z.size)])
    buffer = 0.5 * clip[2] / clip[3] + 0.5
    np.testing.assert_allclose(linearise_depth(buffer, n, f), z, rtol=1e-5)
    assert np.isnan(linearise_depth(np.array([1.0]), n, f)[0])


def test_segmentation_gives_body_and_link(client):
    vis = [p.createVisualShape(p.GEOM_BOX, halfExtents=[0.03, 0.03, 0.03], physicsClientId=client) for _ in range(3)]
    arm = p.createMultiBody(
        baseMass=0,
        baseVisualShapeIndex=vis[0],
        basePosition=[0.5, 0.0, 0.0],
        linkMasses=[0.1, 0.1],
        linkCollisionShapeIndices=[-1, -1],
        linkVisualShapeIndices=[vis[1], vis[2]],
        linkPositions=[[0.0, 0.1, 0.0], [0.0, 0.1, 0.0]],
        linkOrientations=[[0, 0, 0, 1]] * 2,
        linkInertialFramePositions=[[0, 0, 0]] * 2,
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
        linkParentIndices=[0, 1],
        linkJointTypes=[p.JOINT_FIXED] * 2,
        linkJointAxis=[[0, 0, 1]] * 2,
        physicsClientId=client,
    )
    other = add_box(client, (0.03, 0.03, 0.03), (0.5, -0.12, 0.0))
    image = render(client, VIDERE_STH_MDCS, look_at_pose((0.5, 0.05, 0.8), (0.5, 0.05, 0.0), up=(1, 0, 0)))
    assert set(image.body_ids().tolist()) == {arm, other}
    assert set(np.unique(image.link_index[image.mask_of(arm)]).tolist()) == {-1, 0, 1}
    assert np.all(image.link_index[image.mask_of(other)] == -1)
    # link 1 sits 0.1 m beyond link 0, i.e. at y = 0.2: its points say so
    link1 = image.points_world(image.mask_of(arm, link_index=1))
    assert abs(np.median(link1[:, 1]) - 0.2) < 0.01
    assert image.mask_of(arm, link_index=0).sum() > 100


def test_segmentation_decoding_of_packed_values():
    from recoglib.sim.camera import _decode_segmentation

    body = np.array([[3, 3, 7, 0, 12345]], dtype=np.int64)
    link = np.array([[-1, 0, 5, 130, 254]], dtype=np.int64)
    packed = ((body + ((link + 1) << 24)) & 0xFFFFFFFF).astype(np.uint32).view(np.int32)
    packed = np.c_[packed, [[-1]]]
    b, links = _decode_segmentation(packed)
    np.testing.assert_array_equal(b, np.c_[body, [[-1]]])
    np.testing.assert_array_equal(links, np.c_[link, [[-1]]])
    assert b.dtype == np.int32 and links.dtype == np.int32


# ---------------------------------------------------------------------------------------------
# Stereo
# ---------------------------------------------------------------------------------------------


def test_stereo_triangulation_matches_the_truth(client):
    centres = np.array([[0.5, 0.0, 0.1], [0.45, 0.08, 0.05], [0.55, -0.07, 0.14]])
    spheres = [
        p.createMultiBody(
            0,
            -1,
            p.createVisualShape(p.GEOM_SPHERE, radius=0.012, physicsClientId=client),
            basePosition=c.tolist(),
            physicsClientId=client,
        )
        for c in centres
    ]
    cam = StereoCamera()
    T = look_at_pose((0.0, 0.0, 0.35), (0.5, 0.0, 0.1))
    T[:3, 3] = centres[0] - 0.5 * T[:3, 2] - 0.045 * T[:3, 0]  # the pair straddles the first sphere at 0.5 m
    pair = cam.capture(client, T)
    uv_left = np.array([pair.left.pixels(pair.left.mask_of(s)).mean(axis=0) for s in spheres])
    uv_right = np.array([pair.right.pixels(pair.right.mask_of(s)).mean(axis=0) for s in spheres])
    X = pair.triangulate(uv_left, uv_right)
    assert np.linalg.norm(X - centres, axis=1).max() < 2e-3
    # rectified pair: same rows, disparity fx b / z
    z = pair.left.project(centres)[1]
    np.testing.assert_allclose(uv_left[:, 1], uv_right[:, 1], atol=0.25)
    np.testing.assert_allclose(uv_left[:, 0] - uv_right[:, 0], cam.intrinsics.fx * cam.baseline / z, atol=0.3)
    # cv2 directly, with the exposed world-frame projection matrices
    import cv2

    Xh = cv2.triangulatePoints(pair.P_left, pair.P_right, uv_left.T, uv_right.T)
    np.testing.assert_allclose((Xh[:3] / Xh[3]).T, X, atol=1e-9)


def test_right_camera_is_offset_by_the_baseline(client):
    add_box(client, (0.05, 0.05, 0.05), (0.5, 0.0, 0.05))
    cam = StereoCamera(intrinsics=ODD_CAMERA, baseline=0.12)
    T = camera_facing((0.5, 0.0, 0.05), 0.5, [-1.0, 0.3, 0.8])
    pair = cam.capture(client, T)
    TL, TR = pair.left.T_world_cam, pair.right.T_world_cam
    np.testing.assert_allclose(TR[:3, 3] - TL[:3, 3], 0.12 * TL[:3, 0], atol=1e-12)
    np.testing.assert_allclose(TR[:3, :3], TL[:3, :3], atol=1e-12)
    np.testing.assert_allclose(pair.T_left_right[:3, 3], [0.12, 0.0, 0.0])
    np.testing.assert_allclose(np.linalg.inv(TL) @ TR, pair.T_left_right, atol=1e-12)
    assert pair.right.intrinsics == ODD_CAMERA and pair.baseline == 0.12
    # the right image is a different view: the same object moves left by the disparity
    assert not np.array_equal(pair.left.segmentation, pair.right.segmentation)
    np.testing.assert_array_equal(pair.points_world(), pair.left.points_world())
    assert cam.capture(client, T, right=False).right is None


# ---------------------------------------------------------------------------------------------
# Noise, lighting, background
# ---------------------------------------------------------------------------------------------


def test_seeded_noise_is_reproducible_and_zero_noise_is_exact(client):
    add_box(client, (0.3, 0.3, 0.01), (0.5, 0.0, 0.0), colour=(0.5, 0.5, 0.5, 1.0))
    T = look_at_pose((0.5, 0.0, 0.6), (0.5, 0.0, 0.0), up=(1, 0, 0))
    noise = SensorNoise(depth_std_m=0.004, pixel_std=3.0)
    a = StereoCamera(noise=noise).capture(client, T, seed=7)
    b = StereoCamera(noise=noise).capture(client, T, seed=7)
    c = StereoCamera(noise=noise).capture(client, T, seed=8)
    clean = StereoCamera().capture(client, T)
    zero = StereoCamera(noise=SensorNoise()).capture(client, T, seed=7)
    for side in ("left", "right"):
        A, B, C = getattr(a, side), getattr(b, side), getattr(c, side)
        np.testing.assert_array_equal(A.depth, B.depth)
        np.testing.assert_array_equal(A.rgb, B.rgb)
        assert not np.array_equal(np.nan_to_num(A.depth), np.nan_to_num(C.depth))
        assert not np.array_equal(A.rgb, C.rgb)
        np.testing.assert_array_equal(getattr(zero, side).depth, getattr(clean, side).depth)
        np.testing.assert_array_equal(getattr(zero, side).rgb, getattr(clean, side).rgb)
        np.testing.assert_array_equal(A.segmentation, getattr(clean, side).segmentation)
    # left and right draw different noise
    assert not np.allclose(a.left.depth - clean.left.depth, a.right.depth - clean.right.depth, equal_nan=True)


@pytest.mark.parametrize("distance", [0.5, 1.0])
def test_depth_noise_grows_with_z_squared(client, distance):
    add_box(client, (1.0, 1.0, 0.01), (0.0, 0.0, -0.01), colour=(0.5, 0.5, 0.5, 1.0))
    T = look_at_pose((0.0, 0.0, distance), (0.0, 0.0, 0.0), up=(1, 0, 0))
    clean = render(client, VIDERE_STH_MDCS, T)
    noisy = render(client, VIDERE_STH_MDCS, T, noise=SensorNoise(depth_std_m=0.004, pixel_std=4.0), seed=3)
    residual = (noisy.depth - clean.depth)[np.isfinite(clean.depth)]
    assert residual.size > 0.9 * clean.depth.size
    assert abs(residual.std() / (0.004 * distance**2) - 1.0) < 0.05
    assert abs(residual.mean()) < 0.1 * 0.004 * distance**2
    grey = noisy.rgb.astype(float) - clean.rgb.astype(float)
    assert abs(grey.std() / 4.0 - 1.0) < 0.05


def test_depth_quantisation_and_disparity_model(client):
    add_box(client, (1.0, 1.0, 0.01), (0.0, 0.0, -0.01))
    T = look_at_pose((0.2, 0.1, 0.7), (0.0, 0.0, 0.0))
    image = render(client, VIDERE_STH_MDCS, T, noise=SensorNoise(depth_quantisation_m=0.002))
    d = image.depth[np.isfinite(image.depth)]
    np.testing.assert_allclose(d / 0.002, np.round(d / 0.002), atol=1e-3)
    assert np.unique(d).size > 10
    noise = SensorNoise.from_disparity_std(0.2, VIDERE_STH_MDCS, VIDERE_BASELINE_M)
    assert noise.depth_std_m == pytest.approx(0.2 / (VIDERE_STH_MDCS.fx * 0.09))


def test_lighting_model(client):
    plate = add_box(client, (0.2, 0.2, 0.001), (0.0, 0.0, 0.0), colour=(1.0, 1.0, 1.0, 1.0))
    T = look_at_pose((0.0, 0.0, 0.5), (0.0, 0.0, 0.0), up=(1, 0, 0))

    def level(lighting):
        image = render(client, VIDERE_STH_MDCS, T, lighting=lighting)
        return image.rgb[image.mask_of(plate)].astype(float).mean()

    # shading = ambient + diffuse max(0, n . l) on a white plate facing +z
    assert level(Lighting(direction=(0, 0, 1), ambient=0.3, diffuse=0.5, specular=0.0)) == pytest.approx(204, abs=2)
    assert level(Lighting(direction=(1, 0, 0), ambient=0.3, diffuse=0.5, specular=0.0)) == pytest.approx(76.5, abs=2)
    head = Lighting(ambient=0.3, diffuse=0.5, specular=0.0, headlight_elevation_deg=0.0)
    assert level(head) == pytest.approx(204, abs=2)


def test_background_colour(client):
    body = add_box(client, (0.05, 0.05, 0.05), (0.0, 0.0, 0.0), colour=(0.9, 0.9, 0.9, 1.0))
    T = look_at_pose((0.3, 0.2, 0.4), (0.0, 0.0, 0.0))
    white = render(client, VIDERE_STH_MDCS, T)
    black = render(client, VIDERE_STH_MDCS, T, background_rgb=(0, 0, 0))
    m = black.mask_of(body)
    assert np.all(black.rgb[~m] == 0) and np.all(white.rgb[~m] == 255)
    np.testing.assert_array_equal(black.rgb[m], white.rgb[m])


def test_open3d_cloud_carries_points_and_colours(client):
    body = add_box(client, (0.05, 0.04, 0.03), (0.5, 0.0, 0.0), colour=(1.0, 0.0, 0.0, 1.0))
    T = camera_facing((0.5, 0.0, 0.0), 0.5, [-1.0, 0.2, 1.0])
    image = render(client, VIDERE_STH_MDCS, T, lighting=Lighting(direction=(-1, 0.2, 1)))
    mask = image.mask_of(body)
    pcd = image.to_open3d(mask)
    np.testing.assert_allclose(np.asarray(pcd.points), image.points_world(mask))
    colours = np.asarray(pcd.colors)
    np.testing.assert_allclose(colours, image.rgb[mask] / 255.0)
    assert colours[:, 0].min() > 0.5 and colours[:, 1:].max() < 0.05
    cam_cloud = image.to_open3d(mask, frame="camera")
    np.testing.assert_allclose(np.asarray(cam_cloud.points), image.points_camera(mask))


def test_render_is_deterministic(client):
    add_box(client, (0.05, 0.04, 0.03), (0.5, 0.0, 0.0))
    T = camera_facing((0.5, 0.0, 0.0), 0.5, [-1.0, 0.2, 1.0])
    a, b = render(client, ODD_CAMERA, T), render(client, ODD_CAMERA, T)
    for name in ("rgb", "depth", "segmentation", "link_index"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


# ---------------------------------------------------------------------------------------------
# Intrinsics, poses, bad input
# ---------------------------------------------------------------------------------------------


def test_intrinsics():
    K = CameraIntrinsics.from_fov(320, 240, 45.0)
    assert K.fov_y_deg == pytest.approx(45.0)
    assert (K.cx, K.cy) == (159.5, 119.5)
    np.testing.assert_allclose(K.K, [[K.fx, 0, 159.5], [0, K.fy, 119.5], [0, 0, 1]])
    assert VIDERE_STH_MDCS.shape == (480, 640)
    assert VIDERE_STH_MDCS.fov_x_deg == pytest.approx(50.0)
    half = VIDERE_STH_MDCS.scaled(0.5)
    assert (half.width, half.height, half.cx, half.cy) == (320, 240, 159.5, 119.5)
    assert half.fov_x_deg == pytest.approx(50.0)


def test_look_at_pose_frame():
    eye, target = np.array([0.1, -0.2, 0.6]), np.array([0.5, 0.1, 0.0])
    T = look_at_pose(eye, target)
    R = T[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 2], (target - eye) / np.linalg.norm(target - eye))
    np.testing.assert_allclose(T[:3, 3], eye)
    assert R[:, 1] @ np.array([0, 0, 1]) < 0  # image y (down) points away from world up
    assert abs(R[:, 0][2]) < 1e-12  # no roll: image x is horizontal


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: CameraIntrinsics(0, 480, 500, 500, 320, 240), "width"),
        (lambda: CameraIntrinsics(640, -1, 500, 500, 320, 240), "height"),
        (lambda: CameraIntrinsics(640, 480, -500, 500, 320, 240), "fx"),
        (lambda: CameraIntrinsics(640, 480, 500, 0.0, 320, 240), "fy"),
        (lambda: CameraIntrinsics(640, 480, 500, 500, float("nan"), 240), "cx"),
        (lambda: CameraIntrinsics.from_fov(640, 480, 180.0), "fov_y_deg"),
        (lambda: look_at_pose((1, 2, 3), (1, 2, 3)), "eye and target"),
        (lambda: look_at_pose((0, 0, 1), (0, 0, 0)), "parallel"),
        (lambda: look_at_pose((0, 0), (1, 0, 0)), "eye"),
        (lambda: StereoCamera(near=1.0, far=1.0), "near"),
        (lambda: StereoCamera(near=-0.1), "near"),
        (lambda: StereoCamera(baseline=0.0), "baseline"),
        (lambda: SensorNoise(depth_std_m=-0.001), "depth_std_m"),
        (lambda: SensorNoise(pixel_std=float("inf")), "pixel_std"),
        (lambda: Lighting(direction=(0, 0, 0)), "direction"),
        (lambda: opengl_projection(VIDERE_STH_MDCS, near=0.5, far=0.1), "near"),
    ],
)
def test_bad_parameters_raise(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_bad_render_input_raises(client):
    K = VIDERE_STH_MDCS
    T = look_at_pose((0.0, 0.0, 1.0), (0.5, 0.0, 0.0))
    with pytest.raises(ValueError, match="4x4"):
        render(client, K, np.eye(3))
    with pytest.raises(ValueError, match="orthonormal"):
        render(client, K, np.diag([1.0, 2.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="last row"):
        render(client, K, np.ones((4, 4)))
    with pytest.raises(ValueError, match="near"):
        render(client, K, T, near=2.0, far=1.0)
    with pytest.raises(ValueError, match="not connected"):
        render(client + 17, K, T)
    with pytest.raises(ValueError, match="T_world_left"):
        StereoCamera().capture(client, np.eye(4)[:3])
    with pytest.raises(ValueError, match="seed"):
        render(client, K, T, noise=SensorNoise(pixel_std=1.0), seed=-1)
    image = render(client, K, T)
    with pytest.raises(ValueError, match="mask"):
        image.points_world(np.ones((10, 10), dtype=bool))
    with pytest.raises(ValueError, match="mask"):
        image.points_camera(np.ones(K.shape, dtype=np.uint8))
    with pytest.raises(ValueError, match="points_world"):
        image.project(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="frame"):
        image.to_open3d(frame="robot")
    with pytest.raises(ValueError, match="rgb"):
        CameraImage(image.rgb[:10], image.depth, image.segmentation, image.link_index, K, T)


def test_points_behind_the_camera_do_not_project(client):
    image = render(client, VIDERE_STH_MDCS, np.eye(4))
    uv, z = image.project(np.array([[0.0, 0.0, -1.0], [0.1, 0.0, 1.0]]))
    assert np.all(np.isnan(uv[0])) and z[0] == -1.0
    np.testing.assert_allclose(uv[1], [VIDERE_STH_MDCS.fx * 0.1 + VIDERE_STH_MDCS.cx, VIDERE_STH_MDCS.cy])


def test_a_half_written_sensor_fails_at_construction():
    class NoMeasure(DepthSensor):
        needs_right = True

    class NoApply(ImageSensor):
        pass

    with pytest.raises(TypeError, match="abstract method.*measure"):
        NoMeasure()
    with pytest.raises(TypeError, match="abstract method.*apply"):
        NoApply()

    class Flat(DepthSensor):
        def measure(self, left, right, baseline, seed, render_depth):
            return np.ones(left.shape[:2], np.float32)

    assert Flat().measure(np.zeros((2, 3, 3)), None, 0.1, 0, None).shape == (2, 3)
