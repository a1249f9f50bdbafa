"""One meaning per exported name (issue 19): no public name is bound to two different objects in two
recoglib namespaces, and angles in radians say so in their names.

A module's exported names are its ``__all__``, or, without one, the public names it defines at its
top level (``def``, ``class``, assignments). A package that re-exports a module's object shares it
(the same object), which is one meaning.
"""

import ast
import importlib
import inspect
import pkgutil
from collections import defaultdict

import pytest

import recoglib
from recoglib.sim import Rig

# Names that several modules define on purpose, each with its reason. Listed once, checked to be needed.
EXCEPTIONS = {
    "main": "every `python -m recoglib.<pkg>.reproduce` module's command-line entry point (one convention)",
    "parser": "every reproduce module's argument parser, built by recoglib.results for that module",
}


def _modules() -> dict[str, object]:
    mods = {"recoglib": recoglib}
    for info in pkgutil.walk_packages(recoglib.__path__, "recoglib."):
        mods[info.name] = importlib.import_module(info.name)
    return mods


def _defined_names(module) -> list[str]:
    tree = ast.parse(inspect.getsource(module))
    names = []
    for stmt in tree.body:
        if isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.append(stmt.name)
        elif isinstance(stmt, ast.Assign):
            names += [t.id for t in stmt.targets if isinstance(t, ast.Name)]
        elif isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name):
            names.append(stmt.target.id)
    return [n for n in names if not n.startswith("_")]


def exported(module) -> list[str]:
    """The public names ``module`` exports: its ``__all__``, else the public names it defines."""
    names = getattr(module, "__all__", None)
    return list(names) if names is not None else _defined_names(module)


def names_with_several_meanings(modules: dict[str, object]) -> dict[str, list[list[str]]]:
    """Each public name bound to more than one object: the groups of namespaces sharing each object."""
    bound: dict[str, dict[int, list[str]]] = defaultdict(dict)
    for ns, module in sorted(modules.items()):
        for name in exported(module):
            if hasattr(module, name):
                bound[name].setdefault(id(getattr(module, name)), []).append(ns)
    return {name: list(groups.values()) for name, groups in sorted(bound.items()) if len(groups) > 1}


@pytest.fixture(scope="module")
def several():
    return names_with_several_meanings(_modules())


def test_no_public_name_has_two_meanings(several):
    clashes = {name: [", ".join(g) for g in groups] for name, groups in several.items() if name not in EXCEPTIONS}
    assert not clashes, "public names bound to different objects in different namespaces:\n" + "\n".join(
        f"  {name}: " + " | ".join(groups) for name, groups in clashes.items()
    )


def test_every_exception_is_needed(several):
    assert set(EXCEPTIONS) <= set(several), f"exceptions no longer needed: {sorted(set(EXCEPTIONS) - set(several))}"


def test_the_checker_finds_a_name_with_two_meanings():
    a, b = type("A", (), {"__all__": ["thing"], "thing": object()}), type("B", (), {"thing": object()})
    b.__all__ = ["thing"]
    c = type("C", (), {"__all__": ["thing"], "thing": a.thing})  # a re-export: the same object
    assert names_with_several_meanings({"a": a, "c": c}) == {}
    assert names_with_several_meanings({"a": a, "b": b, "c": c}) == {"thing": [["a", "c"], ["b"]]}


def test_the_rig_takes_yaw_in_radians_by_name():
    params = inspect.signature(Rig.add_object).parameters
    assert "yaw_rad" in params and "yaw" not in params
