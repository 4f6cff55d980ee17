"""Sphinx configuration of the coursekeeper documentation site.

Build (warnings are errors)::

    pip install -e ".[docs]"
    python -m sphinx -W --keep-going -b html docs docs/_build/html

The API reference is generated from the numpydoc docstrings (``api.rst``), the pages
are the Markdown files of this folder (myst-parser), and the gallery runs the short
examples of ``docs/examples/`` (sphinx-gallery), each in a few seconds.
"""

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SRC = HERE.parent / "src"
if (SRC / "coursekeeper").is_dir():  # a checkout: document its own sources
    sys.path.insert(0, str(SRC))
os.environ.setdefault("MPLBACKEND", "Agg")

import coursekeeper  # noqa: E402

project = "coursekeeper"
author = "the coursekeeper authors"
copyright = "2026, the coursekeeper authors"
release = version = coursekeeper.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "report/report.md", "report/table1.md", "examples/README.rst",
                    "auto_examples/*.ipynb", "auto_examples/*.py", "**/*.zip",
                    "**.codeobj.json"]

# API reference: numpydoc renders the docstrings; members follow each module's __all__
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # the docstrings state types with their units
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# Markdown pages: headings get anchors for the in-page links of the existing docs
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "show_memory": False,
    "min_reported_time": 1e9,  # no execution-time table: it would differ between builds
    "write_computation_times": False,
}

try:
    import pydata_sphinx_theme  # noqa: F401

    html_theme = "pydata_sphinx_theme"
    html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
    # the pages are one flat toctree: the theme's left section bar would stay empty on
    # every page (the pages are in the top bar), so it goes and the content gets its width
    html_sidebars = {"**": []}
except ImportError:  # the build still works with Sphinx's own theme
    html_theme = "alabaster"
html_title = f"coursekeeper {release}"
html_static_path = ["_static"]
html_css_files = ["coursekeeper.css"]

# Module docstrings are written to be read in a terminal (``help(module)``): some carry
# underlined headings, which docutils refuses inside an automodule, and ``|d - d_hat|``
# absolute values, which it takes for substitutions. Rendered as bold lines and literal
# bars; numpydoc's own sections (Parameters, Notes ...) are left to numpydoc.
NUMPYDOC_SECTIONS = {"Parameters", "Returns", "Yields", "Receives", "Other Parameters",
                     "Raises", "Warns", "Warnings", "See Also", "Notes", "References",
                     "Examples", "Attributes", "Methods"}


def _plain_headings(app, what, name, obj, options, lines):
    import re

    if what != "module":
        return
    out = []
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        underline = re.fullmatch(r"([-=~^])\1{2,}", nxt.strip())
        if underline and line.strip() and line.strip() not in NUMPYDOC_SECTIONS:
            out.append(f"**{line.strip()}**")
            lines[i + 1] = ""
            continue
        if not line.lstrip().startswith(("|", "+")):
            line = re.sub(r"(?<![\\`|])\|(?=\S)([^|`\n]*?\S)\|(?![|_`])", r"\\|\1\\|", line)
        out.append(line)
    lines[:] = out


def setup(app):
    app.connect("autodoc-process-docstring", _plain_headings, priority=100)
