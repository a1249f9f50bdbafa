"""SOS / AOS transfer functions of thesis eqs. 8.1-8.2 (section 8.4.3)."""

import itertools
import math

import numpy as np
import pytest

from recoglib.dorsal.cip import (
    HAND_OPENING_MM,
    aos_activation,
    aos_activation_corrected,
    cip_activations,
    sort_dimensions,
    sos_activation,
)

BAR = (200.0, 30.0, 30.0)
CUBE = (50.0, 50.0, 50.0)
PLATE = (200.0, 200.0, 10.0)


def _sig(x):
    return 1.0 / (1.0 + math.exp(-x))


# ---- hand-computed points of the printed equations -------------------------------------------


def test_sos_hand_computed_points():
    # bar: 1 - (170/230)^2 - 0.03*30/230 - 0.5*sig(0.04*(30-150))
    expected_bar = 1 - (170 / 230) ** 2 - 0.03 * 30 / 230 - 0.5 * _sig(-4.8)
    assert sos_activation(*BAR) == pytest.approx(expected_bar, abs=1e-12)
    assert sos_activation(*BAR) == pytest.approx(0.445692, abs=1e-6)
    # cube of 150 mm: squareness 0, thickness 0.03*150/300 = 0.015, sigmoid at 0 -> 0.25
    assert sos_activation(150, 150, 150) == pytest.approx(1 - 0.015 - 0.25, abs=1e-12)
    assert sos_activation(*PLATE) == pytest.approx(1 - 0.03 * 10 / 400 - 0.5 * _sig(-5.6), abs=1e-12)


def test_aos_printed_hand_computed_points():
    expected_bar = 1 - 170 / 230 - 0.37 * 200 / 30 - 0.5 * _sig(0.04 * 50)
    assert aos_activation(*BAR) == pytest.approx(expected_bar, abs=1e-12)
    assert aos_activation(*BAR) == pytest.approx(-2.646196, abs=1e-6)
    assert aos_activation(150, 150, 150) == pytest.approx(1 - 0.37 - 0.25, abs=1e-12)
    assert aos_activation(*PLATE) == pytest.approx(1 - 0.37 * 20 - 0.5 * _sig(2.0), abs=1e-12)


def test_aos_corrected_hand_computed_points():
    # relabelled: 1 - (D2-D3)/(D2+D3) - 0.37 D2/D1 - 0.5 sig(0.04 (D2 - H))
    assert aos_activation_corrected(*BAR) == pytest.approx(1 - 0 - 0.37 * 30 / 200 - 0.5 * _sig(-4.8), abs=1e-12)
    assert aos_activation_corrected(*PLATE) == pytest.approx(
        1 - 190 / 210 - 0.37 * 1.0 - 0.5 * _sig(0.04 * 50), abs=1e-12
    )
    # for a cube the relabelling changes nothing
    assert aos_activation_corrected(*CUBE) == pytest.approx(aos_activation(*CUBE), abs=1e-12)


def test_hand_opening_parameter_moves_the_sigmoid():
    assert HAND_OPENING_MM == 150.0
    # D3 = H puts the SOS sigmoid at its midpoint
    assert sos_activation(300, 300, 80, hand_opening_mm=80) == pytest.approx(1 - 0.03 * 80 / 600 - 0.25)
    assert sos_activation(300, 300, 80, hand_opening_mm=80) < sos_activation(300, 300, 80)


# ---- order invariance and vectorisation ------------------------------------------------------


@pytest.mark.parametrize("fn", [sos_activation, aos_activation, aos_activation_corrected])
def test_order_of_dimensions_does_not_matter(fn):
    dims = (120.0, 45.0, 80.0)
    values = {round(fn(*p), 12) for p in itertools.permutations(dims)}
    assert len(values) == 1
    assert fn(np.array(dims)) == pytest.approx(fn(*dims))


@pytest.mark.parametrize("fn", [sos_activation, aos_activation, aos_activation_corrected])
def test_vectorised_matches_scalar(fn):
    g = np.random.default_rng(3)
    dims = g.uniform(5, 400, size=(50, 3))
    vec = fn(dims)
    assert vec.shape == (50,)
    assert np.allclose(vec, [fn(*row) for row in dims])
    vec2 = fn(dims[:, 0], dims[:, 1], dims[:, 2])
    assert np.array_equal(vec, vec2)


