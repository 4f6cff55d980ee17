"""NMEA 0183 for the autopilot core: sensor sentences in, rudder orders out.

Parsing and checksums are `pynmea2`_'s; this module maps the sentences an
autopilot needs onto SI quantities and builds :class:`NmeaAutopilot`, which wraps
any :class:`~coursekeeper.autopilots.base.Autopilot` (its real-time
:meth:`~coursekeeper.autopilots.base.Autopilot.step`).

In (a checksum is required on every sentence):

======  ===========================================  ==============================
HDT     heading, true (deg)                          heading ``psi`` (rad)
HDG     magnetic heading, deviation, variation       ``psi`` = magnetic + dev + var
ROT     rate of turn (deg/min, ``-`` = bow to port)  yaw rate ``r`` (rad/s)
RSA     starboard (or single) rudder sensor angle    rudder reached (rad)
HSC     heading steering command, true (deg)         setpoint ``psi_d`` (rad)
======  ===========================================  ==============================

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

Other sentence types, queries and proprietary sentences are ignored
(:func:`parse_sentence` returns None). A malformed sentence raises
:class:`NmeaError` naming the sentence, the field and the value; so does anything
outside NMEA 0183's frame, checked before `pynmea2`_ sees the line (its regular
expression takes quadratic time on long lines): at most :data:`MAX_LENGTH` (82)
characters from ``$`` or ``!`` to the ``*hh`` checksum, printable ASCII only.
Numbers must be in NMEA's decimal form (``-12.5``, ``.5``): Python's ``float``
would also take ``1_0``, ``nan``, ``inf`` and ``1e3``.

.. _pynmea2: https://github.com/Knio/pynmea2
"""

from __future__ import annotations

import datetime
import math
import re
from collections import deque
from dataclasses import dataclass
from decimal import Decimal

import numpy as np
import pynmea2

from coursekeeper.autopilots.base import Autopilot
from coursekeeper.autopilots.reference_model import HeadingReference
from coursekeeper.autopilots.wave_filter import WaveFilter, WaveFilteredAutopilot
from coursekeeper.nmea.innovation import MODEL_ALARM, InnovationSettings, InnovationTest
from coursekeeper.nmea.sources import ALARMS as SOURCE_ALARMS
from coursekeeper.nmea.sources import SourceSelector, TagBlockError, split_tag_block
from coursekeeper.nmea.talkers import TALKERS
from coursekeeper.ship.steering import SteeringModel
from coursekeeper.units import wrap_angle
from coursekeeper.validation import InputError, finite, positive

DEG = math.pi / 180.0
ROT_UNIT = DEG / 60.0
"""One degree per minute in rad/s (the unit of ROT)."""

QUANTITIES = ("heading", "yaw_rate", "rudder", "setpoint")

MAX_LENGTH = 82
"""Longest sentence of NMEA 0183, characters from ``$`` or ``!`` to the checksum
(CR LF excluded)."""

_FRAME = re.compile(r"[$!][ -~]*\*[0-9A-F]{2}")  # start, printable body, *hh
_UNSIGNED = re.compile(r"[0-9]+(?:\.[0-9]+)?")  # x.x of IEC 61162-1: 12, 12.5, 0.25
_SIGNED = re.compile(r"-?[0-9]+(?:\.[0-9]+)?")  # with a leading '-' where the field is signed
_ADDRESS = re.compile(r"[A-Z0-9]{2}[A-Z]{3}")  # talker, sentence formatter
RESERVED = "$!*\\^~"
"""Reserved characters of IEC 61162-1 that may not appear inside a sentence's fields
(``$``/``!`` start it, ``*`` ends it, ``\\`` delimits tag blocks, ``^`` escapes,
``~`` is reserved); ``,`` is the field delimiter."""


class ROR(pynmea2.TalkerSentence):
    """Rudder Order Status (NMEA 0183; not in pynmea2, declared here its way).

    Orders in degrees, ``-`` = bow turns to port; statuses ``A`` (valid) or ``V``;
    command source ``B`` (bridge), ``P``/``S`` (port/starboard wing), ``C`` (engine
    control room), ``E`` (engine side) or ``W`` (wing).

    Parameters
    ----------
    talker : str
        Talker identifier, two capital letters (``"AG"`` ...).
    sentence_type : str
        Sentence type, ``"ROR"``.
    data : list of str
        The fields, in the order of :attr:`fields`.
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

    Parameters
    ----------
    talker : str
        Talker identifier, two capital letters (``"AG"`` ...).
    sentence_type : str
        Sentence type, ``"ALR"``.
    data : list of str
        The fields, in the order of :attr:`fields`.
    """

    fields = (
        ("Time of alarm condition change, UTC", "timestamp"),
        ("Unique alarm number", "alarm_id"),
        ("Alarm condition", "condition"),
        ("Alarm acknowledge state", "acknowledged"),
        ("Alarm description text", "description"),
    )


ALARMS = {"off_heading": (1, "OFF HEADING"), "sensor": (2, "HEADING OR ROT SENSOR LOST"),
          "fault": (3, "AUTOPILOT CONTROLLER FAULT"), "hsc": (4, "SETPOINT CHANGED BY HSC"),
          "steering": (5, "STEERING FAILURE - RUDDER DISAGREES WITH ORDER"),
          "model": MODEL_ALARM, **{f"{q}_source": a for q, a in SOURCE_ALARMS.items()}}
"""Alarm names, their ``ALR`` numbers and texts."""

FALLBACK_MAX_RATE = 10.0 * DEG
"""Bound on the rate of turn read, rad/s, when the control law has no design model."""


