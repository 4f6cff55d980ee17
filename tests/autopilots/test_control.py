"""Autopilots: sliding surface, laws, NDO convergence, invariants, real-time step."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coursekeeper.autopilots.ndo import AsmcNdoAutopilot, NonlinearDisturbanceObserver
from coursekeeper.autopilots.pid import PIDAutopilot
from coursekeeper.autopilots.sliding import SlidingSurface, linearising_rudder, project_rate
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot, SlidingModeAutopilot
from coursekeeper.engine.simulate import simulate
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.vessel import NAVAL_VESSEL
from coursekeeper.units import wrap_angle
from coursekeeper.waves.wave_load import WaveLoad

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180


def constant_load(moment):
    """A constant yaw moment (N m) as a zero-frequency wave component."""
    return WaveLoad(np.zeros(1), np.array([moment]), np.zeros(1), np.zeros(1))


def test_surface_solves_ac_transpose_h_zero():
    k = 0.1
    surface = SlidingSurface.from_design(MODEL, k)
    h = np.array([surface.h1, surface.h2])
    ac = surface.closed_loop_matrix(MODEL, k)
    np.testing.assert_allclose(ac.T @ h, 0.0, atol=1e-15)
    assert surface.h2 == pytest.approx(k - MODEL.a1)
    with pytest.raises(ValueError, match="k"):
        SlidingSurface.from_design(MODEL, MODEL.a1 - 0.1)


def test_feedback_linearisation_cancels_the_nonlinearity():
    rng = np.random.default_rng(3)
    r, u = rng.normal(size=20) * 0.05, rng.normal(size=20) * 0.02
    delta = linearising_rudder(u, r, MODEL)
    # eq 15 into eq 9 gives eq 16: r' = a1 r + u
    rdot = MODEL.a1 * r + MODEL.a2 * r * np.abs(r) + MODEL.a3 * delta
    np.testing.assert_allclose(rdot, MODEL.a1 * r + u, rtol=1e-12, atol=1e-16)


def test_smc_law_matches_eq24_in_degree_units():
    ap = SlidingModeAutopilot(MODEL, eta=2.0, k=0.1, phi=1.0)
    r, psi, psi_d = 0.3 * DEG, 4.0 * DEG, 0.0
    s = r + (0.1 - MODEL.a1) * psi
    expected = (-0.1 * r - 2 * DEG * np.tanh(s / DEG) - MODEL.a2 * r * abs(r)) / MODEL.a3
    assert ap.command(0.0, np.zeros(0), psi, r, psi_d) == pytest.approx(expected, rel=1e-12)
    # rad units read the same numbers as rad/s^2: 57.3 times larger switching
    rad = SlidingModeAutopilot(MODEL, eta=2.0 * DEG, phi=1.0 * DEG, gain_units="rad")
    assert rad.command(0.0, np.zeros(0), psi, r, psi_d) == pytest.approx(expected, rel=1e-12)


def test_heading_error_is_wrapped():
    ap = SlidingModeAutopilot(MODEL)
    near = ap.command(0.0, np.zeros(0), np.deg2rad(359.0), 0.0, np.deg2rad(1.0))
    same = ap.command(0.0, np.zeros(0), np.deg2rad(-1.0), 0.0, np.deg2rad(1.0))
    assert near == pytest.approx(same, rel=1e-12)
    assert wrap_angle(np.pi) == pytest.approx(-np.pi)
    assert wrap_angle(-np.pi) == pytest.approx(-np.pi)
    np.testing.assert_allclose(wrap_angle(np.array([3 * np.pi, 0.5])), [-np.pi, 0.5])


def test_projection_operator():
    assert project_rate(10.0, 1.0, 1.0, 10.0) == 0.0
    assert project_rate(10.0, -1.0, 1.0, 10.0) == -1.0
    assert project_rate(1.0, -1.0, 1.0, 10.0) == 0.0
    assert project_rate(5.0, 3.0, 1.0, 10.0) == 3.0


@pytest.mark.parametrize("a", [5.0, 30.0])
def test_ndo_error_decays_as_exp_minus_a_t(a):
    # eq 37: with a constant disturbance and the exact model, d - d_hat = d exp(-a t).
    d = 2.0e6
    ap = AsmcNdoAutopilot(MODEL, a=a)
    res = simulate(MODEL, ap, load=constant_load(d), duration=0.6, dt=0.001,
                   setpoint=5 * DEG)
    err = res.d - res.d_hat
    keep = np.abs(err) > 1e-6 * d
    rate = -np.polyfit(res.t[keep], np.log(np.abs(err[keep])), 1)[0]
    assert rate == pytest.approx(a, rel=0.01)
    assert err[0] == pytest.approx(d)


@pytest.mark.parametrize("period", [0.01, 0.1, 0.5])
def test_standalone_ndo_real_time_step_tracks_constant_disturbance(period):
    """Sampled at 100 Hz down to 2 Hz (a dt = 5, where one Euler step per sample would
    diverge), the real-time step converges on a constant disturbance."""
    from scipy.integrate import solve_ivp

    d, delta = 1.0e6, 2 * DEG
    obs = NonlinearDisturbanceObserver(MODEL, a=10.0)
    sol = solve_ivp(lambda t, y: [MODEL.a1 * y[0] + MODEL.a2 * y[0] * abs(y[0])
                                  + MODEL.a3 * delta + MODEL.a4 * d],
                    (0.0, 40.0), [0.0], dense_output=True, rtol=1e-12, atol=1e-14)
    for t in np.arange(0.0, 40.0 + period / 2, period):
        r = float(sol.sol(t)[0])
        obs.step(t, 0.0, r, 0.0, delta_applied=delta)
    assert obs.estimate(obs.state, r) == pytest.approx(d, rel=1e-6)
    assert np.all(np.isfinite(obs.state))


@pytest.mark.parametrize(
    "make",
    [
        lambda: SlidingModeAutopilot(MODEL),
        lambda: AdaptiveSlidingModeAutopilot(MODEL),
        lambda: AsmcNdoAutopilot(MODEL),
        lambda: PIDAutopilot.tuned(MODEL),
    ],
    ids=["smc", "asmc", "asmc_ndo", "pid"],
)
def test_calm_water_heading_change(make):
    res = simulate(MODEL, make(), duration=150.0, dt=0.02, setpoint=10 * DEG)
    late = res.t > 100.0
    assert np.max(np.abs(res.heading_error[late])) < 0.5 * DEG
    if "s" in res.signals:
        assert abs(res.s[-1]) < 1e-3 * DEG
        assert np.max(np.abs(res.s[late])) < 0.05 * DEG


def test_asmc_lyapunov_eq29_decreases_outside_boundary_layer():
    """V = s^2/2 + alpha (eta_hat - eta*)^2 / 2 with eta* > h1 |a4 d| (eq 29-30).

    With tanh switching, V' <= |s| (h1|dbar| - eta*) + eta_hat |s| (1 - tanh(|s|/phi)),
    so eta* includes the tanh defect allowed at |s| >= 3 phi; V must not increase there.
    """
    d = 3.0e5  # 0.2 deg/s^2 of yaw acceleration: the rudder never saturates
    ap = AdaptiveSlidingModeAutopilot(MODEL, eta0=1.0, eta_max=3.0, alpha=0.5)
    big = RudderActuator(max_angle=np.deg2rad(80))
    res = simulate(MODEL, ap, load=constant_load(d), actuator=big, duration=30.0, dt=0.005,
                   setpoint=20 * DEG)
    assert np.max(np.abs(res.delta_cmd)) < big.max_angle
    phi = ap.phi_rad
    eta_star = abs(MODEL.a4 * d) + ap.bounds.high * (1 - np.tanh(3.0)) + 1e-4
    V = 0.5 * res.s**2 + 0.5 * ap.alpha * (res.eta_hat - eta_star) ** 2
    outside = (np.abs(res.s[:-1]) > 3 * phi) & (np.abs(res.s[1:]) > 3 * phi)
    assert outside.sum() > 100  # the test looks at a real reaching phase
    dV = np.diff(V)[outside]
    assert np.all(dV <= 1e-12 * V[:-1][outside])
    # and the surface is reached: s ends inside the boundary layer
    assert abs(res.s[-1]) < phi


def test_asmc_ndo_lyapunov_eq44_decreases_outside_boundary_layer():
    d = 3.0e5
    ap = AsmcNdoAutopilot(MODEL, eta0=1.0, eta_max=3.0)
    big = RudderActuator(max_angle=np.deg2rad(80))
    res = simulate(MODEL, ap, load=constant_load(d), actuator=big, duration=30.0, dt=0.005,
                   setpoint=20 * DEG)
    phi = ap.phi_rad
    eta_star = ap.bounds.high * (1 - np.tanh(3.0)) + 1e-4
    d_tilde = res.d - res.d_hat
    V = 0.5 * res.s**2 + 0.5 * ap.alpha * (res.eta_hat - eta_star) ** 2 + 0.5 * d_tilde**2
    outside = (np.abs(res.s[:-1]) > 3 * phi) & (np.abs(res.s[1:]) > 3 * phi)
    assert outside.sum() > 100
    assert np.all(np.diff(V)[outside] <= 1e-12 * V[:-1][outside])


@settings(max_examples=15, deadline=None)
@given(
    eta=st.floats(0.5, 20.0),
    phi=st.floats(0.05, 5.0),
    k=st.floats(0.0, 1.0),
    alpha=st.floats(0.01, 5.0),
    eta_min=st.floats(0.1, 5.0),
    span=st.floats(0.0, 20.0),
    a=st.floats(1.0, 60.0),
    limit_deg=st.floats(5.0, 45.0),
    moment=st.floats(-5e6, 5e6),
    target_deg=st.floats(-90.0, 90.0),
    lag=st.sampled_from([None, 0.2]),
)
def test_invariants_rudder_limit_and_projection_bounds(
    eta, phi, k, alpha, eta_min, span, a, limit_deg, moment, target_deg, lag
):
    eta_max = eta_min + span
    eta0 = min(max(eta, eta_min), eta_max)
    actuator = RudderActuator(max_angle=np.deg2rad(limit_deg), time_constant=lag,
                              max_rate=np.deg2rad(20) if lag else None)
    load = WaveLoad(np.array([0.0, 0.6]), np.array([moment, moment]), np.array([0.0, moment]),
                    np.array([0.0, 1.0]))
    for ap in (
        SlidingModeAutopilot(MODEL, eta=eta, phi=phi, k=k),
        AdaptiveSlidingModeAutopilot(MODEL, eta0=eta0, alpha=alpha, eta_min=eta_min,
                                     eta_max=eta_max, phi=phi, k=k),
        AsmcNdoAutopilot(MODEL, eta0=eta0, alpha=alpha, eta_min=eta_min, eta_max=eta_max,
                         phi=phi, k=k, a=a),
        PIDAutopilot.tuned(MODEL),
    ):
        res = simulate(MODEL, ap, load=load, actuator=actuator, duration=12.0, dt=0.02,
                       setpoint=np.deg2rad(target_deg))
        assert np.all(np.abs(res.delta) <= actuator.max_angle)
        if "eta_hat" in res.signals and isinstance(ap, AdaptiveSlidingModeAutopilot):
            assert np.all(res.eta_hat >= ap.bounds.low)
            assert np.all(res.eta_hat <= ap.bounds.high)
            assert np.all(np.diff(res.eta_hat) >= 0)  # |s|/alpha never lowers the gain


def test_adaptive_gain_hits_and_holds_the_upper_bound():
    ap = AdaptiveSlidingModeAutopilot(MODEL, eta0=2.5, alpha=0.01, eta_max=3.0)
    res = simulate(MODEL, ap, duration=30.0, dt=0.01, setpoint=30 * DEG)
    assert res.eta_hat[-1] == pytest.approx(ap.bounds.high)
    assert np.all(res.eta_hat <= ap.bounds.high)


def test_pid_anti_windup_limits_overshoot():
    limited = RudderActuator(max_angle=np.deg2rad(10))
    base = PIDAutopilot.tuned(MODEL)
    windup = PIDAutopilot(kp=base.kp, ki=base.ki, kd=base.kd, tracking_time=1e6)
    res_aw = simulate(MODEL, base, actuator=limited, duration=200.0, dt=0.02,
                      setpoint=60 * DEG)
    res_wu = simulate(MODEL, windup, actuator=limited, duration=200.0, dt=0.02,
                      setpoint=60 * DEG)
    over_aw = np.max(res_aw.psi) - 60 * DEG
    over_wu = np.max(res_wu.psi) - 60 * DEG
    assert over_aw < over_wu


def test_real_time_step_matches_simulator():
    """The stateful step (Euler on controller states) tracks the RK4 closed loop."""
    ap = AdaptiveSlidingModeAutopilot(MODEL)
    dt = 0.001
    res = simulate(MODEL, ap, duration=5.0, dt=dt, setpoint=5 * DEG)
    ap.reset()
    for i in range(0, len(res.t), 10):  # a 100 Hz autopilot fed the sampled truth
        cmd = ap.step(res.t[i], res.psi[i], res.r[i], 5 * DEG,
                      delta_applied=res.delta[max(i - 10, 0)])
    assert cmd == pytest.approx(res.delta_cmd[-1], abs=0.2 * DEG)
    assert ap.state[0] == pytest.approx(res.eta_hat[-1], rel=0.02)
    ap.reset()
    assert ap.state[0] == pytest.approx(2.5 * DEG)
    with pytest.raises(ValueError, match="backwards"):
        ap.step(1.0, 0, 0, 0)
        ap.step(0.5, 0, 0, 0)


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: SlidingModeAutopilot(MODEL, eta=-1.0), "eta"),
        (lambda: SlidingModeAutopilot(MODEL, phi=float("nan")), "phi"),
        (lambda: SlidingModeAutopilot(MODEL, switching="sat"), "switching"),
        (lambda: SlidingModeAutopilot(MODEL, gain_units="grad"), "gain_units"),
        (lambda: AdaptiveSlidingModeAutopilot(MODEL, eta0=20.0), "eta0"),
        (lambda: AdaptiveSlidingModeAutopilot(MODEL, eta_min=5.0, eta_max=2.0), "eta"),
        (lambda: AdaptiveSlidingModeAutopilot(MODEL, alpha=0.0), "alpha"),
        (lambda: AsmcNdoAutopilot(MODEL, a=-3.0), "a"),
        (lambda: PIDAutopilot(kp=0.0), "kp"),
        (lambda: RudderActuator(max_angle=-0.1), "max_angle"),
        (lambda: SlidingModeAutopilot("ship"), "design"),
    ],
)
def test_bad_settings_raise_value_error_naming_the_field(make, field):
    with pytest.raises(ValueError, match=field):
        make()


def test_sign_switching_option():
    ap = SlidingModeAutopilot(MODEL, switching="sign")
    s_pos = ap.command(0.0, np.zeros(0), 0.01 * DEG, 0.0, 0.0)
    smooth = SlidingModeAutopilot(MODEL)
    assert abs(s_pos) > abs(smooth.command(0.0, np.zeros(0), 0.01 * DEG, 0.0, 0.0))


def test_adaptation_dead_zone_rate():
    """Rate zero inside the dead zone, (|s| - s0)/alpha outside, the paper's |s|/alpha at 0."""
    from coursekeeper.autopilots.smc import adaptation_rate

    s = np.linspace(-0.01, 0.01, 201)
    lo, hi = 1 * DEG, 10 * DEG
    paper = adaptation_rate(s, 5 * DEG, 0.5, lo, hi, 0.0)
    np.testing.assert_array_equal(paper, np.abs(s) / 0.5)
    zoned = adaptation_rate(s, 5 * DEG, 0.5, lo, hi, 0.004)
    np.testing.assert_array_equal(zoned[np.abs(s) <= 0.004], 0.0)
    outside = np.abs(s) > 0.004
    np.testing.assert_allclose(zoned[outside], (np.abs(s[outside]) - 0.004) / 0.5, rtol=1e-12)
    with pytest.raises(ValueError, match="dead_zone"):
        AdaptiveSlidingModeAutopilot(MODEL, dead_zone=-0.1)


