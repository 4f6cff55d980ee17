"""Issue 9, the NMEA autopilot: no input can crash, freeze or take it over.

Frame checks before pynmea2, plausibility, the rate-of-turn check, the policy
(talkers, HSC), canonical sentences out, and fuzzing of everything read.
"""

import math
import select
import socket
import time

import numpy as np
import pytest

pytest.importorskip("pynmea2")
import pynmea2  # noqa: E402
from harness import FakeTime  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from coursekeeper.apps.bench import make_loads  # noqa: E402
from coursekeeper.apps.cli import main  # noqa: E402
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot  # noqa: E402
from coursekeeper.autopilots.pid import PIDAutopilot  # noqa: E402
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot  # noqa: E402
from coursekeeper.engine.stepper import HeldRudderShip  # noqa: E402
from coursekeeper.nmea.autopilot import NmeaAutopilot, steady_turn_rate  # noqa: E402
from coursekeeper.nmea.realtime import run_autopilot, run_lockstep  # noqa: E402
from coursekeeper.nmea.sentences import (  # noqa: E402
    MAX_LENGTH,
    ROT_UNIT,
    NmeaError,
    format_sentence,
    heading_field,
    parse_rudder_order,
    parse_sentence,
    rudder_order_sentence,
    ship_sentences,
)
from coursekeeper.nmea.simulated_ship import NmeaShip  # noqa: E402
from coursekeeper.nmea.udp_link import UdpLink, parse_address  # noqa: E402
from coursekeeper.ship.vessel import NAVAL_VESSEL  # noqa: E402
from coursekeeper.waves.wave_load import WaveLoad  # noqa: E402

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180
FUZZ = settings(max_examples=200, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])


def checksummed(body, start="$"):
    """A sentence with a correct checksum around any body (so it gets past the check)."""
    check = 0
    for ch in body:
        check ^= ord(ch)
    return f"{start}{body}*{check:02X}"


def pilot_fed(t, psi_deg=30.0, rot=0.0, **settings):
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), **settings)
    pilot.feed(format_sentence("HE", "HDT", [f"{psi_deg:.2f}", "T"]), t)
    pilot.feed(format_sentence("TI", "ROT", [f"{rot:.2f}", "A"]), t)
    return pilot


@pytest.mark.parametrize("line", ["$PASH*0A", "$PSXN*15", "$PTNL*06", "$PUBX", "$AGIIQ,HDT",
                                  checksummed("AGIIQ,HDT"), checksummed("PASH"),
                                  checksummed("GPHDT"), "!AIVDM,1,1,,A,13aE,0*00"])
def test_known_pynmea2_crashers_are_refused_or_ignored_never_raised(line):
    pilot = pilot_fed(0.0)
    read = pilot.feed_text(line + "\r\n" + format_sentence("HE", "HDT", ["31.0", "T"]), 0.1)
    assert pilot.errors + read == 2  # the bad line counted or ignored; the good one read
    assert pilot._latest["heading"][0] == pytest.approx(31.0 * DEG)


@pytest.mark.parametrize("field", ["1_0", "nan", "inf", "-inf", "1e3", "0x10", " 12", "12 ",
                                   "+-1", "1.2.3", "\u0661\u0662", ".", "+12", "12.", ".5",
                                   "-1.0", "NAN", "1E3"])
def test_numbers_only_in_nmea_decimal_form(field):
    """IEC 61162-1's x.x: digits, a point and digits; no sign on a heading."""
    with pytest.raises(NmeaError, match="must be an unsigned number|printable ASCII|upper case"):
        parse_sentence(checksummed(f"HEHDT,{field},T"))


@pytest.mark.parametrize("field", ["+12", "12.", "-.5", ".5", "--1", "1-"])
def test_signed_fields_take_a_minus_sign_only(field):
    with pytest.raises(NmeaError, match=r"ROT.rate_of_turn must be a number \(12"):
        parse_sentence(checksummed(f"TIROT,{field},A"))


@pytest.mark.parametrize("field, degrees", [("12", 12.0), ("-0.5", -0.5), ("0.25", 0.25),
                                            ("012.50", 12.5), ("-0", 0.0)])
