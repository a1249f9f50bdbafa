"""Object specs, cached files, textures, pybullet bodies and catalogues."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pybullet as pb
import pytest

from recoglib.cache import CacheWarning
from recoglib.paths import DATA_DIR
from recoglib.sim import objects as O
from recoglib.sim.textures import TextureSpec, render_texture, renderer_texture, texture_path

DEMO = DATA_DIR / "catalogues" / "rig_demo.toml"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A private, empty cache folder."""
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture
def world():
    """A DIRECT pybullet world with gravity and a ground plane at z = 0."""
    cid = pb.connect(pb.DIRECT)
    pb.setGravity(0, 0, -9.81, physicsClientId=cid)
    pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
    yield cid
    pb.disconnect(cid)


def settle(cid, steps=480):
    for _ in range(steps):
        pb.stepSimulation(physicsClientId=cid)


MUG = O.MeshSpec.of("mug", seed=2)


# ----------------------------------------------------------------------------------------------
# specs
# ----------------------------------------------------------------------------------------------


def test_primitive_physics_from_density():
    box = O.ObjectSpec("b", "box", (0.1, 0.06, 0.04), density=700)
    assert box.volume == pytest.approx(0.1 * 0.06 * 0.04)
    assert box.true_mass == pytest.approx(0.1 * 0.06 * 0.04 * 700)
    np.testing.assert_allclose(box.extents, [0.1, 0.06, 0.04])
    np.testing.assert_allclose(box.local_bounds, [[-0.05, -0.03, -0.02], [0.05, 0.03, 0.02]])
    m = box.true_mass
    np.testing.assert_allclose(
        box.inertia_diagonal, m / 12 * np.array([0.06**2 + 0.04**2, 0.1**2 + 0.04**2, 0.1**2 + 0.06**2])
    )
    cyl = O.ObjectSpec("c", "cylinder", (0.03, 0.12), mass=0.5)
    assert cyl.true_mass == 0.5  # explicit mass wins over density
    np.testing.assert_allclose(cyl.inertia_diagonal, [0.5 * (3 * 0.03**2 + 0.12**2) / 12] * 2 + [0.5 * 0.03**2 / 2])
    sph = O.ObjectSpec("s", "sphere", (0.04,))
    assert sph.volume == pytest.approx(4 / 3 * math.pi * 0.04**3)
    np.testing.assert_allclose(sph.extents, 0.08)
    # the visual meshes agree with the closed forms
    for spec in (box, cyl, sph):
        assert spec.geometry.volume == pytest.approx(spec.volume, rel=0.01)
        np.testing.assert_allclose(spec.geometry.extents, spec.extents, rtol=1e-9)


def test_mesh_spec_physics_and_hashing():
    mug = O.ObjectSpec("mug", "mesh", mesh=MUG, material="ceramic", density=O.MATERIALS["ceramic"])
    assert mug.volume == pytest.approx(MUG.resolve().volume)
    assert 0.15 < mug.true_mass < 0.45  # a ceramic mug
    assert mug.local_bounds[0, 2] == pytest.approx(0.0, abs=1e-9)
    assert np.all(mug.inertia_diagonal > 0)
    # params given in any order, as a dict or pairs, make the same (hashable) spec
    a = O.MeshSpec("bottle", {"height": 0.2, "radius": 0.03}, seed=1)
    b = O.MeshSpec("bottle", (("radius", 0.03), ("height", 0.2)), seed=1)
    assert a == b and hash(a) == hash(b) and a.key() == b.key()
    assert O.MeshSpec("bottle", {"height": 0.2}, seed=2).key() != O.MeshSpec("bottle", {"height": 0.2}, seed=1).key()
    # seeds do not matter to generators that take none
    assert O.MeshSpec.of("box", seed=1, size=(1, 1, 1)).key() == O.MeshSpec.of("box", seed=2, size=(1, 1, 1)).key()
    assert {O.ObjectSpec("x", "mesh", mesh=a): 1}[O.ObjectSpec("x", "mesh", mesh=b)] == 1


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(shape="box", size=(0.1, -0.2, 0.3)), r"box dimensions must be positive, got \(0.1, -0.2, 0.3\)"),
        (dict(shape="box", size=(0.1, 0.2)), "size of a box must be"),
        (dict(shape="sphere", size=(0.1, 0.2)), "size of a sphere must be"),
        (dict(shape="cone", size=(0.1,)), "shape must be one of"),
        (dict(shape="box", size=(0.1, 0.1, 0.1), mass=0.0), "mass must be positive, got 0.0"),
        (dict(shape="box", size=(0.1, 0.1, 0.1), density=-5), "density must be positive"),
        (dict(shape="box", size=(0.1, 0.1, 0.1), color=(1.2, 0, 0, 1)), "color must be RGBA"),
        (dict(shape="box", size=(0.1, 0.1, 0.1), friction=-1), "friction must be non-negative"),
        (dict(shape="mesh", size=(0.1,), mesh=MUG), "size must be None"),
        (dict(shape="mesh"), "needs a MeshSpec"),
        (dict(shape="box", size=(0.1, 0.1, 0.1), mesh=MUG), "mesh must be None"),
        (dict(shape="mesh", mesh=O.MeshSpec.of("mug", handle_colour=1)), "unknown parameter"),
    ],
)
def test_bad_specs_raise(kwargs, message):
    with pytest.raises(ValueError, match=message):
        O.ObjectSpec("thing", **kwargs)


