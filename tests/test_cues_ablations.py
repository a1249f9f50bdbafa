"""Chapter 8's small ablations (recoglib.cues.ablations): objects per role, the stereo working range,
the sensor ablation's sensing columns and the table-texture experiment."""

from __future__ import annotations

import pandas as pd
import pytest

from recoglib.cues import (
    ABLATION_ROLES,
    REDUCED_METHODS,
    REDUCED_SUBSET,
    REDUCED_WORLDS,
    STORED_ABLATIONS,
    TRUE_MASK_ROW,
    ablation_objects,
    ablation_sensors,
    ablation_tables,
    ablation_task,
    ablation_tasks,
    cue_sensor_ablation,
    reduced_table2,
    stereo_working_range,
    table_texture_ablation,
)
from recoglib.results import load_results
from recoglib.sim.sensors import IdealDepth, StereoMatching
from recoglib.validation import ArgumentTypeError


def test_ablation_objects_by_role():
    part = ablation_objects(("box", "can"))
    assert set(part) == set(ABLATION_ROLES)
    assert [o.name for o in part["test"]] == ["box_04", "box_05", "can_04", "can_05"]
    assert not {o.name for o in part["train"]} & {o.name for o in part["test"]}
    with pytest.raises(ValueError, match="does not hold"):
        ablation_objects(("box",), {"train": (12,)})


def test_stereo_working_range_of_the_closest_views():
    r = stereo_working_range(StereoMatching(min_depth_m=0.2))
    # f_x b / 0.2 m with the 320 px, 50 deg camera and the 9 cm head: about 154 px
    assert r["min_disparity_px"] == 15 and r["max_disparity_px"] == 159
    assert 0.2 < r["near_side_m"] < 0.3
    with pytest.raises(ArgumentTypeError, match="StereoMatching"):
        stereo_working_range(IdealDepth())


def test_sensor_ablation_refuses_bad_input():
    with pytest.raises(ValueError, match="non-empty mapping"):
        cue_sensor_ablation({})
    with pytest.raises(ArgumentTypeError, match="depth sensor"):
        cue_sensor_ablation({"x": "stereo"})
    with pytest.raises(ValueError, match="rule"):
        cue_sensor_ablation({"ideal": IdealDepth()}, methods=((("FPFH",), "median"),))


def test_sensor_ablation_sensing_columns_with_exact_depth():
    t = cue_sensor_ablation({"ideal": IdealDepth()}, categories=("box", "can"), n_views=1, methods=())
    assert list(t.index) == ["ideal"] and t.attrs["test views"] == 4
    assert t.loc["ideal", "object depth (%)"] == 100.0 and t.loc["ideal", "other depth (%)"] == 100.0
    assert t.loc["ideal", "IoU"] > 0.9 and t.loc["ideal", "FPFH computed"] == 4


def test_a_textured_table_gives_the_matcher_something_to_match():
    t = table_texture_ablation(StereoMatching(min_depth_m=0.2), categories=("box", "can"), n_views=1)
    assert list(t.index) == ["flat colour", "random texture", "wood veneer"]
    assert t.loc["random texture", "other depth (%)"] > 3 * t.loc["flat colour", "other depth (%)"]
    assert t.loc["random texture", "IoU"] > t.loc["flat colour", "IoU"]
    assert t.loc["wood veneer", "other depth (%)"] > 3 * t.loc["flat colour", "other depth (%)"]


def test_reduced_table2_refuses_an_unknown_world():
    with pytest.raises(ValueError, match="v9"):
        reduced_table2("v9")


def test_ablation_tasks_cover_the_stored_tables():
    tasks = ablation_tasks()
    rows = [*ablation_sensors(), TRUE_MASK_ROW]
    assert [p for k, p in tasks if k == "sensor"] == rows
    assert len([t for t in tasks if t[0] == "reduced"]) == 2 * len(REDUCED_WORLDS) * len(REDUCED_METHODS)
    stored = {name: load_results(name) for name in STORED_ABLATIONS}
    assert stored["cues_sensor_ablation"]["depth sensor"].tolist() == rows
    reduced = stored["cues_reduced_table2"]
    assert len(reduced) == 2 * len(tasks[len(rows) :])
    small = reduced["categories"] == "+".join(REDUCED_SUBSET)
    assert (reduced["views"] == 56).where(~small, reduced["views"] == 16).all() and small.sum() == len(reduced) // 2
    methods = ["+".join(m) for m in REDUCED_METHODS]
    full = reduced[~small].groupby("world")["method"].unique().map(list).to_dict()
    assert (reduced[~small]["categories"] == "all").all() and full == dict.fromkeys(REDUCED_WORLDS, methods)
    # the old matcher is measured without categorisers
    old = stored["cues_sensor_ablation"].set_index("depth sensor").loc["StereoMatching, OpenCV's band"]
    assert old[["FPFH right", "HoG+FPFH right"]].isna().all() and old["FPFH computed"] == 11
    # the true mask: the segmentation is the simulator's, so its IoU is 1
    assert stored["cues_sensor_ablation"].set_index("depth sensor").loc[TRUE_MASK_ROW, "IoU"] == 1.0


def test_ablation_task_and_tables_refuse_bad_input():
    with pytest.raises(ValueError, match="sensor must be one of"):
        ablation_task(("sensor", "Kinect"))
    with pytest.raises(ValueError, match="world/cues"):
        ablation_task(("reduced", "v1"))
    with pytest.raises(ValueError, match="world/cues"):
        ablation_task(("reduced", "v1/HoG/box/can"))
    with pytest.raises(ValueError, match="at least two distinct categories"):
        reduced_table2("v1", categories=("box", "sofa"))
    with pytest.raises(ValueError, match="'sensor' or 'reduced'"):
        ablation_task(("texture", "StereoMatching"))
    with pytest.raises(ValueError, match="one table per task"):
        ablation_tables(ablation_tasks(), [])


def test_ablation_tables_group_rows_by_table_in_task_order():
    tasks = [("reduced", "v1/HoG"), ("sensor", "IdealDepth"), ("reduced", "v2/HoG")]
    frames = [pd.DataFrame({"x": [i]}) for i in range(3)]
    tables = ablation_tables(tasks, frames)
    assert tables["cues_sensor_ablation"]["x"].tolist() == [1]
    assert tables["cues_reduced_table2"]["x"].tolist() == [0, 2]
