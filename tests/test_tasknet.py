"""Tests of recoglib.tasknet: network inference, discretisation, transforms, task rules, bad inputs."""

import itertools

import numpy as np
import pandas as pd
import pytest
from pgmpy.factors.discrete import TabularCPD
from pgmpy.models import DiscreteBayesianNetwork

from recoglib.tasknet.discretise import STATES, fit_discretiser
from recoglib.tasknet.grasps import FEATURE_COLUMNS, object_to_world, world_to_object
from recoglib.tasknet.labels import TASKS, cases, task_labels
from recoglib.tasknet.models import TASKNET_CATEGORIES, box_decomposition
from recoglib.tasknet.network import TaskNetwork, fit_network, log_likelihood
from recoglib.tasknet.transfer import (
    ellipsoid_points,
    grasp_order,
    grasp_order_vector,
    margin_confidence,
    minimum_bounding_sphere,
)


def _small_network() -> TaskNetwork:
    """task -> obcl -> pos, task -> pos (binary / ternary), hand-built tables."""
    m = DiscreteBayesianNetwork([("task", "obcl"), ("obcl", "pos"), ("task", "pos")])
    names = {"task": ["a", "b"], "obcl": ["x", "y", "z"], "pos": [0, 1]}
    m.add_cpds(
        TabularCPD("task", 2, [[0.3], [0.7]], state_names={"task": names["task"]}),
        TabularCPD(
            "obcl",
            3,
            [[0.5, 0.1], [0.3, 0.2], [0.2, 0.7]],
            evidence=["task"],
            evidence_card=[2],
            state_names={"obcl": names["obcl"], "task": names["task"]},
        ),
        TabularCPD(
            "pos",
            2,
            [[0.9, 0.4, 0.2, 0.6, 0.5, 0.1], [0.1, 0.6, 0.8, 0.4, 0.5, 0.9]],
            evidence=["task", "obcl"],
            evidence_card=[2, 3],
            state_names={"pos": names["pos"], "task": names["task"], "obcl": names["obcl"]},
        ),
    )
    m.check_model()
    return TaskNetwork(model=m, state_names=names)


def _joint(net: TaskNetwork) -> np.ndarray:
    """P(task, obcl, pos) by enumeration: the product of the tables."""
    cpd = {c.variable: c for c in net.model.get_cpds()}
    J = np.zeros((2, 3, 2))
    for t, o, p in itertools.product(range(2), range(3), range(2)):
        J[t, o, p] = cpd["task"].values[t] * cpd["obcl"].values[o, t] * cpd["pos"].values[p, t, o]
    return J


def test_inference_equals_enumeration():
    net = _small_network()
    J = _joint(net)
    np.testing.assert_allclose(J.sum(), 1.0)
    for t in range(2):
        np.testing.assert_allclose(net.query(["obcl"], {"task": ["a", "b"][t]}), J[t].sum(1) / J[t].sum())
        for o in range(3):
            want = J[t, o] / J[t, o].sum()
            got = net.query(["pos"], {"obcl": ["x", "y", "z"][o], "task": ["a", "b"][t]})
            np.testing.assert_allclose(got, want)
    np.testing.assert_allclose(net.query(["obcl", "pos"], {"task": "b"}), J[1] / J[1].sum())
    np.testing.assert_allclose(net.query(["task"], {"pos": 1}), J[:, :, 1].sum(1) / J[:, :, 1].sum())
    np.testing.assert_allclose(net.query(["obcl", "task"]), J.sum(2).T)


def test_bad_queries_raise():
    net = _small_network()
    with pytest.raises(ValueError, match="unknown variable 'colour'"):
        net.query(["colour"])
    with pytest.raises(ValueError, match="not a state of 'task'"):
        net.query(["obcl"], {"task": "juggling"})
    with pytest.raises(ValueError, match="not a state of 'pos'"):
        net.query(["obcl"], {"pos": 5})
    with pytest.raises(ValueError, match="both queried and observed"):
        net.query(["obcl"], {"obcl": "x"})


def _fake_cases(n=300, seed=0) -> pd.DataFrame:
    g = np.random.default_rng(seed)
    df = pd.DataFrame({"task": g.choice(TASKS, n), "category": g.choice(TASKNET_CATEGORIES, n)})
    for cols in FEATURE_COLUMNS.values():
        for c in cols:
            df[c] = g.normal(size=n)
    return df


