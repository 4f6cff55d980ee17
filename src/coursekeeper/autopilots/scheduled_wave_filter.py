"""The continuous-time wave filter with an online peak frequency (gain scheduling).

The continuous simulator integrates every autopilot state as differential equations, so
``WaveFilter(design, "online")`` (:mod:`coursekeeper.autopilots.wave_filter`), which retunes
its discrete model at each sample, has a continuous twin here: :class:`ScheduledWaveFilter`,
the same peak-frequency estimator
(:class:`~coursekeeper.autopilots.wave_frequency.WaveFrequencyEstimator`) as differential
equations and the steady-state gain of
:class:`~coursekeeper.autopilots.wave_filter.SteadyStateWaveFilter` scheduled on the
estimate (interpolated between Riccati solutions computed once on a grid of ``w0``).
"""

from __future__ import annotations

import numpy as np

from coursekeeper.autopilots.wave_filter import (
    N_FILTER_STATES,
    OPEN_LOOP_CORRECTION,
    STATE_NAMES,
    SteadyStateWaveFilter,
    WaveFilter,
)
from coursekeeper.autopilots.wave_frequency import WaveFrequencyEstimator
from coursekeeper.units import wrap
from coursekeeper.validation import InputError

_GAIN_TABLES: dict = {}


def _scheduled_gains(wave_filter, low, high, n):
    """Steady-state gains on ``n`` log-spaced ``w0`` in ``[low, high]`` (rad/s), shape
    ``(n, 5, m)``; cached on the settings (campaigns build one filter per run)."""
    settings = wave_filter.copy_settings()
    del settings["peak_frequency"]
    d = settings.pop("design")
    key = (d.a1, d.a3, tuple(sorted(settings.items())), low, high, n)
    if key not in _GAIN_TABLES:
        if len(_GAIN_TABLES) >= 32:
            _GAIN_TABLES.clear()
        gains = np.array([SteadyStateWaveFilter(d, float(w), **settings).L
                          for w in np.geomspace(low, high, n)])
        gains.setflags(write=False)
        _GAIN_TABLES[key] = gains
    return _GAIN_TABLES[key]


