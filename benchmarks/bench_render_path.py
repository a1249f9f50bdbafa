"""The kernels of the render-and-measure path (chapters 2, 4 and 5), each timed against the
implementation it replaced, which is kept here as the reference; each pair must give the same
bits (checked before timing):

1. the arm's inverse kinematics (``PA10.ik``: 14 starts, 300 iterations of damped least squares)
   against the same loop through numpy's public wrappers (``np.linalg.solve``, ``np.linalg.norm``,
   ``np.max``, ``np.clip``, ``np.einsum``) with the link transforms' constant rows filled per call;
2. the brightest channel of a 640 x 480 view (``recoglib.v4.segmentation.grey_level``, also the
   view cache's crop) against ``rgb.max(axis=2)``;
3. the camera's pixel noise (``SensorNoise.apply``) against the same expression with temporaries.
"""

import numpy as np
from bench_loc import best_of  # the benchmarks' best-of-three timer (this script's folder)

from recoglib.sim import HOME_DEG, T_FLANGE_CAM, viewpoint_pose
from recoglib.sim.camera import SensorNoise
from recoglib.sim.kinematics import PA10, rotation_vectors
from recoglib.v4.segmentation import grey_level


def reference_ik_q(chain, T_target, q0, q_rest, seed, restarts=12, max_iterations=300):
    """The final configurations of every start, as ``DHChain.ik`` computed them before (public wrappers)."""
    tol_p, tol_a = 1e-4, np.radians(0.05)
    starts = [chain.clip(q0), q_rest]
    starts.extend(chain.random_configurations(restarts, seed=seed, margin=np.radians(5)))
    q = np.array(starts)
    p_d, R_d = T_target[:3, 3], T_target[:3, :3]
    active = np.arange(len(q))
    for _ in range(max_iterations):
        qa = q[active]
        th = qa + chain.theta_offset
        ct, st = np.cos(th), np.sin(th)
        ca, sa = np.cos(chain.alpha), np.sin(chain.alpha)
        A = np.zeros((len(qa), chain.n, 4, 4))
        A[..., 0, 0], A[..., 0, 1], A[..., 0, 2], A[..., 0, 3] = ct, -st * ca, st * sa, chain.a * ct
        A[..., 1, 0], A[..., 1, 1], A[..., 1, 2], A[..., 1, 3] = st, ct * ca, -ct * sa, chain.a * st
        A[..., 2, 1], A[..., 2, 2], A[..., 2, 3], A[..., 3, 3] = sa, ca, chain.d, 1.0
        F = np.empty((len(qa), chain.n + 1, 4, 4))
        F[:, 0] = np.eye(4)
        for i in range(chain.n):
            F[:, i + 1] = F[:, i] @ A[:, i]
        T = F[:, -1] @ np.eye(4)
        e_p = p_d - T[:, :3, 3]
        e_w = rotation_vectors(R_d @ np.swapaxes(T[:, :3, :3], 1, 2))
        going = ~((np.linalg.norm(e_p, axis=1) < tol_p) & (np.linalg.norm(e_w, axis=1) < tol_a))
        active, qa, F, T, e_p, e_w = active[going], qa[going], F[going], T[going], e_p[going], e_w[going]
        if not len(active):
            break
        e = np.concatenate([e_p, 0.3 * e_w], axis=1)
        e = e * np.minimum(1.0, 0.05 / np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-12))
        z_axes, origins = F[:, :-1, :3, 2], F[:, :-1, :3, 3]
        J = np.concatenate([np.cross(z_axes, T[:, None, :3, 3] - origins), z_axes], axis=2).transpose(0, 2, 1)
        J[:, 3:] *= 0.3
        JJt = J @ np.swapaxes(J, 1, 2) + 1e-4 * np.eye(6)
        dq = np.einsum("kij,ki->kj", J, np.linalg.solve(JJt, e[..., None])[..., 0])
        z = 0.1 * (q_rest - qa)
        Jz = np.einsum("kij,kj->ki", J, z)
        dq += z - np.einsum("kij,ki->kj", J, np.linalg.solve(JJt, Jz[..., None])[..., 0])
        dq *= np.minimum(1.0, 0.3 / np.maximum(np.max(np.abs(dq), axis=1, keepdims=True), 1e-12))
        q[active] = np.clip(qa + dq, chain.lower, chain.upper)
    return q


def camera_targets(n=6):
    """Flange poses of ``n`` seeded chapter-2-like camera viewpoints around an object at (0.62, 0, 0.8)."""
    g = np.random.default_rng(0)
    out = []
    for az, el in zip(g.uniform(-45, 45, n), g.uniform(0, 90, n)):
        T_cam = viewpoint_pose(np.array([0.62, 0.0, 0.8]), az, el, 0.4)
        out.append(T_cam @ np.linalg.inv(T_FLANGE_CAM))
    return out


def main():
    home = np.radians(HOME_DEG)
    targets = camera_targets()
    # the kept reference gives every start's configuration; ik returns them sorted: compare as sets of rows
    for k, T in enumerate(targets):
        ref = reference_ik_q(PA10, T, home, home, seed=k)
        got = np.array([r.q for r in PA10.ik(T, q0=home, q_rest=home, seed=k)])
        if not all(any(np.array_equal(row, r) for r in ref) for row in got):
            raise SystemExit("ik: the rewritten loop does not give the reference's configurations")
    t_new, _ = best_of(lambda: [PA10.ik(T, q0=home, q_rest=home, seed=k) for k, T in enumerate(targets)])
    t_old, _ = best_of(lambda: [reference_ik_q(PA10, T, home, home, seed=k) for k, T in enumerate(targets)])
    n = len(targets)
    print(f"inverse kinematics ({n} solves): {t_new:.3f} s, reference loop: {t_old:.3f} s, ratio {t_new / t_old:.2f}")

    rgb = np.random.default_rng(1).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    if not np.array_equal(grey_level(rgb), rgb.max(axis=2)):
        raise SystemExit("grey_level differs from rgb.max(axis=2)")
    t_new, _ = best_of(lambda: [grey_level(rgb) for _ in range(50)])
    t_old, _ = best_of(lambda: [rgb.max(axis=2) for _ in range(50)])
    print(f"brightest channel (50 views): {t_new:.3f} s, rgb.max(axis=2): {t_old:.3f} s, ratio {t_new / t_old:.2f}")

    noise = SensorNoise(pixel_std=2.0)
    depth = np.ones(rgb.shape[:2], np.float32)

    def old_noise(seed):
        eps = np.random.default_rng(seed).standard_normal(rgb.shape, dtype=np.float32)
        return np.clip(np.rint(rgb.astype(np.float32) + np.float32(2.0) * eps), 0, 255).astype(np.uint8)

    if not all(np.array_equal(noise.apply(rgb, depth, 0.05, 3.0, s)[0], old_noise(s)) for s in range(5)):
        raise SystemExit("SensorNoise.apply differs from the reference expression")
    t_new, _ = best_of(lambda: [noise.apply(rgb, depth, 0.05, 3.0, s) for s in range(20)])
    t_old, _ = best_of(lambda: [old_noise(s) for s in range(20)])
    print(f"pixel noise (20 views): {t_new:.3f} s, with temporaries: {t_old:.3f} s, ratio {t_new / t_old:.2f}")


if __name__ == "__main__":
    main()
