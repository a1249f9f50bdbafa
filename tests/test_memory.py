"""The embedded SQLite memory: round trip, persistence, atomicity, survival of a killed writer, only its own
database, integer ids only."""

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from recoglib.memory import _SCHEMA, APPLICATION_ID, SCHEMA_VERSION, MemoryStore, _encode_array
from recoglib.paths import REPO_DIR


def test_round_trip_keeps_dtype_shape_values_and_meta():
    a = np.arange(12, dtype=np.float32).reshape(3, 4) / 7
    b = np.array([1, 2, 3], dtype=np.int64)
    with MemoryStore() as store:
        ia = store.add("views", "mug", a, meta={"object": "mug-1", "view": 3, "pose": np.array([0.1, 0.2])})
        ib = store.add("views", "vase", b)
        assert ib > ia
        recs = store.records("views")
        assert [r.label for r in recs] == ["mug", "vase"]
        assert recs[0].array.dtype == np.float32 and recs[0].array.shape == (3, 4)
        np.testing.assert_array_equal(recs[0].array, a)
        assert recs[0].meta == {"object": "mug-1", "view": 3, "pose": [0.1, 0.2]}
        assert recs[1].meta == {}
        assert not recs[0].array.flags.writeable
        np.testing.assert_array_equal(store.get(ib).array, b)


def test_labels_in_teaching_order_and_counts():
    with MemoryStore() as store:
        for label in ["plate", "mug", "plate", "bowl", "mug"]:
            store.add("views", label, np.zeros(2))
        store.add("encounters", "box-3", np.ones(6))
        assert store.labels("views") == ["plate", "mug", "bowl"]
        assert store.count() == 6
        assert store.count("views") == 5
        assert store.count("views", "mug") == 2
        assert store.collections() == ["views", "encounters"]
        assert [r.label for r in store.records("views", "plate")] == ["plate", "plate"]


def test_survives_close_and_reopen(tmp_path):
    path = tmp_path / "sub" / "memory.sqlite"
    with MemoryStore(path) as store:
        store.add_many("views", [("mug", np.eye(3)), ("vase", np.ones((2, 2)), {"n": 1})])
    with MemoryStore(path) as store:
        assert store.labels("views") == ["mug", "vase"]
        np.testing.assert_array_equal(store.records("views", "mug")[0].array, np.eye(3))
        assert store.records("views", "vase")[0].meta == {"n": 1}


def test_add_many_checks_every_item_before_writing():
    with MemoryStore() as store:
        store.add("views", "mug", np.zeros(3))
        with pytest.raises(ValueError, match="finite"):
            store.add_many("views", [("bowl", np.zeros(3)), ("bowl", np.array([1.0, np.nan]))])
        assert store.count("views") == 1


def test_transaction_rolls_back_as_a_whole():
    with MemoryStore() as store:
        with pytest.raises(RuntimeError):
            with store.transaction():
                store.add("views", "mug", np.zeros(3))
                store.add("views", "bowl", np.zeros(3))
                raise RuntimeError("interrupted")
        assert store.count() == 0
        with store.transaction():
            store.add("views", "mug", np.zeros(3))
            with store.transaction():  # nested: committed with the outer block
                store.add("views", "bowl", np.zeros(3))
        assert store.count() == 2


def test_remove_and_clear():
    with MemoryStore() as store:
        ids = store.add_many("views", [("mug", np.zeros(1)), ("mug", np.ones(1)), ("cup", np.ones(1))])
        store.remove(ids[0])
        assert store.count("views", "mug") == 1
        with pytest.raises(ValueError, match="no record with id"):
            store.remove(ids[0])
        assert store.clear("views") == 2
        assert store.count() == 0


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda s: s.add("", "mug", np.zeros(1)), "collection must be a non-empty string"),
        (lambda s: s.add("views", "  ", np.zeros(1)), "label must be a non-empty string"),
        (lambda s: s.add("views", "mug", np.array(["a", "b"])), "numeric array"),
        (lambda s: s.add("views", "mug", np.zeros(1), meta=[1, 2]), "meta must be a dict"),
        (lambda s: s.add("views", "mug", np.zeros(1), meta={"x": object()}), "meta values"),
        (lambda s: s.add("views", "mug", np.zeros(1), meta={"x": float("inf")}), "finite"),
        (lambda s: s.add_many("views", [("mug",)]), "item 0 must be"),
        (lambda s: s.get(99), "no record with id 99"),
        (lambda s: s.count(label="mug"), "needs the collection"),
    ],
)
def test_bad_input_is_refused_with_a_message(call, message):
    with MemoryStore() as store:
        with pytest.raises(ValueError, match=message):
            call(store)
        assert store.count() == 0


def test_closed_store_and_bad_files(tmp_path):
    store = MemoryStore()
    store.close()
    with pytest.raises(ValueError, match="closed"):
        store.count()
    with pytest.raises(ValueError, match="folder"):
        MemoryStore(tmp_path)
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not a database" * 100)
    with pytest.raises(ValueError, match="not a recoglib memory store"):
        MemoryStore(junk)


