"""Vessel parameters and the derivation of the steering coefficients (paper eqs 1-9).

The default vessel is the 51.5 m multipurpose naval vessel of Perez (2005), whose
data are public in the Marine Systems Simulator (MSS, ``VESSELS/navalvessel.m``,
after Blanke & Christensen 1993, modified by Perez to the ADI-Limited design).
The values below are that parameter set, in SI units, pinned as
:data:`NAVAL_VESSEL`. Other published sets for this hull differ (mass 365.79 t,
density 1025 kg/m^3, other added masses); this one is the one the tests check.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

from coursekeeper.ship.rudder import TwinRudder, rudder_force_and_moment
from coursekeeper.ship.steering import SteeringModel
from coursekeeper.units import G_STANDARD, KNOT
from coursekeeper.validation import InputError, finite, positive


@dataclass(frozen=True)
class Vessel:
    """A ship's sway-yaw data: rigid body, hydrodynamic derivatives, rudders.

    All quantities are dimensional SI. Hydrodynamic derivatives follow the
    notation of eqs 4-5: ``N_ur`` is ``N_{|U|r}``, ``N_rr`` is ``N_{r|r|}``,
    ``N_rv`` is ``N_{r|v|}`` and so on.

    Parameters
    ----------
    name : str
        A short name for reports.
    source : str
        Where the numbers come from.
    lpp, beam, draught : float
        Length between perpendiculars, beam and draught, m.
    displacement : float
        Displaced volume, m^3.
    rho : float
        Water density, kg/m^3.
    g : float
        Acceleration of gravity, m/s^2.
    izz : float
        Yaw moment of inertia about the body origin's vertical axis, kg m^2.
    xg : float
        Longitudinal position of the centre of gravity in the body frame, m
        (negative: the CG lies aft of the body origin).
    lcg : float
        Distance of the CG forward of the aft perpendicular, where the rudder
        stock is, m.
    speed : float
        Forward speed ``U``, m/s (default 15 kn).
    rudder_arm : float or None
        Lever arm of the rudder force about the yaw-moment reference point, m. By
        default (None) it is measured from the body origin, where eq 2 takes its
        moments: ``lcg - xg`` (23.79 m for the naval vessel). The paper's eq 7
        writes ``LCG`` (20.41 m, the arm about the CG); pass ``rudder_arm=lcg`` to
        use that literally.
    rudder : TwinRudder
        Rudder geometry and lift curve.
    Y_vdot, Y_rdot, Y_uv, Y_ur, Y_vv, Y_vr, Y_rv, Y_rr : float
        Sway derivatives of eq 4 (N s^2/m, N s^2, N s/m, N s, N s^2/m^2, ...).
    N_vdot, N_rdot, N_uv, N_ur, N_rr, N_rv, N_vv : float
        Yaw derivatives of eq 5 (N s^2, N m s^2, N s, N m s, N m s^2, ...).
    """

    name: str = "naval vessel 51.5 m"
    source: str = (
        "Perez (2005); MSS VESSELS/navalvessel.m after Blanke & Christensen (1993)"
    )
    lpp: float = 51.5
    beam: float = 8.6
    draught: float = 2.3
    displacement: float = 357.0
    rho: float = 1014.0
    g: float = G_STANDARD
    izz: float = 47.934e6
    xg: float = -3.38
    lcg: float = 20.41
    speed: float = 15.0 * KNOT
    rudder_arm: float | None = None
    rudder: TwinRudder = field(default_factory=TwinRudder)
    Y_vdot: float = -393000.0
    Y_rdot: float = -1.4e6
    Y_uv: float = -11800.0
    Y_ur: float = 131000.0
    Y_vv: float = -3700.0
    Y_vr: float = -794000.0
    Y_rv: float = -182000.0
    Y_rr: float = 0.0
    N_vdot: float = 538000.0
    N_rdot: float = -38.7e6
    N_uv: float = -92000.0
    N_ur: float = -4.71e6
    N_rr: float = -202e6
    N_rv: float = -15.6e6
    N_vv: float = 0.0

    def __post_init__(self):
        for name in ("lpp", "beam", "draught", "displacement", "rho", "g", "izz"):
            positive(f"vessel.{name}", getattr(self, name))
        positive("vessel.speed", self.speed)
        finite("vessel.xg", self.xg)
        finite("vessel.lcg", self.lcg)
        if self.rudder_arm is not None:
            positive("vessel.rudder_arm", self.rudder_arm)
        if not isinstance(self.rudder, TwinRudder):
            raise InputError(f"vessel.rudder must be a TwinRudder, got {self.rudder!r}")
        for f in fields(self):
            if f.name[:2] in ("Y_", "N_"):
                finite(f"vessel.{f.name}", getattr(self, f.name))
        if self.izz - self.N_rdot <= 0.0:
            raise InputError(
                f"vessel.izz - vessel.N_rdot must be > 0 (yaw inertia with added inertia), "
                f"got {self.izz - self.N_rdot!r}"
            )

    @property
    def mass(self) -> float:
        """Mass ``m`` = displacement x density, kg."""
        return self.displacement * self.rho

    @property
    def arm(self) -> float:
        """Rudder lever arm about the yaw reference point, m (see ``rudder_arm``)."""
        return self.lcg - self.xg if self.rudder_arm is None else self.rudder_arm

    @property
    def N_delta(self) -> float:
        """Rudder yaw-moment derivative ``N_delta = dN_c/d(delta)``, N m/rad (eqs 6-7).

        Negative: a positive rudder angle turns the bow to port.
        """
        _, n_c = rudder_force_and_moment(1.0, self.speed, self.rudder, self.rho, self.arm)
        if self.rudder.stall:  # the derivative is the small-angle slope, not the plateau
            n_c = -0.5 * self.rho * self.rudder.total_area * self.rudder.lift_slope * (
                self.speed**2 * self.arm
            )
        return float(n_c)

    def with_speed(self, speed: float) -> Vessel:
        """The same vessel at another forward speed.

        Parameters
        ----------
        speed : float
            Forward speed, m/s (> 0); the derivatives stay dimensional as given.

        Returns
        -------
        Vessel
        """
        return replace(self, speed=speed)

    def steering_model(self) -> SteeringModel:
        """The nonlinear 1-DOF steering model of eq 9 at this vessel's speed.

        The coefficients are derived from the hydrodynamic derivatives, eqs 8-9::

            a1 = (N_|U|r |U| - m xG U) / (Izz - N_rdot)
            a2 = N_r|r| / (Izz - N_rdot)
            a3 = N_delta / (Izz - N_rdot)
            a4 = 1 / (Izz - N_rdot)

        Going from eq 8 to eq 9 drops the sway terms of eq 5 (``N_vdot v'``,
        ``N_|U|v U v``, ``N_r|v| r|v|``).
        """
        inertia = self.izz - self.N_rdot
        u = self.speed
        return SteeringModel(
            a1=(self.N_ur * abs(u) - self.mass * self.xg * u) / inertia,
            a2=self.N_rr / inertia,
            a3=self.N_delta / inertia,
            a4=1.0 / inertia,
            stall_angle=self.rudder.stall_angle if self.rudder.stall else None,
        )


NAVAL_VESSEL = Vessel()
"""The 51.5 m multipurpose naval vessel at 15 kn, the paper's Section IV ship."""


def nomoto_time_constant(model: SteeringModel) -> float:
    """First-order Nomoto time constant ``T = -1/a1`` of the linearised model, s.

    Parameters
    ----------
    model : SteeringModel
        Steering model of eq 9 (``a1 < 0``, 1/s).
    """
    return float(-1.0 / model.a1)


def turning_rate_gain(model: SteeringModel) -> float:
    """Nomoto gain ``K = -a3/a1`` of the linearised model, 1/s (negative: see rudder).

    Parameters
    ----------
    model : SteeringModel
        Steering model of eq 9 (``a1``, 1/s; ``a3``, 1/s^2).
    """
    return float(-model.a3 / model.a1)


__all__ = ["NAVAL_VESSEL", "Vessel", "nomoto_time_constant", "turning_rate_gain"]
