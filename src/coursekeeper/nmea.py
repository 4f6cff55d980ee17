"""NMEA 0183 for the autopilot core: sensor sentences in, rudder orders out.

Parsing and checksums are `pynmea2`_'s; this module maps the sentences an
autopilot needs onto SI quantities and builds :class:`NmeaAutopilot`, which wraps
any :class:`~coursekeeper.autopilot.Autopilot` (its real-time
:meth:`~coursekeeper.autopilot.Autopilot.step`).

In (a checksum is required on every sentence):

======  ==========================================  =============================
HDT     heading, true (deg)                          heading ``psi`` (rad)
HDG     magnetic heading, deviation, variation       ``psi`` = magnetic + dev + var
ROT     rate of turn (deg/min, ``-`` = bow to port)  yaw rate ``r`` (rad/s)
RSA     starboard (or single) rudder sensor angle    rudder reached (rad)
HSC     heading steering command, true (deg)         setpoint ``psi_d`` (rad)
======  ==========================================  =============================

Out: ``ROR`` (rudder order status) with the same order for both rudders, status
``A``, or ``V`` with the rudder amidships when the autopilot is not steering; and
``ALR`` alarms (:meth:`NmeaAutopilot.alarm_sentences`): off heading (the heading
error beyond a set limit, the off-heading alarm of IMO MSC.64(67) Annex 3), heading
or rate-of-turn sensor lost, controller fault.

Signs. NMEA gives rudder angles and rates of turn positive when the bow turns
to starboard. In eq 9 a positive rudder angle turns the bow to port (``a3 < 0``),
so ``delta (rad) = -radians(RSA)`` and ``ROR = -degrees(delta)``; heading and
rate of turn share the package's sign (``psi`` clockwise from north,
``r = psi'``).

Other sentence types are ignored (:func:`parse_sentence` returns None). A
malformed sentence raises :class:`NmeaError` naming the sentence, the field and
the value.

.. _pynmea2: https://github.com/Knio/pynmea2
"""

from __future__ import annotations

import datetime
import math
from dataclasses import dataclass
from decimal import Decimal

import numpy as np
import pynmea2

from .autopilot import Autopilot
from .units import wrap_angle
from .validation import finite, positive

DEG = math.pi / 180.0
ROT_UNIT = DEG / 60.0
"""One degree per minute in rad/s (the unit of ROT)."""

QUANTITIES = ("heading", "yaw_rate", "rudder", "setpoint")


class ROR(pynmea2.TalkerSentence):
    """Rudder Order Status (NMEA 0183; not in pynmea2, declared here its way).

    Orders in degrees, ``-`` = bow turns to port; statuses ``A`` (valid) or ``V``;
    command source ``B`` (bridge), ``P``/``S`` (port/starboard wing), ``C`` (engine
    control room), ``E`` (engine side) or ``W`` (wing).
    """

    fields = (
        ("Starboard (or single) rudder order", "starboard", Decimal),
        ("Starboard status", "starboard_status"),
        ("Port rudder order", "port", Decimal),
        ("Port status", "port_status"),
        ("Command source location", "source"),
    )


class ALR(pynmea2.TalkerSentence):
    """Set Alarm State (NMEA 0183; not in pynmea2, declared here its way).

    Time of the last change (``hhmmss.ss`` UTC), alarm number, condition ``A``
    (threshold exceeded) or ``V`` (not), acknowledge state ``A`` or ``V``, text.
    """

    fields = (
        ("Time of alarm condition change, UTC", "timestamp"),
        ("Unique alarm number", "alarm_id"),
        ("Alarm condition", "condition"),
        ("Alarm acknowledge state", "acknowledged"),
        ("Alarm description text", "description"),
    )


ALARMS = {"off_heading": (1, "OFF HEADING"), "sensor": (2, "HEADING OR ROT SENSOR LOST"),
          "fault": (3, "AUTOPILOT CONTROLLER FAULT")}
"""Alarm names, their ``ALR`` numbers and texts."""


class NmeaError(ValueError):
    """A sentence that cannot be read (checksum, syntax, a field out of range)."""


@dataclass(frozen=True)
class Reading:
    """One quantity read from one sentence.

    Attributes
    ----------
    quantity : {'heading', 'yaw_rate', 'rudder', 'setpoint'}
    value : float or None
        SI value (rad or rad/s); None when the sentence marks it invalid or empty.
    sentence : str
        Sentence type it came from (``"HDT"`` ...).
    """

    quantity: str
    value: float | None
    sentence: str

    @property
    def valid(self) -> bool:
        """True if the sentence carried a usable value."""
        return self.value is not None


