"""Rendering views of the chapter's objects with the rig, through the view cache (thesis section 8.5.2)."""

import numpy as np
import pytest

from recoglib.v4.catalogue import load_v4_catalogue
from recoglib.v4.explore import Viewpoint
from recoglib.v4.segmentation import segment
from recoglib.v4.views import V4ViewSource


@pytest.fixture(scope="module")
def objects():
    return {o.number: o for o in load_v4_catalogue()}


def test_view_is_rendered_once_then_read_back_identically(objects, tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    box = objects[1]
    with V4ViewSource() as src:
        first = src.view(box, Viewpoint(0.0, 40.0))
        again = src.view(box, Viewpoint(0.0, 40.0))
        assert (src.rendered, src.from_cache) == (1, 1)
    assert first.source == "arm"
    assert np.array_equal(first.rgb, again.rgb)
    sil = segment(first.rgb)
    x0, y0, x1, y1 = sil.bbox
    assert 0 < x0 < x1 < 639 and 0 < y0 < y1 < 479
    assert sil.area > 5000


def test_views_do_not_depend_on_what_was_rendered_before(objects, tmp_path, monkeypatch):
    vp = Viewpoint(30.0, 60.0)
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path / "a"))
    with V4ViewSource() as src:
        alone = src.view(objects[14], vp).rgb
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path / "b"))
    with V4ViewSource() as src:
        src.view(objects[5], Viewpoint(-45.0, 40.0))
        src.view(objects[14], Viewpoint(30.0, 90.0))
        after = src.view(objects[14], vp).rgb
    assert np.array_equal(alone, after)


def test_bad_viewpoint(objects):
    with V4ViewSource() as src, pytest.raises(ValueError, match="Viewpoint"):
        src.view(objects[1], (0.0, 40.0))
