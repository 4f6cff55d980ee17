"""The classical fourth-order Runge-Kutta step: the one fixed-step driver of the Python
loops (single runs of autopilots without a kernel, the truth model's reference loop,
the held-rudder stepper, the manoeuvres and the autopilots' real-time states).

The compiled loops spell the same step out on tuples of scalars
(:func:`coursekeeper.engine.closed_loop.rk4_step`), because numba vectorises those;
this function is their reference form on arrays.

References
----------
E. Hairer, S. P. Norsett and G. Wanner, *Solving Ordinary Differential Equations I*,
2nd ed., Springer, 1993, sec. II.1 (the "classical" method, order 4).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["rk4_step"]


def rk4_step(f: Callable, t: float, y: np.ndarray, dt: float, inputs=((), (), ())):
    """One RK4 step of ``y' = f(t, y, *u)``; returns ``y(t + dt)``.

    Parameters
    ----------
    f : callable
        Right-hand side ``f(t, y, *u) -> dy/dt``, vectorised over any leading batch
        dimensions of ``y``.
    t : float
        Time at the start of the step, s.
    y : ndarray
        State at ``t`` (any shape ``f`` accepts).
    dt : float
        Step, s.
    inputs : tuple of three tuples
        The extra arguments ``u`` of ``f`` at ``t``, ``t + dt/2`` and ``t + dt`` (for
        example the wave load and the setpoint at the three stage times); empty
        tuples for a right-hand side of ``(t, y)`` only.

    Returns
    -------
    ndarray
        ``y + dt/6 (k1 + 2 k2 + 2 k3 + k4)``.
    """
    u0, u_half, u1 = inputs
    h = 0.5 * dt
    k1 = f(t, y, *u0)
    k2 = f(t + h, y + h * k1, *u_half)
    k3 = f(t + h, y + h * k2, *u_half)
    k4 = f(t + dt, y + dt * k3, *u1)
    return y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
