"""Output-error identification of eq 9: the model simulated with the recorded rudder.

:func:`output_error_fit` simulates eq 9 with the recorded rudder from a fitted initial
state (:func:`simulate_response`, RK4 on the record's grid, compiled by numba when it is
installed) and fits the coefficients to the heading and rate by
:func:`scipy.optimize.least_squares`, each channel weighted by its residual level. The
Jacobian comes from the sensitivity equations integrated with the state (exact for the
discrete RK4 model), and gives the covariance (the HAC sandwich of
:mod:`coursekeeper.ship.identification_record`). The starting point is by default the
equation-error fit (:mod:`coursekeeper.ship.equation_error`).
"""

from __future__ import annotations

import numpy as np

from coursekeeper.ship.equation_error import equation_error_fit
from coursekeeper.ship.identification_record import (
    _correlation_lags,
    _covariance,
    _noise_level,
)
from coursekeeper.ship.identified_model import IdentifiedModel, _expand
from coursekeeper.validation import InputError, finite_array, in_range


def simulate_response(t, delta, a1: float, a2: float, a3: float, b: float = 0.0,
                      r0: float = 0.0, psi0: float = 0.0, *, sensitivities: bool = False):
    """Eq 9 (with the constant ``b``) driven by a recorded rudder, by RK4 on its grid.

    The rudder is linear between samples. With ``sensitivities`` the derivatives of
    ``r`` and ``psi`` with respect to ``(a1, a2, a3, b, r0)`` are integrated with the
    state (``d psi/d psi0 = 1``).

    Parameters
    ----------
    t : array_like
        Sample times, s (uniform).
    delta : array_like
        Rudder angle, rad, at the sample times.
    a1, a2, a3 : float
        Coefficients of eq 9 (1/s, 1/rad, 1/s^2).
    b : float, optional
        Constant yaw acceleration, rad/s^2.
    r0, psi0 : float, optional
        Initial rate (rad/s) and heading (rad).
    sensitivities : bool, optional
        Also return the sensitivities.

    Returns
    -------
    psi, r : ndarray
        Heading (rad) and rate (rad/s) at the sample times.
    dpsi, dr : ndarray, shape (n, 5)
        Only with ``sensitivities``: ``d psi/d theta`` and ``d r/d theta`` for
        ``theta = (a1, a2, a3, b, r0)``.
    """
    t = np.asarray(t, dtype=float)
    d = np.ascontiguousarray(delta, dtype=float)
    n = d.size
    h = float(t[1] - t[0])
    rs, ps = np.zeros(n), np.zeros(n)
    sr, sp = np.zeros(5 * n if sensitivities else 5), np.zeros(5 * n if sensitivities else 5)
    _response_loop()(h, d, float(a1), float(a2), float(a3), float(b), float(r0), float(psi0),
                     bool(sensitivities), ps, rs, sp, sr)
    if sensitivities:
        return ps, rs, sp.reshape(n, 5), sr.reshape(n, 5)
    return ps, rs


_LOOP = {}


def _response_loop():
    """:func:`_response_kernel`, compiled when numba is installed (the ``fast`` extra;
    about 100 times faster), else the Python function itself: one source, same numbers."""
    if "fn" not in _LOOP:
        from coursekeeper.numerics import jit

        _LOOP["fn"] = (jit.njit(_response_kernel, fastmath=False) if jit.numba_available()
                       else _response_kernel)
    return _LOOP["fn"]


