"""Surge-sway-roll-yaw "truth model" of the naval vessel (after MSS ``navalvessel.m``).

A fuller plant than eq 9 to test the autopilots against: the controllers are
designed on the 1-DOF model and see only heading and yaw rate, while this model
adds sway, roll and surge with their couplings (Blanke & Christensen 1993, as
modified by Perez 2005 and published in the Marine Systems Simulator)::

    M nu' = F_hyd(nu, phi) + F_rb(nu) + F_rudder(delta, u) + F_waves(t) + T
    phi' = p,   psi' = r cos(phi),   x' = u cos psi - v sin psi,   y' = u sin psi + v cos psi

with ``nu = [u, v, p, r]``, the 4x4 mass matrix ``M = M_RB + M_A`` of a body frame
with the CG at ``(xG, 0, zG)``, the rigid-body centripetal terms
``X = m (v r + xG r^2 - zG p r)``, ``Y = -m u r``, ``K = m zG u r``,
``N = -m xG u r``, and the hydrodynamic terms of the coefficient table in
``NOTES.md`` (``Y_phi|uv|`` is written ``Y_phi_uv`` and so on). Roll restoring is the
source's: the hydrostatic ``-rho g V GM phi`` plus the cubic ``K_phi3 phi^3``.
(``navalvessel.m`` also defines a linear heel term ``Kb = 0.776 m g`` that its roll equation
never uses; adding it, as this model once did, cut the linear stiffness from ``-1.1 m g`` to
``-0.324 m g`` and stretched the roll period from 5.6 s to 10.4 s.)

Natural roll period (small-angle free decay at zero speed, where every sway and yaw force
is quadratic and the linearised roll equation is ``p' = (M^-1)_pp (K_p p - rho g V GM
phi)``, sway and yaw following through the mass matrix)::

    T_n = 2 pi sqrt(I_eff / (rho g V GM)),   I_eff = 1 / (M^-1)_pp = 3.07e6 kg m^2

gives 5.57 s (5.59 s damped by ``K_p``: damping ratio 0.072); the roll inertia plus added
inertia alone, ``Ixx - K_pdot = 3.15e6 kg m^2``, gives 5.64 s
(:attr:`FourDofVessel.natural_roll_period`). At 8 m/s the speed-dependent roll terms
stiffen and damp it a little more (``docs/physics.md``).

Modelling choices, stated because the source does not fix them:

* constant propeller thrust ``T = -X_u|u| U0^2`` that holds the nominal speed
  ``U0`` in straight running, so the ship slows down in a turn;
* rudder lift from the actual surge speed (``u|u|``), acting in sway, in yaw with
  the arm of :class:`~coursekeeper.ship.vessel.Vessel` and in roll with the lever
  ``rudder_z`` (depth of the rudders' centre of effort below the origin, 1.5 m:
  an assumption);
* ``psi' = r cos(phi)`` (Euler-angle kinematics for small pitch; ``navalvessel.m``
  integrates ``psi' = r``, which no other state feels);
* the heel-induced yaw term ``N_phi_uv phi |u v|`` as its name says; ``navalvessel.m``
  codes it ``phi |u phi|``, which reads as a slip of the pen: the same coefficient name
  in sway and roll (``Ybauv``, ``Kbauv``, commented ``Y_{phi |v u|}``) is coded
  ``phi |u v|`` there. :meth:`FourDofVessel.with_source_yaw_heel_coding` gives the model
  as the source codes it (the coefficient on ``phi |u phi|``, field ``N_phi_uphi``), which
  reproduces ``navalvessel.m`` to rounding; the model as named differs from it by 3.6 % RMS
  in yaw rate in the reference test (``docs/physics.md``).

The model was checked against ``navalvessel.m`` run in GNU Octave under the same external
forces (``tools/octave/navalvessel_reference.m``; the test data
``tests/ship/data/navalvessel_octave.json``).

State order, batch first: ``[u, v, p, r, phi, psi, x, y]``.

The model is pure: its rates (:func:`truth_rates`, :func:`four_dof_rhs`) take time,
state, rudder and wave forces explicitly. The closed loop that runs it under an
autopilot is :mod:`coursekeeper.engine.truth_loop`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from coursekeeper.numerics.elementary import cos, sin
from coursekeeper.numerics.jit import kernel, maximum, minimum
from coursekeeper.ship.vessel import NAVAL_VESSEL, Vessel
from coursekeeper.validation import InputError, finite, positive

STATE_NAMES = ("u", "v", "p", "r", "phi", "psi", "x", "y")
I_U, I_V, I_P, I_R, I_PHI, I_PSI, I_X, I_Y = range(8)

TRUTH_PARAMS = (
    "m", "xg", "zg", "thrust", "X_uu", "X_vr",  # kg, m, m, N, surge terms (X_vr = m X_vr/m)
    "Y_uv", "Y_ur", "Y_vv", "Y_vr", "Y_rv", "Y_phi_uv", "Y_phi_ur", "Y_phi_uu",
    "K_uv", "K_ur", "K_vv", "K_vr", "K_rv", "K_rr", "K_phi_uv", "K_phi_ur", "K_phi_uu",
    "K_up", "K_pp", "K_p", "K_phi", "K_phi3",  # K_phi: restoring -rho g V GM, N m/rad
    "N_uv", "N_ur", "N_rr", "N_rv", "N_vv", "N_phi_uv", "N_phi_ur", "N_phi_uu", "N_phi_uphi",
    "lift", "stall", "rudder_z", "arm",  # 0.5 rho A C_L' (N s^2/m^2/rad), rad, m, m
    *(f"m_inv{i}{j}" for i in range(4) for j in range(4)),  # inverse mass matrix
)
"""Layout of :meth:`FourDofVessel.kernel_params`, the flat form the kernels read."""
(T_M, T_XG, T_ZG, T_THRUST, T_X_UU, T_X_VR,
 T_Y_UV, T_Y_UR, T_Y_VV, T_Y_VR, T_Y_RV, T_Y_PHI_UV, T_Y_PHI_UR, T_Y_PHI_UU,
 T_K_UV, T_K_UR, T_K_VV, T_K_VR, T_K_RV, T_K_RR, T_K_PHI_UV, T_K_PHI_UR, T_K_PHI_UU,
 T_K_UP, T_K_PP, T_K_P, T_K_PHI, T_K_PHI3,
 T_N_UV, T_N_UR, T_N_RR, T_N_RV, T_N_VV, T_N_PHI_UV, T_N_PHI_UR, T_N_PHI_UU, T_N_PHI_UPHI,
 T_LIFT, T_STALL, T_RUDDER_Z, T_ARM, T_MINV) = range(len(TRUTH_PARAMS) - 15)
N_TRUTH_PARAMS = len(TRUTH_PARAMS)


@dataclass(frozen=True)
class FourDofVessel:
    """Coefficients of the surge-sway-roll-yaw model (SI; see ``NOTES.md``).

    The sway-yaw derivatives, mass, ``Izz``, ``xG``, rudder and speed come from
    ``vessel``; the rest are the surge, roll and coupling terms of the same source
    (MSS ``navalvessel.m``, Perez 2005), dimensional, in the body frame (x forward,
    y starboard, z down). Each force term multiplies the product its name lists
    (``Y_phi_uv`` multiplies ``phi |u v|``, ``K_up`` multiplies ``|u| p``, ...; see
    :func:`truth_rates`).

    Parameters
    ----------
    vessel : Vessel
        The 1-DOF data set: speed, mass, ``Izz``, ``xG``, sway-yaw derivatives, rudders.
    ixx : float
        Roll moment of inertia, kg m^2.
    gm : float
        Transverse metacentric height, m.
    vcg : float
        Height of the centre of gravity above the keel, m.
    rudder_z : float
        Depth of the rudder force's point of action below the waterline (z down), m;
        its roll lever.
    X_udot : float
        Surge added-mass derivative, kg.
    X_uu : float
        Surge resistance ``X_uu u |u|``, kg/m.
    X_vr_per_mass : float
        Sway-yaw surge term ``X_vr v r`` as a fraction of the mass, dimensionless.
    Y_pdot : float
        Sway force per roll acceleration, kg m.
    Y_phi_uv, Y_phi_uu : float
        Heel-induced sway force per ``phi |u v|`` and ``phi u^2``, kg/m.
    Y_phi_ur : float
        Heel-induced sway force per ``phi |u r|``, kg.
    K_vdot : float
        Roll moment per sway acceleration, kg m.
    K_pdot, K_rdot : float
        Roll added inertia and roll moment per yaw acceleration, kg m^2.
    K_uv, K_vv, K_phi_uv, K_phi_uu : float
        Roll moment per ``|u| v``, ``v |v|``, ``phi |u v|``, ``phi u^2``, kg.
    K_ur, K_vr, K_rv, K_phi_ur, K_up : float
        Roll moment per ``u r``, ``v |r|``, ``r |v|``, ``phi |u r|``, ``|u| p``, kg m.
    K_rr, K_pp : float
        Roll moment per ``r |r|`` and ``p |p|``, kg m^2.
    K_p : float
        Linear roll damping, N m s (kg m^2/s).
    K_phi3_per_mg : float
        Cubic roll restoring per ``phi^3``, divided by the weight ``m g``, m. The linear
        restoring is the hydrostatic ``-rho g V GM phi`` alone (from ``gm``), as in the
        source's roll equation.
    N_pdot : float
        Yaw moment per roll acceleration, kg m^2.
    N_phi_uv, N_phi_uu : float
        Heel-induced yaw moment per ``phi |u v|`` and ``phi u |u|``, kg.
    N_phi_ur : float
        Heel-induced yaw moment per ``phi u |r|``, kg m.
    N_phi_uphi : float
        Heel-induced yaw moment per ``phi |u phi|``, kg m/s: zero here, the source's coding
        of ``N_phi_uv`` (:meth:`with_source_yaw_heel_coding`).
    """

    vessel: Vessel = field(default_factory=lambda: NAVAL_VESSEL)
    ixx: float = 2.3763e6
    gm: float = 1.1
    vcg: float = 3.36
    rudder_z: float = 1.5
    X_udot: float = -17400.0
    X_uu: float = -1960.0
    X_vr_per_mass: float = 0.33
    Y_pdot: float = -296000.0
    Y_phi_uv: float = 10800.0
    Y_phi_ur: float = 251000.0
    Y_phi_uu: float = -74.0
    K_vdot: float = 296000.0
    K_pdot: float = -774000.0
    K_rdot: float = 0.0
    K_uv: float = 9260.0
    K_ur: float = -102000.0
    K_vv: float = 29300.0
    K_rr: float = 0.0
    K_vr: float = 621000.0
    K_rv: float = 142000.0
    K_phi_uv: float = -8400.0
    K_phi_ur: float = -196000.0
    K_phi_uu: float = -1180.0
    K_up: float = -15500.0
    K_pp: float = -416000.0
    K_p: float = -500000.0
    K_phi3_per_mg: float = -0.325
    N_pdot: float = 0.0
    N_phi_uv: float = -214000.0
    N_phi_ur: float = -4.98e6
    N_phi_uu: float = -8000.0
    N_phi_uphi: float = 0.0

    def __post_init__(self):
        if not isinstance(self.vessel, Vessel):
            raise InputError(f"truth.vessel must be a Vessel, got {self.vessel!r}")
        for name in ("ixx", "gm", "vcg", "rudder_z"):
            positive(f"truth.{name}", getattr(self, name))
        for name, value in self.__dict__.items():
            if name[:2] in ("X_", "Y_", "K_", "N_"):
                finite(f"truth.{name}", value)
        if np.linalg.cond(self.mass_matrix) > 1e12:
            raise InputError("truth mass matrix is singular; check ixx and the added masses")

    def with_source_yaw_heel_coding(self) -> FourDofVessel:
        """This model with the yaw heel term as ``navalvessel.m`` codes it.

        Returns
        -------
        FourDofVessel
            A copy whose ``N_phi_uv`` (on ``phi |u v|``) is moved to ``N_phi_uphi`` (on
            ``phi |u phi|``, the source's ``Nbauv*b*abs(u*b)``); every other coefficient
            kept. It matches the source run in GNU Octave to rounding
            (``tests/ship/test_truth_reference.py``).
        """
        return replace(self, N_phi_uv=0.0, N_phi_uphi=self.N_phi_uphi + self.N_phi_uv)

    @property
    def zg(self) -> float:
        """Vertical CG in the body frame (z down, origin at the waterline), m."""
        return -(self.vcg - self.vessel.draught)

    @property
    def mass_matrix(self) -> np.ndarray:
        """``M = M_RB + M_A`` for ``[u, v, p, r]``, SI."""
        v, m, zg = self.vessel, self.vessel.mass, self.zg
        return np.array([
            [m - self.X_udot, 0.0, 0.0, 0.0],
            [0.0, m - v.Y_vdot, -m * zg - self.Y_pdot, m * v.xg - v.Y_rdot],
            [0.0, -m * zg - self.K_vdot, self.ixx - self.K_pdot, -self.K_rdot],
            [0.0, m * v.xg - v.N_vdot, -self.N_pdot, v.izz - v.N_rdot],
        ])

    @property
    def roll_stiffness(self) -> float:
        """Linear roll restoring ``rho g V GM``, N m/rad (the moment is ``-rho g V GM phi``)."""
        ves = self.vessel
        return ves.rho * ves.g * ves.displacement * self.gm

    @property
    def natural_roll_period(self) -> float:
        """Undamped natural roll period ``2 pi sqrt((Ixx - K_pdot) / (rho g V GM))``, s.

        The roll inertia plus added inertia over the linear restoring: 5.64 s for the
        naval vessel. The model's own small-angle free decay at zero speed is a little
        quicker, 5.57 s undamped, because sway and yaw move with roll through the mass
        matrix (inertia ``1 / (M^-1)_pp`` instead of ``Ixx - K_pdot``; see the module
        docstring).
        """
        return float(2.0 * np.pi * np.sqrt((self.ixx - self.K_pdot) / self.roll_stiffness))

    @property
    def thrust(self) -> float:
        """Constant thrust that holds the nominal speed in straight running, N."""
        return -self.X_uu * self.vessel.speed**2

    @cached_property
    def params(self) -> np.ndarray:
        """The coefficients as a flat :data:`TRUTH_PARAMS` vector (read-only, SI)."""
        ves, m = self.vessel, self.vessel.mass
        mg = m * ves.g
        rudder = ves.rudder
        values = {
            "m": m, "xg": ves.xg, "zg": self.zg, "thrust": self.thrust, "X_uu": self.X_uu,
            "X_vr": self.X_vr_per_mass * m,
            "Y_uv": ves.Y_uv, "Y_ur": ves.Y_ur, "Y_vv": ves.Y_vv, "Y_vr": ves.Y_vr,
            "Y_rv": ves.Y_rv, "N_uv": ves.N_uv, "N_ur": ves.N_ur, "N_rr": ves.N_rr,
            "N_rv": ves.N_rv, "N_vv": ves.N_vv,
            "K_phi": -self.roll_stiffness, "K_phi3": self.K_phi3_per_mg * mg,
            "lift": 0.5 * ves.rho * rudder.total_area * rudder.lift_slope,
            "stall": rudder.stall_angle if rudder.stall else np.inf,
            "rudder_z": self.rudder_z, "arm": ves.arm,
        }
        for name in TRUTH_PARAMS:
            if name not in values and not name.startswith("m_inv"):
                values[name] = getattr(self, name)
        q = np.array([values.get(name, 0.0) for name in TRUTH_PARAMS])
        q[T_MINV:] = np.linalg.inv(self.mass_matrix).ravel()
        q.setflags(write=False)
        return q

    def kernel_params(self) -> np.ndarray:
        """The coefficients as a flat :data:`TRUTH_PARAMS` vector (see :attr:`params`)."""
        return self.params


@kernel
def truth_rates(uu, v, p, r, phi, psi, delta, y_w, k_w, n_w, q):
    """Rates of the truth model from flat coefficients (kernel).

    Parameters
    ----------
    uu, v, p, r : float or ndarray
        Surge (m/s), sway (m/s), roll rate (rad/s), yaw rate (rad/s).
    phi, psi : float or ndarray
        Roll and heading, rad.
    delta : float or ndarray
        Applied rudder angle, rad.
    y_w, k_w, n_w : float or ndarray
        Wave sway force (N), roll moment and yaw moment (N m).
    q : indexable
        :data:`TRUTH_PARAMS` vector.

    Returns
    -------
    tuple
        ``(u', v', p', r', phi', psi', x', y')``.
    """
    au, av, ar, ap = np.abs(uu), np.abs(v), np.abs(r), np.abs(p)
    auv, aur, u2 = np.abs(uu * v), np.abs(uu * r), uu * uu
    m, xg, zg = q[T_M], q[T_XG], q[T_ZG]
    # rudder lift at the actual surge speed (eqs 6-7 generalised), optional stall plateau
    y_rud = q[T_LIFT] * minimum(maximum(delta, -q[T_STALL]), q[T_STALL]) * uu * au
    x_h = q[T_X_UU] * uu * au + q[T_X_VR] * v * r + q[T_THRUST]
    y_h = (q[T_Y_UV] * au * v + q[T_Y_UR] * uu * r + q[T_Y_VV] * v * av + q[T_Y_VR] * v * ar
           + q[T_Y_RV] * r * av + q[T_Y_PHI_UV] * phi * auv + q[T_Y_PHI_UR] * phi * aur
           + q[T_Y_PHI_UU] * phi * u2)
    k_h = (q[T_K_UV] * au * v + q[T_K_UR] * uu * r + q[T_K_VV] * v * av + q[T_K_VR] * v * ar
           + q[T_K_RV] * r * av + q[T_K_RR] * r * ar + q[T_K_PHI_UV] * phi * auv
           + q[T_K_PHI_UR] * phi * aur + q[T_K_PHI_UU] * phi * u2 + q[T_K_UP] * au * p
           + q[T_K_PP] * p * ap + q[T_K_P] * p + q[T_K_PHI] * phi
           + q[T_K_PHI3] * phi * phi * phi)
    n_h = (q[T_N_UV] * au * v + q[T_N_UR] * au * r + q[T_N_RR] * r * ar + q[T_N_RV] * r * av
           + q[T_N_VV] * v * av + q[T_N_PHI_UV] * phi * auv + q[T_N_PHI_UR] * phi * uu * ar
           + q[T_N_PHI_UU] * phi * uu * au + q[T_N_PHI_UPHI] * phi * np.abs(uu * phi))
    # hydrodynamics + rigid-body centripetal terms + rudder + waves, then M^-1
    f_x = x_h + m * (v * r + xg * r * r - zg * p * r)
    f_y = y_h - m * uu * r + y_rud + y_w
    f_k = k_h + m * zg * uu * r - q[T_RUDDER_Z] * y_rud + k_w
    f_n = n_h - m * xg * uu * r - q[T_ARM] * y_rud + n_w
    i = T_MINV
    u_dot = q[i] * f_x + q[i + 1] * f_y + q[i + 2] * f_k + q[i + 3] * f_n
    v_dot = q[i + 4] * f_x + q[i + 5] * f_y + q[i + 6] * f_k + q[i + 7] * f_n
    p_dot = q[i + 8] * f_x + q[i + 9] * f_y + q[i + 10] * f_k + q[i + 11] * f_n
    r_dot = q[i + 12] * f_x + q[i + 13] * f_y + q[i + 14] * f_k + q[i + 15] * f_n
    c, s = cos(psi), sin(psi)  # numpy's; inline arithmetic when compiled (vectorises)
    return u_dot, v_dot, p_dot, r_dot, p, r * cos(phi), uu * c - v * s, uu * s + v * c


def four_dof_rhs(t, x, u, model: FourDofVessel, params=None):
    """State derivative of the truth model, ``f(t, x, u, params)``.

    Parameters
    ----------
    t : float
        Time, s (unused: the model is time invariant).
    x : ndarray, shape (..., 8)
        ``[u, v, p, r, phi, psi, x, y]`` in m/s, m/s, rad/s, rad/s, rad, rad, m, m.
    u : ndarray, shape (..., 4)
        ``[delta, Y_wave, K_wave, N_wave]``: applied rudder angle, rad, and wave
        sway force (N), roll moment (N m) and yaw moment (N m).
    model : FourDofVessel
        Coefficients.
    params : ndarray, optional
        ``model.kernel_params()`` (the default), or another :data:`TRUTH_PARAMS` vector.

    Returns
    -------
    ndarray, shape (..., 8)
    """
    x = np.asarray(x, dtype=float)
    u_in = np.asarray(u, dtype=float)
    q = model.kernel_params() if params is None else params
    rates = truth_rates(*(x[..., i] for i in range(6)), *(u_in[..., i] for i in range(4)), q)
    return np.stack(np.broadcast_arrays(*rates), axis=-1)


def initial_state(model: FourDofVessel, psi0: float = 0.0, batch: int | None = None):
    """Straight running at the nominal speed, heading ``psi0`` (rad).

    Parameters
    ----------
    model : FourDofVessel
        The truth model (its vessel's speed, m/s, is the initial surge).
    psi0 : float, optional
        Initial heading, rad (default 0).
    batch : int, optional
        Number of ships; None for a single state.

    Returns
    -------
    ndarray, shape (8,) or (batch, 8)
        ``[u, v, p, r, phi, psi, x, y]`` (SI, see :func:`four_dof_rhs`).
    """
    x = np.zeros(8)
    x[I_U], x[I_PSI] = model.vessel.speed, psi0
    return x if batch is None else np.tile(x, (batch, 1))


__all__ = ["I_P", "I_PHI", "I_PSI", "I_R", "I_U", "I_V", "I_X", "I_Y", "N_TRUTH_PARAMS",
           "STATE_NAMES", "TRUTH_PARAMS", "T_ARM", "T_K_P", "T_K_PHI", "T_K_PHI3", "T_K_PHI_UR",
           "T_K_PHI_UU", "T_K_PHI_UV", "T_K_PP", "T_K_RR", "T_K_RV", "T_K_UP", "T_K_UR", "T_K_UV",
           "T_K_VR", "T_K_VV", "T_LIFT", "T_M", "T_MINV", "T_N_PHI_UPHI", "T_N_PHI_UR",
           "T_N_PHI_UU", "T_N_PHI_UV",
           "T_N_RR", "T_N_RV", "T_N_UR", "T_N_UV", "T_N_VV", "T_RUDDER_Z", "T_STALL", "T_THRUST",
           "T_XG", "T_X_UU", "T_X_VR", "T_Y_PHI_UR", "T_Y_PHI_UU", "T_Y_PHI_UV", "T_Y_RV", "T_Y_UR",
           "T_Y_UV", "T_Y_VR", "T_Y_VV", "T_ZG", "FourDofVessel", "four_dof_rhs", "initial_state",
           "truth_rates"]
