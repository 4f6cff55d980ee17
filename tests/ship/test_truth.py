"""The surge-sway-roll-yaw truth model and the standard manoeuvres."""

import numpy as np
import pytest

from coursekeeper.apps.manoeuvres import imo_check, turning_circle, zigzag
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.autopilots.pid import PIDAutopilot
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot, SlidingModeAutopilot
from coursekeeper.engine.truth_loop import simulate_truth
from coursekeeper.numerics import jit as _jit
from coursekeeper.numerics.rk4 import rk4_step
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.truth import (
    I_PHI,
    T_K_PHI,
    T_THRUST,
    FourDofVessel,
    four_dof_rhs,
    initial_state,
)
from coursekeeper.ship.vessel import NAVAL_VESSEL

ONE_DOF = NAVAL_VESSEL.steering_model()
U = NAVAL_VESSEL.speed
TRUTH = FourDofVessel()
HAS_NUMBA = _jit.numba_available()


def test_straight_running_is_an_equilibrium():
    dx = four_dof_rhs(0.0, initial_state(TRUTH), np.zeros(4), TRUTH)
    np.testing.assert_allclose(dx[:6], 0.0, atol=1e-12)
    assert dx[6] == pytest.approx(U)  # moves ahead at the nominal speed


def test_mass_matrix_matches_rigid_body_plus_added_mass():
    m, v = NAVAL_VESSEL.mass, NAVAL_VESSEL
    M = TRUTH.mass_matrix
    assert M[0, 0] == pytest.approx(m + 17400.0)
    assert M[3, 3] == pytest.approx(v.izz + 38.7e6)
    assert M[1, 3] == pytest.approx(m * v.xg - v.Y_rdot)
    assert TRUTH.zg == pytest.approx(-1.06)  # CG 1.06 m above the waterline
    assert np.all(np.linalg.eigvals(M).real > 0)


def test_roll_restoring_is_the_sources_hydrostatics():
    """navalvessel.m: ``-rho g V GM phi + K_phi3 phi^3``, no linear ``Kb`` term (issue 21)."""
    c = 1014.0 * 9.81 * 357.0 * 1.1  # rho g V GM of the source, N m/rad
    assert TRUTH.roll_stiffness == pytest.approx(c, rel=1e-12)
    assert TRUTH.params[T_K_PHI] == pytest.approx(-c, rel=1e-12)
    # 2 pi sqrt((Ixx - K_pdot) / (rho g V GM)) from the source's numbers
    assert TRUTH.natural_roll_period == pytest.approx(
        2 * np.pi * np.sqrt((2.3763e6 + 774000.0) / c), rel=1e-12)
    assert TRUTH.natural_roll_period == pytest.approx(5.64, abs=0.005)
    dx = four_dof_rhs(0.0, [U, 0, 0, 0, 0.1, 0, 0, 0], np.zeros(4), TRUTH)
    assert dx[2] < 0  # a heel to starboard is restored


def _free_roll_decay(params, phi0, duration, dt=0.02):
    """Zero-crossing periods (s) and peaks (rad) of roll released from ``phi0`` at rest."""
    x = np.zeros(8)
    x[I_PHI] = phi0
    phi = [phi0]
    for k in range(round(duration / dt)):
        x = rk4_step(lambda t, y: four_dof_rhs(t, y, np.zeros(4), TRUTH, params), k * dt, x, dt)
        phi.append(x[I_PHI])
    phi = np.array(phi)
    i = np.nonzero((phi[:-1] < 0) & (phi[1:] >= 0))[0]
    crossings = dt * (i - phi[i] / (phi[i + 1] - phi[i]))
    peaks = phi[1:-1][(phi[1:-1] > phi[:-2]) & (phi[1:-1] >= phi[2:])]
    return np.diff(crossings), peaks


