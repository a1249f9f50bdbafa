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
import re
import tomllib
import uuid
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
REPO_DIR = PACKAGE_DIR.parent
DATA_DIR = REPO_DIR / "data"


#: The longest name :func:`safe_name` accepts (room is left for the suffixes and keys cached files add).
MAX_NAME_LENGTH = 100
_SAFE_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]*")


def safe_name(text: str, what: str = "name", max_length: int = MAX_NAME_LENGTH) -> str:
    """``text`` itself if it is a safe file name component, else an error naming ``what``.

    Safe: a non-empty ``str`` of ASCII letters, digits, ``.``, ``_`` and ``-`` that does not
    begin with a dot and has at most ``max_length`` characters. So no path separator, no ``..``,
    no hidden file, no control character (NUL included), no non-ASCII letter (``"café"``, a
    right-to-left override U+202E), nothing a file system could read differently.

    Raises
    ------
    TypeError
        ``text`` is not a ``str``.
    ValueError
        ``text`` is empty, too long, begins with a dot or holds a character outside the safe
        alphabet (the message names ``what`` and the first offending character).
    """
    if not isinstance(text, str):
        raise TypeError(f"{what} must be a str (a file name), got {type(text).__name__} {text!r:.80}")
    if not text:
        raise ValueError(f"{what} must be a non-empty file name, got ''")
    if len(text) > max_length:
        raise ValueError(f"{what} must have at most {max_length} characters, got {len(text)}: {text[:40]!r}...")
    if text.startswith("."):
        raise ValueError(f"{what} must not begin with a dot (no hidden files, no '.' or '..'), got {text!r}")
    if not _SAFE_NAME.fullmatch(text):
        bad = next(c for c in text if not re.fullmatch(r"[A-Za-z0-9._-]", c))
        raise ValueError(
            f"{what} may hold only ASCII letters, digits, '.', '_' and '-', got {text!r} "
            f"(character {bad!r}, U+{ord(bad):04X})"
        )
    return text


def inside(folder: str | Path, relative: str | Path, what: str = "path", allow_outside: bool = False) -> Path:
    """The resolved path of ``relative`` taken from ``folder``, refused if it leaves ``folder``.

    ``relative`` is read relative to ``folder``; an absolute ``relative``, a ``..`` that climbs
    above ``folder`` or a symbolic link that points out of it resolves outside and raises
    ``ValueError`` naming ``what``, unless ``allow_outside=True`` (then an absolute path is taken
    as it is and a relative one from ``folder``). A path holding NUL is always refused.
    """
    if not isinstance(relative, (str, Path)):
        raise TypeError(f"{what} must be a str or Path, got {type(relative).__name__} {relative!r:.80}")
    if not str(relative).strip() or "\x00" in str(relative):
        raise ValueError(f"{what} must be a non-empty path without NUL, got {str(relative)!r}")
    base = Path(folder).resolve()
    path = (base / Path(relative)).resolve()
    if not allow_outside and not path.is_relative_to(base):
        raise ValueError(
            f"{what} {str(relative)!r} resolves to {path}, outside {base}; give a path relative to that folder "
            "without '..' (or opt in with allow_outside=True)"
        )
    return path


def cache_dir(*parts: str) -> Path:
    """Return (and create) a folder under the cache: ``cache_dir("meshes")``; each part must be
    a :func:`safe_name` (``cache_dir("../../x")`` raises ``ValueError``)."""
    root = Path(os.environ.get("RECOGLIB_CACHE", DATA_DIR / "cache"))
    path = root.joinpath(*(safe_name(p, what="cache folder name") for p in parts))
    path.mkdir(parents=True, exist_ok=True)
    return path


def temporary_sibling(path: str | Path, suffix: str = "") -> Path:
    """A temporary name in ``path``'s folder, unique to this process and call, to write ``path``
    atomically: write the temporary file, then ``tmp.replace(path)``. ``suffix`` ends the name
    (``".npz"`` for ``numpy.savez``, which would otherwise append it)."""
    path = Path(path)
    return path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}.tmp{suffix}")


def read_toml(path: str | Path, what: str) -> dict:
    """The tables of the TOML data file ``path`` (a catalogue, the appearance or shape-range file).

    Parameters
    ----------
    path
        The file.
    what
        What the file is, for the messages (``"catalogue"``, ``"appearance file"``, ...).

    Raises
    ------
    ValueError
        naming ``what`` and the file when it is missing, not UTF-8 text, or not valid TOML (with
        the line and column of the error).
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{what} not found: {path}")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{what} {path} is not valid TOML: {exc}") from exc
    except UnicodeDecodeError as exc:
        raise ValueError(f"{what} {path} is not UTF-8 text: {exc}") from exc
