"""LOC recognition: eq. 8.5 on constructed Gaussians, Welford = batch, scoring, schedules, bad input."""

import numpy as np
import pandas as pd
import pytest

from recoglib import rng
from recoglib.loc import (
    FEATURE_SETS,
    UNCERTAIN,
    DynamicN,
    FixedN,
    LinearToleranceClassifier,
    answer_rates,
    cross_val_answers,
    feature_matrix,
    incremental_run,
    load_loc_catalogue,
    make_classifier,
    stream_rates,
)


def _gaussians(n_per=200, means=((0.0, 0.0), (3.0, 0.0), (20.0, 20.0)), sigma=1.0, seed=0):
    g = rng(seed)
    X = np.vstack([g.normal(m, sigma, size=(n_per, 2)) for m in means])
    y = np.repeat([f"obj{i}" for i in range(len(means))], n_per)
    return X, y


def test_eq_8_5_band_and_answers():
    clf = LinearToleranceClassifier(n=2.0)
    X = np.array([[0.0, 0.0], [2.0, 2.0], [10.0, 10.0], [12.0, 12.0]])
    clf.fit(X, ["a", "a", "b", "b"])
    # a: mean (1, 1), sigma sqrt(2) per feature; (1 + 2 * 1.414) = 3.83 is inside, 4 is not
    assert clf.predict([[3.8, 1.0]])[0] == "a"
    assert clf.predict([[4.0, 1.0]])[0] == UNCERTAIN
    assert clf.predict([[4.0, 1.0]], n=3.0)[0] == "a"
    assert clf.predict([[11.0, 11.0]])[0] == "b"


def test_n2_is_more_uncertain_than_n3_and_the_right_object_wins():
    X, y = _gaussians()
    Xt, yt = _gaussians(seed=1)
    r2 = answer_rates(yt, LinearToleranceClassifier(n=2.0).fit(X, y).predict(Xt))
    r3 = answer_rates(yt, LinearToleranceClassifier(n=3.0).fit(X, y).predict(Xt))
    assert r2["U"] > r3["U"] + 5.0
    # the separated object (mean 20, 20) is recognised almost always, never confused
    far = yt == "obj2"
    pred = LinearToleranceClassifier(n=3.0).fit(X, y).predict(Xt[far])
    assert np.mean(pred == "obj2") > 0.97
    # overlapping objects 0 and 1 (3 sigma apart): at the midpoint both match; the closer one wins
    clf = LinearToleranceClassifier(n=3.0).fit(X, y)
    assert clf.matches([[1.4, 0.0]]).sum() == 2
    assert clf.predict([[1.2, 0.0]])[0] == "obj0" and clf.predict([[1.8, 0.0]])[0] == "obj1"
    assert LinearToleranceClassifier(n=3.0, several="uncertain").fit(X, y).predict([[1.4, 0.0]])[0] == UNCERTAIN


