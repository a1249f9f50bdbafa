"""recoglib.views: Viewpoint and the content-keyed view cache."""

import dataclasses

import numpy as np
import pytest

from recoglib.sim import ObjectSpec
from recoglib.views import Viewpoint, ViewSource, framing_distance, object_digest

BOX = ObjectSpec("thing", "box", (0.08, 0.06, 0.05), color=(0.9, 0.9, 0.8))


def test_viewpoint_checks():
    vp = Viewpoint(10, 40)
    assert vp.distance is None and vp.roll_deg == 0.0 and vp.with_distance(0.4).distance == 0.4
    with pytest.raises(ValueError, match="elevation"):
        Viewpoint(0.0, 95.0)
    with pytest.raises(ValueError, match="distance"):
        Viewpoint(0.0, 40.0, distance=10.0)
    with pytest.raises(ValueError, match="finite"):
        Viewpoint(float("nan"), 40.0)


def test_key_follows_content_not_name():
    with ViewSource() as src:
        vp = Viewpoint(0.0, 40.0)
        renamed = dataclasses.replace(BOX, name="other name")
        taller = dataclasses.replace(BOX, size=(0.08, 0.06, 0.07))
        assert src.key(BOX, vp) == src.key(renamed, vp)
        assert src.key(BOX, vp) != src.key(taller, vp)
        assert src.key(BOX, vp) != src.key(BOX, Viewpoint(0.0, 40.0, roll_deg=5.0))
        assert src.key(BOX, vp) == src.key(BOX, vp.with_distance(framing_distance(BOX)))
        assert src.key(BOX, vp) != ViewSource(seed=1).key(BOX, vp)
        assert src.rendered == 0 and src._rig is None  # keys never start the simulator
    assert object_digest(BOX) != object_digest(dataclasses.replace(BOX, color=(0.1, 0.9, 0.8)))


def test_view_is_cached_and_same_name_objects_do_not_share_views(tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    other = ObjectSpec("thing", "cylinder", (0.03, 0.10), color=(0.9, 0.9, 0.8))
    with ViewSource(with_depth=True) as src:
        a = src.view(BOX, Viewpoint(0.0, 40.0))
        b = src.view(other, Viewpoint(0.0, 40.0))
        again = src.view(BOX, Viewpoint(0.0, 40.0))
        assert (src.rendered, src.from_cache) == (2, 1)
    assert a.source == "arm" and np.array_equal(a.rgb, again.rgb) and not np.array_equal(a.rgb, b.rgb)
    assert a.depth is not None and np.nanmin(a.depth) > 0.2
    with pytest.raises(ValueError, match="Viewpoint"):
        ViewSource().view(BOX, (0.0, 40.0))


def test_place_light_and_truth_enter_the_key_only_when_asked_for():
    from recoglib.sim.camera import Lighting

    vp = Viewpoint(0.0, 40.0)
    with ViewSource() as src:
        plain = src.key(BOX, vp)
        assert src.key(BOX, vp, xy=src.xy) == plain  # the default place spelt out is the same view
        assert src.key(BOX, vp, xy=(0.7, 0.1)) != plain
        assert src.key(BOX, vp, lighting=Lighting(direction=(0.0, 1.0, 1.0))) != plain
    assert ViewSource(with_truth=True).key(BOX, vp) != plain
    with pytest.raises(ValueError, match="Lighting"):
        ViewSource().view(BOX, vp, lighting="bright")


def test_truth_views_and_the_kept_arm_solution(tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    vp = Viewpoint(0.0, 35.0, distance=0.4)
    with ViewSource(with_depth=True, with_truth=True, compress=False, keep_arm_solutions=True) as src:
        a = src.view(BOX, vp, 0.0, xy=(0.7, 0.1))
        b = src.view(BOX, vp, 30.0, xy=(0.7, 0.1))  # same camera pose: the kept joint solution
        assert len(src._arm_solutions) == 1 and (src.rendered, src.from_cache) == (2, 0)
        again = src.view(BOX, vp, 30.0, xy=(0.7, 0.1))
    with ViewSource(with_depth=True, with_truth=True, compress=False, keep_arm_solutions=True) as fresh:
        monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path / "fresh"))
        b_fresh = fresh.view(BOX, vp, 30.0, xy=(0.7, 0.1))  # solved afresh by inverse kinematics
    # the kept joints (the settled ones of the first view) put the camera within a micrometre of
    # where inverse kinematics would, and the image agrees to a few pixels
    assert a.source == b.source == b_fresh.source == "arm"
    assert np.allclose(a.T_world_cam, b.T_world_cam, atol=1e-6)
    assert np.allclose(b.T_world_cam, b_fresh.T_world_cam, atol=1e-6)
    assert np.abs(b.rgb.astype(int) - b_fresh.rgb).mean() < 0.05 and np.array_equal(b.truth, b_fresh.truth)
    assert np.array_equal(again.truth, b.truth) and np.array_equal(again.depth, b.depth, equal_nan=True)
    img = b.camera_image()
    assert img.shape == b.truth.shape and b.truth.any() and not a.truth.all()
    assert 0.3 < float(np.nanmedian(img.depth[b.truth])) < 0.5
    with pytest.raises(ValueError, match="with_truth"):
        _ = ViewSource().view(BOX, Viewpoint(0.0, 40.0)).truth


