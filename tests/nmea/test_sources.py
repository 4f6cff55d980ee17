"""Issue 22, item 1: each input bound to one source; a second source of the same quantity is
compared, alarmed (ALR 021-024) and never read; a backup only on the operator's command."""

import socket
import threading
import time

import numpy as np
import pytest

pytest.importorskip("pynmea2")

from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot  # noqa: E402
from coursekeeper.engine.stepper import HeldRudderShip  # noqa: E402
from coursekeeper.nmea.autopilot import NmeaAutopilot  # noqa: E402
from coursekeeper.nmea.realtime import run_autopilot  # noqa: E402
from coursekeeper.nmea.sentences import ROT_UNIT, fixed, format_sentence, heading_field  # noqa: E402
from coursekeeper.nmea.simulated_ship import NmeaShip  # noqa: E402
from coursekeeper.nmea.sources import (  # noqa: E402
    ALARMS,
    Source,
    SourceSelector,
    TagBlockError,
    parse_command,
    parse_source,
    split_tag_block,
)
from coursekeeper.nmea.udp_link import UdpLink  # noqa: E402
from coursekeeper.ship.vessel import NAVAL_VESSEL  # noqa: E402

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180
RATE = 20.0
GYRO = ("127.0.0.1", 40000)
OTHER = ("127.0.0.1", 40001)


def tagged(source, line):
    """``line`` behind an IEC 61162-450 tag block ``\\s:source*hh\\``."""
    body = f"s:{source}"
    checksum = 0
    for c in body:
        checksum ^= ord(c)
    return f"\\{body}*{checksum:02X}\\{line}"


# --- the configuration --------------------------------------------------------------

def test_a_source_is_written_talker_sentence_tag_and_sender():
    assert parse_source("HE/HDT@10.0.0.5:4000", "heading") == Source("HE", "HDT", "10.0.0.5",
                                                                      4000)
    assert parse_source("II/ROT/s:TI0001", "yaw_rate") == Source("II", "ROT", tag="TI0001")
    assert parse_source("HE/HDT@[::1]:4000", "heading") == Source("HE", "HDT", "::1", 4000)
    assert parse_source("HE/HDG@10.0.0.5", "heading").port is None
    assert str(parse_source("II/HDT/s:GP0001@127.0.0.1:10110", "heading")) == \
        "II/HDT/s:GP0001@127.0.0.1:10110"


@pytest.mark.parametrize("text, quantity, words", [
    ("HE/ROT", "heading", "sentence must be HDT or HDG"),
    ("XX/HDT", "heading", "talker 'XX'"),
    ("he/hdt", "heading", "TALKER/SENTENCE"),
    ("HE/HDT@ship.local:4000", "heading", "IP address"),
    ("HE/HDT@10.0.0.5:70000", "heading", "port must be in 1..65535"),
    ("HE/HDT/s:GP01", "heading", "TALKER/SENTENCE"),
    ("HE/HDT", "speed", "quantity must be one of"),
])
def test_a_bad_source_is_refused_in_one_line_naming_it(text, quantity, words):
    with pytest.raises(ValueError, match=words) as err:
        parse_source(text, quantity, "--heading-source")
    assert "\n" not in str(err.value)


def test_the_command_line_refuses_a_bad_source_with_exit_2(capsys):
    from coursekeeper.apps.cli import main

    assert main(["autopilot", "--send", ":9", "--heading-source", "II/HDT@1.2.3:4"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--heading-source" in err[0] and "'1.2.3'" in err[0]


def test_tag_blocks_are_read_strictly():
    line = format_sentence("II", "HDT", ["10.0", "T"])
    tags, rest = split_tag_block(tagged("GP0001", line))
    assert tags == {"s": "GP0001"} and rest == line
    assert split_tag_block(line) == ({}, line)
    good = tagged("GP0001", line)
    for bad, words in ((good.replace("*", "*0", 1)[:-len(line)] + line, "checksum"),
                       (good[:good.index("*") + 1] + "00\\" + line, "does not match"),
                       ("\\s:GP0001*" + line, "closing"),
                       (tagged("gp0001", line), "source must be"),
                       ("\\x:1*" + f"{ord('x') ^ ord(':') ^ ord('1'):02X}\\" + line, "field")):
        with pytest.raises(TagBlockError, match=words):
            split_tag_block(bad)
    # through the pilot: a tag block with a bad checksum is refused, the sentence not read
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL))
    pilot.feed_text(good[:good.index("*") + 1] + "00\\" + line, 0.0, GYRO)
    assert pilot.errors == 1 and pilot.measurements(0.0)["heading"] is None
    pilot.feed_text("UdPbC\0" + good, 0.1, GYRO)  # with the 61162-450 datagram header
    assert pilot.measurements(0.1)["heading"] == pytest.approx(10 * DEG)


