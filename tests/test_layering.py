"""The package's layering, its import graph and its function-level imports.

Every module of ``recoglib`` belongs to one layer, and a module imports only from its own layer
or lower ones, at module level or inside a function (read from the source with :mod:`ast`, so an
import hidden in a function counts). The layers, lowest first (a module's layer is that of the
longest prefix in :data:`LAYERS`):

=========== ===========================================================================================
layer       modules
=========== ===========================================================================================
sim         ``recoglib`` (the root: ``rng``), ``recoglib.sim``, ``geometry``, ``numerics``, ``paths``,
            ``cache``, ``validation``, ``failures``, ``progress``, ``results``, ``paper``, ``catalogue`` (the
            simulation and the toolkit every chapter shares: no chapter's idea in it), and the
            figure toolkit ``plotting``, ``plotting3d``, ``widgets`` (matplotlib, plotly and
            ipywidgets helpers that import nothing of a chapter; the chapters' ``figures`` modules
            draw with them)
perception  ``views``, ``scenes``, ``tabletop``, ``v4``, ``dorsal``, ``weight`` (what one look or one lift
            measures: views, segmentation, shape, box dimensions, mass), ``cues.descriptors``,
            ``cues.segmentation``, ``cues.catalogue``, ``cues.scenes``, ``cues.dataset``
learning    ``evaluation``, ``memory``, ``openended``, ``loc``, the rest of ``cues`` (classifiers,
            vocabularies, encodings, the categoriser and its experiments), ``weight.reproduce`` (the
            script of the weighing chapter's stored trials, which weighs the LOC catalogue's objects)
grasping    ``tasknet``
capstone    ``capstone``
book        ``book`` (book-level code: the results-at-a-glance page, which reads every chapter's
            stored results)
=========== ===========================================================================================

The tests also check that the module import graph (module-level and function-level imports: one in
a function only hides a cycle) has no cycle, that every module imports alone in a fresh interpreter, and that
function-level imports name only the optional heavy dependencies of :data:`DEFERRED_OK` (the
standard library excepted).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "recoglib"

LAYER_NAMES = ("sim", "perception", "learning", "grasping", "capstone", "book")

LAYERS: dict[str, str] = {
    "recoglib": "sim",
    "recoglib.sim": "sim",
    "recoglib.geometry": "sim",
    "recoglib.numerics": "sim",
    "recoglib.paths": "sim",
    "recoglib.validation": "sim",
    "recoglib.failures": "sim",
    "recoglib.progress": "sim",
    "recoglib.results": "sim",
    "recoglib.paper": "sim",
    "recoglib.catalogue": "sim",
    "recoglib.cache": "sim",
    "recoglib.evaluation": "sim",
    "recoglib.plotting": "sim",
    "recoglib.plotting3d": "sim",
    "recoglib.widgets": "sim",
    "recoglib.views": "perception",
    "recoglib.tabletop": "perception",
    "recoglib.scenes": "perception",
    "recoglib.v4": "perception",
    "recoglib.dorsal": "perception",
    "recoglib.weight": "perception",
    "recoglib.weight.reproduce": "learning",  # the script of the chapter's stored trials reads the LOC catalogue
    "recoglib.cues.descriptors": "perception",
    "recoglib.cues.segmentation": "perception",
    "recoglib.cues.catalogue": "perception",
    "recoglib.cues.scenes": "perception",
    "recoglib.cues.dataset": "perception",
    "recoglib.memory": "learning",
    "recoglib.openended": "learning",
    "recoglib.loc": "learning",
    "recoglib.cues": "learning",
    "recoglib.tasknet": "grasping",
    "recoglib.capstone": "capstone",
    "recoglib.book": "book",
}
"""Module prefix -> layer; the longest matching prefix decides."""

DEFERRED_OK = frozenset(
    {
        "distributed",
        "dask",
        "ipywidgets",
        "plotly",
        "pybullet_data",
        "pybullet",  # imported after recoglib.sim, which sends its build banner to /dev/null
        "IPython",
        "open3d",
        # recoglib's own wrappers of those: importing them imports the heavy package
        "recoglib.widgets",
        "recoglib.plotting3d",
    }
)
"""What a function may import (a top-level package or a module, and what lies below it): optional
heavy dependencies a module needs only in one function, so importing the module stays light."""


@dataclass(frozen=True)
class Import:
    """One import statement of a module: the ``target`` module, the ``line``, and whether it runs
    inside a function (``deferred``) or only for type checkers (``typing_only``)."""

    source: str
    target: str
    line: int
    deferred: bool
    typing_only: bool


def module_name(path: Path) -> str:
    """``recoglib/sim/rig.py`` -> ``recoglib.sim.rig``; a package's ``__init__.py`` -> the package."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def package_modules() -> dict[str, Path]:
    """Every module of recoglib by name."""
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(source: str, is_package: bool, node: ast.ImportFrom, modules) -> list[str]:
    """The modules an ``from X import a, b`` names: ``X.a`` where that is a module, else ``X``."""
    if node.level:
        base = source.split(".") if is_package else source.split(".")[:-1]
        base = base[: len(base) - node.level + 1]
        stem = ".".join(base + ([node.module] if node.module else []))
    else:
        stem = node.module or ""
    targets = []
    for alias in node.names:
        sub = f"{stem}.{alias.name}"
        targets.append(sub if sub in modules else stem)
    return targets


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def module_imports(name: str, path: Path, modules) -> list[Import]:
    """The import statements of one module, module-level and function-level, from its source."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_package = path.name == "__init__.py"
    found: list[Import] = []

    def visit(node: ast.AST, deferred: bool, typing_only: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import):
                for alias in child.names:
                    found.append(Import(name, alias.name, child.lineno, deferred, typing_only))
            elif isinstance(child, ast.ImportFrom):
                for target in dict.fromkeys(_resolve(name, is_package, child, modules)):
                    found.append(Import(name, target, child.lineno, deferred, typing_only))
            elif isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
                visit(child, True, typing_only)
            elif isinstance(child, ast.If) and _is_type_checking(child.test):
                for stmt in child.body:
                    visit(ast.Module(body=[stmt], type_ignores=[]), deferred, True)
                for stmt in child.orelse:
                    visit(ast.Module(body=[stmt], type_ignores=[]), deferred, typing_only)
            else:
                visit(child, deferred, typing_only)

    visit(tree, False, False)
    return found


def all_imports() -> list[Import]:
    """Every import statement of every recoglib module."""
    modules = package_modules()
    return [imp for name, path in modules.items() for imp in module_imports(name, path, modules)]


def layer_of(module: str) -> str:
    """The layer of a recoglib module: that of its longest prefix in :data:`LAYERS`."""
    parts = module.split(".")
    for k in range(len(parts), 0, -1):
        prefix = ".".join(parts[:k])
        if prefix in LAYERS:
            return LAYERS[prefix]
    raise KeyError(f"module {module} has no layer in LAYERS")


def _within(target: str, names) -> bool:
    return any(target == n or target.startswith(n + ".") for n in names)


def layer_violations(imports) -> list[str]:
    """``source:line -> target (layer < target layer)`` for every import of a higher layer."""
    rank = {name: k for k, name in enumerate(LAYER_NAMES)}
    bad = []
    for imp in imports:
        if not _within(imp.target, ["recoglib"]):
            continue
        src, dst = layer_of(imp.source), layer_of(imp.target)
        if rank[dst] > rank[src]:
            kind = "in a function" if imp.deferred else "at module level"
            bad.append(f"{imp.source}:{imp.line} ({src}) imports {imp.target} ({dst}) {kind}")
    return bad


def import_graph(imports, modules) -> dict[str, set[str]]:
    """Module -> the recoglib modules it imports when it runs, at module level or in a function
    (a function-level import only hides a cycle), with every package the target lies in (Python
    runs a package's ``__init__`` before its modules), except the root and the importer's own
    packages, which are already running; imports for type checkers only are left out."""
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for imp in imports:
        if imp.typing_only or not _within(imp.target, ["recoglib"]):
            continue
        own = {".".join(imp.source.split(".")[:k]) for k in range(1, imp.source.count(".") + 2)}
        parts = imp.target.split(".")
        for k in range(2, len(parts) + 1):
            step = ".".join(parts[:k])
            if step in modules and step not in own and step != imp.source:
                graph[imp.source].add(step)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of the graph as ``[a, b, ..., a]``, or None (iterative depth-first search)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    for start in sorted(graph):
        if state.get(start):
            continue
        path, stack = [start], [iter(sorted(graph[start]))]
        state[start] = 1
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                stack.pop()
            elif state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            elif not state.get(nxt):
                state[nxt] = 1
                path.append(nxt)
                stack.append(iter(sorted(graph.get(nxt, ()))))
    return None


def function_level_imports(imports) -> Counter:
    """Module -> number of function-level imports of something outside :data:`DEFERRED_OK`
    (the standard library excepted)."""
    stdlib = sys.stdlib_module_names
    return Counter(
        imp.source
        for imp in imports
        if imp.deferred
        and not imp.typing_only
        and not _within(imp.target, DEFERRED_OK)
        and imp.target.split(".")[0] not in stdlib
    )


IMPORTS = all_imports()
MODULES = package_modules()


def test_every_module_has_a_layer():
    missing = [m for m in MODULES if not any(m == p or m.startswith(p + ".") for p in LAYERS)]
    assert not missing


def test_the_scanner_sees_relative_function_level_and_type_checking_imports(tmp_path):
    src = tmp_path / "recoglib" / "pkg" / "mod.py"
    src.parent.mkdir(parents=True)
    src.write_text(
        "from typing import TYPE_CHECKING\nfrom . import other\nfrom .other import x\n"
        "if TYPE_CHECKING:\n    from recoglib.capstone import thing\n"
        "def f():\n    import plotly\n    from recoglib.glance import y\n"
    )
    (src.parent / "other.py").write_text("")
    modules = {"recoglib.pkg.mod": src, "recoglib.pkg.other": src.parent / "other.py", "recoglib.capstone": src}
    found = {(i.target, i.deferred, i.typing_only) for i in module_imports("recoglib.pkg.mod", src, modules)}
    assert ("recoglib.pkg.other", False, False) in found
    assert ("recoglib.capstone", False, True) in found
    assert ("plotly", True, False) in found and ("recoglib.glance", True, False) in found


def test_layer_check_and_cycle_search_catch_what_they_look_for():
    up = Import("recoglib.sim.rig", "recoglib.capstone.pipeline", 1, True, False)
    assert layer_violations([up]) and not layer_violations([Import("recoglib.loc", "recoglib.sim", 1, False, False)])
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_modules_import_only_from_their_own_or_lower_layers():
    bad = layer_violations(IMPORTS)
    assert not bad, "imports of a higher layer:\n" + "\n".join(bad)


def test_the_module_import_graph_has_no_cycle():
    cycle = find_cycle(import_graph(IMPORTS, MODULES))
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_function_level_imports_are_only_optional_heavy_dependencies():
    # the 41 found when the rule was introduced (issue 19) are at module level now
    counts = function_level_imports(IMPORTS)
    assert not counts, f"function-level imports of what DEFERRED_OK does not list (move them up): {dict(counts)}"


_IMPORT_EACH = """
import importlib, json, sys
package, names = json.loads(sys.stdin.read())
failed, covered, runs = {}, set(), 0
for name in sorted(names):
    if name in covered:
        continue
    for m in [m for m in sys.modules if m == package or m.startswith(package + ".")]:
        del sys.modules[m]
    runs += 1
    try:
        importlib.import_module(name)
    except Exception as exc:
        failed[name] = f"{type(exc).__name__}: {exc}"
        continue
    # importing a module below `name` alone imports `name` alone first (its parents, then it), then
    # each package down to the module, and finds in sys.modules what those already imported
    depth = name.count(".") + 1
    for other in names:
        parts = other.split(".")
        if other.startswith(name + ".") and all(
            ".".join(parts[:k]) in sys.modules for k in range(depth + 1, len(parts) + 1)
        ):
            covered.add(other)
print(json.dumps({"failed": failed, "runs": runs}))
"""


def import_each_alone(package: str, names, cwd: Path) -> tuple[dict[str, str], int]:
    """Import every module of ``names`` (of the package ``package``) with none of the package's
    modules in ``sys.modules``: one interpreter imports them in turn (sorted, so a package comes
    before its modules) and drops every module of the package before each; third-party modules
    stay loaded. A module the import of a package just loaded is not imported again: importing it
    alone would run exactly that import (Python imports a module's packages first, each of them
    alone, and takes from ``sys.modules`` what they imported), so it imports alone when that
    import succeeded. Returns the modules that failed (name -> error) and the imports run."""
    out = subprocess.run(
        [sys.executable, "-c", _IMPORT_EACH],
        input=json.dumps([package, sorted(names)]),
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
        check=True,
    )
    report = json.loads(out.stdout.strip().splitlines()[-1])
    return report["failed"], report["runs"]


def test_the_import_check_fails_a_module_that_imports_only_after_another(tmp_path):
    pkg = tmp_path / "layerprobe"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from layerprobe import a\n")
    (pkg / "a.py").write_text("X = 1\n")
    (pkg / "b.py").write_text("Y = 2\n")
    (pkg / "c.py").write_text("import layerprobe\nZ = layerprobe.b.Y\n")  # relies on b imported before it
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "d.py").write_text("import layerprobe.b\n")
    names = ["layerprobe", "layerprobe.a", "layerprobe.b", "layerprobe.c", "layerprobe.sub", "layerprobe.sub.d"]
    failed, runs = import_each_alone("layerprobe", names, tmp_path)
    assert set(failed) == {"layerprobe.c"} and "AttributeError" in failed["layerprobe.c"]
    assert runs == 5  # layerprobe.a came in with its package and is not imported again


def test_every_module_imports_alone():
    """Each module imported with no recoglib module in ``sys.modules`` (:func:`import_each_alone`),
    so none relies on another having been imported before it. About 9 s of CPU."""
    failed, _ = import_each_alone("recoglib", MODULES, ROOT)
    assert not failed, failed