def _number(msg, field: str, low: float, high: float) -> float | None:
    raw = getattr(msg, field)
    if raw is None or (isinstance(raw, str) and raw.strip() == ""):
        return None
    try:
        value = float(raw)
    except (TypeError, ValueError):
        raise NmeaError(f"{msg.sentence_type}.{field} must be a number, got {raw!r}") from None
    if not (math.isfinite(value) and low <= value <= high):
        raise NmeaError(f"{msg.sentence_type}.{field} must lie in [{low}, {high}], got {raw!r}")
    return value


def _signed(msg, value_field: str, dir_field: str, limit: float) -> float | None:
    """A deviation or variation with its E/W letter, east positive, deg."""
    value = _number(msg, value_field, 0.0, limit)
    if value is None:
        return None
    direction = (getattr(msg, dir_field) or "").upper()
    if direction not in ("E", "W"):
        raise NmeaError(f"{msg.sentence_type}.{dir_field} must be 'E' or 'W', got {direction!r}")
    return value if direction == "E" else -value


def _valid(msg, field: str) -> bool:
    status = (getattr(msg, field) or "").upper()
    if status not in ("A", "V"):
        raise NmeaError(f"{msg.sentence_type}.{field} must be 'A' or 'V', got {status!r}")
    return status == "A"


def parse_sentence(line: str) -> Reading | None:
    """Read one NMEA 0183 sentence (with its checksum).

    Parameters
    ----------
    line : str
        One sentence, e.g. ``"$HEHDT,274.07,T*19"`` (surrounding whitespace ignored).

    Returns
    -------
    Reading or None
        The quantity it carries, in SI; None for a sentence type the autopilot
        does not use (including ``ROR``, which it sends).

    Raises
    ------
    NmeaError
        Bad checksum or syntax, a non-numeric or out-of-range field.
    """
    text = line.strip()
    try:
        msg = pynmea2.parse(text, check=True)
    except pynmea2.SentenceTypeError:
        return None
    except (pynmea2.ChecksumError, pynmea2.ParseError) as exc:
        raise NmeaError(f"bad NMEA sentence {text!r}: {exc.args[0]}") from None
    kind = getattr(msg, "sentence_type", "")
    if kind == "HDT":
        value = _number(msg, "heading", 0.0, 360.0)
        return Reading("heading", None if value is None else value * DEG, kind)
    if kind == "HDG":
        magnetic = _number(msg, "heading", 0.0, 360.0)
        deviation = _signed(msg, "deviation", "dev_dir", 180.0)
        variation = _signed(msg, "variation", "var_dir", 180.0)
        if magnetic is None or variation is None:  # no true heading without the variation
            return Reading("heading", None, kind)
        true = magnetic + (deviation or 0.0) + variation
        return Reading("heading", (true % 360.0) * DEG, kind)
    if kind == "ROT":
        value = _number(msg, "rate_of_turn", -1e5, 1e5)
        ok = _valid(msg, "status")
        return Reading("yaw_rate", value * ROT_UNIT if ok and value is not None else None, kind)
    if kind == "RSA":
        value = _number(msg, "rsa_starboard", -90.0, 90.0)
        ok = _valid(msg, "rsa_starboard_status")
        return Reading("rudder", -value * DEG if ok and value is not None else None, kind)
    if kind == "HSC":
        value = _number(msg, "heading_true", 0.0, 360.0)
        return Reading("setpoint", None if value is None else value * DEG, kind)
    return None


def format_sentence(talker: str, kind: str, fields) -> str:
    """One sentence with its checksum, e.g. ``format_sentence("HE", "HDT", ["274.07", "T"])``."""
    return str(pynmea2.TalkerSentence.sentence_types[kind](talker, kind, [str(f) for f in fields]))


def rudder_order_sentence(order: float | None, *, talker: str = "AG", source: str = "B") -> str:
    """``ROR`` for a rudder order (rad, eq-9 sign), or amidships with status ``V`` for None."""
    if order is None:
        return format_sentence(talker, "ROR", ["0.0", "V", "0.0", "V", source])
    value = f"{-order / DEG:.2f}"
    return format_sentence(talker, "ROR", [value, "A", value, "A", source])


