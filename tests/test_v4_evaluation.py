"""Outcomes, thesis marks and the Table 8.1 helpers (thesis section 8.5.2)."""

import numpy as np
import pandas as pd
import pytest

from recoglib import paper
from recoglib.evaluation import outcome_counts
from recoglib.v4.classifier import REJECT_LABEL, CurvednessClassifier
from recoglib.v4.evaluation import (
    OUTCOMES,
    format_table,
    outcome,
    outcome_from_percentages,
    score_views,
    thesis_mark,
)
from recoglib.v4.experiment import thesis_outcomes


def test_outcomes():
    assert outcome("box", "box", [0.8, 0.15, 0.05]) == "correct"
    assert outcome("cylinder", "cylinder", [0.6, 0.35, 0.05]) == "rescued"
    assert outcome("box", "cylinder", [0.6, 0.35, 0.05]) == "wrong"
    assert outcome("sphere", REJECT_LABEL, [0.1, 0.45, 0.45]) == "unclassified"
    with pytest.raises(ValueError, match="truth"):
        outcome("cone", "box", [1, 0, 0])
    with pytest.raises(ValueError, match="answer"):
        outcome("box", "cone", [1, 0, 0])


def test_thesis_cells_scored_by_the_rules():
    # object 6 at 0 deg: 58.1 / 38.7 / 3.2, a cylinder rescued by the box/cylinder rule
    assert outcome_from_percentages("C", 58.1, 38.7, 3.2) == "rescued"
    # object 16 at 0 deg: a box sent to the cylinders by the same rule
    assert outcome_from_percentages("B", 57.9, 38.6, 3.5) == "wrong"
    # object 14 at 90 deg: 51.9 % cylinder, 47.6 % sphere, no answer
    assert outcome_from_percentages("C", 0.5, 51.9, 47.6) == "unclassified"
    assert outcome_from_percentages("B", 98.2, 1.6, 0.2) == "correct"
    with pytest.raises(ValueError, match="non-negative"):
        outcome_from_percentages("B", -1, 50, 51)


def test_marks():
    assert [thesis_mark(o) for o in OUTCOMES] == ["none", "uncertain", "uncertain", "misclassified"]
    with pytest.raises(ValueError):
        thesis_mark("maybe")


def test_thesis_table_outcomes_match_its_marks_where_the_rules_decide():
    t = thesis_outcomes(paper.table("thesis_table_8_1"))
    assert set(t["outcome"]) <= set(OUTCOMES)
    # every cell the thesis marks misclassified or uncertain is not "correct" by the rules, except
    # object 14 at 0 deg, which the text calls a sphere although S = 68.6 < 70
    odd = t[(t["mark"] != "none") & (t["outcome"] == "correct")]
    assert odd.empty
    wrong = t[t["outcome"] == "wrong"][["object", "slant_deg"]].values.tolist()
    assert [5, 0] in wrong and [16, 0] in wrong


def _scored():
    clf = CurvednessClassifier().fit(
        np.r_[np.zeros(5), np.full(5, 0.6) + np.arange(5) * 0.02, np.ones(5)],
        ["box"] * 5 + ["cylinder"] * 5 + ["sphere"] * 5,
    )
    rows = pd.DataFrame(
        {
            "label": ["1 a", "1 a", "2 b"],
            "set": ["train", "train", "test"],
            "shape_class": ["box", "cylinder", "sphere"],
            "slant_deg": [0.0, 30.0, 0.0],
            "curvedness": [0.0, 0.3, np.nan],
        }
    )
    return score_views(rows, clf)


def test_score_views_and_counts():
    s = _scored()
    assert s["answer"].tolist() == ["box", "cylinder", REJECT_LABEL]
    assert s["outcome"].tolist() == ["correct", "rescued", "unclassified"]
    assert np.allclose(s[["B", "C", "S"]].iloc[:2].sum(axis=1), 100.0)
    counts = outcome_counts(s, "set", OUTCOMES)
    assert counts.loc["train", "total"] == 2 and counts.loc["test", "unclassified"] == 1
    with pytest.raises(ValueError, match="curvedness"):
        score_views(pd.DataFrame({"shape_class": ["box"]}), None)


def test_format_table_is_plain_text_with_marks():
    text = format_table(_scored())
    lines = text.splitlines()
    assert lines[0].startswith("object") and len(lines) == 3
    assert "?" in lines[1] and "no contour" in lines[2] and "-" in lines[2]
    with pytest.raises(ValueError, match="need columns"):
        format_table(pd.DataFrame({"label": []}))
