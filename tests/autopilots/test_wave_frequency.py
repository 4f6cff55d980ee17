"""The online wave-frequency estimator on its physics: it finds the encounter frequency of
a narrow-band wave in a heading with LF motion and noise, follows a change of the sea's
frequency, holds still in calm water, stays in bounds whatever it is fed, and is
reproducible; the wave filter retunes with it."""

import math

import numpy as np
import pytest

from coursekeeper.autopilots import registry
from coursekeeper.autopilots.scheduled_wave_filter import ScheduledWaveFilter
from coursekeeper.autopilots.wave_filter import (
    DEG,
    SteadyStateWaveFilter,
    WaveFilter,
)
from coursekeeper.autopilots.wave_filtered_autopilot import WaveFilteredAutopilot
from coursekeeper.autopilots.wave_frequency import WaveFrequencyEstimator
from coursekeeper.engine.simulate import simulate
from coursekeeper.validation import InputError

DT = 0.1  # s, 10 Hz gyrocompass
T = np.arange(0.0, 900.0, DT)


def synthetic_heading(rng, we, *, rms=0.5 * DEG, rel_bw=0.01, noise=0.1 * DEG, n=30, lf=True):
    """LF motion (3 deg of 0.03 rad/s yaw on a 0.1 deg/s turn) + a narrow-band wave of
    ``n`` components spread 1 % about the encounter frequency ``we`` (rad/s, may vary in
    time: the phase is its integral) + white gyrocompass noise."""
    wk, ph = 1.0 + rel_bw * rng.standard_normal(n), rng.uniform(0, 2 * np.pi, n)
    phase = np.cumsum(np.broadcast_to(we, T.shape)) * DT
    wave = (rms * math.sqrt(2 / n) * np.sin(np.outer(phase, wk) + ph)).sum(axis=1)
    lf = (3 * DEG * np.sin(0.03 * T) + 0.1 * DEG * T) if lf else 0.0
    return lf + wave + noise * rng.standard_normal(T.size), float(np.sqrt(np.mean(wk**2)))


def estimate(psi, t=T, **settings):
    est = WaveFrequencyEstimator(**settings)
    return np.array([est.step(a, b) for a, b in zip(t, psi, strict=True)])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_converges_to_the_encounter_frequency(seed):
    psi, spread = synthetic_heading(np.random.default_rng(seed), 0.9)
    w = estimate(psi, initial=0.6, heading_noise=0.1 * DEG) / (0.9 * spread)
    later = T >= 150.0  # 2.5 forgetting time constants, 20 wave periods
    assert np.all(abs(w[later] - 1) < 0.05)
    assert abs(w[T >= 300].mean() - 1) < 0.01
    assert abs(w[0] - 1) > 0.3  # it starts far off: the test can fail


def test_tracks_a_step_of_the_sea_frequency():
    we = np.where(T < 450.0, 0.7, 1.1)
    psi, spread = synthetic_heading(np.random.default_rng(0), we)
    w = estimate(psi, initial=0.7, heading_noise=0.1 * DEG) / (we * spread)
    assert np.all(abs(w[(T > 150) & (T < 450)] - 1) < 0.05)
    assert abs(w[np.searchsorted(T, 460.0)] - 1) > 0.2  # not yet
    assert np.all(abs(w[T >= 650.0] - 1) < 0.05)  # 200 s after the change


def test_noise_compensation_removes_the_noise_bias():
    rng = np.random.default_rng(3)
    wave = 0.3 * DEG * math.sqrt(2) * np.sin(0.9 * T)
    noisy = wave + 0.3 * DEG * rng.standard_normal(T.size)
    late = T >= 300
    raw = estimate(noisy)[late].mean() / 0.9 - 1
    compensated = estimate(noisy, heading_noise=0.3 * DEG)[late].mean() / 0.9 - 1
    assert raw > 0.03  # the noise's derivative power pulls it up
    assert abs(compensated) < 0.01