def test_discretisation_reproducible_from_seed():
    df = _fake_cases()
    a, b = fit_discretiser(df, seed=3), fit_discretiser(df, seed=3)
    da, db = a.transform(df), b.transform(df)
    pd.testing.assert_frame_equal(da, db)
    for f, k in STATES.items():
        if f not in ("task", "obcl"):
            assert set(da[f]) <= set(range(k)) and da[f].nunique() == k
    # a different seed changes the clusters of at least one feature
    dc = fit_discretiser(df, seed=4).transform(df)
    assert not all((dc[f] == da[f]).all() for f in FEATURE_COLUMNS)


def test_discretiser_bad_inputs():
    df = _fake_cases()
    d = fit_discretiser(df, seed=0)
    with pytest.raises(ValueError, match="unknown feature"):
        d.states_of("colour", [[0.0]])
    with pytest.raises(ValueError, match="has 3 dimensions"):
        d.states_of("pos", [[0.0, 1.0]])
    bad = df.copy()
    bad.loc[0, "task"] = "juggling"
    with pytest.raises(ValueError, match="unknown tasks"):
        d.transform(bad)


def test_fit_network_rejects_values_outside_states():
    data = pd.DataFrame({"task": ["a", "b", "a"], "pos": [0, 1, 2]})
    with pytest.raises(ValueError, match="outside its states"):
        fit_network([("task", "pos")], data, {"task": ["a", "b"], "pos": [0, 1]})


def test_fitted_network_recovers_frequencies_and_likelihood():
    data = pd.DataFrame({"task": ["a"] * 80 + ["b"] * 20, "pos": [0] * 60 + [1] * 20 + [1] * 20})
    net = fit_network([("task", "pos")], data, {"task": ["a", "b"], "pos": [0, 1]}, ess=2.0)
    # BDeu posterior mean: (count + ess / cells) / (total + ess)
    np.testing.assert_allclose(net.query(["task"]), [(80 + 1) / 102, (20 + 1) / 102])
    np.testing.assert_allclose(net.query(["pos"], {"task": "a"}), [(60 + 0.5) / 81, (20 + 0.5) / 81])
    pt, ppa = net.query(["task"]), net.query(["pos"], {"task": "a"})
    ppb = net.query(["pos"], {"task": "b"})
    want = (60 * np.log(pt[0] * ppa[0]) + 20 * np.log(pt[0] * ppa[1]) + 20 * np.log(pt[1] * ppb[1])) / 100
    assert log_likelihood(net, data) == pytest.approx(want)


def test_object_to_world_constructed_cases():
    # object turned 90 deg about z, at (1, 2, 3), largest dimension 0.2 m
    T = np.eye(4)
    T[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    T[:3, 3] = [1, 2, 3]
    pts = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.5, 0.25]])
    w = object_to_world(pts, T, 0.2)
    np.testing.assert_allclose(w, [[1, 2, 3], [1, 2.1, 3], [0.9, 2, 3.05]], atol=1e-12)
    np.testing.assert_allclose(world_to_object(w, T, 0.2), pts, atol=1e-12)
    with pytest.raises(ValueError, match="scale must be positive"):
        object_to_world(pts, T, 0.0)
    with pytest.raises(ValueError, match="4x4"):
        object_to_world(pts, np.eye(3))


def _grasp(**kw):
    g = {
        "lifted": True,
        "category": "mug",
        "fvol": 0.7,
        "covers_opening": False,
        "on_handle": False,
        "tilt_deg": 3.0,
        "face": "+x",
        "coc_z": -0.1,
    }
    g.update(kw)
    return g


def test_labelling_rules_on_constructed_grasps():
    assert task_labels(_grasp()) == ("hand-over", "pouring", "dishwashing")
    assert task_labels(_grasp(lifted=False)) == ()
    assert task_labels(_grasp(covers_opening=True)) == ()  # opening covered: no mug task
    assert task_labels(_grasp(face="top")) == ("hand-over", "dishwashing")
    assert task_labels(_grasp(tilt_deg=40.0)) == ("hand-over", "dishwashing")
    assert task_labels(_grasp(coc_z=0.2)) == ("hand-over", "pouring")
    assert task_labels(_grasp(fvol=0.3)) == ("pouring", "dishwashing")
    assert task_labels(_grasp(category="screwdriver", on_handle=True)) == ("tool-use",)
    assert task_labels(_grasp(category="screwdriver")) == ("hand-over",)
    assert task_labels(_grasp(category="car", covers_opening=False)) == ("hand-over", "playing")
    assert task_labels(_grasp(category="box", fvol=0.2)) == ()
    with pytest.raises(ValueError, match="lacks the fields"):
        task_labels({"lifted": True})
    df = pd.DataFrame([_grasp(), _grasp(category="ball"), _grasp(lifted=False)])
    c = cases(df)
    assert list(c["task"]) == ["hand-over", "pouring", "dishwashing", "hand-over", "playing"]


