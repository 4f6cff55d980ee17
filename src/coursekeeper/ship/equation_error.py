"""Equation-error identification of eq 9: least squares with filtered derivatives.

:func:`equation_error_fit` fits ``r' = a1 r + a2 r|r| + a3 delta + b`` by linear least
squares on the model with **filtered derivatives**. One Gaussian kernel ``h`` (standard
deviation ``smoothing`` s, :func:`gaussian_kernels`) is applied to every signal, and the
derivative of the filtered rate is the convolution with the kernel's own derivative ``h'``
(the kernel is lowered to vanish at its ends, so there are no boundary terms).
Convolution commutes with differentiation, so
``h' * r = a1 h * r + a2 h * (r|r|) + a3 h * delta + b`` holds exactly for the true
coefficients: the filter introduces no bias of its own, it only removes the noise above
``~0.8/smoothing`` rad/s (a Savitzky-Golay derivative would add the local polynomial's
truncation error instead; a causal state-variable filter the same commutation, with a
start-up transient). The remaining biases are those of any equation-error estimator: rate
noise in the regressors shrinks ``a1`` by the factor
``var(h * r) / (var(h * r) + var(h * noise))`` (about 1e-4 at 2 deg/min of gyro noise in a
zig-zag), ``h * (r|r|)`` of a noisy rate is biased by about ``sigma^2 sign(r)``, and an
unmeasured disturbance correlated with the rudder (waves in closed loop) biases every
coefficient.

The covariance is the HAC sandwich of
:mod:`coursekeeper.ship.identification_record`; the standard errors are at least those
that white rate noise of the record's own level gives through the filters (the HAC sum of
derivative-filtered noise runs short in records of a few minutes).
"""

from __future__ import annotations

import math

import numpy as np

from coursekeeper.ship.identification_record import (
    MIN_SAMPLES,
    _correlation_lags,
    _covariance,
    _noise_level,
)
from coursekeeper.ship.identified_model import IdentifiedModel, _expand
from coursekeeper.validation import InputError, finite_array, in_range, positive


def gaussian_kernels(sigma: float, dt: float):
    """The smoothing kernel and its derivative, sampled for a discrete convolution.

    Parameters
    ----------
    sigma : float
        Standard deviation of the Gaussian, s.
    dt : float
        Sample step, s.

    Returns
    -------
    h, dh : ndarray
        ``h(k dt) dt`` (sums to 1) and ``h'(k dt) dt`` (1/s), for ``|k dt| <= 4 sigma``;
        ``h`` is the Gaussian less its value at ``4 sigma``, so that it vanishes at the ends
        and ``d/dt (h * x) = h' * x`` holds without boundary terms (a plainly truncated
        Gaussian would differentiate 0.1 % short).
    """
    positive("sigma", sigma)
    positive("dt", dt)
    half = max(int(math.ceil(4.0 * sigma / dt)), 1)
    tau = dt * np.arange(-half, half + 1)
    g = np.exp(-0.5 * (tau / sigma) ** 2)
    h = g - g[0]  # zero at the ends: no boundary terms in d/dt (h * x) = h' * x
    norm = h.sum()
    return h / norm, -tau / sigma**2 * g / norm


