"""The built book as a reader sees it: every page opened in headless Chromium.

The book is built (stored notebook outputs, as `make book` does) into its own folder,
``_build/browser`` (so this test never races another build of ``_build/html``), served on a free
port of 127.0.0.1, and each page is loaded once, in one browser context (one HTTP cache), and
checked at desktop width, then narrowed to phone width (:func:`inspect_book`). A page fails on

* a missing or broken image, or any resource the server does not have (HTTP status >= 400);
* a request that leaves the machine (the book must work without network);
* a broken internal link (a missing page, or a ``#fragment`` the target page does not define);
* an error in the browser console, or an uncaught script error;
* a formula left as raw TeX (MathJax did not typeset it);
* an output wider than the page column (cut off, or scrolled sideways, at desktop width);
* a chapter page with fewer rendered figures than its notebook has image outputs;
* an interactive 3D figure (:mod:`recoglib.plotting3d`) that plotly.js did not build from its points, or
  whose scene asked for no WebGL context (or got none, on a page of :data:`DRAWN_3D_PAGES`, the only
  pages WebGL draws in: software WebGL costs 1-1.5 s of CPU a page);
* a widget output (:mod:`recoglib.widgets`) shown in the book, where it needs a kernel (its cell
  must be tagged ``remove-output``, with a static figure beside it; CONTRIBUTING.md);
* a test marker (``# NBVAL_...``) shown in a cell;
* a name in an API summary table broken inside itself (it must wrap only between names);
* the build machine's own folder (the checkout's absolute path) shown anywhere in a page;
* a missing value (``NaN``, ``<NA>``, ``None``) in a cell of a table a notebook shows;
* a figure shown at under 60 % of its natural width (:data:`MIN_FIGURE_SCALE`), whose labels the browser
  shrinks with it below about 7 px: it is to be drawn at the column's width
  (``recoglib.plotting.COLUMN_WIDTH_IN``) or with fewer panels per row;
* at phone width, a displayed formula that reaches past the column with no box to scroll it;
* a chapter list or its button missing: the list shown with its button at desktop width, hidden
  with its button shown at phone width; and a page wider than the screen (sideways scrolling);
* primary sidebar buttons that do nothing: at desktop width the button collapses the chapter
  list, at phone width it opens it (clicked on the largest page of each kind, :func:`sidebar_sample`:
  the pages of a kind share their template and the script that wires the button).

The pages are shown without CSS transitions or animations, and WebGL draws only the 3D figures of
:data:`DRAWN_3D_PAGES` (:data:`_INIT_JS`): software rendering costs 1-1.5 s of CPU a page.

The search page finds a word of the book, and every citation in the text carries the label of
its entry in the reference list, which lists exactly the cited works (no "n.d.", no notes to the
project). A screenshot of each chapter's first screen is saved under ``_build/browser/screenshots``.
``test_checks_catch_broken_pages`` runs the same checks on the fixture pages of
``tests/fixtures/browser`` and shows that they fail on a broken image, on a request for another
host, on raw TeX, on a
widget output and an undrawn 3D figure (no plotly.js; a scene that never asked for a WebGL context; a
figure without points), and on a summary-table name broken inside itself, the
build's own folder printed in a page and a NaN cell in a shown table, on a figure shrunk to half its
width and, at phone width, on a formula cut at the column's edge; and that the sidebar check fails on
a page without a chapter list.

Needs Debian's ``chromium`` (installed by ``make sysdeps`` when run as root) and the MathJax that
``make bookdeps`` installs; the browser tests are skipped, saying which is missing, without
them (the check of the citations against the reference list needs neither).
"""

from __future__ import annotations

import contextlib
import functools
import http.server
import json
import re
import shutil
import subprocess
import sys
import threading
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urljoin, urlsplit

import pytest
from bs4 import BeautifulSoup
from bs4.filter import ElementFilter

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "tests" / "fixtures" / "browser"
OUT = ROOT / "_build" / "browser"
HTML = OUT / "_build" / "html"
SCREENSHOTS = OUT / "screenshots"
MATHJAX = ROOT / "vendor" / "npm" / "node_modules" / "mathjax" / "es5" / "tex-mml-chtml.js"

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
DESKTOP = {"width": 1280, "height": 900}
PHONE = {"width": 390, "height": 844}
LOCAL_HOST = "127.0.0.1"
# How long a page may take to load (ms): a chapter with its figures, plotly.js and MathJax takes seconds,
# and more on a machine busy with the notebooks `make test` runs beside it.
LOAD_TIMEOUT_MS = 120_000
# The word the search page is asked for (inspect_book loads search.html with it), and how long the
# page may take to list its results (ms).
SEARCH_WORD = "curvedness"
SEARCH_TIMEOUT_MS = 20_000
# Requests every browser makes on its own, not the page's.
BROWSER_OWN_PATHS = {"/favicon.ico"}


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _skip_reason() -> str | None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright Python package is not installed (requirements.txt)"
    if _chromium() is None:
        return "Chromium is not installed (Debian/Ubuntu: apt-get install chromium; `make sysdeps` does it as root)"
    if not MATHJAX.exists():
        return f"the book's MathJax is not installed ({MATHJAX.relative_to(ROOT)}): run `make bookdeps`"
    return None


