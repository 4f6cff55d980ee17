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
  the arm of :class:`~coursekeeper.vessel.Vessel` and in roll with the lever
  ``rudder_z`` (depth of the rudders' centre of effort below the origin, 1.5 m:
  an assumption);
* ``psi' = r cos(phi)`` (for small pitch), as in MSS.

State order, batch first: ``[u, v, p, r, phi, psi, x, y]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .validation import finite, positive
from .vessel import NAVAL_VESSEL, Vessel

STATE_NAMES = ("u", "v", "p", "r", "phi", "psi", "x", "y")
I_U, I_V, I_P, I_R, I_PHI, I_PSI, I_X, I_Y = range(8)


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
            raise ValueError(f"truth.vessel must be a Vessel, got {self.vessel!r}")
        for name in ("ixx", "gm", "vcg", "rudder_z"):
            positive(f"truth.{name}", getattr(self, name))
        for name, value in self.__dict__.items():
            if name[:2] in ("X_", "Y_", "K_", "N_"):
                finite(f"truth.{name}", value)
        if np.linalg.cond(self.mass_matrix) > 1e12:
            raise ValueError("truth mass matrix is singular; check ixx and the added masses")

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


def four_dof_rhs(t, x, u, model: FourDofVessel, m_inv=None):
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
    m_inv : ndarray, optional
        Precomputed inverse mass matrix (speed-up for loops).

    Returns
    -------
    ndarray, shape (..., 8)
    """
    x = np.asarray(x, dtype=float)
    u_in = np.asarray(u, dtype=float)
    ves, m = model.vessel, model.vessel.mass
    uu, v, p, r, phi, psi = (x[..., i] for i in range(6))
    delta, y_w, k_w, n_w = (u_in[..., i] for i in range(4))
    au, av, ar, ap = np.abs(uu), np.abs(v), np.abs(r), np.abs(p)
    rg = m * model.vessel.g * model.gm  # restoring per rad, with the ship's weight
    mg = m * ves.g

    # rudder lift at the actual surge speed (eqs 6-7 generalised)
    y_rud = 0.5 * ves.rho * ves.rudder.total_area * ves.rudder.lift_coefficient(delta) * uu * au
    x_h = model.X_uu * uu * au + model.X_vr_per_mass * m * v * r + model.thrust
    y_h = (ves.Y_uv * au * v + ves.Y_ur * uu * r + ves.Y_vv * v * av + ves.Y_vr * v * ar
           + ves.Y_rv * r * av + model.Y_phi_uv * phi * np.abs(uu * v)
           + model.Y_phi_ur * phi * np.abs(uu * r) + model.Y_phi_uu * phi * uu**2)
    k_h = (model.K_uv * au * v + model.K_ur * uu * r + model.K_vv * v * av + model.K_vr * v * ar
           + model.K_rv * r * av + model.K_rr * r * ar + model.K_phi_uv * phi * np.abs(uu * v)
           + model.K_phi_ur * phi * np.abs(uu * r) + model.K_phi_uu * phi * uu**2
           + model.K_up * au * p + model.K_pp * p * ap + model.K_p * p
           + model.K_phi_per_mg * mg * phi + model.K_phi3_per_mg * mg * phi**3 - rg * phi)
    n_h = (ves.N_uv * au * v + ves.N_ur * au * r + ves.N_rr * r * ar + ves.N_rv * r * av
           + ves.N_vv * v * av + model.N_phi_uv * phi * np.abs(uu * v)
           + model.N_phi_ur * phi * uu * ar + model.N_phi_uu * phi * uu * au)
    zg, xg = model.zg, ves.xg
    forces = np.stack([
        x_h + m * (v * r + xg * r**2 - zg * p * r),
        y_h - m * uu * r + y_rud + y_w,
        k_h + m * zg * uu * r - model.rudder_z * y_rud + k_w,
        n_h - m * xg * uu * r - ves.arm * y_rud + n_w,
    ], axis=-1)
    m_inv = np.linalg.inv(model.mass_matrix) if m_inv is None else m_inv
    nu_dot = forces @ m_inv.T
    cpsi, spsi = np.cos(psi), np.sin(psi)
    return np.concatenate([
        nu_dot,
        np.stack([p, r * np.cos(phi), uu * cpsi - v * spsi, uu * spsi + v * cpsi], axis=-1),
    ], axis=-1)


def initial_state(model: FourDofVessel, psi0: float = 0.0, batch: int | None = None):
    """Straight running at the nominal speed, heading ``psi0`` (rad)."""
    x = np.zeros(8)
    x[I_U], x[I_PSI] = model.vessel.speed, psi0
    return x if batch is None else np.tile(x, (batch, 1))


def simulate_truth(model: FourDofVessel, autopilot, *, loads: dict | None = None,
                   actuator=None, duration: float = 600.0, dt: float = 0.01,
                   setpoint: float = 0.0, psi0: float = 0.0, output_dt: float | None = None):
    """Closed loop of an autopilot on the truth model (fixed-step RK4).

    The autopilot is the same object as on the 1-DOF plant and sees only heading
    and yaw rate; its continuous states are integrated with the plant.

    Parameters
    ----------
    model : FourDofVessel
        The plant.
    autopilot : Autopilot
        Controller (designed on eq 9).
    loads : dict of WaveLoad, optional
        ``{"sway": ..., "roll": ..., "yaw": ...}`` wave forces with shared phases
        (:func:`coursekeeper.rao.rao_wave_loads`); calm water if omitted.
    actuator : RudderActuator, optional
        Rudder machinery (35 deg saturation by default).
    duration, dt, output_dt : float
        Run length, RK4 step and output interval, s.
    setpoint, psi0 : float
        Heading setpoint and initial heading, rad.

    Returns
    -------
    coursekeeper.simulate.SimulationResult
        With the signals of :func:`coursekeeper.simulate.simulate` plus ``u``, ``v``
        (m/s), ``p`` (rad/s) and ``phi`` (rad).
    """
    from .actuator import RudderActuator
    from .batch import step_counts
    from .simulate import SimulationResult
    from .units import wrap_angle
    from .wave_load import WaveLoad

    if not isinstance(model, FourDofVessel):
        raise ValueError(f"model must be a FourDofVessel, got {model!r}")
    n_steps, every = step_counts(duration, dt, output_dt)
    actuator = RudderActuator() if actuator is None else actuator
    calm = WaveLoad.calm()
    loads = loads or {}
    sway, roll, yaw = (loads.get(k, calm) for k in ("sway", "roll", "yaw"))
    m_inv = np.linalg.inv(model.mass_matrix)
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
        dy[:8] = four_dof_rhs(t, y[:8], np.concatenate([[applied], w]), model, m_inv)
        if lag:
            dy[8] = actuator.derivative(y[8], cmd)
        dy[i_xc:] = autopilot.derivative(t, xc, psi, r, setpoint, applied)
        return dy

    n_out = n_steps // every + 1
    ys = np.empty((n_out, y.size))
    ds = np.empty(n_out)
    ys[0], w0 = y, waves(0.0)
    ds[0] = w0[2]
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
        if (k + 1) % every == 0:
            ys[(k + 1) // every], ds[(k + 1) // every] = y, w1[2]
    t_out = np.arange(n_out) * every * dt
    xc, r, psi = ys[:, i_xc:], ys[:, I_R], ys[:, I_PSI]
    psi_d = np.full(n_out, setpoint)
    cmd = np.asarray(autopilot.command(t_out, xc, psi, r, psi_d), dtype=float)
    signals = {"psi": psi, "r": r, "psi_d": psi_d, "heading_error": wrap_angle(psi - psi_d),
               "delta_cmd": cmd, "delta": actuator.saturate(ys[:, 8] if lag else cmd), "d": ds,
               "u": ys[:, I_U], "v": ys[:, I_V], "p": ys[:, I_P], "phi": ys[:, I_PHI]}
    for name, value in autopilot.diagnostics(t_out, xc, psi, r, psi_d).items():
        signals[name] = np.asarray(value, dtype=float)
    info = {"integrator": "rk4", "dt": dt, "duration": float(duration), "plant": "4dof",
            "autopilot": type(autopilot).__name__}
    return SimulationResult(t_out, signals, actuator.max_angle, info)
