"""Sphinx extension: the book's API reference, one page per recoglib package, from the docstrings.

The packages to document are listed once, in ``_config.yml`` (``sphinx: config:
recoglib_api_packages:``); adding a package to the reference is adding its name there. At
``config-inited`` this extension writes one reStructuredText page per package into
``book/api/generated/`` (git-ignored, rewritten only when its text changes); ``_toc.yml`` picks
the pages up with a glob under ``book/api/index``.

A package's page has the package docstring, a summary table (``autosummary``) of every name in
the package's ``__all__``, linked to where the object is defined, and then one section per plain
submodule (``automodule`` with the names that module *defines*). Each object is documented once,
in the module that defines it: names a module or package only re-exports are left to their
defining module, so there is no duplicate object description. A subpackage gets its own page
(when it is listed). Numpy-style docstrings go through ``sphinx.ext.napoleon``.

Long dotted names break where they must to fit a phone's width (``static/recoglib_api.css``).

Docstrings may use the book's MyST role syntax (``{cite}`key```, ``{math}`x```); the
``autodoc-process-docstring`` hook turns it into the reST roles autodoc needs (``{cite}`` becomes
``:cite:p:``).

Two costs of autodoc this page set does not need are cut at ``builder-inited`` (:func:`fewer_signature_passes`):
every object's signature is formatted more than once (in the summary table and in its entry, and a class's
``__init__`` with the class), and each time ``autodoc_preserve_defaults`` re-reads and re-parses the object's
source; it now does so once per object (the defaults it writes into the signature are the same every time).
``sphinx.ext.autodoc.type_comment`` reads every object's source again for ``# type:`` comments, which recoglib
does not write (annotations only): its hook is dropped. And an unresolved cross-reference (``float`` in a
typehint) made the Python domain compare the name with every documented object: :class:`PythonDomain` answers
from an index of the names' dotted endings instead, with the same result.

At ``env-check-consistency`` every name in the ``__all__`` of a documented module is checked: it
must be defined in a documented module (followed through ``from ... import`` chains); one that is
not is a warning (an error under ``-W``), so every public name stays reachable.
"""

from __future__ import annotations

import ast
import functools
import importlib
import importlib.util
import inspect
import pkgutil
import re
from dataclasses import dataclass
from pathlib import Path

from sphinx.domains.python import PythonDomain as SphinxPythonDomain
from sphinx.ext.autodoc import preserve_defaults, type_comment
from sphinx.util import logging

logger = logging.getLogger(__name__)

GENERATED = Path("book") / "api" / "generated"

#: MyST inline role ``{name}`content``` (as the book's markdown writes it).
MYST_ROLE = re.compile(r"\{([a-zA-Z][\w:+-]*)\}`")
#: MyST roles whose reST spelling differs.
ROLE_NAMES = {"cite": "cite:p"}
#: A module constant whose value prints longer than this is shown without its value.
MAX_VALUE_CHARS = 60


@dataclass(frozen=True)
class ModuleNames:
    """The public names of one module: ``exported`` (its ``__all__``, or its public
    definitions when it has none), ``defined`` (those it defines itself, in ``exported`` order)
    and ``imports`` (name -> (absolute module, original name) of its ``from ... import``)."""

    name: str
    exported: tuple[str, ...]
    defined: tuple[str, ...]
    imports: dict[str, tuple[str, str]]
    #: every top-level name the module assigns or defines (exported or not)
    assigned: frozenset[str] = frozenset()


def _tree(module) -> ast.Module:
    return ast.parse(Path(inspect.getsourcefile(module)).read_text(encoding="utf-8"))


