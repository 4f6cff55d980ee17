"""A record to identify eq 9 from, and the statistics of its residuals.

:func:`uniform_record` checks a record of heading, rate and rudder and puts it on a
uniform time grid. What both estimators of :mod:`coursekeeper.ship.identification` use on
its residuals is here too: the white-noise level of a signal (from its second
differences) and the covariance of estimates from residuals correlated in time (filtered
noise, wave moments, model error), where the classical ``s^2 (X^T X)^-1`` would be too
narrow: the sandwich (HAC, Newey-West) covariance ``H^-1 S H^-1`` with ``S`` the long-run
covariance of the scores ``x_t e_t`` summed over ``lags`` (at least the filter's memory,
and as far as the residuals' autocorrelation reaches).
"""

from __future__ import annotations

import math

import numpy as np

from coursekeeper.validation import InputError, finite_array

MIN_SAMPLES = 50
"""Fewest samples a record may have."""


def uniform_record(t, psi, r, delta, name: str = "record"):
    """Check a record and put it on a uniform time grid (linear interpolation if needed).

    Parameters
    ----------
    t : array_like
        Sample times, s, strictly increasing.
    psi : array_like
        Heading, rad (unwrapped: continuous through 0/360 deg).
    r : array_like
        Rate of turn, rad/s.
    delta : array_like
        Rudder angle reached (applied), rad, eq-9 sign.
    name : str, optional
        Name of the record, for the messages.

    Returns
    -------
    t, psi, r, delta : ndarray
        On the grid of the median sample step, s, rad, rad/s, rad.

    Raises
    ------
    InputError
        A non-finite value, fewer than :data:`MIN_SAMPLES` samples, or times that do
        not increase.
    """
    arrays = [finite_array(f"{name}.{k}", v, ndim=1)
              for k, v in (("t", t), ("psi", psi), ("r", r), ("delta", delta))]
    n = arrays[0].size
    if any(a.size != n for a in arrays):
        raise InputError(f"{name}: t, psi, r and delta must have one length, got "
                         f"{[a.size for a in arrays]}")
    if n < MIN_SAMPLES:
        raise InputError(f"{name} has {n} samples, fewer than {MIN_SAMPLES}")
    t = arrays[0]
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        raise InputError(f"{name}.t must increase, it does not at sample "
                         f"{int(np.argmax(steps <= 0.0)) + 1}")
    dt = float(np.median(steps))
    if np.max(np.abs(steps - dt)) <= 1e-6 * dt:
        return tuple(arrays)
    grid = t[0] + dt * np.arange(int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
    return (grid,) + tuple(np.interp(grid, t, a) for a in arrays[1:])


def _covariance(bread_inv, scores, lags: int):
    """HAC sandwich covariance ``B S B``, ``S`` the long-run covariance of ``scores``.

    The lag weights are flat (1) up to ``lags`` and fall linearly to 0 at ``2 lags``
    (Politis' flat-top kernel): unbiased for residuals correlated over at most ``lags``
    samples, where Bartlett's weights would shrink the sum. A negative eigenvalue the
    estimate may then have is clipped to 0.

    The weighted sum of the lagged products ``sum_l w_l sum_t x_{t+l} x_t^T`` is
    ``U^T X`` with ``U_t = sum_l w_l x_{t+l}``, one FFT convolution per column: linear
    in the record's length (``O(n log n)``) for any number of lags, where a product per
    lag was ``O(n lags)``, quadratic when the residuals stay correlated over a fixed
    share of the record.
    """
    n = scores.shape[0]
    s = scores.T @ scores
    stop = min(2 * lags, n - 1)  # lags 1 .. stop - 1
    if stop > 1:
        lag = np.arange(stop, dtype=float)
        w = np.where(lag <= lags, 1.0, 2.0 - lag / lags)
        w[0] = 0.0
        size = 1 << int(n + stop - 1).bit_length()  # >= the full convolution's length
        spec = np.fft.rfft(scores, size, axis=0) * np.fft.rfft(w[::-1], size)[:, None]
        u = np.fft.irfft(spec, size, axis=0)[stop - 1:stop - 1 + n]
        g = u.T @ scores
        s += g + g.T
    vals, vecs = np.linalg.eigh(0.5 * (s + s.T))
    s = (vecs * np.clip(vals, 0.0, None)) @ vecs.T
    return bread_inv @ s @ bread_inv


def _correlation_lags(e, minimum: int) -> int:
    """Lags to sum: at least ``minimum``, and twice the first lag where the residual's
    autocorrelation falls below ``2/sqrt(n)``, at most a quarter of the record."""
    n = e.size
    e = e - e.mean()
    spec = np.fft.rfft(e, 2 * n)
    acf = np.fft.irfft(spec * np.conj(spec))[:n]
    acf = acf / acf[0] if acf[0] > 0 else acf
    below = np.flatnonzero(np.abs(acf) < 2.0 / math.sqrt(n))
    reach = int(below[0]) if below.size else n
    return int(min(max(minimum, 2 * reach), n // 4))


def _noise_level(x) -> float:
    """White-noise level of a smooth signal plus noise, from its second differences."""
    return float(np.std(np.diff(x, 2)) / math.sqrt(6.0))


__all__ = ["MIN_SAMPLES", "uniform_record"]
