"""Standard manoeuvres (turning circle, zig-zag) for both plant models, with IMO criteria.

A sanity check that a plant steers like a ship: the 35 deg turning circle (advance,
transfer, tactical diameter, steady yaw rate, speed and heel) and the zig-zag
(overshoot angles), run open loop with the rudder machinery rate-limited, on

* the 1-DOF model of eq 9 (constant speed, no sway: position by dead reckoning), and
* the surge-sway-roll-yaw truth model of :mod:`coursekeeper.truth`.

IMO Standards for Ship Manoeuvrability (Resolution MSC.137(76), 2002): advance
<= 4.5 L, tactical diameter <= 5 L; 10/10 zig-zag first overshoot <= 10 deg when
L/U < 10 s (this ship: 6.7 s), second <= 25 deg; 20/20 first overshoot <= 25 deg.
Rudder convention as everywhere: a positive rudder angle turns the bow to port, so
a turn to starboard uses a negative rudder.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .actuator import RudderActuator
from .steering import SteeringModel, yaw_acceleration
from .truth import I_PHI, I_PSI, I_R, I_U, I_X, I_Y, FourDofVessel, four_dof_rhs, initial_state
from .validation import positive

IMO = {
    "advance_per_L": 4.5,
    "tactical_diameter_per_L": 5.0,
    "zigzag10_first_overshoot_deg": 10.0,  # for L/U < 10 s
    "zigzag10_second_overshoot_deg": 25.0,
    "zigzag20_first_overshoot_deg": 25.0,
}
"""IMO MSC.137(76) limits used by :func:`imo_check`."""

MANOEUVRE_ACTUATOR = RudderActuator(max_angle=np.deg2rad(35.0), max_rate=np.deg2rad(20.0),
                                    time_constant=0.2)
"""Machinery of the manoeuvres: 35 deg, 20 deg/s, 0.2 s (the MSS demo's choice)."""


class _Plant:
    """State layout and right-hand side of one plant model for open-loop manoeuvres."""

    def __init__(self, model, speed: float | None = None):
        if isinstance(model, SteeringModel):
            self.speed = positive("speed", speed)
            self.n, self.i_r, self.i_psi, self.i_x, self.i_y = 4, 0, 1, 2, 3
            self.i_u = self.i_phi = None
            self.x0 = np.zeros(4)
            self.model = model
            self.f = self._one_dof
        elif isinstance(model, FourDofVessel):
            self.speed = model.vessel.speed
            self.n, self.i_r, self.i_psi, self.i_x, self.i_y = 8, I_R, I_PSI, I_X, I_Y
            self.i_u, self.i_phi = I_U, I_PHI
            self.x0 = initial_state(model)
            self.m_inv = np.linalg.inv(model.mass_matrix)
            self.model = model
            self.f = self._four_dof
        else:
            raise ValueError(f"plant must be a SteeringModel or a FourDofVessel, got {model!r}")

    def _one_dof(self, x, delta):
        r, psi = x[0], x[1]
        return np.array([yaw_acceleration(r, delta, 0.0, self.model), r,
                         self.speed * np.cos(psi), self.speed * np.sin(psi)])

    def _four_dof(self, x, delta):
        return four_dof_rhs(0.0, x, np.array([delta, 0.0, 0.0, 0.0]), self.model, self.m_inv)


def _run(plant: _Plant, rudder_order, duration, dt, actuator):
    """RK4 of plant + machinery under ``rudder_order(t, x, order) -> order`` (rad)."""
    n = int(round(duration / dt))
    x = np.concatenate([plant.x0, [0.0]])  # last: applied rudder
    xs = np.empty((n + 1, x.size))
    xs[0] = x
    order = 0.0

    def f(x, order):
        delta = actuator.saturate(x[-1])
        return np.concatenate([plant.f(x[:-1], delta), [actuator.derivative(x[-1], order)]])

    for k in range(n):
        order = rudder_order(k * dt, x, order)
        k1 = f(x, order)
        k2 = f(x + 0.5 * dt * k1, order)
        k3 = f(x + 0.5 * dt * k2, order)
        k4 = f(x + dt * k3, order)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        xs[k + 1] = x
    return np.arange(n + 1) * dt, xs


@dataclass(frozen=True)
class TurningCircle:
    """Result of a turning-circle manoeuvre (SI; heading change measured from the start)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    delta: np.ndarray
    advance: float
    transfer: float
    tactical_diameter: float
    steady_yaw_rate: float
    steady_speed: float
    steady_heel: float | None


def _at_heading_change(t, psi, values, change):
    """Linear interpolation of ``values`` where |psi - psi0| first reaches ``change``."""
    turned = np.abs(psi - psi[0])
    idx = np.flatnonzero(turned >= change)
    if idx.size == 0:
        return float("nan")
    i = idx[0]
    w = (change - turned[i - 1]) / (turned[i] - turned[i - 1])
    return float(values[i - 1] + w * (values[i] - values[i - 1]))


def turning_circle(model, *, speed: float | None = None, rudder: float = np.deg2rad(-35.0),
                   duration: float = 400.0, dt: float = 0.05,
                   actuator: RudderActuator = MANOEUVRE_ACTUATOR) -> TurningCircle:
    """Turning circle: rudder put over at ``t = 0`` and held.

    Parameters
    ----------
    model : SteeringModel or FourDofVessel
        Plant (for the 1-DOF model give ``speed``, m/s).
    rudder : float
        Rudder angle held, rad (negative: turn to starboard).
    duration, dt : float
        Length and RK4 step, s.
    """
    plant = _Plant(model, speed)
    t, xs = _run(plant, lambda t, x, o: rudder, duration, dt, actuator)
    psi, x, y = xs[:, plant.i_psi], xs[:, plant.i_x], xs[:, plant.i_y]
    last = t >= t[-1] - 30.0
    speed_t = (xs[:, plant.i_u] if plant.i_u is not None else np.full_like(t, plant.speed))
    return TurningCircle(
        t=t, x=x, y=y, psi=psi, delta=actuator.saturate(xs[:, -1]),
        advance=_at_heading_change(t, psi, x, np.pi / 2),
        transfer=abs(_at_heading_change(t, psi, y, np.pi / 2)),
        tactical_diameter=abs(_at_heading_change(t, psi, y, np.pi)),
        steady_yaw_rate=float(np.mean(xs[last, plant.i_r])),
        steady_speed=float(np.mean(speed_t[last])),
        steady_heel=None if plant.i_phi is None else float(np.mean(xs[last, plant.i_phi])),
    )


@dataclass(frozen=True)
class ZigZag:
    """Result of a zig-zag manoeuvre; overshoots in rad."""

    t: np.ndarray
    psi: np.ndarray
    delta: np.ndarray
    overshoots: tuple


def zigzag(model, *, speed: float | None = None, rudder: float = np.deg2rad(20.0),
           switch: float = np.deg2rad(20.0), duration: float = 200.0, dt: float = 0.05,
           actuator: RudderActuator = MANOEUVRE_ACTUATOR) -> ZigZag:
    """Zig-zag ``rudder/switch`` test (e.g. 20/20), first to starboard.

    The rudder is reversed each time the heading change passes ``switch`` in the
    direction it is turning; an overshoot is the heading excursion beyond
    ``switch`` after a reversal.
    """
    plant = _Plant(model, speed)
    state = {"sign": -1.0}  # -1: rudder to starboard (negative), ship turns to starboard
    psi0 = plant.x0[plant.i_psi]

    def order(t, x, current):
        turn = x[plant.i_psi] - psi0
        # turning to starboard (rudder < 0) until psi >= +switch, then reverse
        if state["sign"] < 0 and turn >= switch:
            state["sign"] = 1.0
        elif state["sign"] > 0 and turn <= -switch:
            state["sign"] = -1.0
        return state["sign"] * rudder

    t, xs = _run(plant, order, duration, dt, actuator)
    psi = xs[:, plant.i_psi] - psi0
    delta = actuator.saturate(xs[:, -1])
    # overshoots: extreme heading between successive rudder reversals
    reversals = np.flatnonzero(np.diff(np.sign(delta)) != 0)
    overshoots = []
    edges = [*reversals, len(t) - 1]
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        segment = psi[a:b + 1]
        extreme = segment.max() if segment[-1] > 0 else segment.min()
        overshoots.append(float(abs(extreme) - switch))
    return ZigZag(t=t, psi=psi, delta=delta, overshoots=tuple(o for o in overshoots if o > -switch))


def imo_check(lpp: float, circle: TurningCircle, zz10: ZigZag, zz20: ZigZag) -> dict:
    """Measured values beside the IMO limits, with pass/fail."""
    rows = {
        "advance_per_L": circle.advance / lpp,
        "tactical_diameter_per_L": circle.tactical_diameter / lpp,
        "zigzag10_first_overshoot_deg": np.rad2deg(zz10.overshoots[0]),
        "zigzag10_second_overshoot_deg": np.rad2deg(zz10.overshoots[1]),
        "zigzag20_first_overshoot_deg": np.rad2deg(zz20.overshoots[0]),
    }
    return {k: {"value": float(v), "limit": IMO[k], "passes": bool(v <= IMO[k])}
            for k, v in rows.items()}
