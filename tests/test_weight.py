"""Weight from grasping: the sensor noise model, the force-trace windows, reason codes, measured geometry."""

import dataclasses
from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np
import pytest

from recoglib.dorsal import BoxMeasurement
from recoglib.failures import Failure
from recoglib.loc import load_loc_catalogue
from recoglib.results import load_results
from recoglib.sim import ObjectSpec, Rig
from recoglib.sim.grasp import ForceTrace, GraspPlan, WeighResult
from recoglib.weight import (
    GRASP_FAILURES,
    HANG_TILT_DEG,
    NO_NOISE,
    READING_FAILURES,
    ROBOTIQ_FT300,
    SWEEPS,
    WEIGHT_TRIALS_RESULTS,
    FTNoiseSpec,
    Viewpoint,
    analyse_trace,
    chapter_trials,
    check_live_subset,
    grasp_failure_code,
    hanging_check,
    measured_geometry,
    plot_weighing,
    sensor_noise,
    stored_sweep,
    sweep_table,
    weigh_object,
)
from recoglib.weight.cache import record_key
from recoglib.weight.weigh import refused_reading


def _plan():
    return GraspPlan(
        "top",
        np.array([0, 0, -1.0]),
        np.array([0, 1.0, 0]),
        0.0,
        np.eye(4),
        np.eye(4),
        0.1,
        True,
    )


def _result(code, lifted=False):
    return WeighResult(
        lifted=lifted,
        failure=None if lifted else Failure(code, f"a {code} failure"),
        mass=None,
        mass_se=None,
        true_mass=0.3,
        wrench=None,
        lift_height=0.0,
        plan=_plan(),
        close=None,
        trace=ForceTrace(np.zeros(0), np.zeros((0, 6)), ()),
    )


def test_noise_spec_figures_and_validation():
    assert ROBOTIQ_FT300.force_sigma == 0.1 and ROBOTIQ_FT300.torque_sigma == 0.005 and ROBOTIQ_FT300.rate_hz == 100
    np.testing.assert_allclose(ROBOTIQ_FT300.sigma, [0.1] * 3 + [0.005] * 3)
    with pytest.raises(ValueError, match="force_sigma must be >= 0"):
        FTNoiseSpec("x", -0.1, 0.0, 100.0)
    with pytest.raises(ValueError, match="rate_hz must be positive"):
        FTNoiseSpec("x", 0.1, 0.0, 0.0)


def test_noisy_sensor_holds_quantises_and_has_the_stated_spread():
    with Rig(seed=0) as rig:
        rig.step(50)
        exact = rig.ft.read_raw()
        with sensor_noise(rig, ROBOTIQ_FT300, seed=3) as ft:
            assert rig.ft is ft
            a, b = ft.read_raw(), ft.read_raw()
            np.testing.assert_array_equal(a, b)  # one value per 10 ms sample, however often read
            np.testing.assert_allclose(a[:3] / 0.01, np.round(a[:3] / 0.01), atol=1e-6)  # 0.01 N steps
            samples = []
            for _ in range(400):
                rig.step(3)  # 12.5 ms: a new sample every read
                samples.append(ft.read_raw())
            s = np.array(samples)
        assert rig.ft is not ft  # the exact sensor is back
    dev = s - exact
    assert np.std(dev[:, :3], axis=0) == pytest.approx([0.1] * 3, rel=0.15)
    assert abs(np.mean(dev[:, 2])) < 0.02


def test_reason_codes_come_from_the_rig():
    for code in ("out_of_reach", "too_wide", "too_heavy", "slipping"):
        assert grasp_failure_code(_result(code)) == code and code in GRASP_FAILURES
    assert grasp_failure_code(_result("", lifted=True)) is None
    with pytest.raises(ValueError, match="WeighResult"):
        grasp_failure_code("slipping")


def test_a_block_too_heavy_for_the_grip_is_found_by_lifting_it():
    """The rig's planner refuses a block heavier than the grip holds when told its mass; the
    weighing robot, which does not know it, tries the lift and the block does not come up."""
    from recoglib.weight.experiments import Trial, weigh_once

    heavy = ObjectSpec("lead_block", shape="box", size=(0.12, 0.08, 0.06), mass=14.0, color=(0.9, 0.9, 0.8, 1.0))
    with Rig(seed=5) as rig:
        obj = rig.add_object(heavy, (0.55, 0.0), yaw_rad=0.3)
        told = rig.grasp_lift_weigh(obj)
    assert told.failure.code == "too_heavy" and told.trace.time.size == 0
    out = weigh_once(Trial(heavy, yaw_deg=20.0, seed=5, noise=NO_NOISE))
    assert not out.ok and out.code in ("not_lifted", "slipping") and out.result.trace.time.size > 0
    assert all(a.code != "too_heavy" for a in out.attempts)


