"""On-disk cache of simulated trials, keyed by content.

A grasp-lift or a LOC sample takes a second or more of simulation; the chapters cache each one
as a small JSON record under :func:`recoglib.paths.cache_dir`, named by a SHA-256 of everything
that changes it: the description the caller gives (object spec, pose, viewpoints, noise, seed,
parameters) and the source code of the packages that compute it (:func:`source_digest`), so a
cached trial never outlives the code that made it. Each record is a :mod:`recoglib.cache` entry:
a missing record is recomputed, and so is a damaged or edited one (its bytes no longer match
their digest), after a :class:`~recoglib.cache.CacheWarning` naming the file.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

from recoglib.cache import cached
from recoglib.paths import PACKAGE_DIR, cache_dir

__all__ = ["cached_record", "record_key", "source_digest"]

_CACHE_VERSION = 1


@functools.cache
def source_digest(*packages: str) -> str:
    """SHA-256 of the ``.py`` files of the named recoglib sub-packages (e.g. ``"sim"``, ``"dorsal"``)."""
    h = hashlib.sha256()
    for pkg in packages:
        folder = PACKAGE_DIR / pkg
        if not folder.is_dir():
            raise ValueError(f"no recoglib package {pkg!r}")
        for path in sorted(folder.glob("*.py")):
            h.update(f"{pkg}/{path.name}".encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def record_key(description: dict, packages=("sim", "dorsal", "weight")) -> str:
    """The cache key of a trial: a hash of ``description`` (JSON-serialisable) and the sources."""
    try:
        text = json.dumps(
            {"v": _CACHE_VERSION, "src": source_digest(*packages), "d": description},
            sort_keys=True,
        )
    except TypeError as exc:
        raise ValueError(f"a trial description must be JSON-serialisable: {exc}") from exc
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _load_record(path: Path) -> dict:
    record = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(record, dict):
        raise ValueError(f"a trial record is a JSON object, found a {type(record).__name__}")
    return record


def cached_record(folder: str, description: dict, compute, packages=("sim", "dorsal", "weight")) -> dict:
    """The record for ``description`` from ``cache_dir(folder)``, or ``compute()`` stored there.

    ``compute`` returns a JSON-serialisable dict. The file is a :mod:`recoglib.cache` entry:
    written atomically with the digest of its bytes, so an interrupted run leaves no half record
    and a damaged or edited record is reported (a :class:`~recoglib.cache.CacheWarning` naming the
    file) and computed again.
    """
    key = record_key(description, packages)

    def build(tmp: Path) -> None:
        record = compute()
        if not isinstance(record, dict):
            raise ValueError(f"compute must return a dict, got {type(record).__name__}")
        try:
            tmp.write_text(json.dumps(record, sort_keys=True), encoding="utf-8")
        except (TypeError, ValueError) as exc:
            raise ValueError(f"a trial record must be JSON-serialisable: {exc}") from exc

    return cached(Path(cache_dir(folder)) / f"{key}.json", {"record": key}, build, load=_load_record)
