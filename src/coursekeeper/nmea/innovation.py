"""Model innovation test: every heading and rate-of-turn sample against the ship's own model.

A small extended Kalman filter runs the pilot's steering model (eq 9) with the rudder
actually applied (``RSA`` when it is read, else the orders sent through a model of the
gear) and predicts the heading and the rate of turn at the time of each sample:

    psi' = r,    r' = a1 r + a2 r|r| + (1 + c) a3 delta + w + b,    b', c' = white noise
                                                                               (eqs 3, 9)

``w`` is the wave yaw acceleration (``a4 d`` of eq 9), unknown to the pilot: the output of
an oscillator driven by white noise (centre ``wave_frequency``, damping ``wave_damping``,
standard deviation ``wave_acceleration``), a band of encounter frequencies with nothing at
zero, so that a lasting yaw acceleration cannot hide in it; ``b`` is a slowly wandering
yaw acceleration (wind, current, the model's own error), a random walk of rate
``bias_rate``; ``c`` is the error of the model's rudder effectiveness ``a3`` (a ship at
another speed or loading than designed for), a fraction of ``a3`` that starts at 0 with
standard deviation ``effectiveness`` and wanders at ``effectiveness_rate``: without it a
ship whose rudder is 0.6 times as effective as the model's is refused in a course change
in the paper's sea (docs/nmea.md gives the measured tolerance). The rudder must be known:
while no ``RSA`` is fresh and no gear rate was given, samples correct the filter but are
not tested (:attr:`InnovationTest.untested`), since an order reached at once by a real
gear of 2.32-5 deg/s is refused several times a minute. Each sample's innovation ``nu``
(measured minus predicted) has the
predicted variance ``S = H P H' + R``; for honest sensors ``nu**2 / S`` is chi-square with
one degree of freedom. Three tests at the level ``false_alarm`` (1e-9 by default), each
from the chi-square (or normal) law of honest innovations:

* the sample alone: ``nu**2 / S`` beyond :func:`threshold` (6.1 standard deviations);
* the mean over ``window`` (1 s): ``z = sum(nu) / sqrt(sum(S))`` beyond the same bound
  (a slow drift whose samples each pass);
* the sum of ``nu**2 / S`` over the window beyond :func:`chi2_bound` of as many degrees
  of freedom (two streams interleaved, e.g. a spoof at 100 Hz beside the gyro, whose
  innovations are each small but too large together).

A refused sample does not correct the filter and is not used by the law. The heading gate
of :class:`~coursekeeper.nmea.autopilot.NmeaAutopilot` judges a sample against the last
heading that passed and the rate of turn, both of which a spoofer can forge together; this
test judges it against the rudder the ship really has, which a heading spoofer does not
control. The waves are not white, so the false-alarm rate is measured as well as derived
(``tests/nmea/test_innovation.py``, docs/safety.md).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from coursekeeper.ship.steering import SteeringModel
from coursekeeper.units import wrap_angle
from coursekeeper.validation import InputError, positive

DEG = math.pi / 180.0

MODEL_ALARM = (25, "HEADING OR ROT DISAGREES WITH STEERING MODEL")
"""``ALR`` number and text of the model innovation alarm."""

MAX_STEP = 0.05
"""Longest step of the filter's prediction, s."""

MAX_WINDOW = 400
"""Most samples in a window of the mean and sum tests (bounded work and memory)."""



def threshold(false_alarm: float) -> float:
    """Bound on ``nu**2 / S`` (chi-square, one degree of freedom) exceeded with probability
    ``false_alarm`` by an honest sample: ``(Phi^-1(1 - false_alarm / 2))**2``.

    Parameters
    ----------
    false_alarm : float
        Probability per sample, dimensionless in (0, 0.5).
    """
    if not 0.0 < false_alarm < 0.5:
        raise InputError(f"false_alarm must lie in (0, 0.5), got {false_alarm!r}")
    # the two-sided normal quantile by bisection of erfc (no scipy at run time)
    lo, hi = 0.0, 40.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if math.erfc(mid / math.sqrt(2.0)) > false_alarm:
            lo = mid
        else:
            hi = mid
    return (0.5 * (lo + hi)) ** 2


def chi2_bound(n: int, false_alarm: float) -> float:
    """Bound on a sum of ``n`` honest ``nu**2 / S`` (chi-square, ``n`` degrees of freedom)
    exceeded with probability ``false_alarm`` (Wilson and Hilferty's cube-root normal
    approximation: at 1e-7 within 1.5 % of the exact quantile for n >= 20, larger below,
    by 9 % at n = 3).

    Parameters
    ----------
    n : int
        Degrees of freedom (samples summed).
    false_alarm : float
        Probability, dimensionless in (0, 0.5).
    """
    z = math.sqrt(threshold(2.0 * false_alarm))  # one-sided normal quantile
    c = 2.0 / (9.0 * n)
    return n * (1.0 - c + z * math.sqrt(c)) ** 3


