"""PID heading autopilot: the classical baseline (not in the paper).

    delta = Kp e + Kd r + q,        q' = Ki e + (delta_applied - delta_cmd) / Tt

with the heading error ``e = wrap(psi - psi_d)`` in ``[-pi, pi)``, the derivative
taken on the measured yaw rate (no setpoint kick), and back-calculation
anti-windup (Astrom & Hagglund, *Advanced PID Control*, 2006, sec. 3.5): while the
rudder is on its stop, the integrator is pulled back towards the rudder actually
applied, with tracking time constant ``Tt``.

Gains are positive with this package's rudder convention (a positive rudder turns
the bow to port, so a heading error to starboard, ``e > 0``, asks for ``delta > 0``).
"""

from __future__ import annotations

import math

import numpy as np

from coursekeeper.autopilots.base import KIND_PID, Autopilot, pack_params
from coursekeeper.numerics.jit import kernel
from coursekeeper.ship.steering import SteeringModel
from coursekeeper.units import wrap
from coursekeeper.validation import non_negative, positive


@kernel
def pid_command(q, r, psi, psi_d, kp, kd):
    """PID rudder command ``kp e + kd r + q`` with ``e = wrap(psi - psi_d)`` (kernel), rad.

    Parameters
    ----------
    q : float or ndarray
        Integrator state, rad.
    r : float or ndarray
        Yaw rate, rad/s.
    psi, psi_d : float or ndarray
        Heading and setpoint, rad.
    kp, kd : float
        Proportional (rad/rad) and derivative (s) gains.
    """
    return kp * wrap(psi - psi_d) + kd * r + q


@kernel
def pid_derivative(q, r, psi, psi_d, delta_applied, kp, ki, kd, tracking_time):
    """Integrator rate with back-calculation anti-windup (kernel), rad/s.

    ``q' = ki e + (delta_applied - delta_cmd) / Tt``, with ``Tt`` the tracking time, s.

    Parameters
    ----------
    q : float or ndarray
        Integrator state, rad.
    r : float or ndarray
        Yaw rate, rad/s.
    psi, psi_d : float or ndarray
        Heading and setpoint, rad.
    delta_applied : float or ndarray
        Rudder angle reached after saturation and machinery, rad.
    kp, ki, kd : float
        Proportional (rad/rad), integral (1/s) and derivative (s) gains.
    tracking_time : float
        Anti-windup tracking time ``Tt``, s (> 0).
    """
    cmd = pid_command(q, r, psi, psi_d, kp, kd)
    return ki * wrap(psi - psi_d) + (delta_applied - cmd) * (1.0 / tracking_time)


class PIDAutopilot(Autopilot):
    """PID heading controller with anti-windup.

    Parameters
    ----------
    kp : float
        Proportional gain, rad of rudder per rad of heading error.
    ki : float
        Integral gain, 1/s.
    kd : float
        Derivative gain on yaw rate, s.
    tracking_time : float, optional
        Anti-windup tracking time constant ``Tt``, s. Default ``sqrt(Ti Td)`` with
        ``Ti = kp/ki`` and ``Td = kd/kp`` (or ``Ti`` if ``kd = 0``).
    """

    n_states = 1
    state_names = ("integral",)
    kernel_kind = KIND_PID
    signal_names = ("integral",)

    def __init__(self, kp: float = 0.6, ki: float = 0.01, kd: float = 1.0,
                 tracking_time: float | None = None):
        self.kp = positive("kp", kp)
        self.ki = non_negative("ki", ki)
        self.kd = non_negative("kd", kd)
        if tracking_time is None:
            ti = self.kp / self.ki if self.ki > 0 else math.inf
            td = self.kd / self.kp
            tracking_time = math.sqrt(ti * td) if td > 0 else ti
            tracking_time = 10.0 if not math.isfinite(tracking_time) else tracking_time
        self.tracking_time = positive("tracking_time", tracking_time)
        self.reset()

    @classmethod
    def tuned(cls, design: SteeringModel, bandwidth: float = 0.2, damping: float = 1.0,
              integral_ratio: float = 0.1) -> PIDAutopilot:
        """Pole placement on the linearised eq 9 (``r' = a1 r + a3 delta``).

        The PD part places the closed-loop poles of ``s^2 + (-a1 - a3 kd) s - a3 kp``
        at natural frequency ``bandwidth`` (rad/s) and damping ``damping``; the
        integral acts ``integral_ratio`` times slower (``ki = kp bandwidth x ratio``).

        Parameters
        ----------
        design : SteeringModel
            Design model of eq 9 (its ``a1``, 1/s, and ``a3``, 1/s^2, are used).
        bandwidth : float, optional
            Closed-loop natural frequency, rad/s (default 0.2).
        damping : float, optional
            Closed-loop damping ratio, dimensionless (default 1.0, critical damping).
        integral_ratio : float, optional
            Integral corner as a fraction of ``bandwidth``, dimensionless (default 0.1).

        Returns
        -------
        PIDAutopilot
        """
        wn, zeta = positive("bandwidth", bandwidth), positive("damping", damping)
        kp = wn**2 / -design.a3
        kd = max((2.0 * zeta * wn + design.a1) / -design.a3, 0.0)
        return cls(kp=kp, ki=kp * wn * positive("integral_ratio", integral_ratio), kd=kd)

    def kernel_params(self) -> np.ndarray:
        """Gains as a :data:`~coursekeeper.autopilots.base.CONTROL_PARAMS` vector.

        The PID law has no design model: the vector holds its gains only.
        """
        return pack_params(kp=self.kp, ki=self.ki, kd=self.kd, tracking_time=self.tracking_time)

    def command(self, t, xc, psi, r, psi_d):
        return pid_command(np.asarray(xc, dtype=float)[..., 0], r, psi, psi_d, self.kp, self.kd)

    def derivative(self, t, xc, psi, r, psi_d, delta_applied):
        rate = pid_derivative(np.asarray(xc, dtype=float)[..., 0], r, psi, psi_d, delta_applied,
                              self.kp, self.ki, self.kd, self.tracking_time)
        return np.asarray(rate)[..., None]

    def diagnostics(self, t, xc, psi, r, psi_d) -> dict:
        return {"integral": np.asarray(xc)[..., 0]}


__all__ = ["PIDAutopilot", "pid_command", "pid_derivative"]
