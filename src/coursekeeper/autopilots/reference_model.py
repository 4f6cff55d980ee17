"""A third-order reference model for heading changes, with turn-rate and turn-acceleration
limits (or a turn-radius setting).

A course change given to an autopilot as a step asks the rudder for everything at once;
a reference model turns the step into a smooth, feasible heading ``psi_d(t)`` with its
rate ``r_d`` and acceleration ``rdot_d``. The linear model is a first-order low-pass
filter in cascade with a mass-damper-spring (Fossen 2011, sec. 12.1.1, eq 12.12 for one
degree of freedom)::

    psi_d''' + (2 zeta + 1) w psi_d'' + (2 zeta + 1) w^2 psi_d' + w^3 psi_d = w^3 psi_r

that is ``psi_d / psi_r = w^3 / ((s + w)(s^2 + 2 zeta w s + w^2))``. Its state is the
low-pass output ``psi_f`` and the mass-damper-spring's ``psi_d, r_d``::

    psi_f' = w (psi_r - psi_f)
    psi_d' = r_d
    r_d'   = rdot_d = sat_a(w^2 (psi_f - psi_d) - 2 zeta w r_d)

The saturation of the turn acceleration (``|rdot_d| <= rdot_max``) and of the turn rate
(``|r_d| <= r_max``: no acceleration away from zero once the rate is at its limit) sit
inside the model (Fossen 2011, sec. 12.1.1, "saturating elements"), so ``psi_d``, ``r_d``
and ``rdot_d`` stay consistent: ``r_d`` is the derivative of ``psi_d`` and ``rdot_d`` that
of ``r_d``, to the accuracy of the model's RK4 integration (its step is bounded by the
model's own stability, :func:`_stable_step`). A turn-radius setting ``R`` at speed ``U``
is the rate limit ``r_max = U / R`` (:func:`turn_rate_for_radius`).

A command is taken the short way round: the change is ``wrap_angle(psi_command - psi_d)``
(:func:`coursekeeper.units.wrap_angle`), so 350 deg from 0 deg is a turn of -10 deg. The
reference heading itself is continuous (not wrapped): it ends at the command modulo 2 pi.

Use in the simulator: :meth:`HeadingReference.setpoint` gives a
:class:`ReferenceSetpoint`, a callable ``psi_d(t)`` with ``rate(t)`` and
``acceleration(t)`` for a course change at ``t0`` that
:func:`coursekeeper.engine.simulate.simulate` (and the batch and 4-DOF simulators) take as
their ``setpoint``: the autopilots track the reference and feed its rate and acceleration
forward (:mod:`coursekeeper.autopilots.smc`, :mod:`coursekeeper.autopilots.pid`). In real
time, :meth:`HeadingReference.step` gives ``(psi_d, r_d, rdot_d)`` for
:meth:`coursekeeper.autopilots.base.Autopilot.step` (the NMEA autopilot's ``reference``).

References
----------
T. I. Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, Wiley, 2011,
sec. 12.1 (reference models for trajectory generation), sec. 12.1.1 (saturating elements).
"""

from __future__ import annotations

import math

import numpy as np

from coursekeeper.numerics.rk4 import rk4_step
from coursekeeper.units import wrap_angle
from coursekeeper.validation import InputError, finite, positive


def turn_rate_for_radius(speed: float, radius: float) -> float:
    """Turn-rate limit of a turn-radius setting: ``r_max = U / R``.

    Parameters
    ----------
    speed : float
        Ship speed ``U``, m/s.
    radius : float
        Turn radius ``R``, m.

    Returns
    -------
    float
        Turn-rate limit, rad/s.
    """
    return positive("speed", speed) / positive("radius", radius)


def _stable_step(omega, zeta):
    """Largest RK4 step of the model, s: RK4 is stable for ``|lambda h| < 2.78`` and the
    model's fastest pole is below ``(2 zeta + 1) omega``; a larger step can lock the
    saturated acceleration into a fixed point of the RK4 map (the heading then stops
    short while rate and acceleration stay non-zero)."""
    return 1.0 / ((2.0 * zeta + 1.0) * omega)


def _limit(name, value):
    return math.inf if value is None else positive(name, value)


