"""Real time: the NMEA autopilot and a simulated ship, over UDP or in lockstep.

Three pieces, each small:

* :class:`UdpLink` — one UDP socket that receives NMEA datagrams on ``listen``
  from allowed senders only (this machine unless told) and sends to ``send`` (the
  usual transport of NMEA 0183 on a ship's network, e.g. port 10110);
* :class:`NmeaShip` — the 1-DOF ship in waves (:class:`~coursekeeper.engine.stepper.HeldRudderShip`)
  that talks like a ship: it sends ``HDT``, ``ROT`` and ``RSA`` and obeys ``ROR``
  rudder orders (a stand-in for the real sensors and steering gear);
* the loops — :func:`run_autopilot` and :func:`run_ship` run either side on a
  link at a fixed rate against the wall clock; :func:`run_lockstep` runs both
  in one process in simulated time (no sockets, as fast as the CPU allows),
  exchanging the very sentences they would send on the wire.

The clock and the sleep function are parameters, so tests drive the real-time
loops without waiting on them more than needed.

Status lines (:func:`autopilot_status`, :func:`ship_status`) name the rudder's side in
words and give the number on the wire beside it (:data:`SIGN_CONVENTION`): ``rudder
35.0 deg to port (RSA -35.00)``. When the autopilot is not steering they say that the
rudder order is amidships and which alarms are raised.
"""

from __future__ import annotations

import datetime
import ipaddress
import math
import socket
import struct
import sys
import time
from collections.abc import Callable

import numpy as np

from coursekeeper.engine.stepper import HeldRudderShip
from coursekeeper.nmea.alarms import AlertManager, autopilot_alerts, autopilot_conditions
from coursekeeper.nmea.autopilot import ALARMS, NmeaAutopilot
from coursekeeper.nmea.position import DEFAULT_START, DeadReckoning, fix_sentences
from coursekeeper.nmea.sentences import (
    DEG,
    NmeaError,
    fixed,
    format_sentence,
    heading_field,
    parse_rudder_order,
    ship_sentences,
)
from coursekeeper.validation import InputError, non_negative, positive

MAX_DATAGRAM = 65507
LOOPBACK = (ipaddress.ip_network("127.0.0.1/32"), ipaddress.ip_network("::1/128"))
"""Senders accepted by default: this machine's loopback addresses 127.0.0.1 and ::1 (the
addresses its programs send from; the rest of 127.0.0.0/8 is no longer trusted by default,
issue 22). Any program on this machine can still send from them: the default is "this
machine", never authentication."""
DATAGRAM_LINES = 64
"""Most sentences read from one datagram (IEC 61162-450 sends one a datagram): a
64 KB datagram of 3,600 sentences would cost 22 ms, 64 cost under 1 ms."""
DATAGRAM_BYTES = DATAGRAM_LINES * (82 + 2)
"""Longest datagram read, bytes: :data:`DATAGRAM_LINES` sentences of NMEA 0183's 82
characters and CR LF (5,376). A longer one cannot be honest and is refused whole before
it is decoded (counted in :attr:`UdpLink.oversize`): 65,507-byte datagrams at 200/s
kept the pilot from its gyro's sentences (0.4 s of 3 not steering even when cut at 64
sentences, 11.9 s of 20 before)."""
RECEIVE_BUFFER = 4 * 1024 * 1024
"""Socket receive buffer asked for, bytes (the kernel caps it at ``net.core.rmem_max``).
Sized for the documented load: a flood of 20,000 datagrams/s while the loop is away from
the socket for up to half a second. Linux charges a small datagram 832 bytes of buffer
(measured on loopback) against twice the size asked for, so 4 MiB holds 10,082 of them;
a stock Debian kernel (``rmem_max`` 212992) grants a tenth of that, 512."""


SIGN_CONVENTION = ("signs: on the wire (RSA, ROR, ROT) positive is to starboard, as NMEA "
                   "0183; inside, eq 9's rudder angle is positive to port; status lines say "
                   "the side in words")
"""The sign convention, as the real-time commands state it when they start."""

ORDER_TIMEOUT = 2.0
"""Default watchdog time of :class:`NmeaShip`, s: without a valid rudder order
(``ROR`` status ``A``) for this long the rudder goes amidships and the alarm is raised."""

WATCHDOG_ALARM = (10, "NO VALID RUDDER ORDER - RUDDER AMIDSHIPS")
"""``ALR`` number and text of the steering gear's watchdog alarm."""

AMIDSHIPS = 0.005 * DEG
"""Rudder angles smaller than this (half the last digit on the wire), rad, read as
amidships."""