def test_grasp_order_and_bad_inputs():
    names = {"task": list(TASKS), "obcl": list(TASKNET_CATEGORIES)}
    rows = (
        [("pouring", "mug")] * 30
        + [("pouring", "bottle")] * 10
        + [("playing", "ball")] * 30
        + [("hand-over", c) for c in TASKNET_CATEGORIES] * 3
    )
    data = pd.DataFrame(rows, columns=["task", "obcl"])
    net = fit_network([("task", "obcl")], data, names)
    p = net.query(["obcl", "task"])[:, TASKS.index("pouring")]
    P = {c: p[net.state_names["obcl"].index(c)] for c in TASKNET_CATEGORIES}
    # the paper's order: P(obcl = assigned category, task) times eq. 1's scalar confidence
    order, score = grasp_order(net, ["ball", "mug", "bottle", "unknown"], [5.0, 0.5, 2.0, 9.0], "pouring")
    assert score == pytest.approx([5.0 * P["ball"], 0.5 * P["mug"], 2.0 * P["bottle"], 0.0])
    assert list(order) == sorted(range(4), key=lambda i: -score[i])
    # a sure bottle beats an unsure mug, though P(mug, pouring) is three times P(bottle, pouring)
    assert list(grasp_order(net, ["mug", "bottle"], [0.5, 2.0], "pouring")[0]) == [1, 0]
    with pytest.raises(ValueError, match="unknown task"):
        grasp_order(net, ["mug"], [1.0], "juggling")
    with pytest.raises(ValueError, match="one per object"):
        grasp_order(net, ["mug", "ball"], [1.0], "pouring")
    with pytest.raises(ValueError, match=">= 0"):
        grasp_order(net, ["mug"], [-1.0], "pouring")
    # the vector variant: sum_c P(obcl = c, task) S_c
    C = np.zeros((3, 7))
    C[0, TASKNET_CATEGORIES.index("ball")] = 1.0
    C[1, TASKNET_CATEGORIES.index("mug")] = 0.9
    C[1, TASKNET_CATEGORIES.index("box")] = 0.1
    C[2, TASKNET_CATEGORIES.index("bottle")] = 1.0
    order, score = grasp_order_vector(net, C, "pouring")
    assert list(order) == [1, 2, 0]
    assert score[0] == pytest.approx(P["ball"])
    with pytest.raises(ValueError, match="supports"):
        grasp_order_vector(net, C[:, :5], "pouring")
    # eq. 1's margin on the logarithms of the supports
    np.testing.assert_allclose(margin_confidence([[0.5, 0.25, 0.25], [0.1, 0.1, 0.8]]), [np.log(2), np.log(8)])
    with pytest.raises(ValueError, match="supports"):
        margin_confidence([[1.0]])


def test_minimum_bounding_sphere_and_ellipsoid():
    pts = ellipsoid_points(500, (0.05, 0.05, 0.05), centre=(1.0, 0.0, 0.5))
    np.testing.assert_allclose(np.linalg.norm(pts - [1.0, 0.0, 0.5], axis=1), 0.05)
    c, r = minimum_bounding_sphere(np.vstack([pts, [[1.0, 0.0, 0.5]]]))
    np.testing.assert_allclose(c, [1.0, 0.0, 0.5], atol=2e-3)
    assert 0.05 <= r < 0.0515
    # two points: the sphere on their segment
    c, r = minimum_bounding_sphere(np.array([[0.0, 0, 0], [0.2, 0, 0]]))
    assert r == pytest.approx(0.1, rel=2e-3)
    with pytest.raises(ValueError, match="finite"):
        minimum_bounding_sphere(np.array([[np.nan, 0, 0]]))
    with pytest.raises(ValueError, match="iterations must be a non-negative integer"):
        minimum_bounding_sphere(pts, iterations=-1)
    # the column-wise steps are the row-wise formula's, to the last bit (ties included: rounded points)
    cloud = np.round(np.random.default_rng(3).normal(size=(700, 3)) * [0.03, 0.05, 0.02] + [0.5, 0.1, 0.8], 3)
    c_ref = cloud.mean(0)
    for k in range(1, 301):
        c_ref = c_ref + (cloud[np.argmax(((cloud - c_ref) ** 2).sum(1))] - c_ref) / (k + 1)
    c, r = minimum_bounding_sphere(cloud, iterations=300)
    assert np.array_equal(c, c_ref) and r == float(np.sqrt(((cloud - c_ref) ** 2).sum(1).max()))