def _acceleration(y, omega, zeta, max_rate, max_acceleration):
    """The saturated turn acceleration ``rdot_d`` of state ``y = (psi_f, psi_d, r_d)``."""
    psi_f, psi_d, r_d = float(y[0]), float(y[1]), float(y[2])
    a = omega * omega * (psi_f - psi_d) - 2.0 * zeta * omega * r_d
    a = min(max(a, -max_acceleration), max_acceleration)
    if (r_d >= max_rate and a > 0.0) or (r_d <= -max_rate and a < 0.0):
        a = 0.0
    return a


def _rhs(omega, zeta, max_rate, max_acceleration):
    def f(t, y, target):
        a = _acceleration(y, omega, zeta, max_rate, max_acceleration)
        return np.array([omega * (target - y[0]), y[2], a])
    return f


def _advance(f, t, y, t_end, target, max_step, max_rate):
    """Integrate ``y`` from ``t`` to ``t_end`` by RK4 steps of at most ``max_step``."""
    span = t_end - t
    if span <= 0.0:
        return y
    n = max(1, math.ceil(span / max_step - 1e-9))
    h = span / n
    u = ((target,), (target,), (target,))
    for k in range(n):
        y = rk4_step(f, t + k * h, y, h, u)
        y[2] = min(max(y[2], -max_rate), max_rate)
    return y


def reference_trajectory(t, psi0: float, psi_command: float, omega: float, zeta: float = 1.0,
                         max_rate: float | None = None, max_acceleration: float | None = None,
                         t0: float = 0.0, max_step: float = 0.05):
    """Reference heading, rate and acceleration of one course change, at the times ``t``.

    The model rests at ``psi0`` until ``t0``, when ``psi_command`` is given (a step of
    ``wrap_angle(psi_command - psi0)``, the short way round).

    Parameters
    ----------
    t : float or array_like
        Times, s (any order; evaluated on their sorted union).
    psi0 : float
        Heading before the change, rad.
    psi_command : float
        Commanded new heading, rad.
    omega : float
        Natural frequency ``w`` of the model, rad/s.
    zeta : float
        Relative damping of the mass-damper-spring (1: critical).
    max_rate : float, optional
        Turn-rate limit ``r_max``, rad/s (none if omitted).
    max_acceleration : float, optional
        Turn-acceleration limit ``rdot_max``, rad/s^2 (none if omitted).
    t0 : float
        Time of the command, s.
    max_step : float
        Largest RK4 step between consecutive times, s.

    Returns
    -------
    psi_d, r_d, rdot_d : ndarray
        Reference heading, rad (continuous, not wrapped), rate, rad/s, and acceleration,
        rad/s^2, in the shape of ``t``.
    """
    omega, zeta = positive("omega", omega), positive("zeta", zeta)
    max_rate, max_acceleration = _limit("max_rate", max_rate), \
        _limit("max_acceleration", max_acceleration)
    psi0, t0 = finite("psi0", psi0), finite("t0", t0)
    max_step = min(positive("max_step", max_step), _stable_step(omega, zeta))
    target = psi0 + float(wrap_angle(finite("psi_command", psi_command) - psi0))
    times = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(times)):
        raise InputError("t must be finite")
    flat = times.ravel()
    order = np.argsort(flat, kind="stable")
    f = _rhs(omega, zeta, max_rate, max_acceleration)
    y = np.array([psi0, psi0, 0.0])
    now = t0
    out = np.empty((flat.size, 3))
    for i in order:
        ti = flat[i]
        if ti <= t0:
            out[i] = psi0, 0.0, 0.0
            continue
        y = _advance(f, now, y, ti, target, max_step, max_rate)
        now = ti
        out[i] = y[1], y[2], _acceleration(y, omega, zeta, max_rate, max_acceleration)
    shape = times.shape
    return out[:, 0].reshape(shape), out[:, 1].reshape(shape), out[:, 2].reshape(shape)


