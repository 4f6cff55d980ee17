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

from .autopilot import Autopilot
from .steering import SteeringModel
from .units import wrap_angle
from .validation import non_negative, positive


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
    def tuned(cls, design: SteeringModel, bandwidth: float = 0.2, damping: float = 0.9,
              integral_ratio: float = 0.1) -> PIDAutopilot:
        """Pole placement on the linearised eq 9 (``r' = a1 r + a3 delta``).

        The PD part places the closed-loop poles of ``s^2 + (-a1 - a3 kd) s - a3 kp``
        at natural frequency ``bandwidth`` (rad/s) and damping ``damping``; the
        integral acts ``integral_ratio`` times slower (``ki = kp bandwidth x ratio``).
        """
        wn, zeta = positive("bandwidth", bandwidth), positive("damping", damping)
        kp = wn**2 / -design.a3
        kd = max((2.0 * zeta * wn + design.a1) / -design.a3, 0.0)
        return cls(kp=kp, ki=kp * wn * positive("integral_ratio", integral_ratio), kd=kd)

    def _unsaturated(self, xc, psi, r, psi_d):
        e = wrap_angle(psi - psi_d)
        return self.kp * e + self.kd * r + np.asarray(xc)[..., 0]

    def command(self, t, xc, psi, r, psi_d):
        return self._unsaturated(xc, psi, r, psi_d)

    def derivative(self, t, xc, psi, r, psi_d, delta_applied):
        e = wrap_angle(psi - psi_d)
        cmd = self._unsaturated(xc, psi, r, psi_d)
        return (self.ki * e + (delta_applied - cmd) / self.tracking_time)[..., None]

    def diagnostics(self, t, xc, psi, r, psi_d) -> dict:
        return {"integral": np.asarray(xc)[..., 0]}