def test_decimal_forms_accepted(field, degrees):
    assert parse_sentence(checksummed(f"TIROT,{field},A")).value == pytest.approx(
        degrees * ROT_UNIT)


@pytest.mark.parametrize("line, match", [
    ("$HEHDT,1.0,T*" + "0" * 80, "longer than 82"),
    ("$HEHDT,1.\x00,T*00", "printable ASCII"),
    ("$HEHDT,1.\u00e9,T*00", "printable ASCII"),
    ("HEHDT,1.0,T*00", r"from '\$' or '!'"),
    ("$HEHDT,1.0,T*0G", r"'\*hh' checksum"),
])
def test_frame_checks_name_the_reason(line, match):
    with pytest.raises(NmeaError, match=match):
        parse_sentence(line)


def test_an_82_character_sentence_is_read_83_refused():
    body = "HEHDT,0" + "0" * 67 + ".0,T"  # with '$' and '*hh': 82 characters
    ok = checksummed(body)
    assert len(ok) == MAX_LENGTH and parse_sentence(ok).value == pytest.approx(0.0)
    with pytest.raises(NmeaError, match="longer than 82"):
        parse_sentence(checksummed(body.replace(".0,T", ".00,T")))


@pytest.mark.parametrize("size", [12_000, 60_000])
@pytest.mark.parametrize("end", ["*Z", "checksum"])
def test_long_hostile_lines_never_reach_pynmea2(size, end, monkeypatch):
    """pynmea2 takes 1.7 s on the 12 KB line (quadratic regex); the length check first."""
    line = "$IIHDT," + " " * size + "*Z"
    if end == "checksum":
        line = checksummed("IIHDT," + " " * size)
    with pytest.raises(NmeaError, match="longer than 82"):
        parse_sentence(line)
    calls = []
    monkeypatch.setattr(pynmea2, "parse", lambda *a, **k: calls.append(a))
    pilot = NmeaAutopilot(PIDAutopilot.tuned(MODEL))
    assert pilot.feed_text(line, 0.0) == 0
    # refused by its length before pynmea2's quadratic regex ever sees it (measured: 0.03 ms;
    # the call count, not a clock, is what the test holds)
    assert calls == [] and pilot.errors == 1


def test_headings_are_canonical_never_360_or_minus_zero():
    assert heading_field(359.9996) == "0.000" and heading_field(-1e-20) == "0.000"
    assert heading_field(-0.0001) == "0.000" and heading_field(359.9994) == "359.999"
    assert heading_field(720.5) == "0.500"
    lines = ship_sentences(-1e-9, -1e-12, 1e-12)
    assert lines[0].split(",")[1] == "0.000"
    assert lines[1].split(",")[1] == "0.000" and lines[2].split(",")[1] == "0.00"
    for line in lines:
        assert "-0.0" not in line and parse_sentence(line) is not None
    assert rudder_order_sentence(-1e-9).split(",")[1] == "0.00"
    assert rudder_order_sentence(0.0).split(",")[1] == "0.00"
    for bad in (math.nan, math.inf):
        assert ",V," in rudder_order_sentence(bad)
        assert parse_rudder_order(rudder_order_sentence(bad)) is None
    hdt, rot, rsa = ship_sentences(math.nan, math.inf, math.nan)
    assert not parse_sentence(hdt).valid and not parse_sentence(rot).valid
    assert not parse_sentence(rsa).valid


def test_hdg_true_heading_wraps_into_0_360():
    hdg = parse_sentence(format_sentence("HC", "HDG", ["359.5", "0.5", "E", "0.0", "E"]))
    assert hdg.value == 0.0


def test_steady_turn_rate_solves_eq_9_at_full_rudder():
    r = steady_turn_rate(MODEL, 35 * DEG)
    assert MODEL.a1 * r + MODEL.a2 * r * abs(r) + abs(MODEL.a3) * 35 * DEG == pytest.approx(
        0.0, abs=1e-12)
    assert np.rad2deg(r) == pytest.approx(5.17, abs=0.01)
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL))
    assert pilot.max_rate == pytest.approx(3 * r)
    # a tuned PID keeps its design model (for the course-change feedforward): same bound
    assert NmeaAutopilot(PIDAutopilot.tuned(MODEL)).max_rate == pytest.approx(3 * r)
    assert NmeaAutopilot(PIDAutopilot()).max_rate == pytest.approx(10 * DEG)  # no model


