"""Issue 22, item 2: the model innovation test (heading and rate of turn against eq 9 with the
applied rudder) catches the spoofs the 1.5 deg heading gate lets through, with a measured
false-alarm rate in the paper's sea."""

import numpy as np
import pytest

pytest.importorskip("pynmea2")

from coursekeeper.apps.config import default_config, merge, validate  # noqa: E402
from coursekeeper.apps.scenario import build_scenario  # noqa: E402
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot  # noqa: E402
from coursekeeper.engine.stepper import HeldRudderShip  # noqa: E402
from coursekeeper.nmea.autopilot import NmeaAutopilot  # noqa: E402
from coursekeeper.nmea.innovation import (  # noqa: E402
    InnovationSettings,
    InnovationTest,
    chi2_bound,
    threshold,
)
from coursekeeper.nmea.realtime import run_lockstep  # noqa: E402
from coursekeeper.nmea.sentences import ROT_UNIT, fixed, format_sentence, heading_field  # noqa: E402
from coursekeeper.nmea.simulated_ship import NmeaShip  # noqa: E402

DEG = np.pi / 180
RATE = 20.0


def sea(hs, seed):
    """The paper's sea (ITTC, T = 8 s, 135 deg, 15 kn) at ``hs`` m: model and wave load."""
    scenario = build_scenario(validate(merge(default_config(), {"sea": {"hs_m": hs,
                                                                        "seed": seed}})))
    return scenario.plant, scenario.load


def test_the_thresholds_are_the_chi_square_quantiles():
    from scipy.stats import chi2

    for p in (1e-3, 1e-7, 1e-9):
        assert threshold(p) == pytest.approx(chi2.isf(p, 1), rel=1e-9)
    for n in (20, 60, 120):  # Wilson-Hilferty, the bound of the window sum
        assert chi2_bound(n, 1e-9) == pytest.approx(chi2.isf(1e-9, n), rel=0.03)
        assert chi2_bound(n, 1e-9) >= chi2.isf(1e-9, n) * 0.995
    with pytest.raises(ValueError, match="false_alarm"):
        InnovationSettings(false_alarm=0.7)


def test_the_filter_predicts_the_ship_from_the_rudder_alone():
    """Calm water, no sensor noise, a 20 deg rudder step: the filter started from the first
    heading and fed only the rudder (RSA at 20 Hz) predicts the heading 10 s later as eq 9
    does (an independent integration by the ship's own stepper, RK4)."""
    model, _ = sea(0.0, 1)
    ship = HeldRudderShip(model, None, dt=0.05)
    test = InnovationTest(model)
    assert test.test("heading", 0.0, 0.0, 0.0)
    for k in range(201):
        test.rudder_read(20 * DEG, k / RATE)
    ship.advance(20 * DEG, 10.0)
    assert test.heading == pytest.approx(ship.psi, abs=0.02 * abs(ship.psi))
    assert abs(ship.psi) > 20 * DEG  # a real turn, so the comparison means something


