"""The integrated 2D-3D categoriser (recoglib.cues.categoriser): fit by roles, eq. 2's supports,
the reject option, bad input, scikit-learn's estimator checks, and the database-built, cached fit."""

import numpy as np
import pytest

from recoglib import rng
from recoglib.cues import (
    CategoriserParams,
    CueCategoriser,
    ViewParams,
    fit_categoriser,
    load_cue_catalogue,
    render_cue_views,
    segment_view,
)
from recoglib.evaluation import UNKNOWN


def _histograms(centre, n, g, words=12):
    """``n`` histograms (rows summing to one) of two cues, drawn around ``centre`` (2 x words)."""
    rows = [np.concatenate([g.dirichlet(40 * c + 0.5) for c in centre]) for _ in range(n)]
    return np.array(rows)


def _data(seed=0, n=12):
    g = rng(seed)
    centres = {c: g.dirichlet(np.full(12, 0.3), size=2) for c in ("ball", "mug", "box", "novel")}
    X, y, role = [], [], []
    for c, centre in centres.items():
        for r, k in (("train", n), ("val_single", n // 2), ("val_integration", n // 2)):
            X.append(_histograms(centre, k, g))
            y += [UNKNOWN if c == "novel" else c] * k
            role += [r] * k
    X, y, role = np.vstack(X), np.array(y, dtype=object), np.array(role, dtype=object)
    keep = ~((y == UNKNOWN) & (role != "val_integration"))
    return X[keep], y[keep], role[keep], centres, g


def test_fit_by_roles_predicts_taught_categories_and_rejects_a_new_one():
    X, y, role, centres, g = _data()
    model = CueCategoriser(cues=("A", "B"), rule="product").fit(X, y, role=role)
    assert list(model.classes_) == ["ball", "box", "mug"]
    assert model.threshold_ > 0
    known = np.vstack([_histograms(centres[c], 10, g) for c in ("ball", "mug", "box")])
    truth = np.repeat(["ball", "mug", "box"], 10)
    S = model.predict_proba(known)
    assert np.allclose(S.sum(1), 1.0)
    assert np.mean(model.predict(known) == truth) > 0.8
    novel = _histograms(centres["novel"], 20, g)
    assert np.mean(model.predict(novel) == UNKNOWN) > 0.5
    conf = model.confidence(np.vstack([known, novel]))
    assert (conf >= 0).all() and conf[:30].mean() > conf[30:].mean()
    again = CueCategoriser(cues=("A", "B"), rule="product").fit(X, y, role=role)
    assert np.array_equal(again.predict_proba(known), S) and again.threshold_ == model.threshold_


@pytest.mark.parametrize("rule", ["product", "sum"])
def test_confidence_is_the_log_support_margin_in_nats_and_the_reject_rule_uses_it(rule):
    X, y, role, centres, g = _data(seed=2)
    model = CueCategoriser(cues=("A", "B"), rule=rule).fit(X, y, role=role)
    S, conf = model.predict_proba(X), model.confidence(X)
    top2 = np.sort(S, axis=1)[:, -2:]
    ok = top2[:, 0] > 1e-12  # where the runner-up's support has not underflowed
    assert ok.any()
    assert np.allclose(conf[ok], np.log(top2[ok, 1] / top2[ok, 0]), rtol=1e-6, atol=1e-6)
    assert (conf >= 0).all() and conf.max() > 1.0  # a margin in nats, not a probability in [0, 1]
    assert np.array_equal(model.predict(X) == UNKNOWN, conf < model.threshold_)


def test_a_fixed_threshold_and_no_unknown_rows():
    X, y, role, centres, g = _data(seed=1)
    taught = y != UNKNOWN
    model = CueCategoriser(cues=("A", "B"), rule="sum").fit(X[taught], y[taught], role=role[taught])
    assert model.threshold_ == 0.0  # nothing to choose it on: nothing is rejected
    assert UNKNOWN not in set(model.predict(X).tolist())
    high = CueCategoriser(cues=("A", "B"), threshold=1e6).fit(X[taught], y[taught], role=role[taught])
    assert set(high.predict(X[:5]).tolist()) == {UNKNOWN}


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda X, y, r: (-X, y, r), "Negative values"),
        (lambda X, y, r: (X, y, np.where(r == "train", "test", r)), "roles must be among"),
        (lambda X, y, r: (X, np.where(r == "train", UNKNOWN, y), r), "can only be 'val_integration' rows"),
        (lambda X, y, r: (X, y, r[:-1]), "one role per row"),
        (lambda X, y, r: (X[:, :-1], y, r), "do not split into 2 cues"),
    ],
)
def test_bad_input_is_refused(change, message):
    X, y, role, _, _ = _data(seed=2)
    with pytest.raises(ValueError, match=message):
        CueCategoriser(cues=("A", "B")).fit(*change(X, y, role))


