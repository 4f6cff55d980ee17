"""The large tanker of Van Berlekom & Goddard, with the effects of shallow water.

Van Berlekom & Goddard (1972) fitted a surge-sway-yaw model of a 304.8 m, 18.46 m draught
tanker (190,000 dwt) to captive-model and full-scale trials, in deep and in shallow water:
each hydrodynamic term has a depth correction in ``z = T / (h - T)`` (draught ``T``, water
depth ``h``), and the propeller enters through its thrust and the race speed ``c`` over the
rudder. This is the model as the Marine Systems Simulator ships it (``tanker.m``, T. I.
Fossen), term for term, in the "bis" system of Norrbin (forces over ``m g``, the mass
normalised to one)::

    u_dot = g_X / m11(z),   v_dot = g_Y / m22(z),   r_dot = g_LN / (L^2 m33(z))
    x_dot = u cos psi - v sin psi,   y_dot = u sin psi + v cos psi,   psi_dot = r
    n_dot = (n_c - n) / T_m                                   (T_m = 50 s)

with ``g_X``, ``g_Y``, ``g_LN`` of :func:`tanker_forces`. In very shallow water
(``z >= 0.8``) the sway term ``Y_uvz`` takes the source's ``-0.85 (1 - 0.8 / z)``.

Conventions of this package: SI and radians, the shaft speed in rev/s (``tanker.m`` keeps
rpm), positive rudder turning the ship to port (``N_ccd < 0``), as ``tanker.m`` and eq 9.
The source gives no displacement, so external forces (waves, wind) have no way in yet.

The steering gear is the source's: 10 deg, 2.33 deg/s (about the SOLAS minimum), a 1 s lag
(:meth:`Tanker.actuator`); the shaft at most 80 rpm. Checked against ``tanker.m`` run in
GNU Octave in deep and shallow water (``tools/octave/mss_ship_reference.m``,
``tests/ship/data/tanker_octave.json``).

State order, batch first: ``[u, v, r, x, y, psi, n]`` (m/s, m/s, rad/s, m, m, rad, rev/s).

References
----------
W. B. Van Berlekom and T. A. Goddard, "Maneuvering of large tankers", Transactions of
SNAME 80, 1972, pp. 264-298.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.validation import InputError, finite, positive

MIN_DEPTH = 18.5
"""Shallowest water the model is defined in, m (``tanker.m`` refuses less; draught 18.46 m)."""

STATE_NAMES = ("u", "v", "r", "x", "y", "psi", "n")
"""State layout of :func:`tanker_rates`."""
I_U, I_V, I_R, I_X, I_Y, I_PSI, I_N = range(7)


@dataclass(frozen=True)
class Tanker:
    """Coefficients of the Van Berlekom & Goddard tanker (bis system) and the water depth.

    Parameters
    ----------
    depth : float
        Water depth ``h``, m (at least :data:`MIN_DEPTH`; 100 m is deep water for this ship).
    length, draught : float
        Length ``L`` and draught ``T``, m.
    max_angle, max_rate, time_constant : float
        The steering gear: rudder limit (rad), rate limit (rad/s), lag (s).
    max_shaft, shaft_time_constant : float
        Shaft speed limit (rev/s, 80 rpm) and the shaft's lag ``T_m`` (s).
    thrust_deduction, c_un, c_nn : float
        Thrust deduction ``t`` and the race-speed terms of ``c = sqrt(c_un u n + c_nn n^2)``.
    T_uu, T_un, T_nn : float
        Thrust ``g_T = T_uu u^2 / L + T_un u n + L T_nn |n| n``.
    m11, m22, m33 : float
        Deep-water inertias ``1 - X_udot``, ``1 - Y_vdot``, ``k_z^2 - N_rdot``.
    d11, d22, d33 : float
        ``1 + X_vr``, ``Y_ur - 1``, ``N_ur - x_G``.
    X_uu, X_vv, X_ccdd, X_ccbd : float
        Surge per ``u^2``, ``v^2``, ``|c| c delta^2``, ``|c| c beta delta``.
    X_udotz, X_uuz, X_vrz, X_vvzz : float
        Their shallow-water terms (``z``, ``u^2 z``, ``v r z``, ``v^2 z^2``).
    Y_T, Y_uv, Y_vv, Y_ccd, Y_ccbbd : float
        Sway per thrust, ``u v``, ``|v| v``, ``|c| c delta``, ``|c| c |beta| beta |delta|``.
    Y_vdotz, Y_urz, Y_uvz, Y_vvz, Y_ccbbdz : float
        Their shallow-water terms.
    N_T, N_uv, N_vr, N_ccd, N_ccbbd : float
        Yaw per thrust, ``u v``, ``|v| r``, ``|c| c delta``, ``|c| c |beta| beta |delta|``.
    N_rdotz, N_urz, N_uvz, N_vrz, N_ccbbdz : float
        Their shallow-water terms.
    """

    depth: float = 100.0
    length: float = 304.8
    draught: float = 18.46
    max_angle: float = math.radians(10.0)
    max_rate: float = math.radians(2.33)
    time_constant: float = 1.0
    max_shaft: float = 80.0 / 60.0
    shaft_time_constant: float = 50.0
    thrust_deduction: float = 0.22
    c_un: float = 0.605
    c_nn: float = 38.2
    T_uu: float = -0.00695
    T_un: float = -0.00063
    T_nn: float = 0.0000354
    m11: float = 1.050
    m22: float = 2.020
    m33: float = 0.1232
    d11: float = 2.020
    d22: float = -0.752
    d33: float = -0.231
    X_uu: float = -0.0377
    X_vv: float = 0.3
    X_ccdd: float = -0.093
    X_ccbd: float = 0.152
    X_udotz: float = -0.05
    X_uuz: float = -0.0061
    X_vrz: float = 0.387
    X_vvzz: float = 0.0125
    Y_T: float = 0.04
    Y_uv: float = -1.205
    Y_vv: float = -2.400
    Y_ccd: float = 0.208
    Y_ccbbd: float = -2.16
    Y_vdotz: float = -0.387
    Y_urz: float = 0.182
    Y_uvz: float = 0.0
    Y_vvz: float = -1.5
    Y_ccbbdz: float = -0.191
    N_T: float = -0.02
    N_uv: float = -0.451
    N_vr: float = -0.300
    N_ccd: float = -0.098
    N_ccbbd: float = 0.688
    N_rdotz: float = -0.0045
    N_urz: float = -0.047
    N_uvz: float = -0.241
    N_vrz: float = -0.120
    N_ccbbdz: float = 0.344

    def __post_init__(self):
        for name in ("depth", "length", "draught", "max_angle", "max_rate", "time_constant",
                     "max_shaft", "shaft_time_constant", "m11", "m22", "m33"):
            positive(f"tanker.{name}", getattr(self, name))
        for f in fields(self):
            finite(f"tanker.{f.name}", getattr(self, f.name))
        if self.depth < MIN_DEPTH:
            raise InputError(f"tanker.depth must be at least {MIN_DEPTH} m (tanker.m's limit, "
                             f"just beyond the draught), got {self.depth!r}")

    @property
    def depth_ratio(self) -> float:
        """``z = T / (h - T)``, the shallow-water parameter (0 in infinitely deep water)."""
        return self.draught / (self.depth - self.draught)

    def actuator(self) -> RudderActuator:
        """The source's steering gear: 10 deg, 2.33 deg/s, a 1 s lag."""
        return RudderActuator(max_angle=self.max_angle, max_rate=self.max_rate,
                              time_constant=self.time_constant)

    def initial_state(self, speed: float = 7.0, shaft: float = 1.0, psi0: float = 0.0,
                      batch: int | None = None) -> np.ndarray:
        """Straight running, heading ``psi0``.

        Parameters
        ----------
        speed : float, optional
            Surge speed, m/s (default 7, the MSS demonstration's).
        shaft : float, optional
            Shaft speed, rev/s (default 60 rpm).
        psi0 : float, optional
            Heading, rad.
        batch : int, optional
            Number of ships; None for one state.

        Returns
        -------
        ndarray, shape (7,) or (batch, 7)
        """
        x = np.zeros(7)
        x[I_U], x[I_N] = positive("speed", speed), positive("shaft", shaft)
        x[I_PSI] = finite("psi0", psi0)
        return x if batch is None else np.tile(x, (batch, 1))


