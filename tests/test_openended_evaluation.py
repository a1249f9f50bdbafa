"""Vectorised leave-one-out, unseen objects and the sweep (Kasaei et al. 2015, 6.1); Algorithm 1's counting
and scores are recoglib.evaluation's (tests/test_evaluation_catalogue.py)."""

import numpy as np
import pandas as pd
import pytest

from recoglib.evaluation import open_set_counts, reject_scores
from recoglib.openended import UNKNOWN, OpenEndedRecogniser, holdout_predictions, holdout_scores, view_distance_matrix
from recoglib.openended.evaluation import evaluate_setting, leave_one_out_predictions, table_1


def _database(seed=0):
    g = np.random.default_rng(seed)
    views, labels = [], []
    for c, centre in (("a", 0.0), ("b", 3.0), ("c", 6.0)):
        for _ in range(int(g.integers(2, 6))):
            views.append(g.normal(centre, 0.6, size=(int(g.integers(2, 6)), 4)))
            labels.append(c)
    for _ in range(3):
        views.append(g.normal(20.0, 3.0, size=(3, 4)))
        labels.append(UNKNOWN)
    return views, np.array(labels, dtype=object)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("ct", [0.5, 1.0, 2.0])
def test_vectorised_leave_one_out_equals_a_recogniser_taught_the_rest(seed, ct):
    views, labels = _database(seed)
    fast = leave_one_out_predictions(view_distance_matrix(views), labels, ct)
    for i in range(len(views)):
        r = OpenEndedRecogniser(classification_threshold=ct)
        for j, (v, lab) in enumerate(zip(views, labels, strict=True)):
            if j != i and lab != UNKNOWN:
                r.teach(v, lab)
        assert fast[i] == r.recognise(views[i]).label, (i, labels[i])


def test_far_unknowns_are_rejected_and_counted_right():
    views, labels = _database(0)
    pred = leave_one_out_predictions(view_distance_matrix(views), labels, 1.0)
    assert (pred[labels == UNKNOWN] == UNKNOWN).all()
    tp, _fp, fn = open_set_counts(labels, pred)
    assert tp + fn == int((labels != UNKNOWN).sum())


def test_holdout_scores_are_the_scores_of_the_holdout_predictions():
    views, labels = _database(0)
    known = labels != UNKNOWN
    train = [v for v, k in zip(views, known) if k][::2]
    train_labels = labels[known][::2]
    memories = {"half": (train, train_labels), "all": ([v for v, k in zip(views, known) if k], labels[known])}
    t = holdout_scores(memories, views, labels, (0.5, 1.0))
    assert list(t.columns) == ["memory", "views in memory", "CT", "precision", "recall", "F1", "unknown answers"]
    assert t["memory"].tolist() == ["half", "half", "all", "all"] and t["views in memory"].iloc[0] == len(train)
    for row in t.itertuples(index=False):  # each memory taught once, asked at every CT: the same answers
        mem_views, mem_labels = memories[row.memory]
        want = reject_scores(labels, holdout_predictions(mem_views, mem_labels, views, row.CT))
        assert (row.precision, row.recall, row.F1, row[-1]) == tuple(
            want[k] for k in ("precision", "recall", "F1", "unknown answers")
        )


def test_table_1_averages_f1_per_parameter_value():
    res = pd.DataFrame(
        {
            "VS": [0.02, 0.02, 0.04, 0.04],
            "IW": [4, 8, 4, 8],
            "SL": [0.1] * 4,
            "CT": [1.0] * 4,
            "F1": [0.2, 0.4, 0.6, 0.8],
        }
    )
    t = table_1(res).set_index(["parameter", "value"])["average_f1"]
    assert t[("VS", 0.02)] == pytest.approx(0.3) and t[("IW", 8.0)] == pytest.approx(0.6)
    assert t[("SL", 0.1)] == pytest.approx(0.5)


def test_bad_inputs():
    with pytest.raises(ValueError, match="no categorised view"):
        leave_one_out_predictions(np.zeros((2, 2)), [UNKNOWN, UNKNOWN], 1.0)
    with pytest.raises(ValueError, match="must be 2 x 2"):
        leave_one_out_predictions(np.zeros((3, 3)), ["a", "b"], 1.0)


def test_holdout_predictions_match_the_recogniser():
    from recoglib.openended.evaluation import holdout_predictions

    views, labels = _database(3)
    known = labels != UNKNOWN
    train = [v for v, k in zip(views, known, strict=True) if k][::2]
    train_labels = labels[known][::2]
    pred = holdout_predictions(train, train_labels, views, 1.0)
    r = OpenEndedRecogniser(classification_threshold=1.0)
    for v, lab in zip(train, train_labels, strict=True):
        r.teach(v, lab)
    assert pred.tolist() == [r.recognise(v).label for v in views]


def test_the_default_is_chosen_by_the_per_parameter_averages():
    """Section 6.1's rule: each parameter at its best average F1 (Table 1), then that run -- which
    need not be the best run of the sweep."""
    from recoglib.openended import default_by_averages

    rows = []
    for vs in (0.02, 0.04):
        for ct in (0.5, 1.0):
            rows.append({"VS": vs, "IW": 8, "SL": 0.1, "CT": ct, "F1": 0.1})
    runs = pd.DataFrame(rows)
    runs.loc[(runs.VS == 0.02) & (runs.CT == 0.5), "F1"] = 0.9  # the best run
    runs.loc[(runs.VS == 0.04) & (runs.CT == 1.0), "F1"] = 0.8
    runs.loc[(runs.VS == 0.04) & (runs.CT == 0.5), "F1"] = 0.6
    runs.loc[(runs.VS == 0.02) & (runs.CT == 1.0), "F1"] = 0.7
    # VS averages: 0.02 -> 0.8, 0.04 -> 0.7; CT averages: 0.5 -> 0.75, 1.0 -> 0.75 (tie: the first)
    chosen = default_by_averages(runs)
    assert (chosen.VS, chosen.CT, chosen.F1) == (0.02, 0.5, 0.9)
    runs.loc[(runs.VS == 0.02) & (runs.CT == 1.0), "F1"] = 0.85  # now CT 1.0 averages higher
    chosen = default_by_averages(runs)
    assert (chosen.VS, chosen.CT, chosen.F1) == (0.02, 1.0, 0.85)


def test_a_taught_memory_scores_as_its_views_do():
    from recoglib.openended.evaluation import teach_memory

    views, labels = _database(0)
    known = labels != UNKNOWN
    memory = ([v for v, k in zip(views, known) if k][::2], labels[known][::2])
    taught = teach_memory(memory)
    assert teach_memory(taught) is taught and taught.n_views() == len(memory[0])
    cts = (0.5, 1.0)
    pd.testing.assert_frame_equal(
        holdout_scores({"m": taught}, views, labels, cts), holdout_scores({"m": memory}, views, labels, cts)
    )
    with pytest.raises(ValueError, match=r"a memory must be \(views, labels\) or an OpenEndedRecogniser"):
        teach_memory(3)


def test_evaluate_setting_takes_the_descriptor_setting_as_spin_image_params():
    with pytest.raises(ValueError, match="params must be a SpinImageParams, got tuple"):
        evaluate_setting([], [], (0.06, 8, 0.1), (1.0,))
