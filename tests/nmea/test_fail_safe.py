"""Fail-safe steering: the ship's watchdog, no catch-up bursts, rate limits on the course."""


import numpy as np
import pytest

pytest.importorskip("pynmea2")

from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot  # noqa: E402
from coursekeeper.engine.stepper import HeldRudderShip  # noqa: E402
from coursekeeper.nmea.autopilot import NmeaAutopilot  # noqa: E402
from coursekeeper.nmea.realtime import run_autopilot, run_lockstep, run_ship  # noqa: E402
from coursekeeper.nmea.sentences import rudder_order_sentence  # noqa: E402
from coursekeeper.nmea.simulated_ship import ORDER_TIMEOUT, WATCHDOG_ALARM, NmeaShip  # noqa: E402
from coursekeeper.nmea.status_lines import ship_status  # noqa: E402
from coursekeeper.nmea.udp_link import UdpLink  # noqa: E402
from coursekeeper.ship.vessel import NAVAL_VESSEL  # noqa: E402

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180


def alr_fields(lines):
    """``(number, condition)`` of every ALR sentence in ``lines``."""
    return [(f[2], f[3]) for f in (x.split(",") for x in lines) if f[0][3:6] == "ALR"]


# --- 1. the ship's watchdog ---------------------------------------------------------

def test_a_dead_pilot_leaves_the_rudder_amidships_within_the_timeout_with_the_alarm():
    """15 deg off course the pilot orders hard over; it dies at 1 s: the ship holds that
    order for ORDER_TIMEOUT (2 s), then the rudder goes amidships with ALR 010 raised."""
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05, psi0=15 * DEG))
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    run_lockstep(pilot, ship, rate=20.0, duration=1.0)
    held, died = ship.order, ship.ship.t
    assert abs(held) > 5 * DEG and not ship.watchdog  # steering, no alarm
    assert alr_fields(ship.alarm_sentences()) == [(f"{WATCHDOG_ALARM[0]:03d}", "V")]
    while ship.ship.t < died + ORDER_TIMEOUT - 1e-9:  # within the timeout: still obeyed
        ship.advance(0.05)
        assert ship.order == held and not ship.watchdog
    ship.advance(0.05)  # one tick past the timeout
    assert ship.watchdog and ship.order == 0.0 and ship.watchdog_trips == 1
    ship.advance(0.05)
    assert ship.ship.rudder == 0.0  # the ideal gear is amidships one step later
    assert alr_fields(ship.alarm_sentences()) == [(f"{WATCHDOG_ALARM[0]:03d}", "A")]
    assert WATCHDOG_ALARM[1] in ship_status(ship)
    ship.advance(10.0)
    assert ship.ship.rudder == 0.0 and ship.watchdog
    # a valid order again: obeyed at once, the alarm clears
    ship.obey(rudder_order_sentence(-10 * DEG))
    ship.advance(0.05)
    assert ship.order == pytest.approx(-10 * DEG) and not ship.watchdog
    assert alr_fields(ship.alarm_sentences())[0][1] == "V"
    assert WATCHDOG_ALARM[1] not in ship_status(ship)


def test_a_long_advance_goes_amidships_at_the_timeout_not_at_its_end():
    """One advance of 10 s past a 2 s watchdog is the same as 2.05 s under the order (the
    steps that start by the deadline) and the rest amidships (an independent run of the
    plant with those held orders)."""
    from coursekeeper.ship.actuator import RudderActuator

    gear = RudderActuator(max_angle=35 * DEG, max_rate=2.3 * DEG)
    ship = NmeaShip(HeldRudderShip(MODEL, None, gear, dt=0.05, psi0=10 * DEG))
    ship.obey(rudder_order_sentence(20 * DEG))
    ship.advance(10.0)
    twin = HeldRudderShip(MODEL, None, gear, dt=0.05, psi0=10 * DEG)
    twin.advance(20 * DEG, ORDER_TIMEOUT + 0.05)
    twin.advance(0.0, 10.0 - ORDER_TIMEOUT - 0.05)
    assert ship.watchdog and ship.watchdog_since == pytest.approx(ORDER_TIMEOUT + 0.05)
    assert ship.ship.psi == pytest.approx(twin.psi, abs=1e-12)
    assert ship.ship.rudder == pytest.approx(twin.rudder, abs=1e-12)
    assert ship.ship.rudder == pytest.approx(0.0, abs=1e-9)  # 2.3 deg/s: back from 4.7 deg by 4.1 s


