"""Status lines of the real-time commands: the rudder's side in words beside the number
on the wire, and the fail-safe state after a sensor loss (issue 14)."""

import re

import numpy as np
import pytest

pytest.importorskip("pynmea2")

from coursekeeper.autopilots.pid import PIDAutopilot  # noqa: E402
from coursekeeper.engine.stepper import HeldRudderShip  # noqa: E402
from coursekeeper.nmea.autopilot import NmeaAutopilot  # noqa: E402
from coursekeeper.nmea.sentences import rudder_order_sentence, ship_sentences  # noqa: E402
from coursekeeper.nmea.simulated_ship import NmeaShip  # noqa: E402
from coursekeeper.nmea.status_lines import (  # noqa: E402
    SIGN_CONVENTION,
    autopilot_status,
    rudder_text,
    ship_status,
)
from coursekeeper.ship.vessel import NAVAL_VESSEL  # noqa: E402

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180


def wire_rsa(rudder):
    rsa = ship_sentences(0.0, 0.0, rudder)[2]
    assert rsa.startswith("$IIRSA")
    return rsa.split(",")[1]


@pytest.mark.parametrize("deg, side", [(35.0, "port"), (-35.0, "starboard"),
                                       (4.25, "port"), (-0.5, "starboard")])
def test_rudder_text_names_the_side_and_carries_the_wire_number(deg, side):
    text = rudder_text(deg * DEG)
    assert text == f"{abs(deg):.1f} deg to {side} (RSA {wire_rsa(deg * DEG)})"
    # eq 9: positive turns the bow to port; NMEA: positive to starboard
    assert float(wire_rsa(deg * DEG)) == pytest.approx(-deg)


def test_amidships_and_no_order():
    assert rudder_text(0.0) == "amidships (RSA 0.00)"
    assert rudder_text(-1e-6) == "amidships (RSA 0.00)"  # never "-0.00"
    assert rudder_text(None, "ROR") == "amidships (ROR V)"
    assert "starboard" in SIGN_CONVENTION and "port" in SIGN_CONVENTION


def test_ship_status_agrees_with_its_sentences():
    ship = NmeaShip(HeldRudderShip(MODEL, None, dt=0.05, psi0=10 * DEG), order_timeout=20.0)
    ror = rudder_order_sentence(35 * DEG)  # eq 9: +35 deg, bow to port
    assert ror.startswith("$AGROR,-35.00,A")
    ship.obey(ror)
    ship.advance(10.0)  # the steering gear reaches the stop (the watchdog's 20 s not out)
    line = ship_status(ship)
    rsa = next(s for s in ship.sentences() if s[3:6] == "RSA").split(",")[1]
    assert f"(RSA {rsa})" in line and float(rsa) < -30
    assert re.search(r"rudder 3\d\.\d deg to port", line)
    assert "order 35.0 deg to port (ROR -35.00)" in line


def test_after_a_sensor_loss_the_status_says_amidships_and_alarm():
    pilot = NmeaAutopilot(PIDAutopilot(), timeout=1.0, design=MODEL)
    pilot.feed_text("\n".join(ship_sentences(20 * DEG, 0.0, 0.0)), 0.0)
    pilot.setpoint = 10 * DEG
    order = pilot.order(0.0)
    line = autopilot_status(pilot, 0.0)
    assert line.startswith("steering: heading error +10.00 deg, order ")
    # 10 deg to starboard of the setpoint: the bow must turn to port, so must the rudder
    assert rudder_text(order, "ROR") in line and "to port (ROR -" in line
    assert line.endswith("; no alarm")  # 10 deg off: not beyond the off-heading limit
    # sensors silent for longer than the timeout: the autopilot lets go of the rudder
    assert pilot.order(3.0) is None
    line = autopilot_status(pilot, 3.0)
    assert line.startswith("not steering (no heading): rudder order amidships (ROR V)")
    assert "ALARM HEADING OR ROT SENSOR LOST" in line
    assert ",V," in pilot.sentence_for(pilot.last_order)  # what goes on the wire agrees


def free_ports(n):
    import socket

    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


@pytest.mark.slow
def test_the_commands_print_the_convention_and_the_fail_safe_state(capsys):
    """shipsim for 2 s, autopilot for 5 s: it steers, then says it let go of the rudder."""
    import threading

    from coursekeeper.apps.cli import main

    ap_port, ship_port = free_ports(2)
    codes = {}
    ship = threading.Thread(target=lambda: codes.setdefault("ship", main(
        ["shipsim", "--listen", f"127.0.0.1:{ship_port}", "--send", f"127.0.0.1:{ap_port}",
         "--duration", "2", "--hs", "0"])))
    ship.start()
    codes["autopilot"] = main(["autopilot", "--listen", f"127.0.0.1:{ap_port}", "--send",
                               f"127.0.0.1:{ship_port}", "--duration", "5", "--setpoint", "0",
                               "--timeout", "0.5"])
    ship.join()
    assert codes == {"ship": 0, "autopilot": 0}
    err = capsys.readouterr().err.splitlines()
    assert sum(SIGN_CONVENTION in line for line in err) == 2  # each command states it
    ship_lines = [x for x in err if "heading" in x and "rudder" in x and "(RSA" in x]
    assert ship_lines and all(re.search(r"rudder (amidships|\d+\.\d deg to (port|starboard))"
                                        r" \(RSA -?\d+\.\d\d\)", x) for x in ship_lines)
    pilot = [x for x in err if x.split("] ", 1)[-1].startswith(("steering", "not steering"))]
    assert any(x.split("] ", 1)[1].startswith("steering: heading error +") for x in pilot)
    last = pilot[-1].split("] ", 1)[1]
    assert last.startswith("not steering (no heading): rudder order amidships (ROR V)")
    assert "ALARM HEADING OR ROT SENSOR LOST" in last
