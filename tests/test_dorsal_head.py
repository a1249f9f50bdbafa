"""The thesis head's recording of a rendered pair: equal to the camera's own capture with those sensors."""

import dataclasses

import numpy as np
import pytest

from recoglib.dorsal.head import DEPTH_SENSOR, IMAGE_NOISE, record_pair
from recoglib.dorsal.stereo_box import silhouette_mask
from recoglib.dorsal.synthetic import render_box_stereo
from recoglib.sim import IdealDepth, StructuredLight


@pytest.fixture(scope="module")
def rig():
    from recoglib.sim import ObjectSpec, Rig

    r = Rig(seed=0)
    r.add_object(ObjectSpec("brick", shape="box", size=(0.12, 0.08, 0.055), color=(0.9, 0.8, 0.6, 1)), (0.55, 0.0))
    yield r
    r.close()


def _view(rig, camera=None, seed=7):
    own = rig.camera
    rig.camera = camera or own
    try:
        return rig.free_camera_capture((0.55, 0.0, rig.table_top_z + 0.03), -25.0, 40.0, 0.5, seed=seed)
    finally:
        rig.camera = own


def test_recording_a_render_equals_the_cameras_capture_bit_for_bit(rig):
    rendered = _view(rig)
    head = dataclasses.replace(rig.camera, depth_sensor=DEPTH_SENSOR, image_noise=IMAGE_NOISE)
    direct = _view(rig, head)
    recorded = record_pair(rendered, 7)
    for a, b in ((recorded.left, direct.left), (recorded.right, direct.right)):
        assert np.array_equal(a.rgb, b.rgb)
    np.testing.assert_array_equal(recorded.left.depth, direct.left.depth)  # NaN where matching failed
    np.testing.assert_array_equal(recorded.left.ideal_depth, rendered.left.depth)
    assert np.isnan(recorded.left.depth).any() and not np.array_equal(recorded.left.rgb, rendered.left.rgb)
    # the noise cannot move a light box's silhouette on the black background: a threshold finds the segmentation
    for img in (recorded.left, recorded.right):
        box = img.segmentation == max(rig.objects)
        assert box.any() and np.array_equal(silhouette_mask(img.rgb, threshold=40), box)
    # the rendered pair is not changed, and another seed records other noise
    assert rendered.left.ideal_depth is None
    assert not np.array_equal(record_pair(rendered, 8).left.rgb, recorded.left.rgb)


def test_without_sensors_the_recording_is_the_render(rig):
    rendered = _view(rig)
    same = record_pair(rendered, 0, depth_sensor=IdealDepth(), image_noise=None)
    assert np.array_equal(same.left.rgb, rendered.left.rgb) and same.left.depth is rendered.left.depth


def test_bad_input_is_refused():
    view = render_box_stereo((0.12, 0.08, 0.05), centre=(0, 0, 0.025), yaw_deg=20, eye=(0.35, -0.35, 0.40))
    with pytest.raises(ValueError, match="StereoCapture"):
        record_pair(view.left, 0)
    with pytest.raises(ValueError, match="depth_sensor"):
        record_pair(view, 0, depth_sensor=StructuredLight())
    with pytest.raises(ValueError, match="image_noise"):
        record_pair(view, 0, image_noise="noise")
