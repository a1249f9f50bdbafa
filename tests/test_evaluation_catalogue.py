"""recoglib.evaluation (reject label, score tables) and recoglib.catalogue (one format, one loader)."""

import numpy as np
import pandas as pd
import pytest

from recoglib import evaluation as E
from recoglib.catalogue import Field, load_catalogue, load_specs
from recoglib.v4 import REJECT_LABEL


def test_reject_label_is_shared():
    assert E.UNKNOWN == E.REJECT_LABEL == REJECT_LABEL == "unclassified"


def test_score_summary_and_counts():
    groups = {"a": (np.array([0.9, 0.8, 0.6]), np.array([True, True, False])), "b": (np.array([1.0]), np.array([True]))}
    t = E.score_summary(groups)
    assert t.loc["a", "views"] == 3 and t.loc["a", "accuracy %"] == pytest.approx(66.7)
    assert t.loc["a", "confidence when wrong %"] == 60.0 and np.isnan(t.loc["b", "confidence when wrong %"])
    df = pd.DataFrame({"set": ["x", "x", "y"], "outcome": ["correct", "wrong", "correct"]})
    c = E.outcome_counts(df, "set", ("correct", "wrong"))
    assert c.loc["x"].tolist() == [1, 1, 2]
    with pytest.raises(ValueError, match="not among"):
        E.outcome_counts(df, "set", ("correct",))


def test_confusion_table_and_accuracy():
    truth = ["box", "box", "cylinder"]
    answers = ["box", E.UNKNOWN, "box"]
    t = E.confusion_table(truth, answers, labels=["box", "cylinder"])
    assert list(t.columns) == ["box", "cylinder", "unclassified"]
    assert t.loc["box", "unclassified"] == 1 and t.loc["cylinder", "box"] == 1
    assert E.accuracy(truth, answers) == pytest.approx(100 / 3)
    assert list(E.confusion_table(truth, ["box", "box", "box"], labels=["box", "cylinder"], reject=False).columns) == [
        "box",
        "cylinder",
    ]
    pct = E.confusion_table(["a", "a", "b", "b"], ["a", "b", "b", "b"], labels=["a", "b"], reject=False, percent=True)
    assert pct.loc["a"].tolist() == [50.0, 50.0] and pct.loc["b"].tolist() == [0.0, 100.0]
    with pytest.raises(ValueError, match="reject=False"):
        E.confusion_table(truth, answers, labels=["box", "cylinder"], reject=False)
    with pytest.raises(ValueError, match="every true label and answer"):
        E.confusion_table(truth, ["box", "box", "sphere"], labels=["box", "cylinder"])
    with pytest.raises(ValueError, match="equal length"):
        E.accuracy(["a"], ["a", "b"])


def test_answer_rates_split_correct_wrong_rejected():
    assert E.answer_rates(["a", "b", "c", "d"], ["a", "zzz", E.UNKNOWN, "d"]) == {"C": 50.0, "W": 25.0, "U": 25.0}
    with pytest.raises(ValueError, match="equal non-empty"):
        E.answer_rates([], [])


def test_each_branch_of_algorithm_1():
    U = E.UNKNOWN
    cases = [
        ((U, U), (0, 0, 0)),  # continue
        (("mug", "mug"), (1, 0, 0)),  # TP
        ((U, "mug"), (0, 1, 0)),  # FP
        (("mug", U), (0, 0, 1)),  # FN
        (("mug", "vase"), (0, 1, 1)),  # FP and FN
    ]
    for (tc, pc), counts in cases:
        assert E.open_set_counts([tc], [pc]) == counts
    tc, pc = zip(*[c[0] for c in cases], strict=True)
    assert E.open_set_counts(list(tc) * 2, list(pc) * 2) == (2, 4, 4)
    with pytest.raises(ValueError, match="equal length"):
        E.open_set_counts(["a"], ["a", "b"])


def test_precision_recall_f1_and_reject_scores():
    p, r, f = E.precision_recall_f1(6, 2, 4)
    assert (p, r) == (0.75, 0.6) and f == pytest.approx(2 * 0.75 * 0.6 / 1.35)
    assert E.precision_recall_f1(0, 0, 0) == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="non-negative"):
        E.precision_recall_f1(-1, 0, 0)
    s = E.reject_scores(["a", "a", "b", E.UNKNOWN], ["a", E.UNKNOWN, "a", E.UNKNOWN])
    assert (s["TP"], s["FP"], s["FN"], s["unknown answers"]) == (1, 1, 2, 2)
    assert (s["precision"], s["recall"]) == (0.5, 1 / 3) and s["F1"] == pytest.approx(0.4)