def rudder_text(rudder: float | None, sentence: str = "RSA") -> str:
    """A rudder angle in words and as its sentence carries it.

    ``rudder 35.0 deg to port (RSA -35.00)`` for ``rudder = +35 deg`` (eq 9: positive
    turns the bow to port; NMEA: positive to starboard), ``amidships (RSA 0.00)``;
    None (no order: ``ROR`` with status ``V``) is ``amidships (ROR V)``.

    Parameters
    ----------
    rudder : float or None
        Rudder angle or order, rad (eq-9 sign); None: no order.
    sentence : str, optional
        The sentence carrying it (``"RSA"`` for the angle reached, ``"ROR"`` for an order).
    """
    if rudder is None or not math.isfinite(rudder):
        return f"amidships ({sentence} V)"
    wire = fixed(-rudder / DEG, 2)
    if abs(rudder) < AMIDSHIPS:
        return f"amidships ({sentence} {wire})"
    side = "port" if rudder > 0 else "starboard"
    return f"{abs(rudder) / DEG:.1f} deg to {side} ({sentence} {wire})"


def autopilot_status(pilot: NmeaAutopilot, t: float) -> str:
    """The autopilot's status line at time ``t``: what it does with the rudder, and alarms.

    Steering: the heading error and the order (``rudder 4.2 deg to starboard (ROR
    4.20)``). Not steering (a sensor lost, a controller fault): ``not steering (no
    heading): rudder order amidships (ROR V)``. Then every raised alarm by its ``ALR``
    text, or ``no alarm``.

    Parameters
    ----------
    pilot : NmeaAutopilot
        The autopilot, after its order of this tick (:meth:`NmeaAutopilot.order`).
    t : float
        Time now, s (the clock the readings were fed with).
    """
    if pilot.status == "steering" and pilot.last_order is not None:
        e = pilot.heading_error(t)
        err = "-" if e is None else f"{e / DEG:+.2f} deg"
        text = f"steering: heading error {err}, order {rudder_text(pilot.last_order, 'ROR')}"
    else:
        text = f"not steering ({pilot.status}): rudder order {rudder_text(None, 'ROR')}"
    raised = [ALARMS[name][1] for name, on in pilot.alarms(t).items() if on]
    return text + (f"; ALARM {', '.join(raised)}" if raised else "; no alarm")


def ship_status(ship: NmeaShip) -> str:
    """The simulated ship's status line: time, heading, rudder reached and order.

    Parameters
    ----------
    ship : NmeaShip
        The simulated ship.
    """
    s = ship.ship
    text = (f"t {s.t:7.1f} s: heading {heading_field(s.psi / DEG, 2)} deg, rudder "
            f"{rudder_text(s.rudder, 'RSA')}, order {rudder_text(ship.order, 'ROR')}")
    if ship.watchdog:
        text += f"; ALARM {WATCHDOG_ALARM[1]} (none for over {ship.order_timeout:g} s)"
    return text


def parse_address(text: str, name: str = "address") -> tuple[str, int]:
    """``"HOST:PORT"`` as ``(host, port)``; ``":PORT"`` is this machine (127.0.0.1), and
    ``"0.0.0.0:PORT"`` every interface; ``"[::1]:PORT"`` for IPv6.

    Parameters
    ----------
    text : str
        The address.
    name : str, optional
        Option name, for the error message.

    Raises
    ------
    ValueError
        Naming ``name`` and the text.
    """
    host, sep, port = str(text).rpartition(":")
    if not sep or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise InputError(f"{name} must be HOST:PORT with a port in 0..65535, got {text!r}")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    return host or "127.0.0.1", int(port)


def parse_networks(text, name: str = "allow") -> tuple:
    """Sender addresses or networks (``"10.0.0.5,192.168.1.0/24,::1"``) as a tuple of
    :mod:`ipaddress` networks; also takes an iterable of strings or networks.

    Parameters
    ----------
    text : str or iterable
        The list.
    name : str, optional
        Option name, for the error message.

    Raises
    ------
    ValueError
        Naming ``name`` and the item that is not an IP address or network.
    """
    items = str(text).split(",") if isinstance(text, str) else list(text)
    out = []
    for item in items:
        try:
            out.append(ipaddress.ip_network(item.strip() if isinstance(item, str) else item,
                                            strict=False))
        except (TypeError, ValueError):
            raise InputError(f"{name} must be IP addresses or networks (e.g. 10.0.0.5,"
                             f"192.168.1.0/24), got {item!r}") from None
    if not out:
        raise InputError(f"{name} must name at least one address, got {text!r}")
    return tuple(out)


_SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)


def _enable_timestamps(sock) -> bool:
    """Ask the kernel to stamp each datagram on arrival (Linux); False if it cannot."""
    if not hasattr(sock, "recvmsg"):
        return False
    try:
        sock.setsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS, 1)
    except OSError:
        return False
    return True


def _family(host: str) -> int:
    return socket.AF_INET6 if ":" in host else socket.AF_INET


class UdpLink:
    """A UDP socket bound to ``listen`` that sends to ``send`` and hears only ``allow``.

    Parameters
    ----------
    listen : (str, int)
        Address to receive on (port 0: any free port, see :attr:`address`).
    send : (str, int)
        Address datagrams are sent to (same IP version as ``listen``).
    allow : str or iterable, optional
        Sender addresses or networks whose datagrams are read (see
        :func:`parse_networks`); others are dropped and counted in :attr:`refused`.
        Default: this machine only (:data:`LOOPBACK`); ``"0.0.0.0/0,::/0"`` for anyone.
    receive_buffer : int
        Socket receive buffer asked for, bytes (:data:`RECEIVE_BUFFER`).
    clock : callable, optional
        Clock stamped on each datagram as it is read, s (default :func:`time.monotonic`).
    """

    def __init__(self, listen: tuple[str, int], send: tuple[str, int], *, allow=None,
                 receive_buffer: int = RECEIVE_BUFFER, clock=time.monotonic):
        self.send_to = send
        self.clock = clock
        self.allow = LOOPBACK if allow is None else parse_networks(allow)
        self._verdicts: dict[str, bool] = {}  # sender host: allowed (a bounded cache)
        self.received = 0
        """Datagrams read from allowed senders."""
        self.refused = 0
        """Datagrams dropped: not from an allowed sender."""
        self.send_errors = 0
        """Datagrams that could not be sent (a full buffer, no route)."""
        self.oversize = 0
        """Datagrams refused whole: longer than :data:`DATAGRAM_BYTES`."""
        family = _family(listen[0])
        if _family(send[0]) != family:
            raise InputError(f"cannot send to {send[0]} from a socket on {listen[0]}: "
                             f"one IP version for both")
        self._sock = socket.socket(family, socket.SOCK_DGRAM)
        self.receive_buffer = int(positive("receive_buffer", receive_buffer))
        """Receive buffer asked for, bytes."""
        try:
            self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, self.receive_buffer)
            self._sock.bind(listen)
        except OSError as exc:
            self._sock.close()
            raise InputError(f"cannot listen on {listen[0]}:{listen[1]}: {exc.strerror}") from None
        reported = self._sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        self.receive_buffer_granted = reported // 2 if sys.platform == "linux" else reported
        """Receive buffer the kernel granted, bytes, in the unit asked for (Linux reports
        twice the size set, the doubling being its bookkeeping allowance)."""
        self._sock.setblocking(False)
        self._stamped = _enable_timestamps(self._sock)

    def _read(self):
        """One datagram, its sender and its arrival time on :attr:`clock`."""
        if not self._stamped:
            data, sender = self._sock.recvfrom(MAX_DATAGRAM)
            return data, sender, self.clock()
        data, ancillary, _, sender = self._sock.recvmsg(MAX_DATAGRAM, 64)
        now_clock, now_wall = self.clock(), time.time()
        for level, kind, payload in ancillary:
            if level == socket.SOL_SOCKET and kind == _SO_TIMESTAMPNS and len(payload) >= 16:
                sec, nsec = struct.unpack("qq", payload[:16])
                # The kernel stamps wall time: its age, bounded against clock steps
                age = max(now_wall - (sec + 1e-9 * nsec), 0.0)
                return data, sender, now_clock - min(age, 1.0)
        return data, sender, now_clock

    def buffer_warning(self) -> str | None:
        """One line saying what to set when the kernel granted less receive buffer than
        asked for (None if it granted all of it)."""
        asked, got = self.receive_buffer, self.receive_buffer_granted
        if got >= asked:
            return None
        return (f"receive buffer: asked for {asked} bytes, the kernel granted {got} "
                f"(net.core.rmem_max): a flood overflows it {asked / got:.0f} times sooner "
                f"and the kernel drops datagrams; set sysctl -w net.core.rmem_max={asked}")

    @property
    def address(self) -> tuple[str, int]:
        """The address actually bound."""
        return self._sock.getsockname()[:2]

    def allows(self, host: str) -> bool:
        """Whether datagrams from ``host`` are read.

        Parameters
        ----------
        host : str
            Sender's IP address, as text.
        """
        verdict = self._verdicts.get(host)
        if verdict is None:
            try:
                ip = ipaddress.ip_address(host.partition("%")[0])  # no IPv6 scope
            except ValueError:
                ip = None
            if ip is not None and ip.version == 6 and ip.ipv4_mapped is not None:
                ip = ip.ipv4_mapped
            verdict = ip is not None and any(ip in net for net in self.allow
                                             if net.version == ip.version)
            if len(self._verdicts) > 4096:  # spoofed floods: bounded memory
                self._verdicts.clear()
            self._verdicts[host] = verdict
        return verdict

    def receive_from(self, until: float | None = None):
        """Yield ``(text, sender, arrival)`` for every datagram waiting from an allowed
        sender, of at most :data:`DATAGRAM_BYTES` (longer ones are counted in
        :attr:`oversize`), decoded as ASCII (undecodable bytes replaced), until none is left or
        :func:`time.perf_counter` passes ``until`` (the rest stays queued).

        ``arrival`` is when the kernel received the datagram, on :attr:`clock` (s): the
        socket's receive time stamp (``SO_TIMESTAMPNS``) where the system gives one,
        else the time it was read; datagrams read together keep their own times.

        Parameters
        ----------
        until : float, optional
            Deadline on :func:`time.perf_counter`, s; None reads all that is waiting.
        """
        while until is None or time.perf_counter() < until:
            try:
                data, sender, arrival = self._read()
            except (BlockingIOError, InterruptedError):
                return
            except ConnectionRefusedError:  # an ICMP echo of an earlier send: nobody listens
                continue
            if not self.allows(sender[0]):
                self.refused += 1
                continue
            if len(data) > DATAGRAM_BYTES:
                self.oversize += 1
                continue
            self.received += 1
            yield data.decode("ascii", errors="replace"), sender[:2], arrival

    def receive(self, until: float | None = None) -> list[str]:
        """Every datagram waiting from an allowed sender, decoded (see :meth:`receive_from`).

        Parameters
        ----------
        until : float, optional
            Deadline on :func:`time.perf_counter`, s; None reads all that is waiting.
        """
        return [text for text, _, _ in self.receive_from(until)]

    def send(self, lines: list[str], to: tuple[str, int] | None = None) -> None:
        """Send the sentences as one datagram, CR LF terminated (NMEA 0183 framing).

        Parameters
        ----------
        lines : list of str
            Sentences, without line ends.
        to : (str, int), optional
            Address to send to (default :attr:`send_to`).
        """
        try:
            self._sock.sendto("".join(f"{line}\r\n" for line in lines).encode("ascii"),
                              self.send_to if to is None else to)
        except ConnectionRefusedError:  # the peer is not up yet: NMEA is fire and forget
            pass
        except OSError:  # a full buffer, no route: this order is lost, the next one goes
            self.send_errors += 1

    def close(self) -> None:
        """Close the socket."""
        self._sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class NmeaShip:
    """A simulated ship that speaks NMEA: sensor sentences out, rudder orders in.

    Parameters
    ----------
    ship : HeldRudderShip
        The plant (eq 9, machinery, waves).
    talker : str
        Talker identifier of its sentences (``"II"``, integrated instrumentation).
    heading_noise, rate_noise : float
        Standard deviations of white Gaussian noise added to each heading (rad) and
        rate-of-turn (rad/s) reading sent; 0 (noise-free) by default.
    rng : numpy.random.Generator or int, optional
        Source of that noise (a seed, or a generator); required with noise.
    order_timeout : float
        Watchdog time, s of the ship's clock (:data:`ORDER_TIMEOUT`, 2): with no valid
        rudder order (``ROR`` status ``A``) for longer, the rudder is ordered amidships
        and :attr:`watchdog` is raised (``ALR`` :data:`WATCHDOG_ALARM` in
        :meth:`alarm_sentences`) until a valid order arrives, which is obeyed again.
    speed : float, optional
        Speed of the ship, m/s: with it the ship also sends its position and course over
        ground once a second of its time (``RMC``, ``GGA``, ``VTG`` of a simulated fix,
        :mod:`coursekeeper.nmea.position`), dead-reckoned along its heading from
        ``start``; None (default): no position sentences.
    start : tuple of float, optional
        ``(latitude, longitude)`` of the start, rad (default
        :data:`~coursekeeper.nmea.position.DEFAULT_START`).
    fix_talker : str, optional
        Talker identifier of the position sentences (default ``"GP"``).

    Notes
    -----
    A ``ROR`` with status ``V`` (or no order yet) puts the rudder amidships;
    malformed orders are counted in :attr:`errors` and ignored. The watchdog starts
    when the ship is made: a ship that never gets an order raises it after
    ``order_timeout``.
    """

    def __init__(self, ship: HeldRudderShip, *, talker: str = "II", heading_noise: float = 0.0,
                 rate_noise: float = 0.0, rng=None, order_timeout: float = ORDER_TIMEOUT,
                 speed: float | None = None, start=None, fix_talker: str = "GP"):
        if not isinstance(ship, HeldRudderShip):
            raise InputError(f"ship must be a HeldRudderShip, got {ship!r}")
        self.ship, self.talker = ship, talker
        self.heading_noise = non_negative("heading_noise", heading_noise)
        self.rate_noise = non_negative("rate_noise", rate_noise)
        if (self.heading_noise or self.rate_noise) and rng is None:
            raise InputError("rng must be given (a seed or a numpy Generator) with sensor noise")
        self.rng = None if rng is None else np.random.default_rng(rng)
        self.order = 0.0
        self.errors = 0
        self.order_timeout = positive("order_timeout", order_timeout)
        self.last_valid_order = ship.t
        """Ship time of the last valid rudder order (or of the start), s."""
        self.watchdog = False
        """True while the watchdog holds the rudder amidships (no valid order)."""
        self.watchdog_since = ship.t
        """Ship time the watchdog state last changed, s."""
        self.watchdog_trips = 0
        """How many times the watchdog has tripped."""
        self.speed = None if speed is None else non_negative("speed", speed)
        self.fix_talker = fix_talker
        self.track = (None if speed is None else
                      DeadReckoning(DEFAULT_START if start is None else start))
        """The ship's dead-reckoned position (None without ``speed``)."""
        self._next_fix = ship.t  # ship time of the next position sentences, s

    def sentences(self, utc=None) -> list[str]:
        """``HDT``, ``ROT`` and ``RSA`` of the present state (with the sensor noise), and
        once a second of ship time, with ``speed``, ``RMC``, ``GGA`` and ``VTG``.

        Parameters
        ----------
        utc : datetime.datetime, optional
            Time stamp of the position sentences (default: now, UTC).
        """
        s = self.ship
        psi, r = s.psi, s.r
        if self.rng is not None:
            psi += self.heading_noise * self.rng.standard_normal()
            r += self.rate_noise * self.rng.standard_normal()
        out = ship_sentences(psi, r, s.rudder, talker=self.talker)
        if self.track is not None and s.t >= self._next_fix - 1e-9:
            self._next_fix = s.t + 1.0
            lat, lon = self.track.position
            when = datetime.datetime.now(datetime.UTC) if utc is None else utc
            if abs(lat) < 0.5 * math.pi:  # a flat-earth track run past a pole: no fix, no crash
                out += fix_sentences(lat, lon, self.speed, s.psi, when, talker=self.fix_talker)
        return out

    def obey(self, text: str) -> None:
        """Take the last rudder order in ``text`` (one or more lines; other sentence
        types, such as the autopilot's ``ALR`` alarms, are not for the steering gear).

        Parameters
        ----------
        text : str
            Received sentences, one a line.
        """
        for line in text.splitlines():
            line = line.strip()
            if not line or (line.startswith("$") and line[3:6] != "ROR"):
                continue
            try:
                order = parse_rudder_order(line)
            except NmeaError:
                self.errors += 1
                continue
            self.order = 0.0 if order is None else order
            if order is not None:
                self.last_valid_order = self.ship.t
                if self.watchdog:  # a valid order again: obey it
                    self.watchdog, self.watchdog_since = False, self.ship.t

    def check_watchdog(self) -> bool:
        """Trip the watchdog if no valid order came for more than ``order_timeout``
        (rudder ordered amidships); returns :attr:`watchdog`."""
        if not self.watchdog and self.ship.t - self.last_valid_order > self.order_timeout:
            self.watchdog, self.watchdog_since = True, self.ship.t
            self.watchdog_trips += 1
        if self.watchdog:
            self.order = 0.0
        return self.watchdog

    def alarm_sentences(self, utc=None) -> list[str]:
        """The watchdog's ``ALR`` sentence: raised (``A``) or clear (``V``), stamped with
        the time its state last changed.

        Parameters
        ----------
        utc : datetime.datetime, optional
            Wall-clock time now (default: now, UTC).
        """
        now = utc or datetime.datetime.now(datetime.UTC)
        changed = now - datetime.timedelta(seconds=max(self.ship.t - self.watchdog_since, 0.0))
        stamp = changed.strftime("%H%M%S.") + f"{changed.microsecond // 10000:02d}"
        number, text = WATCHDOG_ALARM
        return [format_sentence(self.talker, "ALR", [stamp, f"{number:03d}",
                                                     "A" if self.watchdog else "V", "V", text])]

    def advance(self, duration: float) -> None:
        """Move the ship under the current order; if the watchdog's time runs out on the
        way, the rudder is ordered amidships from the first step of ``dt`` that starts after
        it.

        Parameters
        ----------
        duration : float
            Time, s (a whole number of the ship's ``dt``).
        """
        self.check_watchdog()
        psi_before = self.ship.psi
        dt = self.ship.dt
        steps = int(round(positive("duration", duration) / dt))
        # steps that start by the deadline keep the order (as ``advance(dt)`` one by one)
        held = math.floor((self.last_valid_order + self.order_timeout - self.ship.t) / dt
                          + 1e-9) + 1
        if not self.watchdog and 0 < held < steps:  # the order expires on the way
            self.ship.advance(self.order, held * dt)
            self.check_watchdog()
            self.ship.advance(self.order, (steps - held) * dt)
        else:
            self.ship.advance(self.order, duration)
        self.check_watchdog()
        if self.track is not None:  # along the heading at the ship's speed (no sway, no current)
            self.track.advance(psi_before, self.ship.psi, self.speed, steps * dt)


