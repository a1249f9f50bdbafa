"""Survey helpers: catalogue, seeded viewpoints, summary; and stereo accuracy on rig scenes."""

import numpy as np
import pandas as pd
import pytest

from recoglib.dorsal.survey import load_boxes, sample_views, summarise


def test_catalogue_loads():
    boxes = load_boxes()
    names = [b.name for b in boxes]
    assert {"book", "bar", "cube"} <= set(names) and len(names) == len(set(names))
    for b in boxes:
        assert np.all(np.diff(b.dims_mm) <= 0) and b.kind in ("flat", "elongated", "compact")


def test_bad_catalogue(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[x]\nshape = "box"\nsize = [0.1, -0.2, 0.3]\ncolor = [1, 1, 1, 1]\nkind = "flat"\n')
    with pytest.raises(ValueError, match="positive"):
        load_boxes(bad)


def test_views_are_seeded_and_in_range():
    boxes = load_boxes()
    a = sample_views(boxes, 40, seed=3)
    b = sample_views(boxes, 40, seed=3)
    pd.testing.assert_frame_equal(a, b)
    assert not a.equals(sample_views(boxes, 40, seed=4))
    assert a.azimuth_deg.between(-45, 45).all() and a.elevation_deg.between(30, 55).all()
    assert a.distance_m.between(0.4, 0.6).all()
    with pytest.raises(ValueError, match="n_views"):
        sample_views(boxes, 0)


def test_summary_counts_failures_and_errors():
    df = pd.DataFrame(
        {
            "stereo_ok": [True, True, False, True],
            "stereo_err1": [0.01, -0.02, np.nan, 0.08],
            "stereo_err2": [0.0, 0.01, np.nan, 0.0],
            "stereo_err3": [0.02, 0.0, np.nan, 0.0],
            "cloud_ok": [True] * 4,
            "cloud_err1": [0.0] * 4,
            "cloud_err2": [0.0] * 4,
            "cloud_err3": [0.001] * 4,
        }
    )
    s = summarise(df)
    assert s.loc["stereo", "measured"] == 3 and s.loc["stereo", "success_rate"] == pytest.approx(0.75)
    assert s.loc["stereo", "max_abs_err"] == pytest.approx(0.08)
    assert s.loc["stereo", "within_tol"] == pytest.approx(2 / 3)
    assert s.loc["cloud", "within_tol"] == 1.0


def test_face_angles_bins_and_percent_tables():
    from recoglib.dorsal.survey import box_sensor_ablation, face_angle_deg, percent_table, success_by_angle

    df = pd.DataFrame(
        {
            "azimuth_deg": [0.0, 50.0, -40.0, 100.0],
            "yaw_deg": [0.0, 5.0, 0.0, 0.0],
            "stereo_ok": [False, True, True, False],
        }
    )
    assert face_angle_deg(df).tolist() == [0.0, 45.0, 40.0, 10.0]
    bins = success_by_angle(df)
    assert bins["views"].tolist() == [2, 2] and bins["success rate"].tolist() == [0.0, 1.0]
    shown = percent_table(pd.DataFrame({"views": [4], "success_rate": [0.756789]}), decimals=1)
    assert list(shown.columns) == ["views", "success_rate (%)"] and shown.iloc[0, 1] == 75.7
    with pytest.raises(ValueError, match="ablation=True"):
        box_sensor_ablation(df)


@pytest.fixture(scope="module")
def rig():
    from recoglib.sim import Rig

    r = Rig(seed=0)
    yield r
    r.close()


def test_stereo_within_five_percent_on_rig_scenes(rig):
    """Seeded rig scenes with three faces well in view (about 40 degrees off the face normals):
    every dimension within 5 % of the truth."""
    from recoglib.dorsal.survey import run_survey

    boxes = [b for b in load_boxes() if b.name in ("brick", "book", "bar", "tea_box")]
    views = pd.DataFrame(
        {
            "box": ["brick", "book", "bar", "tea_box"],
            "yaw_deg": [20.0, 25.0, 30.0, 15.0],
            "azimuth_deg": [-30.0, -15.0, -20.0, -25.0],
            "elevation_deg": [40.0, 45.0, 35.0, 40.0],
            "distance_m": [0.5, 0.55, 0.45, 0.5],
        }
    )
    df = run_survey(rig, views, boxes)
    assert df.stereo_ok.all(), df.stereo_reason.tolist()
    errs = df[["stereo_err1", "stereo_err2", "stereo_err3"]].abs().to_numpy()
    assert errs.max() < 0.05
    assert df.cloud_ok.all()


def test_face_on_rig_view_is_reported(rig):
    """Looking square on to a face, the stereo method refuses with a reason instead of guessing."""
    from recoglib.dorsal.stereo_box import FAILURE_REASONS
    from recoglib.dorsal.survey import run_survey

    boxes = [b for b in load_boxes() if b.name == "brick"]
    views = pd.DataFrame(
        {"box": ["brick"], "yaw_deg": [0.0], "azimuth_deg": [0.0], "elevation_deg": [40.0], "distance_m": [0.5]}
    )
    df = run_survey(rig, views, boxes)
    assert not df.stereo_ok.iloc[0] and df.stereo_reason.iloc[0] in FAILURE_REASONS


def test_the_head_is_the_default_and_the_ablation_measures_the_rendered_pair(rig):
    """By default both methods read the pair as the stereo head records it; ``_ideal`` measures the same
    render with exact images and depth, equal to a survey without sensors."""
    import dataclasses

    from recoglib.dorsal.survey import run_survey, summarise, survey_methods, unchanged_by_sensor
    from recoglib.sim import IdealDepth

    boxes = [b for b in load_boxes() if b.name == "brick"]
    views = pd.DataFrame(
        {"box": ["brick"], "yaw_deg": [20.0], "azimuth_deg": [-30.0], "elevation_deg": [40.0], "distance_m": [0.5]}
    )
    df = run_survey(rig, views, boxes)
    assert survey_methods(df) == ["stereo", "cloud", "stereo_ideal", "cloud_ideal"]
    plain = run_survey(rig, views, boxes, depth_sensor=IdealDepth(), image_noise=None, ablation=False)
    assert survey_methods(plain) == ["stereo", "cloud"]
    for method in ("stereo", "cloud"):
        for col in ("ok", "reason", "D1", "D2", "D3"):
            assert df[f"{method}_ideal_{col}"].iloc[0] == plain[f"{method}_{col}"].iloc[0]
    # the matched depth's stray points grow the cloud; the exact one does not
    assert df.cloud_ok.iloc[0] and df.cloud_D3.iloc[0] > df.cloud_ideal_D3.iloc[0] + 1.0
    assert list(summarise(df, methods=survey_methods(df)).index) == survey_methods(df)
    assert unchanged_by_sensor(df, "stereo") and not unchanged_by_sensor(df, "cloud")
    with pytest.raises(ValueError, match="ablation=True"):
        unchanged_by_sensor(plain)
    own = rig.camera
    rig.camera = dataclasses.replace(own, depth_sensor=IdealDepth())
    try:
        with pytest.raises(ValueError, match="no depth_sensor"):
            run_survey(rig, views, boxes)
    finally:
        rig.camera = own


def test_an_example_view_is_measured_on_the_recorded_pair(rig):
    from recoglib.dorsal.examples import measure_examples

    table, images, measured = measure_examples(rig, load_boxes(), examples=(("brick", 20),))
    assert list(table.index) == ["brick"] and table.loc["brick", "true (mm)"] == "120 x 80 x 55"
    assert table.loc["brick", "max err %"] < 5 and table.loc["brick", "SOS"] > table.loc["brick", "AOS"]
    assert images["brick"].shape == (480, 640, 3) and measured["brick"].ok
    assert len(rig.objects) == 0  # the box is removed again


def test_cloud_erosions_leave_the_outline_out_and_erode_px_is_checked(rig):
    from recoglib.dorsal.cloud_box import measure_box_cloud_capture
    from recoglib.dorsal.survey import run_survey, survey_methods

    boxes = [b for b in load_boxes() if b.name == "brick"]
    views = pd.DataFrame(
        {"box": ["brick"], "yaw_deg": [20.0], "azimuth_deg": [-30.0], "elevation_deg": [40.0], "distance_m": [0.5]}
    )
    df = run_survey(rig, views, boxes, ablation=False, cloud_erosions=(3,))
    assert survey_methods(df) == ["stereo", "cloud", "cloud_e3"] and df.cloud_e3_ok.iloc[0]
    for k in ("D1", "D2", "D3"):  # a subset of the cloud's points: no larger a box
        assert df[f"cloud_e3_{k}"].iloc[0] <= df[f"cloud_{k}"].iloc[0] + 1e-9
    for bad in (-1, 2.5, True, 100):
        with pytest.raises(ValueError, match="erode_px"):
            measure_box_cloud_capture(None, 1, erode_px=bad)
