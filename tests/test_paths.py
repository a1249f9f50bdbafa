"""recoglib.paths: the cache folder, the temporary names cached files are written under, and the confinement
of every file name made from user data (safe names, paths resolved inside their folder)."""

import ast
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from recoglib.catalogue import load_specs
from recoglib.paths import MAX_NAME_LENGTH, cache_dir, inside, safe_name, temporary_sibling
from recoglib.sim.generators import box_mesh


def test_temporary_sibling_is_unique_beside_the_target(tmp_path):
    target = tmp_path / "view.npz"
    a, b = temporary_sibling(target, ".npz"), temporary_sibling(target, ".npz")
    assert a != b and a.parent == b.parent == tmp_path and a.name.endswith(".tmp.npz")
    assert str(os.getpid()) in a.name and a.name.startswith(".view.npz.")


def _write(path: str) -> bool:
    """What a cache writer does: write a temporary file, then rename it over the target."""
    for _ in range(20):
        tmp = temporary_sibling(path, ".npz")
        np.savez(tmp, x=np.arange(1000))
        tmp.replace(path)
    return True


def test_two_processes_writing_one_cached_file_do_not_collide(tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path))
    target = cache_dir("views") / "same.npz"
    with ProcessPoolExecutor(2) as pool:
        assert all(pool.map(_write, [str(target)] * 4))
    assert np.load(target, allow_pickle=False)["x"].sum() == 499500 and not list(target.parent.glob("*.tmp*"))


#: Names a careless or hostile user might give, and a word of the error each must raise.
BAD_NAMES = [
    ("..", "dot"),
    ("../../x", "dot"),
    ("a/b", "'/'"),
    ("a\\b", "'\\\\\\\\'"),
    ("/etc/passwd", "'/'"),
    (".hidden", "dot"),
    ("caf\u00e9", "U\\+00E9"),
    ("\u202eexe.txt", "U\\+202E"),
    ("a\x00b", "U\\+0000"),
    ("a b", "U\\+0020"),
    ("", "non-empty"),
    ("x" * 300, "at most 100 characters, got 300"),
]


@pytest.mark.parametrize("name, word", BAD_NAMES)
def test_safe_name_refuses_what_is_not_a_plain_file_name(name, word):
    with pytest.raises(ValueError, match=rf"cache_name .*{word}|cache_name must.*{word}"):
        safe_name(name, what="cache_name")


def test_safe_name_keeps_plain_names_and_refuses_other_types():
    for name in ("views", "cues_rgbd", "v4-views.2", "A" * MAX_NAME_LENGTH, "mug_01"):
        assert safe_name(name) == name
    for value in (None, 3, b"views", ["views"]):
        with pytest.raises(TypeError, match="object name must be a str"):
            safe_name(value, what="object name")


@pytest.mark.parametrize("name, word", BAD_NAMES)
def test_cache_dir_and_view_source_refuse_escaping_names(tmp_path, monkeypatch, name, word):
    from recoglib.views import ViewSource

    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path / "cache"))
    with pytest.raises(ValueError, match="cache folder name"):
        cache_dir("views", name)
    with pytest.raises(ValueError, match="cache_name"):
        ViewSource(cache_name=name)
    assert not (tmp_path / "x").exists() and not list(tmp_path.glob("cache/**/*"))


def test_a_catalogue_object_name_never_escapes_the_view_database(tmp_path, monkeypatch):
    from recoglib.cues import CueObject, object_views
    from recoglib.sim import ObjectSpec

    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path / "cache"))
    for name in ("../../evil", "caf\u00e9", "x" * 300):
        obj = CueObject(ObjectSpec(name, "box", (0.05, 0.05, 0.05)), "box", 0)
        with pytest.raises(ValueError, match="object name"):
            object_views(obj)
    assert not list(tmp_path.glob("**/*evil*"))


def test_inside_resolves_within_the_folder_and_refuses_escape(tmp_path):
    (tmp_path / "sub").mkdir()
    assert inside(tmp_path, "sub/part.obj") == (tmp_path / "sub" / "part.obj").resolve()
    assert inside(tmp_path, "sub/../part.obj") == (tmp_path / "part.obj").resolve()
    for bad in ("../part.obj", "sub/../../part.obj", str(tmp_path.parent / "part.obj"), "/etc/passwd"):
        with pytest.raises(ValueError, match="mesh file .* outside .*allow_outside=True"):
            inside(tmp_path, bad, what="mesh file")
    assert inside(tmp_path, "/etc/passwd", allow_outside=True) == Path("/etc/passwd").resolve()
    assert inside(tmp_path, "../part.obj", allow_outside=True) == (tmp_path.parent / "part.obj").resolve()
    (tmp_path / "link").symlink_to(tmp_path.parent)
    with pytest.raises(ValueError, match="outside"):
        inside(tmp_path, "link/part.obj")
    for bad in ("", "a\x00b"):
        with pytest.raises(ValueError, match="non-empty path without NUL"):
            inside(tmp_path, bad)
    with pytest.raises(TypeError, match="path must be a str or Path"):
        inside(tmp_path, 3)


