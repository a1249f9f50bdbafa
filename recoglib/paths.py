"""Where recoglib finds its data and keeps its caches.

``DATA_DIR`` is the repository's ``data/`` folder (catalogues and the papers' tables, tracked by
git). ``CACHE_DIR`` holds what is generated (meshes, textures, rendered views, descriptors); it is
``data/cache`` unless the environment variable ``RECOGLIB_CACHE`` names another folder. Every
cached file is rebuilt deterministically from its parameters and seed when it is missing, so
deleting the cache is always safe. A cached file is written under a temporary name unique to the
writing process (:func:`temporary_sibling`) and then renamed, so that processes filling the same
cache at once never read, or rename, each other's half-written files.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
REPO_DIR = PACKAGE_DIR.parent
DATA_DIR = REPO_DIR / "data"


def cache_dir(*parts: str) -> Path:
    """Return (and create) a folder under the cache: ``cache_dir("meshes")``."""
    root = Path(os.environ.get("RECOGLIB_CACHE", DATA_DIR / "cache"))
    path = root.joinpath(*parts)
    path.mkdir(parents=True, exist_ok=True)
    return path


def temporary_sibling(path: str | Path, suffix: str = "") -> Path:
    """A temporary name in ``path``'s folder, unique to this process and call, to write ``path``
    atomically: write the temporary file, then ``tmp.replace(path)``. ``suffix`` ends the name
    (``".npz"`` for ``numpy.savez``, which would otherwise append it)."""
    path = Path(path)
    return path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}.tmp{suffix}")
