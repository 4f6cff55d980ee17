"""Elementary functions in plain arithmetic, for the vectorised compiled loop.

numba compiles :func:`numpy.tanh` to a call into the C library, one value per
call: a loop that calls it cannot be vectorised (the ``pip`` build of llvmlite has
no vector maths library), and in the batch loop that one call per RK4 stage is
what keeps eight ships from sharing one set of vector instructions.
:func:`fast_tanh` is the same function written with multiplications, one division,
``floor``, ``abs`` and selects only, so that the compiler vectorises it with the
rest of the loop. :func:`tanh`, which the kernels call, is ``numpy.tanh`` in numpy and
:func:`fast_tanh` when compiled.

It is a kernel (:mod:`coursekeeper.numerics.jit`): the same source runs in numpy, where
the tests compare it with :func:`numpy.tanh` on millions of points (within 2 ulp).
"""

from __future__ import annotations

import numpy as np

from coursekeeper.numerics.jit import compiled_form, kernel, minimum, select

TANH_SMALL = 0.625
"""Below this ``|x|`` :func:`fast_tanh` uses its rational form, above it the exponential."""
TANH_SATURATE = 20.0
"""``|x|`` beyond which ``tanh(x)`` rounds to ``+-1`` in double precision (from 19.1)."""

# Cephes tanh.c (|x| < 0.625) and exp.c coefficients, see fast_tanh's references.
_TANH_P = (-9.64399179425052238628e-1, -9.92877231001918586564e1, -1.61468768441708447952e3)
_TANH_Q = (1.12811678491632931402e2, 2.23548839060100448583e3, 4.84406305325125486048e3)
_EXP_P = (1.26177193074810590878e-4, 3.02994407707441961300e-2, 9.99999999999999999910e-1)
_EXP_Q = (3.00198505138664455042e-6, 2.52448340349684104192e-3, 2.27265548208155028766e-1,
          2.00000000000000000005e0)
_LOG2E = 1.4426950408889634073599
_LN2_HI = 6.93145751953125e-1  # ln 2 in two parts (Cody-Waite): k * _LN2_HI is exact
_LN2_LO = 1.42860682030941723212e-6
# fdlibm k_sin.c / k_cos.c minimax coefficients on [-pi/4, pi/4], see fast_sin_cos
_SIN = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
        2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_COS = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
        -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)
_TWO_OVER_PI = 6.36619772367581382433e-01
# pi/2 in three parts of 33 significant bits (fdlibm's pio2_1, pio2_2, pio2_3 and the
# tail of the last): k * part is exact for |k| < 2^20
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_PIO2_3T = 8.47842766036889956997e-32
SIN_COS_RANGE = 1.0e5
"""``|x|`` (rad) up to which :func:`fast_sin_cos` keeps within 2 ulp of numpy (tested);
its three-part reduction is exact for ``|x| < 2^19 pi``, far beyond any heading here."""


@kernel
def pow2(k):
    """``2**k`` for an integer-valued float ``0 <= k < 64``, exactly, by its binary digits.

    Plain arithmetic (floors, multiplications by exact powers of two): no ``ldexp``
    and no bit casts, so that it vectorises when compiled.

    Parameters
    ----------
    k : float or ndarray
        Exponent, an integer in ``[0, 64)`` held as a float.
    """
    f1 = np.floor(k * 0.5)
    f2 = np.floor(k * 0.25)
    f3 = np.floor(k * 0.125)
    f4 = np.floor(k * 0.0625)
    f5 = np.floor(k * 0.03125)
    # each factor is 2^(2^b) if binary digit b of k is set, else 1
    low = (1.0 + (k - 2.0 * f1)) * (1.0 + 3.0 * (f1 - 2.0 * f2))
    mid = (1.0 + 15.0 * (f2 - 2.0 * f3)) * (1.0 + 255.0 * (f3 - 2.0 * f4))
    high = (1.0 + 65535.0 * (f4 - 2.0 * f5)) * (1.0 + 4294967295.0 * f5)
    return (low * mid) * high