def _response_kernel(h, d, a1, a2, a3, b, r0, psi0, sens, ps, rs, sp, sr):
    """RK4 of eq 9 and (``sens``) its sensitivities on a uniform grid, written in place.

    ``ps, rs`` (length n) get heading (rad) and rate (rad/s); ``sp, sr`` (length 5 n,
    row-major (n, 5)) ``d psi/d theta`` and ``d r/d theta``, ``theta = (a1, a2, a3, b,
    r0)``. Plain arithmetic only, so that numba compiles it as it stands.
    """
    n = d.size
    r = r0
    p = psi0
    rs[0] = r
    ps[0] = p
    s = np.zeros(5)
    q = np.zeros(5)
    s[4] = 1.0
    if sens:
        for i in range(5):
            sr[i] = s[i]
    for k in range(n - 1):
        d0 = d[k]
        d1 = d[k + 1]
        dm = 0.5 * (d0 + d1)
        k1 = a1 * r + a2 * r * abs(r) + a3 * d0 + b
        r2 = r + 0.5 * h * k1
        k2 = a1 * r2 + a2 * r2 * abs(r2) + a3 * dm + b
        r3 = r + 0.5 * h * k2
        k3 = a1 * r3 + a2 * r3 * abs(r3) + a3 * dm + b
        r4 = r + h * k3
        k4 = a1 * r4 + a2 * r4 * abs(r4) + a3 * d1 + b
        if sens:
            g1 = a1 + 2.0 * a2 * abs(r)
            g2 = a1 + 2.0 * a2 * abs(r2)
            g3 = a1 + 2.0 * a2 * abs(r3)
            g4 = a1 + 2.0 * a2 * abs(r4)
            for i in range(5):
                if i == 0:
                    f1, f2, f3, f4 = r, r2, r3, r4
                elif i == 1:
                    f1, f2, f3, f4 = r * abs(r), r2 * abs(r2), r3 * abs(r3), r4 * abs(r4)
                elif i == 2:
                    f1, f2, f3, f4 = d0, dm, dm, d1
                elif i == 3:
                    f1, f2, f3, f4 = 1.0, 1.0, 1.0, 1.0
                else:
                    f1, f2, f3, f4 = 0.0, 0.0, 0.0, 0.0
                si = s[i]
                l1 = g1 * si + f1
                s2 = si + 0.5 * h * l1
                l2 = g2 * s2 + f2
                s3 = si + 0.5 * h * l2
                l3 = g3 * s3 + f3
                s4 = si + h * l3
                l4 = g4 * s4 + f4
                q[i] += h / 6.0 * (si + 2.0 * s2 + 2.0 * s3 + s4)
                s[i] = si + h / 6.0 * (l1 + 2.0 * l2 + 2.0 * l3 + l4)
                sr[5 * (k + 1) + i] = s[i]
                sp[5 * (k + 1) + i] = q[i]
        p += h / 6.0 * (r + 2.0 * r2 + 2.0 * r3 + r4)
        r += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        rs[k + 1] = r
        ps[k + 1] = p


def _weighted_fits(evaluate, theta0, sig, floor_psi, floor_r):
    """Two Levenberg-Marquardt fits of the output error, each channel divided by its
    level: first the sensors' noise level ``sig``, then the first fit's residual RMS."""
    from scipy.optimize import least_squares

    fit = None
    for _ in range(2):
        wp, wr = 1.0 / sig[0], 1.0 / sig[1]

        def fun(theta, wp=wp, wr=wr):
            ep, er, _, _ = evaluate(theta)
            out = np.concatenate([wp * ep, wr * er])
            return np.where(np.isfinite(out), out, 1e10)

        def jac(theta, wp=wp, wr=wr):
            _, _, jp, jr = evaluate(theta)
            out = np.vstack([wp * jp, wr * jr])
            return np.where(np.isfinite(out), out, 0.0)

        fit = least_squares(fun, theta0 if fit is None else fit.x, jac=jac, x_scale="jac",
                            method="lm", xtol=1e-12, ftol=1e-12, max_nfev=200)
        ep, er, _, _ = evaluate(fit.x)
        sig = [max(float(np.sqrt(np.mean(ep**2))), floor_psi),
               max(float(np.sqrt(np.mean(er**2))), floor_r)]
    return fit, sig


