"""Kinematics of the Mitsubishi PA10-7C arm: the DH chain, its Jacobian and inverse kinematics.

The PA10-7C is a 7-DOF anthropomorphic arm (joints S1, S2, S3 at the shoulder, E1, E2 at the
elbow, W1, W2 at the wrist) with a spherical-like shoulder and wrist. Its published kinematics
are a standard Denavit-Hartenberg chain with all link lengths ``a_i = 0`` and the offsets along
the joint axes below (the manufacturer's DH table, as used throughout the PA10 literature):

=====  =========  =======  =======  =============
joint  alpha/deg  a / m    d / m    limits / deg
=====  =========  =======  =======  =============
S1       -90       0        0.315    +-177
S2        90       0        0        +-94
S3       -90       0        0.450    +-174
E1        90       0        0        +-137
E2       -90       0        0.500    +-255
W1        90       0        0        +-165
W2         0       0        0.080    +-255
=====  =========  =======  =======  =============

Frame conventions. Frame 0 is the robot base: origin on the floor at the centre of the base,
``z`` up (the world frame, since the base stands at the world origin). Standard DH: frame ``i``
follows from frame ``i-1`` by ``Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, and joint ``i``
turns about ``z_{i-1}``. With every angle zero the arm points straight up. Frame 7 is the
*flange*, 0.08 m beyond the wrist centre along the W2 axis; tools (the force-torque sensor, the
hand, the camera) are described by fixed transforms ``T_flange_tool``.

Units: metres and radians. Every function accepts a single configuration ``(7,)`` or a batch
``(N, 7)``; batches are evaluated with one set of numpy operations.

Inverse kinematics is damped least squares on the geometric Jacobian, with the joint limits
enforced by clipping, a null-space pull toward a rest posture (which keeps the redundant elbow
in a predictable place) and restarts from seeded random configurations; all starts run together
as one batch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

import recoglib
from recoglib.failures import MeasurementError, register_codes
from recoglib.geometry import check_pose as _check_pose
from recoglib.geometry import pose_error, transform

__all__ = [
    "DHChain",
    "IKResult",
    "PA10",
    "PA10_JOINT_NAMES",
    "REACH_FAILURES",
    "ReachError",
    "check_reach",
    "pose_error",
    "reach_limits",
    "rotation_vectors",
    "shoulder_position",
    "wrist_centre",
    "transform",
]

PA10_JOINT_NAMES = ("S1", "S2", "S3", "E1", "E2", "W1", "W2")


#: Reason code of a pose the arm cannot take (see :mod:`recoglib.failures`); the grasp domain
#: (:data:`recoglib.sim.grasp.GRASP_FAILURES`) reports an unreachable grasp with it too.
REACH_FAILURES = register_codes(
    "kinematics",
    {
        "out_of_reach": "the arm cannot take the pose, or the straight path to it, within its reach and joint "
        "limits without touching the scene",
    },
)


class ReachError(MeasurementError):
    """A pose the arm cannot reach (reason code ``"out_of_reach"`` of :data:`REACH_FAILURES`); the
    message says why (reach distance, joint limits or the scene bodies in the way). A measurement
    failure, not bad input; a :class:`~recoglib.failures.MeasurementError` (so also a ``ValueError``)."""

    domain = "kinematics"
    code = "out_of_reach"

    def __init__(self, message: str, **details) -> None:
        super().__init__(self.code, message, **details)


@dataclass(frozen=True)
class IKResult:
    """One inverse-kinematics solution.

    ``q`` are the joint angles (rad, DH convention); ``position_error`` (m) and ``angle_error``
    (rad) compare the reached tool pose with the requested one; ``converged`` says whether both
    are within the tolerances; ``at_limits`` names the joints lying within 0.5 deg of a limit.
    """

    q: np.ndarray
    position_error: float
    angle_error: float
    converged: bool
    at_limits: tuple[str, ...] = field(default=())

    @property
    def angle_error_deg(self) -> float:
        """``angle_error`` in degrees."""
        return float(np.degrees(self.angle_error))


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``np.cross(u, v)`` of 3-vectors along the last axis, without its axis bookkeeping (same floats)."""
    u0, u1, u2 = u[..., 0], u[..., 1], u[..., 2]
    v0, v1, v2 = v[..., 0], v[..., 1], v[..., 2]
    out = np.empty(np.broadcast_shapes(u.shape, v.shape))
    np.subtract(u1 * v2, u2 * v1, out=out[..., 0])
    np.subtract(u2 * v0, u0 * v2, out=out[..., 1])
    np.subtract(u0 * v1, u1 * v0, out=out[..., 2])
    return out