def test_orders_with_status_v_or_garbage_are_no_valid_order():
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05), order_timeout=1.0)
    ship.obey(rudder_order_sentence(20 * DEG))
    for _ in range(30):  # 1.5 s of V orders and malformed lines
        ship.obey(rudder_order_sentence(None) + "\n$AGROR,nonsense*00")
        ship.advance(0.05)
    assert ship.watchdog and ship.watchdog_trips == 1 and ship.errors == 30
    fresh = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05), order_timeout=1.0)
    fresh.advance(1.0)
    assert not fresh.watchdog  # exactly the timeout: not yet
    fresh.advance(0.05)
    assert fresh.watchdog  # never an order: tripped after the timeout from the start


def test_order_timeout_is_validated():
    from coursekeeper.validation import InputError

    with pytest.raises(InputError, match="order_timeout"):
        NmeaShip(HeldRudderShip(MODEL, None), order_timeout=0.0)


# (On loopback UDP, with the alarm reaching a display: tests/nmea/test_attacks.py, on the
# attack harness.)


# --- 2. no catch-up bursts after a stall --------------------------------------------

class StallingClock:
    """A clock that sleeps instantly; the tick at ``stall_at`` s takes ``stall`` s."""

    def __init__(self, stall_at, stall):
        self.now, self.stall_at, self.stall = 0.0, stall_at, stall

    def clock(self):
        return self.now

    def sleep(self, delay):
        self.now += delay

    def on_tick(self, t, _):
        if abs(t - self.stall_at) < 1e-9:
            self.now += self.stall


def ror_count(sock):
    sock.setblocking(False)
    n = 0
    try:
        while True:
            n += sock.recv(65535).decode("ascii").count("ROR,")
    except BlockingIOError:
        return n


def test_after_a_3_s_stall_the_pilot_sends_one_order_for_the_present_not_a_burst():
    """20 Hz for 5 s, the tick at 0.5 s stalls 3 s: the 59 ticks missed (0.55 .. 3.45 s)
    are skipped and logged; one order at 3.5 s, then 20 Hz again (the old loop fired 60
    orders at once)."""
    import socket

    fake = StallingClock(0.5, 3.0)
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    times, skips = [], []

    def on_tick(t, p):
        times.append(t)
        fake.on_tick(t, p)

    with sink, UdpLink(("127.0.0.1", 0), sink.getsockname()) as link:
        ticks = run_autopilot(pilot, link, rate=20.0, duration=5.0, clock=fake.clock,
                              sleep=fake.sleep, on_tick=on_tick,
                              on_skip=lambda t, n: skips.append((t, n)))
        sent = ror_count(sink)
    assert skips == [(pytest.approx(3.5), 59)]
    # one order a tick, none for the missed, and the amidships order on stopping
    assert ticks == len(times) == sent - 1 == 100 - 59
    gaps = np.diff(times)
    assert gaps.max() == pytest.approx(3.0) and gaps.min() >= 0.05 - 1e-9
    after = np.array(times)[np.array(times) >= 3.5]
    assert after[0] == pytest.approx(3.5) and np.sum(after < 3.7) == 4  # 3.5 .. 3.65 s
    assert np.allclose(np.diff(after), 0.05)


def test_after_a_stall_the_ship_moves_on_by_the_time_missed_in_one_tick():
    fake = StallingClock(1.0, 1.0)
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05, psi0=0.0, r0=0.01))
    skips, seen = [], []

    def on_tick(t, s):
        seen.append((t, s.ship.t))
        fake.on_tick(t, s)

    with UdpLink(("127.0.0.1", 0), ("127.0.0.1", 9)) as link:
        ticks = run_ship(ship, link, rate=20.0, duration=3.0, clock=fake.clock,
                         sleep=fake.sleep, on_tick=on_tick,
                         on_skip=lambda t, n: skips.append(n))
    assert skips == [19] and ticks == 60 - 19
    # the ship's clock keeps to the wall clock: one period ahead of each tick's time
    for t, ship_t in seen:
        assert ship_t == pytest.approx(t + 0.05)
    twin = HeldRudderShip(MODEL, None, dt=0.05, psi0=0.0, r0=0.01)
    twin.advance(0.0, 3.0)
    assert ship.ship.psi == pytest.approx(twin.psi, abs=1e-9)


