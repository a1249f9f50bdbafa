"""The reject scores compared on the validation tables (recoglib.capstone.reject_scores, chapter 10):
the curve of any score, the nearest-view distance, the two looks' sum, the ceiling and the
cross-seed check, on constructed cases and on the stored knowledge."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from recoglib.capstone import (
    REJECT_SCORES,
    RejectRule,
    best_category_ceiling,
    candidate_scores,
    cross_seed_table,
    nearest_view_distance,
    operating_point,
    reject_score_curves,
    reject_score_table,
    robot_knowledge,
    score_curve,
    threshold_column,
    two_look_sum,
    validation_scores,
)
from recoglib.cues.classifiers import confidence
from recoglib.evaluation import UNKNOWN


def test_score_curve_takes_any_score_and_unit_and_operating_point_reads_it():
    score = [-0.5, -0.2, -0.9, -0.1, -0.3]
    best = ["ball", "mug", "ball", "mug", "ball"]
    y = ["ball", "ball", UNKNOWN, "mug", UNKNOWN]
    curve = score_curve(score, best, y, unit="minus distance")
    assert threshold_column(curve) == "threshold (minus distance)"
    first = curve.iloc[0]  # -inf: everything accepted
    assert first["threshold (minus distance)"] == -np.inf and first["untaught accepted %"] == 100
    assert first["taught named right %"] == pytest.approx(200 / 3)  # rows 0 and 3 of the three taught
    point = operating_point(curve, 10.0)  # just above the highest untaught score, -0.3
    assert point["threshold (minus distance)"] == pytest.approx(-0.3, abs=1e-6)
    assert point["untaught accepted %"] == 0 and point["taught named right %"] == pytest.approx(100 / 3)
    with pytest.raises(ValueError, match="score must be finite"):
        score_curve([np.nan, 1.0], ["a", "a"], ["a", UNKNOWN])
    with pytest.raises(ValueError, match="score must be finite real numbers"):
        score_curve(["high", "low"], ["a", "a"], ["a", UNKNOWN])
    with pytest.raises(ValueError, match="step must be positive"):
        score_curve([0.0, 1.0], ["a", "a"], ["a", UNKNOWN], step=0.0)
    with pytest.raises(ValueError, match="floor"):
        score_curve([0.0, 1.0], ["a", "a"], ["a", UNKNOWN], floor=np.nan)
    with pytest.raises(ValueError, match="floor"):
        score_curve([0.0, 1.0], ["a", "a"], ["a", UNKNOWN], floor="low")
    with pytest.raises(ValueError, match="one value per candidate"):
        score_curve([1.0, 2.0], ["a"], ["a", UNKNOWN])
    with pytest.raises(ValueError, match="threshold"):
        operating_point(curve.drop(columns="threshold (minus distance)"), 10.0)


def test_nearest_view_distance_uses_the_best_categorys_views_and_the_weighted_cues():
    # two cues of two bins; training views: a ball at (1, 0 | 1, 0), a mug at (0, 1 | 0, 1)
    train_X = np.array([[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 1.0]])
    train_y = np.array(["ball", "mug"], dtype=object)
    bounds = [(0, 2), (2, 4)]
    x = np.array([[1.0, 0.0, 0.0, 1.0]])  # the ball's first cue, the mug's second
    # chi-square between (1, 0) and (0, 1): 1 + 1 = 2; identical blocks: 0
    assert nearest_view_distance(x, ["ball"], train_X, train_y, [0.5, 0.5], bounds) == pytest.approx([1.0])
    assert nearest_view_distance(x, ["ball"], train_X, train_y, [1.0, 0.0], bounds) == pytest.approx([0.0])
    assert nearest_view_distance(x, ["mug"], train_X, train_y, [1.0, 0.0], bounds) == pytest.approx([2.0])
    assert nearest_view_distance(x, ["ball"], train_X, train_y, [0.0, 1.0], bounds) == pytest.approx([2.0])
    with pytest.raises(ValueError, match="no training view"):
        nearest_view_distance(x, ["car"], train_X, train_y, [0.5, 0.5], bounds)
    with pytest.raises(ValueError, match="weights"):
        nearest_view_distance(x, ["ball"], train_X, train_y, [0.0, 0.0], bounds)
    with pytest.raises(ValueError, match="train_X must be finite"):
        nearest_view_distance(x, ["ball"], np.full_like(train_X, np.inf), train_y, [0.5, 0.5], bounds)
    with pytest.raises(ValueError, match="same width"):
        nearest_view_distance(x[:, :3], ["ball"], train_X, train_y, [0.5, 0.5], bounds)


def test_the_nearest_view_separates_where_the_margin_does_not():
    """Untaught candidates with a high margin but far from every training view: the margin must
    reject the taught ones to keep them out, the nearest-view distance need not."""
    g = np.random.default_rng(0)
    train_X = np.vstack([np.tile([1.0, 0.0], (5, 1)), np.tile([0.0, 1.0], (5, 1))]) + 0.01 * g.random((10, 2))
    train_y = np.array(["ball"] * 5 + ["mug"] * 5, dtype=object)
    taught = np.tile([1.0, 0.0], (6, 1)) + 0.02 * g.random((6, 2))  # balls, all named ball
    untaught = np.tile([0.5, 0.5], (4, 1)) + 0.02 * g.random((4, 2))  # far from both categories
    X = np.vstack([taught, untaught])
    y = np.array(["ball"] * 6 + [UNKNOWN] * 4, dtype=object)
    best = np.array(["ball"] * 10, dtype=object)
    margin = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0])  # untaught surest
    distance = nearest_view_distance(X, best, train_X, train_y, [1.0], [(0, 2)])
    assert distance[6:].min() > distance[:6].max()
    by_margin = operating_point(score_curve(margin, best, y), 10.0)
    by_view = operating_point(score_curve(-distance, best, y, unit="minus chi-square distance"), 10.0)
    assert by_margin["taught named right %"] == 0 and by_margin["untaught accepted %"] == 0
    assert by_view["taught named right %"] == 100 and by_view["untaught accepted %"] == 0


def test_two_looks_are_summed_per_object():
    V = np.array([[1.0, 0.0], [2.0, 1.0], [0.5, 0.5], [3.0, 3.0]])
    out = two_look_sum(V, ["0/box_01", "0/mug_02", "0/box_01", "1/box_01"])
    assert np.array_equal(out, [[1.5, 0.5], [2.0, 1.0], [1.5, 0.5], [3.0, 3.0]])
    with pytest.raises(ValueError, match="one group per row"):
        two_look_sum(V, ["a", "b"])


def _scores(margins, bests, categories, right_two=None):
    """A table of candidate_scores' form whose every score is ``margins`` (a stand-in)."""
    out = {"category": np.asarray(categories, dtype=object)}
    for name in REJECT_SCORES:
        out[name] = np.asarray(margins, dtype=float)
        out[f"{name}: best"] = np.asarray(bests, dtype=object)
    if right_two is not None:
        out["two looks summed: best"] = np.asarray(right_two, dtype=object)
    return pd.DataFrame(out)