def test_bad_mesh_and_texture_specs_raise():
    with pytest.raises(ValueError, match="unknown mesh generator 'jug'"):
        O.MeshSpec("jug")
    with pytest.raises(ValueError, match="seed"):
        O.MeshSpec("mug", {"seed": 3})
    with pytest.raises(ValueError, match="unknown texture kind"):
        TextureSpec("plaid", ((1, 1, 1),))
    with pytest.raises(ValueError, match="needs at least 2 colours"):
        TextureSpec("stripes", ((1, 1, 1),))
    with pytest.raises(ValueError, match=r"RGB.*\(1.5, 0.0, 0.0\)"):
        TextureSpec("solid", ((1.5, 0.0, 0.0),))
    with pytest.raises(ValueError, match="power of two"):
        TextureSpec("solid", ((1, 1, 1),), size=100)


# ----------------------------------------------------------------------------------------------
# cached files
# ----------------------------------------------------------------------------------------------


def test_cached_obj_files_are_rebuilt_identically(cache):
    spec = O.ObjectSpec("mug", "mesh", mesh=MUG)
    vis, col = O.visual_obj_path(spec), O.collision_obj_path(spec)
    assert vis.parent == cache / "meshes" and spec.key() in vis.name
    first_vis, first_col = vis.read_bytes(), col.read_bytes()
    vis.unlink()
    col.unlink()
    O._resolve.cache_clear()  # regenerate the mesh itself, not only the file
    O._geometry.cache_clear()
    assert O.visual_obj_path(spec).read_bytes() == first_vis
    assert O.collision_obj_path(spec).read_bytes() == first_col
    # the collision file holds the convex pieces, one group each
    assert first_col.decode().count("\no hull_") == len(MUG.resolve().hull_points()) > 1
    assert not list((cache / "meshes").glob("*.tmp"))


def test_textures_are_seeded_and_cached(cache):
    spec = TextureSpec("label", ((0.2, 0.5, 0.2), (0.95, 0.95, 0.9), (0.1, 0.1, 0.1)), scale=6)
    a, b, c = render_texture(spec, seed=1), render_texture(spec, seed=1), render_texture(spec, seed=2)
    assert a.shape == (256, 256, 3) and a.dtype == np.uint8
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    p1 = texture_path(spec, seed=1)
    data = p1.read_bytes()
    p1.unlink()
    assert texture_path(spec, seed=1).read_bytes() == data
    assert texture_path(spec, seed=2) != p1
    # a spec's own seed overrides the caller's
    own = TextureSpec("noise", ((1, 0.5, 0), (0.5, 0.2, 0)), seed=9)
    np.testing.assert_array_equal(render_texture(own, seed=1), render_texture(own, seed=2))
    for kind, cols in [("solid", 1), ("stripes", 2), ("checker", 2), ("marble", 2), ("dots", 3)]:
        img = render_texture(TextureSpec(kind, ((0.9, 0.9, 0.9), (0.1, 0.2, 0.7), (0.8, 0.1, 0.1))[:cols]), seed=0)
        assert (img.std() > 5) == (kind != "solid")


