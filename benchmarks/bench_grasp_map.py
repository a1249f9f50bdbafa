"""Chapter 9's grasp maps: the minimum bounding sphere of a segmented cloud, timed side by side.

``recoglib.tasknet.minimum_bounding_sphere`` (2000 Badoiu-Clarkson steps, one per grasp map: the
chapter's scene maps call it 35 times) sums each step's squared distances over the three
coordinate columns into one buffer; the code it replaced (kept below) reduced ``(pts - c) ** 2``
over rows of three. Both are run on seeded clouds of the sizes of chapter 9's segmented objects
(1 200 to 9 200 points, some rounded to the millimetre so that distances tie) and must give the
same centre and radius to the last bit. Timed in CPU seconds (``time.process_time``).
"""

import numpy as np
from cpu_timing import best_cpu_of

from recoglib import rng
from recoglib.tasknet import minimum_bounding_sphere

SIZES = (1233, 1668, 6317, 8306, 9219)


def sphere_before(points, iterations: int = 2000):
    """The kernel before: the farthest point of every step from ``((pts - c) ** 2).sum(1)``."""
    pts = np.asarray(points, dtype=float)
    c = pts.mean(0)
    for k in range(1, iterations + 1):
        far = pts[np.argmax(((pts - c) ** 2).sum(1))]
        c = c + (far - c) / (k + 1)
    return c, float(np.sqrt(((pts - c) ** 2).sum(1).max()))


def clouds() -> list[np.ndarray]:
    """Seeded object-sized clouds (a few cm across, off the origin), every other one rounded to 1 mm."""
    r = rng(0)
    out = []
    for i, n in enumerate(SIZES):
        cloud = r.normal(size=(n, 3)) * r.uniform(0.02, 0.08, size=3) + np.array([0.55, 0.0, 0.8])
        out.append(np.round(cloud, 3) if i % 2 else cloud)
    return out


def main():
    cs = clouds()
    t_new, new = best_cpu_of(lambda: [minimum_bounding_sphere(c) for c in cs])
    t_old, old = best_cpu_of(lambda: [sphere_before(c) for c in cs])
    for (c1, r1), (c2, r2) in zip(new, old):
        assert np.array_equal(c1, c2) and r1 == r2, "the kernels differ"
    print(
        f"minimum bounding sphere of {len(cs)} clouds ({min(SIZES)}-{max(SIZES)} points, 2000 steps): "
        f"column buffers {t_new:.3f} s CPU, (pts - c)**2 summed over rows {t_old:.3f} s CPU, "
        f"ratio {t_new / t_old:.3f}"
    )


if __name__ == "__main__":
    main()
