"""The closed loop on the surge-sway-roll-yaw truth model: :func:`simulate_truth`.

The model is :mod:`coursekeeper.ship.truth`; this module runs it under any
autopilot designed on eq 9 (which sees heading and yaw rate only), in the sway,
roll and yaw wave loads of one sea, by a compiled RK4 loop built from the same
controller kernels as the 1-DOF batch engine (ships in vector lanes, wave loads by the
cosine recurrence of :mod:`coursekeeper.engine.wave_blocks`;
:func:`simulate_truth_batch` runs many ships at once), or by a Python loop over the
same kernels (the reference, and the path for autopilots without a kernel).
"""

from __future__ import annotations

import numpy as np

from coursekeeper.autopilots.base import KIND_ASMC_NDO, KIND_NDO, N_CONTROL_PARAMS
from coursekeeper.autopilots.registry import kind_labels
from coursekeeper.engine.batch import LANES, _lane10, _lane_params
from coursekeeper.engine.closed_loop import (
    RESYNC_EVERY,
    controller_command,
    controller_derivative,
    controller_project,
    machinery_rates,
)
from coursekeeper.engine.metrics import (
    N_ACC,
    StepSamples,
    metric_accumulate,
    metric_finish,
    metrics_from_accumulators,
)
from coursekeeper.engine.results import SimulationResult, loop_signals
from coursekeeper.engine.turning_loop import (
    BLOCK_STEPS,
    TAYLOR_RANGE,
    rotation_bounds,
    stage_moments3,
    stage_or_direct3,
    start_moments3,
    step_references,
)
from coursekeeper.engine.wave_blocks import (
    COSINE_ROWS,
    cosine_table_run,
    cosine_table_start,
    padded_width,
)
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
    I_X,
    I_Y,
    N_TRUTH_PARAMS,
    FourDofVessel,
    four_dof_rhs,
    initial_state,
    truth_rates,
)
from coursekeeper.validation import InputError, finite, one_of, per_ship

# --- the compiled closed loop (source in plain Python; built lazily by _compiled()) --------
N_LOOP_STATE = 11
"""State of the compiled loop: the 8 truth states, the rudder machinery, two controller states."""

N_SUMS = 10
"""Running metric sums of one ship in the loop
(:func:`~coursekeeper.engine.metrics.metric_accumulate`)."""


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


_to_tuple = _jit.fixed_tuple  # a row's first n entries as a tuple (written out, compiled)


TIME_BLOCK = 60
"""Steps whose wave loads the compiled loop computes at once, before integrating them: a
multiple of :data:`~coursekeeper.engine.wave_blocks.BLOCK`, as the resynchronisation
interval (1000 steps) is, so every split at a resynchronisation falls between whole
blocks and no single steps are needed."""

PARALLEL_SHIPS = 32
"""Batches of more ships than this run their blocks on every core (the parallel build);
smaller ones, and single runs, use the serial build, which compiles in about half the time."""

prange = range  # replaced by numba.prange when the compiled loop is built

# rows of a block's lane table (rows x LANES, one ship per column)
L_Y = 0  # the 11 loop states
L_SUMS = L_Y + N_LOOP_STATE  # running metric sums (N_SUMS rows)
L_PREV = L_SUMS + N_SUMS  # rudder of the previous sample
L_PSI_D = L_PREV + 1  # constant setpoint
L_W = L_PSI_D + 1  # sway, roll, yaw loads at t, t + dt/2, t + dt (9 rows: channel-major)
L_P = L_W + 9  # controller parameters (N_CONTROL_PARAMS rows)
N_LANE_ROWS = L_P + N_CONTROL_PARAMS


@kernel
def _lane11(a, r, g):
    """Rows ``r .. r+10`` of column ``g``, as a tuple (written out: it vectorises)."""
    return (a[r, g], a[r + 1, g], a[r + 2, g], a[r + 3, g], a[r + 4, g], a[r + 5, g],
            a[r + 6, g], a[r + 7, g], a[r + 8, g], a[r + 9, g], a[r + 10, g])