@dataclass(frozen=True)
class InnovationSettings:
    """Noise model and test level of :class:`InnovationTest`.

    Parameters
    ----------
    heading_noise : float
        Standard deviation of a heading sample, rad (0.2 deg: the gyro noise the
        heading gate is sized for).
    rate_noise : float
        Standard deviation of a rate-of-turn sample, rad/s (7 deg/min: a rate gyro of 5
        deg/min and the rudder sampled at 20 Hz under a law that chatters).
    wave_acceleration : float
        Standard deviation of the wave yaw acceleration ``a4 d``, rad/s^2 (2 deg/s^2:
        the paper's sea at Hs 6 m gives 1.8, at Hs 4 m 1.2).
    wave_frequency : float
        Centre of the band of the wave yaw acceleration, rad/s (encounter frequency; 1.8:
        the paper's sea, T = 8 s at 135 deg and 15 kn, has its energy at 1 to 3 rad/s).
    wave_damping : float
        Relative damping of the wave model's oscillator, dimensionless (0.5: a broad band).
    bias_rate : float
        Random-walk rate of the slowly varying yaw acceleration ``b``, rad/s^2 per sqrt(s)
        (0.02 deg/s^2).
    false_alarm : float
        Probability that an honest sample is refused, per sample (1e-9: 6.1 standard
        deviations; 1e-7 came within 11 % of refusing an honest sample in an hour).
    window : float
        Span of the mean-innovation test, s (1).
    effectiveness : float
        Standard deviation of the rudder-effectiveness error ``c`` at the start, a
        fraction of ``a3`` (0.5).
    effectiveness_rate : float
        Its random-walk rate, fraction per sqrt(s) (0.01).
    turn_noise : float
        White noise on ``psi' = r`` in proportion to the rate of turn, sqrt(s) (0.1): the
        heading of a rolling ship turns at ``r cos(phi)``, not at the rate a rate gyro
        reads (eq 3 holds upright), and a rate sensor has a scale error of its own; it
        widens the test only while the ship turns.
    """

    heading_noise: float = 0.2 * DEG
    rate_noise: float = 7.0 * DEG / 60.0
    wave_acceleration: float = 2.0 * DEG
    wave_frequency: float = 1.8
    wave_damping: float = 0.5
    bias_rate: float = 0.02 * DEG
    false_alarm: float = 1e-9
    window: float = 1.0
    effectiveness: float = 0.5
    effectiveness_rate: float = 0.01
    turn_noise: float = 0.1

    def __post_init__(self):
        for name in ("heading_noise", "rate_noise", "wave_acceleration", "wave_frequency",
                     "wave_damping", "bias_rate", "window", "effectiveness",
                     "effectiveness_rate", "turn_noise"):
            positive(f"innovation.{name}", getattr(self, name))
        threshold(self.false_alarm)


