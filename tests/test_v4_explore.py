"""Exploratory movements when V4 answers "unclassified" (thesis section 8.5.2)."""

import numpy as np
import pytest

from recoglib.sim.kinematics import ReachError
from recoglib.v4.classifier import REJECT_LABEL, CurvednessClassifier
from recoglib.v4.explore import ExplorationPolicy, Observation, Viewpoint, explore_viewpoints
from recoglib.v4.synthetic import circle_outline, rasterise, rectangle_outline, stadium_outline


def _classifier():
    c = np.concatenate([np.linspace(0.0, 0.06, 10), np.linspace(0.45, 0.65, 10), np.linspace(0.97, 1.0, 10)])
    y = ["box"] * 10 + ["cylinder"] * 10 + ["sphere"] * 10
    return CurvednessClassifier().fit(c, y)


def _cylinder_camera(view: Viewpoint) -> Observation:
    """A synthetic upright cylinder: a rectangle seen from the side, a circle from above."""
    if view.elevation_deg < 15:
        return Observation(rasterise(rectangle_outline(80, 160)))
    if view.elevation_deg > 75:
        return Observation(rasterise(circle_outline(45)))
    return Observation(rasterise(stadium_outline(80, 90, np.pi / 2)))


def test_policy_sequence():
    views = ExplorationPolicy().viewpoints(Viewpoint(10.0, 90.0))
    assert [(v.azimuth_deg, v.elevation_deg) for v in views] == [(10, 90), (30, 70), (-10, 50), (50, 40)]
    views = ExplorationPolicy(max_moves=2).viewpoints(Viewpoint(0.0, 0.0))
    assert [(v.azimuth_deg, v.elevation_deg) for v in views] == [(0, 0), (20, 20), (-20, 40)]


def test_top_view_of_cylinder_explored_until_classified():
    res = explore_viewpoints(_cylinder_camera, _classifier(), Viewpoint(0.0, 90.0))
    assert res.steps[0].answer in (REJECT_LABEL, "sphere")
    if res.steps[0].answer == REJECT_LABEL:
        assert res.answer == "cylinder"
        assert 1 <= res.n_moves <= 3


def test_unreachable_and_cut_views_are_skipped():
    calls = []

    def camera(view):
        calls.append(view)
        if len(calls) == 1:
            raise ReachError("pose out of reach")
        if len(calls) == 2:
            img = np.zeros((100, 100), np.uint8)
            img[:, 40:60] = 200  # cut by the border
            return Observation(img)
        return Observation(rasterise(circle_outline(40)), source="free camera")

    res = explore_viewpoints(camera, _classifier(), Viewpoint(0.0, 40.0))
    assert [s.answer for s in res.steps] == [REJECT_LABEL, REJECT_LABEL, "sphere"]
    assert [s.failure.code for s in res.steps[:2]] == ["out_of_reach", "border_contact"]
    assert res.steps[0].error == "out_of_reach: pose out of reach" and res.steps[2].failure is None
    assert res.steps[2].source == "free camera" and res.n_moves == 2


def test_gives_up_after_max_moves():
    res = explore_viewpoints(
        lambda v: Observation(np.zeros((50, 50), np.uint8)),
        _classifier(),
        Viewpoint(0.0, 40.0),
        ExplorationPolicy(max_moves=2),
    )
    assert res.answer == REJECT_LABEL and res.n_moves == 2


def test_bad_inputs():
    with pytest.raises(ValueError, match="elevation"):
        Viewpoint(0.0, 120.0)
    with pytest.raises(ValueError, match="max_moves"):
        ExplorationPolicy(max_moves=-1)
    with pytest.raises(ValueError, match="neither"):
        ExplorationPolicy(elevation_step_deg=0, azimuth_step_deg=0)
    with pytest.raises(ValueError, match="Viewpoint"):
        explore_viewpoints(_cylinder_camera, _classifier(), (0, 40))


def test_wrong_input_from_the_observer_propagates():
    """Only measurement failures are skipped: a camera that returns a wrong image (or raises a
    plain ValueError) is the caller's mistake and stops the exploration."""

    def broken(view):
        raise ValueError("azimuth_deg must be finite")

    with pytest.raises(ValueError, match="azimuth_deg must be finite"):
        explore_viewpoints(broken, _classifier(), Viewpoint(0.0, 40.0))
    with pytest.raises(ValueError, match=r"image must be \(H, W\)"):
        explore_viewpoints(lambda v: Observation(np.zeros((4, 4, 4, 4), np.uint8)), _classifier(), Viewpoint(0.0, 40.0))