def attack(hs, omega, consistent, *, seed=1, onset=20.0, duration=40.0):
    """A blind 100 Hz spoof from the gyro's own talker and sender (no source binding can
    tell them apart) from ``onset``: ``HDT`` starting at the heading then and turning at
    ``omega`` rad/s, with a consistent ``ROT`` = ``omega`` if ``consistent``; the gyro goes
    on at 20 Hz (0.2 deg, 5 deg/min of noise). Returns the ship's turn since the onset
    before the first alarm (rad), the tick of the alarm, the headings and rates and orders
    per tick, and the pilot."""
    model, load = sea(hs, seed)
    ship = NmeaShip(HeldRudderShip(model, load if hs > 0 else None, dt=0.05),
                    heading_noise=0.2 * DEG, rate_noise=5 * ROT_UNIT, rng=seed)
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(model), setpoint=0.0, innovation=True)
    start, alarm, before = None, None, 0.0
    psi, r, orders = [], [], []
    for k in range(int(duration * RATE)):
        t = ship.ship.t
        pilot.feed_text("\n".join(ship.sentences()), t)
        if t >= onset:
            start = ship.ship.psi if start is None else start
            for j in range(5):
                ts = t + 0.005 + 0.01 * j
                lines = [format_sentence("II", "HDT", [heading_field(
                    (start + omega * (ts - onset)) / DEG), "T"])]
                if consistent:
                    lines.append(format_sentence("II", "ROT", [fixed(omega / ROT_UNIT, 3), "A"]))
                pilot.feed_text("\n".join(lines), ts)
        order = pilot.order(t + 0.049)
        alarms = pilot.alarms(t + 0.049)
        assert t >= onset or not any(alarms.values())  # no alarm before the attack
        if start is not None and alarm is None:
            before = max(before, abs(ship.ship.psi - start))
            if alarms["model"]:
                alarm = k
        psi.append(ship.ship.psi)
        r.append(ship.ship.r)
        orders.append(order)
        ship.obey(pilot.sentence_for(order))
        ship.advance(1.0 / RATE)
    return before, alarm, np.array(psi), np.array(r), orders, pilot


SPOOFS = [(0.2, False), (1.0, False), (0.2, True), (1.0, True)]
NAMES = ["drift 0.2 deg/s", "drift 1 deg/s", "consistent ROT 0.2 deg/s",
         "consistent ROT 1 deg/s"]


@pytest.mark.parametrize("omega, consistent", SPOOFS, ids=NAMES)
def test_in_calm_water_a_spoof_is_caught_and_the_ship_only_coasts(omega, consistent):
    """Alarm before the ship turned 0.5 deg; from the alarm the pilot orders amidships
    (ROR V) and the ship coasts exactly as eq 9 with the rudder amidships from that state
    (an independent run of the plant): the spoof steers it no further."""
    model, _ = sea(0.0, 1)
    before, alarm, psi, r, orders, pilot = attack(0.0, omega * DEG, consistent)
    print(f"alarm {(alarm / RATE - 20.0):.2f} s after the onset, turn before it "
          f"{before / DEG:.3f} deg, largest turn {np.max(np.abs(psi[400:] - psi[400])) / DEG:.2f}")
    assert alarm is not None and before < 0.5 * DEG
    assert all(o is None for o in orders[alarm:])  # never steers on the spoof
    assert pilot.model_hold is not None and "operator to resume" in pilot.status
    held = alarm + 1  # the first tick the ship obeys the amidships order
    twin = HeldRudderShip(model, None, dt=0.05, psi0=psi[held], r0=r[held])
    for k in range(held + 1, len(psi)):
        twin.advance(0.0, 1.0 / RATE)
        assert psi[k] == pytest.approx(twin.psi, abs=1e-9)


@pytest.mark.parametrize("hs", [4.0, 6.0])
@pytest.mark.parametrize("omega, consistent", SPOOFS, ids=NAMES)
def test_in_the_papers_sea_a_spoof_is_alarmed_before_the_ship_turns_2_deg(hs, omega,
                                                                          consistent):
    before, alarm, psi, _, orders, pilot = attack(hs, omega * DEG, consistent)
    print(f"Hs {hs} m: alarm {(alarm / RATE - 20.0):.2f} s after the onset, turn before it "
          f"{before / DEG:.3f} deg")
    assert alarm is not None and alarm / RATE - 20.0 <= 3.0
    assert before < 0.5 * DEG  # the criterion is 2 deg
    assert all(o is None for o in orders[alarm:])