def test_dead_zone_stops_the_gain_drift_in_waves():
    """The paper's law climbs to eta_max in the paper's sea; a 0.2 deg/s zone holds it lower."""
    from coursekeeper.ship.hull import naval_vessel_sections
    from coursekeeper.waves.sea import realise
    from coursekeeper.waves.spectra import SeaState
    from coursekeeper.waves.strip import strip_wave_load

    sea = SeaState()
    load = strip_wave_load(realise(sea, rng=np.random.default_rng(1)), sea.heading,
                           NAVAL_VESSEL.speed, naval_vessel_sections())
    paper = simulate(MODEL, AdaptiveSlidingModeAutopilot(MODEL), load=load, duration=300.0)
    zoned = simulate(MODEL, AdaptiveSlidingModeAutopilot(MODEL, dead_zone=0.2), load=load,
                     duration=300.0)
    assert paper.eta_hat[-1] == pytest.approx(10 * DEG)  # on the projection bound
    assert zoned.eta_hat[-1] < 0.7 * 10 * DEG
    assert np.all(np.diff(zoned.eta_hat) >= 0)  # the rate is never negative
    assert np.all((zoned.eta_hat >= 1 * DEG) & (zoned.eta_hat <= 10 * DEG))
    # the price: a lower gain tracks less tightly, still far below a degree
    assert paper.metrics()["psi_rms_deg"] < zoned.metrics()["psi_rms_deg"] < 0.2
    default = simulate(MODEL, AdaptiveSlidingModeAutopilot(MODEL, dead_zone=0.0), load=load,
                       duration=300.0)
    np.testing.assert_array_equal(default.psi, paper.psi)
