"""A memory that survives: labelled arrays in an embedded SQLite database.

Two stages of the book keep what the robot learnt: the open-ended category learner's perceptual
memory (each taught view's descriptors under its category name, Kasaei et al. 2015) and the LOC
chapter's episodic memory of the individual objects met (their features, where and the weight
measured). Both are built on :class:`MemoryStore`, so what a user taught is never lost: every
change is one SQLite transaction, committed before the call returns, so a restart (or a process
killed in the middle of teaching) leaves the store exactly as it was after the last completed
call, and a reopened store gives back the same arrays bit for bit.

A store holds *records* in named *collections*. A record is a label (a category or object name),
an array (any shape, any numeric dtype; kept exactly, as ``.npy`` bytes) and a small JSON
metadata dict. Labels are listed in the order they were first taught, which is the order an
open-ended learner meets its categories.

>>> import numpy as np
>>> with MemoryStore() as store:
...     rid = store.add("views", "mug", np.eye(2), meta={"object": "mug-1"})
...     store.labels("views"), store.count("views"), store.records("views")[0].meta
(['mug'], 1, {'object': 'mug-1'})

Use ``MemoryStore(path)`` for a file on disk (created when missing) and the default
``MemoryStore()`` for a store that lives in memory only.

**Only its own database.** A store marks its file with SQLite's ``PRAGMA application_id``
(:data:`APPLICATION_ID`) and its schema version with ``PRAGMA user_version``
(:data:`SCHEMA_VERSION`). ``MemoryStore(path)`` opens an empty database (and marks it), a database
it marked (whose tables must be exactly the store's), or an unmarked one written by an earlier
version of recoglib whose tables are exactly the store's (it marks it then); any other SQLite file
-- another application's, one with other tables, a newer schema -- is refused with ``ValueError``
before anything is written to it. Records are addressed by integer ids only (``int`` or a numpy
integer; ``get(1.7)`` and ``get(True)`` raise ``TypeError``).
"""

from __future__ import annotations

import io
import json
import math
import sqlite3
import threading
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["APPLICATION_ID", "SCHEMA_VERSION", "MemoryRecord", "MemoryStore"]

