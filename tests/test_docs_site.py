"""The documentation site builds with warnings as errors (Sphinx, numpydoc, myst-parser,
sphinx-gallery), its API reference covers every module, and its examples run.

Built in a copy of ``docs/`` (sphinx-gallery writes its pages into the source folder),
skipped where the ``docs`` extra is not installed (``pip install -e ".[docs]"``).
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from package_modules import MODULES

ROOT = Path(__file__).parent.parent
DOCS = ROOT / "docs"


def test_api_reference_names_every_module():
    api = (DOCS / "api.rst").read_text()
    named = set(re.findall(r"^\.\. automodule:: (\S+)$", api, re.M))
    assert named == set(MODULES)


def test_every_page_is_in_the_table_of_contents():
    index = (DOCS / "index.md").read_text()
    pages = {p.stem for p in DOCS.glob("*.md")} - {"index"}
    listed = set(re.findall(r"^([a-z_]+)$", index, re.M))
    assert pages <= listed


@pytest.mark.slow
def test_site_builds_with_warnings_as_errors(tmp_path):
    for name in ("sphinx", "numpydoc", "myst_parser", "sphinx_gallery"):
        pytest.importorskip(name)
    pytest.importorskip("gymnasium")
    pytest.importorskip("pynmea2")
    src = tmp_path / "docs"
    shutil.copytree(DOCS, src, ignore=shutil.ignore_patterns("_build", "auto_examples"))
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "MPLBACKEND": "Agg"}
    out = tmp_path / "html"
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b",
                           "html", str(src), str(out)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    api = (out / "api.html").read_text()
    for name in ("clear_winner", "figure_rudder", "autopilot_status", "AsmcNdoAutopilot",
                 "set_compile_notice"):
        assert name in api, name
    assert "rad/s^2" in api or "rad/s²" in api  # the docstrings' units came through
    for page in ("physics", "wave_loads", "configuration", "first_run"):
        assert (out / f"{page}.html").is_file()
    config = (out / "configuration.html").read_text()
    assert "coursekeeper.css" in config  # wide tables wrap or scroll, never cut off
    assert (out / "_static" / "coursekeeper.css").is_file()
    if "pydata" in config:  # no empty section bar beside the content on a wide screen
        assert "bd-sidebar-primary bd-sidebar hide-on-wide" in config
    examples = sorted((out / "auto_examples").glob("plot_*.html"))
    assert [p.stem for p in examples] == sorted(p.stem for p in DOCS.glob("examples/plot_*.py"))
    images = list((out / "_images").glob("sphx_glr_plot_*.png"))
    assert len(images) >= len(examples)  # every example drew its figure
