"""PA10-7C kinematics: DH chain, URDF agreement, Jacobian, inverse kinematics, reach limits."""

import numpy as np
import pybullet as p
import pytest

from recoglib.sim import urdf
from recoglib.sim.hand import BH8_282
from recoglib.sim.kinematics import (
    PA10,
    DHChain,
    ReachError,
    check_reach,
    pose_error,
    reach_limits,
    rotation_vectors,
    shoulder_position,
    transform,
    wrist_centre,
)


@pytest.fixture(scope="module")
def robot():
    client = p.connect(p.DIRECT)
    body = p.loadURDF(
        str(urdf.URDF_PATH), useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client
    )
    joints = {
        p.getJointInfo(body, j, physicsClientId=client)[1].decode(): j
        for j in range(p.getNumJoints(body, physicsClientId=client))
    }
    yield client, body, joints
    p.disconnect(client)


def _link_pose(client, body, j):
    st = p.getLinkState(body, j, computeForwardKinematics=True, physicsClientId=client)
    return transform(np.asarray(p.getMatrixFromQuaternion(st[5])).reshape(3, 3), st[4])


def test_committed_urdf_is_the_generators_output():
    assert urdf.URDF_PATH.read_text() == urdf.generate()


def test_dh_table_values():
    assert np.allclose(np.degrees(PA10.alpha), [-90, 90, -90, 90, -90, 90, 0])
    assert np.allclose(PA10.d, [0.315, 0, 0.45, 0, 0.5, 0, 0.08])
    assert np.allclose(PA10.a, 0)
    assert np.allclose(np.degrees(PA10.upper), [177, 94, 174, 137, 255, 165, 255])
    assert np.allclose(PA10.lower, -PA10.upper)
    # all angles zero: the arm points straight up, flange at 0.315 + 0.45 + 0.5 + 0.08 m
    T = PA10.forward(np.zeros(7))
    assert np.allclose(T[:3, 3], [0, 0, 1.345])
    assert np.allclose(T[:3, 2], [0, 0, 1])


def test_urdf_forward_kinematics_matches_dh_at_50_configurations(robot):
    client, body, joints = robot
    qs = PA10.random_configurations(50, seed=7)
    frames = PA10.frames(qs)
    worst_pos = worst_rot = 0.0
    for q, F in zip(qs, frames):
        for name, v in zip(PA10.names, q):
            p.resetJointState(body, joints[name], float(v), physicsClientId=client)
        for k, name in enumerate(PA10.names):
            # URDF link k+1 = DH frame k turned by q_{k+1} about its z axis
            T_urdf = _link_pose(client, body, joints[name])
            c, s = np.cos(q[k]), np.sin(q[k])
            T_dh = F[k] @ transform(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]))
            dp, da = pose_error(T_urdf, T_dh)
            worst_pos, worst_rot = max(worst_pos, dp), max(worst_rot, da)
        dp, da = pose_error(_link_pose(client, body, joints["flange_mount"]), F[7])
        worst_pos, worst_rot = max(worst_pos, dp), max(worst_rot, da)
    assert worst_pos < 1e-3
    assert np.degrees(worst_rot) < 0.05


def test_urdf_tool_frames_match_the_mounts(robot):
    client, body, joints = robot
    q = PA10.random_configurations(1, seed=3)[0]
    for name, v in zip(PA10.names, q):
        p.resetJointState(body, joints[name], float(v), physicsClientId=client)
    T_flange = PA10.forward(q)
    for joint, T_tool in (
        ("camera_mount", urdf.CAMERA_MOUNT.T_flange_cam),
        ("ft_sensor_joint", urdf.WRIST_FT.T_flange_sensor),
    ):
        dp, da = pose_error(_link_pose(client, body, joints[joint]), T_flange @ T_tool)
        assert dp < 1e-6 and da < 1e-6


def test_masses(robot):
    client, body, joints = robot
    masses = {
        p.getJointInfo(body, j, physicsClientId=client)[12].decode(): p.getDynamicsInfo(
            body, j, physicsClientId=client
        )[0]
        for j in range(p.getNumJoints(body, physicsClientId=client))
    }
    arm = urdf.BASE.mass + sum(masses[f"link{k}"] for k in range(1, 8))
    hand = masses["palm"] + sum(v for k, v in masses.items() if k[:3] in ("f1_", "f2_", "f3_"))
    assert arm == pytest.approx(34.0, abs=1.0)
    assert hand == pytest.approx(0.98, abs=1e-9) and BH8_282.mass == pytest.approx(0.98)


def test_jacobian_matches_finite_differences():
    q = PA10.random_configurations(1, seed=11)[0]
    tool = transform(None, (0.05, -0.02, 0.1))
    J = PA10.jacobian(q, tool)
    h = 1e-6
    T0 = PA10.forward(q, tool)
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = h
        T1 = PA10.forward(q + dq, tool)
        v = (T1[:3, 3] - T0[:3, 3]) / h
        W = (T1[:3, :3] @ T0[:3, :3].T - np.eye(3)) / h
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        assert np.allclose(J[:3, j], v, atol=1e-5)
        assert np.allclose(J[3:, j], w, atol=1e-5)


