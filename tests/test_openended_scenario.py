"""The section 6.2 session: pointing ray, coincident labelling and tracking (Kasaei et al. 2015)."""

import numpy as np
import pytest

from recoglib.openended import UNKNOWN
from recoglib.openended.scenario import Frame, pointing_target, probe_objects, replay_session, session_distances


def test_pointing_target_is_the_centroid_nearest_the_ray_in_front_of_the_hand():
    centroids = np.array([[1.0, 0.0, 0.0], [1.0, 0.5, 0.0], [-1.0, 0.0, 0.0]])
    assert pointing_target((0, 0, 0), (1, 0.02, 0), centroids) == 0
    assert pointing_target((0, 0, 0), (1, 0.5, 0), centroids) == 1
    assert pointing_target((0, 0, 0), (-1, 0, 0), centroids[:2]) is None  # behind the hand
    assert pointing_target((0, 0, 0), (1, 0.2, 0), centroids, point_radius=0.06) is None
    assert pointing_target((0, 0, 0), (1, 0, 0), np.zeros((0, 3))) is None


def test_a_label_counts_only_with_pointing_and_tracks_keep_their_ids():
    frames = (
        Frame({"mug_0": (0.62, -0.10, 0.0)}),
        Frame({"mug_0": (0.65, -0.08, 1.0)}, menu="Mug"),  # menu without pointing: ignored
        Frame({"mug_0": (0.66, -0.07, 2.0)}, pointed_at="mug_0"),  # pointing without menu: ignored
        Frame({"mug_0": (0.66, -0.07, 2.0)}, pointed_at="mug_0", menu="Mug"),
    )
    res = replay_session(frames)
    assert [r.tids for r in res] == [(1,), (1,), (1,), (1,)]
    assert [r.taught for r in res] == [None, None, None, (1, "Mug", 4)]  # every view of the track
    assert [r.pointed_tid for r in res] == [None, None, 1, 1]
    assert [r.answers[0] for r in res] == [UNKNOWN, UNKNOWN, UNKNOWN, "Mug"]
    assert res[3].truth == ("mug_0",)
    # the instructor's arm is in the image only while pointing, and its candidate is not a track
    assert [len(r.instructor) for r in res] == [0, 0, 1, 1]
    assert res[2].arm.shape == (4, 3) and res[0].arm is None


def test_views_per_label_caps_the_views_taught_and_the_session_helpers():
    frames = (
        Frame({"mug_0": (0.62, 0.10, 0.0)}),
        Frame({"mug_0": (0.64, 0.11, 1.0)}),
        Frame({"mug_0": (0.64, 0.12, 2.0)}, pointed_at="mug_0", menu="Mug"),
    )
    res = replay_session(frames, views_per_label=2)
    assert res[2].taught == (1, "Mug", 2)
    table = session_distances(res)
    assert list(table.object) == ["mug_0"] * 3 and table.nd.isna().sum() == 2 and table.nd.iloc[-1] == 0.0
    with pytest.raises(ValueError, match="views_per_label must be a positive integer"):
        replay_session(frames, views_per_label=0)


def test_probe_objects_recognises_against_a_stored_memory(tmp_path):
    path = str(tmp_path / "memory.sqlite")
    frames = (Frame({"mug_0": (0.70, 0.0, 0.0)}), Frame({"mug_0": (0.70, 0.0, 1.0)}, pointed_at="mug_0", menu="Mug"))
    replay_session(frames, memory=path)
    probes = probe_objects(path, ["mug_0", "teapot_0"], yaws_rad=(0.0,))
    assert list(probes.object) == ["mug_0", "teapot_0"]
    assert probes.answer.iloc[0] == "Mug" and probes.nd.iloc[0] == pytest.approx(0.0, abs=1e-9)
    assert probes.nd.iloc[1] > 1.0 and probes.answer.iloc[1] == UNKNOWN
    with pytest.raises(ValueError, match="not in the catalogue"):
        probe_objects(path, ["teacup"])
    with pytest.raises(ValueError, match="holds no taught view"):
        probe_objects(str(tmp_path / "empty.sqlite"), ["mug_0"])


def test_bad_frames():
    with pytest.raises(ValueError, match="not on the table"):
        replay_session((Frame({"mug_0": (0.6, 0.0, 0.0)}, pointed_at="vase_0", menu="Vase"),))
    with pytest.raises(ValueError, match="not in the catalogue"):
        replay_session((Frame({"teacup": (0.6, 0.0, 0.0)}),))