def test_sort_dimensions_descending():
    d1, d2, d3 = sort_dimensions(np.array([[1.0, 3.0, 2.0], [5.0, 4.0, 6.0]]))
    assert np.array_equal(d1, [3, 6]) and np.array_equal(d2, [2, 5]) and np.array_equal(d3, [1, 4])


# ---- bad input --------------------------------------------------------------------------------


@pytest.mark.parametrize("fn", [sos_activation, aos_activation, aos_activation_corrected])
@pytest.mark.parametrize("bad", [(0.1, -0.2, 0.3), (0.0, 10.0, 10.0), (np.nan, 1.0, 2.0), (np.inf, 1.0, 2.0)])
def test_bad_dimensions_raise(fn, bad):
    with pytest.raises(ValueError, match="positive and finite"):
        fn(*bad)


def test_bad_dimension_message_names_the_values():
    with pytest.raises(ValueError, match=r"\(0.1, -0.2, 0.3\)"):
        sos_activation(0.1, -0.2, 0.3)


def test_bad_shapes_and_parameters_raise():
    with pytest.raises(ValueError, match="three values"):
        sos_activation(np.ones((4, 2)))
    with pytest.raises(ValueError, match="three values"):
        sos_activation(1.0, 2.0)
    with pytest.raises(ValueError, match="hand opening"):
        sos_activation(10, 10, 10, hand_opening_mm=0)
    with pytest.raises(ValueError, match="aos must be"):
        cip_activations(10, 10, 10, aos="fixed")


# ---- trends on grids ---------------------------------------------------------------------------


def _grid():
    d = np.geomspace(5, 400, 30)
    return np.stack(np.meshgrid(d, d, d, indexing="ij"), axis=-1).reshape(-1, 3)


def test_sos_flatter_is_higher_on_a_grid():
    """Thinning a box (smaller D3 at the same D1, D2) always raises SOS (eq. 8.1)."""
    d = np.geomspace(5, 400, 40)
    D1, D2, D3 = np.meshgrid(d, d, d, indexing="ij")
    keep = (D1 >= D2) & (D2 >= D3)
    r = sos_activation(D1, D2, D3)
    r[~keep] = np.nan
    step = np.diff(r, axis=2)  # along increasing D3
    assert np.all(step[np.isfinite(step)] < 0)


def test_sos_square_face_is_higher_on_a_grid():
    """At fixed D1 and D3, SOS rises as the large face becomes square (D2 -> D1)."""
    d = np.geomspace(5, 400, 40)
    D1, D2, D3 = np.meshgrid(d, d, d, indexing="ij")
    r = sos_activation(D1, D2, D3)
    r[~((D1 >= D2) & (D2 >= D3))] = np.nan
    step = np.diff(r, axis=1)
    assert np.all(step[np.isfinite(step)] > 0)


def test_sos_orders_plate_cube_bar():
    assert sos_activation(*PLATE) > sos_activation(*CUBE) > sos_activation(*BAR)


def test_printed_aos_contradicts_its_description():
    """Eq. 8.2 as printed ranks a cube above a bar: it peaks at a cube, falls with elongation."""
    assert aos_activation(*BAR) < aos_activation(*CUBE)
    dims = _grid()
    r = aos_activation(dims)
    assert r.max() <= 1 - 0.37 + 1e-12
    # stretching D1 at a fixed cross-section lowers the printed AOS
    d1 = np.linspace(30, 400, 50)
    assert np.all(np.diff(aos_activation(d1, 30.0, 30.0)) < 0)


def test_corrected_aos_follows_the_neurophysiology():
    """AOS prefers long thin objects: bar > cube > plate, and longer is better at a fixed section."""
    assert aos_activation_corrected(*BAR) > aos_activation_corrected(*CUBE) > aos_activation_corrected(*PLATE)
    d1 = np.linspace(30, 400, 50)
    assert np.all(np.diff(aos_activation_corrected(d1, 30.0, 30.0)) > 0)
    # a rounder (squarer) cross-section raises it at fixed D1, D2
    d3 = np.linspace(5, 60, 30)
    assert np.all(np.diff(aos_activation_corrected(200.0, 60.0, d3)) > 0)


