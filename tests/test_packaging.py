"""The wheel holds the whole package and its data, and installs and runs on its own.

Built from a copy of the repository's files (nothing is written into the checkout) with
the build backend of ``pyproject.toml``; installed alone into a folder put first on the
path, so that it runs with this environment's numpy, scipy and matplotlib but not the
checkout.
"""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from package_modules import MODULES

ROOT = Path(__file__).parent.parent


@pytest.mark.slow
def test_wheel_holds_every_module_and_data_file_and_runs(tmp_path):
    pytest.importorskip("setuptools")
    pytest.importorskip("wheel")
    copy = tmp_path / "repo"
    shutil.copytree(ROOT / "src", copy / "src",
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, copy / name)
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(copy), "--no-deps",
                    "--no-build-isolation", "-q", "-w", str(tmp_path / "dist")], check=True,
                   cwd=tmp_path)
    (wheel,) = (tmp_path / "dist").glob("coursekeeper-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    modules = {m.replace(".", "/") + (".py" if m.replace(".", "/") + ".py" in names
                                       else "/__init__.py") for m in MODULES}
    assert modules <= names
    packaged = {f"coursekeeper/data/{p.name}" for p in (ROOT / "src/coursekeeper/data").iterdir()
                if p.suffix in (".json", ".csv", ".md")}
    assert packaged and packaged <= names
    target = tmp_path / "site"  # the wheel installed alone; numpy & co from this environment
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-index",
                    "--target", str(target), str(wheel)], check=True, cwd=tmp_path)
    # numpy engine: a fresh install would compile the numba kernels first (a minute)
    run_env = {**os.environ, "PYTHONPATH": str(target), "COURSEKEEPER_NO_NUMBA": "1"}
    probe = "import coursekeeper; print(coursekeeper.__file__)"
    where = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                           check=True, cwd=tmp_path, env=run_env)
    assert where.stdout.startswith(str(target))  # the installed wheel, not the checkout
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "coursekeeper.apps.cli", "simulate",
                           "--duration", "2", "--controllers", "asmc_ndo", "--out", str(out),
                           "--quiet"], capture_output=True, text=True, cwd=tmp_path, env=run_env)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (out / "metrics.json").is_file() and (out / "table1.md").is_file()
    assert (target / "bin" / "coursekeeper").is_file()  # the console script