class NmeaAutopilot:
    """An autopilot that reads NMEA sentences and writes rudder orders.

    Feed it every sentence as it arrives (:meth:`feed`, with the receive time);
    ask it for the rudder order at the control instants (:meth:`order` or
    :meth:`sentence`). It steers only with a fresh, valid heading and rate of turn:
    if either is missing, invalid or older than ``timeout``, the order is None
    (amidships, ``ROR`` status ``V``), the controller is reset, and it re-engages
    from its initial state once both are back. The setpoint is the latest ``HSC``,
    else the one given, else the first valid heading (heading hold on engage).

    Parameters
    ----------
    autopilot : Autopilot
        The control law (any kind; its state is private to this object).
    max_angle : float
        Rudder limit, rad: orders are saturated to it (35 deg).
    setpoint : float, optional
        Heading setpoint, rad.
    timeout : float
        Age beyond which a heading or rate of turn is stale, s.
    talker : str
        Talker identifier of the sentences written (``"AG"``, autopilot general).
    source : str
        ``ROR`` command source location (``"B"``, bridge).
    off_heading_limit : float
        Heading error beyond which the off-heading alarm is raised, rad (10 deg).
    """

    def __init__(self, autopilot: Autopilot, *, max_angle: float = np.deg2rad(35.0),
                 setpoint: float | None = None, timeout: float = 1.0, talker: str = "AG",
                 source: str = "B", off_heading_limit: float = np.deg2rad(10.0)):
        if not isinstance(autopilot, Autopilot):
            raise ValueError(f"autopilot must be an Autopilot, got {autopilot!r}")
        if not (isinstance(talker, str) and len(talker) == 2 and talker.isalpha()):
            raise ValueError(f"talker must be two letters, got {talker!r}")
        if source not in ("B", "P", "S", "C", "E", "W"):
            raise ValueError(f"source must be one of B, P, S, C, E, W, got {source!r}")
        self.autopilot = autopilot
        self.max_angle = positive("max_angle", max_angle)
        self.timeout = positive("timeout", timeout)
        self.off_heading_limit = positive("off_heading_limit", off_heading_limit)
        self.talker, self.source = talker, source
        self._given_setpoint = None if setpoint is None else finite("setpoint", setpoint)
        self.reset()

    def reset(self) -> None:
        """Forget every reading and the controller's memory."""
        self.autopilot.reset()
        self._latest = {q: (None, -math.inf) for q in QUANTITIES}  # value, receive time
        self.setpoint = self._given_setpoint
        self.engaged = False
        self._status = "no heading"
        self._alarm_since = {name: None for name in ALARMS}  # t the condition last changed
        self._alarm_state = {name: False for name in ALARMS}
        self.errors = 0
        """Count of sentences refused (:class:`NmeaError`) by :meth:`feed_text`."""

    def feed(self, line: str, t: float) -> Reading | None:
        """Read one sentence received at time ``t`` (s); returns what it carried.

        Raises
        ------
        NmeaError
            For a malformed sentence (the readings held are unchanged).
        """
        t = finite("t", t)
        reading = parse_sentence(line)
        if reading is None:
            return None
        self._latest[reading.quantity] = (reading.value, t)
        if reading.quantity == "setpoint" and reading.valid:
            self.setpoint = reading.value
        return reading

    def feed_text(self, text: str, t: float) -> int:
        """Feed every line of ``text`` (a datagram); malformed lines are counted in
        :attr:`errors` and skipped. Returns the number of lines read."""
        count = 0
        for line in text.splitlines():
            if not line.strip():
                continue
            try:
                self.feed(line, t)
                count += 1
            except NmeaError:
                self.errors += 1
        return count

    def _fresh(self, quantity: str, t: float) -> float | None:
        value, when = self._latest[quantity]
        return value if value is not None and 0.0 <= t - when <= self.timeout else None

    @property
    def status(self) -> str:
        """``"steering"``, or why not (``"no heading"``, ``"no rate of turn"``,
        ``"controller fault"``: the law returned a non-finite order)."""
        return self._status

    def order(self, t: float) -> float | None:
        """Rudder order at time ``t`` (s), rad (eq-9 sign, saturated); None if not steering."""
        t = finite("t", t)
        psi, r = self._fresh("heading", t), self._fresh("yaw_rate", t)
        if psi is None or r is None:
            self._status = "no heading" if psi is None else "no rate of turn"
            if self.engaged:
                self.autopilot.reset()
                self.engaged = False
            return None
        if self.setpoint is None:
            self.setpoint = psi  # heading hold on engage
        self.engaged = True
        self._status = "steering"
        rudder = self._fresh("rudder", t)
        cmd = self.autopilot.step(t, psi, r, self.setpoint, delta_applied=rudder)
        if not math.isfinite(cmd):  # never send a non-number to the steering gear
            self._status = "controller fault"
            self.autopilot.reset()
            self.engaged = False
            return None
        return float(np.clip(cmd, -self.max_angle, self.max_angle))

    def alarms(self, t: float) -> dict:
        """Alarm conditions at time ``t`` (s): ``{"off_heading", "sensor", "fault"}`` to bool.

        Off heading: a fresh heading more than ``off_heading_limit`` from the
        setpoint. Sensor: no fresh, valid heading or rate of turn. Fault: the
        control law returned a non-finite order (until it steers again).
        """
        e = self.heading_error(t)
        state = {"off_heading": e is not None and abs(e) > self.off_heading_limit,
                 "sensor": self._fresh("heading", t) is None or self._fresh("yaw_rate", t) is None,
                 "fault": self._status == "controller fault"}
        for name, on in state.items():
            if on != self._alarm_state[name] or self._alarm_since[name] is None:
                self._alarm_state[name], self._alarm_since[name] = on, t
        return state

    def alarm_sentences(self, t: float, utc=None) -> list[str]:
        """``ALR`` sentences of every alarm at time ``t`` (s), raised (``A``) or clear (``V``).

        Parameters
        ----------
        t : float
            Time, s (the clock of :meth:`feed`).
        utc : datetime.datetime, optional
            Wall-clock time stamped on the sentences (default: now, UTC).
        """
        state = self.alarms(t)
        now = utc or datetime.datetime.now(datetime.UTC)
        lines = []
        for name, on in state.items():
            number, text = ALARMS[name]
            changed = now - datetime.timedelta(seconds=max(t - self._alarm_since[name], 0.0))
            stamp = changed.strftime("%H%M%S.") + f"{changed.microsecond // 10000:02d}"
            lines.append(format_sentence(self.talker, "ALR", [stamp, f"{number:03d}",
                                                              "A" if on else "V", "V", text]))
        return lines

    def sentence(self, t: float) -> str:
        """The ``ROR`` sentence of :meth:`order` at time ``t`` (s)."""
        return self.sentence_for(self.order(t))

    def sentence_for(self, order: float | None) -> str:
        """The ``ROR`` sentence of an order (rad; None: amidships, status ``V``)."""
        return rudder_order_sentence(order, talker=self.talker, source=self.source)

    def heading_error(self, t: float) -> float | None:
        """Wrapped heading error now, rad (None without a fresh heading or setpoint)."""
        psi = self._fresh("heading", t)
        if psi is None or self.setpoint is None:
            return None
        return float(wrap_angle(psi - self.setpoint))


