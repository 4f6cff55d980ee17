"""The course-changing reference fed forward into every autopilot (issue 12).

The sliding surface tracks the reference (``s = h1 (r - r_d) + h2 (psi - psi_d)``) and the
laws add ``(h2/h1) r_d + rdot_d`` (sliding mode) or the design model's inverse (PID). On the
nominal model in calm water both make the heading follow the reference exactly.
"""

import numpy as np
import pytest

from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.autopilots.pid import PIDAutopilot, pid_command
from coursekeeper.autopilots.reference_model import HeadingReference
from coursekeeper.autopilots.smc import (
    AdaptiveSlidingModeAutopilot,
    SlidingModeAutopilot,
    sliding_mode_rudder,
)
from coursekeeper.engine.simulate import simulate
from coursekeeper.engine.truth_loop import simulate_truth
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.truth import FourDofVessel
from coursekeeper.units import wrap_angle

DEG = np.pi / 180
LAWS = {
    "smc": SlidingModeAutopilot, "asmc": AdaptiveSlidingModeAutopilot,
    "asmc_ndo": AsmcNdoAutopilot, "pid": PIDAutopilot.tuned,
}
TURN = HeadingReference(0.2, 1.0, max_rate=1.0 * DEG, max_acceleration=0.5 * DEG)


def test_the_sliding_law_keeps_s_dot_equal_to_the_reaching_law(model):
    """Derivation identity: on eq 9 itself, s' = h1 (r' - rdot_d) + h2 (r - r_d) is exactly
    -eta tanh(s / phi) for any state and any reference (unsaturated rudder)."""
    rng = np.random.default_rng(5)
    law = SlidingModeAutopilot(model)
    r, r_d = rng.normal(0, 0.02, 200), rng.normal(0, 0.02, 200)
    psi, psi_d = rng.normal(0, 0.2, 200), rng.normal(0, 0.2, 200)
    rdot_d = rng.normal(0, 0.005, 200)
    h1, h2 = law.surface.h1, law.surface.h2
    eta, phi = law.eta * DEG, law.phi_rad
    delta = sliding_mode_rudder(r, psi, psi_d, r_d, rdot_d, eta, 0.0, law.k, h1, h2, phi, 0.0,
                                model.a2, model.a3)
    r_dot = model.a1 * r + model.a2 * r * np.abs(r) + model.a3 * delta  # eq 9, calm
    s = h1 * (r - r_d) + h2 * wrap_angle(psi - psi_d)
    s_dot = h1 * (r_dot - rdot_d) + h2 * (r - r_d)
    np.testing.assert_allclose(s_dot, -eta * np.tanh(s / phi), atol=1e-14)
    np.testing.assert_allclose(law.diagnostics(0.0, None, psi, r, psi_d, r_d)["s"], s,
                               atol=1e-15)


def test_course_keeping_is_the_papers_law(model):
    """With r_d = rdot_d = 0 the law is eq 24 written out independently."""
    law = SlidingModeAutopilot(model)
    r, psi = 0.01, 0.05
    s = r + (law.k - model.a1) * psi
    eq24 = (-law.k * r - law.eta * DEG * np.tanh(s / law.phi_rad)
            - model.a2 * r * abs(r)) / model.a3
    assert law.command(0.0, None, psi, r, 0.0) == pytest.approx(eq24, rel=1e-14)


def test_pid_feedforward_turns_the_model_at_the_reference(model):
    """The PID's feedforward is eq 9 inverted: on the reference (e = 0, r = r_d, q = 0) the
    model turns at exactly rdot_d."""
    pid = PIDAutopilot.tuned(model)
    r_d, rdot_d = 0.8 * DEG, 0.3 * DEG
    delta = pid_command(0.0, r_d, 0.2, 0.2, r_d, rdot_d, pid.kp, pid.kd, model.a1, model.a2,
                        1.0 / model.a3)
    assert model.a1 * r_d + model.a2 * r_d * abs(r_d) + model.a3 * delta == pytest.approx(
        rdot_d, rel=1e-12)
    assert PIDAutopilot(kp=0.6, ki=0.01, kd=1.0).command(0.0, [0.0], 0.2, r_d, 0.2, r_d,
                                                         rdot_d) == 0.0  # no model: none


@pytest.mark.parametrize("name", list(LAWS))
def test_every_autopilot_follows_the_reference_exactly_on_the_nominal_model(model, name):
    """Calm water, plant = design, starting on the reference: the tracking error stays at
    accuracy of the reference itself with the feedforward (its acceleration jumps where its
    limits engage, inside its own RK4 steps: 4e-4 deg for the sliding-mode laws, 2e-3 deg
    for the stiffer PID, whatever the loop's dt), and is the lag of feedback-only tracking
    (2.6-8.9 deg) when the same reference is given as a heading schedule only."""
    setpoint = TURN.setpoint(0.0, 45 * DEG, t0=5.0)
    law = LAWS[name](model)
    whole = simulate(model, law, duration=90.0, dt=0.02, setpoint=setpoint)
    heading_only = simulate(model, law, duration=90.0, dt=0.02, setpoint=lambda t: setpoint(t))
    e_whole = np.max(np.abs(whole.signals["heading_error"]))
    e_heading = np.max(np.abs(heading_only.signals["heading_error"]))
    assert e_whole < 5e-3 * DEG
    assert e_heading > 1.0 * DEG
    assert whole.psi[-1] == pytest.approx(setpoint(90.0), abs=1e-3 * DEG)
    assert setpoint(90.0) == pytest.approx(45 * DEG, abs=0.01 * DEG)  # nearly there
    assert np.max(np.abs(whole.r)) <= 1.0 * DEG * (1 + 1e-3)  # the turn-rate limit holds