@functools.cache
def module_names(module_name: str) -> ModuleNames:
    """Read ``module_name``'s ``__all__``, its own top-level definitions and its imports."""
    module = importlib.import_module(module_name)
    package = module_name if hasattr(module, "__path__") else module_name.rpartition(".")[0]
    defined: set[str] = set()
    imports: dict[str, tuple[str, str]] = {}
    for node in _tree(module).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            defined.add(node.name)
        elif isinstance(node, ast.Assign):
            defined.update(t.id for t in node.targets if isinstance(t, ast.Name))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            defined.add(node.target.id)
        elif isinstance(node, ast.ImportFrom):
            source = importlib.util.resolve_name("." * node.level + (node.module or ""), package)
            for alias in node.names:
                imports[alias.asname or alias.name] = (source, alias.name)
    defined.discard("__all__")
    if hasattr(module, "__all__"):
        exported = tuple(module.__all__)
        # what the module exports and does not import it defines (also names made in a loop)
        own = tuple(n for n in exported if n not in imports and not inspect.ismodule(getattr(module, n, None)))
    else:
        exported = own = tuple(sorted(n for n in defined if not n.startswith("_")))
    return ModuleNames(module_name, exported, own, imports, frozenset(defined))


def package_modules(package_name: str) -> list[str]:
    """The package and its plain (non-package, non-private) submodules, sorted."""
    package = importlib.import_module(package_name)
    subs = sorted(
        f"{package_name}.{info.name}"
        for info in pkgutil.iter_modules(package.__path__)
        if not info.ispkg and not info.name.startswith("_")
    )
    return [package_name, *subs]


def subpackages(package_name: str) -> list[str]:
    """Every subpackage below ``package_name`` (recursively), sorted."""
    package = importlib.import_module(package_name)
    found = []
    for info in pkgutil.iter_modules(package.__path__):
        if info.ispkg and not info.name.startswith("_"):
            name = f"{package_name}.{info.name}"
            found += [name, *subpackages(name)]
    return sorted(found)


def definition_of(module_name: str, name: str, seen: frozenset = frozenset()) -> tuple[str, str] | None:
    """(module, name) where ``module_name.name`` is defined, following re-exports; None if not in recoglib."""
    if (module_name, name) in seen or not module_name.startswith("recoglib"):
        return None
    names = module_names(module_name)
    if name in names.defined or name in names.assigned:
        return module_name, name
    if name in names.imports:
        source, original = names.imports[name]
        try:
            importlib.import_module(source)
        except ImportError:  # ``from .module import x`` where ``module`` is a package attribute
            return None
        return definition_of(source, original, seen | {(module_name, name)})
    return None


def _heading(text: str, char: str, over: bool = False) -> list[str]:
    line = char * (len(text) + 2)
    return [line, text, line, ""] if over else [text, line, ""]


def documented_members(package_name: str) -> tuple[list[str], dict[str, list[str]]]:
    """(summary entries, module -> names documented there) of ``package_name``'s page.

    A module documents the names it defines and exports, and those it defines that the package
    exports (e.g. a constant the package re-exports but its module leaves out of ``__all__``).
    """
    summary = []
    members = {m: list(module_names(m).defined) for m in package_modules(package_name)}
    for name in module_names(package_name).exported:
        where = definition_of(package_name, name)
        if where is None:
            continue
        full = f"{where[0]}.{where[1]}"
        # relative to the package (autosummary resolves names against the current module)
        summary.append(full.removeprefix(package_name + ".") if full.startswith(package_name + ".") else full)
        if where[0] in members and where[1] not in members[where[0]]:
            members[where[0]].append(where[1])
    return summary, members


def _entry(module, name: str) -> list[str]:
    """The autodoc directive of one object (data explicitly: automodule skips data without a
    ``#:`` comment; a long value is left out, the docstring says what it holds)."""
    obj = getattr(module, name)
    full = f"{module.__name__}.{name}"
    if inspect.isclass(obj):
        kind = "exception" if issubclass(obj, BaseException) else "class"
        return [f".. auto{kind}:: {full}", "   :members:", "   :undoc-members:", "   :member-order: bysource", ""]
    if inspect.isroutine(obj):
        return [f".. autofunction:: {full}", ""]
    lines = [f".. autodata:: {full}"]
    relative = _repository_relative(obj)
    if relative is not None:
        # a path of the checkout: shown relative to the repository, never as the build's own folder
        lines += ["   :no-value:", f"   :annotation: = {relative}"]
    elif len(repr(obj)) > MAX_VALUE_CHARS:
        lines.append("   :no-value:")
    return [*lines, ""]