def test_implausible_rate_and_rudder_are_refused():
    pilot = pilot_fed(0.0, rot=300.0)
    assert pilot._latest["yaw_rate"][0] == pytest.approx(300 * ROT_UNIT)
    for line in (format_sentence("TI", "ROT", ["-99999", "A"]),
                 format_sentence("TI", "ROT", ["931", "A"]),
                 format_sentence("RC", "RSA", ["40.1", "A", "", ""])):
        with pytest.raises(NmeaError, match="beyond"):
            pilot.feed(line, 0.1)
    assert pilot._latest["yaw_rate"][0] == pytest.approx(300 * ROT_UNIT)  # unchanged
    assert pilot.feed(format_sentence("RC", "RSA", ["39.9", "A", "", ""]), 0.1).valid


@pytest.fixture(scope="module")
def wave_load():
    return WaveLoad(*(a[0] for a in make_loads(1, components=60, seed=3)))


def test_an_absurd_rate_of_turn_at_20_hz_does_not_drive_the_ship_off_course(wave_load):
    hostile = format_sentence("II", "ROT", ["-99999", "A"])
    ship = NmeaShip(HeldRudderShip(MODEL, wave_load, dt=0.05, psi0=5 * DEG))
    honest = ship.sentences
    ship.sentences = lambda: [*honest(), hostile]  # after the true one: it would win
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    out = run_lockstep(pilot, ship, rate=20.0, duration=60.0)
    assert pilot.errors == len(out["t"]) and np.all(np.isfinite(out["order"]))
    assert np.max(np.abs(out["psi"][out["t"] > 30])) < 0.5 * DEG


def test_a_plausible_but_wrong_rate_of_turn_stops_the_steering_with_the_alarm():
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    tripped = None
    for k in range(200):  # 10 s at 20 Hz: steady heading, a rate gyro stuck at +20 deg/min
        t = 0.05 * k
        pilot.feed(format_sentence("HE", "HDT", ["0.0", "T"]), t)
        pilot.feed(format_sentence("TI", "ROT", ["20.0", "A"]), t)
        order = pilot.order(t)
        if order is None and tripped is None:
            tripped = t
    assert tripped is not None and 3.5 <= tripped <= 4.1  # one full window (4 s)
    assert pilot.status == "rate of turn disagrees with heading"
    assert pilot.alarms(10.0)["sensor"] and ",V," in pilot.sentence(10.0)
    def agree(k0, k1):
        for k in range(k0, k1):
            pilot.feed(format_sentence("HE", "HDT", ["0.0", "T"]), 0.05 * k)
            pilot.feed(format_sentence("TI", "ROT", ["0.0", "A"]), 0.05 * k)

    agree(230, 300)  # after a 1.5 s gap (the check starts afresh): 3.5 s of agreement
    assert pilot.order(0.05 * 299) is None  # not a full window yet: the fault holds
    agree(300, 320)  # 4.5 s
    assert pilot.order(0.05 * 319) is not None and pilot.status == "steering"


@pytest.mark.parametrize("rate, duration", [(10.0, 300.0), (20.0, 120.0)])
def test_noisy_sensors_and_wave_yaw_never_trip_the_rate_check(rate, duration, wave_load):
    """Gyro 0.2 deg, rate gyro 5 deg/min, the paper's sea, a 30 deg turn then hold."""
    ship = NmeaShip(HeldRudderShip(MODEL, wave_load, dt=0.05, psi0=30 * DEG),
                    heading_noise=0.2 * DEG, rate_noise=5 * ROT_UNIT, rng=11)
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    out = run_lockstep(pilot, ship, rate=rate, duration=duration)
    assert np.all(np.isfinite(out["order"])) and pilot.status == "steering"


