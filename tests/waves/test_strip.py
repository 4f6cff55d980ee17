"""Strip-theory Froude-Krylov yaw moment (eq 14 corrected) against a direct pressure integral."""

import math

import numpy as np
import pytest
from scipy import integrate

from coursekeeper.ship.hull import HullSections, box_hull, parametric_hull
from coursekeeper.units import G_STANDARD, KNOT
from coursekeeper.waves.sea import WaveComponents, encounter_frequency, realise, wave_number
from coursekeeper.waves.spectra import SeaState
from coursekeeper.waves.strip import (
    depth_factor_values,
    numerical_box_yaw_moment,
    printed_strip_yaw_coefficients,
    strip_wave_load,
    strip_yaw_coefficients,
)

RHO = 1014.0
RHO_G = RHO * G_STANDARD
K_GRID = np.array([0.005, 0.02, 0.05, 0.1, 0.2, 0.5])
HEADINGS = np.radians([45.0, 90.0, 135.0, 180.0, 0.0, -60.0, 10.0])


def numeric_coefficients(k, beta, hull, **kw):
    """(d1, d2) from the pressure integral: N(theta0) = d1 cos(theta0) + d2 sin(theta0)."""
    return (numerical_box_yaw_moment(k, beta, hull, 0.0, RHO, **kw),
            numerical_box_yaw_moment(k, beta, hull, 0.5 * math.pi, RHO, **kw))


def amplitude_scale(k, beta, hull):
    """An upper bound of |N| per unit amplitude, N m/m: 2 rho g sum |x| T |sin(kB sin b/2)| dx."""
    s = np.abs(np.sin(0.5 * np.asarray(k)[..., None] * hull.breadth * np.sin(beta)))
    return 2.0 * RHO_G * np.sum(np.abs(hull.x) * hull.draught * s * hull.dx, axis=-1)


def test_numerical_integral_against_scipy_dblquad():
    # Check the Gauss-Legendre pressure integral itself on a two-section stepped hull.
    hull = HullSections([-5.0, 6.0], [4.0, 7.0], [3.0, 1.5])
    k, beta, th = 0.15, math.radians(120.0), 0.7
    total = 0.0
    for xj, bj, tj, dxj in zip(hull.x, hull.breadth, hull.draught, hull.dx, strict=True):
        def f(z, x, bj=bj):
            p = lambda y: RHO_G * math.exp(-k * z) * math.cos(  # noqa: E731
                th - k * x * math.cos(beta) - k * y * math.sin(beta))
            return x * (p(-0.5 * bj) - p(0.5 * bj))
        val, _ = integrate.dblquad(f, xj - 0.5 * dxj, xj + 0.5 * dxj, 0.0, tj, epsabs=1e-6,
                                   epsrel=1e-11)
        total += val
    assert numerical_box_yaw_moment(k, beta, hull, th, RHO) == pytest.approx(total, rel=1e-9)


@pytest.mark.parametrize("beta", HEADINGS, ids=lambda b: f"{math.degrees(b):.0f}deg")
def test_closed_form_matches_pressure_integral_on_fine_box(beta):
    hull = box_hull(50.0, 8.0, 2.5, 200, x_centre=3.0)  # dx = 0.25 m
    d1, d2 = strip_yaw_coefficients(K_GRID, beta, hull, rho=RHO)
    n1, n2 = numeric_coefficients(K_GRID, beta, hull)
    scale = amplitude_scale(K_GRID, beta, hull) + 1e-6 * RHO_G * hull.length**2
    # Midpoint rule: relative error ~ (k dx)^2 / 24 <= 7e-4 here.
    assert np.all(np.abs(d1 - n1) <= 2e-3 * scale)
    assert np.all(np.abs(d2 - n2) <= 2e-3 * scale)
    # Same at an arbitrary phase.
    th = 1.234
    np.testing.assert_allclose(
        d1 * math.cos(th) + d2 * math.sin(th),
        numerical_box_yaw_moment(K_GRID, beta, hull, th, RHO), rtol=0, atol=np.max(2e-3 * scale))