SKIP_REASON = _skip_reason()
needs_browser = pytest.mark.skipif(SKIP_REASON is not None, reason=f"cannot open the book in a browser: {SKIP_REASON}")


# ----------------------------------------------------------------------------- serving, browser
class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:
        pass

    def end_headers(self) -> None:
        # the built files do not change while they are served: the theme's files, plotly.js and MathJax
        # are fetched once for all pages (not revalidated on every page, a request each); an error status
        # (a missing file, which the checks report) is not cached
        if self.command == "GET" and not hasattr(self, "_error_sent"):
            self.send_header("Cache-Control", "max-age=3600")
        super().end_headers()

    def send_error(self, *args, **kwargs) -> None:
        self._error_sent = True
        super().send_error(*args, **kwargs)


@contextlib.contextmanager
def serve(directory: Path):
    """Serve ``directory`` on a free port of 127.0.0.1; yields the base URL."""
    server = http.server.ThreadingHTTPServer(
        (LOCAL_HOST, 0), functools.partial(_QuietHandler, directory=str(directory))
    )
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://{LOCAL_HOST}:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=_chromium(), args=CHROMIUM_FLAGS)
        yield chromium
        chromium.close()


@pytest.fixture(scope="module")
def book():
    """Build the book into _build/browser; yields the folder of its HTML."""
    shutil.rmtree(OUT, ignore_errors=True)
    jupyter_book = Path(sys.executable).with_name("jupyter-book")
    command = [
        str(jupyter_book) if jupyter_book.exists() else "jupyter-book",
        "build",
        str(ROOT),
        "--builder",
        "html",
        "-W",
        "--keep-going",
        "--path-output",
        str(OUT),
    ]
    result = subprocess.run(command, check=False, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, f"jupyter-book build failed:\n{result.stdout[-5000:]}\n{result.stderr[-5000:]}"
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    return HTML


def book_pages(html: Path) -> list[str]:
    """Every HTML page of the built book, as paths relative to its root (redirects left out)."""
    skip = ("_static", "_sources", "_images")
    return sorted(
        p.relative_to(html).as_posix()
        for p in html.rglob("*.html")
        if not p.relative_to(html).parts[0].startswith(skip) and redirect_target(p) is None
    )


def redirect_target(page: Path) -> str | None:
    """Where a redirect page (``<meta http-equiv="refresh" content="0; url=...">``) sends the reader."""
    match = re.search(
        r'http-equiv="refresh"[^>]*url=([^"]+)"',
        page.read_text(encoding="utf-8", errors="replace"),
        re.IGNORECASE,
    )
    return match.group(1) if match else None


# ----------------------------------------------------------------------------- the checks
class _Ids(HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in ("id", "name") and value:
                self.ids.add(value)


@functools.cache
def _ids_of(path: Path) -> frozenset[str]:
    parser = _Ids()
    parser.feed(path.read_text(encoding="utf-8", errors="replace"))
    return frozenset(parser.ids)


def broken_links(page_url: str, hrefs: list[str], base_url: str, root: Path) -> list[str]:
    """Links of a page (served from ``root`` at ``base_url``) to a missing file or fragment."""
    problems = []
    for href in hrefs:
        url = urljoin(page_url, href)
        parts = urlsplit(url)
        if parts.scheme not in ("http", "https") or not url.startswith(base_url):
            continue  # external, mailto:, javascript: ...
        target = root / unquote(parts.path[len(urlsplit(base_url).path) :])
        if target.is_dir():
            target = target / "index.html"
        if not target.is_file():
            problems.append(f"broken link {href!r}: no file {target.relative_to(root)}")
        elif parts.fragment and target.suffix == ".html" and unquote(parts.fragment) not in _ids_of(target):
            problems.append(f"broken link {href!r}: {target.relative_to(root)} has no #{unquote(parts.fragment)}")
    return problems


# Run in the page once it has loaded: opens collapsed cells, makes lazy images load, waits for them and MathJax,
# then reports what a reader would see as broken.
_INSPECT_JS = r"""
async ([buildPath, minScale]) => {
  document.querySelectorAll("details").forEach((d) => { d.open = true; });  // hidden solutions too
  const images = [...document.images];
  images.forEach((img) => { img.loading = "eager"; });
  await Promise.all(images.map((img) => img.decode().catch(() => null)));
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
    await MathJax.startup.promise;
  }
  // a plotly figure is drawn when plotly.js has built it (its SVG layers) from its points, and a 3D one
  // (a scene in its layout) has asked for its WebGL context, and got it on a page WebGL draws (_INIT_JS)
  const plots = [...document.querySelectorAll(".plotly-graph-div")];
  const webgl = window.__recoglibWebgl || {draw: true, canvases: []};
  const points = (p) => (p._fullData || []).reduce((n, trace) => n + (trace._length || 0), 0);
  const is3d = (p) => Object.keys(p._fullLayout || {}).some((key) => /^scene\d*$/.test(key));
  const plotted = (p) => p.querySelector(".main-svg") !== null && points(p) > 0
    && (!is3d(p) || webgl.canvases.some((c) => p.contains(c.canvas) && (c.context || !webgl.draw)));
  // plotly draws a 3D scene asynchronously; without plotly.js on the page nothing ever draws it
  for (let k = 0; k < 50 && window.Plotly && plots.some((p) => !plotted(p)); k++) {
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
  const undrawn = plots.filter((p) => !plotted(p)).length;
  const widgets = document.querySelectorAll('script[type="application/vnd.jupyter.widget-view+json"]').length;
  const broken = images.filter((img) => !(img.complete && img.naturalWidth > 0)).map((img) => img.getAttribute("src"));
  const rawMath = [...document.querySelectorAll(".math")]
    .filter((el) => !el.querySelector("mjx-container"))
    .map((el) => el.textContent.trim().slice(0, 60));
  const article = document.querySelector("article.bd-article, article, main") || document.body;
  const clone = article.cloneNode(true);
  // the search page's excerpts (p.context, fetched one by one after the results are listed) quote
  // a page's text as it is served, TeX source and all; the page itself is checked where it is shown
  clone.querySelectorAll("pre, code, mjx-container, script, style, .math, #search-results .context")
    .forEach((el) => el.remove());
  const text = clone.textContent;
  const rawText = (text.match(/\\\(|\\\[|\$\$|\\begin\{|\$[^$\n]{1,80}[\\^_][^$\n]{0,80}\$/g) || [])
    .map((m) => m.slice(0, 60));
  const column = article.getBoundingClientRect();
  const wide = [];
  document.querySelectorAll(".cell_output, .cell_output pre, .cell_output table, .cell_output img, "
                            + ".output, .output pre, .output table").forEach((el) => {
    const box = el.getBoundingClientRect();
    if (box.width === 0) return;
    const scrolls = el.scrollWidth > el.clientWidth + 2 && getComputedStyle(el).overflowX !== "visible";
    if (scrolls || box.right > column.right + 2) {
      const what = scrolls ? `${el.scrollWidth} px of content in a ${el.clientWidth} px box (scrolls sideways)`
                           : `reaches ${Math.round(box.right - column.right)} px past the column`;
      wide.push(`<${el.tagName.toLowerCase()}> ${what}: "${(el.innerText || el.textContent).trim().slice(0, 50)}"`);
    }
  });
  const drawn = [...document.querySelectorAll(".cell_output img")].filter((img) => img.naturalWidth > 0);
  const figures = drawn.length;
  // a figure drawn wider than the column is shrunk by the browser, and its labels with it
  const shrunk = drawn.map((img) => ({src: img.getAttribute("src"), natural: img.naturalWidth,
                                      shown: Math.round(img.getBoundingClientRect().width)}))
    .filter((f) => f.shown > 0 && f.shown < minScale * f.natural);
  const hrefs = [...document.querySelectorAll("a[href]")].map((a) => a.getAttribute("href"));
  const markers = [...document.querySelectorAll(".cell_input, .cell_output")]
    .map((el) => (el.textContent.match(/NBVAL_[A-Z_]+/) || [null])[0]).filter((m) => m);
  // a name in an API summary table is one word: it must not wrap inside itself
  const brokenNames = [...document.querySelectorAll("table.autosummary td:first-child code")]
    .filter((el) => el.getClientRects().length > 1)  // an inline box wrapped over lines has a rect per line
    .map((el) => el.textContent.trim());
  const leaks = buildPath && document.body.innerText.includes(buildPath) ? [buildPath] : [];
  const missingCells = [...document.querySelectorAll(".cell_output table td, .output table td")]
    .map((td) => td.textContent.trim()).filter((t) => ["NaN", "nan", "<NA>", "None", "NaT"].includes(t));
  return {broken, rawMath, rawText, wide, figures, hrefs, markers, undrawn, plots: plots.length, widgets,
          brokenNames, leaks, missingCells, shrunk};
}
"""

# Run in a page narrowed to phone width: the displayed formulas that reach past the column with no
# box to scroll them (cut off where a reader cannot see them).
_PHONE_JS = r"""
() => {
  const article = document.querySelector("article.bd-article, article, main") || document.body;
  const column = article.getBoundingClientRect();
  const scrolls = (el) => ["auto", "scroll"].includes(getComputedStyle(el).overflowX)
                          && el.scrollWidth > el.clientWidth + 1;
  return [...document.querySelectorAll('mjx-container[display="true"]')].filter((m) => {
    const box = m.getBoundingClientRect();
    // past either edge: a numbered formula's box (flex, row-reverse in the theme) overflows to the left
    if (box.width === 0 || (box.left >= column.left - 1 && box.right <= column.right + 1)) return false;
    for (let el = m; el && el !== article; el = el.parentElement) {
      if (scrolls(el)) return false;
    }
    return true;
  }).map((m) => {
    const box = m.getBoundingClientRect();
    const label = (m.querySelector("mjx-labels") || {}).textContent || "";
    const past = Math.round(Math.max(column.left - box.left, box.right - column.right));
    return `${Math.round(box.width)} px wide, ${past} px past the column`
           + `${label ? " (" + label.trim() + ")" : ""}: "${(m.textContent || "").trim().slice(0, 40)}"`;
  });
}
"""

# A figure shown narrower than this share of its natural width has its smallest labels shrunk below
# about 7 px (8-point text at the book's 100 dpi is 11 px): draw it at the column's width
# (recoglib.plotting.COLUMN_WIDTH_IN) or with fewer panels per row. Checked at desktop width.
MIN_FIGURE_SCALE = 0.6


def _is_local(url: str) -> bool:
    return urlsplit(url).hostname in (LOCAL_HOST, None) or url.startswith(("data:", "blob:"))


def _watch(page) -> list[str]:
    """The list the events of ``page`` append their problems to, from now on.

    A request for anything not served by 127.0.0.1 is reported, not intercepted: request interception
    would turn off the HTTP cache, which lets the pages of one context share plotly.js, MathJax and the
    theme's files.
    """
    problems: list[str] = []

    def on_request(request):
        if not _is_local(request.url):
            problems.append(f"request off the machine: {request.url}")

    def on_response(response):
        if response.status >= 400 and urlsplit(response.url).path not in BROWSER_OWN_PATHS:
            problems.append(f"HTTP {response.status} for {response.url}")

    def on_console(message):
        if message.type == "error" and not (message.text.startswith("Failed to load resource")):
            problems.append(f"console error: {message.text}")  # failed loads are reported with their URL

    page.on("request", on_request)
    page.on("response", on_response)
    page.on("console", on_console)
    page.on("pageerror", lambda error: problems.append(f"script error: {error}"))
    return problems


# The pages whose 3D figures (recoglib.plotting3d) WebGL draws. Software WebGL (there is no GPU) costs
# 1-1.5 s of CPU a chapter; on the other pages a figure's request for a WebGL context is recorded and
# refused (as by a browser without WebGL: plotly.js builds the figure from its points and shows its
# "WebGL is not supported" note instead of the scene), and the inspection checks the request was made.
# The chapter of the four with 3D figures that draws them at the least cost (1.4 s of CPU).
DRAWN_3D_PAGES = ("notebooks/10_capstone.html",)

# Run in every page before its own scripts:
# * no CSS transitions or animations: a click's end state (the chapter list collapsed or opened) is laid
#   out once, not once a frame while the sidebar slides (the book's 58 clicks, two a page, took 9-10 s of
#   Chromium's CPU with the slide, 6.6-6.8 s without);
# * every canvas that asks for a WebGL context recorded in ``window.__recoglibWebgl`` (with whether it
#   got one), the context refused unless the page is one of DRAWN_3D_PAGES.
_INIT_JS = r"""
document.addEventListener("DOMContentLoaded", () => {
  const style = document.createElement("style");
  style.textContent = "*, *::before, *::after { transition: none !important; animation: none !important; }";
  document.head.appendChild(style);
});
(() => {
  const draw = DRAWN_3D_PAGES.some((path) => location.pathname.endsWith("/" + path));
  const webgl = window.__recoglibWebgl = {draw, canvases: []};
  const getContext = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, ...rest) {
    if (!/webgl/i.test(String(kind))) return getContext.call(this, kind, ...rest);
    const context = draw ? getContext.call(this, kind, ...rest) : null;
    webgl.canvases.push({canvas: this, context: context !== null});
    return context;
  };
})();
""".replace("DRAWN_3D_PAGES", json.dumps(DRAWN_3D_PAGES))


def _new_tab(owner):
    """A new page of ``owner`` (a browser or a browser context), set up by :data:`_INIT_JS`."""
    page = owner.new_page()
    page.add_init_script(_INIT_JS)
    return page


def _open(owner, url: str, viewport: dict):
    """A new page of ``owner`` (a browser or a browser context) at ``url``, ``viewport`` wide.

    Returns (page, problems list the page's events append to, :func:`_watch`).
    """
    page = _new_tab(owner)
    page.set_viewport_size(viewport)
    problems = _watch(page)
    page.goto(url, wait_until="load", timeout=LOAD_TIMEOUT_MS)
    return page, problems


def inspect_page(
    page,
    events: list[str],
    url: str,
    base_url: str,
    root: Path,
    expected_figures: int | None = None,
    screenshot: Path | None = None,
    build_path: str = str(ROOT),
) -> list[str]:
    """Everything wrong with a page loaded at desktop width from ``url`` (served from ``root``).

    ``events`` is the list the page's own events append to (:func:`_open`); what it holds after the
    inspection is reported with the rest.
    """
    if screenshot is not None:
        page.screenshot(path=str(screenshot))
    seen = page.evaluate(_INSPECT_JS, [build_path, MIN_FIGURE_SCALE])
    problems = list(events)  # what came later is :func:`inspect_book`'s to report
    problems += [f"missing image: {src}" for src in seen["broken"]]
    problems += [f"raw TeX (not typeset): {tex}" for tex in seen["rawMath"] + seen["rawText"]]
    problems += [f"output wider than the column: {w}" for w in seen["wide"]]
    problems += [f"test marker shown to readers: {m}" for m in seen["markers"]]
    problems += [f"name broken inside itself in a summary table: {n}" for n in seen["brokenNames"]]
    problems += [f"the build's own folder shown to readers: {path}" for path in seen["leaks"]]
    problems += [f"a missing value shown in a table cell: {v!r}" for v in seen["missingCells"]]
    problems += [
        f"figure shrunk to {100 * f['shown'] / f['natural']:.0f} % of its width ({f['natural']} px drawn, "
        f"{f['shown']} px shown, its labels shrunk with it): {f['src'][:60]}"
        for f in seen["shrunk"]
    ]
    problems += broken_links(url, seen["hrefs"], base_url, root)
    if seen["undrawn"]:
        problems.append(f"{seen['undrawn']} of {seen['plots']} interactive 3D figures not drawn by plotly.js")
    if seen["widgets"]:
        problems.append(
            f"{seen['widgets']} widget output(s) shown, which need a kernel: tag the cell remove-output "
            "and show a static figure beside it (CONTRIBUTING.md)"
        )
    if expected_figures is not None and seen["figures"] < expected_figures:
        problems.append(f"{seen['figures']} figures shown of the notebook's {expected_figures}")
    return problems


def phone_problems(page) -> list[str]:
    """What is wrong with a page narrowed to phone width: a displayed formula cut at the column's edge."""
    return [f"phone: formula cut off without a scrollbar, {cut}" for cut in page.evaluate(_PHONE_JS)]


def check_page(owner, url: str, base_url: str, root: Path, **options) -> list[str]:
    """Everything wrong with the page at ``url`` (served from ``root``), at desktop width, in a tab of its own.

    ``owner``: a browser or a browser context (:func:`_open`); ``options``: :func:`inspect_page`'s
    ``expected_figures``, ``screenshot`` and ``build_path``.
    """
    page, events = _open(owner, url, DESKTOP)
    try:
        return inspect_page(page, events, url, base_url, root, **options)
    finally:
        page.close()


# How long the sidebar may take to slide after the click (ms), and how often it is looked at meanwhile.
SIDEBAR_SLIDE_MS, SIDEBAR_POLL_MS = 2000, 50


# In the page: whether an element is shown as Playwright's ``is_visible`` has it (a non-empty box, not
# ``visibility: hidden``), starts inside the screen (left edge at x >= 0) and is wider than ``minWidth``
# px; the sidebar checks run it in one evaluate instead of a round trip per property.
_SHOWN_JS = r"""
const shown = (el, minWidth) => {
  if (!el) return false;
  const box = el.getBoundingClientRect();
  return box.width > 0 && box.height > 0 && getComputedStyle(el).visibility !== "hidden"
         && box.x >= 0 && box.width > minWidth;
};
"""
# The state the sidebar button acts on: the page's width against the screen's, whether the sidebar is
# shown (before a click), and how many of the sidebar buttons are visible (Playwright's ``:visible``).
_SIDEBAR_STATE_JS = (
    "() => {"
    + _SHOWN_JS
    + """
  const visible = (el) => {
    const box = el.getBoundingClientRect();
    return box.width > 0 && box.height > 0 && getComputedStyle(el).visibility !== "hidden";
  };
  return [document.documentElement.scrollWidth, window.innerWidth,
          shown(document.querySelector("#pst-primary-sidebar"), -1),
          [...document.querySelectorAll(".primary-toggle")].filter(visible).length];
}"""
)
# The chapter list (the sidebar's nav, or the phone's dialog's when open), looked at every ``pollMs``
# for at most ``slideMs`` until it is shown (or hidden) as wanted, in the page: whether it got there.
_CHAPTER_LIST_JS = (
    "async ([want, slideMs, pollMs]) => {"
    + _SHOWN_JS
    + """
  const selector = "#pst-primary-sidebar-modal[open] nav, #pst-primary-sidebar nav";
  for (let waited = 0; waited < slideMs; waited += pollMs) {
    if (shown(document.querySelector(selector), 50) === want) return true;
    await new Promise((resolve) => setTimeout(resolve, pollMs));
  }
  return shown(document.querySelector(selector), 50) === want;
}"""
)


def sidebar_before_click(page, name: str, want_visible: bool) -> list[str]:
    """What is wrong with a freshly loaded page before its sidebar button is (or would be) clicked.

    The page must be no wider than the screen (no sideways scrolling), the chapter list in the
    state the click is to change (shown on a desktop, hidden on a phone), and a button to click
    visible.
    """
    problems = []
    page_width, screen_width, before, buttons = page.evaluate(_SIDEBAR_STATE_JS)
    if page_width > screen_width + 1:
        problems.append(f"{name}: the page is {page_width} px wide on a {screen_width} px screen")
    if before == want_visible:
        problems.append(f"{name}: the chapter list is {'already shown' if before else 'hidden'} before the click")
    if buttons == 0:
        problems.append(f"{name}: no visible button to toggle the chapter list")
    return problems


def sidebar_click(page, name: str, want_visible: bool) -> list[str]:
    """Click the primary sidebar button: it must collapse the chapter list on a desktop, open it on a phone.

    The list is looked at every ``SIDEBAR_POLL_MS`` until it is in the wanted state, for at most
    ``SIDEBAR_SLIDE_MS``, in the page (one evaluate, :data:`_CHAPTER_LIST_JS`). A page without a
    visible button has nothing to click (:func:`sidebar_before_click` reports it).
    """
    buttons = page.locator(".primary-toggle:visible")
    if buttons.count() == 0:
        return []
    buttons.first.click()
    if page.evaluate(_CHAPTER_LIST_JS, [want_visible, SIDEBAR_SLIDE_MS, SIDEBAR_POLL_MS]):
        return []
    return [f"{name}: the button did not {'open' if want_visible else 'collapse'} the chapter list"]


def sidebar_checks(page, between=None, at_phone=None, click: bool = True) -> list[str]:
    """The primary sidebar button of a page loaded at desktop width, then at phone width.

    At desktop width the chapter list must be shown, its button visible, and (``click``) the button
    must collapse it; ``between()`` (if given) runs before that click. The page is then narrowed to
    phone width, where it must fit the screen with the list hidden and the button visible
    (``at_phone()``, if given, runs then), and (``click``) the button must open the list.
    """
    problems = sidebar_before_click(page, "desktop", False)
    if between is not None:
        between()
    if click:
        problems += sidebar_click(page, "desktop", False)
    page.set_viewport_size(PHONE)
    problems += sidebar_before_click(page, "phone", True)
    if at_phone is not None:
        at_phone()
    return problems + (sidebar_click(page, "phone", True) if click else [])


def sidebar_problems(owner, url: str) -> list[str]:
    """:func:`sidebar_checks` on the page at ``url`` (in a new tab of ``owner``), with the page's own events."""
    page, events = _open(owner, url, DESKTOP)
    try:
        problems = sidebar_checks(page)
    finally:
        page.close()
    return problems + [f"after the clicks: {e}" for e in events]


def page_kind(rel: str) -> str:
    """The kind of a page of the book (its template and sidebar are its kind's): chapter, API reference or book page."""
    if rel.startswith("notebooks/"):
        return "chapter"
    if rel.startswith("book/api/"):
        return "API reference"
    return "book page"


def sidebar_sample(html: Path, pages: list[str]) -> list[str]:
    """The pages whose sidebar button :func:`inspect_book` clicks: the largest page of each kind.

    The pages of a kind share their template and the script that wires the button
    (``book/_ext/recoglib_book.py``); the largest is the one that takes longest to lay out again
    after a click, where a list not in place within ``SIDEBAR_SLIDE_MS`` would show first. Every
    other page is checked without a click (:func:`sidebar_before_click`): a visible button, the
    list shown on a desktop and hidden on a phone, no sideways scrolling.
    """
    largest: dict[str, str] = {}
    for rel in pages:
        kind = page_kind(rel)
        if kind not in largest or (html / rel).stat().st_size > (html / largest[kind]).stat().st_size:
            largest[kind] = rel
    return sorted(largest.values())


@dataclass
class BookReport:
    """What the book's pages showed, each page loaded once.

    ``renders``: a page's problems at desktop width (:func:`inspect_page`), at phone width
    (:func:`phone_problems`) and the page events until it was left; ``sidebars``: its sidebar's
    at desktop and phone width (:func:`sidebar_before_click`, and on the pages of ``clicked``
    (:func:`sidebar_sample`) :func:`sidebar_click`, with the page events from the first click on);
    pages without problems are left out of both. ``search_hits``: the results the search page
    (loaded with the query :data:`SEARCH_WORD`) listed.
    """

    pages: list[str]
    chapters: list[str]
    clicked: list[str] = field(default_factory=list)
    renders: dict[str, list[str]] = field(default_factory=dict)
    sidebars: dict[str, list[str]] = field(default_factory=dict)
    search_hits: int = 0


def inspect_book(browser, html: Path) -> BookReport:
    """Load every page of the built book at ``html`` once and check it at desktop, then at phone width.

    The pages share one browser context (and so its HTTP cache). At desktop width a page is measured
    for the sidebar first (before anything changes it), then screenshotted (chapters) and inspected
    (:func:`inspect_page`), and, on the pages of :func:`sidebar_sample`, its sidebar button clicked,
    since collapsing the chapter list widens the column the outputs are measured against. The same
    page is then narrowed to phone width, where it must fit the screen with the chapter list hidden
    (and the button of a sampled page must open the list). All pages are loaded in one tab, one
    after the other; the search page with the query :data:`SEARCH_WORD`, its results counted
    (``BookReport.search_hits``). A page's events are reported until it is left (for ``about:blank``).
    """
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    pages = book_pages(html)
    report = BookReport(pages, [p for p in pages if notebook_figures(p) is not None], sidebar_sample(html, pages))
    context = browser.new_context()
    page = _new_tab(context)  # one tab, taken from page to page: no new renderer process for each
    events = _watch(page)
    try:
        with serve(html) as base:
            for rel in pages:
                url = base + rel + (f"?q={SEARCH_WORD}" if rel == "search.html" else "")
                shot = SCREENSHOTS / (Path(rel).stem + ".png") if rel in report.chapters else None
                click = rel in report.clicked
                # sized on about:blank (where the previous page was left): resized with a page open,
                # the page would be laid out again for nothing (seconds of CPU for an API page)
                page.set_viewport_size(DESKTOP)
                page.goto(url, wait_until="load", timeout=LOAD_TIMEOUT_MS)
                if rel == "search.html":
                    with contextlib.suppress(PlaywrightTimeout):
                        page.wait_for_selector("#search-results li", timeout=SEARCH_TIMEOUT_MS)
                    report.search_hits = page.locator("#search-results li").count()

                def inspect(page=page, events=events, url=url, rel=rel, shot=shot):
                    render = inspect_page(page, events, url, base, html, notebook_figures(rel), shot)
                    if render:
                        report.renders[rel] = render
                    del events[:]  # reported with the render

                def on_phone(rel=rel, page=page):
                    cut = phone_problems(page)
                    if cut:
                        report.renders.setdefault(rel, []).extend(cut)

                sidebar = sidebar_checks(page, between=inspect, at_phone=on_phone, click=click)
                page.goto("about:blank")  # the page left: what it reported until then is its own
                if click:
                    sidebar += [f"after the clicks: {e}" for e in events]
                elif events:
                    report.renders.setdefault(rel, []).extend(f"after the inspection: {e}" for e in events)
                del events[:]
                if sidebar:
                    report.sidebars[rel] = sidebar
    finally:
        context.close()
    return report


def notebook_figures(html_page: str) -> int | None:
    """Image outputs the chapter notebook behind a built page has (None for other pages)."""
    nb = ROOT / Path(html_page).with_suffix(".ipynb")
    if not html_page.startswith("notebooks/") or not nb.exists():
        return None
    count = 0
    for cell in json.loads(nb.read_text(encoding="utf-8"))["cells"]:
        tags = set(cell.get("metadata", {}).get("tags", []))
        if cell["cell_type"] != "code" or tags & {"remove-output", "remove-cell"}:
            continue
        count += sum(1 for out in cell.get("outputs", []) if any(k.startswith("image/") for k in out.get("data", {})))
    return count


# ----------------------------------------------------------------------------- the tests
@needs_browser
def test_checks_catch_broken_pages(browser):
    context = browser.new_context()  # the pages' tabs in one context: not a context for each
    with serve(FIXTURES) as base, contextlib.closing(context):
        good = check_page(context, base + "good.html", base, FIXTURES, expected_figures=1)
        broken = check_page(context, base + "broken_image.html", base, FIXTURES, expected_figures=1)
        raw = check_page(context, base + "raw_tex.html", base, FIXTURES)
        live = check_page(context, base + "live_only.html", base, FIXTURES)
        figures_3d = check_page(context, base + "figure_3d.html", base, FIXTURES)
        tables = check_page(context, base + "bad_tables.html", base, FIXTURES, build_path="/home/builder/checkout")
        off = check_page(context, base + "off_machine.html", base, FIXTURES)
        no_sidebar = sidebar_problems(context, base + "good.html")
        small = check_page(context, base + "small_figure.html", base, FIXTURES, expected_figures=1)
        page, events = _open(context, base + "small_figure.html", PHONE)
        try:
            phone = phone_problems(page) + events
        finally:
            page.close()
    assert good == []
    assert small == [
        "figure shrunk to 50 % of its width (1200 px drawn, 600 px shown, its labels shrunk with it): wide_figure.png"
    ], small
    assert len(phone) == 1 and phone[0].startswith("phone: formula cut off without a scrollbar, 520 px wide"), phone
    assert phone[0].endswith('"a formula cut at the edge"'), phone
    assert "request off the machine: https://cdn.example.org/library.js" in off, off
    assert any(p.startswith("missing image: no_such_figure.png") for p in broken), broken
    assert any(p.startswith("HTTP 404") and "no_such_figure.png" in p for p in broken), broken
    assert any("0 figures shown of the notebook's 1" in p for p in broken), broken
    assert sum(p.startswith("raw TeX") for p in raw) == 2, raw
    assert "1 of 1 interactive 3D figures not drawn by plotly.js" in live, live
    # one drawn; one whose scene never asked for a WebGL context, one without points
    assert figures_3d == ["2 of 3 interactive 3D figures not drawn by plotly.js"], figures_3d
    assert any(p.startswith("1 widget output(s) shown, which need a kernel") for p in live), live
    assert tables == [
        "name broken inside itself in a summary table: DEFAULT_PARAMETERS_OF_A_CHAPTER",
        "the build's own folder shown to readers: /home/builder/checkout",
        "a missing value shown in a table cell: 'NaN'",
    ], tables
    # the fixture pages have no chapter list and no button for it
    assert no_sidebar == [
        "desktop: the chapter list is hidden before the click",
        "desktop: no visible button to toggle the chapter list",
        "phone: no visible button to toggle the chapter list",
    ], no_sidebar
    assert broken_links(
        base + "good.html",
        ["missing.html", "good.html#nowhere", "#top", "https://example.org/"],
        base,
        FIXTURES,
    ) == [
        "broken link 'missing.html': no file missing.html",
        "broken link 'good.html#nowhere': good.html has no #nowhere",
    ]


# The citations come first: they need the build but not the browser, so the build shows as this test's
# set-up in --durations and the page loads as the next one's.
def _plain(text: str) -> str:
    """A citation label without brackets, commas and repeated spaces, for comparison."""
    return " ".join(re.sub(r"[()\[\],]", "", text).split())


class _Citations(ElementFilter):
    """Only the citations of a page are built into its tree: the ``bibtex-citation`` spans and the links
    to the reference list, each with all it holds (a filter is asked about top-level tags only)."""

    def allow_tag_creation(self, nsprefix, name, attrs) -> bool:
        attrs = attrs or {}
        return (name == "span" and "bibtex-citation" in str(attrs.get("class", "")).split()) or (
            name == "a" and "bibliography.html#" in str(attrs.get("href", ""))
        )


def test_citations_match_the_reference_list(book):
    bibliography = BeautifulSoup((book / "book" / "bibliography.html").read_text(encoding="utf-8"), "html.parser")
    entries = {
        div["id"]: (div.select_one(".label").get_text().strip("[]"), div.get_text(" ", strip=True))
        for div in bibliography.select("div.citation")
    }
    assert len(entries) >= 10
    cited, mismatched = set(), []
    for rel in book_pages(book):
        text = (book / rel).read_text(encoding="utf-8")
        if "bibliography.html#" not in text:
            continue  # no citation on the page (the selector below would find none): not parsed
        soup = BeautifulSoup(text, "html.parser", parse_only=_Citations())
        for link in soup.select('a[href*="bibliography.html#"]'):
            target = link["href"].rsplit("#", 1)[1]
            cited.add(target)
            label = _plain(entries.get(target, ("(no entry)",))[0])
            # a parenthetical citation links "Author, year"; a textual one reads "Author (year)"
            # with only the year linked, so it is the whole citation that must carry the label
            span = link.find_parent("span", class_="bibtex-citation")
            shown = {_plain(link.get_text()), _plain(span.get_text()) if span is not None else ""}
            if label not in shown:
                mismatched.append(f"{rel}: {link.get_text()!r} links to the entry labelled {label!r}")
    assert not mismatched, "\n".join(mismatched)
    assert set(entries) == cited, f"listed but never cited: {sorted(entries[i][0] for i in set(entries) - cited)}"
    for _label, text in entries.values():
        assert not re.search(r"n\.d\.|not checked|not verified|inferred|not established", text), text


@pytest.fixture(scope="module")
def book_report(browser, book) -> BookReport:
    return inspect_book(browser, book)


@needs_browser
def test_every_page_renders(book, book_report):
    pages, chapters, report = book_report.pages, book_report.chapters, book_report.renders
    assert "book/intro.html" in pages and "book/bibliography.html" in pages and len(chapters) >= 3, pages
    assert redirect_target(book / "index.html") == "book/intro.html"
    for rel in DRAWN_3D_PAGES:  # WebGL is to draw the 3D figures of a page that has some
        assert rel in pages and "plotly-graph-div" in (book / rel).read_text(encoding="utf-8"), (
            f"{rel} (DRAWN_3D_PAGES) has no 3D figure: name a page that has"
        )
    assert not report, f"{len(report)} of {len(pages)} pages have problems:\n" + "\n".join(
        f"{rel}:\n  " + "\n  ".join(problems) for rel, problems in report.items()
    )
    assert all((SCREENSHOTS / (Path(rel).stem + ".png")).stat().st_size > 0 for rel in chapters)


@needs_browser
def test_sidebar_buttons_work(book_report):
    # every page checked, the buttons clicked on a page of each kind (page_kind still tells the kinds apart)
    assert {page_kind(rel) for rel in book_report.clicked} == {"chapter", "API reference", "book page"}, (
        book_report.clicked
    )
    report = book_report.sidebars
    assert not report, "\n".join(f"{rel}: {problems}" for rel, problems in report.items())


@needs_browser
def test_search_finds_a_word_of_the_book(book_report):
    # the search page is one of the pages inspect_book loads (with the query), so its problems are
    # test_every_page_renders'
    assert "search.html" in book_report.pages
    assert book_report.search_hits >= 1, f"the search page found no page for {SEARCH_WORD!r}"
