"""The cache layer: every generated file recoglib keeps, written atomically and checked when read.

A cache entry is one file under :func:`recoglib.paths.cache_dir` (a rendered view ``.npz``, a mesh
``.obj``, a texture ``.png``, a trial ``.json`` ...) plus, beside it, its **digest record**
``<name>.sha256`` (a small JSON file) holding

* ``size`` and ``sha256``: the length and SHA-256 of the entry's own bytes, so that a truncated,
  cut or edited file is recognised;
* ``made_from``: the SHA-256 of everything the entry was made from, its **key** (the parameters,
  as plain JSON data) together with the SHA-256 of the bytes of each of its **source files** (the
  OBJ meshes, texture images ... it was built from), so that an entry built from a file that has
  changed since (a damaged mesh that was repaired, an edited texture) is not used again.

:func:`cached` is the one way in: it returns the entry when its record is there and both digests
match, and otherwise builds it with the caller's ``build(tmp)`` function, which writes the entry
to the temporary name ``tmp`` (unique to the process and the call,
:func:`recoglib.paths.temporary_sibling`); the file is then renamed into place and its record
beside it. An entry that is there but **damaged** (its bytes do not match their digest, its record
cannot be read, it was made from other sources, or the caller's ``load`` cannot read it: a bad zip
archive, bad JSON, a missing array) is reported by one :class:`CacheWarning` naming the file and
what was wrong, removed and built again. An entry without its record (one written before this
layer, or one whose writer has not yet renamed its record into place) is simply missing: it is
built again, silently. What :func:`cached` returns after a build is read (by ``load``) from the
bytes this process built, before they are renamed into place, so a build the caller cannot read
is never kept, and another process removing or replacing the entry meanwhile does not matter.
A caller that reads and writes an entry at different moments uses :func:`read_entry` and
:func:`write_entry`, the two halves of :func:`cached`.

Two processes filling one entry at once both build it and both rename their files into place; as
every entry is a deterministic function of its key, either pair of files is the same, and neither
process ever reads a half-written one. (A build whose bytes differed between two processes at
once could leave one's file beside the other's record; the next reader would then warn and build
it again, never use the pair.)

The digests of files read (entries and sources) are memoised for the process by the file's path,
size, inode and modification and change times, except for a file modified in the last
:data:`RACY_SECONDS` (whose times could still be shared with an edit to come, as git treats
"racily clean" files), which is hashed again on every call.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import warnings
import zipfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from recoglib.paths import temporary_sibling

#: zlib level of the cache's compressed ``.npz`` entries (:func:`save_npz`): level 1 writes a
#: scene's arrays in about 0.6 of the CPU time of numpy's default (6), for files some 3 % larger
#: (benchmarks/bench_cache.py prints the ratio).
NPZ_COMPRESSLEVEL = 1

__all__ = [
    "CacheWarning",
    "RECORD_SUFFIX",
    "NPZ_COMPRESSLEVEL",
    "RACY_SECONDS",
    "cached",
    "entry_problem",
    "file_digest",
    "made_from",
    "read_entry",
    "record_path",
    "remove_entry",
    "save_npz",
    "write_entry",
]

T = TypeVar("T")

#: Ends the name of an entry's digest record: ``view.npz`` -> ``view.npz.sha256``.
RECORD_SUFFIX = ".sha256"
#: A file modified less than this many seconds ago is hashed afresh on every call (module docstring).
RACY_SECONDS = 2.0
_FORMAT = "recoglib-cache-1"
#: What a ``load`` function may raise on a damaged file (it is then removed and rebuilt).
_READ_ERRORS = (OSError, ValueError, KeyError, IndexError, EOFError, zipfile.BadZipFile, UnicodeDecodeError)

_digests: dict[str, tuple[tuple[int, int, int, int], str]] = {}


class CacheWarning(UserWarning):
    """A cache entry was damaged or out of date; the message names the file and what was wrong."""


def record_path(path: str | os.PathLike) -> Path:
    """The digest record of the entry ``path``: ``<name>.sha256`` beside it."""
    path = Path(path)
    return path.with_name(path.name + RECORD_SUFFIX)


def _sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def file_digest(path: str | os.PathLike) -> str:
    """SHA-256 (hex) of the bytes of ``path``, memoised while the file is unchanged (module docstring).

    Raises
    ------
    ValueError
        If ``path`` is not a file.
    """
    path = Path(path)
    try:
        st = path.stat()
    except OSError as exc:
        raise ValueError(f"source file not found: {path} ({exc.strerror})") from exc
    if not path.is_file():
        raise ValueError(f"source file is not a regular file: {path}")
    signature = (st.st_size, st.st_ino, st.st_mtime_ns, st.st_ctime_ns)
    name = str(path.resolve())
    memo = _digests.get(name)
    if memo is not None and memo[0] == signature:
        return memo[1]
    digest = _sha256_of(path)
    if time.time() - max(st.st_mtime_ns, st.st_ctime_ns) / 1e9 > RACY_SECONDS:
        _digests[name] = (signature, digest)
    return digest


def _key_text(key: Mapping) -> str:
    if not isinstance(key, Mapping):
        raise ValueError(f"key must be a mapping of parameters, got {type(key).__name__}")
    try:
        return json.dumps(key, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"key must be plain JSON data (str, int, float, bool, None, lists, dicts): {exc}") from exc


def made_from(key: Mapping, sources: Sequence[str | os.PathLike] = ()) -> str:
    """SHA-256 (hex) of everything an entry is made from: ``key`` (plain JSON data) and the bytes of
    each of ``sources`` (in order; their names do not count, so a moved cache folder stays valid).

    Raises
    ------
    ValueError
        If ``key`` is not a mapping of plain JSON data, or a source is not a file.
    """
    if isinstance(sources, (str, os.PathLike)):
        raise ValueError(f"sources must be a sequence of paths, got the single path {sources!r}")
    text = json.dumps([_key_text(key), [file_digest(s) for s in sources]], separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def entry_problem(path: str | os.PathLike, origin: str) -> str | None:
    """What is wrong with the entry ``path`` made from ``origin`` (a :func:`made_from` digest).

    Returns
    -------
    str or None
        None when the entry and its record are there and both digests match; ``"missing"``
        when the entry or its record is not there (not damage: built again silently); else a
        sentence saying what is wrong.
    """
    path = Path(path)
    record = record_path(path)
    if not (path.is_file() and record.is_file()):
        return "missing"
    try:
        text = record.read_text(encoding="utf-8")
    except FileNotFoundError:  # removed meanwhile by another process
        return "missing"
    except (OSError, UnicodeDecodeError) as exc:
        return f"its digest record {record.name} cannot be read ({type(exc).__name__}: {exc})"
    try:
        meta = json.loads(text)
        size, digest, origin_stored = int(meta["size"]), str(meta["sha256"]), str(meta["made_from"])
        if meta.get("format") != _FORMAT:
            raise ValueError(f"unknown format {meta.get('format')!r}")
    except (ValueError, KeyError, TypeError) as exc:
        return f"its digest record {record.name} cannot be read ({type(exc).__name__}: {exc})"
    try:
        actual = path.stat().st_size
        actual_digest = file_digest(path) if actual == size else ""
    except (FileNotFoundError, ValueError):  # removed meanwhile by another process
        return "missing"
    if actual != size:
        return f"it holds {actual} bytes where {size} were written (truncated or cut)"
    if actual_digest != digest:
        return "its bytes do not match their SHA-256 (the file was edited or damaged)"
    if origin_stored != origin:
        return "it was made from other parameters or source files than those asked for now (a source changed)"
    return None


def remove_entry(path: str | os.PathLike) -> None:
    """Delete the entry ``path`` and its digest record (either may be missing)."""
    path = Path(path)
    path.unlink(missing_ok=True)
    record_path(path).unlink(missing_ok=True)


def _write(path: Path, origin: str, build: Callable[[Path], Any], load: Callable[[Path], T] | None = None):
    """Build ``path`` under a temporary name, read it back with ``load`` (if given) and put it and its
    record in place; ``path``, or what ``load`` read. A build ``load`` cannot read is never put in place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_sibling(path, path.suffix)
    tmp_record = temporary_sibling(record_path(path))
    try:
        build(tmp)
        if not tmp.is_file():
            raise RuntimeError(f"the build function of cache entry {path} wrote no file at {tmp}")
        value = path
        if load is not None:
            try:
                value = load(tmp)
            except _READ_ERRORS as exc:
                raise ValueError(f"cache entry {path} cannot be read just after it was built: {exc}") from exc
        meta = {"format": _FORMAT, "size": tmp.stat().st_size, "sha256": _sha256_of(tmp), "made_from": origin}
        tmp_record.write_text(json.dumps(meta, sort_keys=True), encoding="utf-8")
        tmp.replace(path)
        tmp_record.replace(record_path(path))
    finally:
        tmp.unlink(missing_ok=True)
        tmp_record.unlink(missing_ok=True)
    return value