def test_the_renderers_texture_copy_has_the_pngs_pixels_and_follows_it(cache, world):
    spec = TextureSpec("marble", ((0.8, 0.8, 0.75), (0.3, 0.3, 0.35)), size=64)
    png = texture_path(spec, seed=3)
    bmp = renderer_texture(png)
    assert bmp.suffix == ".bmp" and bmp.parent == png.parent
    np.testing.assert_array_equal(cv2.imread(str(bmp)), cv2.imread(str(png)))
    # pybullet reads the same pixels from both: a textured box rendered with each
    renders = []
    for path in (png, bmp):
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[0.1] * 3, physicsClientId=world)
        body = pb.createMultiBody(0, -1, vis, basePosition=(0, 0, 0.5), physicsClientId=world)
        tid = pb.loadTexture(str(path), physicsClientId=world)
        pb.changeVisualShape(body, -1, textureUniqueId=tid, physicsClientId=world)
        view = pb.computeViewMatrix((0.4, 0.3, 0.8), (0, 0, 0.5), (0, 0, 1))
        proj = pb.computeProjectionMatrixFOV(50, 4 / 3, 0.1, 2)
        renders.append(np.asarray(pb.getCameraImage(80, 60, view, proj, physicsClientId=world)[2]))
        pb.removeBody(body, physicsClientId=world)
    np.testing.assert_array_equal(*renders)
    # the PNG is the file of record: an edited PNG gets a new copy
    other = render_texture(TextureSpec("checker", ((1, 1, 1), (0, 0, 0)), size=64))
    cv2.imwrite(str(png), cv2.cvtColor(other, cv2.COLOR_RGB2BGR))
    with pytest.warns(CacheWarning, match="made from other parameters or source files"):
        again = renderer_texture(png)
    np.testing.assert_array_equal(cv2.imread(str(again))[..., ::-1], other)
    with pytest.raises(ValueError, match="png must be a texture's .png file"):
        renderer_texture(bmp)


# ----------------------------------------------------------------------------------------------
# pybullet bodies
# ----------------------------------------------------------------------------------------------


SPECS = [
    O.ObjectSpec("box", "box", (0.1, 0.06, 0.04), density=700),
    O.ObjectSpec("cyl", "cylinder", (0.03, 0.12)),
    O.ObjectSpec("ball", "sphere", (0.04,), rolling_friction=0.01),
    O.ObjectSpec("mug", "mesh", mesh=MUG, density=2300),
    O.ObjectSpec("bowl", "mesh", mesh=O.MeshSpec.of("bowl", seed=1), density=2300),
    O.ObjectSpec("rbox", "mesh", mesh=O.MeshSpec.of("rounded_box", size=(0.08, 0.05, 0.05), radius=0.008)),
]


def test_spawned_bodies_have_mass_inertia_and_rest_at_height(cache, world):
    bodies = [O.spawn_on(world, s, 0.0, (0.3 * k, 0.0), yaw_rad=0.4) for k, s in enumerate(SPECS)]
    for s, b in zip(SPECS, bodies):
        info = pb.getDynamicsInfo(b, -1, physicsClientId=world)
        assert info[0] == pytest.approx(s.true_mass, rel=1e-9)
        np.testing.assert_allclose(info[2], s.inertia_diagonal, rtol=1e-6)
        np.testing.assert_allclose(info[3], s.center_of_mass, atol=1e-9)
        assert info[1] == pytest.approx(s.friction)
    settle(world)
    for s, b in zip(SPECS, bodies):
        pos, q = O.object_pose(world, b)
        expected_z = -s.local_bounds[0, 2]
        assert pos[2] == pytest.approx(expected_z, abs=0.001), s.name
        tilt = 2 * math.degrees(math.asin(min(1.0, float(np.linalg.norm(q[:2])))))
        assert tilt < 0.5, s.name
        yaw = 2 * math.atan2(q[2], q[3])
        if s.shape != "sphere":
            assert yaw == pytest.approx(0.4, abs=0.01), s.name


def test_spawn_on_a_raised_support(cache, world):
    top = 0.3
    pb.createMultiBody(
        0,
        pb.createCollisionShape(pb.GEOM_BOX, halfExtents=(0.5, 0.5, top / 2), physicsClientId=world),
        basePosition=(2.0, 0.0, top / 2),
        physicsClientId=world,
    )
    spec = O.ObjectSpec("mug", "mesh", mesh=MUG, density=2300)
    body = O.spawn_on(world, spec, top, (2.0, 0.1))
    settle(world, 300)
    pos, _ = O.object_pose(world, body)
    assert pos[2] == pytest.approx(top, abs=0.001)
    np.testing.assert_allclose(pos[:2], (2.0, 0.1), atol=0.002)