def _repository_relative(obj) -> str | None:
    """``<repository>/data/...`` for a path inside the checkout the book is built from, else None."""
    if not isinstance(obj, Path):
        return None
    root = Path(__file__).resolve().parents[2]
    try:
        rel = obj.resolve().relative_to(root)
    except ValueError:
        return None
    return "<repository>" if str(rel) == "." else f"<repository>/{rel.as_posix()}"


def package_page(package_name: str) -> str:
    """The reST text of ``package_name``'s API page."""
    summary, members = documented_members(package_name)
    lines = _heading(f"``{package_name}``", "=", over=True)
    lines += [f".. automodule:: {package_name}", "   :no-members:", ""]
    if summary:
        lines += [".. rubric:: Public names", "", ".. autosummary::", "   :nosignatures:", ""]
        lines += [f"   {'' if '.' not in entry else '~'}{entry}" for entry in summary] + [""]
    for module_name, names in members.items():
        if not names:
            continue
        module = importlib.import_module(module_name)
        if module_name == package_name:  # the package's own definitions (its module target exists)
            lines += _heading(f"Defined in ``{package_name}``", "-")
        else:
            lines += _heading(f"``{module_name}``", "-")
            lines += [f".. automodule:: {module_name}", "   :no-members:", ""]
        for name in names:
            lines += _entry(module, name)
    return "\n".join(lines)


def page_file(package_name: str) -> str:
    return package_name.replace(".", "_") + ".rst"


def write_pages(app, config) -> None:
    """config-inited: write the package pages into ``book/api/generated`` (only what changed)."""
    out = Path(app.srcdir) / GENERATED
    out.mkdir(parents=True, exist_ok=True)
    wanted = {page_file(p): package_page(p) for p in config.recoglib_api_packages}
    for stale in out.glob("*.rst"):
        if stale.name not in wanted:
            stale.unlink()
    for name, text in wanted.items():
        path = out / name
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")


def myst_roles_to_rest(app, what, name, obj, options, lines) -> None:
    """autodoc-process-docstring: ``{role}`x``` (MyST) -> ``:role:`x``` (reST)."""
    for i, line in enumerate(lines):
        lines[i] = MYST_ROLE.sub(lambda m: f":{ROLE_NAMES.get(m.group(1), m.group(1))}:`", line)


def drop_type_docstrings(app, what, name, obj, options, lines) -> None:
    """autodoc-process-docstring: a constant without a ``#:`` comment gets its type's docstring
    from autodoc (``dict``'s, or the class's of an instance); leave it empty instead."""
    if what in ("data", "attribute") and not inspect.isclass(obj) and not inspect.isroutine(obj):
        type_doc = inspect.getdoc(type(obj))
        if type_doc and "\n".join(lines).strip() == inspect.cleandoc(type_doc).strip():
            lines.clear()


def skip_foreign_members(app, what, name, obj, skip, options):
    """autodoc-skip-member: leave out class members made outside recoglib (scikit-learn's
    ``set_*_request`` methods); they are documented by their own library."""
    module = getattr(obj, "__module__", None)
    if what == "class" and isinstance(module, str) and not module.startswith("recoglib"):
        return True
    return None


def unreachable_names(packages: list[str]) -> list[str]:
    """Names in a documented module's ``__all__`` that no page documents where they are defined."""
    documented = set()
    for package in packages:
        documented |= {(m, n) for m, names in documented_members(package)[1].items() for n in names}
    modules = {m for m, _ in documented} | {m for p in packages for m in package_modules(p)}
    problems = []
    for module_name in sorted(modules):
        for name in module_names(module_name).exported:
            where = definition_of(module_name, name)
            if where not in documented:
                problems.append(f"{module_name}.{name} (defined in {where[0] if where else 'no recoglib module'})")
    return problems