def test_free_roll_decay_at_zero_speed_has_the_closed_form_period():
    """At zero speed (no thrust) every sway and yaw force is quadratic, so for small heel the
    roll equation is ``p' = (M^-1)_pp (K_p p - rho g V GM phi)`` (sway and yaw follow through
    the mass matrix): a damped oscillator with ``w_n^2 = (M^-1)_pp rho g V GM`` and
    ``zeta = -K_p (M^-1)_pp / (2 w_n)``. The simulated decay must have its period and its
    decay ratio per period; the old model (with the source's unused ``Kb``) would not."""
    q = np.array(TRUTH.kernel_params())
    q[T_THRUST] = 0.0
    a = np.linalg.inv(TRUTH.mass_matrix)[2, 2]
    w_n = np.sqrt(a * TRUTH.roll_stiffness)
    zeta = -TRUTH.K_p * a / (2 * w_n)
    period = 2 * np.pi / (w_n * np.sqrt(1 - zeta**2))
    periods, peaks = _free_roll_decay(q, np.deg2rad(0.5), 40.0)
    assert len(periods) >= 5
    np.testing.assert_allclose(periods, period, rtol=2e-5)
    ratio = np.exp(-2 * np.pi * zeta / np.sqrt(1 - zeta**2))  # peak to next peak
    np.testing.assert_allclose(peaks[1:4] / peaks[:3], ratio, rtol=0.01)  # K_pp p|p|: 0.2 %
    # the uncoupled estimate from Ixx - K_pdot is 1.3 % slower; both far from the 10.4 s
    # the unused Kb = 0.776 m g gave
    assert period == pytest.approx(TRUTH.natural_roll_period, rel=0.015)
    old = q.copy()
    old[T_K_PHI] += 0.776 * TRUTH.vessel.mass * TRUTH.vessel.g
    old_periods, _ = _free_roll_decay(old, np.deg2rad(0.5), 40.0)
    assert np.mean(old_periods) == pytest.approx(10.3, abs=0.2)


def test_rhs_is_vectorised():
    x = np.tile(initial_state(TRUTH), (3, 1))
    u = np.array([[0.1, 0, 0, 0], [0.0, 1e4, 0, 0], [0.0, 0, 0, 1e5]])
    dx = four_dof_rhs(0.0, x, u, TRUTH)
    for i in range(3):
        np.testing.assert_allclose(dx[i], four_dof_rhs(0.0, x[i], u[i], TRUTH), rtol=1e-14)


def test_one_dof_steady_turn_matches_closed_form():
    delta = np.deg2rad(-35.0)
    c = turning_circle(ONE_DOF, speed=U, rudder=delta, duration=300.0, dt=0.1)
    # a1 r + a2 r|r| + a3 delta = 0 with r > 0 (starboard turn): a2 r^2 + a1 r + a3 delta = 0
    a1, a2, a3 = ONE_DOF.a1, ONE_DOF.a2, ONE_DOF.a3
    r_ss = (-a1 - np.sqrt(a1**2 - 4 * a2 * a3 * delta)) / (2 * a2)
    assert c.steady_yaw_rate == pytest.approx(r_ss, rel=1e-6)
    # dead-reckoned track closes on a circle of radius U / r
    last = c.t > 200.0
    centre_y = 0.5 * (c.y[last].max() + c.y[last].min())
    radius = 0.5 * (c.y[last].max() - c.y[last].min())
    assert radius == pytest.approx(U / r_ss, rel=1e-3)
    assert centre_y > 0  # turns to starboard (y positive)


def test_truth_turn_slows_and_heels_outward_and_mirrors():
    stbd = turning_circle(TRUTH, rudder=np.deg2rad(-35.0), duration=250.0, dt=0.1)
    port = turning_circle(TRUTH, rudder=np.deg2rad(35.0), duration=250.0, dt=0.1)
    assert stbd.steady_yaw_rate > 0 and stbd.steady_heel < 0  # starboard turn heels to port
    assert stbd.steady_speed < 0.8 * U
    assert port.steady_yaw_rate == pytest.approx(-stbd.steady_yaw_rate, rel=1e-9)
    assert port.steady_heel == pytest.approx(-stbd.steady_heel, rel=1e-9)
    assert port.tactical_diameter == pytest.approx(stbd.tactical_diameter, rel=1e-9)


@pytest.mark.parametrize("model", [ONE_DOF, TRUTH], ids=["1dof", "4dof"])
def test_imo_criteria(model):
    kw = {"speed": U} if model is ONE_DOF else {}
    circle = turning_circle(model, duration=150.0, dt=0.1, **kw)
    zz10 = zigzag(model, rudder=np.deg2rad(10), switch=np.deg2rad(10), duration=120.0, dt=0.1,
                  **kw)
    zz20 = zigzag(model, duration=120.0, dt=0.1, **kw)
    check = imo_check(NAVAL_VESSEL.lpp, circle, zz10, zz20)
    assert all(row["passes"] for row in check.values()), check
    assert 1.5 < check["advance_per_L"]["value"] < 4.5
    assert len(zz20.overshoots) >= 3 and all(o > 0 for o in zz20.overshoots)


