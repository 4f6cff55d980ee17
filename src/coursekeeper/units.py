"""Unit conversions and the one angle-wrapping function.

Everything inside :mod:`coursekeeper` is SI with angles in radians. Degrees and
knots appear only at the edges (configuration files, CLI, plots, NMEA), and they
are converted with the helpers below.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.numerics.jit import kernel

KNOT = 1852.0 / 3600.0
"""One knot in m/s (exact, by definition of the international nautical mile)."""

G_STANDARD = 9.81
"""Acceleration of gravity used throughout, m/s^2 (the value of the vessel data)."""


TWO_PI = 2.0 * np.pi
"""One turn, rad."""
INV_TWO_PI = 1.0 / TWO_PI


@kernel
def wrap(angle):
    """Kernel of :func:`wrap_angle`: ``angle - 2 pi floor((angle + pi) / 2 pi)``, rad.

    Plain arithmetic, so it runs on scalars, arrays and in compiled code; an angle
    already in ``[-pi, pi)`` comes back unchanged, bit for bit.

    Parameters
    ----------
    angle : float or ndarray
        Angle, rad.
    """
    return angle - TWO_PI * np.floor((angle + np.pi) * INV_TWO_PI)


def wrap_angle(angle):
    """Wrap an angle to ``[-pi, pi)``.

    This is the only heading-error wrapping function in the package: every
    controller and metric that forms ``psi - psi_d`` goes through it (or through
    its kernel :func:`wrap`), so that a setpoint of 359 deg seen from 1 deg is an
    error of -2 deg, not 358 deg.

    Parameters
    ----------
    angle : float or array_like
        Angle, rad.

    Returns
    -------
    float or ndarray
        The same angle in ``[-pi, pi)``, rad.
    """
    return wrap(np.asarray(angle, dtype=float))


def knots_to_m_s(speed_kn):
    """Convert a speed from knots to m/s (1 kn = 1852/3600 m/s).

    Parameters
    ----------
    speed_kn : float or ndarray
        Speed, kn.
    """
    return np.asarray(speed_kn, dtype=float) * KNOT


def m_s_to_knots(speed_m_s):
    """Convert a speed from m/s to knots.

    Parameters
    ----------
    speed_m_s : float or ndarray
        Speed, m/s.
    """
    return np.asarray(speed_m_s, dtype=float) / KNOT


deg = np.deg2rad
"""Degrees to radians (alias of :func:`numpy.deg2rad`, for edges only)."""
rad2deg = np.rad2deg
"""Radians to degrees (alias of :func:`numpy.rad2deg`, for edges only)."""


__all__ = ["G_STANDARD", "INV_TWO_PI", "KNOT", "TWO_PI", "deg", "knots_to_m_s", "m_s_to_knots",
           "rad2deg", "wrap", "wrap_angle"]