@pytest.mark.parametrize("bad", [1.7, 1.0, True, False, np.bool_(True), "1", None, [1], np.float64(1.0)])
def test_record_ids_are_integers_only(bad):
    with MemoryStore() as store:
        store.add("views", "mug", np.zeros(2))
        for method in (store.get, store.remove):
            with pytest.raises(TypeError, match="record_id must be an integer record id"):
                method(bad)
        assert store.count() == 1


def test_numpy_integer_ids_are_fine():
    with MemoryStore() as store:
        ids = store.add_many("views", [("mug", np.zeros(2)), ("vase", np.ones(2))])
        assert store.get(np.int64(ids[1])).label == "vase" and store.get(np.int32(ids[0])).label == "mug"
        store.remove(np.uint8(ids[0]))
        assert store.count() == 1


def _read(path, sql):
    db = sqlite3.connect(path)
    try:
        return db.execute(sql).fetchall()
    finally:
        db.close()


def test_a_new_store_is_marked_as_its_own(tmp_path):
    path = tmp_path / "memory.sqlite"
    with MemoryStore(path) as store:
        store.add("views", "mug", np.zeros(2))
    assert _read(path, "PRAGMA application_id") == [(APPLICATION_ID,)]
    assert _read(path, "PRAGMA user_version") == [(SCHEMA_VERSION,)]
    with MemoryStore(path) as store:
        assert store.count() == 1


def test_a_store_of_the_previous_version_still_opens_and_is_marked(tmp_path):
    path = tmp_path / "old.sqlite"
    db = sqlite3.connect(path)  # what recoglib wrote before stores were marked: the schema, no application id
    db.executescript(_SCHEMA)
    blob = _encode_array(np.eye(2))
    db.execute("INSERT INTO records (collection, label, array, meta) VALUES ('views', 'mug', ?, '{}')", (blob,))
    db.commit()
    db.close()
    assert _read(path, "PRAGMA application_id") == [(0,)]
    with MemoryStore(path) as store:
        assert store.labels("views") == ["mug"]
        np.testing.assert_array_equal(store.records("views")[0].array, np.eye(2))
    assert _read(path, "PRAGMA application_id") == [(APPLICATION_ID,)]


def _foreign(path, *statements):
    db = sqlite3.connect(path)
    for statement in statements:
        db.execute(statement)
    db.commit()
    db.close()
    return path


@pytest.mark.parametrize(
    "statements, message",
    [
        (["CREATE TABLE notes (id INTEGER PRIMARY KEY, text TEXT)"], "holds table notes"),
        (["PRAGMA application_id = 1234"], "application_id is 0x000004d2"),
        (["CREATE TABLE records (id INTEGER PRIMARY KEY, text TEXT)"], "holds table records"),
        ([s for s in _SCHEMA.split(";") if s.strip()] + ["CREATE TABLE extra (x)"], "table extra"),
        ([s for s in _SCHEMA.split(";") if s.strip()] + ["PRAGMA user_version = 7"], "user_version 7"),
        ([f"PRAGMA application_id = {APPLICATION_ID}", "PRAGMA user_version = 1"], "records table is missing"),
        (
            [s for s in _SCHEMA.split(";") if s.strip()] + [f"PRAGMA application_id = {APPLICATION_ID}"],
            "says schema version 0, this recoglib reads version 1",
        ),
    ],
)
def test_another_applications_database_is_refused_and_left_as_it_was(tmp_path, statements, message):
    path = _foreign(tmp_path / "other.db", *statements)
    before = path.read_bytes()
    schema = _read(path, "SELECT type, name, sql FROM sqlite_master")
    with pytest.raises(ValueError, match=f"is not a recoglib memory store: .*{message}"):
        MemoryStore(path)
    assert _read(path, "SELECT type, name, sql FROM sqlite_master") == schema  # no table added
    assert path.read_bytes() == before and _read(path, "PRAGMA journal_mode") == [("delete",)]


_TEACHER = textwrap.dedent(
    """
    import sys, numpy as np
    from recoglib.memory import _SCHEMA, APPLICATION_ID, SCHEMA_VERSION, MemoryStore, _encode_array
    store = MemoryStore(sys.argv[1])
    i = 0
    while True:   # teach batches of 5 views for ever, until killed
        store.add_many("views", [(f"cat{i % 3}", np.full((20, 50), float(i)), {"batch": i}) for _ in range(5)])
        i += 1
        if i == 3:
            print("ready", flush=True)
    """
)


def test_a_killed_teacher_leaves_only_whole_batches(tmp_path):
    """Kill a process in the middle of teaching: every batch it taught is there, whole, and
    nothing half-written is."""
    path = tmp_path / "memory.sqlite"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO_DIR), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-c", _TEACHER, str(path)], stdout=subprocess.PIPE, env=env)
    try:
        assert proc.stdout.readline().strip() == b"ready"
        time.sleep(0.3)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    with MemoryStore(path) as store:
        records = store.records("views")
        n = len(records)
        assert n >= 15 and n % 5 == 0
        batches = [r.meta["batch"] for r in records]
        assert batches == sorted(batches)
        assert all(batches.count(b) == 5 for b in set(batches))
        assert all(float(r.array[0, 0]) == r.meta["batch"] for r in records)
        store.add("views", "after", np.zeros(1))  # the store is usable after the crash
        assert store.count("views") == n + 1
