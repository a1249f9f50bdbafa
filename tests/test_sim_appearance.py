from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from recoglib.cues import cue_objects, load_cue_catalogue, view_keys
from recoglib.openended.views import _key, load_openended_catalogue, scene_plans
from recoglib.sim import WORLD_HELDOUT, WORLD_V1, WORLD_V2, ObjectWorld, shapes, world_instance
from recoglib.sim.appearance import (
    APPEARANCE,
    SURFACES,
    TEXTURE_SIZE,
    camera_pixels_per_mm,
    draw_look,
    load_appearance,
    texels_per_mm,
)
from recoglib.sim.generators import GENERATORS
from recoglib.sim.objects import category_instance
from recoglib.sim.textures import TextureSpec, render_texture

ALL_SETS = {"restaurant": shapes.RESTAURANT, "household": shapes.HOUSEHOLD}


def test_every_category_has_a_model_with_a_reason():
    generators = {g for cats in ALL_SETS.values() for g in cats.values()}
    assert generators <= set(APPEARANCE)
    for gen, model in APPEARANCE.items():
        assert model.reason.endswith(".") and len(model.reason.split()) >= 10, gen
        assert model.looks and model.heldout and model.base and model.ink
        for look in model.looks + model.heldout:
            assert look.surface in SURFACES
        # the held-out looks are looks v2 never draws
        assert {lk.surface for lk in model.heldout}.isdisjoint({lk.surface for lk in model.looks}), gen


def test_categories_overlap_where_real_ones_do():
    surfaces = {g: {lk.surface for lk in m.looks} for g, m in APPEARANCE.items()}
    for g in ("bottle", "can", "carton", "tube", "tissue_box"):
        assert "print" in surfaces[g]
    orange = np.array([0.95, 0.55, 0.1])
    for g in ("ball", "citrus", "root_vegetable"):
        assert min(np.abs(np.array(c) - orange).max() for c in APPEARANCE[g].base) < 0.2, g


def test_seeded_textures_are_identical_and_seeds_differ():
    for gen in ("can", "citrus", "car", "toilet_roll"):
        tex, colour, material = draw_look(gen, 11)
        assert draw_look(gen, 11) == (tex, colour, material)
        a, b = render_texture(tex), render_texture(tex)
        assert a.shape == (TEXTURE_SIZE, TEXTURE_SIZE, 3) and np.array_equal(a, b)
        other = render_texture(draw_look(gen, 12)[0])
        assert not np.array_equal(a, other)
    # a spec written out and read back names the same image
    assert TextureSpec.from_dict(tex.to_dict()).key() == tex.key()


def test_part_colours_reach_their_parts():
    spec = world_instance(WORLD_V2, "household", "car", 2, seed=12)
    mesh = spec.mesh.resolve()
    img = render_texture(spec.texture)
    tyre = shapes.PART_ROLES_ORDER.index("tyre")
    tyre_colour = np.array(spec.texture.colors[tyre])
    wheel = np.unique(mesh.faces[mesh.parts == 2])
    u, v = mesh.uv[wheel].mean(axis=0)
    assert v < shapes.BODY_V0
    px = img[int((1 - v) * TEXTURE_SIZE), int(u * TEXTURE_SIZE)] / 255.0
    assert np.abs(px - tyre_colour).max() < 0.08
    assert max(tyre_colour) < 0.2  # tyres are black


def test_v1_is_unchanged():
    assert ObjectWorld() == WORLD_V1
    for cat in ("can", "car"):
        assert world_instance("v1", "household", cat, 3, 12) == category_instance("household", cat, 3, 12)
    assert cue_objects() == load_cue_catalogue()
    # the open-ended chapters' default world is v2 (DEFAULT_WORLD); v1 stays the committed file's objects
    assert load_openended_catalogue() == load_openended_catalogue(WORLD_V2) != load_openended_catalogue(WORLD_V1)
    gens = {w: {e["spec"].mesh.generator for e in load_openended_catalogue(w).values()} for w in ("v1", "v2")}
    assert all(g.startswith("v2_") for g in gens["v2"]) and not any(g.startswith("v2_") for g in gens["v1"])
    # the cache keys of v1's views: pinned (they change only if a v1 object or view changes)
    objs = {o.name: o for o in cue_objects()}
    assert view_keys(objs["bottle_05"])[1] == "8919eb89810bac8a59868d01"
    assert view_keys(objs["car_03"])[1] == "d64fd931ac04fb30ce1ee543"
    cat = load_openended_catalogue(WORLD_V1)
    main = [n for n, e in cat.items() if e["role"] == "main"]
    unknown = [n for n, e in cat.items() if e["role"] == "unknown"]
    # (the open-ended key is the scenes module's content key since the open-ended scenes moved onto recoglib.scenes)
    # (and changed when the camera moved to 0.9-1.1 m, VIEW_DISTANCE_M, and when the fork, knife,
    # plate and bowl took real objects' shapes: an arched fork, a 1 cm knife handle, foot rings,
    # and when the data set took the structured-light camera and the paper's annotation, views version 5,
    # and when the structured-light camera's axial noise became correlated over its 9 px correlation
    # window, a new StructuredLight field the camera's key names)
    plans = scene_plans(main, 100, 41, unknown, 30, seed=0, world=WORLD_V1)
    assert _key(plans, cat) == "25e97ed80536be3f"


