"""recoglib.cues.experiments and figures (chapter 8, Madry et al. 2012): the best integration chosen
on counts of views right, ties kept as ties, and the learnt weights of eq. 2."""

import pandas as pd
import pytest

from recoglib.cues import (
    DESCRIPTORS,
    SEGMENT_OUTCOMES,
    best_integration,
    best_integrations,
    fusion_weights,
    integration_counts,
    rate_by_segment,
    scene_cue_rates,
    segment_outcomes,
    views_right,
)


def _rates(rows):
    """A rates table in the protocol's form: ``(repetition, setup, method, kind, right, n_test, weights)``."""
    out = []
    for rep, setup, method, kind, right, n, weights in rows:
        rule, _, cues = method.partition(": ") if kind != "single" else ("", "", method)
        out.append(
            {
                "repetition": rep,
                "setup": setup,
                "method": method,
                "kind": kind,
                "cues": cues,
                "rule": rule,
                "rate": round(100.0 * right / n, 4),
                "n_test": n,
                "weights": weights,
            }
        )
    return pd.DataFrame(out)


def test_views_right_recovers_integer_counts_from_rounded_rates():
    r = _rates([(0, 4, "A", "single", 396, 448, ""), (1, 4, "A", "single", 1, 3, ""), (2, 4, "A", "single", 0, 7, "")])
    assert views_right(r).tolist() == [396, 1, 0]
    bad = r.assign(rate=[50.0, 50.0, 50.0])  # half of 3 or 7 views is no whole number
    with pytest.raises(ValueError, match="not a whole number"):
        views_right(bad)
    with pytest.raises(ValueError, match="n_test"):
        views_right(r.drop(columns="n_test"))


def test_a_tie_in_counts_is_a_tie_although_the_mean_rounded_rates_differ():
    # 448 views a repetition: 396 + 425 = 821 right for both, but per repetition the rounded rates
    # are 88.3929 + 94.8661 against 88.8393 + 94.4196; their means differ in the last digit
    rows = [
        (0, 4, "product: HoG+FPFH", "linear", 396, 448, "0.0 1.0"),
        (1, 4, "product: HoG+FPFH", "linear", 425, 448, "0.4 0.6"),
        (0, 4, "product: opponentSIFT+HoG+FPFH", "linear", 398, 448, "0.0 0.0 1.0"),
        (1, 4, "product: opponentSIFT+HoG+FPFH", "linear", 423, 448, "0.2 0.4 0.4"),
        (0, 4, "sum: HoG+FPFH", "linear", 390, 448, "0.5 0.5"),
        (1, 4, "sum: HoG+FPFH", "linear", 420, 448, "0.5 0.5"),
        (0, 4, "FPFH", "single", 440, 448, ""),  # a single cue is no integration
        (1, 4, "FPFH", "single", 440, 448, ""),
        (0, 0, "sum: HoG+FPFH", "linear", 448, 448, "0.5 0.5"),  # another setup
        (1, 0, "sum: HoG+FPFH", "linear", 448, 448, "0.5 0.5"),
    ]
    r = _rates(rows)
    means = r[r["setup"] == 4].groupby("method")["rate"].mean()
    assert means["product: HoG+FPFH"] != means["product: opponentSIFT+HoG+FPFH"]
    counts = integration_counts(r)
    assert counts["views right"].tolist() == [821, 821, 810] and (counts["views"] == 896).all()
    assert counts.index[0] == "product: HoG+FPFH"  # fewer cues first among the tied
    assert best_integrations(r) == [(("HoG", "FPFH"), "product"), (("opponentSIFT", "HoG", "FPFH"), "product")]
    assert best_integration(r) == (("HoG", "FPFH"), "product")
    assert best_integrations(r, setup=0) == [(("HoG", "FPFH"), "sum")]
    # one more view right breaks the tie
    r.loc[(r["method"] == "product: opponentSIFT+HoG+FPFH") & (r["repetition"] == 1), "rate"] = round(
        100 * 424 / 448, 4
    )
    assert best_integrations(r) == [(("opponentSIFT", "HoG", "FPFH"), "product")]