def test_talker_filters_and_hsc_policy():
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0,
                          talkers={"heading": ["HE"], "yaw_rate": "TI"})
    assert pilot.feed(format_sentence("GP", "HDT", ["90.0", "T"]), 0.0) is None
    assert pilot.feed(format_sentence("HE", "HDT", ["10.0", "T"]), 0.0).valid
    assert pilot.feed(format_sentence("HE", "ROT", ["1.0", "A"]), 0.0) is None
    hsc = format_sentence("EC", "HSC", ["45.0", "T", "", "M"])
    assert pilot.feed(hsc, 0.0) is None and pilot.setpoint == 0.0  # not accepted
    assert pilot.ignored == 3 and pilot.errors == 0
    with pytest.raises(ValueError, match="talkers"):
        NmeaAutopilot(PIDAutopilot.tuned(MODEL), talkers={"heading": ["he"]})
    with pytest.raises(ValueError, match="quantity"):
        NmeaAutopilot(PIDAutopilot.tuned(MODEL), talkers={"course": ["HE"]})
    with pytest.raises(ValueError, match="accept_hsc"):
        NmeaAutopilot(PIDAutopilot.tuned(MODEL), accept_hsc="yes")


def test_an_accepted_hsc_change_is_recorded_and_raises_an_alarm_for_10_s():
    pilot = pilot_fed(0.0, accept_hsc=True, setpoint=0.0)
    hsc = format_sentence("EC", "HSC", ["45.0", "T", "", "M"])
    pilot.feed(hsc, 1.0, sender=("127.0.0.1", 5000))
    pilot.feed(hsc, 1.1)  # the same setpoint again: no change
    assert pilot.setpoint == pytest.approx(45 * DEG) and pilot.hsc_changes == 1
    assert pilot.last_hsc == (1.0, 0.0, pytest.approx(45 * DEG), ("127.0.0.1", 5000))
    assert pilot.alarms(1.0)["hsc"] and pilot.alarms(11.0)["hsc"]
    assert not pilot.alarms(11.1)["hsc"]
    alr = pynmea2.parse(pilot.alarm_sentences(2.0)[3])
    assert alr.alarm_id == "004" and alr.description == "SETPOINT CHANGED BY HSC"


def test_a_long_pause_does_not_make_the_law_catch_up(monkeypatch):
    pilot = NmeaAutopilot(AsmcNdoAutopilot(MODEL), setpoint=0.0)  # RK4 steps of 1/30 s
    pilot.feed(format_sentence("HE", "HDT", ["30.0", "T"]), 0.0)
    pilot.feed(format_sentence("TI", "ROT", ["0.0", "A"]), 0.0)
    pilot.order(0.0)
    pilot.feed(format_sentence("HE", "HDT", ["30.0", "T"]), 3600.0)
    pilot.feed(format_sentence("TI", "ROT", ["0.0", "A"]), 3600.0)
    from coursekeeper.autopilots import base

    steps = []
    real_step = base.rk4_step
    monkeypatch.setattr(base, "rk4_step", lambda *a: steps.append(1) or real_step(*a))
    assert pilot.order(3600.0) is not None
    assert len(steps) <= 1  # not an hour of RK4 steps (108,000): the law restarted


# --- fuzzing ---------------------------------------------------------------------

ABSURD = ["", "nan", "inf", "-inf", "1e3", "1_0", "-99999", "99999999999999999999", "360",
          "359.9999", "-0.0", "+", ".", "A", "V", "T", "E", "W", "X", "0", "-1", "90.1", "35"]
KINDS = ["HDT", "HDG", "ROT", "RSA", "HSC", "ROR", "ALR", "GLL", "XDR", "TXT"]
field = st.one_of(st.sampled_from(ABSURD), st.integers(-10**6, 10**6).map(str),
                  st.floats(allow_nan=True, allow_infinity=True).map(str),
                  st.text(alphabet=st.characters(min_codepoint=32, max_codepoint=126,
                                                 blacklist_characters="$!*,"), max_size=6))
talker_sentence = st.builds(lambda talker, kind, fields: checksummed(
    f"{talker}{kind}," + ",".join(fields)), st.sampled_from(["HE", "TI", "II", "RC", "EC", "GP"]),
    st.sampled_from(KINDS), st.lists(field, max_size=8))
