"""The ship under a held rudder order, advanced on demand (for agents and real time).

The simulators of :mod:`coursekeeper.engine.simulate` and :mod:`coursekeeper.engine.batch`
integrate the autopilot with the plant as one ODE. An external controller (a
reinforcement-learning agent, an autopilot speaking NMEA 0183) instead decides
at its own instants and the ship moves in between under the last rudder order
(zero-order hold). :class:`HeldRudderFleet` is that plant for many ships at once
(numpy over ships), either

* eq 9 (a :class:`~coursekeeper.ship.steering.SteeringModel`) under the wave yaw moment
  of eq 14, state ``[r, psi, delta]``, or
* the surge-sway-roll-yaw truth model (a :class:`~coursekeeper.ship.truth.FourDofVessel`)
  under wave sway force, roll and yaw moments (``{"sway", "roll", "yaw"}``
  WaveLoads, e.g. :func:`coursekeeper.waves.rao.rao_wave_loads`), state
  ``[u, v, p, r, phi, psi, x, y, delta]``,

with the rudder machinery, integrated by fixed-step RK4 with the kernels of
:mod:`coursekeeper.engine.closed_loop` and :mod:`coursekeeper.ship.truth` and every wave load
advanced by its phase recurrence (:class:`~coursekeeper.engine.closed_loop.LoadPhasors`,
resynchronised every :data:`~coursekeeper.engine.closed_loop.RESYNC_EVERY` steps).
:class:`HeldRudderShip` is a fleet of one with scalar attributes.

Every ship's arithmetic is elementwise, so a ship computes the same numbers alone
or in a fleet.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.engine.closed_loop import (
    RESYNC_EVERY,
    LoadPhasors,
    applied_rudder,
    machinery_rates,
    plant_rhs,
)
from coursekeeper.numerics.rk4 import rk4_step
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.steering import SteeringModel
from coursekeeper.ship.truth import I_PSI, I_R, FourDofVessel, four_dof_rhs, initial_state
from coursekeeper.validation import InputError, finite, positive
from coursekeeper.waves.wave_load import WaveLoad, stack_loads

CHANNELS = ("sway", "roll", "yaw")
"""Wave-load channels of the truth model, in :func:`~coursekeeper.ship.truth.four_dof_rhs` order."""


def _channel(load, name: str):
    """The ``name`` WaveLoad of a truth-model load entry (a dict, or None for calm)."""
    if load is None:
        return None
    if not isinstance(load, dict) or not set(load) <= set(CHANNELS):
        raise InputError(f"truth-model loads must be dicts with keys from {CHANNELS} "
                         f"(or None), got {load!r}")
    return load.get(name)


class HeldRudderFleet:
    """Many ships (eq 9 or the truth model) and their rudder machinery under held orders.

    Parameters
    ----------
    plant : SteeringModel or FourDofVessel
        The ship model, shared by the fleet.
    loads : sequence
        One entry per ship: for eq 9 its wave yaw moment (WaveLoad, eq 14), for the
        truth model a dict of WaveLoads ``{"sway", "roll", "yaw"}`` (missing: calm);
        None for calm water. Its length is the number of ships.
    actuator : RudderActuator, optional
        Rudder machinery (35 deg saturation only, by default).
    dt : float
        RK4 step, s.
    psi0, r0 : float or array of shape (ships,)
        Initial headings (rad) and yaw rates (rad/s).
    """

    def __init__(self, plant: SteeringModel, loads, actuator: RudderActuator | None = None, *,
                 dt: float = 0.05, psi0=0.0, r0=0.0):
        if not isinstance(plant, (SteeringModel, FourDofVessel)):
            raise InputError(f"plant must be a SteeringModel or a FourDofVessel, got {plant!r}")
        self.actuator = RudderActuator() if actuator is None else actuator
        if not isinstance(self.actuator, RudderActuator):
            raise InputError(f"actuator must be a RudderActuator, got {actuator!r}")
        loads = list(loads)
        if not loads:
            raise InputError("loads must name at least one ship (None for calm water)")
        self.plant, self.dt, self.n_ships = plant, positive("dt", dt), len(loads)
        self._plant_p = plant.kernel_params()
        self._act_p = self.actuator.kernel_params()
        self.truth = isinstance(plant, FourDofVessel)
        # state layout and wave channels of the plant (chosen here, not in the time loop)
        if self.truth:
            self.i_r, self.i_psi, self.i_delta, self._rates = I_R, I_PSI, 8, self._truth_rates
            channels = [[_channel(w, c) for w in loads] for c in CHANNELS]
            self._start = initial_state(plant)
        else:
            self.i_r, self.i_psi, self.i_delta, self._rates = 0, 1, 2, self._one_dof_rates
            channels = [loads]
            self._start = np.zeros(2)
        self._waves = [LoadPhasors(*stack_loads(c), self.dt) for c in channels]
        self.state = np.zeros((self.n_ships, self._start.size + 1))
        """Plant state and machinery rudder angle (rad) of each ship (module docstring)."""
        self.state[:, :-1] = self._start
        self.state[:, self.i_r] = self._column("r0", r0)
        self.state[:, self.i_psi] = self._column("psi0", psi0)
        self.order = np.zeros(self.n_ships)
        """Rudder orders held now, rad (before saturation)."""
        self._f = [w.value() for w in self._waves]  # wave loads now, per channel
        self._steps = 0

    def _column(self, name, value) -> np.ndarray:
        a = np.asarray(value, dtype=float).ravel()
        if a.size not in (1, self.n_ships) or not np.all(np.isfinite(a)):
            raise InputError(f"{name} must be finite, one value or one per ship, got {value!r}")
        return np.broadcast_to(a, (self.n_ships,)).copy()

    @property
    def t(self) -> float:
        """Time since the fleet started, s."""
        return self._steps * self.dt

    @property
    def d(self) -> np.ndarray:
        """Wave yaw moments now, N m."""
        return self._f[-1]

    @property
    def psi_all(self) -> np.ndarray:
        """Headings, rad (not wrapped)."""
        return self.state[:, self.i_psi]

    @property
    def r_all(self) -> np.ndarray:
        """Yaw rates, rad/s."""
        return self.state[:, self.i_r]

    @property
    def rudder(self) -> np.ndarray:
        """Rudder angles reached, rad (saturated; the machinery state if it has dynamics)."""
        return np.asarray(applied_rudder(self.state[:, self.i_delta], self.order, self._act_p),
                          dtype=float)

    def advance(self, orders, duration: float) -> None:
        """Hold the rudder orders for a time, every ship advanced together.

        Parameters
        ----------
        orders : float or ndarray, shape (ships,)
            Rudder orders, rad: one for all ships, or one per ship.
        duration : float
            Time to hold them, s (a whole number of ``dt``).
        """
        self.order = self._column("order", orders)
        n = int(round(positive("duration", duration) / self.dt))
        if n < 1 or abs(n * self.dt - duration) > 1e-9 * duration:
            raise InputError(f"duration must be a whole number of dt={self.dt!r}, got {duration!r}")
        for _ in range(n):
            self._rk4_step()

    def restart(self, i: int, load, *, psi0: float = 0.0, r0: float = 0.0):
        """Start ship ``i`` afresh (a new episode) in the sea ``load``, at the fleet's time.

        Its components are shifted in phase by ``-w_e t`` so that, on the fleet's
        common clock, its sea starts now exactly as it would at ``t = 0``.

        Parameters
        ----------
        i : int
            Ship index.
        load : WaveLoad or dict
            Its new sea: the wave yaw moment, or for the truth-model fleet the loads of
            its channels (:data:`CHANNELS`); at most as many components as the fleet's.
        psi0 : float, optional
            Initial heading, rad.
        r0 : float, optional
            Initial yaw rate, rad/s.
        """
        parts = [_channel(load, c) for c in CHANNELS] if self.truth else [load]
        for w, part in zip(self._waves, parts, strict=True):
            omega, cos_amp, sin_amp, phase = (a[0] for a in stack_loads([part]))
            if omega.size > w.omega_e.shape[1]:
                raise InputError(f"load has {omega.size} components, more than the fleet's "
                                 f"{w.omega_e.shape[1]}")
            m = omega.size
            for a, src in zip((w.omega_e, w.cos_amp, w.sin_amp, w.phase),
                              (omega, cos_amp, sin_amp, phase - omega * self.t), strict=True):
                a[i] = 0.0
                a[i, :m] = src
            w.reset_row(i, self.t)
        self.state[i, :-1] = self._start
        self.state[i, -1] = 0.0
        self.state[i, self.i_r], self.state[i, self.i_psi] = finite("r0", r0), finite("psi0", psi0)
        self.order[i] = 0.0
        self._f = [w.value() for w in self._waves]

    def _one_dof_rates(self, y, f):
        r_dot, delta_dot, _ = plant_rhs(y[:, 0], y[:, 2], self.order, f[0], self._plant_p,
                                        self._act_p)
        rates = np.empty_like(y)
        rates[:, 0], rates[:, 1], rates[:, 2] = r_dot, y[:, 0], delta_dot  # eq 9, psi, machinery
        return rates

    def _truth_rates(self, y, f):
        applied, delta_dot = machinery_rates(y[:, 8], self.order, self._act_p)
        u = np.stack(np.broadcast_arrays(applied, *f), axis=-1)
        rates = np.empty_like(y)
        rates[:, :8] = four_dof_rhs(0.0, y[:, :8], u, self.plant, self._plant_p)
        rates[:, 8] = delta_dot  # machinery
        return rates

    def _rk4_step(self):
        h = self.dt
        halves, nexts = zip(*(w.advance() for w in self._waves), strict=True)
        self.state = rk4_step(lambda t, y, f: self._rates(y, f), self.t, self.state, h,
                              ((self._f,), (halves,), (nexts,)))
        self._steps += 1
        nexts = list(nexts)
        if self._steps % RESYNC_EVERY == 0:  # exact phases: no drift over long runs
            for c, w in enumerate(self._waves):
                w.resync(self.t)
                nexts[c] = w.value()
        self._f = nexts


class HeldRudderShip(HeldRudderFleet):
    """One ship under a held rudder order (:class:`HeldRudderFleet` of one, scalar attributes).

    Parameters
    ----------
    plant : SteeringModel or FourDofVessel
        The ship (eq 9 or the truth model).
    load : WaveLoad, dict of WaveLoad, or None
        Wave yaw moment (eq 14) for eq 9; ``{"sway", "roll", "yaw"}`` loads for the
        truth model; None for calm water.
    actuator : RudderActuator, optional
        Rudder machinery (35 deg saturation only, by default).
    dt : float
        RK4 step, s.
    psi0, r0 : float
        Initial heading (rad) and yaw rate (rad/s).
    """

    def __init__(self, plant, load=None, actuator: RudderActuator | None = None, *,
                 dt: float = 0.05, psi0: float = 0.0, r0: float = 0.0):
        if load is not None and not isinstance(load, (WaveLoad, dict)):
            raise InputError(f"load must be a WaveLoad, a dict of WaveLoads or None, "
                             f"got {load!r}")
        super().__init__(plant, [load], actuator, dt=dt, psi0=finite("psi0", psi0),
                         r0=finite("r0", r0))
        self.load = load

    @property
    def r(self) -> float:
        """Yaw rate, rad/s."""
        return float(self.state[0, self.i_r])

    @property
    def psi(self) -> float:
        """Heading, rad (not wrapped)."""
        return float(self.state[0, self.i_psi])

    @property
    def rudder(self) -> float:
        """Rudder angle reached, rad (saturated; the machinery state if it has dynamics)."""
        return float(super().rudder[0])

    @property
    def wave_moment(self) -> float:
        """Wave yaw moment now, N m."""
        return float(self.d[0])

    @property
    def rudder_order(self) -> float:
        """Rudder order held now, rad."""
        return float(self.order[0])

    def advance(self, order: float, duration: float) -> None:
        """Hold a rudder order for a time.

        Parameters
        ----------
        order : float
            Rudder order, rad.
        duration : float
            Time to hold it, s (a whole number of ``dt``).
        """
        super().advance(finite("order", order), duration)


__all__ = ["CHANNELS", "HeldRudderFleet", "HeldRudderShip"]
