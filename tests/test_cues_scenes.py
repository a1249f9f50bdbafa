"""The natural scenes of chapter 8 in the sensed world (recoglib.cues.scenes.SENSED_SCENES)."""

import dataclasses

import numpy as np
import pytest

from recoglib.cues import cue_objects
from recoglib.cues.dataset import SENSED_VIEWS, STEREO_HEAD, ViewParams
from recoglib.cues.protocol import ProtocolParams
from recoglib.cues.reproduce import SCENE_WORLDS, scenes
from recoglib.cues.scenes import (
    SENSED_SCENES,
    CueSceneParams,
    _scene_camera,
    overview_working_range,
    render_scene,
    scene_layout,
    scene_views,
)
from recoglib.scenes import SceneCamera, look, scene_key, scene_rig
from recoglib.sim.camera import VIDERE_BASELINE_M
from recoglib.sim.scene import TABLE, WOOD_TABLE
from recoglib.sim.sensors import StereoMatching
from recoglib.validation import ArgumentTypeError

#: a small sensed scene (three objects), enough to see the sensor and the table reach the capture
SMALL = dataclasses.replace(SENSED_SCENES, n_objects=(3, 3))


def test_sensed_scene_params_carry_the_stereo_head_and_the_wood_table():
    assert SENSED_SCENES.depth_sensor is STEREO_HEAD and SENSED_SCENES.table is WOOD_TABLE
    cam = _scene_camera(SENSED_SCENES, 0)
    assert cam.stereo.depth_sensor is STEREO_HEAD and cam.stereo.noise.depth_std_m == 0.0
    assert _scene_camera(CueSceneParams(), 0).stereo.depth_sensor is None  # the v1 scenes keep the Gaussian
    assert _scene_camera(CueSceneParams(), 0).stereo.noise.depth_std_m > 0.0
    # the fixated views are the sensed database's camera on the sensed database's table
    assert scene_views(SENSED_SCENES) == SENSED_VIEWS and scene_views(CueSceneParams()) == ViewParams()
    assert SCENE_WORLDS["v2_stereo"] is SENSED_SCENES and SCENE_WORLDS["v1"] == CueSceneParams()


def test_bad_sensor_table_and_views_are_refused_by_name():
    with pytest.raises(ValueError, match="depth_sensor must be a recoglib.sim.sensors depth sensor"):
        CueSceneParams(depth_sensor="stereo")
    with pytest.raises(ArgumentTypeError, match="depth_sensor"):
        CueSceneParams(depth_sensor=0.5)
    with pytest.raises(ValueError, match="table must be a recoglib.sim.scene.TableSpec"):
        CueSceneParams(table="wood")
    with pytest.raises(ValueError, match="views must take its depth with the scenes' sensor"):
        scene_views(SENSED_SCENES, ViewParams())
    with pytest.raises(ValueError, match="views must be a recoglib.cues.ViewParams"):
        scene_views(SENSED_SCENES, "sensed")
    with pytest.raises(ValueError, match="world must be one of"):
        scenes(ProtocolParams(), world="v2")
    with pytest.raises(ValueError, match="max_height"):
        overview_working_range(SENSED_SCENES, 300.0)


def test_the_stereo_head_covers_the_overview():
    tallest = max(float(o.spec.extents[2]) for o in cue_objects("v2"))
    reach = overview_working_range(SENSED_SCENES, tallest)
    # the tallest object's top at the region's near edge is the nearest surface: 0.30 m, beyond 0.2 m
    assert round(reach["near_m"], 2) == 0.30 and STEREO_HEAD.min_depth_m < reach["near_m"]
    assert reach["far_m"] < STEREO_HEAD.max_depth_m
    assert reach["max_disparity_px"] == 318 < SENSED_SCENES.image_width
    assert overview_working_range(CueSceneParams(), tallest)["max_disparity_px"] is None
    # nearer than the image allows: the matcher refuses the overview's camera
    too_near = StereoMatching(min_depth_m=0.09)
    assert too_near.disparity_range(686.2, VIDERE_BASELINE_M)[1] > SENSED_SCENES.image_width
    with pytest.raises(ValueError, match="raise min_depth_m"):
        _scene_camera(dataclasses.replace(SENSED_SCENES, depth_sensor=too_near), 0)