def run_lockstep(pilot: NmeaAutopilot, ship: NmeaShip, *, rate: float = 10.0,
                 duration: float = 60.0, latency: int = 0) -> dict:
    """Autopilot and ship in one process, simulated time, sentences exchanged as text.

    Each tick the ship's sentences are fed to the autopilot, whose ``ROR`` the ship
    obeys (after ``latency`` ticks of delay), and the ship moves on by ``1/rate``.

    Parameters
    ----------
    pilot : NmeaAutopilot
    ship : NmeaShip
    rate : float
        Control rate, Hz (``1/rate`` a whole number of the ship's ``dt``).
    duration : float
        Simulated time, s.
    latency : int
        Ticks between an order leaving the autopilot and reaching the steering gear.

    Returns
    -------
    dict of ndarray
        ``t`` (s), ``psi`` (rad), ``r`` (rad/s), ``rudder`` (rad, reached) and
        ``order`` (rad, NaN when the autopilot was not steering), one per tick.
    """
    period = 1.0 / positive("rate", rate)
    n = int(round(positive("duration", duration) * rate))
    if latency < 0:
        raise InputError(f"latency must be >= 0 ticks, got {latency!r}")
    pipe: list[str] = []
    rows = np.empty((n + 1, 5))
    for k in range(n + 1):
        t = ship.ship.t
        pilot.feed_text("\n".join(ship.sentences()), t)
        order = pilot.order(t)
        rows[k] = t, ship.ship.psi, ship.ship.r, ship.ship.rudder, np.nan if order is None \
            else order
        pipe.append(pilot.sentence_for(order))
        if len(pipe) > latency:
            ship.obey(pipe.pop(0))
        if k < n:
            ship.advance(period)
    return dict(zip(("t", "psi", "r", "rudder", "order"), rows.T, strict=True))


