# Jupyter Book 1.x configuration (jupyter-book < 2). Build with `make book`.
title: "Robot object perception, rebuilt in simulation"
author: The recoglib authors
copyright: "2026"
only_build_toc_files: true
exclude_patterns: [".venv/*", "_build/*", "data/*", "tests/*", "benchmarks/*", "vendor/*", "book/_ext/*",
                   "**/.ipynb_checkpoints"]

# The stored outputs are the book's outputs: `make test` re-executes every notebook and fails
# when a stored output is stale, and `make execute` refreshes them.
execute:
  execute_notebooks: "off"

bibtex_bibfiles:
  - book/references.bib

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist
    - substitution

latex:
  latex_documents:
    targetname: recoglib-book.tex

repository:
  path_to_book: .
  branch: main

launch_buttons:
  notebook_interface: jupyterlab

html:
  use_issues_button: false
  use_repository_button: false
  use_download_button: true
  home_page_in_navbar: true

sphinx:
  # book/_ext/recoglib_book.py: the author-year citation and bibliography style, and no inline
  # script declared twice on a page; plotly.min.js copied once into _static from the installed
  # plotly package (html_static_path) and loaded by the pages with an interactive 3D figure.
  local_extensions:
    recoglib_book: book/_ext
    # book/_ext/recoglib_api.py: the API reference pages (book/api/generated, one per package).
    recoglib_api: book/_ext
  extra_extensions:
    - sphinx.ext.autodoc
    - sphinx.ext.autosummary
    - sphinx.ext.napoleon
  config:
    # The API reference: one page per package listed here (adding a package is adding its line).
    recoglib_api_packages:
      - recoglib
      - recoglib.book
      - recoglib.capstone
      - recoglib.cues
      - recoglib.dorsal
      - recoglib.loc
      - recoglib.openended
      - recoglib.sim
      - recoglib.v4
      - recoglib.tasknet
      - recoglib.weight
    autosummary_generate: false
    autodoc_typehints: description
    autodoc_preserve_defaults: true
    add_module_names: false
    python_maximum_signature_line_length: 80
    napoleon_google_docstring: false
    napoleon_use_ivar: true
    # objects are not toc entries: the per-page contents list the modules, and every page of the
    # book renders the site toctree (thousands of object entries made every page slow to write)
    toc_object_entries: false
    bibtex_reference_style: recoglib_authoryear
    bibtex_default_style: recoglib_authoryear
    # MathJax 3 served with the book, so formulas render without network: the pinned npm package
    # that `make book` / `make test` install under vendor/npm (Makefile, MATHJAX_VERSION); its
    # folder is copied to _static/mathjax, and a relative mathjax_path is taken from _static.
    html_static_path: ["vendor/npm/node_modules"]
    mathjax_path: mathjax/es5/tex-mml-chtml.js
    # No general index: the book defines no index entries, and an empty index page helps no one.
    html_use_index: false
    numfig: true
    math_number_all: false
    html_show_sourcelink: true
    nb_merge_streams: true
    # Widgets (recoglib.widgets) need a kernel: their cells are `remove-output` in the book, and
    # the widget manager is never loaded from a CDN (myst-nb's default) -- the book needs no network.
    nb_ipywidgets_js: {}
    # A 3D figure (recoglib.plotting3d) is stored as plotly JSON, which a live JupyterLab draws,
    # and as HTML without plotly.js, which the book shows with the plotly.min.js it serves.
    nb_mime_priority_overrides:
      - ["html", "text/html", 0]
    suppress_warnings: ["mystnb.unknown_mime_type"]
