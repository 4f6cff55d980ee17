"""Batch simulation: many ships at once, with the physics of the single run.

:func:`simulate_batch` runs ``ships`` closed loops (each its own plant, sea
realisation, setpoint and controller settings; one controller kind per batch) by
fixed-step RK4. Every ship-step calls the kernels of :mod:`coursekeeper.engine.closed_loop`
(controllers, eq 9, machinery, RK4, the wave phase recurrence, metric terms) —
the very functions the single run and the autopilot classes use, so there is one
implementation of the model, not a copy. :func:`coursekeeper.engine.simulate.simulate` is
a batch of one.

Two engines run the same kernels:

* ``"numba"`` — one compiled loop (:func:`_lane_loop`) over blocks of
  :data:`LANES` ships (``prange``, all cores) and steps, specialised per
  controller kind and cached on disk; chosen automatically when numba is
  importable. The RK4 step of the ships of a block is one vectorised loop, a ship
  per vector lane; a batch of one runs the same loop with one lane;
* ``"numpy"`` — a Python loop over time with the kernels applied to arrays of ships.

Memory. The sea is evaluated inside the loop by the phase recurrence: no
per-ship table in time, O(ships x components). With ``output="metrics"`` no time
series is kept at all: the metrics of :mod:`coursekeeper.engine.metrics` are accumulated
while the loop runs (every step a sample, trapezoids over every step), so memory is
O(ships x components) whatever the duration. ``output="timeseries"`` stores the
state every ``output_dt``, shape ``(ships, n_t)`` per signal.

Floating point. The kernels compile with strict IEEE semantics (no fast-math) and
numpy's division rules. The exceptions: the sum of the wave components in the
compiled loop may be reassociated and its products fused (``fastmath`` on
:func:`~coursekeeper.engine.closed_loop.wave_table_advance` only) so that it vectorises, its
order being arbitrary
anyway; and compiled ``tanh`` is inline arithmetic within 2 ulp of numpy's
(:mod:`coursekeeper.numerics.elementary`). Every ship computes the same operations in the
same order wherever it sits in a batch, so ship ``i`` of a batch equals its
single run bit for bit; the two engines agree to rounding.
"""

from __future__ import annotations

import os
import types
from collections.abc import Callable, Sequence

import numpy as np

from coursekeeper.autopilots.base import (
    CONTROL_PARAMS,
    KIND_ASMC_NDO,
    KIND_NAMES,
    KIND_NDO,
    KIND_SMC,
    N_CONTROL_PARAMS,
    P_ETA,
    P_ETA_MAX,
    P_ETA_MIN,
    P_H1,
    P_H2,
    Autopilot,
)
from coursekeeper.autopilots.registry import kind_labels, signal_names
from coursekeeper.autopilots.sliding import clip_kernel, sliding_variable
from coursekeeper.engine.batch_common import (  # noqa: F401 - re-exported
    BatchResult,
    _column,
    _ships_of,
    _turning_loads,
    _wave_arrays,
    reference_samples,
    setpoint_table,
    step_counts,
)
from coursekeeper.engine.closed_loop import (
    RESYNC_EVERY,
    WAVE_ROWS,
    LoadPhasors,
    applied_rudder,
    closed_loop_rhs,
    controller_command,
    controller_initial_state,
    controller_project,
    disturbance_estimate,
    rk4_step,
    wave_table_advance,
    wave_table_init,
    wave_table_start,
)
from coursekeeper.engine.generic import needs_generic, simulate_generic
from coursekeeper.engine.metrics import (
    ACCUMULATORS,
    BASE_METRICS,
    N_ACC,
    metric_accumulate,
    metric_finish,
    metric_terms,
    metrics_from_accumulators,
)
from coursekeeper.engine.results import loop_signals
from coursekeeper.numerics import jit as _jit
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.steering import PLANT_PARAMS, SteeringModel
from coursekeeper.units import wrap
from coursekeeper.validation import InputError, one_of

OUTPUTS = ("metrics", "timeseries")
ENGINES = ("auto", "numba", "numpy")

USE_NUMBA: bool | None = None
"""None: use numba when it is importable; False: never (the numpy engine)."""

KIND_SIGNALS = signal_names()
"""Controller signals of each kind (the classes' ``signal_names``, from the registry)."""

prange = range  # replaced by numba.prange when the compiled loop is built
N_PLANT = len(PLANT_PARAMS)
N_ACT = 4


def numba_enabled() -> bool:
    """True when the ``"auto"`` engine is numba (importable and not disabled)."""
    return USE_NUMBA is not False and _jit.numba_available()


def resolve_engine(engine: str = "auto") -> str:
    """``"numba"`` or ``"numpy"`` for a requested engine.

    Parameters
    ----------
    engine : {"auto", "numba", "numpy"}, optional
        Requested engine; "auto" is numba when it is importable and enabled
        (:data:`USE_NUMBA`), else numpy; "numba" without numba installed is an
        :class:`~coursekeeper.validation.InputError`.
    """
    engine = one_of("engine", engine, ENGINES)
    if engine == "auto":
        return "numba" if numba_enabled() else "numpy"
    if engine == "numba" and not _jit.numba_available():
        raise InputError("engine='numba' needs numba, filelock and platformdirs "
                         "(pip install 'coursekeeper[fast]')")
    return engine