def _loop(tick: Callable[[float, int], None], rate: float, duration: float | None,
          clock: Callable[[], float], sleep: Callable[[float], None],
          on_skip: Callable[[float, int], None] | None = None) -> int:
    """Call ``tick(t, periods)`` at every ``1/rate`` s of ``clock`` until ``duration``;
    returns the ticks done.

    ``periods`` is the number of periods since the previous tick: 1, or more after a
    stall. A tick that ends later than the next one's time does not make the loop catch
    up: the ticks whose time has passed are skipped (reported as ``on_skip(t, skipped)``)
    and the next tick is the present one, run at once.
    """
    period = 1.0 / positive("rate", rate)
    if duration is not None:
        positive("duration", duration)
    start = clock()
    ticks = slot = 0  # ticks done; index of the next tick's time, start + slot * period
    periods = 1
    while duration is None or slot * period < duration:
        tick(clock() - start, periods)
        ticks += 1
        slot += 1
        periods = 1
        now = clock() - start
        present = math.floor(now / period + 1e-9)  # the latest tick time passed
        if present > slot:  # a stall: skip the ticks missed, run the present one now
            skipped = present - slot
            if duration is not None:
                skipped = min(skipped, max(math.ceil(duration / period - 1e-9) - slot, 0))
            slot += skipped
            periods += skipped
            if on_skip is not None and skipped:
                on_skip(now, skipped)
        delay = start + slot * period - clock()
        if duration is not None:  # never sleep past the end of the run
            delay = min(delay, start + duration - clock())
        if delay > 0:
            sleep(delay)
    return ticks