TANKER = Tanker()
"""The Van Berlekom & Goddard tanker as published, in 100 m of water."""


def tanker_forces(u, v, r, n, delta, s: Tanker):
    """The bis-system surge and sway forces and yaw moment ``(g_X, g_Y, g_LN)``.

    Parameters
    ----------
    u, v, r : float or ndarray
        Surge (m/s, positive), sway (m/s), yaw rate (rad/s).
    n : float or ndarray
        Shaft speed, rev/s.
    delta : float or ndarray
        Rudder angle, rad (positive to port).
    s : Tanker
        Coefficients and depth.

    Returns
    -------
    tuple
        ``(g_X, g_Y, g_LN)``: surge and sway force per unit mass (m/s^2) and yaw moment per
        unit mass (m^2/s^2).
    """
    big_l, z, d = s.length, s.depth_ratio, delta
    y_uvz = -0.85 * (1 - 0.8 / z) if z >= 0.8 else s.Y_uvz  # the source's very shallow water
    beta = np.arctan(v / u)
    g_t = s.T_uu * u * u / big_l + s.T_un * u * n + big_l * s.T_nn * np.abs(n) * n
    c = np.sqrt(s.c_un * u * n + s.c_nn * n * n)
    cc = np.abs(c) * c
    bb = np.abs(beta) * beta * np.abs(d)
    g_x = (s.X_uu * u**2 + big_l * s.d11 * v * r + s.X_vv * v**2 + s.X_ccdd * cc * d**2
           + s.X_ccbd * cc * beta * d + big_l * g_t * (1 - s.thrust_deduction)
           + s.X_uuz * u**2 * z + big_l * s.X_vrz * v * r * z + s.X_vvzz * v**2 * z**2
           ) / big_l
    g_y = (s.Y_uv * u * v + s.Y_vv * np.abs(v) * v + s.Y_ccd * cc * d + big_l * s.d22 * u * r
           + s.Y_ccbbd * cc * bb + s.Y_T * g_t * big_l + big_l * s.Y_urz * u * r * z
           + y_uvz * u * v * z + s.Y_vvz * np.abs(v) * v * z + s.Y_ccbbdz * cc * bb * z
           ) / big_l
    g_ln = (s.N_uv * u * v + big_l * s.N_vr * np.abs(v) * r + s.N_ccd * cc * d
            + big_l * s.d33 * u * r + s.N_ccbbd * cc * bb + big_l * s.N_T * g_t
            + big_l * s.N_urz * u * r * z + s.N_uvz * u * v * z
            + big_l * s.N_vrz * np.abs(v) * r * z + s.N_ccbbdz * cc * bb * z)
    return g_x, g_y, g_ln


