"""Wave moments a block of steps at a time, by the cosine recurrence (compiled stepper).

Between two decisions of an external controller the wave loads are known functions
of time, so the held-rudder stepper (:mod:`coursekeeper.engine.stepper`) computes a
ship's moments for the whole interval before it integrates the plant. It needs them
at every RK4 step's start, middle and end, i.e. on the grid of half steps
``t_j = t0 + j dt/2``, and only their values (no phasor). Each component's moment
``x_j = C cos(w_e t_j + eps) + S sin(w_e t_j + eps)`` (eq 14) obeys the cosine
recurrence ``x_{j+1} = 2 cos(theta) x_j - x_{j-1}`` with ``theta = w_e dt/2``, here in
Reinsch's form for small angles [1]_, on the moment and its increment
``d_j = x_j - x_{j-1}``::

    d_{j+1} = d_j + kappa x_j,    x_{j+1} = x_j + d_{j+1},    kappa = -4 sin^2(theta/2),

exact in real arithmetic, with rounding errors that grow like ``j eps`` even where
``w_e`` is near zero (following seas), where the plain three-term form grows like
``j^2 eps``. A half step costs one fused product and one sum per component, where the
rotation of :func:`~coursekeeper.engine.closed_loop.phasor_advance` needs a complex
product and two stored parts; a block of five steps (ten half steps) keeps each
component's two numbers in registers, so a step costs a fraction of the rotation's
loads and stores, and the environment's ten steps per decision take two passes over
the components (five steps per pass measured 6 % faster than four, same process). The
tables are re-evaluated from the exact phases every
:data:`~coursekeeper.engine.closed_loop.RESYNC_EVERY` steps, as every wave table of this
package is; the moments stay within 1e-12 of the exact sum, relative
to the components' amplitudes (tested in following, beam and head seas over 2.6
resynchronisation periods). Over long runs the phases themselves, ``w_e t + eps`` in
double precision, limit every method alike (2.5e-11 after 4e5 s, measured).

A cosine table is an array ``(COSINE_ROWS, m)``: row 0 the increments ``d`` at ``t``,
row 1 the moments at ``t``, rows 2 and 3 the constants ``kappa`` and ``sin(theta)``;
padding columns are zero and stay zero. A resynchronisation (:func:`cosine_table_resync`)
evaluates the exact phases with the inline sine and cosine of
:func:`~coursekeeper.numerics.elementary.fast_sin_cos`, vectorised over components, and
keeps the constants (the scalar library calls had taken 6.6 % of a vector step, measured).

References
----------
.. [1] J. Stoer and R. Bulirsch, *Introduction to Numerical Analysis*, 3rd ed., Springer,
   2002: trigonometric sums by Goertzel's algorithm and Reinsch's modification of it.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.engine.closed_loop import phasor_start
from coursekeeper.numerics.elementary import SIN_COS_RANGE, fast_sin_cos
from coursekeeper.numerics.jit import kernel

COSINE_ROWS = 4
"""Rows of a cosine table: increments ``x(t) - x(t - dt/2)`` and moments ``x(t)`` (N m),
``kappa = -4 sin^2(w_e dt/4)`` and ``sin(w_e dt/2)``."""

BLOCK = 5
"""Steps computed per pass over the components (ten half steps kept in registers)."""

COMPONENT_PAD = 64
"""Cosine tables hold a multiple of this many components (zero padding). The compiled sums
over components are vectorised and reassociated; with every width a multiple of the
compiler's vector width times its interleave (at most 64 doubles), the components fall
into the same partial sums whatever the width, and zeros add exactly nothing: a ship
computes the same numbers in a fleet of any other seas as alone (tested)."""


def padded_width(m: int) -> int:
    """The table width for ``m`` components: ``m`` rounded up to :data:`COMPONENT_PAD` (at
    least one pad).

    Parameters
    ----------
    m : int
        Most components of any ship of the table.
    """
    return max(1, -(-int(m) // COMPONENT_PAD)) * COMPONENT_PAD


@kernel
def cosine_rows(re, im, omega_e, dt):
    """A component's cosine-table column from its phasor now: ``(d, x, kappa, sin(theta))``.

    ``x`` is the phasor's real part; ``d = x(t) - x(t - dt/2)`` is formed as
    ``2 sin^2(theta/2) re - sin(theta) im`` (``theta = w_e dt/2``), without the
    cancellation of the difference.

    Parameters
    ----------
    re, im : float or ndarray
        Phasor now, N m (:func:`~coursekeeper.engine.closed_loop.phasor_start`).
    omega_e : float or ndarray
        Encounter frequency, rad/s.
    dt : float
        RK4 step, s.
    """
    s_quarter = np.sin(0.25 * dt * omega_e)
    two_s2 = 2.0 * s_quarter * s_quarter
    sin_theta = np.sin(0.5 * dt * omega_e)
    return two_s2 * re - sin_theta * im, re, -2.0 * two_s2, sin_theta


@kernel
def cosine_table_start(table, par, t, dt):
    """Set a cosine table, its constants included, from the exact phases at ``t`` (s);
    return the moment then, N m.

    Parameters
    ----------
    table : ndarray, shape (COSINE_ROWS, m)
        Cosine table, written in place.
    par : ndarray, shape (4, m)
        The components by rows: encounter frequency ``w_e`` (rad/s, eq 13), moment
        amplitudes ``C`` and ``S`` (N m, eq 14), random phase ``eps`` (rad); zero
        columns are padding.
    t : float
        Time, s.
    dt : float
        RK4 step, s (the table's grid is its half).
    """
    total = 0.0
    for j in range(table.shape[1]):
        re, im = phasor_start(par[0, j], par[1, j], par[2, j], par[3, j], t)
        table[0, j], table[1, j], table[2, j], table[3, j] = cosine_rows(re, im, par[0, j], dt)
        total += table[1, j]
    return total


@kernel(fastmath={"reassoc", "contract"})
def cosine_table_resync(table, par, t):
    """Reset a cosine table's increments and moments from the exact phases at ``t`` (s),
    keeping its constants; return the moment then, N m.

    The phases' sines and cosines are :func:`~coursekeeper.numerics.elementary.fast_sin_cos`
    (vectorised over components; within 2 ulp of numpy's), or numpy's where a phase
    exceeds :data:`~coursekeeper.numerics.elementary.SIN_COS_RANGE` (slower: a ship not
    restarted for about two hours, 14 rad/s times 7,000 s, in the RAO's fastest
    components; a restart shifts its phases back near zero).
    The sum over components may be reassociated (as in :func:`cosine_block`).

    Parameters
    ----------
    table : ndarray, shape (COSINE_ROWS, m)
        Cosine table set by :func:`cosine_table_start` (or the stepper's packing), its
        rows 0 and 1 written in place.
    par : ndarray, shape (4, m)
        Its components (:func:`cosine_table_start`).
    t : float
        Time, s.
    """
    total = 0.0
    beyond = 0  # phases beyond the inline range (a count: it vectorises, a max does not)
    for j in range(table.shape[1]):
        theta = par[0, j] * t + par[3, j]
        beyond += abs(theta) > SIN_COS_RANGE
        s, c = fast_sin_cos(theta)
        re = par[1, j] * c + par[2, j] * s
        im = par[1, j] * s - par[2, j] * c
        table[0, j] = -0.5 * table[2, j] * re - table[3, j] * im
        table[1, j] = re
        total += re
    if beyond == 0:
        return total
    total = 0.0
    for j in range(table.shape[1]):  # beyond the inline reduction's range: numpy's
        re, im = phasor_start(par[0, j], par[1, j], par[2, j], par[3, j], t)
        table[0, j] = -0.5 * table[2, j] * re - table[3, j] * im
        table[1, j] = re
        total += re
    return total


@kernel(fastmath={"reassoc", "contract"})
def cosine_block(table):
    """Advance a cosine table five steps; the moments at the ten half steps, N m.

    Returns ``(d(t + dt/2), d(t + dt), d(t + 3dt/2), ..., d(t + 5dt))``. The sums over
    components may be reassociated (``fastmath`` on this kernel only) so that the loop
    vectorises over components.

    Parameters
    ----------
    table : ndarray, shape (COSINE_ROWS, m)
        Cosine table, advanced in place.
    """
    s1 = s2 = s3 = s4 = s5 = s6 = s7 = s8 = s9 = s10 = 0.0
    for j in range(table.shape[1]):
        kappa = table[2, j]
        x0 = table[1, j]
        d = table[0, j] + kappa * x0
        x1 = x0 + d
        d += kappa * x1
        x2 = x1 + d
        d += kappa * x2
        x3 = x2 + d
        d += kappa * x3
        x4 = x3 + d
        d += kappa * x4
        x5 = x4 + d
        d += kappa * x5
        x6 = x5 + d
        d += kappa * x6
        x7 = x6 + d
        d += kappa * x7
        x8 = x7 + d
        d += kappa * x8
        x9 = x8 + d
        d += kappa * x9
        x10 = x9 + d
        table[0, j] = d
        table[1, j] = x10
        s1 += x1
        s2 += x2
        s3 += x3
        s4 += x4
        s5 += x5
        s6 += x6
        s7 += x7
        s8 += x8
        s9 += x9
        s10 += x10
    return s1, s2, s3, s4, s5, s6, s7, s8, s9, s10


@kernel(fastmath={"reassoc", "contract"})
def cosine_step(table):
    """Advance a cosine table one step; the moments at ``t + dt/2`` and ``t + dt``, N m.

    Parameters
    ----------
    table : ndarray, shape (COSINE_ROWS, m)
        Cosine table, advanced in place.
    """
    s1 = s2 = 0.0
    for j in range(table.shape[1]):
        kappa = table[2, j]
        x0 = table[1, j]
        d = table[0, j] + kappa * x0
        x1 = x0 + d
        d += kappa * x1
        x2 = x1 + d
        table[0, j] = d
        table[1, j] = x2
        s1 += x1
        s2 += x2
    return s1, s2


@kernel
def cosine_table_run(table, par, d_half, d_full, n_steps, step0, resync, dt):
    """Advance a cosine table ``n_steps`` steps, writing the moments of each step.

    ``d_half[k]`` gets the moment at the middle of step ``k`` and ``d_full[k + 1]`` at
    its end (N m; ``d_full[0]``, the moment now, is left to the caller). The table is
    re-evaluated from the exact phases (:func:`cosine_table_resync`) at every step
    number ``step0 + k`` that is a multiple of ``resync``.

    Parameters
    ----------
    table : ndarray, shape (COSINE_ROWS, m)
        Cosine table, advanced in place.
    par : ndarray, shape (4, m)
        Its components (:func:`cosine_table_start`).
    d_half : ndarray, shape (>= n_steps,)
        Moments at the half steps, N m, written.
    d_full : ndarray, shape (>= n_steps + 1,)
        Moments at the step ends, N m, written from index 1.
    n_steps : int
        Steps to take.
    step0 : int
        Steps taken before (the table's time is ``step0 dt``).
    resync : int
        Steps between exact re-evaluations.
    dt : float
        RK4 step, s.
    """
    k = 0
    while k < n_steps:
        # up to the next resynchronisation (or the end): blocks of five, then single steps
        stop = min(n_steps, k + resync - (step0 + k) % resync)
        while k + BLOCK <= stop:
            (d_half[k], d_full[k + 1], d_half[k + 1], d_full[k + 2], d_half[k + 2],
             d_full[k + 3], d_half[k + 3], d_full[k + 4], d_half[k + 4],
             d_full[k + 5]) = cosine_block(table)
            k += BLOCK
        while k < stop:
            d_half[k], d_full[k + 1] = cosine_step(table)
            k += 1
        if (step0 + k) % resync == 0:
            d_full[k] = cosine_table_resync(table, par, (step0 + k) * dt)


__all__ = ["BLOCK", "COMPONENT_PAD", "COSINE_ROWS", "cosine_block", "cosine_rows", "cosine_step",
           "cosine_table_resync", "cosine_table_run", "cosine_table_start", "padded_width"]
