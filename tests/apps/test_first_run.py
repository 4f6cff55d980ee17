"""A first run explains itself: a compilation (cache miss) is announced with its expected
time and measured, a cache hit is silent (issue 14)."""

import json

import pytest

from coursekeeper.numerics import jit

# not pytest.importorskip("numba"): numba must be first imported through jit.import_numba,
# which sets the vector width first (the rest of the suite compiles in this process too)
if not jit.numba_available():
    pytest.skip("needs numba", allow_module_level=True)
pytestmark = pytest.mark.numba


def tiny(x):
    return 2.0 * x + 1.0


@pytest.fixture
def notices(monkeypatch, tmp_path):
    monkeypatch.setenv(jit.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setitem(jit._NOTICE, "told", False)
    monkeypatch.setitem(jit._NOTICE, "times", {})
    lines = []
    jit.set_compile_notice(lines.append)
    yield lines
    jit.set_compile_notice(None)


def test_a_compilation_is_announced_measured_and_remembered(notices, tmp_path):
    f = jit.njit(tiny)
    assert f(1.0) == 3.0
    assert len(notices) == 2
    assert notices[0].startswith("compiling the simulation engine (once, about ")
    assert f"{jit.DEFAULT_COMPILE_SECONDS:.0f} s for test_first_run.tiny" in notices[0]
    assert str(tmp_path / "cache") in notices[0]
    assert notices[1].startswith("compiled test_first_run.tiny in ")
    took = jit.compile_times()["test_first_run.tiny"]
    assert took > 0
    saved = list((tmp_path / "cache").rglob(jit.COMPILE_TIMES_FILE))
    assert len(saved) == 1
    assert json.loads(saved[0].read_text())["test_first_run.tiny"] == round(took, 2)


def test_a_cache_hit_is_silent_and_later_compiles_use_the_measured_time(notices):
    jit.njit(tiny)(1.0)  # compiles and caches
    notices.clear()
    jit.njit(tiny)(2.0)  # a new dispatcher: loads from the disk cache
    assert notices == []
    jit.njit(tiny)(1)  # another signature (int): compiles, announced as a later one
    assert notices[0].startswith("compiling test_first_run.tiny (about ")
    assert "simulation engine" not in notices[0]


def test_quiet_commands_are_silent(monkeypatch, tmp_path):
    from coursekeeper.apps.cli import main

    jit.set_compile_notice(print)
    assert main(["simulate", "--out", str(tmp_path / "o"), "--controllers", "pid",
                 "--duration", "1", "--dt", "0.05", "--quiet"]) == 0
    assert jit._NOTICE["callback"] is None


def other_tiny(x):
    return 3.0 * x - 1.0


def test_a_later_entry_point_is_announced_with_the_shorter_expected_time(notices):
    """The first-run notice said "about 10 s" for every law; the laws after the first take
    about 4 s (the kernels they share are compiled once): issue 23."""
    jit.njit(tiny)(1.0)
    notices.clear()
    jit.njit(other_tiny)(1.0)  # never compiled in this cache folder: no measured time
    assert notices[0] == (f"compiling test_first_run.other_tiny (about "
                          f"{jit.DEFAULT_LATER_COMPILE_SECONDS:.0f} s)")
    assert jit.DEFAULT_LATER_COMPILE_SECONDS < jit.DEFAULT_COMPILE_SECONDS