def test_measured_geometry_uses_the_measurement_not_the_truth():
    R = np.eye(3)[:, [1, 0, 2]] * [1, 1, -1]  # a left-handed frame is made right-handed
    m = BoxMeasurement(
        ok=True,
        dims_mm=np.array([120.0, 80.0, 60.0]),
        rotation=R,
        centre=np.array([0.5, 0.1, 0.2]),
    )
    g = measured_geometry(m)
    assert g.extents == (0.12, 0.08, 0.06) and np.linalg.det(g.T_world_obj[:3, :3]) == pytest.approx(1.0)
    np.testing.assert_allclose(g.centre, [0.5, 0.1, 0.2])
    with pytest.raises(ValueError, match="failed measurement"):
        measured_geometry(BoxMeasurement(ok=False, reason="not_visible"))


def test_weighing_viewpoints_are_the_shared_viewpoint():
    from recoglib.views import Viewpoint as SharedViewpoint
    from recoglib.weight import CANONICAL_VIEWPOINTS, LOOK_DISTANCE

    assert Viewpoint is SharedViewpoint
    assert all(isinstance(v, SharedViewpoint) and v.distance == LOOK_DISTANCE for v in CANONICAL_VIEWPOINTS)
    with pytest.raises(ValueError, match="elevation must lie"):
        Viewpoint(0.0, 95.0)
    with pytest.raises(ValueError, match="non-empty sequence"):
        weigh_object(None, None, (0.5, 0.0, 0.1), [(0.0, 40.0)])


def test_trace_windows_and_weight_of_a_real_grasp():
    spec = ObjectSpec("block", shape="box", size=(0.12, 0.08, 0.06), material="pine", density=500.0)
    with Rig(seed=0) as rig:
        obj = rig.add_object(spec, (0.55, 0.0), yaw_rad=0.3)
        with sensor_noise(rig, NO_NOISE):
            res = rig.grasp_lift_weigh(obj)
    assert res.lifted, res.reason
    ana = analyse_trace(res)
    assert list(ana.windows)[:6] == [
        "tare",
        "approach",
        "close",
        "lift",
        "settle",
        "measure",
    ]
    assert ana.mass == pytest.approx(res.mass, rel=2e-3) and ana.mass == pytest.approx(spec.true_mass, rel=0.01)
    assert abs(ana.force[ana.in_window("tare")].mean()) < 1e-6
    assert ana.still_at is not None and ana.window("lift")[1] <= ana.still_at <= ana.window("measure")[1]
    with pytest.raises(ValueError, match="no measurement window"):
        analyse_trace(_result("out_of_reach"))
    # the figure: the whole trace, and the plateau close up at +-0.5 N around the estimate
    fig = plot_weighing(ana, spec.true_mass)
    whole, plateau = fig.axes
    assert plateau.get_ylim() == pytest.approx((ana.mass * 9.81 - 0.5, ana.mass * 9.81 + 0.5))
    assert plateau.get_xlim()[0] == pytest.approx(ana.window("settle")[0])
    assert whole.get_ylim()[1] - whole.get_ylim()[0] > 1.0 and whole.get_xlabel() == "time from the tare (s)"
    plt.close(fig)


def test_cache_key_depends_on_every_field():
    base = {"object": "b", "seed": 1}
    assert record_key(base) == record_key(dict(base))
    assert record_key(base) != record_key({**base, "seed": 2})
    with pytest.raises(ValueError, match="JSON"):
        record_key({"x": object()})
    assert dataclasses.asdict(NO_NOISE)["force_sigma"] == 0.0


def _lifted(force, mass, window=0.5):
    """A lifted result whose mean tared force is ``force`` (sensor frame) and estimate ``mass``."""
    phases = (("tare", 0.0), ("approach", 0.25), ("measure", 3.0), ("release", 3.0 + window))
    return WeighResult(
        lifted=True,
        failure=None,
        mass=mass,
        mass_se=0.001,
        true_mass=mass,
        wrench=np.r_[force, 0.0, 0.0, 0.0],
        lift_height=0.1,
        plan=_plan(),
        close=None,
        trace=ForceTrace(np.linspace(0, 4, 5), np.zeros((5, 6)), phases),
    )


