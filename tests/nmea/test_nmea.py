"""NMEA 0183: sentences, the autopilot core, the ship, lockstep and UDP loops, the CLI."""

import threading

import numpy as np
import pytest

pytest.importorskip("pynmea2")

from coursekeeper.apps.bench import make_loads  # noqa: E402
from coursekeeper.apps.cli import main  # noqa: E402
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot  # noqa: E402
from coursekeeper.autopilots.pid import PIDAutopilot  # noqa: E402
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot, SlidingModeAutopilot  # noqa: E402
from coursekeeper.engine.simulate import simulate  # noqa: E402
from coursekeeper.engine.stepper import HeldRudderShip  # noqa: E402
from coursekeeper.nmea.autopilot import NmeaAutopilot  # noqa: E402
from coursekeeper.nmea.realtime import run_autopilot, run_lockstep, run_ship  # noqa: E402
from coursekeeper.nmea.sentences import (  # noqa: E402
    ROT_UNIT,
    NmeaError,
    format_sentence,
    parse_rudder_order,
    parse_sentence,
    rudder_order_sentence,
)
from coursekeeper.nmea.simulated_ship import NmeaShip  # noqa: E402
from coursekeeper.nmea.udp_link import UdpLink, parse_address  # noqa: E402
from coursekeeper.ship.vessel import NAVAL_VESSEL  # noqa: E402
from coursekeeper.waves.wave_load import WaveLoad  # noqa: E402

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180


def sentence(kind, *fields, talker="HE"):
    return format_sentence(talker, kind, list(fields))


def test_sensor_sentences_to_si_with_the_package_signs():
    assert parse_sentence("$HEHDT,274.07,T*19").value == pytest.approx(274.07 * DEG)
    hdg = parse_sentence(sentence("HDG", "100.0", "2.0", "E", "3.0", "W"))
    assert hdg.quantity == "heading" and hdg.value == pytest.approx(99.0 * DEG)
    assert not parse_sentence(sentence("HDG", "100.0", "", "", "", "")).valid  # no variation
    rot = parse_sentence(sentence("ROT", "-2.5", "A", talker="TI"))
    assert rot.quantity == "yaw_rate" and rot.value == pytest.approx(-2.5 * DEG / 60)
    assert not parse_sentence(sentence("ROT", "-2.5", "V", talker="TI")).valid
    # NMEA rudder positive to starboard (bow turns to starboard); eq 9's delta the opposite
    rsa = parse_sentence(sentence("RSA", "5.0", "A", "", "", talker="RC"))
    assert rsa.quantity == "rudder" and rsa.value == pytest.approx(-5.0 * DEG)
    hsc = parse_sentence(sentence("HSC", "45.0", "T", "", "M", talker="EC"))
    assert hsc.quantity == "setpoint" and hsc.value == pytest.approx(45.0 * DEG)
    assert parse_sentence(sentence("GLL", "", "", "", "", "", "", talker="GP")) is None


@pytest.mark.parametrize(
    "line, match",
    [
        ("$HEHDT,274.07,T*00", "checksum"),
        ("$HEHDT,274.07,T", "checksum"),
        ("not nmea at all", "must run from '\\$' or '!' to a '\\*hh' checksum"),
        (sentence("HDT", "ABC", "T"), "HDT.heading must be an unsigned number"),
        (sentence("HDT", "400.0", "T"), r"HDT.heading must lie in \[0.0, 360.0\)"),
        (sentence("HDT", "360.0", "T"), r"HDT.heading must lie in \[0.0, 360.0\)"),
        (sentence("ROT", "1.0", "X", talker="TI"), "ROT.status must be 'A' or 'V'"),
        (sentence("HDG", "100", "2", "N", "3", "W"), "HDG.dev_dir must be 'E' or 'W'"),
    ],
)
def test_malformed_sentences_are_refused_by_name(line, match):
    with pytest.raises(NmeaError, match=match):
        parse_sentence(line)