def test_resume_after_the_spoof_steers_again():
    """The 1 deg/s consistent spoof stops 10 s after it began; the operator resumes 2 s
    later: the pilot steers again on the gyro and holds the course, with no new alarm."""
    model, _ = sea(0.0, 1)
    ship = NmeaShip(HeldRudderShip(model, None, dt=0.05, psi0=3 * DEG))
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(model), setpoint=0.0, innovation=True)
    lines = []
    for _ in range(int(60 * RATE)):
        t = ship.ship.t
        pilot.feed_text("\n".join(ship.sentences()), t)
        if 20.0 <= t < 30.0:
            pilot.feed_text(format_sentence("II", "ROT", ["60.000", "A"]), t + 0.005)
        if abs(t - 32.0) < 1e-9:
            lines.append(pilot.resume(t))
        ship.obey(pilot.sentence(t + 0.01))
        ship.advance(1.0 / RATE)
    assert pilot.model_hold is None and pilot.status == "steering"
    assert "operator" in lines[0] and abs(ship.ship.psi) < 0.5 * DEG
    assert pilot.model_test.last_refusal < 30.0


@pytest.mark.parametrize("hs, seed", [(4.0, 21), (6.0, 22)])
def test_no_false_alarm_in_ten_minutes_of_honest_noisy_sensors_in_the_papers_sea(hs, seed):
    """Gyro 0.2 deg and rate gyro 5 deg/min of noise, 20 Hz, 10 min, ASMC: no sample refused,
    and the largest statistics stay below their bounds with a margin (docs/safety.md gives
    the one-hour runs)."""
    model, load = sea(hs, seed)
    ship = NmeaShip(HeldRudderShip(model, load, dt=0.05), heading_noise=0.2 * DEG,
                    rate_noise=5 * ROT_UNIT, rng=seed)
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(model), setpoint=0.0, innovation=True)
    run_lockstep(pilot, ship, rate=RATE, duration=600.0)
    test = pilot.model_test
    print(f"Hs {hs} m: largest nu^2/S {test.largest_nis:.1f} of {test.gamma:.1f}, |z| "
          f"{test.largest_z:.2f} of {np.sqrt(test.gamma):.2f}, window sum "
          f"{test.largest_sum:.2f} of its bound")
    assert test.refused == 0 and pilot.model_hold is None and pilot.status == "steering"
    assert test.largest_nis < 0.8 * test.gamma
    assert test.largest_z < 0.8 * np.sqrt(test.gamma)
    assert test.largest_sum < 0.8


def test_the_filter_learns_the_rudder_effectiveness_of_the_ship():
    """Calm water, noise-free sensors, the ship's a3 0.6 times the model's, a rudder
    swinging +-15 deg: the filter's effectiveness error ``c`` converges to -0.4 (the
    ship's a3 over the model's, minus one) and it predicts the heading again."""
    model, _ = sea(0.0, 1)
    ship = HeldRudderShip(model.scaled(f3=0.6), None, dt=0.05)
    test = InnovationTest(model)
    assert test.test("heading", 0.0, 0.0, 0.0)
    for k in range(1, 1201):  # 60 s at 20 Hz
        delta = 15 * DEG * np.sign(np.sin(0.3 * k / RATE))
        test.rudder_read(delta, (k - 1) / RATE)
        ship.advance(delta, 1.0 / RATE)
        assert test.test("yaw_rate", ship.r, k / RATE)
        assert test.test("heading", ship.psi, k / RATE)
    assert test.x[5] == pytest.approx(-0.4, abs=0.03)
    assert test.refused == 0 and test.untested == 0


