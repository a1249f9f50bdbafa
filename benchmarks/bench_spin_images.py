"""Cost of the spin images (Kasaei et al. 2015, eqs. 1-2) against Open3D's FPFH and a plain loop.

On one 2000-point view (points sampled on a teapot's surface, normals given), times:

* :func:`recoglib.openended.spin_images` at every point (IW = 8, SL = 0.05 m);
* Open3D's ``compute_fpfh_feature`` at every point, same radius (aim: spin images <= 2x FPFH);
* a straightforward per-keypoint, per-neighbour Python loop computing the same images, checked
  equal (aim: the vectorised version >= 30x faster);

and the time to recognise one view against the full memory of the restaurant data set (all its
categorised views taught, VS 0.06, IW 8, SL 0.1, CT 1), when that data set is in the cache.

On a loaded machine a single timing says more about the other processes than about the code, so
both sides of each ratio are timed several times, interleaved (A, B, A, B, ...: a burst of load
hits both), and each ratio uses the minimum of each side, the run least disturbed.

Run: ``python benchmarks/bench_spin_images.py [--repeats N] [--loop-repeats M]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

from recoglib.openended import (
    UNKNOWN,
    OpenEndedRecogniser,
    SpinImageParams,
    describe_views,
    estimate_normals,
    restaurant_views,
    select_dataset,
    spin_images,
)
from recoglib.sim.shapes import teapot


def best_of(fn, repeats: int) -> float:
    """Fewest seconds ``fn()`` took in ``repeats`` runs."""
    return interleaved_best({"f": fn}, repeats)["f"]


def interleaved_best(fns: dict, repeats: int) -> dict:
    """Fewest seconds each of ``fns`` (name -> callable) took over ``repeats`` rounds, one run of
    each per round, in turn."""
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    return best


def view_2000() -> tuple[np.ndarray, np.ndarray]:
    """2000 points sampled uniformly (seeded) on a teapot's surface, and their normals."""
    m = teapot(seed=0)
    mesh = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(np.array(m.vertices, dtype=float)),
        o3d.utility.Vector3iVector(np.array(m.faces, dtype=np.int32)),
    )
    o3d.utility.random.seed(0)
    pts = np.asarray(mesh.sample_points_uniformly(2000).points)
    return pts, estimate_normals(pts, viewpoint=pts.mean(axis=0) + (0.0, 0.0, 1.0))


def spin_images_loop(points, normals, keypoints, image_width, support_length):
    """PCL's computeSiForPoint written out: for each keypoint, for each neighbour (support angle pi/2)."""
    rows, cols = image_width + 1, 2 * image_width + 1
    bin_size = support_length / image_width / np.sqrt(2.0)
    tree = cKDTree(points)
    out = np.zeros((len(keypoints), rows * cols))
    for r, k in enumerate(keypoints):
        p, n = points[k], normals[k]
        m = np.zeros((rows, cols))
        for j in tree.query_ball_point(p, support_length):
            d = points[j] - p
            norm = float(np.sqrt(d @ d))
            if norm < 10 * np.finfo(float).eps:
                continue
            c = min(1.0, max(-1.0, float(d @ n) / norm))
            beta, alpha = norm * c, norm * np.sqrt(1.0 - c * c)
            if abs(beta) >= bin_size * image_width or alpha >= bin_size * image_width:
                continue
            ab, bb = (
                int(np.floor(alpha / bin_size)),
                int(np.floor(beta / bin_size)) + image_width,
            )
            a, b = alpha / bin_size - ab, beta / bin_size - (bb - image_width)
            m[ab, bb] += (1 - a) * (1 - b)
            m[ab + 1, bb] += a * (1 - b)
            m[ab, bb + 1] += (1 - a) * b
            m[ab + 1, bb + 1] += a * b
        s = m.sum()
        out[r] = (m / s if s > 0 else m).ravel()
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7, help="runs of each fast side (spin images, FPFH)")
    ap.add_argument("--loop-repeats", type=int, default=3, help="runs of the loop and of the vectorised side beside it")
    args = ap.parse_args()
    pts, normals = view_2000()
    kp = np.arange(len(pts))
    iw, sl = 8, 0.05
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    pcd.normals = o3d.utility.Vector3dVector(normals)
    vectorised = lambda: spin_images(pts, normals, kp, iw, sl)  # noqa: E731
    fast = interleaved_best(
        {
            "spin": vectorised,
            "fpfh": lambda: o3d.pipelines.registration.compute_fpfh_feature(
                pcd, o3d.geometry.KDTreeSearchParamRadius(sl)
            ),
        },
        args.repeats,
    )
    # the loop beside the vectorised version: each loop run is followed by a few vectorised ones
    t_loop, t_si = float("inf"), fast["spin"]
    for _ in range(args.loop_repeats):
        t_loop = min(t_loop, best_of(lambda: spin_images_loop(pts, normals, kp, iw, sl), 1))
        t_si = min(t_si, best_of(vectorised, 3))
    assert np.allclose(spin_images_loop(pts, normals, kp[:200], iw, sl), vectorised()[:200], atol=1e-12), (
        "loop and vectorised differ"
    )
    t_fpfh = fast["fpfh"]
    print(f"view: {len(pts)} points, spin images at every point, IW {iw}, SL {sl} m")
    print(f"timings: minimum of {args.repeats} interleaved runs (loop: {args.loop_repeats})")
    print(f"spin images (vectorised): {t_si * 1e3:8.1f} ms")
    print(f"Open3D FPFH:              {t_fpfh * 1e3:8.1f} ms   ratio spin/FPFH = {t_si / t_fpfh:.2f} (aim <= 2)")
    print(f"per-keypoint loop:        {t_loop * 1e3:8.1f} ms   speed-up = {t_loop / t_si:.0f}x (aim >= 30)")

    viewset = restaurant_views()
    views, labels = select_dataset(viewset)
    desc = describe_views(views, SpinImageParams(), cache_key=f"{viewset.key}-{len(views)}")
    r = OpenEndedRecogniser(classification_threshold=1.0)
    t0 = time.perf_counter()
    for d, lab in zip(desc, labels, strict=True):
        if lab != UNKNOWN:
            r.teach(d, lab)
    t_teach = time.perf_counter() - t0
    t_rec = best_of(lambda: r.recognise(desc[0]), args.repeats)
    print(f"memory: {r.n_views()} views of {len(r.categories)} categories (taught in {t_teach:.1f} s)")
    print(f"recognise one view against the full memory: {t_rec * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
