"""The heading reference model (Fossen 2011, sec. 12.1): the linear third-order response,
the rate and acceleration limits, the short way round, the turn radius, consistency."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

from coursekeeper.autopilots.reference_model import (
    HeadingReference,
    ReferenceSetpoint,
    reference_trajectory,
    turn_rate_for_radius,
)
from coursekeeper.units import wrap_angle
from coursekeeper.validation import InputError

DEG = np.pi / 180


@pytest.mark.parametrize("zeta", [0.7, 1.0])
def test_linear_step_response_is_the_third_order_transfer_function(zeta):
    w, change = 0.3, 20 * DEG
    t = np.arange(0, 60, 0.05)
    psi, r, a = reference_trajectory(t, 0.0, change, w, zeta)
    tf = signal.lti([w**3], np.polymul([1, w], [1, 2 * zeta * w, w**2]))
    _, expected, _ = signal.lsim(tf, np.full_like(t, change), t)
    assert np.max(np.abs(psi - expected)) < 1e-6 * change
    # rate and acceleration: the derivatives of the transfer function's response
    _, rate = signal.step(signal.lti([w**3, 0], tf.den), T=t)
    assert np.max(np.abs(r - change * rate)) < 1e-6 * change


@settings(max_examples=25, deadline=None)
@given(change=st.floats(-179, 179), rate=st.floats(0.3, 3), accel=st.floats(0.05, 1),
       w=st.floats(0.05, 1))
def test_limits_are_never_exceeded(change, rate, accel, w):
    model = HeadingReference(w, 1.0, rate * DEG, accel * DEG)
    sp = model.setpoint(0.0, change * DEG, dt=0.05, horizon=2000)
    assert np.max(np.abs(sp.r_d)) <= rate * DEG * (1 + 1e-12)
    assert np.max(np.abs(sp.rdot_d)) <= accel * DEG * (1 + 1e-12)
    assert abs(wrap_angle(sp.psi_d[-1] - change * DEG)) < 1e-6


def test_step_reaches_the_command_and_holds_the_previous_one_between_calls():
    model = HeadingReference(0.2, 1.0, 1 * DEG, 0.5 * DEG)
    model.reset(10 * DEG)
    assert model.step(5.0, 10 * DEG) == (pytest.approx(10 * DEG), 0.0, 0.0)
    for t in np.arange(5.1, 300, 0.1):
        psi, r, a = model.step(t, 55 * DEG)
    assert psi == pytest.approx(55 * DEG, abs=1e-8)
    assert abs(r) < 1e-8 and abs(a) < 1e-8
    with pytest.raises(InputError):
        model.step(1.0, 0.0)


def test_350_deg_from_0_turns_minus_10_deg():
    psi, r, _ = reference_trajectory(np.arange(0, 200, 0.1), 0.0, 350 * DEG, 0.2, 1.0,
                                     1 * DEG, 0.5 * DEG)
    assert psi[-1] == pytest.approx(-10 * DEG, abs=1e-8)
    assert np.all(r <= 1e-12) and np.min(psi) >= -10 * DEG - 1e-9  # no turn to port
    model = HeadingReference(0.2)
    model.reset(0.0)
    for t in np.arange(0, 200, 0.5):
        psi_d, _, _ = model.step(t, 350 * DEG)
    assert psi_d == pytest.approx(-10 * DEG, abs=1e-8)


def test_turn_radius_sets_the_rate_limit():
    speed, radius = 15 * 1852 / 3600, 500.0
    assert turn_rate_for_radius(speed, radius) == pytest.approx(speed / radius)
    model = HeadingReference.for_turn_radius(speed, radius, 0.2, max_acceleration=0.5 * DEG)
    assert model.max_rate == pytest.approx(speed / radius)
    sp = model.setpoint(0.0, 90 * DEG)
    assert np.max(np.abs(sp.r_d)) == pytest.approx(speed / radius)


def test_heading_rate_and_acceleration_are_consistent():
    model = HeadingReference(0.3, 0.9, 1 * DEG, 0.5 * DEG, max_step=0.01)
    t = np.arange(0, 150, 0.01)
    psi, r, a = model.trajectory(t, 5 * DEG, 60 * DEG, t0=10.0)
    assert np.all(psi[t <= 10.0] == 5 * DEG)
    # r_d is the derivative of psi_d, rdot_d that of r_d (rdot_d is discontinuous at the
    # limits: compare the integrals)
    # (central differences are off by up to rdot_max dt / 4 where the acceleration jumps)
    rate_error = np.abs(np.gradient(psi, t) - r)
    assert np.max(rate_error) < 0.5 * DEG * 0.01 / 4 * 1.01
    assert np.median(rate_error) < 1e-6 * DEG
    r_int = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(t))])
    np.testing.assert_allclose(r_int, r, atol=5e-3 * DEG)


def test_setpoint_is_a_simulator_schedule():
    from coursekeeper.autopilots.smc import SlidingModeAutopilot
    from coursekeeper.engine.simulate import simulate
    from coursekeeper.ship.vessel import NAVAL_VESSEL
    plant = NAVAL_VESSEL.steering_model()
    sp = HeadingReference(0.2, 1.0, 1 * DEG, 0.5 * DEG).setpoint(0.0, 20 * DEG, t0=5.0)
    assert isinstance(sp, ReferenceSetpoint)
    assert sp(0.0) == 0.0 and sp(1e6) == pytest.approx(20 * DEG)
    assert sp.rate(2.0) == 0.0 and sp.acceleration(1e6) == 0.0
    result = simulate(plant, SlidingModeAutopilot(plant), duration=60.0, setpoint=sp)
    np.testing.assert_allclose(result.signals["psi_d"], sp(result.t))
    assert result.signals["psi_d"][-1] == pytest.approx(20 * DEG, abs=0.05 * DEG)
    assert abs(result.signals["psi"][-1] - 20 * DEG) < 0.5 * DEG


def test_settings_are_checked():
    for bad in (dict(omega=0.0), dict(omega=0.2, zeta=-1), dict(omega=0.2, max_rate=0.0),
                dict(omega=0.2, max_acceleration=-1.0), dict(omega=float("nan"))):
        with pytest.raises(InputError):
            HeadingReference(**bad)
    with pytest.raises(InputError):
        turn_rate_for_radius(7.7, 0.0)


def test_stiff_settings_still_settle_on_the_command():
    """omega = 5 rad/s, zeta = 10 (allowed by the configuration): RK4 steps beyond the
    model's stability would lock the saturated acceleration into a fixed point; the step
    is bounded so that the reference ends on the command, at rest."""
    deg = np.pi / 180
    ref = HeadingReference(5.0, 10.0, max_rate=1 * deg, max_acceleration=0.5 * deg)
    assert ref.max_step <= 1.0 / (21.0 * 5.0)
    ref.reset(0.0)
    for k in range(6001):  # 20 Hz for 300 s
        psi_d, r_d, rdot_d = ref.step(0.05 * k, 10 * deg)
    assert psi_d == pytest.approx(10 * deg, abs=1e-9)
    assert abs(r_d) < 1e-9 and abs(rdot_d) < 1e-9


def test_reset_mid_turn_keeps_turning():
    """reset(psi0, r0): the model starts at the rate (clipped to its limit) without
    acceleration, so a re-engaging autopilot is not asked to stop the turn."""
    deg = np.pi / 180
    ref = HeadingReference(0.2, 1.0, max_rate=1 * deg, max_acceleration=0.5 * deg)
    ref.reset(0.3, 0.8 * deg)
    psi_d, r_d, rdot_d = ref.step(0.0, 0.3 + 45 * deg)
    assert (psi_d, r_d) == (0.3, pytest.approx(0.8 * deg))
    assert abs(rdot_d) < 0.05 * deg  # the command pulls, the turn is not braked
    ref.reset(0.0, 5 * deg)
    assert ref.step(0.0, 0.0)[1] == pytest.approx(1 * deg)  # clipped to the limit
