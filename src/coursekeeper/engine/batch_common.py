"""What the compiled batch engine and the generic path share: the checks of a batch's
inputs (run length, setpoints, loads, per-ship columns), the heading reference's samples,
and :class:`BatchResult`.

:mod:`coursekeeper.engine.batch` re-exports every public name; the generic path
(:mod:`coursekeeper.engine.generic`) imports them from here, so that the two engines do
not import each other.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from coursekeeper.engine.results import SignalAttributes, SimulationResult
from coursekeeper.validation import InputError, positive
from coursekeeper.waves.wave_load import WaveLoad, stack_loads

__all__ = ["BatchResult", "reference_samples", "setpoint_table", "step_counts"]


def step_counts(duration: float, dt: float, output_dt: float | None) -> tuple[int, int]:
    """Number of steps and steps between stored samples, with clear errors.

    Parameters
    ----------
    duration, dt : float
        Length of the run and step, s (a whole number of steps).
    output_dt : float or None
        Interval between stored samples, s (a multiple of ``dt``; None: ``dt``).
    """
    duration, dt = positive("duration", duration), positive("dt", dt)
    n_steps = int(round(duration / dt))
    if n_steps < 1 or abs(n_steps * dt - duration) > 1e-9 * duration:
        raise InputError(f"duration must be a whole number of steps dt={dt!r}, got {duration!r}")
    every = 1 if output_dt is None else int(round(positive("output_dt", output_dt) / dt))
    if every < 1 or abs(every * dt - (output_dt or dt)) > 1e-9 * dt:
        raise InputError(f"output_dt must be a multiple of dt={dt!r}, got {output_dt!r}")
    return n_steps, every


def reference_samples(setpoint, t):
    """The heading reference ``(psi_d, r_d, rdot_d)`` of a setpoint at the times ``t``.

    A setpoint is a number (course keeping: zero rate and acceleration), a schedule
    ``psi_d(t)`` (a callable, evaluated time by time: it may take scalars only; zero
    rate and acceleration, the autopilots track its heading only), or a *reference*: a
    callable that also has ``rate(t)`` and ``acceleration(t)`` methods, all three taking
    arrays of times, as a course-changing reference
    (:class:`~coursekeeper.autopilots.reference_model.ReferenceSetpoint`) has; its rate
    and acceleration the autopilots feed forward.

    Parameters
    ----------
    setpoint : float or callable
        Heading setpoint, rad, or a schedule or reference of the time, s.
    t : float or array_like
        Times, s.

    Returns
    -------
    tuple of ndarray
        ``psi_d`` (rad), ``r_d`` (rad/s) and ``rdot_d`` (rad/s^2), each of the shape of
        ``t``.
    """
    t = np.asarray(t, dtype=float)
    if not callable(setpoint):
        return np.full(t.shape, float(setpoint)), np.zeros(t.shape), np.zeros(t.shape)
    rate, acceleration = getattr(setpoint, "rate", None), getattr(setpoint, "acceleration", None)
    if callable(rate) and callable(acceleration):
        return tuple(np.broadcast_to(np.asarray(f(t), dtype=float), t.shape).copy()
                     for f in (setpoint, rate, acceleration))
    psi_d = np.array([setpoint(ti) for ti in t.ravel().tolist()], dtype=float).reshape(t.shape)
    return psi_d, np.zeros(t.shape), np.zeros(t.shape)


def setpoint_table(setpoint: Callable, dt: float, n_steps: int) -> np.ndarray:
    """Heading reference at ``t``, ``t + dt/2``, ``t + dt`` of every step ``t = k dt``.

    Columns 0-2 hold the heading ``psi_d`` (rad), 3-5 the turn rate ``r_d`` (rad/s) and
    6-8 the turn acceleration ``rdot_d`` (rad/s^2) at the three times (zero rate and
    acceleration for a plain schedule, see :func:`reference_samples`). Row ``n_steps``
    holds the values at ``n_steps dt`` in columns 0, 3 and 6 (the final sample).

    Parameters
    ----------
    setpoint : callable
        Heading setpoint ``psi_d(t)``, rad, of the time ``t``, s (scalar), or a reference
        with ``rate`` and ``acceleration`` (:func:`reference_samples`).
    dt : float
        Integration step, s.
    n_steps : int
        Number of steps.

    Returns
    -------
    ndarray, shape (n_steps + 1, 9)
        Reference heading, rate and acceleration (rad, rad/s, rad/s^2).
    """
    table = np.empty((n_steps + 1, 9))
    t = np.arange(n_steps) * dt
    for q, times in enumerate((t, t + 0.5 * dt, t + dt)):
        for column, values in enumerate(reference_samples(setpoint, times)):
            table[:n_steps, 3 * column + q] = values
    for column, value in enumerate(reference_samples(setpoint, n_steps * dt)):
        table[n_steps, 3 * column:3 * column + 3] = value
    if not np.all(np.isfinite(table)):
        raise InputError("setpoint must be finite at every time")
    return table


@dataclass(frozen=True)
class BatchResult(SignalAttributes):
    """Outcome of a batch, labelled: ships first, then time.

    Attributes
    ----------
    metrics : dict of str to ndarray, each shape (ships,)
        The metrics of :func:`coursekeeper.engine.metrics.compute_metrics` for every ship,
        accumulated over every step (``ndo_error_fraction`` only for observer kinds).
    t : ndarray, shape (n_t,), or None
        Output times, s (None with ``output="metrics"``).
    signals : dict of str to ndarray, each shape (ships, n_t)
        As :class:`~coursekeeper.engine.results.SimulationResult` (empty for metrics only).
    max_angle : float
        Rudder limit, rad.
    info : dict
        How the batch was run (engine, step, kind, ships, components, ...).
    """

    metrics: dict
    t: np.ndarray | None = None
    signals: dict = field(default_factory=dict)
    max_angle: float = float(np.deg2rad(35.0))
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return self.n_ships

    @property
    def n_ships(self) -> int:
        """Number of ships."""
        return int(self.info["ships"])

    def ship_metrics(self, i: int) -> dict:
        """Metrics of ship ``i`` as plain floats.

        Parameters
        ----------
        i : int
            Ship index, ``0 <= i < n_ships``.
        """
        return {name: float(values[i]) for name, values in self.metrics.items()}

    def ship(self, i: int):
        """Ship ``i`` as a :class:`~coursekeeper.engine.results.SimulationResult` (time series).

        Parameters
        ----------
        i : int
            Ship index, ``0 <= i < n_ships``.
        """

        if self.t is None:
            raise InputError("this batch kept no time series; run it with output='timeseries'")
        signals = {name: values[i] for name, values in self.signals.items()}
        return SimulationResult(self.t, signals, self.max_angle, dict(self.info, ship=i),
                                run_metrics=self.ship_metrics(i))


def _ships_of(*sizes) -> int:
    sizes = {s for s in sizes if s != 1}
    if len(sizes) > 1:
        raise InputError(f"inputs disagree on the number of ships: {sorted(sizes)}")
    return sizes.pop() if sizes else 1


def _wave_arrays(loads):
    """Stack loads into four ``(m, n_max)`` arrays, zero-padded (padding adds exact zeros)."""
    if loads is None:
        loads = [WaveLoad.calm()]
    elif isinstance(loads, WaveLoad):
        loads = [loads]
    elif isinstance(loads, tuple) and len(loads) == 4 and not isinstance(loads[0], WaveLoad):
        arrays = [np.atleast_2d(np.asarray(a, dtype=float)) for a in loads]
        if len({a.shape for a in arrays}) != 1 or arrays[0].ndim != 2:
            raise InputError("loads as arrays must be four (ships, n) arrays of one shape")
        if not all(np.all(np.isfinite(a)) for a in arrays):
            raise InputError("loads must be finite")
        return tuple(arrays)
    loads = list(loads)
    if not all(isinstance(w, WaveLoad) for w in loads):
        raise InputError("loads must be WaveLoad objects")
    return stack_loads(loads)


def _turning_loads(loads):
    """The TurningLoads of ``loads`` as a list, or None when it holds none (fixed angles)."""
    from coursekeeper.waves.turning import TurningLoad

    if isinstance(loads, TurningLoad):
        return [loads]
    if loads is None or isinstance(loads, (WaveLoad, tuple)) and not (
            isinstance(loads, tuple) and loads and isinstance(loads[0], TurningLoad)):
        return None
    loads = list(loads)
    kinds = {isinstance(ld, TurningLoad) for ld in loads}
    if kinds == {True}:
        for ld in loads:
            ld.channel_index("yaw")
        return loads
    if True in kinds:
        raise InputError("loads must be all WaveLoad or all TurningLoad objects, not a mix")
    return None


def _column(name: str, value, n_ships: int) -> np.ndarray:
    a = np.asarray(value, dtype=float).ravel()
    if a.size not in (1, n_ships) or not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite, a number or one per ship, got {value!r}")
    return np.broadcast_to(a, (n_ships,)).copy()
