"""The closed loop on the surge-sway-roll-yaw truth model: :func:`simulate_truth`.

The model is :mod:`coursekeeper.ship.truth`; this module runs it under any
autopilot designed on eq 9 (which sees heading and yaw rate only), in the sway,
roll and yaw wave loads of one sea, by a compiled RK4 loop built from the same
controller kernels and wave phase recurrence as the 1-DOF batch engine, or by a
Python loop over the same kernels (the reference, and the path for autopilots
without a kernel).
"""

from __future__ import annotations

import numpy as np

from coursekeeper.autopilots.base import KIND_ASMC_NDO, KIND_NDO, N_CONTROL_PARAMS
from coursekeeper.autopilots.registry import kind_labels
from coursekeeper.engine.closed_loop import (
    RESYNC_EVERY,
    WAVE_ROWS,
    controller_command,
    controller_derivative,
    controller_project,
    machinery_rates,
    wave_table_advance,
    wave_table_init,
    wave_table_start,
)
from coursekeeper.engine.metrics import (
    N_ACC,
    StepSamples,
    metric_accumulate,
    metric_finish,
    metrics_from_accumulators,
)
from coursekeeper.engine.results import SimulationResult, loop_signals
from coursekeeper.numerics import jit as _jit
from coursekeeper.numerics.jit import kernel
from coursekeeper.numerics.rk4 import rk4_step
from coursekeeper.ship.truth import (
    I_P,
    I_PHI,
    I_PSI,
    I_R,
    I_U,
    I_V,
    N_TRUTH_PARAMS,
    FourDofVessel,
    four_dof_rhs,
    initial_state,
    truth_rates,
)
from coursekeeper.validation import InputError, finite, one_of

# --- the compiled closed loop (source in plain Python; built lazily by _compiled()) --------
N_LOOP_STATE = 11
"""State of the compiled loop: the 8 truth states, the rudder machinery, two controller states."""


@kernel
def _loop_rates(kind, p, q, act, y, y_w, k_w, n_w, ref):
    """Rates of the closed loop on the truth model (11 states), then the applied rudder.

    ``ref`` is the heading reference ``(psi_d, r_d, rdot_d)`` (rad, rad/s, rad/s^2).
    """
    r, psi, delta, x0, x1 = y[I_R], y[I_PSI], y[8], y[9], y[10]
    cmd = controller_command(kind, p, x0, x1, r, psi, ref)
    applied, delta_dot = machinery_rates(delta, cmd, act)
    rates = truth_rates(y[I_U], y[I_V], y[I_P], r, y[I_PHI], psi, applied, y_w, k_w, n_w, q)
    dx0, dx1 = controller_derivative(kind, p, x0, x1, r, psi, ref, applied)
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