def test_a_textured_objects_digest_is_pinned_with_its_png_bytes():
    """object_digest hashes the cached texture PNG's bytes, and a view's cache key (which holds it)
    seeds the view's sensor noise: a change of the PNG encoder (recoglib.sim.mesh.png_bytes' level,
    the same pixels) moves every stored result of a textured object, and fails here first."""
    from recoglib.views import object_digest

    spec = world_instance(WORLD_V2, "household", "car", 2, seed=12)
    assert spec.texture is not None
    assert object_digest(spec) == "20ef63e519e1c4acceb17b2c"


def test_v2_and_heldout_draw_their_own_objects():
    v1 = {o.name: o for o in cue_objects("v1", 1)}
    v2 = {o.name: o for o in cue_objects(WORLD_V2, 1)}
    held = {o.name: o for o in cue_objects(WORLD_HELDOUT, 1)}
    assert set(v1) == set(v2) == set(held)
    for name, o in v2.items():
        assert o.spec.mesh.generator.startswith("v2_")
        assert held[name].spec.mesh.generator.startswith("heldout_")
        assert o.category == v1[name].category and o.instance == v1[name].instance
        gen = shapes.HOUSEHOLD[o.category]
        assert o.spec.texture.kind in {lk.surface for lk in APPEARANCE[gen].looks}
        assert held[name].spec.texture.kind in {lk.surface for lk in APPEARANCE[gen].heldout}
    oe = load_openended_catalogue("v2")
    assert set(oe) == set(load_openended_catalogue())
    assert oe["mug_3"]["role"] == "test" and oe["mug_3"]["spec"].mesh.generator == "v2_mug"
    assert oe["mug_3"]["spec"].name == "mug_3"


def test_v2_ranges_are_wider_and_cite_sources():
    for gen, ranges in shapes.V2_RANGES.items():
        for name, spec in ranges.items():
            old = shapes.CATEGORY_RANGES[gen][name]
            if old[0] not in ("choice", "int"):
                assert spec[0] <= old[0] and spec[1] >= old[1], (gen, name)
    assert any(shapes.V2_RANGES[g] != shapes.CATEGORY_RANGES[g] for g in shapes.V2_RANGES)


def test_textures_resolve_finer_than_the_camera():
    need = camera_pixels_per_mm(0.45)
    assert need == pytest.approx(1.525, abs=0.01)
    for gen in APPEARANCE:
        assert texels_per_mm(GENERATORS[f"v2_{gen}"](seed=0)) > need, gen


def test_bad_input_is_refused(tmp_path):
    with pytest.raises(ValueError, match="world version"):
        ObjectWorld("v3")
    with pytest.raises(ValueError, match="unknown category 'plane'"):
        world_instance("v2", "household", "plane", 0)
    with pytest.raises(ValueError, match="unknown category set"):
        world_instance("v2", "kitchen", "mug", 0)
    with pytest.raises(ValueError, match="instance"):
        world_instance("v2", "household", "mug", -1)
    with pytest.raises(ValueError, match="no appearance model"):
        draw_look("plane", 0)
    with pytest.raises(ValueError, match="instances"):
        cue_objects("v2", 0)
    base = shapes.CATEGORY_RANGES
    with pytest.raises(ValueError, match=r"mug.height must be a range 0 <= low <= high, got \[0.1, -0.2\]"):
        shapes.parse_shape_ranges({"mug": {"height": [0.1, -0.2]}}, base)
    with pytest.raises(ValueError, match="0 <= low <= high"):
        shapes.parse_shape_ranges({"mug": {"height": [-0.1, 0.2]}}, base)
    with pytest.raises(ValueError, match="no parameter 'colour'"):
        shapes.parse_shape_ranges({"mug": {"colour": [0.1, 0.2]}}, base)
    with pytest.raises(ValueError, match="unknown category generator 'plane'"):
        shapes.parse_shape_ranges({"plane": {}}, base)
    with pytest.raises(ValueError, match="int = "):
        shapes.parse_shape_ranges({"fork": {"n_tines": [2, 4]}}, base)
    f = tmp_path / "ranges.toml"
    f.write_text("[mug]\nheight = [0.08, 0.1]\n", encoding="utf-8")
    with pytest.raises(ValueError, match="needs a `source`"):
        shapes.load_shape_ranges(f)
    text = shapes.SHAPE_RANGES_PATH.parent.joinpath("appearance.toml").read_text(encoding="utf-8")
    f = tmp_path / "appearance.toml"
    f.write_text(text.replace('reason = "Mugs are', 'note = "Mugs are'), encoding="utf-8")
    with pytest.raises(ValueError, match=r"\[mug\]: unknown field"):
        load_appearance(f)
    f.write_text(text.replace('surface = "peel"', 'surface = "velvet"'), encoding="utf-8")
    with pytest.raises(ValueError, match="unknown surface 'velvet'"):
        load_appearance(f)
    f.write_text(text.replace('"#f28c28"', '"orange"', 1), encoding="utf-8")
    with pytest.raises(ValueError, match="rrggbb"):
        load_appearance(f)
    with pytest.raises(ValueError, match="not found"):
        load_appearance(tmp_path / "missing.toml")
    with pytest.raises(ValueError, match="at least 7 colours"):
        TextureSpec("glaze", ((0.5, 0.5, 0.5),) * 3)
    with pytest.raises(ValueError, match="distance"):
        camera_pixels_per_mm(-1.0)


def test_a_world_is_a_frozen_value():
    w = ObjectWorld("v2")
    with pytest.raises(dataclasses.FrozenInstanceError):
        w.version = "v1"  # type: ignore[misc]
    assert w.instance("restaurant", "Fork", 1) == world_instance("v2", "restaurant", "Fork", 1)
    assert len(w.instances("restaurant", 1)) == len(shapes.RESTAURANT)