def test_rudder_order_round_trip_and_status():
    for order in (-0.3, 0.0, 0.123, 35 * DEG):
        line = rudder_order_sentence(order)
        assert line.startswith("$AGROR,") and ",A," in line
        assert parse_rudder_order(line) == pytest.approx(order, abs=0.005 * DEG)
    assert parse_rudder_order(rudder_order_sentence(None)) is None
    assert rudder_order_sentence(10 * DEG).split(",")[1] == "-10.00"  # to port
    with pytest.raises(NmeaError, match="expected a ROR"):
        parse_rudder_order("$HEHDT,274.07,T*19")


def feed_state(pilot, t, psi, r, rudder=None):
    pilot.feed(sentence("HDT", f"{np.rad2deg(psi) % 360:.3f}", "T"), t)
    pilot.feed(sentence("ROT", f"{r / ROT_UNIT:.3f}", "A", talker="TI"), t)
    if rudder is not None:
        pilot.feed(sentence("RSA", f"{-np.rad2deg(rudder):.2f}", "A", "", "", talker="RC"), t)


def test_autopilot_holds_the_engage_heading_and_obeys_hsc():
    pilot = NmeaAutopilot(SlidingModeAutopilot(MODEL), accept_hsc=True)
    assert pilot.order(0.0) is None and pilot.status == "no heading"
    feed_state(pilot, 0.0, 30 * DEG, 0.0)
    assert pilot.order(0.0) == pytest.approx(0.0, abs=1e-12)  # holds 30 deg: no error
    assert pilot.setpoint == pytest.approx(30 * DEG)
    pilot.feed(sentence("HSC", "40.0", "T", "", "M", talker="EC"), 0.1)
    feed_state(pilot, 0.1, 30 * DEG, 0.0)
    order = pilot.order(0.1)
    assert order < 0  # heading below the new setpoint: bow to starboard, delta < 0 in eq 9
    assert abs(order) <= 35 * DEG and pilot.status == "steering"


def test_stale_sensors_put_the_rudder_amidships_and_it_re_engages():
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0, timeout=0.5)
    for k in range(10):
        feed_state(pilot, 0.1 * k, 5 * DEG, 0.0)
        assert pilot.order(0.1 * k) is not None
    assert pilot.autopilot.state[0] > AdaptiveSlidingModeAutopilot(MODEL).eta0 * DEG
    assert pilot.order(2.0) is None  # heading 1.1 s old
    assert ",V," in pilot.sentence(2.0) and pilot.status == "no heading"
    assert pilot.autopilot.state[0] == pytest.approx(2.5 * DEG)  # the controller was reset
    feed_state(pilot, 2.1, 5 * DEG, 0.0)
    assert pilot.order(2.1) is not None and pilot.engaged


def test_feed_text_counts_bad_lines_and_orders_are_saturated():
    pilot = NmeaAutopilot(PIDAutopilot.tuned(MODEL), setpoint=0.0, max_angle=10 * DEG)
    read = pilot.feed_text(sentence("HDT", "90.0", "T") + "\r\ngarbage\r\n"
                           + sentence("ROT", "0.0", "A", talker="TI") + "\r\n", 0.0)
    assert read == 2 and pilot.errors == 1
    assert pilot.order(0.0) == pytest.approx(10 * DEG)  # 90 deg off: saturated
    with pytest.raises(ValueError, match="talker"):
        NmeaAutopilot(PIDAutopilot.tuned(MODEL), talker="A1B")
    with pytest.raises(ValueError, match="timeout"):
        NmeaAutopilot(PIDAutopilot.tuned(MODEL), timeout=0.0)


@pytest.fixture(scope="module")
def wave_load():
    return WaveLoad(*(a[0] for a in make_loads(1, components=60, seed=3)))