def test_box_decomposition_of_an_l_shape():
    g = np.random.default_rng(0)
    a = g.uniform([0, 0, 0], [0.2, 0.04, 0.04], (2000, 3))  # long bar
    b = g.uniform([0, 0, 0.04], [0.04, 0.04, 0.2], (2000, 3))  # upright post at one end
    boxes = box_decomposition(np.vstack([a, b]))
    assert len(boxes) == 2
    vol = sum(bx.volume for bx in boxes)
    assert vol < 0.5 * 0.2 * 0.04 * 0.2  # far less than the bounding box
    with pytest.raises(ValueError, match="N >= 10"):
        box_decomposition(np.zeros((3, 3)))


def test_task_blind_choice_and_success_rules():
    from recoglib.tasknet.discretise import Discretiser
    from recoglib.tasknet.taskgrasp import choose_grasp, task_success, tied_best

    # one-dimensional stand-ins: pos state = nearest of two centres on x, dir state likewise on w
    disc = Discretiser(
        mean={"pos": np.zeros(3), "dir": np.zeros(4)},
        scale={"pos": np.ones(3), "dir": np.ones(4)},
        centres={"pos": np.array([[0, 0, 0], [1, 0, 0.0]]), "dir": np.array([[0, 0, 0, 1.0], [0, 0, 0, -1]])},
        seed=0,
    )
    cands = pd.DataFrame(
        {
            "pos_x": [1.0, 0.0, 0.0, 0.1],
            "pos_y": 0.0,
            "pos_z": 0.0,
            "dir_x": 0.0,
            "dir_y": 0.0,
            "dir_z": 0.0,
            "dir_w": [1.0, -1.0, -1.0, -1.0],
        }
    )
    assert choose_grasp(None, disc, cands, "mug", None) == 1  # the most frequent (pos, dir) pair

    class _Net:  # P(pos, dir | obcl, task): state (0, 1) the most probable
        def query(self, variables, evidence):
            return np.array([[0.1, 0.6], [0.2, 0.1]])

    # rows 1-3 share the best state; row 1's database grasp covered the opening, rows 2 and 3 did not
    labelled = cands.assign(
        lifted=True, category="mug", fvol=0.8, on_handle=False, tilt_deg=5.0, face="side", coc_z=-0.01
    ).assign(covers_opening=[False, True, False, False])
    assert choose_grasp(_Net(), disc, labelled, "mug", "pouring") == 1  # the network alone: the first of the tie
    assert tied_best(_Net(), disc, labelled, "mug", "pouring").tolist() == [1, 2, 3]
    with pytest.raises(ValueError, match="unknown task"):
        tied_best(_Net(), disc, labelled, "mug", None)
    lab = "labels"
    assert choose_grasp(_Net(), disc, labelled, "mug", "pouring", lab) == 2  # the first that passed pouring
    assert choose_grasp(_Net(), disc, labelled, "mug", "playing", lab) == 1  # all pass playing: the first row
    assert choose_grasp(_Net(), disc, labelled.assign(covers_opening=True), "mug", "pouring", lab) == 1
    with pytest.raises(ValueError, match="tie_break"):
        choose_grasp(_Net(), disc, labelled, "mug", "pouring", "random")
    with pytest.raises(ValueError, match="unknown task"):
        choose_grasp(None, disc, cands, "mug", "juggling")
    held = {
        "lifted": True,
        "category": "mug",
        "covers_opening": False,
        "tilt_deg": 5.0,
        "on_handle": False,
        "face": "+x",
        "fvol": 0.7,
        "coc_z": -0.1,
    }
    assert task_success("pouring", held) and not task_success("tool-use", held)
    assert not task_success("pouring", {**held, "covers_opening": True})
    assert not task_success("pouring", {**held, "tilt_deg": 30.0})
    assert not task_success("pouring", {**held, "face": "top"})
    assert task_success("dishwashing", held) and not task_success("dishwashing", {**held, "coc_z": 0.2})
    assert task_success("hand-over", held) and not task_success("hand-over", {**held, "fvol": 0.4})
    assert not task_success("playing", held)  # a mug is no toy
    assert task_success("playing", {**held, "category": "car"})
    assert not task_success("playing", {**held, "category": "car", "lifted": False})
    tool = {**held, "category": "screwdriver"}
    assert task_success("tool-use", {**tool, "on_handle": True}) and not task_success("tool-use", tool)
    assert not task_success("hand-over", {**tool, "on_handle": True})  # the handle goes to the receiver
    assert not task_success("hand-over", {**held, "lifted": False})
    with pytest.raises(ValueError, match="unknown task"):
        task_success("juggling", held)
    with pytest.raises(ValueError, match="lacks the fields"):
        task_success("pouring", {"lifted": True})


