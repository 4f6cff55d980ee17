"""Issue 22: every heading sample judged on its own (arrival time stamps, a per-sample
gate against the heading predicted from the last good one and the rate of turn)."""

import socket
import time

import numpy as np
import pytest

pytest.importorskip("pynmea2")

from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot  # noqa: E402
from coursekeeper.engine.stepper import HeldRudderShip  # noqa: E402
from coursekeeper.nmea.autopilot import NmeaAutopilot  # noqa: E402
from coursekeeper.nmea.realtime import run_lockstep  # noqa: E402
from coursekeeper.nmea.sentences import format_sentence, heading_field  # noqa: E402
from coursekeeper.nmea.simulated_ship import NmeaShip  # noqa: E402
from coursekeeper.nmea.udp_link import UdpLink  # noqa: E402
from coursekeeper.ship.vessel import NAVAL_VESSEL  # noqa: E402

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180
RATE = 20.0


def spoof_hdt(psi):
    return format_sentence("II", "HDT", [heading_field(psi / DEG), "T"])


def attack(spoof, *, duration=20.0, lag=0.001, talker="II"):
    """The issue's attack on the feed API: each tick the ship's gyro datagram arrives at
    ``t``, a forged HDT ``spoof(t, true heading)`` at ``t + lag``; the pilot orders at
    ``t + 2 lag``. Returns the largest turn (rad) before the first alarm, the largest turn
    overall, whether the sensor alarm rang, and the pilot.
    """
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05))
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    before_alarm, turn, alarmed, sensor = 0.0, 0.0, False, False
    for k in range(int(duration * RATE) + 1):
        t = k / RATE
        pilot.feed_text("\n".join(ship.sentences()), t)
        if t >= 1.0:  # one second of honest data first
            pilot.feed_text(format_sentence(talker, "HDT", [heading_field(
                spoof(t, ship.ship.psi) / DEG), "T"]), t + lag)
        ship.obey(pilot.sentence(t + 2 * lag))
        alarms = pilot.alarms(t + 2 * lag)
        alarmed = alarmed or any(alarms.values())
        sensor = sensor or alarms["sensor"]
        turn = max(turn, abs(ship.ship.psi))
        if not alarmed:
            before_alarm = turn
        ship.advance(1.0 / RATE)
    return before_alarm, turn, sensor, pilot


SPOOFS = {"drift 1 deg/s": lambda t, psi: psi + (t - 1.0) * DEG,
          "180 deg": lambda t, psi: psi + np.pi,
          "+90 deg": lambda t, psi: psi + 0.5 * np.pi,
          "5 deg off": lambda t, psi: psi + 5 * DEG}


@pytest.mark.parametrize("name", list(SPOOFS))
def test_a_heading_spoof_after_each_gyro_datagram_is_refused_and_alarmed(name):
    before_alarm, turn, alarmed, pilot = attack(SPOOFS[name])
    print(f"{name}: turn before alarm {before_alarm / DEG:.2f} deg, max {turn / DEG:.2f} deg, "
          f"alarm {alarmed}, refused {pilot.heading_refused}")
    assert alarmed and pilot.heading_refused > 0
    assert before_alarm < 2 * DEG and turn < 2 * DEG
    assert pilot.status == "steering"  # on the headings that passed


@pytest.mark.parametrize("name", ["drift 1 deg/s", "180 deg"])
def test_a_spoof_in_the_gyros_own_datagram_through_run_lockstep(name):
    """The spoof sent in the same datagram (same arrival time) as the gyro's sentences."""
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05))
    honest = ship.sentences
    ship.sentences = lambda: [*honest(), spoof_hdt(SPOOFS[name](ship.ship.t + 1.0,
                                                                ship.ship.psi))]
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    out = run_lockstep(pilot, ship, rate=RATE, duration=20.0)
    assert np.max(np.abs(out["psi"])) < 2 * DEG
    assert pilot.heading_refused > 0 and pilot.alarms(out["t"][-1])["sensor"]


def test_honest_noisy_sensors_are_never_refused():
    """Gyro 0.2 deg and rate gyro 5 deg/min of noise, a 30 deg turn then hold, 10 min."""
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05, psi0=30 * DEG),
                    heading_noise=0.2 * DEG, rate_noise=5 * np.pi / 180 / 60, rng=5)
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    run_lockstep(pilot, ship, rate=RATE, duration=600.0)
    assert pilot.heading_refused == 0 and pilot.status == "steering"


