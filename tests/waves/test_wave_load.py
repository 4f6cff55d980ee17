"""WaveLoad: the wave yaw moment of eq 14 as components."""

import numpy as np
import pytest

from coursekeeper.waves.wave_load import WaveLoad


def _load(seed=0, n=7):
    rng = np.random.default_rng(seed)
    return WaveLoad(rng.uniform(0.2, 2.0, n), rng.normal(0, 1e6, n), rng.normal(0, 1e6, n),
                    rng.uniform(0, 2 * np.pi, n))


def test_with_phases_is_the_load_built_afresh_with_those_phases():
    load = _load()
    phase = np.random.default_rng(1).uniform(0, 2 * np.pi, load.n_components)
    got = load.with_phases(phase)
    fresh = WaveLoad(load.omega_e, load.cos_amp, load.sin_amp, phase)
    t = np.linspace(0.0, 60.0, 241)
    np.testing.assert_array_equal(got(t), fresh(t))
    np.testing.assert_array_equal(got.phase, phase)
    assert got.phase is not phase and not got.phase.flags.writeable  # a read-only copy
    phase[0] += 1.0
    assert got.phase[0] != phase[0]
    np.testing.assert_array_equal(load(t), _load()(t))  # the original is untouched


def test_a_load_copies_the_callers_writable_arrays():
    omega = np.array([0.5, 1.0])
    load = WaveLoad(omega, np.ones(2), np.zeros(2), np.zeros(2))
    omega[0] = 7.0  # still the caller's, writable, and not the load's
    assert load.omega_e[0] == 0.5 and not load.omega_e.flags.writeable


@pytest.mark.parametrize("phase, match", [([0.0, 1.0], "shape"), ([np.nan] * 7, "phase")])
def test_with_phases_refuses_bad_phases(phase, match):
    with pytest.raises(ValueError, match=match):
        _load().with_phases(phase)