class ReferenceSetpoint:
    """A course change as a setpoint schedule ``psi_d(t)`` for the simulator.

    The reference model's trajectory, computed once on a fine grid from the command time
    until it has settled, and interpolated linearly; before ``t0`` it is ``psi0`` and after
    the grid the final heading. An instance is the callable ``setpoint`` of
    :func:`coursekeeper.engine.simulate.simulate`. Usually made by
    :meth:`HeadingReference.setpoint`.

    Parameters
    ----------
    t, psi_d, r_d, rdot_d : ndarray
        Grid times, s (increasing, from ``t0``), and the reference heading, rad, rate,
        rad/s, and acceleration, rad/s^2, on them.
    """

    def __init__(self, t, psi_d, r_d, rdot_d):
        self.t = np.asarray(t, dtype=float)
        self.psi_d = np.asarray(psi_d, dtype=float)
        self.r_d = np.asarray(r_d, dtype=float)
        self.rdot_d = np.asarray(rdot_d, dtype=float)
        if self.t.ndim != 1 or self.t.size < 2 or np.any(np.diff(self.t) <= 0) or \
                not all(a.shape == self.t.shape for a in (self.psi_d, self.r_d, self.rdot_d)):
            raise InputError("ReferenceSetpoint needs increasing times and one value per time")

    def __call__(self, t):
        """Reference heading at ``t``, rad.

        Parameters
        ----------
        t : float or array_like
            Time, s.
        """
        return np.interp(t, self.t, self.psi_d)

    def rate(self, t):
        """Reference turn rate at ``t``, rad/s (zero outside the grid).

        Parameters
        ----------
        t : float or array_like
            Time, s.
        """
        return np.interp(t, self.t, self.r_d, left=0.0, right=0.0)

    def acceleration(self, t):
        """Reference turn acceleration at ``t``, rad/s^2 (zero outside the grid).

        Parameters
        ----------
        t : float or array_like
            Time, s.
        """
        return np.interp(t, self.t, self.rdot_d, left=0.0, right=0.0)


