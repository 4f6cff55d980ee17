"""Rudder machinery: saturation, optional rate limit and first-order lag.

Without dynamics the applied rudder is the saturated command (the paper's
Figure 1). With a time constant and/or a rate limit, the applied angle becomes a
state of the simulation::

    delta' = clip( (sat(delta_cmd) - delta) / T , -rate, rate )

The applied angle is clipped to the mechanical limit once more on output, so that
no integration error can ever show a rudder beyond its stops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .validation import positive

_RATE_ONLY_TIME_CONSTANT = 0.05
"""Lag (s) used when only a rate limit is given: a stiff servo that reaches its
rate limit for any error above ``rate x 0.05 s``, and stays smooth for the ODE
integrators (a pure ``rate sgn(error)`` law would chatter)."""


@dataclass(frozen=True)
class RudderActuator:
    """Steering machine of the twin rudders.

    Parameters
    ----------
    max_angle : float
        Rudder limit, rad (35 deg).
    max_rate : float or None
        Rate limit, rad/s (None: unlimited). The MSS demo of this vessel uses
        20 deg/s; no public source gives the real ship's value.
    time_constant : float or None
        First-order machinery lag, s (None: none; the MSS demo uses 0.2 s).
    """

    max_angle: float = np.deg2rad(35.0)
    max_rate: float | None = None
    time_constant: float | None = None

    def __post_init__(self):
        positive("actuator.max_angle", self.max_angle)
        if self.max_rate is not None:
            positive("actuator.max_rate", self.max_rate)
        if self.time_constant is not None:
            positive("actuator.time_constant", self.time_constant)

    @property
    def has_dynamics(self) -> bool:
        """True when the applied angle is a state (lag or rate limit)."""
        return self.max_rate is not None or self.time_constant is not None

    @property
    def lag(self) -> float:
        """Time constant used by :meth:`derivative`, s."""
        return self.time_constant if self.time_constant is not None else _RATE_ONLY_TIME_CONSTANT

    def saturate(self, delta):
        """Clip a rudder angle to ``[-max_angle, max_angle]``, rad."""
        return np.clip(delta, -self.max_angle, self.max_angle)

    def derivative(self, delta, delta_cmd):
        """Rate of the applied rudder angle, rad/s (only with dynamics)."""
        rate = (self.saturate(delta_cmd) - delta) / self.lag
        if self.max_rate is not None:
            rate = np.clip(rate, -self.max_rate, self.max_rate)
        return rate