def _truth_loop(kind, p_row, q_row, act_row, omega_e, cos_amp, sin_amp, phase, y0, psi_d,
                sp_table, use_table, dt, n_steps, every, resync, out_y, out_d, out_psi, trace,
                acc):
    """Fixed-step RK4 of an autopilot kind on the truth model (compiled, one ship).

    ``omega_e ... phase`` are ``(3, n)`` arrays: the sway, roll and yaw wave loads,
    advanced by the phase recurrence of :mod:`coursekeeper.engine.closed_loop`. The state
    ``y0`` is the 11 loop states; ``out_y`` (n_t, 11) and ``out_d`` (n_t,) receive
    the states and the wave yaw moment every ``every`` steps; ``acc`` (N_ACC,) the
    metric sums over every step (:data:`~coursekeeper.engine.metrics.ACCUMULATORS`, the
    kernels of the batch engine) and, with ``trace``, ``out_psi`` (n_steps + 1,) the
    heading of every step. The setpoint is the constant ``psi_d`` or, with
    ``use_table``, the reference of :func:`~coursekeeper.engine.batch.setpoint_table`.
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
    ref0 = ref_h = ref1 = (psi_d, 0.0, 0.0)
    for k in range(n_steps):
        for c in range(3):
            fh[c], f1[c] = wave_table_advance(waves[c])
        if use_table:
            ref0 = (sp_table[k, 0], sp_table[k, 3], sp_table[k, 6])
            ref_h = (sp_table[k, 1], sp_table[k, 4], sp_table[k, 7])
            ref1 = (sp_table[k, 2], sp_table[k, 5], sp_table[k, 8])
        k1 = _loop_rates(kind, p, q, act, y, f0[0], f0[1], f0[2], ref0)
        sums = metric_accumulate(kind, p, (y[I_R], y[I_PSI], y[8], y[9], y[10]), k1[11], f0[2],
                                 ref0[0], prev, sums, k == 0, max_angle)
        prev = k1[11]
        k2 = _loop_rates(kind, p, q, act, _shift11(y, k1, h), fh[0], fh[1], fh[2], ref_h)
        k3 = _loop_rates(kind, p, q, act, _shift11(y, k2, h), fh[0], fh[1], fh[2], ref_h)
        k4 = _loop_rates(kind, p, q, act, _shift11(y, k3, dt), f1[0], f1[1], f1[2], ref1)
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
    if use_table:
        ref0 = (sp_table[n_steps, 0], sp_table[n_steps, 3], sp_table[n_steps, 6])
    metric_finish(kind, p, act, (y[I_R], y[I_PSI], y[8], y[9], y[10]), f0[2], ref0, prev, sums,
                  max_angle, acc)


_COMPILED: dict = {}


_jit.label_kinds(kind_labels())  # the compile notices name the autopilot of each loop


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
               f2, numba.boolean, numba.float64, i64, i64, i64, f2, f1, f1, numba.boolean, f1)
        with _jit.inline_threshold():
            _COMPILED[kind] = _COMPILED["dispatcher"].compile(sig)
    return _COMPILED[kind]


def _integrate_compiled(model, autopilot, waves, actuator, y_py, lag, i_xc, setpoint, dt,
                        n_steps, every, grid):
    """RK4 through :func:`_truth_loop`; states mapped from and to the Python layout.

    ``setpoint`` is a float or a schedule / reference (tabulated by
    :func:`~coursekeeper.engine.batch.setpoint_table`). The loop's metric sums give
    ``grid.metrics``; it writes the heading trace, if kept, into ``grid.trace``.
    """
    from coursekeeper.engine.batch import setpoint_table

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
    use_table = callable(setpoint)
    table = setpoint_table(setpoint, dt, n_steps) if use_table else np.zeros((1, 9))
    psi_d = 0.0 if use_table else float(setpoint)
    _compiled(autopilot.kernel_kind)(
        int(autopilot.kernel_kind), np.ascontiguousarray(autopilot.kernel_params(), dtype=float),
        np.ascontiguousarray(model.kernel_params(), dtype=float),
        np.ascontiguousarray(actuator.kernel_params(), dtype=float), *arrays, y0,
        psi_d, table, use_table, float(dt), int(n_steps), int(every), int(RESYNC_EVERY), out, d,
        out_psi, trace, acc)
    grid.metrics = metrics_from_accumulators(acc, dt, n_steps,
                                             autopilot.kernel_kind in (KIND_ASMC_NDO, KIND_NDO))
    ys = np.empty((n_out, y_py.size))
    ys[:, :8] = out[:, :8]
    if lag:
        ys[:, 8] = out[:, 8]
    ys[:, i_xc:] = out[:, 9:9 + autopilot.n_states]
    return ys, d


def simulate_truth(model: FourDofVessel, autopilot, *, loads: dict | None = None,
                   actuator=None, duration: float = 600.0, dt: float = 0.01,
                   setpoint=0.0, psi0: float = 0.0, output_dt: float | None = None,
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
    setpoint : float or callable
        Heading setpoint, rad, or a schedule ``psi_d(t)``; a course-changing reference
        (with ``rate`` and ``acceleration``, :func:`~coursekeeper.engine.batch.reference_samples`)
        is fed forward as on the 1-DOF plant.
    psi0 : float
        Initial heading, rad.
    engine : {'auto', 'numba', 'numpy'}
        Compiled loop when possible (``auto``), required (``numba``), or the Python
        loop (``numpy``).
    heading_trace : bool, optional
        Keep the heading of every step for the step-response metrics (default: for
        a heading change, ``setpoint != psi0`` or a schedule).

    Metrics are computed at every step ``dt`` whatever ``output_dt`` is: streamed
    by the compiled loop, folded a chunk at a time by the Python loop
    (:class:`~coursekeeper.engine.metrics.StepSamples`).

    Returns
    -------
    coursekeeper.engine.results.SimulationResult
        With the signals of :func:`coursekeeper.engine.simulate.simulate` plus ``u``, ``v``
        (m/s), ``p`` (rad/s) and ``phi`` (rad).
    """
    from coursekeeper.engine.batch import reference_samples, step_counts
    from coursekeeper.ship.actuator import RudderActuator
    from coursekeeper.waves.wave_load import WaveLoad, stack_loads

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
    if not callable(setpoint):
        setpoint = finite("setpoint", setpoint)

    def ref_of_t(t):
        return reference_samples(setpoint, t)

    def waves(t):
        return np.array([sway(t), roll(t), yaw(t)])

    def rhs(t, y, w):
        xc = y[i_xc:]
        r, psi = y[I_R], y[I_PSI]
        ref = tuple(float(v) for v in ref_of_t(t))
        cmd = autopilot.command(t, xc, psi, r, *ref)
        applied = actuator.saturate(y[8] if lag else cmd)
        dy = np.empty_like(y)
        dy[:8] = four_dof_rhs(t, y[:8], np.concatenate([[applied], w]), model, q)
        if lag:
            dy[8] = actuator.derivative(y[8], cmd)
        dy[i_xc:] = autopilot.derivative(t, xc, psi, r, ref[0], applied, ref[1], ref[2])
        return dy

    compiled = (engine != "numpy" and autopilot.kernel_kind is not None
                and _jit.numba_available())
    if engine == "numba" and not compiled:
        raise InputError("engine='numba' needs numba and an autopilot with a kernel "
                         "(kernel_kind)")
    def signals_of(t, ys, ds):
        xc, r, psi = ys[:, i_xc:], ys[:, I_R], ys[:, I_PSI]
        ref = ref_of_t(np.asarray(t, dtype=float))
        cmd = np.asarray(autopilot.command(t, xc, psi, r, *ref), dtype=float)
        return loop_signals(psi, r, ref[0], cmd, actuator.saturate(ys[:, 8] if lag else cmd), ds,
                            autopilot.diagnostics(t, xc, psi, r, *ref),
                            u=ys[:, I_U], v=ys[:, I_V], p=ys[:, I_P], phi=ys[:, I_PHI])

    if heading_trace is None:
        heading_trace = callable(setpoint) or setpoint != float(psi0)
    grid = StepSamples(signals_of, y.size, actuator.max_angle, dt, n_steps, bool(heading_trace))
    if compiled:
        ys, ds = _integrate_compiled(model, autopilot, stack_loads((sway, roll, yaw)), actuator,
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
        y = rk4_step(rhs, t, y, dt, ((w0,), (wh,), (w1,)))
        y[i_xc:] = autopilot.project(y[i_xc:])
        w0 = w1
        grid.push(y, w1[2])
        if (k + 1) % every == 0:
            ys[(k + 1) // every], ds[(k + 1) // every] = y, w1[2]
    grid.finish()
    return ys, ds


__all__ = ["N_LOOP_STATE", "simulate_truth"]