def mismatched(ship_model, hs, seed, *, psi0=0.0, actuator=None, rsa=True, gear_rate=None,
               duration=40.0, load=None):
    """Honest sensors (0.2 deg, 5 deg/min, 20 Hz), ASMC and the model test on the paper's
    eq 9 at 15 kn, steering a ship of ``ship_model`` from ``psi0`` to 0; a refusal is
    resumed at once. Returns the test and the largest ``nu**2 / S`` and ``|z|`` as shares
    of their bounds, refused samples included."""
    model, wave = sea(hs, seed)
    ship = NmeaShip(HeldRudderShip(ship_model or model, wave if load is None else load,
                                   actuator, dt=0.05, psi0=psi0),
                    heading_noise=0.2 * DEG, rate_noise=5 * ROT_UNIT, rng=seed)
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(model), setpoint=0.0, innovation=True,
                          gear_rate=gear_rate)
    test, worst, inner = pilot.model_test, [0.0, 0.0], pilot.model_test.test

    def recorded(*args):
        ok = inner(*args)
        if test.last_nis is not None:
            worst[0] = max(worst[0], test.last_nis / test.gamma)
            worst[1] = max(worst[1], abs(test.last_z) / np.sqrt(test.gamma))
        return ok

    test.test = recorded
    for _ in range(int(duration * RATE)):
        t = ship.ship.t
        lines = [line for line in ship.sentences() if rsa or "RSA" not in line]
        pilot.feed_text("\n".join(lines), t)
        order = pilot.order(t)
        if pilot.model_hold is not None:
            pilot.resume(t)
        ship.obey(pilot.sentence_for(order))
        ship.advance(1.0 / RATE)
    return test, worst[0], worst[1]


@pytest.mark.parametrize("case", ["speed 10 kn", "a3 0.6x", "truth plant"])
def test_a_course_change_on_a_ship_unlike_the_model_raises_no_false_alarm(case):
    """Hs 6 m, a 30 deg course change (the ship starts 30 deg off), the ship not the
    pilot's model: at 10 kn (eq 9 of the vessel at 10 kn, the pilot's at 15), with 0.6 of
    the model's rudder effectiveness, or the surge-sway-roll-yaw truth plant. A filter that
    trusts the model's a3 and eq 3 refused an honest sample at 10 kn (the mean test at 102 %
    of its bound) and came within 2-4 % of it in the other two (the truth plant refused one
    with seed 25); estimating ``c`` and the turn noise (a rolling ship's heading turns at
    ``r cos(phi)``) keep every statistic under 80 % of its bound."""
    plant, load = None, None
    if case == "speed 10 kn":
        scenario = build_scenario(validate(merge(default_config(), {
            "sea": {"hs_m": 6.0, "seed": 22}, "vessel": {"speed_kn": 10.0}})))
        plant, load = scenario.plant, scenario.load
    elif case == "a3 0.6x":
        plant = sea(0.0, 1)[0].scaled(f3=0.6)
    else:
        scenario = build_scenario(validate(merge(default_config(), {
            "sea": {"hs_m": 6.0, "seed": 22}, "simulation": {"plant": "4dof"}})))
        plant, load = scenario.truth, scenario.truth_loads
    test, nis, z = mismatched(plant, 6.0, 22, psi0=30 * DEG, load=load)
    print(f"{case}: refused {test.refused}, nu^2/S {nis:.2f}, |z| {z:.2f} of the bound, "
          f"c {test.x[5]:+.2f}")
    assert test.refused == 0 and nis < 0.8 and z < 0.8


@pytest.mark.parametrize("told", [False, True])
def test_without_rsa_the_gear_must_be_known_to_test(told):
    """A 2.32 deg/s gear with 0.5 s lag and no ``RSA``: told its rate, the filter drives
    its gear model with the orders and tests every sample without a refusal; not told,
    an order reached at once would be refused several times a minute (270 an hour
    measured), so the samples are not tested (counted in ``untested``)."""
    from coursekeeper.ship.actuator import RudderActuator

    gear = RudderActuator(max_rate=2.32 * DEG, time_constant=0.5)
    test, nis, z = mismatched(None, 4.0, 21, actuator=gear, rsa=False,
                              gear_rate=2.32 * DEG if told else None, duration=30.0)
    print(f"told {told}: refused {test.refused}, untested {test.untested}, nu^2/S {nis:.2f}, "
          f"|z| {z:.2f} of the bound")
    assert test.refused == 0
    if told:
        assert test.untested <= 1 and nis < 0.8 and z < 0.8  # the first, before any order
    else:
        assert test.untested >= 2 * 30 * RATE - 2 and not test.rudder_known(30.0)
