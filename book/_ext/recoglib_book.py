"""Sphinx extension for the recoglib book (loaded by `_config.yml`, ``sphinx: local_extensions``).

Two things the stock jupyter-book 1.x set-up gets wrong for this book:

* **One citation style.** The text cites author-year, so the reference list is labelled the same
  way: the pybtex formatting style ``recoglib_authoryear`` (unsrt entries, sorted by author, year
  and title) labels each entry with exactly the text an author-year citation of it shows, e.g.
  ``[Chinellato et al., 2011]``. A source whose author or year is not established carries a
  ``shorthand`` field (as in biblatex); the list and the citations then both show the shorthand
  instead of a guessed author or "n.d.". The referencing style ``recoglib_authoryear`` is
  sphinxcontrib-bibtex's author-year style with that shorthand rule.
* **Sidebar buttons that work.** pydata-sphinx-theme and sphinx-book-theme both wire only the
  first ``.primary-toggle`` / ``.secondary-toggle`` button of a page, the navbar's, which
  sphinx-book-theme hides; the buttons a reader sees (in the article header) get no handler, at
  any width. :data:`SIDEBAR_TOGGLE_JS` passes their clicks on to the wired button (which collapses
  the sidebar on a wide screen, and opens it as a dialog on a narrow one). The themes' colour
  mode defaults to ``auto`` (an empty default is a console error on every page).
* **Outputs that fit the column.** ``static/recoglib_book.css`` wraps printed outputs at the
  column (instead of a sideways scroll that hides their ends) and sets result tables a little
  smaller.
* **Interactive figures without network.** The 3D figures of :mod:`recoglib.plotting3d` are
  HTML without plotly.js; the build copies ``plotly.min.js`` from the installed plotly package
  into ``_static`` once, and only the pages that hold such a figure load it (4.8 MB, from the
  book itself, never from a CDN).
* **No inline script twice.** Extensions that add inline scripts after the HTML builder started
  (sphinx-thebe, sphinx-togglebutton) get them into every page twice under Sphinx 7.4, and the
  second ``const THEBE_JS_URL`` declaration is a JavaScript error on every page. The
  ``html-page-context`` hook drops exact repeats of a script.
* **Fewer full garbage collections** (build time only, the book is the same). A build holds
  millions of objects (the environment, the doctrees, the documented modules), and Python's
  default thresholds had the cyclic garbage collector scan all of them 20 times a build, 9 s of
  its 35 s of CPU; with :data:`GC_THRESHOLDS` a build makes 6 full collections, 0.5 s, for about
  16 MB more peak memory (900 MB).
"""

from __future__ import annotations

import gc
from dataclasses import dataclass, field
from pathlib import Path

import plotly
from pybtex.plugin import register_plugin as register_pybtex_plugin
from pybtex.style.formatting.unsrt import Style as UnsrtStyle
from pybtex.style.labels import BaseLabelStyle
from pybtex.style.sorting.author_year_title import SortingStyle
from pybtex.style.template import field as entry_field
from pybtex.style.template import first_of, join, optional
from sphinxcontrib.bibtex.plugin import register_plugin
from sphinxcontrib.bibtex.style.referencing import BracketStyle, PersonStyle
from sphinxcontrib.bibtex.style.referencing.author_year import AuthorYearReferenceStyle
from sphinxcontrib.bibtex.style.referencing.basic_author_year import (
    BasicAuthorYearParentheticalReferenceStyle,
    BasicAuthorYearTextualReferenceStyle,
)
from sphinxcontrib.bibtex.style.template import (
    join2,
    post_text,
    pre_text,
    reference,
    year,
)

STYLE = "recoglib_authoryear"

SIDEBAR_TOGGLE_JS = """
document.addEventListener("DOMContentLoaded", () => {
  for (const kind of ["primary", "secondary"]) {
    const wired = document.querySelector(`.${kind}-toggle`);
    document.querySelectorAll(`.${kind}-toggle`).forEach((button) => {
      if (button === wired) return;
      button.addEventListener("click", (event) => {
        event.preventDefault();
        event.stopPropagation();
        wired.click();
      });
    });
  }
});
"""


def _shorthand_or(node):
    """The entry's ``shorthand`` field if it has one, else ``node``."""
    return first_of[optional[entry_field("shorthand")], node]


def _cite_shorthand_or(style, role_name: str):
    """A citation of ``style`` that shows the entry's shorthand, when it has one, as the reference."""
    shorthand = join2(sep1=style.pre_text_sep, sep2=style.post_text_sep)[
        pre_text, reference[entry_field("shorthand")], post_text
    ]
    return first_of[optional[shorthand], super(type(style), style).inner(role_name)]


