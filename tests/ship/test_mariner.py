"""The Mariner class vessel against its source, MSS ``mariner.m`` run in GNU Octave.

``data/mariner_octave.json`` holds a 35 deg turning circle and the 10/10 and 20/20
zig-zags of ``mariner.m`` (run unchanged, RK4 at 0.05 s, its own 40 deg, 5 deg/s, 1 s
steering gear), with their measures from every step; ``tools/octave/mariner_reference.m``
made it (``tools/octave/README.md``). These tests need no Octave: they run
:func:`~coursekeeper.ship.mariner.mariner_rates` with the gear of
:meth:`~coursekeeper.ship.mariner.Mariner.actuator` through the same manoeuvres (the same
integrator, step and switching rule, the rudder order of the opposite sign: ``mariner.m``
takes ``delta_c = -ui``) and compare the trajectories and the measures.
"""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from coursekeeper.numerics.rk4 import rk4_step
from coursekeeper.ship.actuator import rudder_rate_kernel
from coursekeeper.ship.mariner import (
    I_PSI,
    I_R,
    I_U,
    I_V,
    MARINER,
    STATE_NAMES,
    Mariner,
    mariner_forces,
    mariner_rates,
)
from coursekeeper.validation import InputError

DATA = json.loads((Path(__file__).parent / "data" / "mariner_octave.json").read_text())
META = DATA["meta"]
RUNS = ("turning35", "zigzag10", "zigzag20")


def manoeuvre(spec, ship=MARINER, h=META["step_s"]):
    """Every step of one manoeuvre of the file, run here: ``(t, states (n, 7), orders)``,
    the states ``[u, v, r, x, y, psi, delta]`` and the orders in ``mariner.m``'s sign."""
    gear = ship.actuator()
    n = round(spec["duration_s"] / h)
    rudder = math.radians(spec["rudder_deg"])
    switch = math.radians(spec["switch_deg"])

    def rates(t, y, cmd):
        hull = mariner_rates(t, y[:6], y[6], ship)
        rate = rudder_rate_kernel(y[6], cmd, gear.max_angle, gear.lag, gear.max_rate)
        return np.append(hull, rate)

    y = np.zeros(7)
    y[I_U] = ship.speed
    ui = rudder
    states, orders = np.zeros((n + 1, 7)), np.zeros(n + 1)
    for k in range(n + 1):
        if spec["kind"] == "zigzag":
            if y[I_PSI] >= switch and y[I_R] > 0:
                ui = -rudder
            elif y[I_PSI] <= -switch and y[I_R] < 0:
                ui = rudder
        states[k], orders[k] = y, ui
        if k < n:
            cmd = (-ui,)  # mariner.m's delta_c = -ui: this package's positive rudder is port
            y = rk4_step(rates, k * h, y, h, (cmd, cmd, cmd))
    return np.arange(n + 1) * h, states, orders


def at_heading(a, level, q):
    """``q`` where ``a`` first reaches ``level``, interpolated (the script's rule)."""
    i = int(np.argmax(a >= level))
    w = (level - a[i - 1]) / (a[i] - a[i - 1])
    return q[i - 1] + w * (q[i] - q[i - 1])


def measures(spec, t, x, orders):
    """The file's measures (``meta.rules``) from every step of a run."""
    psi = x[:, I_PSI]
    if spec["kind"] == "turn":
        return {"advance_m": at_heading(np.abs(psi), np.pi / 2, x[:, 3]),
                "transfer_m": at_heading(np.abs(psi), np.pi / 2, x[:, 4]),
                "tactical_diameter_m": at_heading(np.abs(psi), np.pi, x[:, 4]),
                "steady_speed_m_s": float(np.hypot(x[-1, I_U], x[-1, I_V])),
                "steady_yaw_rate_rad_s": float(x[-1, I_R])}
    flips = np.flatnonzero(np.diff(orders) != 0) + 1
    sw = math.radians(spec["switch_deg"])
    over = [math.degrees(np.max(np.sign(psi[a]) * psi[a:b]) - sw)
            for a, b in zip(flips[:-1], flips[1:], strict=True)]
    return {"overshoots_deg": over, "reversal_times_s": list(t[flips])}


@pytest.fixture(scope="module")
def runs():
    return {name: manoeuvre(DATA[name]["spec"]) for name in RUNS}


def test_the_file_is_what_its_metadata_says():
    assert META["U0_m_s"] == MARINER.speed and META["step_s"] == 0.05
    for name in RUNS:
        run = DATA[name]
        t = np.asarray(run["t"])
        every = META["step_s"] * META["store_every"]
        np.testing.assert_allclose(t, np.arange(len(t)) * every, atol=1e-9)
        assert len(t) == round(run["spec"]["duration_s"] / every) + 1
    # the manoeuvres really manoeuvre: a full turn, several reversals
    assert np.max(np.abs(DATA["turning35"]["psi"])) > 2 * np.pi
    assert len(DATA["zigzag10"]["measures"]["overshoots_deg"]) >= 5


