"""The cue categoriser's cache (recoglib.cues.categoriser.fit_categoriser): arrays and JSON, no pickle; a
restored categoriser predicts bit for bit as the freshly fitted one; planted pickles are never loaded."""

import hashlib
import io
import json
import pickle
import warnings

import numpy as np
import pytest

import recoglib.cues.categoriser as categoriser_module
from recoglib.cues import (
    CategoriserParams,
    ViewParams,
    fit_categoriser,
    load_cue_catalogue,
    render_cue_views,
    segment_view,
)

PARAMS = CategoriserParams(
    cues=("HoG", "FPFH"),
    words=(("HoG", 20), ("FPFH", 20)),
    pyramid_levels=1,
    C_grid=(10.0,),
    views=ViewParams(n_views=4),
)


class _Payload:
    """A pickle that, when loaded, creates ``marker`` (what a hostile cache file would do, harmlessly)."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.fixture(scope="module")
def objects():
    return {o.name: o for o in load_cue_catalogue()}


@pytest.fixture
def capstone(tmp_path, monkeypatch):
    """The categoriser's cache folder, empty (the view database stays in the usual cache)."""
    folder = tmp_path / "capstone"
    folder.mkdir()
    monkeypatch.setattr(categoriser_module, "cache_dir", lambda *parts: folder)
    return folder


def _args(objects):
    pick = lambda *names: [objects[n] for n in names]  # noqa: E731
    return (
        pick("ball_00", "bottle_00"),
        pick("ball_02", "bottle_02"),
        pick("ball_03", "bottle_03"),
        pick("tube_00"),
    )


def _assert_identical(a, b, X, candidate):
    assert list(a.classes_) == list(b.classes_) and a.threshold_ == b.threshold_
    np.testing.assert_array_equal(a.fusion_.weights_, b.fusion_.weights_)
    for fa, fb in zip(a.vocabularies, b.vocabularies):
        np.testing.assert_array_equal(fa.centres, fb.centres)
        assert fa.levels == fb.levels
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))  # exact, not approximately
    np.testing.assert_array_equal(a.confidence(X), b.confidence(X))
    np.testing.assert_array_equal(a.predict(X), b.predict(X))
    for cue, E in a.cue_evidences(X).items():
        np.testing.assert_array_equal(E, b.cue_evidences(X)[cue])
    assert a.categorise(*candidate) == b.categorise(*candidate)


def _candidate(objects):
    image = render_cue_views(objects["bottle_05"], PARAMS.views, views=[1])[0][0]
    seg = segment_view(image, PARAMS.views.segmentation)
    return image.rgb, seg.mask, seg.points, image.T_world_cam[:3, 3]


def _stem(capstone):
    names = sorted(p.name for p in capstone.iterdir())
    assert len(names) == 2 and names[0].endswith(".json") and names[1].endswith(".npz"), names
    assert names[0][: -len(".json")] == names[1][: -len(".npz")]
    return capstone / names[0][: -len(".json")]


def _rows(stem):
    with np.load(stem.with_name(stem.name + ".npz"), allow_pickle=False) as z:
        return z["X"]


def _needs_pickle(npz):
    """Whether any array of ``npz`` needs pickle to load (it must not)."""
    with np.load(npz, allow_pickle=False) as z:
        for name in z.files:
            try:
                z[name]
            except ValueError:
                return True
    return False


def test_a_restored_categoriser_predicts_bit_for_bit_as_the_fresh_one(objects, capstone):
    args = _args(objects)
    fresh = fit_categoriser(*args, params=PARAMS)
    stem = _stem(capstone)
    meta = json.loads(stem.with_name(stem.name + ".json").read_text())
    npz = stem.with_name(stem.name + ".npz")
    assert meta["format"] == 1 and meta["npz_sha256"] == hashlib.sha256(npz.read_bytes()).hexdigest()
    assert not _needs_pickle(npz)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # restored silently
        restored = fit_categoriser(*args, params=PARAMS)
    assert restored is not fresh
    X = _rows(stem)
    _assert_identical(fresh, restored, X, _candidate(objects))


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _pickled_npz(payload_object):
    """An ``.npz`` whose array ``X`` is an object array: loading it with pickles allowed runs the payload."""
    buffer = io.BytesIO()
    np.savez(buffer, X=np.array([payload_object, 1], dtype=object))
    return buffer.getvalue()