def equation_error_fit(t, r, delta, *, smoothing: float = 1.0, quadratic: bool = True,
                       level: float = 0.95, lags: int | None = None) -> IdentifiedModel:
    """Least squares on eq 9 with filtered derivatives (equation error).

    Parameters
    ----------
    t : array_like
        Sample times, s (uniform: see
        :func:`~coursekeeper.ship.identification_record.uniform_record`).
    r : array_like
        Rate of turn, rad/s.
    delta : array_like
        Rudder angle reached, rad (eq-9 sign: positive turns to port).
    smoothing : float, optional
        Standard deviation of the Gaussian kernel applied to every signal, s (default 1:
        it passes the ship's dynamics, ``1/T`` = 0.3 rad/s, and removes the noise above
        about 1 rad/s). ``4 smoothing`` seconds are lost at each end.
    quadratic : bool, optional
        Fit ``a2`` (default); False holds it at 0 (a record with small rates, where
        ``r`` and ``r|r|`` cannot be told apart).
    level : float, optional
        Confidence level of the intervals, dimensionless (default 0.95).
    lags : int, optional
        Lags of the HAC covariance, samples (default: the kernel's support, longer if
        the residuals stay correlated).

    Returns
    -------
    IdentifiedModel
        The estimates, residual RMS ``"r_dot"`` (rad/s^2) and covariance.
    """
    level = in_range("level", level, 1e-6, 1.0 - 1e-9)
    t = finite_array("t", t, ndim=1)
    r = finite_array("r", r, ndim=1)
    delta = finite_array("delta", delta, ndim=1)
    dt = float(np.median(np.diff(t)))
    h, dh = gaussian_kernels(smoothing, dt)
    if r.size < h.size + MIN_SAMPLES:
        raise InputError(f"record of {r.size} samples is too short for smoothing = "
                         f"{smoothing:g} s (needs {h.size + MIN_SAMPLES})")

    def smooth(x, kernel=h):
        return np.convolve(x, kernel, mode="valid")

    free = [0, 1, 2, 3] if quadratic else [0, 2, 3]
    regressors = [smooth(r), smooth(r * np.abs(r)), smooth(delta)]
    y = smooth(r, dh)
    x = np.column_stack([regressors[i] for i in free[:-1]] + [np.ones(y.size)])
    _check_excitation(r, delta, x)
    scale = np.sqrt(np.sum(x**2, axis=0))
    xs = x / scale
    theta_s, *_ = np.linalg.lstsq(xs, y, rcond=None)
    theta = theta_s / scale
    e = y - x @ theta
    if lags is None:
        lags = _correlation_lags(e, 2 * (h.size - 1))  # the residual's MA support
    bread = np.linalg.inv(xs.T @ xs)
    cov = _covariance(bread, xs * e[:, None], int(lags))
    # Floor: the covariance white rate noise of the record's level gives through the
    # filters, sigma^2 A A^T with A = (X^T X)^-1 X^T G and e = G n. The HAC sum over the
    # derivative-filtered noise (whose long-run sum nearly cancels) runs about 25 % short
    # in a zig-zag; the floor is exact there, and in waves the HAC term dominates.
    a_1, a_2 = theta[0], (theta[1] if quadratic else 0.0)
    gt = np.stack([np.correlate(xs[:, j], dh, mode="full")
                   - a_1 * np.correlate(xs[:, j], h, mode="full")
                   - a_2 * 2.0 * np.abs(r) * np.correlate(xs[:, j], h, mode="full")
                   for j in range(xs.shape[1])])  # rows of X^T G
    a = bread @ gt
    floor = _noise_level(r) ** 2 * (a @ a.T)
    ratio = np.sqrt(np.maximum(np.diag(floor), 1e-300) / np.maximum(np.diag(cov), 1e-300))
    boost = np.maximum(ratio, 1.0)
    cov = cov * np.outer(boost, boost) / np.outer(scale, scale)
    full, c = _expand(theta, cov, free)
    return IdentifiedModel("equation_error", *map(float, full), covariance=c, level=level,
                           residual_rms={"r_dot": float(np.sqrt(np.mean(e**2)))},
                           samples=int(y.size), lags=int(lags),
                           extra={"smoothing_s": float(smoothing)})


def _check_excitation(r, delta, x):
    """Refuse a record whose regressors cannot determine the coefficients: a rudder or
    rate that never changes, or columns so nearly collinear that least squares returns
    rounding noise (condition number of the column-scaled regressor above
    :data:`MAX_CONDITION`)."""
    for label, v in (("rudder (delta)", delta), ("rate of turn (r)", r)):
        if not np.ptp(v) > 0.0:
            raise InputError(f"the {label} never changes in the record: nothing to identify "
                             f"eq 9 from (use a zig-zag or course changes)")
    scale = np.sqrt(np.sum(x**2, axis=0))
    with np.errstate(all="ignore"):
        cond = float(np.linalg.cond(x / scale)) if np.all(scale > 0) else math.inf
    if not cond <= MAX_CONDITION:
        raise InputError(f"the record does not excite eq 9: its regressors (r, r|r|, delta, 1) "
                         f"are collinear (condition number {cond:.3g} > {MAX_CONDITION:.0e}); "
                         f"the rudder must move independently of the rate (a zig-zag), or "
                         f"hold a2 at 0 (--linear) for small rates")


MAX_CONDITION = 1e8
"""Largest condition number of the column-scaled equation-error regressor accepted
(zig-zags: 15-30; closed-loop course keeping: 3-8; below 1e-8 of relative precision
left, least squares returns rounding noise)."""


__all__ = ["MAX_CONDITION", "equation_error_fit", "gaussian_kernels"]
