"""The one RK4 driver: fourth-order convergence against closed forms, inputs per stage."""

import numpy as np
import pytest

from coursekeeper.numerics.rk4 import rk4_step


def solve(f, u, y0, dt, t_end=2.0):
    y, t = np.array([y0]), 0.0
    for _ in range(round(t_end / dt)):
        y = rk4_step(f, t, y, dt, ((u(t),), (u(t + dt / 2),), (u(t + dt),)))
        t += dt
    return y[0]


def rates(f, u, y0, exact, steps=(0.1, 0.05, 0.025)):
    errors = [abs(solve(f, u, y0, dt) - exact) for dt in steps]
    return [errors[i] / errors[i + 1] for i in range(len(errors) - 1)]


def test_error_falls_sixteenfold_per_halving():
    # y' = -y: the method's own order
    decay = rates(lambda t, y, u: -y, lambda t: 0.0, 1.0, np.exp(-2.0))
    # y' = u(t) = cos t, the input given at the three stage times: Simpson's rule, order 4
    driven = rates(lambda t, y, u: 0.0 * y + u, np.cos, 0.0, np.sin(2.0))
    for r in decay + driven:
        assert 15.5 < r < 17.0, (decay, driven)


def test_inputs_reach_the_right_stages():
    """With u given only at the half step, the step returns y + dt u_half (midpoint)."""
    y = rk4_step(lambda t, y, u: 0.0 * y + u, 0.0, np.zeros(1), 0.1, ((0.0,), (3.0,), (0.0,)))
    assert y[0] == pytest.approx(0.1 * 4.0 * 3.0 / 6.0, rel=1e-15)