proprietary = st.builds(lambda name, fields: checksummed("P" + name + "".join(
    "," + f for f in fields)), st.text(alphabet="ABCDEFGHIJKLMNOPQRSTUVWXYZ", max_size=4),
    st.lists(field, max_size=3))
query = st.builds(lambda a, b, kind: checksummed(f"{a}{b}Q,{kind}"),
                  st.sampled_from(["AG", "II"]), st.sampled_from(["HE", "AG"]),
                  st.sampled_from(KINDS))
honest = st.builds(lambda psi, rot: ship_sentences(psi, rot, 0.0)[:2],
                   st.floats(-10, 10), st.floats(-0.05, 0.05))
truncated = st.builds(lambda line, n: line[:n], talker_sentence, st.integers(0, 40))
long_line = st.builds(lambda n, c: checksummed("IIHDT," + c * n), st.integers(77, 20_000),
                      st.sampled_from([" ", "1", ","]))
garbage = st.one_of(st.text(max_size=100),
                    st.binary(max_size=200).map(lambda b: b.decode("ascii", errors="replace")))
line = st.one_of(talker_sentence, proprietary, query, truncated, long_line, garbage)
datagram = st.one_of(st.lists(line, max_size=5).map("\r\n".join),
                     honest.map("\r\n".join), garbage)


def check_order(pilot, t):
    order = pilot.order(t)
    assert order is None or (math.isfinite(order) and abs(order) <= pilot.max_angle)
    value = parse_rudder_order(pilot.sentence_for(order))
    assert value is None or (math.isfinite(value) and abs(value) <= pilot.max_angle + 1e-4)
    pilot.alarm_sentences(t)


@FUZZ
@given(st.lists(datagram, min_size=1, max_size=12))
def test_fuzzed_datagrams_never_raise_nor_give_a_bad_order(datagrams):
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), accept_hsc=True,
                          max_angle=20 * DEG)
    for k, text in enumerate(datagrams):
        pilot.feed_text(text, 0.05 * k)
        check_order(pilot, 0.05 * k)


@FUZZ
@given(line)
def test_fuzzed_lines_parse_or_raise_nmea_error_only(text):
    for parse in (parse_sentence, parse_rudder_order):
        try:
            parse(text)
        except NmeaError:
            pass
    ship = NmeaShip(HeldRudderShip(MODEL))
    ship.obey(text + "\r\n" + text.replace("ROR", "XXX"))
    assert math.isfinite(ship.order) and abs(ship.order) <= 90 * DEG


# --- the UDP loop: authority, flood, fuzz ------------------------------------------

def sink():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(2.0)
    return sock


def sent_orders(sock):
    """Every ROR order in the datagrams waiting on ``sock``, rad (None for status V)."""
    sock.setblocking(False)
    out = []
    try:
        while True:
            for line in sock.recv(65535).decode("ascii").splitlines():
                if line[3:6] == "ROR":
                    out.append(parse_rudder_order(line))
    except BlockingIOError:
        return out


def sender(host="127.0.0.1"):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((host, 0))
    return sock


def serve(pilot, link, ticks, **kw):
    fake = FakeTime()
    return run_autopilot(pilot, link, rate=20.0, duration=ticks / 20.0, clock=fake.clock,
                         sleep=fake.sleep, **kw)


def test_links_listen_on_this_machine_and_hear_only_allowed_senders():
    out = sink()
    link = UdpLink(parse_address(":0"), out.getsockname(), allow="127.0.0.1")
    stranger, friend = sender("127.0.0.2"), sender("127.0.0.1")
    pilot = pilot_fed(0.0, accept_hsc=True, setpoint=0.0)
    hsc = format_sentence("EC", "HSC", ["90.0", "T", "", "M"]).encode() + b"\r\n"
    with link, out, stranger, friend:
        assert link.address[0] == "127.0.0.1"
        stranger.sendto(hsc, link.address)
        time.sleep(0.01)
        serve(pilot, link, 2)
        assert link.refused == 1 and link.received == 0
        assert pilot.setpoint == 0.0 and pilot.hsc_changes == 0  # no effect
        friend.sendto(hsc, link.address)
        time.sleep(0.01)
        serve(pilot, link, 2)
        assert link.received == 1 and pilot.setpoint == pytest.approx(90 * DEG)
        assert pilot.last_hsc[3] == friend.getsockname()
    with pytest.raises(ValueError, match="allow must be IP addresses"):
        UdpLink(("127.0.0.1", 0), ("127.0.0.1", 9), allow="ship.local")
    with pytest.raises(ValueError, match="one IP version"):
        UdpLink(("127.0.0.1", 0), ("::1", 9))
    assert UdpLink.allows(link, "::ffff:127.0.0.1") and not UdpLink.allows(link, "10.0.0.1")


