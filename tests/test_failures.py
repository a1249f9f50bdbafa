"""The failure convention (recoglib.failures): reason codes, Failure values, MeasurementError, tables."""

import numpy as np
import pytest

from recoglib.dorsal.stereo_box import FAILURE_REASONS, BoxMeasurement, BoxMeasurementError
from recoglib.failures import FAILURE_CODES, Failure, MeasurementError, codes_of, failure_table, register_codes
from recoglib.sim.grasp import GRASP_FAILURES
from recoglib.v4.segmentation import V4_SEGMENTATION_FAILURES, BorderContactError, EmptyMaskError, segment


def test_every_domain_registers_documented_codes():
    assert set(codes_of("stereo_box")) == set(FAILURE_REASONS)
    assert {"too_wide", "too_heavy", "not_lifted", "slipping"} <= set(GRASP_FAILURES)
    assert set(V4_SEGMENTATION_FAILURES) == {"empty_mask", "border_contact", "contour_too_small"}
    assert all(meaning for _, meaning in FAILURE_CODES.values())


def test_failure_is_frozen_with_plain_details():
    f = Failure("not_lifted", "it stayed on the table", {"rise_mm": np.float64(2.0)})
    assert f.domain == "grasp" and "rise" in f.meaning
    assert type(f.details["rise_mm"]) is float and str(f) == "not_lifted: it stayed on the table"
    with pytest.raises(TypeError):
        f.details["rise_mm"] = 3.0
    err = f.error()
    assert isinstance(err, MeasurementError) and isinstance(err, ValueError) and err.failure == f


def test_unknown_codes_and_clashes_are_refused():
    with pytest.raises(ValueError, match="unknown failure reason"):
        Failure("fell_over", "no such code")
    with pytest.raises(ValueError, match="already registered"):
        register_codes("elsewhere", {"not_lifted": "another meaning"})
    with pytest.raises(ValueError, match="snake_case"):
        register_codes("x", {"Not Lifted": "bad"})
    with pytest.raises(ValueError, match="not one of 'stereo_box'"):
        BoxMeasurementError("not_lifted", "a grasp code is no stereo-box code")


def test_segmentation_errors_carry_codes_and_keep_their_message():
    with pytest.raises(EmptyMaskError) as info:
        segment(np.zeros((40, 40), np.uint8))
    assert info.value.code == "empty_mask" and str(info.value).startswith("the mask")
    img = np.zeros((60, 60), np.uint8)
    img[:, :30] = 200
    with pytest.raises(BorderContactError) as info:
        segment(img)
    assert info.value.failure.code == "border_contact"


def test_box_measurement_failure_value():
    m = BoxMeasurement.from_error(BoxMeasurementError("not_visible", "nothing there"))
    assert not m.ok and m.failure == Failure("not_visible", "nothing there")
    assert str(BoxMeasurementError("cut_by_border", "x")) == "cut_by_border: x"


def test_failure_table_counts_by_code():
    items = [None, "", Failure("slipping", "moved 6 mm"), "slipping", MeasurementError("not_visible", "none"), None]
    t = failure_table(items)
    assert t.loc["slipping", "count"] == 2 and t.loc["not_visible", "count"] == 1
    assert t.loc["slipping", "share %"] == pytest.approx(100 * 2 / 6)
    assert list(t.index) == ["slipping", "not_visible"] and t.loc["not_visible", "domain"] == "stereo_box"
    with pytest.raises(ValueError, match="unknown failure reason"):
        failure_table(["typo_code"])


# --------------------------------------------------------------------------- one convention everywhere


def _import_every_module() -> None:
    import importlib
    import pkgutil

    import recoglib

    for info in pkgutil.walk_packages(recoglib.__path__, "recoglib."):
        importlib.import_module(info.name)


def test_the_module_docstring_names_every_registered_domain():
    import recoglib.failures

    _import_every_module()
    domains = {d for d, _ in FAILURE_CODES.values()}
    assert len(domains) >= 10
    missing = sorted(d for d in domains if f'``"{d}"``' not in recoglib.failures.__doc__)
    assert not missing, f"recoglib/failures.py's docstring does not list the domains {missing}"


def test_shared_events_have_one_code_reused_by_the_other_domains():
    from recoglib.capstone.pipeline import CAPSTONE_FAILURES
    from recoglib.openended import OPENENDED_SEGMENTATION_FAILURES as OPENENDED_FAILURES
    from recoglib.sim.kinematics import REACH_FAILURES
    from recoglib.tabletop import TABLETOP_FAILURES
    from recoglib.weight import VIEW_REFUSALS

    assert FAILURE_CODES["out_of_reach"][0] == "kinematics" and REACH_FAILURES == ("out_of_reach",)
    assert GRASP_FAILURES[0] == "out_of_reach" and "out_of_reach" not in codes_of("grasp")
    assert VIEW_REFUSALS == ("out_of_reach",)
    assert FAILURE_CODES["no_table_plane"][0] == "tabletop" and TABLETOP_FAILURES == ("no_table_plane",)
    assert OPENENDED_FAILURES[0] == "no_table_plane" and "no_table_plane" not in codes_of("openended_segmentation")
    assert not {"look_unreachable", "look_no_table"} & set(CAPSTONE_FAILURES)
    meanings = [m for _, m in FAILURE_CODES.values()]
    assert len(meanings) == len(set(meanings)), "two codes share a meaning"