def test_incremental_statistics_equal_batch():
    X, y = _gaussians(n_per=50)
    order = rng(3).permutation(len(y))
    inc = LinearToleranceClassifier()
    for i in order:
        inc.partial_fit(X[i : i + 1], [y[i]])
    batch = LinearToleranceClassifier().fit(X, y)
    assert list(inc.classes_) == list(batch.classes_)
    np.testing.assert_allclose(inc.count_, batch.count_)
    np.testing.assert_allclose(inc.mean_, batch.mean_, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(inc.variance_, batch.variance_, rtol=1e-10)
    for c in batch.classes_:
        np.testing.assert_allclose(
            batch.variance_[batch.classes_ == c][0],
            X[y == c].var(axis=0, ddof=1),
            rtol=1e-10,
        )


def test_bad_inputs_raise_clear_errors():
    X, y = _gaussians(n_per=10)
    clf = LinearToleranceClassifier().fit(X, y)
    with pytest.raises(ValueError, match="features"):
        clf.predict(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="NaN"):
        clf.predict([[np.nan, 0.0]])
    with pytest.raises(ValueError):
        LinearToleranceClassifier().fit(np.zeros((0, 2)), [])
    with pytest.raises(ValueError, match="n must be positive"):
        LinearToleranceClassifier(n=-1).fit(X, y)
    with pytest.raises(ValueError, match="unknown feature"):
        feature_matrix(pd.DataFrame({"object": ["a"], "SOS": [0.5]}), ["SOS", "XYZ"])
    with pytest.raises(ValueError, match="classifier must be one of"):
        make_classifier("kNN")
    # an unseen label in a scored answer is simply wrong; an unseen label in learning starts an object
    assert answer_rates(["a", "b"], ["a", "zzz"]) == {"C": 50.0, "W": 50.0, "U": 0.0}
    clf.partial_fit([[50.0, 50.0], [51.0, 51.0]], ["new", "new"])
    assert "new" in clf.classes_ and clf.predict([[50.5, 50.5]])[0] == "new"


def test_schedules_and_stream():
    d = DynamicN(2.0, 3.5, full_at=10)
    assert d(0) == 2.0 and d(5) == pytest.approx(2.75) and d(10) == 3.5 and d(1000) == 3.5
    assert FixedN(2.0)(500) == 2.0
    with pytest.raises(ValueError):
        DynamicN(3.0, 2.0)
    X, y = _gaussians(n_per=40)
    run = incremental_run(X, y, FixedN(3.0), seed=0)
    assert len(run) == len(y) - 9
    rates = stream_rates(run)
    assert rates[["C", "W", "U"]].sum(axis=1).iloc[0] == pytest.approx(100.0)
    sup = incremental_run(X, y, FixedN(2.0), supervisor=True, seed=0)
    assert (sup.loc[sup.outcome == "U", "learned"] == sup.loc[sup.outcome == "U", "truth"]).all()


def test_cross_validation_protocol_and_catalogue():
    X, y = _gaussians(n_per=30)
    pred = cross_val_answers(make_classifier("ND"), X, y, folds=5, seed=0)
    assert np.array_equal(pred, cross_val_answers(make_classifier("ND"), X, y, folds=5, seed=0))
    assert answer_rates(y, pred)["C"] > 90
    objs = load_loc_catalogue()
    assert sorted(o.number for o in objs) == [1, 2, 3, 4, 10, 11, 12, 13, 19]
    assert len({o.spec.color for o in objs}) == 1 and {o.spec.material for o in objs} == {"pine"}
    assert list(FEATURE_SETS) == [
        "SOS, AOS",
        "D1, D2, D3",
        "SOS, AOS, D1",
        "SOS, AOS, W",
        "SOS, AOS, D1, D2, D3, W",
    ]


def test_recall_store_survives_closing_and_reopening(tmp_path):
    from recoglib.loc.recall import EpisodicMemory, grip_force

    path = tmp_path / "episodes.sqlite"
    with EpisodicMemory(path) as mem:
        a = mem.remember("obj01", [0.9, 0.1, 120.0], where=(0.55, 0.0), weight=0.288)
        mem.remember("obj01", [0.9, 0.1, 121.0], where=(0.55, 0.20), weight=0.910)
        with pytest.raises(ValueError, match="weight must be positive"):
            mem.remember("obj01", [1.0], where=(0.0, 0.0), weight=-1.0)
        with pytest.raises(ValueError, match="where must be two"):
            mem.remember("obj01", [1.0], where=(0.0,), weight=1.0)
    with EpisodicMemory(path) as mem:
        assert len(mem.encounters()) == 2
        e = mem.recall("obj01", where=(0.56, 0.01))
        assert e.id == a and e.weight == 0.288 and e.where == (0.55, 0.0)
        assert mem.recall("obj01", where=(0.56, 0.19)).weight == 0.910
        assert mem.recall("obj01", where=(0.9, 0.5)) is None and mem.recall("obj02", where=(0.55, 0.0)) is None
    assert grip_force(1.0, friction=0.5, safety=1.0) == pytest.approx(9.81)
