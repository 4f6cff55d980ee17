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
``NOTES.md`` (``Y_phi|uv|`` is written ``Y_phi_uv`` and so on). Roll restoring is
``-rho g V GM phi`` plus the table's ``K_phi phi + K_phi3 phi^3``.

Modelling choices, stated because the source does not fix them:

* constant propeller thrust ``T = -X_u|u| U0^2`` that holds the nominal speed
  ``U0`` in straight running, so the ship slows down in a turn;
* rudder lift from the actual surge speed (``u|u|``), acting in sway, in yaw with
  the arm of :class:`~coursekeeper.ship.vessel.Vessel` and in roll with the lever
  ``rudder_z`` (depth of the rudders' centre of effort below the origin, 1.5 m:
  an assumption);
* ``psi' = r cos(phi)`` (for small pitch), as in MSS.

State order, batch first: ``[u, v, p, r, phi, psi, x, y]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from coursekeeper.autopilots.base import KIND_ASMC_NDO, KIND_NDO, N_CONTROL_PARAMS
from coursekeeper.engine.closed_loop import (
    RESYNC_EVERY,
    WAVE_ROWS,
    controller_command,
    controller_derivative,
    controller_project,
    machinery_rates,
    metric_accumulate,
    metric_finish,
    wave_table_advance,
    wave_table_init,
    wave_table_start,
)
from coursekeeper.engine.metrics import N_ACC, StepSamples, metrics_from_accumulators
from coursekeeper.numerics import jit as _jit
from coursekeeper.numerics.jit import kernel, maximum, minimum
from coursekeeper.ship.vessel import NAVAL_VESSEL, Vessel
from coursekeeper.validation import InputError, finite, one_of, positive

STATE_NAMES = ("u", "v", "p", "r", "phi", "psi", "x", "y")
I_U, I_V, I_P, I_R, I_PHI, I_PSI, I_X, I_Y = range(8)

TRUTH_PARAMS = (
    "m", "xg", "zg", "thrust", "X_uu", "X_vr",  # kg, m, m, N, surge terms (X_vr = m X_vr/m)
    "Y_uv", "Y_ur", "Y_vv", "Y_vr", "Y_rv", "Y_phi_uv", "Y_phi_ur", "Y_phi_uu",
    "K_uv", "K_ur", "K_vv", "K_vr", "K_rv", "K_rr", "K_phi_uv", "K_phi_ur", "K_phi_uu",
    "K_up", "K_pp", "K_p", "K_phi", "K_phi3",  # K_phi: table term and restoring, N m/rad
    "N_uv", "N_ur", "N_rr", "N_rv", "N_vv", "N_phi_uv", "N_phi_ur", "N_phi_uu",
    "lift", "stall", "rudder_z", "arm",  # 0.5 rho A C_L' (N s^2/m^2/rad), rad, m, m
    *(f"m_inv{i}{j}" for i in range(4) for j in range(4)),  # inverse mass matrix
)
"""Layout of :meth:`FourDofVessel.kernel_params`, the flat form the kernels read."""
(T_M, T_XG, T_ZG, T_THRUST, T_X_UU, T_X_VR,
 T_Y_UV, T_Y_UR, T_Y_VV, T_Y_VR, T_Y_RV, T_Y_PHI_UV, T_Y_PHI_UR, T_Y_PHI_UU,
 T_K_UV, T_K_UR, T_K_VV, T_K_VR, T_K_RV, T_K_RR, T_K_PHI_UV, T_K_PHI_UR, T_K_PHI_UU,
 T_K_UP, T_K_PP, T_K_P, T_K_PHI, T_K_PHI3,
 T_N_UV, T_N_UR, T_N_RR, T_N_RV, T_N_VV, T_N_PHI_UV, T_N_PHI_UR, T_N_PHI_UU,
 T_LIFT, T_STALL, T_RUDDER_Z, T_ARM, T_MINV) = range(len(TRUTH_PARAMS) - 15)
N_TRUTH_PARAMS = len(TRUTH_PARAMS)


