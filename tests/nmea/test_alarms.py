"""Issue 22, item 5: alarms a display sees and acknowledges (ALR, ALF, ALC; ACK, ACN)."""

import datetime
import socket

import pytest

pytest.importorskip("pynmea2")

from harness import FakeTime  # noqa: E402

from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot  # noqa: E402
from coursekeeper.engine.stepper import HeldRudderShip  # noqa: E402
from coursekeeper.nmea.alarms import (  # noqa: E402
    PROPRIETARY_BASE,
    AlertManager,
    AlertSpec,
    autopilot_alerts,
)
from coursekeeper.nmea.autopilot import ALARMS, NmeaAutopilot  # noqa: E402
from coursekeeper.nmea.realtime import run_autopilot, run_ship  # noqa: E402
from coursekeeper.nmea.sentences import MAX_LENGTH, format_sentence, ship_sentences  # noqa: E402
from coursekeeper.nmea.simulated_ship import WATCHDOG_ALARM, NmeaShip, ship_alerts  # noqa: E402
from coursekeeper.nmea.udp_link import UdpLink  # noqa: E402
from coursekeeper.ship.vessel import NAVAL_VESSEL  # noqa: E402
from coursekeeper.validation import InputError  # noqa: E402

MODEL = NAVAL_VESSEL.steering_model()
NOON = datetime.datetime(2026, 12, 21, 12, 0, 0, tzinfo=datetime.UTC)
DISPLAY = ("127.0.0.1", 40000)


def manager(**kw):
    kw.setdefault("displays", [DISPLAY])
    return AlertManager({"x": AlertSpec(7, "TEST ALARM")}, **kw)


def fields(lines, kind):
    """The field lists of every ``kind`` sentence in ``lines`` (checksum dropped)."""
    return [line.split("*")[0].split(",")[1:] for line in lines if line[3:6] == kind]


def ack(number, talker="IN"):
    return format_sentence(talker, "ACK", [f"{number:03d}"])


def acn(number, command="A", talker="IN", manufacturer="CKP"):
    return format_sentence(talker, "ACN", ["120000.00", manufacturer,
                                           str(PROPRIETARY_BASE + number), "1", command, "C"])


# --- the state machine ----------------------------------------------------------------

def test_raised_repeated_acknowledged_then_silent_until_the_cause_clears():
    m = manager()
    m.update({"x": False}, 0.0)
    first = m.sentences(0.0, NOON)  # the first refresh: ALR normal, ALC empty
    assert fields(first, "ALR") == [["120000.00", "007", "V", "A", "TEST ALARM"]]
    assert fields(first, "ALC")[0][3] == "0" and not fields(first, "ALF")
    m.update({"x": True}, 1.0)
    raised = m.sentences(1.0, NOON)
    assert fields(raised, "ALR")[0][2:4] == ["A", "V"]  # condition A, unacknowledged
    alf = fields(raised, "ALF")[0]
    assert alf[4:12] == ["B", "A", "V", "CKP", "10007", "1", "1", "0"]
    assert m.sentences(1.5, NOON) == []  # not yet the repeat interval
    assert fields(m.sentences(2.0, NOON), "ALF")[0][6] == "V"  # repeated after 1 s
    assert m.command(ack(7), DISPLAY, 2.2) is True and m.state("x") == "A"
    acked = m.sentences(2.2, NOON)  # the change goes out at once
    assert fields(acked, "ALR")[0][2:4] == ["A", "A"] and fields(acked, "ALF")[0][6] == "A"
    assert fields(acked, "ALF")[0][10] == "2"  # revision 2
    for t in (3.0, 5.0, 10.0, 20.0):  # acknowledged: no repetition, still active
        m.update({"x": True}, t)
        assert m.sentences(t, NOON) == [] and m.state("x") == "A"
    m.update({"x": False}, 21.0)
    cleared = m.sentences(21.0, NOON)
    assert m.state("x") == "N" and fields(cleared, "ALR")[0][2:4] == ["V", "A"]
    assert fields(cleared, "ALF")[0][6] == "N"
    m.update({"x": False}, 29.0)
    assert m.sentences(29.0, NOON) == []
    refresh = m.sentences(30.0, NOON)  # the whole list every 30 s
    assert len(fields(refresh, "ALR")) == 1 and fields(refresh, "ALC")[0][3] == "0"


