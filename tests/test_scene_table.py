"""The table top's texture (recoglib.sim.scene.TableSpec.top_texture, WOOD_TOP / WOOD_TABLE)."""

import dataclasses

import numpy as np
import pytest

from recoglib.sim import CameraIntrinsics, StereoCamera
from recoglib.sim.rig import Rig
from recoglib.sim.scene import SKY, TABLE, WOOD_TABLE, WOOD_TOP, TableSpec
from recoglib.sim.sensors import StereoMatching
from recoglib.sim.textures import render_texture
from recoglib.views import _plain_data


def test_a_top_texture_must_be_a_seeded_texture_spec():
    with pytest.raises(ValueError, match="top_texture must be a TextureSpec"):
        TableSpec(top_texture="wood")
    with pytest.raises(ValueError, match="top_texture needs its own seed"):
        TableSpec(top_texture=dataclasses.replace(WOOD_TOP, seed=None))


def test_the_flat_table_keeps_its_cache_key_and_the_wood_table_has_another():
    assert "top_texture" not in _plain_data(TABLE)
    assert _plain_data(WOOD_TABLE)["top_texture"]["kind"] == "veneer"


def test_the_veneer_is_seeded_and_its_late_wood_bands_cross_v():
    a, b = render_texture(WOOD_TOP), render_texture(WOOD_TOP)
    assert np.array_equal(a, b)
    other = render_texture(dataclasses.replace(WOOD_TOP, seed=1))
    assert not np.array_equal(a, other)
    grey = a.astype(float).mean(axis=2)
    # the grain runs along u (columns): grey levels vary more down a column than along a row
    assert np.abs(np.diff(grey, axis=0)).mean() > 1.2 * np.abs(np.diff(grey, axis=1)).mean()
    lo, hi = np.asarray(WOOD_TOP.colors) * 255
    assert np.all(a.reshape(-1, 3).mean(axis=0) <= lo + 1) and np.all(a.reshape(-1, 3).mean(axis=0) >= hi - 1)


@pytest.fixture(scope="module")
def captures():
    intr = CameraIntrinsics.from_hfov(320, 240, 50.0)
    out = {}
    for name, table in (("flat", TABLE), ("wood", WOOD_TABLE)):
        cam = StereoCamera(intrinsics=intr, background_rgb=SKY["lab"], depth_sensor=StereoMatching(min_depth_m=0.2))
        with Rig(background="lab", table=table, camera=cam) as rig:
            img = rig.free_camera_capture((0.62, 0.0, 0.15), 45.0, 35.0, 0.5, seed=0).left
            out[name] = (img, img.segmentation == rig.scene.table)
    return out


def test_the_wood_top_is_drawn_on_the_same_table(captures):
    (flat, flat_top), (wood, wood_top) = captures["flat"], captures["wood"]
    assert np.array_equal(flat_top, wood_top)  # the same body, labelled the table
    both = flat_top & wood_top
    assert np.abs(flat.exact_depth[both] - wood.exact_depth[both]).max() < 1e-3  # the same surface
    assert wood.rgb[wood_top].std(axis=0).mean() > 3 * flat.rgb[flat_top].std(axis=0).mean()


def test_a_stereo_head_measures_the_wood_top_and_not_the_flat_one(captures):
    (flat, flat_top), (wood, wood_top) = captures["flat"], captures["wood"]
    assert np.isfinite(flat.depth[flat_top]).mean() < 0.05
    assert np.isfinite(wood.depth[wood_top]).mean() > 0.5
    err = np.abs(wood.depth[wood_top] - wood.exact_depth[wood_top])
    assert np.nanmedian(err) < 0.005
