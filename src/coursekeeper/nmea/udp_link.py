"""NMEA 0183 over UDP: one socket that hears allowed senders only, and its addresses.

:class:`UdpLink` is one UDP socket that receives NMEA datagrams on ``listen`` from allowed
senders only (this machine unless told, :data:`LOOPBACK`) and sends to ``send`` (the usual
transport of NMEA 0183 on a ship's network, e.g. port 10110). It refuses datagrams longer
than :data:`DATAGRAM_BYTES` whole, stamps each datagram with its arrival time (the kernel's
receive time stamp where the system gives one) and asks for a receive buffer sized for a
flood (:data:`RECEIVE_BUFFER`). :func:`parse_address` and :func:`parse_networks` read the
addresses and networks of the command line. The real-time loops that serve a link are
:mod:`coursekeeper.nmea.realtime`.
"""

from __future__ import annotations

import ipaddress
import socket
import struct
import sys
import time

from coursekeeper.validation import InputError, positive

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


__all__ = ["DATAGRAM_BYTES", "DATAGRAM_LINES", "LOOPBACK", "MAX_DATAGRAM", "RECEIVE_BUFFER",
           "UdpLink", "parse_address", "parse_networks"]
