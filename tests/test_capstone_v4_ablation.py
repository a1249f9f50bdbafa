"""V4 on the capstone's scene silhouettes, ablated (recoglib.capstone.v4_ablation): the table counts
what it is given, and row b of a live table is the stored silhouettes V4 was trained and tested on."""

import numpy as np
import pandas as pd
import pytest

from recoglib.capstone import CapstoneSceneParams, v4_ablation_table, v4_fitted, v4_scene_ablation
from recoglib.capstone.robot import _read_exact
from recoglib.capstone.v4_ablation import NOT_MATCHED
from recoglib.results import result_paths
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
            _rows("b", ["box", "sphere", "cylinder", "box"], [0.0, 1.0, 0.5, nan], ["", "", "", "border_contact"]),
            _rows("c", ["box", "sphere", "cylinder", "box"], [0.0, 1.0, 0.5, 0.02], ["", "", "", ""]),
        ]
    )
    t = v4_ablation_table(rows, _v4()).set_index("row")
    assert list(t.index) == ["a", "b", "c"]
    assert t["silhouettes"].tolist() == [4, 4, 4]
    assert t["measured"].tolist() == [2, 3, 4]
    assert t["shape right"].tolist() == [1, 3, 4]  # a's box at curvedness 0.5 is named a cylinder
    assert t["right %"].tolist() == [50.0, 100.0, 100.0]
    assert t["not measured"].tolist() == [2, 1, 0]
    assert t[NOT_MATCHED].tolist() == [1, 0, 0] and t["border_contact"].tolist() == [1, 1, 0]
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


def test_row_b_of_a_live_table_is_the_stored_test_silhouettes():
    rows = v4_scene_ablation(CapstoneSceneParams(), only=("test", 0, 0))
    assert set(rows["condition"]) == {"a", "b", "c"} and len(rows) == 3 * 3 * 2
    stored = _read_exact(result_paths("capstone_silhouettes")[0])
    stored = stored[stored["role"] == "test"]
    b = rows[(rows["condition"] == "b") & (rows["failure"] == "")]
    both = b.merge(stored, on=["object", "cell", "pose"], suffixes=("", "_stored"))
    assert len(both) == len(b) > 0
    assert both["curvedness"].to_numpy().tobytes() == both["curvedness_stored"].to_numpy().tobytes()
