"""The result of an identification of eq 9: coefficients, covariance, intervals.

:class:`IdentifiedModel` holds the estimates of ``a1, a2, a3, b`` (:data:`COEFFICIENTS`,
SI units :data:`UNITS`) of ``r' = a1 r + a2 r|r| + a3 delta + b`` and their covariance, as
every estimator of :mod:`coursekeeper.ship.identification` returns them. The intervals are
normal at the model's level; Nomoto's ``K = -a3/a1`` and ``T = -1/a1`` and the rudder
offset ``-b/a3`` get theirs by the delta method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from coursekeeper.ship.steering import SteeringModel

COEFFICIENTS = ("a1", "a2", "a3", "b")
"""The fitted coefficients of eq 9, in the order of :attr:`IdentifiedModel.covariance`."""


UNITS = {"a1": "1/s", "a2": "1/rad", "a3": "1/s^2", "b": "rad/s^2", "K": "1/s", "T": "s",
         "rudder_offset": "rad"}
"""SI unit of every estimate."""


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


def _expand(theta, cov, free):
    """Coefficients and covariance over all of :data:`COEFFICIENTS` (fixed ones zero)."""
    full = np.zeros(4)
    full[free] = theta
    c = np.zeros((4, 4))
    c[np.ix_(free, free)] = cov
    return full, c


__all__ = ["COEFFICIENTS", "UNITS", "IdentifiedModel"]