def ship_alerts(ship: NmeaShip, **settings) -> AlertManager:
    """The steering gear's alarm (the watchdog, :data:`WATCHDOG_ALARM`) as an
    :class:`~coursekeeper.nmea.alarms.AlertManager` with the ship's talker.

    Parameters
    ----------
    ship : NmeaShip
        The simulated ship.
    **settings
        Further :class:`~coursekeeper.nmea.alarms.AlertManager` settings (``displays``,
        ``ack_talkers`` ...).
    """
    return AlertManager({"watchdog": WATCHDOG_ALARM}, talker=ship.talker, **settings)


def _send_with_alerts(link: UdpLink, lines: list[str], alarms: list[str], displays) -> None:
    """The tick's sentences and its alarms in one datagram to the peer; the alarms alone
    to each display (never more than 64 sentences in one datagram)."""
    link.send(lines + alarms)
    if alarms:
        for address in displays:
            link.send(alarms, to=address)


def _drain(link: UdpLink, handle: Callable, budget: float) -> None:
    """Hand every waiting datagram to ``handle(text, sender, arrival)``, for at most
    ``budget`` seconds of work (reading and handling); the rest stays queued for the next
    tick."""
    for text, sender, arrival in link.receive_from(until=time.perf_counter() + budget):
        handle(text, sender, arrival)


