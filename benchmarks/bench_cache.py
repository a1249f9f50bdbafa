"""The cache's array archives: :func:`recoglib.cache.save_npz` (zlib level 1) against numpy's
``savez_compressed`` (zlib's default level) on the arrays of one rendered table-top scene as
:func:`recoglib.scenes.capture` keeps them (320 x 240 RGB, depth, segmentation and link masks),
with the archive sizes; both archives read back to the same arrays."""

import io

import numpy as np
from cpu_timing import best_cpu_of

from recoglib.cache import save_npz


def scene_arrays(seed=0):
    """Arrays shaped and textured like a rendered scene: a smooth depth ramp with objects, a noisy
    textured RGB image and piecewise-constant masks."""
    g = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:240, 0:320]
    depth = (0.6 + 0.002 * yy + 0.0005 * xx).astype(np.float32)
    seg = np.zeros((240, 320), np.int32)
    for k in range(1, 6):
        cy, cx, r = g.integers(40, 200), g.integers(40, 280), g.integers(15, 35)
        inside = (yy - cy) ** 2 + (xx - cx) ** 2 < r**2
        seg[inside], depth[inside] = k, depth[inside] - 0.05
    rgb = np.clip(120 + 40 * np.sin(xx / 7.0)[..., None] + g.normal(0, 6, (240, 320, 3)), 0, 255).astype(np.uint8)
    return {"rgb": rgb, "depth": depth, "segmentation": seg, "link_index": -np.ones_like(seg), "T_world_cam": np.eye(4)}


arrays = scene_arrays()
sizes = {}


def ours():
    buf = io.BytesIO()
    save_npz(buf, arrays)
    sizes["recoglib"] = buf.getbuffer().nbytes
    return buf


def numpys():
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    sizes["numpy"] = buf.getbuffer().nbytes
    return buf


for make in (ours, numpys):
    with np.load(io.BytesIO(make().getvalue()), allow_pickle=False) as z:
        assert all(np.array_equal(z[k], v) for k, v in arrays.items())
a, b = best_cpu_of(ours, 5)[0], best_cpu_of(numpys, 5)[0]
print(
    f"one scene's arrays (CPU): save_npz {1000 * a:.1f} ms ({sizes['recoglib'] / 1e3:.0f} kB), "
    f"numpy.savez_compressed {1000 * b:.1f} ms ({sizes['numpy'] / 1e3:.0f} kB), "
    f"time ratio {a / b:.2f}, size ratio {sizes['recoglib'] / sizes['numpy']:.2f}"
)
