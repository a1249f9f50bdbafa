"""Grasp planning (finger sweep), object geometry, mass estimation and the seeded test objects."""

import numpy as np
import pytest

from recoglib.sim.grasp import (
    DENSITY_RANGE,
    ObjectGeometry,
    estimate_mass,
    plan_grasp,
    random_graspable_specs,
    tripod_centre_offset,
)
from recoglib.sim.hand import BH8_282, finger_points
from recoglib.sim.kinematics import transform

TABLE_Z = 0.15


def _upright(shape, extents, xy=(0.65, 0.0), yaw=0.0):
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return ObjectGeometry(shape, extents, transform(R, (xy[0], xy[1], TABLE_Z + extents[2] / 2)))


def test_geometry_support_and_contains():
    box = _upright("box", (0.06, 0.1, 0.08), yaw=np.radians(90))
    assert box.support((1, 0, 0)) == pytest.approx(0.05)  # turned 90 deg: its 0.1 m side along x
    assert box.support((0, 0, 1)) == pytest.approx(0.04)
    assert box.top_z == pytest.approx(TABLE_Z + 0.08)
    assert np.allclose(np.abs(box.narrow_axis()), [0, 1, 0], atol=1e-12)
    c = box.centre
    assert box.contains(c) and not box.contains(c + [0.0, 0.035, 0.0])
    cyl = _upright("cylinder", (0.06, 0.06, 0.1))
    assert cyl.contains(cyl.centre + [0.02, 0.02, 0.0]) and not cyl.contains(cyl.centre + [0.025, 0.025, 0.0])
    sph = _upright("sphere", (0.08, 0.08, 0.08))
    assert sph.support((0.3, -0.2, 0.9)) == pytest.approx(0.04)
    with pytest.raises(ValueError, match="extents must be three positive numbers"):
        ObjectGeometry("box", (0.1, 0.0, 0.1), np.eye(4))
    with pytest.raises(ValueError, match="shape must be one of"):
        ObjectGeometry("cone", (0.1, 0.1, 0.1), np.eye(4))


