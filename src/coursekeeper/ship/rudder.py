"""Twin rudders: lift-curve model and the control force and moment (paper eqs 6-7).

Sign convention, stated once for the whole package: a positive rudder angle
``delta`` produces a positive (starboard) sway force at the rudder and, because the
rudders sit aft of the body origin, a negative yaw moment that turns the bow to
port (eq 7). Hence ``N_delta < 0`` and the steering coefficient ``a3 < 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coursekeeper.validation import InputError, positive, positive_int


@dataclass(frozen=True)
class TwinRudder:
    """Geometry and lift curve of the rudders (all identical, acting together).

    Parameters
    ----------
    count : int
        Number of rudders (2 for the naval vessel).
    area : float
        Area of each rudder, m^2.
    span : float
        Span of each rudder, m.
    lift_slope : float
        Lift-curve slope ``dC_L/d(alpha)`` of each rudder, 1/rad
        (the data give 0.054 per deg = 3.094 per rad).
    stall_angle : float
        Effective angle of attack at which the rudder stalls, rad (23 deg).
    stall : bool
        If true, the lift coefficient stops growing beyond ``stall_angle`` (a flat
        post-stall plateau, a conservative simplification of the real lift drop);
        if false the lift curve is linear at all angles, as eq 9 assumes.
    """

    count: int = 2
    area: float = 1.5
    span: float = 1.5
    lift_slope: float = 0.054 * 180.0 / np.pi
    stall_angle: float = np.deg2rad(23.0)
    stall: bool = False

    def __post_init__(self):
        positive_int("rudder.count", self.count)
        positive("rudder.area", self.area)
        positive("rudder.span", self.span)
        positive("rudder.lift_slope", self.lift_slope)
        positive("rudder.stall_angle", self.stall_angle)
        if not isinstance(self.stall, bool):
            raise InputError(f"rudder.stall must be true or false, got {self.stall!r}")

    @property
    def total_area(self) -> float:
        """Combined area ``A_R`` of all rudders, m^2."""
        return self.count * self.area

    @property
    def aspect_ratio(self) -> float:
        """Geometric aspect ratio ``span^2 / area`` of one rudder (3 for the data)."""
        return self.span**2 / self.area

    def lift_coefficient(self, alpha):
        """Lift coefficient ``C_L`` at effective angle of attack ``alpha``.

        Parameters
        ----------
        alpha : float or ndarray
            Effective angle of attack, rad.

        Returns
        -------
        float or ndarray
            ``C_L``, dimensionless.
        """
        if self.stall:
            alpha = np.clip(alpha, -self.stall_angle, self.stall_angle)
        return self.lift_slope * alpha


def rudder_force_and_moment(delta, speed, rudder: TwinRudder, rho: float, arm: float):
    """Sway force and yaw moment of the rudders, eqs 6-7.

    The inflow is the ship's speed (no propeller slipstream), and the effective
    angle of attack is the rudder angle (no drift or yaw-rate correction), as in
    the paper.

    Parameters
    ----------
    delta : float or ndarray
        Rudder angle, rad.
    speed : float
        Ship speed ``U``, m/s.
    rudder : TwinRudder
        Rudder geometry and lift curve.
    rho : float
        Water density, kg/m^3.
    arm : float
        Distance from the yaw-moment reference point (the body origin) aft to the
        rudder stock, m.

    Returns
    -------
    (Y_c, N_c) : tuple of float or ndarray
        Sway force, N (eq 6), and yaw moment, N m (eq 7).
    """
    y_c = 0.5 * rho * rudder.total_area * rudder.lift_coefficient(delta) * speed**2  # eq 6
    return y_c, -y_c * arm  # eq 7


__all__ = ["TwinRudder", "rudder_force_and_moment"]