def _truth_lanes(kind, p_tab, q_row, act_row, tab, par, y0, psi_d, sp_table, use_table, dt,
                 n_steps, every, resync, out_y, out_d, out_psi, trace, acc):
    """Fixed-step RK4 of an autopilot kind on the truth model for many ships (compiled).

    Ship ``i`` has the controller parameters ``p_tab[i]``, the cosine tables ``tab[:, i]``
    and components ``par[:, i]`` of its sway, roll and yaw loads
    (:mod:`coursekeeper.engine.wave_blocks`, ``(3, ships, COSINE_ROWS, m)`` and
    ``(3, ships, 4, m)``), the 11 loop states ``y0[i]`` and the constant setpoint
    ``psi_d[i]`` or, with ``use_table``, the reference of
    :func:`~coursekeeper.engine.batch.setpoint_table` (shared). The ships go in blocks
    of :data:`~coursekeeper.engine.batch.LANES`, each block's numbers in one lane table
    (:data:`N_LANE_ROWS` x LANES, as in the batch engine) so that the loop over its
    ships vectorises: every lane computes what the ship alone would, bit for bit. Every
    :data:`TIME_BLOCK` steps the block's wave loads are computed first. ``out_y``
    (ships, n_t, 11) and ``out_d`` (ships, n_t) receive the states and the wave yaw
    moment every ``every`` steps; ``acc`` (ships, N_ACC) the metric sums over every step
    (:data:`~coursekeeper.engine.metrics.ACCUMULATORS`) and, with ``trace``, ``out_psi``
    (ships, n_steps + 1) the heading of every step.
    """
    n_ships = y0.shape[0]
    q = _to_tuple(q_row, N_TRUTH_PARAMS)
    act = _to_tuple(act_row, 4)
    h = 0.5 * dt
    w = dt / 6.0
    max_angle = act[0]
    for block in prange((n_ships + LANES - 1) // LANES):  # blocks of ships, on every core
        i0 = block * LANES
        nl = min(LANES, n_ships - i0)
        lane = np.zeros((N_LANE_ROWS, LANES))
        d_half = np.empty((3, TIME_BLOCK, LANES))
        d_full = np.empty((3, TIME_BLOCK + 1, LANES))
        for g in range(nl):
            i = i0 + g
            for c in range(N_LOOP_STATE):
                lane[L_Y + c, g] = y0[i, c]
                out_y[i, 0, c] = y0[i, c]
            for c in range(N_CONTROL_PARAMS):
                lane[L_P + c, g] = p_tab[i, c]
            lane[L_PSI_D, g] = psi_d[i]
            for c in range(3):
                d_full[c, 0, g] = cosine_table_start(tab[c, i], par[c, i], 0.0, dt)
                lane[L_W + 3 * c + 2, g] = d_full[c, 0, g]  # the loads "at the step's end"
            out_d[i, 0] = d_full[2, 0, g]
            if trace:
                out_psi[i, 0] = y0[i, I_PSI]
        k0 = 0
        while k0 < n_steps:
            nb = min(TIME_BLOCK, n_steps - k0)
            for g in range(nl):  # the time block's waves, ship by ship
                for c in range(3):
                    if k0 > 0:
                        d_full[c, 0, g] = d_full[c, TIME_BLOCK, g]
                    cosine_table_run(tab[c, i0 + g], par[c, i0 + g], d_half[c, :, g],
                                     d_full[c, :, g], nb, k0, resync, dt)
            for kk in range(nb):
                k = k0 + kk
                first = k == 0
                # the shared reference of this step; a constant setpoint is added per
                # ship (exactly: one of the two terms is zero), so the lanes do not branch
                tab0 = tab_h = tab1 = (0.0, 0.0, 0.0)
                if use_table:
                    tab0 = (sp_table[k, 0], sp_table[k, 3], sp_table[k, 6])
                    tab_h = (sp_table[k, 1], sp_table[k, 4], sp_table[k, 7])
                    tab1 = (sp_table[k, 2], sp_table[k, 5], sp_table[k, 8])
                for g in range(nl):
                    for c in range(3):
                        lane[L_W + 3 * c, g] = d_full[c, kk, g]
                        lane[L_W + 3 * c + 1, g] = d_half[c, kk, g]
                        lane[L_W + 3 * c + 2, g] = d_full[c, kk + 1, g]
                for g in range(nl):  # vectorised: one ship per lane
                    sp = lane[L_PSI_D, g]
                    ref0 = (tab0[0] + sp, tab0[1], tab0[2])
                    ref_h = (tab_h[0] + sp, tab_h[1], tab_h[2])
                    ref1 = (tab1[0] + sp, tab1[1], tab1[2])
                    p = _lane_params(lane, L_P, g)
                    y = _lane11(lane, L_Y, g)
                    k1 = _loop_rates(kind, p, q, act, y, lane[L_W, g], lane[L_W + 3, g],
                                     lane[L_W + 6, g], ref0)
                    sums = metric_accumulate(kind, p, (y[I_R], y[I_PSI], y[8], y[9], y[10]),
                                             k1[11], lane[L_W + 6, g], ref0[0],
                                             lane[L_PREV, g], _lane10(lane, L_SUMS, g), first,
                                             max_angle)
                    for c in range(N_SUMS):
                        lane[L_SUMS + c, g] = sums[c]
                    lane[L_PREV, g] = k1[11]
                    k2 = _loop_rates(kind, p, q, act, _shift11(y, k1, h), lane[L_W + 1, g],
                                     lane[L_W + 4, g], lane[L_W + 7, g], ref_h)
                    k3 = _loop_rates(kind, p, q, act, _shift11(y, k2, h), lane[L_W + 1, g],
                                     lane[L_W + 4, g], lane[L_W + 7, g], ref_h)
                    k4 = _loop_rates(kind, p, q, act, _shift11(y, k3, dt), lane[L_W + 2, g],
                                     lane[L_W + 5, g], lane[L_W + 8, g], ref1)
                    y = _rk4_11(y, k1, k2, k3, k4, w)
                    x0, x1 = controller_project(kind, p, y[9], y[10])
                    for c in range(9):
                        lane[L_Y + c, g] = y[c]
                    lane[L_Y + 9, g] = x0
                    lane[L_Y + 10, g] = x1
                if (k + 1) % every == 0:  # the outputs, outside the vectorised loop
                    m = (k + 1) // every
                    for g in range(nl):
                        for c in range(N_LOOP_STATE):
                            out_y[i0 + g, m, c] = lane[L_Y + c, g]
                        out_d[i0 + g, m] = d_full[2, kk + 1, g]
                if trace:
                    for g in range(nl):
                        out_psi[i0 + g, k + 1] = lane[L_Y + I_PSI, g]
            k0 += nb
        end = (0.0, 0.0, 0.0)
        if use_table:
            end = (sp_table[n_steps, 0], sp_table[n_steps, 3], sp_table[n_steps, 6])
        for g in range(nl):
            y = _lane11(lane, L_Y, g)
            metric_finish(kind, _lane_params(lane, L_P, g), act,
                          (y[I_R], y[I_PSI], y[8], y[9], y[10]), lane[L_W + 8, g],
                          (end[0] + lane[L_PSI_D, g], end[1], end[2]), lane[L_PREV, g],
                          _lane10(lane, L_SUMS, g), max_angle, acc[i0 + g])


_COMPILED: dict = {}


_jit.label_kinds(kind_labels())  # the compile notices name the autopilot of each loop


def _compiled(kind: int, parallel: bool = False):
    """The compiled :func:`_truth_lanes` for one controller kind (cached on disk).

    ``parallel``: the build whose blocks of ships run on every core; the serial build
    (its twin under another name, so that numba's disk cache keeps them apart, as in
    :func:`coursekeeper.engine.batch._compiled`) runs the same operations for each ship.
    """
    key = (int(kind), bool(parallel))
    if key not in _COMPILED:
        numba = _jit.import_numba()
        from coursekeeper.engine.batch import _serial_twin

        globals()["prange"] = numba.prange
        name = "parallel" if parallel else "serial"
        if name not in _COMPILED:
            fn = _truth_lanes if parallel else _serial_twin(_truth_lanes)
            _COMPILED[name] = _jit.njit(fn, parallel=parallel, fastmath={"contract"})
        f1, f2, f3 = numba.float64[::1], numba.float64[:, ::1], numba.float64[:, :, ::1]
        f4, i64 = numba.float64[:, :, :, ::1], numba.int64
        sig = (numba.types.literal(key[0]), f2, f1, f1, f4, f4, f2, f1, f2, numba.boolean,
               numba.float64, i64, i64, i64, f3, f2, f2, numba.boolean, f2)
        with _jit.inline_threshold():
            _COMPILED[key] = _jit.compile_locked(_COMPILED[name], sig)
    return _COMPILED[key]


TRUTH_CHANNELS = ("sway", "roll", "yaw")
"""Wave-load channels of the truth model, in :func:`truth_rates` order."""


def _channels(name: str, loads) -> tuple:
    """``(sway, roll, yaw)`` WaveLoads of a truth-model load dict (missing: calm), checked.

    Parameters
    ----------
    name : str
        Name of the argument, for the error message.
    loads : dict of WaveLoad or None
        ``{"sway", "roll", "yaw"}`` loads; None is calm water.
    """
    from coursekeeper.waves.wave_load import WaveLoad

    if loads is None:
        loads = {}
    if not isinstance(loads, dict) or not set(loads) <= set(TRUTH_CHANNELS) or not all(
            isinstance(w, WaveLoad) for w in loads.values()):
        raise InputError(f"{name} must be a dict of WaveLoads with keys from {TRUTH_CHANNELS} "
                         f"(or None: calm), got {loads!r}")
    calm = WaveLoad.calm()
    return tuple(loads.get(k, calm) for k in TRUTH_CHANNELS)


def _wave_tables(loads) -> tuple:
    """Cosine tables (zero: started by the loop) and components of ships' truth loads.

    ``loads`` is one ``(sway, roll, yaw)`` triple of WaveLoads per ship; returns the
    ``(3, ships, COSINE_ROWS, m)`` and ``(3, ships, 4, m)`` arrays of :func:`_truth_lanes`.
    """
    from coursekeeper.waves.wave_load import stack_loads

    channels = [stack_loads([ship[c] for ship in loads]) for c in range(3)]
    m = padded_width(max(a[0].shape[1] for a in channels))  # the same sums in any batch
    par = np.zeros((3, len(loads), 4, m))
    for c, arrays in enumerate(channels):
        for row, a in enumerate(arrays):
            par[c, :, row, :a.shape[1]] = a
    return np.zeros((3, len(loads), COSINE_ROWS, m)), par


def _loop_state(model, autopilot, psi0) -> np.ndarray:
    """The 11 loop states of a run starting at heading ``psi0`` (rad)."""
    y0 = np.zeros(N_LOOP_STATE)
    y0[:8] = initial_state(model, psi0)
    x = autopilot.initial_state()
    y0[9:9 + x.size] = x
    return y0


def _integrate_compiled(model, autopilot, waves, actuator, y_py, lag, i_xc, setpoint, dt,
                        n_steps, every, grid):
    """RK4 through :func:`_truth_lanes` (a fleet of one); states mapped from and to the
    Python layout.

    ``waves`` is the ``(sway, roll, yaw)`` triple of WaveLoads; ``setpoint`` a float or
    a schedule / reference (tabulated by :func:`~coursekeeper.engine.batch.setpoint_table`).
    The loop's metric sums give ``grid.metrics``; it writes the heading trace, if kept,
    into ``grid.trace``.
    """
    from coursekeeper.engine.batch import setpoint_table

    y0 = np.zeros((1, N_LOOP_STATE))
    y0[0, :8] = y_py[:8]
    if lag:
        y0[0, 8] = y_py[8]
    y0[0, 9:9 + autopilot.n_states] = y_py[i_xc:]
    n_out = n_steps // every + 1
    out = np.zeros((1, n_out, N_LOOP_STATE))
    d = np.zeros((1, n_out))
    acc = np.zeros((1, N_ACC))
    trace = grid.trace is not None
    out_psi = grid.trace[None, :] if trace else np.zeros((1, 0))  # a view: the loop fills it
    tab, par = _wave_tables([waves])
    use_table = callable(setpoint)
    table = setpoint_table(setpoint, dt, n_steps) if use_table else np.zeros((1, 9))
    psi_d = np.array([0.0 if use_table else float(setpoint)])
    _compiled(autopilot.kernel_kind)(
        int(autopilot.kernel_kind),
        np.ascontiguousarray(autopilot.kernel_params(), dtype=float).reshape(1, -1),
        np.ascontiguousarray(model.kernel_params(), dtype=float),
        np.ascontiguousarray(actuator.kernel_params(), dtype=float), tab, par, y0, psi_d,
        table, use_table, float(dt), int(n_steps), int(every), int(RESYNC_EVERY), out, d,
        out_psi, trace, acc)
    grid.metrics = metrics_from_accumulators(acc[0], dt, n_steps,
                                             autopilot.kernel_kind in (KIND_ASMC_NDO, KIND_NDO))
    ys = np.empty((n_out, y_py.size))
    ys[:, :8] = out[0, :, :8]
    if lag:
        ys[:, 8] = out[0, :, 8]
    ys[:, i_xc:] = out[0, :, 9:9 + autopilot.n_states]
    return ys, d[0]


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
    autopilot). Wave loads are evaluated by the cosine recurrence in the compiled
    loop and by direct sums in the Python loop (equal to rounding).

    Parameters
    ----------
    model : FourDofVessel
        The plant.
    autopilot : Autopilot
        Controller (designed on eq 9).
    loads : dict of WaveLoad or TurningLoad, optional
        ``{"sway": ..., "roll": ..., "yaw": ...}`` wave forces with shared phases
        (:func:`coursekeeper.waves.rao_loads.rao_wave_loads`); calm water if omitted. A
        :class:`~coursekeeper.waves.turning.TurningLoad` (its ``sway``, ``roll``, ``yaw``
        channels; missing ones calm) follows the ship: evaluated at each RK4 stage at the
        encounter angle ``chi - psi`` and the advance ``x cos(chi) + y sin(chi)`` of the
        model's own position states (the run starts at ``x = y = 0``), by the compiled
        loop of :mod:`coursekeeper.engine.turning_loop` or the Python loop.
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
        (m/s), ``p`` (rad/s) and ``phi`` (rad); in a TurningLoad also ``north`` and
        ``east`` (the earth position, m).
    """
    from coursekeeper.engine.batch import reference_samples, step_counts
    from coursekeeper.ship.actuator import RudderActuator

    if not isinstance(model, FourDofVessel):
        raise InputError(f"model must be a FourDofVessel, got {model!r}")
    n_steps, every = step_counts(duration, dt, output_dt)
    engine = one_of("engine", engine, ("auto", "numba", "numpy"))
    actuator = RudderActuator() if actuator is None else actuator
    from coursekeeper.waves.turning import TurningLoad

    turning = isinstance(loads, TurningLoad)
    if turning:  # the heading-following sea: loads at each stage's heading and position
        sway = roll = yaw = None
    else:
        sway, roll, yaw = _channels("loads", loads)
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
                            u=ys[:, I_U], v=ys[:, I_V], p=ys[:, I_P], phi=ys[:, I_PHI],
                            **({"north": ys[:, I_X], "east": ys[:, I_Y]} if turning else {}))

    if heading_trace is None:
        heading_trace = callable(setpoint) or setpoint != float(psi0)
    grid = StepSamples(signals_of, y.size, actuator.max_angle, dt, n_steps, bool(heading_trace))
    if turning and compiled:
        ys, ds = _integrate_compiled_turning(model, autopilot, loads, actuator, y, lag, i_xc,
                                             setpoint, dt, n_steps, every, grid)
    elif turning:
        ys, ds = _integrate_python_turning(rhs, _turning_waves(loads), autopilot, y, i_xc, dt,
                                           n_steps, every, grid)
    elif compiled:
        ys, ds = _integrate_compiled(model, autopilot, (sway, roll, yaw), actuator, y, lag,
                                     i_xc, setpoint, dt, n_steps, every, grid)
    else:
        ys, ds = _integrate_python(rhs, waves, autopilot, y, i_xc, dt, n_steps, every, grid)
    t_out = np.arange(len(ds)) * every * dt
    info = {"integrator": "rk4", "dt": dt, "output_dt": every * dt, "duration": float(duration),
            "plant": "4dof", "autopilot": type(autopilot).__name__,
            "engine": "numba" if compiled else "numpy",
            "wave_load": "turning" if turning else "fixed"}
    return SimulationResult(t_out, signals_of(t_out, ys, ds), actuator.max_angle, info,
                            run_metrics=grid.metrics, heading_trace=grid.trace)


def simulate_truth_batch(model: FourDofVessel, autopilots, *, loads=None, actuator=None,
                         duration: float = 600.0, dt: float = 0.01, setpoint=0.0,
                         psi0=0.0) -> list[dict]:
    """Course keeping of many ships on the truth model in one compiled call.

    The ships share the model, the actuator, the run length and the controller kind;
    each has its own autopilot (its own design), sea, setpoint and start. The ships are
    the vector lanes of the compiled loop (:func:`_truth_lanes`), so ship ``i``'s metrics
    equal those of :func:`simulate_truth` run alone on it, bit for bit.

    Parameters
    ----------
    model : FourDofVessel
        The plant of every ship.
    autopilots : sequence of Autopilot
        One per ship, all of one kernel kind (``kernel_kind`` not None).
    loads : sequence of dict of WaveLoad, or sequence of TurningLoad, optional
        One ``{"sway", "roll", "yaw"}`` dict (or None: calm) per ship; calm if omitted.
        Or one :class:`~coursekeeper.waves.turning.TurningLoad` per ship (all ships; not
        mixed with dicts): the loads follow each ship's heading and position, and each
        ship runs the compiled turning loop of its single run
        (:func:`_truth_turning_block`, a block of steps at a time, its metrics folded by
        the same :class:`~coursekeeper.engine.metrics.StepSamples`), so its metrics are
        those of :func:`simulate_truth` in that load, bit for bit.
    actuator : RudderActuator, optional
        Rudder machinery (35 deg saturation by default).
    duration, dt : float
        Run length and RK4 step, s.
    setpoint, psi0 : float or sequence of float
        Heading setpoints and initial headings, rad: one for all or one per ship.

    Returns
    -------
    list of dict
        The run metrics of each ship (:meth:`SimulationResult.metrics
        <coursekeeper.engine.results.SimulationResult.metrics>` of its single run).
    """
    from coursekeeper.autopilots.base import Autopilot
    from coursekeeper.engine.batch import step_counts
    from coursekeeper.ship.actuator import RudderActuator

    if not isinstance(model, FourDofVessel):
        raise InputError(f"model must be a FourDofVessel, got {model!r}")
    if isinstance(autopilots, Autopilot) or not isinstance(autopilots, (list, tuple)):
        raise InputError(f"autopilots must be a list of autopilots, one per ship, got "
                         f"{autopilots!r}")
    autopilots = list(autopilots)
    n = len(autopilots)
    bad = [a for a in autopilots if not isinstance(a, Autopilot)]
    if bad:
        raise InputError(f"autopilots must be Autopilot objects, got {bad[0]!r}")
    kinds = {a.kernel_kind for a in autopilots}
    if n == 0 or len(kinds) != 1 or None in kinds:
        raise InputError(f"autopilots must be one or more of one kernel kind, got kinds "
                         f"{sorted(kinds, key=str)}")
    if not _jit.numba_available():
        raise InputError("simulate_truth_batch needs numba (simulate_truth runs without)")
    kind = kinds.pop()
    loads = [None] * n if loads is None else list(loads)
    if len(loads) != n:
        raise InputError(f"loads must give one entry per ship ({n}), got {len(loads)}")
    psi_d, starts = per_ship("setpoint", setpoint, n), per_ship("psi0", psi0, n)
    actuator = RudderActuator() if actuator is None else actuator
    if not isinstance(actuator, RudderActuator):
        raise InputError(f"actuator must be a RudderActuator, got {actuator!r}")
    n_steps, every = step_counts(duration, dt, duration)
    from coursekeeper.waves.turning import TurningLoad

    turning = {isinstance(w, TurningLoad) for w in loads}
    if turning == {True}:  # each lane: its single run's compiled turning loop
        return [simulate_truth(model, a, loads=w, actuator=actuator, duration=duration, dt=dt,
                               setpoint=float(sp), psi0=float(s0), output_dt=duration,
                               engine="numba", heading_trace=False).metrics()
                for a, w, sp, s0 in zip(autopilots, loads, psi_d, starts, strict=True)]
    if True in turning:
        raise InputError("loads must be all dicts of WaveLoads or all TurningLoads, not a mix")
    waves = [_channels(f"loads[{i}]", w) for i, w in enumerate(loads)]
    tab, par = _wave_tables(waves)
    y0 = np.array([_loop_state(model, a, s0) for a, s0 in zip(autopilots, starts, strict=True)])
    p_tab = np.array([a.kernel_params() for a in autopilots], dtype=float)
    n_out = n_steps // every + 1
    acc = np.zeros((n, N_ACC))
    loop = _compiled(kind, n > PARALLEL_SHIPS)
    loop(int(kind), p_tab, np.ascontiguousarray(model.kernel_params(), dtype=float),
         np.ascontiguousarray(actuator.kernel_params(), dtype=float), tab, par, y0, psi_d,
         np.zeros((1, 9)), False, float(dt), int(n_steps), int(every), int(RESYNC_EVERY),
         np.zeros((n, n_out, N_LOOP_STATE)), np.zeros((n, n_out)), np.zeros((n, 0)), False, acc)
    ndo = kind in (KIND_ASMC_NDO, KIND_NDO)
    return [metrics_from_accumulators(acc[i], dt, n_steps, ndo) for i in range(n)]


def _truth_turning_block(kind, p, q, act, y, gain_re, gain_im, omega, knum, phase, chi, c_chi,
                         s_chi, psi_d, sp_table, use_table, dt, k0, m, resync, out_y, out_w):
    """Steps ``k0 .. k0 + m - 1`` of one ship on the truth model (compiled per kind).

    ``y`` holds the 11 loop states of :func:`coursekeeper.engine.truth_loop._truth_lanes`
    (the 8 truth states, machinery, two controller states) at step ``k0`` on entry and at
    ``k0 + m`` on return; the sway, roll and yaw loads of every RK4 stage are those of the
    stage's heading and advance ``x cos(chi) + y sin(chi)`` (``gain_re``, ``gain_im``:
    ``(3, n_h, n)``, zero for a channel the load lacks). ``out_y[j]`` and ``out_w[j]``
    receive the state and the three loads at step ``k0 + j``, ``j = 0 .. m``.
    """
    h = 0.5 * dt
    w = dt / 6.0
    n = omega.shape[0]
    e_re = np.empty(n)
    e_im = np.empty(n)
    w_max, k_max = rotation_bounds(omega, knum)
    yy = (y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], y[8], y[9], y[10])
    t = k0 * dt
    s = yy[I_X] * c_chi + yy[I_Y] * s_chi
    w0 = start_moments3(gain_re, gain_im, omega, knum, phase, chi, t, yy[I_PSI], s, e_re, e_im)
    for c in range(11):
        out_y[0, c] = yy[c]
    for c in range(3):
        out_w[0, c] = w0[c]
    last_row = sp_table.shape[0] - 1
    for j in range(m):
        k = k0 + j
        t = k * dt
        sp0, sp_half, sp1 = step_references(sp_table, min(k, last_row), use_table, psi_d)
        k1 = _loop_rates(kind, p, q, act, yy, w0[0], w0[1], w0[2], sp0)
        ys = _shift11(yy, k1, h)
        wv = stage_or_direct3(gain_re, gain_im, omega, knum, phase, e_re, e_im, w_max, k_max,
                              chi, t, s, h, ys[I_PSI], ys[I_X] * c_chi + ys[I_Y] * s_chi)
        k2 = _loop_rates(kind, p, q, act, ys, wv[0], wv[1], wv[2], sp_half)
        ys = _shift11(yy, k2, h)
        wv = stage_or_direct3(gain_re, gain_im, omega, knum, phase, e_re, e_im, w_max, k_max,
                              chi, t, s, h, ys[I_PSI], ys[I_X] * c_chi + ys[I_Y] * s_chi)
        k3 = _loop_rates(kind, p, q, act, ys, wv[0], wv[1], wv[2], sp_half)
        ys = _shift11(yy, k3, dt)
        wv = stage_or_direct3(gain_re, gain_im, omega, knum, phase, e_re, e_im, w_max, k_max,
                              chi, t, s, dt, ys[I_PSI], ys[I_X] * c_chi + ys[I_Y] * s_chi)
        k4 = _loop_rates(kind, p, q, act, ys, wv[0], wv[1], wv[2], sp1)
        s_start = s
        yy = _rk4_11(yy, k1, k2, k3, k4, w)
        x0, x1 = controller_project(kind, p, yy[9], yy[10])
        yy = (yy[0], yy[1], yy[2], yy[3], yy[4], yy[5], yy[6], yy[7], yy[8], x0, x1)
        s = yy[I_X] * c_chi + yy[I_Y] * s_chi
        ds = s - s_start
        if (k + 1) % resync == 0 or w_max * dt + k_max * np.abs(ds) > TAYLOR_RANGE:
            w0 = start_moments3(gain_re, gain_im, omega, knum, phase, chi, t + dt, yy[I_PSI],
                                s, e_re, e_im)  # the exact phases (resynchronised)
        else:  # the step's phasors turned on by the step: the next step's start
            w0 = stage_moments3(gain_re, gain_im, omega, knum, e_re, e_im, chi, yy[I_PSI], dt,
                                ds, True)
        s_start = s
        for c in range(11):
            out_y[j + 1, c] = yy[c]
        for c in range(3):
            out_w[j + 1, c] = w0[c]
    for c in range(11):
        y[c] = yy[c]


def _compiled_turning(kind: int):
    """:func:`_truth_turning_block` compiled for controller ``kind`` (cached on disk).

    Parameters
    ----------
    kind : int
        Controller kind (``KIND_*`` of :mod:`coursekeeper.autopilots.base`).
    """
    key = ("turning", int(kind))
    if key not in _COMPILED:
        numba = _jit.import_numba()
        if "turning" not in _COMPILED:
            _COMPILED["turning"] = _jit.njit(_truth_turning_block)
        f1, f2, f3, f8 = (numba.float64[::1], numba.float64[:, ::1], numba.float64[:, :, ::1],
                          numba.float64)
        i64 = numba.int64
        sig = (numba.types.literal(int(kind)), f1, f1, f1, f1, f3, f3, f1, f1, f1, f8, f8, f8,
               f8, f2, numba.boolean, f8, i64, i64, i64, f2, f2)
        with _jit.inline_threshold():
            _COMPILED[key] = _jit.compile_locked(_COMPILED["turning"], sig)
    return _COMPILED[key]


def _integrate_compiled_turning(model, autopilot, load, actuator, y_py, lag, i_xc, setpoint,
                                dt, n_steps, every, grid):
    """RK4 in a TurningLoad through the compiled turning loop, a block of steps at a time
    (:func:`_truth_turning_block`; states mapped from and
    to the Python layout as :func:`_integrate_compiled` does). Every step's state goes to
    ``grid``; returns the states and the yaw moment at the output times."""
    from coursekeeper.engine.batch import setpoint_table

    n_x = autopilot.n_states
    y = np.zeros(N_LOOP_STATE)
    y[:8] = y_py[:8]
    if lag:
        y[8] = y_py[8]
    y[9:9 + n_x] = y_py[i_xc:]
    gain = np.zeros((3,) + load.gain.shape[1:], dtype=complex)
    for c, name in enumerate(TRUTH_CHANNELS):
        if name in load.channels:
            gain[c] = load.gain[load.channel_index(name)]
    g_re, g_im = np.ascontiguousarray(gain.real), np.ascontiguousarray(gain.imag)
    use_table = callable(setpoint)
    table = setpoint_table(setpoint, dt, n_steps) if use_table else np.zeros((1, 9))
    psi_d = 0.0 if use_table else float(setpoint)
    fn = _compiled_turning(autopilot.kernel_kind)
    fixed = (np.ascontiguousarray(autopilot.kernel_params(), dtype=float),
             np.ascontiguousarray(model.kernel_params(), dtype=float),
             np.ascontiguousarray(actuator.kernel_params(), dtype=float))
    n_out = n_steps // every + 1
    ys_out = np.empty((n_out, y_py.size))
    ds_out = np.empty(n_out)
    buf_y = np.empty((BLOCK_STEPS + 1, N_LOOP_STATE))
    buf_w = np.empty((BLOCK_STEPS + 1, 3))
    k0 = 0
    while k0 < n_steps:
        m = min(BLOCK_STEPS, n_steps - k0)
        fn(int(autopilot.kernel_kind), *fixed, y, g_re, g_im, load.omega, load.wave_number,
           load.phase, float(load.direction), float(np.cos(load.direction)),
           float(np.sin(load.direction)), psi_d, table, use_table, float(dt), k0, m,
           int(RESYNC_EVERY), buf_y, buf_w)
        j0 = 0 if k0 == 0 else 1  # the block's first row is the previous block's last
        block = buf_y[j0:m + 1]
        ys = np.empty((len(block), y_py.size))
        ys[:, :8] = block[:, :8]
        if lag:
            ys[:, 8] = block[:, 8]
        ys[:, i_xc:] = block[:, 9:9 + n_x]
        ds = buf_w[j0:m + 1, 2]
        grid.fold(ys, ds)
        steps = np.arange(k0 + j0, k0 + m + 1)
        keep = steps % every == 0
        ys_out[steps[keep] // every] = ys[keep]
        ds_out[steps[keep] // every] = ds[keep]
        k0 += m
    grid.finish()
    return ys_out, ds_out


def _turning_waves(load):
    """``w(t, y)``: the ``(sway, roll, yaw)`` loads (N, N m, N m) of a TurningLoad on the
    truth state ``y`` (its heading and its advance ``x cos(chi) + y sin(chi)``)."""
    rows = [load.channel_index(c) if c in load.channels else None for c in TRUTH_CHANNELS]
    c, s = np.cos(load.direction), np.sin(load.direction)

    def waves(t, y):
        f = load(t, y[I_PSI], y[I_X] * c + y[I_Y] * s)  # eqs 12-14 at beta = chi - psi
        return np.array([0.0 if i is None else f[i] for i in rows])

    return waves


def _integrate_python_turning(rhs, waves, autopilot, y, i_xc, dt, n_steps, every, grid):
    """:func:`_integrate_python` with the loads of each stage's own state, ``waves(t, y)``."""
    def f(t, x):
        return rhs(t, x, waves(t, x))

    n_out = n_steps // every + 1
    ys = np.empty((n_out, y.size))
    ds = np.empty(n_out)
    ys[0], ds[0] = y, waves(0.0, y)[2]
    grid.push(y, ds[0])
    for k in range(n_steps):
        y = rk4_step(f, k * dt, y, dt)
        y[i_xc:] = autopilot.project(y[i_xc:])
        d = waves((k + 1) * dt, y)[2]
        grid.push(y, d)
        if (k + 1) % every == 0:
            ys[(k + 1) // every], ds[(k + 1) // every] = y, d
    grid.finish()
    return ys, ds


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


__all__ = ["N_LOOP_STATE", "N_SUMS", "PARALLEL_SHIPS", "TIME_BLOCK", "TRUTH_CHANNELS",
           "simulate_truth", "simulate_truth_batch"]