def test_object_pose_inverts_the_inertial_offset(cache, world):
    # a statuette with a markedly asymmetric inertia gets a rotated inertial frame
    spec = O.ObjectSpec("dog", "mesh", mesh=O.MeshSpec.of("animal", seed=0))
    assert spec.inertia_orientation != (0.0, 0.0, 0.0, 1.0)
    q0 = pb.getQuaternionFromEuler((0.1, -0.2, 0.7))
    body = O.spawn(world, spec, (0.5, -0.3, 1.0), q0)
    pos, q = O.object_pose(world, body)
    np.testing.assert_allclose(pos, (0.5, -0.3, 1.0), atol=1e-9)
    assert abs(float(np.dot(q, q0))) == pytest.approx(1.0, abs=1e-6)
    com, _ = pb.getBasePositionAndOrientation(body, physicsClientId=world)
    R = np.asarray(pb.getMatrixFromQuaternion(q0)).reshape(3, 3)
    np.testing.assert_allclose(com, np.array([0.5, -0.3, 1.0]) + R @ spec.center_of_mass, atol=1e-9)


def test_textures_reach_the_rendered_image(cache, world):
    plain = O.ObjectSpec("cube", "box", (0.1, 0.1, 0.1), color=(0.9, 0.9, 0.9, 1.0))
    checker = O.ObjectSpec(
        "cube", "box", (0.1, 0.1, 0.1), texture=TextureSpec("checker", ((1, 1, 1), (0, 0, 0)), scale=4)
    )

    def render(spec):
        body = O.spawn(world, spec, (0.0, 0.0, 0.05))
        view = pb.computeViewMatrix((0.25, -0.25, 0.25), (0, 0, 0.05), (0, 0, 1))
        proj = pb.computeProjectionMatrixFOV(40, 1, 0.01, 2)
        _, _, rgb, _, seg = pb.getCameraImage(64, 64, view, proj, renderer=pb.ER_TINY_RENDERER, physicsClientId=world)
        pb.removeBody(body, physicsClientId=world)
        rgb = np.asarray(rgb, np.uint8).reshape(64, 64, 4)[..., :3]
        mask = np.asarray(seg).reshape(64, 64) == body
        return rgb[mask].astype(float)

    a, b = render(plain), render(checker)
    assert len(a) > 200 and len(b) > 200
    # shading alone never makes the light grey cube dark; the checker's black squares do
    assert np.mean(a.mean(axis=1) < 60) == 0.0
    assert np.mean(b.mean(axis=1) < 60) > 0.2
    # the body that first carried the texture is gone, so its id is not trusted: loaded again, same entry
    # (the world may hold other tests' textures: it can have the id of a world they disconnected)
    loaded = dict(O._TEXTURES[world])
    render(checker)
    assert O._TEXTURES[world].keys() == loaded.keys()
    # while that body lives, the same texture spawned again reuses the loaded one
    first = O.spawn(world, checker, (0.3, 0.0, 0.05))
    loaded = dict(O._TEXTURES[world])
    O.spawn(world, checker, (0.6, 0.0, 0.05))
    assert O._TEXTURES[world] == loaded and first >= 0


def test_spawn_rejects_bad_input(world):
    spec = SPECS[0]
    with pytest.raises(ValueError, match="position must be 3 finite numbers"):
        O.spawn(world, spec, (0.0, 0.0))
    with pytest.raises(ValueError, match="non-zero quaternion"):
        O.spawn(world, spec, (0, 0, 0), (0, 0, 0, 0))
    with pytest.raises(ValueError, match="xy must be 2 finite numbers"):
        O.spawn_on(world, spec, 0.0, (0.0, np.nan))
    with pytest.raises(ValueError, match="takes an ObjectSpec"):
        O.spawn_on(world, {"shape": "box"}, 0.0, (0.0, 0.0))


# ----------------------------------------------------------------------------------------------
# catalogues and category instances
# ----------------------------------------------------------------------------------------------


def test_demo_catalogue_loads():
    cat = O.load_object_catalogue(DEMO)
    shapes = {s.shape for s in cat.values()}
    assert shapes == {"box", "cylinder", "sphere", "mesh"}
    assert {"bottle", "mug"} <= set(cat)
    assert cat["mug"].mesh.generator == "mug" and cat["mug"].density == O.MATERIALS["ceramic"]
    assert cat["red_box"].size == (0.10, 0.06, 0.05)
    assert cat["bottle"].texture is not None and cat["bottle"].texture.kind == "label"
    for name, spec in cat.items():
        assert spec.name == name and 0.01 < spec.true_mass < 1.0
        again = O.spec_from_dict(name, spec.to_dict())
        assert again == spec