def test_reach_error_is_a_coded_measurement_error_and_wrong_poses_are_not():
    from recoglib.sim.kinematics import ReachError, check_reach

    far = np.eye(4)
    far[:3, 3] = (3.0, 0.0, 0.5)
    with pytest.raises(ReachError) as info:
        check_reach(far)
    err = info.value
    assert isinstance(err, MeasurementError) and isinstance(err, ValueError)
    assert err.code == "out_of_reach" and err.failure.domain == "kinematics" and "beyond the arm" in str(err)
    with pytest.raises(ValueError) as info:
        check_reach(np.eye(3))  # not a pose: wrong input, no reason code
    assert not isinstance(info.value, MeasurementError)


class _FakeImage:
    """The part of a rig CameraImage the table-top pipeline and segment_view read: a 60 x 90 grid."""

    def __init__(self, z: float):
        from recoglib.sim.scene import TABLE

        H, W = 60, 90
        x, y = np.meshgrid(np.linspace(0.45, 0.95, W), np.linspace(-0.3, 0.3, H))
        self.shape = (H, W)
        self.valid = np.ones((H, W), bool)
        self._points = np.column_stack([x.ravel(), y.ravel(), np.full(H * W, TABLE.height + z)])
        self.T_world_cam = np.eye(4)

    def points_world(self):
        return self._points

    def colours(self):
        return np.zeros_like(self._points, dtype=np.uint8)


def test_cue_segmentation_reports_registered_codes_and_propagates_wrong_input():
    from recoglib.cues.segmentation import SegmentationParams, segment_view

    bare = segment_view(_FakeImage(z=0.0))  # a table and nothing on it
    assert bare.empty and bare.failure.code == "no_object" and bare.reason == "no_object"
    assert bare.failure.domain == "cues_segmentation"
    nothing = segment_view(_FakeImage(z=5.0))  # every point far above the region of interest
    assert nothing.empty and nothing.failure.code == "no_table_plane" and nothing.failure.domain == "tabletop"
    with pytest.raises(ValueError, match="params must be a TabletopParams"):
        segment_view(_FakeImage(z=0.0), SegmentationParams(tabletop="default"))
    found = _FakeImage(z=0.0)
    x, y = found._points[:, 0], found._points[:, 1]
    found._points[(x > 0.6) & (x < 0.7) & (abs(y) < 0.1), 2] += 0.05
    seg = segment_view(found)  # a block 5 cm above the table: the object, no failure
    assert not seg.empty and seg.failure is None and seg.reason == ""


def test_descriptors_raise_descriptor_errors_for_failures_and_value_errors_for_wrong_input():
    from recoglib.cues.descriptors import DESCRIPTOR_FAILURES, DescriptorError, dense_sift, fpfh

    assert set(DESCRIPTOR_FAILURES) == {"empty_segmentation", "no_keypoints", "too_few_points"}
    rgb = np.zeros((40, 40, 3), np.uint8)
    with pytest.raises(DescriptorError) as info:
        dense_sift(rgb, np.zeros((40, 40), bool))
    assert info.value.code == "empty_segmentation"
    with pytest.raises(DescriptorError) as info:
        fpfh(np.random.default_rng(0).uniform(size=(5, 3)))
    assert info.value.code == "too_few_points" and info.value.details == {"points": 5}
    for call, message in (
        (lambda: dense_sift(rgb.astype(float), np.ones((40, 40), bool)), "uint8"),
        (lambda: dense_sift(rgb, np.ones((10, 10), bool)), "mask must have the image's shape"),
        (lambda: fpfh(np.zeros((50, 2))), "N x 3"),
    ):
        with pytest.raises(ValueError, match=message) as info:
            call()
        assert not isinstance(info.value, MeasurementError)


def _vocabularies(cues):
    from recoglib.cues.bow import Vocabulary

    dims = {"SIFT": 128, "opponentSIFT": 384, "HoG": 36, "FPFH": 33}
    return [Vocabulary(np.random.default_rng(1).uniform(size=(4, dims[c])).astype(np.float32)) for c in cues]