@pytest.mark.parametrize("beta_deg", [45.0, 90.0, 135.0])
def test_closed_form_on_the_parametric_hull(beta_deg):
    # Coarse stand-in table (20 sections, dx = 2.6 m): the midpoint strip sum is
    # within 3 % of the exact wall integral up to k = 0.2 (lambda = 31 m), 1 % to k = 0.05.
    hull = parametric_hull()
    beta = math.radians(beta_deg)
    k = np.array([0.005, 0.02, 0.05, 0.1, 0.2])
    d1, d2 = strip_yaw_coefficients(k, beta, hull, rho=RHO)
    n1, n2 = numeric_coefficients(k, beta, hull)
    err = np.hypot(d1 - n1, d2 - n2) / np.hypot(n1, n2)
    assert np.all(err < 3e-2)
    assert np.all(err[:3] < 1e-2)


@pytest.mark.parametrize("beta_deg, k", [(135.0, 0.1), (60.0, 0.3), (45.0, 0.05)])
def test_strip_sum_converges_like_dx_squared(beta_deg, k):
    beta = math.radians(beta_deg)
    base = box_hull(50.0, 8.0, 2.5, 10, x_centre=-2.0)
    # The exact pressure integral does not depend on how the box is cut.
    n1, n2 = numeric_coefficients(k, beta, base.refined(64))
    m1, m2 = numeric_coefficients(k, beta, base)
    assert math.hypot(m1 - n1, m2 - n2) <= 1e-9 * math.hypot(n1, n2)
    errors = []
    for factor in (1, 2, 4, 8):
        d1, d2 = strip_yaw_coefficients(k, beta, base.refined(factor), rho=RHO)
        errors.append(math.hypot(d1 - n1, d2 - n2))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    np.testing.assert_allclose(ratios, 4.0, rtol=0.1)


def test_strip_sum_is_exact_for_a_box_in_beam_seas():
    # At beta = 90 deg the sway force is uniform along a box, so x F_y is linear in x
    # and the midpoint rule is exact, however coarse the sections.
    hull = box_hull(50.0, 8.0, 2.5, 3, x_centre=-4.0)
    d1, d2 = strip_yaw_coefficients(K_GRID, 0.5 * math.pi, hull, rho=RHO)
    n1, n2 = numeric_coefficients(K_GRID, 0.5 * math.pi, hull)
    scale = amplitude_scale(K_GRID, 0.5 * math.pi, hull)
    np.testing.assert_allclose(d2, n2, rtol=1e-10)
    np.testing.assert_allclose(d1, n1, atol=1e-12 * np.max(scale))