def output_error_fit(t, psi, r, delta, *, quadratic: bool = True, level: float = 0.95,
                     initial: IdentifiedModel | None = None, lags: int | None = None,
                     smoothing: float = 1.0) -> IdentifiedModel:
    """Fit eq 9 by simulating it with the recorded rudder (output error).

    The parameters are ``(a1, a2, a3, b, r0, psi0)``; the residuals are the heading and
    rate errors, each divided by its level (first the sensors' white-noise level from
    the second differences, then the RMS of the first fit's residual, so that a channel
    dominated by model error or waves does not drown the other).

    Parameters
    ----------
    t : array_like
        Sample times, s (uniform: see
        :func:`~coursekeeper.ship.identification_record.uniform_record`).
    psi : array_like
        Heading, rad (unwrapped).
    r : array_like
        Rate of turn, rad/s.
    delta : array_like
        Rudder angle reached, rad (eq-9 sign).
    quadratic : bool, optional
        Fit ``a2`` (default); False holds it at 0.
    level : float, optional
        Confidence level of the intervals, dimensionless (default 0.95).
    initial : IdentifiedModel, optional
        Starting point (default:
        :func:`~coursekeeper.ship.equation_error.equation_error_fit` of the same record).
    lags : int, optional
        Lags of the HAC covariance, samples (default: from the residuals'
        autocorrelation).
    smoothing : float, optional
        Kernel of the default starting point's equation-error fit, s.

    Returns
    -------
    IdentifiedModel
        The estimates, residual RMS ``"psi"`` (rad) and ``"r"`` (rad/s), covariance, and
        the fitted ``r0`` and ``psi0`` in
        :attr:`~coursekeeper.ship.identified_model.IdentifiedModel.extra`.
    """
    level = in_range("level", level, 1e-6, 1.0 - 1e-9)
    t = finite_array("t", t, ndim=1)
    psi = finite_array("psi", psi, ndim=1)
    r = finite_array("r", r, ndim=1)
    delta = finite_array("delta", delta, ndim=1)
    if initial is None:
        initial = equation_error_fit(t, r, delta, smoothing=smoothing, quadratic=quadratic)
    free = [0, 1, 2, 3] if quadratic else [0, 2, 3]
    start = [initial.a1, initial.a2, initial.a3, initial.b]
    theta0 = np.array([start[i] for i in free] + [r[0], psi[0]])
    floor_psi, floor_r = 1e-6, 1e-7  # rad, rad/s: a noise-free record still weighs

    def unpack(theta):
        c = np.zeros(4)
        c[free] = theta[:-2]
        return c, theta[-2], theta[-1]

    def model(theta):
        c, r0, psi0 = unpack(theta)
        with np.errstate(all="ignore"):  # a diverging trial model: non-finite, refused
            ps, rs, dps, drs = simulate_response(t, delta, *c, r0=r0, psi0=psi0,
                                                 sensitivities=True)
        cols = free + [4]
        jp = np.column_stack([dps[:, cols], np.ones(t.size)])
        jr = np.column_stack([drs[:, cols], np.zeros(t.size)])
        return ps - psi, rs - r, jp, jr

    cache = {}

    def evaluate(theta):
        key = theta.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = model(theta)
        return cache[key]

    sig = [max(_noise_level(psi), floor_psi), max(_noise_level(r), floor_r)]
    with np.errstate(all="ignore"):  # a diverging trial: non-finite residuals, refused below
        fit, sig = _weighted_fits(evaluate, theta0, sig, floor_psi, floor_r)
    ep, er, jp, jr = evaluate(fit.x)
    if not (np.all(np.isfinite(ep)) and np.all(np.isfinite(er)) and np.all(np.isfinite(jp))
            and np.all(np.isfinite(jr))):
        raise InputError("the output-error fit diverged: the record does not determine eq 9 "
                         "(too little rudder or rate of turn against the disturbance; use a "
                         "zig-zag or course changes)")
    wp, wr = 1.0 / sig[0], 1.0 / sig[1]
    jw = np.vstack([wp * jp, wr * jr])
    scale = np.sqrt(np.sum(jw**2, axis=0))
    jp_s, jr_s = wp * jp / scale, wr * jr / scale
    bread = np.linalg.inv(jp_s.T @ jp_s + jr_s.T @ jr_s)
    scores = jp_s * (wp * ep)[:, None] + jr_s * (wr * er)[:, None]
    if lags is None:
        lags = max(_correlation_lags(wp * ep, 1), _correlation_lags(wr * er, 1))
    cov_all = _covariance(bread, scores, int(lags)) / np.outer(scale, scale)
    p = len(free)
    full, c = _expand(fit.x[:p], cov_all[:p, :p], free)
    return IdentifiedModel("output_error", *map(float, full), covariance=c, level=level,
                           residual_rms={"psi": float(np.sqrt(np.mean(ep**2))),
                                         "r": float(np.sqrt(np.mean(er**2)))},
                           samples=int(t.size), lags=int(lags),
                           extra={"r0": float(fit.x[-2]), "psi0": float(fit.x[-1])})


__all__ = ["output_error_fit", "simulate_response"]
