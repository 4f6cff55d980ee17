"""The simulated ship's position sentences (issue 23: gpsd got no fix from shipsim)."""

import datetime
import math

import numpy as np
import pytest

pynmea2 = pytest.importorskip("pynmea2")

from coursekeeper.engine.stepper import HeldRudderShip  # noqa: E402
from coursekeeper.nmea.position import (  # noqa: E402
    EARTH_RADIUS,
    DeadReckoning,
    fix_sentences,
    latitude_fields,
    longitude_fields,
)
from coursekeeper.nmea.simulated_ship import NmeaShip  # noqa: E402
from coursekeeper.ship.vessel import NAVAL_VESSEL  # noqa: E402
from coursekeeper.units import KNOT  # noqa: E402

UTC = datetime.datetime(2026, 12, 21, 9, 5, 7, 250000, tzinfo=datetime.UTC)


def test_fields_and_sentences_read_back_by_pynmea2():
    lat, lon = math.radians(-33.5), math.radians(-70.75)
    assert latitude_fields(lat) == ["3330.0000", "S"]
    assert longitude_fields(lon) == ["07045.0000", "W"]
    rmc, gga, vtg = (pynmea2.parse(s) for s in fix_sentences(lat, lon, 7.5 * KNOT,
                                                             math.radians(359.97), UTC))
    assert rmc.latitude == pytest.approx(-33.5) and rmc.longitude == pytest.approx(-70.75)
    assert rmc.spd_over_grnd == 7.5 and rmc.true_course == 0.0  # 359.97 rounds to 0.0
    assert rmc.datestamp == UTC.date() and rmc.timestamp.second == 7 and rmc.status == "A"
    assert rmc.mode_indicator == "S"  # a simulator says so: no receiver takes it for GNSS
    assert gga.gps_qual == 8 and gga.latitude == pytest.approx(-33.5)  # 8: simulation mode
    assert gga.num_sats == "08" and gga.horizontal_dil == "1.0"  # gpsd needs them for a fix
    assert float(vtg.spd_over_grnd_kmph) == pytest.approx(7.5 * KNOT * 3.6, abs=0.05)
    assert vtg.faa_mode == "S"
    with pytest.raises(ValueError, match="lat"):
        fix_sentences(2.0, 0.0, 1.0, 0.0, UTC)
    with pytest.raises(ValueError, match="sog"):
        fix_sentences(0.0, 0.0, -1.0, 0.0, UTC)


def test_dead_reckoning_of_a_steady_turn_is_the_circle():
    """A constant rate of turn in many steps: the position is on the turning circle of
    radius U / r (the chord rule is exact for a steady turn), and a straight run east
    moves the longitude by the flat-earth formula."""
    track = DeadReckoning((0.0, 0.0))
    u, r, dt = 7.7, math.radians(1.0), 0.1
    psi = 0.0
    for _ in range(900):  # 90 s at 1 deg/s: a quarter circle
        track.advance(psi, psi + r * dt, u, dt)
        psi += r * dt
    radius = u / r
    np.testing.assert_allclose([track.north, track.east], [radius, radius], rtol=1e-12)
    east = DeadReckoning((math.radians(60.0), 0.0))
    east.advance(math.pi / 2, math.pi / 2, 10.0, 100.0)  # 1 km east at 60 deg north
    lat, lon = east.position
    assert lat == pytest.approx(math.radians(60.0))
    assert lon == pytest.approx(1000.0 / (EARTH_RADIUS * 0.5), rel=1e-12)


def test_the_ship_sends_a_fix_once_a_second_along_its_heading():
    model = NAVAL_VESSEL.steering_model()
    ship = NmeaShip(HeldRudderShip(model, None, dt=0.05, psi0=math.radians(90.0)),
                    speed=NAVAL_VESSEL.speed, start=(0.0, 0.0))
    kinds = []
    for _ in range(40):  # 4 s at 10 Hz, heading east, rudder amidships
        kinds.append([s[3:6] for s in ship.sentences(utc=UTC)])
        ship.advance(0.1)
    fixes = [k for k in kinds if "RMC" in k]
    assert len(fixes) == 4 and fixes[0] == ["HDT", "ROT", "RSA", "RMC", "GGA", "VTG"]
    rmc = pynmea2.parse(ship.sentences(utc=UTC)[3]) if "RMC" in kinds[0] else None
    lat, lon = ship.track.position
    assert lat == pytest.approx(0.0, abs=1e-12)  # due east: no latitude change
    assert lon * EARTH_RADIUS == pytest.approx(4.0 * NAVAL_VESSEL.speed, rel=1e-9)
    assert rmc is not None and rmc.true_course == 90.0
    assert NmeaShip(HeldRudderShip(model, None, dt=0.05)).sentences()[-1][3:6] == "RSA"
