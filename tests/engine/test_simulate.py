"""The simulator: integrators against each other, step-size convergence, labels, bad input."""

import numpy as np
import pytest

from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot, SlidingModeAutopilot
from coursekeeper.engine.metrics import step_response_metrics
from coursekeeper.engine.simulate import simulate
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.vessel import NAVAL_VESSEL

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180


@pytest.mark.slow
def test_rk4_agrees_with_solve_ivp_on_paper_scenario(paper_load):
    ap = AsmcNdoAutopilot(MODEL)
    rk4 = simulate(MODEL, ap, load=paper_load, duration=60.0, dt=0.01, output_dt=0.1)
    ivp = simulate(MODEL, ap, load=paper_load, duration=60.0, dt=0.01, output_dt=0.1,
                   integrator="solve_ivp", rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(rk4.psi, ivp.psi, atol=1e-4 * DEG)
    np.testing.assert_allclose(rk4.delta, ivp.delta, atol=1e-3 * DEG)
    np.testing.assert_allclose(rk4.d_hat, ivp.d_hat, atol=1e-4 * np.max(np.abs(ivp.d)))
    assert rk4.metrics()["yaw_cost"] == pytest.approx(ivp.metrics()["yaw_cost"], rel=1e-3)


def test_halving_dt_changes_heading_by_less_than_1e_3_deg(paper_load):
    ap = AdaptiveSlidingModeAutopilot(MODEL)
    coarse = simulate(MODEL, ap, load=paper_load, duration=60.0, dt=0.02, output_dt=0.1)
    fine = simulate(MODEL, ap, load=paper_load, duration=60.0, dt=0.01, output_dt=0.1)
    assert np.max(np.abs(coarse.psi - fine.psi)) < 1e-3 * DEG


def test_phase_recurrence_matches_direct_wave_sum(paper_load):
    # The RK4 path evaluates the moment by phasor rotation; it must equal eq 14 directly.
    res = simulate(MODEL, SlidingModeAutopilot(MODEL), load=paper_load, duration=200.0,
                   dt=0.01, output_dt=1.0)
    direct = paper_load(res.t)
    np.testing.assert_allclose(res.d, direct, atol=1e-9 * np.max(np.abs(direct)))


def test_same_inputs_same_numbers(paper_load):
    a = simulate(MODEL, AsmcNdoAutopilot(MODEL), load=paper_load, duration=10.0)
    b = simulate(MODEL, AsmcNdoAutopilot(MODEL), load=paper_load, duration=10.0)
    for name in a.signals:
        np.testing.assert_array_equal(a.signals[name], b.signals[name])


def test_result_is_labelled(paper_load):
    res = simulate(MODEL, AsmcNdoAutopilot(MODEL), load=paper_load, duration=2.0,
                   output_dt=0.5)
    np.testing.assert_allclose(res.t, [0, 0.5, 1.0, 1.5, 2.0])
    for name in ("psi", "r", "psi_d", "heading_error", "delta_cmd", "delta", "d", "s",
                 "eta_hat", "d_hat"):
        assert res.signals[name].shape == res.t.shape
        assert getattr(res, name) is res.signals[name]
    assert res.info["autopilot"] == "AsmcNdoAutopilot"
    with pytest.raises(AttributeError):
        _ = res.nonexistent


def test_rudder_machinery_lag_and_rate_limit():
    act = RudderActuator(max_rate=np.deg2rad(5.0), time_constant=0.2)
    res = simulate(MODEL, SlidingModeAutopilot(MODEL), actuator=act, duration=10.0, dt=0.01,
                   setpoint=20 * DEG)
    rate = np.diff(res.delta) / 0.01
    assert np.max(np.abs(rate)) <= np.deg2rad(5.0) * (1 + 1e-9)
    assert np.all(np.abs(res.delta) <= act.max_angle)
    # the command jumps at once, the rudder needs max_angle/max_rate to get there
    assert abs(res.delta_cmd[1]) > np.deg2rad(20)
    assert abs(res.delta[100]) == pytest.approx(np.deg2rad(5.0), rel=0.05)


def test_step_response_metrics_on_a_known_curve():
    t = np.linspace(0, 100, 10001)
    wn, zeta = 0.2, 0.5
    wd = wn * np.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    m = step_response_metrics(t, y * 10 * DEG, 0.0, 10 * DEG)
    assert m["overshoot_pct"] == pytest.approx(100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2)),
                                               rel=1e-3)
    assert m["rise_time_s"] == pytest.approx(8.2, abs=0.2)  # (1.8/wn)-ish for zeta 0.5


def test_metrics_closed_forms():
    t = np.linspace(0, 10, 100001)
    e = 0.1 * np.sin(2 * np.pi * t)
    signals = {"heading_error": e, "delta": np.full_like(t, 0.2), "psi": e,
               "d": np.ones_like(t), "d_hat": np.full_like(t, 0.95)}
    m = __import__("coursekeeper.engine.metrics", fromlist=["x"]).compute_metrics(t, signals, 0.2)
    assert m["yaw_cost"] == pytest.approx(0.01 * 10 / 2, rel=1e-6)
    assert m["rudder_cost"] == pytest.approx(0.04 * 10, rel=1e-9)
    assert m["psi_rms_deg"] == pytest.approx(np.rad2deg(0.1 / np.sqrt(2)), rel=1e-6)
    assert m["saturated_fraction"] == 1.0
    assert m["ndo_error_fraction"] == pytest.approx(0.05)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"duration": -1.0}, "duration"),
        ({"dt": float("nan")}, "dt"),
        ({"integrator": "euler"}, "integrator"),
        ({"duration": 1.0, "dt": 0.3}, "duration"),
        ({"output_dt": 0.015}, "output_dt"),
        ({"setpoint": float("nan")}, "setpoint"),
    ],
)
def test_bad_simulation_input(kwargs, field):
    with pytest.raises(ValueError, match=field):
        simulate(MODEL, SlidingModeAutopilot(MODEL), **kwargs)


def test_plant_and_autopilot_types_checked():
    with pytest.raises(ValueError, match="plant"):
        simulate("ship", SlidingModeAutopilot(MODEL))
    with pytest.raises(ValueError, match="autopilot"):
        simulate(MODEL, "smc")