# --- the compiled loop (source in plain Python; built lazily by _compiled()) -----------
LANES = 8
"""Ships per block of the compiled loop: the width of one 512-bit vector of doubles
(two 256-bit ones). Eight ships' arithmetic is one set of vector instructions."""

# Rows of a block's lane table (rows x LANES): every per-ship number the step needs.
R_Y = 0  # state r, psi, delta, x0, x1 (5 rows)
R_SUMS = 5  # running metric sums of metric_accumulate (10 rows)
R_PREV = 15  # rudder of the previous sample
R_D0, R_DH, R_D1 = 16, 17, 18  # wave moment at t, t + dt/2, t + dt
R_SP = 19  # reference psi_d, r_d, rdot_d, each at t, t + dt/2, t + dt (9 rows)
R_P = 28  # controller parameters (N_CONTROL_PARAMS rows)
R_PL = R_P + N_CONTROL_PARAMS  # plant parameters (N_PLANT rows)
N_ROWS = R_PL + N_PLANT
if N_CONTROL_PARAMS != 22 or N_PLANT != 5:  # pragma: no cover - the helpers below spell these out
    raise ImportError("batch: _lane_params/_lane5 spell out the parameter layouts; update them")

WAVE_PAD = 8
"""Components are padded with zeros to a multiple of this (no scalar remainder loop)."""


_to_tuple = _jit.fixed_tuple  # a row's first n entries as a tuple (written out, compiled)


@_jit.kernel
def _lane5(a, r, g):
    """Rows ``r .. r+4`` of column ``g``, as a tuple (written out: no slice, so it vectorises)."""
    return a[r, g], a[r + 1, g], a[r + 2, g], a[r + 3, g], a[r + 4, g]


@_jit.kernel
def _lane10(a, r, g):
    """Rows ``r .. r+9`` of column ``g``, as a tuple."""
    return (a[r, g], a[r + 1, g], a[r + 2, g], a[r + 3, g], a[r + 4, g], a[r + 5, g],
            a[r + 6, g], a[r + 7, g], a[r + 8, g], a[r + 9, g])


@_jit.kernel
def _lane_params(a, r, g):
    """Rows ``r .. r+21`` of column ``g`` (a :data:`CONTROL_PARAMS` vector), as a tuple."""
    return (a[r, g], a[r + 1, g], a[r + 2, g], a[r + 3, g], a[r + 4, g], a[r + 5, g],
            a[r + 6, g], a[r + 7, g], a[r + 8, g], a[r + 9, g], a[r + 10, g], a[r + 11, g],
            a[r + 12, g], a[r + 13, g], a[r + 14, g], a[r + 15, g], a[r + 16, g],
            a[r + 17, g], a[r + 18, g], a[r + 19, g], a[r + 20, g], a[r + 21, g])


@_jit.kernel
def _lane_reference(a, r, g, stage):
    """Reference ``(psi_d, r_d, rdot_d)`` of RK4 stage ``stage`` (0: t, 1: t + dt/2,
    2: t + dt) from the 9 rows at ``r`` of column ``g``."""
    return a[r + stage, g], a[r + 3 + stage, g], a[r + 6 + stage, g]


@_jit.kernel
def _shifted(y, k, c):
    """Stage input of RK4: the state ``y`` plus ``c`` times the rates ``k`` (5 entries)."""
    return y[0] + c * k[0], y[1] + c * k[1], y[2] + c * k[2], y[3] + c * k[3], y[4] + c * k[4]


@_jit.kernel
def _rk4_combine(kind, p, y, k1, k2, k3, k4, w):
    """RK4 update ``y + w (k1 + 2 k2 + 2 k3 + k4)``, in :func:`rk4_step`'s order, projected."""
    r1 = y[0] + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
    psi1 = y[1] + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
    delta1 = y[2] + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
    x0_1 = y[3] + w * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])
    x1_1 = y[4] + w * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4])
    x0_1, x1_1 = controller_project(kind, p, x0_1, x1_1)
    return r1, psi1, delta1, x0_1, x1_1