def test_candidate_histograms_count_only_measurement_failures():
    from recoglib.cues.categoriser import candidate_histograms

    cues = ("SIFT", "FPFH")
    rgb = np.zeros((40, 40, 3), np.uint8)
    mask = np.zeros((40, 40), bool)
    h, failed = candidate_histograms(rgb, mask, np.zeros((3, 3)), None, cues, _vocabularies(cues))
    assert failed == cues and not h.any()  # empty mask, three points: both cues fail, as in a database view
    with pytest.raises(ValueError, match="uint8"):
        candidate_histograms(rgb.astype(float), mask, np.zeros((3, 3)), None, cues, _vocabularies(cues))
    with pytest.raises(ValueError, match="N x 3"):
        candidate_histograms(rgb, mask, np.zeros((40, 2)), None, ("FPFH",), _vocabularies(("FPFH",)))


class _FakeRig:
    """A rig whose arm raises ``error`` at look_at; captures are recorded, not rendered."""

    table_top_z = 0.7
    camera = None

    def __init__(self, error: Exception):
        self.error, self.calls = error, []

    def look_at(self, *args, **kwargs):
        raise self.error

    def set_arm(self, q):
        pass

    home = None

    def free_camera_capture(self, *args, **kwargs):
        self.calls.append("free camera")
        return type("Capture", (), {"left": "free camera image"})()


def test_scene_look_falls_back_only_for_an_unreachable_pose():
    from recoglib.scenes import SceneCamera, look
    from recoglib.sim.kinematics import ReachError

    rig, camera = _FakeRig(ReachError("pose out of reach")), SceneCamera((0.6, 0.0), 0.0, 50.0, 0.7)
    got = look(rig, camera)
    assert got.image == "free camera image" and rig.calls == ["free camera"] and got.source == "free camera"
    assert got.failure.code == "out_of_reach" and rig.camera is None  # the rig's camera is restored
    with pytest.raises(ValueError, match="elevation_deg must"):
        look(_FakeRig(ValueError("elevation_deg must lie in [0, 90]")), camera)


def test_view_source_uses_the_free_camera_only_for_an_unreachable_pose(tmp_path, monkeypatch):
    from recoglib.sim.kinematics import ReachError
    from recoglib.views import Viewpoint, ViewSource

    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    src = ViewSource()
    vp = Viewpoint(0.0, 40.0)
    assert src._arm_view(_FakeRig(ReachError("out of reach")), 0, (0.62, 0.0, 0.8), vp, 0.5, None, None) is False
    with pytest.raises(ValueError, match="behind the robot"):
        src._arm_view(_FakeRig(ValueError("target is behind the robot")), 0, (0.62, 0.0, 0.8), vp, 0.5, None, None)


def test_capstone_look_propagates_wrong_input_and_refuses_a_camera_tuple():
    # an unreachable pose falls back to the free camera with the shared "out_of_reach" code inside
    # recoglib.scenes.look (test_scene_look_falls_back_only_for_an_unreachable_pose above)
    from recoglib.capstone import scene_camera
    from recoglib.capstone.pipeline import look_and_recognise
    from recoglib.sim.kinematics import ReachError

    with pytest.raises(ValueError, match="distance must"):
        look_and_recognise(_FakeRig(ValueError("distance must be positive")), {}, scene_camera(), knowledge=None)
    with pytest.raises(ValueError, match="camera must be a recoglib.scenes.SceneCamera"):
        look_and_recognise(_FakeRig(ReachError("unused")), {}, (0.0, 40.0, 0.6), knowledge=None)


def test_v4_measure_reports_segmentation_codes_and_propagates_wrong_input():
    from recoglib.v4.experiment import N_FEATURE_SAMPLES, measure

    empty = measure(np.zeros((60, 60), np.uint8))
    assert empty.failure.code == "empty_mask" and np.isnan(empty.curvedness) and empty.error.startswith("empty_mask: ")
    small = np.zeros((60, 60), np.uint8)
    small[20:36, 20:36] = 200  # a 16 x 16 square: 60 outline points and 256 pixels pass, 60 steps < 64 samples
    m = measure(small)
    assert m.failure.code == "contour_too_small" and m.failure.details == {"steps": 60} and N_FEATURE_SAMPLES == 64
    big = np.zeros((80, 80), np.uint8)
    big[20:60, 20:60] = 200
    ok = measure(big)
    assert ok.failure is None and ok.error == "" and np.isfinite(ok.curvedness)
    with pytest.raises(ValueError, match="image must be"):
        measure(np.zeros((4, 4, 4, 4), np.uint8))


def test_measurement_errors_survive_a_copy_with_their_code():
    import copy

    from recoglib.cues.descriptors import DescriptorError
    from recoglib.sim.kinematics import ReachError
    from recoglib.tabletop import NoTableError

    for err in (
        ReachError("pose out of reach", distance_m=1.2),
        NoTableError("only 2 points lie in the region of interest"),
        DescriptorError("too_few_points", "FPFH needs at least 30 points", points=4),
        BoxMeasurementError("not_visible", "nothing there"),
        MeasurementError("slipping", "moved 6 mm"),
    ):
        back = copy.deepcopy(err)
        assert type(back) is type(err) and back.failure == err.failure and str(back) == str(err)
