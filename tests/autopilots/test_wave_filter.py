"""The wave filter on its physics: unbiased in calm water, the wave peak removed from
the LF estimate, the estimation error within its covariance (NEES), and the rudder
motion of the paper's sea reduced."""

import math

import numpy as np
import pytest
from scipy import signal, stats

from coursekeeper.autopilots import registry
from coursekeeper.autopilots.wave_filter import (
    DEG,
    I_PSI,
    I_R,
    N_FILTER_STATES,
    ROT_UNIT,
    SteadyStateWaveFilter,
    WaveFilter,
    encounter_peak_frequency,
)
from coursekeeper.autopilots.wave_filtered_autopilot import WaveFilteredAutopilot
from coursekeeper.engine.simulate import simulate
from coursekeeper.ship.vessel import NAVAL_VESSEL
from coursekeeper.validation import InputError
from coursekeeper.waves.sea import encounter_frequency

W0 = 0.81  # rad/s, the paper's sea met at 15 kn, 135 deg
DT = 0.1  # s, 10 Hz sensors


def _run(wf, psi, r, delta, dt=DT):
    out = np.array([wf.step(k * dt, psi[k], r[k], delta[k]) for k in range(len(psi))])
    return out[:, 0], out[:, 1]


def test_encounter_peak_frequency_matches_the_spectrum_and_eq13(paper_sea):
    w0 = encounter_peak_frequency(paper_sea.period, NAVAL_VESSEL.speed, paper_sea.heading)
    expected = encounter_frequency(paper_sea.peak_frequency, NAVAL_VESSEL.speed,
                                   paper_sea.heading)
    assert w0 == pytest.approx(abs(float(expected)), rel=1e-6)
    assert 0.7 < w0 < 0.9


def test_settings_are_checked(model):
    with pytest.raises(InputError, match="peak_frequency"):
        WaveFilter(model, -1.0)
    with pytest.raises(InputError, match="use_rate"):
        WaveFilter(model, W0, use_rate=1)
    with pytest.raises(InputError, match="design"):
        WaveFilter("ship", W0)
    wf = WaveFilter(model, W0)
    with pytest.raises(InputError, match="r must be given"):
        wf.step(0.0, 0.1)
    wf.step(1.0, 0.1, 0.0)
    with pytest.raises(InputError, match="backwards"):
        wf.step(0.5, 0.1, 0.0)
    wf.reset()
    assert wf.step(0.0, 0.2, 0.0) == (pytest.approx(0.2), 0.0)


