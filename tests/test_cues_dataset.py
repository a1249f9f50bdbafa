"""recoglib.cues.dataset and segmentation: views through the arm, content-keyed descriptor cache,
and the table-top segmentation's failures on thin objects."""

import dataclasses

import numpy as np
import pytest

from recoglib.cues import (
    DESCRIPTOR_VERSION,
    DescriptorParams,
    SegmentationParams,
    ViewParams,
    descriptor_key,
    load_cue_catalogue,
    object_place,
    random_lighting,
    segment_view,
    segmentation_quality,
    true_segment,
    view_keys,
)
from recoglib.sim import ObjectSpec
from recoglib.sim.scene import TABLE
from recoglib.tabletop import TabletopParams
from recoglib.validation import ArgumentTypeError
from recoglib.views import Viewpoint, ViewSource

OBJECTS = load_cue_catalogue()


def test_descriptor_key_follows_views_and_parameters_not_code():
    obj = OBJECTS[0]
    p = ViewParams()
    key = descriptor_key(obj, p)
    assert key == descriptor_key(obj, ViewParams()) and DESCRIPTOR_VERSION in "cues-descriptors-2"
    assert key != descriptor_key(obj, dataclasses.replace(p, descriptors=DescriptorParams(grid_step=8)))
    seg = SegmentationParams(tabletop=TabletopParams(min_height=0.01))
    assert key != descriptor_key(obj, dataclasses.replace(p, segmentation=seg))
    assert key != descriptor_key(obj, dataclasses.replace(p, disparity_std_px=0.3))  # the views change
    assert key != descriptor_key(OBJECTS[1], p)
    keys = view_keys(obj, p)
    assert len(keys) == 16 and len(set(keys)) == 16  # every view its own content
    assert view_keys(obj, dataclasses.replace(p, lighting=False)) != keys


def test_objects_stand_wholly_on_the_table_at_seeded_places():
    places = np.array([object_place(o) for o in OBJECTS])
    assert places.tolist() == [list(object_place(o)) for o in OBJECTS]
    for o, xy in zip(OBJECTS, places):
        assert TABLE.contains(xy, margin=0.5 * float(np.hypot(*o.spec.extents[:2])))
    assert places[:, 0].max() - places[:, 0].min() > 0.35 and places[:, 1].max() - places[:, 1].min() > 0.5


def test_random_lighting_is_seeded_and_lights_from_above():
    a, b = random_lighting(3), random_lighting(3)
    assert a == b and a != random_lighting(4) and a.direction[2] >= 0.5 and not a.shadow
    assert all(0.8 <= c <= 1.15 for c in a.colour) and 0.3 <= a.ambient <= 0.6


@pytest.mark.parametrize("thickness, lost", [(0.006, True), (0.06, False)])
def test_the_lowest_object_height_cuts_thin_lying_objects(tmp_path, monkeypatch, thickness, lost):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    phone = ObjectSpec("slab", "box", (0.12, 0.06, thickness), color=(0.2, 0.3, 0.8))
    with ViewSource(with_depth=True, with_truth=True, background="lab", crop_level=-1) as src:
        view = src.view(phone, Viewpoint(0.0, 35.0, distance=0.35))
    params = SegmentationParams()
    assert params.tabletop.min_height == 0.008
    q = segmentation_quality(segment_view(view.camera_image(), params).mask, view.truth, params)
    assert q["imperfect"] == lost and (q["missing"] > 0.2) == lost