def test_the_kept_arm_solution_is_shared_through_the_cache(tmp_path, monkeypatch):
    # a view rendered by a second source (another process, a later run) that finds the pose's
    # first view already rendered uses the same kept joints, so it equals the first source's view
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    vp = Viewpoint(0.0, 35.0, distance=0.4)
    with ViewSource(with_depth=True, with_truth=True, keep_arm_solutions=True) as one:
        one.view(BOX, vp, 0.0, xy=(0.7, 0.1))
        late = one.view(BOX, vp, 60.0, xy=(0.7, 0.1))
        one.path(one.key(BOX, vp, 60.0, xy=(0.7, 0.1))).unlink()
    with ViewSource(with_depth=True, with_truth=True, keep_arm_solutions=True) as two:
        again = two.view(BOX, vp, 60.0, xy=(0.7, 0.1))
        assert two.rendered == 1 and len(two._arm_solutions) == 1
    assert np.array_equal(late.rgb, again.rgb) and np.array_equal(late.T_world_cam, again.T_world_cam)


def test_the_view_that_solved_a_pose_is_solved_afresh_again(tmp_path, monkeypatch):
    # rendering the pose's first view again (another process at the same time, a deleted cache
    # file) must not take the kept joints, which would move its camera by a micrometre
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    vp = Viewpoint(0.0, 35.0, distance=0.4)
    with ViewSource(with_depth=True, with_truth=True, keep_arm_solutions=True) as one:
        first = one.view(BOX, vp, 0.0, xy=(0.7, 0.1))
        one.path(one.key(BOX, vp, 0.0, xy=(0.7, 0.1))).unlink()
    with ViewSource(with_depth=True, with_truth=True, keep_arm_solutions=True) as two:
        again = two.view(BOX, vp, 0.0, xy=(0.7, 0.1))
    assert np.array_equal(first.rgb, again.rgb) and np.array_equal(first.T_world_cam, again.T_world_cam)


def test_a_views_pixels_do_not_depend_on_the_order_its_pose_was_rendered_in(tmp_path, monkeypatch):
    vp = Viewpoint(0.0, 35.0, distance=0.4)
    views = {}
    for order in ((0.0, 60.0), (60.0, 0.0)):
        monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path / f"order-{order[0]:g}"))
        with ViewSource(with_depth=True, with_truth=True, compress=False, keep_arm_solutions=True) as src:
            views[order] = {yaw: src.view(BOX, vp, yaw, xy=(0.7, 0.1)) for yaw in order}
    one, other = views[(0.0, 60.0)], views[(60.0, 0.0)]
    for yaw in (0.0, 60.0):
        assert np.array_equal(one[yaw].T_world_cam, other[yaw].T_world_cam)
        assert np.array_equal(one[yaw].rgb, other[yaw].rgb)
