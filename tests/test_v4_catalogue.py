"""The chapter's catalogue (data/catalogues/v4_shapes.toml) and the view protocol helpers."""

import numpy as np
import pytest

from recoglib.v4.catalogue import half_cylinder, load_v4_catalogue
from recoglib.v4.views import (
    TEST_SLANTS_DEG,
    TRAINING_AZIMUTHS_DEG,
    camera_distance,
    slant_viewpoints,
    training_viewpoints,
)
from recoglib.views import _crop, _uncrop


@pytest.fixture(scope="module")
def objects():
    return load_v4_catalogue()


def test_catalogue_follows_table_8_1(objects):
    by = {o.number: o for o in objects}
    assert sorted(by) == list(range(1, 22))
    train = [o for o in objects if o.set == "train"]
    assert [o.shape_class for o in train].count("box") == 5  # the thesis text's five boxes
    assert [o.shape_class for o in train].count("cylinder") == 3
    assert [o.shape_class for o in train].count("sphere") == 2
    assert [by[n].shape_class for n in (10, 11, 12, 13, 16)] == ["box"] * 5
    assert [by[n].shape_class for n in (14, 15, 17, 18)] == ["cylinder"] * 4
    assert all(by[n].in_thesis_table for n in range(1, 19))
    assert not any(by[n].in_thesis_table for n in (19, 20, 21))
    assert by[14].label == "14 bottle"


def test_catalogue_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[a]\nnumber = 1\nset = "train"\nshape_class = "cone"\nshape = "box"\nsize = [0.1, 0.1, 0.1]\n')
    with pytest.raises(ValueError, match="shape_class"):
        load_v4_catalogue(bad)
    bad.write_text('[a]\nset = "train"\nshape_class = "box"\nshape = "box"\nsize = [0.1, 0.1, 0.1]\n')
    with pytest.raises(ValueError, match="number"):
        load_v4_catalogue(bad)
    bad.write_text(
        '[a]\nnumber = 1\nset = "train"\nshape_class = "box"\nshape = "box"\nsize = [0.1, 0.1, 0.1]\n'
        '[b]\nnumber = 1\nset = "test"\nshape_class = "box"\nshape = "box"\nsize = [0.1, 0.1, 0.1]\n'
    )
    with pytest.raises(ValueError, match="repeat"):
        load_v4_catalogue(bad)
    with pytest.raises(ValueError, match="not found"):
        load_v4_catalogue(tmp_path / "missing.toml")


def test_half_cylinder():
    m = half_cylinder(0.04, 0.16, 0.02)
    assert np.allclose(m.extents, [0.16, 0.08, 0.06], atol=1e-9)
    assert m.bounds[0, 2] == pytest.approx(0.0)
    assert m.volume == pytest.approx(0.16 * (0.08 * 0.02 + np.pi * 0.04**2 / 2), rel=0.01)
    with pytest.raises(ValueError, match="radius"):
        half_cylinder(-1, 0.1)


def test_view_protocol(objects):
    assert len(training_viewpoints()) == 19
    assert TRAINING_AZIMUTHS_DEG[-1] - TRAINING_AZIMUTHS_DEG[0] == 90
    assert {v.elevation_deg for v in training_viewpoints()} == {40.0}
    by = {o.number: o for o in objects}
    assert [v.elevation_deg for v in slant_viewpoints(by[5])] == list(TEST_SLANTS_DEG)
    assert len(slant_viewpoints(by[8])) == 1
    assert all(0.30 <= camera_distance(o) <= 0.60 for o in objects)


def test_crop_roundtrip_keeps_the_segmentation():
    g = np.random.default_rng(0)
    img = np.clip(g.normal(3, 2, (60, 80, 3)), 0, 255).astype(np.uint8)
    img[20:30, 30:50] = 200
    crop, origin = _crop(img)
    back = _uncrop(crop, origin, img.shape)
    assert np.array_equal(back.max(axis=2) > 40, img.max(axis=2) > 40)
    assert crop.shape[0] < img.shape[0] and crop.shape[1] < img.shape[1]
    empty, origin = _crop(np.zeros((5, 5, 3), np.uint8))
    assert _uncrop(empty, origin, (5, 5, 3)).sum() == 0