def test_alternative_repairs_fail():
    """The two simpler repairs considered in the module docstring do not fix the ordering."""
    D1, D2, D3 = BAR
    only_ratio_flipped = 1 - (D1 - D2) / (D1 + D2) - 0.37 * D3 / D1 - 0.5 * _sig(0.04 * (D1 - 150))
    assert only_ratio_flipped < aos_activation(*CUBE)
    # reading the printed formula with ascending dimensions makes a thin plate the best AOS object
    a1, a2, a3 = sorted(PLATE)
    ascending_plate = 1 - (a1 - a2) / (a1 + a2) - 0.37 * a1 / a3 - 0.5 * _sig(0.04 * (a1 - 150))
    b1, b2, b3 = sorted(BAR)
    ascending_bar = 1 - (b1 - b2) / (b1 + b2) - 0.37 * b1 / b3 - 0.5 * _sig(0.04 * (b1 - 150))
    assert ascending_plate > ascending_bar


def test_ranges_are_bounded_for_sos_and_corrected_aos():
    dims = _grid()
    s = sos_activation(dims)
    a = aos_activation_corrected(dims)
    assert s.min() > -0.515 and s.max() <= 1.0
    assert a.min() > -0.87 and a.max() <= 1.0
    assert aos_activation(dims).min() < -20  # the printed D1/D3 term is unbounded


def test_cip_activations_pairs():
    s, a = cip_activations(*BAR)
    assert s == sos_activation(*BAR) and a == aos_activation_corrected(*BAR)
    s, a = cip_activations(*BAR, aos="printed")
    assert a == aos_activation(*BAR)


def test_activation_spread_is_seeded_and_scales_with_noise():
    from recoglib.dorsal.cip import activation_spread

    s0, a0 = activation_spread(BAR, 0.0, n=10, seed=1)
    assert np.allclose(s0, sos_activation(*BAR)) and np.allclose(a0, aos_activation_corrected(*BAR))
    s1, a1 = activation_spread(BAR, 0.02, n=500, seed=1)
    s1b, a1b = activation_spread(BAR, 0.02, n=500, seed=1)
    assert np.array_equal(s1, s1b) and np.array_equal(a1, a1b)
    s2, a2 = activation_spread(BAR, 0.06, n=500, seed=1)
    assert s2.std() > 2 * s1.std() and a2.std() > 2 * a1.std()
    with pytest.raises(ValueError, match="rel_sigma"):
        activation_spread(BAR, -0.1)


def test_metres_passed_for_millimetres_are_refused():
    with pytest.raises(ValueError, match=r"largest is 0.21 mm.*0.21 m is 210 mm"):
        cip_activations(0.21, 0.15, 0.03)
    with pytest.raises(ValueError, match="in millimetres"):
        cip_activations(np.array([[210.0, 150.0, 30.0], [0.2, 0.1, 0.05]]))
    s, a = cip_activations(210.0, 150.0, 30.0)
    assert np.isfinite(s) and np.isfinite(a)


def test_grid_differences_follow_the_response_on_ordered_boxes():
    from recoglib.dorsal.cip import grid_differences

    d = np.array([10.0, 20.0, 40.0])
    longer = grid_differences(lambda D1, D2, D3: D1 / D3, d, axis=0)
    # pairs along D1 ordered at the shorter end: (10, 10, 10) -> 20, and three (D2, D3) under 20 -> 40
    assert longer.size == 4 and np.all(longer > 0)
    assert np.all(grid_differences(lambda D1, D2, D3: D1 / D3, d, axis=2) < 0)
    with pytest.raises(ValueError, match="increasing"):
        grid_differences(sos_activation, [20.0, 10.0], axis=0)
    with pytest.raises(ValueError, match="axis"):
        grid_differences(sos_activation, d, axis=3)
