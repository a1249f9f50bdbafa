"""LOC: answers at any n from one deviation matrix, the slider over n, the stored set grown in place, recall."""

import json

import numpy as np
import pandas as pd
import pytest
from sklearn.model_selection import StratifiedKFold

from recoglib import rng
from recoglib.loc import (
    FEATURE_SETS,
    TOLERANCE_GRID,
    UNCERTAIN,
    EpisodicMemory,
    LinearToleranceClassifier,
    cross_val_answers,
    cross_val_deviations,
    load_loc_catalogue,
    rates_at,
    rates_over_n,
    sample_jobs,
    table_8_2,
    tolerance_answers,
    tolerance_slider,
    tolerance_table,
)
from recoglib.loc.reproduce import reusable_rows


def _samples(per=12, seed=0):
    """A small synthetic sample table in the stored set's columns (three objects)."""
    g = rng(seed)
    rows = []
    for i, (d, w) in enumerate([((120, 80, 60), 0.29), ((125, 82, 58), 0.30), ((200, 100, 50), 0.5)]):
        for k in range(per):
            dims = np.sort(np.asarray(d) * (1 + 0.03 * g.standard_normal(3)))[::-1]
            rows.append(
                {
                    "object": f"obj{i}",
                    "number": i,
                    "sample": k,
                    "D1": dims[0],
                    "D2": dims[1],
                    "D3": dims[2],
                    "SOS": dims[2] / dims[0],
                    "AOS": dims[1] / dims[0],
                    "W": w + 0.0025 * g.standard_normal(),
                }
            )
    return pd.DataFrame(rows)


def test_tolerance_answers_are_the_classifiers_answers():
    X = rng(1).normal(size=(60, 2)) + np.repeat([[0, 0], [2, 0], [9, 9]], 20, axis=0)
    y = np.repeat(["a", "b", "c"], 20)
    for several in ("closest", "uncertain"):
        clf = LinearToleranceClassifier(n=2.5, several=several).fit(X, y)
        for n in (0.5, 2.0, 2.5, 4.0):
            expected = clf.predict(X, n=n)
            got = tolerance_answers(clf.deviation(X), clf.classes_, n, several)
            assert (got == expected).all()
    assert (tolerance_answers(clf.deviation(X), clf.classes_, 0.01) == UNCERTAIN).any()
    with pytest.raises(ValueError, match="n must be positive"):
        tolerance_answers(clf.deviation(X), clf.classes_, -1.0)
    with pytest.raises(ValueError, match="deviation must be"):
        tolerance_answers(np.zeros((3, 2)), clf.classes_, 2.0)


def test_rates_over_n_equal_table_8_2():
    s = _samples()
    t = table_8_2(s, ns=(3.0, 2.0)).set_index(["n", "feature_set"])
    for name, feats in FEATURE_SETS.items():
        r = rates_over_n(s, feats, (2.0, 3.0)).set_index("n")
        for n in (2, 3):
            for c in "CWU":
                assert r.loc[float(n), c] == pytest.approx(t.loc[(n, name), c])
    X, y = s[["SOS", "AOS"]].to_numpy(), s["object"].to_numpy()
    dev, classes = cross_val_deviations(X, y)
    assert dev.shape == (len(y), 3) and list(classes) == ["obj0", "obj1", "obj2"]
    assert (tolerance_answers(dev, classes, 3.0) == cross_val_answers(LinearToleranceClassifier(), X, y)).all()
    with pytest.raises(ValueError, match="same non-zero length"):
        cross_val_deviations(X, y[:-1])
    # the fold statistics are the classifier's, to the last bit (cross_val_deviations does not call it)
    train, test = next(StratifiedKFold(5, shuffle=True, random_state=0).split(X, y))
    fold = cross_val_deviations(X, y)[0][test]
    assert np.array_equal(fold, LinearToleranceClassifier().fit(X[train], y[train]).deviation(X[test]))
    with pytest.raises(ValueError, match="finite features"):
        cross_val_deviations(np.where(np.arange(len(X))[:, None] == 3, np.nan, X), y)
    with pytest.raises(ValueError, match="min_sigma must be >= 0"):
        cross_val_deviations(X, y, min_sigma=-1.0)


def test_tolerance_table_and_slider():
    s = _samples()
    table = tolerance_table(s, ns=(2.0, 3.0), feature_sets={"SOS, AOS": ("SOS", "AOS")})
    assert list(table.columns) == ["feature_set", "n", "C", "W", "U"] and len(table) == 2
    assert np.allclose(table[["C", "W", "U"]].sum(axis=1), 100.0)
    at3 = rates_at(table, 3.0)
    assert list(at3.index) == ["SOS, AOS"]
    with pytest.raises(ValueError, match="not in the table's grid"):
        rates_at(table, 2.5)
    box = tolerance_slider(table, value=3.0)
    assert repr(box) == "explore(plot_tolerance): n = 3.0 (2.0 to 3.0, step 1.0)"
    assert box.set(n=2.0).values == {"n": 2.0} and bytes(box.image.value).startswith(b"\x89PNG")
    with pytest.raises(ValueError, match="must be one of"):
        tolerance_slider(table, value=1.5)
    assert 2.0 in TOLERANCE_GRID and 3.0 in TOLERANCE_GRID


def test_stored_rows_are_kept_when_the_protocol_matches(tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_RESULTS", str(tmp_path))
    params = {"per_object": 2, "protocol": {"base_seed": 0}, "catalogue": "abc"}
    assert reusable_rows(params, 2) is None  # nothing stored yet
    s = _samples(per=3)
    s.to_csv(tmp_path / "loc_samples.csv", index=False)
    (tmp_path / "loc_samples.manifest.json").write_text(json.dumps({"params": {**params, "per_object": 3}}))
    kept = reusable_rows(params, 2)
    assert len(kept) == 6 and kept["sample"].max() == 1
    np.testing.assert_array_equal(kept["D1"].to_numpy(), s[s["sample"] < 2]["D1"].to_numpy())  # exact floats
    assert reusable_rows({**params, "catalogue": "changed"}, 2) is None


def test_sample_jobs_and_seeds_do_not_depend_on_the_set_size():
    objs = load_loc_catalogue()[:2]
    small, large = sample_jobs(objs, 20), sample_jobs(objs, 40)
    assert set(small) < set(large) and len(large) == 80
    with pytest.raises(ValueError, match="per_object"):
        sample_jobs(objs, 0)
    with pytest.raises(ValueError, match="first"):
        sample_jobs(objs, 2, first=-1)


def test_recall_picks_the_nearest_encounter_of_the_label():
    with EpisodicMemory() as m:
        m.remember("a", [1.0], where=(0.0, 0.0), weight=0.3)
        m.remember("a", [1.0], where=(0.10, 0.0), weight=0.4)
        m.remember("b", [1.0], where=(0.0, 0.0), weight=0.9)
        m.remember("a", [1.0], where=(0.0, 0.0), weight=0.35)  # as near as the first: the latest wins
        assert m.recall("a", (0.01, 0.0)).weight == 0.35
        assert m.recall("a", (0.09, 0.0)).weight == 0.4
        assert m.recall("a", (0.5, 0.5)) is None and m.recall("c", (0.0, 0.0)) is None