class HeadingReference:
    """Third-order heading reference model with turn-rate and turn-acceleration limits.

    See the module docstring for the equations (Fossen 2011, sec. 12.1). Between calls of
    :meth:`step` the state is integrated by RK4
    (:func:`coursekeeper.numerics.rk4.rk4_step`) in steps of at most ``max_step``.

    Parameters
    ----------
    omega : float
        Natural frequency ``w``, rad/s.
    zeta : float
        Relative damping of the mass-damper-spring (1: critical, no overshoot).
    max_rate : float, optional
        Turn-rate limit ``r_max``, rad/s (none if omitted); see :meth:`for_turn_radius`.
    max_acceleration : float, optional
        Turn-acceleration limit ``rdot_max``, rad/s^2 (none if omitted).
    max_step : float
        Largest RK4 step, s (at most ``1 / ((2 zeta + 1) omega)``, which keeps RK4 stable).
    """

    def __init__(self, omega: float, zeta: float = 1.0, max_rate: float | None = None,
                 max_acceleration: float | None = None, max_step: float = 0.05):
        self.omega = positive("omega", omega)
        self.zeta = positive("zeta", zeta)
        self.max_rate = _limit("max_rate", max_rate)
        self.max_acceleration = _limit("max_acceleration", max_acceleration)
        self.max_step = min(positive("max_step", max_step), _stable_step(self.omega, self.zeta))
        self._f = _rhs(self.omega, self.zeta, self.max_rate, self.max_acceleration)
        self.reset(0.0)

    @classmethod
    def for_turn_radius(cls, speed: float, radius: float, omega: float, zeta: float = 1.0,
                        max_acceleration: float | None = None, max_step: float = 0.05):
        """A reference model whose rate limit is the turn radius ``R``: ``r_max = U / R``.

        Parameters
        ----------
        speed : float
            Ship speed ``U``, m/s.
        radius : float
            Turn radius ``R``, m.
        omega : float
            Natural frequency ``w``, rad/s.
        zeta : float
            Relative damping.
        max_acceleration : float, optional
            Turn-acceleration limit, rad/s^2.
        max_step : float
            Largest RK4 step, s.

        Returns
        -------
        HeadingReference
        """
        return cls(omega, zeta, turn_rate_for_radius(speed, radius), max_acceleration, max_step)

    def reset(self, psi0: float, r0: float = 0.0) -> None:
        """Start the model at heading ``psi0`` turning at ``r0`` (clipped to the rate limit)
        without acceleration; the next :meth:`step` starts its clock.

        At rest by default. A turn in progress (an autopilot re-engaging mid-turn) starts
        from the measured rate, so that the reference does not stop the turn: the
        low-pass state is set where the acceleration is zero,
        ``psi_f = psi0 + 2 zeta r0 / omega``.

        Parameters
        ----------
        psi0 : float
            Heading, rad.
        r0 : float
            Turn rate, rad/s.
        """
        psi0 = finite("psi0", psi0)
        r0 = min(max(finite("r0", r0), -self.max_rate), self.max_rate)
        psi_f = psi0 + 2.0 * self.zeta * r0 / self.omega
        self._y = np.array([psi_f, psi0, r0])
        self._target = psi_f
        self._t = None

    def _outputs(self):
        a = _acceleration(self._y, self.omega, self.zeta, self.max_rate, self.max_acceleration)
        return float(self._y[1]), float(self._y[2]), a

    def step(self, t: float, psi_command: float):
        """Advance the model to time ``t`` and take the command given at ``t``.

        The interval since the previous call runs under the previous command (the
        first call after :meth:`reset` only starts the clock); ``psi_command`` applies
        from ``t`` on, taken the short way round from the current reference heading.

        Parameters
        ----------
        t : float
            Time, s (not before the previous call's).
        psi_command : float
            Commanded heading, rad.

        Returns
        -------
        psi_d, r_d, rdot_d : float
            Reference heading, rad (continuous), rate, rad/s, and acceleration, rad/s^2,
            at ``t``.
        """
        t, psi_command = finite("t", t), finite("psi_command", psi_command)
        if self._t is not None:
            if t < self._t:
                raise InputError(f"t = {t} s is before the previous step's {self._t} s")
            self._y = _advance(self._f, self._t, self._y, t, self._target, self.max_step,
                               self.max_rate)
        self._t = t
        self._target = float(self._y[1] + wrap_angle(psi_command - self._y[1]))
        return self._outputs()

    def trajectory(self, t, psi0: float, psi_command: float, t0: float = 0.0):
        """This model's :func:`reference_trajectory` (the model's own state is untouched).

        Parameters
        ----------
        t : float or array_like
            Times, s.
        psi0 : float
            Heading before the change, rad.
        psi_command : float
            Commanded heading, rad.
        t0 : float
            Time of the command, s.

        Returns
        -------
        psi_d, r_d, rdot_d : ndarray
        """
        return reference_trajectory(t, psi0, psi_command, self.omega, self.zeta,
                                    _none(self.max_rate), _none(self.max_acceleration), t0,
                                    self.max_step)

    def setpoint(self, psi0: float, psi_command: float, t0: float = 0.0, dt: float = 0.01,
                 tolerance: float = 1e-9, horizon: float = 1e5) -> ReferenceSetpoint:
        """The course change ``psi0 -> psi_command`` at ``t0`` as a simulator setpoint.

        Parameters
        ----------
        psi0 : float
            Heading before the change, rad.
        psi_command : float
            Commanded heading, rad.
        t0 : float
            Time of the command, s.
        dt : float
            Grid step, s.
        tolerance : float
            The grid ends once the heading is within ``tolerance`` rad of the command and
            rate and acceleration are below ``tolerance`` (per s, per s^2).
        horizon : float
            Longest grid, s, if it has not settled before.

        Returns
        -------
        ReferenceSetpoint
            Callable ``psi_d(t)``, rad, for :func:`coursekeeper.engine.simulate.simulate`.
        """
        dt, tolerance = positive("dt", dt), positive("tolerance", tolerance)
        horizon = positive("horizon", horizon)
        psi0, t0 = finite("psi0", psi0), finite("t0", t0)
        target = psi0 + float(wrap_angle(finite("psi_command", psi_command) - psi0))
        h = min(dt, self.max_step)
        y = np.array([psi0, psi0, 0.0])
        rows = [(t0, psi0, 0.0, 0.0)]
        k = 0
        while True:
            y = _advance(self._f, t0 + k * h, y, t0 + (k + 1) * h, target, h, self.max_rate)
            k += 1
            a = _acceleration(y, self.omega, self.zeta, self.max_rate, self.max_acceleration)
            rows.append((t0 + k * h, y[1], y[2], a))
            settled = (abs(y[1] - target) < tolerance and abs(y[0] - target) < tolerance
                       and abs(y[2]) < tolerance and abs(a) < tolerance)
            if settled or k * h >= horizon:
                break
        grid = np.array(rows)
        return ReferenceSetpoint(grid[:, 0], grid[:, 1], grid[:, 2], grid[:, 3])


def _none(limit):
    return None if math.isinf(limit) else limit


__all__ = ["HeadingReference", "ReferenceSetpoint", "reference_trajectory",
           "turn_rate_for_radius"]
