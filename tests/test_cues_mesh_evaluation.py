"""A user's meshes judged by chapter 8's own categoriser, in its sensed world (recoglib.cues.mesh_evaluation)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from recoglib.cues import (
    DESCRIPTORS,
    SENSED_VIEWS,
    SENSED_WORLD,
    ProtocolParams,
    ViewParams,
    evaluate_meshes,
    load_encodings,
    method_name,
    setup_views,
    split_objects,
    table2_name,
    user_mesh_evaluation,
    world_categoriser,
    world_encodings,
)
from recoglib.cues import mesh_evaluation as me
from recoglib.cues.mesh_evaluation import LIVE_USER_MESHES, MESH_EVALUATION_COLUMNS
from recoglib.results import load_results
from recoglib.sim.user_meshes import USER_MESH_CATALOGUE, USER_MESHES

CUES = ("HoG", "FPFH")  # two of the four cues: a quicker fit than the chapter's


@pytest.fixture(scope="module")
def encodings():
    return load_encodings(world=SENSED_WORLD)


@pytest.fixture(scope="module")
def model(encodings):
    return world_categoriser(SENSED_WORLD, CUES, "product", encodings)


def _setup50(encodings):
    """Repetition 0's Setup-50 test views, in the stored predictions' order."""
    objects = list(encodings.objects)
    names = sorted(o.name for o in objects)
    split = split_objects(objects, encodings.repetition, ProtocolParams())
    return [(n, k) for n in split.test for k in setup_views(4, encodings.repetition, names.index(n))]


def test_the_world_categoriser_is_the_protocols_integration(encodings, model):
    assert list(model.classes_) == sorted({o.category for o in encodings.objects}) and len(model.classes_) == 14
    assert model.threshold_ == 0.0 and tuple(model.cues) == CUES and model.rule == "product"
    samples = _setup50(encodings)
    said = model.predict(np.hstack([encodings.histograms(c, samples) for c in CUES]))
    stored = load_results(table2_name("cues_predictions", SENSED_WORLD))
    stored = stored[(stored["repetition"] == 0) & (stored["method"] == method_name(CUES, "product"))]
    category = {o.name: o.category for o in encodings.objects}
    assert stored["true"].tolist() == [category[n] for n, _ in samples]
    # the protocol's own fit differs only in the training views a failed cue leaves out
    agree = float(np.mean(said == stored["predicted"].to_numpy()))
    assert agree > 0.97, agree


def test_the_shipped_catalogue_in_the_sensed_world(encodings, model, monkeypatch):
    seen = []
    real = me.object_views

    def spy(obj, params):
        seen.append(params)
        return real(obj, params)

    monkeypatch.setattr(me, "object_views", spy)
    # chapter 8's two live meshes (their views cached for both; the six are stored)
    user, tests = user_mesh_evaluation(
        USER_MESH_CATALOGUE, encodings=encodings, cues=CUES, categoriser=model, only=LIVE_USER_MESHES
    )
    assert len(seen) == 2 and all(p == SENSED_VIEWS for p in seen)  # the stereo head on the wood table
    assert list(user.columns) == list(MESH_EVALUATION_COLUMNS) == list(tests.columns)
    assert list(user["object"]) == ["screwdriver", "ball"]  # in the catalogue's order
    assert (user["views"] == 16).all() and user.loc[0, "file"] == "screwdriver.obj"
    assert set(user["true category"]) == {"ball", "screwdriver"}
    # the yardstick: repetition 0's test objects of the five categories of all six meshes, 16 stored views each
    categories = {o.category for o in me.mesh_objects(USER_MESH_CATALOGUE)}
    assert categories == {"ball", "box", "can", "mug", "screwdriver"}
    split = split_objects(list(encodings.objects), 0)
    assert set(tests["object"]) == {n for n in split.test if n.rsplit("_", 1)[0] in categories}
    assert len(tests) == 20 and (tests["views"] == 16).all() and (tests["file"] == "-").all()
    assert not set(tests["object"]) & set(split.train)
    # a categoriser that names most test views right names the textured meshes better than chance
    assert tests["views right"].sum() > 0.6 * tests["views"].sum()
    assert user["views right"].sum() > 0.3 * user["views"].sum()
    # the categoriser given is the one it fits itself
    again = user_mesh_evaluation(
        {"ball": me.mesh_objects(USER_MESH_CATALOGUE)[4].spec}, cues=CUES, encodings=encodings
    )[0]
    assert again.equals(user.iloc[[1]].reset_index(drop=True))


def test_an_unknown_world_is_refused(model):
    with pytest.raises(ValueError, match=r"world must be one of \('v1', 'v2', 'v2_stereo'\), got 'v3'"):
        user_mesh_evaluation(USER_MESH_CATALOGUE, world="v3")
    with pytest.raises(ValueError, match="world must be one of"):
        world_categoriser("v3")
    with pytest.raises(ValueError, match="world must be one of"):
        world_encodings("stereo")
    with pytest.raises(ValueError, match="world must be one of"):
        evaluate_meshes(model, USER_MESH_CATALOGUE, world="v3")
    with pytest.raises(ValueError, match="give views or world, not both"):
        evaluate_meshes(model, USER_MESH_CATALOGUE, views=ViewParams(n_views=2), world="v1")


def test_a_catalogue_path_climbing_out_of_its_folder_is_refused(tmp_path, model):
    shutil.copytree(USER_MESHES, tmp_path / "meshes")
    cat = tmp_path / "meshes" / "sub" / "mine.toml"
    cat.parent.mkdir()
    cat.write_text('[can]\nshape = "mesh"\ncategory = "can"\nmesh = { file = "../can.obj" }\n')
    with pytest.raises(ValueError, match=r"mine.toml: object 'can': mesh file '../can.obj' resolves to .* outside"):
        user_mesh_evaluation(cat)  # refused before any encoding is read
    with pytest.raises(ValueError, match="outside"):
        evaluate_meshes(model, cat)


def test_bad_cues_rule_encodings_or_categoriser_are_refused(encodings, model):
    with pytest.raises(ValueError, match="cues must be distinct names of"):
        world_categoriser(cues=("SIFT", "SIFT"), encodings=encodings)
    with pytest.raises(ValueError, match="cues must be distinct names of"):
        world_categoriser(cues=("colour",), encodings=encodings)
    with pytest.raises(TypeError, match="cues must be a sequence"):
        world_categoriser(cues="HoG", encodings=encodings)
    with pytest.raises(ValueError, match="rule must be one of"):
        world_categoriser(rule="mean", encodings=encodings)
    with pytest.raises(ValueError, match="encodings must be those of world 'v1'"):
        world_categoriser("v1", encodings=encodings)
    with pytest.raises(TypeError, match="encodings must be a recoglib.cues.Encodings"):
        world_categoriser(encodings={"SIFT": 1})
    with pytest.raises(ValueError, match=r"categoriser integrates \('HoG', 'FPFH'\) by the product rule"):
        user_mesh_evaluation(USER_MESH_CATALOGUE, encodings=encodings, categoriser=model)  # default: four cues
    assert DESCRIPTORS != CUES


def test_without_stored_encodings_they_are_computed_as_the_reproduce_run_does(tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_RESULTS", str(tmp_path))
    calls = []
    monkeypatch.setattr(me, "database", lambda world: calls.append(("database", world)) or {"db": world})
    monkeypatch.setattr(me, "encode_repetition", lambda db, rep, params: calls.append(("encode", db, rep)) or "enc")
    assert world_encodings("v2") == "enc"
    assert calls == [("database", "v2"), ("encode", {"db": "v2"}, 0)]


def test_the_live_subsets_are_seeded_draws_and_the_stored_tables_cover_them():
    """Chapter 8's live meshes and held-out objects are the seed-0 draws their docstrings give, and
    the stored tables (python -m recoglib.cues.reproduce --meshes-only) hold one row of each object."""
    from recoglib import rng
    from recoglib.cues import HELDOUT_NAME, LIVE_HELDOUT, LIVE_USER_MESHES, USER_MESHES_NAME, cue_objects

    meshes = [o.name for o in me.mesh_objects(USER_MESH_CATALOGUE)]
    heldout = [o.name for o in cue_objects("heldout", instances=2)]
    assert LIVE_USER_MESHES == tuple(sorted(rng(0).choice(meshes, 2, replace=False).tolist()))
    assert LIVE_HELDOUT == tuple(sorted(rng(0).choice(heldout, 4, replace=False).tolist()))
    user, held = load_results(USER_MESHES_NAME), load_results(HELDOUT_NAME)
    assert user["object"].tolist() == meshes and (user["views"] == SENSED_VIEWS.n_views).all()
    assert held["object"].tolist() == heldout and (held["views"] == me.HELDOUT_VIEWS).all()
    assert list(user.columns) == list(held.columns) == list(MESH_EVALUATION_COLUMNS)


def test_only_names_objects_of_the_source(encodings, model):
    with pytest.raises(ValueError, match="only must name meshes of the source"):
        user_mesh_evaluation(USER_MESH_CATALOGUE, cues=CUES, encodings=encodings, categoriser=model, only=["teapot"])
    with pytest.raises(ValueError, match="only must name held-out objects"):
        me.heldout_evaluation(model, only=["teapot_00"])
    with pytest.raises(ValueError, match="only must name held-out objects"):
        me.heldout_evaluation(model, only=[])
