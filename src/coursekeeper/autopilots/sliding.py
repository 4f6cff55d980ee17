"""Building blocks of the sliding-mode autopilots (paper eqs 15-27).

Feedback linearisation (eq 15), the sliding surface of eq 18, the switching
functions (``sgn`` of eq 24 and its ``tanh`` boundary-layer replacement, eq 31),
the projection operator of eq 27, and the unit convention of the gains.

The laws are written as *kernels* (plain arithmetic and numpy ufuncs, see
:mod:`coursekeeper.numerics.jit`): the autopilot classes, the post-hoc signals and the
compiled batch loop all call these same functions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coursekeeper.numerics.elementary import tanh
from coursekeeper.numerics.jit import kernel, maximum, minimum, sign
from coursekeeper.ship.steering import SteeringModel
from coursekeeper.units import wrap
from coursekeeper.validation import InputError, finite, one_of, positive

GAIN_UNITS = {"deg": np.pi / 180.0, "rad": 1.0}
"""Scale from a gain's angle unit to radians.

The paper states no units. The 35 deg rudder of the naval vessel gives at most
``|a3| 35 deg = 2.7 deg/s^2 = 0.047 rad/s^2`` of yaw acceleration. Read in degree
units, ``eta = 2 deg/s^2`` and the projection bounds ``[1, 10] deg/s^2`` bracket that
authority; read in radians, ``[1, 10] rad/s^2`` lies 21 to 210 times beyond it and
``phi = 1 rad/s`` is a boundary layer wider than any yaw rate the ship reaches.
Section IV's values are therefore read as degree based. Inside the boundary layer
the law is linear with gain ``eta/phi``, the same number in both readings; the
adaptive gains differ, because ``eta_hat`` grows by ``|s|/alpha`` in rad/s^2 either
way. ``k``, ``alpha`` and the NDO gain ``a`` do not depend on the angle unit.
"""


def angle_scale(gain_units: str) -> float:
    """Factor that converts a gain given in ``gain_units`` to radian units.

    Parameters
    ----------
    gain_units : {'deg', 'rad'}
        Angle unit in which the gains are stated (:data:`GAIN_UNITS`).

    Returns
    -------
    float
        ``pi/180`` for 'deg', 1 for 'rad'.
    """
    return GAIN_UNITS[one_of("gain_units", gain_units, GAIN_UNITS)]


@kernel
def tanh_switch(s, phi):
    """Boundary-layer switching function ``tanh(s/phi)`` (eqs 31, 46).

    Written ``tanh(s (1/phi))``: compiled, the reciprocal of a constant ``phi`` is
    computed once per run, not once per step (divisions dominate the loop's cost).
    Compiled, ``tanh`` is inline arithmetic (:func:`coursekeeper.numerics.elementary.tanh`).

    Parameters
    ----------
    s : float or ndarray
        Sliding variable, rad/s (eq 18).
    phi : float or ndarray
        Boundary-layer width, rad/s (> 0).
    """
    return tanh(s * (1.0 / phi))


@kernel
def sign_switch(s, phi):
    """Ideal switching function ``sgn(s)`` (eqs 21-25).

    Parameters
    ----------
    s : float or ndarray
        Sliding variable, rad/s (eq 18).
    phi : float or ndarray
        Boundary-layer width, rad/s; unused (kept for the signature of
        :func:`tanh_switch`).
    """
    return sign(s)


SWITCHING = {"tanh": tanh_switch, "sign": sign_switch}
SWITCHING_CODE = {"tanh": 0.0, "sign": 1.0}
"""Numeric code of each switching function in a kernel parameter vector."""


@kernel
def switching_kernel(s, phi, use_sign):
    """``tanh(s/phi)`` if ``use_sign`` is 0, ``sgn(s)`` if it is 1 (kernel).

    The blend is exact: the unused term is multiplied by an exact zero.

    Parameters
    ----------
    s : float or ndarray
        Sliding variable, rad/s (eq 18).
    phi : float or ndarray
        Boundary-layer width, rad/s (> 0).
    use_sign : float or ndarray
        0.0 for ``tanh`` (eq 31), 1.0 for ``sgn`` (eq 24) (:data:`SWITCHING_CODE`).
    """
    return tanh_switch(s, phi) * (1.0 - use_sign) + sign_switch(s, phi) * use_sign


@kernel
def sliding_variable(r, psi, psi_d, r_d, h1, h2):
    """Sliding variable of eq 18 (kernel), rad/s: ``h1 (r - r_d) + h2 wrap(psi - psi_d)``.

    Eq 18 on the tracking error ``[r - r_d, psi - psi_d]`` of a heading reference; with
    ``r_d = 0`` (course keeping) it is the paper's ``h1 r + h2 (psi - psi_d)``.

    Parameters
    ----------
    r : float or ndarray
        Yaw rate, rad/s.
    psi, psi_d : float or ndarray
        Heading and heading setpoint, rad; their difference is wrapped to [-pi, pi).
    r_d : float or ndarray
        Reference turn rate, rad/s (0 for course keeping).
    h1 : float or ndarray
        Yaw-rate weight of the surface, dimensionless.
    h2 : float or ndarray
        Heading-error weight, 1/s.
    """
    return h1 * (r - r_d) + h2 * wrap(psi - psi_d)


@dataclass(frozen=True)
class SlidingSurface:
    """Sliding variable ``s = h1 (r - r_d) + h2 (psi - psi_d)`` of eq 18.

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
        """The surface of eq 18 for a design model and a feedback gain: ``h2 = (k - a1) h1``.

        Parameters
        ----------
        model : SteeringModel
            Design model of eq 9 (its ``a1``, 1/s, is used).
        k : float
            State-feedback gain of eq 19, 1/s; must exceed ``a1`` for stable sliding.
        h1 : float, optional
            Scale of the surface, dimensionless, non-zero (default 1).

        Returns
        -------
        SlidingSurface
        """
        h1 = finite("h1", h1)
        if h1 == 0.0:
            raise InputError("h1 must be non-zero, got 0.0")
        surface = cls(h1=h1, h2=(k - model.a1) * h1)
        if surface.h2 / surface.h1 <= 0.0:
            raise InputError(
                f"k must exceed a1 so that the sliding dynamics are stable "
                f"(k - a1 > 0), got k={k!r}, a1={model.a1!r}"
            )
        return surface

    def closed_loop_matrix(self, model: SteeringModel, k: float) -> np.ndarray:
        """``A_c = A - B k^T`` of eq 20, on the state ``[r, psi - psi_d]``.

        Parameters
        ----------
        model : SteeringModel
            Design model of eq 9 (its ``a1``, 1/s, is used).
        k : float
            State-feedback gain of eq 19, 1/s.

        Returns
        -------
        ndarray, shape (2, 2)
            ``[[a1 - k, 0], [1, 0]]``, 1/s in the first row.
        """
        return np.array([[model.a1 - k, 0.0], [1.0, 0.0]])

    def __call__(self, r, psi, psi_d, r_d=0.0):
        """Sliding variable, eq 18 (heading error wrapped to [-pi, pi)), rad/s.

        Parameters
        ----------
        r : float or ndarray
            Yaw rate, rad/s.
        psi, psi_d : float or ndarray
            Heading and setpoint, rad.
        r_d : float or ndarray
            Reference turn rate, rad/s (0 for course keeping).
        """
        return sliding_variable(r, psi, psi_d, r_d, self.h1, self.h2)


@kernel
def linearising_rudder_kernel(u, r, a2, a3):
    """Eq 15 from flat coefficients (kernel): ``(u - a2 r|r|) / a3``, rad.

    Parameters
    ----------
    u : float or ndarray
        Desired yaw acceleration of the linearised plant, rad/s^2.
    r : float or ndarray
        Yaw rate, rad/s.
    a2 : float or ndarray
        Nonlinear yaw-damping coefficient of eq 9, 1/rad.
    a3 : float or ndarray
        Rudder-effectiveness coefficient of eq 9, 1/s^2 (non-zero).
    """
    return (u - a2 * r * np.abs(r)) * (1.0 / a3)


def linearising_rudder(u, r, model: SteeringModel):
    """Rudder angle that turns eq 9 into ``r' = a1 r + u + a4 d`` (eq 15), rad.

    Parameters
    ----------
    u : float or ndarray
        Desired yaw acceleration of the linearised plant, rad/s^2.
    r : float or ndarray
        Yaw rate, rad/s.
    model : SteeringModel
        Design model of eq 9 (its ``a2``, ``a3`` are used).
    """
    return linearising_rudder_kernel(u, r, model.a2, model.a3)


@kernel
def project_rate(value, rate, low, high):
    """Projection operator of eq 27 on an adaptation rate (kernel).

    The rate is zeroed where it would push ``value`` out of ``[low, high]``.

    Parameters
    ----------
    value : float or ndarray
        Current adaptive gain, rad/s^2.
    rate : float or ndarray
        Its unprojected rate of change, rad/s^3.
    low, high : float or ndarray
        Projection bounds ``eta_min``, ``eta_max``, rad/s^2.
    """
    stop = ((value >= high) & (rate > 0)) | ((value <= low) & (rate < 0))
    return rate * (1.0 - stop)


@kernel
def clip_kernel(value, low, high):
    """``clip(value, low, high)`` as ``minimum(maximum(value, low), high)`` (kernel).

    Parameters
    ----------
    value : float or ndarray
        Value to clip, any unit.
    low, high : float or ndarray
        Bounds, in the unit of ``value``.
    """
    return minimum(maximum(value, low), high)


@dataclass(frozen=True)
class AdaptiveGainBounds:
    """Projection bounds ``[eta_min, eta_max]`` of eq 27, rad/s^2.

    Parameters
    ----------
    low : float
        Lower bound ``eta_min``, rad/s^2 (> 0).
    high : float
        Upper bound ``eta_max``, rad/s^2 (>= ``low``).
    """

    low: float
    high: float

    def __post_init__(self):
        positive("eta_min", self.low)
        positive("eta_max", self.high)
        if self.low > self.high:
            raise InputError(f"eta_min must be <= eta_max, got {self.low!r} > {self.high!r}")


__all__ = ["GAIN_UNITS", "SWITCHING", "SWITCHING_CODE", "AdaptiveGainBounds", "SlidingSurface",
           "angle_scale", "clip_kernel", "linearising_rudder", "linearising_rudder_kernel",
           "project_rate", "sign_switch", "sliding_variable", "switching_kernel", "tanh_switch"]