def _catalogue(folder, file):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "cat.toml").write_text(
        f'[part]\nshape = "mesh"\nmesh = {{ file = {file!r}, scale = 0.001 }}\nmass = 0.05\n'
    )
    return folder / "cat.toml"


def test_catalogue_mesh_files_stay_in_the_catalogue_folder_unless_allowed(tmp_path):
    box_mesh((40.0, 40.0, 40.0)).translated((0.0, 0.0, 20.0)).to_obj(tmp_path / "outside.obj")
    inner = tmp_path / "cat"
    (inner / "meshes").mkdir(parents=True)
    box_mesh((40.0, 40.0, 40.0)).translated((0.0, 0.0, 20.0)).to_obj(inner / "meshes" / "part.obj")
    assert load_specs(_catalogue(inner, "meshes/part.obj"))["part"].true_mass == 0.05
    for file in ("../outside.obj", str(tmp_path / "outside.obj"), "meshes/../../outside.obj"):
        with pytest.raises(
            ValueError, match=r"catalogue cat.toml: object 'part': mesh file .* outside .*allow_outside"
        ):
            load_specs(_catalogue(inner, file))
        assert load_specs(_catalogue(inner, file), allow_outside=True)["part"].true_mass == 0.05
    generator = (
        '[part]\nshape = "mesh"\nmass = 0.05\n'
        + 'mesh = {{ generator = "file", params = {{ path = {!r}, scale = 0.001 }} }}\n'
    )
    (inner / "cat.toml").write_text(generator.format(str(tmp_path / "outside.obj")))
    with pytest.raises(ValueError, match="mesh file .* outside"):
        load_specs(inner / "cat.toml")
    assert load_specs(inner / "cat.toml", allow_outside=True)["part"].true_mass == 0.05
    (inner / "cat.toml").write_text(generator.format("meshes/part.obj"))
    inner_path = str((inner / "meshes" / "part.obj").resolve())
    assert load_specs(inner / "cat.toml")["part"].mesh.params == (("path", inner_path), ("scale", 0.001))
    (inner / "cat.toml").write_text('[part]\nshape = "mesh"\nmesh = { file = 3 }\nmass = 0.05\n')
    with pytest.raises(ValueError, match="'file' must be a path string"):
        load_specs(inner / "cat.toml")


def _unsafe_loads(source: str) -> list[str]:
    """What in ``source`` could load a pickle: an import of a pickling module, ``load``/``loads``
    of one (``joblib.load``, ``torch.load``; joblib's ``Parallel`` is fine), ``*.read_pickle``, or
    ``np.load`` without ``allow_pickle=False``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [f"import {a.name}" for a in node.names if a.name.split(".")[0] in PICKLERS[:6]]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] in PICKLERS:
            found += [f"from {node.module} import {a.name}" for a in node.names if a.name in ("load", "loads", "*")]
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            owner = node.func.value.id if isinstance(node.func.value, ast.Name) else ""
            if node.func.attr == "read_pickle" or (owner in PICKLERS and node.func.attr in ("load", "loads")):
                found.append(f"{owner}.{node.func.attr} (line {node.lineno})")
            elif owner in ("np", "numpy") and node.func.attr == "load":
                safe = [k for k in node.keywords if k.arg == "allow_pickle" and getattr(k.value, "value", 1) is False]
                if not safe:
                    found.append(f"np.load without allow_pickle=False (line {node.lineno})")
    return found


#: Modules that unpickle (the first six only do; joblib and torch have other uses).
PICKLERS = ("pickle", "cPickle", "dill", "cloudpickle", "shelve", "marshal", "joblib", "torch")


def test_the_package_loads_no_pickle():
    probe = "import pickle\nnp.load(p)\nnp.load(p, allow_pickle=True)\njoblib.load(f)\nfrom torch import load\n"
    assert sorted(_unsafe_loads(probe + "np.load(p, allow_pickle=False)\njoblib.Parallel(2)\n")) == [
        "from torch import load",
        "import pickle",
        "joblib.load (line 4)",
        "np.load without allow_pickle=False (line 2)",
        "np.load without allow_pickle=False (line 3)",
    ]
    package = Path(__file__).resolve().parents[1] / "recoglib"
    found = {str(p.relative_to(package)): _unsafe_loads(p.read_text()) for p in sorted(package.rglob("*.py"))}
    assert {k: v for k, v in found.items() if v} == {}