def test_grasp_candidates_cover_preshapes_and_tilts_with_unique_labels():
    import dataclasses

    from recoglib.tasknet.grasps import GraspParams, grasp_candidates
    from recoglib.tasknet.models import grasp_model

    m = grasp_model("toilet_paper", 0, 1.2)
    cands = grasp_candidates(m, dataclasses.replace(GraspParams(), max_per_model=1000))
    top = {round(float(np.degrees(c.spread))) for c in cands if c.face == "top"}
    side = {c.elevation_deg for c in cands if c.face != "top"}
    assert top == {0, 30, 60} and side == {45.0, 30.0}
    assert len({c.label for c in cands}) == len(cands)
    assert len(grasp_candidates(m)) == min(len(cands), GraspParams().max_per_model)
    with pytest.raises(ValueError, match="side elevations"):
        GraspParams(side_elevations_deg=(95.0,))
    with pytest.raises(ValueError, match="top spreads"):
        GraspParams(top_spreads_deg=())


def test_learn_structure_finds_dependence_and_keeps_required_edges():
    from recoglib.tasknet.network import learn_structure

    g = np.random.default_rng(0)
    a = g.integers(0, 3, 600)
    data = pd.DataFrame({"a": a, "b": (a + (g.random(600) < 0.1)) % 3, "c": g.integers(0, 2, 600)})
    for score in ("bdeu", "bic"):
        edges = learn_structure(data, score)
        assert any({"a", "b"} == set(e) for e in edges) and not any("c" in e for e in edges)
        assert ("c", "a") in learn_structure(data, score, required=[("c", "a")])
    with pytest.raises(ValueError, match="score must be one of"):
        learn_structure(data, "aic")
    with pytest.raises(ValueError, match="unknown variables"):
        learn_structure(data, "bdeu", required=[("a", "zz")])


def test_filter_cloud_drops_outliers():
    from recoglib.tasknet.transfer import filter_cloud

    g = np.random.default_rng(1)
    blob = g.normal(0, 0.01, (500, 3))
    far = np.array([[0.5, 0.5, 0.5], [-0.4, 0.3, 0.2]])
    kept = filter_cloud(np.vstack([blob, far]))
    assert len(kept) >= 480 and not any(np.allclose(k, f) for k in kept for f in far)
    with pytest.raises(ValueError, match="N > 20"):
        filter_cloud(blob[:10])


def test_bad_category_and_task_inputs():
    from recoglib.tasknet.models import grasp_model
    from recoglib.tasknet.taskgrasp import task_success
    from recoglib.tasknet.transfer import pos_ellipsoid

    with pytest.raises(ValueError, match="unknown category 'teapot'"):
        grasp_model("teapot", 0, 1.0)
    with pytest.raises(ValueError, match="unknown category"):
        pos_ellipsoid(pd.DataFrame({"category": [], "lifted": []}), "teapot")
    with pytest.raises(ValueError, match="unknown task"):
        task_success("juggling", {"lifted": True})


def _random_cases(n: int = 240, seed: int = 0) -> pd.DataFrame:
    g = np.random.default_rng(seed)
    df = pd.DataFrame(
        {"task": g.choice(TASKS, n), "category": g.choice(TASKNET_CATEGORIES, n), "shape": g.integers(0, 4, n)}
    )
    for cols in FEATURE_COLUMNS.values():
        for c in cols:
            df[c] = g.normal(size=n)
    return df