def test_the_ceiling_is_the_share_of_taught_candidates_whose_best_category_is_right():
    s = _scores([1, 2, 3, 4, 5], ["ball", "mug", "ball", "ball", "mug"], ["ball", "ball", "mug", UNKNOWN, "mug"])
    assert best_category_ceiling(s) == pytest.approx(50.0)  # 2 of the 4 taught
    s2 = _scores([1, 2, 3], ["ball", "mug", "ball"], ["ball", "ball", UNKNOWN], right_two=["ball", "ball", "mug"])
    assert best_category_ceiling(s2, "eq. 1 margin") == 50 and best_category_ceiling(s2, "two looks summed") == 100
    with pytest.raises(ValueError, match="one of the scores"):
        best_category_ceiling(s, "energy")


def test_the_threshold_of_one_seed_is_applied_to_the_other():
    cats = ["ball", "ball", "ball", UNKNOWN, UNKNOWN]
    seed0 = _scores([1.0, 3.0, 5.0, 2.0, 0.5], ["ball"] * 5, cats)  # its threshold: just above 2.0
    seed1 = _scores([1.0, 4.0, 6.0, 2.5, 0.2], ["ball"] * 5, cats)  # just above 2.5
    cross = cross_seed_table({0: seed0, 1: seed1}, 10.0)
    assert len(cross) == 4 * len(REJECT_SCORES)
    margin = cross[cross["score"] == "eq. 1 margin"].set_index(["chosen on seed", "applied to seed"])
    assert margin.loc[(0, 0), "threshold"] == pytest.approx(2.0, abs=1e-6)
    # seed 0's threshold lets seed 1's untaught 2.5 in: 1 of 2
    assert margin.loc[(0, 1), "untaught accepted %"] == 50
    assert margin.loc[(0, 1), "taught named right %"] == pytest.approx(200 / 3)
    assert margin.loc[(1, 0), "untaught accepted %"] == 0
    assert margin.loc[(1, 0), "taught named right %"] == pytest.approx(200 / 3)
    table = reject_score_table({0: seed0, 1: seed1}, 10.0).set_index(["score", "seed"])
    row = table.loc[("eq. 1 margin", 0)]
    assert row["taught named right %"] == pytest.approx(200 / 3) and row["untaught accepted %"] == 0
    assert row["ceiling %"] == 100 and row["other seed: untaught accepted %"] == 50
    with pytest.raises(ValueError, match="two validation seeds"):
        cross_seed_table({0: seed0})
    with pytest.raises(ValueError, match="max_untaught_accepted"):
        cross_seed_table({0: seed0, 1: seed1}, "ten")