def test_without_accept_hsc_an_allowed_senders_hsc_is_ignored():
    out, friend = sink(), sender()
    link = UdpLink(("127.0.0.1", 0), out.getsockname())  # default: this machine
    pilot = pilot_fed(0.0, setpoint=0.0)
    with link, out, friend:
        friend.sendto(format_sentence("EC", "HSC", ["90.0", "T", "", "M"]).encode(),
                      link.address)
        time.sleep(0.01)
        serve(pilot, link, 2)
    assert link.received == 1 and pilot.ignored == 1 and pilot.setpoint == 0.0


def test_a_backlog_is_read_within_the_time_budget_and_none_is_lost():
    out, friend = sink(), sender()
    link = UdpLink(("127.0.0.1", 0), out.getsockname())
    pilot = pilot_fed(0.0, setpoint=0.0)
    line = format_sentence("HE", "HDT", ["0.5", "T"]).encode()
    seen = []
    with link, out, friend:
        for _ in range(2000):
            friend.sendto(line, link.address)
        select.select([link._sock], [], [], 5.0)  # arrived
        serve(pilot, link, 40, read_share=0.1,  # 5 ms of reading a tick
              on_tick=lambda t, p: seen.append(link.received))
    # the first tick read only its budget's share, and none was lost over the ticks
    assert seen[0] < 2000 and link.received == 2000 and pilot.errors == 0


def test_one_datagram_feeds_at_most_64_sentences_and_a_longer_one_is_refused_whole():
    """300 short sentences (5.1 KB): 64 read, the rest refused; 1000 (17 KB, longer than
    64 sentences of 82 characters can be): refused whole, never decoded."""
    from coursekeeper.nmea.udp_link import DATAGRAM_BYTES

    out, friend = sink(), sender()
    link = UdpLink(("127.0.0.1", 0), out.getsockname())
    pilot = pilot_fed(0.0, setpoint=0.0)
    line = format_sentence("HE", "HDT", ["0.5", "T"])
    with link, out, friend:
        friend.sendto("\r\n".join([line] * 300).encode(), link.address)
        friend.sendto("\r\n".join([line] * 1000).encode(), link.address)
        select.select([link._sock], [], [], 5.0)  # arrived (a fixed sleep failed under load)
        serve(pilot, link, 1)
    assert len("\r\n".join([line] * 300)) <= DATAGRAM_BYTES == 64 * 84
    assert link.received == 1 and pilot.errors == 300 - 64 and link.oversize == 1


def test_a_flood_waiting_in_the_buffer_is_read_whole_and_every_tick_still_orders():
    """400 datagrams queued before the pilot starts (they fit the stock 212,992-byte
    buffer, 832 bytes each as Linux counts them) are all read, none refused, and every
    tick still sends a valid order. How many per second a machine keeps up with is
    measured in bench/bench_nmea_capacity.py, not asserted here: it moves with the load
    (this test once asserted 10,000/s and failed on a loaded machine)."""
    out = sink()
    out.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    link = UdpLink(("127.0.0.1", 0), out.getsockname())
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    lines = [(s + "\r\n").encode() for s in ship_sentences(0.01, 0.0, 0.0)[:2]]
    ticks = []
    with link, out:
        tx = sender()
        with tx:
            for j in range(400):
                tx.sendto(lines[j % 2], link.address)
        select.select([link._sock], [], [], 5.0)
        run_autopilot(pilot, link, rate=20.0, duration=0.5, alarm_period=10.0,
                      on_tick=lambda t, p: ticks.append(t))
        orders = sent_orders(out)
    assert link.received == 400 and pilot.errors == 0 and pilot.status == "steering"
    # one order a tick, then the last word when it stops: amidships, V (None)
    assert len(orders) == len(ticks) + 1 >= 3 and orders[-1] is None
    assert all(o is not None for o in orders[1:-1])