def test_a_reading_off_gravity_is_refused_as_not_hanging():
    """The sideways part of the force read is refused beyond noise plus a 2 degree tilt: a clean
    1.28 kg reading passes, the same weight read with 6 N sideways (chapter 5's tissue box, whose
    squeezed contacts leave pybullet's joint reaction off gravity) does not."""
    exact = SimpleNamespace(force_sigma=0.0, rate_hz=None)
    noisy = SimpleNamespace(force_sigma=0.1, rate_hz=100.0)
    weight = 1.28 * 9.81
    assert hanging_check(_lifted([0.04, 0.0, weight], 1.28), exact) is None
    tilt = np.sin(np.radians(HANG_TILT_DEG)) * weight  # the tilt allowance alone
    assert hanging_check(_lifted([0.99 * tilt, 0.0, weight], 1.28), exact) is None
    assert hanging_check(_lifted([1.01 * tilt, 0.0, weight], 1.28), exact).code == "load_not_hanging"
    # the noise's allowance: 3.72 standard errors of the tared mean over 50 + 25 readings
    se = 0.1 * np.sqrt(1 / 50 + 1 / 25)
    assert hanging_check(_lifted([0.99 * tilt + 3.6 * se, 0.0, weight], 1.28), noisy) is None
    assert hanging_check(_lifted([1.01 * tilt + 3.8 * se, 0.0, weight], 1.28), noisy).code == "load_not_hanging"
    bad = hanging_check(_lifted([5.95, -2.01, 12.09], 12.09 / 9.81), noisy)
    assert bad.code == "load_not_hanging" and bad.details["sideways_N"] == pytest.approx(np.hypot(5.95, 2.01))
    assert "load_not_hanging" in READING_FAILURES
    refused = refused_reading(_lifted([6.0, 0.0, weight], 1.28), bad)
    assert not refused.lifted and refused.mass is None and grasp_failure_code(refused) == "load_not_hanging"
    assert hanging_check(_result("not_lifted"), noisy) is None  # nothing lifted, nothing to check


def test_still_force_spread_follows_the_noise():
    """The settling rule's allowance: 0 for the exact sensor, the chi-square 95 % bound of a
    sample standard deviation over the window's independent readings for a noisy one."""
    with Rig(seed=0) as rig:
        assert rig.ft.still_force_spread(0.1) == 0.0
        with sensor_noise(rig, ROBOTIQ_FT300) as ft:
            spread = ft.still_force_spread(0.1)  # 10 readings at 100 Hz
            assert spread == pytest.approx(0.1 * np.sqrt(16.918978 / 9), rel=1e-6)
            draws = np.random.default_rng(0).standard_normal((20000, 10)) * 0.1
            # the bound is on the sample standard deviation (ddof 1); the rig's np.std (ddof 0) is a
            # little smaller, so it passes still windows slightly more often than 95 %
            assert np.mean(draws.std(axis=1, ddof=1) < spread) == pytest.approx(0.95, abs=0.01)
            assert np.mean(draws.std(axis=1) < spread) > 0.95
        with pytest.raises(ValueError, match="seconds"):
            rig.ft.still_force_spread(0.0)


def _loc_objects():
    return load_loc_catalogue()


def test_the_stored_trials_are_the_chapter_sweeps_trials():
    trials = chapter_trials(_loc_objects())
    assert tuple(trials) == SWEEPS and {s: len(t) for s, t in trials.items()} == {
        "repeat": 18,
        "nine": 18,
        "by_mass": 7,
        "true_pose": 9,
        "motion": 9,
    }
    stored = load_results(WEIGHT_TRIALS_RESULTS)
    assert list(stored.columns[:2]) == ["sweep", "trial"] and len(stored) == 61
    for sweep, ts in trials.items():
        rows = stored_sweep(sweep)
        assert "sweep" not in rows.columns and len(rows) == len(ts)
        # each stored row was made from its trial (a changed sweep makes the table stale)
        assert list(rows["seed"]) == [t.seed for t in ts]
        assert list(rows["yaw_deg"]) == [t.yaw_deg for t in ts]
        assert list(rows["planner"]) == [t.planner for t in ts]
        assert list(rows["noise"]) == [t.noise.name for t in ts]
        assert list(rows["true_mass"]) == [float(t.spec.true_mass) for t in ts]
        assert list(rows["lift"]) == [t.lift for t in ts] and list(rows["settle"]) == [t.settle for t in ts]


def test_stored_trials_refuse_unknown_sweeps_and_trials():
    with pytest.raises(ValueError, match="sweep must be one of"):
        stored_sweep("nines")
    with pytest.raises(ValueError, match="unknown sweeps"):
        sweep_table({"nines": []})
    with pytest.raises(ValueError, match="no trial 18 in sweep 'nine'"):
        check_live_subset(_loc_objects(), subset=[("nine", 18)])
    with pytest.raises(ValueError, match="object number 1"):
        chapter_trials([o for o in _loc_objects() if o.number != 1])
    with pytest.raises(ValueError, match="non-empty list of catalogue objects"):
        chapter_trials([])
