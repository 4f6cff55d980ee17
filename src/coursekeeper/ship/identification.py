"""Identification of the steering model of eq 9 from recorded heading, rate and rudder.

The model fitted is eq 9 with a constant in place of the wave moment::

    r' = a1 r + a2 r|r| + a3 delta + b,        psi' = r

where ``b`` (rad/s^2) takes the mean wave yaw moment and any rudder offset (a rudder
angle ``-b/a3`` holds the course); ``a4 d`` itself cannot be identified without a measured
moment. Two estimators, both with confidence intervals:

* :func:`equation_error_fit`, linear least squares on the model with **filtered
  derivatives**. One Gaussian kernel ``h`` (standard deviation ``smoothing`` s) is applied
  to every signal, and the derivative of the filtered rate is the convolution with the
  kernel's own derivative ``h'`` (the kernel is lowered to vanish at its ends, so there are
  no boundary terms). Convolution commutes with differentiation, so
  ``h' * r = a1 h * r + a2 h * (r|r|) + a3 h * delta + b`` holds exactly for the true
  coefficients: the filter introduces no bias of its own, it only removes the noise
  above ``~0.8/smoothing`` rad/s (a Savitzky-Golay derivative would add the local
  polynomial's truncation error instead; a causal state-variable filter the same
  commutation, with a start-up transient). The remaining biases are those of any
  equation-error estimator: rate noise in the regressors shrinks ``a1`` by the factor
  ``var(h * r) / (var(h * r) + var(h * noise))`` (about 1e-4 at 2 deg/min of gyro noise
  in a zig-zag), ``h * (r|r|)`` of a noisy rate is biased by about ``sigma^2 sign(r)``,
  and an unmeasured disturbance correlated with the rudder (waves in closed loop) biases
  every coefficient.
* :func:`output_error_fit`, which simulates eq 9 with the recorded rudder from a fitted
  initial state and fits the coefficients to the heading and rate by
  :func:`scipy.optimize.least_squares`, each channel weighted by its residual level. The
  Jacobian comes from the sensitivity equations integrated with the state (exact for the
  discrete RK4 model), and gives the covariance.

The residuals of both are correlated in time (filtered noise, wave moments, model error),
so the classical ``s^2 (X^T X)^-1`` would be too narrow. Both use the sandwich (HAC,
Newey-West) covariance ``H^-1 S H^-1`` with ``S`` the long-run covariance of the scores
``x_t e_t`` summed over ``lags`` (at least the filter's memory, and as far as the
residuals' autocorrelation reaches). For the equation error the standard errors are at
least those that white rate noise of the record's own level gives through the filters
(the HAC sum of derivative-filtered noise runs short in records of a few minutes). The
intervals are normal at the given level; Nomoto's
``K = -a3/a1`` and ``T = -1/a1`` get theirs by the delta method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from coursekeeper.ship.steering import SteeringModel
from coursekeeper.validation import InputError, finite_array, in_range, positive

COEFFICIENTS = ("a1", "a2", "a3", "b")
"""The fitted coefficients of eq 9, in the order of :attr:`IdentifiedModel.covariance`."""

UNITS = {"a1": "1/s", "a2": "1/rad", "a3": "1/s^2", "b": "rad/s^2", "K": "1/s", "T": "s",
         "rudder_offset": "rad"}
"""SI unit of every estimate."""

MIN_SAMPLES = 50
"""Fewest samples a record may have."""


def _normal_quantile(level: float) -> float:
    """Two-sided standard normal quantile of ``level`` (bisection on erf; no scipy.stats)."""
    target = 0.5 + level / 2.0
    lo, hi = 0.0, 10.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if 0.5 * (1.0 + math.erf(mid / math.sqrt(2.0))) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class IdentifiedModel:
    """Estimated coefficients of eq 9 with their covariance.

    Parameters
    ----------
    method : str
        ``"equation_error"`` or ``"output_error"``.
    a1 : float
        Linear yaw damping, 1/s.
    a2 : float
        Quadratic yaw damping, 1/rad (0 if not fitted).
    a3 : float
        Rudder effectiveness, 1/s^2.
    b : float
        Constant yaw acceleration (mean wave moment, rudder offset), rad/s^2.
    covariance : ndarray, shape (4, 4)
        Covariance of ``(a1, a2, a3, b)`` in their SI units (zero row and column for a
        coefficient held fixed).
    level : float
        Confidence level of :meth:`intervals`, dimensionless in (0, 1).
    residual_rms : dict of str to float
        RMS of the residuals: ``"r_dot"`` (rad/s^2) for the equation error; ``"psi"``
        (rad) and ``"r"`` (rad/s) for the output error.
    samples : int
        Samples used.
    lags : int
        Lags of the HAC covariance, samples.
    extra : dict, optional
        Further fitted quantities (the output error's initial state ``r0``, rad/s, and
        ``psi0``, rad).
    """

    method: str
    a1: float
    a2: float
    a3: float
    b: float
    covariance: np.ndarray
    level: float
    residual_rms: dict
    samples: int
    lags: int
    extra: dict = field(default_factory=dict)

    @property
    def K(self) -> float:  # noqa: N802 - Nomoto's name
        """Nomoto gain ``-a3/a1``, 1/s."""
        return -self.a3 / self.a1

    @property
    def T(self) -> float:  # noqa: N802 - Nomoto's name
        """Nomoto time constant ``-1/a1``, s."""
        return -1.0 / self.a1

    def estimates(self) -> dict:
        """Every estimate with its standard error, SI units.

        Returns
        -------
        dict of str to (float, float)
            ``name -> (value, standard error)`` for ``a1, a2, a3, b, K, T`` and
            ``rudder_offset = -b/a3`` (rad), the derived ones by the delta method.
        """
        c = self.covariance
        a1, a3, b = self.a1, self.a3, self.b
        grads = {"K": np.array([a3 / a1**2, 0.0, -1.0 / a1, 0.0]),
                 "T": np.array([1.0 / a1**2, 0.0, 0.0, 0.0]),
                 "rudder_offset": np.array([0.0, 0.0, b / a3**2, -1.0 / a3])}
        out = {name: (float(getattr(self, name)), float(math.sqrt(max(c[i, i], 0.0))))
               for i, name in enumerate(COEFFICIENTS)}
        values = {"K": self.K, "T": self.T, "rudder_offset": -b / a3}
        for name, g in grads.items():
            out[name] = (float(values[name]), float(math.sqrt(max(g @ c @ g, 0.0))))
        return out

    def intervals(self) -> dict:
        """Normal confidence intervals at :attr:`level`, SI units.

        Returns
        -------
        dict of str to (float, float)
            ``name -> (low, high)`` for the names of :meth:`estimates`.
        """
        z = _normal_quantile(self.level)
        return {k: (v - z * s, v + z * s) for k, (v, s) in self.estimates().items()}

    def steering_model(self, a4: float, stall_angle: float | None = None) -> SteeringModel:
        """The identified eq 9 as a :class:`SteeringModel` (the bias is not part of it).

        Parameters
        ----------
        a4 : float
            Inverse yaw inertia, 1/(kg m^2), which the record cannot give (no moment is
            measured): the vessel's derived value.
        stall_angle : float, optional
            Rudder stall angle, rad.
        """
        return SteeringModel(self.a1, self.a2, self.a3, a4, stall_angle)

    def to_dict(self) -> dict:
        """A JSON-ready summary: estimates, standard errors and intervals (SI), fit data.

        Returns
        -------
        dict
            ``{"method", "level", "samples", "lags", "residual_rms", "estimates": {name:
            {"value", "std_error", "low", "high", "unit"}}, ...}``.
        """
        ci = self.intervals()
        est = {k: {"value": v, "std_error": s, "low": ci[k][0], "high": ci[k][1],
                   "unit": UNITS[k]} for k, (v, s) in self.estimates().items()}
        return {"method": self.method, "level": self.level, "samples": self.samples,
                "lags": self.lags, "residual_rms": dict(self.residual_rms),
                "estimates": est, **{k: float(v) for k, v in self.extra.items()}}


# --------------------------------------------------------------------------------------
# Records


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


def _expand(theta, cov, free):
    """Coefficients and covariance over all of :data:`COEFFICIENTS` (fixed ones zero)."""
    full = np.zeros(4)
    full[free] = theta
    c = np.zeros((4, 4))
    c[np.ix_(free, free)] = cov
    return full, c


# --------------------------------------------------------------------------------------
# Equation error


def equation_error_fit(t, r, delta, *, smoothing: float = 1.0, quadratic: bool = True,
                       level: float = 0.95, lags: int | None = None) -> IdentifiedModel:
    """Least squares on eq 9 with filtered derivatives (equation error).

    Parameters
    ----------
    t : array_like
        Sample times, s (uniform: see :func:`uniform_record`).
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


