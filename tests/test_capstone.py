"""The capstone's scenes, training split, grasp models, request rules and summary (recoglib.capstone)."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from recoglib.capstone import (
    CAPSTONE_FAILURES,
    REPEAT_MISSES,
    TARGETS,
    CapstoneLook,
    CapstoneSceneParams,
    PipelineParams,
    RejectRule,
    bootstrap_rates,
    episode_summary,
    grasp_model_of,
    make_scene,
    operating_point,
    reject_curve,
    repeat_misses,
    request_losses,
    second_task,
    serve_request,
    table_moves,
    target_counts,
    training_objects,
    v4_outcomes,
    validation_scenes,
)
from recoglib.cues import SENSED_VIEWS, SENSED_WORLD, STEREO_HEAD, cue_objects, table2_setup
from recoglib.results import load_results, write_results
from recoglib.tasknet import TASKS, grasp_model


def _world_objects() -> list:
    """The objects of the capstone's world, chapter 8's sensed world (the v2 cue database)."""
    return cue_objects(table2_setup(SENSED_WORLD)[0])


@pytest.fixture(scope="module")
def stored_knowledge():
    """The robot's knowledge built from the stored tables, once for this module's tests, which
    only read it (robot_knowledge takes some 5-10 s each time)."""
    from recoglib.capstone import robot_knowledge

    return robot_knowledge()


def test_the_capstone_runs_in_chapter_8s_sensed_world():
    """Objects, training views and scene looks are chapter 8's sensed world's: the v2 objects, the
    stereo head's depth, the wood table; only the scene looks' sensor can be swapped (ablations)."""

    from recoglib.capstone import capstone_views, categoriser_params, scene_camera
    from recoglib.sim.scene import WOOD_TABLE
    from recoglib.sim.sensors import IdealDepth

    p = CapstoneSceneParams()
    assert p.world == SENSED_WORLD and p.views == SENSED_VIEWS
    assert p.sensor is STEREO_HEAD and p.table is WOOD_TABLE
    by = {o.name: o for o in _world_objects()}
    roles = training_objects(p)
    assert all(by[o.name] == o for objs in roles.values() for o in objs)
    assert all(by[o.name] == o for o in make_scene(0, p).objects)
    assert capstone_views(p) == replace(SENSED_VIEWS, n_views=8)
    assert categoriser_params(p).views == capstone_views(p)
    cam = scene_camera(p, 0).stereo
    assert cam.depth_sensor is STEREO_HEAD and cam.noise.depth_std_m == 0.0 and cam.noise.pixel_std == 2.0
    ideal = replace(p, depth_sensor=IdealDepth())
    assert scene_camera(ideal, 1).stereo.depth_sensor == IdealDepth() and capstone_views(ideal) == capstone_views(p)
    v1 = CapstoneSceneParams(world="v1")
    assert scene_camera(v1, 0).stereo.depth_sensor is None and scene_camera(v1, 0).stereo.noise.depth_std_m > 0
    with pytest.raises(ValueError, match="world must be one of"):
        CapstoneSceneParams(world="v3")
    with pytest.raises(ValueError, match="depth_sensor"):
        CapstoneSceneParams(depth_sensor="stereo")


def test_scenes_are_seeded_and_hold_what_the_chapter_says():
    p = CapstoneSceneParams()
    for seed in range(12):
        s = make_scene(seed, p)
        assert s == make_scene(seed, p)
        cats = s.categories
        taught = [c for c in cats if c in p.taught]
        untaught = [c for c in cats if c in p.untaught]
        assert len(taught) == p.n_taught == len(set(taught)) and p.n_untaught[0] <= len(untaught) <= p.n_untaught[1]
        assert any(c in p.containers for c in cats)
        assert all(o.instance in p.scene_instances for o in s.objects)
        assert s.scene.objects == tuple(o.spec for o in s.objects) and s.scene.seed == seed
        assert all(p.region.x[0] < x < p.region.x[1] and p.region.y[0] < y < p.region.y[1] for x, y in s.xy)
    assert make_scene(0, p) != make_scene(1, p)


def test_a_capstone_table_is_a_recoglib_scenes_table():
    from recoglib.capstone import CapstoneTable
    from recoglib.scenes import Placement, TableScene

    s = make_scene(0)
    assert isinstance(s.scene, TableScene)
    with pytest.raises(ValueError, match="must be its scene's objects"):
        CapstoneTable(s.objects[:1], TableScene(s.scene.objects[1:2], (Placement((0.5, 0.0)),), 0))


def test_view_margin_measures_how_far_the_border_cuts_the_region():
    """The look poses leave the region's sides out of the image (negative margin); the farther
    poses that were tried hold it all and the arm reaches them."""

    from recoglib.capstone import view_margin
    from recoglib.sim import Rig
    from recoglib.sim.rig import T_FLANGE_CAM, viewpoint_pose

    p = CapstoneSceneParams()
    assert all(view_margin(p, i) < -100 for i in range(2))
    # the farther poses were tried in chapter 8's v1 world, whose objects they hold; the sensed
    # world's tallest object (31 cm against 30 cm) reaches a few pixels beyond the border
    far = replace(p, world="v1", look_poses=((0.0, 50.0, 1.1), (-25.0, 40.0, 1.2)))
    assert all(view_margin(far, i) >= 0 for i in range(2))
    assert all(-5 < view_margin(replace(far, world=p.world), i) < 0 for i in range(2))
    assert view_margin(far, 0, height=0.0) > view_margin(far, 0)  # a taller box reaches nearer the border
    with pytest.raises(ValueError, match="pose must index"):
        view_margin(p, 2)
    with Rig(seed=0) as rig:  # the arm reaches both (solve_ik raises ReachError otherwise)
        for az, el, d in far.look_poses:
            rig.solve_ik(viewpoint_pose((*p.look_target, rig.table_top_z), az, el, d), tool=T_FLANGE_CAM, seed=0)


def test_no_scene_object_was_seen_in_training_or_validation():
    p = CapstoneSceneParams()
    roles = training_objects(p)
    seen = {o.name for objs in roles.values() for o in objs}
    seen |= {o.name for s in validation_scenes(p) for o in s.objects}
    on_tables = {o.name for seed in range(10) for o in make_scene(seed, p).objects}
    assert not seen & on_tables
    assert {o.category for o in roles["train"]} == set(p.taught) and len(roles["train"]) == 4 * len(p.taught)
    assert not {o.category for o in roles["unknown"]} & (set(p.taught) | set(p.untaught))
    val = [o for s in validation_scenes(p) for o in s.objects]
    n_val = 2 * len(p.taught) + len(p.reject_validation_instances) * len(p.reject_validation)
    # an object left out for want of room is left out: a few at most
    assert len(val) == len({o.name for o in val}) and n_val - 3 <= len(val) <= n_val
    assert {o.name for o in val} <= {
        o.name for o in training_objects(p)["val_single"] + training_objects(p)["val_integration"]
    } | {f"{c}_{i:02d}" for c in p.reject_validation for i in p.reject_validation_instances}


def test_validation_tables_hold_the_reject_validation_instances_named():
    p = CapstoneSceneParams(reject_validation_instances=(0, 1))
    val = [o for s in validation_scenes(p) for o in s.objects]
    assert {o.name for o in val if o.category in p.reject_validation} <= {
        f"{c}_{i:02d}" for c in p.reject_validation for i in (0, 1)
    }
    for bad in ((), (0, 0), (-1,), (1.0,), (True,)):
        with pytest.raises(ValueError, match="reject_validation_instances must be distinct"):
            CapstoneSceneParams(reject_validation_instances=bad)
    with pytest.raises(ValueError, match=r"reject_validation_instances \[10\] are not instances"):
        validation_scenes(CapstoneSceneParams(reject_validation_instances=(0, 10)))


def test_scene_params_refuse_impossible_scenes():
    with pytest.raises(ValueError, match="n_taught >= 1"):
        CapstoneSceneParams(n_untaught=(0, 1))
    with pytest.raises(ValueError, match="clutter must lie"):
        CapstoneSceneParams(clutter=1.5)
    with pytest.raises(ValueError, match="TableRegion"):
        CapstoneSceneParams(region=((0.4, 0.7), (-0.3, 0.3)))
    with pytest.raises(ValueError, match="disjoint"):
        CapstoneSceneParams(untaught=("mug",))
    with pytest.raises(ValueError, match="containers must be taught"):
        CapstoneSceneParams(containers=("can",))
    with pytest.raises(ValueError, match="outline must be"):
        CapstoneSceneParams(outline=(6, 4))


def test_grasp_models_of_catalogue_objects():
    by = {o.name: o for o in _world_objects()}
    mug = grasp_model_of(by["mug_06"])
    assert mug.opening is not None and 0.02 < mug.opening < 0.06 and mug.handle is None
    assert np.allclose(mug.extents, np.ptp(np.asarray(by["mug_06"].spec.local_bounds), axis=0))
    screwdriver = grasp_model_of(by["screwdriver_06"])
    assert screwdriver.opening is None and screwdriver.handle is not None
    assert grasp_model_of(by["ball_06"]).opening is None


@pytest.mark.parametrize("category, shape", [("mug", 4), ("bottle", 5), ("screwdriver", 6), ("car", 4)])
def test_grasp_model_of_follows_chapter_9s_rule(category, shape):
    m = grasp_model(category, shape, 1.0)
    ours = grasp_model_of(SimpleNamespace(spec=m.spec, category=category, instance=shape))
    assert ours.opening == m.opening and ours.handle == m.handle and ours.extents == m.extents
    assert ours.boxes == m.boxes


def test_second_task_is_another_task_and_seeded():
    tasks = {second_task(s) for s in range(30)}
    assert "pouring" not in tasks and tasks <= set(TASKS) and len(tasks) > 1
    assert second_task(3) == second_task(3)


def test_a_view_without_candidates_serves_no_request():
    view = CapstoneLook((0.0, 55.0, 0.75), None, None, [], [])
    out = serve_request(None, {}, view, None, "pouring", None, PipelineParams())
    assert out.failure.code == "no_task_object" and not out.lifted and out.weight is None
    assert "no_task_object" in CAPSTONE_FAILURES


def test_summary_counts_each_step(tmp_path, monkeypatch):
    objects = pd.DataFrame(
        {
            "scene": [0] * 4,
            "view": [1, 1, 2, 2],
            "object": ["mug_06", "can_06"] * 2,
            "category": ["mug", "can"] * 2,
            "untaught": [False, True] * 2,
            "iou": [0.9, 0.8, 0.9, 0.4],
            "found": [True, True, True, False],
            "predicted": ["mug", "unclassified", "unclassified", "unclassified"],
            "best": ["mug", "mug", "mug", "ball"],
            "rejected": [False, True, True, True],
            "label": ["mug", "can", "mug", "can"],
            "source": ["categoriser", "teacher", "memory", "memory"],
            "shape_truth": ["", "cylinder"] * 2,
            "shape": ["cylinder", "cylinder", "cylinder", "box"],
        }
    )
    requests = pd.DataFrame(
        {
            "scene": [0, 0, 0],
            "request": [1, 2, 3],
            "affords": [True, False, True],
            "lifted": [True, True, False],
            "task_success": [True, False, False],
            "recalled": [False, False, True],
            "measured_kg": [0.3, np.nan, np.nan],
            "true_kg": [0.302, 0.1, 0.302],
            "teacher_calls": [1, 0, 0],
        }
    )
    s = episode_summary(objects, requests)
    assert s["segmentation recall %"] == 75.0 and s["taught objects categorised right %"] == 50.0
    assert s["taught objects, best category right %"] == 100.0
    assert s["untaught objects detected (first look) %"] == 100.0 and s["untaught objects learnt (first look)"] == 1
    assert s["learnt objects recognised in the next view %"] == 100.0
    # an untaught object the first look did not find is neither detected nor missed
    unfound = objects.assign(found=[True, False, True, False], rejected=[False, False, True, True])
    assert np.isnan(episode_summary(unfound, requests)["untaught objects detected (first look) %"])
    assert s["weight mean abs error g"] == pytest.approx(2.0) and s["repeat request recalled %"] == 100.0
    assert s["task successful %"] == pytest.approx(100 / 3) and s["teacher calls in the next view"] == 0
    # V4 is scored on the primitive-shaped objects only (the can, found in view 1): one right of one.
    assert s["V4 shape right %"] == 100.0
    # The same tables written as stored results and read back (an empty text cell as "", not NaN).
    monkeypatch.setenv("RECOGLIB_RESULTS", str(tmp_path))
    write_results("capstone_objects", objects, {}, seeds=None, elapsed=0.0)
    write_results("capstone_requests", requests, {}, seeds=None, elapsed=0.0)
    back = episode_summary(load_results("capstone_objects"), load_results("capstone_requests"))
    assert back["V4 shape right %"] == 100.0
    pd.testing.assert_series_equal(back, s)


def test_look_and_resolve_unknowns_on_a_small_table():
    """Step 1 and step 2 on a real three-object table, with a small categoriser that rejects
    everything: the teacher names each candidate on the first look, the memory on the next."""

    from recoglib.capstone import (
        CapstoneTable,
        RobotKnowledge,
        ServedObject,
        capstone_scene_rig,
        capstone_views,
        look_and_recognise,
        resolve_unknowns,
        scene_camera,
        served_candidate,
    )
    from recoglib.cues import CategoriserParams, fit_categoriser
    from recoglib.openended import OpenEndedRecogniser
    from recoglib.scenes import Placement, TableScene
    from recoglib.v4 import CurvednessClassifier

    by = {o.name: o for o in _world_objects()}
    p = CapstoneSceneParams()
    small = CategoriserParams(
        cues=("HoG", "FPFH"),
        words=(("HoG", 20), ("FPFH", 20)),
        pyramid_levels=1,
        C_grid=(10.0,),
        threshold=1e6,
        views=replace(capstone_views(p), n_views=4),
    )
    pick = lambda *names: [by[n] for n in names]  # noqa: E731
    cat = fit_categoriser(
        pick("ball_00", "bottle_00"), pick("ball_01", "bottle_01"), pick("ball_02", "bottle_02"), params=small
    )
    v4 = CurvednessClassifier().fit(
        [0.05, 0.1, 0.7, 0.75, 0.95, 1.0], ["box", "box", "cylinder", "cylinder", "sphere", "sphere"]
    )
    knowledge = RobotKnowledge(cat, v4, None, None, None)
    objs = tuple(pick("ball_06", "bottle_06", "can_06"))
    places = tuple(Placement(xy, yaw) for xy, yaw in zip(((0.45, -0.2), (0.7, 0.0), (0.45, 0.2)), (0.0, 30.0, 60.0)))
    scene = CapstoneTable(objs, TableScene(tuple(o.spec for o in objs), places, 0))
    memory = OpenEndedRecogniser()
    with capstone_scene_rig(scene, p) as (rig, bodies):
        v1 = look_and_recognise(rig, bodies, scene_camera(p, 0), knowledge, seed=0)
        assert sorted(c.name for c in v1.candidates) == ["ball_06", "bottle_06", "can_06"]
        # the stereo head's depth fattens and frays the outlines: IoU 0.78-0.92 (0.95-0.99 on exact depth)
        assert all(c.iou > 0.75 and c.answer.rejected and len(c.dims) == 3 for c in v1.candidates)
        v1, asked1 = resolve_unknowns(v1, memory, first=True)
        assert asked1 == 3 and all(c.label == c.truth and c.source == "teacher" for c in v1.candidates)
        assert sorted(memory.categories) == ["ball", "bottle", "can"]
        v2 = look_and_recognise(rig, bodies, scene_camera(p, 1), knowledge, seed=1)
        v2, asked2 = resolve_unknowns(v2, memory, first=False)
        matched = [c for c in v2.candidates if c.name is not None]
        assert sorted(c.name for c in matched) == ["ball_06", "bottle_06", "can_06"]
        assert all(c.source == "memory" for c in matched) and sum(c.label == c.truth for c in matched) >= 2
        # the teacher is asked only about what the memory does not know: here spurious clusters
        asked = [c for c in v2.candidates if c.source == "teacher"]
        assert asked2 == len(asked) and all(c.name is None and c.label == "unclassified" for c in asked)
        assert [r["object"] for r in v2.scores] == [0, 1, 2] and v2.failure is None
        # a repeated request finds the object that served it by its place and dimensions
        b1 = next(c for c in v1.candidates if c.name == "bottle_06")
        served = ServedObject("pouring", "bottle", b1.where, b1.dims)
        k, label = served_candidate(v2, served, PipelineParams())
        assert v2.candidates[k].name == "bottle_06" and label == "bottle"
        assert served_candidate(v2, replace(served, where=(0.2, 0.0)), PipelineParams()) is None
        assert served_candidate(v2, replace(served, dims=(0.5, 0.5, 0.5)), PipelineParams()) is None
        assert served_candidate(v2, None, PipelineParams()) is None
        with pytest.raises(ValueError, match="ServedObject"):
            served_candidate(v2, ("pouring", "bottle"), PipelineParams())
        with pytest.raises(ValueError, match="served must be a dict"):
            serve_request(rig, bodies, v2, knowledge, "pouring", None, PipelineParams(), served=[served])
    memory.close()
    with pytest.raises(ValueError, match="SceneCamera"):
        look_and_recognise(None, {}, p.look_poses[0], knowledge)


class _Categoriser:
    """A stand-in with the two methods reject_curve reads: confidences and supports fixed per row."""

    classes_ = np.array(["ball", "mug"], dtype=object)

    def __init__(self, conf, best):
        self.conf, self.best = np.asarray(conf, float), best

    def confidence(self, X):
        return self.conf

    def predict_proba(self, X):
        return np.array([[0.9, 0.1] if b == "ball" else [0.1, 0.9] for b in self.best])


def test_reject_curve_and_operating_point():
    conf = [1.0, 2.0, 3.0, 4.0, 0.5, 2.5]
    best = ["ball", "mug", "ball", "ball", "mug", "ball"]
    y = ["ball", "ball", "ball", "mug", "unclassified", "unclassified"]
    curve = reject_curve(_Categoriser(conf, best), np.zeros((6, 1)), y)
    at0 = curve.iloc[0]
    assert at0["threshold (nats)"] == 0 and at0["taught accepted %"] == 100 and at0["untaught accepted %"] == 100
    assert at0["taught named right %"] == 50  # rows 0 and 2 of the four taught rows
    point = operating_point(curve, 5.0)  # just above the highest untaught confidence, 2.5
    assert point["threshold (nats)"] == pytest.approx(2.5, abs=1e-6) and point["untaught accepted %"] == 0
    assert point["taught accepted %"] == 50 and point["taught named right %"] == 25
    assert operating_point(curve, 50.0)["threshold (nats)"] == pytest.approx(0.5, abs=1e-6)
    with pytest.raises(ValueError, match="taught and untaught"):
        reject_curve(_Categoriser(conf[:4], best[:4]), np.zeros((4, 1)), y[:4])
    with pytest.raises(ValueError, match="max_untaught_accepted"):
        RejectRule(max_untaught_accepted=120.0)


def test_pipeline_params_refuse_unknown_forms():
    with pytest.raises(ValueError, match="confidence"):
        PipelineParams(confidence="matrix")
    with pytest.raises(ValueError, match="min_affordance"):
        PipelineParams(min_affordance=1.5)
    with pytest.raises(ValueError, match="opening must be an OpeningRule"):
        PipelineParams(opening=True)
    assert PipelineParams(opening=None).opening is None  # the network's answer alone
    with pytest.raises(ValueError, match="weighing_approach"):
        PipelineParams(weighing_approach="side")
    assert PipelineParams().weighing_approach == "any" and PipelineParams(weighing_approach=None)
    for name, bad in (
        ("grasp_attempts", 0),
        ("grasp_attempts", 1.5),
        ("weighing_attempts", 0),
        ("weighing_attempts", True),
    ):
        with pytest.raises(ValueError, match=name):
            PipelineParams(**{name: bad})
    assert (PipelineParams().grasp_attempts, PipelineParams().weighing_attempts) == (3, 3)


def _scripted_grasps(monkeypatch, codes):
    """pipeline's grasp order and executor replaced: the order is 0, 1, 2, ..., and grasp i ends
    with ``codes[i]`` ("" held)."""
    import recoglib.capstone.pipeline as pl

    tried = []
    monkeypatch.setattr(pl, "ranked_grasps", lambda *a, **k: iter(range(len(codes))))

    def execute(model, row, diameter, code=False):
        tried.append(int(row["i"]))
        c = codes[int(row["i"])]
        return {"lifted": c == "", "code": c, "reason": c}

    monkeypatch.setattr(pl, "execute_choice", execute)
    cands = pd.DataFrame({"i": range(len(codes))})
    knowledge = SimpleNamespace(net=None, disc=None)
    return tried, (lambda params: pl._task_grasp(knowledge, cands, None, "mug", "pouring", 0.1, params))


def test_the_task_grasp_after_one_that_did_not_hold_is_the_next_of_the_order_up_to_grasp_attempts(monkeypatch):
    """A grasp out of reach is skipped and not counted; one that did not hold gives way to the next
    until ``grasp_attempts`` grasps were made; the first that holds ends it."""
    tried, run = _scripted_grasps(monkeypatch, ["out_of_reach", "not_lifted", "empty_grasp", "", "not_lifted"])
    row, outcome, made = run(PipelineParams())
    assert tried == [0, 1, 2, 3] and made == 3 and outcome["lifted"] and int(row["i"]) == 3
    tried.clear()
    row, outcome, made = run(PipelineParams(grasp_attempts=2))
    assert tried == [0, 1, 2] and made == 2 and not outcome["lifted"] and int(row["i"]) == 2
    tried.clear()
    row, outcome, made = run(PipelineParams(grasp_attempts=1))  # the robot that stops at its first grasp
    assert tried == [0, 1] and made == 1 and outcome["code"] == "not_lifted"
    tried.clear()
    row, outcome, made = run(PipelineParams(next_reachable=False))
    assert tried == [0] and made == 0 and outcome["code"] == "out_of_reach"


class _WeighRig:
    """A rig whose weighing grasps end as scripted: ``(lifted, plan kind or None, code)`` each."""

    def __init__(self, script):
        self.script, self.approaches = list(script), []

    def grasp_lift_weigh(self, obj, approach=None, seed=0):
        from recoglib.failures import Failure

        lifted, kind, code = self.script[len(self.approaches)]
        self.approaches.append(approach)
        plan = None if kind is None else SimpleNamespace(kind=kind)
        return SimpleNamespace(lifted=lifted, plan=plan, failure=None if lifted else Failure(code, code))


def test_a_weighing_grasp_that_lifted_nothing_is_made_again_from_the_other_kind_or_the_same(monkeypatch):
    """``weighing_attempts`` (3): after a grasp the arm made that lifted nothing, the next comes
    from the other kind (chapter 4's other_approach_kind), or the same kind again when the planner
    finds the other out of reach; a plan out of reach is not a grasp made, a refusal before the
    arm moved or a lift ends it, and the result is the last grasp made; 1 weighs once."""
    import contextlib

    import recoglib.capstone.pipeline as pl
    from recoglib.weight import other_approach_kind

    monkeypatch.setattr(pl, "sensor_noise", lambda *a, **k: contextlib.nullcontext())
    top_fails = (False, "top", "not_lifted")
    for script, params, approaches, made, code in (
        ([top_fails, (True, "side", "")], PipelineParams(), ["any", "side"], 2, None),
        (
            [(False, "side", "slipping"), top_fails, (False, "side", "not_lifted")],
            PipelineParams(),
            ["any", "top", "side"],
            3,
            "not_lifted",
        ),
        (
            [top_fails, (False, "side", "out_of_reach"), (True, "top", "")],
            PipelineParams(),
            ["any", "side", "top"],
            2,
            None,
        ),
        (
            [top_fails, (False, "side", "out_of_reach"), (False, "top", "out_of_reach")],
            PipelineParams(),
            ["any", "side", "top"],
            1,
            "not_lifted",
        ),
        ([top_fails], PipelineParams(weighing_attempts=1), ["any"], 1, "not_lifted"),  # weighs once
        ([(False, None, "too_wide")], PipelineParams(), ["any"], 0, "too_wide"),
        ([(False, "top", "out_of_reach")], PipelineParams(), ["any"], 0, "out_of_reach"),
        ([(True, "top", "")], PipelineParams(), ["any"], 1, None),
    ):
        rig = _WeighRig(script)
        result, n = pl._weigh_in_scene(rig, object(), params, seed=4)
        assert (rig.approaches, n) == (approaches, made)
        assert (None if result.failure is None else result.failure.code) == code
    assert other_approach_kind("top") == "side" and other_approach_kind("side") == "top"
    with pytest.raises(ValueError, match="kind"):
        other_approach_kind("vector")


def _tables():
    objects = pd.DataFrame(
        {
            "scene": [0, 0, 0, 0, 1, 1],
            "view": [1, 1, 2, 2, 1, 1],
            "category": ["mug", "can", "mug", "can", "ball", "citrus"],
            "untaught": [False, True, False, True, False, True],
            "found": [True, True, True, True, True, True],
            "predicted": ["mug", "unclassified", "unclassified", "unclassified", "ball", "ball"],
            "rejected": [False, True, True, True, False, False],
            "shape_truth": ["", "cylinder", "", "cylinder", "sphere", "sphere"],
            "shape": ["unclassified", "cylinder", "box", "unclassified", "sphere", "sphere"],
        }
    )
    requests = pd.DataFrame(
        {
            "scene": [0, 0, 0, 1, 1, 1],
            "request": [1, 2, 3, 1, 2, 3],
            "task": ["pouring", "playing", "pouring", "playing", "pouring", "playing"],
            "chosen": ["mug_06", np.nan, "mug_06", "citrus_06", np.nan, np.nan],
            "believed": ["mug", np.nan, "mug", "ball", np.nan, np.nan],
            "truth": ["mug", np.nan, "mug", "citrus", np.nan, np.nan],
            "affords": [True, False, True, False, False, False],
            "task_success": [True, False, False, False, False, False],
            "recalled": [False, False, True, False, False, False],
            "teacher_calls": [1, 2, 2, 0, 0, 0],
            "failure": [
                np.nan,
                "no_task_object",
                "task_grasp_failed",
                "task_failed",
                "no_task_object",
                "no_task_object",
            ],
        }
    )
    return objects, requests


def test_categorisation_at_threshold_is_the_robots_count_at_its_threshold_and_judges_only_the_categoriser(
    stored_knowledge,
):
    """categorisation_at_threshold on the stored episodes: at the robot's threshold it gives
    target_counts' named-right and untaught-rejected rates; a higher threshold rejects more of
    both; a threshold of 0 accepts every object; bad thresholds and tables are refused."""
    from recoglib.capstone import categorisation_at_threshold, target_counts

    objects = load_results("capstone_objects")
    objects = objects[objects["teacher"].astype(bool)]
    requests = load_results("capstone_requests")
    counts = target_counts(objects, requests[requests["teacher"].astype(bool)]).sum()
    robot = categorisation_at_threshold(objects, stored_knowledge.categoriser.threshold_)
    assert robot["taught"] == counts["taught"] and robot["untaught"] == counts["untaught"]
    assert robot["taught objects named right %"] == pytest.approx(100 * counts["taught_right"] / counts["taught"])
    assert robot["untaught objects rejected (first look) %"] == pytest.approx(
        100 * counts["untaught_rejected"] / counts["untaught"]
    )
    higher = categorisation_at_threshold(objects, stored_knowledge.categoriser.threshold_ + 0.5)
    assert higher["taught objects named right %"] <= robot["taught objects named right %"]
    assert higher["untaught objects rejected (first look) %"] >= robot["untaught objects rejected (first look) %"]
    assert categorisation_at_threshold(objects, 0.0)["untaught objects rejected (first look) %"] == 0
    for bad in (-0.1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="threshold must be a finite margin"):
            categorisation_at_threshold(objects, bad)
    with pytest.raises(ValueError, match="objects must be the episodes' objects table"):
        categorisation_at_threshold(objects.drop(columns="confidence"), 1.0)


def test_target_counts_bootstrap_and_losses():
    objects, requests = _tables()
    counts = target_counts(objects, requests)
    assert counts.loc[0, "taught"] == 2 and counts.loc[0, "taught_right"] == 1 and counts.loc[1, "taught"] == 1
    assert counts.loc[0, "teacher_calls"] == 3 and counts.loc[0, "untaught_on_table"] == 1
    assert counts["shaped"].tolist() == [2, 2] and counts["shape_right"].tolist() == [1, 2]
    assert counts["untaught_rejected"].tolist() == [1, 0] and counts["recalled"].tolist() == [1, 0]
    # an untaught object the segmentation did not find is counted neither rejected nor accepted,
    # but it is still on the table for the teacher's cost
    unfound = target_counts(objects.assign(found=[True] * 5 + [False]), requests)
    assert unfound["untaught"].tolist() == [1, 0] and unfound["untaught_on_table"].tolist() == [1, 1]
    rates = bootstrap_rates(counts, n_boot=200, seed=1)
    assert list(rates.index) == list(TARGETS)
    assert rates.loc["taught objects named right %", "rate %"] == pytest.approx(200 / 3)
    assert rates.loc["teacher calls per untaught object %", "rate %"] == 150.0
    assert rates.loc["V4 shape right, primitive-shaped objects %", "rate %"] == 75.0
    assert (rates["low %"] <= rates["rate %"] + 1e-9).all() and (rates["rate %"] <= rates["high %"] + 1e-9).all()
    pd.testing.assert_frame_equal(rates, bootstrap_rates(counts, n_boot=200, seed=1))
    losses = request_losses(objects, requests).set_index(["scene", "request"])["stage"]
    assert losses[(0, 1)] == "served" and losses[(0, 3)] == "grasp"
    assert losses[(0, 2)] == "none on the table"  # no toy on table 0
    assert losses[(1, 1)] == "categorisation"  # the ball was found, but a citrus fruit taken for a ball chosen
    assert losses[(1, 2)] == "none on the table"  # no container on table 1
    assert losses[(1, 3)] == "segmentation"  # a ball stands on table 1, but its second look found nothing
    with pytest.raises(ValueError, match="no episode"):
        bootstrap_rates(counts.iloc[:0])
    # a request lost at the lift carries the failed weighing grasp's own code as its detail
    lifted = requests.assign(
        failure=["weighing_failed", *requests["failure"][1:]],
        task_success=[False, *requests["task_success"][1:]],
        weighing_code=["out_of_reach", "", "", "", "", ""],
    )
    out = request_losses(objects, lifted).set_index(["scene", "request"])
    assert out.loc[(0, 1), "stage"] == "lift" and out.loc[(0, 1), "detail"] == "out_of_reach"
    assert (out["detail"].drop((0, 1)) == "").all()
    assert (request_losses(objects, requests)["detail"] == "").all()  # tables stored before the column


def test_v4_is_scored_alike_on_the_stored_table_read_by_pandas_or_by_load_results():
    """Read with pandas' own reader, the stored objects' empty shape_truth cells are NaN: the
    objects without a primitive shape must still not be scored."""
    from recoglib.results import result_paths

    by_load = target_counts(load_results("capstone_objects"), load_results("capstone_requests"))
    raw = [pd.read_csv(result_paths(n)[0]) for n in ("capstone_objects", "capstone_requests")]
    assert raw[0]["shape_truth"].isna().any()
    pd.testing.assert_frame_equal(target_counts(*raw), by_load)
    assert (
        episode_summary(*raw)["V4 shape right %"]
        == episode_summary(load_results("capstone_objects"), load_results("capstone_requests"))["V4 shape right %"]
    )


def test_v4_outcomes_count_each_look_alone_and_with_exploration():
    """V4's answers from the look alone and after exploring, on the primitive-shaped objects found
    only; read back from CSV (empty shape cells NaN) the counts are the same."""
    objects = pd.DataFrame(
        {
            "shape_truth": ["box", "box", "sphere", "", "cylinder", "sphere"],
            "found": [True, True, True, True, True, False],
            "look_shape": ["unclassified", "cylinder", "unclassified", "unclassified", "cylinder", "unclassified"],
            "shape": ["box", "cylinder", "unclassified", "cylinder", "cylinder", "sphere"],
            "shape_moves": [1, 0, 3, 2, 0, 1],
        }
    )
    out = v4_outcomes(objects).set_index(["answer", "shape"])
    alone, explored = out.loc[("look alone", "all")], out.loc[("with exploration", "all")]
    assert (alone["object-looks"], alone["right"], alone["refused"], alone["wrong"]) == (4, 1, 2, 1)
    assert (explored["right"], explored["refused"], explored["wrong"], explored["exploratory looks"]) == (2, 1, 1, 4)
    assert out.loc[("with exploration", "box"), "right %"] == 50.0
    assert list(out.loc["look alone"].index) == ["box", "cylinder", "sphere", "all"]
    csv = objects.assign(shape_truth=objects["shape_truth"].replace("", np.nan))
    pd.testing.assert_frame_equal(v4_outcomes(csv), v4_outcomes(objects))
    with pytest.raises(ValueError, match="look_shape"):
        v4_outcomes(objects.drop(columns="look_shape"))


def test_the_validation_cache_key_follows_the_vocabularies():
    """The validation histograms' cache key is the categoriser's cues, descriptors and the bytes
    of its vocabularies: another vocabulary, another key; the same content, the same key."""
    from recoglib.capstone.robot import _histogram_digest
    from recoglib.cues import Vocabulary

    def stand_in(centres):
        return SimpleNamespace(cues=("HoG",), descriptors=None, vocabularies=[Vocabulary(np.asarray(centres), 1)])

    a = _histogram_digest(stand_in([[0.0, 1.0], [1.0, 0.0]]))
    assert a == _histogram_digest(stand_in([[0.0, 1.0], [1.0, 0.0]]))
    assert a != _histogram_digest(stand_in([[0.0, 1.0], [1.0, 1e-9]]))


def test_a_request_is_served_only_if_the_object_came_off_the_table():
    """On the stored episodes: a request whose weighing grasp failed in the clutter is not served
    (the loss figure's stage 'lift'), so the target's task rate and the figure's 'served' count
    agree; and a repeat goes to a remembered object only after its first request was served."""
    objects, requests = load_results("capstone_objects"), load_results("capstone_requests")
    lost = requests["failure"] == "weighing_failed"
    assert lost.any() and not requests.loc[lost, "task_success"].astype(bool).any()
    stages = request_losses(objects, requests)["stage"]
    assert int((stages == "served").sum()) == int(target_counts(objects, requests)["task_success"].sum())
    for (scene, teacher), g in requests.groupby(["scene", "teacher"]):
        by = g.set_index("request")
        if bool(by.loc[3, "remembered"]):
            assert bool(by.loc[1, "task_success"]), (scene, teacher)


def test_best_category_by_object_counts_found_taught_looks_only():
    from recoglib.capstone import best_category_by_object

    rows = pd.DataFrame(
        {
            "object": ["mug_06", "mug_06", "mug_06", "mug_06", "can_06", "ball_07"],
            "category": ["mug", "mug", "mug", "mug", "can", "ball"],
            "found": [True, True, True, False, True, True],
            "untaught": [False, False, False, False, True, False],
            "best": ["mug", "ball", "ball", "", "mug", "ball"],
        }
    )
    t = best_category_by_object(rows).set_index("object")
    assert list(t.index) == ["ball_07", "mug_06"]  # the can is untaught, the unfound look dropped
    assert t.loc["mug_06", ["looks", "best right"]].tolist() == [3, 1]
    assert t.loc["mug_06", "most often taken for"] == "ball" and t.loc["ball_07", "most often taken for"] == "none"
    # validation scores: the untaught candidates carry the category UNKNOWN
    from recoglib.evaluation import UNKNOWN

    val = pd.DataFrame(
        {"object": ["tube_00", "box_04"], "category": [UNKNOWN, "box"], "eq. 1 margin: best": ["box", "box"]}
    )
    v = best_category_by_object(val, best="eq. 1 margin: best")
    assert v["object"].tolist() == ["box_04"] and v["best right %"].tolist() == [100.0]
    with pytest.raises(ValueError, match="'best'"):
        best_category_by_object(val)
    with pytest.raises(ValueError, match="no found candidate"):
        best_category_by_object(rows[rows["untaught"]])


def test_the_dimension_tolerance_is_the_rule_on_the_stored_look_pose_changes():
    """PipelineParams' dimension tolerance is what the rule makes of the validation tables' stored
    look-pose changes (python -m recoglib.capstone.reproduce --stage recall); the rule refuses bad input."""
    from recoglib.capstone import LOOK_CHANGES_NAME, PipelineParams, dimension_tolerance_rule
    from recoglib.results import load_results

    changes = load_results(LOOK_CHANGES_NAME)
    assert dimension_tolerance_rule(changes) == PipelineParams().dimension_tolerance == 0.09
    # the place alone tells every validation object from its neighbours; a few long ones move
    # beyond the recall radius between the poses
    assert (changes["offset (m)"] < changes["nearest other (m)"]).all()
    assert (changes["offset (m)"] > PipelineParams().recall_radius).sum() <= 3
    with pytest.raises(ValueError, match="quantile"):
        dimension_tolerance_rule(changes, quantile=0)
    with pytest.raises(ValueError, match="look_pose_changes rows"):
        dimension_tolerance_rule(changes.drop(columns="dD2 (m)"))


def test_the_stored_tied_grasps_are_the_networks_ties_and_the_live_subset_a_seeded_draw(stored_knowledge):
    from recoglib import rng
    from recoglib.capstone import LIVE_TIES, TIES_NAME, live_ties, tied_grasp_trials
    from recoglib.results import load_results
    from recoglib.tasknet import tied_best, transfer_candidates

    knowledge = stored_knowledge
    ties = tied_best(knowledge.net, knowledge.disc, transfer_candidates(knowledge.grasps, "mug"), "mug", "pouring")
    stored = load_results(TIES_NAME)
    assert stored["candidate"].tolist() == [int(i) for i in ties]
    live = live_ties(ties)
    assert len(live) == LIVE_TIES and set(live) == set(rng(0).choice([int(i) for i in ties], LIVE_TIES, replace=False))
    with pytest.raises(ValueError, match="only must name tied candidates"):
        tied_grasp_trials(knowledge, only=[-1])
    with pytest.raises(ValueError, match="at least"):
        live_ties(ties[:2])


def _candidate(index, where, dims, label, rejected, source="", name=None, truth=None):
    """A hand-made CapstoneCandidate: a box cloud of extents ``dims`` at ``where`` on the table."""
    from recoglib.capstone import CapstoneCandidate
    from recoglib.cues import CandidateCategory
    from recoglib.evaluation import UNKNOWN

    g = np.random.default_rng(index)
    pts = g.uniform(-0.5, 0.5, size=(400, 3)) * np.asarray(dims) + np.array([*where, 0.2])
    answer = CandidateCategory(label=UNKNOWN if rejected else label, best=label, confidence=0.1, support={})
    source = source or ("" if rejected else "categoriser")
    return CapstoneCandidate(
        index=index,
        mask=np.zeros((2, 2), bool),
        points=pts,
        body=None if name is None else index,
        name=name,
        truth=truth,
        iou=0.9,
        where=tuple(where),
        dims=tuple(sorted(dims, reverse=True)),
        answer=answer,
        shape="",
        curvedness=float("nan"),
        label=answer.label if source != "teacher" else label,
        source=source,
    )


def _plain_look(cands) -> CapstoneLook:
    return CapstoneLook((0.0, 0.0, 0.0), None, None, [], list(cands))


def test_a_later_look_finds_the_earlier_objects_again_and_keeps_what_the_teacher_said():
    """match_looks pairs candidates one to one by place within the recall radius, D1-D3 within the
    tolerance; resolve_unknowns then keeps the teacher's name of an object found again (even over
    this look's accepted answer) and any earlier name of one this look rejects, asking no one."""
    from recoglib.capstone import match_looks, resolve_unknowns
    from recoglib.openended import OpenEndedRecogniser

    p = PipelineParams()
    earlier = _plain_look(
        [
            _candidate(0, (0.50, 0.00), (0.08, 0.08, 0.20), "mug", True, "teacher", "mug_1", "mug"),
            _candidate(1, (0.50, 0.10), (0.06, 0.06, 0.06), "ball", False, "categoriser", "ball_1", "ball"),
            _candidate(2, (0.70, 0.00), (0.10, 0.10, 0.10), "box", False, "categoriser", "box_1", "box"),
        ]
    )
    later = _plain_look(
        [
            _candidate(10, (0.52, 0.09), (0.06, 0.06, 0.07), "citrus", True, name="ball_1", truth="ball"),
            _candidate(11, (0.51, 0.01), (0.08, 0.08, 0.18), "bottle", False, name="mug_1", truth="mug"),
            _candidate(12, (0.70, 0.03), (0.10, 0.10, 0.10), "car", False, name="box_1", truth="box"),
            _candidate(13, (0.30, 0.30), (0.05, 0.05, 0.05), "ball", False),  # nothing was there before
        ]
    )
    assert match_looks(earlier, later, p) == {0: 1, 1: 0, 2: 2}
    # a candidate too far away or too different in size is no earlier object
    assert match_looks(earlier, later, replace(p, recall_radius=0.02)) == {1: 0}
    assert 0 not in match_looks(earlier, later, replace(p, dimension_tolerance=0.005))
    memory = OpenEndedRecogniser()
    try:
        got, asked = resolve_unknowns(later, memory, first=False, params=p, earlier=earlier)
        labels = [(c.label, c.source) for c in got.candidates]
        assert asked == 0 and [c.found_again for c in got.candidates] == [True, True, True, False]
        # rejected now, named by the earlier look; the teacher's name wins over an accepted answer;
        # an accepted answer stands against the earlier categoriser's; the new object keeps its own
        assert labels == [
            ("ball", "earlier look"),
            ("mug", "earlier look"),
            ("car", "categoriser"),
            ("ball", "categoriser"),
        ]
        # without re-identification the rejected one goes to the teacher (the memory knows nothing yet)
        off, asked = resolve_unknowns(later, memory, first=False, params=replace(p, reidentify=False), earlier=earlier)
        assert asked == 1 and [c.source for c in off.candidates] == ["teacher", *["categoriser"] * 3]
        with pytest.raises(ValueError, match="the first look has no earlier look"):
            resolve_unknowns(later, memory, first=True, params=p, earlier=earlier)
    finally:
        memory.close()
    with pytest.raises(ValueError, match="earlier must be a CapstoneLook"):
        match_looks(object(), later, p)


def test_the_stored_relabelling_finds_validation_objects_again_and_names_them_better():
    """The stored validation relabelling (--stage recall): nearly every object found again is the
    same object, every taught one is, and with re-identification more rejected objects are named
    right than by the memory."""
    from recoglib.capstone import RELABELLING_NAME
    from recoglib.results import load_results

    r = load_results(RELABELLING_NAME)
    real = r[r["object"] != ""]
    again = real[real["found again"].astype(bool)]
    assert len(real) > 20 and again["same object"].mean() > 0.9
    taught = again["category"].isin(CapstoneSceneParams().taught)
    assert again.loc[taught, "same object"].all()
    rej = real[real["rejected"].astype(bool)]
    assert (rej["label"] == rej["category"]).sum() > (rej["label without"] == rej["category"]).sum()
    assert set(r["source"]) <= {"categoriser", "memory", "teacher", "earlier look"}


def test_ranked_grasps_orders_every_candidate_from_the_networks_choice_and_the_robot_skips_unreachable_ones(
    stored_knowledge,
):
    """ranked_grasps is a permutation of the candidates that starts with choose_grasp's answer and
    keeps the network's order (opening rule: the covering ones last); the capstone takes the next
    grasp only when the plan finds one out of reach (PipelineParams.next_reachable)."""
    from recoglib.tasknet import OpeningRule, choose_grasp, ranked_grasps, transfer_candidates
    from recoglib.tasknet.taskgrasp import _state_scores

    k = stored_knowledge
    for cat, task in (("mug", "pouring"), ("ball", "playing"), ("screwdriver", "tool-use"), ("bottle", None)):
        cands = transfer_candidates(k.grasps, cat)
        r = list(ranked_grasps(k.net, k.disc, cands, cat, task))
        assert sorted(r) == list(range(len(cands))) and r[0] == choose_grasp(k.net, k.disc, cands, cat, task)
        if task is not None:
            score = _state_scores(k.net, k.disc, cands, cat, task)[r]
            assert (np.diff(score) <= 0).all()
    cands = transfer_candidates(k.grasps, "mug")
    r = list(ranked_grasps(k.net, k.disc, cands, "mug", "pouring", opening=OpeningRule(), diameter=0.12))
    assert sorted(r) == list(range(len(cands)))
    assert r[0] == choose_grasp(k.net, k.disc, cands, "mug", "pouring", opening=OpeningRule(), diameter=0.12)
    with pytest.raises(ValueError, match="diameter"):
        next(ranked_grasps(k.net, k.disc, cands, "mug", "pouring", opening=OpeningRule()))
    assert PipelineParams().next_reachable and not PipelineParams(next_reachable=False).next_reachable


def test_untaught_accepted_counts_each_seeds_untaught_candidates_at_the_robots_threshold(stored_knowledge):
    """untaught_accepted: per validation seed the untaught candidates whose eq. 1 margin reaches
    the threshold chosen on the first seed, pooled over the seeds, with the exact interval; the
    first seed's rate is its operating point's; anything but a knowledge is refused."""
    from dataclasses import replace

    from recoglib.capstone import untaught_accepted
    from recoglib.evaluation import UNKNOWN, rate_interval

    k = stored_knowledge
    table = untaught_accepted(k)
    assert table["validation"].tolist() == [f"seed {s}" for s in sorted(k.validation)] + ["all seeds"]
    for (_, (X, y)), (_, row) in zip(sorted(k.validation.items()), table.iterrows(), strict=False):
        unknown = np.array([str(v) == UNKNOWN for v in y])
        margin = k.categoriser.confidence(X[unknown])
        n, accepted = row["untaught candidates"], row["accepted"]
        assert (n, accepted) == (unknown.sum(), (margin >= k.categoriser.threshold_).sum())
        assert (row["low %"], row["high %"]) == rate_interval(accepted, n)
    pooled = table.iloc[-1]
    assert pooled["untaught candidates"] == table["untaught candidates"].iloc[:-1].sum()
    assert pooled["accepted"] == table["accepted"].iloc[:-1].sum()
    first = k.operating_points.iloc[0]
    assert table["accepted %"].iloc[0] == pytest.approx(first["untaught accepted %"])
    assert not table.isna().any().any()
    with pytest.raises(ValueError, match="knowledge must be a RobotKnowledge"):
        untaught_accepted(replace(k, validation={}))
    with pytest.raises(ValueError, match="knowledge must be a RobotKnowledge"):
        untaught_accepted("knowledge")


def test_threshold_spread_is_each_seeds_operating_point_and_the_robots_threshold_applied(stored_knowledge):
    """threshold_spread on the robot's own seeds: each row is that seed's operating point, and at
    the robot's threshold the first seed's rates are its own point's and the untaught accepted are
    untaught_accepted's; the stored spread (--stage spread) holds SPREAD_SEEDS and its rows of the
    robot's seeds are the live ones; bad seeds and anything but a knowledge are refused."""
    from dataclasses import replace

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from recoglib.capstone import SPREAD_NAME, SPREAD_SEEDS, draw_threshold_spread, threshold_spread, untaught_accepted
    from recoglib.evaluation import UNKNOWN
    from recoglib.results import assert_matches_stored

    k = stored_knowledge
    seeds = sorted(k.validation)
    live = threshold_spread(k, seeds=seeds)
    points = k.operating_points.set_index("validation seed")
    cols = [
        "threshold (nats)",
        "taught accepted %",
        "taught named right %",
        "untaught accepted %",
        "taught",
        "untaught",
    ]
    assert live["validation"].tolist() == [f"seed {s}" for s in seeds] + ["all seeds"]
    by_seed = live.iloc[:-1].set_index(points.index)
    pd.testing.assert_frame_equal(by_seed[cols], points[cols], check_dtype=False, check_names=False)
    # pooled: every candidate of the seeds, at its own operating point
    assert live["untaught"].iloc[-1] == points["untaught"].sum()
    at = "at the robot's threshold: "
    first = live.iloc[0]
    assert first[at + "taught named right %"] == pytest.approx(first["taught named right %"])
    assert first[at + "untaught accepted %"] == pytest.approx(first["untaught accepted %"])
    vouch = untaught_accepted(k).set_index("validation")
    assert live[at + "untaught accepted %"].tolist() == pytest.approx(vouch["accepted %"].tolist())
    assert live[at + "untaught accepted"].tolist() == vouch["accepted"].tolist()
    # counted directly: the untaught candidates whose margin reaches the robot's threshold
    direct = [
        int((k.categoriser.confidence(X[y == UNKNOWN]) >= k.categoriser.threshold_).sum())
        for X, y in (k.validation[s] for s in seeds)
    ]
    assert live[at + "untaught accepted"].tolist()[:-1] == direct and live[at + "untaught accepted"].iloc[-1] == sum(
        direct
    )
    stored = load_results(SPREAD_NAME)
    assert stored["validation"].tolist() == [f"seed {s}" for s in SPREAD_SEEDS] + ["all seeds"]
    assert not stored.isna().any().any()
    assert_matches_stored(live.iloc[:-1], stored, keys=["validation"])
    assert threshold_spread(k, seeds=seeds[:1])["validation"].tolist() == [f"seed {seeds[0]}"]
    axes = draw_threshold_spread(stored, 10.0)
    assert len(axes[0].lines) == 2 and len(axes[1].lines) == 3
    plt.close("all")
    for bad in ((), (0, 0), (-1,)):
        with pytest.raises(ValueError, match="seeds must be distinct"):
            threshold_spread(k, seeds=bad)
    with pytest.raises(ValueError, match="knowledge must be a RobotKnowledge"):
        threshold_spread(replace(k, validation={}))


def test_the_object_rates_are_the_rule_on_the_stored_relabelling_and_weight_a_later_looks_grasp_order(stored_knowledge):
    """PipelineParams.object_rates is what object_rates_rule makes of the stored validation
    relabelling; on a later look a candidate not found again has its P(obcl, task) . C weighted
    down by it, the first look is never weighted, and bad rates are refused."""
    from recoglib.capstone import RELABELLING_NAME, grasp_scores, object_rates_rule
    from recoglib.results import load_results

    stored = load_results(RELABELLING_NAME)
    assert object_rates_rule(stored) == PipelineParams().object_rates == (0.809, 0.115)
    with pytest.raises(ValueError, match="validation_relabelling rows"):
        object_rates_rule(stored.drop(columns="found again"))
    with pytest.raises(ValueError, match="found again and candidates not found again"):
        object_rates_rule(stored[stored["found again"].astype(bool)])
    for bad in ((0.5,), (0.5, 1.5), (True, 0.2), "ab"):
        with pytest.raises(ValueError, match="object_rates"):
            PipelineParams(object_rates=bad)
    k = stored_knowledge
    a = _candidate(0, (0.5, 0.0), (0.2, 0.08, 0.08), "screwdriver", False)
    b = _candidate(1, (0.6, 0.1), (0.2, 0.08, 0.08), "screwdriver", False)
    first = _plain_look([a, b])
    _, plain = grasp_scores(first, k, "tool-use")
    later = _plain_look([replace(a, found_again=False), replace(b, found_again=True)])
    _, weighted = grasp_scores(later, k, "tool-use")
    assert np.allclose(weighted, plain * np.array([0.115, 0.809]))
    order, _ = grasp_scores(later, k, "tool-use")
    assert order[0] == 1
    _, off = grasp_scores(later, k, "tool-use", PipelineParams(object_rates=None))
    assert np.allclose(off, plain)


def test_the_training_tables_hold_the_training_objects_and_their_looks_join_the_categoriser(stored_knowledge):
    """training_scenes places every training object (none of the validation or scene instances) on
    tables of their own seeds; the stored training looks are candidates of taught categories; the
    categoriser refuses extra training rows of the wrong width or an untrained category."""
    from recoglib.capstone import TRAINING_TABLE_SEEDS, training_scenes
    from recoglib.capstone.robot import _stored_tables, _training_arrays
    from recoglib.cues import encodings_from_tables
    from recoglib.cues.categoriser import categoriser_from_encodings

    p = CapstoneSceneParams()
    train = {o.name for o in training_objects(p)["train"]}
    for seed in TRAINING_TABLE_SEEDS:
        tables = training_scenes(p, seed)
        names = [o.name for t in tables for o in t.objects]
        assert len(names) == len(set(names)) and set(names) <= train and len(names) >= len(train) - 3
        assert all(30_000 <= t.scene.seed < 40_000 for t in tables)
    assert {o.name for t in validation_scenes(p) for o in t.objects}.isdisjoint(train)
    k = stored_knowledge
    tables = _stored_tables(p, RejectRule(), required=True)
    looks = tables["capstone_training_looks"]
    assert set(looks["category"]) <= set(p.taught) and set(looks["training seed"]) == set(TRAINING_TABLE_SEEDS)
    n = sum(v.length for v in k.categoriser.vocabularies)
    X, y = _training_arrays(looks, n)
    assert X.shape == (len(looks), n) and len(y) == len(looks)
    roles = training_objects(p)
    groups = (roles["train"], roles["val_single"], roles["val_integration"], roles["unknown"])
    enc = encodings_from_tables(
        tables["capstone_encodings"], tables["capstone_vocabularies"], [o for g in groups for o in g]
    )
    from recoglib.capstone import categoriser_params

    cp = categoriser_params(p)
    with pytest.raises(ValueError, match="extra_train must be"):
        categoriser_from_encodings(enc, *groups, params=cp, extra_train=(X[:, :-1], y))
    with pytest.raises(ValueError, match="no training views"):
        categoriser_from_encodings(enc, *groups, params=cp, extra_train=(X[:2], np.array(["tube", "tube"])))
    with pytest.raises(ValueError, match="finite histograms"):
        categoriser_from_encodings(enc, *groups, params=cp, extra_train=(-X[:2] - 1, y[:2]))


def test_the_table_look_ablation_holds_the_robots_operating_points_beside_the_views_alone(stored_knowledge):
    """table_look_ablation: the 'views and table looks' rows are the knowledge's own operating
    points; the 'database views' rows refit from the same stored tables without the table looks."""
    from recoglib.capstone import table_look_ablation

    k = stored_knowledge
    a = table_look_ablation(k)
    assert list(a["training"].unique()) == ["database views", "views and table looks"]
    mine = a[a["training"] == "views and table looks"].drop(columns=["training", "best category right %"])
    pd.testing.assert_frame_equal(mine.reset_index(drop=True), k.operating_points, check_dtype=False)
    alone = a[a["training"] == "database views"]
    assert (alone["taught named right %"].to_numpy() < mine["taught named right %"].to_numpy()).all()
    assert a["best category right %"].between(0, 100).all()


class _ScriptedV4:
    """A stand-in for V4 that answers from a script, one answer per silhouette it is shown."""

    def __init__(self, answers):
        self.answers, self.shown = list(answers), 0

    def predict(self, c):
        self.shown += 1
        return [self.answers.pop(0)]


def test_explore_shape_looks_again_at_the_candidate_by_the_stated_moves():
    """V4's exploratory looks (chapter 2's policy) aim at the candidate's place, follow the stated
    viewpoints, stop at the first shape, and give up after three moves; a place off the table is
    brought to its edge, and a look that finds nothing there is one more move."""
    from recoglib.capstone import RobotKnowledge, explore_shape, scene_camera
    from recoglib.scenes import Placement, TableScene, candidates, capture
    from recoglib.v4 import ExplorationPolicy
    from recoglib.views import Viewpoint

    by = {o.name: o for o in _world_objects()}
    p = CapstoneSceneParams()
    box = by["box_06"]
    scene = TableScene((box.spec,), (Placement((0.6, 0.1), 20.0),), 0)
    calls, heights = [], []

    def observe(cam, seed):
        calls.append((cam.target, cam.azimuth_deg, cam.elevation_deg, cam.distance, seed))
        heights.append(cam.target_height)
        return capture(scene, cam, seed=0, cache_name="capstone", table=p.table)

    camera = scene_camera(p, 0)
    (seen,) = candidates(capture(scene, camera, seed=0, cache_name="capstone", table=p.table), ()).candidates
    where = tuple(float(v) for v in seen.centroid)  # where the look found the box
    first = explore_shape(
        observe, camera, where, RobotKnowledge(None, _ScriptedV4(["box"]), None, None, None), table=p.table
    )
    assert first[0] == "box" and np.isfinite(first[1]) and first[2] == 1
    expected = ExplorationPolicy().viewpoints(Viewpoint(*p.look_poses[0][:2]))
    ((target, az, el, dist, _),) = calls
    assert target == where[:2] and (az, el) == (expected[1].azimuth_deg, expected[1].elevation_deg)
    assert dist == camera.distance and heights == [pytest.approx(where[2] - p.table.top_z)]
    # three refusals: three moves, the seeds of the moves differ, the answer stays unclassified
    calls.clear()
    v4 = _ScriptedV4(["unclassified"] * 3)
    shape, c, moves = explore_shape(observe, camera, where, RobotKnowledge(None, v4, None, None, None), table=p.table)
    assert (shape, moves, v4.shown) == ("unclassified", 3, 3) and np.isfinite(c)
    assert [(a, e) for _, a, e, _, _ in calls] == [(v.azimuth_deg, v.elevation_deg) for v in expected[1:]]
    assert len({s for *_, s in calls}) == 3
    # nothing within the recall radius of the place: V4 is never asked, every move is made (the
    # looks are the box's, wherever the camera is aimed, so that nothing more is rendered)
    looked = observe(replace(camera, target=where[:2]), 0)

    def observe(cam, seed):
        calls.append((cam.target, cam.azimuth_deg, cam.elevation_deg, cam.distance, seed))
        return looked

    calls.clear()
    v4 = _ScriptedV4([])
    shape, c, moves = explore_shape(
        observe, camera, (0.4, -0.3, 0.8), RobotKnowledge(None, v4, None, None, None), table=p.table
    )
    assert (shape, moves, v4.shown) == ("unclassified", 3, 0) and np.isnan(c)
    # a place beyond the table's edge is aimed at on the edge
    calls.clear()
    explore_shape(
        observe, camera, (0.6, 0.9, 0.8), RobotKnowledge(None, _ScriptedV4([]), None, None, None), table=p.table
    )
    assert all(t == (0.6, p.table.y_range[1]) for t, *_ in calls)
    with pytest.raises(ValueError, match="where must be"):
        explore_shape(observe, camera, (0.6, 0.1), RobotKnowledge(None, v4, None, None, None), table=p.table)
    with pytest.raises(ValueError, match="v4_exploration is None"):
        explore_shape(observe, camera, where, None, params=PipelineParams(v4_exploration=None), table=p.table)
    with pytest.raises(ValueError, match="v4_exploration must be"):
        PipelineParams(v4_exploration=3)
    # the episodes' observer takes a capstone table, not a bare TableScene
    from recoglib.capstone import TableAsSet

    with pytest.raises(ValueError, match="CapstoneTable"):
        TableAsSet(scene)


def test_the_table_look_curve_ends_where_the_ablation_and_the_robot_stand(stored_knowledge):
    """table_look_curve's points of 0 and 3 training-table seeds are table_look_ablation's rows (the
    database views alone, and the robot's own categoriser); sizes out of range are refused."""
    from recoglib.capstone import TRAINING_TABLE_SEEDS, table_look_ablation, table_look_curve

    own = len(TRAINING_TABLE_SEEDS)
    curve = table_look_curve(stored_knowledge, sizes=(0, own))
    ablation = table_look_ablation(stored_knowledge)
    for n, training in ((0, "database views"), (own, "views and table looks")):
        got = curve[curve["training tables"] == n].drop(columns=["training tables", "table-look candidates"])
        want = ablation[ablation["training"] == training].drop(columns="training")
        pd.testing.assert_frame_equal(got.reset_index(drop=True), want.reset_index(drop=True), check_dtype=False)
    assert curve.loc[curve["training tables"] == 0, "table-look candidates"].eq(0).all()
    n_looks = len(load_results("capstone_training_looks"))
    assert curve.loc[curve["training tables"] == own, "table-look candidates"].eq(n_looks).all()
    for bad in ((), (-1,), (10,)):
        with pytest.raises(ValueError, match="sizes"):
            table_look_curve(stored_knowledge, sizes=bad)


def _scripted_outcome(code, **fields):
    """A RequestOutcome for pouring that ends with failure ``code`` ("" served), ``fields`` set."""
    import recoglib.capstone.pipeline as pl
    from recoglib.failures import Failure

    base = dict(candidate=None, believed=None, name=None, truth=None, affords=False, score=0.0, grasp=None)
    base |= dict(lifted=False, recalled=False, weight_before=None, grip_force=None, measured=None, true_mass=None)
    base |= fields
    failure = None if code == "" else Failure(code, code)
    return pl.RequestOutcome("pouring", task_success=code == "", failure=failure, **base)


def _scripted_candidates(monkeypatch, codes, believed=None):
    """serve_request with its grasp order 0, 1, 2, ... over len(codes) candidates, each believed to
    afford the task unless ``believed`` says otherwise, and candidate i's try ending with
    ``codes[i]`` ("" served)."""
    import recoglib.capstone.pipeline as pl

    n, tried = len(codes), []
    believed = set(range(n)) if believed is None else set(believed)
    monkeypatch.setattr(pl, "grasp_scores", lambda *a, **k: (np.arange(n), np.linspace(1.0, 0.5, n)))
    monkeypatch.setattr(pl, "select", lambda found, policy, scores: SimpleNamespace(index=int(np.argmax(scores))))
    monkeypatch.setattr(pl, "_believed_to_afford", lambda c, score, *a: c.index in believed)

    def serve(rig, bodies, view, k, knowledge, task, episodic, params, seed, score, remembered):
        tried.append((k, seed))
        code = codes[k]
        return _scripted_outcome(code, candidate=k, believed="mug", score=float(score), lifted=code == "")

    monkeypatch.setattr(pl, "_serve_candidate", serve)
    knowledge = SimpleNamespace(net=SimpleNamespace(distribution=lambda variable, evidence: None))
    view = SimpleNamespace(
        candidates=[SimpleNamespace(index=i, label="mug", where=(0, 0), dims=(0.1,) * 3) for i in range(n)],
        found=object(),
    )
    return tried, (
        lambda params, served=None: pl.serve_request(None, {}, view, knowledge, "pouring", None, params, 5, served)
    )


def test_after_a_failure_the_robot_senses_it_takes_the_next_candidate_up_to_candidate_attempts(monkeypatch):
    """``candidate_attempts`` (3): a spurious cluster's empty grasp, a task grasp that never held
    and a weighing that lifted nothing give way to the next candidate of the grasp order believed
    to afford the task; a failure the robot does not sense (the task not served by a grasp that
    held) or a success ends it, and that candidate describes the request; when every one tried
    failed as the robot senses, the first does; the first try keeps the request's seed; 1 stays
    with the first."""
    from recoglib.capstone.pipeline import SENSED_FAILURES

    assert SENSED_FAILURES == ("spurious_choice", "task_grasp_failed", "weighing_failed")
    tried, run = _scripted_candidates(monkeypatch, ["spurious_choice", "weighing_failed", "", ""])
    served = {}
    out = run(PipelineParams(), served)
    assert [k for k, _ in tried] == [0, 1, 2] and tried[0][1] == 5 and len({s for _, s in tried}) == 3
    assert out.task_success and out.candidate == 2 and out.candidates_tried == 3
    assert out.tried_failures == ("spurious_choice", "weighing_failed", "") and served["pouring"].task == "pouring"
    tried.clear()
    out = run(PipelineParams(candidate_attempts=2))  # two tries, both failed: the first describes it
    assert [k for k, _ in tried] == [0, 1] and out.failure.code == "spurious_choice" and out.candidate == 0
    assert (out.candidates_tried, out.tried_failures) == (2, ("spurious_choice", "weighing_failed"))
    tried.clear()
    out = run(PipelineParams(candidate_attempts=1))  # the robot that stays with its first choice
    assert [k for k, _ in tried] == [0] and (out.candidates_tried, out.tried_failures) == (1, ("spurious_choice",))
    tried, run = _scripted_candidates(monkeypatch, ["task_grasp_failed", "task_failed", ""])
    out = run(PipelineParams())
    assert [k for k, _ in tried] == [0, 1] and out.failure.code == "task_failed" and out.candidate == 1
    # a candidate not believed to afford the task is passed by; none at all: nothing tried
    tried, run = _scripted_candidates(monkeypatch, ["task_grasp_failed", "", ""], believed={0, 2})
    out = run(PipelineParams())
    assert [k for k, _ in tried] == [0, 2] and out.task_success and out.candidates_tried == 2
    tried, run = _scripted_candidates(monkeypatch, ["", ""], believed=())
    out = run(PipelineParams())
    assert tried == [] and out.failure.code == "no_task_object" and out.candidates_tried == 0
    with pytest.raises(ValueError, match="candidate_attempts"):
        PipelineParams(candidate_attempts=0)


def test_a_request_that_finds_no_object_for_its_task_looks_again_by_the_stated_moves(monkeypatch):
    """``search_and_serve``: when serve_request says no candidate is believed to afford the task,
    the robot looks again by ``params.search``'s moves from the camera's pose (chapter 2's policy),
    names each look's candidates as a later look's (earlier = the request's look) without the
    teacher and without V4's exploration, and serves from the first look that holds such a
    candidate; with none, the look's own outcome, every move counted; None gives up at once."""
    import recoglib.capstone.pipeline as pl
    from recoglib.scenes import SceneCamera
    from recoglib.v4 import ExplorationPolicy

    outcome = _scripted_outcome

    looks, resolved = [], []

    def run(script, params=None):
        params = params or PipelineParams()
        looks.clear(), resolved.clear()
        answers = iter(script)
        monkeypatch.setattr(pl, "serve_request", lambda rig, bodies, view, *a: outcome(next(answers)))

        def look(rig, bodies, cam, knowledge, seed=0, outline=None, params=None):
            looks.append((cam.azimuth_deg, cam.elevation_deg, cam.distance, params.teacher, params.v4_exploration))
            return f"look {len(looks)}"

        def resolve(view, memory, first, params, earlier):
            resolved.append((view, first, params.teacher, earlier))
            return view, 0

        monkeypatch.setattr(pl, "look_and_recognise", look)
        monkeypatch.setattr(pl, "resolve_unknowns", resolve)
        camera = SceneCamera((0.575, 0.0), 0.0, 55.0, 0.75)
        return pl.search_and_serve(None, {}, "the look", camera, None, "pouring", None, None, params, seed=3)

    out = run(["no_task_object", "no_task_object", ""])
    assert out.task_success and out.search_looks == 2
    moves = ExplorationPolicy().viewpoints(pl.Viewpoint(0.0, 55.0))[1:3]
    assert [(a, e) for a, e, *_ in looks] == [(v.azimuth_deg, v.elevation_deg) for v in moves]
    assert all(d == 0.75 and not teacher and v4 is None for _, _, d, teacher, v4 in looks)
    assert resolved == [("look 1", False, False, "the look"), ("look 2", False, False, "the look")]
    out = run(["no_task_object"] * 4)  # nothing found: the look's own outcome, every move made
    assert out.failure.code == "no_task_object" and out.search_looks == 3 and len(looks) == 3
    out = run(["no_task_object", "spurious_choice"])  # another failure ends the search
    assert out.failure.code == "spurious_choice" and out.search_looks == 1
    out = run(["task_grasp_failed"])  # the look held a candidate for the task: no search
    assert out.search_looks == 0 and looks == []
    out = run(["no_task_object"], PipelineParams(search=None))
    assert out.search_looks == 0 and looks == []
    with pytest.raises(ValueError, match="search"):
        PipelineParams(search="around")
    with pytest.raises(ValueError, match="camera"):  # refused before anything is served
        pl.search_and_serve(None, {}, "the look", "pose 0", None, "pouring", None, None)


def test_table_moves_offsets_on_the_table_and_tilts_of_the_up_axis():
    from recoglib.geometry import rot_x, transform

    def pose(x, y, z, tilt_deg=0.0):
        return transform(rot_x(np.radians(tilt_deg)), (x, y, z))

    before = {"mug": pose(0.5, 0.1, 0.2), "ball": pose(0.6, -0.1, 0.25)}
    after = {"mug": pose(0.56, 0.18, 0.15, 90.0), "ball": pose(0.6, -0.1, 0.25), "extra": pose(0, 0, 0)}
    moves = table_moves(before, after)
    assert set(moves) == {"mug", "ball"}  # the objects of before
    assert moves["mug"][0] == pytest.approx(0.1) and moves["mug"][1] == pytest.approx(
        90.0
    )  # the height is not an offset
    assert moves["ball"] == (0.0, 0.0)
    with pytest.raises(ValueError, match="no pose of"):
        table_moves(before, {"mug": pose(0, 0, 0)})
    with pytest.raises(ValueError, match="4x4"):
        table_moves({"mug": np.eye(3)}, {"mug": np.eye(3)})
    with pytest.raises(ValueError, match=r"after\['mug'\] rotation"):
        table_moves({"mug": np.eye(4)}, {"mug": np.diag([2.0, 1.0, 1.0, 1.0])})
    with pytest.raises(ValueError, match="dicts"):
        table_moves([], after)


def test_repeat_misses_name_why_each_repeat_was_not_recalled():
    objects = pd.DataFrame(
        {
            "scene": [0, 1, 2, 3, 4],
            "view": [2] * 5,
            "object": ["mug_06", "bottle_06", "mug_07", "bottle_07", "mug_08"],
            "found": [True, False, False, True, True],
            "moved_m": [0.0, 0.12, 0.01, 0.02, 0.0],
            "tilt_deg": [0.0, 95.0, 0.0, 1.0, 0.0],
        }
    )
    first = ["mug_06", "bottle_06", "mug_07", "bottle_07", np.nan]
    requests = pd.DataFrame(
        {
            "scene": np.repeat(range(5), 2),
            "request": [1, 3] * 5,
            "chosen": [x for f in first for x in (f, "can_06")],
            "task_success": [True, True, True, True, True, False, True, True, False, False],
            "recalled": [False, True, False, False, False, False, False, False, False, False],
            "failure": [np.nan] * 8 + ["no_task_object", "no_task_object"],
        }
    )
    out = repeat_misses(objects, requests, recall_radius=0.06).set_index("scene")
    assert list(out.index) == [1, 2, 3, 4]  # scene 0's repeat was recalled
    assert out.loc[1, "why"] == "moved by the first request" and out.loc[1, "moved (cm)"] == 12.0
    assert out.loc[1, "tilt (deg)"] == 95.0 and out.loc[1, "repeat chose"] == "can_06"
    assert out.loc[2, "why"] == "not found in the next view"
    assert out.loc[3, "why"] == "found, not matched"
    assert out.loc[4, "why"] == "first request not served" and out.loc[4, "first failure"] == "no_task_object"
    assert out.loc[4, "first object"] == "" and np.isnan(out.loc[4, "moved (cm)"])
    assert set(out["why"]) <= set(REPEAT_MISSES)
    # a looser radius takes the moved object as a match that failed otherwise
    assert (
        repeat_misses(objects, requests, recall_radius=0.2).set_index("scene").loc[1, "why"]
        == "not found in the next view"
    )
    with pytest.raises(ValueError, match="recall_radius"):
        repeat_misses(objects, requests, recall_radius=0)
    with pytest.raises(ValueError, match="moved_m"):
        repeat_misses(objects.drop(columns=["moved_m"]), requests, recall_radius=0.06)
    with pytest.raises(ValueError, match="recalled"):
        repeat_misses(objects, requests.drop(columns=["recalled"]), recall_radius=0.06)