def test_bad_truth_input():
    with pytest.raises(ValueError, match="ixx"):
        FourDofVessel(ixx=-1.0)
    with pytest.raises(ValueError, match="K_p"):
        FourDofVessel(K_p=float("nan"))
    with pytest.raises(ValueError, match="plant"):
        turning_circle("ship")


def test_zigzag_overshoot_is_the_heading_peak_beyond_the_switch():
    z = zigzag(ONE_DOF, speed=U, duration=120.0, dt=0.05)
    first_peak = np.max(z.psi[: np.argmax(z.psi < 0)])
    assert z.overshoots[0] == pytest.approx(first_peak - np.deg2rad(20.0), rel=1e-12)
    after = z.psi[np.argmax(z.psi < 0):]
    trough = np.min(after[: np.argmax(after > 0)])  # the first trough only
    assert z.overshoots[1] == pytest.approx(-trough - np.deg2rad(20.0), rel=1e-12)


@pytest.mark.slow
def test_manoeuvres_command_writes_figures_and_imo_table(tmp_path, capsys):
    from coursekeeper.apps.cli import main

    assert main(["manoeuvres", "--out", str(tmp_path / "m")]) == 0
    said = capsys.readouterr()
    said = said.out + said.err
    for line in ("1-DOF (eq 9): turning circle", "4-DOF truth: zig-zag 20/20"):
        assert line in said  # progress as each manoeuvre starts
    for name in ("turning_circle.png", "zigzag.png", "manoeuvres.json", "manoeuvres.md"):
        assert (tmp_path / "m" / name).is_file()
    assert "FAIL" not in (tmp_path / "m" / "manoeuvres.md").read_text()


def _rao_loads(seed=1):
    from coursekeeper.waves.rao_loads import rao_wave_loads
    from coursekeeper.waves.sea import realise
    from coursekeeper.waves.spectra import SeaState

    sea = SeaState()
    return rao_wave_loads(realise(sea, seed), sea.heading, NAVAL_VESSEL.speed)


@pytest.mark.numba
@pytest.mark.parametrize(
    "make, actuator",
    [
        (lambda: AsmcNdoAutopilot(ONE_DOF), None),
        (lambda: AdaptiveSlidingModeAutopilot(ONE_DOF, dead_zone=0.05),
         RudderActuator(max_rate=np.deg2rad(20), time_constant=0.2)),
        (lambda: PIDAutopilot.tuned(ONE_DOF), RudderActuator(max_angle=np.deg2rad(10))),
    ],
    ids=["asmc_ndo", "asmc_machinery", "pid_saturating"],
)
def test_compiled_truth_loop_equals_the_python_loop(make, actuator):
    """Same kernels, phase recurrence against direct wave sums: equal to rounding."""
    loads = _rao_loads()
    kw = dict(loads=loads, actuator=actuator, duration=40.0, dt=0.01, setpoint=np.deg2rad(8))
    fast = simulate_truth(TRUTH, make(), engine="numba", **kw)
    slow = simulate_truth(TRUTH, make(), engine="numpy", **kw)
    assert fast.info["engine"] == "numba" and slow.info["engine"] == "numpy"
    for name in ("psi", "r", "delta", "u", "v", "p", "phi", "d"):
        scale = np.max(np.abs(getattr(slow, name)))
        np.testing.assert_allclose(getattr(fast, name), getattr(slow, name), rtol=0,
                                   atol=1e-9 * scale, err_msg=name)
    fm, sm = fast.metrics(), slow.metrics()
    for name in sm:
        assert fm[name] == pytest.approx(sm[name], rel=1e-9, abs=1e-15), name
    assert np.max(np.abs(fast.delta)) <= (actuator or RudderActuator()).max_angle


def test_truth_engine_choice_is_checked():
    with pytest.raises(ValueError, match="engine"):
        simulate_truth(TRUTH, AsmcNdoAutopilot(ONE_DOF), duration=1.0, engine="fortran")

    class NoKernel(SlidingModeAutopilot):
        kernel_kind = None

    with pytest.raises(ValueError, match="engine='numba' needs"):
        simulate_truth(TRUTH, NoKernel(ONE_DOF), duration=1.0, engine="numba")
    res = simulate_truth(TRUTH, NoKernel(ONE_DOF), duration=1.0)  # falls back to Python
    assert res.info["engine"] == "numpy"
