"""A user's own textured meshes (data/catalogues/user_meshes) through every chapter's public API."""

from __future__ import annotations

import numpy as np
import pytest

from recoglib.catalogue import load_specs
from recoglib.sim import ObjectSpec, Rig
from recoglib.sim.user_meshes import USER_MESH_CATALOGUE, USER_MESHES, user_mesh_files
from recoglib.views import Viewpoint, ViewSource


@pytest.fixture(scope="module")
def specs() -> dict[str, ObjectSpec]:
    return load_specs(USER_MESH_CATALOGUE)


def test_the_shipped_files_are_what_the_script_writes_and_small():
    for name, data in user_mesh_files().items():
        assert (USER_MESHES / name).read_bytes() == data, f"{name}: run python -m recoglib.sim.user_meshes"
        assert len(data) < 20_000, f"{name} is {len(data)} bytes"


def test_views_draw_each_part_in_its_own_colour_or_texture(specs):
    src = ViewSource(seed=0)
    can = src.view(specs["can"], Viewpoint(30.0, 35.0)).rgb.reshape(-1, 3).astype(int)
    red = (can[:, 0] > 120) & (can[:, 1] < 60) & (can[:, 2] < 60)
    white = can.min(axis=1) > 170  # the lettering and the lid
    assert red.sum() > 500 and white.sum() > 100  # the wrap's print, not one colour
    tool = src.view(specs["screwdriver"], Viewpoint(30.0, 60.0)).rgb.reshape(-1, 3).astype(int)
    grip = (tool[:, 0] > 100) & (tool[:, 1] < 50)
    steel = (np.abs(tool[:, 0] - tool[:, 2]) < 25) & (tool[:, 1] > 90)
    assert grip.sum() > 100 and steel.sum() > 10  # two parts, two colours
    mug = src.view(specs["mug"], Viewpoint(30.0, 35.0)).rgb.reshape(-1, 3).astype(int)
    assert ((mug[:, 2] > 90) & (mug[:, 0] < 70)).sum() > 100  # the glTF's embedded glaze: blue stripes
    plain = src.view(specs["block"], Viewpoint(30.0, 35.0)).rgb.reshape(-1, 3).astype(int)
    lit = plain[plain.max(axis=1) > 40]
    assert np.all(lit[:, 0] >= lit[:, 2])  # an STL without materials is drawn in its catalogue colour (wood)


def test_v4_classifies_a_user_objects_silhouette(specs):
    from recoglib.v4 import curvedness_index, outer_contour, silhouette

    src = ViewSource(seed=0)
    ball = silhouette(src.view(specs["ball"], Viewpoint(0.0, 30.0)).rgb)[0]
    box = silhouette(src.view(specs["cereal"], Viewpoint(20.0, 30.0)).rgb)[0]
    c_ball = curvedness_index(outer_contour(ball))
    c_box = curvedness_index(outer_contour(box))
    assert c_ball > c_box  # a round silhouette is more curved than a box's


def _stereo_capture(spec, xy=(0.6, 0.0), yaw=0.6):
    rig = Rig(seed=1)
    obj = rig.add_object(spec, xy, yaw_rad=yaw)
    rig.settle(0.3)
    rig.look_at((xy[0], xy[1], rig.table_top_z), 0.0, 45.0, 0.4)
    return rig, obj, rig.capture(seed=1)


def test_dorsal_measures_a_user_box_by_stereo(specs):
    from recoglib.dorsal import measure_box_stereo

    rig, obj, cap = _stereo_capture(specs["block"])
    try:
        m = measure_box_stereo(cap, body_id=obj.body)
    finally:
        rig.close()
    assert m.ok
    np.testing.assert_allclose(np.sort(m.dims_mm), np.sort(specs["block"].extents * 1000), atol=8.0)


def test_weighing_a_user_block(specs):
    from recoglib.weight.experiments import Trial, weigh_trial

    rec = weigh_trial(Trial(specs["block"], yaw_deg=15.0, seed=2))
    measured = sorted(rec[f"D{i}"] for i in (1, 2, 3))  # the robot's stereo measurement of the user's block
    np.testing.assert_allclose(measured, np.sort(specs["block"].extents * 1000), atol=8.0)
    assert rec["code"] == "ok", rec
    assert rec["mass"] == pytest.approx(specs["block"].true_mass, rel=0.1)


