"""recoglib.paths: the cache folder and the temporary names cached files are written under."""

import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from recoglib.paths import cache_dir, temporary_sibling


def test_temporary_sibling_is_unique_beside_the_target(tmp_path):
    target = tmp_path / "view.npz"
    a, b = temporary_sibling(target, ".npz"), temporary_sibling(target, ".npz")
    assert a != b and a.parent == b.parent == tmp_path and a.name.endswith(".tmp.npz")
    assert str(os.getpid()) in a.name and a.name.startswith(".view.npz.")


def _write(path: str) -> bool:
    """What a cache writer does: write a temporary file, then rename it over the target."""
    for _ in range(20):
        tmp = temporary_sibling(path, ".npz")
        np.savez(tmp, x=np.arange(1000))
        tmp.replace(path)
    return True


def test_two_processes_writing_one_cached_file_do_not_collide(tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    target = cache_dir("views") / "same.npz"
    with ProcessPoolExecutor(2) as pool:
        assert all(pool.map(_write, [str(target)] * 4))
    assert np.load(target)["x"].sum() == 499500 and not list(target.parent.glob("*.tmp*"))