# --------------------------------------------------------------------------------------
# Output error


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


def _noise_level(x) -> float:
    """White-noise level of a smooth signal plus noise, from its second differences."""
    return float(np.std(np.diff(x, 2)) / math.sqrt(6.0))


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
        Sample times, s (uniform: see :func:`uniform_record`).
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
        Starting point (default: :func:`equation_error_fit` of the same record).
    lags : int, optional
        Lags of the HAC covariance, samples (default: from the residuals'
        autocorrelation).
    smoothing : float, optional
        Kernel of the default starting point's equation-error fit, s.

    Returns
    -------
    IdentifiedModel
        The estimates, residual RMS ``"psi"`` (rad) and ``"r"`` (rad/s), covariance, and
        the fitted ``r0`` and ``psi0`` in :attr:`IdentifiedModel.extra`.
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


@dataclass(frozen=True)
class Identifiability:
    """Whether a record determines eq 9, judged from its two fits.

    Parameters
    ----------
    refusals : tuple of str
        Reasons the fitted model is not a model of the ship (empty: usable).
    warnings : tuple of str
        Reasons to use it with care.
    explained : float
        Share of the rate of turn's variance that the rudder explains through the fitted
        model (the output error's simulated rate against the recorded one), dimensionless
        (1: all of it; near 0: the disturbance dominates).
    """

    refusals: tuple
    warnings: tuple
    explained: float

    @property
    def usable(self) -> bool:
        """No refusal."""
        return not self.refusals


