"""Cost of the cached texture PNGs at two zlib levels: writing them and loading them in pybullet.

Every object spawn calls ``pybullet.loadTexture`` on its texture's cached PNG (a new pybullet
client per scene has none of them loaded), and every texture is written once per empty cache.
This times, in CPU seconds (``cpu_timing``: the machine may be shared), best of several repeats
on the same textures (1024 x 1024, rendered from the restaurant data set's objects):

* ``png_bytes`` (cv2's encoder) at zlib level 6, zlib's default, against
  :data:`recoglib.sim.mesh.PNG_COMPRESSION` (1);
* ``pybullet.loadTexture`` of each file in a DIRECT client;
* the file sizes.

It checks that both files decode to the same pixels (PNG is lossless, so a render samples the
same texture either way) and prints the three ratios side by side.

Run: ``python benchmarks/bench_texture_png.py [--textures N] [--repeats N]``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import cv2
import numpy as np
import pybullet as p
from cpu_timing import best_cpu_of

from recoglib.openended.views import DEFAULT_WORLD, load_openended_catalogue
from recoglib.sim.mesh import PNG_COMPRESSION, png_bytes
from recoglib.sim.textures import render_texture


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--textures", type=int, default=12, help="how many textures to time")
    parser.add_argument("--repeats", type=int, default=5, help="repeats per timing (the best is kept)")
    args = parser.parse_args()
    catalogue = load_openended_catalogue(DEFAULT_WORLD)
    specs = [e["spec"].texture for e in catalogue.values() if e["spec"].texture is not None]
    images = [render_texture(s) for s in specs[: args.textures]]
    levels = (6, PNG_COMPRESSION)
    cid = p.connect(p.DIRECT)
    rows = {lvl: {"write_ms": 0.0, "load_ms": 0.0, "kB": 0.0} for lvl in levels}
    with tempfile.TemporaryDirectory() as tmp:
        for k, img in enumerate(images):
            decoded = []
            for lvl in levels:
                data = png_bytes(img, compression=lvl)
                path = Path(tmp) / f"t{k}_{lvl}.png"
                path.write_bytes(data)
                write = lambda img=img, lvl=lvl: png_bytes(img, compression=lvl)  # noqa: E731
                load = lambda path=path: p.loadTexture(str(path), physicsClientId=cid)  # noqa: E731
                rows[lvl]["write_ms"] += 1e3 * best_cpu_of(write, args.repeats)[0]
                rows[lvl]["load_ms"] += 1e3 * best_cpu_of(load, args.repeats)[0]
                rows[lvl]["kB"] += len(data) / 1e3
                decoded.append(cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR))
            if not np.array_equal(decoded[0], decoded[1]):
                raise SystemExit(f"texture {k}: the two levels decode to different pixels")
    p.disconnect(cid)
    n = len(images)
    size = f"{images[0].shape[1]} x {images[0].shape[0]}"
    print(f"{n} textures {size}, CPU time, best of {args.repeats}; the same pixels at both levels")
    print(f"{'per texture':<22}{'level 6':>10}{f'level {PNG_COMPRESSION}':>10}{'ratio':>8}")
    for key, label in (("write_ms", "write (ms)"), ("load_ms", "loadTexture (ms)"), ("kB", "file (kB)")):
        a, b = rows[6][key] / n, rows[PNG_COMPRESSION][key] / n
        print(f"{label:<22}{a:>10.1f}{b:>10.1f}{b / a:>8.2f}")


if __name__ == "__main__":
    main()