def test_operator_commands():
    assert parse_command("use backup heading") == ("heading", "backup")
    assert parse_command("use primary rate\n") == ("yaw_rate", "primary")
    with pytest.raises(ValueError, match="command must be"):
        parse_command("switch heading")


# --- a second source beside the bound one -----------------------------------------

def run(extra, *, duration=20.0, psi0=0.0, sources=None, gyro=GYRO, gyro_tag=None,
        setup=None):
    """Lockstep at 20 Hz, the ship's HDT, ROT and RSA from ``gyro``, then each tick the
    lines ``extra(t, psi, r)`` gives as ``(sender, text)``; returns per tick the ship's
    heading, the pilot's heading and rate of turn, the alarms, and the pilot."""
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05, psi0=psi0))
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0, sources=sources)
    if setup is not None:
        setup(pilot)
    rows = []
    for k in range(int(duration * RATE)):
        t = k / RATE
        honest = ship.sentences()
        if gyro_tag is not None:
            honest = [tagged(gyro_tag, line) for line in honest]
        pilot.feed_text("\n".join(honest), t, gyro)
        for j, (sender, text) in enumerate(extra(t, ship.ship.psi, ship.ship.r)):
            pilot.feed_text(text, t + 0.001 * (j + 1), sender)
        now = t + 0.01
        order = pilot.order(now)
        m = pilot.measurements(now)
        rows.append((ship.ship.psi, m["heading"], m["yaw_rate"], ship.ship.r, pilot.alarms(now),
                     pilot.status))
        ship.obey(pilot.sentence_for(order))
        ship.advance(1.0 / RATE)
    return rows, pilot


def hdt(psi, talker="II"):
    return format_sentence(talker, "HDT", [heading_field(psi / DEG), "T"])


def test_a_second_gyro_5_deg_off_from_another_sender_is_alarmed_and_never_read():
    rows, pilot = run(lambda t, psi, r: [(OTHER, hdt(psi + 5 * DEG))])
    assert rows[0][4]["heading_source"] is False  # the window fills first
    alarmed = [k for k, row in enumerate(rows) if row[4]["heading_source"]]
    assert alarmed and alarmed[0] / RATE <= 1.5 and all(r[4]["heading_source"]
                                                        for r in rows[alarmed[0]:])
    assert all(abs(r[1] - r[0]) < 1e-4 for r in rows)  # the pilot's heading is the gyro's
    assert max(abs(r[0]) for r in rows) < 0.01 * DEG  # the ship does not turn
    assert all(r[5] == "steering" for r in rows)
    assert pilot.sources.bound["heading"] == Source("II", "HDT", *GYRO)
    assert pilot.sources.ignored == len(rows) and pilot.heading_refused == 0
    number, text = ALARMS["heading"]
    assert any(f",{number:03d},A,V,{text}*" in line for line in pilot.alarm_sentences(20.0))


def test_a_second_gyro_that_agrees_raises_no_alarm():
    rows, _ = run(lambda t, psi, r: [(OTHER, hdt(psi + 0.5 * DEG))])
    assert not any(r[4]["heading_source"] for r in rows)


def test_same_sender_other_tag_source_is_another_source():
    """One sender (a 61162-450 network gateway) relays two gyros, told apart by the tag
    block's source: the bound GP0001, and GP0002 5 deg off."""
    rows, pilot = run(lambda t, psi, r: [(GYRO, tagged("GP0002", hdt(psi + 5 * DEG)))],
                      gyro_tag="GP0001", sources={"heading": "II/HDT/s:GP0001"})
    assert any(r[4]["heading_source"] for r in rows)
    assert all(abs(r[1] - r[0]) < 1e-4 for r in rows) and max(abs(r[0]) for r in rows) < 1e-4
    # without a tag the same line is not the bound source either
    assert not pilot.sources.bound["heading"].matches(Source("II", "HDT", *GYRO))