def test_the_payload_would_run_if_it_were_unpickled(tmp_path):
    marker = tmp_path / "ran"
    pickle.loads(pickle.dumps(_Payload(marker)))
    assert marker.exists()  # so the test below, which finds no marker, shows the payload was never loaded
    marker.unlink()
    with np.load(io.BytesIO(_pickled_npz(_Payload(marker))), allow_pickle=True) as z:
        z["X"]
    assert marker.exists()


def test_a_planted_pickle_is_never_loaded_and_the_categoriser_is_rebuilt(objects, capstone, tmp_path):
    args = _args(objects)
    fresh = fit_categoriser(*args, params=PARAMS)
    stem = _stem(capstone)
    npz, meta, legacy = (stem.with_name(stem.name + s) for s in (".npz", ".json", ".pkl"))
    good = npz.read_bytes()
    marker = tmp_path / "pwned"
    payload = pickle.dumps(_Payload(marker))
    candidate, X = _candidate(objects), _rows(stem)

    # where the old cache file was: a pickle beside a good entry is ignored, named and removed
    legacy.write_bytes(payload)
    with pytest.warns(RuntimeWarning, match=r"ignoring .*\.pkl.*never loaded"):
        model = fit_categoriser(*args, params=PARAMS)
    assert not marker.exists() and not legacy.exists()
    _assert_identical(fresh, model, X, candidate)

    # where the new one is: a pickle in place of the arrays; a pickled object array whose digest the
    # attacker also wrote into the JSON; a JSON cut short; the arrays cut short, with and without the
    # digest of the cut file
    meta_good = meta.read_text()
    pickled_npz, half = _pickled_npz(_Payload(marker)), good[: len(good) // 2]
    forge = lambda data: json.dumps(json.loads(meta_good) | {"npz_sha256": _sha(data)})  # noqa: E731
    plants = [
        (payload, meta_good, "SHA-256"),
        (pickled_npz, forge(pickled_npz), "allow_pickle=False"),
        (good, meta_good[:20], "line 1"),
        (half, meta_good, "SHA-256"),
        (half, forge(half), "zip"),
    ]
    for data, text, word in plants:
        npz.write_bytes(data)
        meta.write_text(text)
        with pytest.warns(RuntimeWarning, match=rf"cached categoriser .*{stem.name}\.npz is damaged.*{word}"):
            model = fit_categoriser(*args, params=PARAMS)
        assert not marker.exists()
        rebuilt = json.loads(meta.read_text())  # the entry is whole again
        assert rebuilt["key"] == json.loads(meta_good)["key"] and not _needs_pickle(npz)
        assert rebuilt["npz_sha256"] == hashlib.sha256(npz.read_bytes()).hexdigest()
        assert npz.read_bytes() == good  # the same arrays give the same bytes
        _assert_identical(fresh, model, X, candidate)


def test_the_cache_key_holds_the_views_content_not_only_the_specs(objects, capstone, monkeypatch):
    # a view's content key changes with the object's mesh arrays and texture bytes (an edited
    # generator, texture or PNG encoder) although its spec does not: that is another categoriser
    args = _args(objects)
    fit_categoriser(*args, params=PARAMS)
    _stem(capstone)  # one cached categoriser
    real = categoriser_module.descriptor_key
    monkeypatch.setattr(categoriser_module, "descriptor_key", lambda o, p: real(o, p) + "-edited")

    def refit(*args):
        raise KeyError("refit")

    monkeypatch.setattr(categoriser_module, "_fit_rows", refit)
    with pytest.raises(KeyError, match="refit"):  # not the cached one: it fits again
        fit_categoriser(*args, params=PARAMS)