def test_a_cause_that_clears_unacknowledged_stays_until_acknowledged_and_re_raises():
    m = manager()
    m.update({"x": True}, 0.0)
    m.sentences(0.0, NOON)
    m.update({"x": False}, 0.5)
    assert m.state("x") == "U"
    assert fields(m.sentences(0.5, NOON), "ALR")[0][2:4] == ["V", "V"]  # rectified, unacked
    assert fields(m.sentences(1.5, NOON), "ALF")[0][6] == "U"  # repeated
    m.update({"x": True}, 2.0)  # the cause is back: raised again
    assert m.state("x") == "V" and m.alerts["x"].raised == 2
    m.update({"x": False}, 3.0)
    assert m.command(acn(7), DISPLAY, 3.1) is True and m.state("x") == "N"
    assert [s for _, s in m.alerts["x"].history] == ["V", "U", "V", "U", "N"]
    assert m.alerts["x"].revision == 5


def test_silence_holds_the_repetition_for_30_s_then_it_rings_again():
    m = manager(refresh_interval=60.0)
    m.update({"x": True}, 0.0)
    m.sentences(0.0, NOON)
    assert m.command(acn(7, "S"), DISPLAY, 1.0) and m.state("x") == "S"
    assert fields(m.sentences(1.0, NOON), "ALF")[0][6] == "S"
    for t in (2.0, 10.0, 30.9):
        m.update({"x": True}, t)
        assert m.sentences(t, NOON) == []
    m.update({"x": True}, 31.0)
    assert m.state("x") == "V" and fields(m.sentences(31.0, NOON), "ALF")[0][6] == "V"
    assert m.command(acn(7, "Q"), DISPLAY, 31.1) and fields(m.sentences(31.1, NOON), "ALF")


@pytest.mark.parametrize("line, sender", [
    (ack(7), ("127.0.0.2", 40000)),  # another host
    (ack(7), None),  # no sender known
    (ack(7, talker="EC"), DISPLAY),  # a talker not configured
    (ack(8), DISPLAY),  # no such alarm
    (acn(7, manufacturer="XYZ"), DISPLAY),  # another maker's alert
    (acn(7, "O"), DISPLAY),  # responsibility transfer: not supported
    (format_sentence("IN", "ACN", ["", "CKP", "10007", "1", "A", "R"]), DISPLAY),  # not C
    ("$INACK,007*00", DISPLAY),  # bad checksum
    (format_sentence("IN", "ACK", ["7x"]), DISPLAY),
])
def test_alert_commands_only_from_the_display_and_its_talkers(line, sender):
    m = manager()
    m.update({"x": True}, 0.0)
    assert m.command(line, sender, 0.5) is False
    assert m.state("x") == "V" and m.commands_refused == 1 and m.commands == 0


def test_without_a_display_no_command_is_taken():
    m = manager(displays=())
    m.update({"x": True}, 0.0)
    assert m.command(ack(7), DISPLAY, 0.5) is False and m.state("x") == "V"
    assert m.command(format_sentence("II", "HDT", ["1.0", "T"]), DISPLAY) is None  # not ours