@kernel
def fast_tanh(x):
    """Hyperbolic tangent in plain arithmetic, within 2 ulp of :func:`numpy.tanh` (kernel).

    Both forms below are evaluated and one is selected (no branch, so that a
    vector of eight values takes one path); each stays finite for every finite or
    infinite ``x``.

    * ``|x| < 0.625``: the rational approximation of Cephes,
      ``tanh(x) = x + x s P(s) / Q(s)`` with ``s = x^2`` (``P`` of degree 2, ``Q`` of
      degree 3), exact at 0 and ``x`` itself for tiny ``x``.
    * ``|x| >= 0.625``: ``tanh(|x|) = 1 - 2 / (exp(2|x|) + 1)``, with ``|x|`` clamped
      to :data:`TANH_SATURATE` (beyond it the value rounds to 1). ``exp(y)`` is
      Cephes's: Cody-Waite reduction ``y = k ln 2 + r`` (``ln 2`` in two parts,
      ``|r| <= ln(2) / 2``), ``exp(r) = (Q(r^2) + r P(r^2)) / (Q(r^2) - r P(r^2))``
      (a Pade-type form), and ``2^k`` built exactly by :func:`pow2`. The quotients
      of ``exp(r)`` and of ``2 / (exp(y) + 1)`` are merged into one.

    Both forms share a single division, ``A + B N / D`` with ``(A, B, N, D)``
    selected per element; the sign of ``x`` is copied on last, so the function is
    exactly odd (``fast_tanh(-0.0)`` is ``-0.0``). NaN is not supported.

    Parameters
    ----------
    x : float or ndarray
        Argument (dimensionless).

    Returns
    -------
    float or ndarray
        ``tanh(x)``.

    References
    ----------
    .. [1] S. L. Moshier, *Methods and Programs for Mathematical Functions*,
       Ellis Horwood / Prentice Hall, 1989; the Cephes Mathematical Library,
       ``tanh.c`` and ``exp.c`` (release 2.8, 2000), https://netlib.org/cephes/.
    .. [2] W. J. Cody and W. Waite, *Software Manual for the Elementary Functions*,
       Prentice Hall, 1980 (argument reduction of ``exp``).
    """
    ax = np.abs(x)
    # rational form, on |x| clamped to its range so that s cannot overflow
    xs = minimum(ax, TANH_SMALL)
    s = xs * xs
    n_small = s * ((_TANH_P[0] * s + _TANH_P[1]) * s + _TANH_P[2])
    d_small = ((s + _TANH_Q[0]) * s + _TANH_Q[1]) * s + _TANH_Q[2]
    # exponential form: 1 - 2 (q - p) / (2^k (q + p) + (q - p)), exp(r) = (q + p) / (q - p)
    y = 2.0 * minimum(ax, TANH_SATURATE)
    k = np.floor(_LOG2E * y + 0.5)
    r = (y - k * _LN2_HI) - k * _LN2_LO
    rr = r * r
    p = r * ((_EXP_P[0] * rr + _EXP_P[1]) * rr + _EXP_P[2])
    q = ((_EXP_Q[0] * rr + _EXP_Q[1]) * rr + _EXP_Q[2]) * rr + _EXP_Q[3]
    q_minus = q - p
    n_large = 2.0 * q_minus
    d_large = pow2(k) * (q + p) + q_minus
    small = ax < TANH_SMALL
    a = select(small, xs, 1.0)
    b = select(small, xs, -1.0)
    magnitude = a + b * (select(small, n_small, n_large) / select(small, d_small, d_large))
    return np.copysign(magnitude, x)


@kernel
def fast_sin_cos(x):
    """``(sin x, cos x)`` in plain arithmetic, within 2 ulp of numpy's (kernel).

    Cody-Waite reduction ``x = k pi/2 + r`` with ``k = round(2x/pi)`` and ``pi/2`` in
    three parts (each product with ``k`` exact, :data:`SIN_COS_RANGE`), the minimax
    polynomials of fdlibm on ``|r| <= pi/4`` (``sin r = r + r^3 S(r^2)``, degree 13;
    ``cos r = (1 - r^2/2) + r^4 C(r^2)`` with the compensated sum of fdlibm, degree
    14), and the quadrant ``k mod 4`` applied by selects (no branch, so that a vector
    of eight values takes one path). For headings and roll angles; NaN and infinities
    are not supported.

    Parameters
    ----------
    x : float or ndarray
        Angle, rad.

    Returns
    -------
    tuple
        ``(sin x, cos x)``.

    References
    ----------
    .. [1] Sun Microsystems, fdlibm 5.3 (1993), ``k_sin.c``, ``k_cos.c`` and
       ``e_rem_pio2.c``, https://netlib.org/fdlibm/.
    .. [2] W. J. Cody and W. Waite, *Software Manual for the Elementary Functions*,
       Prentice Hall, 1980 (argument reduction).
    """
    k = np.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    r = r - k * _PIO2_3T
    z = r * r
    w = z * z
    s_poly = _SIN[1] + z * (_SIN[2] + z * _SIN[3]) + z * w * (_SIN[4] + z * _SIN[5])
    sin_r = r + (z * r) * (_SIN[0] + z * s_poly)
    c_poly = z * (_COS[0] + z * (_COS[1] + z * _COS[2])) + w * w * (_COS[3] + z * (
        _COS[4] + z * _COS[5]))
    hz = 0.5 * z
    one_minus = 1.0 - hz
    cos_r = one_minus + (((1.0 - one_minus) - hz) + z * c_poly)
    q = k - 4.0 * np.floor(k * 0.25)  # quadrant 0..3
    odd = (q == 1.0) | (q == 3.0)
    s = select(odd, cos_r, sin_r)
    c = select(odd, sin_r, cos_r)
    return select(q >= 2.0, -s, s), select((q == 1.0) | (q == 2.0), -c, c)


def sin(x):
    """Sine for kernels: :func:`numpy.sin` in numpy; :func:`fast_sin_cos` when compiled.

    Parameters
    ----------
    x : float or ndarray
        Angle, rad.
    """
    return np.sin(x)


def cos(x):
    """Cosine for kernels: :func:`numpy.cos` in numpy; :func:`fast_sin_cos` when compiled.

    Parameters
    ----------
    x : float or ndarray
        Angle, rad.
    """
    return np.cos(x)


@compiled_form(sin)
def _sin(x):
    return lambda x: fast_sin_cos(x)[0]


@compiled_form(cos)
def _cos(x):
    return lambda x: fast_sin_cos(x)[1]


def tanh(x):
    """Hyperbolic tangent for kernels: :func:`numpy.tanh` in numpy.

    Compiled, it is :func:`fast_tanh` (plain arithmetic, within 2 ulp of
    :func:`numpy.tanh`), which vectorises where a libm call cannot.

    Parameters
    ----------
    x : float or ndarray
        Argument, dimensionless.
    """
    return np.tanh(x)


@compiled_form(tanh)
def _tanh(x):
    return lambda x: fast_tanh(x)


__all__ = ["SIN_COS_RANGE", "TANH_SATURATE", "TANH_SMALL", "cos", "fast_sin_cos", "fast_tanh",
           "pow2", "sin", "tanh"]
