"""Labelled results: named signals with attribute access, and the single-run result.

:class:`SimulationResult` is what :func:`coursekeeper.engine.simulate.simulate`, the
truth-model loop and ship ``i`` of a batch return; :class:`SignalAttributes` gives
``result.psi`` for ``result.signals["psi"]`` (also on the batch result).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from coursekeeper.engine.metrics import (
    compute_metrics,
    step_response_metrics,
)
from coursekeeper.units import wrap_angle
from coursekeeper.validation import InputError


class SignalAttributes:
    """Mixin: ``result.psi`` is ``result.signals["psi"]`` for every stored signal."""

    def __getattr__(self, name):
        signals = self.__dict__.get("signals", {})
        if name in signals:
            return signals[name]
        raise AttributeError(name)

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(self.__dict__.get("signals", {})))


@dataclass(frozen=True)
class SimulationResult(SignalAttributes):
    """Time series of one closed-loop run, labelled.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
        Output times, s.
    signals : dict of str to ndarray, each shape (n_t,)
        ``psi`` (rad), ``r`` (rad/s), ``psi_d`` (rad), ``heading_error`` (rad,
        wrapped), ``delta_cmd`` (rad, before saturation), ``delta`` (rad, applied),
        ``d`` (N m), and the autopilot's own signals: ``s`` (rad/s), ``eta_hat``
        (rad/s^2), ``d_hat`` (N m), ``integral`` (rad) where it has them.
    max_angle : float
        Rudder limit, rad (for the saturation metrics).
    info : dict
        How the run was made (integrator, step ``dt``, ``output_dt``, autopilot class, ...).
    run_metrics : dict of str to float, optional
        The metrics accumulated at every integration step during the run (NaN where
        undefined; see :mod:`coursekeeper.engine.metrics`). None for a result assembled
        from samples by hand: :meth:`metrics` then computes them from the samples.
    heading_trace : ndarray, shape (n_steps + 1,), optional
        Heading at every integration step, rad (kept for a heading change, for the
        step-response metrics).
    """

    t: np.ndarray
    signals: dict
    max_angle: float
    info: dict = field(default_factory=dict)
    run_metrics: dict | None = None
    heading_trace: np.ndarray | None = None

    def metrics(self, step_change: float | None = None) -> dict:
        """Performance metrics of the run, at the integration rate.

        Parameters
        ----------
        step_change : float, optional
            Size of the heading change started at ``t = 0``, rad: adds rise time,
            overshoot and settling time (:meth:`step_metrics`).

        Returns
        -------
        dict of str to float
            :attr:`run_metrics` (or, without them, the metrics of the stored samples,
            :func:`coursekeeper.engine.metrics.compute_metrics`); NaN where undefined.
        """
        if self.run_metrics is None:
            out = compute_metrics(self.t, self.signals, self.max_angle)
        else:
            out = dict(self.run_metrics)
        if step_change is not None:
            out.update(self.step_metrics(step_change))
        return out

    def step_metrics(self, step_change: float) -> dict:
        """Rise time (s), overshoot (%) and settling time (s) of a heading change, rad.

        From :attr:`heading_trace` (every integration step); without one, from the
        stored samples only if they are every step (``output_dt = dt``) or the result
        says nothing of its step.

        Parameters
        ----------
        step_change : float
            Size of the heading change started at ``t = 0``, rad.

        Raises
        ------
        ValueError
            If the run kept no heading trace and its samples are coarser than ``dt``.
        """
        if self.heading_trace is not None:
            psi = np.asarray(self.heading_trace)
            t = np.arange(psi.size) * float(self.info["dt"])
        else:
            dt = self.info.get("dt")
            if dt is not None and len(self.t) > 1 and (self.t[1] - self.t[0]) > dt * (1 + 1e-9):
                raise InputError("step-response metrics need the heading at every step: "
                                 "simulate with heading_trace=True (or output_dt = dt)")
            t, psi = self.t, np.asarray(self.signals["psi"])
        return step_response_metrics(t, psi, float(psi[0]), float(psi[0]) + step_change)


def loop_signals(psi, r, psi_d, delta_cmd, delta, d, controller_signals=None, **plant) -> dict:
    """The logged signals of a closed-loop run, named as every result names them.

    The one place where the signal set is defined, for the single run, the batch and
    the truth model (arrays of any matching shape: time, or ships x time).

    Parameters
    ----------
    psi, r, psi_d : ndarray
        Heading (rad), yaw rate (rad/s) and setpoint (rad).
    delta_cmd, delta : ndarray
        Rudder order before saturation and rudder applied, rad.
    d : ndarray
        Wave yaw moment, N m.
    controller_signals : dict, optional
        The autopilot's own signals (``s``, ``eta_hat``, ``d_hat``, ``integral``).
    **plant
        Further plant states (the truth model's ``u``, ``v``, ``p``, ``phi``).

    Returns
    -------
    dict of str to ndarray
        ``psi``, ``r``, ``psi_d``, ``heading_error`` (``wrap(psi - psi_d)``, rad),
        ``delta_cmd``, ``delta``, ``d``, then the controller's and the plant's signals,
        all as float arrays.
    """
    signals = {"psi": psi, "r": r, "psi_d": psi_d, "heading_error": wrap_angle(psi - psi_d),
               "delta_cmd": delta_cmd, "delta": delta, "d": d,
               **(controller_signals or {}), **plant}
    return {k: np.asarray(v, dtype=float) for k, v in signals.items()}


__all__ = ["SignalAttributes", "SimulationResult", "loop_signals"]