def test_every_alf_fits_one_sentence_and_alc_lists_every_active_alert():
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL))
    m = autopilot_alerts(pilot, displays=[DISPLAY])
    m.update(dict.fromkeys(ALARMS, True), 0.0)
    lines = m.sentences(0.0, NOON)
    assert all(len(line) <= MAX_LENGTH for line in lines)
    alfs = fields(lines, "ALF")
    assert sorted(int(f[8]) - PROPRIETARY_BASE for f in alfs) == sorted(
        n for n, _ in ALARMS.values())
    assert {f[8]: f[5] for f in alfs}[str(PROPRIETARY_BASE + ALARMS["hsc"][0])] == "W"
    assert all(text.startswith(f[12]) for f, (_, text) in zip(alfs, ALARMS.values(),
                                                              strict=True))
    alc = fields(lines, "ALC")  # every alarm active, 4 a sentence, one message
    n, parts = len(ALARMS), -(-len(ALARMS) // 4)
    assert [(f[0], f[1], f[3]) for f in alc] == [
        (str(parts), str(k + 1), str(min(4, n - 4 * k))) for k in range(parts)]
    assert len({f[2] for f in alc}) == 1
    listed = [int(x) - PROPRIETARY_BASE for f in alc for x in f[5::4]]
    assert sorted(listed) == sorted(n for n, _ in ALARMS.values())


def test_settings_are_validated():
    with pytest.raises(InputError, match="manufacturer"):
        manager(manufacturer="ck")
    with pytest.raises(InputError, match="ack_talkers"):
        manager(ack_talkers=["XX"])
    with pytest.raises(InputError, match="numbers must differ"):
        AlertManager({"a": (1, "A"), "b": (1, "B")})
    with pytest.raises(InputError, match="text"):
        AlertSpec(1, "BAD,TEXT")
    with pytest.raises(InputError, match="ack_from"):
        manager(ack_from=["display.local"])


# --- over real UDP on loopback ----------------------------------------------------------

def drain(sock):
    sock.setblocking(False)
    out = []
    try:
        while True:
            out += sock.recv(65535).decode("ascii").splitlines()
    except BlockingIOError:
        return out


def udp(host="127.0.0.1"):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((host, 0))
    return sock


def test_over_udp_the_display_gets_the_pilots_alarms_and_its_ack_stops_the_repeats():
    """The pilot hears no sensor: the sensor alarm (002) is raised; the display gets ALR
    and ALF each second; an ACK from a stranger (127.0.0.2) changes nothing; the display's
    own ACK does: repeats stop, the alarm stays active (the gear still gets the refresh)."""
    gear, display, stranger = udp(), udp(), udp("127.0.0.2")
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    alerts = autopilot_alerts(pilot, displays=[display.getsockname()])
    fake, log = FakeTime(), []

    def on_tick(t, p):
        log.append((t, alerts.state("sensor"), drain(display)))
        if abs(t - 2.0) < 1e-9:
            stranger.sendto((ack(2) + "\r\n").encode(), link.address)
        if abs(t - 3.0) < 1e-9:
            display.sendto((ack(2) + "\r\n").encode(), link.address)

    with gear, display, stranger, UdpLink(("127.0.0.1", 0), gear.getsockname(),
                                          allow="127.0.0.0/8") as link:  # hears the stranger
        run_autopilot(pilot, link, rate=20.0, duration=8.0, clock=fake.clock,
                      sleep=fake.sleep, on_tick=on_tick, alerts=alerts)
        to_gear = drain(gear)
    heard = {round(t, 2): lines for t, _, lines in log if lines}
    sensor = [t for t, lines in heard.items()
              if any(f[1] == "002" and f[2] == "A" for f in fields(lines, "ALR"))]
    assert sensor[:4] == [0.0, 1.0, 2.0, 3.0]  # raised at once, repeated each second
    assert all(not any(r[0:2] == "$" for r in lines) for lines in heard.values())
    assert alerts.commands_refused == 1 and alerts.commands == 1
    states = {round(t, 2): s for t, s, _ in log}
    assert states[3.0] == "V" and states[3.05] == "A" and states[8.0 - 0.05] == "A"
    acked = heard[3.05]
    assert fields(acked, "ALR") == [[fields(acked, "ALR")[0][0], "002", "A", "A",
                                     ALARMS["sensor"][1]]]
    assert max(heard) == 3.05  # nothing more: acknowledged, no repeat until the refresh
    assert pilot.status == "no heading"  # still active: its cause is still there
    # orders every tick, and the amidships order on stopping
    assert sum(line[3:6] == "ROR" for line in to_gear) == 160 + 1
    assert any(line[3:6] == "ALR" for line in to_gear)


def test_over_udp_the_ships_watchdog_alarm_reaches_the_display_and_is_acknowledged():
    """No orders: the watchdog trips after 0.3 s; ALR and ALF 010 go to the pilot's
    address and to the display; the display's ACN acknowledges it; an order clears it."""
    pilot_sock, display = udp(), udp()
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05), order_timeout=0.3)
    alerts = ship_alerts(ship, displays=[display.getsockname()])
    fake, log = FakeTime(), []

    def on_tick(t, s):
        log.append((round(t, 2), alerts.state("watchdog"), drain(display)))
        if abs(t - 1.5) < 1e-9:
            display.sendto((acn(WATCHDOG_ALARM[0]) + "\r\n").encode(), link.address)
        if t >= 2.5 - 1e-9:  # orders from 2.5 s on
            pilot_sock.sendto((format_sentence("AG", "ROR", ["1.0", "A", "1.0", "A", "B"])
                               + "\r\n").encode(), link.address)

    with pilot_sock, display, UdpLink(("127.0.0.1", 0), pilot_sock.getsockname()) as link:
        run_ship(ship, link, rate=20.0, duration=3.0, clock=fake.clock, sleep=fake.sleep,
                 on_tick=on_tick, alerts=alerts)
        to_pilot = drain(pilot_sock)
    raised = next(t for t, s, _ in log if s == "V")
    assert raised == pytest.approx(0.3, abs=0.051)
    got = {t: lines for t, _, lines in log if lines}
    alf = [f for lines in got.values() for f in fields(lines, "ALF")]
    assert [f[6] for f in alf] == ["V", "V", "A", "N"]  # raised, repeated, acked, cleared
    assert all(f[8] == str(PROPRIETARY_BASE + WATCHDOG_ALARM[0]) for f in alf)
    assert {s for t, s, _ in log if 1.55 <= t < 2.5} == {"A"}
    assert log[-1][1] == "N" and not ship.watchdog
    assert sum(line[3:6] == "ALF" for line in to_pilot) == 4  # the pilot gets them too
    assert sum(line[3:6] == "HDT" for line in to_pilot) == 60