# --- 3. rate limits on what changes the course --------------------------------------

def attacked(attack, *, ticks=600, **kw):
    """20 Hz lockstep on a 5 deg/s gear, with after each sensor datagram a spoofed
    ``RSA`` +30 deg or an ``HSC`` alternating 0/180 deg; the orders (rad) and headings."""
    from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
    from coursekeeper.nmea.sentences import format_sentence
    from coursekeeper.ship.actuator import RudderActuator

    gear = RudderActuator(max_angle=35 * DEG, max_rate=5 * DEG)
    ship = NmeaShip(HeldRudderShip(MODEL, None, gear, dt=0.05), order_timeout=60.0)
    pilot = NmeaAutopilot(AsmcNdoAutopilot(MODEL), setpoint=0.0, accept_hsc=True, **kw)
    orders, psi, steered = [], [], []
    for k in range(ticks):
        t = ship.ship.t
        pilot.feed_text("\n".join(ship.sentences()), t)
        if attack == "rsa":
            pilot.feed(format_sentence("II", "RSA", ["30.00", "A", "", ""]), t)
        elif attack == "hsc":
            pilot.feed(format_sentence("II", "HSC", ["180.0" if k % 2 else "0.0", "T", "",
                                                     ""]), t)
        orders.append(pilot.order(t))
        steered.append(pilot.steered_setpoint)
        psi.append(ship.ship.psi)
        ship.obey(pilot.sentence_for(orders[-1]))
        ship.advance(0.05)
    return np.array(orders, float), np.array(psi), np.array(steered), pilot


def test_with_the_gear_rate_no_order_asks_for_a_step_the_gear_cannot_make():
    """A spoofed RSA +30 deg: without the limit the orders jump up to 23 deg a tick;
    with gear_rate 5 deg/s every step is at most 5 deg/s x 0.05 s = 0.25 deg."""
    free, _, _, _ = attacked("rsa", max_setpoint_rate=np.inf)
    assert np.max(np.abs(np.diff(free))) > 10 * DEG  # the attack works without the limit
    limited, _, _, pilot = attacked("rsa", gear_rate=5 * DEG)
    assert np.all(np.isfinite(limited))
    assert np.max(np.abs(np.diff(limited))) <= 5 * DEG * 0.05 + 1e-12
    # re-engaging starts from the rudder read (here amidships): no step there either
    pilot.order(100.0)  # sensors stale: not steering
    assert pilot.last_order is None
    ship_now = "\n".join(ship_sentences_at(0.0, 0.0, -3 * DEG))
    pilot.feed_text(ship_now, 100.1)
    order = pilot.order(100.1)
    assert pilot.status == "steering" and abs(order - (-3 * DEG)) <= 5 * DEG * 0.1 + 1e-12


def test_a_law_fitted_to_the_gear_steers_the_same_with_the_order_limit():
    """The CLI fits the law to --gear-rate and limits its orders to it: in the paper's
    sea on a 5 deg/s gear the limit then binds only on the rare peaks of ASMC+NDO's
    cancellation share (its rate RMS a third of the gear's: 1 % of the ticks here), and
    the heading is the same to 0.01 deg."""
    from coursekeeper.apps.bench import make_loads
    from coursekeeper.apps.config import default_config, merge, validate
    from coursekeeper.apps.scenario import make_autopilot
    from coursekeeper.ship.actuator import RudderActuator
    from coursekeeper.waves.wave_load import WaveLoad

    load = WaveLoad(*(a[0] for a in make_loads(1, components=60, seed=3)))
    gear = RudderActuator(max_angle=35 * DEG, max_rate=5 * DEG)
    config = validate(merge(default_config(), {"actuator": {"max_rate_deg_s": 5.0}}))
    runs = []
    for rate in (None, 5 * DEG):
        ship = NmeaShip(HeldRudderShip(MODEL, load, gear, dt=0.05, psi0=10 * DEG),
                        order_timeout=60.0)
        pilot = NmeaAutopilot(make_autopilot("asmc_ndo", config, MODEL), setpoint=0.0,
                              gear_rate=rate)
        runs.append(run_lockstep(pilot, ship, rate=20.0, duration=60.0))
    assert np.max(np.abs(np.diff(runs[1]["order"]))) <= 5 * DEG * 0.05 + 1e-12
    binds = np.abs(np.diff(runs[0]["order"])) > 5 * DEG * 0.05 + 1e-12
    assert np.mean(binds) < 0.02
    assert np.allclose(runs[0]["psi"], runs[1]["psi"], atol=0.01 * DEG, rtol=0)
    assert np.sqrt(np.mean(runs[1]["psi"][600:] ** 2)) < 1 * DEG