def test_bad_parameters_are_refused():
    X, y, role, _, _ = _data(seed=3)
    with pytest.raises(ValueError, match="rule must be one of"):
        CueCategoriser(cues=("A", "B"), rule="mean").fit(X, y, role=role)
    with pytest.raises(ValueError, match="threshold must be a finite number >= 0"):
        CueCategoriser(cues=("A", "B"), threshold=-1.0).fit(X, y, role=role)
    with pytest.raises(ValueError, match="cues must be a non-empty subset"):
        CategoriserParams(cues=("colour",))


def test_fit_categoriser_on_the_view_database_categorises_a_segmented_view():
    objects = {o.name: o for o in load_cue_catalogue()}
    params = CategoriserParams(
        cues=("HoG", "FPFH"),
        words=(("HoG", 20), ("FPFH", 20)),
        pyramid_levels=1,
        C_grid=(10.0,),
        views=ViewParams(n_views=4),
    )
    pick = lambda *names: [objects[n] for n in names]  # noqa: E731
    args = (
        pick("ball_00", "bottle_00"),
        pick("ball_02", "bottle_02"),
        pick("ball_03", "bottle_03"),
        pick("tube_00"),
    )
    model = fit_categoriser(*args, params=params)
    assert list(model.classes_) == ["ball", "bottle"] and model.threshold_ >= 0
    assert model.fusion_.weights_.sum() == pytest.approx(1.0)
    assert fit_categoriser(*args, params=params).threshold_ == model.threshold_  # from the cache
    test = objects["bottle_05"]
    image = render_cue_views(test, params.views, views=[1])[0][0]
    seg = segment_view(image, params.views.segmentation)
    answer = model.categorise(image.rgb, seg.mask, seg.points, image.T_world_cam[:3, 3])
    assert answer.best == "bottle" and sum(answer.support.values()) == pytest.approx(1.0)
    assert answer.label in ("bottle", UNKNOWN) and answer.failed_cues == ()
    with pytest.raises(ValueError, match="categories never taught"):
        fit_categoriser(*args[:3], pick("ball_04"), params=params)


def test_fit_threshold_chooses_anew_on_other_rows():
    X, y, role, centres, g = _data(seed=4)
    taught = y != UNKNOWN
    model = CueCategoriser(cues=("A", "B")).fit(X[taught], y[taught], role=role[taught])
    assert model.threshold_ == 0.0
    rows = np.vstack([_histograms(centres[c], 8, g) for c in ("ball", "mug", "novel")])
    labels = np.array(["ball"] * 8 + ["mug"] * 8 + [UNKNOWN] * 8, dtype=object)
    model.fit_threshold(rows, labels)
    assert model.threshold_ > 0 and np.mean(model.predict(rows[16:]) == UNKNOWN) > 0.5
    with pytest.raises(ValueError, match="rows of taught categories and rows labelled"):
        model.fit_threshold(rows[:16], labels[:16])
    with pytest.raises(ValueError, match="not taught"):
        model.fit_threshold(rows, np.where(labels == "ball", "cup", labels))
