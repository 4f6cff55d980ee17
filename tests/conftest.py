"""Shared fixtures and markers of the test suite.

Layout: one folder per subpackage (``ship/``, ``waves/``, ``autopilots/``,
``engine/``, ``numerics/``, ``nmea/``, ``apps/``); the package-wide checks
(architecture, public API, docstrings, documentation snippets) and the Gymnasium
environment sit at the top.

Markers (``pyproject.toml``):

* ``numba`` - needs the compiled engine; skipped, with the reason, where numba is not
  installed (or ``COURSEKEEPER_NO_NUMBA`` is set);
* ``slow`` - takes more than about two seconds; ``pytest -m "not slow"`` gives a quick
  run of the rest.
"""

import numpy as np
import pytest

from coursekeeper.numerics.jit import numba_available
from coursekeeper.ship.hull import naval_vessel_sections
from coursekeeper.ship.vessel import NAVAL_VESSEL
from coursekeeper.waves.rao_loads import rao_wave_loads
from coursekeeper.waves.sea import realise
from coursekeeper.waves.spectra import SeaState
from coursekeeper.waves.strip import strip_wave_load


def pytest_collection_modifyitems(config, items):
    if numba_available():
        return
    skip = pytest.mark.skip(reason="needs numba (pip install 'coursekeeper[fast]')")
    for item in items:
        if "numba" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def model():
    """Eq 9 of the naval vessel at 15 kn (the paper's design model and plant)."""
    return NAVAL_VESSEL.steering_model()


@pytest.fixture(scope="session")
def paper_sea():
    """The paper's sea: ITTC, Hs 4 m, T1 8 s, 60 components, 135 deg."""
    return SeaState()


@pytest.fixture(scope="session")
def paper_load(paper_sea):
    """Strip-theory yaw moment (eq 14, corrected) of the paper's sea, seed 1."""
    components = realise(paper_sea, np.random.default_rng(1))
    return strip_wave_load(components, paper_sea.heading, NAVAL_VESSEL.speed,
                           naval_vessel_sections())


@pytest.fixture(scope="session")
def rao_loads_of(paper_sea):
    """``rao_loads_of(seed)``: the RAO sway, roll and yaw loads of the paper's sea."""
    cache = {}

    def make(seed):
        if seed not in cache:
            cache[seed] = rao_wave_loads(realise(paper_sea, seed), paper_sea.heading,
                                         NAVAL_VESSEL.speed)
        return cache[seed]

    return make
