"""The ship under a held rudder order, advanced on demand (for agents and real time).

The simulators of :mod:`coursekeeper.simulate` and :mod:`coursekeeper.batch`
integrate the autopilot with the plant as one ODE. An external controller (a
reinforcement-learning agent, an autopilot speaking NMEA 0183) instead decides
at its own instants and the ship moves in between under the last rudder order
(zero-order hold). :class:`HeldRudderShip` is that plant: eq 9 with the rudder
machinery and the heading, integrated by fixed-step RK4 with the kernels of
:mod:`coursekeeper.closed_loop` and the wave moment advanced by its phase
recurrence (:class:`~coursekeeper.closed_loop.LoadPhasors`, resynchronised every
:data:`~coursekeeper.closed_loop.RESYNC_EVERY` steps).
"""

from __future__ import annotations

import numpy as np

from .actuator import RudderActuator
from .closed_loop import RESYNC_EVERY, LoadPhasors, applied_rudder, plant_rhs
from .steering import SteeringModel
from .validation import finite, positive
from .wave_load import WaveLoad


class HeldRudderShip:
    """Eq 9, the rudder machinery and the heading under a held rudder order.

    Parameters
    ----------
    plant : SteeringModel
        The ship (eq 9).
    load : WaveLoad or None
        Wave yaw moment (eq 14); None for calm water.
    actuator : RudderActuator, optional
        Rudder machinery (35 deg saturation only, by default).
    dt : float
        RK4 step, s.
    psi0, r0 : float
        Initial heading (rad) and yaw rate (rad/s).
    """

    def __init__(self, plant: SteeringModel, load: WaveLoad | None = None,
                 actuator: RudderActuator | None = None, *, dt: float = 0.05,
                 psi0: float = 0.0, r0: float = 0.0):
        if not isinstance(plant, SteeringModel):
            raise ValueError(f"plant must be a SteeringModel, got {plant!r}")
        if load is not None and not isinstance(load, WaveLoad):
            raise ValueError(f"load must be a WaveLoad or None, got {load!r}")
        self.actuator = RudderActuator() if actuator is None else actuator
        if not isinstance(self.actuator, RudderActuator):
            raise ValueError(f"actuator must be a RudderActuator, got {actuator!r}")
        self.plant, self.load, self.dt = plant, load, positive("dt", dt)
        self._plant_p = plant.kernel_params()
        self._act_p = self.actuator.kernel_params()
        comps = (np.zeros((1, 0)),) * 4 if load is None else tuple(
            a[None] for a in (load.omega_e, load.cos_amp, load.sin_amp, load.phase))
        self._waves = LoadPhasors(*comps, self.dt)
        self.state = np.array([finite("r0", r0), finite("psi0", psi0), 0.0])
        """``[r (rad/s), psi (rad), machinery rudder angle (rad)]``."""
        self.order = 0.0
        """Rudder order held now, rad (before saturation)."""
        self.d = float(self._waves.value()[0])
        """Wave yaw moment now, N m."""
        self._steps = 0

    @property
    def t(self) -> float:
        """Time since the start, s."""
        return self._steps * self.dt

    @property
    def r(self) -> float:
        """Yaw rate, rad/s."""
        return float(self.state[0])

    @property
    def psi(self) -> float:
        """Heading, rad (not wrapped)."""
        return float(self.state[1])

    @property
    def rudder(self) -> float:
        """Rudder angle reached, rad (saturated; the machinery state if it has dynamics)."""
        return float(applied_rudder(self.state[2], self.order, self._act_p))

    def advance(self, order: float, duration: float) -> None:
        """Hold the rudder ``order`` (rad) for ``duration`` seconds (a whole number of ``dt``)."""
        self.order = finite("order", order)
        n = int(round(positive("duration", duration) / self.dt))
        if n < 1 or abs(n * self.dt - duration) > 1e-9 * duration:
            raise ValueError(f"duration must be a whole number of dt={self.dt!r}, got {duration!r}")
        for _ in range(n):
            self._rk4_step()

    def _rates(self, y, d):
        r_dot, delta_dot, _ = plant_rhs(y[0], y[2], self.order, d, self._plant_p, self._act_p)
        return np.array([r_dot, y[0], delta_dot])  # eq 9, heading, machinery

    def _rk4_step(self):
        h = self.dt
        d_half, d_next = (float(v[0]) for v in self._waves.advance())
        y = self.state
        k1 = self._rates(y, self.d)
        k2 = self._rates(y + 0.5 * h * k1, d_half)
        k3 = self._rates(y + 0.5 * h * k2, d_half)
        k4 = self._rates(y + h * k3, d_next)
        self.state = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        self._steps += 1
        if self._steps % RESYNC_EVERY == 0:  # exact phases: no drift over long runs
            self._waves.resync(self.t)
            d_next = float(self._waves.value()[0])
        self.d = d_next