def test_candidate_scores_name_each_scores_category():
    S = np.array([[0.7, 0.3], [0.4, 0.6], [0.45, 0.55]])
    stand_in = SimpleNamespace(
        classes_=np.array(["ball", "mug"], dtype=object),
        predict_proba=lambda X: S,
        confidence=lambda X: confidence(np.log(S)),
        fusion_=SimpleNamespace(weights_=np.array([1.0])),
        block_bounds_=[(0, 2)],
    )
    X = np.array([[1.0, 0.0], [0.0, 1.0], [0.2, 0.8]])
    out = candidate_scores(stand_in, X, ["ball", "ball", UNKNOWN], ["a", "b", "a"], X[:2], ["ball", "mug"])
    assert list(out["eq. 1 margin: best"]) == ["ball", "mug", "mug"]
    assert out["fused max posterior"].tolist() == [0.7, 0.6, 0.55]
    assert out["nearest training view"].iloc[0] == 0 and out["nearest training view"].iloc[2] < 0
    # object "a": looks 0 and 2 summed, log(0.7 * 0.45) - log(0.3 * 0.55) for ball
    assert out["two looks summed: best"].tolist() == ["ball", "mug", "ball"]
    assert out["two looks summed"].iloc[0] == pytest.approx(np.log(0.7 * 0.45 / (0.3 * 0.55)))


@pytest.fixture(scope="module")
def stored():
    knowledge = robot_knowledge(stored=True)
    return knowledge, validation_scores(knowledge)


def test_the_margins_curve_on_the_stored_tables_is_the_robots(stored):
    knowledge, scores = stored
    assert sorted(scores) == list(RejectRule().validation_seeds)
    for s, sc in scores.items():
        assert len(sc) == len(knowledge.validation[s][1]) and sc["object"].notna().all()
        margin = reject_score_curves(sc)["eq. 1 margin"]
        # the same candidates: the robot's curve, whose floor is 0 nats instead of -inf
        robots = knowledge.reject_curves[s]
        assert margin["threshold (nats)"].iloc[0] == -np.inf and robots["threshold (nats)"].iloc[0] == 0
        pd.testing.assert_frame_equal(margin.iloc[1:].reset_index(drop=True), robots.iloc[1:].reset_index(drop=True))
        rates = ["taught accepted %", "taught named right %", "untaught accepted %"]
        assert (margin[rates].iloc[0] == robots[rates].iloc[0]).all()
    table = reject_score_table(scores).set_index(["score", "seed"])
    points = knowledge.operating_points.set_index("validation seed")
    for s in scores:
        assert table.loc[("eq. 1 margin", s), "threshold"] == points.loc[s, "threshold (nats)"]
        assert table.loc[("eq. 1 margin", s), "taught named right %"] == points.loc[s, "taught named right %"]
        # a perfect reject rule names at most the candidates whose best category is right
        for name in REJECT_SCORES:
            assert table.loc[(name, s), "taught named right %"] <= table.loc[(name, s), "ceiling %"]
