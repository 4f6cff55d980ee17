"""Issue 22: strict parsing per IEC 61162-1 (upper case, reserved characters, field
grammar and units per sentence, talkers from the standard's list)."""

import numpy as np
import pytest

pytest.importorskip("pynmea2")

from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot  # noqa: E402
from coursekeeper.engine.stepper import HeldRudderShip  # noqa: E402
from coursekeeper.nmea.autopilot import NmeaAutopilot  # noqa: E402
from coursekeeper.nmea.realtime import run_lockstep  # noqa: E402
from coursekeeper.nmea.sentences import NmeaError, parse_sentence, parse_talkers  # noqa: E402
from coursekeeper.nmea.simulated_ship import NmeaShip  # noqa: E402
from coursekeeper.nmea.talkers import TALKERS  # noqa: E402
from coursekeeper.ship.vessel import NAVAL_VESSEL  # noqa: E402

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180


def checksummed(body, start="$", case="X"):
    check = 0
    for ch in body:
        check ^= ord(ch)
    return f"{start}{body}*{check:02{case}}"


# The issue's list, each an HDT of 90 deg (the ship is on 0 deg)
HOSTILE = {
    "lower case": (checksummed("iihdt,90.0,t"), "upper case"),
    "lower-case unit": (checksummed("IIHDT,90.0,t"), "upper case"),
    "'$' inside a field": (checksummed("IIHDT,9$0.0,T"), "reserved character '\\$'"),
    "'!' inside a field": (checksummed("IIHDT,90.0,!T"), "reserved character '!'"),
    "'*' inside a field": (checksummed("IIHDT,90*0,T"), "reserved character '\\*'"),
    "unit M": (checksummed("IIHDT,90.0,M"), "HDT.unit must be 'T', got 'M'"),
    "no unit": (checksummed("IIHDT,90.0,"), "HDT.unit must be 'T', got ''"),
    "unit missing": (checksummed("IIHDT,90.0"), "HDT must have 2 fields, got 1"),
    "extra field": (checksummed("IIHDT,90.0,T,"), "HDT must have 2 fields, got 3"),
    "talker 12": (checksummed("12HDT,90.0,T"), "talker '12' is not an IEC 61162-1"),
    "talker __": (checksummed("__HDT,90.0,T"), "address field must be a talker"),
    "talker XX": (checksummed("XXHDT,90.0,T"), "talker 'XX' is not an IEC 61162-1"),
}


@pytest.mark.parametrize("name", list(HOSTILE))
def test_the_issues_lax_sentences_are_refused_by_name(name):
    line, match = HOSTILE[name]
    with pytest.raises(NmeaError, match=match):
        parse_sentence(line)


def test_a_lower_case_checksum_is_refused():
    line = checksummed("IIHDT,91.0,T", case="x")  # *2b: hex letters in lower case
    assert line[-2:].islower()
    with pytest.raises(NmeaError, match="upper-case hex"):
        parse_sentence(line)
    assert parse_sentence(line.upper()).value == pytest.approx(91.0 * DEG)


@pytest.mark.parametrize("name", list(HOSTILE))
def test_each_lax_hdt_is_counted_and_never_turns_the_ship(name):
    """After each gyro datagram, the hostile HDT +90 deg (which turned the ship 43 deg in
    10 s before): refused by the parser (not by the heading gate), counted, no turn."""
    line = HOSTILE[name][0]
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05))
    honest = ship.sentences
    ship.sentences = lambda: [*honest(), line]
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0,
                          talkers={"heading": "II"})
    out = run_lockstep(pilot, ship, rate=20.0, duration=10.0)
    assert pilot.errors == len(out["t"]) and pilot.heading_refused == 0
    assert np.max(np.abs(out["psi"])) < 0.01 * DEG and pilot.status == "steering"


@pytest.mark.parametrize("line, match", [
    (checksummed("HCHDG,100.0,2.0,E,3.0,w"), "upper case"),
    (checksummed("HCHDG,100.0,2.0,,3.0,W"), "HDG.dev_dir must be 'E' or 'W', got ''"),
    (checksummed("HCHDG,100.0,,E,3.0,W"), "HDG.dev_dir must be empty"),
    (checksummed("HCHDG,100.0,-2.0,E,3.0,W"), "HDG.deviation must be an unsigned number"),
    (checksummed("HCHDG,100.0,2.0,E,3.0"), "HDG must have 5 fields, got 4"),
    (checksummed("TIROT,1.0,a"), "upper case"),
    (checksummed("TIROT,1.0,"), "ROT.status must be 'A' or 'V', got ''"),
    (checksummed("TIROT,1.0,A,A"), "ROT must have 2 fields"),
    (checksummed("RCRSA,5.0,X,,"), "RSA.rsa_starboard_status must be 'A' or 'V'"),
    (checksummed("RCRSA,5.0,A,3.0,"), "RSA.rsa_port_status must be 'A' or 'V', got ''"),
    (checksummed("RCRSA,5.0,A"), "RSA must have 4 fields"),
    (checksummed("ECHSC,45.0,M,,M"), "HSC.true must be 'T', got 'M'"),
    (checksummed("ECHSC,45.0,T,10.0,"), "HSC.magnetic must be 'M', got ''"),
    (checksummed("ECHSC,45.0,,,M"), "HSC.true must be 'T', got ''"),
    (checksummed("ECHSC,-45.0,T,,M"), "HSC.heading_true must be an unsigned number"),
])
def test_field_grammar_per_sentence(line, match):
    with pytest.raises(NmeaError, match=match):
        parse_sentence(line)


@pytest.mark.parametrize("line, value", [
    (checksummed("HCHDG,100.0,2.0,E,3.0,W"), 99.0),
    (checksummed("HCHDG,100.0,,,3.0,W"), 97.0),
    (checksummed("TIROT,-2.5,A"), -2.5 / 60),
    (checksummed("RCRSA,5.0,A,,"), -5.0),
    (checksummed("RCRSA,5.0,A,4.0,A"), -5.0),
    (checksummed("ECHSC,45.0,T,,M"), 45.0),
    (checksummed("U3HDT,10.0,T"), 10.0),
])
def test_well_formed_sentences_still_read(line, value):
    assert parse_sentence(line).value == pytest.approx(value * DEG)


def test_talkers_are_the_standards_and_the_options_check_them():
    assert {"AG", "HC", "HE", "HN", "II", "IN", "TI", "RC", "EC", "GP"} <= set(TALKERS)
    assert all(len(t) == 2 and t[0].isupper() and (t[1].isupper() or t[1].isdigit())
               for t in TALKERS)
    assert "P" not in {t[0] for t in TALKERS}  # P starts a proprietary sentence
    for bad in ("12", "__", "XX", "he"):
        with pytest.raises(ValueError, match="IEC 61162-1 talker"):
            parse_talkers(f"HE,{bad}", "--heading-talker")
        with pytest.raises(ValueError, match="IEC 61162-1 talker"):
            NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), talkers={"heading": [bad]})
    assert parse_talkers("HE,HN", "--heading-talker") == ("HE", "HN")


def test_proprietary_and_unknown_types_are_still_ignored_not_refused():
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=0.0)
    lines = [checksummed("PGRME,15.0,M,45.0,M,25.0,M"), checksummed("GPGLL,,,,,,V"),
             checksummed("AGIIQ,HDT")]
    assert pilot.feed_text("\r\n".join(lines), 0.0) == 3 and pilot.errors == 0