def test_loc_samples_a_user_object(specs):
    from recoglib.loc import LocObject, sample_record

    row = sample_record(LocObject(1, "a user's block", specs["block"]), 0)
    assert row["object"] == "obj01" and row["true_mass"] == pytest.approx(specs["block"].true_mass)
    assert row["code"] == "ok" and row["W"] == pytest.approx(specs["block"].true_mass, rel=0.1)
    assert all(np.isfinite(row[f]) for f in ("D1", "D2", "D3", "SOS", "AOS"))


def test_openended_teaches_and_recognises_user_objects(specs):
    from recoglib.openended import OpenEndedRecogniser, SpinImageParams, describe_view, render_scene_views, scene_plans

    names = ["can", "mug", "ball", "cereal"]
    plans = scene_plans(names, n_scenes=2, n_four=2, n_unknown=0, seed=3, objects=USER_MESH_CATALOGUE)
    views = render_scene_views(plans, objects=USER_MESH_CATALOGUE)
    labelled = [v for v in views.views if v.label != "unknown"]
    assert {v.label for v in labelled} >= {"can", "mug"}
    learner = OpenEndedRecogniser()
    first = {}
    for v in labelled:
        first.setdefault(v.object, v)
    described = {n: describe_view(v.points, SpinImageParams(), v.viewpoint) for n, v in first.items()}
    for n, v in first.items():
        learner.teach(described[n], v.label)
    answers = [learner.recognise(described[n]).label for n in first]
    assert sum(a == v.label for a, v in zip(answers, first.values())) >= len(first) - 1  # its own taught views
    with pytest.raises(ValueError, match="object 'teapot_9' is not in openended_restaurant.toml nor among"):
        scene_plans(["teapot_9", *names], 1, 1, n_unknown=0, objects=USER_MESH_CATALOGUE)


def test_cues_trains_with_and_evaluates_user_meshes(specs):
    from recoglib.cues import (
        CategoriserParams,
        CueObject,
        ViewParams,
        evaluate_meshes,
        fit_categoriser,
        load_cue_catalogue,
    )

    objects = {o.name: o for o in load_cue_catalogue()}
    params = CategoriserParams(
        cues=("HoG", "FPFH"),
        words=(("HoG", 20), ("FPFH", 20)),
        pyramid_levels=1,
        C_grid=(10.0,),
        views=ViewParams(n_views=4),
    )
    pick = lambda *names: [objects[n] for n in names]  # noqa: E731
    ball = CueObject(specs["ball"], "ball", 0)  # a user's mesh among the training objects
    model = fit_categoriser(
        [*pick("ball_00", "bottle_00"), ball],
        pick("ball_02", "bottle_02"),
        pick("ball_03", "bottle_03"),
        pick("tube_00"),
        params=params,
    )
    assert list(model.classes_) == ["ball", "bottle"]
    table = evaluate_meshes(model, USER_MESH_CATALOGUE, views=params.views)
    assert list(table.columns) == [
        "object",
        "file",
        "true category",
        "predicted",
        "views right",
        "views",
        "share right",
    ]
    assert list(table["object"]) == list(specs) and (table["views"] == 4).all()
    row = table.set_index("object").loc["ball"]
    assert row["file"] == "ball.ply" and row["views right"] >= 3  # seen in training
    assert table.set_index("object").loc["mug", "views right"] == 0  # a category never taught
    assert table.set_index("object").loc["screwdriver", "file"] == "screwdriver.obj"


def test_tasknet_transfers_a_database_grasp_to_a_user_object(specs):
    from recoglib.tasknet import (
        GraspModel,
        box_decomposition,
        cases,
        choose_grasp,
        execute_choice,
        load_grasps,
        selected_network,
        surface_samples,
        transfer_candidates,
    )

    grasps, _ = load_grasps()
    net, disc = selected_network(cases(grasps))
    spec = specs["mug"]  # a user's mug, never in the grasp database
    lo, hi = np.asarray(spec.local_bounds)
    boxes = box_decomposition(surface_samples(spec.geometry, seed=0) - (lo + hi) / 2)
    model = GraspModel(spec, "mug", 0, 1.0, tuple(float(e) for e in spec.extents), tuple(boxes), None, None)
    cands = transfer_candidates(grasps, "mug")
    row = cands.iloc[choose_grasp(net, disc, cands, "mug", "pouring")]
    out = execute_choice(model, row, float(max(spec.extents)))
    assert out["category"] == "mug" and out["face"] == row["face"]  # the database grasp, scaled to the mug
    assert out["lifted"], out["reason"]  # the database's pouring grasp holds the user's mug