def _read(path: Path, origin: str, load: Callable[[Path], T] | None) -> tuple[bool, Path | T | None]:
    """(True, the entry or what ``load`` read of it) when it is sound; (False, None) when it is
    missing or damaged (then warned about once and removed)."""
    problem = entry_problem(path, origin)
    if problem is None:
        if load is None:
            return True, path
        try:
            return True, load(path)
        except _READ_ERRORS as exc:
            problem = f"it cannot be read ({type(exc).__name__}: {exc})"
    if problem != "missing":
        warnings.warn(f"cache entry {path}: {problem}; removed and rebuilt", CacheWarning, stacklevel=3)
        remove_entry(path)
    return False, None


def write_entry(
    path: str | os.PathLike, key: Mapping, build: Callable[[Path], Any], sources: Sequence[str | os.PathLike] = ()
) -> Path:
    """Build the entry ``path`` made from ``key`` and ``sources`` and put it in place; return ``path``.

    ``build(tmp)`` writes the entry to ``tmp``, a temporary name in the same folder unique to the
    process and the call, ending in the entry's suffix (so ``numpy.savez`` keeps it). The entry is
    then renamed to ``path`` and its digest record written beside it the same way.

    Raises
    ------
    RuntimeError
        If ``build`` wrote no file at ``tmp``.
    ValueError
        As :func:`made_from`.
    """
    return _write(Path(path), made_from(key, sources), build)


