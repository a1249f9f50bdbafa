"""Curvedness index on rasterised outlines of known curved fraction (thesis section 8.4.2)."""

import numpy as np
import pytest

from recoglib.v4.curvedness import curvedness_index, curvedness_split
from recoglib.v4.segmentation import segment
from recoglib.v4.synthetic import (
    circle_outline,
    rasterise,
    rectangle_outline,
    stadium_curved_fraction,
    stadium_outline,
)

ANGLES = [0.0, 0.3, np.pi / 4, 1.2]
# Contours from about 300 to 1600 pixels long.
SCALES = [60, 120, 240]
#: Stated tolerance of the stadium's curved fraction, for contours of 300 pixels and more.
STADIUM_TOLERANCE = 0.03


def index_of(points, offset=(0.0, 0.0)):
    return curvedness_index(segment(rasterise(points, offset=offset)).contour)


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("angle", ANGLES)
def test_square_is_straight(scale, angle):
    assert index_of(rectangle_outline(scale, scale, angle)) <= 0.02


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.37, 0.71)])
def test_circle_is_curved(scale, offset):
    assert index_of(circle_outline(scale), offset) >= 0.98


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("angle", ANGLES)
@pytest.mark.parametrize("shape", [(1.0, 1.0), (0.6, 1.8), (1.2, 0.4)])
def test_stadium_matches_its_curved_fraction(scale, angle, shape):
    d, L = scale * shape[0], scale * shape[1]
    expected = stadium_curved_fraction(d, L)
    assert abs(index_of(stadium_outline(d, L, angle)) - expected) <= STADIUM_TOLERANCE


def test_elongated_rectangle_is_straight():
    # a short edge of 15 px between two corners: the two corners are one corner at a wider window
    assert index_of(rectangle_outline(300, 15, 0.2)) <= 0.05


def test_split_runs_cover_the_contour_and_mark_stadium_sides_straight():
    split = curvedness_split(segment(rasterise(stadium_outline(120, 200))).contour)
    runs = split.runs()
    assert sum(b - a for a, b, _ in runs) == len(split.points)
    assert [v for _, _, v in runs].count(False) == 2
    assert [v for _, _, v in runs].count(True) == 2
    assert len(split.polylines()) == len(runs)
    assert split.perimeter == pytest.approx(np.pi * 120 + 400, rel=0.03)


def test_square_corners_found():
    split = curvedness_split(segment(rasterise(rectangle_outline(200, 200, 0.3))).contour)
    assert len(split.corners) == 4


def test_index_is_deterministic_and_independent_of_start_point():
    contour = segment(rasterise(stadium_outline(80, 150, 0.5))).contour
    a = curvedness_index(contour)
    assert a == curvedness_index(contour.copy())
    assert abs(a - curvedness_index(np.roll(contour, 137, axis=0))) <= 0.01


def test_bad_inputs():
    with pytest.raises(ValueError, match="at least 8 distinct points"):
        curvedness_index(np.array([[0, 0], [1, 0], [1, 1], [0, 1]]))
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        curvedness_index(np.zeros((10, 3)))
    with pytest.raises(ValueError, match="NaN"):
        curvedness_index(np.full((20, 2), np.nan))
    contour = circle_outline(50)
    with pytest.raises(ValueError, match="window"):
        curvedness_index(contour, window=0.0)
    with pytest.raises(ValueError, match="corner_angle_deg"):
        curvedness_index(contour, corner_angle_deg=200)
    with pytest.raises(ValueError, match="curvature_threshold"):
        curvedness_index(contour, curvature_threshold=-1)


def test_validation_table():
    from recoglib.v4.synthetic import validation_table

    t = validation_table(scales=(80,), angles_rad=(0.4,))
    assert t["shape"].tolist() == ["square", "circle", "stadium L = 1 d", "stadium L = 3 d"]
    assert (t["error"].abs() <= STADIUM_TOLERANCE).all()
    assert np.allclose(t["measured"] - t["exact"], t["error"])