_EYE3 = np.eye(3)
_EYE4 = np.eye(4)
_EYE6 = np.eye(6)
#: scipy's orthogonality tolerance (``isclose(R R^T, I, atol=1e-12)``, rtol 1e-5 on the identity)
_ORTHOGONAL_ATOL = 1e-12 + 1e-5 * _EYE3
try:  # scipy's compiled conversions, behind Rotation.from_matrix and as_rotvec (scipy 1.17)
    from scipy.spatial.transform._rotation_cy import _from_matrix_orthogonal, as_rotvec
except ImportError:  # another scipy: the public route
    _from_matrix_orthogonal = as_rotvec = None


try:  # numpy's compiled solver behind np.linalg.solve, and the error handling it runs it under
    from numpy.linalg import _umath_linalg
    from numpy.linalg._linalg import _raise_linalgerror_singular
except ImportError:  # another numpy: the public route
    _umath_linalg = None
try:  # the einsum behind np.einsum (without optimize=), and the ufunc behind np.clip
    from numpy._core._multiarray_umath import c_einsum as _einsum
    from numpy._core.umath import clip as _clip
except ImportError:
    _einsum, _clip = np.einsum, np.clip


def _row_norms(x: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(x, axis=1)`` of a real 2-D array: the same operations, ``sqrt(sum(x * x))``."""
    return np.sqrt(np.add.reduce(x * x, axis=1))


def _solve_pair(a: np.ndarray, b1: np.ndarray, b2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.linalg.solve(a, b1), np.linalg.solve(a, b2)`` of float64 stacks (``b`` of shape (..., M, 1))."""
    if _umath_linalg is None:
        return np.linalg.solve(a, b1), np.linalg.solve(a, b2)
    with np.errstate(call=_raise_linalgerror_singular, invalid="call", over="ignore", divide="ignore", under="ignore"):
        return _umath_linalg.solve(a, b1, signature="dd->d"), _umath_linalg.solve(a, b2, signature="dd->d")


def rotation_vectors(R: np.ndarray) -> np.ndarray:
    """Rotation vectors of a stack of rotation matrices ``R`` (N, 3, 3): ``Rotation.from_matrix(R).as_rotvec()``.

    Markley's quaternion from a rotation matrix (F. L. Markley, "Unit quaternion from rotation
    matrix", J. Guid. Control Dyn. 31(2), 2008), then ``v = theta n``, computed by scipy's own
    compiled code without the per-call checks and wrapping of ``Rotation`` (the IK loop converts 14
    matrices 300 times a solve, and the checks cost seven times the conversion). The check kept is
    scipy's: a matrix not orthogonal to ``1e-12`` (``isclose(R R^T, I, atol=1e-12)``) or with a
    determinant <= 0 sends the whole stack through ``Rotation`` (which orthogonalises, or raises),
    so the floats are scipy's in every case (tests/test_kinematics.py compares them).
    """
    m = np.asarray(R, dtype=float)
    if m.ndim != 3 or m.shape[1:] != (3, 3):
        raise ValueError(f"R must be a stack of 3 x 3 matrices, shape (N, 3, 3), got shape {m.shape}")
    return _rotation_vectors(m)


def _rotation_vectors(m: np.ndarray) -> np.ndarray:
    # :func:`rotation_vectors` of a checked (N, 3, 3) float array (the IK loop's call), the same
    # operations with numpy's reductions called directly (np.all is logical_and.reduce)
    orthogonal = np.logical_and.reduce(np.abs(m @ np.swapaxes(m, 1, 2) - _EYE3) <= _ORTHOGONAL_ATOL, axis=None)
    det = np.linalg.det(m) if _umath_linalg is None else _umath_linalg.det(m, signature="d->d")
    if as_rotvec is None or not orthogonal or not np.logical_and.reduce(det > 0, axis=None):
        return Rotation.from_matrix(m).as_rotvec()
    return np.asarray(as_rotvec(_from_matrix_orthogonal(m)))


class DHChain:
    """A serial revolute chain in standard Denavit-Hartenberg form.

    Parameters are arrays of length n: ``alpha`` (rad), ``a`` (m), ``d`` (m), joint ``lower`` and
    ``upper`` limits (rad) and joint ``names``. ``theta_offset`` (rad) is added to each joint
    variable. Frame 0 is the chain's base; ``frames(q)`` gives frames 0..n in the base frame.
    """

    def __init__(self, alpha, a, d, lower, upper, names, theta_offset=None):
        self.alpha = np.asarray(alpha, dtype=float)
        self.a = np.asarray(a, dtype=float)
        self.d = np.asarray(d, dtype=float)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.names = tuple(names)
        n = self.alpha.size
        self.theta_offset = np.zeros(n) if theta_offset is None else np.asarray(theta_offset, float)
        for arr, label in (
            (self.a, "a"),
            (self.d, "d"),
            (self.lower, "lower"),
            (self.upper, "upper"),
            (self.theta_offset, "theta_offset"),
        ):
            if arr.shape != (n,):
                raise ValueError(f"DH parameter {label} must have {n} entries, got shape {arr.shape}")
        if len(self.names) != n:
            raise ValueError(f"need {n} joint names, got {len(self.names)}")
        if np.any(self.lower >= self.upper):
            raise ValueError(f"every lower joint limit must be below the upper one, got {self.lower} / {self.upper}")
        self.n = n

    # ------------------------------------------------------------------ configuration checks
    def as_batch(self, q) -> tuple[np.ndarray, bool]:
        """``q`` as an ``(N, n)`` float array and whether the input was a single configuration."""
        q = np.asarray(q, dtype=float)
        single = q.ndim == 1
        qb = q[None, :] if single else q
        if qb.ndim != 2 or qb.shape[1] != self.n:
            raise ValueError(f"joint configuration must have shape ({self.n},) or (N, {self.n}), got {q.shape}")
        if not np.all(np.isfinite(qb)):
            raise ValueError(f"joint configuration must be finite, got {q}")
        return qb, single

    def check_limits(self, q, tolerance: float = 1e-9) -> None:
        """Raise ValueError naming the first joint of ``q`` (rad) outside its limits."""
        qb, _ = self.as_batch(q)
        low = qb < self.lower - tolerance
        high = qb > self.upper + tolerance
        bad = np.argwhere(low | high)
        if bad.size:
            row, j = bad[0]
            raise ValueError(
                f"joint {self.names[j]} command {np.degrees(qb[row, j]):.2f} deg is outside its limits "
                f"[{np.degrees(self.lower[j]):.0f}, {np.degrees(self.upper[j]):.0f}] deg"
            )

    def clip(self, q) -> np.ndarray:
        """``q`` (rad) clipped into the joint limits ``[lower, upper]``."""
        return np.clip(q, self.lower, self.upper)

    def random_configurations(self, count: int, seed=0, margin: float = 0.0) -> np.ndarray:
        """``count`` configurations uniform within the limits shrunk by ``margin`` (rad)."""
        if count < 1:
            raise ValueError(f"count must be at least 1, got {count}")
        g = recoglib.rng(seed)
        return g.uniform(self.lower + margin, self.upper - margin, size=(count, self.n))

    # ------------------------------------------------------------------ forward kinematics
    def link_transforms(self, q) -> np.ndarray:
        """The n DH link transforms ``A_i`` (frame i-1 to frame i), shape ``(N, n, 4, 4)``."""
        qb, _ = self.as_batch(q)
        return self._link_transforms(qb)

    def _link_transforms(self, qb: np.ndarray) -> np.ndarray:
        # ``qb`` checked by the caller: an (N, n) float array
        th = qb + self.theta_offset
        ct, st = np.cos(th), np.sin(th)
        ca, sa = self._cos_sin_alpha
        # the rows that do not depend on q (0 0 ... / sa ca d / 0 0 0 1) copied from a template
        A = np.empty((qb.shape[0], self.n, 4, 4))
        A[...] = self._link_template
        A[..., 0, 0] = ct
        A[..., 0, 1] = -st * ca
        A[..., 0, 2] = st * sa
        A[..., 0, 3] = self.a * ct
        A[..., 1, 0] = st
        A[..., 1, 1] = ct * ca
        A[..., 1, 2] = -ct * sa
        A[..., 1, 3] = self.a * st
        return A

    @property
    def _cos_sin_alpha(self) -> tuple[np.ndarray, np.ndarray]:
        # cos and sin of the twists, computed once (the same floats every time)
        cached = self.__dict__.get("_alpha_trig")
        if cached is None or cached[0] is not self.alpha:
            cached = self.__dict__["_alpha_trig"] = (self.alpha, np.cos(self.alpha), np.sin(self.alpha))
        return cached[1], cached[2]

    @property
    def _link_template(self) -> np.ndarray:
        # (n, 4, 4): zeros, row 2 = (0, sa, ca, d), row 3 = (0, 0, 0, 1), as _link_transforms had them
        cached = self.__dict__.get("_template")
        if cached is None or cached[0] is not self.alpha or cached[1] is not self.d:
            ca, sa = self._cos_sin_alpha
            A = np.zeros((self.n, 4, 4))
            A[:, 2, 1] = sa
            A[:, 2, 2] = ca
            A[:, 2, 3] = self.d
            A[:, 3, 3] = 1.0
            cached = self.__dict__["_template"] = (self.alpha, self.d, A)
        return cached[2]

    def frames(self, q) -> np.ndarray:
        """DH frames 0..n in the base frame: ``(n+1, 4, 4)`` for one configuration, else ``(N, n+1, 4, 4)``."""
        qb, single = self.as_batch(q)
        F = self._frames(qb)
        return F[0] if single else F

    def _frames(self, qb: np.ndarray) -> np.ndarray:
        # ``qb`` checked by the caller (the IK loop calls this 300 times a solve without re-checking).
        A = self._link_transforms(qb)
        F = np.empty((qb.shape[0], self.n + 1, 4, 4))
        F[:, 0] = _EYE4
        for i in range(self.n):
            F[:, i + 1] = F[:, i] @ A[:, i]
        return F

    def forward(self, q, tool=None) -> np.ndarray:
        """Pose of the tool (``T_flange_tool``, identity = the last DH frame) in the base frame."""
        qb, single = self.as_batch(q)
        T = self.frames(qb)[:, -1]
        if tool is not None:
            T = T @ _check_pose(tool, "tool transform")
        return T[0] if single else T

    def jacobian(self, q, tool=None) -> np.ndarray:
        """Geometric Jacobian of the tool point, base frame: rows (vx, vy, vz, wx, wy, wz), shape (6, n)."""
        qb, single = self.as_batch(q)
        F = self.frames(qb)
        T = F[:, -1] if tool is None else F[:, -1] @ _check_pose(tool, "tool transform")
        J = self._jacobian_from_frames(F, T[:, :3, 3])
        return J[0] if single else J

    @staticmethod
    def _jacobian_from_frames(F, p_tool):
        z = F[:, :-1, :3, 2]  # joint i turns about z_{i-1}
        o = F[:, :-1, :3, 3]
        Jv = _cross(z, p_tool[:, None, :] - o)
        return np.concatenate([Jv, z], axis=2).transpose(0, 2, 1)

    # ------------------------------------------------------------------ inverse kinematics
    def ik(
        self,
        T_target,
        tool=None,
        q0=None,
        seed=0,
        restarts: int = 12,
        q_rest=None,
        max_iterations: int = 300,
        position_tolerance: float = 1e-4,
        angle_tolerance: float = np.radians(0.05),
    ) -> list[IKResult]:
        """Joint configurations placing ``tool`` at ``T_target`` (base frame), best first.

        Damped least squares ``dq = J^T (J J^T + lambda^2 I)^-1 e`` on the 6-D pose error ``e``
        (position in m, orientation as a rotation vector scaled by 0.3 m/rad), joint limits by
        clipping, and a null-space term pulling toward ``q_rest`` so the redundant elbow stays
        near a rest posture. Starts: ``q0`` (if given), ``q_rest``, then ``restarts`` seeded
        random configurations; all run together as one batch. Returns every start's result,
        converged ones first, ordered by joint distance from ``q0`` (or from ``q_rest``); each
        converged configuration appears once.
        """
        T_target = _check_pose(T_target, "target pose")
        tool_T = np.eye(4) if tool is None else _check_pose(tool, "tool transform")
        if restarts < 0:
            raise ValueError(f"restarts must be non-negative, got {restarts}")
        q_rest = np.zeros(self.n) if q_rest is None else self.as_batch(q_rest)[0][0]
        starts = [q_rest]
        if q0 is not None:
            starts.insert(0, self.clip(self.as_batch(q0)[0][0]))
        if restarts:
            starts.extend(self.random_configurations(restarts, seed=seed, margin=np.radians(5)))
        q = np.array(starts)
        p_d = T_target[:3, 3]
        R_d = T_target[:3, :3]
        w_ang = 0.3
        lam2 = 1e-4
        lam2_eye6 = lam2 * _EYE6
        # Only the starts still short of the tolerance are iterated (each start's update depends on
        # its own configuration alone, so dropping the converged ones changes no result). The loop
        # calls numpy's ufuncs, reductions and the compiled solver behind np.linalg.solve directly:
        # the same floating-point operations as np.linalg.norm, np.max, np.clip and np.linalg.solve,
        # without their per-call argument handling (300 iterations a solve).
        active = np.arange(len(q))
        for _ in range(max_iterations):
            qa = q[active]
            F = self._frames(qa)
            T = F[:, -1] @ tool_T
            e_p = p_d - T[:, :3, 3]
            e_w = _rotation_vectors(R_d @ np.swapaxes(T[:, :3, :3], 1, 2))
            going = ~((_row_norms(e_p) < position_tolerance) & (_row_norms(e_w) < angle_tolerance))
            if not going.all():
                active, qa, F, T, e_p, e_w = active[going], qa[going], F[going], T[going], e_p[going], e_w[going]
            if not len(active):
                break
            e = np.concatenate([e_p, w_ang * e_w], axis=1)
            # keep each step in the linear regime: at most 5 cm (or its angular equivalent)
            norm = _row_norms(e)[:, None]
            e = e * np.minimum(1.0, 0.05 / np.maximum(norm, 1e-12))
            J = self._jacobian_from_frames(F, T[:, :3, 3])
            J[:, 3:] *= w_ang
            JJt = J @ np.swapaxes(J, 1, 2) + lam2_eye6
            # null-space pull toward the rest posture: (I - J^+ J) k (q_rest - q)
            z = 0.1 * (q_rest - qa)
            Jz = _einsum("kij,kj->ki", J, z)
            y, yz = _solve_pair(JJt, e[..., None], Jz[..., None])
            dq = _einsum("kij,ki->kj", J, y[..., 0])
            dq += z - _einsum("kij,ki->kj", J, yz[..., 0])
            step = np.maximum.reduce(np.abs(dq), axis=1, keepdims=True)
            dq *= np.minimum(1.0, 0.3 / np.maximum(step, 1e-12))
            q[active] = _clip(qa + dq, self.lower, self.upper)
        T = self.forward(q, tool_T)
        dp, da = pose_error(T, np.broadcast_to(T_target, T.shape))
        ok = (dp < position_tolerance * 1.5) & (da < angle_tolerance * 1.5)
        near = (q - self.lower < np.radians(0.5)) | (self.upper - q < np.radians(0.5))
        ref = starts[0]
        cost = np.linalg.norm(q - ref, axis=1)
        # converged first, nearest to the reference; then the rest, smallest pose error first
        order = np.argsort(np.where(ok, cost, 1e3 + dp + 0.3 * da), kind="stable")
        results: list[IKResult] = []
        for k in order:
            if ok[k] and any(r.converged and np.max(np.abs(r.q - q[k])) < 1e-3 for r in results):
                continue
            results.append(
                IKResult(
                    q=q[k].copy(),
                    position_error=float(dp[k]),
                    angle_error=float(da[k]),
                    converged=bool(ok[k]),
                    at_limits=tuple(self.names[j] for j in np.flatnonzero(near[k])),
                )
            )
        return results


PA10 = DHChain(
    alpha=np.radians([-90.0, 90.0, -90.0, 90.0, -90.0, 90.0, 0.0]),
    a=np.zeros(7),
    d=[0.315, 0.0, 0.450, 0.0, 0.500, 0.0, 0.080],
    lower=-np.radians([177.0, 94.0, 174.0, 137.0, 255.0, 165.0, 255.0]),
    upper=np.radians([177.0, 94.0, 174.0, 137.0, 255.0, 165.0, 255.0]),
    names=PA10_JOINT_NAMES,
)
"""The PA10-7C: DH table and joint limits of the manufacturer's specification (see module docstring)."""


def shoulder_position(chain: DHChain = PA10) -> np.ndarray:
    """The shoulder centre (m, base frame): where the S2 and S3 axes cross, ``d_1`` above the base."""
    return np.array([0.0, 0.0, chain.d[0]])


def wrist_centre(T_base_flange, chain: DHChain = PA10) -> np.ndarray:
    """The wrist centre (m, base frame) of a flange pose: ``d_7`` back along the flange axis.

    For the PA10-7C the W1 and W2 axes cross there, so its position depends on the flange pose
    alone, and the shoulder-to-wrist distance decides reachability.
    """
    T = _check_pose(T_base_flange, "flange pose")
    return T[:3, 3] - chain.d[-1] * T[:3, 2]


def reach_limits(chain: DHChain = PA10) -> tuple[float, float]:
    """Least and greatest shoulder-to-wrist distance (m) the arm allows.

    The upper arm (``d_3``) and forearm (``d_5``) form a triangle with the shoulder-wrist line;
    the elbow joint E1 (joint 4) bends it: at E1 = 0 the arm is straight (``d_3 + d_5``), at the
    E1 limit the two segments are folded to ``sqrt(d_3^2 + d_5^2 + 2 d_3 d_5 cos(E1_max))``.
    """
    d3, d5 = chain.d[2], chain.d[4]
    e1 = min(abs(chain.lower[3]), abs(chain.upper[3]))
    return float(np.sqrt(d3 * d3 + d5 * d5 + 2 * d3 * d5 * np.cos(e1))), float(d3 + d5)


def check_reach(T_base_flange, chain: DHChain = PA10, margin: float = 0.0) -> float:
    """Raise :class:`ReachError` when the flange pose's wrist centre is out of the arm's reach.

    Returns the shoulder-to-wrist distance (m) otherwise. ``margin`` (m) shrinks the range.
    """
    w = wrist_centre(T_base_flange, chain)
    r = float(np.linalg.norm(w - shoulder_position(chain)))
    lo, hi = reach_limits(chain)
    if r > hi - margin:
        raise ReachError(
            f"pose out of reach: the wrist centre would be {r:.3f} m from the shoulder, beyond the arm's "
            f"{hi:.3f} m reach (upper arm {chain.d[2]:.2f} m + forearm {chain.d[4]:.2f} m)"
        )
    if r < lo + margin:
        raise ReachError(
            f"pose out of reach: the wrist centre would be {r:.3f} m from the shoulder, closer than the "
            f"{lo:.3f} m the elbow allows when folded to its E1 limit of {np.degrees(chain.upper[3]):.0f} deg"
        )
    return r
