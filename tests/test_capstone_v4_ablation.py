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


def test_the_elongation_sweep_takes_a_disc_for_a_sphere_and_a_long_ellipse_out_of_the_sphere_class():
    """Ideal ellipses that differ only in elongation: a disc is all curve (index 1, a sphere);
    at twice as long as wide the index has fallen and V4 no longer answers sphere; the
    posteriors are V4's own and sum to one; bad sweeps are refused."""
    from recoglib.capstone import elongation_sweep

    v4 = _v4()
    sweep = elongation_sweep(v4, (1.0, 2.0))
    assert list(sweep.columns) == ["elongation", "curvedness", "shape", "P(box)", "P(cylinder)", "P(sphere)"]
    disc, long = sweep.iloc[0], sweep.iloc[1]
    assert disc["curvedness"] == pytest.approx(1.0) and disc["shape"] == "sphere"
    assert long["curvedness"] < disc["curvedness"] - 0.1 and long["shape"] != "sphere"
    probs = sweep[["P(box)", "P(cylinder)", "P(sphere)"]].to_numpy()
    assert np.allclose(probs.sum(axis=1), 1.0)
    assert np.allclose(probs[1], v4.predict_proba([long["curvedness"]])[0])
    for bad in ((0.5,), (), (1.0, np.nan)):
        with pytest.raises(ValueError, match="elongations"):
            elongation_sweep(v4, bad)
    with pytest.raises(ValueError, match="minor_px"):
        elongation_sweep(v4, (1.0,), minor_px=5)
    with pytest.raises(ValueError, match="v4 must be"):
        elongation_sweep("v4", (1.0,))


def test_v4_by_object_counts_each_objects_looks_with_its_catalogue_size(tmp_path):
    """Per primitive-shaped object found: its looks, right from the look alone and with
    exploration, and D1, D2 from its catalogue mesh; also on rows read back from CSV (empty
    shape_truth as NaN); an object outside the catalogue is refused."""
    from recoglib.capstone import v4_by_object
    from recoglib.capstone.scene import _catalogue

    objects = pd.DataFrame(
        {
            "object": ["citrus_06", "citrus_06", "citrus_06", "mug_07", "ball_08"],
            "category": ["citrus", "citrus", "citrus", "mug", "ball"],
            "found": [True, True, False, True, True],
            "shape_truth": ["sphere", "sphere", "sphere", "", "sphere"],
            "shape": ["sphere", "cylinder", "", "cylinder", "sphere"],
            "look_shape": ["unclassified", "cylinder", "", "cylinder", "sphere"],
            "mask_curvedness": [0.97, 0.5, 1.0, np.nan, np.nan],
        }
    )
    path = tmp_path / "objects.csv"
    objects.to_csv(path, index=False)
    for table in (objects, pd.read_csv(path)):
        out = v4_by_object(table).set_index("object")
        assert list(out.index) == ["ball_08", "citrus_06"]
        lemon = out.loc["citrus_06"]
        assert (lemon["object-looks"], lemon["right, look alone"], lemon["right"], lemon["right %"]) == (2, 0, 1, 50.0)
        spec = _catalogue(CapstoneSceneParams())["citrus"][6].spec
        lo, hi = np.asarray(spec.local_bounds)
        d = np.sort(hi - lo)[::-1]
        assert lemon["D1 (cm)"] == round(100 * d[0], 1) and lemon["elongation"] == round(d[0] / d[1], 2)
    # V4 on the simulator's masks: the lemon's first look (0.97) a sphere, its second (0.5) not,
    # the found ball's outline untraced (NaN) not named
    ideal = v4_by_object(objects, v4=_v4()).set_index("object")["right, simulator's mask"]
    assert ideal.to_dict() == {"ball_08": 0, "citrus_06": 1}
    with pytest.raises(ValueError, match="mask_curvedness"):
        v4_by_object(objects.drop(columns=["mask_curvedness"]), v4=_v4())
    with pytest.raises(ValueError, match="v4 must be"):
        v4_by_object(objects, v4="v4")
    with pytest.raises(ValueError, match="not an object"):
        v4_by_object(objects.assign(object=["lemon_99"] * 5))
    with pytest.raises(ValueError, match="columns"):
        v4_by_object(objects.drop(columns=["look_shape"]))
