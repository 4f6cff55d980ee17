"""Issue 22's attacks on the running loops over loopback UDP (tests/nmea/harness.py).

One test per attack of the issue's list that is neither source binding nor the model
innovation test (those are item 1 and 2's). Each runs the real ``run_ship`` and
``run_autopilot`` for a few seconds at 20 Hz with an attacker socket and a display, and
judges what the issue judged: the ship's turn (a spoof that turns it more than 2 deg
without an alarm is a failure), the time not steering, the largest order step, the
alarms raised and what the display heard. Real time: each costs its duration.
"""

import math

import pytest

pytest.importorskip("pynmea2")

from harness import DEG, RATE, Send, run  # noqa: E402
from test_strict_parsing import HOSTILE  # noqa: E402

from coursekeeper.nmea.alarms import ADOPTED_ALARM  # noqa: E402
from coursekeeper.nmea.autopilot import ALARMS  # noqa: E402
from coursekeeper.nmea.sentences import format_sentence, heading_field, rudder_order_sentence  # noqa: E402
from coursekeeper.nmea.simulated_ship import WATCHDOG_ALARM  # noqa: E402

GEAR = 5 * DEG  # a 5 deg/s steering gear: 0.25 deg a tick at 20 Hz


def hdt(psi, talker="II"):
    return format_sentence(talker, "HDT", [heading_field(psi / DEG), "T"])


# --- lax parsing ------------------------------------------------------------------------

def test_lax_sentences_after_each_gyro_datagram_are_refused_and_never_turn_the_ship():
    """The issue's lax HDTs (+90 deg: lower case, '$' in a field, unit M or none, talkers
    12 and __ ...), one after each gyro datagram in turn, with --heading-talker II: each
    is refused by the parser, the ship does not turn and steering never stops."""
    lines = [line for line, _ in HOSTILE.values()]
    out = run(lambda t, s: [Send(lines[round(t * RATE) % len(lines)])], duration=3.0,
              talkers={"heading": "II"})
    assert out.sent >= 50 and out.pilot_obj.errors >= out.sent - 2
    assert out.pilot_obj.heading_refused == 0  # the parser refused them, not the gate
    assert out.turn < 0.1 * DEG and out.not_steering == 0.0


# --- denial of steering -----------------------------------------------------------------

def test_one_hdt_180_deg_45_ms_after_a_gyro_datagram_does_not_stop_the_steering():
    """Before: 3.8 s not steering. Now the heading gate refuses it with the sensor alarm
    (source binding, where configured, ignores it with its own), and the pilot steers
    throughout."""
    out = run(lambda t, s: [Send(hdt(s.ship.psi + math.pi), delay=0.045)]
              if abs(t - 1.0) < 0.5 / RATE else [], duration=3.0)
    pilot = out.pilot_obj
    assert out.sent == 1 and out.not_steering == 0.0 and out.turn < 0.1 * DEG
    # refused by the heading gate, with the sensor alarm; or, with source binding, one
    # sentence of another origin ignored (too short to raise a disagreement)
    assert pilot.heading_refused + pilot.ignored == 1
    assert not pilot.heading_refused or "sensor" in out.alarmed(after=1.0)