def _lane_loop(kind, params, plants, act_row, omega_e, cos_amp, sin_amp, phase, y0,
               setpoints, sp_table, use_table, dt, n_steps, every, resync, out_y, out_d,
               store, out_psi, trace, acc, n_lanes):
    """All ships, all steps (compiled with numba, one specialisation per controller kind).

    Ships go in blocks of ``n_lanes`` (:data:`LANES`, fewer for a smaller batch),
    one block per ``prange`` iteration. A block keeps every per-ship number in one
    lane table (rows x :data:`LANES`, ships along the rows) and every ship's wave
    phasors in a ``(6, n)`` table. Each step

    1. advances each ship's phasors (:func:`~coursekeeper.engine.closed_loop.wave_table_advance`,
       vectorised over the
       components), giving the wave moment at ``t + dt/2`` and ``t + dt``;
    2. runs one loop over the ships of the block whose body is the whole RK4 step
       of one ship: :func:`~coursekeeper.engine.closed_loop.closed_loop_rhs` four times,
       combined in the order of :func:`~coursekeeper.engine.closed_loop.rk4_step`, and the
       metric sums. The body is branch-free arithmetic (``tanh`` inline, see
       :mod:`coursekeeper.numerics.elementary`), so the compiler vectorises that loop: the
       eight ships of a block advance in the lanes of one vector.

    The lane table has a fixed width so that its rows lie a known distance apart
    (the compiler can then prove the loop safe to vectorise); the number of ships
    is a run-time ``n_lanes`` so that a batch of one runs the same loop, scalar.
    Each ship computes exactly what it computes alone: same operations, same order.
    An incomplete last block repeats its last ship (computed again, the same values
    stored again). With ``trace`` the heading of every step goes to ``out_psi``
    ``(ships, n_steps + 1)``; the metric sums go to ``acc`` whatever is stored.
    """
    n_ships = params.shape[0]
    n = omega_e.shape[1]
    act = _to_tuple(act_row, N_ACT)
    max_angle = act[0]
    last_row = sp_table.shape[0] - 1
    h = 0.5 * dt
    w = dt / 6.0
    n_blocks = (n_ships + n_lanes - 1) // n_lanes
    n_pad = -(-n // WAVE_PAD) * WAVE_PAD
    for block in prange(n_blocks):
        i0 = n_lanes * block
        lane = np.zeros((N_ROWS, LANES))
        waves = np.zeros((LANES, WAVE_ROWS, n_pad))
        for g in range(n_lanes):
            i = min(i0 + g, n_ships - 1)
            for q in range(N_CONTROL_PARAMS):
                lane[R_P + q, g] = params[i, q]
            for q in range(N_PLANT):
                lane[R_PL + q, g] = plants[i, q]
            for q in range(5):
                lane[R_Y + q, g] = y0[i, q]
            for q in range(3):
                lane[R_SP + q, g] = setpoints[i]  # rate and acceleration rows stay zero
            lane[R_D0, g] = wave_table_init(waves[g], omega_e[i], cos_amp[i], sin_amp[i],
                                            phase[i], dt)
            if store:
                for q in range(5):
                    out_y[i, 0, q] = lane[R_Y + q, g]
                out_d[i, 0] = lane[R_D0, g]
            if trace:
                out_psi[i, 0] = lane[R_Y + 1, g]
        for k in range(n_steps):
            for g in range(n_lanes):
                lane[R_DH, g], lane[R_D1, g] = wave_table_advance(waves[g])
            if use_table:
                row = min(k, last_row)  # never out of bounds, even if loads are hoisted
                for g in range(n_lanes):
                    for q in range(9):
                        lane[R_SP + q, g] = sp_table[row, q]
            first = k == 0
            for g in range(n_lanes):  # vectorised: one ship per lane
                p = _lane_params(lane, R_P, g)
                plant = _lane5(lane, R_PL, g)
                y = _lane5(lane, R_Y, g)
                sp0 = _lane_reference(lane, R_SP, g, 0)
                sp_half = _lane_reference(lane, R_SP, g, 1)
                sp1 = _lane_reference(lane, R_SP, g, 2)
                d0, d_half, d1 = lane[R_D0, g], lane[R_DH, g], lane[R_D1, g]
                k1 = closed_loop_rhs(kind, p, plant, act, y[0], y[1], y[2], y[3], y[4], d0, sp0)
                s = _shifted(y, k1, h)
                k2 = closed_loop_rhs(kind, p, plant, act, s[0], s[1], s[2], s[3], s[4], d_half,
                                     sp_half)
                s = _shifted(y, k2, h)
                k3 = closed_loop_rhs(kind, p, plant, act, s[0], s[1], s[2], s[3], s[4], d_half,
                                     sp_half)
                s = _shifted(y, k3, dt)
                k4 = closed_loop_rhs(kind, p, plant, act, s[0], s[1], s[2], s[3], s[4], d1, sp1)
                sums = metric_accumulate(kind, p, y, k1[5], d0, sp0[0], lane[R_PREV, g],
                                   _lane10(lane, R_SUMS, g), first, max_angle)
                for q in range(10):
                    lane[R_SUMS + q, g] = sums[q]
                lane[R_PREV, g] = k1[5]
                y1 = _rk4_combine(kind, p, y, k1, k2, k3, k4, w)
                for q in range(5):
                    lane[R_Y + q, g] = y1[q]
                lane[R_D0, g] = d1
            if (k + 1) % resync == 0:
                for g in range(n_lanes):
                    i = min(i0 + g, n_ships - 1)
                    lane[R_D0, g] = wave_table_start(waves[g], omega_e[i], cos_amp[i],
                                                     sin_amp[i], phase[i], (k + 1) * dt)
            if store and (k + 1) % every == 0:
                m = (k + 1) // every
                for g in range(n_lanes):
                    i = min(i0 + g, n_ships - 1)
                    for q in range(5):
                        out_y[i, m, q] = lane[R_Y + q, g]
                    out_d[i, m] = lane[R_D0, g]
            if trace:
                for g in range(n_lanes):
                    out_psi[min(i0 + g, n_ships - 1), k + 1] = lane[R_Y + 1, g]
        for g in range(n_lanes):
            i = i0 + g
            if i < n_ships:
                sp0 = _lane_reference(lane, R_SP, g, 0)
                if use_table:
                    row = min(n_steps, last_row)
                    sp0 = sp_table[row, 0], sp_table[row, 3], sp_table[row, 6]
                metric_finish(kind, _lane_params(lane, R_P, g), act, _lane5(lane, R_Y, g),
                        lane[R_D0, g], sp0, lane[R_PREV, g], _lane10(lane, R_SUMS, g),
                        max_angle, acc[i])


_COMPILED: dict = {}


_jit.label_kinds(kind_labels())  # the compile notices name the autopilot of each loop


def _serial_twin(fn):
    """A copy of ``fn`` under another name: numba's disk cache keys its entries by the
    function's name and signature, not by compile flags, so the serial build of the loop
    must not share the parallel build's cache entries."""
    twin = types.FunctionType(fn.__code__, fn.__globals__, f"{fn.__name__}_serial",
                              fn.__defaults__, fn.__closure__)
    twin.__qualname__ = f"{fn.__qualname__}_serial"
    twin.__doc__ = fn.__doc__
    return twin


def _compiled(kind: int, parallel: bool = True):
    """The compiled loop :func:`_lane_loop` for one controller kind (entry point).

    The kind is compiled in as a constant (a ``Literal[int]`` signature), so the
    controller dispatch disappears from the loop. Each kind compiles on first use,
    or loads from the disk cache, while the LLVM inlining threshold is raised.

    Two builds: ``parallel`` runs the blocks of ships on every core (``prange``); the
    serial build, for a batch of one block (a single run, up to :data:`LANES` ships), has
    nothing to share out and compiles in about half the time (measured: 5.2 s against
    8.2 s for the first kind, 1.3 s against 3.6 s for each further one), which is most of
    a first ``coursekeeper paper`` run. Both run the same operations in the same order
    for each ship.
    """
    key = (int(kind), bool(parallel))
    if key not in _COMPILED:
        numba = _jit.import_numba()
        globals()["prange"] = numba.prange
        name = "parallel" if parallel else "serial"
        if name not in _COMPILED:
            fn = _lane_loop if parallel else _serial_twin(_lane_loop)
            _COMPILED[name] = _jit.njit(fn, parallel=parallel, fastmath={"contract"})
        dispatcher = _COMPILED[name]
        f2, f3 = numba.float64[:, ::1], numba.float64[:, :, ::1]
        f1, i64 = numba.float64[::1], numba.int64
        sig = (numba.types.literal(key[0]), f2, f2, f1, f2, f2, f2, f2, f2, f1, f2,
               numba.boolean, numba.float64, i64, i64, i64, f3, f2, numba.boolean, f2,
               numba.boolean, f2, i64)
        with _jit.inline_threshold():
            _COMPILED[key] = _jit.compile_locked(dispatcher, sig)
    return _COMPILED[key]


def _numpy_loop(kind, params, plants, act, omega_e, cos_amp, sin_amp, phase, y0, setpoints,
                sp_table, use_table, dt, n_steps, every, resync, out_y, out_d, store, out_psi,
                trace, acc):
    """Same as :func:`_lane_loop`, vectorised over ships with numpy, looping over time."""
    p, plant = params.T, plants.T  # p[P_X] is an array of ships
    max_angle = act[0]
    waves = LoadPhasors(omega_e, cos_amp, sin_amp, phase, dt)
    d0 = waves.value()
    r, psi, delta, x0, x1 = (y0[:, q].copy() for q in range(5))
    sp0 = sp_half = sp1 = (setpoints, 0.0, 0.0)
    if store:
        out_y[:, 0] = y0
        out_d[:, 0] = d0
    if trace:
        out_psi[:, 0] = y0[:, 1]
    zeros = np.zeros(len(r))
    sum_e2, sum_del2, max_e, max_del, n_sat, travel, sum_err, sum_d = (zeros.copy()
                                                                       for _ in range(8))
    first_e2 = first_del2 = prev = zeros
    for k in range(n_steps):
        d_half, d1 = waves.advance()
        if use_table:
            row = sp_table[k]
            sp0, sp_half, sp1 = (row[0], row[3], row[6]), (row[1], row[4], row[7]), \
                (row[2], row[5], row[8])
        r1, psi1, delta1, x0_1, x1_1, applied = rk4_step(
            kind, p, plant, act, r, psi, delta, x0, x1, d0, d_half, d1, sp0, sp_half, sp1, dt)
        d_hat = disturbance_estimate(kind, p, x0, x1, r)
        e2, del2, abs_e, abs_del, sat, abs_err, abs_d = metric_terms(
            wrap(psi - sp0[0]), applied, d0, d_hat, max_angle)
        sum_e2 += e2
        sum_del2 += del2
        np.maximum(max_e, abs_e, out=max_e)
        np.maximum(max_del, abs_del, out=max_del)
        n_sat += sat
        sum_err += abs_err
        sum_d += abs_d
        if k == 0:
            first_e2, first_del2 = e2, del2
        else:
            travel += np.abs(applied - prev)
        prev = applied
        r, psi, delta, x0, x1 = (np.broadcast_to(v, zeros.shape) for v in
                                 (r1, psi1, delta1, x0_1, x1_1))
        if (k + 1) % resync == 0:
            waves.resync((k + 1) * dt)
            d1 = waves.value()
        d0 = d1
        if store and (k + 1) % every == 0:
            m = (k + 1) // every
            out_y[:, m] = np.stack([r, psi, delta, x0, x1], axis=-1)
            out_d[:, m] = d0
        if trace:
            out_psi[:, k + 1] = psi
    if use_table:
        sp0 = sp_table[n_steps, 0], sp_table[n_steps, 3], sp_table[n_steps, 6]
    cmd = controller_command(kind, p, x0, x1, r, psi, sp0)
    applied = applied_rudder(delta, cmd, act)
    d_hat = disturbance_estimate(kind, p, x0, x1, r)
    e2, del2, abs_e, abs_del, sat, abs_err, abs_d = metric_terms(
        wrap(psi - sp0[0]), applied, d0, d_hat, max_angle)
    columns = (sum_e2 + e2, first_e2, e2, sum_del2 + del2, first_del2, del2,
               np.maximum(max_e, abs_e), np.maximum(max_del, abs_del), n_sat + sat,
               travel + np.abs(applied - prev), sum_err + abs_err, sum_d + abs_d)
    acc[:] = np.stack(np.broadcast_arrays(*columns), axis=-1)


def run_engine(kind: int, params, plants, act, waves, y0, setpoints, sp_table, dt: float,
               n_steps: int, every: int, store: bool, engine: str = "auto", psi_trace=None):
    """Low-level entry: integrate prepared arrays; returns ``(y_out, d_out, acc)``.

    Parameters
    ----------
    kind : int
        Controller kind (``KIND_*``).
    params : ndarray, shape (ships, N_CONTROL_PARAMS)
        Controller parameter rows.
    plants : ndarray, shape (ships, 5)
        Plant rows (:data:`~coursekeeper.ship.steering.PLANT_PARAMS`).
    act : ndarray, shape (4,)
        Actuator (:data:`~coursekeeper.ship.actuator.ACTUATOR_PARAMS`).
    waves : tuple of 4 ndarray, each shape (ships, n)
        ``omega_e`` (rad/s), ``cos_amp``, ``sin_amp`` (N m), ``phase`` (rad).
    y0 : ndarray, shape (ships, 5)
        Initial ``(r, psi, delta, x0, x1)``.
    setpoints : ndarray, shape (ships,)
        Constant setpoints, rad (ignored if ``sp_table`` is given).
    sp_table : ndarray, shape (n_steps + 1, 9), or None
        Shared heading reference from :func:`setpoint_table`.
    dt : float
        Step, s.
    n_steps, every : int
        Steps, and steps between stored samples.
    store : bool
        Keep the state every ``every`` steps.
    engine : {'auto', 'numba', 'numpy'}
    psi_trace : ndarray, shape (ships, n_steps + 1), optional
        Receives the heading of every step, rad (the step-response metrics of a
        single run; a batch keeps none, so that its memory stays bounded).

    Returns
    -------
    y_out : ndarray, shape (ships, n_t, 5), or (ships, 0, 5) without ``store``
    d_out : ndarray, shape (ships, n_t), or (ships, 0)
    acc : ndarray, shape (ships, N_ACC)
        Streaming-metric accumulators (:data:`~coursekeeper.engine.metrics.ACCUMULATORS`),
        every step a sample, whatever is stored.
    """
    n_ships = np.shape(params)[0]
    trace = psi_trace is not None
    if trace and (np.shape(psi_trace) != (n_ships, n_steps + 1) or psi_trace.dtype != float
                  or not psi_trace.flags.c_contiguous):
        raise ValueError(f"psi_trace must be a C-contiguous float array of shape "
                         f"{(n_ships, n_steps + 1)}, got {np.shape(psi_trace)}")
    out_psi = psi_trace if trace else np.zeros((n_ships, 0))
    if resolve_engine(engine) == "numpy":
        return _run(_numpy_loop, kind, params, plants, act, waves, y0, setpoints, sp_table, dt,
                    n_steps, every, store, out_psi, trace)
    n_lanes = min(LANES, n_ships)
    parallel = n_ships > LANES and numba_threads() > 1  # one block: nothing to share out
    return _run(_compiled(int(kind), parallel), kind, params, plants, act, waves, y0, setpoints,
                sp_table, dt, n_steps, every, store, out_psi, trace, n_lanes)


def _run(loop, kind, params, plants, act, waves, y0, setpoints, sp_table, dt, n_steps, every,
         store, out_psi, trace, *extra):
    n_ships = params.shape[0]
    n_out = n_steps // every + 1 if store else 0
    out_y = np.zeros((n_ships, n_out, 5))
    out_d = np.zeros((n_ships, n_out))
    acc = np.zeros((n_ships, N_ACC))
    use_table = sp_table is not None
    table = np.ascontiguousarray(sp_table if use_table else np.zeros((1, 9)), dtype=float)
    if table.ndim != 2 or table.shape[1] != 9:
        raise ValueError(f"sp_table must have 9 columns (setpoint_table), got {table.shape}")
    loop(int(kind), np.ascontiguousarray(params, dtype=float),
         np.ascontiguousarray(plants, dtype=float), np.ascontiguousarray(act, dtype=float),
         *(np.ascontiguousarray(w, dtype=float) for w in waves),
         np.ascontiguousarray(y0, dtype=float), np.ascontiguousarray(setpoints, dtype=float),
         table, bool(use_table), float(dt), int(n_steps), int(every), int(RESYNC_EVERY),
         out_y, out_d, bool(store), out_psi, bool(trace), acc, *extra)
    return out_y, out_d, acc


# --- the public API ------------------------------------------------------------------------




def _controller(autopilots):
    """``(kind, params (m, N), initial states (m, 2))`` from the accepted forms."""
    if isinstance(autopilots, Autopilot):
        autopilots = [autopilots]
    if (isinstance(autopilots, tuple) and len(autopilots) == 2
            and isinstance(autopilots[0], (int, np.integer, str))):
        kind, params = autopilots
        if isinstance(kind, str):
            names = {v: k for k, v in KIND_NAMES.items()}
            kind = names[one_of("autopilot kind", kind, tuple(names))]
        if int(kind) not in KIND_NAMES:
            raise InputError(f"autopilot kind must be one of {sorted(KIND_NAMES)}, got {kind!r}")
        params = np.atleast_2d(np.asarray(params, dtype=float))
        if params.ndim != 2 or params.shape[1] != N_CONTROL_PARAMS:
            raise InputError(f"autopilot params must have shape (ships, {N_CONTROL_PARAMS}) "
                             f"laid out as CONTROL_PARAMS, got {params.shape}")
        if not np.all(np.isfinite(params)):
            raise InputError("autopilot params must be finite")
        return int(kind), params, controller_initial_state(int(kind), params)
    autopilots = list(autopilots)
    if not autopilots or not all(isinstance(a, Autopilot) for a in autopilots):
        raise InputError(f"autopilots must be Autopilot objects, got {autopilots!r}")
    kinds = {a.kernel_kind for a in autopilots}
    if None in kinds:
        missing = sorted({type(a).__name__ for a in autopilots if a.kernel_kind is None})
        raise InputError(f"every autopilot must have a batch kernel (kernel_kind), got {missing}")
    if len(kinds) > 1:
        raise InputError(f"one controller kind per batch, got {sorted(kinds)}")
    params = np.stack([a.kernel_params() for a in autopilots])
    x = np.zeros((len(autopilots), 2))
    for i, a in enumerate(autopilots):
        x[i, : a.n_states] = a.initial_state()
    return kinds.pop(), params, x






def _turning_batch(kind, params, plants, act, loads, y0, setpoints, schedule, table, dt,
                   n_steps, every, store, engine, max_angle):
    """The lanes of a batch in TurningLoads: states ``(ships, n_t, 6)``, moments, metrics.

    ``"numba"``: each ship runs the single run's compiled loop
    (:func:`coursekeeper.engine.turning_loop.turning_blocks`) and its metrics are folded by
    the single run's :class:`~coursekeeper.engine.metrics.StepSamples`, so ship ``i``
    equals its single run bit for bit. ``"numpy"``: the same stages vectorised over ships
    (:func:`coursekeeper.engine.turning_loop.numpy_turning_chunks`), equal to rounding.
    """
    from coursekeeper.engine.metrics import StepSamples
    from coursekeeper.engine.turning_loop import (
        N_TURNING_STATE,
        StackedTurningLoads,
        numpy_turning_chunks,
        turning_blocks,
    )

    n_ships = len(loads)
    n_out = n_steps // every + 1 if store else 0
    out_y = np.zeros((n_ships, n_out, N_TURNING_STATE))
    out_d = np.zeros((n_ships, n_out))
    y6 = np.zeros((n_ships, N_TURNING_STATE))
    y6[:, :5] = y0

    def signals_of(i):
        setpoint = setpoints[i] if schedule is None else schedule

        def signals(t, y, d):
            ref = tuple(a[None] for a in reference_samples(setpoint, t))
            sig = _batch_signals(kind, params[i:i + 1], act, t, y[None], d[None], ref)
            return {name: v[0] for name, v in sig.items()}
        return signals

    grids = [StepSamples(signals_of(i), 5, max_angle, dt, n_steps, False)
             for i in range(n_ships)]

    def take(i, k_first, ys, ds):
        grids[i].fold(ys[:, :5], ds)
        if store:
            steps = np.arange(k_first, k_first + len(ds))
            keep = steps % every == 0
            out_y[i, steps[keep] // every] = ys[keep]
            out_d[i, steps[keep] // every] = ds[keep]

    if engine == "numba":
        for i in range(n_ships):
            y = y6[i].copy()
            for k_first, ys, ds in turning_blocks(kind, params[i], plants[i], act, y, loads[i],
                                                  setpoints[i], table, dt, n_steps):
                take(i, k_first, ys, ds)
    else:
        for k_first, ys, ds in numpy_turning_chunks(
                kind, np.ascontiguousarray(params), np.ascontiguousarray(plants), act, y6,
                StackedTurningLoads(loads), setpoints, table, dt, n_steps):
            for i in range(n_ships):
                take(i, k_first, ys[i], ds[i])
    for g in grids:
        g.finish()
    acc = np.stack([g.stream.acc for g in grids])
    with_ndo = kind in (KIND_ASMC_NDO, KIND_NDO)
    return out_y, out_d, metrics_from_accumulators(acc, dt, n_steps, with_ndo)




def _batch_signals(kind, params, act, t, y, d, ref) -> dict:
    """Every logged signal from stored states, vectorised over ships and time.

    ``ref`` is the reference ``(psi_d, r_d, rdot_d)``, each ``(ships, time)``.
    """
    r, psi, delta, x0, x1 = (y[..., q] for q in range(5))
    psi_d = ref[0]
    p = params.T[:, :, None]
    cmd = np.asarray(controller_command(kind, p, x0, x1, r, psi, ref), dtype=float)
    signals = {}  # the controller's own, from its kernels (the classes' diagnostics)
    names = KIND_SIGNALS[kind]
    if "s" in names:
        signals["s"] = sliding_variable(r, psi, psi_d, ref[1], p[P_H1], p[P_H2])
        eta = p[P_ETA] if kind == KIND_SMC else clip_kernel(x0, p[P_ETA_MIN], p[P_ETA_MAX])
        signals["eta_hat"] = np.broadcast_to(eta, r.shape).copy()
    if "d_hat" in names:
        signals["d_hat"] = disturbance_estimate(kind, p, x0, x1, r)
    if "integral" in names:
        signals["integral"] = x0
    return loop_signals(psi, r, psi_d, cmd, applied_rudder(delta, cmd, act), d, signals)


def simulate_batch(
    plants: SteeringModel | Sequence[SteeringModel],
    autopilots,
    *,
    loads=None,
    actuator: RudderActuator | None = None,
    duration: float = 600.0,
    dt: float = 0.01,
    setpoints: float | Sequence[float] | np.ndarray | Callable = 0.0,
    psi0: float | Sequence[float] | np.ndarray = 0.0,
    r0: float | Sequence[float] | np.ndarray = 0.0,
    output: str = "metrics",
    output_dt: float | None = None,
    engine: str = "auto",
) -> BatchResult:
    """Simulate many ships at once by fixed-step RK4, with the single run's physics.

    Every input is either one value shared by all ships or one per ship; the
    number of ships is the common length.

    Parameters
    ----------
    plants : SteeringModel, Plant, or a sequence of them
        The ships steered (eq 9), or a user's :class:`~coursekeeper.ship.plant.Plant`.
    autopilots : Autopilot, sequence of Autopilot, or (kind, params)
        Controllers of one kind (``kernel_kind``) with per-ship settings; or an
        integer kind (``KIND_*``) or name ('smc', 'asmc', 'asmc_ndo', 'pid', 'ndo')
        with a parameter array of shape ``(ships, N_CONTROL_PARAMS)`` laid out as
        :data:`~coursekeeper.autopilots.base.CONTROL_PARAMS` (rad units). Autopilots
        without a ``kernel_kind`` (a user's law) or a Plant go down the generic numpy path
        (:func:`coursekeeper.engine.generic.simulate_generic`: one instance for all
        ships, or a list of one class grouped by instance; ``engine`` is then
        ignored, ``info["engine"]`` is ``"generic"``).
    loads : WaveLoad, sequence of WaveLoad or of TurningLoad, tuple of four arrays, or None
        Wave yaw moment of each ship (eq 14), its own sea realisation; components
        may differ in number (zero-padded). Four ``(ships, n)`` arrays
        ``(omega_e, cos_amp, sin_amp, phase)`` avoid building WaveLoad objects.
        TurningLoads (all ships, not mixed with WaveLoads; each with a ``"yaw"`` channel)
        follow each ship's heading: each ship runs the single run's compiled loop
        (:func:`coursekeeper.engine.turning_loop.turning_blocks`) and its metrics are
        folded as the single run folds them, so ship ``i`` equals
        :func:`~coursekeeper.engine.simulate.simulate` in its load bit for bit (its
        advance along the waves is the signal ``wave_advance``, m); the numpy engine
        runs the same stages vectorised over ships (equal to rounding). None: calm water.
    actuator : RudderActuator, optional
        Rudder machinery shared by all ships (35 deg saturation only by default).
    duration : float
        Length of each run, s.
    dt : float
        RK4 step, s.
    setpoints : float, array of shape (ships,), or callable
        Heading setpoint of each ship, rad, or one schedule ``psi_d(t)`` for all (a
        course-changing reference with ``rate`` and ``acceleration`` is fed forward,
        :func:`reference_samples`).
    psi0, r0 : float or array of shape (ships,)
        Initial heading (rad) and yaw rate (rad/s).
    output : {'metrics', 'timeseries'}
        Metrics only (no time series kept, memory independent of the duration), or
        also the signals every ``output_dt``.
    output_dt : float, optional
        Interval between stored samples, s (a multiple of ``dt``; default ``dt``).
    engine : {'auto', 'numba', 'numpy'}
        Compiled loop (auto when numba is installed) or numpy over ships.

    Returns
    -------
    BatchResult
    """
    if needs_generic(plants, autopilots):  # a law without a kernel, or a user's plant
        one_of("engine", engine, ENGINES)
        return simulate_generic(plants, autopilots, loads=loads, actuator=actuator,
                                duration=duration, dt=dt, setpoints=setpoints, psi0=psi0,
                                r0=r0, output=output, output_dt=output_dt)
    output = one_of("output", output, OUTPUTS)
    n_steps, every = step_counts(duration, dt, output_dt)
    engine = resolve_engine(engine)
    kind, params, x_init = _controller(autopilots)
    plants = [plants] if isinstance(plants, SteeringModel) else list(plants)
    if not plants or not all(isinstance(pl, SteeringModel) for pl in plants):
        raise InputError(f"plants must be SteeringModel objects, got {plants!r}")
    turning = _turning_loads(loads)
    waves = _wave_arrays(None if turning is not None else loads)
    actuator = RudderActuator() if actuator is None else actuator
    if not isinstance(actuator, RudderActuator):
        raise InputError(f"actuator must be a RudderActuator, got {actuator!r}")
    table = None
    schedule = setpoints if callable(setpoints) else None
    if callable(setpoints):
        table = setpoint_table(setpoints, dt, n_steps)
        setpoints = 0.0
    sizes = [np.size(setpoints), np.size(psi0), np.size(r0)]
    n_ships = _ships_of(len(plants), len(params), len(waves[0]) if turning is None else
                        len(turning), *sizes)

    def rows(a):
        return np.broadcast_to(a, (n_ships,) + a.shape[1:]) if len(a) == 1 else a

    params, x_init = rows(params), rows(x_init)
    plant_rows = rows(np.stack([pl.kernel_params() for pl in plants]))
    waves = tuple(rows(w) for w in waves)
    y0 = np.zeros((n_ships, 5))
    y0[:, 0] = _column("r0", r0, n_ships)
    y0[:, 1] = _column("psi0", psi0, n_ships)
    y0[:, 3:] = x_init
    sp = _column("setpoints", setpoints, n_ships)
    store = output == "timeseries"
    act = actuator.kernel_params()
    with_ndo = kind in (KIND_ASMC_NDO, KIND_NDO)
    extra = {}
    if turning is None:
        y_out, d_out, acc = run_engine(kind, params, plant_rows, act, waves, y0, sp, table, dt,
                                       n_steps, every, store, engine)
        metrics = metrics_from_accumulators(acc, dt, n_steps, with_ndo)
        n_components = waves[0].shape[1]
    else:
        turning = turning * n_ships if len(turning) == 1 else turning
        y_out, d_out, metrics = _turning_batch(kind, np.asarray(params), plant_rows, act,
                                               turning, y0, sp, schedule, table, dt, n_steps,
                                               every, store, engine, actuator.max_angle)
        extra["wave_advance"] = y_out[..., 5]
        y_out = y_out[..., :5]
        n_components = max(ld.n_components for ld in turning)
    info = {"engine": engine, "dt": dt, "duration": n_steps * dt, "steps": n_steps,
            "ships": n_ships, "kind": KIND_NAMES[kind], "n_components": n_components,
            "output": output, "control_params": CONTROL_PARAMS,
            "wave_load": "fixed" if turning is None else "turning"}
    if not store:
        return BatchResult(metrics, None, {}, actuator.max_angle, info)
    t = np.arange(0, n_steps + 1, every) * dt
    if table is None:
        ref = (np.broadcast_to(sp[:, None], (n_ships, len(t))).copy(),) + \
            (np.zeros((n_ships, len(t))),) * 2
    else:
        rows_out = np.arange(len(t)) * every
        ref = tuple(np.broadcast_to(table[rows_out, c], (n_ships, len(t))).copy()
                    for c in (0, 3, 6))
    signals = _batch_signals(kind, np.asarray(params), act, t, y_out, d_out, ref)
    signals.update(extra)
    info["output_dt"] = every * dt
    return BatchResult(metrics, t, signals, actuator.max_angle, info)


def numba_threads() -> int:
    """Threads the compiled loop uses (numba's default: the number of cores)."""
    if not numba_enabled():
        return 1
    numba = _jit.import_numba()

    return int(numba.get_num_threads())


def cpu_count() -> int:
    """Cores available to this process."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


__all__ = ["ACCUMULATORS", "BASE_METRICS", "ENGINES", "KIND_SIGNALS", "LANES", "N_ACT", "N_PLANT",
           "N_ROWS", "OUTPUTS", "R_D0", "R_D1", "R_DH", "R_P", "R_PL", "R_PREV", "R_SP", "R_SUMS",
           "R_Y", "USE_NUMBA", "WAVE_PAD", "BatchResult", "cpu_count", "numba_enabled",
           "numba_threads", "reference_samples", "resolve_engine", "run_engine",
           "setpoint_table", "simulate_batch",
           "step_counts"]