def test_each_datagram_carries_its_arrival_time():
    with UdpLink(("127.0.0.1", 0), ("127.0.0.1", 9)) as link:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            tx.sendto(b"$IIHDT,1.0,T*26\r\n", link.address)
            time.sleep(0.05)
            tx.sendto(b"$IIHDT,2.0,T*25\r\n", link.address)
            time.sleep(0.02)
            got = list(link.receive_from())  # both drained in one go
    assert [text.strip() for text, _, _ in got] == ["$IIHDT,1.0,T*26", "$IIHDT,2.0,T*25"]
    gap = got[1][2] - got[0][2]
    assert 0.045 <= gap <= 0.5  # their own arrival times, not the drain's


def forged_v_attack(pilot, *, duration=20.0, forged=True, honest_until=None):
    """Honest HDT and ROT from II at 20 Hz, a forged ``$IIROT,,V`` 1 ms after each (it
    passes ``--rate-talker II``). Returns the share of ticks steered and the first tick
    with the sensor alarm (None if never)."""
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05, psi0=5 * DEG))
    steered, alarm_at = 0, None
    n = int(duration * RATE)
    for k in range(n):
        t = k / RATE
        lines = ship.sentences()
        if honest_until is not None and t >= honest_until:  # the rate gyro fails for real
            lines[1] = format_sentence("II", "ROT", ["", "V"])
        pilot.feed_text("\n".join(lines), t)
        if forged:
            pilot.feed_text(format_sentence("II", "ROT", ["", "V"]), t + 0.001)
        order = pilot.order(t + 0.002)
        ship.obey(pilot.sentence_for(order))
        steered += order is not None
        if alarm_at is None and pilot.alarms(t + 0.002)["sensor"]:
            alarm_at = t
        ship.advance(1.0 / RATE)
    return steered / n, alarm_at, ship


def test_a_forged_rot_v_from_the_configured_talker_does_not_stop_the_steering():
    """Issue 22, denial of steering: before, ``$IIROT,,V`` after each gyro datagram left
    the pilot steering on no tick; now it steers throughout and raises the sensor alarm."""
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0,
                          talkers={"yaw_rate": "II"})
    share, alarm_at, ship = forged_v_attack(pilot)
    assert share == 1.0 and alarm_at is not None and alarm_at <= 0.05
    assert pilot.invalid_disputed == int(20.0 * RATE)
    assert abs(ship.ship.psi) < 0.5 * DEG  # the 5 deg error was steered out


def test_a_rate_gyro_that_turns_invalid_still_stops_the_steering_within_the_timeout():
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0, timeout=1.0)
    share, alarm_at, _ = forged_v_attack(pilot, duration=10.0, forged=False, honest_until=5.0)
    assert alarm_at == pytest.approx(5.0)  # alarm at once (a V while the last A is fresh)
    assert share == pytest.approx(6.0 / 10.0, abs=1.5 / 200)  # 5 s + the 1 s timeout
    assert pilot.order(10.0) is None and pilot.status == "no rate of turn"


def test_the_spoof_over_udp_is_refused_by_the_real_time_loop():
    """Real sockets: a gyro at 20 Hz (HDT 0 deg, ROT 0) and a forged HDT 90 deg 1 ms after
    each of its datagrams, into ``run_autopilot``; the pilot's heading stays the gyro's,
    each datagram is fed at its own arrival time (never later than its tick)."""
    import threading

    from coursekeeper.nmea.realtime import run_autopilot

    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    fed, ticks = [], []
    feed_text = pilot.feed_text
    pilot.feed_text = lambda text, t, *a: (fed.append(t), feed_text(text, t, *a))[1]
    with UdpLink(("127.0.0.1", 0), ("127.0.0.1", 9)) as link:
        stop = threading.Event()
        honest = "".join(f"{line}\r\n" for line in (
            format_sentence("II", "HDT", ["0.0", "T"]),
            format_sentence("II", "ROT", ["0.0", "A"]))).encode()

        def gyro():
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
                while not stop.is_set():
                    tx.sendto(honest, link.address)
                    time.sleep(0.001)
                    tx.sendto((spoof_hdt(np.pi / 2) + "\r\n").encode(), link.address)
                    time.sleep(0.049)

        thread = threading.Thread(target=gyro)
        thread.start()
        try:
            run_autopilot(pilot, link, rate=20.0, duration=2.0, on_tick=lambda t, p: ticks.append(
                (t, p.measurements(t)["heading"], p.status, p.alarms(t)["sensor"])))
        finally:
            stop.set()
            thread.join()
    headings = [h for _, h, _, _ in ticks if h is not None]
    assert headings and max(abs(h) for h in headings) < 1e-9  # never the spoof's 90 deg
    assert pilot.heading_refused >= 10 and any(a for *_, a in ticks)
    assert sum(s == "steering" for _, _, s, _ in ticks) >= len(ticks) // 2
    assert all(b >= a - 1e-9 for a, b in zip(fed, fed[1:], strict=False))  # arrival order
    assert len(set(fed)) > len(fed) // 2  # their own times, not one per tick