def test_batched_forward_equals_single():
    qs = PA10.random_configurations(5, seed=2)
    Tb = PA10.forward(qs)
    for q, T in zip(qs, Tb):
        assert np.allclose(PA10.forward(q), T)


def test_ik_reaches_random_reachable_poses():
    qs = PA10.random_configurations(20, seed=5, margin=np.radians(10))
    tool = urdf.CAMERA_MOUNT.T_flange_cam
    for i, q in enumerate(qs):
        target = PA10.forward(q, tool)
        res = PA10.ik(target, tool=tool, seed=i)
        best = res[0]
        assert best.converged, f"pose {i} not reached: {best.position_error:.4f} m"
        dp, da = pose_error(PA10.forward(best.q, tool), target)
        assert dp < 5e-3 and np.degrees(da) < 2.0
        assert np.all(best.q >= PA10.lower - 1e-9) and np.all(best.q <= PA10.upper + 1e-9)


def test_ik_is_deterministic():
    target = PA10.forward(np.radians([10, 30, -20, 80, 10, 40, 5]))
    a = PA10.ik(target, seed=4)[0].q
    b = PA10.ik(target, seed=4)[0].q
    assert np.array_equal(a, b)


def test_ik_reports_failure_for_unreachable_pose():
    target = transform(None, (1.5, 0.0, 0.3))  # 1.5 m away: beyond the 1.03 m arm
    res = PA10.ik(target, seed=0, restarts=3)
    assert not any(r.converged for r in res)
    assert res[0].position_error > 0.3


def test_reach_limits_and_messages():
    lo, hi = reach_limits()
    assert hi == pytest.approx(0.95)
    assert lo == pytest.approx(np.sqrt(0.45**2 + 0.5**2 + 2 * 0.45 * 0.5 * np.cos(np.radians(137))))
    assert np.allclose(shoulder_position(), [0, 0, 0.315])
    far = transform(None, (1.2, 0.0, 0.4))
    with pytest.raises(ReachError, match=r"beyond the arm's 0.950 m reach"):
        check_reach(far)
    near = transform(None, (0.05, 0.0, 0.395))
    with pytest.raises(ReachError, match=r"closer than the 0.351 m"):
        check_reach(near)
    ok = PA10.forward(np.radians([0, 30, 0, 60, 0, 90, 0]))
    r = check_reach(ok)
    assert r == pytest.approx(np.linalg.norm(wrist_centre(ok) - shoulder_position()))
    assert issubclass(ReachError, ValueError)


def test_joint_limit_check_names_the_joint():
    q = np.zeros(7)
    q[3] = np.radians(140)
    with pytest.raises(ValueError, match=r"joint E1 command 140.00 deg is outside its limits \[-137, 137\] deg"):
        PA10.check_limits(q)
    PA10.check_limits(np.zeros(7))


def test_bad_input():
    with pytest.raises(ValueError, match="shape"):
        PA10.forward(np.zeros(6))
    with pytest.raises(ValueError, match="finite"):
        PA10.forward(np.full(7, np.nan))
    with pytest.raises(ValueError, match="4x4"):
        PA10.ik(np.eye(3))
    with pytest.raises(ValueError, match="proper rotation"):
        PA10.ik(np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="lower joint limit"):
        DHChain([0], [0], [0], [1.0], [0.0], ["J"])
    with pytest.raises(ValueError, match="count"):
        PA10.random_configurations(0)


def test_rotation_vectors_are_scipys_floats():
    from scipy.spatial.transform import Rotation

    g = np.random.default_rng(0)
    R = Rotation.random(2000, random_state=1).as_matrix()
    small = Rotation.from_rotvec(g.normal(0, 1e-4, (2000, 3))).as_matrix()
    # the IK loop's kind of input, R_d @ T^T near the identity; and arbitrary rotations
    for M in (R @ small @ np.swapaxes(R, 1, 2), R, np.eye(3)[None]):
        assert np.array_equal(rotation_vectors(M), Rotation.from_matrix(M).as_rotvec())
    # not orthogonal: scipy orthogonalises first, and so the same answer
    skewed = R[:5] * np.array([1.0, 1.0 + 1e-6, 1.0])
    assert np.array_equal(rotation_vectors(skewed), Rotation.from_matrix(skewed).as_rotvec())
    with pytest.raises(ValueError, match="determinant"):
        rotation_vectors(-R[:3])
    with pytest.raises(ValueError, match=r"R must be a stack of 3 x 3 matrices"):
        rotation_vectors(R[0])


def test_jacobian_cross_products_are_numpys():
    q = PA10.random_configurations(50, seed=2)
    F = PA10.frames(q)
    z, o, p_tool = F[:, :-1, :3, 2], F[:, :-1, :3, 3], F[:, -1, :3, 3]
    J = PA10.jacobian(q)
    assert np.array_equal(J[:, :3], np.cross(z, p_tool[:, None, :] - o).transpose(0, 2, 1))
    assert np.array_equal(J[:, 3:], z.transpose(0, 2, 1))