@dataclass
class _Parenthetical(BasicAuthorYearParentheticalReferenceStyle):
    def inner(self, role_name: str):
        return _cite_shorthand_or(self, role_name)


@dataclass
class _Textual(BasicAuthorYearTextualReferenceStyle):
    def inner(self, role_name: str):
        return _cite_shorthand_or(self, role_name)


def _round_brackets() -> BracketStyle:
    return BracketStyle(left="(", right=")", sep="; ")


@dataclass
class ReferenceStyle(AuthorYearReferenceStyle):
    """sphinxcontrib-bibtex's author-year citations in round brackets, ``(A and B, 2012; C et al.,
    2015)``, with the ``shorthand`` rule of this module."""

    bracket_textual: BracketStyle = field(default_factory=_round_brackets)
    bracket_parenthetical: BracketStyle = field(default_factory=_round_brackets)
    bracket_author: BracketStyle = field(default_factory=_round_brackets)
    bracket_label: BracketStyle = field(default_factory=_round_brackets)
    bracket_year: BracketStyle = field(default_factory=_round_brackets)

    def __post_init__(self):
        super().__post_init__()
        replace = {
            BasicAuthorYearParentheticalReferenceStyle: _Parenthetical,
            BasicAuthorYearTextualReferenceStyle: _Textual,
        }
        for i, style in enumerate(self.styles):
            if type(style) in replace:
                self.styles[i] = replace[type(style)](
                    **{f: getattr(style, f) for f in style.__dataclass_fields__ if style.__dataclass_fields__[f].init}
                )
        self.role_style.update((name, style) for style in self.styles for name in style.role_names())


class LabelStyle(BaseLabelStyle):
    """Labels ``Author, Year`` as a parenthetical citation shows them (or the entry's shorthand)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        person = PersonStyle()
        self._template = _shorthand_or(join(sep=", ")[person.author_or_editor_or_title(full=False), year])
        self._data_style = type("_DataStyle", (), {"person": person})()

    def format_labels(self, sorted_entries):
        for entry in sorted_entries:
            yield self._template.format_data({"entry": entry, "style": self._data_style}).render_as("text")


class FormattingStyle(UnsrtStyle):
    """pybtex's unsrt entries, labelled and sorted author-year."""

    default_label_style = LabelStyle
    default_sorting_style = SortingStyle


def _drop_repeated_scripts(app, pagename, templatename, context, doctree):
    scripts = context.get("script_files")
    if not scripts:
        return
    seen, unique = set(), []
    for script in scripts:
        key = (
            getattr(script, "filename", None) or "",
            tuple(sorted(getattr(script, "attributes", {}).items())),
        )
        if key not in seen:
            seen.add(key)
            unique.append(script)
    scripts[:] = unique


def _default_colour_mode(app, config):
    config.html_context.setdefault("default_mode", "auto")


STATIC = Path(__file__).parent / "static"


def _add_static_path(app, config):
    config.html_static_path.append(str(STATIC))


PLOTLY_JS = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"


def _add_plotly_js(app, config):
    config.html_static_path.append(str(PLOTLY_JS))


def _load_plotly_where_used(app, pagename, templatename, context, doctree):
    # the class plotly's HTML gives every figure div (recoglib.plotting3d.figure_html)
    if "plotly-graph-div" in context.get("body", ""):
        app.add_js_file(PLOTLY_JS.name)


#: The garbage collector's thresholds in a build: the youngest generation collected after 10,000
#: allocations (Python's default: 700), the oldest after 100 collections of the middle one (10).
GC_THRESHOLDS = (10_000, 10, 100)


def setup(app):
    gc.set_threshold(*GC_THRESHOLDS)  # the build's process only: Sphinx loads this extension
    register_pybtex_plugin("pybtex.style.formatting", STYLE, FormattingStyle)
    register_plugin("sphinxcontrib.bibtex.style.referencing", STYLE, ReferenceStyle)
    app.connect("config-inited", _default_colour_mode)
    app.connect("config-inited", _add_static_path)
    app.connect("config-inited", _add_plotly_js)
    app.connect("html-page-context", _load_plotly_where_used)
    app.add_css_file("recoglib_book.css")
    app.add_js_file(None, body=SIDEBAR_TOGGLE_JS)
    app.connect("html-page-context", _drop_repeated_scripts, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
