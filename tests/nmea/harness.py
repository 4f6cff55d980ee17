"""A reusable loopback attack harness: the real loops, an attacker, a display.

:func:`run` starts :func:`~coursekeeper.nmea.realtime.run_ship` and
:func:`~coursekeeper.nmea.realtime.run_autopilot` in threads on loopback UDP ports
(20 Hz each, the real clock, as ``coursekeeper shipsim`` and ``coursekeeper autopilot``
run them), with a display socket both send their alarms to, and an attacker that can
send after each gyro datagram of the ship (``attack(t, ship)`` returns what to send, when
and to whom) or flood from its own thread. It returns a :class:`Run`: the ship's
headings and rudder, the pilot's orders and status each tick, the alarms raised (the
alert managers), what the display heard, and the measures the attack tests judge: the
ship's turn, the time not steering, the largest order step.
"""

from __future__ import annotations

import math
import socket
import threading
import time
from dataclasses import dataclass, field

from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot
from coursekeeper.engine.stepper import HeldRudderShip
from coursekeeper.nmea.alarms import autopilot_alerts
from coursekeeper.nmea.autopilot import NmeaAutopilot
from coursekeeper.nmea.realtime import run_autopilot, run_ship
from coursekeeper.nmea.simulated_ship import NmeaShip, ship_alerts
from coursekeeper.nmea.udp_link import UdpLink
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.vessel import NAVAL_VESSEL

MODEL = NAVAL_VESSEL.steering_model()
DEG = math.pi / 180.0
RATE = 20.0



class FakeTime:
    """A clock that sleeps instantly, for the real-time loops' ``clock`` and ``sleep``
    (the loops then run as fast as the CPU allows, on simulated time)."""

    def __init__(self):
        self.now = 0.0

    def clock(self):
        return self.now

    def sleep(self, delay):
        self.now += delay


@dataclass
class Send:
    """One datagram of the attacker: ``payload`` to ``to`` (``"pilot"`` or ``"ship"``),
    ``delay`` s after the gyro datagram it answers."""

    payload: str | bytes
    to: str = "pilot"
    delay: float = 0.0


@dataclass
class Run:
    """What one harnessed run recorded."""

    psi0: float
    ship: list = field(default_factory=list)  # (t, psi, rudder, order obeyed, watchdog)
    pilot: list = field(default_factory=list)  # (t, status, last order, steered setpoint)
    display: list = field(default_factory=list)  # lines the display heard
    sent: int = 0  # attacker datagrams sent
    pilot_obj: NmeaAutopilot | None = None
    ship_obj: NmeaShip | None = None
    pilot_link: UdpLink | None = None
    alerts: object = None  # the pilot's AlertManager
    ship_alerts: object = None

    @property
    def turn(self) -> float:
        """Largest heading change of the ship from where it started, rad."""
        return max(abs(math.remainder(psi - self.psi0, 2 * math.pi)) for _, psi, *_ in self.ship)

    @property
    def not_steering(self) -> float:
        """Time the pilot did not steer after it first engaged, s."""
        states = [s for _, s, _, _ in self.pilot]
        first = next((i for i, s in enumerate(states) if s == "steering"), len(states))
        return sum(s != "steering" for s in states[first:]) / RATE

    @property
    def max_step(self) -> float:
        """Largest change of the order between consecutive steering ticks, rad."""
        orders = [o for _, s, o, _ in self.pilot]
        steps = [abs(b - a) for a, b in zip(orders, orders[1:], strict=False)
                 if a is not None and b is not None]
        return max(steps, default=0.0)

    def raised(self, name: str, after: float = 0.5) -> int:
        """How many times the pilot raised alarm ``name`` after ``after`` s (the sensor
        alarm rings at the start, before the first sensor datagram)."""
        return sum(t > after and s == "V" for t, s in self.alerts.alerts[name].history)

    def alarmed(self, after: float = 0.5) -> set:
        """Names of the pilot's alarms active at some time after ``after`` s (whichever
        check caught the attack: the sensor alarm, a source disagreement, steering)."""
        out = set()
        for name, alert in self.alerts.alerts.items():
            before = [s for t, s in alert.history if t <= after]
            later = [s for t, s in alert.history if t > after]
            if any(s in ("V", "S", "A") for s in before[-1:] + later):
                out.add(name)
        return out

    def display_alarms(self, number: int) -> list[str]:
        """Condition fields (``A``/``V``) of the display's ``ALR`` sentences of ``number``."""
        out = []
        for line in self.display:
            f = line.split("*")[0].split(",")
            if f[0][3:6] == "ALR" and f[2] == f"{number:03d}":
                out.append(f[3])
        return out


