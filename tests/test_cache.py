"""recoglib.cache: atomic cache entries with a digest of their bytes and of what they were made from,
and every cache of the package going through it (views, meshes, collision pieces, textures, weight
trials, open-ended descriptors): a damaged or out-of-date entry is warned about once, by name,
removed and rebuilt equal to a fresh one."""

import json
import multiprocessing
import warnings
from pathlib import Path

import numpy as np
import pytest

from recoglib import cache as C
from recoglib.cache import CacheWarning, cached, read_entry, record_path, save_npz, write_entry

# ----------------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------------


def _warnings_of(fn):
    """(fn(), the CacheWarning messages it raised)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        value = fn()
    return value, [str(w.message) for w in caught if issubclass(w.category, CacheWarning)]


def _one_warning(fn, path: Path, what: str):
    """fn() warns exactly once, naming ``path`` and saying ``what``; its value."""
    value, messages = _warnings_of(fn)
    assert len(messages) == 1, messages
    assert str(path) in messages[0] and what in messages[0], messages[0]
    return value


def _no_warning(fn):
    value, messages = _warnings_of(fn)
    assert messages == [], messages
    return value


def _truncate(path: Path, keep: float = 0.5) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])


class _Builder:
    """A build function that writes ``payload`` and counts its calls."""

    def __init__(self, payload: bytes = b"0123456789" * 10):
        self.payload, self.calls = payload, 0

    def __call__(self, tmp: Path) -> None:
        self.calls += 1
        tmp.write_bytes(self.payload)


# ----------------------------------------------------------------------------------------------
# the layer
# ----------------------------------------------------------------------------------------------


def test_an_entry_is_built_once_with_its_record_and_no_temporary_files(tmp_path):
    build = _Builder()
    path = tmp_path / "e.bin"
    assert _no_warning(lambda: cached(path, {"a": 1}, build)) == path
    assert cached(path, {"a": 1}, build) == path and build.calls == 1
    record = json.loads(record_path(path).read_text())
    assert record["size"] == 100 and record["format"] == "recoglib-cache-1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e.bin", "e.bin.sha256"]
    # another key for the same file: made from other parameters
    _one_warning(lambda: cached(path, {"a": 2}, build), path, "other parameters or source files")
    assert build.calls == 2 and cached(path, {"a": 2}, build) == path and build.calls == 2


@pytest.mark.parametrize(
    "damage, what",
    [
        (lambda p: _truncate(p), "truncated"),
        (lambda p: p.write_bytes(p.read_bytes()[:-1] + b"X"), "SHA-256"),
        (lambda p: record_path(p).write_text("{not json"), "digest record"),
        (lambda p: record_path(p).write_bytes(b"\xff\xfe"), "digest record"),
        (lambda p: record_path(p).write_text('{"format": "x", "size": 1, "sha256": "", "made_from": ""}'), "format"),
    ],
)
def test_a_damaged_entry_is_warned_about_once_removed_and_rebuilt(tmp_path, damage, what):
    build = _Builder()
    path = cached(tmp_path / "e.bin", {"a": 1}, build)
    damage(path)
    assert _one_warning(lambda: cached(path, {"a": 1}, build), path, what) == path
    assert path.read_bytes() == build.payload and build.calls == 2
    _no_warning(lambda: cached(path, {"a": 1}, build))
    assert build.calls == 2


def test_an_entry_without_its_record_is_missing_not_damaged(tmp_path):
    build = _Builder()
    path = tmp_path / "old.bin"
    path.write_bytes(b"written by the code before the cache layer")
    _no_warning(lambda: cached(path, {"a": 1}, build))
    assert path.read_bytes() == build.payload and build.calls == 1
    path.unlink()  # the record alone left behind
    _no_warning(lambda: cached(path, {"a": 1}, build))
    assert build.calls == 2


def test_an_entry_made_from_a_changed_source_file_is_rebuilt(tmp_path):
    source = tmp_path / "mesh.obj"
    source.write_text("v 0 0 0\n")
    calls = []

    def build(tmp):
        calls.append(1)
        tmp.write_text(source.read_text().upper())

    path = cached(tmp_path / "derived.txt", {"k": 1}, build, sources=[source])
    source.write_text("v 1 1 1\n")
    _one_warning(lambda: cached(path, {"k": 1}, build, sources=[source]), path, "a source changed")
    assert path.read_text() == "V 1 1 1\n" and len(calls) == 2
    _no_warning(lambda: cached(path, {"k": 1}, build, sources=[source]))
    assert len(calls) == 2


def test_an_entry_its_loader_cannot_read_is_rebuilt(tmp_path):
    path = tmp_path / "r.json"
    good = lambda tmp: tmp.write_text('{"x": 1}')  # noqa: E731
    assert cached(path, {}, good, load=lambda p: json.loads(p.read_text())) == {"x": 1}
    write_entry(path, {}, lambda tmp: tmp.write_text('{"x": '))  # sound digests, bad JSON
    value = _one_warning(lambda: cached(path, {}, good, load=lambda p: json.loads(p.read_text())), path, "JSONDecode")
    assert value == {"x": 1}
    C.remove_entry(path)
    assert not path.exists() and not record_path(path).exists()
    with pytest.raises(ValueError, match=r"r.json cannot be read just after it was built"):
        cached(path, {}, lambda tmp: tmp.write_text("["), load=lambda p: json.loads(p.read_text()))
    assert list(tmp_path.iterdir()) == []  # an unreadable build is not kept


def test_read_entry_and_write_entry(tmp_path):
    path = tmp_path / "a.npz"
    assert read_entry(path, {"q": 1}) is None
    write_entry(path, {"q": 1}, lambda tmp: np.savez(tmp, q=np.arange(3)))
    assert path.is_file() and not list(tmp_path.glob(".*"))
    with np.load(read_entry(path, {"q": 1})) as z:
        assert z["q"].tolist() == [0, 1, 2]
    _truncate(path)
    assert _one_warning(lambda: read_entry(path, {"q": 1}), path, "truncated") is None
    assert not path.exists() and not record_path(path).exists()


def test_bad_arguments_are_refused_by_name(tmp_path):
    build = _Builder()
    with pytest.raises(ValueError, match="key must be a mapping"):
        cached(tmp_path / "e", ["a"], build)
    with pytest.raises(ValueError, match="key must be plain JSON data"):
        cached(tmp_path / "e", {"a": object()}, build)
    with pytest.raises(ValueError, match="key must be plain JSON data"):
        cached(tmp_path / "e", {"a": float("nan")}, build)
    with pytest.raises(ValueError, match="source file not found: .*none.obj"):
        cached(tmp_path / "e", {}, build, sources=[tmp_path / "none.obj"])
    with pytest.raises(ValueError, match="sources must be a sequence of paths"):
        cached(tmp_path / "e", {}, build, sources=str(tmp_path))
    with pytest.raises(RuntimeError, match="wrote no file"):
        cached(tmp_path / "e", {}, lambda tmp: None)

    def failing(tmp):
        tmp.write_bytes(b"half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        cached(tmp_path / "e", {}, failing)
    assert list(tmp_path.iterdir()) == []  # no temporary file left, no entry


@pytest.mark.parametrize("compress", [True, False])
def test_save_npz_writes_what_numpy_reads_at_the_given_path(tmp_path, compress):
    arrays = {"rgb": np.arange(60, dtype=np.uint8).reshape(4, 5, 3), "name": np.array("arm"), "T": np.eye(4)}
    path = tmp_path / "entry.tmp"  # no .npz appended
    save_npz(path, arrays, compress=compress)
    assert path.is_file() and not (tmp_path / "entry.tmp.npz").exists()
    with np.load(path, allow_pickle=False) as z:
        assert sorted(z.files) == sorted(arrays)
        assert all(np.array_equal(z[k], v) and z[k].dtype == np.asarray(v).dtype for k, v in arrays.items())


def test_save_npz_compresses_and_refuses_what_needs_pickle(tmp_path):
    flat = {"zeros": np.zeros((200, 200))}
    save_npz(tmp_path / "small.npz", flat)
    save_npz(tmp_path / "large.npz", flat, compress=False)
    assert (tmp_path / "small.npz").stat().st_size < 0.05 * (tmp_path / "large.npz").stat().st_size
    with pytest.raises(ValueError, match="'bad' holds Python objects"):
        save_npz(tmp_path / "bad.npz", {"bad": np.array([{"a": 1}], dtype=object)})
    with pytest.raises(ValueError, match="arrays is empty"):
        save_npz(tmp_path / "empty.npz", {})


def test_source_digests_are_memoised_only_for_files_not_modified_lately(tmp_path, monkeypatch):
    source = tmp_path / "s.bin"
    source.write_bytes(b"abc")
    first = C.file_digest(source)
    assert str(source.resolve()) not in C._digests  # just written: hashed again on every call
    source.write_bytes(b"abd")  # same size, maybe the same time stamp
    assert C.file_digest(source) != first
    monkeypatch.setattr(C, "RACY_SECONDS", -1e9)
    assert C.file_digest(source) == C._digests[str(source.resolve())][1]


def _fill(path: str, barrier) -> str:
    """Fill the entry ``path`` at the same moment as the other process; its digest and content."""
    barrier.wait()

    def build(tmp):
        np.savez_compressed(tmp, x=np.arange(20000) % 7)

    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheWarning)
        with np.load(cached(path, {"x": 7}, build)) as z:
            return C._sha256_of(Path(path)) + str(int(z["x"].sum()))


def _fill_many(path: str, barrier, n: int, queue) -> None:
    try:
        queue.put([_fill(f"{path}-{k}.npz", barrier) for k in range(n)])
    except BaseException as exc:  # pragma: no cover - reported by the test
        queue.put(repr(exc))


def test_two_processes_filling_one_entry_at_once_agree(tmp_path):
    ctx = multiprocessing.get_context("spawn")
    barrier, queue = ctx.Barrier(2), ctx.Queue()
    procs = [ctx.Process(target=_fill_many, args=(str(tmp_path / "e"), barrier, 10, queue)) for _ in range(2)]
    for p in procs:
        p.start()
    results = [queue.get(timeout=120) for _ in procs]
    for p in procs:
        p.join(timeout=60)
    assert all(isinstance(r, list) for r in results), results
    assert results[0] == results[1]
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
    for k in range(10):
        assert C.entry_problem(tmp_path / f"e-{k}.npz", C.made_from({"x": 7})) is None


# ----------------------------------------------------------------------------------------------
# the package's caches
# ----------------------------------------------------------------------------------------------


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def _fresh(fn, cache_root: Path, monkeypatch, name: str):
    """fn() with an empty cache."""
    monkeypatch.setenv("RECOGLIB_CACHE", str(cache_root.parent / name))
    try:
        return fn()
    finally:
        monkeypatch.setenv("RECOGLIB_CACHE", str(cache_root))


def test_a_truncated_collision_or_visual_obj_is_rebuilt(cache, monkeypatch):
    from recoglib.sim import objects as O

    mug = O.ObjectSpec("mug", "mesh", mesh=O.MeshSpec.of("mug"))
    for get in (O.collision_obj_path, O.visual_obj_path):
        path = get(mug)
        first = path.read_bytes()
        _truncate(path, 0.6)
        assert _one_warning(lambda get=get: get(mug), path, "truncated") == path
        assert path.read_bytes() == first == _fresh(lambda get=get: get(mug).read_bytes(), cache, monkeypatch, "b")
    # the collision OBJ keeps every convex piece (the mug's handle included)
    assert O.collision_obj_path(mug).read_text().count("\no hull_") == len(mug.geometry.hull_points()) > 1


def test_a_truncated_texture_is_rebuilt(cache, monkeypatch):
    from recoglib.sim.textures import TextureSpec, texture_path

    spec = TextureSpec("stripes", ((0.9, 0.9, 0.9), (0.1, 0.2, 0.7)))
    path = texture_path(spec, seed=3)
    _truncate(path)
    assert _one_warning(lambda: texture_path(spec, seed=3), path, "truncated") == path
    assert path.read_bytes() == _fresh(lambda: texture_path(spec, seed=3).read_bytes(), cache, monkeypatch, "b")


def _box():
    from recoglib.sim import ObjectSpec

    return ObjectSpec("thing", "box", (0.08, 0.06, 0.05), color=(0.9, 0.9, 0.8))


def test_a_truncated_view_is_rebuilt_equal_to_a_fresh_one(cache, monkeypatch):
    from recoglib.views import Viewpoint, ViewSource

    vp = Viewpoint(20.0, 40.0)
    with ViewSource(with_depth=True) as src:
        first = src.view(_box(), vp)
        path = cache / "views" / f"{src.key(_box(), vp)}.npz"
        _truncate(path)
        again = _one_warning(lambda: src.view(_box(), vp), path, "truncated")
        assert (src.rendered, src.from_cache) == (2, 0)
        cached_view = _no_warning(lambda: src.view(_box(), vp))
        assert src.from_cache == 1
    with ViewSource(with_depth=True) as src:
        fresh = _fresh(lambda: src.view(_box(), vp), cache, monkeypatch, "fresh")
    for v in (again, cached_view, fresh):
        np.testing.assert_array_equal(v.rgb, first.rgb)
        np.testing.assert_array_equal(v.depth, first.depth)
        assert v.source == first.source


def _render_from_a_damaged_mesh(out: str) -> None:
    """What the code before the cache layer did: a truncated visual OBJ accepted as it was, and a
    view rendered from it (in a process of its own: pybullet keeps a mesh file it has read, by its
    name, for the rest of the process)."""
    from recoglib.sim.objects import mesh_entry_key, visual_obj_path
    from recoglib.views import Viewpoint, ViewSource

    obj = visual_obj_path(_box())
    text = obj.read_text().splitlines(keepends=True)
    faces = [i for i, line in enumerate(text) if line.startswith("f ")]
    write_entry(obj, mesh_entry_key(_box()), lambda tmp: tmp.write_text("".join(text[: faces[len(faces) // 3]])))
    with ViewSource() as src:
        np.save(out, src.view(_box(), Viewpoint(0.0, 40.0)).rgb)


def test_a_view_rendered_from_a_damaged_mesh_is_not_served_once_the_mesh_is_repaired(cache, monkeypatch, tmp_path):
    from recoglib.sim.objects import visual_obj_path
    from recoglib.views import Viewpoint, ViewSource

    box, vp = _box(), Viewpoint(0.0, 40.0)
    child = multiprocessing.get_context("spawn").Process(
        target=_render_from_a_damaged_mesh, args=(str(tmp_path / "damaged.npy"),)
    )
    child.start()
    child.join(timeout=180)
    assert child.exitcode == 0
    damaged = np.load(tmp_path / "damaged.npy")
    obj = visual_obj_path(box)  # the damaged OBJ, accepted by its (matching) record
    obj.unlink()  # the mesh repaired: rebuilt on the next call
    with ViewSource() as src:
        path = cache / "views" / f"{src.key(box, vp)}.npz"
        repaired = _one_warning(lambda: src.view(box, vp), path, "a source changed")
        assert src.rendered == 1
    with ViewSource() as src:
        fresh = _fresh(lambda: src.view(box, vp), cache, monkeypatch, "fresh")
    assert not np.array_equal(damaged, fresh.rgb)
    np.testing.assert_array_equal(repaired.rgb, fresh.rgb)


def test_an_edited_mesh_file_gives_new_views(cache, tmp_path):
    from recoglib.sim import ObjectSpec
    from recoglib.sim.generators import box_mesh
    from recoglib.views import Viewpoint, ViewSource

    source = tmp_path / "part.obj"
    box_mesh((0.05, 0.05, 0.05)).to_obj(source)
    vp = Viewpoint(0.0, 40.0)
    with ViewSource() as src:
        before = src.view(ObjectSpec.from_mesh_file(source), vp)
        box_mesh((0.05, 0.08, 0.05)).to_obj(source)
        after = _no_warning(lambda: src.view(ObjectSpec.from_mesh_file(source), vp))
        assert src.rendered == 2 and not np.array_equal(before.rgb, after.rgb)


def test_weight_trial_records_damaged_or_edited_are_recomputed(cache):
    from recoglib.weight.cache import cached_record, record_key

    description = {"object": "mug", "seed": 1}
    calls = []

    def compute():
        calls.append(1)
        return {"mass_g": 412.5, "code": "ok"}

    first = cached_record("weight_trials", description, compute)
    path = cache / "weight_trials" / f"{record_key(description)}.json"
    assert path.is_file() and cached_record("weight_trials", description, compute) == first and len(calls) == 1
    path.write_text(path.read_text().replace("412.5", "999.5"))  # an edited value, the same length
    assert _one_warning(lambda: cached_record("weight_trials", description, compute), path, "SHA-256") == first
    _truncate(path)
    assert _one_warning(lambda: cached_record("weight_trials", description, compute), path, "truncated") == first
    assert len(calls) == 3 and json.loads(path.read_text()) == first
    with pytest.raises(ValueError, match="compute must return a dict"):
        cached_record("weight_trials", {"other": 1}, lambda: [1, 2])


def test_open_ended_descriptors_damaged_are_recomputed(cache, monkeypatch):
    from recoglib.openended.evaluation import describe_views
    from recoglib.openended.spin_image import SpinImageParams

    g = np.random.default_rng(0)

    class _View:
        def __init__(self, n):
            self.points = g.uniform(-0.03, 0.03, (n, 3))
            self.viewpoint = np.array([0.5, 0.0, 0.5])

    views, params = [_View(60), _View(80)], SpinImageParams()
    first = describe_views(views, params, cache_key="two-views")
    (path,) = (cache / "openended" / "descriptors").glob("*.npz")
    _truncate(path)
    again = _one_warning(lambda: describe_views(views, params, cache_key="two-views"), path, "truncated")
    fresh = _fresh(lambda: describe_views(views, params, cache_key="two-views"), cache, monkeypatch, "b")
    for a, b, c in zip(first, again, fresh, strict=True):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)


def test_a_truncated_open_ended_view_set_is_rebuilt(cache):
    from recoglib.openended.views import load_openended_catalogue, render_scene_views, scene_plans

    main = [n for n, e in load_openended_catalogue().items() if e["role"] == "main"]
    plans = scene_plans(main, 1, 0, n_unknown=0, seed=0)
    first = render_scene_views(plans)
    (path,) = (cache / "openended" / "views").glob("*.npz")
    _truncate(path, 0.9)
    again = _one_warning(lambda: render_scene_views(plans), path, "truncated")
    assert again.scores == first.scores and len(again.views) == len(first.views) > 0
    for a, b in zip(first.views, again.views, strict=True):
        np.testing.assert_array_equal(a.points, b.points)
        assert (a.label, a.object, a.precision, a.iou) == (b.label, b.object, b.precision, b.iou)