def tanker_rates(t, x, u, params: Tanker = TANKER):
    """State derivative of the tanker, ``f(t, x, u, params)``.

    Parameters
    ----------
    t : float
        Time, s (unused: the model is time invariant).
    x : ndarray, shape (..., 7)
        ``[u, v, r, x, y, psi, n]`` (see :data:`STATE_NAMES`; surge positive, the shaft
        speed ``n`` in rev/s).
    u : ndarray, shape (..., 2)
        ``[delta, n_c]``: the applied rudder angle (rad, positive to port) and the shaft
        speed ordered (rev/s, clipped to ``max_shaft``).
    params : Tanker
        Coefficients and water depth.

    Returns
    -------
    ndarray, shape (..., 7)
    """
    if not isinstance(params, Tanker):
        raise InputError(f"params must be a Tanker, got {params!r}")
    s = params
    x = np.asarray(x, dtype=float)
    u_in = np.asarray(u, dtype=float)
    if u_in.shape[-1:] != (2,):
        raise InputError(f"u must end in 2 entries ([delta, n_c]), got {u_in.shape}")
    delta, n_c = u_in[..., 0], u_in[..., 1]
    uu, v, r, psi, n = x[..., I_U], x[..., I_V], x[..., I_R], x[..., I_PSI], x[..., I_N]
    if np.any(uu <= 0.0):  # as tanker.m refuses it: the drift angle is atan(v / u)
        raise InputError("tanker surge speed u must be positive")
    g_x, g_y, g_ln = tanker_forces(uu, v, r, n, delta, s)
    z = s.depth_ratio
    u_dot = g_x / (s.m11 - s.X_udotz * z)
    v_dot = g_y / (s.m22 - s.Y_vdotz * z)
    r_dot = g_ln / (s.length**2 * (s.m33 - s.N_rdotz * z))
    n_dot = (np.clip(n_c, -s.max_shaft, s.max_shaft) - n) / s.shaft_time_constant
    c, sn = np.cos(psi), np.sin(psi)
    out = (u_dot, v_dot, r_dot, uu * c - v * sn, uu * sn + v * c, r, n_dot)
    return np.stack(np.broadcast_arrays(*out), axis=-1)


__all__ = ["I_N", "I_PSI", "I_R", "I_U", "I_V", "I_X", "I_Y", "MIN_DEPTH", "STATE_NAMES", "TANKER",
           "Tanker",
           "tanker_forces", "tanker_rates"]