def test_calm_water_holds_the_initial_value(model):
    ramp = 0.2 * DEG * T + 1.0  # a steady turn from 1 rad, no wave, no noise
    w = estimate(ramp, initial=0.8)
    assert np.allclose(w[T > 700], 0.8, rtol=0.01)  # its onset passes the band, forgotten
    # In the wave filter the rudder response of the LF model is taken out: a course
    # change (5 deg of rudder for 300 s, a 130 deg turn) and a 10/10 zig-zag in calm water
    # leave the estimate where it was. The rudder given at each step is the one applied
    # since the previous step (as WaveFilter.step documents).
    for zigzag in (False, True):
        r, psi, delta, applied = 0.0, 1.0, 10 * DEG, 0.0
        wf = WaveFilter(model, "online")
        w = []
        for t in T:
            wf.step(t, psi, r, applied)
            w.append(wf.frequency_estimator.frequency)
            if zigzag and (psi - 1.0) * np.sign(model.a3 * delta) > 10 * DEG:
                delta = -delta
            applied = delta if zigzag else (5 * DEG if 100 <= t < 400 else 0.0)
            for _ in range(10):  # the linear LF model, Euler at 10 ms
                r, psi = r + 0.01 * (model.a1 * r + model.a3 * applied), psi + 0.01 * r
        assert zigzag or abs(psi - 1.0) > 100 * DEG
        assert np.all(abs(np.array(w) / 0.8 - 1) < 1e-3)
    rng = np.random.default_rng(5)
    noise_only = estimate(0.1 * DEG * rng.standard_normal(T.size), initial=0.8,
                          heading_noise=0.1 * DEG)
    assert np.all((noise_only > 0.6) & (noise_only < 1.3))


@pytest.mark.parametrize("kind", ["jumps", "square", "big_walk", "fast", "irregular"])
def test_stays_in_bounds_under_hostile_headings(kind):
    rng = np.random.default_rng(11)
    t = T
    if kind == "jumps":  # 180 deg steps and wrap-arounds
        psi = np.pi * (rng.uniform(size=T.size) < 0.01).cumsum() + 3.1
    elif kind == "square":
        psi = np.where(np.sin(0.05 * T) > 0, 1.0, -1.0)
    elif kind == "big_walk":
        psi = np.cumsum(rng.normal(0.0, 0.2, T.size))
    elif kind == "fast":  # near the Nyquist frequency, far above maximum
        psi = 0.1 * np.sin(30.0 * T)
    else:  # irregular intervals from 1 ms to 2 s
        t = np.cumsum(rng.uniform(1e-3, 2.0, 300))
        psi = 0.01 * np.sin(0.5 * t) + 0.05 * rng.standard_normal(t.size)
    w = estimate(psi, t, minimum=0.25, maximum=2.0)
    assert np.all(np.isfinite(w)) and np.all((w >= 0.25) & (w <= 2.0))


def test_same_seed_same_numbers_and_reset():
    psi, _ = synthetic_heading(np.random.default_rng(7), 0.8)
    a = estimate(psi[:2000], T[:2000])
    est = WaveFrequencyEstimator()
    b = np.array([est.step(t, p) for t, p in zip(T[:2000], psi[:2000], strict=True)])
    est.reset()
    c = np.array([est.step(t, p) for t, p in zip(T[:2000], psi[:2000], strict=True)])
    assert np.array_equal(a, b) and np.array_equal(b, c)
    again, _ = synthetic_heading(np.random.default_rng(7), 0.8)
    assert np.array_equal(psi, again)


@pytest.mark.parametrize("bad", [dict(minimum=0.0), dict(maximum=0.3), dict(initial=5.0),
                                 dict(time_constant=-1.0), dict(min_wave_rms=-1.0),
                                 dict(heading_noise=float("nan")), dict(initial="fast")])
def test_settings_are_checked(bad):
    with pytest.raises(InputError):
        WaveFrequencyEstimator(**bad)


def test_time_and_heading_are_checked():
    est = WaveFrequencyEstimator()
    est.step(1.0, 0.0)
    with pytest.raises(InputError, match="backwards"):
        est.step(0.5, 0.0)
    with pytest.raises(InputError, match="psi"):
        est.step(2.0, float("nan"))