def ship_sentences_at(psi, r, rudder):
    from coursekeeper.nmea.sentences import ship_sentences

    return ship_sentences(psi, r, rudder)


def test_alternating_hsc_0_180_at_20_hz_cannot_flip_the_orders():
    """Without a setpoint rate limit the orders swing 61 deg a tick on average; with the
    default (eq 9's steady full-rudder turn rate, 5.2 deg/s) the setpoint steered stays
    within one tick's step of 0 (it goes 0.26 deg toward 180 and back)."""
    from coursekeeper.nmea.autopilot import steady_turn_rate

    free, _, _, _ = attacked("hsc", max_setpoint_rate=np.inf)
    assert np.mean(np.abs(np.diff(free))) > 30 * DEG
    orders, psi, steered, pilot = attacked("hsc")
    rate = steady_turn_rate(MODEL, 35 * DEG)
    assert pilot.max_setpoint_rate == pytest.approx(rate) and rate == pytest.approx(
        5.2 * DEG, abs=0.05 * DEG)
    assert np.max(np.abs(steered)) <= rate * 0.05 + 1e-12
    assert np.mean(np.abs(np.diff(orders))) < 0.1 * np.mean(np.abs(np.diff(free)))
    assert np.max(np.abs(psi)) < 0.5 * DEG
    both, psi, _, _ = attacked("hsc", gear_rate=5 * DEG)  # and with the gear's rate
    assert np.max(np.abs(np.diff(both))) <= 5 * DEG * 0.05 + 1e-12


def test_a_new_setpoint_is_approached_at_the_setpoint_rate():
    """HSC 0 -> 30 deg at t = 1 s: from that tick on the setpoint steered is
    min(R (t - 0.95 s), 30 deg) (one tick's step at the tick the command arrives)."""
    from coursekeeper.nmea.sentences import format_sentence

    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05), order_timeout=60.0)
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0, accept_hsc=True,
                          max_setpoint_rate=2 * DEG)
    for k in range(401):
        t = ship.ship.t
        pilot.feed_text("\n".join(ship.sentences()), t)
        if k == 20:
            pilot.feed(format_sentence("II", "HSC", ["30.0", "T", "", ""]), t)
        ship.obey(pilot.sentence(t))
        expected = 0.0 if k < 20 else min(2 * DEG * (t - 0.95), 30 * DEG)
        assert pilot.steered_setpoint == pytest.approx(expected, abs=1e-12)
        assert pilot.setpoint == pytest.approx(0.0 if k < 20 else 30 * DEG)
        ship.advance(0.05)
    assert pilot.steered_setpoint == pytest.approx(30 * DEG)


def test_setpoint_rate_defaults_to_the_ships_turn_rate_else_the_reference_models():
    from coursekeeper.autopilots.pid import PIDAutopilot
    from coursekeeper.autopilots.reference_model import HeadingReference
    from coursekeeper.nmea.autopilot import FALLBACK_MAX_RATE, steady_turn_rate
    from coursekeeper.validation import InputError

    law = AdaptiveSlidingModeAutopilot(MODEL)
    ref = HeadingReference(0.1, max_rate=1.5 * DEG)
    assert NmeaAutopilot(law, reference=ref).max_setpoint_rate == pytest.approx(
        steady_turn_rate(MODEL, 35 * DEG))
    # a law without a design model: the reference's limit, else the fallback
    assert NmeaAutopilot(PIDAutopilot(), reference=ref).max_setpoint_rate == 1.5 * DEG
    assert NmeaAutopilot(PIDAutopilot()).max_setpoint_rate == FALLBACK_MAX_RATE
    with pytest.raises(InputError, match="max_setpoint_rate"):
        NmeaAutopilot(law, max_setpoint_rate=-1.0)
    with pytest.raises(InputError, match="gear_rate"):
        NmeaAutopilot(law, gear_rate=0.0)


# --- 4. ordered against reported rudder -----------------------------------------------