# without variation the compass cannot be compared with the gyro: logged and counted, not
# alarmed (a ship's magnetic compass is no disagreement: the review found a standing alarm)
@pytest.mark.parametrize("variation, alarm", [("", False), ("5.0,E", True), ("0.5,E", False)])
def test_a_magnetic_compass_beside_the_gyro(variation, alarm):
    """``$HCHDG,h,,,,`` at 10 Hz beside the gyro (the issue: 12.9 deg rudder steps): never
    read, steering throughout; alarmed when it differs by more than 2 deg (true = magnetic
    + variation), not when it cannot be compared (no variation)."""
    def compass(t, psi, r):
        if round(t * RATE) % 2:
            return []
        var = variation.split(",") if variation else ["", ""]
        return [(OTHER, format_sentence("HC", "HDG", [heading_field(psi / DEG), "", "", *var]))]

    rows, pilot = run(compass, psi0=5 * DEG)
    assert any(r[4]["heading_source"] for r in rows) is alarm
    assert all(r[5] == "steering" for r in rows[1:])
    orders = np.array([r[0] for r in rows])
    assert abs(orders[-1]) < 0.5 * DEG  # the 5 deg error steered out on the gyro
    assert pilot.invalid_disputed == 0  # the compass is not the gyro: no forged-V path


def test_an_interleaved_second_rot_source_with_a_20_deg_min_bias_is_alarmed():
    def biased(t, psi, r):
        return [(OTHER, format_sentence("II", "ROT", [fixed((r / ROT_UNIT) + 20.0, 3), "A"]))]

    rows, pilot = run(biased, psi0=5 * DEG)
    assert any(r[4]["yaw_rate_source"] for r in rows)
    assert all(r[2] is None or abs(r[2] - r[3]) < 0.01 * ROT_UNIT for r in rows[1:])
    assert not any(r[4]["heading_source"] for r in rows)


def test_default_binds_the_first_valid_source_and_alarms_on_a_later_one():
    """Nothing configured: a second gyro that starts 5 s later (from another port) is
    compared with the first, never read."""
    rows, pilot = run(lambda t, psi, r: [(OTHER, hdt(psi + 5 * DEG))] if t >= 5.0 else [])
    assert not any(r[4]["heading_source"] for r in rows[:100])
    assert any(r[4]["heading_source"] for r in rows[100:])
    assert all(abs(r[1] - r[0]) < 1e-4 for r in rows)


def test_a_backup_is_taken_only_on_the_operators_command():
    """Primary and backup gyros 5 deg apart: the pilot reads the primary (and alarms) until
    the operator's ``use backup heading``; then the backup, and the ship turns to it."""
    sources = SourceSelector({"heading": "II/HDT@127.0.0.1:40000"},
                             {"heading": "II/HDT@127.0.0.1:40001"})
    switched = []

    def backup(t, psi, r):
        if t >= 10.0 and not switched:
            switched.append(pilot_box[0].use_source("heading", "backup", t))
        return [(OTHER, hdt(psi + 5 * DEG))]

    pilot_box = []
    rows, pilot = run(backup, duration=40.0, sources=sources,
                      setup=lambda p: pilot_box.append(p))
    assert all(abs(r[0]) < 1e-3 for r in rows[:200])  # on the primary for 10 s
    assert "(operator)" in switched[0] and pilot.sources.using_backup["heading"]
    assert abs(rows[-1][0] + 5 * DEG) < 0.5 * DEG  # steered to 0 on a gyro reading +5 deg
    assert pilot.sources.switches[0][1:] == ("heading", Source("II", "HDT", *GYRO),
                                             Source("II", "HDT", *OTHER))


def test_ignored_sources_are_logged_at_most_once_per_origin_every_10_s():
    lines = []
    sources = SourceSelector(log=lines.append)
    run(lambda t, psi, r: [(("127.0.0.1", 41000 + k), hdt(psi)) for k in range(3)],
        duration=25.0, sources=sources)
    ignored = [line for line in lines if line.startswith("ignored heading")]
    assert len(ignored) == 3 * 3  # three origins, at 0, 10 and 20 s
    assert ignored[-1].endswith(("(199 more since)", "(200 more since)"))  # 10 s at 20 Hz


def test_a_flood_of_forged_sender_ports_keeps_bounded_memory():
    sources = SourceSelector()
    run(lambda t, psi, r: [(("127.0.0.1", 1024 + int(t * RATE) * 7 + j), hdt(psi + 5 * DEG))
                           for j in range(7)], duration=10.0, sources=sources)
    assert len(sources._records["heading"]) <= 64 + 1


