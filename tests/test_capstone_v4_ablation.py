"""V4 on the capstone's scene silhouettes, ablated (recoglib.capstone.v4_ablation): the table counts
what it is given, row c of a live table is the stored silhouettes V4 was trained and tested on, and
row b takes the renderer's exact depth where row a takes the sensed world's stereo depth."""

import numpy as np
import pandas as pd
import pytest

from recoglib.capstone import CapstoneSceneParams, v4_ablation_table, v4_fitted, v4_scene_ablation
from recoglib.capstone.robot import _read_exact
from recoglib.capstone.v4_ablation import LIVE_V4_ABLATION, NOT_MATCHED
from recoglib.cues import STEREO_HEAD
from recoglib.results import result_paths
from recoglib.sim.scene import WOOD_TABLE
from recoglib.v4 import CurvednessClassifier


def _v4() -> CurvednessClassifier:
    c = np.array([0.0, 0.05, 0.1, 0.45, 0.5, 0.55, 0.9, 0.95, 1.0])
    return CurvednessClassifier().fit(c, ["box"] * 3 + ["cylinder"] * 3 + ["sphere"] * 3)


def _rows(cond, shapes, curv, failures):
    n = len(shapes)
    return pd.DataFrame(
        {"condition": [cond] * n, "shape": shapes, "curvedness": curv, "failure": failures},
    )


def test_the_table_counts_right_measured_and_failures_per_condition():
    nan = float("nan")
    rows = pd.concat(
        [
            _rows(
                "a", ["box", "sphere", "cylinder", "box"], [0.5, 1.0, nan, nan], ["", "", NOT_MATCHED, "border_contact"]
            ),
            _rows("b", ["box", "sphere", "cylinder", "box"], [0.5, 1.0, 0.5, nan], ["", "", "", "border_contact"]),
            _rows("c", ["box", "sphere", "cylinder", "box"], [0.0, 1.0, 0.5, nan], ["", "", "", "border_contact"]),
            _rows("d", ["box", "sphere", "cylinder", "box"], [0.0, 1.0, 0.5, 0.02], ["", "", "", ""]),
            _rows("e", ["box", "sphere", "cylinder", "box"], [0.0, 1.0, 0.5, 0.02], ["", "", "", ""]),
        ]
    )
    t = v4_ablation_table(rows, _v4()).set_index("row")
    assert list(t.index) == ["a", "b", "c", "d", "e"]
    assert t["silhouettes"].tolist() == [4, 4, 4, 4, 4]
    assert t["measured"].tolist() == [2, 3, 3, 4, 4]
    assert t["shape right"].tolist() == [1, 2, 3, 4, 4]  # a's and b's box at curvedness 0.5 is named a cylinder
    assert t["right %"].tolist() == [50.0, 200 / 3, 100.0, 100.0, 100.0]
    assert t["not measured"].tolist() == [2, 1, 1, 0, 0]
    assert t[NOT_MATCHED].tolist() == [1, 0, 0, 0, 0] and t["border_contact"].tolist() == [1, 1, 1, 0, 0]
    assert "empty_mask" not in t.columns  # only the codes that occur


def test_bad_rows_are_refused():
    with pytest.raises(ValueError, match="columns"):
        v4_ablation_table(pd.DataFrame({"condition": ["a"]}), _v4())
    with pytest.raises(ValueError, match="failure codes"):
        v4_ablation_table(_rows("a", ["box"], [float("nan")], ["cut"]), _v4())
    with pytest.raises(ValueError, match="only"):
        v4_scene_ablation(only=("train", 0, 0))
    with pytest.raises(ValueError, match="train"):
        v4_fitted(pd.DataFrame({"role": ["test"], "curvedness": [0.1], "shape": ["box"]}))


def test_rows_of_a_live_table_follow_their_sensor():
    """Row d is the stored test silhouettes; row b segments the stereo head's depth, row a re-cuts
    those masks by colour and row c segments the exact depth of the same looks, so where b and c
    differ the sensor made the difference, and the rows of a params whose own sensor is the ideal
    one are the ideal rows."""
    from dataclasses import replace

    from recoglib.sim.sensors import IdealDepth

    p = CapstoneSceneParams()
    assert p.sensor is STEREO_HEAD and p.table is WOOD_TABLE
    # chapter 10's live table: its looks are rendered once for both (the cache)
    rows = v4_scene_ablation(p, only=LIVE_V4_ABLATION)
    assert list(dict.fromkeys(rows["condition"])) == ["a", "b", "c", "d", "e"] and len(rows) == 5 * 3 * 2
    stored = _read_exact(result_paths("capstone_silhouettes")[0])
    stored = stored[stored["role"] == "test"]
    c = rows[(rows["condition"] == "d") & (rows["failure"] == "")]
    both = c.merge(stored, on=["object", "cell", "pose"], suffixes=("", "_stored"))
    assert len(both) == len(c) > 0
    assert both["curvedness"].to_numpy().tobytes() == both["curvedness_stored"].to_numpy().tobytes()
    ideal = v4_scene_ablation(replace(p, depth_sensor=IdealDepth()), only=LIVE_V4_ABLATION)
    by = lambda r, k: r[r["condition"] == k].reset_index(drop=True)  # noqa: E731
    pd.testing.assert_frame_equal(by(ideal, "b").drop(columns="condition"), by(rows, "c").drop(columns="condition"))
    # the colour cut changes the stereo masks' outlines
    assert not np.allclose(by(rows, "a")["curvedness"], by(rows, "b")["curvedness"], equal_nan=True)
    with pytest.raises(ValueError, match="outline"):
        v4_scene_ablation(replace(p, outline=None), only=("test", 0, 0))
