"""recoglib.cues' two stages of a repetition (chapter 8): word counts rebuild the pyramid bag of
words bit for bit, the encodings' stored tables read back exactly, and the second stage run on
read-back encodings gives the same rows as the whole repetition, on a constructed database."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from recoglib.cues import (
    DESCRIPTORS,
    TABLE2_RESULTS,
    TABLE2_WORLDS,
    CueObject,
    LocalDescriptors,
    ObjectViews,
    ProtocolParams,
    bag_of_words,
    classify_repetition,
    encode_repetition,
    encodings_from_tables,
    encodings_tables,
    load_encodings,
    pyramid_histogram,
    run_repetition,
    table2_name,
    word_counts,
)
from recoglib.results import STORED_RESULTS, write_results

DIMS = {"SIFT": 8, "opponentSIFT": 12, "HoG": 6, "FPFH": 5}
PARAMS = ProtocolParams(
    words={d: 6 for d in DESCRIPTORS}, vocabulary_sample=3000, setups=(0, 4, 8), C_grid=(1.0, 10.0), weight_step=0.25
)


def _database(seed=0, categories=("ball", "citrus", "mug")):
    """Ten objects per category; each view's local descriptors scatter about its category's centre
    (and a per-view offset), so that the cues are informative but not perfect. ``ball_00``'s view 3
    has no FPFH (``too_few_points``) and ``mug_01``'s view 2 found no SIFT keypoint."""
    g = np.random.default_rng(seed)
    centres = {(c, d): g.normal(0, 1, DIMS[d]) for c in categories for d in DESCRIPTORS}
    db = {}
    for c in categories:
        for i in range(10):
            obj = CueObject(SimpleNamespace(name=f"{c}_{i:02d}"), c, i)
            descs, fails = {}, {}
            for d in DESCRIPTORS:
                descs[d], fails[d] = [], []
                for k in range(16):
                    n = int(g.integers(15, 40))
                    feats = (centres[(c, d)] + g.normal(0, 1.2, (n, DIMS[d])) + g.normal(0, 0.5, DIMS[d])).astype(
                        np.float32
                    )
                    pos = None if d == "FPFH" else g.random((n, 2)).astype(np.float32)
                    fail = ""
                    if (obj.name, k, d) == ("ball_00", 3, "FPFH"):
                        fail = "too_few_points"
                    if (obj.name, k, d) == ("mug_01", 2, "SIFT"):
                        fail = "no_keypoints"
                    descs[d].append(None if fail else LocalDescriptors(feats, pos))
                    fails[d].append(fail)
            db[obj.name] = ObjectViews(obj, descs, fails, {})
    return db


def test_word_counts_rebuild_the_bag_of_words_bit_for_bit():
    g = np.random.default_rng(1)
    for levels in (1, 2, 3):
        w, pos = g.integers(0, 7, 50), g.random((50, 2))
        c = word_counts(w, 7, pos if levels > 1 else None, levels)
        assert c.shape == (4 ** (levels - 1), 7) and c.sum() == 50 and np.issubdtype(c.dtype, np.integer)
        h = bag_of_words(w, 7, pos if levels > 1 else None, levels)
        assert np.array_equal(pyramid_histogram(c, levels), h)
    # two words in the top-left and bottom-right cells of a 2-level pyramid, counted by hand
    c = word_counts(np.array([0, 1]), 2, np.array([[0.1, 0.1], [0.9, 0.9]]), levels=2)
    assert c.tolist() == [[1, 0], [0, 0], [0, 0], [0, 1]]
    h = pyramid_histogram(c, 2)  # level 0 weighted 1/2, level 1 by 1/2: [1, 1] / 2 then the cells / 2
    assert np.allclose(h * 2, [0.5, 0.5, 0.5, 0, 0, 0, 0, 0, 0, 0.5])


def test_pyramid_histogram_rejects_bad_counts():
    with pytest.raises(ValueError, match="4 x n_words"):
        pyramid_histogram(np.ones((3, 5), dtype=int), levels=2)
    with pytest.raises(ValueError, match="non-negative integers"):
        pyramid_histogram(np.ones((1, 5)), levels=1)
    with pytest.raises(ValueError, match="at least one descriptor"):
        pyramid_histogram(np.zeros((1, 5), dtype=int), levels=1)
    with pytest.raises(ValueError, match="integers"):
        word_counts(np.array([0.5, 1.0]), 3)