def test_class_scores_one_against_the_rest():
    t = E.class_scores(["a", "a", "b", "b", E.UNKNOWN], ["a", "b", "b", E.UNKNOWN, "a"])
    assert list(t.index) == ["a", "b"]
    assert t.loc["a", ["TP", "FP", "FN", "support"]].tolist() == [1, 1, 1, 2]
    assert t.loc["b", ["TP", "FP", "FN"]].tolist() == [1, 1, 1] and t.loc["b", "F1"] == pytest.approx(0.5)


def test_threshold_rule_and_sweep():
    nearest = np.array(["a", "b", "a"], dtype=object)
    nd = np.array([0.5, 1.5, np.nan])
    assert E.threshold_rule(nearest, nd, 1.0).tolist() == ["a", E.UNKNOWN, "a"]  # NaN: no scale, never unknown
    assert E.threshold_rule(nearest, nd, 1.5).tolist() == ["a", "b", "a"]  # at most CT: the category
    sweep = E.threshold_sweep(["a", "b", "b"], nearest, nd, [1.0, 2.0])
    assert sweep.columns.tolist() == ["CT", "TP", "FP", "FN", "precision", "recall", "F1", "unknown answers"]
    assert sweep[["TP", "FP", "FN", "unknown answers"]].to_numpy().tolist() == [[1, 1, 2, 1], [2, 1, 1, 0]]
    for bad in (0.0, -1.0, np.inf, np.nan, "one"):
        with pytest.raises(ValueError, match="classification threshold must be a positive number"):
            E.threshold_rule(nearest, nd, bad)
    with pytest.raises(ValueError, match="one shape"):
        E.threshold_rule(nearest, nd[:2], 1.0)
    with pytest.raises(ValueError, match="thresholds is empty"):
        E.threshold_sweep(["a", "b", "b"], nearest, nd, [])


def test_one_loader_with_chapter_fields(tmp_path):
    p = tmp_path / "cat.toml"
    p.write_text('[a]\nshape = "box"\nsize = [0.1, 0.1, 0.1]\nnumber = 3\n\n[b]\nshape = "sphere"\nsize = [0.03]\n')
    fields = (Field("number", int, default=0, minimum=0), Field("note", str, ""))
    entries = load_catalogue(p, fields)
    assert [e.name for e in entries] == ["a", "b"] and entries[0]["number"] == 3 and entries[1]["number"] == 0
    assert entries[1].spec.shape == "sphere"
    free = load_catalogue(p)
    assert dict(free[0].fields) == {"number": 3}
    with pytest.raises(ValueError, match="unknown field"):
        load_specs(p)
    p.write_text('[a]\nshape = "box"\nsize = [0.1, 0.1, 0.1]\nnumber = "three"\n')
    with pytest.raises(ValueError, match=r"cat.toml: object 'a': number must be an integer"):
        load_catalogue(p, fields)
    p.write_text('[a]\nshape = "box"\nsize = [0.1, 0.1 0.1]\n')
    with pytest.raises(ValueError, match=r"not valid TOML.*line 3"):
        load_catalogue(p)


def test_rate_interval_is_clopper_pearsons_and_refuses_impossible_counts():
    """rate_interval: the exact interval, whose ends are where seeing k or fewer (and k or more)
    has probability alpha / 2 (checked with the binomial distribution itself), 0 and 100 % at the
    ends; counts that cannot be a rate are refused by name."""
    from scipy.stats import binom

    from recoglib.evaluation import rate_interval

    for k, n in ((1, 12), (3, 22), (8, 34), (5, 5), (0, 30)):
        low, high = rate_interval(k, n)
        assert 0.0 <= low <= 100.0 * k / n <= high <= 100.0
        if k < n:
            assert binom.cdf(k, n, high / 100) == pytest.approx(0.025, abs=1e-9)
        if k > 0:
            assert binom.sf(k - 1, n, low / 100) == pytest.approx(0.025, abs=1e-9)
    assert rate_interval(0, 30)[0] == 0.0 and rate_interval(5, 5)[1] == 100.0
    assert rate_interval(1, 12, level=0.5)[1] < rate_interval(1, 12)[1]
    for k, n, match in ((-1, 3, "k must"), (4, 3, "k must"), (1, 0, "n must"), (1.0, 3, "k must"), (True, 3, "k must")):
        with pytest.raises((TypeError, ValueError), match=match):
            rate_interval(k, n)
    for level in (0.0, 1.0, 95):
        with pytest.raises(ValueError, match="level"):
            rate_interval(1, 3, level=level)
