"""Wave spectra S(omega) and the sea state that selects one (paper eq 10).

All spectra here are one-sided, long-crested wave elevation spectra in
m^2 s/rad, functions of the absolute (earth-fixed) wave frequency omega in rad/s.
They are normalised so that the significant wave height is ``hs = 4 sqrt(m0)``
with ``m0 = int_0^inf S(omega) d omega``; frequencies ``omega <= 0`` give
``S = 0`` (no warnings), so the functions are safe on any grid.

The three spectra share one shape family (Bretschneider): in the dimensionless
frequency ``nu = omega / omega_p`` the ITTC and Pierson-Moskowitz spectra are
the same curve, ``S dnu = (5/16) hs^2 nu^-5 exp(-5/4 nu^-4)``, and JONSWAP adds
a peak enhancement. This is used below to compute frequency bands once, in
``nu``, for every period.

The ITTC two-parameter spectrum is the paper's eq 10 *with the square on hs*
that the print drops (NOTES.md). With the rounded constants 173 and 691 its
zeroth moment is ``m0 = 173 hs^2 / (4 * 691)``, so ``4 sqrt(m0) = 1.00072 hs``:
the 0.07 % excess is the ITTC formula's, not a numerical error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache, partial

import numpy as np

from coursekeeper.validation import InputError, finite, non_negative, one_of, positive, positive_int

ITTC_A = 173.0
"""Numerator constant of the ITTC spectrum (eq 10), m^2 s^-4 per (m^2 s^4)."""
ITTC_B = 691.0
"""Exponent constant of the ITTC spectrum (eq 10), s^4 per s^4."""

SPECTRA = ("ittc", "pm", "jonswap")
"""Names accepted by :class:`SeaState`: ITTC (eq 10), modified PM, JONSWAP."""

BAND_TAIL_FRACTION = 1.0e-3
"""Fraction of m0 left outside the default frequency band (half below, half above)."""


def _positive_part(omega):
    """Return ``(omega, mask, safe)``: the array, where it is > 0, and a copy with 1 elsewhere."""
    w = np.asarray(omega, dtype=float)
    mask = w > 0.0
    return w, mask, np.where(mask, w, 1.0)


def _bretschneider(omega, hs, a, b):
    """``hs^2 a omega^-5 exp(-b omega^-4)`` for omega > 0 and 0 elsewhere, m^2 s/rad."""
    w, mask, ws = _positive_part(omega)
    # Log form: at tiny omega, omega^-5 overflows while exp(-b omega^-4) underflows
    # first; their product is exactly 0, which the log form returns without warnings.
    with np.errstate(over="ignore", divide="ignore", under="ignore"):
        log_s = math.log(a) - 5.0 * np.log(ws) - b / ws**4
        s = hs * hs * np.exp(log_s)
    out = np.where(mask, s, 0.0)
    return out if w.ndim else out[()]


def ittc(omega, hs, t1):
    """ITTC two-parameter wave spectrum, corrected eq 10.

    ``S(omega) = 173 hs^2 / (t1^4 omega^5) exp(-691 / (t1^4 omega^4))``

    Parameters
    ----------
    omega : float or array_like
        Wave frequency, rad/s. Values ``<= 0`` give 0.
    hs : float
        Significant wave height, m (>= 0).
    t1 : float
        Mean (centroid) wave period ``T1 = 2 pi m0 / m1``, s (> 0).

    Returns
    -------
    float or ndarray
        Spectral density, m^2 s/rad, of the shape of ``omega``.

    Notes
    -----
    Peak at ``omega_p = (4 * 691 / 5)^(1/4) / t1`` (:func:`ittc_peak_frequency`).
    ``m0 = 173 hs^2 / 2764`` and ``2 pi m0 / m1 = 1.00005 t1`` analytically.
    """
    hs = non_negative("hs", hs)
    t1 = positive("t1", t1)
    t4 = t1**4
    return _bretschneider(omega, hs, ITTC_A / t4, ITTC_B / t4)


def pierson_moskowitz(omega, hs, tp):
    """Modified Pierson-Moskowitz (Bretschneider) spectrum in peak-period form.

    ``S(omega) = (5/16) hs^2 omega_p^4 omega^-5 exp(-(5/4) (omega_p/omega)^4)``,
    ``omega_p = 2 pi / tp``; exactly ``m0 = hs^2 / 16``.

    Parameters
    ----------
    omega : float or array_like
        Wave frequency, rad/s. Values ``<= 0`` give 0.
    hs : float
        Significant wave height, m (>= 0).
    tp : float
        Peak period, s (> 0).

    Returns
    -------
    float or ndarray
        Spectral density, m^2 s/rad.
    """
    hs = non_negative("hs", hs)
    tp = positive("tp", tp)
    wp4 = (2.0 * math.pi / tp) ** 4
    return _bretschneider(omega, hs, 5.0 / 16.0 * wp4, 1.25 * wp4)


def _peak_enhancement(nu, gamma, sigma_a, sigma_b):
    """JONSWAP factor ``gamma^r(nu)`` at the dimensionless frequency ``nu = omega/omega_p``."""
    sigma = np.where(nu <= 1.0, sigma_a, sigma_b)
    return gamma ** np.exp(-((nu - 1.0) ** 2) / (2.0 * sigma**2))


@lru_cache(maxsize=64)
def _jonswap_m0_ratio(gamma, sigma_a, sigma_b):
    """``m0(JONSWAP shape) / m0(PM)`` for the same hs, tp: the integral of the shape in nu."""
    from scipy import integrate  # imported where used (1 s)

    def integrand(nu):
        return 5.0 * nu**-5 * math.exp(-1.25 * nu**-4) * float(
            _peak_enhancement(nu, gamma, sigma_a, sigma_b)
        )

    # Split at the peak, where sigma switches; the far tail beyond nu = 50 is < 1e-6 of m0.
    lo, _ = integrate.quad(integrand, 0.2, 1.0, epsabs=0.0, epsrel=1e-12, limit=200)
    hi, _ = integrate.quad(integrand, 1.0, 50.0, epsabs=0.0, epsrel=1e-12, limit=200)
    tail = 1.0 - math.exp(-1.25 * 50.0**-4)  # PM tail above nu = 50, where gamma^r = 1
    return lo + hi + tail


def jonswap_dnv_factor(gamma):
    """DNV-RP-C205 approximate normalising factor ``A_gamma = 1 - 0.287 ln(gamma)``.

    Given for comparison only: :func:`jonswap` normalises numerically instead.
    For ``gamma = 3.3`` the approximation is within 0.3 % of the exact factor.

    Parameters
    ----------
    gamma : float or ndarray
        JONSWAP peak-enhancement factor, dimensionless (>= 1).
    """
    return 1.0 - 0.287 * math.log(positive("gamma", gamma))


def jonswap(omega, hs, tp, gamma=3.3, sigma_a=0.07, sigma_b=0.09):
    """JONSWAP spectrum, normalised numerically so that ``4 sqrt(m0) = hs``.

    ``S(omega) = S_PM(omega; hs, tp) gamma^r / I(gamma)`` with
    ``r = exp(-(omega - omega_p)^2 / (2 sigma^2 omega_p^2))``, ``sigma = sigma_a``
    for ``omega <= omega_p`` and ``sigma_b`` above, ``omega_p = 2 pi / tp``, and
    ``I = int 5 nu^-5 exp(-5/4 nu^-4) gamma^r(nu) d nu`` computed once per
    ``(gamma, sigma_a, sigma_b)`` by adaptive quadrature (relative 1e-12), rather
    than the DNV approximation ``1/I ~ 1 - 0.287 ln gamma`` (:func:`jonswap_dnv_factor`).

    Parameters
    ----------
    omega : float or array_like
        Wave frequency, rad/s. Values ``<= 0`` give 0.
    hs : float
        Significant wave height, m (>= 0).
    tp : float
        Peak period, s (> 0).
    gamma : float, optional
        Peak enhancement factor, dimensionless (>= 1; 1 gives :func:`pierson_moskowitz`).
    sigma_a, sigma_b : float, optional
        Peak widths below and above the peak, dimensionless (> 0).

    Returns
    -------
    float or ndarray
        Spectral density, m^2 s/rad.
    """
    gamma = finite("gamma", gamma)
    if gamma < 1.0:
        raise InputError(f"gamma must be >= 1, got {gamma!r}")
    sigma_a = positive("sigma_a", sigma_a)
    sigma_b = positive("sigma_b", sigma_b)
    s_pm = pierson_moskowitz(omega, hs, tp)
    nu = np.asarray(omega, dtype=float) * tp / (2.0 * math.pi)
    enh = _peak_enhancement(nu, gamma, sigma_a, sigma_b)
    return s_pm * enh / _jonswap_m0_ratio(gamma, sigma_a, sigma_b)


def spectral_moment(spectrum_values, omega, n=0):
    """Spectral moment ``m_n = int omega^n S(omega) d omega`` by the trapezoidal rule.

    Parameters
    ----------
    spectrum_values : array_like, shape (m,)
        ``S(omega)`` on the grid, m^2 s/rad.
    omega : array_like, shape (m,)
        Increasing frequency grid, rad/s.
    n : int or float, optional
        Order of the moment.

    Returns
    -------
    float
        ``m_n``, m^2 (rad/s)^n.
    """
    from scipy import integrate  # imported where used (1 s)
    s = np.asarray(spectrum_values, dtype=float)
    w = np.asarray(omega, dtype=float)
    if s.shape != w.shape:
        raise InputError(f"spectrum_values and omega must share a shape, got {s.shape}, {w.shape}")
    return float(integrate.trapezoid(w**n * s, w))


def ittc_peak_frequency(t1):
    """Peak frequency of the ITTC spectrum, ``(4 * 691 / 5)^(1/4) / t1``, rad/s.

    Parameters
    ----------
    t1 : float or ndarray
        Mean (centroid) wave period ``T1``, s.
    """
    return (4.0 * ITTC_B / 5.0) ** 0.25 / positive("t1", t1)


def mean_period(spectrum_values, omega):
    """Mean (centroid) period ``T1 = 2 pi m0 / m1``, s, from a spectrum on a grid.

    Parameters
    ----------
    spectrum_values : ndarray
        Spectral density on the grid, m^2 s/rad.
    omega : ndarray
        Wave-frequency grid, rad/s, increasing.
    """
    return 2.0 * math.pi * spectral_moment(spectrum_values, omega, 0) / spectral_moment(
        spectrum_values, omega, 1
    )


def _bretschneider_quantile(q):
    """Dimensionless frequency ``nu`` below which a fraction ``q`` of m0 lies (ITTC/PM)."""
    # The cumulative of the Bretschneider shape is exp(-5/4 nu^-4), inverted here.
    return (1.25 / -math.log(q)) ** 0.25


@lru_cache(maxsize=64)
def _jonswap_quantile(q, gamma, sigma_a, sigma_b):
    """Dimensionless frequency ``nu`` below which a fraction ``q`` of the JONSWAP m0 lies."""
    from scipy import optimize  # imported where used (1 s)
    total = _jonswap_m0_ratio(gamma, sigma_a, sigma_b)

    def cumulative(nu):
        from scipy import integrate  # imported where used (1 s)
        def f(x):
            return 5.0 * x**-5 * math.exp(-1.25 * x**-4) * float(
                _peak_enhancement(x, gamma, sigma_a, sigma_b)
            )

        pts = [1.0] if 0.2 < 1.0 < nu else None
        val, _ = integrate.quad(f, 0.2, nu, points=pts, epsabs=0.0, epsrel=1e-10, limit=200)
        return val / total - q

    # Beyond nu = 3 the shape is PM again, so the upper quantile has a closed form there.
    if q > 1.0 - (1.0 - math.exp(-1.25 * 3.0**-4)) / total:
        return (1.25 / -math.log(1.0 - (1.0 - q) * total)) ** 0.25
    return optimize.brentq(cumulative, 0.3, 3.0, xtol=1e-10)


@dataclass(frozen=True)
class SeaState:
    """A long-crested irregular sea: spectrum, height, period, heading and discretisation.

    Parameters
    ----------
    spectrum : {"ittc", "pm", "jonswap"}
        Spectrum name: ITTC two-parameter (eq 10, corrected), modified
        Pierson-Moskowitz, or JONSWAP.
    hs : float
        Significant wave height, m (>= 0; 0 is calm water).
    period : float
        Characteristic period, s (> 0): the mean period ``T1`` for ``"ittc"``
        (the paper's ``T``), the peak period ``Tp`` for ``"pm"`` and ``"jonswap"``.
    heading : float
        Encounter angle ``beta``, rad: ``pi`` head seas (waves from ahead,
        propagating towards -x of the ship), ``0`` following seas, ``pi/2``
        beam seas from port (propagating towards starboard). The propagation
        direction in the body frame (x forward, y starboard, z down) is
        ``(cos beta, sin beta)``. Default 3 pi/4 (135 deg, the paper's case).
    n_components : int
        Number of regular wave components (the paper uses 60).
    omega_min, omega_max : float or None
        Frequency band, rad/s. ``None`` chooses the band that leaves out
        :data:`BAND_TAIL_FRACTION` (0.1 %) of m0, half at each end: for ITTC and
        PM that is ``0.6368 omega_p .. 7.071 omega_p``, i.e. 0.386 .. 4.29 rad/s
        for ``T1 = 8 s``; for JONSWAP it is found numerically.
    random_frequencies : bool
        If True, each component's frequency is drawn uniformly inside its band
        (so the sea does not repeat); otherwise it sits at the band centre.
    gamma : float
        JONSWAP peak enhancement factor (>= 1); ignored by the other spectra.
    """

    spectrum: str = "ittc"
    hs: float = 4.0
    period: float = 8.0
    heading: float = 3.0 * math.pi / 4.0
    n_components: int = 60
    omega_min: float | None = None
    omega_max: float | None = None
    random_frequencies: bool = False
    gamma: float = 3.3

    def __post_init__(self):
        one_of("spectrum", self.spectrum, SPECTRA)
        object.__setattr__(self, "hs", non_negative("hs", self.hs))
        object.__setattr__(self, "period", positive("period", self.period))
        object.__setattr__(self, "heading", finite("heading", self.heading))
        object.__setattr__(self, "n_components", positive_int("n_components", self.n_components))
        if not isinstance(self.random_frequencies, (bool, np.bool_)):
            raise InputError(
                f"random_frequencies must be a bool, got {self.random_frequencies!r}"
            )
        gamma = finite("gamma", self.gamma)
        if gamma < 1.0:
            raise InputError(f"gamma must be >= 1, got {self.gamma!r}")
        object.__setattr__(self, "gamma", gamma)
        for name in ("omega_min", "omega_max"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, positive(name, value))
        lo, hi = self.band
        if not hi > lo:
            raise InputError(f"omega_max must be > omega_min, got {hi!r} <= {lo!r}")

    @property
    def peak_frequency(self) -> float:
        """Peak frequency of the spectrum, rad/s."""
        if self.spectrum == "ittc":
            return ittc_peak_frequency(self.period)
        return 2.0 * math.pi / self.period

    @property
    def band(self) -> tuple[float, float]:
        """Frequency band ``(omega_min, omega_max)`` actually used, rad/s."""
        q_lo = 0.5 * BAND_TAIL_FRACTION
        q_hi = 1.0 - 0.5 * BAND_TAIL_FRACTION
        if self.spectrum == "jonswap":
            nu_lo = _jonswap_quantile(q_lo, self.gamma, 0.07, 0.09)
            nu_hi = _jonswap_quantile(q_hi, self.gamma, 0.07, 0.09)
        else:
            nu_lo, nu_hi = _bretschneider_quantile(q_lo), _bretschneider_quantile(q_hi)
        wp = self.peak_frequency
        lo = self.omega_min if self.omega_min is not None else nu_lo * wp
        hi = self.omega_max if self.omega_max is not None else nu_hi * wp
        return float(lo), float(hi)

    @property
    def spectrum_function(self):
        """``S(omega)`` as a one-argument function (the name is dispatched here, once)."""
        if self.spectrum == "ittc":
            return partial(ittc, hs=self.hs, t1=self.period)
        if self.spectrum == "pm":
            return partial(pierson_moskowitz, hs=self.hs, tp=self.period)
        return partial(jonswap, hs=self.hs, tp=self.period, gamma=self.gamma)

    def spectrum_values(self, omega):
        """Spectral density of this sea, m^2 s/rad (eq 10 for the ITTC spectrum).

        Parameters
        ----------
        omega : float or ndarray
            Wave frequencies, rad/s.
        """
        return self.spectrum_function(omega)

    def m0(self, band_only: bool = False) -> float:
        """Zeroth spectral moment ``m0 = int S dw``, m^2 (``Hs = 4 sqrt(m0)``).

        Parameters
        ----------
        band_only : bool, optional
            Integrate only over :attr:`band`, the band the realisation samples
            (default: all frequencies).
        """
        from scipy import integrate  # imported where used (1 s)
        if self.hs == 0.0:
            return 0.0
        lo, hi = self.band if band_only else (0.0, np.inf)
        wp = self.peak_frequency
        pts = [wp] if lo < wp < hi else None
        if not band_only:
            lo, hi = 0.05 * wp, 200.0 * wp  # < 1e-9 of m0 outside, by the Bretschneider tails
        val, _ = integrate.quad(
            self.spectrum_function, lo, hi, points=pts, epsabs=0.0, epsrel=1e-10, limit=400
        )
        return float(val)


__all__ = ["BAND_TAIL_FRACTION", "ITTC_A", "ITTC_B", "SPECTRA", "SeaState", "ittc",
           "ittc_peak_frequency", "jonswap", "jonswap_dnv_factor", "mean_period",
           "pierson_moskowitz", "spectral_moment"]