def test_over_udp_a_second_gyro_on_another_port_is_alarmed():
    """Real sockets: the gyro (one port) and a second gyro 5 deg off (another port, same
    address and talker), both at 20 Hz, into ``run_autopilot``."""
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    ticks = []
    with UdpLink(("127.0.0.1", 0), ("127.0.0.1", 9)) as link:
        stop = threading.Event()

        def gyros():
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as a, \
                    socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as b:
                first = "\r\n".join((hdt(0.0), format_sentence("II", "ROT", ["0.0", "A"])))
                while not stop.is_set():
                    a.sendto((first + "\r\n").encode(), link.address)
                    time.sleep(0.002)
                    b.sendto((hdt(5 * DEG) + "\r\n").encode(), link.address)
                    time.sleep(0.048)

        thread = threading.Thread(target=gyros)
        thread.start()
        try:
            run_autopilot(pilot, link, rate=20.0, duration=3.0, on_tick=lambda t, p: ticks.append(
                (p.measurements(t)["heading"], p.alarms(t)["heading_source"])))
        finally:
            stop.set()
            thread.join()
    assert any(a for _, a in ticks)
    assert all(h is None or abs(h) < 1e-9 for h, _ in ticks)


def test_the_operators_commands_reach_the_pilot():
    """What the autopilot command does with a line typed on its standard input."""
    from coursekeeper.apps.cli_realtime import _operator_command

    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), sources=SourceSelector(
        {"heading": "II/HDT@127.0.0.1:40000"}, {"heading": "II/HDT@127.0.0.1:40001"}))
    assert "(operator)" in _operator_command("use backup heading\n", pilot, 1.0)
    assert pilot.sources.bound["heading"] == Source("II", "HDT", *OTHER)
    assert _operator_command("resume", pilot, 1.0) == "resume: nothing held"
    assert _operator_command("use backup rudder", pilot, 1.0).startswith(
        "operator command refused: no backup source configured for rudder")
    assert _operator_command("rm -rf /", pilot, 1.0).startswith("operator command refused")


def test_the_autopilot_command_binds_its_sources_and_reads_commands(tmp_path):
    """``coursekeeper autopilot`` on loopback for 2 s with a configured heading source and
    ``use next heading`` on its standard input: it starts, says the change, exits 0."""
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "coursekeeper.apps.cli", "autopilot", "--listen", ":0",
           "--send", ":9", "--duration", "2", "--heading-source", "II/HDT@127.0.0.1:40000",
           "--heading-backup", "II/HDT@127.0.0.1:40001", "--model-test"]
    out = subprocess.run(cmd, input="use next heading\n", capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert "heading: source II/HDT@127.0.0.1:40000 -> the next valid source seen (operator)" \
        in out.stdout + out.stderr


def test_a_refused_reading_binds_nothing_and_bind_after_needs_readings_in_a_row():
    """The review's attack: one ROT of 10 rad/s from another port was refused but bound the
    rate of turn, so the real gyro was never read. Implausible values are now judged
    before the source; with ``bind_after=3`` one plausible datagram binds nothing either,
    and two senders competing from the start bind nothing and raise the alarm."""
    from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot
    from coursekeeper.nmea.autopilot import NmeaAutopilot
    from coursekeeper.nmea.sources import SourceSelector
    from coursekeeper.ship.vessel import NAVAL_VESSEL

    model = NAVAL_VESSEL.steering_model()
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(model), setpoint=0.0)
    rogue, gyro = ("127.0.0.1", 6666), ("127.0.0.1", 10110)
    with pytest.raises(ValueError, match="ROT.rate_of_turn beyond"):
        pilot.feed(format_sentence("TI", "ROT", ["34000.0", "A"]), 0.0, rogue)
    pilot.feed(format_sentence("TI", "ROT", ["0.0", "A"]), 0.05, gyro)
    pilot.feed(format_sentence("HE", "HDT", ["1.0", "T"]), 0.05, gyro)
    assert pilot.sources.bound["yaw_rate"].port == 10110  # the gyro, not the rogue
    assert pilot.order(0.1) is not None
    three = SourceSelector(bind_after=3)
    hdt = format_sentence("HE", "HDT", ["1.0", "T"])
    from coursekeeper.nmea.sentences import parse_sentence

    reading = parse_sentence(hdt)
    assert not three.accept_reading(reading, rogue, None, 0.0)  # one datagram: nothing
    for k in range(4):  # the rogue and the gyro alternate: neither binds, the alarm rings
        assert not three.accept_reading(reading, gyro, None, 0.1 + 0.2 * k)
        assert not three.accept_reading(reading, rogue, None, 0.2 + 0.2 * k)
    assert "heading" not in three.bound and three.alarms(1.0)["heading"]
    for k in range(3):  # the gyro alone: bound on its third reading
        assert three.accept_reading(reading, gyro, None, 2.0 + 0.1 * k) is (k == 2)
    assert three.bound["heading"].port == 10110
    with pytest.raises(ValueError, match="bind_after"):
        SourceSelector(bind_after=0)