def read_entry(
    path: str | os.PathLike,
    key: Mapping,
    load: Callable[[Path], T] | None = None,
    sources: Sequence[str | os.PathLike] = (),
) -> Path | T | None:
    """The entry ``path`` (or ``load(path)``) when it is there and sound, else None.

    A damaged entry (as in :func:`cached`) is reported by one :class:`CacheWarning` naming the
    file and removed, and None is returned; so is None for a missing one, without a warning.
    """
    return _read(Path(path), made_from(key, sources), load)[1]


def cached(
    path: str | os.PathLike,
    key: Mapping,
    build: Callable[[Path], Any],
    sources: Sequence[str | os.PathLike] = (),
    load: Callable[[Path], T] | None = None,
) -> Path | T:
    """The cache entry ``path``, checked, or built by ``build`` (module docstring).

    Parameters
    ----------
    path
        The entry's file (under :func:`recoglib.paths.cache_dir`; its name is usually a hash of
        ``key``).
    key
        Everything besides the source files that changes the entry, as plain JSON data.
    build
        ``build(tmp)`` writes the entry to the temporary path ``tmp`` (:func:`write_entry`).
    sources
        Files the entry is made from; their bytes are part of its origin digest
        (:func:`made_from`), so an entry built from a file that has changed since is rebuilt.
    load
        ``load(path)`` reads the entry; when it raises (a bad zip archive, bad JSON, a missing
        field: :class:`OSError`, :class:`ValueError`, :class:`KeyError`, :class:`IndexError`,
        :class:`EOFError`, :class:`zipfile.BadZipFile`) the entry counts as damaged.

    Returns
    -------
    Path or object
        ``path`` when ``load`` is None, else what ``load(path)`` returned.

    Warns
    -----
    CacheWarning
        Once per damaged entry found, naming the file and what was wrong (it is then removed and
        rebuilt).

    Raises
    ------
    ValueError
        If ``key`` is not plain JSON data or a source file is missing; or if the entry just built
        cannot be read by ``load`` (the message names the file; it is then not kept).
    """
    path = Path(path)
    origin = made_from(key, sources)
    sound, value = _read(path, origin, load)
    if sound:
        return value
    return _write(path, origin, build, load)


def save_npz(file: str | os.PathLike | Any, arrays: Mapping[str, Any], compress: bool = True) -> None:
    """Write ``arrays`` as one ``.npz`` archive (the format :func:`numpy.load` reads), the one way
    the cache writes array entries.

    Parameters
    ----------
    file
        The path (written as given: no ``.npz`` is appended, unlike :func:`numpy.savez`) or an
        open binary file.
    arrays
        The arrays by name; each is stored as ``<name>.npy`` without pickling (an object array is
        refused).
    compress
        Deflate each array at :data:`NPZ_COMPRESSLEVEL` (False: stored as they are, faster to write
        and larger on disk).

    Raises
    ------
    ValueError
        If ``arrays`` is empty or an array holds Python objects (it would need pickle to be read).
    """
    if not arrays:
        raise ValueError("save_npz: arrays is empty: an archive needs at least one array")
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    level = NPZ_COMPRESSLEVEL if compress else None
    with zipfile.ZipFile(file, "w", compression=method, compresslevel=level, allowZip64=True) as archive:
        for name, value in arrays.items():
            array = np.asanyarray(value)
            if array.dtype.hasobject:
                raise ValueError(f"save_npz: array {name!r} holds Python objects, which only pickle could store")
            with archive.open(f"{name}.npy", "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, array, allow_pickle=False)
