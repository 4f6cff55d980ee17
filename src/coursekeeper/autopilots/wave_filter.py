"""Wave filtering: the low-frequency heading and yaw rate seen through first-order waves.

A course-keeping law fed the measured heading answers every first-order wave: the
rudder swings at the encounter frequency while the heading error it removes is a
fraction of a degree (it wears the steering gear and adds drag). The field's answer
(Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*, Wiley 2011,
ch. 11.3 "Wave filtering"; Fossen & Perez, "Kalman filtering for positioning and
heading control of ships and offshore rigs", IEEE Control Systems 29(6), 2009) is an
observer on a model with two parts, the measured heading being their sum,
``psi_m = psi + psi_w + v``:

* the **low-frequency** (LF) ship, the linearised eq 9 (a first-order Nomoto model)
  with a rudder-offset bias ``b`` (slowly varying moments: wind, wave drift, an
  asymmetric hull), ``psi' = r``, ``r' = a1 r + a3 (delta + b) + w_r``, ``b' = w_b``;
* the **wave-frequency** (WF) heading, a second-order linear wave model
  ``psi_w = h(s) w`` with ``h(s) = K_w s / (s^2 + 2 lambda w0 s + w0^2)`` (Fossen 2011,
  sec. 11.3): a narrow band around the peak frequency ``w0`` (the encounter frequency
  of the spectrum peak, :func:`encounter_peak_frequency`), no mean.

State ``x = [xi_w, psi_w, psi, r, b]`` (rad s, rad, rad, rad/s, rad), with ``xi_w`` the
integral of ``psi_w``::

    x' = A x + B delta + E w,      y = H x + v

    A = [[0, 1, 0, 0, 0], [-w0^2, -2 lambda w0, 0, 0, 0], [0, 0, 0, 1, 0],
         [0, 0, 0, a1, a3], [0, 0, 0, 0, 0]],   B = [0, 0, 0, a3, 0]^T

The heading row of ``H`` is ``[0, 1, 1, 0, 0]``. A rate gyro (optional) reads
``r + r_w``; its row is ``[-w0^2, -2 lambda w0, 0, 1, 0]``, the wave rate
``psi_w'`` without its white-noise feed-through ``K_w w`` (the expected wave rate given
the state: the model's ``psi_w'`` has infinite variance, a real wave rate does not).
``K_w = 1`` and the wave noise intensity is ``4 lambda w0 sigma_w^2``, so that the
stationary standard deviation of ``psi_w`` is the setting ``wave_rms`` ``sigma_w``.

Two forms of the same model, one algorithm a class (the filterpy style: textbook
symbols ``x``, ``P``, ``F``, ``H``, ``Q``, ``R``):

* :class:`WaveFilter` - the discrete Kalman filter at the sample rate, for real time:
  :meth:`WaveFilter.step` takes the time explicitly (the interval may vary; ``F`` and
  ``Q`` follow from the continuous model by Van Loan's method, the rudder held over the
  interval);
* :class:`SteadyStateWaveFilter` - the steady-state Kalman-Bucy filter of the same model
  (constant gain from the continuous Riccati equation), whose five states the
  continuous simulator integrates with the plant
  (:class:`~coursekeeper.autopilots.wave_filtered_autopilot.WaveFilteredAutopilot`).

Why the continuous simulator gets a Kalman-Bucy filter: the simulator
(:func:`coursekeeper.engine.simulate.simulate`) integrates every autopilot state
through :meth:`~coursekeeper.autopilots.base.Autopilot.derivative` at its own step
(0.01 s), with noise-free measurements. A discrete filter would need a sample clock
inside the ODE; the steady-state continuous filter is the limit of the discrete one
at a fast sample rate with the measurement noise density ``R dt`` (``dt`` =
``sample_time``), it has no covariance to propagate (five states, not twenty), and
after its transient (a few seconds) it equals the time-varying filter. Noise is
studied on the real-time path (:class:`WaveFilter` in
:meth:`~coursekeeper.autopilots.wave_filtered_autopilot.WaveFilteredAutopilot.step`, e.g. the
NMEA lockstep run with sensor noise).

**Online peak frequency.** ``WaveFilter(design, "online")`` (or with a
:class:`~coursekeeper.autopilots.wave_frequency.WaveFrequencyEstimator`) estimates ``w0``
from the measured heading at every step and retunes ``A``, ``Qc`` and ``H`` where the
estimate has moved (the state and covariance are kept: their meaning does not change).
The estimator is fed the filter model's own wave heading, ``psi_m - psi_delta``: the
measured heading less the response of the linear LF model to the rudder alone, run open
loop (pulled towards the measurement at 0.02 1/s so that it cannot drift). A course
change, whose onset alone would pass the estimator's band-pass with a degree of heading
and pull the estimate down for a minute, is taken out by the ship model; and the
residual does not depend on ``w0`` or on the law. Two other inputs were tried and
rejected. The filter's own wave estimate ``psi_w`` is band-limited around the current
``w0`` and would pull the estimate towards it (a loop that can lock on a wrong value).
The measurement less the filter's predicted LF heading is the measurement through the
complement of the LF estimate, whose corner depends on ``w0`` and on the tuning; in the
paper's sea it settled at 1.05 rad/s, against 1.14 rad/s for the open-loop residual and
1.17 rad/s for the mean frequency of the heading spectrum of an unfiltered run.
The discrete filter retunes its model; the continuous simulator integrates
:class:`~coursekeeper.autopilots.scheduled_wave_filter.ScheduledWaveFilter` (its own
module), the same estimator as differential equations and the steady-state gain
scheduled on the estimate (interpolated between Riccati solutions computed once on a grid
of ``w0``): :class:`SteadyStateWaveFilter` itself has one fixed ``w0``.

:class:`~coursekeeper.autopilots.wave_filtered_autopilot.WaveFilteredAutopilot` (its own
module) wraps any autopilot: its law receives the filter's LF heading and rate instead of
the measurements.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from coursekeeper.autopilots.wave_frequency import WaveFrequencyEstimator
from coursekeeper.ship.steering import SteeringModel
from coursekeeper.units import wrap
from coursekeeper.validation import InputError, finite, non_negative, positive

G = 9.81
DEG = math.pi / 180.0
ROT_UNIT = DEG / 60.0
"""One degree per minute in rad/s (the unit of rate-of-turn sentences)."""

OPEN_LOOP_CORRECTION = 0.02
"""Gain (1/s) pulling the online estimator's open-loop rudder response towards the
measured heading (:meth:`WaveFilter.step` with an online peak frequency)."""

STATE_NAMES = ("xi_w", "psi_w", "psi", "r", "bias")
"""Names of the filter states: wave integral (rad s), wave heading (rad), LF heading
(rad), LF yaw rate (rad/s), rudder-offset bias (rad)."""
N_FILTER_STATES = len(STATE_NAMES)
I_XI, I_PSI_W, I_PSI, I_R, I_BIAS = range(N_FILTER_STATES)


def encounter_peak_frequency(t1: float, speed: float, heading: float, g: float = G) -> float:
    """Encounter frequency of the peak of an ITTC (Bretschneider) spectrum, rad/s.

    The peak of ``S(w) = A / w^5 exp(-B / w^4)`` with ``B = 691 / T1^4`` is at
    ``w_p = (4 B / 5)^(1/4)``; it is met at ``w_e = |w_p - w_p^2 U cos(beta) / g|``
    (the paper's eq 13 with ``U``). The wave filter's ``w0`` by default.

    Parameters
    ----------
    t1 : float
        Mean wave period ``T1`` of the spectrum, s.
    speed : float
        Ship speed ``U``, m/s.
    heading : float
        Encounter angle ``beta``, rad (``pi``: head seas).
    g : float, optional
        Gravity, m/s^2.

    Returns
    -------
    float
        ``w0``, rad/s (positive; raises for a peak met at zero frequency).
    """
    t1, speed, heading = positive("t1", t1), finite("speed", speed), finite("heading", heading)
    wp = (0.8 * 691.0) ** 0.25 / t1
    we = abs(wp - wp**2 * speed * math.cos(heading) / positive("g", g))
    if we < 1e-3:
        raise InputError(f"the spectrum peak is met at {we:.2g} rad/s (following seas at the "
                         "wave speed): give the wave filter's peak_frequency")
    return we


class _WaveFilterModel:
    """The continuous model shared by both filters (settings checked once)."""

    def _setup(self, design, peak_frequency, damping, wave_rms, heading_noise, rate_noise,
               use_rate, rate_process_noise, bias_process_noise, sample_time):
        if not isinstance(design, SteeringModel):
            raise InputError(f"design must be a SteeringModel, got {design!r}")
        if not isinstance(use_rate, bool):
            raise InputError(f"use_rate must be True or False, got {use_rate!r}")
        self.design = design
        self.frequency_estimator = None
        if isinstance(peak_frequency, str) and peak_frequency == "online":
            peak_frequency = WaveFrequencyEstimator(
                heading_noise=positive("heading_noise", heading_noise))
        if isinstance(peak_frequency, WaveFrequencyEstimator):
            self.frequency_estimator = peak_frequency
            peak_frequency = peak_frequency.initial
        elif isinstance(peak_frequency, str):
            raise InputError(f"peak_frequency must be a number (rad/s), 'online' or a "
                             f"WaveFrequencyEstimator, got {peak_frequency!r}")
        self.damping = positive("damping", damping)
        self.wave_rms = positive("wave_rms", wave_rms)
        self.heading_noise = positive("heading_noise", heading_noise)
        self.rate_noise = positive("rate_noise", rate_noise)
        self.use_rate = use_rate
        self.rate_process_noise = positive("rate_process_noise", rate_process_noise)
        self.bias_process_noise = non_negative("bias_process_noise", bias_process_noise)
        self.sample_time = positive("sample_time", sample_time)
        self._build(positive("peak_frequency", peak_frequency))

    def _build(self, w0):
        """The model matrices for the peak frequency ``w0`` (rad/s)."""
        self.peak_frequency = w0
        lam, a1, a3 = self.damping, self.design.a1, self.design.a3
        A = np.zeros((5, 5))
        A[I_XI, I_PSI_W] = 1.0
        A[I_PSI_W, I_XI], A[I_PSI_W, I_PSI_W] = -w0**2, -2.0 * lam * w0
        A[I_PSI, I_R] = 1.0
        A[I_R, I_R], A[I_R, I_BIAS] = a1, a3
        B = np.zeros(5)
        B[I_R] = a3
        E = np.zeros((5, 3))
        E[I_PSI_W, 0], E[I_R, 1], E[I_BIAS, 2] = 1.0, 1.0, 1.0
        Qc = np.diag([4.0 * lam * w0 * self.wave_rms**2, self.rate_process_noise**2,
                      self.bias_process_noise**2])
        H = np.array([[0.0, 1.0, 1.0, 0.0, 0.0], [-w0**2, -2.0 * lam * w0, 0.0, 1.0, 0.0]])
        R = np.diag([self.heading_noise**2, self.rate_noise**2])
        m = 2 if self.use_rate else 1
        self.A, self.B, self.E, self.Qc = A, B, E, Qc
        self.H, self.R = H[:m].copy(), R[:m, :m].copy()
        for M in (self.A, self.B, self.E, self.Qc, self.H, self.R):
            M.setflags(write=False)

    def _innovation(self, z, x):
        """``z - H x`` with the heading difference wrapped to [-pi, pi)."""
        nu = z - self.H @ x
        nu[0] = wrap(nu[0])
        return nu

    def _measurement(self, psi, r):
        psi = finite("psi", psi)
        if not self.use_rate:
            return np.array([psi])
        if r is None:
            raise InputError("r must be given: this wave filter reads the rate of turn "
                             "(use_rate=True)")
        return np.array([psi, finite("r", r)])


_SETTINGS_DOC = """
    design : SteeringModel
        Design model of eq 9; its ``a1`` (1/s) and ``a3`` (1/s^2) make the linear LF
        model (``a2`` and stall are not used).
    peak_frequency : float or "online" or WaveFrequencyEstimator
        Peak frequency ``w0`` of the wave model, rad/s: the encounter frequency of the
        spectrum peak (:func:`encounter_peak_frequency`; 0.81 rad/s in the paper's sea).
        ``"online"`` (or an estimator, for other settings): estimated from the measured
        heading by a :class:`~coursekeeper.autopilots.wave_frequency.WaveFrequencyEstimator`
        (``"online"``: its defaults, noise compensated with ``heading_noise``), the model
        retuned at every :meth:`WaveFilter.step` where the estimate has moved by more
        than 1 % (the steady-state filter refuses it; the simulator's twin of an online
        filter is
        :class:`~coursekeeper.autopilots.scheduled_wave_filter.ScheduledWaveFilter`).
    damping : float, optional
        Relative damping ``lambda`` of the wave model, dimensionless (0.1; Fossen 2011
        uses 0.05 to 0.1; larger widens the band the filter removes).
    wave_rms : float, optional
        Stationary standard deviation of the wave heading ``psi_w``, rad (1 deg): sets
        the wave noise intensity ``4 lambda w0 wave_rms^2``.
    heading_noise : float, optional
        Standard deviation of the heading measurement noise, rad (0.1 deg: a gyrocompass).
    rate_noise : float, optional
        Standard deviation of the rate-of-turn measurement noise, rad/s (2 deg/min).
    use_rate : bool, optional
        Read the rate of turn as a second measurement (True); heading only if False.
    rate_process_noise : float, optional
        Intensity (standard deviation density) of the LF yaw-acceleration noise ``w_r``,
        rad/s^2/sqrt(Hz) (1e-4): the model error the LF part admits. Smaller: a
        smoother LF estimate that lags the ship more.
    bias_process_noise : float, optional
        Intensity of the bias random walk ``w_b``, rad/sqrt(s)/s (1e-4; 0: constant).
    sample_time : float, optional
        Measurement interval ``dt``, s (0.1): the continuous measurement noise density
        is ``R dt`` (Kalman-Bucy gain); the discrete filter uses the actual intervals.
"""


class WaveFilter(_WaveFilterModel):
    __doc__ = """Discrete Kalman filter separating LF ship motion from first-order waves.

    The model of the module docstring, discretised over each measurement interval
    ``dt`` (varying intervals allowed): ``F = exp(A dt)``, ``G = int_0^dt exp(A s) ds
    B`` (rudder held), ``Q = int_0^dt exp(A s) E Qc E^T exp(A^T s) ds`` (Van Loan,
    "Computing integrals involving the matrix exponential", IEEE TAC 23(3), 1978).
    Predict then update (Kalman 1960; Brown & Hwang, *Introduction to Random Signals
    and Applied Kalman Filtering*, 4th ed., 2012, ch. 4)::

        x = F x + G delta,             P = F P F^T + Q
        K = P H^T (H P H^T + R)^-1,    x = x + K (z - H x),    P = (I - K H) P (I - K H)^T + K R K^T

    (the Joseph form), the heading innovation wrapped to [-pi, pi). The first
    measurement initialises the LF heading (and rate) to the reading.

    Parameters
    ----------""" + _SETTINGS_DOC + """
    Attributes
    ----------
    x : ndarray, shape (5,)
        State estimate ``[xi_w, psi_w, psi, r, b]`` after the last :meth:`step`.
    P : ndarray, shape (5, 5)
        Its covariance.
    """

    def __init__(self, design: SteeringModel, peak_frequency: float, *, damping: float = 0.1,
                 wave_rms: float = 1.0 * DEG, heading_noise: float = 0.1 * DEG,
                 rate_noise: float = 2.0 * ROT_UNIT, use_rate: bool = True,
                 rate_process_noise: float = 1e-4, bias_process_noise: float = 1e-4,
                 sample_time: float = 0.1):
        self._setup(design, peak_frequency, damping, wave_rms, heading_noise, rate_noise,
                    use_rate, rate_process_noise, bias_process_noise, sample_time)
        self.reset()

    def reset(self) -> None:
        """Forget all memory: the next :meth:`step` initialises from its measurement."""
        if self.frequency_estimator is not None:
            self.frequency_estimator.reset()
            self._build(self.frequency_estimator.frequency)
        self.x = np.zeros(N_FILTER_STATES)
        self.P = np.diag(self._initial_variances())
        self._t = None  # time of the last measurement, s
        self._delta = 0.0  # rudder of the last call, rad
        self._cache = (None, None)  # (dt, (F, G, Q))

    def _initial_variances(self) -> np.ndarray:
        w0, sw = self.peak_frequency, self.wave_rms
        r_var = self.rate_noise**2 + (w0 * sw) ** 2 if self.use_rate else (0.01) ** 2
        return np.array([(sw / w0) ** 2, sw**2, self.heading_noise**2 + sw**2, r_var,
                         (2.0 * DEG) ** 2])

    def discrete_model(self, dt: float):
        """``F``, ``G`` and ``Q`` over an interval ``dt`` (Van Loan), cached for a repeated ``dt``
        (equal within 1e-9 relative).

        Parameters
        ----------
        dt : float
            Interval, s (> 0).

        Returns
        -------
        tuple of ndarray
            ``F`` (5, 5), ``G`` (5,) in (state units)/rad, ``Q`` (5, 5).
        """
        dt = positive("dt", dt)
        cached = self._cache[0]
        if cached is not None and abs(dt - cached) <= 1e-9 * cached:  # jitter of k dt - (k-1) dt
            return self._cache[1]
        n = N_FILTER_STATES
        M = np.zeros((2 * n, 2 * n))
        M[:n, :n] = -self.A
        M[:n, n:] = self.E @ self.Qc @ self.E.T
        M[n:, n:] = self.A.T
        V = scipy.linalg.expm(M * dt)
        F = V[n:, n:].T
        Q = F @ V[:n, n:]
        Q = 0.5 * (Q + Q.T)
        aug = np.zeros((n + 1, n + 1))
        aug[:n, :n], aug[:n, n] = self.A, self.B
        G = scipy.linalg.expm(aug * dt)[:n, n]
        self._cache = (dt, (F, G, Q))
        return F, G, Q

    def predict(self, dt: float, delta: float) -> None:
        """Propagate ``x`` and ``P`` over ``dt`` with the rudder ``delta`` held.

        Parameters
        ----------
        dt : float
            Interval, s (0: nothing to do).
        delta : float
            Rudder angle applied over the interval, rad.
        """
        if dt <= 0.0:
            return
        F, G, Q = self.discrete_model(dt)
        self.x = F @ self.x + G * finite("delta", delta)
        self.P = F @ self.P @ F.T + Q

    def update(self, z) -> None:
        """Correct ``x`` and ``P`` with a measurement.

        Parameters
        ----------
        z : array_like, shape (m,)
            ``[psi_m]`` (rad) or ``[psi_m, r_m]`` (rad, rad/s), as :attr:`H` has rows.
        """
        z = np.asarray(z, dtype=float)
        nu = self._innovation(z, self.x)
        S = self.H @ self.P @ self.H.T + self.R
        K = np.linalg.solve(S, self.H @ self.P).T
        self.x = self.x + K @ nu
        IKH = np.eye(N_FILTER_STATES) - K @ self.H
        self.P = IKH @ self.P @ IKH.T + K @ self.R @ K.T

    def step(self, t: float, psi: float, r: float | None = None,
             delta: float | None = None) -> tuple[float, float]:
        """Take the measurements of time ``t``; return the LF heading and yaw rate.

        Parameters
        ----------
        t : float
            Time of the measurements, s (non-decreasing).
        psi : float
            Measured heading, rad (any branch: the innovation is wrapped).
        r : float, optional
            Measured rate of turn, rad/s (required with ``use_rate``; else ignored).
        delta : float, optional
            Rudder angle applied since the previous call, rad (as the rudder-angle
            sensor reads it); default: the one given at the previous call.

        Returns
        -------
        tuple of float
            LF heading, rad (on the branch of ``psi``), and LF yaw rate, rad/s.
        """
        t = finite("t", t)
        z = self._measurement(psi, r)
        if delta is not None:
            self._delta = finite("delta", delta)
        if self._t is not None and t < self._t:
            raise InputError(f"t must not go backwards: got {t!r} after {self._t!r}")
        est = self.frequency_estimator
        if self._t is None:
            self.x = np.zeros(N_FILTER_STATES)
            self.x[I_PSI] = z[0]
            if self.use_rate:
                self.x[I_R] = z[1]
            if est is not None:
                self._rudder_response = np.array([z[0], z[1] if self.use_rate else 0.0])
                est.step(t, 0.0)
        else:
            if est is not None:
                self.retune(est.step(t, self._wave_heading(t - self._t, z[0])))
            self.predict(t - self._t, self._delta)
            self.update(z)
        self._t = t
        return self.low_frequency(z[0])

    def _wave_heading(self, dt, psi):
        """The measured heading less the LF model's response to the rudder alone (rad):
        the filter model's wave heading, fed to the frequency estimator. The response is
        eq 9 linearised, run open loop on the rudder and pulled towards the measurement at
        ``OPEN_LOOP_CORRECTION`` (1/s, far below the wave band) so that it cannot drift
        away (an unmodelled mean moment leaves a constant, which the estimator's
        high-pass removes)."""
        if dt > 0.0:
            F, G, _ = self.discrete_model(dt)
            lf = [I_PSI, I_R]
            self._rudder_response = (F[np.ix_(lf, lf)] @ self._rudder_response
                                     + G[lf] * self._delta)
        e = float(wrap(psi - self._rudder_response[0]))
        self._rudder_response[0] += min(OPEN_LOOP_CORRECTION * dt, 1.0) * e
        return e

    def retune(self, peak_frequency: float, tolerance: float = 1e-2) -> None:
        """Set the wave model's peak frequency (the state and covariance are kept).

        Parameters
        ----------
        peak_frequency : float
            New ``w0``, rad/s.
        tolerance : float, optional
            Relative change below which nothing is done, dimensionless (1 %: well inside
            the estimate's own wander of several per cent, and it keeps the cached
            discrete model; each retune costs two matrix exponentials).
        """
        w0 = positive("peak_frequency", peak_frequency)
        if abs(w0 - self.peak_frequency) > tolerance * self.peak_frequency:
            self._build(w0)
            self._cache = (None, None)

    def low_frequency(self, branch: float = 0.0) -> tuple[float, float]:
        """The LF heading (rad, on the branch of ``branch``) and yaw rate (rad/s) estimated.

        Parameters
        ----------
        branch : float, optional
            A heading, rad: the LF heading is returned within pi of it.
        """
        psi = self.x[I_PSI]
        return float(branch + wrap(psi - branch)), float(self.x[I_R])

    def copy_settings(self) -> dict:
        """The settings, as keyword arguments of this class (with ``design``; an online
        peak frequency as a fresh estimator of the same settings).

        Returns
        -------
        dict of str to object
        """
        est = self.frequency_estimator
        return dict(design=self.design, peak_frequency=self.peak_frequency if est is None
                    else WaveFrequencyEstimator(**est.settings()),
                    damping=self.damping, wave_rms=self.wave_rms,
                    heading_noise=self.heading_noise, rate_noise=self.rate_noise,
                    use_rate=self.use_rate, rate_process_noise=self.rate_process_noise,
                    bias_process_noise=self.bias_process_noise, sample_time=self.sample_time)


class SteadyStateWaveFilter(_WaveFilterModel):
    __doc__ = """Steady-state Kalman-Bucy filter of the wave-filter model (continuous time).

    ``x' = A x + B delta + L (y - H x)`` with the constant gain ``L = P H^T Rc^-1``,
    ``P`` the stabilising solution of the continuous Riccati equation
    ``A P + P A^T + E Qc E^T - P H^T Rc^-1 H P = 0`` (Kalman & Bucy 1961; Fossen 2011,
    ch. 11.3; ``scipy.linalg.solve_continuous_are``) and ``Rc = R dt`` the measurement
    noise density of samples ``dt`` apart. The heading innovation is wrapped.

    Parameters
    ----------""" + _SETTINGS_DOC + """
    Attributes
    ----------
    L : ndarray, shape (5, m)
        The Kalman-Bucy gain.
    P : ndarray, shape (5, 5)
        The steady-state estimation-error covariance.
    """

    def __init__(self, design: SteeringModel, peak_frequency: float, *, damping: float = 0.1,
                 wave_rms: float = 1.0 * DEG, heading_noise: float = 0.1 * DEG,
                 rate_noise: float = 2.0 * ROT_UNIT, use_rate: bool = True,
                 rate_process_noise: float = 1e-4, bias_process_noise: float = 1e-4,
                 sample_time: float = 0.1):
        self._setup(design, peak_frequency, damping, wave_rms, heading_noise, rate_noise,
                    use_rate, rate_process_noise, bias_process_noise, sample_time)
        if self.frequency_estimator is not None:
            raise InputError(f"peak_frequency must be a number for the steady-state filter, "
                             f"got {peak_frequency!r} (online needs the discrete WaveFilter)")
        Rc = self.R * self.sample_time
        W = self.E @ self.Qc @ self.E.T
        try:
            P = scipy.linalg.solve_continuous_are(self.A.T, self.H.T, W, Rc)
        except (np.linalg.LinAlgError, ValueError) as exc:  # pragma: no cover - guarded
            raise InputError(f"no steady-state wave filter for these settings: {exc}") from None
        self.P = 0.5 * (P + P.T)
        self.L = self.P @ self.H.T @ np.linalg.inv(Rc)
        for M in (self.P, self.L):
            M.setflags(write=False)

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A - L H``, 1/s (all in the left half plane)."""
        return np.linalg.eigvals(self.A - self.L @ self.H)

    def derivative(self, x, psi, r, delta):
        """``x'`` of the filter state, broadcast over leading batch axes.

        Parameters
        ----------
        x : ndarray, shape (..., 5)
            Filter state ``[xi_w, psi_w, psi, r, b]``.
        psi : float or ndarray
            Measured heading, rad.
        r : float or ndarray
            Measured yaw rate, rad/s (unused without ``use_rate``).
        delta : float or ndarray
            Rudder angle applied, rad.

        Returns
        -------
        ndarray, shape (..., 5)
            ``d x / dt`` in the state units per second.
        """
        x = np.asarray(x, dtype=float)
        nu0 = wrap(np.asarray(psi, dtype=float) - (x[..., I_PSI_W] + x[..., I_PSI]))
        nu = [nu0]
        if self.use_rate:
            nu.append(np.asarray(r, dtype=float) - x @ self.H[1])
        nu = np.stack(np.broadcast_arrays(*nu), axis=-1)
        return (x @ self.A.T + np.asarray(delta, dtype=float)[..., None] * self.B
                + nu @ self.L.T)


__all__ = ["DEG", "I_BIAS", "I_PSI", "I_PSI_W", "I_R", "I_XI", "N_FILTER_STATES",
           "OPEN_LOOP_CORRECTION", "ROT_UNIT", "STATE_NAMES", "SteadyStateWaveFilter",
           "WaveFilter", "encounter_peak_frequency"]
