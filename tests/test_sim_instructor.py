"""The instructor's arm (recoglib.sim.instructor): URDF, analytic pointing, the observed ray."""

import numpy as np
import pybullet as p
import pytest

from recoglib.sim.instructor import Instructor, InstructorSpec, instructor_urdf


@pytest.fixture
def client():
    c = p.connect(p.DIRECT)
    yield c
    p.disconnect(physicsClientId=c)


def _angle_deg(a, b):
    return float(np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))))


def test_urdf_names_the_links_and_joints():
    text = instructor_urdf()
    for name in ("shoulder_yaw", "shoulder_pitch", "elbow", "fingertip", "finger", "hand", "forearm", "upper_arm"):
        assert f'name="{name}"' in text


@pytest.mark.parametrize("target", [(0.64, 0.12, 0.20), (0.75, -0.15, 0.32), (0.70, 0.0, 0.17)])
def test_pointing_ray_passes_through_the_target_with_the_fingertip_short_of_it(client, target):
    arm = Instructor(client)
    arm.point_at(target)
    origin, direction = arm.pointing_ray()
    v = np.asarray(target) - origin
    t = v @ direction
    assert np.linalg.norm(v - t * direction) < 1e-3  # the ray hits the target
    assert t == pytest.approx(arm.spec.standoff, abs=1e-3)  # fingertip standoff short of it
    s, e, w, f = arm.joints()
    assert np.linalg.norm(e - s) == pytest.approx(arm.spec.upper_arm, abs=1e-6)
    assert np.linalg.norm(f - e) == pytest.approx(arm.spec.reach, abs=1e-6)
    assert e[2] < s[2]  # elbow below the shoulder (elbow-down solution)


def test_angular_error_turns_the_ray_by_about_that_angle_and_is_seeded(client):
    arm = Instructor(client)
    target = np.array([0.66, 0.10, 0.22])
    angles = []
    for seed in range(5):
        arm.point_at(target, angle_error_deg=3.0, seed=seed)
        _, elbow, _, _ = arm.joints()
        angles.append(_angle_deg(arm.pointing_ray()[1], target - elbow))
    assert all(1.5 < a < 4.5 for a in angles), angles
    arm.point_at(target, angle_error_deg=3.0, seed=1)
    again = arm.pointing_ray()[1]
    arm.point_at(target, angle_error_deg=3.0, seed=1)
    assert np.allclose(again, arm.pointing_ray()[1])


def test_retracted_arm_stays_behind_the_table(client):
    arm = Instructor(client)
    arm.retract()
    lo, hi = p.getAABB(arm.body, 4, physicsClientId=client)  # the finger link
    assert lo[0] > 1.05  # beyond the far edge of the rig's table (x = 1.05 m)


def test_bad_input(client):
    with pytest.raises(ValueError, match="upper_arm must be a length"):
        InstructorSpec(upper_arm=-0.3)
    with pytest.raises(ValueError, match="shoulder must be three finite numbers"):
        InstructorSpec(shoulder=(1.0, np.nan, 0.5))
    arm = Instructor(client)
    with pytest.raises(ValueError, match="target must be three finite numbers"):
        arm.point_at((0.6, 0.0))
    with pytest.raises(ValueError, match="angle_error_deg must be in"):
        arm.point_at((0.6, 0.0, 0.2), angle_error_deg=60)