class NmeaError(InputError):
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
    talker : str
        Talker identifier of the sentence (``"HE"`` ...).
    """

    quantity: str
    value: float | None
    sentence: str
    talker: str = ""

    @property
    def valid(self) -> bool:
        """True if the sentence carried a usable value."""
        return self.value is not None


def _show(text: str) -> str:
    """A line for an error message: at most 40 characters of it."""
    return repr(text) if len(text) <= 40 else repr(text[:40]) + f"... ({len(text)} characters)"


def _raw(msg, field: str) -> str:
    """The field as sent (pynmea2's typed attributes would convert it with ``float``)."""
    i = type(msg).name_to_idx[field]
    return msg.data[i] if i < len(msg.data) else ""


def _number(msg, field: str, low: float, high: float, *, below: bool = False) -> float | None:
    """A decimal field in ``[low, high]`` (``[low, high)`` if ``below``), None if empty;
    a ``-`` sign only if ``low < 0`` (a signed field)."""
    raw = _raw(msg, field)
    if raw == "":
        return None
    if not (_SIGNED if low < 0.0 else _UNSIGNED).fullmatch(raw):
        kind = "a number (12, 12.5, -3.0)" if low < 0.0 else "an unsigned number (12, 12.5)"
        raise NmeaError(f"{msg.sentence_type}.{field} must be {kind}, got {raw!r}")
    value = float(raw)
    if not (low <= value <= high) or (below and value == high):
        bracket = ")" if below else "]"
        raise NmeaError(f"{msg.sentence_type}.{field} must lie in [{low}, {high}{bracket}, "
                        f"got {raw!r}")
    return value


def _signed(msg, value_field: str, dir_field: str, limit: float) -> float | None:
    """A deviation or variation with its E/W letter, east positive, deg."""
    value = _number(msg, value_field, 0.0, limit)
    direction = _raw(msg, dir_field)
    if value is None:
        if direction != "":
            raise NmeaError(f"{msg.sentence_type}.{dir_field} must be empty with no "
                            f"{value_field}, got {direction!r}")
        return None
    if direction not in ("E", "W"):
        raise NmeaError(f"{msg.sentence_type}.{dir_field} must be 'E' or 'W', got {direction!r}")
    return value if direction == "E" else -value


def _valid(msg, field: str) -> bool:
    status = _raw(msg, field)
    if status not in ("A", "V"):
        raise NmeaError(f"{msg.sentence_type}.{field} must be 'A' or 'V', got {status!r}")
    return status == "A"


def _message(line: str):
    """The pynmea2 sentence of a line, after the frame checks; None for an unknown type.

    Raises
    ------
    NmeaError
        Longer than :data:`MAX_LENGTH`, not printable ASCII, no ``$``/``!`` start or
        ``*hh`` end, bad checksum, or anything pynmea2 cannot parse.
    """
    text = line.strip()
    # Before pynmea2: its regular expression backtracks quadratically on long lines
    # (1.7 s for 12 KB), and a line beyond 82 characters is not NMEA 0183 anyway.
    if len(text) > MAX_LENGTH:
        raise NmeaError(f"sentence longer than {MAX_LENGTH} characters: {_show(text)}")
    if not (text.isascii() and text.isprintable()):
        raise NmeaError(f"sentence must be printable ASCII, got {_show(text)}")
    if not _FRAME.fullmatch(text):
        raise NmeaError(f"sentence must run from '$' or '!' to a '*hh' checksum (upper-case "
                        f"hex), got {_show(text)}")
    _check_strict(text)
    try:
        return pynmea2.parse(text, check=True)
    except pynmea2.SentenceTypeError:
        return None
    except (pynmea2.ChecksumError, pynmea2.ParseError) as exc:
        raise NmeaError(f"bad NMEA sentence {_show(text)}: {exc.args[0]}") from None
    except Exception as exc:  # pynmea2 itself fails on some input (IndexError on '$PASH*0A')
        raise NmeaError(f"unreadable NMEA sentence {_show(text)} "
                        f"({type(exc).__name__} in pynmea2)") from None


def _check_strict(text: str) -> None:
    """IEC 61162-1's frame inside the ``$``...``*hh``: no reserved character in it, upper
    case only, an address of a talker from :data:`~coursekeeper.nmea.talkers.TALKERS`
    and a three-letter formatter (or ``P`` and a proprietary code)."""
    body = text[1:-3]
    reserved = next((c for c in body if c in RESERVED), None)
    if reserved is not None:
        raise NmeaError(f"reserved character {reserved!r} inside the sentence (only its first "
                        f"character may be '$' or '!'): {_show(text)}")
    if any("a" <= c <= "z" for c in body):
        raise NmeaError(f"sentence must be upper case, got {_show(text)}")
    address = body.partition(",")[0]
    if address.startswith("P"):
        return  # proprietary: ignored unless pynmea2 knows it
    if not _ADDRESS.fullmatch(address):
        raise NmeaError(f"address field must be a talker and a sentence type (e.g. HEHDT), "
                        f"got {address!r}")
    if address[:2] not in TALKERS:
        raise NmeaError(f"talker {address[:2]!r} is not an IEC 61162-1 talker identifier "
                        f"(e.g. HE, II, TI): {_show(text)}")


def _fields(msg, count: int) -> None:
    """Exactly ``count`` fields, as the sentence is defined."""
    if len(msg.data) != count:
        raise NmeaError(f"{msg.sentence_type} must have {count} fields, got {len(msg.data)}")


def _unit(msg, index: int, unit: str, name: str) -> None:
    """The unit field ``index`` is exactly ``unit``; of a null value (the field before it
    empty, no data) it may be null too, as the other pairs of null fields."""
    got = msg.data[index]
    if got != unit and not (got == "" and msg.data[index - 1] == ""):
        raise NmeaError(f"{msg.sentence_type}.{name} must be {unit!r}, got {got!r}")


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
        does not use (including ``ROR``, which it sends, queries and proprietary
        sentences).

    Raises
    ------
    NmeaError
        Outside the frame (length, characters, checksum), bad syntax, a field not
        in decimal form or out of range (headings in ``[0, 360)`` deg).
    """
    msg = _message(line)
    if not isinstance(msg, pynmea2.TalkerSentence):  # queries, proprietary sentences
        return None
    kind, talker = msg.sentence_type, msg.talker
    if kind == "HDT":
        _fields(msg, 2)
        _unit(msg, 1, "T", "unit")
        value = _number(msg, "heading", 0.0, 360.0, below=True)
        return Reading("heading", None if value is None else value * DEG, kind, talker)
    if kind == "HDG":
        _fields(msg, 5)
        magnetic = _number(msg, "heading", 0.0, 360.0, below=True)
        deviation = _signed(msg, "deviation", "dev_dir", 180.0)
        variation = _signed(msg, "variation", "var_dir", 180.0)
        if magnetic is None or variation is None:  # no true heading without the variation
            return Reading("heading", None, kind, talker)
        true = (magnetic + (deviation or 0.0) + variation) % 360.0
        return Reading("heading", (0.0 if true == 360.0 else true) * DEG, kind, talker)
    if kind == "ROT":
        _fields(msg, 2)
        value = _number(msg, "rate_of_turn", -1e5, 1e5)
        ok = _valid(msg, "status")
        return Reading("yaw_rate", value * ROT_UNIT if ok and value is not None else None,
                       kind, talker)
    if kind == "RSA":
        _fields(msg, 4)
        value = _number(msg, "rsa_starboard", -90.0, 90.0)
        ok = _valid(msg, "rsa_starboard_status")
        _number(msg, "rsa_port", -90.0, 90.0)  # not used, but checked
        if _raw(msg, "rsa_port") != "" or _raw(msg, "rsa_port_status") != "":
            _valid(msg, "rsa_port_status")
        return Reading("rudder", -value * DEG if ok and value is not None else None, kind,
                       talker)
    if kind == "HSC":
        _fields(msg, 4)
        _unit(msg, 1, "T", "true")
        _unit(msg, 3, "M", "magnetic")
        _number(msg, "heading_magnetic", 0.0, 360.0, below=True)  # not used, but checked
        value = _number(msg, "heading_true", 0.0, 360.0, below=True)
        return Reading("setpoint", None if value is None else value * DEG, kind, talker)
    return None


def fixed(value: float, digits: int) -> str:
    """``value`` with ``digits`` decimals, never ``-0.00`` (NMEA's canonical form).

    Parameters
    ----------
    value : float
        Number to format, in the field's unit (degrees, deg/min ...).
    digits : int
        Decimals.
    """
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text


def heading_field(degrees: float, digits: int = 3) -> str:
    """A heading in ``[0, 360)`` with ``digits`` decimals: 359.9996 deg is ``0.000``.

    Parameters
    ----------
    degrees : float
        Heading, deg (NMEA's unit; any value, wrapped).
    digits : int, optional
        Decimals (default 3).
    """
    text = fixed(degrees % 360.0, digits)
    return fixed(0.0, digits) if float(text) >= 360.0 else text


def format_sentence(talker: str, kind: str, fields) -> str:
    """One sentence with its checksum, e.g. ``format_sentence("HE", "HDT", ["274.07", "T"])``.

    Parameters
    ----------
    talker : str
        Talker identifier, two capital letters.
    kind : str
        Sentence type (``"HDT"``, ``"ROR"`` ...).
    fields : iterable of str
        The fields, already formatted.
    """
    return str(pynmea2.TalkerSentence.sentence_types[kind](talker, kind, [str(f) for f in fields]))


def rudder_order_sentence(order: float | None, *, talker: str = "AG", source: str = "B") -> str:
    """``ROR`` for a rudder order (rad, eq-9 sign), or amidships with status ``V`` for None
    (or a non-finite order: a non-number never reaches the steering gear).

    Parameters
    ----------
    order : float or None
        Rudder order, rad (eq-9 sign: positive turns the bow to port); sent in degrees.
    talker : str, optional
        Talker identifier (default ``"AG"``, autopilot general).
    source : str, optional
        Command source location (default ``"B"``, bridge).
    """
    if order is None or not math.isfinite(order):
        return format_sentence(talker, "ROR", ["0.0", "V", "0.0", "V", source])
    value = fixed(-order / DEG, 2)
    return format_sentence(talker, "ROR", [value, "A", value, "A", source])


def steady_turn_rate(model: SteeringModel, max_angle: float) -> float:
    """Steady rate of turn of eq 9 at full rudder in calm water, rad/s.

    The positive root of ``a1 r + a2 r|r| + |a3| delta_max = 0``, with ``delta_max``
    the rudder limit (or the stall angle, if smaller); ``inf`` if there is none (a
    course-unstable model without quadratic damping).

    Parameters
    ----------
    model : SteeringModel
        Design model (eq 9).
    max_angle : float
        Rudder limit, rad.
    """
    delta = min(max_angle, model.stall_angle or math.inf)
    c, a1, a2 = abs(model.a3) * delta, model.a1, model.a2
    if a2 < 0.0:
        return (a1 + math.sqrt(a1 * a1 - 4.0 * a2 * c)) / (-2.0 * a2)
    if a2 == 0.0 and a1 < 0.0:
        return -c / a1
    return math.inf


class NmeaAutopilot:
    """An autopilot that reads NMEA sentences and writes rudder orders.

    Feed it every sentence as it arrives (:meth:`feed`, with the receive time);
    ask it for the rudder order at the control instants (:meth:`order` or
    :meth:`sentence`). It steers only with a fresh, valid heading and rate of turn:
    if either is missing, invalid or older than ``timeout``, or the rate of turn
    disagrees with the heading's own change (below), the order is None (amidships,
    ``ROR`` status ``V``), the controller is reset, and it re-engages from its
    initial state once both are back. The setpoint is the latest accepted ``HSC``
    (only with ``accept_hsc``), else the one given, else the first valid heading
    (heading hold on engage).

    Readings are refused (counted in :attr:`errors`, never acted on) when
    malformed, a rate of turn beyond ``max_rate`` or a rudder angle beyond
    ``rudder_range``. Well-formed sentences the policy does not take (a talker
    not in ``talkers``, an ``HSC`` without ``accept_hsc``) are counted in
    :attr:`ignored`.

    Rate-of-turn check: the heading minus the integral of the rate of turn
    (trapezoidal) is fitted by a straight line over the last ``rate_check_window``
    seconds of headings; a slope beyond ``rate_tolerance`` marks the rate of turn
    invalid (sensor alarm) until a full window agrees again. The defaults (4 s,
    12 deg/min) leave gyro noise of 0.2 deg with rate noise of 5 deg/min at 10 or
    20 Hz below 7.2 deg/min in an hour (slope standard deviation 1.3 to 1.8
    deg/min); wave yaw cancels in the difference. Over 1 s the same noise gives
    slopes of 9 to 13 deg/min standard deviation: a bias of 20 deg/min could not be
    told from noise. It needs headings at 2 Hz or more (8 in the window).

Heading gate, on every heading sample (each with its own receive time): the heading
is predicted from the last heading that passed plus the integral of the rate of turn
since (plus ``max_rate`` times the time since, while no rate of turn is integrated);
a heading more than ``heading_gate`` (1.5 deg) from the prediction is refused
(:class:`NmeaError`, counted in :attr:`errors` and :attr:`heading_refused`), is never
used by the law, and raises the sensor alarm for ``heading_alarm_time`` (5 s); the law
steers on the headings that passed. After ``timeout`` without a heading that
passed, the next one is taken as it is. With gyro noise of 0.2 deg the difference of
two samples has a standard deviation of 0.28 deg: the gate is 5.3 of them (a false
alarm about once in 10^7 samples). A spoof closer than the gate to the true heading
passes: it can move the ship by at most the gate before it is refused.

An invalid reading (``ROT`` or ``RSA`` status ``V``, an empty ``HDT``, an ``HDG``
without variation) that arrives while a valid reading of the same quantity is fresh
does not replace it (a forged ``V`` from the configured talker would otherwise stop the
steering): it is counted in :attr:`invalid_disputed` and raises the sensor alarm for
``heading_alarm_time``. A sensor that turns invalid and stays so stops the steering
once its last valid reading is older than ``timeout``.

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
    accept_hsc : bool
        Take heading commands (``HSC``) as the setpoint (default False: ignored).
        Each change is recorded (:attr:`last_hsc`) and raises the ``hsc`` alarm for
        ``hsc_alarm_time``.
    talkers : dict, optional
        ``{quantity: talker identifiers}`` for any of ``"heading"``, ``"yaw_rate"``,
        ``"rudder"``, ``"setpoint"``: only those talkers are read for it
        (default: any).
    max_rate : float, optional
        Largest rate of turn read, rad/s (default: 3 times the design model's
        :func:`steady_turn_rate` at ``max_angle``, 15.5 deg/s for the naval vessel;
        :data:`FALLBACK_MAX_RATE` for a law without a design model).
    rudder_range : float, optional
        Largest rudder angle read, rad (default ``max_angle`` + 5 deg, at most 90 deg).
    design : SteeringModel, optional
        Design model for ``max_rate`` (default: the law's ``design``, if any).
    rate_check_window : float
        Span of the rate-of-turn check, s (4).
    rate_tolerance : float
        Largest disagreement between rate of turn and heading, rad/s (12 deg/min).
    hsc_alarm_time : float
        How long the ``hsc`` alarm stays raised after a change of setpoint, s (10).
    heading_gate : float
        Largest difference between a heading and its prediction, rad (1.5 deg).
    heading_alarm_time : float
        How long the sensor alarm stays raised after a refused heading or a disputed
        invalid reading, s (5).
    wave_filter : WaveFilter, optional
        A wave filter (:class:`~coursekeeper.autopilots.wave_filter.WaveFilter`): the law
        then steers on its LF heading and rate (``autopilot`` is wrapped in a
        :class:`~coursekeeper.autopilots.wave_filter.WaveFilteredAutopilot`, held in
        :attr:`autopilot`); the alarms still judge the measured heading.
    reference : HeadingReference, optional
        A course-changing reference model
        (:class:`~coursekeeper.autopilots.reference_model.HeadingReference`): each new
        setpoint (``HSC``, or the one given) is then reached along its reference heading,
        at its turn-rate and turn-acceleration limits, and the law gets the reference's
        heading, rate and acceleration (fed forward). The reference starts from the
        measured heading whenever the autopilot engages. Without it a new setpoint is a
        step. With it the off-heading alarm and :meth:`heading_error` judge the heading
        against the reference heading (during a turn the setpoint is expected to be
        far).
    gear_rate : float, optional
        The steering gear's rate limit, rad/s: each order then differs from the one
        before by at most ``gear_rate`` times the time since it (an order the gear
        cannot follow within a tick is never sent). The first order after engaging
        starts from the rudder angle read (``RSA``), else amidships. Default: no limit.
    max_setpoint_rate : float, optional
        Fastest change of the setpoint steered, rad/s: a new setpoint (``HSC``, or one
        set in :attr:`setpoint`) is approached at this rate (:attr:`steered_setpoint`),
        so a stream of alternating commands cannot throw the orders hard over. Default:
        the design model's :func:`steady_turn_rate` at ``max_angle`` (the fastest the
        ship turns: a setpoint moving faster could not be followed; 5.2 deg/s for the
        naval vessel), else the reference model's turn-rate limit, else
        :data:`FALLBACK_MAX_RATE`; ``math.inf`` for none. With a reference model the
        ramp slows a course change a little (30 deg: 29 deg reached 2.6 s later with the
        naval vessel's 1 deg/s reference).
    steering_tolerance : float
        Steering-failure check: largest difference between the rudder angle read
        (``RSA``) and the one expected, rad (5 deg). The expected angle starts from the
        ``RSA`` read on engaging and follows the orders sent at ``gear_rate``; without a
        ``gear_rate`` there is no check (a gear slower than assumed would raise it on
        every large order).
    steering_alarm_time : float
        How long the difference may last before the ``steering`` alarm, s (5); it
        clears when they agree again. Checked only while steering with a fresh ``RSA``.
    innovation : InnovationSettings or bool, optional
        The model innovation test (:mod:`coursekeeper.nmea.innovation`, :attr:`model_test`):
        ``True`` or settings to test every heading and rate-of-turn sample against the
        design model and the rudder (needs a design model); a refused sample raises the
        ``model`` alarm and holds the steering (rudder amidships) until :meth:`resume`.
        Default: off.
    sources : SourceSelector or dict, optional
        The source of each input (:class:`~coursekeeper.nmea.sources.SourceSelector`, or
        its ``{quantity: source}``); readings from other sources are compared (the
        ``<quantity>_source`` alarms) and never read. Default: each input bound to the
        first valid reading's origin.
    """

    def __init__(self, autopilot: Autopilot, *, max_angle: float = np.deg2rad(35.0),
                 setpoint: float | None = None, timeout: float = 1.0, talker: str = "AG",
                 source: str = "B", off_heading_limit: float = np.deg2rad(10.0),
                 accept_hsc: bool = False, talkers: dict | None = None,
                 max_rate: float | None = None, rudder_range: float | None = None,
                 design: SteeringModel | None = None, rate_check_window: float = 4.0,
                 rate_tolerance: float = 12.0 * ROT_UNIT, hsc_alarm_time: float = 10.0,
                 heading_gate: float = 1.5 * DEG, heading_alarm_time: float = 5.0,
                 wave_filter: WaveFilter | None = None, reference: HeadingReference | None = None,
                 gear_rate: float | None = None, max_setpoint_rate: float | None = None,
                 steering_tolerance: float = 5.0 * DEG, steering_alarm_time: float = 5.0,
                 innovation: InnovationSettings | bool | None = None,
                 sources: SourceSelector | dict | None = None):
        if not isinstance(autopilot, Autopilot):
            raise InputError(f"autopilot must be an Autopilot, got {autopilot!r}")
        if wave_filter is not None:
            autopilot = WaveFilteredAutopilot(autopilot, wave_filter)
        if reference is not None and not isinstance(reference, HeadingReference):
            raise InputError(f"reference must be a HeadingReference or None, got {reference!r}")
        self.reference = reference
        if not _is_talker(talker):
            raise InputError(f"talker must be two letters, got {talker!r}")
        if source not in ("B", "P", "S", "C", "E", "W"):
            raise InputError(f"source must be one of B, P, S, C, E, W, got {source!r}")
        if not isinstance(accept_hsc, bool):
            raise InputError(f"accept_hsc must be True or False, got {accept_hsc!r}")
        self.autopilot = autopilot
        self.max_angle = positive("max_angle", max_angle)
        self.timeout = positive("timeout", timeout)
        self.off_heading_limit = positive("off_heading_limit", off_heading_limit)
        self.talker, self.source = talker, source
        self.accept_hsc = accept_hsc
        self.talkers = _talker_policy(talkers)
        design = getattr(autopilot, "design", None) if design is None else design
        if design is not None and not isinstance(design, SteeringModel):
            raise InputError(f"design must be a SteeringModel, got {design!r}")
        if max_rate is None:
            steady = math.inf if design is None else steady_turn_rate(design, self.max_angle)
            max_rate = 3.0 * steady if math.isfinite(steady) else FALLBACK_MAX_RATE
        self.max_rate = positive("max_rate", max_rate)
        if rudder_range is None:
            rudder_range = min(self.max_angle + 5.0 * DEG, 90.0 * DEG)
        self.rudder_range = positive("rudder_range", rudder_range)
        self.rate_check_window = positive("rate_check_window", rate_check_window)
        self.rate_tolerance = positive("rate_tolerance", rate_tolerance)
        self.hsc_alarm_time = positive("hsc_alarm_time", hsc_alarm_time)
        self.heading_gate = positive("heading_gate", heading_gate)
        self.heading_alarm_time = positive("heading_alarm_time", heading_alarm_time)
        self.gear_rate = None if gear_rate is None else positive("gear_rate", gear_rate)
        self.steering_tolerance = positive("steering_tolerance", steering_tolerance)
        self.steering_alarm_time = positive("steering_alarm_time", steering_alarm_time)
        if max_setpoint_rate is None:
            limit = None if design is None else steady_turn_rate(design, self.max_angle)
            if (limit is None or not math.isfinite(limit)) and reference is not None:
                limit = reference.max_rate
            max_setpoint_rate = limit if limit is not None and math.isfinite(limit) \
                else FALLBACK_MAX_RATE
        self.max_setpoint_rate = (math.inf if max_setpoint_rate == math.inf
                                  else positive("max_setpoint_rate", max_setpoint_rate))
        self._given_setpoint = None if setpoint is None else finite("setpoint", setpoint)
        self.sources = sources if isinstance(sources, SourceSelector) else \
            SourceSelector(sources, timeout=self.timeout)
        """The source of each input (:class:`~coursekeeper.nmea.sources.SourceSelector`)."""
        self.model_test = None
        """The model innovation test (:class:`~coursekeeper.nmea.innovation.InnovationTest`),
        None without a design model or with ``innovation=False``."""
        if innovation not in (None, False) and design is not None:  # opt-in (see docs)
            self.model_test = InnovationTest(
                design, None if innovation is True else innovation,
                max_angle=self.max_angle, gear_rate=self.gear_rate)
        self.reset()

    def reset(self) -> None:
        """Forget every reading and the controller's memory."""
        self.autopilot.reset()
        self._latest = {q: (None, -math.inf) for q in QUANTITIES}  # value, receive time
        if getattr(self, "model_test", None) is not None:
            self.model_test.reset()
        self.sources.reset()
        self.model_hold = None
        """Time the model test first refused a sample (s), None if it has not: from then on
        the pilot does not steer (rudder amidships, ``ROR`` status ``V``) until
        :meth:`resume`, the operator's decision."""
        self.setpoint = self._given_setpoint
        self.reference_heading = None
        """The reference model's heading, rad (None without a reference model or before
        it engages)."""
        self.engaged = False
        self._last_order = -math.inf
        self._last_tick = -math.inf  # time of the last call of order(), s
        self.expected_rudder = None
        """The rudder angle expected from the orders sent (at ``gear_rate``), rad (eq-9
        sign), None when not checked (no ``gear_rate``, not steering, no fresh ``RSA``)."""
        self._disagree_since = None  # t the rudder read first disagreed, s
        self.steered_setpoint = None
        """The setpoint the law steers to, rad: :attr:`setpoint` approached at
        ``max_setpoint_rate`` (None before the first engagement)."""
        self.last_order = None
        """The last rudder order of :meth:`order`, rad, or None (not steering)."""
        self._status = "no heading"
        self._alarm_since = {name: None for name in ALARMS}  # t the condition last changed
        self._alarm_state = {name: False for name in ALARMS}
        self._rot_integral = None  # (integral of ROT, rad; last ROT, rad/s; its time, s)
        self._innovation = deque()  # (t, heading - integral of ROT), at most 50 a second
        self._rate_agrees = True
        self._segment = 0  # number of the stretch of ROT integrated without a gap
        self._anchor = None  # last heading that passed: (psi, t, segment, integral there)
        self._last_refusal = -math.inf
        self.invalid_disputed = 0
        """Count of invalid readings (status ``V``, empty) that came while a valid one of
        the same quantity was fresh: not taken (the sensor alarm is raised)."""
        self.heading_refused = 0
        """Count of headings refused by the heading gate (also counted in :attr:`errors`)."""
        self.errors = 0
        """Count of sentences refused (malformed or implausible) by :meth:`feed_text`."""
        self.ignored = 0
        """Count of well-formed sentences the policy does not take (talker, ``HSC``)."""
        self.hsc_changes = 0
        """Count of setpoint changes by ``HSC``."""
        self.last_hsc = None
        """The last setpoint change by ``HSC``: ``(t, old setpoint or None, new, sender)``
        (s, rad, rad, the sender's address or None)."""

    def feed(self, line: str, t: float, sender=None, tags=None) -> Reading | None:
        """Read one sentence received at time ``t`` (s); returns what it carried, or None
        if nothing was taken from it.

        Parameters
        ----------
        line : str
            One sentence.
        t : float
            Receive time, s.
        sender : optional
            Who sent it (the ``(host, port)`` of a datagram): part of its source
            (:attr:`sources`), recorded with an accepted ``HSC``.
        tags : dict, optional
            Its IEC 61162-450 tag block (:func:`~coursekeeper.nmea.sources.split_tag_block`;
            the source ``s`` is part of its source).

        Raises
        ------
        NmeaError
            For a malformed or implausible sentence (the readings held are unchanged).
        """
        t = finite("t", t)
        reading = parse_sentence(line)
        if reading is None:
            return None
        quantity, value = reading.quantity, reading.value
        allowed = self.talkers.get(quantity)
        if (allowed is not None and reading.talker not in allowed) or (
                quantity == "setpoint" and not self.accept_hsc):
            self.ignored += 1
            return None
        # implausible values are refused before the source is judged: they bind nothing
        if quantity == "yaw_rate" and value is not None and abs(value) > self.max_rate:
            raise NmeaError(f"ROT.rate_of_turn beyond {self.max_rate / ROT_UNIT:.0f} deg/min, "
                            f"got {value / ROT_UNIT:g}")
        if quantity == "rudder" and value is not None and abs(value) > self.rudder_range:
            raise NmeaError(f"RSA.rsa_starboard beyond {self.rudder_range / DEG:g} deg, "
                            f"got {-value / DEG:g}")
        if not self.sources.accept_reading(reading, sender, tags, t, self._latest["yaw_rate"][0]):
            self.ignored += 1  # another source of the quantity: compared, never read
            return None
        if quantity == "heading" and value is not None:
            self._gate_heading(value, t, reading)
        elif self.model_test is not None and value is not None:
            self._test_model(quantity, value, t, reading)
        held, when = self._latest[quantity]
        if value is None and held is not None and 0.0 <= t - when <= self.timeout:
            # An invalid reading while a valid one is fresh: two sources disagree (or one
            # forges a V): the alarm, but no stop; a sensor that only sends V goes stale.
            self.invalid_disputed += 1
            self._last_refusal = t
            return reading
        self._latest[quantity] = (value, t)
        if quantity == "yaw_rate":
            self._integrate_rate(value, t)
        elif quantity == "heading":
            self._check_rate(value, t)
        elif quantity == "setpoint" and value is not None and value != self.setpoint:
            self.last_hsc = (t, self.setpoint, value, sender)
            self.hsc_changes += 1
            self.setpoint = value
        return reading

    def feed_text(self, text: str, t: float, sender=None, max_lines: int | None = None) -> int:
        """Feed every line of ``text`` (a datagram); malformed lines are counted in
        :attr:`errors` and skipped. Returns the number of lines read.

        Parameters
        ----------
        text : str
            One or more sentences, one a line.
        t : float
            Time of reception, s.
        sender : optional
            Who sent it (e.g. the ``(host, port)`` of a datagram), see :meth:`feed`.
        max_lines : int, optional
            Cap on the sentences read from one text (the rest are counted in
            :attr:`errors`), which bounds the work one datagram can cause.
        """
        if text.startswith(("UdPbC\0", "RaUdP\0")):  # IEC 61162-450 datagram header
            text = text[6:]
        lines = [line for line in text.splitlines() if line.strip()]
        if max_lines is not None and len(lines) > max_lines:
            self.errors += len(lines) - max_lines
            lines = lines[:max_lines]
        count = 0
        for line in lines:
            try:
                tags, sentence = split_tag_block(line)
                self.feed(sentence, t, sender, tags)
                count += 1
            except (NmeaError, TagBlockError):
                self.errors += 1
        return count

    def _integrate_rate(self, r: float | None, t: float) -> None:
        held = self._rot_integral
        if r is None or held is None or not 0.0 <= t - held[2] <= self.timeout:
            self._innovation.clear()  # a gap in the integral: start the check afresh
            self._rot_integral = None if r is None else (0.0, r, t)
            self._segment += 1
            return
        integral, r0, t0 = held
        self._rot_integral = (integral + 0.5 * (r0 + r) * (t - t0), r, t)

    def _rot_angle(self, t: float) -> float | None:
        """The integral of the rate of turn up to ``t`` (the last rate held beyond), rad."""
        held = self._rot_integral
        return None if held is None else held[0] + held[1] * (t - held[2])

    def _gate_heading(self, psi: float, t: float, reading: Reading) -> None:
        """Refuse a heading far from the one predicted from the last that passed."""
        anchor, angle = self._anchor, self._rot_angle(t)
        if anchor is not None and 0.0 <= t - anchor[1] <= self.timeout:
            psi0, t0, segment, angle0 = anchor
            if angle is not None and angle0 is not None and segment == self._segment:
                predicted, gate = psi0 + angle - angle0, self.heading_gate
            else:  # no rate of turn to predict with: bounded by the largest rate read
                predicted, gate = psi0, self.heading_gate + self.max_rate * (t - t0)
            miss = float(wrap_angle(psi - predicted))
            if abs(miss) > gate:
                self.heading_refused += 1
                self._last_refusal = t
                raise NmeaError(f"{reading.sentence}.heading {psi / DEG:.2f} deg from "
                                f"{reading.talker} is {miss / DEG:+.2f} deg off the heading "
                                f"predicted from the last good one and the rate of turn "
                                f"(gate {gate / DEG:.2f} deg)")
        if self.model_test is not None:
            self._test_model("heading", psi, t, reading)
        self._anchor = (psi, t, self._segment, angle)

    def resume(self, t: float) -> str:
        """The operator's ``resume`` after a model alarm: the model test restarts from the
        next heading and the pilot steers again. Returns one line saying so.

        Parameters
        ----------
        t : float
            Time now, s.
        """
        held, self.model_hold = self.model_hold, None
        if self.model_test is not None:
            self.model_test.reset()
        if held is None:
            return "resume: nothing held"
        return f"resume: steering again after the model alarm of t {held:.2f} s (operator)"

    def use_source(self, quantity: str, which: str, t: float) -> str:
        """The operator's choice of source for an input (``"backup"``, ``"primary"``,
        ``"next"``; :meth:`~coursekeeper.nmea.sources.SourceSelector.use`): the readings
        held of that input are dropped and the heading gate and the model test start
        again from the new source's first reading. Returns one line saying what changed.

        Parameters
        ----------
        quantity : {'heading', 'yaw_rate', 'rudder', 'setpoint'}
            Which input.
        which : {'backup', 'primary', 'next'}
            The source to use.
        t : float
            Time now, s.
        """
        text = self.sources.use(quantity, which, t)
        self._latest[quantity] = (None, -math.inf)
        if quantity in ("heading", "yaw_rate"):
            self._anchor = None
            if self.model_test is not None:
                self.model_test.reset()
        return text

    def _test_model(self, quantity: str, value: float, t: float, reading: Reading) -> None:
        """Feed the rudder read to the model test, or test a heading or rate sample."""
        test = self.model_test
        if quantity == "rudder":
            test.rudder_read(value, t)
            return
        if quantity not in ("heading", "yaw_rate"):
            return
        if not test.test(quantity, value, t, self._fresh("yaw_rate", t)):
            if self.model_hold is None:
                self.model_hold = t
            unit, scale = ("deg", DEG) if quantity == "heading" else ("deg/min", ROT_UNIT)
            raise NmeaError(f"{reading.sentence} from {reading.talker}: {value / scale:.2f} "
                            f"{unit} disagrees with the steering model (innovation "
                            f"{test.last_nis:.1f} > {test.gamma:.1f} of chi-square)")

    def _check_rate(self, psi: float | None, t: float) -> None:
        """Add a heading to the rate-of-turn check and judge it over a full window."""
        held, history = self._rot_integral, self._innovation
        if psi is None or held is None or not 0.0 <= t - held[2] <= self.timeout:
            history.clear()
            return
        if history and t - history[-1][0] < 0.02:  # bounded work and memory under a flood
            return
        integral, r0, t0 = held
        e = psi - (integral + r0 * (t - t0))
        if history:
            e = history[-1][1] + float(wrap_angle(e - history[-1][1]))  # continuous
        history.append((t, e))
        while t - history[0][0] > self.rate_check_window:
            history.popleft()
        if len(history) >= 8 and t - history[0][0] >= 0.9 * self.rate_check_window:
            ts, es = np.array(history).T
            ts = ts - ts.mean()
            slope = float(np.dot(ts, es - es.mean()) / np.dot(ts, ts))
            # The verdict changes only on a full window: a gap does not clear a fault.
            self._rate_agrees = abs(slope) <= self.rate_tolerance

    def _fresh(self, quantity: str, t: float) -> float | None:
        value, when = self._latest[quantity]
        if quantity == "yaw_rate" and not self._rate_agrees:
            return None
        return value if value is not None and 0.0 <= t - when <= self.timeout else None

    @property
    def status(self) -> str:
        """``"steering"``, or why not (``"no heading"``, ``"no rate of turn"``, ``"rate
        of turn disagrees with heading"``, ``"controller fault"``: the law returned a
        non-finite order)."""
        return self._status

    def order(self, t: float) -> float | None:
        """Rudder order at time ``t``, rad (eq-9 sign, saturated); None if not steering.

        The value is also kept as :attr:`last_order`.

        Parameters
        ----------
        t : float
            Time now, s (the clock the readings were fed with).
        """
        previous, since = (self.last_order if self.engaged else None), self._last_tick
        self.last_order = self._order(t)
        if self.model_test is not None:
            self.model_test.order_sent(self.last_order, t)
        self._check_steering(t, previous, since)
        return self.last_order

    def _check_steering(self, t: float, previous: float | None, since: float) -> None:
        """Compare the rudder read with the one the orders sent lead to expect."""
        rudder = self._fresh("rudder", t)
        if self.gear_rate is None or self.last_order is None or rudder is None:
            self.expected_rudder, self._disagree_since = None, None
            return
        if previous is None or self.expected_rudder is None:  # engaging: from the RSA
            self.expected_rudder = rudder
        else:  # the gear turns toward the last order at its rate
            step = self.gear_rate * min(max(t - since, 0.0), self.timeout)
            self.expected_rudder += float(np.clip(previous - self.expected_rudder, -step, step))
        if abs(rudder - self.expected_rudder) <= self.steering_tolerance:
            self._disagree_since = None
        elif self._disagree_since is None:
            self._disagree_since = t

    def _order(self, t: float) -> float | None:
        t = finite("t", t)
        span = min(max(t - self._last_tick, 0.0), self.timeout)  # since the last tick, s
        self._last_tick = t
        previous = self.last_order if self.engaged else None
        psi, r = self._fresh("heading", t), self._fresh("yaw_rate", t)
        if psi is None or r is None or self.model_hold is not None:
            self._status = "no heading" if psi is None else (
                "no rate of turn" if r is None and self._rate_agrees else
                "rate of turn disagrees with heading" if r is None else
                "heading disagrees with steering model: operator to resume")
            if self.engaged:
                self.autopilot.reset()
                self.engaged = False
            return None
        if self.setpoint is None:
            self.setpoint = psi  # heading hold on engage
        if self.steered_setpoint is None or self.max_setpoint_rate == math.inf:
            self.steered_setpoint = self.setpoint  # the setpoint at the first engagement
        else:  # later changes at most max_setpoint_rate, the shorter way round
            step = self.max_setpoint_rate * span
            self.steered_setpoint = float(wrap_angle(self.steered_setpoint + np.clip(
                float(wrap_angle(self.setpoint - self.steered_setpoint)), -step, step)))
        paused = self.engaged and not 0.0 <= t - self._last_order <= self.timeout
        if paused:
            self.autopilot.reset()  # no catching up on a long pause: that could take minutes
        if self.reference is not None and (paused or not self.engaged):
            self.reference.reset(psi, r)  # from the heading and turn rate the ship has
        self.engaged = True
        self._last_order = t
        self._status = "steering"
        rudder = self._fresh("rudder", t)
        ref = (self.steered_setpoint, 0.0, 0.0)
        if self.reference is not None:
            ref = self.reference.step(t, self.steered_setpoint)
            self.reference_heading = ref[0]
        cmd = self.autopilot.step(t, psi, r, ref[0], delta_applied=rudder, r_d=ref[1],
                                  rdot_d=ref[2])
        if not math.isfinite(cmd):  # never send a non-number to the steering gear
            self._status = "controller fault"
            self.autopilot.reset()
            self.engaged = False
            return None
        cmd = float(np.clip(cmd, -self.max_angle, self.max_angle))
        if self.gear_rate is not None:  # no step the gear cannot make in this tick
            start = previous if previous is not None else (0.0 if rudder is None else rudder)
            step = self.gear_rate * span
            cmd = float(np.clip(cmd, start - step, start + step))
        return cmd

    def alarms(self, t: float) -> dict:
        """Alarm conditions at time ``t`` (s): ``{"off_heading", "sensor", "fault",
        "hsc", "steering", "model", "heading_source", "yaw_rate_source",
        "rudder_source", "setpoint_source"}`` to bool.

        Off heading: a fresh heading more than ``off_heading_limit`` from the
        setpoint. Sensor: no fresh, valid heading or rate of turn (or a rate of turn
        that disagrees with the heading), or a heading refused by the heading gate in
        the last ``heading_alarm_time`` seconds. Fault: the control law returned a
        non-finite order (until it steers again). HSC: the setpoint was changed by
        an ``HSC`` in the last ``hsc_alarm_time`` seconds. Steering: the rudder read
        (``RSA``) has differed from :attr:`expected_rudder` by more than
        ``steering_tolerance`` for longer than ``steering_alarm_time``. Model: the model
        test refused a sample (held until :meth:`resume`). ``<quantity>_source``: a second
        source of that quantity disagrees with the bound one (:attr:`sources`).

        Parameters
        ----------
        t : float
            Time now, s (the clock the readings were fed with).
        """
        e = self.heading_error(t)
        changed = None if self.last_hsc is None else self.last_hsc[0]
        state = {"off_heading": e is not None and abs(e) > self.off_heading_limit,
                 "sensor": self._fresh("heading", t) is None or self._fresh("yaw_rate", t) is None
                 or 0.0 <= t - self._last_refusal <= self.heading_alarm_time,
                 "fault": self._status == "controller fault",
                 "hsc": changed is not None and 0.0 <= t - changed <= self.hsc_alarm_time,
                 "steering": self._disagree_since is not None
                 and t - self._disagree_since > self.steering_alarm_time,
                 "model": self.model_test is not None and (
                     self.model_hold is not None
                     or 0.0 <= t - self.model_test.last_refusal <= self.heading_alarm_time),
                 **{f"{q}_source": on for q, on in self.sources.alarms(t).items()}}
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
        """The ``ROR`` sentence of :meth:`order` at time ``t``.

        Parameters
        ----------
        t : float
            Time now, s (the clock the readings were fed with).
        """
        return self.sentence_for(self.order(t))

    def sentence_for(self, order: float | None) -> str:
        """The ``ROR`` sentence of an order.

        Parameters
        ----------
        order : float or None
            Rudder order, rad (eq-9 sign); None: amidships, status ``V``.
        """
        return rudder_order_sentence(order, talker=self.talker, source=self.source)

    def heading_error(self, t: float) -> float | None:
        """Wrapped heading error ``psi - psi_d``, rad (None without a fresh heading or
        setpoint), ``psi_d`` the :attr:`steered_setpoint`; with a reference model, from
        the reference heading while it is engaged.

        Parameters
        ----------
        t : float
            Time now, s (the clock the readings were fed with).
        """
        psi = self._fresh("heading", t)
        if psi is None or self.setpoint is None:
            return None
        target = self.setpoint if self.steered_setpoint is None else self.steered_setpoint
        if self.reference is not None and self.engaged and self.reference_heading is not None:
            target = self.reference_heading
        return float(wrap_angle(psi - target))

    def measurements(self, t: float) -> dict:
        """The fresh, valid readings at time ``t``: ``heading`` (rad), ``yaw_rate``
        (rad/s) and ``rudder`` (rad, eq-9 sign), each None when stale or invalid.

        Parameters
        ----------
        t : float
            Time now, s (the clock the readings were fed with).
        """
        return {q: self._fresh(q, t) for q in ("heading", "yaw_rate", "rudder")}


def _is_talker(text) -> bool:
    return isinstance(text, str) and len(text) == 2 and text.isascii() and text.isalpha()


def _talker_policy(talkers) -> dict:
    """``{quantity: frozenset of talkers}`` from the ``talkers`` setting."""
    if talkers is None:
        return {}
    if not isinstance(talkers, dict):
        raise InputError(f"talkers must be a dict of quantity to talker identifiers, "
                         f"got {talkers!r}")
    out = {}
    for quantity, names in talkers.items():
        if quantity not in QUANTITIES:
            raise InputError(f"talkers: quantity must be one of {', '.join(QUANTITIES)}, "
                             f"got {quantity!r}")
        names = (names,) if isinstance(names, str) else tuple(names)
        if not names or not all(isinstance(n, str) and n in TALKERS for n in names):
            raise InputError(f"talkers[{quantity!r}] must be IEC 61162-1 talker identifiers "
                             f"(two capital letters each, e.g. HE), got {names!r}")
        out[quantity] = frozenset(names)
    return out


def parse_talkers(text: str, name: str = "talkers") -> tuple[str, ...]:
    """A comma list of talker identifiers (``"HE,HC"``) as a tuple.

    Parameters
    ----------
    text : str
        The list.
    name : str, optional
        Option name, for the error message.

    Raises
    ------
    ValueError
        Naming ``name`` and the item that is not two capital letters.
    """
    names = tuple(n.strip() for n in str(text).split(","))
    for n in names:
        if n not in TALKERS:
            raise InputError(f"{name} must be IEC 61162-1 talker identifiers of two capital "
                             f"letters (e.g. HE,HC), got {n!r}")
    return names


def ship_sentences(psi: float, r: float, rudder: float, *, talker: str = "II") -> list[str]:
    """``HDT``, ``ROT`` and ``RSA`` sentences of a ship state (rad, rad/s, rad, eq-9 sign).

    Canonical fields: headings in ``[0, 360)``, no ``-0.00``; a non-finite value is
    sent empty (``ROT`` and ``RSA`` with status ``V``).

    Parameters
    ----------
    psi : float
        Heading, rad.
    r : float
        Yaw rate, rad/s (sent in deg/min).
    rudder : float
        Rudder angle, rad (eq-9 sign; sent in degrees, NMEA sign).
    talker : str, optional
        Talker identifier (default ``"II"``, integrated instrumentation).
    """
    ok_r, ok_rudder = math.isfinite(r), math.isfinite(rudder)
    return [
        format_sentence(talker, "HDT", [heading_field(psi / DEG) if math.isfinite(psi) else "",
                                        "T"]),
        format_sentence(talker, "ROT", [fixed(r / ROT_UNIT, 3) if ok_r else "",
                                        "A" if ok_r else "V"]),
        format_sentence(talker, "RSA", [fixed(-rudder / DEG, 2) if ok_rudder else "",
                                        "A" if ok_rudder else "V", "", ""]),
    ]


def parse_rudder_order(line: str) -> float | None:
    """The starboard (or single) order of a ``ROR`` sentence, rad (eq-9 sign); None if
    its status is ``V``.

    Parameters
    ----------
    line : str
        One sentence.

    Raises
    ------
    NmeaError
        Not a valid ``ROR`` sentence (the frame checks of :func:`parse_sentence`,
        the order in decimal form within 90 deg).
    """
    msg = _message(line)
    if not isinstance(msg, pynmea2.TalkerSentence) or msg.sentence_type != "ROR":
        raise NmeaError(f"expected a ROR sentence, got {_show(line.strip())}")
    if not _valid(msg, "starboard_status"):
        return None
    value = _number(msg, "starboard", -90.0, 90.0)
    return None if value is None else -value * DEG


__all__ = ["ALARMS", "ALR", "DEG", "FALLBACK_MAX_RATE", "MAX_LENGTH", "QUANTITIES", "ROR",
           "ROT_UNIT", "NmeaAutopilot", "NmeaError", "Reading", "fixed", "format_sentence",
           "heading_field", "parse_rudder_order", "parse_sentence", "parse_talkers",
           "rudder_order_sentence", "ship_sentences", "steady_turn_rate"]