@pytest.mark.parametrize("name", RUNS)
def test_mariner_equals_the_source(runs, name):
    """Every stored state of every manoeuvre within 1e-6 of the source (relative to the
    signal's range; the two RK4s differ by rounding), the order sequence the same."""
    t, x, orders = runs[name]
    ref = DATA[name]
    keep = slice(None, None, META["store_every"])
    # the file's u is mariner.m's surge perturbation about U0
    ours = {"u": x[keep, 0] - MARINER.speed, **{k: x[keep, i] for i, k in
                                                enumerate(STATE_NAMES) if k != "u"},
            "delta": x[keep, 6]}
    for key, value in ours.items():
        r = np.asarray(ref[key])
        assert np.max(np.abs(value - r)) <= 1e-6 * max(np.ptp(r), 1e-12), key
    np.testing.assert_allclose(orders[keep], np.asarray(ref["ui"]), rtol=1e-9)  # 10 digits


@pytest.mark.parametrize("name", RUNS)
def test_manoeuvre_measures_within_one_percent_of_the_source(runs, name):
    """The issue's bar: advance, transfer, tactical diameter and overshoot angles within
    1 % of the source's (they agree far closer)."""
    spec, ref = DATA[name]["spec"], DATA[name]["measures"]
    ours = measures(spec, *runs[name])
    for key, value in ref.items():
        np.testing.assert_allclose(ours[key], value, rtol=1e-6, err_msg=key)
    if spec["kind"] == "turn":
        # a turn of the published size: tactical diameter 6.4 L, advance 3.5 L
        assert 6.0 < ref["tactical_diameter_m"] / MARINER.length < 7.0
        assert 3.0 < ref["advance_m"] / MARINER.length < 4.0


def test_a_wrong_coefficient_fails_the_comparison():
    """The comparison can fail: a rudder 10 % weaker moves the tactical diameter by more
    than 1 %."""
    weak = replace(MARINER, N_d=0.9 * MARINER.N_d, Y_d=0.9 * MARINER.Y_d)
    t, x, orders = manoeuvre(DATA["turning35"]["spec"], ship=weak)
    ours = measures(DATA["turning35"]["spec"], t, x, orders)
    ref = DATA["turning35"]["measures"]["tactical_diameter_m"]
    assert abs(ours["tactical_diameter_m"] / ref - 1) > 0.01


def test_straight_running_is_the_equilibrium_of_the_measured_model():
    """At U0 with the rudder amidships only the small asymmetry terms of the tests act
    (Y_0, N_0: a propeller's side force), and surge holds (X' = 0 at u' = 0)."""
    x = MARINER.initial_state(batch=3)
    rates = mariner_rates(0.0, x, np.zeros(3))
    assert rates.shape == (3, 6)
    assert np.all(rates[:, 0] == 0.0)  # no surge force at the nominal speed
    f = mariner_forces(0.0, 0.0, 0.0, 0.0, MARINER)
    assert f == (0.0, MARINER.Y_0, MARINER.N_0)
    # positive rudder turns to port, as eq 9 (a3 < 0)
    turning = mariner_rates(0.0, x[0], np.array([0.1, 0.0, 0.0, 0.0]))
    assert turning[2] < 0


def test_external_forces_enter_in_the_prime_system():
    """A yaw moment N (N m) acts as N' = N / (rho/2 L^3 U^2): the same rates as the
    equivalent change of N_0."""
    x = MARINER.initial_state()
    n = 1.0e6
    q = 0.5 * MARINER.rho * MARINER.length**3 * MARINER.speed**2
    pushed = mariner_rates(0.0, x, np.array([0.0, 0.0, 0.0, n]))
    shifted = mariner_rates(0.0, x, 0.0, replace(MARINER, N_0=MARINER.N_0 + n / q))
    np.testing.assert_allclose(pushed, shifted, rtol=1e-12, atol=1e-18)


def test_bad_coefficients_are_refused_in_one_line():
    with pytest.raises(InputError, match="mariner.length"):
        Mariner(length=-1.0)
    with pytest.raises(InputError, match="mariner.N_d"):
        Mariner(N_d=float("nan"))
    with pytest.raises(InputError, match="mass matrix"):
        Mariner(X_udot=MARINER.m)  # no surge inertia left
    with pytest.raises(InputError, match="params must be a Mariner"):
        mariner_rates(0.0, np.zeros(6), 0.0, "mariner")
    assert MARINER.actuator().max_rate == pytest.approx(math.radians(5.0))
    assert MARINER.mass_kg == pytest.approx(1.7e7, rel=0.02)