def run_autopilot(pilot: NmeaAutopilot, link: UdpLink, *, rate: float = 10.0,
                  duration: float | None = None, clock=time.monotonic, sleep=time.sleep,
                  on_tick: Callable | None = None, alarm_period: float = 1.0,
                  read_share: float = 0.5, on_skip: Callable | None = None,
                  alerts: AlertManager | None = None) -> int:
    """Serve the autopilot on a link: read sentences, send one ``ROR`` per tick and the
    alarms (:class:`~coursekeeper.nmea.alarms.AlertManager`: ``ALR`` and ``ALF`` at each
    change and every ``alarm_period`` while unacknowledged, the whole list every 30 s),
    with the order to the gear and alone to each display of ``alerts``; ``ACK``/``ACN``
    from the displays acknowledge them.

    Each datagram is fed at its arrival time (:meth:`UdpLink.receive_from`, on the
    tick's clock; one that arrives while the tick reads counts as the tick's time).
    When it stops, for whatever reason, the last order sent is amidships with status
    ``V``: the gear never holds a rudder angle of a pilot that is gone.
    Each tick reads every datagram waiting, but for at most ``read_share`` of the
    period (0.5: 25 ms at 20 Hz), so that a flood cannot delay the orders; what is
    left stays in the socket's buffer for the next tick (and beyond that buffer
    the kernel drops datagrams). At most :data:`DATAGRAM_LINES` sentences are read
    from one datagram (the rest are counted as refused). After a stall (a tick late by
    more than a period) the missed ticks are skipped, not fired in a burst: one order
    for the present, then the ordinary rate (:func:`_loop`).

    Parameters
    ----------
    pilot : NmeaAutopilot
        The autopilot.
    link : UdpLink
        The UDP link.
    rate : float, optional
        Ticks per second, Hz (default 10).
    duration : float, optional
        Run time, s; None runs until interrupted.
    clock : callable, optional
        Monotonic clock returning s (default :func:`time.monotonic`).
    sleep : callable, optional
        Sleep for a number of seconds (default :func:`time.sleep`).
    on_tick : callable, optional
        ``on_tick(t, pilot)``, called after each tick (logging).
    alarm_period : float, optional
        Repetition of unacknowledged alarms, s (when ``alerts`` is not given).
    read_share : float, optional
        Largest share of a tick spent reading datagrams, dimensionless in (0, 1].
    on_skip : callable, optional
        ``on_skip(t, skipped)``, called after a stall with the time, s, and the number of
        ticks skipped (logging).
    alerts : AlertManager, optional
        The alarms' state machines, displays and acknowledgement policy (default:
        :func:`~coursekeeper.nmea.alarms.autopilot_alerts` of ``pilot``, no display).

    Returns
    -------
    int
        Number of ticks.
    """
    positive("alarm_period", alarm_period)
    budget = positive("read_share", read_share) / positive("rate", rate)
    if alerts is None:
        alerts = autopilot_alerts(pilot, repeat_interval=alarm_period)
    adopted = [-math.inf]  # when it took the heading as setpoint, s

    def tick(t, periods):
        offset = link.clock() - t  # link clock minus tick clock, s

        def handle(text, sender, arrival):  # each datagram at its own arrival time
            text = alerts.take_commands(text, sender, t)
            pilot.feed_text(text, min(arrival - offset, t), sender, DATAGRAM_LINES)

        _drain(link, handle, budget)
        before = pilot.setpoint
        order = pilot.sentence(t)
        if before is None and pilot.setpoint is not None:  # heading hold on engage
            adopted[0] = t
        alerts.update(autopilot_conditions(pilot, t, adopted[0]), t)
        _send_with_alerts(link, [order], alerts.sentences(t), alerts.displays)
        if on_tick is not None:
            on_tick(t, pilot)

    try:
        return _loop(tick, rate, duration, clock, sleep, on_skip)
    finally:  # stopping (the duration, Ctrl-C, a failure): the rudder amidships, status V,
        # so that the gear does not hold the last order (the gear's watchdog then alarms)
        link.send([pilot.sentence_for(None)])


