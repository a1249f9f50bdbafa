"""Meshes: solid integrals against closed forms, topology, OBJ files, generators, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from recoglib.sim import generators as G
from recoglib.sim import mesh as ME
from recoglib.sim import polygons as P
from recoglib.sim import shapes as S
from recoglib.sim.objects import ObjectSpec


def rel(a, b):
    return abs(a - b) / abs(b)


# ----------------------------------------------------------------------------------------------
# volumes and inertias against closed forms
# ----------------------------------------------------------------------------------------------


def test_box_volume_centroid_inertia_exact():
    x, y, z = 0.1, 0.2, 0.3
    m = G.box_mesh((x, y, z)).translated((0.5, -0.2, 1.0))
    assert m.volume == pytest.approx(x * y * z, rel=1e-12)
    assert m.area == pytest.approx(2 * (x * y + y * z + x * z), rel=1e-12)
    np.testing.assert_allclose(m.centroid, [0.5, -0.2, 1.0], atol=1e-12)
    inertia = m.inertia(2.0)
    np.testing.assert_allclose(
        np.diag(inertia), 2.0 / 12 * np.array([y * y + z * z, x * x + z * z, x * x + y * y]), rtol=1e-10
    )
    assert np.abs(inertia - np.diag(np.diag(inertia))).max() < 1e-14
    np.testing.assert_allclose(m.bounds, [[0.45, -0.3, 0.85], [0.55, -0.1, 1.15]], atol=1e-12)


def test_cylinder_within_one_percent():
    r, h, mass = 0.04, 0.15, 0.7
    m = G.cylinder_mesh(r, h, segments=64)
    assert rel(m.volume, math.pi * r * r * h) < 0.01
    inertia = np.diag(m.inertia(mass))
    assert rel(inertia[0], mass * (3 * r * r + h * h) / 12) < 0.01
    assert rel(inertia[1], mass * (3 * r * r + h * h) / 12) < 0.01
    assert rel(inertia[2], mass * r * r / 2) < 0.01
    np.testing.assert_allclose(m.centroid, 0.0, atol=1e-12)


@pytest.mark.parametrize("make", [lambda r: G.uv_sphere(r), lambda r: G.ico_sphere(r, 3)])
def test_spheres_within_one_percent(make):
    r, mass = 0.05, 0.3
    m = make(r)
    assert rel(m.volume, 4 / 3 * math.pi * r**3) < 0.01
    np.testing.assert_allclose(np.diag(m.inertia(mass)), 0.4 * mass * r * r, rtol=0.01)
    assert rel(m.area, 4 * math.pi * r * r) < 0.01


def test_rounded_and_chamfered_boxes():
    X, Y, Z, r = 0.1, 0.08, 0.06, 0.012
    a, b, c = X - 2 * r, Y - 2 * r, Z - 2 * r
    exact = a * b * c + 2 * r * (a * b + b * c + c * a) + math.pi * r * r * (a + b + c) + 4 / 3 * math.pi * r**3
    rb = G.rounded_box((X, Y, Z), r, segments=6)
    assert rel(rb.volume, exact) < 0.01
    np.testing.assert_allclose(rb.extents, [X, Y, Z], atol=1e-12)
    ch = 0.01
    cb = G.chamfered_box((X, Y, Z), ch)
    exact_c = X * Y * Z - 2 * ch * ch * ((X - 2 * ch) + (Y - 2 * ch) + (Z - 2 * ch)) - 20 / 3 * ch**3
    assert cb.volume == pytest.approx(exact_c, rel=1e-9)
    assert rb.is_watertight and cb.is_watertight


def test_revolve_cone_and_cylinder_analytic():
    r, h = 0.05, 0.12
    cone = G.revolve([(0.0, 0.0), (r, 0.0), (0.0, h)], segments=256)
    assert rel(cone.volume, math.pi * r * r * h / 3) < 0.001
    assert cone.centroid[2] == pytest.approx(h / 4, rel=1e-3)
    # the same cone given top to bottom (clockwise) is the same solid
    cone2 = G.revolve([(0.0, h), (r, 0.0), (0.0, 0.0)], segments=256)
    assert cone2.volume == pytest.approx(cone.volume, rel=1e-12)
    cyl = G.revolve([(r, 0.0), (r, h)], segments=256)  # caps added at both ends
    assert rel(cyl.volume, math.pi * r * r * h) < 0.001
    assert cone.is_watertight and cyl.is_watertight


def test_revolve_hollow_cup_and_ring():
    R, t, H = 0.04, 0.004, 0.1
    cup = G.revolve([(0, 0), (R, 0), (R, H), (R - t, H), (R - t, t), (0, t)], segments=256)
    exact = math.pi * (R * R * H - (R - t) ** 2 * (H - t))
    assert rel(cup.volume, exact) < 0.001
    assert cup.is_watertight
    torus = G.torus(0.1, 0.02, segments=128, tube_segments=64)
    assert rel(torus.volume, 2 * math.pi**2 * 0.1 * 0.02**2) < 0.01
    assert torus.is_watertight


def test_hollow_shell_by_flipped_cavity():
    R, r, mass = 0.05, 0.045, 1.0
    shell = ME.compose([G.ico_sphere(R, 4), G.ico_sphere(r, 4).flipped()])
    assert shell.is_watertight
    assert rel(shell.volume, 4 / 3 * math.pi * (R**3 - r**3)) < 0.01
    I_exact = 0.4 * mass * (R**5 - r**5) / (R**3 - r**3)
    np.testing.assert_allclose(np.diag(shell.inertia(mass)), I_exact, rtol=0.01)
    assert shell.n_parts == 2


def test_inertia_follows_rotation_and_translation():
    m = G.box_mesh((0.1, 0.2, 0.3))
    R = ME.rotation_matrix((1.0, 2.0, 3.0), 0.7)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = (1.0, 2.0, 3.0)
    moved = m.transformed(T)
    np.testing.assert_allclose(moved.inertia(1.0), R @ m.inertia(1.0) @ R.T, atol=1e-12)
    np.testing.assert_allclose(moved.centroid, [1, 2, 3], atol=1e-12)
    w, axes = moved.principal_inertia(1.0)
    np.testing.assert_allclose(np.sort(w), np.sort(np.diag(m.inertia(1.0))), rtol=1e-9)
    np.testing.assert_allclose(axes @ np.diag(w) @ axes.T, moved.inertia(1.0), atol=1e-12)
    mirrored = m.scaled((-1.0, 1.0, 1.0))
    assert mirrored.volume == pytest.approx(m.volume) and mirrored.is_watertight


# ----------------------------------------------------------------------------------------------
# topology
# ----------------------------------------------------------------------------------------------


def test_watertight_detects_holes_and_flips():
    m = G.cylinder_mesh(0.03, 0.1)
    assert m.is_watertight
    holed = ME.Mesh(m.vertices, m.faces[1:])
    assert not holed.is_watertight
    bad = m.faces.copy()
    bad[0] = bad[0][::-1]  # one face wound the wrong way
    assert not ME.Mesh(m.vertices, bad).is_watertight
    assert m.flipped().volume == pytest.approx(-m.volume)
    with pytest.raises(ValueError, match="no positive volume"):
        m.flipped().inertia(1.0)


def test_polygon_triangulation_and_convex_pieces():
    star = np.array(
        [
            [math.cos(a) * (1.0 if k % 2 == 0 else 0.4), math.sin(a) * (1.0 if k % 2 == 0 else 0.4)]
            for k, a in enumerate(np.linspace(0, 2 * np.pi, 10, endpoint=False))
        ]
    )
    tris = P.triangulate_polygon(star)
    assert tris.shape == (8, 3)
    area = sum(abs(P.polygon_area(star[t])) for t in tris)
    assert area == pytest.approx(abs(P.polygon_area(star)), rel=1e-12)
    pieces = P.convex_pieces(star)
    assert 2 <= len(pieces) <= 8
    assert sum(P.polygon_area(star[q]) for q in pieces) == pytest.approx(abs(P.polygon_area(star)), rel=1e-12)
    for q in pieces:
        assert P.polygon_area(star[q]) > 0  # counter-clockwise
        hull = ConvexHull(star[q])
        assert hull.volume == pytest.approx(P.polygon_area(star[q]), rel=1e-9)  # convex


def test_extrude_nonconvex_volume_and_pieces():
    L = np.array([[0, 0], [0.1, 0], [0.1, 0.03], [0.03, 0.03], [0.03, 0.08], [0, 0.08]])
    m = G.extrude(L, 0.02)
    assert m.volume == pytest.approx(abs(P.polygon_area(L)) * 0.02, rel=1e-12)
    assert m.is_watertight
    assert m.hulls is not None and len(m.hulls) == 2
    # the notch of the L is outside every collision piece
    notch = np.array([0.07, 0.06, 0.01])
    assert not any(_inside_hull(h, notch) for h in m.hulls)


def _inside_hull(points, q):
    eq = ConvexHull(points).equations
    return bool(np.all(eq[:, :3] @ q + eq[:, 3] <= 1e-12))


def test_cup_collision_pieces_keep_the_cavity():
    R, t, H = 0.04, 0.004, 0.1
    cup = G.revolve([(0, 0), (R, 0), (R, H), (R - t, H), (R - t, t), (0, t)])
    assert cup.hulls is not None and len(cup.hulls) > 1
    assert not any(_inside_hull(h, np.array([0.0, 0.0, 0.05])) for h in cup.hulls)
    assert any(_inside_hull(h, np.array([R - t / 2, 0.0, 0.05])) for h in cup.hulls)  # in the wall
    pieces = sum(h.volume for h in cup.hull_meshes())
    assert cup.volume < pieces < 1.2 * cup.volume


# ----------------------------------------------------------------------------------------------
# OBJ files
# ----------------------------------------------------------------------------------------------


def test_obj_round_trip_and_deterministic_bytes(tmp_path):
    m = ME.compose([G.uv_sphere(0.05), G.box_mesh((0.05, 0.05, 0.05)).translated((0.2, 0, 0))])
    p1 = m.to_obj(tmp_path / "a.obj", parts=True)
    back = ME.Mesh.from_obj(p1)
    assert back.n_vertices == m.n_vertices
    np.testing.assert_allclose(back.vertices, m.vertices, atol=1e-9)
    np.testing.assert_array_equal(back.faces, m.faces)
    np.testing.assert_allclose(back.uv, m.uv, atol=1e-7)
    np.testing.assert_array_equal(back.parts, m.parts)
    assert back.volume == pytest.approx(m.volume, rel=1e-8)
    p2 = back.to_obj(tmp_path / "b.obj", parts=True)
    assert p1.read_bytes() == p2.read_bytes()
    again = ME.compose([G.uv_sphere(0.05), G.box_mesh((0.05, 0.05, 0.05)).translated((0.2, 0, 0))])
    assert again.obj_text(parts=True) == m.obj_text(parts=True)


def test_obj_reader_triangulates_polygons(tmp_path):
    text = (
        "\n".join(
            [
                "v 0 0 0",
                "v 1 0 0",
                "v 1 1 0",
                "v 0 1 0",
                "v 0 0 1",
                "v 1 0 1",
                "v 1 1 1",
                "v 0 1 1",
                "f 1 4 3 2",
                "f 5 6 7 8",
                "f 1 2 6 5",
                "f 2 3 7 6",
                "f 3 4 8 7",
                "f 4 1 5 8",
            ]
        )
        + "\n"
    )
    path = tmp_path / "cube.obj"
    path.write_text(text)
    cube = ME.Mesh.from_obj(path)
    assert cube.n_faces == 12 and cube.volume == pytest.approx(1.0) and cube.is_watertight
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(ValueError, match="out of range"):
        ME.Mesh.from_obj(tmp_path / "bad.obj")


# ----------------------------------------------------------------------------------------------
# seeded generators
# ----------------------------------------------------------------------------------------------


def test_bumpy_and_seamed_balls():
    a = G.bumpy_sphere(0.05, 0.004, 12, seed=3)
    b = G.bumpy_sphere(0.05, 0.004, 12, seed=3)
    c = G.bumpy_sphere(0.05, 0.004, 12, seed=4)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert not np.allclose(a.vertices, c.vertices)
    assert a.is_watertight and a.volume > 4 / 3 * math.pi * 0.05**3  # bumps add material
    dimpled = G.bumpy_sphere(0.05, -0.002, 40, seed=1)
    assert dimpled.volume < 4 / 3 * math.pi * 0.05**3
    for style in ("tennis", "meridians"):
        s = G.seamed_ball(0.033, 0.0015, 0.004, style=style)
        assert s.is_watertight
        r = np.linalg.norm(s.vertices, axis=1)
        assert r.max() == pytest.approx(0.033, rel=1e-6) and r.min() == pytest.approx(0.033 - 0.0015, rel=1e-3)


def test_sweep_handle_and_loft():
    h = G.handle(0.03, 0.005, 200.0, aspect=1.5)
    assert h.is_watertight and h.hulls is not None
    # a straight sweep is a cylinder
    path = np.stack([np.zeros(5), np.zeros(5), np.linspace(0, 0.1, 5)], 1)
    tube = G.sweep_tube(path, 0.02, segments=128)
    assert rel(tube.volume, math.pi * 0.02**2 * 0.1) < 0.001
    assert tube.is_watertight


CATEGORIES = sorted(S.CATEGORY_RANGES)


@pytest.mark.parametrize("name", CATEGORIES)
def test_every_category_generator_is_watertight_and_rests_on_z0(name):
    gen = G.GENERATORS[name]
    previous = None
    for seed in range(4):
        m = gen(seed=seed)
        assert m.is_watertight, f"{name} seed {seed} is not watertight"
        assert m.volume > 0
        assert abs(m.bounds[0, 2]) < 1e-9, f"{name} seed {seed} does not rest on z = 0"
        assert np.all(m.extents > 0.001) and np.all(m.extents < 0.5)
        if previous is not None:
            assert not (m.n_vertices == previous.n_vertices and np.allclose(m.vertices, previous.vertices))
        previous = m
    again = gen(seed=3)
    np.testing.assert_array_equal(again.vertices, previous.vertices)


def _heights_along_x(m, n=12):
    """(lowest, highest) z (m) of the vertices in each of ``n`` slices along x."""
    v = m.vertices
    edges = np.linspace(v[:, 0].min(), v[:, 0].max(), n + 1)
    idx = np.clip(np.searchsorted(edges, v[:, 0], side="right") - 1, 0, n - 1)
    return np.array([[v[idx == k, 2].min(), v[idx == k, 2].max()] for k in range(n)])


@pytest.mark.parametrize("seed", range(5))
def test_cutlery_rests_as_real_cutlery_does(seed):
    fork = S.fork(seed=seed)
    z = _heights_along_x(fork)
    arch = S.draw_params(S.CATEGORY_RANGES["fork"], seed, {})["arch"]
    assert z[0, 0] < 0.001 and z[-1, 0] < 0.001  # on the handle's end and the tines' tips
    assert 0.01 <= z[:, 0].max() <= 0.02 and z[:, 0].max() == pytest.approx(arch, abs=0.0015)  # the neck arches
    knife = S.knife(seed=seed)
    zk = _heights_along_x(knife)
    assert 0.009 <= zk[:4, 1].max() <= 0.0135  # the handle about 1 cm thick
    assert zk[-1, 0] < 0.0005 and zk[-1, 1] < 0.003  # the thin blade's tip on the table
    spoon = S.spoon(seed=seed)
    assert 0.012 < spoon.extents[2] < 0.03  # the handle curves up


@pytest.mark.parametrize("seed", range(5))
def test_tableware_stands_on_a_foot_ring(seed):
    plate, bowl = S.plate(seed=seed), S.bowl(seed=seed)
    assert 0.019 < plate.extents[2] < 0.032  # a rim 2-3 cm high
    assert 0.05 <= bowl.extents[2] <= 0.085  # a bowl stands 5-8 cm
    for m, name in ((plate, "plate"), (bowl, "bowl")):
        foot = S.draw_params(S.CATEGORY_RANGES[name], seed, {})["foot_height"]
        v = m.vertices
        centre = v[np.hypot(v[:, 0], v[:, 1]) < 0.005]
        # the middle of the bottom is raised on the ring: its underside at the ring's height
        assert centre[:, 2].min() == pytest.approx(foot, abs=1e-9)
        assert abs(m.bounds[0, 2]) < 1e-9


@pytest.mark.parametrize(("world", "name", "seed"), [("v2", "plate", 35), ("heldout", "bowl", 30)])
def test_steep_tableware_of_the_wider_worlds_builds(world, name, seed):
    # a steep wall above a foot ring: the offset inside once crossed the bottom (plate), and a
    # narrow foot ring's chamfers crossed each other (bowl)
    m = G.GENERATORS[S.WORLD_GENERATORS[world][name]](seed=seed)
    assert m.is_watertight and m.volume > 0


def test_category_overrides_keep_other_draws():
    a = S.draw_params(S.CATEGORY_RANGES["mug"], 7, {})
    b = S.draw_params(S.CATEGORY_RANGES["mug"], 7, {"height": 0.1})
    assert b["height"] == 0.1
    assert all(a[k] == b[k] for k in a if k not in ("height", "_rng"))
    m = S.mug(seed=7, height=0.1)
    assert 0.1 < m.extents[2] < 0.1 + b["wall"]  # the rounded rim adds about half a wall
    with pytest.raises(ValueError, match="unknown parameter"):
        S.mug(seed=0, colour=1)
    with pytest.raises(ValueError, match="must be positive"):
        S.bottle(seed=0, height=-0.2)
    with pytest.raises(ValueError, match="must be one of"):
        S.ball(seed=0, style="rugby")


# ----------------------------------------------------------------------------------------------
# bad input
# ----------------------------------------------------------------------------------------------


def test_bad_input_raises_with_values():
    with pytest.raises(ValueError, match=r"box size must be three positive extents.*-0.2"):
        G.box_mesh((0.1, -0.2, 0.3))
    with pytest.raises(ValueError, match="rounded box radius"):
        G.rounded_box((0.1, 0.1, 0.1), 0.06)
    with pytest.raises(ValueError, match="only the end points"):
        G.revolve([(0.0, 0.0), (0.05, 0.0), (0.0, 0.05), (0.05, 0.1)])
    with pytest.raises(ValueError, match="radii must be >= 0"):
        G.revolve([(0.0, 0.0), (-0.05, 0.0), (0.0, 0.1)])
    with pytest.raises(ValueError, match="not simple"):
        G.extrude(np.array([[0, 0], [2, 0], [2, 1], [1, -1], [0, 1]]), 0.1)
    with pytest.raises(ValueError, match="must be positive"):
        G.cylinder_mesh(0.0, 0.1)
    with pytest.raises(ValueError, match="invertible"):
        G.box_mesh((1, 1, 1)).transformed(np.diag([1.0, 0.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="finite"):
        ME.Mesh(np.array([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match="face indices"):
        ME.Mesh(np.zeros((3, 3)), np.array([[0, 1, 3]]))
    with pytest.raises(ValueError, match="amplitude"):
        G.bumpy_sphere(0.05, 0.03, 5)
    with pytest.raises(ValueError, match="mass must be positive"):
        G.box_mesh((1, 1, 1)).inertia(0.0)


def test_an_open_mesh_has_no_volume_mass_or_inertia(tmp_path):
    closed = G.box_mesh((0.06, 0.06, 0.06))
    assert closed.boundary_edges == 0
    holed = ME.Mesh(closed.vertices, closed.faces[:-2])
    assert holed.boundary_edges > 0
    with pytest.raises(ValueError, match=r"not a closed surface: \d+ boundary edges"):
        holed.inertia(0.3)
    with pytest.raises(ValueError, match="boundary edges"):
        _ = holed.centroid
    path = holed.to_obj(tmp_path / "holed.obj")
    with pytest.raises(ValueError, match=r"holed\.obj is not a closed surface"):
        ME.read_mesh_file(path)
    with pytest.raises(ValueError, match="boundary edges"):
        ObjectSpec.from_mesh_file(path, mass=0.3)


def test_a_cached_mesh_file_follows_the_mesh_not_only_its_recipe(tmp_path, monkeypatch):
    """An edited generator keeps an object's recipe (``spec.key()``) but changes its mesh; the
    cached OBJ is then rebuilt, not served with the old shape (placements and renders read it)."""
    from recoglib.sim.objects import visual_obj_path

    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path / "cache"))
    spec = ObjectSpec("b", "box", (0.05, 0.04, 0.03))
    first = visual_obj_path(spec).read_text()
    assert first.startswith(f"# recoglib mesh: {spec.geometry.n_vertices} vertices")
    other = G.box_mesh((0.05, 0.04, 0.03)).scaled(0.5)  # the same recipe, another mesh
    monkeypatch.setattr(ObjectSpec, "geometry", property(lambda self: other))
    with pytest.warns(Warning):  # the entry made from the other mesh is removed and rebuilt
        rebuilt = visual_obj_path(spec).read_text()
    assert rebuilt != first and rebuilt == other.obj_text(name=rebuilt.splitlines()[1][len("# name: ") :])