@pytest.mark.parametrize("name", ["asmc_ndo", "pid"])
def test_engine_and_independent_integrator_agree_with_a_reference(model, paper_load, name):
    """Compiled fixed-step engine against scipy's adaptive DOP853 (the Python right-hand
    side over the autopilot's methods), a turn in the paper's waves."""
    setpoint = TURN.setpoint(0.0, 20 * DEG, t0=2.0)
    kw = dict(load=paper_load, duration=25.0, setpoint=setpoint, output_dt=0.1)
    law = LAWS[name](model)
    rk4 = simulate(model, law, **kw)
    ivp = simulate(model, law, integrator="solve_ivp", **kw)
    # the reference is piecewise linear in time (its 0.01 s grid): a tolerance of its kinks
    np.testing.assert_allclose(rk4.psi, ivp.psi, atol=2e-3 * DEG)
    np.testing.assert_allclose(rk4.delta, ivp.delta, atol=0.02 * DEG)


def test_real_time_step_takes_the_reference(model):
    law = SlidingModeAutopilot(model)
    ref = (0.3, 0.01, 0.002)
    law.reset()
    cmd = law.step(0.0, 0.25, 0.008, ref[0], r_d=ref[1], rdot_d=ref[2])
    assert cmd == pytest.approx(float(law.command(0.0, None, 0.25, 0.008, *ref)), rel=1e-15)
    assert cmd != pytest.approx(float(law.command(0.0, None, 0.25, 0.008, ref[0])))
    with pytest.raises(ValueError, match="r_d"):
        law.step(0.1, 0.25, 0.008, 0.3, r_d=float("nan"))


@pytest.mark.numba
def test_truth_model_turns_along_the_reference_on_both_engines():
    """The 4-DOF truth model (eq 9 only approximates it) under ASMC+NDO: compiled and
    Python loops agree, and the feedforward halves the tracking error of heading-only."""
    truth = FourDofVessel()
    design = truth.vessel.steering_model()
    setpoint = TURN.setpoint(0.0, 30 * DEG, t0=2.0)
    kw = dict(duration=40.0, setpoint=setpoint, actuator=RudderActuator(), output_dt=0.5)
    fast = simulate_truth(truth, AsmcNdoAutopilot(design), engine="numba", **kw)
    short = {**kw, "duration": 10.0}  # the Python loop is slow: its first 10 s, in the turn
    slow = simulate_truth(truth, AsmcNdoAutopilot(design), engine="numpy", **short)
    np.testing.assert_allclose(fast.psi[:len(slow.psi)], slow.psi, atol=1e-8)
    kw["setpoint"] = lambda t: setpoint(t)
    heading_only = simulate_truth(truth, AsmcNdoAutopilot(design), engine="numba", **kw)
    e_ff = np.max(np.abs(fast.signals["heading_error"]))
    e_fb = np.max(np.abs(heading_only.signals["heading_error"]))
    assert e_ff < 0.5 * e_fb
    assert e_ff < 0.2 * DEG


def test_an_autopilot_written_before_the_reference_still_keeps_course(model):
    """A user's subclass with the old ``command(t, xc, psi, r, psi_d)`` runs course keeping
    and heading schedules unchanged; a turning reference it cannot take is refused."""
    from coursekeeper.autopilots.base import Autopilot

    class OldPD(Autopilot):
        def command(self, t, xc, psi, r, psi_d):
            return 2.0 * wrap_angle(psi - psi_d) + 10.0 * r

    keep = simulate(model, OldPD(), duration=60.0, psi0=5 * DEG)
    assert abs(keep.psi[-1]) < 0.5 * DEG
    setpoint = TURN.setpoint(0.0, 10 * DEG)
    schedule = simulate(model, OldPD(), duration=60.0, setpoint=lambda t: setpoint(t))
    assert schedule.psi[-1] == pytest.approx(10 * DEG, abs=1 * DEG)
    with pytest.raises(ValueError, match="OldPD.command takes no reference rate"):
        simulate(model, OldPD(), duration=5.0, setpoint=setpoint)


def test_a_scalar_only_schedule_runs_on_every_engine(model):
    """A plain schedule that takes scalars only (``if t >= ...``) is evaluated time by time
    by every engine, the 4-DOF loop's logged signals included."""
    def step(t):
        return 0.1 if t >= 2.0 else 0.0

    for res in (simulate(model, SlidingModeAutopilot(model), duration=6.0, setpoint=step),
                simulate_truth(FourDofVessel(), SlidingModeAutopilot(model), duration=6.0,
                               setpoint=step)):
        psi_d = res.signals["psi_d"]
        assert psi_d[0] == 0.0 and psi_d[-1] == 0.1