@pytest.mark.parametrize(
    "make",
    [lambda: SlidingModeAutopilot(MODEL), lambda: AdaptiveSlidingModeAutopilot(MODEL),
     lambda: AsmcNdoAutopilot(MODEL), lambda: PIDAutopilot.tuned(MODEL)],
    ids=["smc", "asmc", "asmc_ndo", "pid"],
)
def test_nmea_loop_at_20_hz_keeps_course_like_the_continuous_loop(make, wave_load):
    """The sampled loop (sentences as text, 20 Hz, ZOH rudder) against simulate()."""
    ship = NmeaShip(HeldRudderShip(MODEL, wave_load, dt=0.05, psi0=10 * DEG))
    pilot = NmeaAutopilot(make(), setpoint=0.0)
    out = run_lockstep(pilot, ship, rate=20.0, duration=200.0)
    cont = simulate(MODEL, make(), load=wave_load, duration=200.0, psi0=10 * DEG)
    late, late_c = out["t"] >= 100.0, cont.t >= 100.0
    rms = np.sqrt(np.mean(out["psi"][late] ** 2))
    rms_c = np.sqrt(np.mean(cont.psi[late_c] ** 2))
    assert rms < 3.0 * rms_c + 0.002 * DEG
    assert np.max(np.abs(out["rudder"])) <= 35 * DEG
    assert pilot.errors == 0 and ship.errors == 0 and np.all(np.isfinite(out["order"]))


def test_sampled_observer_needs_a_t_below_two(wave_load):
    """ASMC+NDO with a = 30 1/s: stable at 20 Hz (a T = 1.5), rudder chatter at 10 Hz (3)."""
    def rudder_rms(rate):
        ship = NmeaShip(HeldRudderShip(MODEL, wave_load, dt=0.05, psi0=0.0))
        out = run_lockstep(NmeaAutopilot(AsmcNdoAutopilot(MODEL), setpoint=0.0), ship,
                           rate=rate, duration=120.0)
        return np.sqrt(np.mean(out["rudder"][out["t"] > 60.0] ** 2))

    assert rudder_rms(20.0) < 10 * DEG < 20 * DEG < rudder_rms(10.0)


def test_udp_loops_talk_to_each_other_on_loopback(wave_load):
    ship_link = UdpLink(("127.0.0.1", 0), ("127.0.0.1", 9))
    pilot_link = UdpLink(("127.0.0.1", 0), ship_link.address)
    ship_link.send_to = pilot_link.address
    ship = NmeaShip(HeldRudderShip(MODEL, wave_load, dt=0.05, psi0=15 * DEG))
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    seen = []
    with ship_link, pilot_link:
        thread = threading.Thread(target=run_ship, args=(ship, ship_link),
                                  kwargs={"rate": 20.0, "duration": 1.5})
        thread.start()
        run_autopilot(pilot, pilot_link, rate=20.0, duration=1.5,
                      on_tick=lambda t, p: seen.append(p.status))
        thread.join()
    assert "steering" in seen
    assert ship.order > 20 * DEG  # 15 deg to starboard of the setpoint: hard to port (eq 9 sign)
    assert ship.ship.psi < 15 * DEG and pilot.errors == 0 and ship.errors == 0


def test_address_parsing_and_cli_errors(capsys):
    assert parse_address(":10110") == ("127.0.0.1", 10110)  # this machine unless told
    assert parse_address("0.0.0.0:10110") == ("0.0.0.0", 10110)
    assert parse_address("[::1]:10110") == ("::1", 10110)
    assert parse_address("10.0.0.5:2000") == ("10.0.0.5", 2000)
    with pytest.raises(ValueError, match="--send must be HOST:PORT"):
        parse_address("nowhere", "--send")
    assert main(["autopilot", "--send", "nowhere"]) == 2
    assert main(["autopilot", "--send", "127.0.0.1:9", "--controller", "lqr"]) == 2
    assert main(["shipsim", "--send", "127.0.0.1:9", "--rate", "0"]) == 2
    assert main(["shipsim", "--send", "127.0.0.1:9", "--hs", "-1"]) == 2
    err = capsys.readouterr().err
    assert "--controller must be" in err and "hs_m" in err and "Traceback" not in err