def test_the_flat_table_keeps_the_looks_keys_and_the_wood_table_has_others():
    scene, _ = scene_layout(cue_objects("v1"), 0, dataclasses.replace(CueSceneParams(), n_objects=(3, 3)))
    cam = _scene_camera(CueSceneParams(), 0)
    assert scene_key(scene, cam, 0) == scene_key(scene, cam, 0, table=TABLE)
    assert scene_key(scene, cam, 0, table=WOOD_TABLE) != scene_key(scene, cam, 0)
    sensed = _scene_camera(SENSED_SCENES, 0)  # the camera carries the sensor, which the key names
    assert sensed.stereo.depth_sensor is not None and scene_key(scene, sensed, 0) != scene_key(scene, cam, 0)
    unsensed = SceneCamera(cam.target, 0.0, cam.elevation_deg, cam.distance, stereo=cam.stereo, background="lab")
    assert scene_key(scene, unsensed, 0) == scene_key(scene, cam, 0)
    with pytest.raises(ValueError, match="table must be a recoglib.sim.scene.TableSpec"):
        scene_key(scene, cam, 0, table="wood")
    with pytest.raises(ValueError, match="table must stand where the rig's table stands"):
        scene_key(scene, cam, 0, table=dataclasses.replace(TABLE, height=0.3))


@pytest.fixture(scope="module")
def sensed_overview():
    """A small sensed scene: its overview through :func:`render_scene` (cached) and the same look
    taken live, which keeps the renderer's exact depth and knows the table's body."""
    scene, _ = scene_layout(cue_objects("v2"), 0, SMALL)
    cam = _scene_camera(SMALL, 0)
    with scene_rig(scene, cam, table=SMALL.table) as (rig, bodies):
        live = look(rig, cam, 0, bodies)
        table = live.image.segmentation == rig.scene.table
    return render_scene(scene, 0, SMALL), live, table


def test_a_sensed_overview_is_measured_by_stereo_on_the_wood_table(sensed_overview):
    rendered, live, table = sensed_overview
    np.testing.assert_array_equal(rendered.image.depth, live.image.depth)  # render_scene used the params
    exact = live.image.exact_depth
    assert np.isfinite(exact).all()  # the lab's backdrop: every pixel has an exact depth
    missing = ~rendered.image.valid
    assert 0.05 < missing.mean() < 0.6  # the matcher leaves pixels without depth, the exact one none
    assert np.isfinite(rendered.image.depth[table]).mean() > 0.5  # the wood top is measured (a flat top is not)


def test_the_stereo_heads_error_on_the_table_keeps_the_12_mm_height(sensed_overview):
    # CueSceneParams.tabletop's reason: the disparity error's robust standard deviation on the table
    # lies below the Gaussian depth's 0.5 px (about 0.25 px), so 12 mm is over three of its sigma_z
    rendered, live, table = sensed_overview
    z, exact = rendered.image.depth, live.image.exact_depth
    on = table & np.isfinite(z)
    fb = live.image.intrinsics.fx * VIDERE_BASELINE_M
    err_px = (fb / z[on]) - (fb / exact[on])  # disparity error (px)
    robust = 1.4826 * float(np.median(np.abs(err_px - np.median(err_px))))
    assert 0.1 < robust < 0.4
    sigma_z = float(np.median(exact[on])) ** 2 * robust / fb
    assert 3 * sigma_z < CueSceneParams().tabletop.min_height
    gross = float(np.mean(np.abs(z[on] - exact[on]) > 0.04))
    assert gross < 0.03  # the gross mismatches: under 3 % of the table's measured pixels