MIN_EXPLAINED = 0.5
"""Least share of the rate's variance the rudder must explain (zig-zags 0.997 and more;
the paper's course keeping in Hs 4 m: 0.01 under ASMC+NDO)."""

WARN_EXPLAINED = 0.9
"""Below this share, the model is kept with a warning."""


def identifiability(t, psi, r, delta, ee: IdentifiedModel, oe: IdentifiedModel,
                    method: str = "output_error") -> Identifiability:
    """Judge whether a record determines eq 9: excitation, signs, intervals, agreement.

    A course-keeping log in waves does not: the feedback makes the rudder a function of
    the wave-driven heading, so the unmeasured wave moment is correlated with the rudder
    and biases every coefficient, the two estimators differently (measured on 300-600 s
    logs at Hs 4 m: PID and SMC give ``a3 > 0`` and ``T`` of 0.03 s by output error, ``a1
    > 0`` by equation error; ASMC+NDO's rudder explains 1 % of the rate). Refused:

    * the rudder explains less than :data:`MIN_EXPLAINED` of the rate of turn's variance
      through the fitted model (the output error's simulated rate);
    * ``a3 >= 0`` (a rudder to port, eq-9 sign, turns every ship to port: ``a3 < 0``), or
      its interval contains 0;
    * the two estimators disagree on the sign of ``a1`` or ``a3``, or by more than a
      factor 2 on ``a3``;
    * ``|T|`` shorter than two sample steps (a response the record cannot resolve).

    Warned: ``a1 >= 0`` (directionally unstable) or its interval containing 0 (``T`` not
    determined), and an explained share below :data:`WARN_EXPLAINED`.

    Parameters
    ----------
    t, psi, r, delta : ndarray
        The uniform record (s, rad, rad/s, rad).
    ee, oe : IdentifiedModel
        Its equation-error and output-error fits.
    method : str, optional
        The fit to be used, ``"output_error"`` or ``"equation_error"``.

    Returns
    -------
    Identifiability
    """
    fit = oe if method == "output_error" else ee
    with np.errstate(all="ignore"):
        _, rs = simulate_response(t, delta, oe.a1, oe.a2, oe.a3, oe.b,
                                  oe.extra.get("r0", float(r[0])), 0.0)
        var = float(np.var(r))
        explained = 1.0 - float(np.var(rs - r)) / var if var > 0 else 0.0
    explained = explained if math.isfinite(explained) else -math.inf
    ci = fit.intervals()
    dt = float(t[1] - t[0])
    refusals, warnings = [], []
    if explained < MIN_EXPLAINED:
        refusals.append(f"the rudder explains {max(explained, 0.0):.0%} of the rate of turn "
                        f"(needs {MIN_EXPLAINED:.0%}): the disturbance dominates")
    if fit.a3 >= 0.0:
        refusals.append(f"a3 = {fit.a3:+.3g} 1/s^2, the wrong sign (every ship's is < 0)")
    elif ci["a3"][1] >= 0.0:
        refusals.append(f"a3's {fit.level:.0%} interval [{ci['a3'][0]:.3g}, "
                        f"{ci['a3'][1]:.3g}] contains 0")
    if (math.copysign(1.0, ee.a3) != math.copysign(1.0, oe.a3)
            or math.copysign(1.0, ee.a1) != math.copysign(1.0, oe.a1)
            or not 0.5 <= ee.a3 / oe.a3 <= 2.0):
        refusals.append(f"the estimators disagree (equation / output error: a1 {ee.a1:.3g} / "
                        f"{oe.a1:.3g}, a3 {ee.a3:.3g} / {oe.a3:.3g})")
    if abs(fit.T) < 2.0 * dt:
        refusals.append(f"T = {fit.T:.3g} s is shorter than two sample steps "
                        f"({2.0 * dt:g} s)")
    if fit.a1 >= 0.0:
        warnings.append(f"a1 = {fit.a1:+.3g} 1/s >= 0: the fitted ship is directionally "
                        f"unstable")
    elif ci["a1"][1] >= 0.0:
        warnings.append(f"a1's {fit.level:.0%} interval [{ci['a1'][0]:.3g}, "
                        f"{ci['a1'][1]:.3g}] contains 0: T is not determined")
    if MIN_EXPLAINED <= explained < WARN_EXPLAINED:
        warnings.append(f"the rudder explains only {explained:.0%} of the rate of turn")
    return Identifiability(tuple(refusals), tuple(warnings), float(explained))