def ship_sentences(psi: float, r: float, rudder: float, *, talker: str = "II") -> list[str]:
    """``HDT``, ``ROT`` and ``RSA`` sentences of a ship state (rad, rad/s, rad, eq-9 sign)."""
    heading = (psi / DEG) % 360.0
    return [
        format_sentence(talker, "HDT", [f"{heading:.3f}", "T"]),
        format_sentence(talker, "ROT", [f"{r / ROT_UNIT:.3f}", "A"]),
        format_sentence(talker, "RSA", [f"{-rudder / DEG:.2f}", "A", "", ""]),
    ]


def parse_rudder_order(line: str) -> float | None:
    """The starboard (or single) order of a ``ROR`` sentence, rad (eq-9 sign); None if
    its status is ``V``.

    Raises
    ------
    NmeaError
        Not a valid ``ROR`` sentence.
    """
    text = line.strip()
    try:
        msg = pynmea2.parse(text, check=True)
    except (pynmea2.ChecksumError, pynmea2.ParseError, pynmea2.SentenceTypeError) as exc:
        raise NmeaError(f"bad NMEA sentence {text!r}: {exc.args[0]}") from None
    if getattr(msg, "sentence_type", "") != "ROR":
        raise NmeaError(f"expected a ROR sentence, got {text!r}")
    if not _valid(msg, "starboard_status"):
        return None
    value = _number(msg, "starboard", -90.0, 90.0)
    return None if value is None else -value * DEG


__all__ = ["NmeaAutopilot", "NmeaError", "Reading", "format_sentence", "parse_rudder_order",
           "parse_sentence", "rudder_order_sentence", "ship_sentences"]