@dataclass(frozen=True)
class FourDofVessel:
    """Coefficients of the surge-sway-roll-yaw model (SI; see ``NOTES.md``).

    The sway-yaw derivatives, mass, ``Izz``, ``xG``, rudder and speed come from
    ``vessel``; the rest are the surge, roll and coupling terms of the same source.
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
    K_phi_per_mg: float = 0.776
    K_phi3_per_mg: float = -0.325
    N_pdot: float = 0.0
    N_phi_uv: float = -214000.0
    N_phi_ur: float = -4.98e6
    N_phi_uu: float = -8000.0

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
            "K_phi": self.K_phi_per_mg * mg - mg * self.gm, "K_phi3": self.K_phi3_per_mg * mg,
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
           + q[T_N_PHI_UU] * phi * uu * au)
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
    c, s = np.cos(psi), np.sin(psi)
    return u_dot, v_dot, p_dot, r_dot, p, r * np.cos(phi), uu * c - v * s, uu * s + v * c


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
    """Straight running at the nominal speed, heading ``psi0`` (rad)."""
    x = np.zeros(8)
    x[I_U], x[I_PSI] = model.vessel.speed, psi0
    return x if batch is None else np.tile(x, (batch, 1))


# --- the compiled closed loop (source in plain Python; built lazily by _compiled()) --------
N_LOOP_STATE = 11
"""State of the compiled loop: the 8 truth states, the rudder machinery, two controller states."""


@kernel
def _loop_rates(kind, p, q, act, y, y_w, k_w, n_w, psi_d):
    """Rates of the closed loop on the truth model (11 states), then the applied rudder."""
    r, psi, delta, x0, x1 = y[I_R], y[I_PSI], y[8], y[9], y[10]
    cmd = controller_command(kind, p, x0, x1, r, psi, psi_d)
    applied, delta_dot = machinery_rates(delta, cmd, act)
    rates = truth_rates(y[I_U], y[I_V], y[I_P], r, y[I_PHI], psi, applied, y_w, k_w, n_w, q)
    dx0, dx1 = controller_derivative(kind, p, x0, x1, r, psi, psi_d, applied)
    return rates + (delta_dot, dx0, dx1, applied)


@kernel
def _shift11(y, k, c):
    """``y + c k`` for the 11 loop states."""
    return (y[0] + c * k[0], y[1] + c * k[1], y[2] + c * k[2], y[3] + c * k[3],
            y[4] + c * k[4], y[5] + c * k[5], y[6] + c * k[6], y[7] + c * k[7],
            y[8] + c * k[8], y[9] + c * k[9], y[10] + c * k[10])


@kernel
def _rk4_11(y, k1, k2, k3, k4, w):
    """``y + w (k1 + 2 k2 + 2 k3 + k4)`` for the 11 loop states."""
    return (y[0] + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            y[1] + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            y[2] + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            y[3] + w * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
            y[4] + w * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4]),
            y[5] + w * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5]),
            y[6] + w * (k1[6] + 2.0 * k2[6] + 2.0 * k3[6] + k4[6]),
            y[7] + w * (k1[7] + 2.0 * k2[7] + 2.0 * k3[7] + k4[7]),
            y[8] + w * (k1[8] + 2.0 * k2[8] + 2.0 * k3[8] + k4[8]),
            y[9] + w * (k1[9] + 2.0 * k2[9] + 2.0 * k3[9] + k4[9]),
            y[10] + w * (k1[10] + 2.0 * k2[10] + 2.0 * k3[10] + k4[10]))


def _to_tuple(row, n):  # replaced by numba's to_fixed_tuple when compiling
    return tuple(row[:n])


def _truth_loop(kind, p_row, q_row, act_row, omega_e, cos_amp, sin_amp, phase, y0, psi_d, dt,
                n_steps, every, resync, out_y, out_d, out_psi, trace, acc):
    """Fixed-step RK4 of an autopilot kind on the truth model (compiled, one ship).

    ``omega_e ... phase`` are ``(3, n)`` arrays: the sway, roll and yaw wave loads,
    advanced by the phase recurrence of :mod:`coursekeeper.engine.closed_loop`. The state
    ``y0`` is the 11 loop states; ``out_y`` (n_t, 11) and ``out_d`` (n_t,) receive
    the states and the wave yaw moment every ``every`` steps; ``acc`` (N_ACC,) the
    metric sums over every step (:data:`~coursekeeper.engine.metrics.ACCUMULATORS`, the
    kernels of the batch engine) and, with ``trace``, ``out_psi`` (n_steps + 1,) the
    heading of every step.
    """
    n = omega_e.shape[1]
    p = _to_tuple(p_row, N_CONTROL_PARAMS)
    q = _to_tuple(q_row, N_TRUTH_PARAMS)
    act = _to_tuple(act_row, 4)
    h = 0.5 * dt
    w = dt / 6.0
    waves = np.zeros((3, WAVE_ROWS, n))  # sway, roll, yaw
    f0 = np.zeros(3)
    fh = np.zeros(3)
    f1 = np.zeros(3)
    for c in range(3):
        f0[c] = wave_table_init(waves[c], omega_e[c], cos_amp[c], sin_amp[c], phase[c], dt)
    y = _to_tuple(y0, N_LOOP_STATE)
    for c in range(N_LOOP_STATE):
        out_y[0, c] = y[c]
    out_d[0] = f0[2]
    if trace:
        out_psi[0] = y[I_PSI]
    max_angle = act[0]
    sums = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    prev = 0.0
    for k in range(n_steps):
        for c in range(3):
            fh[c], f1[c] = wave_table_advance(waves[c])
        k1 = _loop_rates(kind, p, q, act, y, f0[0], f0[1], f0[2], psi_d)
        sums = metric_accumulate(kind, p, (y[I_R], y[I_PSI], y[8], y[9], y[10]), k1[11], f0[2],
                                 psi_d, prev, sums, k == 0, max_angle)
        prev = k1[11]
        k2 = _loop_rates(kind, p, q, act, _shift11(y, k1, h), fh[0], fh[1], fh[2], psi_d)
        k3 = _loop_rates(kind, p, q, act, _shift11(y, k2, h), fh[0], fh[1], fh[2], psi_d)
        k4 = _loop_rates(kind, p, q, act, _shift11(y, k3, dt), f1[0], f1[1], f1[2], psi_d)
        y = _rk4_11(y, k1, k2, k3, k4, w)
        x0, x1 = controller_project(kind, p, y[9], y[10])
        y = (y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], y[8], x0, x1)
        if (k + 1) % resync == 0:
            for c in range(3):
                f1[c] = wave_table_start(waves[c], omega_e[c], cos_amp[c], sin_amp[c],
                                         phase[c], (k + 1) * dt)
        for c in range(3):
            f0[c] = f1[c]
        if (k + 1) % every == 0:
            m = (k + 1) // every
            for c in range(N_LOOP_STATE):
                out_y[m, c] = y[c]
            out_d[m] = f0[2]
        if trace:
            out_psi[k + 1] = y[I_PSI]
    metric_finish(kind, p, act, (y[I_R], y[I_PSI], y[8], y[9], y[10]), f0[2], psi_d, prev, sums,
                  max_angle, acc)


_COMPILED: dict = {}


def _compiled(kind: int):
    """The compiled :func:`_truth_loop` for one controller kind (cached on disk)."""
    if kind not in _COMPILED:
        numba = _jit.import_numba()
        from numba.np.unsafe.ndarray import to_fixed_tuple

        globals()["_to_tuple"] = to_fixed_tuple
        if "dispatcher" not in _COMPILED:
            _COMPILED["dispatcher"] = _jit.njit(_truth_loop, fastmath={"contract"})
        f1, f2, i64 = numba.float64[::1], numba.float64[:, ::1], numba.int64
        sig = (numba.types.literal(int(kind)), f1, f1, f1, f2, f2, f2, f2, f1, numba.float64,
               numba.float64, i64, i64, i64, f2, f1, f1, numba.boolean, f1)
        with _jit.inline_threshold():
            _COMPILED[kind] = _COMPILED["dispatcher"].compile(sig)
    return _COMPILED[kind]


def _integrate_compiled(model, autopilot, waves, actuator, y_py, lag, i_xc, setpoint, dt,
                        n_steps, every, grid):
    """RK4 through :func:`_truth_loop`; states mapped from and to the Python layout.

    The loop's metric sums give ``grid.metrics``; it writes the heading trace, if
    kept, into ``grid.trace``.
    """
    y0 = np.zeros(N_LOOP_STATE)
    y0[:8] = y_py[:8]
    if lag:
        y0[8] = y_py[8]
    y0[9:9 + autopilot.n_states] = y_py[i_xc:]
    n_out = n_steps // every + 1
    out = np.zeros((n_out, N_LOOP_STATE))
    d = np.zeros(n_out)
    acc = np.zeros(N_ACC)
    trace = grid.trace is not None
    out_psi = grid.trace if trace else np.zeros(0)
    arrays = tuple(np.ascontiguousarray(a, dtype=float) for a in waves)
    _compiled(autopilot.kernel_kind)(
        int(autopilot.kernel_kind), np.ascontiguousarray(autopilot.kernel_params(), dtype=float),
        np.ascontiguousarray(model.kernel_params(), dtype=float),
        np.ascontiguousarray(actuator.kernel_params(), dtype=float), *arrays, y0,
        float(setpoint), float(dt), int(n_steps), int(every), int(RESYNC_EVERY), out, d,
        out_psi, trace, acc)
    grid.metrics = metrics_from_accumulators(acc, dt, n_steps,
                                             autopilot.kernel_kind in (KIND_ASMC_NDO, KIND_NDO))
    ys = np.empty((n_out, y_py.size))
    ys[:, :8] = out[:, :8]
    if lag:
        ys[:, 8] = out[:, 8]
    ys[:, i_xc:] = out[:, 9:9 + autopilot.n_states]
    return ys, d


def _wave_tables(sway, roll, yaw):
    """``(omega_e, cos_amp, sin_amp, phase)``, each ``(3, n)``: the three loads, zero-padded
    to the longest (padding components have zero amplitude and add exact zeros)."""
    n = max(w.n_components for w in (sway, roll, yaw))
    tables = tuple(np.zeros((3, n)) for _ in range(4))
    for c, w in enumerate((sway, roll, yaw)):
        for a, src in zip(tables, (w.omega_e, w.cos_amp, w.sin_amp, w.phase), strict=True):
            a[c, :w.n_components] = src
    return tables


def simulate_truth(model: FourDofVessel, autopilot, *, loads: dict | None = None,
                   actuator=None, duration: float = 600.0, dt: float = 0.01,
                   setpoint: float = 0.0, psi0: float = 0.0, output_dt: float | None = None,
                   engine: str = "auto", heading_trace: bool | None = None):
    """Closed loop of an autopilot on the truth model (fixed-step RK4).

    The autopilot is the same object as on the 1-DOF plant and sees only heading
    and yaw rate; its continuous states are integrated with the plant.

    Two engines integrate the same kernels (:func:`truth_rates` and the controller
    kernels of :mod:`coursekeeper.engine.closed_loop`): a compiled loop (numba, the
    default when it is installed and the autopilot has a kernel; about a thousand
    times faster), and a plain Python loop over the autopilot's methods (any
    autopilot). Wave loads are evaluated by the phase recurrence in the compiled
    loop and by direct sums in the Python loop (equal to rounding).

    Parameters
    ----------
    model : FourDofVessel
        The plant.
    autopilot : Autopilot
        Controller (designed on eq 9).
    loads : dict of WaveLoad, optional
        ``{"sway": ..., "roll": ..., "yaw": ...}`` wave forces with shared phases
        (:func:`coursekeeper.waves.rao.rao_wave_loads`); calm water if omitted.
    actuator : RudderActuator, optional
        Rudder machinery (35 deg saturation by default).
    duration, dt, output_dt : float
        Run length, RK4 step and output interval, s.
    setpoint, psi0 : float
        Heading setpoint and initial heading, rad.
    engine : {'auto', 'numba', 'numpy'}
        Compiled loop when possible (``auto``), required (``numba``), or the Python
        loop (``numpy``).
    heading_trace : bool, optional
        Keep the heading of every step for the step-response metrics (default: for
        a heading change, ``setpoint != psi0``).

    Metrics are computed at every step ``dt`` whatever ``output_dt`` is: streamed
    by the compiled loop, folded a chunk at a time by the Python loop
    (:class:`~coursekeeper.engine.metrics.StepSamples`).

    Returns
    -------
    coursekeeper.engine.simulate.SimulationResult
        With the signals of :func:`coursekeeper.engine.simulate.simulate` plus ``u``, ``v``
        (m/s), ``p`` (rad/s) and ``phi`` (rad).
    """
    from coursekeeper.engine.batch import step_counts
    from coursekeeper.engine.simulate import SimulationResult
    from coursekeeper.ship.actuator import RudderActuator
    from coursekeeper.units import wrap_angle
    from coursekeeper.waves.wave_load import WaveLoad

    if not isinstance(model, FourDofVessel):
        raise InputError(f"model must be a FourDofVessel, got {model!r}")
    n_steps, every = step_counts(duration, dt, output_dt)
    engine = one_of("engine", engine, ("auto", "numba", "numpy"))
    actuator = RudderActuator() if actuator is None else actuator
    calm = WaveLoad.calm()
    loads = loads or {}
    sway, roll, yaw = (loads.get(k, calm) for k in ("sway", "roll", "yaw"))
    q = model.kernel_params()
    lag = 1 if actuator.has_dynamics else 0
    y = np.concatenate([initial_state(model, psi0), np.zeros(lag), autopilot.initial_state()])
    i_xc = 8 + lag
    setpoint = float(setpoint)

    def waves(t):
        return np.array([sway(t), roll(t), yaw(t)])

    def rhs(t, y, w):
        xc = y[i_xc:]
        r, psi = y[I_R], y[I_PSI]
        cmd = autopilot.command(t, xc, psi, r, setpoint)
        applied = actuator.saturate(y[8] if lag else cmd)
        dy = np.empty_like(y)
        dy[:8] = four_dof_rhs(t, y[:8], np.concatenate([[applied], w]), model, q)
        if lag:
            dy[8] = actuator.derivative(y[8], cmd)
        dy[i_xc:] = autopilot.derivative(t, xc, psi, r, setpoint, applied)
        return dy

    compiled = (engine != "numpy" and autopilot.kernel_kind is not None
                and _jit.numba_available())
    if engine == "numba" and not compiled:
        raise InputError("engine='numba' needs numba and an autopilot with a kernel "
                         "(kernel_kind)")
    def signals_of(t, ys, ds):
        xc, r, psi = ys[:, i_xc:], ys[:, I_R], ys[:, I_PSI]
        psi_d = np.full(len(t), setpoint)
        cmd = np.asarray(autopilot.command(t, xc, psi, r, psi_d), dtype=float)
        signals = {"psi": psi, "r": r, "psi_d": psi_d, "heading_error": wrap_angle(psi - psi_d),
                   "delta_cmd": cmd, "delta": actuator.saturate(ys[:, 8] if lag else cmd),
                   "d": ds, "u": ys[:, I_U], "v": ys[:, I_V], "p": ys[:, I_P],
                   "phi": ys[:, I_PHI]}
        for name, value in autopilot.diagnostics(t, xc, psi, r, psi_d).items():
            signals[name] = np.asarray(value, dtype=float)
        return signals

    if heading_trace is None:
        heading_trace = setpoint != float(psi0)
    grid = StepSamples(signals_of, y.size, actuator.max_angle, dt, n_steps, bool(heading_trace))
    if compiled:
        ys, ds = _integrate_compiled(model, autopilot, _wave_tables(sway, roll, yaw), actuator,
                                     y, lag, i_xc, setpoint, dt, n_steps, every, grid)
    else:
        ys, ds = _integrate_python(rhs, waves, autopilot, y, i_xc, dt, n_steps, every, grid)
    t_out = np.arange(len(ds)) * every * dt
    info = {"integrator": "rk4", "dt": dt, "output_dt": every * dt, "duration": float(duration),
            "plant": "4dof", "autopilot": type(autopilot).__name__,
            "engine": "numba" if compiled else "numpy"}
    return SimulationResult(t_out, signals_of(t_out, ys, ds), actuator.max_angle, info,
                            run_metrics=grid.metrics, heading_trace=grid.trace)


def _integrate_python(rhs, waves, autopilot, y, i_xc, dt, n_steps, every, grid):
    """Plain Python RK4 (any autopilot, no numba): the reference for the compiled loop.

    Every step's state goes to ``grid`` (metrics at the integration rate).
    """
    n_out = n_steps // every + 1
    ys = np.empty((n_out, y.size))
    ds = np.empty(n_out)
    ys[0], w0 = y, waves(0.0)
    ds[0] = w0[2]
    grid.push(y, w0[2])
    for k in range(n_steps):
        t = k * dt
        wh, w1 = waves(t + 0.5 * dt), waves(t + dt)
        k1 = rhs(t, y, w0)
        k2 = rhs(t + 0.5 * dt, y + 0.5 * dt * k1, wh)
        k3 = rhs(t + 0.5 * dt, y + 0.5 * dt * k2, wh)
        k4 = rhs(t + dt, y + dt * k3, w1)
        y = y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        y[i_xc:] = autopilot.project(y[i_xc:])
        w0 = w1
        grid.push(y, w1[2])
        if (k + 1) % every == 0:
            ys[(k + 1) // every], ds[(k + 1) // every] = y, w1[2]
    grid.finish()
    return ys, ds