@pytest.mark.parametrize(
    "entry, field",
    [
        ('shape = "box"\nsize = [0.1, -0.2, 0.3]', "size"),
        ('shape = "box"\nsize = [0.1, 0.2, 0.3]\ncolour = [1, 0, 0]', "colour"),
        ('shape = "box"\nsize = [0.1, 0.2, 0.3]\nmass = -1', "mass"),
        ('shape = "mesh"\nmesh = { generator = "jug" }', "mesh"),
        ('shape = "mesh"\nmesh = { generator = "mug", params = { height = -1 } }', "mesh"),
        ('shape = "box"\nsize = [0.1, 0.2, 0.3]\nmaterial = "unobtainium"', "material"),
        ('shape = "box"\nsize = [0.1, 0.2, 0.3]\ntexture = { kind = "plaid", colors = [[1, 1, 1]] }', "texture"),
        ("size = [0.1, 0.2, 0.3]", "shape"),
    ],
)
def test_catalogue_rejects_a_bad_entry_naming_it(tmp_path, entry, field):
    path = tmp_path / "cat.toml"
    path.write_text(f'[good]\nshape = "sphere"\nsize = [0.03]\n\n[broken_thing]\n{entry}\n')
    with pytest.raises(ValueError) as exc:
        O.load_object_catalogue(path)
    msg = str(exc.value)
    assert "cat.toml" in msg and "'broken_thing'" in msg and field in msg


def test_catalogue_file_errors(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        O.load_object_catalogue(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("[x\nshape = 1")
    with pytest.raises(ValueError, match="not valid TOML"):
        O.load_object_catalogue(tmp_path / "bad.toml")


def test_category_instances_are_deterministic_and_varied():
    a = O.category_instance("restaurant", "Mug", 3, seed=1)
    b = O.category_instance("restaurant", "Mug", 3, seed=1)
    assert a == b
    others = {O.category_instance("restaurant", "Mug", k, seed=1).mesh for k in range(5)}
    assert len(others) == 5
    specs = O.category_instances("household", 1, seed=0)
    assert len(specs) == 14 and len({s.category for s in specs}) == 14
    for s in specs + O.category_instances("restaurant", 1, seed=0):
        assert s.geometry.is_watertight
        assert 0.01 < s.true_mass < 2.0, (s.name, s.true_mass)
    with pytest.raises(ValueError, match="unknown category 'Jug'"):
        O.category_instance("restaurant", "Jug", 0)
    with pytest.raises(ValueError, match="unknown category set"):
        O.category_instances("office", 2)


def test_concave_collision_keeps_the_opening(cache, world):
    spec = O.ObjectSpec("mug", "mesh", mesh=MUG, density=2300)
    body = O.spawn(world, spec, (1.0, 1.0, 0.0))
    top = spec.local_bounds[1, 2]
    # straight down the middle: through the opening onto the inside of the bottom
    hit = pb.rayTest((1.0, 1.0, top + 0.05), (1.0, 1.0, -0.05), physicsClientId=world)[0]
    assert hit[0] == body
    assert hit[3][2] < 0.02  # well below the rim, on the cup's floor
    # through the handle's hole (between the cup wall and the handle, at mid height): no hit
    mesh = MUG.resolve()
    cup = mesh.vertices[np.unique(mesh.faces[mesh.parts == 0])]
    handle = mesh.vertices[np.unique(mesh.faces[mesh.parts == 1])]
    z = 0.5 * (handle[:, 2].min() + handle[:, 2].max())
    wall_x = cup[np.abs(cup[:, 2] - z) < 0.004][:, 0].max()
    band = handle[(np.abs(handle[:, 2] - z) < 0.003) & (handle[:, 0] > wall_x + 0.002)]
    inner_x = band[:, 0].min()
    assert inner_x - wall_x > 0.01  # the hole is there in the mesh
    x = 1.0 + 0.5 * (wall_x + inner_x)
    assert pb.rayTest((x, 0.9, z), (x, 1.1, z), physicsClientId=world)[0][0] == -1
    # and the handle itself is solid: a ray through it, just beyond the hole, hits
    x_handle = 1.0 + inner_x + 0.002
    assert pb.rayTest((x_handle, 0.9, z), (x_handle, 1.1, z), physicsClientId=world)[0][0] == body


def test_a_body_id_that_does_not_exist_is_reported_as_such(world):
    from recoglib.sim.grasp import geometry_from_body

    with pytest.raises(ValueError, match=r"body 999 does not exist in this world"):
        O.object_pose(world, 999)
    with pytest.raises(ValueError, match=r"body 999 does not exist"):
        geometry_from_body(world, 999)
