"""PID heading autopilot: the classical baseline (not in the paper).

    delta = Kp e + Kd (r - r_d) + q + delta_ff,    q' = Ki e + (delta_applied - delta_cmd) / Tt

with the heading error ``e = wrap(psi - psi_d)`` in ``[-pi, pi)``, the derivative
taken on the measured yaw rate less the reference's (no setpoint kick), the
reference feedforward ``delta_ff = (rdot_d - a1 r_d - a2 r_d|r_d|) / a3`` of a design
model (eq 9 inverted: the rudder that turns the model at the reference's rate and
acceleration; zero for course keeping, and absent without a design model), and
back-calculation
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
from coursekeeper.validation import InputError, non_negative, positive


@kernel
def pid_command(q, r, psi, psi_d, r_d, rdot_d, kp, kd, a1, a2, ff_gain):
    """PID rudder command ``kp e + kd (r - r_d) + q + delta_ff`` (kernel), rad.

    ``e = wrap(psi - psi_d)``; ``delta_ff = ff_gain (rdot_d - a1 r_d - a2 r_d|r_d|)`` with
    ``ff_gain = 1/a3`` of the design model (eq 9 inverted), or 0 for none.

    Parameters
    ----------
    q : float or ndarray
        Integrator state, rad.
    r : float or ndarray
        Yaw rate, rad/s.
    psi, psi_d : float or ndarray
        Heading and setpoint, rad.
    r_d : float or ndarray
        Reference turn rate, rad/s (0 for course keeping).
    rdot_d : float or ndarray
        Reference turn acceleration, rad/s^2 (0 for course keeping).
    kp, kd : float
        Proportional (rad/rad) and derivative (s) gains.
    a1, a2 : float
        Design coefficients of eq 9 (1/s, 1/rad) for the feedforward.
    ff_gain : float
        Feedforward gain ``1/a3``, s^2 (0: no feedforward).
    """
    feedforward = ff_gain * (rdot_d - a1 * r_d - a2 * r_d * np.abs(r_d))  # eq 9 inverted
    return kp * wrap(psi - psi_d) + kd * (r - r_d) + q + feedforward


@kernel
def pid_derivative(q, r, psi, psi_d, r_d, rdot_d, delta_applied, kp, ki, kd, tracking_time,
                   a1, a2, ff_gain):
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
    r_d : float or ndarray
        Reference turn rate, rad/s.
    rdot_d : float or ndarray
        Reference turn acceleration, rad/s^2.
    delta_applied : float or ndarray
        Rudder angle reached after saturation and machinery, rad.
    kp, ki, kd : float
        Proportional (rad/rad), integral (1/s) and derivative (s) gains.
    tracking_time : float
        Anti-windup tracking time ``Tt``, s (> 0).
    a1, a2 : float
        Design coefficients of eq 9 (1/s, 1/rad) for the feedforward.
    ff_gain : float
        Feedforward gain ``1/a3``, s^2 (0: none).
    """
    cmd = pid_command(q, r, psi, psi_d, r_d, rdot_d, kp, kd, a1, a2, ff_gain)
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
    design : SteeringModel, optional
        Design model (eq 9) of the reference feedforward during course changes (none
        without it: the PID then tracks a turning reference on feedback alone).
    """

    n_states = 1
    state_names = ("integral",)
    kernel_kind = KIND_PID
    signal_names = ("integral",)

    def __init__(self, kp: float = 0.6, ki: float = 0.01, kd: float = 1.0,
                 tracking_time: float | None = None, design: SteeringModel | None = None):
        if design is not None and not isinstance(design, SteeringModel):
            raise InputError(f"design must be a SteeringModel or None, got {design!r}")
        self.design = design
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
        return cls(kp=kp, ki=kp * wn * positive("integral_ratio", integral_ratio), kd=kd,
                   design=design)

    def _feedforward(self):
        """``(a1, a2, 1/a3)`` of the design model, or zeros without one."""
        d = self.design
        return (0.0, 0.0, 0.0) if d is None else (d.a1, d.a2, 1.0 / d.a3)

    def kernel_params(self) -> np.ndarray:
        """Gains as a :data:`~coursekeeper.autopilots.base.CONTROL_PARAMS` vector.

        With a design model its ``a1``, ``a2`` and ``ff_gain = 1/a3`` (the reference
        feedforward) are set too; without one they are zero.
        """
        a1, a2, ff_gain = self._feedforward()
        return pack_params(kp=self.kp, ki=self.ki, kd=self.kd, tracking_time=self.tracking_time,
                           a1=a1, a2=a2, ff_gain=ff_gain)

    def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        return pid_command(np.asarray(xc, dtype=float)[..., 0], r, psi, psi_d, r_d, rdot_d,
                           self.kp, self.kd, *self._feedforward())

    def derivative(self, t, xc, psi, r, psi_d, delta_applied, r_d=0.0, rdot_d=0.0):
        rate = pid_derivative(np.asarray(xc, dtype=float)[..., 0], r, psi, psi_d, r_d, rdot_d,
                              delta_applied, self.kp, self.ki, self.kd, self.tracking_time,
                              *self._feedforward())
        return np.asarray(rate)[..., None]

    def diagnostics(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0) -> dict:
        return {"integral": np.asarray(xc)[..., 0]}


__all__ = ["PIDAutopilot", "pid_command", "pid_derivative"]
