"""Any autopilot fed the wave filter's low-frequency heading and yaw rate.

:class:`WaveFilteredAutopilot` wraps a law: in the continuous simulator it integrates the
continuous filter (:class:`~coursekeeper.autopilots.wave_filter.SteadyStateWaveFilter`, or
with an online peak frequency
:class:`~coursekeeper.autopilots.scheduled_wave_filter.ScheduledWaveFilter`) ahead of the
law's states; in real time it runs the discrete
:class:`~coursekeeper.autopilots.wave_filter.WaveFilter` before the law's own step. The
filters themselves are in :mod:`coursekeeper.autopilots.wave_filter`.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.autopilots.base import Autopilot
from coursekeeper.autopilots.scheduled_wave_filter import ScheduledWaveFilter
from coursekeeper.autopilots.wave_filter import (
    I_PSI,
    I_PSI_W,
    I_R,
    STATE_NAMES,
    SteadyStateWaveFilter,
    WaveFilter,
)
from coursekeeper.validation import InputError


class WaveFilteredAutopilot(Autopilot):
    """Any autopilot fed the wave filter's LF heading and yaw rate.

    In the continuous simulator the filter is
    :class:`~coursekeeper.autopilots.wave_filter.SteadyStateWaveFilter` (its five states
    first in the controller state, then the wrapped law's); in real time (:meth:`step`) it
    is :class:`~coursekeeper.autopilots.wave_filter.WaveFilter`, the discrete Kalman
    filter, run at each call before the law's own step. Both are built from the same settings.

    Parameters
    ----------
    autopilot : Autopilot
        The law (any kind); its real-time memory is its own.
    wave_filter : WaveFilter
        The filter, with its settings (the continuous twin is built from them: a
        :class:`~coursekeeper.autopilots.wave_filter.SteadyStateWaveFilter`, or with an
        online peak frequency a
        :class:`~coursekeeper.autopilots.scheduled_wave_filter.ScheduledWaveFilter`, whose
        ``w0`` is the extra signal ``"w0"``).

    Notes
    -----
    There is no batch kernel (``kernel_kind`` None): :func:`~coursekeeper.engine.simulate.simulate`
    runs it in its Python RK4 loop.
    """

    kernel_kind = None

    def __init__(self, autopilot: Autopilot, wave_filter: WaveFilter):
        if not isinstance(autopilot, Autopilot) or isinstance(autopilot, WaveFilteredAutopilot):
            raise InputError(f"autopilot must be an Autopilot (not already filtered), "
                             f"got {autopilot!r}")
        if not isinstance(wave_filter, WaveFilter):
            raise InputError(f"wave_filter must be a WaveFilter, got {wave_filter!r}")
        self.autopilot, self.wave_filter = autopilot, wave_filter
        if wave_filter.frequency_estimator is None:
            self.continuous = SteadyStateWaveFilter(**wave_filter.copy_settings())
            names, extra = STATE_NAMES, ()
        else:
            self.continuous = ScheduledWaveFilter(wave_filter)
            names, extra = self.continuous.state_names, ("w0",)
        self._nf = len(names)
        self.n_states = self._nf + autopilot.n_states
        self.state_names = tuple(f"wf_{n}" for n in names) + tuple(autopilot.state_names)
        self.signal_names = (tuple(autopilot.signal_names) + ("psi_lf", "r_lf", "psi_wave")
                             + extra)
        self.reset()

    @property
    def design(self):
        """The wrapped law's design model (None if it has none)."""
        return getattr(self.autopilot, "design", None)

    @property
    def max_step(self) -> float:
        """The wrapped law's :attr:`~coursekeeper.autopilots.base.Autopilot.max_step`, s."""
        return self.autopilot.max_step

    def initial_state(self) -> np.ndarray:
        return np.concatenate([np.zeros(self._nf), self.autopilot.initial_state()])

    def _split(self, xc):
        xc = np.asarray(xc, dtype=float)
        return xc[..., :self._nf], xc[..., self._nf:]

    def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        xf, xa = self._split(xc)
        return self.autopilot.command(t, xa, xf[..., I_PSI], xf[..., I_R], psi_d, r_d, rdot_d)

    def derivative(self, t, xc, psi, r, psi_d, delta_applied, r_d=0.0, rdot_d=0.0):
        xf, xa = self._split(xc)
        dxf = self.continuous.derivative(xf, psi, r, delta_applied)
        dxa = np.asarray(self.autopilot.derivative(t, xa, xf[..., I_PSI], xf[..., I_R], psi_d,
                                                   delta_applied, r_d, rdot_d), dtype=float)
        dxa = np.broadcast_to(dxa, dxf.shape[:-1] + (self.autopilot.n_states,))
        return np.concatenate([dxf, dxa], axis=-1)

    def project(self, xc):
        xf, xa = self._split(xc)
        if self.autopilot.n_states == 0:
            return xc
        return np.concatenate([xf, np.asarray(self.autopilot.project(xa), dtype=float)], axis=-1)

    def diagnostics(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0) -> dict:
        xf, xa = self._split(xc)
        out = dict(self.autopilot.diagnostics(t, xa, xf[..., I_PSI], xf[..., I_R], psi_d,
                                              r_d, rdot_d))
        out.update(psi_lf=xf[..., I_PSI], r_lf=xf[..., I_R], psi_wave=xf[..., I_PSI_W])
        if isinstance(self.continuous, ScheduledWaveFilter):
            out["w0"] = self.continuous.peak_frequency(xf)
        return out

    def reset(self) -> None:
        """Forget all memory of the filter and of the wrapped law."""
        self.wave_filter.reset()
        self.autopilot.reset()
        self._last_cmd = 0.0

    def step(self, t: float, psi: float, r: float, psi_d: float, delta_applied=None, *,
             r_d: float = 0.0, rdot_d: float = 0.0) -> float:
        """Filter the measurements of time ``t`` and return the law's rudder command.

        Parameters
        ----------
        t : float
            Time of the measurements, s (non-decreasing).
        psi : float
            Measured heading, rad.
        r : float
            Measured rate of turn, rad/s.
        psi_d : float
            Heading setpoint, rad.
        delta_applied : float, optional
            Rudder angle reached, rad (default: the previous command).
        r_d : float
            Reference turn rate, rad/s (0: course keeping).
        rdot_d : float
            Reference turn acceleration, rad/s^2 (0: course keeping).

        Returns
        -------
        float
            Commanded rudder angle, rad.
        """
        delta = self._last_cmd if delta_applied is None else delta_applied
        psi_lf, r_lf = self.wave_filter.step(t, psi, r, delta)
        cmd = self.autopilot.step(t, psi_lf, r_lf, psi_d, delta_applied=delta_applied, r_d=r_d,
                                  rdot_d=rdot_d)
        self._last_cmd = cmd
        return cmd

    @property
    def state(self) -> np.ndarray:
        """Filter estimate then the wrapped law's state (real-time :meth:`step`)."""
        return np.concatenate([self.wave_filter.x, self.autopilot.state])


__all__ = ["WaveFilteredAutopilot"]
