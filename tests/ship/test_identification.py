"""Identification of eq 9 from a record: the 1-DOF truth from a noisy zig-zag, honest
confidence intervals over seeds, filters that commute with differentiation."""

import numpy as np
import pytest

from coursekeeper.apps.manoeuvres import zigzag
from coursekeeper.ship.equation_error import equation_error_fit, gaussian_kernels
from coursekeeper.ship.identification import identify
from coursekeeper.ship.identification_record import uniform_record
from coursekeeper.ship.output_error import output_error_fit, simulate_response
from coursekeeper.ship.vessel import NAVAL_VESSEL
from coursekeeper.validation import InputError

TRUTH = NAVAL_VESSEL.steering_model()  # a1 -0.3105, a2 -2.332, a3 -0.07695 at 15 kn
HEADING_NOISE = np.deg2rad(0.1)  # rad
RATE_NOISE = np.deg2rad(2.0) / 60.0  # rad/s (2 deg/min)


@pytest.fixture(scope="module")
def zz20():
    return zigzag(TRUTH, speed=NAVAL_VESSEL.speed, duration=200.0, dt=0.05)


def noisy(zz, seed, step=1):
    rng = np.random.default_rng(seed)
    t, psi, r, delta = zz.t[::step], zz.psi[::step], zz.r[::step], zz.delta[::step]
    return (t, psi + HEADING_NOISE * rng.standard_normal(t.size),
            r + RATE_NOISE * rng.standard_normal(t.size), delta)


def test_kernel_derivative_commutes_with_smoothing():
    dt = 0.05
    t = np.arange(0.0, 60.0, dt)
    x = np.sin(0.7 * t) + 0.3 * np.cos(0.2 * t)
    h, dh = gaussian_kernels(1.0, dt)
    smooth_of_derivative = np.convolve(0.7 * np.cos(0.7 * t) - 0.06 * np.sin(0.2 * t), h,
                                       "valid")
    assert np.max(np.abs(np.convolve(x, dh, "valid") - smooth_of_derivative)) < 1e-4


def test_sensitivities_match_finite_differences(zz20):
    t, delta = zz20.t[::4], zz20.delta[::4]
    theta = np.array([TRUTH.a1, TRUTH.a2, TRUTH.a3, 1e-4, 0.01])
    psi, r, dpsi, dr = simulate_response(t, delta, *theta, psi0=0.2, sensitivities=True)
    for i in range(5):
        step = 1e-6 * max(abs(theta[i]), 1e-3)
        up = theta.copy()
        up[i] += step
        p2, r2 = simulate_response(t, delta, *up, psi0=0.2)
        assert np.allclose((r2 - r) / step, dr[:, i], rtol=1e-3, atol=1e-6)
        assert np.allclose((p2 - psi) / step, dpsi[:, i], rtol=1e-3, atol=1e-5)


@pytest.mark.parametrize("method", ["equation_error", "output_error"])
def test_truth_recovered_from_a_noisy_zigzag(zz20, method):
    fit = identify(*noisy(zz20, seed=1), method=method)
    for name in ("a1", "a2", "a3"):
        assert getattr(fit, name) == pytest.approx(getattr(TRUTH, name), rel=0.03), name
    assert fit.K == pytest.approx(-TRUTH.a3 / TRUTH.a1, rel=0.02)
    assert fit.T == pytest.approx(-1.0 / TRUTH.a1, rel=0.02)
    lo, hi = fit.intervals()["a3"]
    assert lo < TRUTH.a3 < hi


def test_intervals_cover_the_truth_at_their_nominal_rate(zz20):
    """20 seeds: about 95 % coverage, and the spread over seeds matches the reported
    standard errors (neither too narrow nor too wide)."""
    z = {"equation_error": [], "output_error": []}
    for seed in range(20):
        t, psi, r, delta = noisy(zz20, seed, step=2)
        ee = equation_error_fit(t, r, delta)
        oe = output_error_fit(t, psi, r, delta, initial=ee)
        for fit in (ee, oe):
            est = fit.estimates()
            z[fit.method].append([(est[k][0] - getattr(TRUTH, k)) / est[k][1]
                                  for k in ("a1", "a2", "a3")])
    for method, values in z.items():
        values = np.array(values)
        covered = np.mean(np.abs(values) < 1.96, axis=0)
        assert np.all(covered >= 0.75), (method, covered)
        spread = values.std(axis=0)
        assert np.all((spread > 0.6) & (spread < 1.6)), (method, spread)


def test_linear_fit_holds_a2_at_zero(zz20):
    fit = equation_error_fit(zz20.t, zz20.r, zz20.delta,
                             quadratic=False)
    assert fit.a2 == 0.0 and fit.covariance[1, 1] == 0.0
    assert fit.a3 == pytest.approx(TRUTH.a3, rel=0.1)