def test_integration_counts_refuse_what_cannot_be_compared():
    r = _rates([(0, 4, "sum: A+B", "linear", 10, 20, "0.5 0.5"), (0, 4, "sum: A+C", "linear", 10, 30, "0.5 0.5")])
    with pytest.raises(ValueError, match="different numbers of test views"):
        integration_counts(r)
    with pytest.raises(ValueError, match="no integration at setup 3"):
        best_integrations(r, setup=3)


def test_fusion_weights_per_repetition_and_cue():
    r = _rates(
        [
            (0, 4, "product: HoG+FPFH", "linear", 396, 448, "0.0 1.0"),
            (1, 4, "product: HoG+FPFH", "linear", 425, 448, "0.4 0.6"),
            (0, 4, "chi2: HoG+FPFH", "nonlinear", 396, 448, ""),
        ]
    )
    w = fusion_weights(r, "product: HoG+FPFH")
    assert list(w.columns) == ["HoG", "FPFH"] and list(w.index) == [0, 1]
    assert w.loc[1, "HoG"] == 0.4 and w.loc[0, "FPFH"] == 1.0
    with pytest.raises(ValueError, match="linear integration"):
        fusion_weights(r, "chi2: HoG+FPFH")
    with pytest.raises(ValueError, match="no rates of method"):
        fusion_weights(r, "sum: HoG+FPFH")
    with pytest.raises(ValueError, match="one weight per cue"):
        fusion_weights(r.assign(weights=["0.5", "0.4 0.6", ""]), "product: HoG+FPFH")


def _candidates(opc, precision, recall, correct):
    return pd.DataFrame({"objects_per_candidate": opc, "precision": precision, "recall": recall, "correct": correct})


def test_segment_outcomes_take_the_first_condition_that_holds():
    c = _candidates(
        [2, 2, 1, 1, 1], [0.5, 0.95, 0.8, 0.95, 0.9], [0.9, 0.5, 0.5, 0.6, 0.7], [True, False, True, False, True]
    )
    assert segment_outcomes(c).tolist() == [
        "merged with a neighbour",
        "merged with a neighbour",
        "table included",
        "split or partly lost",
        "clean",  # the thresholds themselves are clean
    ]
    assert set(segment_outcomes(c)) <= set(SEGMENT_OUTCOMES)
    table = rate_by_segment(c)
    assert table.loc["merged with a neighbour"].tolist() == [2, 50.0]
    assert table["objects"].sum() == len(c)
    with pytest.raises(ValueError, match=r"lacks the score columns \['recall'\]"):
        segment_outcomes(c.drop(columns="recall"))


def test_scene_cue_rates_per_view_and_cue():
    scored = pd.DataFrame({"view": ["overview", "overview", "fixated", "fixated"], "category": ["mug"] * 4})
    for k, d in enumerate(DESCRIPTORS):
        scored[f"predicted_{d}"] = ["mug", "can", "mug", "mug"] if k == 0 else ["can"] * 4
    database = pd.Series({**{d: 50.0 for d in DESCRIPTORS}, "best integration": 60.0})
    out = scene_cue_rates(scored, pd.Series({"overview": 40.0, "fixated": 70.0}), database)
    assert list(out.index) == [*DESCRIPTORS, "best integration"]
    assert out.loc[DESCRIPTORS[0]].tolist() == [50.0, 50.0, 100.0]
    assert out.loc[DESCRIPTORS[1], "scenes, fixated"] == 0.0
    assert out.loc["best integration"].tolist() == [60.0, 40.0, 70.0]
    with pytest.raises(ValueError, match="database lacks the rates of"):
        scene_cue_rates(scored, pd.Series({"overview": 40.0, "fixated": 70.0}), database.drop("best integration"))