def run_ship(ship: NmeaShip, link: UdpLink, *, rate: float = 10.0,
             duration: float | None = None, clock=time.monotonic, sleep=time.sleep,
             on_tick: Callable | None = None, read_share: float = 0.5,
             alarm_period: float = 1.0, on_skip: Callable | None = None,
             alerts: AlertManager | None = None) -> int:
    """Serve the simulated ship on a link: obey orders, move ``1/rate``, send sensors
    (reading for at most ``read_share`` of the period, as :func:`run_autopilot`), and
    the watchdog's alarm (``ALR``/``ALF`` 010, :data:`WATCHDOG_ALARM`) at once when it
    trips or clears and every ``alarm_period`` while unacknowledged, to the pilot and
    to each display of ``alerts`` (whose ``ACK``/``ACN`` acknowledge it). After a stall
    the missed ticks are skipped (:func:`_loop`) and the ship moves on by the whole time
    missed in one tick.

    Parameters
    ----------
    ship : NmeaShip
        The simulated ship.
    link : UdpLink
        The UDP link.
    rate : float, optional
        Ticks per second, Hz (default 10).
    duration : float, optional
        Run time, s; None runs until interrupted.
    clock : callable, optional
        Monotonic clock returning s (default :func:`time.monotonic`).
    sleep : callable, optional
        Sleep for a number of seconds (default :func:`time.sleep`).
    on_tick : callable, optional
        ``on_tick(t, ship)``, called after each tick (logging).
    read_share : float, optional
        Largest share of a tick spent reading datagrams, dimensionless in (0, 1].
    alarm_period : float, optional
        Repetition of the unacknowledged watchdog alarm, s (when ``alerts`` is not given).
    on_skip : callable, optional
        ``on_skip(t, skipped)``, called after a stall with the time, s, and the number of
        ticks skipped (logging).
    alerts : AlertManager, optional
        The watchdog alarm's state machine, displays and acknowledgement policy (default:
        :func:`ship_alerts` of ``ship``, no display).

    Returns
    -------
    int
        Number of ticks.
    """
    period = 1.0 / positive("rate", rate)
    budget = positive("read_share", read_share) * period
    positive("alarm_period", alarm_period)
    if alerts is None:
        alerts = ship_alerts(ship, repeat_interval=alarm_period)

    def tick(t, periods):
        _drain(link, lambda text, sender, arrival: ship.obey(
            alerts.take_commands(text, sender, t)), budget)
        ship.advance(periods * period)
        alerts.update({"watchdog": ship.watchdog}, t)
        _send_with_alerts(link, ship.sentences(), alerts.sentences(t), alerts.displays)
        if on_tick is not None:
            on_tick(t, ship)

    return _loop(tick, rate, duration, clock, sleep, on_skip)


__all__ = ["AMIDSHIPS", "DATAGRAM_BYTES", "DATAGRAM_LINES", "LOOPBACK", "MAX_DATAGRAM",
           "ORDER_TIMEOUT",
           "RECEIVE_BUFFER", "SIGN_CONVENTION", "WATCHDOG_ALARM", "NmeaShip", "UdpLink",
           "autopilot_status", "parse_address", "parse_networks", "rudder_text",
           "run_autopilot", "run_lockstep", "run_ship", "ship_alerts", "ship_status"]