class InnovationTest:
    """The extended Kalman filter of eq 9 and the chi-square test of each sample.

    Parameters
    ----------
    model : SteeringModel
        The ship's steering model (eq 9; the pilot's design model).
    settings : InnovationSettings, optional
        Noise model and test level.
    max_angle : float
        Rudder limit, rad (the gear model's saturation).
    gear_rate : float, optional
        Gear rate, rad/s, for the rudder expected from the orders when no ``RSA`` is
        read (None: the order is reached at once).
    timeout : float
        A gap longer than this without a heading that passed, and without a sample
        refused, restarts the filter from the next heading, s (10). While samples keep
        being refused the filter is never restarted: a spoof that outlasts the timeout
        is not taken for the ship's heading.
    """

    def __init__(self, model: SteeringModel, settings: InnovationSettings | None = None, *,
                 max_angle: float = 35.0 * DEG, gear_rate: float | None = None,
                 timeout: float = 10.0):
        if not isinstance(model, SteeringModel):
            raise InputError(f"model must be a SteeringModel, got {model!r}")
        self.model = model
        self.settings = InnovationSettings() if settings is None else settings
        if not isinstance(self.settings, InnovationSettings):
            raise InputError(f"settings must be InnovationSettings, got {settings!r}")
        self.max_angle = positive("max_angle", max_angle)
        self.gear_rate = None if gear_rate is None else positive("gear_rate", gear_rate)
        self.timeout = positive("timeout", timeout)
        self.gamma = threshold(self.settings.false_alarm)
        self._sum_bounds = {}  # samples in the window: chi2_bound
        s = self.settings
        self._r = {"heading": s.heading_noise ** 2, "yaw_rate": s.rate_noise ** 2}
        self.reset()

    def reset(self) -> None:
        """Forget the state: the next heading starts the filter again."""
        self.x = None  # [psi (rad, unwrapped), r (rad/s), wave u (rad/s), v (rad/s^2),
        #                b (rad/s^2), c (fraction of a3)]
        self.P = None
        self.t = None
        self._rudder = None  # (rudder applied, rad, its time s) from RSA
        self._order = None  # (order, rad, time s) and the gear model's angle
        self._gear = 0.0
        self.refused = 0
        """Samples refused by the test."""
        self.untested = 0
        """Samples not tested because the rudder was not known (no fresh ``RSA``, no gear
        rate)."""
        self.last_nis = None
        """``nu**2 / S`` of the last sample tested (dimensionless)."""
        self.largest_nis = 0.0
        """Largest ``nu**2 / S`` of a sample that passed."""
        self.last_refusal = -math.inf
        """Time of the last sample refused, s."""
        self._last_pass = -math.inf  # time of the last heading that passed, s
        self._windows = {"heading": deque(), "yaw_rate": deque()}  # (t, nu, S, nis) passed
        self._sums = {"heading": [0.0, 0.0, 0.0], "yaw_rate": [0.0, 0.0, 0.0]}  # their sums
        self.last_sum = None
        """Sum of ``nu**2 / S`` over the window of the last sample tested."""
        self.last_z = None
        """Normalised mean innovation over the window of the last sample tested."""
        self.largest_z = 0.0
        """Largest ``|z|`` of a sample that passed."""
        self.largest_sum = 0.0
        """Largest sum of ``nu**2 / S`` over a window, as a share of its bound, of a sample
        that passed."""

    # --- the rudder the ship has ----------------------------------------------------

    def rudder_read(self, delta: float, t: float) -> None:
        """The rudder angle read (``RSA``).

        Parameters
        ----------
        delta : float
            Rudder angle, rad (eq-9 sign).
        t : float
            Its arrival time, s.
        """
        self._advance(t)
        self._rudder = (float(delta), t)

    def order_sent(self, order: float | None, t: float) -> None:
        """A rudder order sent (the gear model's input while no ``RSA`` is read).

        Parameters
        ----------
        order : float or None
            Rudder order, rad (eq-9 sign); None: amidships.
        t : float
            Time it was sent, s.
        """
        self._advance(t)
        self._order = (0.0 if order is None else float(order), t)

    def rudder_known(self, t: float) -> bool:
        """True if the rudder applied at ``t`` is known: an ``RSA`` of the last second, or a
        gear rate to drive the gear model with the orders.

        Parameters
        ----------
        t : float
            Time, s.
        """
        fresh = self._rudder is not None and 0.0 <= t - self._rudder[1] <= 1.0
        return fresh or self.gear_rate is not None

    def _delta(self, t: float, h: float) -> float:
        """The rudder applied over the next step ``h`` from ``t``: the ``RSA`` while fresh
        (1 s), else the gear model driven by the orders."""
        if self._rudder is not None and 0.0 <= t - self._rudder[1] <= 1.0:
            self._gear = self._rudder[0]
            return self._rudder[0]
        target = 0.0 if self._order is None else self._order[0]
        if self.gear_rate is None:
            self._gear = target
        else:
            step = self.gear_rate * h
            self._gear += float(np.clip(target - self._gear, -step, step))
        return float(np.clip(self._gear, -self.max_angle, self.max_angle))

    # --- the filter -------------------------------------------------------------------

    def _advance(self, t: float) -> None:
        """Predict the state and its covariance from :attr:`t` to ``t``."""
        if self.x is None or t <= self.t:
            return
        m, s = self.model, self.settings
        w0, z = s.wave_frequency, s.wave_damping
        qw, qb = 4.0 * z * w0 * s.wave_acceleration ** 2, s.bias_rate ** 2
        qc = s.effectiveness_rate ** 2
        x, P = self.x, self.P
        now = self.t
        while now < t - 1e-12:
            h = min(MAX_STEP, t - now)
            delta = self._delta(now, h)
            rudder = float(m.rudder_acceleration(delta))

            def rate(y, rudder=rudder):
                psi, r, u, v, b, c = y
                return np.array([r, m.a1 * r + m.a2 * r * abs(r) + (1.0 + c) * rudder + v + b,
                                 v, -w0 * w0 * u - 2.0 * z * w0 * v, 0.0, 0.0])

            k1 = rate(x)
            x1 = x + h * k1
            x = x + 0.5 * h * (k1 + rate(x1))  # Heun's step of eq 9 and the wave model
            F = np.zeros((6, 6))
            F[0, 1] = 1.0
            F[1, 1], F[1, 3], F[1, 4] = m.a1 + 2.0 * m.a2 * abs(x[1]), 1.0, 1.0
            F[1, 5] = rudder
            F[2, 3] = 1.0
            F[3, 2], F[3, 3] = -w0 * w0, -2.0 * z * w0
            Fh = F * h
            eye = np.eye(6)
            Phi = eye + Fh @ (eye + Fh @ (eye + Fh / 3.0) / 2.0)
            half = eye + 0.5 * Fh
            Qc = np.zeros((6, 6))
            Qc[3, 3], Qc[4, 4], Qc[5, 5] = qw * h, qb * h, qc * h
            Qc[0, 0] = (s.turn_noise * x[1]) ** 2 * h
            P = Phi @ P @ Phi.T + half @ Qc @ half.T
            now += h
        self.x, self.P, self.t = x, P, t

    def _start(self, psi: float, t: float, r: float | None) -> None:
        s = self.settings
        self.x = np.array([psi, 0.0 if r is None else r, 0.0, 0.0, 0.0, 0.0])
        rate_var = (s.rate_noise ** 2 if r is not None else (5.0 * DEG) ** 2)
        wave_var = s.wave_acceleration ** 2
        self.P = np.diag([s.heading_noise ** 2, rate_var,
                          wave_var / s.wave_frequency ** 2, wave_var, (0.5 * DEG) ** 2,
                          s.effectiveness ** 2])
        self.t = t

    def test(self, quantity: str, value: float, t: float, rate: float | None = None) -> bool:
        """Test one sample and, if it passes, correct the filter with it.

        Parameters
        ----------
        quantity : {'heading', 'yaw_rate'}
            What the sample measures.
        value : float
            The sample, rad or rad/s.
        t : float
            Its arrival time, s (samples earlier than the last one are tested at the
            last one's time).
        rate : float, optional
            The latest rate of turn, rad/s, to start the filter with on a heading.

        Returns
        -------
        bool
            True if it passed (``nu**2 / S`` within :attr:`gamma`), False if refused.
        """
        if self.x is None or (t - self._last_pass > self.timeout
                              and t - self.last_refusal > self.timeout):
            if quantity != "heading":
                return True  # nothing to test against until a heading starts the filter
            self._start(value, t, rate)
            self._last_pass = t
            return True
        i = 0 if quantity == "heading" else 1
        self._advance(t)
        predicted = self.x[i]
        nu = float(wrap_angle(value - predicted)) if i == 0 else value - predicted
        S = self.P[i, i] + self._r[quantity]
        nis = nu * nu / S
        if not self.rudder_known(t):  # nothing to judge against: correct, do not test
            self.untested += 1
            self.last_nis = None
            if i == 0:
                self._last_pass = t
            self._correct(i, nu, S)
            return True
        self.last_nis = nis
        window, sums = self._windows[quantity], self._sums[quantity]
        while window and (t - window[0][0] > self.settings.window
                          or len(window) >= MAX_WINDOW):
            old = window.popleft()
            for j in range(3):
                sums[j] -= old[j + 1]
        if not window:
            sums[:] = [0.0, 0.0, 0.0]  # no rounding left over
        self.last_z = (sums[0] + nu) / math.sqrt(sums[1] + S)
        self.last_sum = sums[2] + nis
        n = len(window) + 1
        if n not in self._sum_bounds:
            self._sum_bounds[n] = chi2_bound(n, self.settings.false_alarm)
        if (nis > self.gamma or self.last_z ** 2 > self.gamma
                or self.last_sum > self._sum_bounds[n]):
            self.refused += 1
            self.last_refusal = t
            return False
        self.largest_nis = max(self.largest_nis, nis)
        self.largest_z = max(self.largest_z, abs(self.last_z))
        self.largest_sum = max(self.largest_sum, self.last_sum / self._sum_bounds[n])
        window.append((t, nu, S, nis))
        sums[0] += nu
        sums[1] += S
        sums[2] += nis
        if i == 0:
            self._last_pass = t
        self._correct(i, nu, S)
        return True

    def _correct(self, i: int, nu: float, S: float) -> None:
        """The Kalman correction with the innovation ``nu`` of state ``i``."""
        K = self.P[:, i] / S
        self.x = self.x + K * nu
        self.P = self.P - np.outer(K, self.P[i, :])
        self.P = 0.5 * (self.P + self.P.T)

    @property
    def heading(self) -> float | None:
        """The filter's heading now, rad (None before it starts)."""
        return None if self.x is None else float(wrap_angle(self.x[0]))


__all__ = ["MAX_STEP", "MAX_WINDOW", "MODEL_ALARM", "InnovationSettings", "InnovationTest",
           "chi2_bound", "threshold"]