def test_encodings_hold_every_view_and_the_failures():
    db = _database()
    enc = encode_repetition(db, 0, PARAMS)
    assert set(enc.vocabularies) == set(DESCRIPTORS) and enc.vocabularies["SIFT"].levels == 2
    assert all(len(enc.counts[d]) == 30 * 16 for d in DESCRIPTORS)
    assert enc.counts["FPFH"][("ball_00", 3)] is None and enc.failures["FPFH"][("ball_00", 3)] == "too_few_points"
    x = ("citrus_04", 5)
    assert np.array_equal(enc.histograms("HoG", [x])[0], enc.vocabularies["HoG"].encode(db["citrus_04"].view("HoG", 5)))
    assert not enc.histograms("SIFT", [("mug_01", 2)]).any()
    with pytest.raises(KeyError, match="not in the encodings"):
        enc.histograms("SIFT", [("mug_99", 0)])


def test_stored_encodings_read_back_exactly_and_give_the_same_repetition(tmp_path, monkeypatch):
    db = _database()
    rows, preds = run_repetition(db, 1, PARAMS)
    enc = encode_repetition(db, 1, PARAMS)
    counts, vocab = encodings_tables(enc)
    assert (
        counts.loc[(counts.object == "ball_00") & (counts.view == 3) & (counts.descriptor == "FPFH"), "counts"]
        .eq("")
        .all()
    )
    # through the CSV files chapter 8 reads
    monkeypatch.setenv("RECOGLIB_RESULTS", str(tmp_path))
    write_results("cues_encodings", counts, {}, {}, 0.0)
    write_results("cues_vocabularies", vocab, {}, {}, 0.0)
    objects = [v.obj for v in db.values()]
    back = load_encodings(objects)
    assert back.repetition == 1 and [o.name for o in back.objects] == [o.name for o in objects]
    for d in DESCRIPTORS:
        assert np.array_equal(back.vocabularies[d].centres, enc.vocabularies[d].centres)
        assert back.failures[d] == enc.failures[d]
        for x, c in enc.counts[d].items():
            assert (c is None and back.counts[d][x] is None) or np.array_equal(back.counts[d][x], c)
    rows2, preds2 = classify_repetition(back, PARAMS)
    assert pd.DataFrame(rows2).equals(pd.DataFrame(rows)) and preds2 == preds
    # another world's tables are read under their own names, never the v1 ones
    with pytest.raises(FileNotFoundError):
        load_encodings(objects, world="v2")
    write_results("cues_encodings_v2", counts, {}, {}, 0.0)
    write_results("cues_vocabularies_v2", vocab, {}, {}, 0.0)
    assert load_encodings(objects, world="v2").counts["SIFT"].keys() == back.counts["SIFT"].keys()
    rates = pd.DataFrame(rows)
    assert sorted(rates.setup.unique()) == [0, 4, 8] and rates.rate.max() > 60  # the constructed cues inform


def test_encodings_from_tables_rejects_inconsistent_tables():
    db = _database()
    counts, vocab = encodings_tables(encode_repetition(db, 0, PARAMS))
    objects = [v.obj for v in db.values()]
    with pytest.raises(ValueError, match="one repetition"):
        encodings_from_tables(counts.assign(repetition=[0, 1] * (len(counts) // 2)), vocab, objects)
    with pytest.raises(ValueError, match="not in the catalogue"):
        encodings_from_tables(counts, vocab, objects[1:])
    with pytest.raises(ValueError, match="no vocabulary"):
        encodings_from_tables(counts, vocab[vocab.descriptor != "HoG"], objects)
    bad = counts.copy()
    bad.loc[bad.index[0], "counts"] = "9999:1"
    with pytest.raises(ValueError, match="indices must lie"):
        encodings_from_tables(bad, vocab, objects)


def test_table2_names_one_set_per_world():
    assert table2_name("cues_rates") == "cues_rates" and table2_name("cues_rates", "v2") == "cues_rates_v2"
    assert all(table2_name(n, w) in {r.name for r in STORED_RESULTS} for n in TABLE2_RESULTS for w in TABLE2_WORLDS)
    with pytest.raises(ValueError, match="world must be one of"):
        table2_name("cues_rates", "v3")
    with pytest.raises(ValueError, match="name must be one of"):
        table2_name("cues_scenes", "v2")


def test_each_table2_world_names_its_objects_and_its_sensing():
    from recoglib.cues import SENSED_VIEWS, SENSED_WORLD, STEREO_HEAD, ViewParams, table2_setup
    from recoglib.sim.scene import TABLE, WOOD_TABLE

    assert table2_setup("v1") == ("v1", ViewParams()) and table2_setup("v2") == ("v2", ViewParams())
    objects, views = table2_setup(SENSED_WORLD)
    assert objects == "v2" and views == SENSED_VIEWS
    assert views.depth_sensor == STEREO_HEAD and views.table == WOOD_TABLE
    assert ViewParams().depth_sensor is None and ViewParams().table == TABLE
    assert table2_name("cues_rates", SENSED_WORLD) == "cues_rates_v2_stereo"
    with pytest.raises(ValueError, match="world must be one of"):
        table2_setup("v3")