@pytest.mark.slow
def test_sensor_noise_makes_the_fast_observer_work_the_rudder(wave_load):
    """Gyro 0.1 deg and rate-of-turn 2 deg/min noise: the a = 30 observer turns it into
    rudder motion (more than doubles its RMS); a = 5 filters it. Same seed, same run."""
    def rudder_rms(a, noise, seed=7):
        ship = NmeaShip(HeldRudderShip(MODEL, wave_load, dt=0.05),
                        heading_noise=0.1 * DEG * noise, rate_noise=2 * DEG / 60 * noise,
                        rng=seed)
        out = run_lockstep(NmeaAutopilot(AsmcNdoAutopilot(MODEL, a=a), setpoint=0.0), ship,
                           rate=20.0, duration=150.0)
        return np.sqrt(np.mean(out["rudder"][out["t"] > 50.0] ** 2))

    quiet, noisy, slow = rudder_rms(30.0, 0), rudder_rms(30.0, 1), rudder_rms(5.0, 1)
    assert noisy > 2.0 * quiet and slow < 0.7 * noisy
    assert rudder_rms(30.0, 1) == noisy  # seeded: reproducible
    with pytest.raises(ValueError, match="rng"):
        NmeaShip(HeldRudderShip(MODEL), heading_noise=0.001)
    with pytest.raises(ValueError, match="rate_noise"):
        NmeaShip(HeldRudderShip(MODEL), rate_noise=-1.0, rng=1)


def test_a_non_finite_order_is_never_sent():
    class Broken(SlidingModeAutopilot):
        def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
            return float("nan")

    pilot = NmeaAutopilot(Broken(MODEL), setpoint=0.0)
    feed_state(pilot, 0.0, 5 * DEG, 0.0)
    assert pilot.order(0.0) is None and pilot.status == "controller fault"
    assert ",V," in pilot.sentence(0.0)


def test_the_nmea_autopilot_keeps_the_truth_model_on_course():
    """The simulated NMEA ship can be the surge-sway-roll-yaw truth model."""
    from coursekeeper.ship.truth import FourDofVessel
    from coursekeeper.waves.rao_loads import rao_wave_loads
    from coursekeeper.waves.sea import realise
    from coursekeeper.waves.spectra import SeaState

    sea = SeaState()
    loads = rao_wave_loads(realise(sea, 1), sea.heading, NAVAL_VESSEL.speed)
    ship = NmeaShip(HeldRudderShip(FourDofVessel(), loads, dt=0.05, psi0=10 * DEG))
    out = run_lockstep(NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0), ship,
                       rate=20.0, duration=150.0)
    late = out["t"] > 75.0
    assert np.sqrt(np.mean(out["psi"][late] ** 2)) < 0.5 * DEG
    assert np.max(np.abs(out["rudder"])) <= 35 * DEG and ship.errors == 0


def test_alarms_off_heading_and_sensor_loss_as_alr_sentences():
    import datetime

    import pynmea2

    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0,
                          off_heading_limit=5 * DEG, timeout=0.5)
    noon = datetime.datetime(2026, 12, 13, 12, 0, 0, tzinfo=datetime.UTC)

    def states(t):  # the alarms 1-5 (the source and model alarms 21-25: all clear here)
        got = {int(m.alarm_id): m.condition
               for m in map(pynmea2.parse, pilot.alarm_sentences(t, utc=noon))}
        assert {n: got.pop(n) for n in (21, 22, 23, 24, 25)} == dict.fromkeys(
            (21, 22, 23, 24, 25), "V")
        return got

    # nothing heard yet: sensor alarm
    assert states(0.0) == {1: "V", 2: "A", 3: "V", 4: "V", 5: "V"}
    feed_state(pilot, 1.0, 3 * DEG, 0.0)
    pilot.order(1.0)
    assert states(1.0) == {1: "V", 2: "V", 3: "V", 4: "V", 5: "V"}
    feed_state(pilot, 2.0, 8 * DEG, 0.0)
    assert states(2.0)[1] == "A"  # 8 deg off a 0 deg setpoint, limit 5
    lines = pilot.alarm_sentences(2.5, utc=noon)
    off = pynmea2.parse(lines[0])
    assert off.description == "OFF HEADING" and off.timestamp == "115959.50"  # raised at t=2
    # heading stale: no off-heading verdict
    assert states(3.0) == {1: "V", 2: "A", 3: "V", 4: "V", 5: "V"}
    ship = NmeaShip(HeldRudderShip(MODEL))
    ship.obey("\r\n".join([rudder_order_sentence(0.1), *lines]))
    assert ship.order == pytest.approx(0.1, abs=1e-4) and ship.errors == 0
