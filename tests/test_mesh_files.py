"""A user's own mesh file as an object; caches keyed by content; sizes and masses no object has."""

import numpy as np
import pytest

from recoglib.catalogue import load_specs
from recoglib.sim import ObjectSpec
from recoglib.sim.generators import box_mesh
from recoglib.sim.mesh import read_mesh_file
from recoglib.sim.objects import visual_obj_path


def _cube_obj(path, side):
    box_mesh((side, side, side)).translated((0.0, 0.0, side / 2)).to_obj(path)
    return path


def _binary_stl(path, mesh):
    tri = mesh.vertices[mesh.faces].astype("<f4")
    rec = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["v"] = tri
    path.write_bytes(b"\0" * 80 + np.uint32(len(tri)).tobytes() + rec.tobytes())
    return path


def test_obj_in_millimetres_with_a_scale(tmp_path):
    obj = _cube_obj(tmp_path / "cube_mm.obj", 60.0)
    spec = ObjectSpec.from_mesh_file(obj, scale=0.001, material="wood")
    assert spec.name == "cube_mm" and np.allclose(spec.extents, 0.06)
    assert spec.true_mass == pytest.approx(600 * 0.06**3, rel=1e-6)
    with pytest.raises(ValueError, match=r"60 m across.*scale to metres"):
        ObjectSpec.from_mesh_file(obj)  # millimetres read as metres


def test_binary_and_ascii_stl(tmp_path):
    cube = box_mesh((0.05, 0.05, 0.05))
    m = read_mesh_file(_binary_stl(tmp_path / "c.stl", cube))
    assert m.volume == pytest.approx(0.05**3, rel=1e-5) and m.n_vertices == 8
    lines = ["solid c"]
    for f in cube.faces:
        lines += ["facet normal 0 0 0", "outer loop"] + [f"vertex {x} {y} {z}" for x, y, z in cube.vertices[f]]
        lines += ["endloop", "endfacet"]
    (tmp_path / "a.stl").write_text("\n".join(lines + ["endsolid c"]))
    assert read_mesh_file(tmp_path / "a.stl").volume == pytest.approx(0.05**3)
    bad = lines[:5] + ["vertex 1 two 3"] + lines[6:]
    (tmp_path / "bad.stl").write_text("\n".join(bad))
    with pytest.raises(ValueError, match=r"bad.stl, line 6: a vertex needs 3 numbers"):
        read_mesh_file(tmp_path / "bad.stl")


def test_malformed_or_missing_files_are_named_with_the_line(tmp_path):
    obj = _cube_obj(tmp_path / "c.obj", 0.05)
    text = obj.read_text().splitlines()
    k = next(i for i, t in enumerate(text) if t.startswith("v "))
    text[k] = "v 0.1 oops 0.2"
    (tmp_path / "bad.obj").write_text("\n".join(text))
    with pytest.raises(ValueError, match=rf"bad.obj, line {k + 1}: a 'v' record needs 3 finite numbers"):
        read_mesh_file(tmp_path / "bad.obj")
    text[k] = "v 0 0 0"
    f = next(i for i, t in enumerate(text) if t.startswith("f "))
    corners = text[f].split()[1:]
    text[f] = "f " + " ".join(["999" + corners[0][corners[0].index("/") :], *corners[1:]])
    (tmp_path / "range.obj").write_text("\n".join(text))
    with pytest.raises(ValueError, match=rf"range.obj, line {f + 1}: face index out of range"):
        read_mesh_file(tmp_path / "range.obj")
    with pytest.raises(ValueError, match="mesh file not found"):
        ObjectSpec.from_mesh_file(tmp_path / "none.obj")
    (tmp_path / "x.3ds").write_text("3ds")
    with pytest.raises(ValueError, match="unknown type '.3ds'; recoglib reads .obj, .stl, .ply"):
        read_mesh_file(tmp_path / "x.3ds")
    (tmp_path / "x.ply").write_text("ply")
    with pytest.raises(ValueError, match="x.ply cannot be read"):
        read_mesh_file(tmp_path / "x.ply")


def test_a_mesh_file_edited_in_place_gets_new_caches(tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path / "cache"))
    obj = _cube_obj(tmp_path / "thing.obj", 0.05)
    before = ObjectSpec.from_mesh_file(obj)
    path_before = visual_obj_path(before)
    _cube_obj(obj, 0.08)  # the same file, new content
    after = ObjectSpec.from_mesh_file(obj)
    assert np.allclose(after.extents, 0.08) and visual_obj_path(after) != path_before
    assert np.allclose(before.extents, 0.08)  # the spec reads the file as it is now


def test_catalogue_mesh_file_relative_to_the_catalogue(tmp_path):
    _cube_obj(tmp_path / "part.obj", 40.0)
    (tmp_path / "cat.toml").write_text(
        '[part]\nshape = "mesh"\nmesh = { file = "part.obj", scale = 0.001 }\nmass = 0.05\n'
    )
    spec = load_specs(tmp_path / "cat.toml")["part"]
    assert np.allclose(spec.extents, 0.04) and spec.true_mass == 0.05


def test_sizes_and_masses_no_table_top_object_has():
    with pytest.raises(ValueError, match=r"50 m across.*metres"):
        ObjectSpec("huge", "box", (50.0, 50.0, 50.0))
    with pytest.raises(ValueError, match=r"effective density of 2.315e\+07 kg/m\^3.*check the mass"):
        ObjectSpec("dense", "box", (0.06, 0.06, 0.06), mass=5000.0)
    with pytest.raises(ValueError, match="check the density"):
        ObjectSpec("feather", "sphere", (0.03,), density=0.5)
    with pytest.raises(ValueError, match="mm thick"):
        ObjectSpec("foil", "box", (0.1, 0.1, 0.0001))


def test_mixed_face_formats_name_the_line(tmp_path):
    (tmp_path / "mix.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nf 1/1 2/1 3/1\nf 1 2 4\n")
    with pytest.raises(ValueError, match=r"mix.obj, line 7: face corners mix formats"):
        read_mesh_file(tmp_path / "mix.obj")