datagram_bytes = st.one_of(datagram.map(lambda text: text.encode("utf-8", "replace")),
                           st.binary(max_size=300), long_line.map(str.encode))


@settings(max_examples=40, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(datagram_bytes, min_size=1, max_size=8))
def test_fuzzed_bytes_through_the_udp_loop_give_only_valid_orders(udp_pair, payloads):
    link, out, tx = udp_pair
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), accept_hsc=True)
    for data in payloads:
        tx.sendto(data, link.address)
    tx.sendto("".join(s + "\r\n" for s in ship_sentences(0.1, 0.0, 0.0)).encode(),
              link.address)  # and an honest one: it may steer
    serve(pilot, link, 3)
    orders = sent_orders(out)
    assert len(orders) == 3 + 1 and orders[-1] is None  # 3 ticks, and amidships on stopping
    assert all(o is None or (math.isfinite(o) and abs(o) <= pilot.max_angle + 1e-4)
               for o in orders)


@pytest.fixture(scope="module")
def udp_pair():
    out, tx = sink(), sender()
    link = UdpLink(("127.0.0.1", 0), out.getsockname())
    with link, out, tx:
        yield link, out, tx


# --- the command line -----------------------------------------------------------------

@pytest.mark.parametrize("argv, option", [
    (["autopilot", "--allow", "10.0.0.300"], "--allow"),
    (["autopilot", "--allow", ""], "--allow"),
    (["autopilot", "--heading-talker", "H1"], "--heading-talker"),
    (["autopilot", "--rate-talker", "TI,"], "--rate-talker"),
    (["autopilot", "--rudder-talker", "rc"], "--rudder-talker"),
    (["autopilot", "--max-rot", "0"], "--max-rot"),
    (["autopilot", "--max-rot", "nan"], "--max-rot"),
    (["autopilot", "--listen", "localhost"], "--listen"),
    (["shipsim", "--allow", "anyone"], "--allow"),
])
def test_cli_bad_nmea_options_exit_2_naming_the_option(argv, option, capsys):
    assert main([*argv, "--send", "127.0.0.1:9", "--duration", "0.1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option in err[0] and "Traceback" not in err[0]


def test_cli_autopilot_listens_on_this_machine_with_its_policy(capsys):
    assert main(["autopilot", "--listen", ":0", "--send", "127.0.0.1:9", "--duration", "0.1",
                 "--rate", "20", "--accept-hsc", "--allow", "127.0.0.1,10.0.0.0/8",
                 "--heading-talker", "HE,HC", "--max-rot", "600"]) == 0
    err = capsys.readouterr().err
    assert "listening on 127.0.0.1:" in err and "10.0.0.0/8" in err and "HSC accepted" in err
    assert main(["shipsim", "--listen", ":0", "--send", "127.0.0.1:9", "--duration",
                 "0.1"]) == 0
    assert "listening on 127.0.0.1:" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["autopilot", "--rate", "inf"], ["autopilot", "--rate", "0.001"],
    ["autopilot", "--timeout", "1e9"], ["autopilot", "--max-rot", "1e9"],
    ["autopilot", "--setpoint", "1e300"], ["shipsim", "--rate", "inf"],
    ["shipsim", "--psi0", "1e300"], ["shipsim", "--heading-noise", "1e300"],
    ["shipsim", "--noise-seed", "-5"], ["shipsim", "--duration", "nan"],
])
def test_real_time_options_have_ranges(argv, capsys):
    """Refused before any socket opens, in one line naming the option."""
    from coursekeeper.apps.cli import main

    assert main([*argv, "--send", "127.0.0.1:9", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and argv[1] in err[0], err


def test_shipsim_takes_its_own_dt_and_the_autopilot_its_configured_rudder_limit(tmp_path):
    """--dt 0.03 is a ship step, not simulate's; [actuator] max_angle_deg limits the orders."""
    from coursekeeper.apps.cli import main

    assert main(["shipsim", "--dt", "0.03", "--duration", "0.2", "--rate", "20",
                 "--listen", "127.0.0.1:0", "--send", "127.0.0.1:9", "--quiet"]) == 0
    cfg = tmp_path / "c.toml"
    cfg.write_text("[actuator]\nmax_angle_deg = 20.0\n")
    import coursekeeper.nmea.autopilot as nmea_autopilot

    made = []
    original = nmea_autopilot.NmeaAutopilot.__init__

    def spy(self, *args, **kwargs):
        made.append(kwargs.get("max_angle"))
        original(self, *args, **kwargs)

    nmea_autopilot.NmeaAutopilot.__init__ = spy
    try:
        assert main(["autopilot", "--config", str(cfg), "--duration", "0.1", "--listen",
                     "127.0.0.1:0", "--send", "127.0.0.1:9", "--quiet"]) == 0
    finally:
        nmea_autopilot.NmeaAutopilot.__init__ = original
    assert made == [pytest.approx(np.deg2rad(20.0))]


def test_the_autopilot_log_is_a_record_identify_reads(tmp_path):
    """--log: one row per steering tick, heading unwrapped through north, refused if it
    exists; the file reads back through coursekeeper identify's reader."""
    from coursekeeper.apps.cli_args import UsageError
    from coursekeeper.apps.cli_realtime import _VoyageLog
    from coursekeeper.apps.identify import read_log
    from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot
    from coursekeeper.engine.stepper import HeldRudderShip
    from coursekeeper.nmea.autopilot import NmeaAutopilot
    from coursekeeper.nmea.simulated_ship import NmeaShip

    path = tmp_path / "voyage.csv"
    log = _VoyageLog(str(path), overwrite=False)
    assert not path.exists()  # checked, not yet opened: a pilot that fails to start
    log.start()  # (its link refused, say) truncates nothing
    # from 350 deg to a setpoint of 20 deg: the turn crosses north
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=np.deg2rad(20.0))
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05, psi0=np.deg2rad(350.0)))
    for _ in range(600):
        t = ship.ship.t
        pilot.feed_text("\n".join(ship.sentences()), t)
        ship.obey(pilot.sentence_for(pilot.order(t)))
        log.record(t, pilot)
        ship.advance(0.05)
    log.close()
    rows = np.loadtxt(path, delimiter=",", skiprows=1)
    assert rows.shape[0] > 500 and path.read_text().startswith("t_s,psi_deg,r_deg_s,delta_deg")
    assert np.max(np.abs(np.diff(rows[:, 1]))) < 1.0  # continuous through north
    assert rows[-1, 1] == pytest.approx(380.0, abs=1.0)  # 350 -> 20 deg the short way
    record = read_log(path)
    assert record is not None
    with pytest.raises(UsageError, match="exists"):
        _VoyageLog(str(path), overwrite=False)


@pytest.mark.parametrize("stop", ["duration", "interrupt"])
def test_a_pilot_that_stops_leaves_the_rudder_amidships(stop):
    """Issue 23: at the end of ``--duration`` the pilot sent no last order, so the gear
    held 8.3 deg and the ship turned 17 deg in 10 s. Now its last ROR, however it stops
    (its duration, Ctrl-C), is amidships with status V."""
    out = sink()
    link = UdpLink(("127.0.0.1", 0), out.getsockname())
    pilot = pilot_fed(0.0, psi_deg=10.0, setpoint=0.0)  # 10 deg off: a real order
    stopped = []

    def on_tick(t, p):
        if stop == "interrupt" and t >= 0.2:
            stopped.append(t)
            raise KeyboardInterrupt

    with link, out:
        if stop == "interrupt":
            with pytest.raises(KeyboardInterrupt):
                serve(pilot, link, 10, on_tick=on_tick)
        else:
            serve(pilot, link, 10)
        orders = sent_orders(out)
    assert abs(orders[-2]) > np.deg2rad(1.0)  # it was steering
    assert orders[-1] is None  # and its last word: amidships, V (parse gives None)
    assert orders.count(None) == 1