def steering_run(*, intruder=None, spoof_rsa=False, duration=120.0, lag=None, seed=3):
    """Lockstep, paper sea, 20 Hz, a 5 deg/s gear and a law fitted to it; optionally an
    intruder's ROR reaching the gear after each order of the pilot, or a spoofed RSA.
    Returns the times the steering alarm was raised (s) and the pilot."""
    from coursekeeper.apps.bench import make_loads
    from coursekeeper.apps.config import default_config, merge, validate
    from coursekeeper.apps.scenario import make_autopilot
    from coursekeeper.nmea.sentences import format_sentence
    from coursekeeper.ship.actuator import RudderActuator
    from coursekeeper.waves.wave_load import WaveLoad

    load = WaveLoad(*(a[0] for a in make_loads(1, components=60, seed=seed)))
    gear = RudderActuator(max_angle=35 * DEG, max_rate=5 * DEG, time_constant=lag)
    actuator = {"max_rate_deg_s": 5.0} | ({} if lag is None else {"time_constant_s": lag})
    config = validate(merge(default_config(), {"actuator": actuator}))
    ship = NmeaShip(HeldRudderShip(MODEL, load, gear, dt=0.05, psi0=10 * DEG),
                    order_timeout=600.0)
    pilot = NmeaAutopilot(make_autopilot("asmc_ndo", config, MODEL), setpoint=0.0,
                          gear_rate=5 * DEG)
    raised = []
    for _ in range(int(duration * 20) + 1):
        t = ship.ship.t
        pilot.feed_text("\n".join(ship.sentences()), t)
        if spoof_rsa:
            pilot.feed(format_sentence("II", "RSA", ["30.00", "A", "", ""]), t)
        ship.obey(pilot.sentence(t))
        if intruder is not None and t >= intruder[0]:
            ship.obey(rudder_order_sentence(intruder[1]))
        if pilot.alarms(t)["steering"]:
            raised.append(t)
        ship.advance(0.05)
    return np.array(raised), pilot


@pytest.mark.parametrize("lag", [None, 0.5])
def test_no_steering_alarm_in_two_minutes_of_waves(lag):
    raised, pilot = steering_run(lag=lag)
    assert raised.size == 0 and pilot.status == "steering"


def test_a_rudder_held_hard_over_by_another_sender_raises_the_steering_alarm():
    """From 30 s an intruder's ROR holds the gear at 35 deg to port: the alarm rings once
    the rudder has been more than 5 deg from the expected angle for 5 s, and stays."""
    raised, pilot = steering_run(intruder=(30.0, 35 * DEG), duration=60.0)
    assert raised.size and 30.0 + 5.0 < raised[0] < 30.0 + 5.0 + 3.0
    assert raised[-1] == pytest.approx(60.0) and np.allclose(np.diff(raised), 0.05)
    assert "STEERING FAILURE" in " ".join(pilot.alarm_sentences(60.0))


def test_without_a_gear_rate_there_is_no_steering_check():
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0,
                          steering_alarm_time=0.1)
    for k in range(40):
        pilot.feed_text("\n".join(ship_sentences_at(5 * DEG, 0.0, -30 * DEG)), 0.05 * k)
        pilot.order(0.05 * k)
    assert pilot.expected_rudder is None and not pilot.alarms(2.0)["steering"]


def test_a_spoofed_rudder_angle_raises_the_steering_alarm():
    """RSA +30 deg from the start: the expected angle starts there (engaging) and parts
    from it as the orders go elsewhere; 5 s later the alarm, and it stays."""
    raised, _ = steering_run(spoof_rsa=True, duration=20.0)
    assert raised.size and 5.0 < raised[0] < 5.0 + 2.0 and raised[-1] == pytest.approx(20.0)


@pytest.mark.parametrize("value", ["0", "-1", "nan", "1e9"])
def test_cli_order_timeout_has_a_range(value, capsys):
    from coursekeeper.apps.cli import main

    assert main(["shipsim", "--order-timeout", value, "--send", "127.0.0.1:9", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--order-timeout" in err[0], err


@pytest.mark.parametrize("value", ["0", "-1", "nan", "100"])
def test_cli_max_setpoint_rate_has_a_range(value, capsys):
    from coursekeeper.apps.cli import main

    assert main(["autopilot", "--max-setpoint-rate", value, "--send", "127.0.0.1:9",
                 "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--max-setpoint-rate" in err[0], err