def test_the_default_allow_list_is_127_0_0_1_and_1_only():
    """Issue 22, trust by default: no longer all of 127.0.0.0/8."""
    with UdpLink(("127.0.0.1", 0), ("127.0.0.1", 9)) as link:
        assert link.allows("127.0.0.1") and link.allows("::1")
        assert link.allows("::ffff:127.0.0.1")
        assert not link.allows("127.0.0.2") and not link.allows("127.1.2.3")
        assert not link.allows("10.0.0.5")


def test_cli_alarm_to_and_ack_talker_are_checked(capsys):
    from coursekeeper.apps.cli import main

    assert main(["autopilot", "--send", "127.0.0.1:9", "--alarm-to", "display", "--quiet"]) == 2
    assert "--alarm-to" in capsys.readouterr().err
    assert main(["shipsim", "--send", "127.0.0.1:9", "--ack-talker", "in", "--quiet"]) == 2
    assert "--ack-talker" in capsys.readouterr().err
    assert main(["autopilot", "--listen", "127.0.0.1:0", "--send", "127.0.0.1:9",
                 "--alarm-to", "10.0.0.9:10120", "--duration", "0.1"]) == 0
    err = capsys.readouterr().err
    assert "warning: --alarm-to 10.0.0.9:10120 is not among the senders read" in err
    assert "alarms also to 10.0.0.9:10120 (acknowledged by BN,CA,IN from there)" in err


def test_sentences_stay_strict_nmea_for_the_pilot():
    """The gear's ALF/ALC reach the pilot with the sensors: ignored, never an error."""
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    m = AlertManager({"watchdog": WATCHDOG_ALARM}, talker="II")
    m.update({"watchdog": True}, 0.0)
    text = "\r\n".join(ship_sentences(0.0, 0.0, 0.0) + m.sentences(0.0, NOON))
    assert pilot.feed_text(text, 0.0) == 6 and pilot.errors == 0 and pilot.ignored == 0


def test_acknowledgements_in_iec_61162_450_framing_are_honoured():
    """A display on an IEC 61162-450 network sends its ACK after a ``UdPbC`` header and a
    tag block (the review found them silently dropped): honoured as the plain sentence;
    a command in a broken tag block is refused and counted; other lines pass through."""
    body = "s:CA0001"
    checksum = 0
    for c in body:
        checksum ^= ord(c)
    tagged = f"\\{body}*{checksum:02X}\\{ack(7)}"
    m = manager()
    m.update({"x": True}, 1.0)
    other = format_sentence("HE", "HDT", ["10.0", "T"])
    rest = m.take_commands(f"UdPbC\0{tagged}\r\n{other}", DISPLAY, 1.5)
    assert m.state("x") == "A" and m.commands == 1 and rest.strip() == other
    m.update({"x": False}, 2.0)
    m.update({"x": True}, 3.0)  # raised again, unacknowledged
    broken = f"\\{body}*00\\{ack(7)}"
    assert m.take_commands(broken, DISPLAY, 3.5) == "" and m.state("x") == "V"
    assert m.commands_refused == 1