class ScheduledWaveFilter:
    """The continuous-time wave filter with an online peak frequency (gain scheduling).

    The continuous simulator's twin of ``WaveFilter(design, "online")``: the five filter
    states of :class:`~coursekeeper.autopilots.wave_filter.SteadyStateWaveFilter`,
    followed by the estimator's states (its band-pass,
    :meth:`~coursekeeper.autopilots.wave_frequency.WaveFrequencyEstimator.continuous_model`;
    the LF model's open-loop rudder response ``psi_delta, r_delta``;
    the averages ``m0, m2``), integrated together::

        e = wrap(psi_m - psi_delta),   psi_delta' = r_delta + k e,
        r_delta' = a1 r_delta + a3 delta,
        x_bp' = A_bp x_bp + b_bp e,    m0 = y^2 / (1 + s T/2)^2,   m2 = y'^2 / (1 + s T/2)^2
        w0 = sqrt((m2 + w_init^2 P0) / (m0 + P0)) in [w_min, w_max]
        x' = A(w0) x + B delta + L(w0) (z - H(w0) x)

    ``L(w0)`` is the steady-state Kalman-Bucy gain of the frozen model at ``w0``,
    interpolated linearly in ``log w0`` between solutions of the Riccati equation on 48
    frequencies spaced evenly in ``log w0`` over the estimator's range (the Riccati
    solutions computed once, here). Scheduling a steady-state gain on a slowly varying
    parameter is sound when the parameter moves slowly against the filter's own
    dynamics: ``w0`` follows averages with a time constant of a minute, the filter's
    poles are at seconds. There is no measurement noise in the simulator, so the
    estimator's noise compensation is not used (``heading_noise`` is the filter's design
    value only).

    Parameters
    ----------
    wave_filter : WaveFilter
        A filter with an online peak frequency; its settings and estimator's settings.
    """

    N_GRID = 48

    def __init__(self, wave_filter: WaveFilter):
        if not isinstance(wave_filter, WaveFilter) or wave_filter.frequency_estimator is None:
            raise InputError(f"wave_filter must be a WaveFilter with an online peak frequency, "
                             f"got {wave_filter!r}")
        est = wave_filter.frequency_estimator
        self.estimator = WaveFrequencyEstimator(**est.settings())
        self.grid = np.geomspace(est.minimum, est.maximum, self.N_GRID)
        self.gains = _scheduled_gains(wave_filter, est.minimum, est.maximum, self.N_GRID)
        self.wave_filter = wave_filter
        self.A_bp, self.b_bp, self.c_bp, self.cd_bp = est.continuous_model()
        self.n_band = len(self.b_bp)
        self.n_states = N_FILTER_STATES + self.n_band + 6
        self.state_names = (tuple(STATE_NAMES) + tuple(f"bp{i}" for i in range(self.n_band))
                            + ("psi_delta", "r_delta", "m0a", "m0", "m2a", "m2"))

    def peak_frequency(self, x) -> np.ndarray:
        """``w0`` (rad/s) of the state ``x`` (shape (..., n_states)).

        Parameters
        ----------
        x : ndarray
            Scheduled-filter state.
        """
        x = np.asarray(x, dtype=float)
        return self.estimator.frequency_of(x[..., -3], x[..., -1])

    def gain(self, w0) -> np.ndarray:
        """The scheduled gain ``L(w0)``, shape (..., 5, m), interpolated in ``log w0``.

        Parameters
        ----------
        w0 : float or ndarray
            Peak frequency, rad/s (within the grid).
        """
        u = np.log(np.asarray(w0, dtype=float) / self.grid[0]) / np.log(
            self.grid[-1] / self.grid[0]) * (self.N_GRID - 1)
        u = np.clip(u, 0.0, self.N_GRID - 1 - 1e-12)
        i = np.floor(u).astype(int)
        a = (u - i)[..., None, None]
        return (1.0 - a) * self.gains[i] + a * self.gains[i + 1]

    def derivative(self, x, psi, r, delta):
        """``x'`` of the scheduled-filter state, broadcast over leading batch axes.

        Parameters
        ----------
        x : ndarray, shape (..., n_states)
            Filter, band-pass, rudder-response and average states.
        psi : float or ndarray
            Measured heading, rad.
        r : float or ndarray
            Measured yaw rate, rad/s (unused without ``use_rate``).
        delta : float or ndarray
            Rudder angle applied, rad.

        Returns
        -------
        ndarray, shape (..., n_states)
            ``d x / dt`` in the state units per second.
        """
        wf = self.wave_filter
        x = np.asarray(x, dtype=float)
        psi, r, delta = (np.asarray(v, dtype=float) for v in (psi, r, delta))
        n5, nb = N_FILTER_STATES, self.n_band
        xf, xb, ol = x[..., :n5], x[..., n5:n5 + nb], x[..., n5 + nb:n5 + nb + 2]
        w0 = self.peak_frequency(x)
        lam, a1, a3 = wf.damping, wf.design.a1, wf.design.a3
        xi, pw, pl, rl, b = (xf[..., i] for i in range(n5))
        wave_rate = -w0**2 * xi - 2.0 * lam * w0 * pw
        nu = [wrap(psi - (pw + pl))]
        if wf.use_rate:
            nu.append(r - (wave_rate + rl))
        nu = np.stack(np.broadcast_arrays(*nu), axis=-1)
        corr = np.einsum("...ij,...j->...i", self.gain(w0), nu)
        dxf = np.stack(np.broadcast_arrays(pw, wave_rate, rl, a1 * rl + a3 * (b + delta),
                                           np.zeros_like(b)), axis=-1) + corr
        e = wrap(psi - ol[..., 0])
        dxb = xb @ self.A_bp.T + np.asarray(e)[..., None] * self.b_bp
        dol = np.stack(np.broadcast_arrays(ol[..., 1] + OPEN_LOOP_CORRECTION * e,
                                           a1 * ol[..., 1] + a3 * delta), axis=-1)
        y, yd = xb @ self.c_bp, xb @ self.cd_bp
        half = 0.5 * self.estimator.time_constant
        m = x[..., -4:]
        dm = np.stack([(y**2 - m[..., 0]) / half, (m[..., 0] - m[..., 1]) / half,
                       (yd**2 - m[..., 2]) / half, (m[..., 2] - m[..., 3]) / half], axis=-1)
        lead = np.broadcast_shapes(*(a.shape[:-1] for a in (dxf, dxb, dol, dm)))
        return np.concatenate([np.broadcast_to(a, lead + a.shape[-1:])
                               for a in (dxf, dxb, dol, dm)], axis=-1)


__all__ = ["ScheduledWaveFilter"]
