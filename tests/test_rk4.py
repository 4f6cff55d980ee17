"""The one RK4 driver: fourth-order convergence against a closed form, inputs per stage."""

import numpy as np

from coursekeeper.numerics.rk4 import rk4_step


def solve(dt, t_end=2.0):
    """y' = -y + u(t) with u = sin t given per stage; y(0) = 1."""
    y, t = np.array([1.0]), 0.0
    for _ in range(round(t_end / dt)):
        y = rk4_step(lambda t, y, u: -y + u, t, y, dt,
                     ((np.sin(t),), (np.sin(t + dt / 2),), (np.sin(t + dt),)))
        t += dt
    return y[0]


def exact(t):
    return 1.5 * np.exp(-t) + 0.5 * (np.sin(t) - np.cos(t))


def test_error_falls_sixteenfold_per_halving():
    errors = [abs(solve(dt) - exact(2.0)) for dt in (0.2, 0.1, 0.05)]
    rates = [errors[i] / errors[i + 1] for i in range(2)]
    assert all(14.0 < r < 18.0 for r in rates), rates
    assert errors[-1] < 1e-6
