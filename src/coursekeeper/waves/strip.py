"""Strip-theory Froude-Krylov wave yaw moment (paper eq 14, corrected).

Derivation (body frame x forward, y starboard, z down; ship at speed U along +x).
A regular wave of amplitude ``zeta_a`` travelling in the direction
``(cos b, sin b)`` has, in the moving frame, the phase
``theta = w_e t + eps - k x cos b - k y sin b`` (:mod:`coursekeeper.waves.sea`) and
the undisturbed (Froude-Krylov) dynamic pressure

    p = rho g zeta_a exp(-k z) cos(theta).

Section ``j`` is a box of breadth ``B_j``, draught ``T_j`` and length ``dx_j``.
The pressure on its port wall (``y = -B/2``, outward normal -y) pushes towards
+y, that on its starboard wall towards -y, so the sway force per unit length is

    F_y = int_0^T [p(y=-B/2) - p(y=+B/2)] dz
        = -2 rho g zeta_a sin(k B sin(b) / 2) D sin(w_e t + eps - k x cos b),

using ``cos(a + c) - cos(a - c) = -2 sin a sin c``, with the depth factor
``D = int_0^T exp(-k z) dz = (1 - exp(-k T)) / k``. The yaw moment (positive
bow to starboard) ``N = sum_j x_j F_y,j dx_j`` expands, with
``sin(a - c) = sin a cos c - cos a sin c``, into eq 14,

    N = zeta_a [d1 cos(w_e t + eps) + d2 sin(w_e t + eps)],
    d1 =  2 rho g sum_j x_j D_j sin(k x_j cos b) sin(k B_j sin(b) / 2) dx_j,
    d2 = -2 rho g sum_j x_j D_j cos(k x_j cos b) sin(k B_j sin(b) / 2) dx_j.

Consequences checked by the tests: the moment vanishes in head and following
seas (``sin b = 0``: both walls see the same pressure); it is odd in ``b``; in
long waves (``k -> 0``) ``d2 -> -rho g k sin(b) sum x_j B_j T_j dx_j`` (the
pressure gradient times the first moment of the displaced volume about the
origin, so it falls like ``k``, or like ``k^2`` if the origin is at the LCB) and
``d1 ~ k^2``; and the midpoint strip sum converges to the exact pressure
integral over the box walls like ``dx^2``.

Depth factor. ``depth_factor="exact"`` (default) uses ``(1 - exp(-k T)) / k``;
``"paper"`` uses the paper's ``T exp(-k T / 2)``, which is the same to
``O((k T)^2 / 24)`` (their ratio is ``(k T / 2) / sinh(k T / 2)``).

The printed eq 14 differs in two ways (NOTES.md). (i) It pairs
``cos(k x cos b)`` with the cosine term and ``sin(k x cos b)`` with the sine
term, both with a + sign: that is the derived moment with every phase
``eps_i`` shifted by ``pi / 2``, which, with independent uniform phases, leaves
the moment's statistics (variance, spectrum, distribution) unchanged.
(ii) It prints ``sin[k B sin(b / 2)]`` where the wall integral gives
``sin(k B sin(b) / 2)``: a misprint, which would give a yaw moment in head seas.
:func:`printed_strip_yaw_coefficients` keeps the printed form for comparison.

Not included: pressure on the transverse faces of the stepped boxes (a moment
``-y F_x``, small for a slender hull), diffraction and radiation forces.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.ship.hull import HullSections
from coursekeeper.units import G_STANDARD
from coursekeeper.validation import InputError, finite_array, one_of, positive, positive_int
from coursekeeper.waves.sea import WaveComponents, encounter_frequency, wave_number
from coursekeeper.waves.wave_load import WaveLoad

RHO_NAVAL_VESSEL = 1014.0
"""Water density of the naval vessel data, kg/m^3."""

DEPTH_FACTORS = ("exact", "paper")


def _wave_number_array(k):
    kk = finite_array("k", k)
    if np.any(kk < 0.0):
        raise InputError(f"k must be >= 0, got {kk!r}")
    return kk


def depth_factor_values(k, draught, depth_factor="exact"):
    """Depth factor ``D`` of a box side wall, m (eq 14).

    Parameters
    ----------
    k : array_like
        Wave number, rad/m (>= 0); broadcast with ``draught``.
    draught : array_like
        Section draught ``T``, m.
    depth_factor : {"exact", "paper"}
        ``"exact"``: ``int_0^T exp(-k z) dz = (1 - exp(-k T)) / k`` (``T`` at k = 0);
        ``"paper"``: ``T exp(-k T / 2)``.

    Returns
    -------
    ndarray
        ``D``, m.
    """
    one_of("depth_factor", depth_factor, DEPTH_FACTORS)
    k = np.asarray(k, dtype=float)
    t = np.asarray(draught, dtype=float)
    if depth_factor == "paper":
        return t * np.exp(-0.5 * k * t)
    kt = k * t
    # expm1 keeps precision for small kT; the ratio tends to T at k = 0.
    safe = np.where(kt > 0.0, kt, 1.0)
    return np.where(kt > 0.0, -np.expm1(-safe) / safe, 1.0) * t


def _prepare(k, heading, hull):
    if not isinstance(hull, HullSections):
        raise InputError(f"hull must be a HullSections, got {type(hull).__name__}")
    kk = _wave_number_array(k)
    beta = finite_array("heading", heading)
    kk, beta = np.broadcast_arrays(kk, beta)
    return kk[..., None], beta[..., None]


def strip_yaw_coefficients(k, heading, hull, rho=RHO_NAVAL_VESSEL, g=G_STANDARD,
                           depth_factor="exact"):
    """Coefficients ``(d1, d2)`` of the Froude-Krylov yaw moment, corrected eq 14.

    ``N(t) = zeta_a [d1 cos(w_e t + eps) + d2 sin(w_e t + eps)]`` (module docstring).

    Parameters
    ----------
    k : float or array_like
        Wave number, rad/m (>= 0).
    heading : float or array_like
        Encounter angle ``beta``, rad (``pi`` head seas); broadcast with ``k``.
    hull : HullSections
        Box sections ``x_j``, ``B_j``, ``T_j``, ``dx_j`` in the body frame, m.
    rho : float, optional
        Water density, kg/m^3.
    g : float, optional
        Gravity, m/s^2.
    depth_factor : {"exact", "paper"}, optional
        Depth integral, see :func:`depth_factor_values`.

    Returns
    -------
    d1, d2 : ndarray
        Per unit wave amplitude, N m/m, of the broadcast shape of ``k`` and ``heading``.
    """
    rho = positive("rho", rho)
    g = positive("g", g)
    kk, beta = _prepare(k, heading, hull)
    d = depth_factor_values(kk, hull.draught, depth_factor)
    side = np.sin(0.5 * kk * hull.breadth * np.sin(beta))  # eq 14, corrected sin(k B sin(b)/2)
    kx = kk * hull.x * np.cos(beta)
    w = 2.0 * rho * g * hull.x * d * side * hull.dx
    d1 = np.sum(w * np.sin(kx), axis=-1)  # eq 14, d_i1
    d2 = -np.sum(w * np.cos(kx), axis=-1)  # eq 14, d_i2
    return d1, d2


def printed_strip_yaw_coefficients(k, heading, hull, rho=RHO_NAVAL_VESSEL, g=G_STANDARD):
    """The paper's eq 14 exactly as printed (uncorrected), for comparison only.

    ``d1 = 2 rho g sum exp(-k T/2) T x sin[k B sin(b/2)] cos(k x cos b) dx`` and
    ``d2 = 2 rho g sum exp(-k T/2) T x sin[k B sin(b/2)] sin(k x cos b) dx``.
    Its ``sin(b/2)`` misprint gives a moment in head seas; see the module docstring.

    Parameters
    ----------
    k : float or array_like
        Wave number, rad/m (>= 0).
    heading : float or array_like
        Encounter angle ``beta``, rad (``pi`` head seas); broadcast with ``k``.
    hull : HullSections
        Box sections ``x_j``, ``B_j``, ``T_j``, ``dx_j`` in the body frame, m.
    rho : float, optional
        Water density, kg/m^3.
    g : float, optional
        Gravity, m/s^2.

    Returns
    -------
    d1, d2 : ndarray
        Per unit wave amplitude, N m/m, of the broadcast shape of ``k`` and ``heading``.
    """
    rho = positive("rho", rho)
    g = positive("g", g)
    kk, beta = _prepare(k, heading, hull)
    d = depth_factor_values(kk, hull.draught, "paper")
    side = np.sin(kk * hull.breadth * np.sin(0.5 * beta))  # as printed
    kx = kk * hull.x * np.cos(beta)
    w = 2.0 * rho * g * hull.x * d * side * hull.dx
    return np.sum(w * np.cos(kx), axis=-1), np.sum(w * np.sin(kx), axis=-1)


def strip_wave_load(components: WaveComponents, heading, speed, hull, rho=RHO_NAVAL_VESSEL,
                    g=G_STANDARD, depth_factor="exact") -> WaveLoad:
    """Yaw moment of a sea realisation on a moving hull, eq 14 with eq 13.

    Parameters
    ----------
    components : WaveComponents
        Sea realisation (absolute frequencies, amplitudes, phases).
    heading : float
        Encounter angle ``beta``, rad.
    speed : float
        Ship speed ``U``, m/s.
    hull : HullSections
        Section table in the body frame of the yaw equation.
    rho : float, optional
        Water density, kg/m^3.
    g : float, optional
        Gravity, m/s^2.
    depth_factor : {"exact", "paper"}, optional
        See :func:`depth_factor_values`.

    Returns
    -------
    WaveLoad
        ``omega_e`` (eq 13), ``cos_amp = d1 zeta``, ``sin_amp = d2 zeta`` (N m) and
        the same phases ``eps``.
    """
    k = wave_number(components.omega, g)  # deep water, from the absolute frequency
    d1, d2 = strip_yaw_coefficients(k, heading, hull, rho, g, depth_factor)
    w_e = encounter_frequency(components.omega, speed, heading, g)  # eq 13
    return WaveLoad(w_e, d1 * components.amplitude, d2 * components.amplitude, components.phase)


def numerical_box_yaw_moment(k, heading, hull, theta0, rho=RHO_NAVAL_VESSEL, g=G_STANDARD,
                             n_x=16, n_z=16):
    """Froude-Krylov yaw moment on the box hull by direct pressure quadrature (for tests).

    Each section is a box from ``x_j - dx_j/2`` to ``x_j + dx_j/2``; the moment is
    ``sum_j int int x [p(x, -B_j/2, z) - p(x, +B_j/2, z)] dz dx`` over its two side
    walls, with ``p = rho g exp(-k z) cos(theta0 - k x cos b - k y sin b)`` per
    unit wave amplitude, evaluated with Gauss-Legendre rules (``n_x`` nodes per
    section length, ``n_z`` over the draught). Unlike the strip sum it does not
    take ``x`` at the section centre, nor use the trigonometric identities of
    the derivation, so it checks both.

    Parameters
    ----------
    k : float or array_like
        Wave number, rad/m (>= 0).
    heading : float or array_like
        Encounter angle ``beta``, rad; broadcast with ``k`` and ``theta0``.
    hull : HullSections
        Box sections, m.
    theta0 : float or array_like
        Wave phase at the body origin ``w_e t + eps``, rad.
    rho, g : float, optional
        Water density (kg/m^3) and gravity (m/s^2).
    n_x, n_z : int, optional
        Gauss-Legendre nodes per section along x and over the depth.

    Returns
    -------
    ndarray
        Yaw moment per unit wave amplitude, N m/m.
    """
    rho = positive("rho", rho)
    g = positive("g", g)
    if not isinstance(hull, HullSections):
        raise InputError(f"hull must be a HullSections, got {type(hull).__name__}")
    kk = _wave_number_array(k)
    kk, beta, th = np.broadcast_arrays(kk, finite_array("heading", heading),
                                       finite_array("theta0", theta0))
    sx, wx = np.polynomial.legendre.leggauss(positive_int("n_x", n_x))
    sz, wz = np.polynomial.legendre.leggauss(positive_int("n_z", n_z))
    # Node arrays shaped (..., section, x node, z node).
    x = hull.x[:, None, None] + 0.5 * hull.dx[:, None, None] * sx[None, :, None]
    z = 0.5 * hull.draught[:, None, None] * (1.0 + sz[None, None, :])
    weight = (0.25 * hull.dx * hull.draught)[:, None, None] * wx[None, :, None] * wz
    half_b = 0.5 * hull.breadth[:, None, None]
    e = (..., None, None, None)
    kk, beta, th = kk[e], beta[e], th[e]
    along = th - kk * x * np.cos(beta)
    across = kk * half_b * np.sin(beta)
    p_port = rho * g * np.exp(-kk * z) * np.cos(along + across)  # y = -B/2
    p_stbd = rho * g * np.exp(-kk * z) * np.cos(along - across)  # y = +B/2
    return np.sum(x * (p_port - p_stbd) * weight, axis=(-3, -2, -1))


__all__ = ["DEPTH_FACTORS", "RHO_NAVAL_VESSEL", "depth_factor_values", "numerical_box_yaw_moment",
           "printed_strip_yaw_coefficients", "strip_wave_load", "strip_yaw_coefficients"]