def check_reachable(app, env) -> None:
    """env-check-consistency: every exported name is documented somewhere."""
    for problem in unreachable_names(app.config.recoglib_api_packages):
        logger.warning(f"API reference: {problem} is exported but documented nowhere", type="recoglib_api")


def fewer_signature_passes(app) -> None:
    """builder-inited: ``autodoc_preserve_defaults`` once per object, no ``# type:`` comment reading."""
    done: dict[int, object] = {}  # id -> the object, kept alive so that its id is not reused

    def update_defaults_once(app, obj, bound_method) -> None:
        key = id(getattr(obj, "__func__", obj))
        if key not in done:
            done[key] = getattr(obj, "__func__", obj)
            preserve_defaults.update_defvalue(app, obj, bound_method)

    event = "autodoc-before-process-signature"
    for listener in list(app.events.listeners.get(event, [])):
        if listener.handler is type_comment.update_annotations_using_type_comments:
            app.disconnect(listener.id)
        elif listener.handler is preserve_defaults.update_defvalue:
            app.disconnect(listener.id)
            app.connect(event, update_defaults_once, priority=listener.priority)


class PythonDomain(SphinxPythonDomain):
    """Sphinx's Python domain, with a name no object's dotted name ends in answered at once.

    ``find_obj`` in search mode 1 (the mode of autodoc's cross-references) falls back to comparing
    ``.name`` with the end of every object's name when no exact name matches; for a name that is
    no such ending and no object's whole name (``float``, ``np.ndarray``), it finds nothing. The
    endings are indexed (dropped whenever an object is noted or a document's objects cleared), so
    that case costs one look-up.
    """

    _endings_cache: frozenset[str] | None = None

    def _endings(self) -> frozenset[str]:
        if self._endings_cache is None:
            endings = set()
            for full in self.objects:
                parts = full.split(".")
                endings.update("." + ".".join(parts[i:]) for i in range(1, len(parts)))
            self._endings_cache = frozenset(endings)
        return self._endings_cache

    def note_object(self, *args, **kwargs) -> None:
        """Note an object (Sphinx's), dropping the index of endings."""
        self._endings_cache = None
        super().note_object(*args, **kwargs)

    def clear_doc(self, docname: str) -> None:
        """Forget a document's objects (Sphinx's), dropping the index of endings."""
        self._endings_cache = None
        super().clear_doc(docname)

    def merge_domaindata(self, docnames, otherdata) -> None:
        """Merge a parallel reader's objects (Sphinx's), dropping the index of endings."""
        self._endings_cache = None
        super().merge_domaindata(docnames, otherdata)

    def find_obj(self, env, modname, classname, name, type, searchmode=0):
        """Sphinx's ``find_obj``; nothing at once for a name no object is or ends in (search mode 1)."""
        bare = name.removesuffix("()")  # as the domain strips it
        if searchmode == 1 and bare and bare not in self.objects and "." + bare not in self._endings():
            return []
        return super().find_obj(env, modname, classname, name, type, searchmode)


def setup(app):
    app.add_config_value("recoglib_api_packages", [], "env")
    app.connect("config-inited", write_pages)
    app.connect("autodoc-process-docstring", myst_roles_to_rest, priority=400)
    app.connect("autodoc-process-docstring", drop_type_docstrings, priority=400)  # before napoleon
    app.connect("autodoc-skip-member", skip_foreign_members)
    app.connect("env-check-consistency", check_reachable)
    app.connect("builder-inited", fewer_signature_passes)
    app.add_domain(PythonDomain, override=True)
    app.add_css_file("recoglib_api.css")  # in book/_ext/static, which recoglib_book serves
    return {"parallel_read_safe": True, "parallel_write_safe": True}
