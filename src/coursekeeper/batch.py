"""Batch simulation: many ships at once, with the physics of the single run.

:func:`simulate_batch` runs ``ships`` closed loops (each its own plant, sea
realisation, setpoint and controller settings; one controller kind per batch) by
fixed-step RK4. Every ship-step calls the kernels of :mod:`coursekeeper.closed_loop`
(controllers, eq 9, machinery, RK4, the wave phase recurrence, metric terms) —
the very functions the single run and the autopilot classes use, so there is one
implementation of the model, not a copy. :func:`coursekeeper.simulate.simulate` is
a batch of one.

Two backends run the same kernels:

* ``"numba"`` — one compiled loop over ships (``prange``, all cores) and steps,
  specialised per controller kind and cached on disk; chosen automatically when
  numba is importable. Batches of at least :data:`GROUP` ships advance four ships
  together, their RK4 stages interleaved (:func:`_group_loop`); smaller ones, the
  single run among them, one ship per iteration (:func:`_ship_loop`);
* ``"numpy"`` — a Python loop over time with the kernels applied to arrays of ships.

Memory. The sea is evaluated inside the loop by the phase recurrence: no
per-ship table in time, O(ships x components). With ``output="metrics"`` no time
series is kept at all: the metrics of :mod:`coursekeeper.metrics` are accumulated
while the loop runs (every step a sample, trapezoids over every step), so memory is
O(ships x components) whatever the duration. ``output="timeseries"`` stores the
state every ``output_dt``, shape ``(ships, n_t)`` per signal.

Floating point. The kernels compile with strict IEEE semantics (no fast-math) and
numpy's division rules. The one exception is the sum of the wave components in the
compiled loop, which may be reassociated (``fastmath={"reassoc"}`` on that sum only)
so that it vectorises; its order is arbitrary anyway, and the numpy backend sums in
numpy's own order. Both backends and every ship position agree to rounding.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import _jit
from .actuator import RudderActuator
from .autopilot import (
    CONTROL_PARAMS,
    KIND_ASMC,
    KIND_ASMC_NDO,
    KIND_NAMES,
    KIND_NDO,
    KIND_PID,
    KIND_SMC,
    N_CONTROL_PARAMS,
    P_ETA,
    P_ETA_MAX,
    P_ETA_MIN,
    P_H1,
    P_H2,
    Autopilot,
)
from .closed_loop import (
    RESYNC_EVERY,
    LoadPhasors,
    applied_rudder,
    closed_loop_rhs,
    controller_command,
    controller_initial_state,
    controller_project,
    disturbance_estimate,
    metric_terms,
    phasor_rotate,
    phasor_rotation,
    phasor_start,
    rk4_step,
)
from .labelled import SignalAttributes
from .metrics import BASE_METRICS, metrics_from_sums
from .sliding import clip_kernel, sliding_variable
from .steering import PLANT_PARAMS, SteeringModel
from .units import wrap, wrap_angle
from .validation import one_of, positive
from .wave_load import WaveLoad

OUTPUTS = ("metrics", "timeseries")
BACKENDS = ("auto", "numba", "numpy")

USE_NUMBA: bool | None = None
"""None: use numba when it is importable; False: never (the numpy backend)."""

ACCUMULATORS = ("sum_e2", "first_e2", "last_e2", "sum_delta2", "first_delta2", "last_delta2",
                "max_abs_e", "max_abs_delta", "n_saturated", "travel", "sum_abs_err",
                "sum_abs_d")
"""Per-ship running sums of the streaming metrics (every step a sample)."""
N_ACC = len(ACCUMULATORS)

KIND_SIGNALS = {
    KIND_SMC: ("s", "eta_hat"),
    KIND_ASMC: ("s", "eta_hat"),
    KIND_ASMC_NDO: ("s", "eta_hat", "d_hat"),
    KIND_PID: ("integral",),
    KIND_NDO: ("d_hat",),
}
"""Controller signals of each kind (as the autopilot classes' ``diagnostics``)."""

prange = range  # replaced by numba.prange when the compiled loop is built
N_PLANT = len(PLANT_PARAMS)
N_ACT = 4


def numba_enabled() -> bool:
    """True when the ``"auto"`` backend is numba (importable and not disabled)."""
    return USE_NUMBA is not False and _jit.numba_available()


def resolve_backend(backend: str = "auto") -> str:
    """``"numba"`` or ``"numpy"`` for a requested backend."""
    backend = one_of("backend", backend, BACKENDS)
    if backend == "auto":
        return "numba" if numba_enabled() else "numpy"
    if backend == "numba" and not _jit.numba_available():
        raise ValueError("backend='numba' needs numba installed (pip install numba)")
    return backend


def step_counts(duration: float, dt: float, output_dt: float | None) -> tuple[int, int]:
    """Number of steps and steps between stored samples, with clear errors.

    Parameters
    ----------
    duration, dt : float
        Length of the run and step, s (a whole number of steps).
    output_dt : float or None
        Interval between stored samples, s (a multiple of ``dt``; None: ``dt``).
    """
    duration, dt = positive("duration", duration), positive("dt", dt)
    n_steps = int(round(duration / dt))
    if n_steps < 1 or abs(n_steps * dt - duration) > 1e-9 * duration:
        raise ValueError(f"duration must be a whole number of steps dt={dt!r}, got {duration!r}")
    every = 1 if output_dt is None else int(round(positive("output_dt", output_dt) / dt))
    if every < 1 or abs(every * dt - (output_dt or dt)) > 1e-9 * dt:
        raise ValueError(f"output_dt must be a multiple of dt={dt!r}, got {output_dt!r}")
    return n_steps, every


def setpoint_table(psi_d_of_t: Callable, dt: float, n_steps: int) -> np.ndarray:
    """Setpoint at ``t``, ``t + dt/2``, ``t + dt`` of every step ``t = k dt``, rad.

    Row ``n_steps`` holds ``psi_d(n_steps dt)`` in column 0 (the final sample).
    """
    table = np.empty((n_steps + 1, 3))
    for k in range(n_steps):
        t = k * dt
        table[k] = psi_d_of_t(t), psi_d_of_t(t + 0.5 * dt), psi_d_of_t(t + dt)
    table[n_steps] = psi_d_of_t(n_steps * dt)
    if not np.all(np.isfinite(table)):
        raise ValueError("setpoint must be finite at every time")
    return table


# --- the compiled loop (source in plain Python; built lazily by _compiled()) -----------
@_jit.kernel(fastmath={"reassoc"})
def _wave_sum(re):
    """Sum of the phasors' real parts: the wave moment, N m."""
    total = 0.0
    for j in range(re.shape[0]):
        total += re[j]
    return total


@_jit.kernel(fastmath={"reassoc"})
def _advance_waves(re, im, rot_re, rot_im):
    """Rotate one ship's phasors by a half step, twice; the moments at both, N m."""
    d_half = 0.0
    d_full = 0.0
    for j in range(re.shape[0]):
        h_re, h_im = phasor_rotate(re[j], im[j], rot_re[j], rot_im[j])
        f_re, f_im = phasor_rotate(h_re, h_im, rot_re[j], rot_im[j])
        re[j] = f_re
        im[j] = f_im
        d_half += h_re
        d_full += f_re
    return d_half, d_full


def _to_tuple(row, n):  # replaced by numba's to_fixed_tuple when compiling
    return tuple(row[:n])


def _ship_loop(kind, params, plants, act_row, omega_e, cos_amp, sin_amp, phase, y0,
               setpoints, sp_table, use_table, dt, n_steps, every, resync, out_y, out_d, store,
               acc):
    """All ships, all steps (compiled with numba, one specialisation per controller kind).

    One ship per ``prange`` iteration: its wave phasors live in four arrays of its
    components (the sum over them is vectorised), its parameters in tuples, which
    the compiler keeps in registers so that every ``1 / parameter`` of the kernels
    is computed once per ship, not once per step.
    """
    n_ships = params.shape[0]
    n = omega_e.shape[1]
    act = _to_tuple(act_row, N_ACT)
    max_angle = act[0]
    last_row = sp_table.shape[0] - 1
    for i in prange(n_ships):
        p = _to_tuple(params[i], N_CONTROL_PARAMS)
        plant = _to_tuple(plants[i], N_PLANT)
        re = np.empty(n)
        im = np.empty(n)
        rot_re = np.empty(n)
        rot_im = np.empty(n)
        for j in range(n):
            re[j], im[j] = phasor_start(omega_e[i, j], cos_amp[i, j], sin_amp[i, j],
                                        phase[i, j], 0.0)
            rot_re[j], rot_im[j] = phasor_rotation(omega_e[i, j], dt)
        d0 = _wave_sum(re)
        r, psi, delta, x0, x1 = y0[i, 0], y0[i, 1], y0[i, 2], y0[i, 3], y0[i, 4]
        sp0 = setpoints[i]
        sp_half = sp0
        sp1 = sp0
        if store:
            out_y[i, 0, 0], out_y[i, 0, 1], out_y[i, 0, 2] = r, psi, delta
            out_y[i, 0, 3], out_y[i, 0, 4] = x0, x1
            out_d[i, 0] = d0
        sum_e2 = 0.0
        first_e2 = 0.0
        sum_del2 = 0.0
        first_del2 = 0.0
        max_e = 0.0
        max_del = 0.0
        n_sat = 0.0
        travel = 0.0
        prev = 0.0
        sum_err = 0.0
        sum_d = 0.0
        for k in range(n_steps):
            d_half, d1 = _advance_waves(re, im, rot_re, rot_im)
            if use_table:
                row = min(k, last_row)  # never out of bounds, even if loads are hoisted
                sp0, sp_half, sp1 = sp_table[row, 0], sp_table[row, 1], sp_table[row, 2]
            r1, psi1, delta1, x0_1, x1_1, applied = rk4_step(
                kind, p, plant, act, r, psi, delta, x0, x1, d0, d_half, d1, sp0, sp_half, sp1,
                dt)
            d_hat = disturbance_estimate(kind, p, x0, x1, r)
            e2, del2, abs_e, abs_del, sat, abs_err, abs_d = metric_terms(
                wrap(psi - sp0), applied, d0, d_hat, max_angle)
            sum_e2 += e2
            sum_del2 += del2
            max_e = max(max_e, abs_e)
            max_del = max(max_del, abs_del)
            n_sat += sat
            sum_err += abs_err
            sum_d += abs_d
            if k == 0:
                first_e2 = e2
                first_del2 = del2
            else:
                travel += abs(applied - prev)
            prev = applied
            r, psi, delta, x0, x1 = r1, psi1, delta1, x0_1, x1_1
            if (k + 1) % resync == 0:
                for j in range(n):
                    re[j], im[j] = phasor_start(omega_e[i, j], cos_amp[i, j], sin_amp[i, j],
                                                phase[i, j], (k + 1) * dt)
                d1 = _wave_sum(re)
            d0 = d1
            if store and (k + 1) % every == 0:
                m = (k + 1) // every
                out_y[i, m, 0], out_y[i, m, 1], out_y[i, m, 2] = r, psi, delta
                out_y[i, m, 3], out_y[i, m, 4] = x0, x1
                out_d[i, m] = d0
        if use_table:
            sp0 = sp_table[min(n_steps, last_row), 0]
        cmd = controller_command(kind, p, x0, x1, r, psi, sp0)
        applied = applied_rudder(delta, cmd, act)
        d_hat = disturbance_estimate(kind, p, x0, x1, r)
        e2, del2, abs_e, abs_del, sat, abs_err, abs_d = metric_terms(
            wrap(psi - sp0), applied, d0, d_hat, max_angle)
        acc[i, 0] = sum_e2 + e2
        acc[i, 1] = first_e2
        acc[i, 2] = e2
        acc[i, 3] = sum_del2 + del2
        acc[i, 4] = first_del2
        acc[i, 5] = del2
        acc[i, 6] = max(max_e, abs_e)
        acc[i, 7] = max(max_del, abs_del)
        acc[i, 8] = n_sat + sat
        acc[i, 9] = travel + abs(applied - prev)
        acc[i, 10] = sum_err + abs_err
        acc[i, 11] = sum_d + abs_d


GROUP = 4
"""Ships per iteration of :func:`_group_loop`, their RK4 stages interleaved (the loop
is written out for four ships; two gain less, six or eight spill registers and run
slower)."""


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


@_jit.kernel
def _accumulate(kind, p, y, applied, d0, sp0, prev, sums, first, max_angle):
    """Running metric sums of one ship after the sample ``y`` at ``t`` (compiled loop).

    ``sums`` is ``(sum_e2, first_e2, sum_delta2, first_delta2, max_abs_e,
    max_abs_delta, n_saturated, travel, sum_abs_err, sum_abs_d)``; ``prev`` the rudder
    of the previous sample, ``first`` True at the first sample.
    """
    d_hat = disturbance_estimate(kind, p, y[3], y[4], y[0])
    e2, del2, abs_e, abs_del, sat, abs_err, abs_d = metric_terms(
        wrap(y[1] - sp0), applied, d0, d_hat, max_angle)
    first_e2 = e2 if first else sums[1]
    first_del2 = del2 if first else sums[3]
    travel = sums[7] if first else sums[7] + abs(applied - prev)
    return (sums[0] + e2, first_e2, sums[2] + del2, first_del2, max(sums[4], abs_e),
            max(sums[5], abs_del), sums[6] + sat, travel, sums[8] + abs_err, sums[9] + abs_d)


@_jit.kernel
def _finish(kind, p, act, y, d0, sp0, prev, sums, max_angle, out):
    """The last sample's terms added to ``sums``, written to ``out`` (ACCUMULATORS)."""
    cmd = controller_command(kind, p, y[3], y[4], y[0], y[1], sp0)
    applied = applied_rudder(y[2], cmd, act)
    d_hat = disturbance_estimate(kind, p, y[3], y[4], y[0])
    e2, del2, abs_e, abs_del, sat, abs_err, abs_d = metric_terms(
        wrap(y[1] - sp0), applied, d0, d_hat, max_angle)
    out[0] = sums[0] + e2
    out[1] = sums[1]
    out[2] = e2
    out[3] = sums[2] + del2
    out[4] = sums[3]
    out[5] = del2
    out[6] = max(sums[4], abs_e)
    out[7] = max(sums[5], abs_del)
    out[8] = sums[6] + sat
    out[9] = sums[7] + abs(applied - prev)
    out[10] = sums[8] + abs_err
    out[11] = sums[9] + abs_d


def _group_loop(kind, params, plants, act_row, omega_e, cos_amp, sin_amp, phase, y0,
                setpoints, sp_table, use_table, dt, n_steps, every, resync, out_y, out_d,
                store, acc):
    """All ships, all steps, :data:`GROUP` ships per ``prange`` iteration (compiled).

    Same arguments and results as :func:`_ship_loop`. The step of one ship is a chain
    of dependent operations through one libm ``tanh`` per RK4 stage, so one ship at
    a time leaves the processor waiting on latency. Here the four ships ``a``-``d``
    of a group advance together, stage by stage (stage 1 of the four, then stage
    2, ...), each in its own variables (scalars and tuples, kept in registers; no
    per-step memory traffic): four independent chains that the processor overlaps.
    The stages are :func:`~coursekeeper.closed_loop.closed_loop_rhs`, combined in the
    order of :func:`~coursekeeper.closed_loop.rk4_step`, so each ship computes exactly
    what it computes alone. An incomplete last group repeats its last ship (computed
    again, the same values stored again). The four ships are spelled out one by one:
    tuples of ships, or loops over them, put the state in memory and run at half the
    speed.
    """
    n_ships = params.shape[0]
    n = omega_e.shape[1]
    act = _to_tuple(act_row, N_ACT)
    max_angle = act[0]
    last_row = sp_table.shape[0] - 1
    h = 0.5 * dt
    w = dt / 6.0
    for group in prange((n_ships + GROUP - 1) // GROUP):
        i0 = GROUP * group
        i_a = i0
        i_b = min(i0 + 1, n_ships - 1)
        i_c = min(i0 + 2, n_ships - 1)
        i_d = min(i0 + 3, n_ships - 1)
        ships = (i_a, i_b, i_c, i_d)
        pa = _to_tuple(params[i_a], N_CONTROL_PARAMS)
        pla = _to_tuple(plants[i_a], N_PLANT)
        pb = _to_tuple(params[i_b], N_CONTROL_PARAMS)
        plb = _to_tuple(plants[i_b], N_PLANT)
        pc = _to_tuple(params[i_c], N_CONTROL_PARAMS)
        plc = _to_tuple(plants[i_c], N_PLANT)
        pd = _to_tuple(params[i_d], N_CONTROL_PARAMS)
        pld = _to_tuple(plants[i_d], N_PLANT)
        re = np.empty((GROUP, n))
        im = np.empty((GROUP, n))
        rot_re = np.empty((GROUP, n))
        rot_im = np.empty((GROUP, n))
        for g in range(GROUP):
            i = ships[g]
            for j in range(n):
                re[g, j], im[g, j] = phasor_start(omega_e[i, j], cos_amp[i, j], sin_amp[i, j],
                                                  phase[i, j], 0.0)
                rot_re[g, j], rot_im[g, j] = phasor_rotation(omega_e[i, j], dt)
        d0a = _wave_sum(re[0])
        ya = (y0[i_a, 0], y0[i_a, 1], y0[i_a, 2], y0[i_a, 3], y0[i_a, 4])
        sp0a = setpoints[i_a]
        spha = sp0a
        sp1a = sp0a
        preva = 0.0
        sumsa = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        d0b = _wave_sum(re[1])
        yb = (y0[i_b, 0], y0[i_b, 1], y0[i_b, 2], y0[i_b, 3], y0[i_b, 4])
        sp0b = setpoints[i_b]
        sphb = sp0b
        sp1b = sp0b
        prevb = 0.0
        sumsb = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        d0c = _wave_sum(re[2])
        yc = (y0[i_c, 0], y0[i_c, 1], y0[i_c, 2], y0[i_c, 3], y0[i_c, 4])
        sp0c = setpoints[i_c]
        sphc = sp0c
        sp1c = sp0c
        prevc = 0.0
        sumsc = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        d0d = _wave_sum(re[3])
        yd = (y0[i_d, 0], y0[i_d, 1], y0[i_d, 2], y0[i_d, 3], y0[i_d, 4])
        sp0d = setpoints[i_d]
        sphd = sp0d
        sp1d = sp0d
        prevd = 0.0
        sumsd = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        if store:
            for c in range(5):
                out_y[i_a, 0, c] = ya[c]
            out_d[i_a, 0] = d0a
            for c in range(5):
                out_y[i_b, 0, c] = yb[c]
            out_d[i_b, 0] = d0b
            for c in range(5):
                out_y[i_c, 0, c] = yc[c]
            out_d[i_c, 0] = d0c
            for c in range(5):
                out_y[i_d, 0, c] = yd[c]
            out_d[i_d, 0] = d0d
        for k in range(n_steps):
            dha, d1a = _advance_waves(re[0], im[0], rot_re[0], rot_im[0])
            dhb, d1b = _advance_waves(re[1], im[1], rot_re[1], rot_im[1])
            dhc, d1c = _advance_waves(re[2], im[2], rot_re[2], rot_im[2])
            dhd, d1d = _advance_waves(re[3], im[3], rot_re[3], rot_im[3])
            if use_table:
                row = min(k, last_row)  # never out of bounds, even if loads are hoisted
                sp0a, spha, sp1a = sp_table[row, 0], sp_table[row, 1], sp_table[row, 2]
                sp0b, sphb, sp1b = sp_table[row, 0], sp_table[row, 1], sp_table[row, 2]
                sp0c, sphc, sp1c = sp_table[row, 0], sp_table[row, 1], sp_table[row, 2]
                sp0d, sphd, sp1d = sp_table[row, 0], sp_table[row, 1], sp_table[row, 2]
            k1a = closed_loop_rhs(kind, pa, pla, act, ya[0], ya[1], ya[2], ya[3], ya[4],
                                  d0a, sp0a)
            k1b = closed_loop_rhs(kind, pb, plb, act, yb[0], yb[1], yb[2], yb[3], yb[4],
                                  d0b, sp0b)
            k1c = closed_loop_rhs(kind, pc, plc, act, yc[0], yc[1], yc[2], yc[3], yc[4],
                                  d0c, sp0c)
            k1d = closed_loop_rhs(kind, pd, pld, act, yd[0], yd[1], yd[2], yd[3], yd[4],
                                  d0d, sp0d)
            sa = _shifted(ya, k1a, h)
            sb = _shifted(yb, k1b, h)
            sc = _shifted(yc, k1c, h)
            sd = _shifted(yd, k1d, h)
            k2a = closed_loop_rhs(kind, pa, pla, act, sa[0], sa[1], sa[2], sa[3], sa[4],
                                  dha, spha)
            k2b = closed_loop_rhs(kind, pb, plb, act, sb[0], sb[1], sb[2], sb[3], sb[4],
                                  dhb, sphb)
            k2c = closed_loop_rhs(kind, pc, plc, act, sc[0], sc[1], sc[2], sc[3], sc[4],
                                  dhc, sphc)
            k2d = closed_loop_rhs(kind, pd, pld, act, sd[0], sd[1], sd[2], sd[3], sd[4],
                                  dhd, sphd)
            sa = _shifted(ya, k2a, h)
            sb = _shifted(yb, k2b, h)
            sc = _shifted(yc, k2c, h)
            sd = _shifted(yd, k2d, h)
            k3a = closed_loop_rhs(kind, pa, pla, act, sa[0], sa[1], sa[2], sa[3], sa[4],
                                  dha, spha)
            k3b = closed_loop_rhs(kind, pb, plb, act, sb[0], sb[1], sb[2], sb[3], sb[4],
                                  dhb, sphb)
            k3c = closed_loop_rhs(kind, pc, plc, act, sc[0], sc[1], sc[2], sc[3], sc[4],
                                  dhc, sphc)
            k3d = closed_loop_rhs(kind, pd, pld, act, sd[0], sd[1], sd[2], sd[3], sd[4],
                                  dhd, sphd)
            sa = _shifted(ya, k3a, dt)
            sb = _shifted(yb, k3b, dt)
            sc = _shifted(yc, k3c, dt)
            sd = _shifted(yd, k3d, dt)
            k4a = closed_loop_rhs(kind, pa, pla, act, sa[0], sa[1], sa[2], sa[3], sa[4],
                                  d1a, sp1a)
            k4b = closed_loop_rhs(kind, pb, plb, act, sb[0], sb[1], sb[2], sb[3], sb[4],
                                  d1b, sp1b)
            k4c = closed_loop_rhs(kind, pc, plc, act, sc[0], sc[1], sc[2], sc[3], sc[4],
                                  d1c, sp1c)
            k4d = closed_loop_rhs(kind, pd, pld, act, sd[0], sd[1], sd[2], sd[3], sd[4],
                                  d1d, sp1d)
            sumsa = _accumulate(kind, pa, ya, k1a[5], d0a, sp0a, preva, sumsa,
                                  k == 0, max_angle)
            preva = k1a[5]
            sumsb = _accumulate(kind, pb, yb, k1b[5], d0b, sp0b, prevb, sumsb,
                                  k == 0, max_angle)
            prevb = k1b[5]
            sumsc = _accumulate(kind, pc, yc, k1c[5], d0c, sp0c, prevc, sumsc,
                                  k == 0, max_angle)
            prevc = k1c[5]
            sumsd = _accumulate(kind, pd, yd, k1d[5], d0d, sp0d, prevd, sumsd,
                                  k == 0, max_angle)
            prevd = k1d[5]
            ya = _rk4_combine(kind, pa, ya, k1a, k2a, k3a, k4a, w)
            yb = _rk4_combine(kind, pb, yb, k1b, k2b, k3b, k4b, w)
            yc = _rk4_combine(kind, pc, yc, k1c, k2c, k3c, k4c, w)
            yd = _rk4_combine(kind, pd, yd, k1d, k2d, k3d, k4d, w)
            if (k + 1) % resync == 0:
                for g in range(GROUP):
                    i = ships[g]
                    for j in range(n):
                        re[g, j], im[g, j] = phasor_start(omega_e[i, j], cos_amp[i, j],
                                                          sin_amp[i, j], phase[i, j],
                                                          (k + 1) * dt)
                d1a = _wave_sum(re[0])
                d1b = _wave_sum(re[1])
                d1c = _wave_sum(re[2])
                d1d = _wave_sum(re[3])
            d0a = d1a
            d0b = d1b
            d0c = d1c
            d0d = d1d
            if store and (k + 1) % every == 0:
                m = (k + 1) // every
                for c in range(5):
                    out_y[i_a, m, c] = ya[c]
                out_d[i_a, m] = d0a
                for c in range(5):
                    out_y[i_b, m, c] = yb[c]
                out_d[i_b, m] = d0b
                for c in range(5):
                    out_y[i_c, m, c] = yc[c]
                out_d[i_c, m] = d0c
                for c in range(5):
                    out_y[i_d, m, c] = yd[c]
                out_d[i_d, m] = d0d
        if use_table:
            sp0a = sp_table[min(n_steps, last_row), 0]
            sp0b = sp_table[min(n_steps, last_row), 0]
            sp0c = sp_table[min(n_steps, last_row), 0]
            sp0d = sp_table[min(n_steps, last_row), 0]
        _finish(kind, pa, act, ya, d0a, sp0a, preva, sumsa, max_angle, acc[i_a])
        _finish(kind, pb, act, yb, d0b, sp0b, prevb, sumsb, max_angle, acc[i_b])
        _finish(kind, pc, act, yc, d0c, sp0c, prevc, sumsc, max_angle, acc[i_c])
        _finish(kind, pd, act, yd, d0d, sp0d, prevd, sumsd, max_angle, acc[i_d])


_COMPILED: dict = {}


def _compiled(kind: int, grouped: bool = True):
    """The compiled loop for one controller kind (entry point).

    :func:`_group_loop` if ``grouped`` (batches of at least :data:`GROUP` ships),
    else :func:`_ship_loop` (one ship per iteration: the single run, tiny batches).
    The kind is compiled in as a constant (a ``Literal[int]`` signature), so the
    controller dispatch disappears from the loop. Each kind compiles on first use,
    or loads from the disk cache, while the LLVM inlining threshold is raised.
    """
    key = (int(kind), bool(grouped))
    if key not in _COMPILED:
        import numba
        from numba.np.unsafe.ndarray import to_fixed_tuple

        globals()["prange"] = numba.prange
        globals()["_to_tuple"] = to_fixed_tuple
        name = "group_dispatcher" if grouped else "dispatcher"
        if name not in _COMPILED:
            _COMPILED[name] = _jit.njit(_group_loop if grouped else _ship_loop, parallel=True,
                                        fastmath=False)
        dispatcher = _COMPILED[name]
        f2, f3 = numba.float64[:, ::1], numba.float64[:, :, ::1]
        f1, i64 = numba.float64[::1], numba.int64
        sig = (numba.types.literal(int(kind)), f2, f2, f1, f2, f2, f2, f2, f2, f1, f2,
               numba.boolean, numba.float64, i64, i64, i64, f3, f2, numba.boolean, f2)
        with _jit.inline_threshold():
            _COMPILED[key] = dispatcher.compile(sig)
    return _COMPILED[key]


def _numpy_loop(kind, params, plants, act, omega_e, cos_amp, sin_amp, phase, y0, setpoints,
                sp_table, use_table, dt, n_steps, every, resync, out_y, out_d, store, acc):
    """Same as :func:`_ship_loop`, vectorised over ships with numpy, looping over time."""
    p, plant = params.T, plants.T  # p[P_X] is an array of ships
    max_angle = act[0]
    waves = LoadPhasors(omega_e, cos_amp, sin_amp, phase, dt)
    d0 = waves.value()
    r, psi, delta, x0, x1 = (y0[:, q].copy() for q in range(5))
    sp0 = sp_half = sp1 = setpoints
    if store:
        out_y[:, 0] = y0
        out_d[:, 0] = d0
    zeros = np.zeros(len(r))
    sum_e2, sum_del2, max_e, max_del, n_sat, travel, sum_err, sum_d = (zeros.copy()
                                                                       for _ in range(8))
    first_e2 = first_del2 = prev = zeros
    for k in range(n_steps):
        d_half, d1 = waves.advance()
        if use_table:
            sp0, sp_half, sp1 = sp_table[k, 0], sp_table[k, 1], sp_table[k, 2]
        r1, psi1, delta1, x0_1, x1_1, applied = rk4_step(
            kind, p, plant, act, r, psi, delta, x0, x1, d0, d_half, d1, sp0, sp_half, sp1, dt)
        d_hat = disturbance_estimate(kind, p, x0, x1, r)
        e2, del2, abs_e, abs_del, sat, abs_err, abs_d = metric_terms(
            wrap(psi - sp0), applied, d0, d_hat, max_angle)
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
    if use_table:
        sp0 = sp_table[n_steps, 0]
    cmd = controller_command(kind, p, x0, x1, r, psi, sp0)
    applied = applied_rudder(delta, cmd, act)
    d_hat = disturbance_estimate(kind, p, x0, x1, r)
    e2, del2, abs_e, abs_del, sat, abs_err, abs_d = metric_terms(
        wrap(psi - sp0), applied, d0, d_hat, max_angle)
    columns = (sum_e2 + e2, first_e2, e2, sum_del2 + del2, first_del2, del2,
               np.maximum(max_e, abs_e), np.maximum(max_del, abs_del), n_sat + sat,
               travel + np.abs(applied - prev), sum_err + abs_err, sum_d + abs_d)
    acc[:] = np.stack(np.broadcast_arrays(*columns), axis=-1)


def run_engine(kind: int, params, plants, act, waves, y0, setpoints, sp_table, dt: float,
               n_steps: int, every: int, store: bool, backend: str = "auto"):
    """Low-level entry: integrate prepared arrays; returns ``(y_out, d_out, acc)``.

    Parameters
    ----------
    kind : int
        Controller kind (``KIND_*``).
    params : ndarray, shape (ships, N_CONTROL_PARAMS)
        Controller parameter rows.
    plants : ndarray, shape (ships, 5)
        Plant rows (:data:`~coursekeeper.steering.PLANT_PARAMS`).
    act : ndarray, shape (4,)
        Actuator (:data:`~coursekeeper.actuator.ACTUATOR_PARAMS`).
    waves : tuple of 4 ndarray, each shape (ships, n)
        ``omega_e`` (rad/s), ``cos_amp``, ``sin_amp`` (N m), ``phase`` (rad).
    y0 : ndarray, shape (ships, 5)
        Initial ``(r, psi, delta, x0, x1)``.
    setpoints : ndarray, shape (ships,)
        Constant setpoints, rad (ignored if ``sp_table`` is given).
    sp_table : ndarray, shape (n_steps + 1, 3), or None
        Shared setpoint schedule from :func:`setpoint_table`.
    dt : float
        Step, s.
    n_steps, every : int
        Steps, and steps between stored samples.
    store : bool
        Keep the state every ``every`` steps.
    backend : {'auto', 'numba', 'numpy'}

    Returns
    -------
    y_out : ndarray, shape (ships, n_t, 5), or (ships, 0, 5) without ``store``
    d_out : ndarray, shape (ships, n_t), or (ships, 0)
    acc : ndarray, shape (ships, N_ACC)
        Streaming-metric accumulators (:data:`ACCUMULATORS`).
    """
    if resolve_backend(backend) == "numpy":
        return _run(_numpy_loop, kind, params, plants, act, waves, y0, setpoints, sp_table, dt,
                    n_steps, every, store)
    grouped = np.shape(params)[0] >= GROUP
    return _run(_compiled(int(kind), grouped), kind, params, plants, act, waves, y0, setpoints,
                sp_table, dt, n_steps, every, store)


def _run(loop, kind, params, plants, act, waves, y0, setpoints, sp_table, dt, n_steps, every,
         store):
    n_ships = params.shape[0]
    n_out = n_steps // every + 1 if store else 0
    out_y = np.zeros((n_ships, n_out, 5))
    out_d = np.zeros((n_ships, n_out))
    acc = np.zeros((n_ships, N_ACC))
    use_table = sp_table is not None
    table = np.ascontiguousarray(sp_table if use_table else np.zeros((1, 3)), dtype=float)
    loop(int(kind), np.ascontiguousarray(params, dtype=float),
         np.ascontiguousarray(plants, dtype=float), np.ascontiguousarray(act, dtype=float),
         *(np.ascontiguousarray(w, dtype=float) for w in waves),
         np.ascontiguousarray(y0, dtype=float), np.ascontiguousarray(setpoints, dtype=float),
         table, bool(use_table), float(dt), int(n_steps), int(every), int(RESYNC_EVERY),
         out_y, out_d, bool(store), acc)
    return out_y, out_d, acc


# --- the public API ------------------------------------------------------------------------
@dataclass(frozen=True)
class BatchResult(SignalAttributes):
    """Outcome of a batch, labelled: ships first, then time.

    Attributes
    ----------
    metrics : dict of str to ndarray, each shape (ships,)
        The metrics of :func:`coursekeeper.metrics.compute_metrics` for every ship,
        accumulated over every step (``ndo_error_fraction`` only for observer kinds).
    t : ndarray, shape (n_t,), or None
        Output times, s (None with ``output="metrics"``).
    signals : dict of str to ndarray, each shape (ships, n_t)
        As :class:`~coursekeeper.simulate.SimulationResult` (empty for metrics only).
    max_angle : float
        Rudder limit, rad.
    info : dict
        How the batch was run (backend, step, kind, ships, components, ...).
    """

    metrics: dict
    t: np.ndarray | None = None
    signals: dict = field(default_factory=dict)
    max_angle: float = float(np.deg2rad(35.0))
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return self.n_ships

    @property
    def n_ships(self) -> int:
        """Number of ships."""
        return int(self.info["ships"])

    def ship_metrics(self, i: int) -> dict:
        """Metrics of ship ``i`` as plain floats."""
        return {name: float(values[i]) for name, values in self.metrics.items()}

    def ship(self, i: int):
        """Ship ``i`` as a :class:`~coursekeeper.simulate.SimulationResult` (time series)."""
        from .simulate import SimulationResult

        if self.t is None:
            raise ValueError("this batch kept no time series; run it with output='timeseries'")
        signals = {name: values[i] for name, values in self.signals.items()}
        return SimulationResult(self.t, signals, self.max_angle, dict(self.info, ship=i))


def _ships_of(*sizes) -> int:
    sizes = {s for s in sizes if s != 1}
    if len(sizes) > 1:
        raise ValueError(f"inputs disagree on the number of ships: {sorted(sizes)}")
    return sizes.pop() if sizes else 1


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
            raise ValueError(f"autopilot kind must be one of {sorted(KIND_NAMES)}, got {kind!r}")
        params = np.atleast_2d(np.asarray(params, dtype=float))
        if params.ndim != 2 or params.shape[1] != N_CONTROL_PARAMS:
            raise ValueError(f"autopilot params must have shape (ships, {N_CONTROL_PARAMS}) "
                             f"laid out as CONTROL_PARAMS, got {params.shape}")
        if not np.all(np.isfinite(params)):
            raise ValueError("autopilot params must be finite")
        return int(kind), params, controller_initial_state(int(kind), params)
    autopilots = list(autopilots)
    if not autopilots or not all(isinstance(a, Autopilot) for a in autopilots):
        raise ValueError(f"autopilots must be Autopilot objects, got {autopilots!r}")
    kinds = {a.kernel_kind for a in autopilots}
    if None in kinds:
        missing = sorted({type(a).__name__ for a in autopilots if a.kernel_kind is None})
        raise ValueError(f"every autopilot must have a batch kernel (kernel_kind), got {missing}")
    if len(kinds) > 1:
        raise ValueError(f"one controller kind per batch, got {sorted(kinds)}")
    params = np.stack([a.kernel_params() for a in autopilots])
    x = np.zeros((len(autopilots), 2))
    for i, a in enumerate(autopilots):
        x[i, : a.n_states] = a.initial_state()
    return kinds.pop(), params, x


def _wave_arrays(loads):
    """Stack loads into four ``(m, n_max)`` arrays, zero-padded (padding adds exact zeros)."""
    if loads is None:
        loads = [WaveLoad.calm()]
    elif isinstance(loads, WaveLoad):
        loads = [loads]
    elif isinstance(loads, tuple) and len(loads) == 4 and not isinstance(loads[0], WaveLoad):
        arrays = [np.atleast_2d(np.asarray(a, dtype=float)) for a in loads]
        if len({a.shape for a in arrays}) != 1 or arrays[0].ndim != 2:
            raise ValueError("loads as arrays must be four (ships, n) arrays of one shape")
        if not all(np.all(np.isfinite(a)) for a in arrays):
            raise ValueError("loads must be finite")
        return tuple(arrays)
    loads = list(loads)
    if not all(isinstance(w, WaveLoad) for w in loads):
        raise ValueError("loads must be WaveLoad objects")
    n = max(w.n_components for w in loads)
    arrays = tuple(np.zeros((len(loads), n)) for _ in range(4))
    for i, w in enumerate(loads):
        m = w.n_components
        for a, src in zip(arrays, (w.omega_e, w.cos_amp, w.sin_amp, w.phase), strict=True):
            a[i, :m] = src
    return arrays


def _column(name: str, value, n_ships: int) -> np.ndarray:
    a = np.asarray(value, dtype=float).ravel()
    if a.size not in (1, n_ships) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, a number or one per ship, got {value!r}")
    return np.broadcast_to(a, (n_ships,)).copy()


def _batch_signals(kind, params, act, t, y, d, psi_d) -> dict:
    """Every logged signal from stored states, vectorised over ships and time."""
    r, psi, delta, x0, x1 = (y[..., q] for q in range(5))
    p = params.T[:, :, None]
    cmd = controller_command(kind, p, x0, x1, r, psi, psi_d)
    signals = {
        "psi": psi, "r": r, "psi_d": psi_d, "heading_error": wrap_angle(psi - psi_d),
        "delta_cmd": np.asarray(cmd, dtype=float), "delta": applied_rudder(delta, cmd, act),
        "d": d,
    }
    names = KIND_SIGNALS[kind]
    if "s" in names:
        signals["s"] = sliding_variable(r, psi, psi_d, p[P_H1], p[P_H2])
        eta = p[P_ETA] if kind == KIND_SMC else clip_kernel(x0, p[P_ETA_MIN], p[P_ETA_MAX])
        signals["eta_hat"] = np.broadcast_to(eta, r.shape).copy()
    if "d_hat" in names:
        signals["d_hat"] = disturbance_estimate(kind, p, x0, x1, r)
    if "integral" in names:
        signals["integral"] = x0
    return {k: np.asarray(v, dtype=float) for k, v in signals.items()}


def metrics_from_accumulators(acc: np.ndarray, dt: float, n_steps: int, with_ndo: bool) -> dict:
    """Finish the streaming metrics of :func:`run_engine` (see :mod:`coursekeeper.metrics`)."""
    a = dict(zip(ACCUMULATORS, np.asarray(acc).T, strict=True))
    n_samples = n_steps + 1
    ndo = {}
    if with_ndo:
        ndo = {"mean_abs_error": a["sum_abs_err"] / n_samples,
               "mean_abs_d": a["sum_abs_d"] / n_samples}
    return metrics_from_sums(
        yaw_cost=dt * (a["sum_e2"] - 0.5 * (a["first_e2"] + a["last_e2"])),
        rudder_cost=dt * (a["sum_delta2"] - 0.5 * (a["first_delta2"] + a["last_delta2"])),
        duration=n_steps * dt,
        max_abs_error=a["max_abs_e"],
        max_abs_delta=a["max_abs_delta"],
        saturated_fraction=a["n_saturated"] / n_samples,
        travel=a["travel"],
        **ndo,
    )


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
    backend: str = "auto",
) -> BatchResult:
    """Simulate many ships at once by fixed-step RK4, with the single run's physics.

    Every input is either one value shared by all ships or one per ship; the
    number of ships is the common length.

    Parameters
    ----------
    plants : SteeringModel or sequence of SteeringModel
        The ships steered (eq 9).
    autopilots : Autopilot, sequence of Autopilot, or (kind, params)
        Controllers of one kind (``kernel_kind``) with per-ship settings; or an
        integer kind (``KIND_*``) or name ('smc', 'asmc', 'asmc_ndo', 'pid', 'ndo')
        with a parameter array of shape ``(ships, N_CONTROL_PARAMS)`` laid out as
        :data:`~coursekeeper.autopilot.CONTROL_PARAMS` (rad units).
    loads : WaveLoad, sequence of WaveLoad, tuple of four arrays, or None
        Wave yaw moment of each ship (eq 14), its own sea realisation; components
        may differ in number (zero-padded). Four ``(ships, n)`` arrays
        ``(omega_e, cos_amp, sin_amp, phase)`` avoid building WaveLoad objects.
        None: calm water.
    actuator : RudderActuator, optional
        Rudder machinery shared by all ships (35 deg saturation only by default).
    duration : float
        Length of each run, s.
    dt : float
        RK4 step, s.
    setpoints : float, array of shape (ships,), or callable
        Heading setpoint of each ship, rad, or one schedule ``psi_d(t)`` for all.
    psi0, r0 : float or array of shape (ships,)
        Initial heading (rad) and yaw rate (rad/s).
    output : {'metrics', 'timeseries'}
        Metrics only (no time series kept, memory independent of the duration), or
        also the signals every ``output_dt``.
    output_dt : float, optional
        Interval between stored samples, s (a multiple of ``dt``; default ``dt``).
    backend : {'auto', 'numba', 'numpy'}
        Compiled loop (auto when numba is installed) or numpy over ships.

    Returns
    -------
    BatchResult
    """
    output = one_of("output", output, OUTPUTS)
    n_steps, every = step_counts(duration, dt, output_dt)
    backend = resolve_backend(backend)
    kind, params, x_init = _controller(autopilots)
    plants = [plants] if isinstance(plants, SteeringModel) else list(plants)
    if not plants or not all(isinstance(pl, SteeringModel) for pl in plants):
        raise ValueError(f"plants must be SteeringModel objects, got {plants!r}")
    waves = _wave_arrays(loads)
    actuator = RudderActuator() if actuator is None else actuator
    if not isinstance(actuator, RudderActuator):
        raise ValueError(f"actuator must be a RudderActuator, got {actuator!r}")
    table = None
    if callable(setpoints):
        table = setpoint_table(setpoints, dt, n_steps)
        setpoints = 0.0
    sizes = [np.size(setpoints), np.size(psi0), np.size(r0)]
    n_ships = _ships_of(len(plants), len(params), len(waves[0]), *sizes)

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
    y_out, d_out, acc = run_engine(kind, params, plant_rows, act, waves, y0, sp, table, dt,
                                   n_steps, every, store, backend)
    with_ndo = kind in (KIND_ASMC_NDO, KIND_NDO)
    metrics = metrics_from_accumulators(acc, dt, n_steps, with_ndo)
    info = {"backend": backend, "dt": dt, "duration": n_steps * dt, "steps": n_steps,
            "ships": n_ships, "kind": KIND_NAMES[kind], "n_components": waves[0].shape[1],
            "output": output, "control_params": CONTROL_PARAMS}
    if not store:
        return BatchResult(metrics, None, {}, actuator.max_angle, info)
    t = np.arange(0, n_steps + 1, every) * dt
    if table is None:
        psi_d = np.broadcast_to(sp[:, None], (n_ships, len(t))).copy()
    else:
        psi_d = np.broadcast_to(table[np.arange(len(t)) * every, 0], (n_ships, len(t))).copy()
    signals = _batch_signals(kind, np.asarray(params), act, t, y_out, d_out, psi_d)
    info["output_dt"] = every * dt
    return BatchResult(metrics, t, signals, actuator.max_angle, info)


def numba_threads() -> int:
    """Threads the compiled loop uses (numba's default: the number of cores)."""
    if not numba_enabled():
        return 1
    import numba

    return int(numba.get_num_threads())


def cpu_count() -> int:
    """Cores available to this process."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


__all__ = ["BASE_METRICS", "BatchResult", "run_engine", "simulate_batch", "step_counts"]
