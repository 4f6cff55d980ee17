"""Online estimate of the encounter peak frequency of first-order wave heading motion.

The wave filter's model (:mod:`coursekeeper.autopilots.wave_filter`) needs the peak
frequency ``w0`` of the wave heading. It follows from the sea state only when the sea
state is known, and it moves with every course change (the encounter frequency, eq 13,
depends on the encounter angle). Fossen (*Handbook of Marine Craft Hydrodynamics and
Motion Control*, Wiley 2011, sec. 11.3.1, "Wave frequency estimation") and Belleter,
Galeazzi & Fossen ("Experimental verification of a global exponential stable nonlinear
wave encounter frequency estimator", Ocean Engineering 97, 2015) estimate it online from
the measured motion; this module does so from the measured heading.

**The estimator.** A sinusoid ``y = A sin(w t + phi)`` obeys ``y'' = -w^2 y``; Belleter
et al. (after Hou, "Parameter identification of sinusoids", IEEE TAC 57(2), 2012) fit
``theta = -w^2`` in the regression ``y'' = theta y`` of band-pass filtered signals. Here
the same regression is solved by recursive least squares with exponential forgetting
(time constant ``T``), in its integrated form (``E[y'' y] = -E[y'^2]`` for a stationary
signal, integration by parts), which needs one derivative instead of two and gives a
positive ``w^2`` by construction::

    m0 = F(s) y^2,    m2 = F(s) y'^2,    F(s) = 1 / (1 + s T/2)^2,
    w_hat^2 = (m2 + w_init^2 P0) / (m0 + P0),      clipped to [w_min, w_max]

The forgetting ``F`` is two first-order stages of ``T/2`` in cascade (mean age ``T``
like one stage of ``T``): a single stage leaves a ripple at ``2 w`` of about
``1 / (w T)`` in ``w_hat`` (2 % peak to peak at 0.9 rad/s and 60 s, in antiphase between
``m0`` and ``m2``), which would retune the wave filter every half wave period; two
stages reduce it to ``(1 / (w T))^2``.

with ``y`` the measured heading through a band-pass ``G(s)`` (two second-order
Butterworth high-pass sections at ``w_min``, a fourth-order high-pass, cascaded with a
second-order Butterworth low-pass at ``w_max``):

* for a sinusoid the ratio ``E[y'^2] / E[y^2]`` is ``w^2`` whatever the gain of ``G`` at
  ``w``: the prefilter removes the LF ship motion and the high-frequency sensor noise
  without biasing the estimate of a narrow-band wave. The high-pass is of fourth order
  (``G`` has a quadruple zero at ``s = 0``: a steady heading, a turn, and LF yaw
  oscillations at 0.03 rad/s are attenuated 1e-3 times) because LF heading left in the
  band has almost no derivative power and pulls the estimate down (measured: 3 deg of
  0.03 rad/s yaw through a second-order high-pass biased it 6 % low while the wave
  envelope faded);
* for a broad spectrum it is ``sqrt(m2/m0)``, Rice's mean zero-up-crossing frequency of
  the band-passed heading (Rice 1944): the dominant frequency, slightly above the peak of
  a spectrum with a long high-frequency tail;
* ``P0 = min_wave_rms^2`` is a constant prior (ridge regularisation of the least
  squares): where the band holds less wave heading than ``min_wave_rms`` (calm water, or
  noise only) the estimate stays near ``w_init`` instead of following the noise, and it
  can never leave ``[w_min, w_max]``.

A heading step or the onset of a turn passes the high-pass as a transient of the order
of ``rate / w_min`` (a degree for a 0.2 deg/s turn) at low frequency, which pulls the
estimate down for about ``T``; the wave filter therefore feeds the estimator the
measured heading less its LF model's open-loop response to the rudder
(:meth:`coursekeeper.autopilots.wave_filter.WaveFilter.step`).

Why this and not a second-order AR model fitted by RLS on the sampled heading: at a
sample rate of 10-20 Hz the AR pole pair of a 0.8 rad/s wave lies within 1e-3 of the
unit circle, and white sensor noise biases the AR coefficient ``2 cos(w dt)`` by the
noise-to-signal ratio, which moves ``w`` by tens of per cent (the AR form would need a
decimated signal). The moment ratio is a continuous-time quantity, independent of the
sample rate, and its noise bias is the noise's share of the band-passed derivative power
(a few per cent at 0.1 deg of gyrocompass noise, measured in docs/wave_filter.md). An
adaptive notch (Regalia 1991) has the same fixed point for a sinusoid but a
gradient's local convergence; the least-squares form has none of its step-size tuning.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from coursekeeper.units import wrap
from coursekeeper.validation import InputError, finite, positive

DEG = math.pi / 180.0


class WaveFrequencyEstimator:
    """Recursive estimate of the dominant (encounter) frequency of the wave heading.

    The algorithm of the module docstring: band-pass the measured heading, average the
    power of the band-passed heading and of its rate with exponential forgetting, and
    take the square root of their ratio (regularised towards ``initial``), bounded.
    :meth:`step` takes the time explicitly (varying intervals allowed; the band-pass is
    discretised exactly for the heading linear between readings).

    Parameters
    ----------
    initial : float, optional
        Initial estimate ``w_init``, rad/s (0.8: the paper's sea met at 15 kn, 135 deg);
        also the value the estimate is regularised towards.
    minimum : float, optional
        Lower bound ``w_min`` of the estimate, rad/s (0.2), and the corner frequency of
        the band-pass's high-pass half.
    maximum : float, optional
        Upper bound ``w_max`` of the estimate, rad/s (2.5), and the corner frequency of
        the band-pass's low-pass half.
    time_constant : float, optional
        Forgetting time ``T`` of the averages (two stages of ``T/2``: their mean age), s
        (60: about eight periods of a 0.8 rad/s wave; longer is steadier and slower to
        follow a course change).
    min_wave_rms : float, optional
        ``sqrt(P0)``, rad (0.03 deg): band-passed wave heading below which the estimate
        is held near ``initial`` (calm water). Zero: no regularisation.
    heading_noise : float, optional
        Standard deviation of the heading measurement noise, rad (0: none assumed). Its
        contribution to ``m0`` and ``m2`` (white noise of that variance per sample through
        the discretised band-pass: a discrete Lyapunov equation) is subtracted
        (bias-compensated least squares, Sagara & Wada 1977); too large a value biases
        the estimate low by about the same amount as none biases it high.

    Attributes
    ----------
    frequency : float
        The current estimate, rad/s.
    """

    def __init__(self, initial: float = 0.8, *, minimum: float = 0.2, maximum: float = 2.5,
                 time_constant: float = 60.0, min_wave_rms: float = 0.03 * DEG,
                 heading_noise: float = 0.0):
        self.minimum = positive("minimum", minimum)
        self.maximum = positive("maximum", maximum)
        if not self.maximum > 2.0 * self.minimum:
            raise InputError(f"maximum must exceed twice minimum ({self.minimum!r} rad/s), "
                             f"got {maximum!r}")
        self.initial = positive("initial", initial)
        if not self.minimum <= self.initial <= self.maximum:
            raise InputError(f"initial must be in [{self.minimum!r}, {self.maximum!r}] rad/s, "
                             f"got {initial!r}")
        self.time_constant = positive("time_constant", time_constant)
        self.min_wave_rms = finite("min_wave_rms", min_wave_rms)
        if self.min_wave_rms < 0.0:
            raise InputError(f"min_wave_rms must be >= 0, got {min_wave_rms!r}")
        self.heading_noise = finite("heading_noise", heading_noise)
        if self.heading_noise < 0.0:
            raise InputError(f"heading_noise must be >= 0, got {heading_noise!r}")
        # Band-pass G(s) = wl^2 s^4 / ((s^2 + sqrt2 wh s + wh^2)^2 (s^2 + sqrt2 wl s + wl^2))
        # in controllable canonical form (relative degree 2: y' = wl^2 x6, no feed-through).
        wh, wl = self.minimum, self.maximum
        hp = [1.0, math.sqrt(2.0) * wh, wh**2]
        den = np.polymul(np.polymul(hp, hp), [1.0, math.sqrt(2.0) * wl, wl**2])
        n = len(den) - 1
        A = np.zeros((n, n))
        A[np.arange(n - 1), np.arange(1, n)] = 1.0
        A[-1, :] = -den[:0:-1]
        self._n = n
        self._A = A
        self._b = np.eye(n)[-1]
        self._c = wl**2 * np.eye(n)[4]  # y
        self._cd = wl**2 * np.eye(n)[5]  # y'
        self._a0 = den[-1]
        self.reset()

    def reset(self) -> None:
        """Forget all memory: the next :meth:`step` starts the band-pass at its reading."""
        self.frequency = self.initial
        self._x = np.zeros(self._n)
        self._avg = np.zeros(4)  # first and second stages of m0 (rad^2), of m2 (rad^2/s^2)
        self._t = None
        self._u = 0.0  # unwrapped heading of the last reading, rad
        self._cache = (None, None)

    def settings(self) -> dict:
        """The settings, as keyword arguments of this class.

        Returns
        -------
        dict of str to float
        """
        return dict(initial=self.initial, minimum=self.minimum, maximum=self.maximum,
                    time_constant=self.time_constant, min_wave_rms=self.min_wave_rms,
                    heading_noise=self.heading_noise)

    def _discrete(self, dt):
        """The band-pass over ``dt`` with the heading linear between readings (first-order
        hold: a held heading would bias ``w`` low by about ``(w dt)^2 / 2``), the forgetting
        factor, and the noise's share of ``m0`` and ``m2``."""
        cached = self._cache[0]
        if cached is not None and abs(dt - cached) <= 1e-9 * cached:
            return self._cache[1]
        n = self._n
        aug = np.zeros((n + 2, n + 2))
        aug[:n, :n], aug[:n, n], aug[n, n + 1] = self._A, self._b, 1.0
        V = scipy.linalg.expm(aug * dt)
        F, g0, h = V[:n, :n], V[:n, n], V[:n, n + 1] / dt
        # x_{k+1} = F x_k + (g0 - h) u_k + h u_{k+1}; xi = x - h u is driven by white u_k
        g = F @ h + g0 - h
        X = scipy.linalg.solve_discrete_lyapunov(F, np.outer(g, g)) + np.outer(h, h)
        X *= self.heading_noise**2
        noise = (float(self._c @ X @ self._c), float(self._cd @ X @ self._cd))
        out = (F, g0 - h, h, math.exp(-2.0 * dt / self.time_constant), noise)
        self._cache = (dt, out)
        return out

    def continuous_model(self):
        """The band-pass as a continuous state-space model ``x' = A x + b u``,
        ``y = c x``, ``y' = cd x`` (for a simulator that integrates the estimator).

        Returns
        -------
        tuple of ndarray
            ``A`` (6, 6) in 1/s, ``b`` (6,), ``c`` (6,), ``cd`` (6,) in 1/s.
        """
        return tuple(M.copy() for M in (self._A, self._b, self._c, self._cd))

    def frequency_of(self, m0, m2):
        """The estimate from the averages ``m0`` (rad^2) and ``m2`` (rad^2/s^2), bounded
        and regularised as in :meth:`step`; broadcast over arrays.

        Parameters
        ----------
        m0 : float or ndarray
            Average of the squared band-passed heading, rad^2.
        m2 : float or ndarray
            Average of the squared band-passed heading rate, rad^2/s^2.

        Returns
        -------
        ndarray
            Frequency estimate, rad/s.
        """
        p0 = self.min_wave_rms**2
        num = np.maximum(np.asarray(m2, dtype=float), 0.0) + self.initial**2 * p0
        den = np.maximum(np.asarray(m0, dtype=float), 0.0) + p0
        with np.errstate(divide="ignore", invalid="ignore"):
            w2 = np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), self.initial**2)
        return np.clip(np.sqrt(w2), self.minimum, self.maximum)

    @property
    def band_rms(self) -> float:
        """RMS of the band-passed heading over the forgetting time, rad."""
        return math.sqrt(self._avg[1])

    def step(self, t: float, psi: float) -> float:
        """Take the measured heading of time ``t``; return the frequency estimate.

        Parameters
        ----------
        t : float
            Time of the measurement, s (non-decreasing).
        psi : float
            Measured heading, rad (any branch: it is unwrapped).

        Returns
        -------
        float
            Estimated dominant wave frequency, rad/s, in ``[minimum, maximum]``.
        """
        t, psi = finite("t", t), finite("psi", psi)
        if self._t is None:
            self._u = psi
            self._x = np.zeros(self._n)
            self._x[0] = psi / self._a0  # at rest at the reading
            self._t = t
            return self.frequency
        if t < self._t:
            raise InputError(f"t must not go backwards: got {t!r} after {self._t!r}")
        dt = t - self._t
        if dt == 0.0:
            return self.frequency
        F, g0, g1, f, (n0, n2) = self._discrete(dt)
        u = self._u + wrap(psi - self._u)
        self._x = F @ self._x + g0 * self._u + g1 * u
        self._u = u
        y, yd = float(self._c @ self._x), float(self._cd @ self._x)
        a = self._avg
        a[0] = f * a[0] + (1.0 - f) * y * y
        a[1] = f * a[1] + (1.0 - f) * a[0]
        a[2] = f * a[2] + (1.0 - f) * yd * yd
        a[3] = f * a[3] + (1.0 - f) * a[2]
        p0 = self.min_wave_rms**2
        num = max(a[3] - n2, 0.0) + self.initial**2 * p0
        den = max(a[1] - n0, 0.0) + p0
        w2 = num / den if den > 0.0 else self.initial**2
        self.frequency = float(min(max(math.sqrt(w2), self.minimum), self.maximum))
        self._t = t
        return self.frequency


__all__ = ["WaveFrequencyEstimator"]