def test_jumbo_datagrams_of_valid_hdt_at_200_per_s_do_not_stop_the_steering():
    """65,507-byte datagrams of valid HDT (3,400 sentences each) at 200/s: before, 11.9 s
    of 20 not steering (cut at 64 sentences a datagram: 0.4 s of 3). Now each is refused
    whole before it is decoded (longer than 64 sentences can be), and the pilot steers
    throughout."""
    line = hdt(0.0) + "\r\n"
    jumbo = (line * (65507 // len(line))).encode()
    assert len(jumbo) <= 65507
    out = run(flood=(200.0, lambda k: jumbo), duration=3.0)
    assert out.sent >= 300 and out.pilot_link.oversize >= 0.9 * out.sent
    assert out.not_steering == 0.0 and out.turn < 0.1 * DEG


def test_rot_status_v_from_talker_ii_does_not_stop_the_steering():
    """A forged $IIROT,,V after each gyro datagram, with --rate-talker II: before, no
    tick steered. Now every tick steers, with an alarm."""
    v = format_sentence("II", "ROT", ["", "V"])
    out = run(lambda t, s: [Send(v)], duration=3.0, psi0=3 * DEG,
              talkers={"yaw_rate": "II"})
    assert out.not_steering == 0.0 and out.alarmed(after=1.0)
    assert abs(out.ship[-1][1]) < 1.5 * DEG  # the 3 deg error is being steered out


# --- hard-over chatter ------------------------------------------------------------------

def test_rsa_spoofed_30_deg_after_each_gyro_datagram():
    """Before: orders flipped hard over every tick (mean step 41.6 deg), no alarm. Now no
    step beyond what the gear turns in a tick, and the steering failure alarm rings (or,
    with source binding, the rudder source disagreement)."""
    rsa = format_sentence("II", "RSA", ["30.00", "A", "", ""])
    out = run(lambda t, s: [Send(rsa)], duration=4.0, gear_rate=GEAR,
              steering_alarm_time=1.0)
    assert out.max_step <= GEAR / RATE * 2 + 1e-9  # a late tick may step two ticks' worth
    assert out.alarmed() & {"steering", "rudder_source"}  # the check, or source binding


def test_hsc_alternating_0_180_at_10_hz_with_accept_hsc():
    """Before: +-35 deg every tick. Now the setpoint steered moves at most the ship's turn
    rate, each order steps at most the gear's, the ship stays on course, and the HSC
    warning rings."""
    def attack(t, s):
        k = round(t * RATE)
        if k % 2:
            return []
        return [Send(format_sentence("II", "HSC", ["180.0" if k % 4 else "0.0", "T", "",
                                                   "M"]))]

    out = run(attack, duration=3.0, gear_rate=GEAR, accept_hsc=True)
    steered = [abs(math.remainder(sp, 2 * math.pi)) for *_, sp in out.pilot if sp is not None]
    assert out.pilot_obj.hsc_changes >= 20
    assert max(steered) < 3.0 * DEG and out.turn < 1.0 * DEG
    assert out.max_step <= GEAR / RATE * 2 + 1e-9
    assert out.raised("hsc", after=0.0) >= 1 and "A" in out.display_alarms(ALARMS["hsc"][0])


# --- fail-safe gaps ---------------------------------------------------------------------

def test_a_dead_pilot_leaves_the_ship_amidships_with_the_watchdog_alarm_on_the_display():
    """The pilot runs 1 s (15 deg off course: ordering hard over), the ship 2.5 s with a
    0.6 s watchdog: the rudder goes amidships 0.6-0.65 s after the last order, and the
    display hears ALR 010 raised."""
    out = run(duration=2.5, pilot_duration=1.0, psi0=15 * DEG, order_timeout=0.6)
    ship = out.ship_obj
    assert any(abs(o) > 5 * DEG and not w for *_, o, w in out.ship)  # it was steered
    assert ship.watchdog and ship.order == 0.0 and ship.ship.rudder == 0.0
    assert 0.6 < ship.watchdog_since - ship.last_valid_order <= 0.6 + 0.05 + 1e-9
    assert "A" in out.display_alarms(WATCHDOG_ALARM[0])
    assert out.ship_alerts.state("watchdog") == "V"  # nobody acknowledged it


def test_a_ror_sent_straight_to_the_ship_raises_the_steering_failure_alarm():
    """Another sender's ROR, 35 deg to port after each of the pilot's, holds the gear
    over: the pilot's ordered-against-reported check raises ALR 005 (1 s alarm time)."""
    ror = rudder_order_sentence(35 * DEG)
    out = run(lambda t, s: [Send(ror, to="ship", delay=d) for d in (0.03, 0.04, 0.047)]
              if t >= 1.0 else [],
              duration=4.0, gear_rate=GEAR, steering_alarm_time=1.0)
    # the intruder moved the gear (how far depends on the machine's timing: 4.7 to over
    # 5 deg seen), and the pilot alarmed
    assert max(abs(r) for _, _, r, *_ in out.ship) > 2 * DEG
    assert out.raised("steering") >= 1 and "A" in out.display_alarms(ALARMS["steering"][0])


def test_a_restarted_pilot_without_a_setpoint_says_so_until_acknowledged():
    """Before: a pilot restarted without --setpoint adopted the drifted heading in
    silence. Now it holds that heading with ALR/ALF 030, repeated each second, which a
    display must acknowledge."""
    out = run(duration=2.0, psi0=20 * DEG, setpoint=None)
    assert out.pilot_obj.setpoint == pytest.approx(20 * DEG, abs=0.1 * DEG)
    heard = out.display_alarms(ADOPTED_ALARM[0])
    assert heard.count("A") >= 2 and out.alerts.state("adopted") == "V"  # repeated, unacked
    with_setpoint = run(duration=1.0, psi0=20 * DEG, setpoint=0.0)
    assert "A" not in with_setpoint.display_alarms(ADOPTED_ALARM[0])


def test_after_a_2_s_stall_no_burst_of_orders():
    """The pilot's tick at 1 s stalls 2 s: the ticks missed are skipped; in the 200 ms
    after the stall at most 5 orders (the old loop fired 40 at once)."""
    out = run(duration=4.0, stall=(1.0, 2.0), order_timeout=3.0)
    times = [t for t, *_ in out.pilot]
    resumed = next(t for a, t in zip(times, times[1:], strict=False) if t - a > 1.5)
    assert sum(resumed <= t < resumed + 0.2 for t in times) <= 5
    assert len(times) < 4.0 * RATE - 30