def _socket(host="127.0.0.1"):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((host, 0))
    return sock


def _drain(sock) -> list[str]:
    sock.setblocking(False)
    out = []
    try:
        while True:
            out += sock.recv(65535).decode("ascii", "replace").splitlines()
    except BlockingIOError:
        return out


def run(attack=None, *, duration: float = 3.0, pilot_duration: float | None = None,
        psi0: float = 0.0, setpoint: float | None = 0.0, gear_rate: float | None = None,
        order_timeout: float = 2.0, flood=None, stall: tuple | None = None,
        attacker_host: str = "127.0.0.1", **pilot_settings) -> Run:
    """One harnessed run on loopback.

    Parameters
    ----------
    attack : callable, optional
        ``attack(t, ship) -> list of Send``, called after each of the ship's datagrams.
    duration : float
        Run time of the ship, s.
    pilot_duration : float, optional
        Run time of the pilot, s (default ``duration``; shorter: the pilot dies).
    psi0 : float
        The ship's initial heading, rad.
    setpoint : float or None
        The pilot's setpoint, rad (None: heading hold on engage).
    gear_rate : float, optional
        Steering gear rate, rad/s, for the ship's gear and the pilot's order limit.
    order_timeout : float
        The ship's watchdog time, s.
    flood : (float, callable), optional
        ``(rate, payload(k))``: datagrams/s the attacker's thread sends to the pilot.
    stall : (float, float), optional
        ``(at, seconds)``: the pilot's tick at ``at`` s stalls that long.
    attacker_host : str
        Source address of the attacker (a loopback address).
    **pilot_settings
        Further :class:`NmeaAutopilot` settings.
    """
    gear = RudderActuator(max_angle=35 * DEG, max_rate=gear_rate) if gear_rate else None
    ship = NmeaShip(HeldRudderShip(MODEL, None, gear, dt=0.05, psi0=psi0),
                    order_timeout=order_timeout)
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(MODEL), setpoint=setpoint,
                          gear_rate=gear_rate, **pilot_settings)
    display, attacker = _socket(), _socket(attacker_host)
    ship_link = UdpLink(("127.0.0.1", 0), ("127.0.0.1", 9))
    pilot_link = UdpLink(("127.0.0.1", 0), ship_link.address)
    ship_link.send_to = pilot_link.address
    targets = {"pilot": pilot_link.address, "ship": ship_link.address}
    out = Run(psi0=psi0, pilot_obj=pilot, ship_obj=ship, pilot_link=pilot_link)
    out.alerts = autopilot_alerts(pilot, displays=[display.getsockname()])
    out.ship_alerts = ship_alerts(ship, displays=[display.getsockname()])
    lock, stop = threading.Lock(), threading.Event()

    def send(item: Send):
        payload = item.payload if isinstance(item.payload, bytes) else (
            item.payload + "\r\n").encode()
        with lock:
            attacker.sendto(payload, targets[item.to])
            out.sent += 1

    def on_ship_tick(t, s):
        out.ship.append((t, s.ship.psi, s.ship.rudder, s.order, s.watchdog))
        for item in (attack(t, s) if attack is not None else ()):
            if item.delay > 0:
                threading.Timer(item.delay, send, (item,)).start()
            else:
                send(item)

    def on_pilot_tick(t, p):
        out.pilot.append((t, p.status, p.last_order, p.steered_setpoint))
        if stall is not None and abs(t - stall[0]) < 0.5 / RATE:
            time.sleep(stall[1])

    def flooder():
        rate, payload = flood
        start, k = time.perf_counter(), 0
        while not stop.is_set():
            due = int((time.perf_counter() - start) * rate)
            while k < due and not stop.is_set():
                send(Send(payload(k)))
                k += 1
            time.sleep(0.002)

    with ship_link, pilot_link, display, attacker:
        threads = [threading.Thread(target=run_ship, args=(ship, ship_link), kwargs={
            "rate": RATE, "duration": duration, "on_tick": on_ship_tick,
            "alerts": out.ship_alerts})]
        if flood is not None:
            threads.append(threading.Thread(target=flooder))
        for thread in threads:
            thread.start()
        try:
            run_autopilot(pilot, pilot_link, rate=RATE, duration=pilot_duration or duration,
                          on_tick=on_pilot_tick, alerts=out.alerts)
        finally:
            threads[0].join()
            stop.set()
            for thread in threads[1:]:
                thread.join()
        time.sleep(0.1)  # late timers
        out.display = _drain(display)
    return out
