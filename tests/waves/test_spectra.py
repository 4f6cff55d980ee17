"""Physics of the wave spectra: heights, periods, peaks, bands and validation."""

import math
import warnings

import numpy as np
import pytest
from scipy import integrate, special

from coursekeeper.waves.spectra import (
    BAND_TAIL_FRACTION,
    SeaState,
    ittc,
    ittc_peak_frequency,
    jonswap,
    jonswap_dnv_factor,
    mean_period,
    pierson_moskowitz,
    spectral_moment,
)


def quad_moment(fn, n=0, lo=1e-3, hi=1e4, peak=None):
    """Adaptive integral of omega^n S(omega), split around the peak so a sharp peak is seen."""
    cuts = [lo, hi]
    if peak is not None:
        cuts += [c * peak for c in (0.5, 0.9, 1.0, 1.1, 1.5, 3.0, 10.0)]
    cuts = sorted(c for c in set(cuts) if lo <= c <= hi)
    return sum(
        integrate.quad(lambda w: w**n * fn(w), a, b, epsabs=0.0, epsrel=1e-11, limit=500)[0]
        for a, b in zip(cuts[:-1], cuts[1:], strict=True)
    )


@pytest.mark.parametrize("hs, t1", [(4.0, 8.0), (1.5, 5.0), (9.0, 13.0)])
def test_ittc_m0_analytic_and_hs(hs, t1):
    m0 = quad_moment(lambda w: ittc(w, hs, t1), peak=ittc_peak_frequency(t1))
    # m0 = A / (4 B) with A = 173 hs^2 / t1^4, B = 691 / t1^4 (substitute s = B w^-4).
    assert m0 == pytest.approx(173.0 * hs**2 / (4.0 * 691.0), rel=1e-8)
    # The rounded ITTC constants give 4 sqrt(m0) = 1.00072 hs.
    assert 4.0 * math.sqrt(m0) == pytest.approx(hs, rel=1e-3)
    assert 4.0 * math.sqrt(m0) / hs == pytest.approx(4.0 * math.sqrt(173.0 / 2764.0), rel=1e-8)


def test_ittc_square_on_hs():
    # The printed eq 10 is linear in hs; the corrected spectrum must scale with hs^2.
    w = np.linspace(0.3, 3.0, 50)
    np.testing.assert_allclose(ittc(w, 6.0, 8.0), 9.0 * ittc(w, 2.0, 8.0), rtol=1e-13)


@pytest.mark.parametrize("t1", [5.0, 8.0, 12.0])
def test_ittc_mean_period_and_peak(t1):
    fn = lambda w: ittc(w, 4.0, t1)  # noqa: E731
    wp = ittc_peak_frequency(t1)
    m0 = quad_moment(fn, 0, peak=wp)
    m1 = quad_moment(fn, 1, peak=wp, hi=4000.0)
    assert 2.0 * math.pi * m0 / m1 == pytest.approx(t1, rel=1e-3)
    # Closed form T1 = 2 pi t1 / (691^(1/4) Gamma(3/4)).
    assert 2.0 * math.pi * m0 / m1 == pytest.approx(
        2.0 * math.pi * t1 / (691.0**0.25 * special.gamma(0.75)), rel=1e-6
    )
    assert wp == pytest.approx((4.0 * 691.0 / 5.0) ** 0.25 / t1, rel=1e-14)
    w = np.linspace(0.5 * wp, 2.0 * wp, 200001)
    assert w[np.argmax(fn(w))] == pytest.approx(wp, rel=1e-4)


@pytest.mark.parametrize("spectrum", ["pm", "jonswap"])
@pytest.mark.parametrize("hs, tp", [(4.0, 8.0), (2.0, 6.0), (11.0, 15.0)])
def test_pm_jonswap_hs_and_peak(spectrum, hs, tp):
    fn = (lambda w: pierson_moskowitz(w, hs, tp)) if spectrum == "pm" else (
        lambda w: jonswap(w, hs, tp))
    wp = 2.0 * math.pi / tp
    m0 = quad_moment(fn, peak=wp)
    assert 4.0 * math.sqrt(m0) == pytest.approx(hs, rel=1e-6)
    w = np.linspace(0.5 * wp, 2.0 * wp, 200001)
    assert w[np.argmax(fn(w))] == pytest.approx(wp, rel=1e-4)


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0])
def test_jonswap_normalisation_and_dnv_factor(gamma):
    tp = 9.0
    wp = 2.0 * math.pi / tp
    m0 = quad_moment(lambda w: jonswap(w, 3.0, tp, gamma=gamma), peak=wp)
    assert 4.0 * math.sqrt(m0) == pytest.approx(3.0, rel=1e-6)
    # Exact factor = S_J / (S_PM gamma^r) far from the peak, where gamma^r = 1.
    w_far = 4.0 * wp
    exact = jonswap(w_far, 3.0, tp, gamma=gamma) / pierson_moskowitz(w_far, 3.0, tp)
    # The DNV approximation 1 - 0.287 ln(gamma) is within 0.3 % for gamma <= 5.
    assert jonswap_dnv_factor(gamma) == pytest.approx(exact, rel=3e-3)
    if gamma == 1.0:
        np.testing.assert_allclose(
            jonswap(np.linspace(0.2, 3, 30), 3.0, tp, gamma=1.0),
            pierson_moskowitz(np.linspace(0.2, 3, 30), 3.0, tp), rtol=1e-9)