@pytest.mark.parametrize("use_rate", [True, False])
def test_unbiased_in_calm_water_constant_heading_and_steady_turn(model, use_rate):
    """Calm water, sensor noise only: the LF heading and rate have no bias, holding
    a heading and in a steady turn (rudder 5 deg, the turn of the linear eq 9)."""
    rng = np.random.default_rng(3)
    n = 4000
    t = np.arange(n) * DT
    sp, sr = 0.2 * DEG, 5.0 * ROT_UNIT
    for delta0, psi0 in ((0.0, 0.4), (5.0 * DEG, 0.4)):
        r_true = -model.a3 * delta0 / model.a1 * np.ones(n)
        psi_true = psi0 + r_true * t
        wf = WaveFilter(model, W0, heading_noise=sp, rate_noise=sr, use_rate=use_rate)
        # a steady turn started at t=0 at its steady rate: the filter starts on its reading
        psi_m = psi_true + sp * rng.standard_normal(n)
        r_m = r_true + sr * rng.standard_normal(n)
        psi_lf, r_lf = _run(wf, psi_m, r_m, np.full(n, delta0))
        tail = slice(n // 2, None)
        heading_bias = np.mean(np.asarray([math.remainder(e, 2 * math.pi) for e in
                                           psi_lf[tail] - psi_true[tail]]))
        assert abs(heading_bias) < 0.02 * DEG, (delta0, heading_bias / DEG)
        assert abs(np.mean(r_lf[tail] - r_true[tail])) < 0.05 * ROT_UNIT
        assert abs(wf.x[4]) < 0.05 * DEG  # no rudder offset invented


def test_lf_estimate_has_no_wave_peak(model):
    """Heading = slow LF swing + narrow-band waves around w0 + gyro noise: the LF
    estimate keeps the swing and loses the wave peak (PSD at w0 cut by > 15 dB)."""
    rng = np.random.default_rng(5)
    n = 6000
    t = np.arange(n) * DT
    w = W0 + 0.03 * rng.standard_normal(20)
    ph = rng.uniform(0, 2 * np.pi, 20)
    psi_w = (1.0 * DEG / np.sqrt(10)) * np.sin(np.outer(t, w) + ph).sum(axis=1)
    r_w = (1.0 * DEG / np.sqrt(10)) * (w * np.cos(np.outer(t, w) + ph)).sum(axis=1)
    psi_lf_true = 2.0 * DEG * np.sin(0.01 * t)  # a slow swing, 10 min period
    psi_m = psi_lf_true + psi_w + 0.1 * DEG * rng.standard_normal(n)
    r_m = np.gradient(psi_lf_true, DT) + r_w + 2 * ROT_UNIT * rng.standard_normal(n)
    psi_lf, _ = _run(WaveFilter(model, W0), psi_m, r_m, np.zeros(n))
    f, p_meas = signal.welch(psi_m[500:], fs=1 / DT, nperseg=1024)
    _, p_lf = signal.welch(psi_lf[500:], fs=1 / DT, nperseg=1024)
    k = np.argmin(abs(2 * np.pi * f - W0))
    assert p_lf[k] < 0.03 * p_meas[k]  # measured: 0.010 (-20 dB)
    # the LF swing survives: the error of the LF estimate is well below the wave motion
    err = psi_lf[500:] - psi_lf_true[500:]
    assert np.std(err) < 0.3 * np.std(psi_w[500:])


@pytest.mark.parametrize("use_rate", [True, False])
def test_nees_matches_state_dimension(model, use_rate):
    """On the filter's own linear model (simulated with its F, G, Q, R), the mean
    normalised estimation error squared is the state dimension (chi-square bounds)."""
    wf = WaveFilter(model, W0, use_rate=use_rate, heading_noise=0.2 * DEG,
                    rate_noise=5 * ROT_UNIT, rate_process_noise=3e-4, bias_process_noise=3e-4)
    F, G, Q = wf.discrete_model(DT)
    runs, steps, n = 25, 300, N_FILTER_STATES
    rng = np.random.default_rng(11)
    Lq = np.linalg.cholesky(Q + 1e-30 * np.eye(n))
    Lr = np.linalg.cholesky(wf.R)
    nees = np.empty((runs, steps))
    for i in range(runs):
        wf.reset()
        P0 = wf.P.copy()
        x = np.linalg.cholesky(P0) @ rng.standard_normal(n)  # truth ~ N(x_hat0 = 0, P0)
        for k in range(steps):
            delta = 5 * DEG * math.sin(0.05 * k * DT)
            x = F @ x + G * delta + Lq @ rng.standard_normal(n)
            z = wf.H @ x + Lr @ rng.standard_normal(wf.H.shape[0])
            wf.predict(DT, delta)
            wf.update(z)
            e = x - wf.x
            nees[i, k] = e @ np.linalg.solve(wf.P, e)
    mean_k = nees.mean(axis=0)
    lo, hi = stats.chi2.ppf([0.005, 0.995], runs * n) / runs
    assert np.mean((mean_k > lo) & (mean_k < hi)) > 0.95
    total = nees.mean()
    lo_all, hi_all = stats.chi2.ppf([0.001, 0.999], runs * steps * n) / (runs * steps)
    # time samples are correlated: allow three times the independent-sample width
    assert n - 3 * (n - lo_all) < total < n + 3 * (hi_all - n)


def test_steady_state_gain_is_the_fast_sampling_limit(model):
    """The Kalman-Bucy covariance is the discrete filter's predicted covariance at a
    fast sample rate with the same noise density (R dt), and its gain L is K / dt."""
    dt = 0.001
    wf = WaveFilter(model, W0, sample_time=dt)
    ss = SteadyStateWaveFilter(**wf.copy_settings())
    assert np.all(ss.poles.real < 0)
    wf.P = ss.P.copy()
    for _ in range(3000):
        wf.predict(dt, 0.0)
        P_pred = wf.P.copy()
        wf.update(wf.H @ wf.x)
    assert np.allclose(np.diag(P_pred), np.diag(ss.P), rtol=0.15)
    K = np.linalg.solve(wf.H @ P_pred @ wf.H.T + wf.R, wf.H @ P_pred).T
    assert np.allclose(K / dt, ss.L, rtol=0.15, atol=1e-3 * abs(ss.L).max())


def test_rudder_motion_reduced_in_the_paper_sea(model, paper_load):
    """The paper's sea, noise-free sensors: the wave filter removes most of the
    first-order rudder motion of SMC, and the heading stays within a degree."""
    kw = dict(load=paper_load, duration=100.0, dt=0.02)
    plain = simulate(model, registry.make("smc", model), **kw)
    filt = simulate(model, WaveFilteredAutopilot(registry.make("smc", model),
                                                 WaveFilter(model, W0)), **kw)
    tail = slice(1500, None)  # after 30 s
    rms = {k: float(np.sqrt(np.mean(r.signals["delta"][tail] ** 2)))
           for k, r in (("plain", plain), ("filtered", filt))}
    assert rms["filtered"] < 0.3 * rms["plain"]
    assert np.sqrt(np.mean(filt.signals["heading_error"][tail] ** 2)) < 1.0 * DEG
    # the logged LF heading is the filter's, the measured one stays the ship's
    assert np.std(filt.signals["psi"][tail] - filt.signals["psi_lf"][tail]) > 0.01 * DEG


def test_real_time_step_matches_its_parts(model):
    """The wrapper's real-time step = the filter's step, then the law's on its output."""
    law, wf = registry.make("pid", model), WaveFilter(model, W0)
    wrapped = WaveFilteredAutopilot(registry.make("pid", model), WaveFilter(model, W0))
    rng = np.random.default_rng(2)
    for k in range(50):
        psi, r = 0.01 * rng.standard_normal(), 0.001 * rng.standard_normal()
        d = 0.01 * rng.standard_normal()
        lf = wf.step(k * DT, psi, r, d)
        assert wrapped.step(k * DT, psi, r, 0.0, delta_applied=d) == pytest.approx(
            law.step(k * DT, *lf, 0.0, delta_applied=d))
    assert wrapped.state[I_PSI] == pytest.approx(wf.x[I_PSI])
    assert wrapped.state[I_R] == pytest.approx(wf.x[I_R])
