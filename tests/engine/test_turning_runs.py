"""Runs in a TurningLoad: the sea follows the heading in simulate (1-DOF) and simulate_truth.

The issue's test: a 180 deg course change in waves whose loads after the turn match, in
phase sample by sample and in variance, a run started at the final heading with that
fixed encounter angle.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from coursekeeper import (
    NAVAL_VESSEL,
    AsmcNdoAutopilot,
    PIDAutopilot,
    SeaState,
    naval_vessel_sections,
    realise,
)
from coursekeeper.autopilots.reference_model import HeadingReference
from coursekeeper.engine.simulate import simulate
from coursekeeper.engine.truth_loop import simulate_truth
from coursekeeper.ship.truth import FourDofVessel
from coursekeeper.validation import InputError
from coursekeeper.waves.bem import default_bem_table
from coursekeeper.waves.strip import strip_wave_load
from coursekeeper.waves.turning import strip_turning_load, table_turning_loads

SHIP = NAVAL_VESSEL.steering_model()
U = NAVAL_VESSEL.speed
CHI = math.radians(135.0)  # bow-quartering for a ship heading north, the paper's 135 deg
COMPONENTS = realise(SeaState(hs=4.0, period=8.0, heading=CHI), 7)
HULL = naval_vessel_sections()
TURN = HeadingReference(omega=0.2, max_rate=math.radians(2.0),
                        max_acceleration=math.radians(0.5)).setpoint(0.0, math.pi, t0=10.0)


def _strip():
    return strip_turning_load(COMPONENTS, CHI, U, HULL)


def _bem():
    return table_turning_loads(COMPONENTS, CHI, U, default_bem_table(), dofs=("yaw",))


def test_a_ship_that_cannot_turn_feels_todays_fixed_load_exactly():
    """With a negligible wave moment on yaw (a4 = 1e-300) the heading stays 0, the
    advance is U cos(beta) t (integrated exactly by RK4), and the moment is the
    fixed-angle WaveLoad's, run by the compiled engine, to rounding."""
    ship = replace(SHIP, a4=1e-300)
    fixed = strip_wave_load(COMPONENTS, CHI, U, HULL)
    a = simulate(ship, AsmcNdoAutopilot(ship), load=fixed, duration=60.0, dt=0.05)
    b = simulate(ship, AsmcNdoAutopilot(ship), load=_strip(), duration=60.0, dt=0.05)
    assert b.info["wave_load"] == "turning" and a.info["wave_load"] == "fixed"
    np.testing.assert_allclose(b.wave_advance, U * math.cos(CHI) * b.t, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(b.d, a.d, rtol=0, atol=1e-10 * np.abs(a.d).max())
    np.testing.assert_allclose(b.psi, a.psi, rtol=0, atol=1e-15)


def test_the_run_logs_the_load_of_its_own_heading_and_advance():
    """Through a turn the logged moment is the load at the logged heading and advance,
    and the advance is the integral of U cos(psi - chi) (checked by Simpson's rule)."""
    from scipy.integrate import cumulative_simpson

    load = _strip()
    res = simulate(SHIP, AsmcNdoAutopilot(SHIP), load=load, duration=120.0, dt=0.05,
                   setpoint=TURN)
    np.testing.assert_allclose(res.d, load(res.t, res.psi, res.wave_advance)[:, 0], rtol=0,
                               atol=1e-12 * np.abs(res.d).max())
    s = cumulative_simpson(U * np.cos(res.psi - CHI), x=res.t, initial=0.0)
    np.testing.assert_allclose(res.wave_advance, s, rtol=0, atol=1e-4)
    assert abs(res.wave_advance[-1] - U * math.cos(CHI) * res.t[-1]) > 50.0  # it turned


def test_stage_rotation_is_the_direct_sum_to_rounding():
    """The compiled loop's stages turn the step's phasors by Taylor polynomials (within
    TAYLOR_RANGE) instead of evaluating every phase: the same moments, to rounding."""
    from coursekeeper.engine.turning_loop import (
        TAYLOR_RANGE,
        stage_or_direct,
        start_moment,
        turning_moment,
    )

    load = _bem()
    g_re, g_im = load.gain[0].real.copy(), load.gain[0].imag.copy()
    args = (load.omega, load.wave_number, load.phase)
    w_max, k_max = load.omega.max(), load.wave_number.max()
    e_re, e_im = np.empty(load.n_components), np.empty(load.n_components)
    rng = np.random.default_rng(4)
    for _ in range(50):
        t0, s0, psi = rng.uniform(0, 3e3), rng.uniform(-2e4, 2e4), rng.uniform(-7, 7)
        d0 = start_moment(g_re, g_im, *args, CHI, t0, psi, s0, e_re, e_im)
        assert d0 == pytest.approx(turning_moment(g_re, g_im, *args, CHI, t0, psi, s0),
                                   abs=1e-12 * np.abs(load.gain).sum())
        tau = rng.uniform(0.0, 0.03)
        ds = rng.uniform(-1.0, 1.0) * (TAYLOR_RANGE - w_max * tau) / k_max
        psi_s = psi + rng.uniform(-0.01, 0.01)
        got = stage_or_direct(g_re, g_im, *args, e_re, e_im, w_max, k_max, CHI, t0, s0, tau,
                              psi_s, s0 + ds)
        want = turning_moment(g_re, g_im, *args, CHI, t0 + tau, psi_s, s0 + ds)
        assert got == pytest.approx(want, abs=1e-12 * np.abs(load.gain).sum())


@pytest.mark.parametrize("autopilot, setpoint, dt", [(AsmcNdoAutopilot(SHIP), TURN, 0.01),
                                                     (AsmcNdoAutopilot(SHIP), TURN, 0.05),
                                                     (PIDAutopilot.tuned(SHIP), 0.2, 0.01)],
                         ids=["asmc_ndo-turn-taylor", "asmc_ndo-turn-direct", "pid-constant"])
def test_compiled_turning_loop_equals_the_python_loop(monkeypatch, autopilot, setpoint, dt):
    """The compiled loop (numba) and the Python loop integrate the same stage-exact
    formulation: states, moments and metrics equal to rounding (dt = 0.01 s: the stages by
    the polynomial rotation; 0.05 s: beyond its range, by the direct sum)."""
    from coursekeeper.engine import batch

    kw = dict(load=_strip(), duration=150.0 * dt / 0.05, dt=dt, setpoint=setpoint)
    a = simulate(SHIP, autopilot, **kw)
    monkeypatch.setattr(batch, "USE_NUMBA", False)
    b = simulate(SHIP, autopilot, **kw)
    np.testing.assert_allclose(a.psi, b.psi, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.wave_advance, b.wave_advance, rtol=1e-13, atol=1e-9)
    np.testing.assert_allclose(a.d, b.d, rtol=0, atol=1e-10 * np.abs(b.d).max())
    np.testing.assert_allclose(a.delta, b.delta, rtol=0, atol=1e-12)
    ma, mb = a.metrics(), b.metrics()
    for key in ("psi_rms_deg", "delta_rms_deg", "yaw_cost", "rudder_travel_deg"):
        assert ma[key] == pytest.approx(mb[key], rel=1e-10), key


def test_compiled_moments_stay_the_exact_sum_over_a_long_run():
    """Through 60 resynchronisation intervals of phasors turned by polynomials (600 s at
    dt = 0.01 s, a 180 deg turn) the compiled loop's moment is the direct sum at its own
    logged heading and advance, to rounding."""
    load = _bem()
    res = simulate(SHIP, AsmcNdoAutopilot(SHIP), load=load, duration=600.0, dt=0.01,
                   setpoint=TURN, output_dt=0.1)
    want = load(res.t, res.psi, res.wave_advance)[:, 0]
    np.testing.assert_allclose(res.d, want, rtol=0, atol=1e-11 * np.abs(load.gain).sum())


def test_rk4_and_solve_ivp_agree_through_a_turn():
    """Two integrators of the state-dependent load agree; the 4e-6 rad they differ by at the
    turn's start is the rudder saturating (the fixed-load pair differs by as much)."""
    load = _bem()
    kw = dict(load=load, duration=60.0, setpoint=TURN)
    a = simulate(SHIP, AsmcNdoAutopilot(SHIP), dt=0.02, output_dt=0.5, **kw)
    b = simulate(SHIP, AsmcNdoAutopilot(SHIP), dt=0.02, output_dt=0.5, integrator="solve_ivp",
                 rtol=1e-10, atol=1e-12, **kw)
    assert abs(a.psi[-1]) > 0.5  # well into the turn
    np.testing.assert_allclose(a.psi, b.psi, rtol=0, atol=2e-5)
    np.testing.assert_allclose(a.wave_advance, b.wave_advance, rtol=0, atol=1e-3)
    np.testing.assert_allclose(a.d, b.d, rtol=0, atol=1e-3 * np.std(a.d))


@pytest.mark.parametrize("make", [_strip, _bem], ids=["strip", "bem"])
def test_after_a_180_deg_turn_the_loads_are_those_of_the_final_heading(make):
    """The issue's test. Turn 180 deg (bow-quartering 135 deg to stern-quartering 315 deg),
    then compare the moment with (i) the fixed-angle load of the final heading, in phase
    with the ship's advance at t_a, and (ii) a run started at the final heading in that
    fixed load (the compiled engine): sample by sample within 1 % rms, variances within
    1 %; the load of the initial heading differs by more than its own size."""
    load, dt, t_a, duration = make(), 0.05, 150.0, 300.0
    res = simulate(SHIP, AsmcNdoAutopilot(SHIP), load=load, duration=duration, dt=dt,
                   setpoint=TURN)
    i_a = int(round(t_a / dt))
    psi_f = float(res.psi_d[-1])
    assert abs(abs(psi_f) - math.pi) < 1e-9
    assert np.max(np.abs(res.psi[i_a:] - psi_f)) < math.radians(0.05)  # on the new course
    fixed = load.at_heading(psi_f, "yaw", t0=t_a, advance0=res.wave_advance[i_a])
    t, d = res.t[i_a:], res.d[i_a:]
    want = fixed(t)
    assert np.std(d - want) < 0.01 * np.std(want)
    assert abs(np.var(d) / np.var(want) - 1.0) < 0.01
    # (ii) a run that starts at the final heading, its clock at t_a, in the fixed load
    started = simulate(SHIP, AsmcNdoAutopilot(SHIP), load=fixed.with_phases(
        fixed.phase + fixed.omega_e * t_a), duration=duration - t_a, dt=dt, setpoint=psi_f,
        psi0=psi_f)
    assert np.std(started.d - d) < 0.01 * np.std(want)
    # the old sea is not what the ship feels
    old = load.at_heading(0.0, "yaw")(t)
    assert np.std(d - old) > np.std(want)


def test_truth_model_turns_in_the_table_loads_of_its_own_position():
    """4-DOF: the logged loads are the TurningLoad's at the logged heading and earth
    position; after a 180 deg turn the yaw moment is that of the final heading at the
    ship's own advance, close to the fixed-angle load of that heading. The advance includes
    the sway drift (v ~ 0.3 m/s here after the turn, some 10 m a minute across the waves),
    so unlike the 1-DOF ship the phase of ``U cos(beta) t`` drifts: over the minute after
    the turn its correlation with the moment falls to ~0.9."""
    load = table_turning_loads(COMPONENTS, CHI, U)
    model = FourDofVessel(vessel=NAVAL_VESSEL)
    dt, t_a = 0.05, 150.0
    res = simulate_truth(model, AsmcNdoAutopilot(SHIP), loads=load, duration=210.0, dt=dt,
                         setpoint=TURN)
    assert res.info["wave_load"] == "turning"
    s = res.north * math.cos(CHI) + res.east * math.sin(CHI)
    np.testing.assert_allclose(res.d, load(res.t, res.psi, s)[:, 2], rtol=0,
                               atol=1e-12 * np.abs(res.d).max())
    i_a = int(round(t_a / dt))
    psi_f = float(res.psi_d[-1])
    assert np.max(np.abs(res.psi[i_a:] - psi_f)) < math.radians(0.5)
    t, d = res.t[i_a:], res.d[i_a:]
    at_final = load(t, psi_f, s[i_a:])[:, 2]
    assert np.std(d - at_final) < 0.01 * np.std(d)
    fixed = load.at_heading(psi_f, "yaw", t0=t_a, advance0=s[i_a])(t)
    assert 0.8 < np.corrcoef(d, fixed)[0, 1]
    assert abs(np.corrcoef(d, load.at_heading(0.0, "yaw")(t))[0, 1]) < 0.5


def test_compiled_truth_turning_loop_equals_the_python_loop():
    """4-DOF: the compiled loop and the Python loop (different code: kernels against the
    autopilot's and the model's methods) agree to rounding through a turn."""
    load = table_turning_loads(COMPONENTS, CHI, U)
    model = FourDofVessel(vessel=NAVAL_VESSEL)
    kw = dict(loads=load, duration=40.0, dt=0.01, setpoint=TURN)
    a = simulate_truth(model, AsmcNdoAutopilot(SHIP), engine="numba", **kw)
    b = simulate_truth(model, AsmcNdoAutopilot(SHIP), engine="numpy", **kw)
    assert a.info["engine"] == "numba" and b.info["engine"] == "numpy"
    assert abs(a.psi[-1]) > 0.2
    for key, tol in (("psi", 1e-10), ("phi", 1e-10), ("v", 1e-9), ("north", 1e-7),
                     ("east", 1e-7)):
        np.testing.assert_allclose(a.signals[key], b.signals[key], rtol=0, atol=tol)
    np.testing.assert_allclose(a.d, b.d, rtol=0, atol=1e-9 * np.abs(b.d).max())
    ma, mb = a.metrics(), b.metrics()
    for key in ("psi_rms_deg", "delta_rms_deg", "yaw_cost"):
        assert ma[key] == pytest.approx(mb[key], rel=1e-8), key


def test_turning_loads_are_refused_where_they_do_not_run():
    with pytest.raises(InputError, match="channel"):
        simulate(SHIP, AsmcNdoAutopilot(SHIP), duration=1.0,
                 load=table_turning_loads(COMPONENTS, CHI, U, dofs=("sway",)))
    with pytest.raises(InputError, match="load"):
        simulate(SHIP, AsmcNdoAutopilot(SHIP), duration=1.0, load={"yaw": None})
    from coursekeeper.engine.batch import simulate_batch

    with pytest.raises(InputError, match="mix"):  # a batch is all fixed or all turning
        simulate_batch(SHIP, [AsmcNdoAutopilot(SHIP)] * 2, duration=1.0,
                       loads=[_strip(), strip_wave_load(COMPONENTS, CHI, U, HULL)])
    with pytest.raises(InputError, match="channel"):
        simulate_batch(SHIP, [AsmcNdoAutopilot(SHIP)], duration=1.0,
                       loads=[table_turning_loads(COMPONENTS, CHI, U, dofs=("sway",))])


def _lane_seas():
    """Three ships, each its own sea realisation, wave direction and source."""
    seas = [realise(SeaState(hs=4.0, period=8.0, heading=0.0), seed) for seed in (1, 2, 3)]
    return [strip_turning_load(seas[0], CHI, U, HULL),
            strip_turning_load(seas[1], CHI + 0.7, U, HULL),
            table_turning_loads(seas[2], CHI - 1.1, U, default_bem_table(), dofs=("yaw",))]


@pytest.mark.parametrize("autopilot, setpoints", [(AsmcNdoAutopilot(SHIP), [0.0, 0.6, -0.4]),
                                                  (PIDAutopilot.tuned(SHIP), TURN)],
                         ids=["asmc_ndo-constant", "pid-turn"])
def test_batch_lanes_in_turning_loads_are_their_single_runs_bit_for_bit(autopilot, setpoints):
    """simulate_batch in TurningLoads runs each ship through the single run's compiled
    loop (turning_blocks) and folds its metrics the same way: states, moments, advance and
    metrics of ship i are its single run's, bit for bit."""
    from coursekeeper.engine.batch import simulate_batch

    loads = _lane_seas()
    kw = dict(duration=40.0, dt=0.02)
    res = simulate_batch(SHIP, [autopilot] * 3, loads=loads, setpoints=setpoints,
                         output="timeseries", output_dt=0.1, **kw)
    assert res.info["wave_load"] == "turning" and res.info["engine"] == "numba"
    for i, load in enumerate(loads):
        sp = setpoints if callable(setpoints) else setpoints[i]
        one = simulate(SHIP, autopilot, load=load, setpoint=sp, output_dt=0.1, **kw)
        lane = res.ship(i)
        for key in ("psi", "r", "delta", "d", "wave_advance"):
            np.testing.assert_array_equal(lane.signals[key], one.signals[key], err_msg=key)
        assert res.ship_metrics(i) == one.metrics()
    assert abs(res.ship(1).psi[-1] - res.ship(0).psi[-1]) > 0.1 or callable(setpoints)


def test_numpy_turning_lanes_are_the_compiled_lanes_to_rounding(monkeypatch):
    """Without numba the batch runs the same stages vectorised over ships, every moment by
    the direct sum: the loads it logs are the TurningLoad's at the logged heading and
    advance (an independent evaluation), and states and metrics equal the compiled lanes
    (and so the single runs) to rounding."""
    from coursekeeper.engine import batch

    loads = _lane_seas()
    kw = dict(loads=loads, setpoints=TURN, duration=60.0, dt=0.02, output="timeseries",
              output_dt=0.1)
    aps = [AsmcNdoAutopilot(SHIP)] * 3
    a = batch.simulate_batch(SHIP, aps, **kw)
    monkeypatch.setattr(batch, "USE_NUMBA", False)
    b = batch.simulate_batch(SHIP, aps, **kw)
    assert b.info["engine"] == "numpy"
    for i, load in enumerate(loads):
        la, lb = a.ship(i), b.ship(i)
        assert abs(lb.psi[-1]) > 0.5  # well into the turn
        np.testing.assert_allclose(lb.d, load(lb.t, lb.psi, lb.signals["wave_advance"])[:, 0],
                                   rtol=0, atol=1e-12 * np.abs(lb.d).max())
        np.testing.assert_allclose(la.psi, lb.psi, rtol=0, atol=1e-12)
        np.testing.assert_allclose(la.signals["wave_advance"], lb.signals["wave_advance"],
                                   rtol=1e-13, atol=1e-9)
        np.testing.assert_allclose(la.d, lb.d, rtol=0, atol=1e-10 * np.abs(la.d).max())
        ma, mb = a.ship_metrics(i), b.ship_metrics(i)
        for key in ("psi_rms_deg", "delta_rms_deg", "yaw_cost", "rudder_travel_deg"):
            assert ma[key] == pytest.approx(mb[key], rel=1e-10), key


def test_truth_batch_lanes_in_turning_loads_are_their_single_runs_bit_for_bit():
    """simulate_truth_batch in TurningLoads (three ships, each its own sea, direction and
    setpoint): every ship's metrics are simulate_truth's in its load, bit for bit, and
    differ from ship to ship. A batch mixing TurningLoads and fixed-angle dicts is
    refused."""
    from coursekeeper.engine.truth_loop import simulate_truth_batch
    from coursekeeper.waves.rao_loads import rao_wave_loads

    seas = [realise(SeaState(hs=4.0, period=8.0, heading=0.0), seed) for seed in (1, 2, 3)]
    loads = [table_turning_loads(sea, CHI + shift, U) for sea, shift in
             zip(seas, (0.0, 0.7, -1.1), strict=True)]
    model = FourDofVessel(vessel=NAVAL_VESSEL)
    aps = [AsmcNdoAutopilot(SHIP)] * 3
    kw = dict(duration=30.0, dt=0.02)
    got = simulate_truth_batch(model, aps, loads=loads, setpoint=[0.0, 0.3, -0.2], psi0=0.1,
                               **kw)
    for i, (load, sp) in enumerate(zip(loads, (0.0, 0.3, -0.2), strict=True)):
        want = simulate_truth(model, aps[i], loads=load, setpoint=sp, psi0=0.1, **kw).metrics()
        assert got[i] == want
    assert len({m["psi_rms_deg"] for m in got}) == 3
    with pytest.raises(InputError, match="mix"):
        simulate_truth_batch(model, aps[:2], duration=1.0, dt=0.02,
                             loads=[loads[0], rao_wave_loads(seas[0], CHI, U)])