def test_jonswap_is_peakier_than_pm():
    tp = 8.0
    wp = 2.0 * math.pi / tp
    assert jonswap(wp, 4.0, tp) / pierson_moskowitz(wp, 4.0, tp) > 2.0


@pytest.mark.parametrize("fn", [
    lambda w: ittc(w, 4.0, 8.0),
    lambda w: pierson_moskowitz(w, 4.0, 8.0),
    lambda w: jonswap(w, 4.0, 8.0),
])
def test_non_positive_and_tiny_frequencies_give_zero_without_warnings(fn):
    w = np.array([-3.0, -1e-300, 0.0, 1e-300, 1e-80, 1e-3, 0.05])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = fn(w)
    assert s.shape == w.shape
    np.testing.assert_array_equal(s, 0.0)
    assert fn(0.0) == 0.0


def test_shape_preserved_and_calm():
    w = np.linspace(0.1, 2.0, 12).reshape(3, 4)
    assert ittc(w, 4.0, 8.0).shape == (3, 4)
    np.testing.assert_array_equal(ittc(w, 0.0, 8.0), 0.0)


def test_spectral_moment_and_mean_period_on_grid():
    w = np.linspace(0.01, 40.0, 400001)
    s = ittc(w, 4.0, 8.0)
    assert spectral_moment(s, w, 0) == pytest.approx(173.0 * 16.0 / 2764.0, rel=1e-5)
    assert mean_period(s, w) == pytest.approx(8.0, rel=1e-3)
    with pytest.raises(ValueError, match="shape"):
        spectral_moment(s[:-1], w)


@pytest.mark.parametrize("spectrum", ["ittc", "pm", "jonswap"])
def test_default_band_holds_all_but_tail_fraction(spectrum):
    sea = SeaState(spectrum=spectrum)
    lo, hi = sea.band
    fn = sea.spectrum_function
    total = quad_moment(fn, peak=sea.peak_frequency)
    below = quad_moment(fn, lo=1e-3, hi=lo, peak=sea.peak_frequency)
    above = total - quad_moment(fn, lo=1e-3, hi=hi, peak=sea.peak_frequency)
    assert below / total == pytest.approx(0.5 * BAND_TAIL_FRACTION, rel=1e-4)
    assert above / total == pytest.approx(0.5 * BAND_TAIL_FRACTION, rel=1e-3)
    assert sea.m0(band_only=True) / sea.m0() == pytest.approx(1.0 - BAND_TAIL_FRACTION, rel=1e-6)
    assert 4.0 * math.sqrt(sea.m0()) == pytest.approx(4.0, rel=1e-3)


def test_default_band_numbers_for_the_paper_sea():
    lo, hi = SeaState().band
    assert lo == pytest.approx(0.386, abs=1e-3)
    assert hi == pytest.approx(4.286, abs=1e-3)
    assert SeaState(omega_min=0.2, omega_max=3.0).band == (0.2, 3.0)


def test_seastate_dispatch_matches_functions():
    w = np.linspace(0.2, 3.0, 40)
    np.testing.assert_array_equal(SeaState("ittc", 3.0, 7.0).spectrum_values(w), ittc(w, 3.0, 7.0))
    np.testing.assert_array_equal(
        SeaState("pm", 3.0, 7.0).spectrum_values(w), pierson_moskowitz(w, 3.0, 7.0))
    np.testing.assert_array_equal(
        SeaState("jonswap", 3.0, 7.0, gamma=2.0).spectrum_values(w), jonswap(w, 3.0, 7.0, 2.0))
    # ITTC period is T1, PM period is Tp: the peaks differ for the same number.
    assert SeaState("ittc").peak_frequency < SeaState("pm").peak_frequency


@pytest.mark.parametrize("kwargs, field", [
    ({"hs": -1.0}, "hs"),
    ({"period": float("nan")}, "period"),
    ({"period": 0.0}, "period"),
    ({"spectrum": "bretschneider"}, "spectrum"),
    ({"heading": float("inf")}, "heading"),
    ({"n_components": 0}, "n_components"),
    ({"n_components": 2.5}, "n_components"),
    ({"omega_min": -0.1}, "omega_min"),
    ({"omega_min": 2.0, "omega_max": 1.0}, "omega_max"),
    ({"gamma": 0.5}, "gamma"),
    ({"random_frequencies": "yes"}, "random_frequencies"),
])
def test_seastate_validation_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        SeaState(**kwargs)


def test_seastate_calm_and_frozen():
    sea = SeaState(hs=0.0)
    assert sea.m0() == 0.0
    with pytest.raises(AttributeError):
        sea.hs = 1.0  # type: ignore[misc]


def test_function_validation_names_the_field():
    with pytest.raises(ValueError, match="hs must be >= 0, got -1.0"):
        ittc(1.0, -1.0, 8.0)
    with pytest.raises(ValueError, match="t1"):
        ittc(1.0, 4.0, float("nan"))
    with pytest.raises(ValueError, match="tp"):
        pierson_moskowitz(1.0, 4.0, -2.0)
    with pytest.raises(ValueError, match="gamma"):
        jonswap(1.0, 4.0, 8.0, gamma=0.9)