#: ``PRAGMA application_id`` of a recoglib memory store (the ASCII bytes ``"RLms"``).
APPLICATION_ID = int.from_bytes(b"RLms", "big")
#: ``PRAGMA user_version`` of the store's schema (a store of an earlier recoglib has 0 and no application id).
SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE IF NOT EXISTS records (
    id         INTEGER PRIMARY KEY AUTOINCREMENT,
    collection TEXT NOT NULL,
    label      TEXT NOT NULL,
    array      BLOB NOT NULL,
    meta       TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS records_by_label ON records (collection, label);
"""


def _schema_of(db: sqlite3.Connection) -> tuple:
    """What a database holds, exactly: its schema objects with their columns or indexed columns
    (``sqlite_sequence``, SQLite's own table for ``AUTOINCREMENT``, is left out)."""
    objects = db.execute(
        "SELECT type, name, tbl_name FROM sqlite_master WHERE name != 'sqlite_sequence' ORDER BY type, name"
    ).fetchall()
    out = []
    for kind, name, table in objects:
        if kind == "table":
            detail = tuple(db.execute("SELECT * FROM pragma_table_info(?)", (name,)).fetchall())
        elif kind == "index":
            detail = tuple(db.execute("SELECT * FROM pragma_index_info(?)", (name,)).fetchall())
        else:
            detail = ()
        out.append((kind, name, table, detail))
    return tuple(out)


def _own_schema() -> tuple:
    db = sqlite3.connect(":memory:")
    try:
        db.executescript(_SCHEMA)
        return _schema_of(db)
    finally:
        db.close()


_OWN_SCHEMA = _own_schema()


def _check_id(value: Any, what: str = "record_id") -> int:
    """``value`` as an int if it is an integer (``int`` or a numpy integer, not a ``bool``)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{what} must be an integer record id, got {type(value).__name__} {value!r:.40}")
    return int(value)


@dataclass(frozen=True)
class MemoryRecord:
    """One stored record.

    Attributes
    ----------
    id
        The store's identifier of the record, increasing in the order records were added.
    collection
        The named group the record belongs to (``"views"``, ``"encounters"``, ...).
    label
        Its label: a category name for the open-ended learner, an object name for LOC recall.
    array
        The stored array, with the dtype and shape it was added with (read-only).
    meta
        The metadata dict it was added with (JSON types only).
    """

    id: int
    collection: str
    label: str
    array: np.ndarray = field(repr=False)
    meta: dict = field(default_factory=dict)


def _check_name(value: Any, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ValueError(f"{what} must be a non-empty string, got {value!r}")
    return value


def _encode_array(array: Any) -> bytes:
    arr = np.asarray(array)
    if arr.dtype == object or arr.dtype.kind not in "biufc":
        raise ValueError(f"a memory record holds a numeric array, got dtype {arr.dtype}")
    if arr.dtype.kind in "fc" and not np.all(np.isfinite(arr)):
        raise ValueError("a memory record's array must be finite (it holds NaN or infinity)")
    buffer = io.BytesIO()
    np.save(buffer, arr, allow_pickle=False)
    return buffer.getvalue()


def _decode_array(blob: bytes) -> np.ndarray:
    arr = np.load(io.BytesIO(blob), allow_pickle=False)
    arr.setflags(write=False)
    return arr


def _encode_meta(meta: Mapping[str, Any] | None) -> str:
    if meta is None:
        return "{}"
    if not isinstance(meta, Mapping):
        raise ValueError(f"meta must be a dict, got {type(meta).__name__}")

    def plain(value):
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"meta values must be finite numbers, got {value}")
        if isinstance(value, Mapping):
            return {str(k): plain(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        if value is None or isinstance(value, (str, int, float, bool)):
            return value
        raise ValueError(f"meta values must be JSON numbers, strings, lists or dicts, got {type(value).__name__}")

    return json.dumps(plain(dict(meta)), sort_keys=True, allow_nan=False)


class MemoryStore:
    """An embedded SQLite store of labelled arrays (the memory of chapters "Recognition in LOC"
    and "Open-ended category learning").

    Every method that changes the store commits before it returns, unless it runs inside
    :meth:`transaction`, in which case the whole block is committed at its end, or rolled back
    if it raises: a block of changes is kept whole or not at all.

    Parameters
    ----------
    path
        A database file (created with its folder when missing), or ``":memory:"`` (the default)
        for a store that disappears when closed.
    """

    def __init__(self, path: str | Path = ":memory:") -> None:
        if isinstance(path, Path) or (isinstance(path, str) and path != ":memory:"):
            path = Path(path)
            if path.exists() and path.is_dir():
                raise ValueError(f"memory store path is a folder, not a file: {path}")
            path.parent.mkdir(parents=True, exist_ok=True)
            target = str(path)
        elif path == ":memory:":
            target = path
        else:
            raise ValueError(f"path must be a file path or ':memory:', got {path!r}")
        self.path = target
        self._lock = threading.RLock()
        self._depth = 0
        # isolation_level=None: we issue BEGIN/COMMIT ourselves, so a transaction spans exactly
        # what the caller asked for.
        self._db = sqlite3.connect(target, isolation_level=None, check_same_thread=False)
        try:
            self._check_own(adopt=False)  # before anything is written, the journal mode included
            self._db.execute("PRAGMA journal_mode=WAL" if target != ":memory:" else "PRAGMA journal_mode=MEMORY")
            self._db.execute("PRAGMA synchronous=FULL")
            self._db.execute("BEGIN IMMEDIATE")  # another process may be creating the store right now
            try:
                self._check_own(adopt=True)
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")
        except sqlite3.DatabaseError as exc:
            self._db.close()
            raise ValueError(f"{target} is not a recoglib memory store (SQLite says: {exc})") from exc
        except BaseException:
            self._db.close()
            raise

    def _check_own(self, adopt: bool) -> None:
        """Refuse a database that is not a memory store (module docstring); with ``adopt``, create
        the schema in an empty one and mark it (inside the caller's transaction)."""
        db = self._db
        app_id = int(db.execute("PRAGMA application_id").fetchone()[0])
        version = int(db.execute("PRAGMA user_version").fetchone()[0])
        schema = _schema_of(db)
        where = f"{self.path} is not a recoglib memory store"
        if app_id not in (0, APPLICATION_ID):
            raise ValueError(
                f"{where}: its SQLite application_id is {app_id:#010x}, a store's is {APPLICATION_ID:#010x}"
            )
        if app_id == APPLICATION_ID and version != SCHEMA_VERSION:
            raise ValueError(f"{where}: it says schema version {version}, this recoglib reads version {SCHEMA_VERSION}")
        if app_id == 0 and version != 0:
            raise ValueError(f"{where}: it has no recoglib application_id and user_version {version}")
        if schema and schema != _OWN_SCHEMA:
            names = [f"{kind} {name}" for kind, name, _, _ in schema]
            raise ValueError(f"{where}: it holds {', '.join(names)}, not exactly the store's records table and index")
        if not schema and app_id == APPLICATION_ID:
            raise ValueError(f"{where}: it is marked as one but its records table is missing")
        if adopt and app_id == 0:  # empty, or a store of an earlier recoglib (no mark, the same schema)
            if not schema:
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        db.execute(statement)
            db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")

    # --- life cycle -----------------------------------------------------------------------
    def close(self) -> None:
        """Close the database (everything is already committed)."""
        if self._db is not None:
            self._db.close()
            self._db = None

    def __enter__(self) -> MemoryStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._db is None else f"{self.count()} records"
        return f"MemoryStore({self.path!r}, {state})"

    def _conn(self) -> sqlite3.Connection:
        if self._db is None:
            raise ValueError("this memory store is closed")
        return self._db

    @contextmanager
    def transaction(self) -> Iterator[MemoryStore]:
        """Group changes: all of them are kept, or (if the block raises) none.

        Transactions nest; only the outermost one commits.
        """
        with self._lock:
            db = self._conn()
            outer = self._depth == 0
            if outer:
                db.execute("BEGIN IMMEDIATE")
            self._depth += 1
            try:
                yield self
            except BaseException:
                self._depth -= 1
                if outer:
                    db.execute("ROLLBACK")
                raise
            self._depth -= 1
            if outer:
                db.execute("COMMIT")

    # --- writing --------------------------------------------------------------------------
    def add(self, collection: str, label: str, array: Any, meta: Mapping[str, Any] | None = None) -> int:
        """Store one record and return its id."""
        return self.add_many(collection, [(label, array, meta)])[0]

    def add_many(self, collection: str, items: Iterable[tuple]) -> list[int]:
        """Store several ``(label, array)`` or ``(label, array, meta)`` items at once, atomically.

        Every item is checked before anything is written, so a bad item leaves the store as it was.
        """
        _check_name(collection, "collection")
        rows = []
        for n, item in enumerate(items):
            if not isinstance(item, tuple) or len(item) not in (2, 3):
                raise ValueError(f"item {n} must be (label, array) or (label, array, meta), got {item!r:.80}")
            label, array = item[0], item[1]
            meta = item[2] if len(item) == 3 else None
            rows.append((collection, _check_name(label, "label"), _encode_array(array), _encode_meta(meta)))
        ids = []
        with self.transaction():
            for row in rows:
                cur = self._conn().execute(
                    "INSERT INTO records (collection, label, array, meta) VALUES (?, ?, ?, ?)", row
                )
                ids.append(int(cur.lastrowid))
        return ids

    def remove(self, record_id: int) -> None:
        """Delete one record; an id that is not in the store is an error."""
        record_id = _check_id(record_id)
        with self.transaction():
            cur = self._conn().execute("DELETE FROM records WHERE id = ?", (record_id,))
            if cur.rowcount == 0:
                raise ValueError(f"no record with id {int(record_id)} in this memory store")

    def clear(self, collection: str) -> int:
        """Delete every record of ``collection``; returns how many were deleted."""
        _check_name(collection, "collection")
        with self.transaction():
            cur = self._conn().execute("DELETE FROM records WHERE collection = ?", (collection,))
        return int(cur.rowcount)

    # --- reading --------------------------------------------------------------------------
    def records(self, collection: str, label: str | None = None) -> list[MemoryRecord]:
        """The records of ``collection`` (of one ``label`` if given), in the order they were added."""
        _check_name(collection, "collection")
        sql = "SELECT id, collection, label, array, meta FROM records WHERE collection = ?"
        args: tuple = (collection,)
        if label is not None:
            sql += " AND label = ?"
            args += (_check_name(label, "label"),)
        with self._lock:
            rows = self._conn().execute(sql + " ORDER BY id", args).fetchall()
        return [MemoryRecord(int(i), c, lab, _decode_array(a), json.loads(m)) for i, c, lab, a, m in rows]

    def get(self, record_id: int) -> MemoryRecord:
        """One record by id (an integer: ``TypeError`` for a float or a bool)."""
        record_id = _check_id(record_id)
        with self._lock:
            row = (
                self._conn()
                .execute("SELECT id, collection, label, array, meta FROM records WHERE id = ?", (int(record_id),))
                .fetchone()
            )
        if row is None:
            raise ValueError(f"no record with id {int(record_id)} in this memory store")
        i, c, lab, a, m = row
        return MemoryRecord(int(i), c, lab, _decode_array(a), json.loads(m))

    def labels(self, collection: str) -> list[str]:
        """The labels of ``collection``, in the order each was first stored."""
        _check_name(collection, "collection")
        with self._lock:
            rows = (
                self._conn()
                .execute(
                    "SELECT label FROM records WHERE collection = ? GROUP BY label ORDER BY MIN(id)", (collection,)
                )
                .fetchall()
            )
        return [r[0] for r in rows]

    def collections(self) -> list[str]:
        """The names of the collections that hold records."""
        with self._lock:
            rows = self._conn().execute("SELECT collection FROM records GROUP BY collection ORDER BY MIN(id)")
            return [r[0] for r in rows.fetchall()]

    def count(self, collection: str | None = None, label: str | None = None) -> int:
        """How many records the store (or a collection, or one label in it) holds."""
        if collection is None:
            if label is not None:
                raise ValueError("count(label=...) needs the collection too")
            sql, args = "SELECT COUNT(*) FROM records", ()
        else:
            _check_name(collection, "collection")
            sql, args = "SELECT COUNT(*) FROM records WHERE collection = ?", (collection,)
            if label is not None:
                sql += " AND label = ?"
                args += (_check_name(label, "label"),)
        with self._lock:
            return int(self._conn().execute(sql, args).fetchone()[0])