def test_wave_filter_retunes_online(model):
    """The filter's w0 follows the estimator, and less of the wave leaks into the LF
    heading than with a w0 of 0.67 times the wave's (a ship holding its course)."""
    psi, spread = synthetic_heading(np.random.default_rng(1), 1.2, noise=0.0, lf=False)
    wf = WaveFilter(model, "online", use_rate=False, heading_noise=0.1 * DEG)
    assert wf.peak_frequency == 0.8 and wf.frequency_estimator is not None
    fixed = WaveFilter(model, 0.8, use_rate=False, heading_noise=0.1 * DEG)
    lf_online, lf_fixed = [], []
    for k, (t, p) in enumerate(zip(T, psi, strict=True)):
        lf_online.append(wf.step(t, p, delta=0.0)[0])
        lf_fixed.append(fixed.step(t, p, delta=0.0)[0])
        if k == 3000:
            assert wf.peak_frequency == pytest.approx(1.2 * spread, rel=0.05)
    late = T > 300
    err_online = np.sqrt(np.mean(np.array(lf_online)[late] ** 2))
    err_fixed = np.sqrt(np.mean(np.array(lf_fixed)[late] ** 2))
    assert err_online < 0.5 * err_fixed
    settings = wf.copy_settings()
    assert settings["peak_frequency"] is not wf.frequency_estimator
    assert settings["peak_frequency"].settings() == wf.frequency_estimator.settings()
    wf.reset()
    assert wf.peak_frequency == 0.8


def test_steady_state_filter_refuses_online(model):
    with pytest.raises(InputError, match="steady-state"):
        SteadyStateWaveFilter(model, "online")
    with pytest.raises(InputError, match="peak_frequency"):
        WaveFilter(model, "sea_state")
    with pytest.raises(InputError, match="online"):
        ScheduledWaveFilter(WaveFilter(model, 0.8))


def test_scheduled_gain_is_the_frozen_filters_gain(model):
    sched = ScheduledWaveFilter(WaveFilter(model, "online"))
    for k in (0, 17, sched.N_GRID - 1):
        w = sched.grid[k]
        assert np.allclose(sched.gain(w), SteadyStateWaveFilter(model, float(w)).L, rtol=1e-12)
    w = 0.9 * sched.grid[20] + 0.1 * sched.grid[21]  # between grid points: within 1 %
    exact = SteadyStateWaveFilter(model, float(w)).L
    assert np.allclose(sched.gain(w), exact, rtol=0.01, atol=1e-3 * abs(exact).max())


def test_continuous_estimate_matches_the_discrete_one(model):
    """The scheduled continuous filter (what the simulator integrates) and the discrete
    filter, fed the same noise-free heading (LF turn and yaw + a 0.9 rad/s narrow-band
    wave, no rudder), estimate the same w0; the continuous one within 5 % of the wave's."""
    psi, spread = synthetic_heading(np.random.default_rng(2), 0.9, noise=0.0, lf=False)
    t, psi, h = T[:5000:2], (psi + 0.1 * DEG * T)[:5000:2], 2 * DT  # 500 s at 0.2 s
    wf = WaveFilter(model, WaveFrequencyEstimator(), use_rate=False)  # no noise compensation
    sched = ScheduledWaveFilter(wf)
    x = np.zeros(sched.n_states)
    w_cont, w_disc = [], []
    for k in range(t.size - 1):  # RK4, the heading linear over the step
        def f(s, xx, k=k):
            return sched.derivative(xx, psi[k] + s / h * (psi[k + 1] - psi[k]), 0.0, 0.0)
        k1 = f(0.0, x)
        k2 = f(h / 2, x + h / 2 * k1)
        k3 = f(h / 2, x + h / 2 * k2)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + f(h, x + h * k3))
        w_cont.append(float(sched.peak_frequency(x)))
        wf.step(t[k + 1], psi[k + 1], delta=0.0)
        w_disc.append(wf.frequency_estimator.frequency)
    late = t[1:] >= 200
    w_cont, w_disc = np.array(w_cont)[late], np.array(w_disc)[late]
    assert np.all(abs(w_cont / (0.9 * spread) - 1) < 0.05)
    assert np.all(abs(w_cont / w_disc - 1) < 0.01)


def test_simulator_runs_the_scheduled_filter(model, paper_load):
    """In the continuous simulator the online filter is the scheduled one: its w0 is a
    signal, it leaves the initial value in the paper's sea and stays in its bounds."""
    ap = WaveFilteredAutopilot(registry.make("smc", model), WaveFilter(model, "online"))
    assert isinstance(ap.continuous, ScheduledWaveFilter)
    res = simulate(model, ap, load=paper_load, duration=60.0, dt=0.02, output_dt=0.5)
    w = res.signals["w0"]
    assert w[0] == pytest.approx(0.8) and abs(w[-1] / 0.8 - 1) > 0.05
    assert np.all((w >= 0.2) & (w <= 2.5))
    assert np.isfinite(ap.step(0.0, 0.01, 0.0, 0.0))  # and the real-time path