def test_select_network_keeps_the_grasp_question_and_scores_every_candidate():
    from recoglib.tasknet.network import GRASP_QUESTION_EDGES, STRUCTURE_METHODS, select_network

    db = _random_cases()
    choice = select_network(db, seed=0)
    assert list(choice.comparison.index) == [*STRUCTURE_METHODS, "expert"]
    assert choice.comparison.loc[choice.chosen, "task-pos-dir links"]
    assert set(GRASP_QUESTION_EDGES) <= set(choice.net.edges)
    assert choice.data.equals(fit_discretiser(db, seed=0).transform(db))
    best = choice.comparison[choice.comparison["task-pos-dir links"]]["held-out log-lik / case"].max()
    assert choice.comparison.loc[choice.chosen, "held-out log-lik / case"] == best
    with pytest.raises(ValueError, match="held-out shape 7"):
        select_network(db, held_shape=7)


def test_trial_and_categoriser_inputs_are_checked():
    from recoglib.tasknet.categorise import TaskCategoriserParams, scene_confidences
    from recoglib.tasknet.scenes import Scene
    from recoglib.tasknet.taskgrasp import execution_trials, scene_trials

    with pytest.raises(ValueError, match="unknown tasks"):
        scene_trials(None, None, None, 0, tasks=("juggling",))
    with pytest.raises(ValueError, match="no scene seeds"):
        execution_trials(None, None, None, [])
    with pytest.raises(ValueError, match="distinct numbers"):
        TaskCategoriserParams(train=(0, 1), val_single=(1,))
    with pytest.raises(ValueError, match="empty"):
        TaskCategoriserParams(val_integration=())
    scene = Scene(0, (), (), (np.zeros((30, 3)),), ((np.zeros(3), 0.1),), np.eye(4), np.zeros((4, 4, 3)))
    with pytest.raises(ValueError, match="1 clouds but 0 masks"):
        scene_confidences(scene, None)


def test_the_stored_categoriser_is_its_parameters_and_refuses_others():
    """The stored first stage was made for the default parameters: ``task_categoriser`` fits on it
    then, and ``stored=True`` refuses other parameters (which ``stored=None`` would fit on views)."""
    from recoglib.results import load_manifest
    from recoglib.tasknet.categorise import (
        CATEGORISER_TABLES,
        TaskCategoriserParams,
        categoriser_manifest_params,
        task_categoriser,
    )

    for name in CATEGORISER_TABLES:
        assert load_manifest(name)["params"] == categoriser_manifest_params()
    with pytest.raises(ValueError, match="other parameters"):
        task_categoriser(TaskCategoriserParams(n_views=2), stored=True)
    with pytest.raises(ValueError, match="stored must be True, False or None"):
        task_categoriser(stored="yes")
    with pytest.raises(ValueError, match="params must be a TaskCategoriserParams"):
        task_categoriser({"n_views": 4})


class _Stop(Exception):
    pass


def _retries(monkeypatch, failure):
    """How many rigs ``execute_grasp`` builds for a side candidate when every grasp ends with ``failure``."""
    from types import SimpleNamespace

    import recoglib.tasknet.grasps as grasps

    rigs = []

    class FakeRig:
        def __init__(self):
            rigs.append(self)
            self.looked = 0

        def add_object(self, spec, xy, yaw_rad=0.0):
            return "obj"

        def geometry(self, obj):
            self.looked += 1
            if self.looked > 1:  # the outcome's features: not this test's business
                raise _Stop
            return SimpleNamespace(T_world_obj=np.eye(4))

        def grasp_lift_weigh(self, obj, **kwargs):
            return SimpleNamespace(failure=failure, lifted=False, reason="" if failure is None else failure.message)

        def close(self):
            pass

    monkeypatch.setattr(grasps, "Rig", FakeRig)
    model = SimpleNamespace(extents=(0.1, 0.1, 0.2), key="m", category="mug", shape=0, factor=1.0, spec=None)
    cand = grasps.GraspCandidate(0, "+x", (0.0, 0.0, 0.0), (0.05, 0.05, 0.1), 0.0)
    with pytest.raises(_Stop):
        grasps.execute_grasp(model, cand)
    return len(rigs)


def test_execute_grasp_retries_other_azimuths_on_the_reach_code_not_on_the_message(monkeypatch):
    from recoglib.failures import Failure
    from recoglib.tasknet.grasps import GraspParams

    n = len(GraspParams().azimuths_deg)
    assert _retries(monkeypatch, Failure("out_of_reach", "no pose the arm can take")) == n
    assert _retries(monkeypatch, Failure("not_lifted", "grasp out of reach: a message is no code")) == 1
    assert _retries(monkeypatch, None) == 1
