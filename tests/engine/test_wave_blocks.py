"""The cosine recurrence of the compiled stepper against the exact wave moments."""

import numpy as np
import pytest

from coursekeeper.engine.closed_loop import RESYNC_EVERY, phasor_rotation, phasor_start
from coursekeeper.engine.wave_blocks import (
    COSINE_ROWS,
    cosine_rows,
    cosine_table_resync,
    cosine_table_run,
    cosine_table_start,
)
from coursekeeper.numerics import jit
from coursekeeper.numerics.elementary import SIN_COS_RANGE

DT = 0.05
# following seas (negative), zero and near-zero encounter frequency, beam and head seas
OMEGA = np.array([-1.4, -0.3, 0.0, 0.004, 0.05, 0.35, 0.8, 1.3, 2.2, 3.1])


def _components(seed=0, pad=6):
    rng = np.random.default_rng(seed)
    n = OMEGA.size
    par = np.zeros((4, n + pad))  # zero padding columns, as the stepper's tables have
    par[0, :n] = OMEGA
    par[1, :n], par[2, :n] = rng.normal(0, 1e6, n), rng.normal(0, 1e6, n)
    par[3, :n] = rng.uniform(0, 2 * np.pi, n)
    return par


def _exact(par, t):
    """The moment of eq 14 summed over components at the times ``t`` (s), N m."""
    t = np.asarray(t, dtype=float)[..., None]
    return phasor_start(par[0], par[1], par[2], par[3], t)[0].sum(axis=-1)


def _run(par, n_calls, n_steps, resync, run=cosine_table_run):
    table = np.zeros((COSINE_ROWS, par.shape[1]))
    now = cosine_table_start(table, par, 0.0, DT)
    half, full = [], [now]
    for call in range(n_calls):
        d_half, d_full = np.empty(n_steps), np.empty(n_steps + 1)
        d_full[0] = full[-1]
        run(table, par, d_half, d_full, n_steps, call * n_steps, resync, DT)
        half.extend(d_half)
        full.extend(d_full[1:])
    return np.array(half), np.array(full), table


@pytest.fixture(scope="module")
def compiled_run():
    if not jit.numba_available():
        pytest.skip("numba not installed")
    return jit.njit(cosine_table_run)


@pytest.mark.numba
def test_moments_follow_the_exact_sum_through_resynchronisations(compiled_run):
    """2.6 resynchronisation periods in calls of 10 steps (two blocks of five each)."""
    par = _components()
    n_calls = int(2.6 * RESYNC_EVERY) // 10
    half, full, _ = _run(par, n_calls, 10, RESYNC_EVERY, compiled_run)
    k = np.arange(half.size)
    scale = np.abs(par[1:3]).sum()
    np.testing.assert_allclose(half, _exact(par, (k + 0.5) * DT), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(full, _exact(par, np.arange(full.size) * DT), rtol=0,
                               atol=1e-12 * scale)


@pytest.mark.numba
def test_resynchronisation_restarts_the_table_exactly(compiled_run):
    """At a step multiple of RESYNC_EVERY the table is the exact one, whatever came before."""
    par = _components(seed=1)
    _, full, table = _run(par, RESYNC_EVERY // 8, 8, RESYNC_EVERY, compiled_run)
    fresh = np.zeros_like(table)
    jit.njit(cosine_table_start)(fresh, par, 0.0, DT)  # the constants
    total = jit.njit(cosine_table_resync)(fresh, par, RESYNC_EVERY * DT)
    np.testing.assert_array_equal(table, fresh)
    assert full[-1] == pytest.approx(total, rel=1e-15)  # a sum compiled elsewhere
    started = np.zeros_like(table)  # the exact phases then: to rounding of the sine
    jit.njit(cosine_table_start)(started, par, RESYNC_EVERY * DT, DT)
    scale = np.abs(par[1:3]).max()
    np.testing.assert_allclose(table, started, rtol=0, atol=1e-14 * scale)
    # without resynchronisation the rounding error does grow (so the test above is not empty)
    _, drift, _ = _run(par, RESYNC_EVERY // 8, 8, 10**9, compiled_run)
    assert drift[-1] != full[-1]


@pytest.mark.numba
@pytest.mark.parametrize("t, inline", [(61.3, True), (3.0e4, True), (4.0e4, False),
                                       (1.0e17, False)],
                         ids=["minute", "eight-hours", "eleven-hours", "absurd"])
def test_resynchronised_rows_are_the_started_ones_at_any_time(t, inline):
    """The resynchronisation's inline sines (phases within SIN_COS_RANGE) and numpy's
    beyond it give the rows that a table started at ``t`` has, to rounding."""
    par = _components(seed=4)
    assert (np.abs(par[0] * t + par[3]).max() <= SIN_COS_RANGE) == inline  # the path taken
    started, resynced = np.zeros((COSINE_ROWS, par.shape[1])), np.zeros((COSINE_ROWS, par.shape[1]))
    now = jit.njit(cosine_table_start)(started, par, t, DT)
    jit.njit(cosine_table_start)(resynced, par, 0.0, DT)
    total = jit.njit(cosine_table_resync)(resynced, par, t)
    scale = np.abs(par[1:3]).max()
    np.testing.assert_allclose(resynced, started, rtol=0, atol=1e-14 * scale)
    assert total == pytest.approx(now, rel=0, abs=1e-13 * scale)


@pytest.mark.numba
def test_blocks_single_steps_and_the_python_kernel_agree(compiled_run):
    """Calls of 5 (blocks only), 3 and 1 (single steps only) and the kernel run in Python."""
    par = _components(seed=2)
    runs = [_run(par, 120 // n, n, 50, compiled_run)[1] for n in (5, 3, 1)]
    runs.append(_run(par, 10, 12, 50)[1])  # the kernel as written, in Python (120 steps)
    scale = np.abs(par[1:3]).sum()
    for other in runs[1:]:
        np.testing.assert_allclose(other, runs[0], rtol=0, atol=1e-13 * scale)


def test_table_rows_are_the_increment_and_the_moment():
    """``d = x(t) - x(t - dt/2)``, ``x(t)`` and ``kappa = 2 cos(w_e dt/2) - 2``, per column."""
    par = _components(seed=3)
    t = 12.35
    re, im = phasor_start(par[0], par[1], par[2], par[3], t)
    d, x, kappa, sin_theta = cosine_rows(re, im, par[0], DT)
    np.testing.assert_array_equal(sin_theta, np.sin(0.5 * DT * par[0]))
    before = phasor_start(par[0], par[1], par[2], par[3], t - 0.5 * DT)[0]
    scale = np.abs(par[1:3]).max()
    np.testing.assert_array_equal(x, re)
    np.testing.assert_allclose(d, re - before, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(kappa, 2 * phasor_rotation(par[0], 0.5 * DT)[0] - 2, rtol=1e-12,
                               atol=1e-15)
    assert np.all(kappa <= 0.0) and kappa[2] == 0.0  # zero encounter frequency: a constant