def test_the_true_mask_gives_the_objects_measured_pixels_where_the_segmentation_loses_them(tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    phone = ObjectSpec("slab", "box", (0.12, 0.06, 0.006), color=(0.2, 0.3, 0.8))
    with ViewSource(with_depth=True, with_truth=True, background="lab", crop_level=-1) as src:
        view = src.view(phone, Viewpoint(0.0, 35.0, distance=0.35))
    image, params = view.camera_image(), SegmentationParams()
    seg = true_segment(image, view.truth)
    assert np.array_equal(seg.mask, view.truth) and seg.failure is None
    assert len(seg.points) == int((view.truth & np.isfinite(image.depth)).sum()) > 0
    assert segmentation_quality(seg.mask, view.truth, params)["iou"] == 1.0
    assert segmentation_quality(segment_view(image, params).mask, view.truth, params)["iou"] < 0.8  # thin: cut
    nothing = true_segment(image, np.zeros_like(view.truth))
    assert nothing.empty and nothing.failure.code == "no_object"
    with pytest.raises(ValueError, match="truth must be a boolean mask"):
        true_segment(image, view.truth.astype(np.uint8))


def test_true_mask_is_keyed_only_when_set_and_must_be_a_bool():
    obj = OBJECTS[0]
    assert descriptor_key(obj, ViewParams(true_mask=False)) == descriptor_key(obj, ViewParams())
    assert descriptor_key(obj, ViewParams(true_mask=True)) != descriptor_key(obj, ViewParams())
    assert view_keys(obj, ViewParams(true_mask=True)) == view_keys(obj, ViewParams())  # the same views
    with pytest.raises(ArgumentTypeError, match="true_mask must be a bool"):
        ViewParams(true_mask="yes")


def _one_view_database(monkeypatch, fpfh):
    """``_compute`` of a one-view object whose segmentation finds a square, FPFH replaced by ``fpfh``."""
    from types import SimpleNamespace

    import recoglib.cues.dataset as dataset
    from recoglib.cues.segmentation import ObjectSegment

    rgb = np.random.default_rng(0).integers(0, 255, size=(60, 60, 3), dtype=np.uint8)
    mask = np.zeros((60, 60), bool)
    mask[15:45, 15:45] = True
    image = SimpleNamespace(rgb=rgb, T_world_cam=np.eye(4))
    view = SimpleNamespace(camera_image=lambda: image, truth=mask, source="arm")
    monkeypatch.setattr(dataset, "database_views", lambda obj, params: [view])
    monkeypatch.setattr(
        dataset, "segment_view", lambda img, params, seed: ObjectSegment(mask, np.zeros((900, 3)), rgb[mask])
    )
    monkeypatch.setattr(dataset, "fpfh", fpfh)
    return dataset._compute(SimpleNamespace(name="box"), dataset.ViewParams())


def test_database_failure_codes_come_from_descriptor_errors_only(monkeypatch):
    from recoglib.cues.descriptors import DescriptorError

    def too_few(points, viewpoint, params):
        raise DescriptorError("too_few_points", "FPFH needs at least 30 points, 12 remain after filtering")

    out = _one_view_database(monkeypatch, too_few)
    assert out["fails"]["FPFH"] == ["too_few_points"] and out["data"]["FPFH"] == [None]
    assert out["fails"]["SIFT"] == [""] and len(out["data"]["SIFT"][0]) > 0

    def wrong(points, viewpoint, params):
        raise ValueError("points must be an N x 3 array, got shape (900, 2)")

    with pytest.raises(ValueError, match="N x 3"):  # wrong input is no failure to count
        _one_view_database(monkeypatch, wrong)


def test_a_depth_sensor_is_keyed_only_when_set_and_refused_when_not_a_sensor():
    from recoglib.cues.dataset import _view_source
    from recoglib.sim import CameraIntrinsics, SensorNoise, StereoCamera
    from recoglib.sim.scene import SKY
    from recoglib.sim.sensors import IdealDepth, StereoMatching
    from recoglib.validation import ArgumentTypeError
    from recoglib.views import content_digest

    p = ViewParams()
    intr = CameraIntrinsics.from_hfov(p.image_width, p.image_height, p.hfov_deg)
    before = StereoCamera(  # the database's camera as it was built before depth_sensor existed
        intrinsics=intr,
        noise=SensorNoise.from_disparity_std(p.disparity_std_px, intr, pixel_std=p.pixel_std),
        background_rgb=SKY["lab"],
    )
    assert content_digest(_view_source(p).camera) == content_digest(before)  # default keys unchanged
    obj, keys = OBJECTS[0], view_keys(OBJECTS[0], p)
    ideal = dataclasses.replace(p, depth_sensor=IdealDepth())
    cam = _view_source(ideal).camera
    assert cam.noise.depth_std_m == 0.0 and cam.noise.pixel_std == p.pixel_std  # exact depth, colour noise kept
    near = dataclasses.replace(p, depth_sensor=StereoMatching(min_depth_m=0.2))
    by_sensor = [view_keys(obj, q)[0] for q in (ideal, near, dataclasses.replace(p, depth_sensor=StereoMatching()))]
    assert len({keys[0], *by_sensor}) == 4  # each sensor and each of its settings its own views
    assert descriptor_key(obj, near) != descriptor_key(obj, p)
    with pytest.raises(ArgumentTypeError, match="depth_sensor must be a recoglib.sim.sensors depth sensor"):
        ViewParams(depth_sensor="stereo")


def test_a_stereo_matched_view_misses_depth_that_the_ideal_one_has(tmp_path, monkeypatch):
    from recoglib.cues import database_views
    from recoglib.sim.sensors import IdealDepth, StereoMatching

    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    obj = next(o for o in OBJECTS if o.name == "box_01")
    views = {
        name: database_views(obj, ViewParams(n_views=4, depth_sensor=sensor), views=[0])[0]
        for name, sensor in (("ideal", IdealDepth()), ("stereo", StereoMatching(min_depth_m=0.2)))
    }
    measured = {k: np.isfinite(v.depth[v.truth]) & (v.depth[v.truth] > 0) for k, v in views.items()}
    assert measured["ideal"].all() and 0.05 < measured["stereo"].mean() < 0.95
    np.testing.assert_array_equal(views["ideal"].truth, views["stereo"].truth)  # the same scene, another sensor