@pytest.mark.parametrize("beta", [0.0, math.pi, -math.pi, 2.0 * math.pi])
def test_no_moment_in_head_and_following_seas(beta):
    hull = parametric_hull()
    d1, d2 = strip_yaw_coefficients(K_GRID, beta, hull, rho=RHO)
    scale = RHO_G * hull.displacement * hull.length
    np.testing.assert_allclose(d1, 0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(d2, 0.0, atol=1e-12 * scale)
    # The direct integral agrees: both walls see the same pressure.
    n = numerical_box_yaw_moment(K_GRID, beta, hull, 0.3, RHO)
    np.testing.assert_allclose(n, 0.0, atol=1e-12 * scale)
    # The printed sin[k B sin(beta/2)] would give a moment in head seas.
    if abs(abs(beta) - math.pi) < 1e-12:
        p1, p2 = printed_strip_yaw_coefficients(K_GRID, beta, hull, rho=RHO)
        assert np.all(np.hypot(p1, p2)[1:] > 1e-3 * scale)


@pytest.mark.parametrize("beta_deg", [30.0, 90.0, 135.0, 170.0])
def test_moment_is_odd_in_heading(beta_deg):
    hull = parametric_hull(lcb_from_ap=21.0)
    b = math.radians(beta_deg)
    d1p, d2p = strip_yaw_coefficients(K_GRID, b, hull)
    d1m, d2m = strip_yaw_coefficients(K_GRID, -b, hull)
    np.testing.assert_allclose(d1m, -d1p, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(d2m, -d2p, rtol=1e-12, atol=1e-9)


def test_amplitude_is_the_same_for_beta_and_pi_minus_beta():
    # Froude-Krylov on a hull at rest in the body frame: mirroring the wave direction
    # fore-aft (cos b -> -cos b) flips d1 and keeps d2, so the amplitude is unchanged.
    hull = parametric_hull(lcb_from_ap=21.0)
    b = math.radians(50.0)
    d1a, d2a = strip_yaw_coefficients(K_GRID, b, hull)
    d1b, d2b = strip_yaw_coefficients(K_GRID, math.pi - b, hull)
    np.testing.assert_allclose(d1b, -d1a, rtol=1e-12)
    np.testing.assert_allclose(d2b, d2a, rtol=1e-12)


@pytest.mark.parametrize("beta_deg", [45.0, 90.0, 135.0])
def test_long_wave_limit(beta_deg):
    beta = math.radians(beta_deg)
    hull = parametric_hull(lcb_from_ap=21.0)  # asymmetric, so no moment cancels by symmetry
    vol = hull.section_area * hull.dx
    first = np.sum(hull.x * vol)
    second = np.sum(hull.x**2 * vol)
    for k in (1e-5, 1e-4):
        d1, d2 = strip_yaw_coefficients(k, beta, hull, rho=RHO)
        # Pressure gradient rho g k sin(b) times the volume's first moment about the origin.
        assert d2 == pytest.approx(-RHO_G * k * math.sin(beta) * first, rel=1e-3)
        assert d1 == pytest.approx(RHO_G * k**2 * math.sin(beta) * math.cos(beta) * second,
                                   rel=1e-3, abs=1e-9 * abs(d2))
    # Hence the moment vanishes like k, and like k^2 about the LCB.
    centred = HullSections(hull.x - hull.lcb, hull.breadth, hull.draught)
    a = np.hypot(*strip_yaw_coefficients(1e-3, beta, centred, rho=RHO))
    b = np.hypot(*strip_yaw_coefficients(2e-3, beta, centred, rho=RHO))
    assert b / a == pytest.approx(4.0, rel=1e-2)
    a = np.hypot(*strip_yaw_coefficients(1e-4, beta, hull, rho=RHO))
    b = np.hypot(*strip_yaw_coefficients(2e-4, beta, hull, rho=RHO))
    assert b / a == pytest.approx(2.0, rel=1e-2)
    assert np.hypot(*strip_yaw_coefficients(0.0, beta, hull)) == 0.0


def test_paper_depth_factor_approaches_exact_for_small_kT():
    t = 2.3
    for kt in (1e-3, 1e-2, 0.1):
        k = kt / t
        exact = depth_factor_values(k, t, "exact")
        paper = depth_factor_values(k, t, "paper")
        assert exact == pytest.approx((1.0 - math.exp(-kt)) / k, rel=1e-12)
        # Ratio (kT/2) / sinh(kT/2) = 1 - (kT)^2 / 24 + ...
        assert 1.0 - paper / exact == pytest.approx(kt**2 / 24.0, rel=2e-2)
    assert depth_factor_values(0.0, t, "exact") == pytest.approx(t)
    hull = parametric_hull()
    beta = math.radians(135.0)
    k = np.array([1e-3, 1e-2, 0.05])
    ex = np.hypot(*strip_yaw_coefficients(k, beta, hull, depth_factor="exact"))
    pa = np.hypot(*strip_yaw_coefficients(k, beta, hull, depth_factor="paper"))
    rel = np.abs(pa / ex - 1.0)
    assert np.all(rel < (k * 2.3) ** 2 / 24.0 * 1.01)
    assert rel[0] < rel[1] < rel[2]


def test_printed_form_is_a_phase_shift_when_the_misprint_is_fixed():
    # Printed pairing with the corrected side factor == derived moment with eps + pi/2.
    hull = parametric_hull(lcb_from_ap=21.0)
    beta, k = math.radians(135.0), K_GRID
    d1, d2 = strip_yaw_coefficients(k, beta, hull, depth_factor="paper")
    s = np.sin(0.5 * k[:, None] * hull.breadth * math.sin(beta))
    w = 2 * RHO_G * hull.x * hull.draught * np.exp(-0.5 * k[:, None] * hull.draught) * s * hull.dx
    kx = k[:, None] * hull.x * math.cos(beta)
    c_pr, s_pr = np.sum(w * np.cos(kx), -1), np.sum(w * np.sin(kx), -1)
    for th in (0.0, 0.9, 2.5):
        np.testing.assert_allclose(
            d1 * math.cos(th) + d2 * math.sin(th),
            c_pr * math.cos(th + math.pi / 2) + s_pr * math.sin(th + math.pi / 2),
            rtol=1e-12, atol=1e-6)
    # And the printed function is that formula with sin[k B sin(beta/2)].
    p1, p2 = printed_strip_yaw_coefficients(k, beta, hull, rho=RHO)
    sp = np.sin(k[:, None] * hull.breadth * math.sin(beta / 2))
    np.testing.assert_allclose(p1, np.sum(w / s * sp * np.cos(kx), -1), rtol=1e-12)
    np.testing.assert_allclose(p2, np.sum(w / s * sp * np.sin(kx), -1), rtol=1e-12)


def test_wave_load_matches_direct_time_domain_pressure_integral():
    hull = box_hull(40.0, 7.0, 2.0, 160, x_centre=1.5)
    beta, u = math.radians(135.0), 15.0 * KNOT
    comps = WaveComponents([0.5, 0.8, 1.3], [0.7, 1.1, 0.3], [0.2, 4.0, 5.9], [0.05] * 3)
    load = strip_wave_load(comps, beta, u, hull, rho=RHO)
    np.testing.assert_allclose(load.omega_e, encounter_frequency(comps.omega, u, beta))
    np.testing.assert_array_equal(load.phase, comps.phase)
    k = wave_number(comps.omega)
    for t in (0.0, 3.7, 11.0):
        theta = load.omega_e * t + comps.phase
        direct = np.sum(comps.amplitude * numerical_box_yaw_moment(k, beta, hull, theta, RHO))
        scale = np.sum(comps.amplitude * amplitude_scale(k, beta, hull))
        assert load(t) == pytest.approx(direct, abs=2e-3 * scale)


def test_paper_sea_yaw_moment_statistics():
    sea = SeaState()  # ITTC, hs 4 m, T1 8 s, 60 components, beta 135 deg
    hull = parametric_hull()
    load = strip_wave_load(realise(sea, 1), sea.heading, 15.0 * KNOT, hull, rho=RHO)
    rms = math.sqrt(load.variance)
    # Regression on the documented number (0.63 MN m), and physics: the variance does not
    # depend on the seed (only phases change) and a calm sea gives no moment.
    assert rms == pytest.approx(6.300e5, rel=1e-3)
    other = strip_wave_load(realise(sea, 2), sea.heading, 15.0 * KNOT, hull, rho=RHO)
    assert other.variance == pytest.approx(load.variance, rel=1e-12)
    calm = strip_wave_load(realise(SeaState(hs=0.0), 1), sea.heading, 7.7, hull)
    assert calm.variance == 0.0
    # Variance scales with hs^2.
    half = strip_wave_load(realise(SeaState(hs=2.0), 1), sea.heading, 7.7, hull, rho=RHO)
    assert half.variance == pytest.approx(load.variance / 4.0, rel=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    ({"k": -0.1}, "k"),
    ({"k": float("nan")}, "k"),
    ({"heading": float("inf")}, "heading"),
    ({"rho": -1.0}, "rho"),
    ({"depth_factor": "approx"}, "depth_factor"),
    ({"hull": "box"}, "hull"),
])
def test_strip_validation(kwargs, match):
    args = {"k": 0.1, "heading": 1.0, "hull": box_hull(10.0, 2.0, 1.0, 4)}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        strip_yaw_coefficients(**args)


def test_vectorised_shapes():
    hull = box_hull(10.0, 2.0, 1.0, 4)
    k = np.linspace(0.01, 0.3, 6).reshape(2, 3)
    d1, d2 = strip_yaw_coefficients(k, 1.0, hull)
    assert d1.shape == d2.shape == (2, 3)
    d1, d2 = strip_yaw_coefficients(np.array([0.1, 0.2])[:, None], np.array([0.5, 1.0, 2.0]), hull)
    assert d1.shape == (2, 3)
    assert numerical_box_yaw_moment(k, 1.0, hull, 0.0).shape == (2, 3)
