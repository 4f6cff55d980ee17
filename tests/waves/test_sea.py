"""Physics of the sea realisation: energy, reproducibility, kinematics, encounter frequency."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coursekeeper.units import G_STANDARD, KNOT
from coursekeeper.waves.sea import (
    WaveComponents,
    elevation,
    encounter_frequency,
    realise,
    wave_number,
)
from coursekeeper.waves.spectra import SeaState


def test_components_follow_eq_11_on_band_centres():
    sea = SeaState()
    c = realise(sea, np.random.default_rng(3))
    lo, hi = sea.band
    assert c.n_components == 60
    d = (hi - lo) / 60
    np.testing.assert_allclose(c.d_omega, d, rtol=1e-12)
    np.testing.assert_allclose(c.omega, lo + (np.arange(60) + 0.5) * d, rtol=1e-12)
    np.testing.assert_allclose(c.amplitude, np.sqrt(2.0 * sea.spectrum_values(c.omega) * d),
                               rtol=1e-12)
    assert np.all((c.phase >= 0.0) & (c.phase < 2.0 * math.pi))


@pytest.mark.parametrize("spectrum", ["ittc", "pm", "jonswap"])
def test_component_variance_matches_band_m0(spectrum):
    sea = SeaState(spectrum=spectrum)
    c = realise(sea, 1)
    # Midpoint rule over 60 bands: within 1.5 % of the band's m0 (ITTC 0.03 %).
    assert c.variance == pytest.approx(sea.m0(band_only=True), rel=1.5e-2)
    assert 4.0 * math.sqrt(c.variance) == pytest.approx(sea.hs, rel=1e-2)


@pytest.mark.parametrize("random_frequencies", [False, True])
def test_sample_variance_of_long_record_matches_m0(random_frequencies):
    sea = SeaState(random_frequencies=random_frequencies)
    c = realise(sea, 11)
    t = np.arange(0.0, 30000.0, 0.3)
    zeta = elevation(c, t)
    assert np.mean(zeta) == pytest.approx(0.0, abs=0.02)
    # Over a record much longer than 2 pi / d_omega the cross terms average out.
    assert np.var(zeta) == pytest.approx(c.variance, rel=1e-2)
    if not random_frequencies:
        assert np.var(zeta) == pytest.approx(sea.m0(band_only=True), rel=2e-2)


def test_random_frequencies_are_unbiased_for_m0():
    # E[S(omega_i) d_omega] over a uniform omega_i in the band is the band's integral.
    sea = SeaState(random_frequencies=True)
    mean_var = np.mean([realise(sea, seed).variance for seed in range(60)])
    assert mean_var == pytest.approx(sea.m0(band_only=True), rel=1e-2)


def test_same_seed_same_sea_and_different_seed_different_phases():
    sea = SeaState(random_frequencies=True)
    a = realise(sea, np.random.default_rng(42))
    b = realise(sea, np.random.default_rng(42))
    c = realise(sea, 42)  # int seeds go through default_rng
    for name in ("omega", "amplitude", "phase", "d_omega"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        np.testing.assert_array_equal(getattr(a, name), getattr(c, name))
    d = realise(sea, 43)
    assert np.all(a.phase != d.phase)
    assert not np.array_equal(a.omega, d.omega)


def test_random_frequencies_stay_inside_their_bands_and_keep_phases():
    sea = SeaState(random_frequencies=True, n_components=200)
    c = realise(sea, 5)
    lo, hi = sea.band
    edges = np.linspace(lo, hi, 201)
    assert np.all(c.omega >= edges[:-1]) and np.all(c.omega < edges[1:])
    offsets = (c.omega - edges[:-1]) / np.diff(edges)
    # Uniform offsets: not all at the centre, mean near 1/2.
    assert np.std(offsets) > 0.2
    assert np.mean(offsets) == pytest.approx(0.5, abs=0.07)
    fixed = realise(SeaState(n_components=200), 5)
    np.testing.assert_array_equal(c.phase, fixed.phase)


def test_calm_sea_is_flat():
    c = realise(SeaState(hs=0.0), 1)
    np.testing.assert_array_equal(c.amplitude, 0.0)
    np.testing.assert_array_equal(elevation(c, np.linspace(0, 100, 11)), 0.0)


def test_rng_must_be_generator_or_int():
    with pytest.raises(ValueError, match="rng"):
        realise(SeaState(), 1.5)
    with pytest.raises(ValueError, match="rng"):
        realise(SeaState(), None)


def test_elevation_sum_of_eq_12_at_origin():
    c = realise(SeaState(), 2)
    t = np.array([0.0, 1.3, 17.0])
    expected = [np.sum(c.amplitude * np.cos(c.omega * ti + c.phase)) for ti in t]
    np.testing.assert_allclose(elevation(c, t), expected, rtol=1e-12, atol=1e-12)
    assert isinstance(elevation(c, 1.0), float)


@pytest.mark.parametrize("beta_deg", [0.0, 45.0, 90.0, 135.0, 180.0, -60.0])
def test_moving_frame_sees_the_earth_fixed_sea(beta_deg):
    # At body point (x, y) and time t the ship-borne elevation equals the earth-fixed
    # elevation at X = x + U t: this ties eq 12 and eq 13 to the frame kinematics.
    beta = math.radians(beta_deg)
    u = 15.0 * KNOT
    c = realise(SeaState(heading=beta, random_frequencies=True), 9)
    t = np.linspace(0.0, 120.0, 7)
    x, y = 12.0, -3.0
    moving = elevation(c, t, x=x, y=y, heading=beta, speed=u)
    fixed = elevation(c, t, x=x + u * t, y=y, heading=beta, speed=0.0)
    np.testing.assert_allclose(moving, fixed, rtol=1e-9, atol=1e-9)


def test_head_sea_crests_travel_towards_minus_x():
    # A single component in head seas (beta = pi), ship at rest: the crest at x = 0 and
    # t = 0 is found at x = -c dt a time dt later (c = omega / k, the phase speed).
    w = 0.8
    c = WaveComponents([w], [1.0], [0.0], [0.01])
    speed_c = w / wave_number(w)
    dt = 2.0
    assert elevation(c, 0.0, x=0.0, heading=math.pi) == pytest.approx(1.0)
    assert elevation(c, dt, x=-speed_c * dt, heading=math.pi) == pytest.approx(1.0)
    assert elevation(c, dt, x=+speed_c * dt, heading=math.pi) < 0.99
    # Beam seas from port (beta = pi/2) travel towards +y (starboard).
    assert elevation(c, dt, y=speed_c * dt, heading=math.pi / 2) == pytest.approx(1.0)


def test_wave_number_deep_water():
    w = np.array([0.5, 1.0, 2.0])
    np.testing.assert_allclose(wave_number(w), w**2 / G_STANDARD)
    # Dispersion: phase speed g / omega.
    np.testing.assert_allclose(w / wave_number(w), G_STANDARD / w)


def test_encounter_frequency_special_cases():
    w = np.linspace(0.2, 3.0, 15)
    u = 15.0 * KNOT
    np.testing.assert_allclose(encounter_frequency(w, u, math.pi / 2), w, atol=1e-12)
    np.testing.assert_array_equal(encounter_frequency(w, 0.0, 2.0), w)
    assert np.all(encounter_frequency(w, u, math.pi) > w)  # head seas
    assert np.all(encounter_frequency(w, u, 0.0) < w)  # following seas
    # Following seas: the ship overtakes waves slower than U (omega > g / U): w_e < 0.
    fast = G_STANDARD / u * 1.5
    assert encounter_frequency(fast, u, 0.0) < 0.0
    assert encounter_frequency(G_STANDARD / u, u, 0.0) == pytest.approx(0.0, abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    w=st.floats(0.01, 5.0),
    u=st.floats(0.0, 20.0),
    beta=st.floats(-2 * math.pi, 2 * math.pi),
)
def test_encounter_frequency_is_w_minus_kUcosb(w, u, beta):
    assert encounter_frequency(w, u, beta) == pytest.approx(
        w - wave_number(w) * u * math.cos(beta), rel=1e-12, abs=1e-12)


def test_encounter_frequency_broadcasts():
    w = np.linspace(0.3, 2.0, 5)[:, None]
    beta = np.array([0.0, math.pi / 2, math.pi])[None, :]
    we = encounter_frequency(w, 7.7, beta)
    assert we.shape == (5, 3)
    np.testing.assert_allclose(we[:, 1], w[:, 0], atol=1e-12)


@pytest.mark.parametrize("kwargs, field", [
    ({"omega": [-1.0]}, "omega"),
    ({"amplitude": [-0.1]}, "amplitude"),
    ({"phase": [float("nan")]}, "phase"),
    ({"d_omega": [0.0]}, "d_omega"),
])
def test_wave_components_validation(kwargs, field):
    base = {"omega": [1.0], "amplitude": [0.5], "phase": [0.1], "d_omega": [0.05]}
    base.update(kwargs)
    with pytest.raises(ValueError, match=field):
        WaveComponents(**base)
    with pytest.raises(ValueError, match="shape"):
        WaveComponents([1.0, 2.0], [0.5], [0.1], [0.05])


def test_with_phases_is_the_realisation_with_those_phases():
    sea = SeaState()
    base = realise(sea, 1)
    phase = np.random.default_rng(7).uniform(0, 2 * np.pi, sea.n_components)
    got = base.with_phases(phase)
    for name in ("omega", "amplitude", "d_omega"):
        np.testing.assert_array_equal(getattr(got, name), getattr(base, name))
    np.testing.assert_array_equal(got.phase, phase)
    assert not got.phase.flags.writeable and got.phase is not phase
    # a fixed-frequency realisation is the base's components with its own first draw
    np.testing.assert_array_equal(
        realise(sea, 5).phase,
        base.with_phases(np.random.default_rng(5).uniform(0, 2 * np.pi, sea.n_components)).phase)
    with pytest.raises(ValueError, match="phase"):
        base.with_phases([0.0, 1.0])
