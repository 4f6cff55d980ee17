"""Position and course over ground of the simulated ship: ``RMC``, ``GGA`` and ``VTG``.

The 1-DOF ship of eq 9 has no sway, so it moves over the ground along its heading at
its speed: the course over ground is the heading and the speed over ground the ship's
speed. Its position is dead-reckoned on a local flat earth about the start (north ``n``
and east ``e`` in m, ``lat = lat0 + n / R``, ``lon = lon0 + e / (R cos lat0)``, with the
mean earth radius ``R``): within 1e-6 relative of the great-circle distance over a
voyage of a few tens of km, far below the sentences' resolution (0.0001 minute, 0.19 m).

The fixes are those of a simulator and say so: ``RMC`` and ``VTG`` with mode indicator
``S`` (simulator mode, NMEA 0183 2.3 and later) and ``GGA`` with fix quality 8
(simulation mode), so that no receiver takes them for a satellite fix. gpsd 3.22 reads
them as a 3D fix marked simulated (``"status": 8, "mode": 3``, lat, lon, track, speed;
checked on loopback, docs/nmea.md).
"""

from __future__ import annotations

import datetime
import math

import numpy as np

from coursekeeper.nmea.sentences import fixed, format_sentence
from coursekeeper.units import KNOT, wrap_angle
from coursekeeper.validation import InputError, finite, in_range, non_negative

EARTH_RADIUS = 6_371_008.8
"""Mean earth radius, m (IUGG): the radius of the local flat-earth dead reckoning."""

DEFAULT_START = (math.radians(63.4400), math.radians(10.4000))
"""Start of the simulated voyage, rad (latitude, longitude): off Trondheim, where the
naval vessel's model was made (any position may be given)."""


def _angle_field(angle: float, degrees_digits: int) -> str:
    """``dddmm.mmmm`` of an angle's magnitude, rad (``degrees_digits`` digits of degrees)."""
    minutes_total = round(abs(math.degrees(angle)) * 60.0, 4)
    degrees, minutes = divmod(minutes_total, 60.0)
    return f"{int(degrees):0{degrees_digits}d}{minutes:07.4f}"


def latitude_fields(lat: float) -> list[str]:
    """``[ddmm.mmmm, N|S]`` of a latitude, rad.

    Parameters
    ----------
    lat : float
        Latitude, rad (north positive), within +-pi/2.
    """
    return [_angle_field(lat, 2), "N" if lat >= 0.0 else "S"]


def longitude_fields(lon: float) -> list[str]:
    """``[dddmm.mmmm, E|W]`` of a longitude, rad (wrapped into [-pi, pi)).

    Parameters
    ----------
    lon : float
        Longitude, rad (east positive).
    """
    lon = float(wrap_angle(lon))
    return [_angle_field(lon, 3), "E" if lon >= 0.0 else "W"]


def fix_sentences(lat: float, lon: float, sog: float, cog: float,
                  utc: datetime.datetime, *, talker: str = "GP") -> list[str]:
    """``RMC``, ``GGA`` and ``VTG`` of a simulated fix (mode ``S``, quality 8).

    Parameters
    ----------
    lat, lon : float
        Position, rad (north and east positive).
    sog : float
        Speed over ground, m/s (sent in knots, and km/h in ``VTG``).
    cog : float
        Course over ground, rad (true, clockwise from north; sent in ``[0, 360)`` deg).
    utc : datetime.datetime
        Time of the fix (UTC).
    talker : str, optional
        Talker identifier (default ``"GP"``).
    """
    lat = in_range("lat", lat, -0.5 * math.pi, 0.5 * math.pi)
    lon, sog, cog = finite("lon", lon), non_negative("sog", sog), finite("cog", cog)
    if not isinstance(utc, datetime.datetime):
        raise InputError(f"utc must be a datetime, got {utc!r}")
    hhmmss = utc.strftime("%H%M%S") + f".{utc.microsecond // 10000:02d}"
    course = math.degrees(cog) % 360.0
    course_text = fixed(0.0 if round(course, 1) >= 360.0 else course, 1)
    knots = fixed(sog / KNOT, 1)
    where = latitude_fields(lat) + longitude_fields(lon)
    return [
        format_sentence(talker, "RMC", [hhmmss, "A", *where, knots, course_text,
                                        utc.strftime("%d%m%y"), "", "", "S"]),
        # quality 8 (simulation); 8 satellites and HDOP 1.0 stand for "a good fix": a
        # receiver such as gpsd takes no fix from a GGA without them
        format_sentence(talker, "GGA", [hhmmss, *where, "8", "08", "1.0", "0.0", "M", "",
                                        "M", "", ""]),
        format_sentence(talker, "VTG", [course_text, "T", "", "M", knots, "N",
                                        fixed(sog * 3.6, 1), "K", "S"]),
    ]


class DeadReckoning:
    """Position of a ship moving along its heading, on a local flat earth (module docstring).

    Parameters
    ----------
    start : tuple of float
        ``(latitude, longitude)`` of the start, rad.
    """

    def __init__(self, start=DEFAULT_START):
        lat0, lon0 = (float(x) for x in start)
        self.lat0 = in_range("start latitude", lat0, -1.5, 1.5)  # rad: not at a pole
        self.lon0 = finite("start longitude", lon0)
        self.reset()

    def reset(self) -> None:
        """Back to the start."""
        self.north = 0.0
        """Distance north of the start, m."""
        self.east = 0.0
        """Distance east of the start, m."""

    def advance(self, psi0: float, psi1: float, speed: float, duration: float) -> None:
        """Move ``duration`` at ``speed`` while the heading turns from ``psi0`` to ``psi1``.

        The displacement of a steady turn (the chord of the arc: exact for a constant
        rate of turn over the step, the mean heading's direction and ``sinc`` of half the
        turn for its length).

        Parameters
        ----------
        psi0, psi1 : float
            Headings at the start and end of the step, rad.
        speed : float
            Speed through the water (and over the ground: no current), m/s.
        duration : float
            Step, s.
        """
        turn = float(wrap_angle(psi1 - psi0))
        mean = psi0 + 0.5 * turn
        length = speed * duration * float(np.sinc(turn / (2.0 * math.pi)))  # chord of the arc
        self.north += length * math.cos(mean)
        self.east += length * math.sin(mean)

    @property
    def position(self) -> tuple[float, float]:
        """``(latitude, longitude)`` now, rad."""
        return (self.lat0 + self.north / EARTH_RADIUS,
                self.lon0 + self.east / (EARTH_RADIUS * math.cos(self.lat0)))


__all__ = ["DEFAULT_START", "EARTH_RADIUS", "DeadReckoning", "fix_sentences", "latitude_fields",
           "longitude_fields"]
