"""Building blocks of the sliding-mode autopilots (paper eqs 15-27).

Feedback linearisation (eq 15), the sliding surface of eq 18, the switching
functions (``sgn`` of eq 24 and its ``tanh`` boundary-layer replacement, eq 31),
the projection operator of eq 27, and the unit convention of the gains.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .steering import SteeringModel
from .units import wrap_angle
from .validation import finite, one_of, positive

GAIN_UNITS = {"deg": np.pi / 180.0, "rad": 1.0}
"""Scale from a gain's angle unit to radians.

The paper states no units. The 35 deg rudder of the naval vessel gives at most
``|a3| 35 deg = 2.7 deg/s^2 = 0.047 rad/s^2`` of yaw acceleration. Read in degree
units (``eta = 2 deg/s^2``, ``phi = 1 deg/s``) the switching demand is of the size
of that authority; read in radians, ``eta = 2 rad/s^2`` is 40 times it and the
boundary layer ``phi = 1 rad/s`` is wider than any yaw rate the ship reaches, so a
heading change drives the rudder onto its stops. Section IV's values are read as
degree based. Inside the boundary layer the law is linear with gain ``eta/phi``,
the same in both readings; ``k``, ``alpha`` and the NDO gain ``a`` do not depend
on the angle unit.
"""


def angle_scale(gain_units: str) -> float:
    """Factor that converts a gain given in ``gain_units`` ('deg' or 'rad') to rad."""
    return GAIN_UNITS[one_of("gain_units", gain_units, GAIN_UNITS)]


def tanh_switch(s, phi):
    """Boundary-layer switching function ``tanh(s/phi)`` (eqs 31, 46)."""
    return np.tanh(s / phi)


def sign_switch(s, phi):
    """Ideal switching function ``sgn(s)`` (eqs 21-25); ``phi`` is unused."""
    return np.sign(s)


SWITCHING = {"tanh": tanh_switch, "sign": sign_switch}


@dataclass(frozen=True)
class SlidingSurface:
    """Sliding variable ``s = h1 r + h2 (psi - psi_d)`` of eq 18.

    ``h`` solves ``A_c^T h = 0`` with ``A_c = A - B k^T``, ``A = [[a1, 0], [1, 0]]``,
    ``B = [1, 0]^T``, ``k = [k, 0]^T``, so ``h = h1 [1, k - a1]^T``. On ``s = 0`` the
    heading error decays as ``exp(-(k - a1) t)``.

    Parameters
    ----------
    h1 : float
        Scale of the surface (free; 1 by default), dimensionless.
    h2 : float
        Heading weight, 1/s.
    """

    h1: float
    h2: float

    @classmethod
    def from_design(cls, model: SteeringModel, k: float, h1: float = 1.0) -> SlidingSurface:
        """The surface of eq 18 for design model ``model`` and feedback gain ``k`` (1/s)."""
        h1 = finite("h1", h1)
        if h1 == 0.0:
            raise ValueError("h1 must be non-zero, got 0.0")
        surface = cls(h1=h1, h2=(k - model.a1) * h1)
        if surface.h2 / surface.h1 <= 0.0:
            raise ValueError(
                f"k must exceed a1 so that the sliding dynamics are stable "
                f"(k - a1 > 0), got k={k!r}, a1={model.a1!r}"
            )
        return surface

    def closed_loop_matrix(self, model: SteeringModel, k: float) -> np.ndarray:
        """``A_c = A - B k^T`` of eq 20."""
        return np.array([[model.a1 - k, 0.0], [1.0, 0.0]])

    def __call__(self, r, psi, psi_d):
        """Sliding variable, eq 18 (heading error wrapped to [-pi, pi)), rad/s."""
        return self.h1 * r + self.h2 * wrap_angle(psi - psi_d)


def linearising_rudder(u, r, model: SteeringModel):
    """Rudder angle that turns eq 9 into ``r' = a1 r + u + a4 d`` (eq 15), rad."""
    return (u - model.a2 * r * np.abs(r)) / model.a3


def project_rate(value, rate, low: float, high: float):
    """Projection operator of eq 27 on an adaptation rate.

    The rate is zeroed where it would push ``value`` out of ``[low, high]``.
    """
    stop = ((value >= high) & (rate > 0)) | ((value <= low) & (rate < 0))
    return np.where(stop, 0.0, rate)


@dataclass(frozen=True)
class AdaptiveGainBounds:
    """Projection bounds ``[eta_min, eta_max]`` of eq 27, rad/s^2."""

    low: float
    high: float

    def __post_init__(self):
        positive("eta_min", self.low)
        positive("eta_max", self.high)
        if self.low > self.high:
            raise ValueError(f"eta_min must be <= eta_max, got {self.low!r} > {self.high!r}")
