"""The nonlinear 1-DOF steering model, paper eq 9.

    r' = a1 r + a2 r|r| + a3 delta + a4 d,    psi' = r        (eqs 3, 9)

The state follows the paper's ordering ``x = [r, psi]`` (eq 17). The functions here
are pure and vectorise over any leading batch dimensions; :func:`yaw_acceleration_kernel`
is the one implementation of eq 9, shared by the single run, the batch engine and
its compiled loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coursekeeper.numerics.jit import kernel, maximum, minimum
from coursekeeper.validation import InputError, finite, positive

PLANT_PARAMS = ("a1", "a2", "a3", "a4", "stall_angle")
"""Layout of :meth:`SteeringModel.kernel_params` (``stall_angle`` is ``inf`` if none)."""


@dataclass(frozen=True)
class SteeringModel:
    """Coefficients of eq 9.

    Parameters
    ----------
    a1 : float
        Linear yaw damping, 1/s (negative for a course-stable ship).
    a2 : float
        Quadratic yaw damping, 1/rad.
    a3 : float
        Rudder effectiveness, 1/s^2 (negative: positive rudder turns to port).
    a4 : float
        Inverse yaw inertia ``1/(Izz - N_rdot)``, 1/(kg m^2).
    stall_angle : float or None
        If given, the rudder moment stops growing beyond this angle, rad; the model
        is then ``a3 clip(delta, -stall, stall)``.
    """

    a1: float
    a2: float
    a3: float
    a4: float
    stall_angle: float | None = None

    def __post_init__(self):
        for name in ("a1", "a2", "a3", "a4"):
            object.__setattr__(self, name, finite(f"steering.{name}", getattr(self, name)))
        if self.a3 == 0.0:
            raise InputError("steering.a3 must be non-zero (the rudder must act), got 0.0")
        positive("steering.a4", self.a4)
        if self.stall_angle is not None:
            positive("steering.stall_angle", self.stall_angle)

    def scaled(self, f1: float = 1.0, f2: float = 1.0, f3: float = 1.0, f4: float = 1.0):
        """A copy with each coefficient multiplied by a factor (model uncertainty).

        Parameters
        ----------
        f1, f2, f3, f4 : float, optional
            Factors on ``a1``, ``a2``, ``a3``, ``a4``, dimensionless (default 1).

        Returns
        -------
        SteeringModel
            The scaled model, with the same stall angle.
        """
        return SteeringModel(
            self.a1 * f1, self.a2 * f2, self.a3 * f3, self.a4 * f4, self.stall_angle
        )

    def kernel_params(self) -> np.ndarray:
        """Coefficients as a flat vector in the order of :data:`PLANT_PARAMS`.

        Returns
        -------
        ndarray, shape (5,)
            ``[a1 (1/s), a2 (1/rad), a3 (1/s^2), a4 (1/(kg m^2)), stall angle (rad,
            inf without stall)]``.
        """
        stall = np.inf if self.stall_angle is None else self.stall_angle
        return np.array([self.a1, self.a2, self.a3, self.a4, stall], dtype=float)

    def rudder_acceleration(self, delta):
        """Yaw acceleration produced by the rudder, ``a3 delta`` (with stall), rad/s^2.

        Parameters
        ----------
        delta : float or ndarray
            Applied rudder angle, rad; beyond the stall angle the lift stays at its
            stall value.
        """
        if self.stall_angle is not None:
            delta = np.clip(delta, -self.stall_angle, self.stall_angle)
        return self.a3 * delta


@kernel
def yaw_acceleration_kernel(r, delta, d, a1, a2, a3, a4, stall):
    """Yaw acceleration of eq 9 from flat coefficients (kernel), rad/s^2.

    Parameters
    ----------
    r : float or ndarray
        Yaw rate, rad/s.
    delta : float or ndarray
        Applied rudder angle, rad.
    d : float or ndarray
        Wave yaw moment, N m.
    a1, a2, a3, a4 : float or ndarray
        Coefficients of eq 9 (1/s, 1/rad, 1/s^2, 1/(kg m^2)).
    stall : float or ndarray
        Stall angle, rad (``inf``: no stall); the rudder term is
        ``a3 clip(delta, -stall, stall)``.
    """
    rudder = a3 * minimum(maximum(delta, -stall), stall)
    return a1 * r + a2 * r * np.abs(r) + rudder + a4 * d  # eq 9


def yaw_acceleration(r, delta, d, model: SteeringModel):
    """Yaw acceleration of eq 9.

    Parameters
    ----------
    r : float or ndarray
        Yaw rate, rad/s.
    delta : float or ndarray
        Applied rudder angle, rad.
    d : float or ndarray
        Wave yaw moment, N m.
    model : SteeringModel
        Coefficients ``a1..a4``.

    Returns
    -------
    float or ndarray
        ``r'``, rad/s^2.
    """
    return yaw_acceleration_kernel(r, delta, d, *model.kernel_params())  # eq 9


def steering_rhs(t, x, u, model: SteeringModel):
    """State derivative of eqs 3 and 9, ``f(t, x, u, params)``.

    Parameters
    ----------
    t : float
        Time, s (the model is time invariant; kept for the common signature).
    x : ndarray, shape (..., 2)
        State ``[r, psi]``: yaw rate, rad/s, and heading, rad.
    u : ndarray, shape (..., 2)
        Inputs ``[delta, d]``: applied rudder angle, rad, and wave yaw moment, N m.
    model : SteeringModel
        Coefficients of eq 9.

    Returns
    -------
    ndarray, shape (..., 2)
        ``[r', psi']``.
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    r = x[..., 0]
    return np.stack([yaw_acceleration(r, u[..., 0], u[..., 1], model), r], axis=-1)


__all__ = ["PLANT_PARAMS", "SteeringModel", "steering_rhs", "yaw_acceleration",
           "yaw_acceleration_kernel"]