def identify(t, psi, r, delta, *, method: str = "output_error", smoothing: float = 1.0,
             quadratic: bool = True, level: float = 0.95,
             check: bool = True) -> IdentifiedModel:
    """Identify eq 9 from a record: checked, put on a uniform grid, fitted.

    Parameters
    ----------
    t : array_like
        Sample times, s.
    psi : array_like
        Heading, rad (unwrapped).
    r : array_like
        Rate of turn, rad/s.
    delta : array_like
        Rudder angle reached, rad (eq-9 sign).
    method : str, optional
        ``"output_error"`` (default, started from the equation error) or
        ``"equation_error"``.
    smoothing : float, optional
        Kernel of the equation-error fit, s.
    quadratic : bool, optional
        Fit ``a2`` (default); False holds it at 0.
    level : float, optional
        Confidence level, dimensionless.
    check : bool, optional
        Refuse a record that does not determine eq 9 (:func:`identifiability`; default);
        False returns the fit whatever it is worth.

    Returns
    -------
    IdentifiedModel

    Raises
    ------
    InputError
        A bad record or, with ``check``, one :func:`identifiability` refuses (the reasons
        on one line).
    """
    if method not in ("output_error", "equation_error"):
        raise InputError(f"method must be 'output_error' or 'equation_error', got {method!r}")
    t, psi, r, delta = uniform_record(t, psi, r, delta)
    ee = equation_error_fit(t, r, delta, smoothing=smoothing, quadratic=quadratic, level=level)
    if method == "equation_error" and not check:
        return ee
    oe = output_error_fit(t, psi, r, delta, quadratic=quadratic, level=level, initial=ee)
    if check:
        verdict = identifiability(t, psi, r, delta, ee, oe, method)
        if not verdict.usable:
            raise InputError(f"the record does not determine eq 9: "
                             f"{'; '.join(verdict.refusals[:2])}")
    return oe if method == "output_error" else ee


__all__ = ["COEFFICIENTS", "MAX_CONDITION", "MIN_EXPLAINED", "MIN_SAMPLES", "UNITS",
           "WARN_EXPLAINED", "Identifiability", "IdentifiedModel", "equation_error_fit",
           "gaussian_kernels", "identifiability", "identify", "output_error_fit",
           "simulate_response", "uniform_record"]