def test_top_grasp_of_a_box_closes_across_its_narrow_side():
    box = _upright("box", (0.05, 0.09, 0.08), yaw=np.radians(30))
    plan = plan_grasp(box, TABLE_Z)
    assert plan.kind == "top" and plan.feasible and plan.spread == 0.0
    assert np.allclose(plan.approach, [0, 0, -1])
    assert abs(plan.closing @ box.narrow_axis()) == pytest.approx(1.0)
    R = plan.T_world_palm[:3, :3]
    assert np.allclose(R.T @ R, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
    assert np.allclose(R[:, 2], plan.approach) and np.allclose(R[:, 1], plan.closing)
    # the camera side of the palm (x) faces the robot
    assert R[:, 0] @ np.array([0.65, 0.0, 0.0]) < 0
    # the open hand is clear of the top face; the fingers meet the sides above the centre
    finger_plane = plan.T_world_palm[2, 3] - BH8_282.palm_length
    assert finger_plane > box.top_z + 0.6 * BH8_282.finger_thickness
    assert len(plan.contact_deg) == 3 and all(0 < a < 140 for a in plan.contact_deg)
    assert np.allclose(plan.T_world_pregrasp[:3, 3] - plan.T_world_palm[:3, 3], [0, 0, plan.pregrasp_distance])


def test_round_objects_get_a_tripod_centred_on_their_axis():
    cyl = _upright("cylinder", (0.07, 0.07, 0.1))
    plan = plan_grasp(cyl, TABLE_Z)
    assert np.degrees(plan.spread) == pytest.approx(60.0)
    y_c = tripod_centre_offset(plan.spread)
    assert y_c == pytest.approx(-0.025 / np.tan(np.radians(60)))
    palm_xy_of_axis = (np.linalg.inv(plan.T_world_palm) @ np.append(cyl.centre, 1.0))[:2]
    assert np.allclose(palm_xy_of_axis, [0.0, y_c], atol=1e-9)


def test_tall_objects_are_taken_from_the_side():
    tall = _upright("box", (0.06, 0.07, 0.25))
    plan = plan_grasp(tall, TABLE_Z)
    assert plan.kind == "side" and plan.spread == 0.0
    assert np.allclose(plan.approach, [1, 0, 0])
    assert plan.T_world_palm[:3, 0] @ [0, 0, 1] > 0.99  # camera side up, away from the table


@pytest.mark.parametrize(
    "shape, extents, approach",
    [
        ("box", (0.06, 0.07, 0.25), None),  # side
        ("cylinder", (0.07, 0.07, 0.26), (0.7, 0.3, -0.7)),  # a bottle from 45 deg above
        ("cylinder", (0.07, 0.07, 0.1), None),  # top, a tripod off the palm axis
    ],
)
def test_a_turned_plan_is_the_hand_turned_180_deg_about_the_approach(shape, extents, approach):
    g = _upright(shape, extents, yaw=0.4)
    plan = plan_grasp(g, TABLE_Z, approach=approach)
    turned = plan_grasp(g, TABLE_Z, approach=approach, turned=True)
    assert not plan.turned and turned.turned
    assert np.allclose(turned.closing, -plan.closing) and np.allclose(turned.approach, plan.approach)
    assert turned.standoff == plan.standoff and turned.spread == plan.spread
    # the palm pose turned 180 deg about the approach line through the object's centre
    a, c = plan.approach, g.centre
    half_turn = 2 * np.outer(a, a) - np.eye(3)
    for T, T_turned in ((plan.T_world_palm, turned.T_world_palm), (plan.T_world_pregrasp, turned.T_world_pregrasp)):
        assert np.allclose(T_turned[:3, :3], half_turn @ T[:3, :3])
        assert np.allclose(T_turned[:3, 3], c + half_turn @ (T[:3, 3] - c))
    if plan.kind == "side":  # the camera side of the palm (x) down instead of up
        assert turned.T_world_palm[:3, 0] @ [0, 0, 1] < -0.99


def test_a_too_big_object_has_no_feasible_plan():
    big = _upright("box", (0.3, 0.3, 0.1))
    plan = plan_grasp(big, TABLE_Z)
    assert not plan.feasible
    assert "no stand-off passed the finger sweep" in plan.note


def test_plan_input_checks():
    box = _upright("box", (0.05, 0.09, 0.08))
    with pytest.raises(ValueError, match="approach must be None"):
        plan_grasp(box, TABLE_Z, approach="under")
    with pytest.raises(ValueError, match="points upward"):
        plan_grasp(box, TABLE_Z, approach=(0.0, 0.2, 1.0))
    with pytest.raises(ValueError, match="not all zero"):
        plan_grasp(box, TABLE_Z, approach=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="spread must be within"):
        plan_grasp(box, TABLE_Z, spread=np.radians(200))
    for bad in (1, "yes", None, np.True_):
        with pytest.raises(ValueError, match="turned must be a bool"):
            plan_grasp(box, TABLE_Z, turned=bad)


def test_finger_points_follow_the_kinematics():
    angles = np.radians([0.0, 90.0])
    pts = finger_points(BH8_282, 0.0, angles, distal=np.zeros(2), samples=2)
    assert pts.shape == (2, 3, 12, 3)
    # point order: proximal then distal link; centre line, inner face, outer face; joint to tip
    # flat and straight: F3's tip lies 50 + 70 + 50 mm from the palm centre along -y
    assert np.allclose(pts[0, 2, 7], [0.0, -0.17, BH8_282.palm_length], atol=1e-12)
    # the inner face is the side facing the palm normal while the finger is flat
    assert np.allclose(pts[0, 2, 9], [0.0, -0.17, BH8_282.palm_length + BH8_282.finger_thickness / 2], atol=1e-12)
    # proximal at 90 deg: the finger points along the palm normal, 120 mm out of the base plane
    assert np.allclose(pts[1, 2, 7], [0.0, -0.05, BH8_282.palm_length + 0.12], atol=1e-12)


def test_estimate_mass():
    g = np.array([0.0, 0.0, 1.0])
    rng = np.random.default_rng(0)
    w = np.zeros((200, 6))
    w[:, 2] = 0.7 * 9.81 + rng.normal(0, 0.05, 200)
    m, se = estimate_mass(w, g)
    assert m == pytest.approx(0.7, abs=3 * se + 1e-3)
    assert 0 < se < 0.01
    with pytest.raises(ValueError, match="shape"):
        estimate_mass(np.zeros((5, 3)), g)
    with pytest.raises(ValueError, match="unit 3-vector"):
        estimate_mass(w, [0.0, 0.0, 2.0])


def test_random_graspable_specs_are_seeded_and_plausible():
    a = random_graspable_specs(12, seed=3)
    b = random_graspable_specs(12, seed=3)
    assert [s.to_dict() for s in a] == [s.to_dict() for s in b]
    assert [s.shape for s in a[:3]] == ["box", "cylinder", "sphere"]
    for s in a:
        assert 0.1 <= s.true_mass <= 2.0
        assert DENSITY_RANGE[0] <= s.true_mass / s.volume <= DENSITY_RANGE[1]
        if s.shape == "box":
            assert s.size[0] <= s.size[1]
    assert [s.true_mass for s in random_graspable_specs(3, seed=4)] != [s.true_mass for s in a[:3]]
    with pytest.raises(ValueError, match="count"):
        random_graspable_specs(0)
    with pytest.raises(ValueError, match="mass_range"):
        random_graspable_specs(2, mass_range=(2.0, 1.0))


# ----------------------------------------------------------------------------------------- outcome
from recoglib.sim.grasp import (  # noqa: E402
    DEFAULT_TIMING,
    GraspChecks,
    GraspRefused,
    HoldObservation,
    WeighTiming,
    check_graspable,
    grasp_outcome,
    grip_capacity,
    hand_opening,
)

HELD = HoldObservation(
    lift=0.1,
    rise=0.099,
    finger_contacts=3,
    fingers_stopped=3,
    on_table=False,
    robot_on_scene=(),
    arm_links=(),
    slip=0.0004,
    mass=0.18,
)


@pytest.mark.parametrize(
    "change, code",
    [
        ({}, None),
        ({"finger_contacts": 0, "fingers_stopped": 0}, "empty_grasp"),
        ({"rise": 0.02}, "not_lifted"),
        ({"on_table": True}, "still_on_table"),
        ({"robot_on_scene": ("f3_distal",)}, "robot_on_scene"),
        ({"arm_links": ("link6",)}, "leans_on_arm"),
        ({"slip": 0.006}, "slipping"),
        ({"finger_contacts": 1}, "one_finger"),
        ({"mass": 0.004}, "no_load"),
        ({"others_lifted": ("box_b",)}, "second_body_lifted"),
    ],
)
def test_grasp_outcome_is_a_pure_decision(change, code):
    import dataclasses

    f = grasp_outcome(dataclasses.replace(HELD, **change))
    assert (f is None) if code is None else (f.code == code and f.message)


def test_grasp_checks_are_parameters():
    slipping = HoldObservation(**{**HELD.__dict__, "slip": 0.006})
    assert grasp_outcome(slipping, GraspChecks(slip_limit=0.01)) is None
    assert grasp_outcome(HoldObservation(**{**HELD.__dict__, "rise": 0.04}), GraspChecks(min_rise_fraction=0.3)) is None
    with pytest.raises(ValueError, match="min_fingers"):
        GraspChecks(min_fingers=4)
    f = grasp_outcome(HoldObservation(**{**HELD.__dict__, "rise": 0.0}))
    assert f.details == {"rise_m": 0.0, "lift_m": 0.1} and "rose 0 mm of the 100 mm" in f.message


def test_weigh_timing_is_a_checked_parameter():
    assert DEFAULT_TIMING == WeighTiming(settle=1.0, window=0.5, max_settle=2.0)
    assert WeighTiming(settle=0.0, max_settle=0.0).window == 0.5
    for bad, name in [
        ({"settle": -0.1}, "settle"),
        ({"window": 0.0}, "window"),
        ({"max_settle": float("nan")}, "max_settle"),
    ]:
        with pytest.raises(ValueError, match=name):
            WeighTiming(**bad)
    with pytest.raises(ValueError, match="window must be a number"):
        WeighTiming(window="0.5")


def test_planner_refuses_what_the_hand_cannot_take():
    assert hand_opening() == pytest.approx(0.34)
    assert grip_capacity(1.0) == pytest.approx(1.2 * 3 * 2.5 / 0.07 / 9.81, rel=1e-3)
    wide = _upright("box", (0.40, 0.45, 0.08))
    with pytest.raises(GraspRefused) as info:
        plan_grasp(wide, TABLE_Z)
    assert info.value.code == "too_wide" and "400 mm wide" in str(info.value)
    small = _upright("box", (0.05, 0.06, 0.06))
    with pytest.raises(GraspRefused) as info:
        plan_grasp(small, TABLE_Z, mass=5000.0, friction=1.0)
    assert info.value.code == "too_heavy" and "5000.00 kg" in str(info.value)
    assert plan_grasp(small, TABLE_Z, mass=0.5, friction=1.0).feasible
    slippery = grip_capacity(0.05)
    with pytest.raises(GraspRefused, match="too_heavy|grip"):
        check_graspable(small, np.array([1.0, 0.0, 0.0]), mass=1.2 * slippery, friction=0.05)