def test_bad_records_are_refused():
    t = np.arange(100) * 0.1
    ok = np.zeros(100)
    with pytest.raises(InputError, match="psi"):
        uniform_record(t, np.r_[ok[:-1], np.nan], ok, ok)
    with pytest.raises(InputError, match="fewer than"):
        uniform_record(t[:10], ok[:10], ok[:10], ok[:10])
    with pytest.raises(InputError, match="increase"):
        uniform_record(t[::-1], ok, ok, ok)
    with pytest.raises(InputError, match="too short"):
        equation_error_fit(t, ok, ok, smoothing=3.0)


def test_irregular_times_are_put_on_a_grid():
    t = np.cumsum(np.r_[0.0, np.full(99, 0.1)])
    t[50] += 0.03
    grid, *_ = uniform_record(t, t, t, t)
    assert np.allclose(np.diff(grid), 0.1)


def test_four_dof_truth_best_eq9_fit_and_its_residual(zz20):
    """The surge-sway-roll-yaw model's 20/20 zig-zag: eq 9 fits it with a slower, weaker
    ship (sway and roll coupling) and a residual of a fraction of a degree to a few
    degrees (docs/identification.md): model error, which the interval must own."""
    from coursekeeper.ship.truth import FourDofVessel

    zz = zigzag(FourDofVessel(), duration=200.0, dt=0.1)
    fit = output_error_fit(zz.t, zz.psi, zz.r, zz.delta)
    assert 1.3 * (-1.0 / TRUTH.a1) < fit.T < 12.0  # slower than the derived eq 9's 3.2 s
    assert 0.3 < fit.a3 / TRUTH.a3 < 0.6  # the rudder weaker than the derived a3
    assert 0.005 < fit.residual_rms["psi"] < 0.05  # rad: model error, not noise
    lo, hi = fit.intervals()["T"]
    # the interval owns the model error: several percent of T, where a noise-free record
    # of eq 9 itself (no model error) gives a hundredth of that
    exact = output_error_fit(zz20.t, zz20.psi, zz20.r, zz20.delta)
    lo_x, hi_x = exact.intervals()["T"]
    assert hi_x - lo_x < 0.005 * exact.T
    assert lo < fit.T < hi and hi - lo > 0.05 * fit.T


def test_hac_covariance_by_fft_equals_the_sum_over_lags():
    """The O(n log n) long-run covariance is the flat-top lag sum written out (issue 23:
    the per-lag products made identify quadratic in the log's length)."""
    from coursekeeper.ship.identification_record import _covariance

    rng = np.random.default_rng(3)
    for n, lags in ((60, 1), (200, 7), (500, 240), (300, 1000)):
        x = np.cumsum(rng.normal(size=(n, 4)), axis=0) * rng.normal(size=4)
        bread = np.linalg.inv(x.T @ x + np.eye(4))
        s = x.T @ x
        for lag in range(1, min(2 * lags, n - 1)):
            w = 1.0 if lag <= lags else 2.0 - lag / lags
            g = x[lag:].T @ x[:-lag]
            s += w * (g + g.T)
        vals, vecs = np.linalg.eigh(0.5 * (s + s.T))
        want = bread @ ((vecs * np.clip(vals, 0.0, None)) @ vecs.T) @ bread
        got = _covariance(bread, x, lags)
        assert np.max(np.abs(got - want)) <= 1e-10 * np.max(np.abs(want))


def test_compiled_response_equals_the_python_kernel():
    """The numba-compiled RK4 and sensitivities give the Python kernel's numbers bit for bit."""
    from coursekeeper.ship import output_error as ident

    rng = np.random.default_rng(4)
    n = 400
    d = np.cumsum(rng.normal(0.0, 0.01, n))
    args = (0.1, d, -0.3, -2.3, -0.077, 1e-3, 0.01, 0.2, True)
    want = [np.zeros(n), np.zeros(n), np.zeros(5 * n), np.zeros(5 * n)]
    ident._response_kernel(*args, *want)
    ps, rs, sp, sr = ident.simulate_response(0.1 * np.arange(n), d, -0.3, -2.3, -0.077, 1e-3,
                                             0.01, 0.2, sensitivities=True)
    for a, b in zip((ps, rs, sp.ravel(), sr.ravel()), want, strict=True):
        np.testing.assert_array_equal(a, b)


def test_identify_refuses_a_record_the_rudder_does_not_explain():
    """The library's identify() applies the same verdict as the command (issue 23): a rate
    driven by an unmeasured disturbance, with a rudder that moves but does not act."""
    from coursekeeper.ship.identification import identify
    from coursekeeper.validation import InputError

    rng = np.random.default_rng(7)
    n, dt = 3000, 0.1
    t = dt * np.arange(n)
    r = np.convolve(rng.normal(0.0, 1e-3, n), np.ones(50) / 50, mode="same")
    psi = np.cumsum(r) * dt
    delta = np.deg2rad(5.0) * np.sin(0.05 * t)
    with pytest.raises(InputError, match="does not determine eq 9"):
        identify(t, psi, r, delta)
    assert identify(t, psi, r, delta, check=False).samples == n  # asked for: returned
