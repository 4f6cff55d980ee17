"""The inline-arithmetic tanh, sine and cosine of the compiled loops, against numpy's."""

import numpy as np
import pytest

from coursekeeper.numerics import jit as _jit
from coursekeeper.numerics.elementary import (
    SIN_COS_RANGE,
    TANH_SMALL,
    cos,
    fast_sin_cos,
    fast_tanh,
    pow2,
    sin,
    tanh,
)


def ulps(got, want):
    """Distance in units in the last place of ``want``."""
    return np.abs(got - want) / np.spacing(np.maximum(np.abs(want), np.finfo(float).tiny))


@pytest.fixture(scope="module")
def points():
    rng = np.random.default_rng(5)
    return np.concatenate([
        np.linspace(-25.0, 25.0, 400_001),
        rng.normal(scale=3.0, size=200_000),
        np.logspace(-310, 1.5, 50_000),  # subnormals to saturation
        np.nextafter(TANH_SMALL, [0.0, 1.0]),  # both sides of the switch between forms
        [0.0, -0.0, 19.0, 19.5, 20.0, 21.0, 700.0, 1e300, np.inf, -np.inf],
    ])


def test_pow2_is_exact():
    k = np.arange(64.0)
    np.testing.assert_array_equal(pow2(k), 2.0 ** k)


def test_fast_tanh_within_two_ulp_of_numpy(points):
    assert ulps(fast_tanh(points), np.tanh(points)).max() <= 2.0


def test_fast_tanh_is_odd_and_saturates(points):
    np.testing.assert_array_equal(fast_tanh(-points), -fast_tanh(points))
    assert np.signbit(fast_tanh(-0.0)) and fast_tanh(0.0) == 0.0
    assert fast_tanh(np.inf) == 1.0 and fast_tanh(-np.inf) == -1.0
    assert fast_tanh(19.5) == np.tanh(19.5) == 1.0
    tiny = 1e-200
    assert fast_tanh(tiny) == tiny  # tanh(x) = x to double precision near 0


@pytest.mark.numba
def test_compiled_tanh_is_the_inline_arithmetic_within_two_ulp(points):
    """Compiled kernels get fast_tanh (products may be fused there), numpy gets np.tanh."""
    import numba

    _jit.register_kernels()

    @numba.njit(**_jit.KERNEL_OPTIONS)
    def compiled(x):
        out = np.empty_like(x)
        for i in range(x.size):
            out[i] = tanh(x[i])
        return out

    got = compiled(points)
    assert ulps(got, np.tanh(points)).max() <= 2.0
    assert ulps(got, fast_tanh(points)).max() <= 2.0
    np.testing.assert_array_equal(tanh(points), np.tanh(points))


@pytest.fixture(scope="module")
def angles():
    rng = np.random.default_rng(6)
    return np.concatenate([
        np.linspace(-20.0, 20.0, 200_001),
        rng.uniform(-SIN_COS_RANGE, SIN_COS_RANGE, 100_000),
        rng.normal(scale=0.1, size=50_000),  # roll angles
        np.arange(-2000, 2001) * (np.pi / 4),  # quadrant boundaries and zeros of sin, cos
        np.logspace(-300, 0, 2_000), [0.0, -0.0],
    ])


def test_fast_sin_cos_within_two_ulp_of_numpy(angles):
    s, c = fast_sin_cos(angles)
    assert ulps(s, np.sin(angles)).max() <= 2.0
    assert ulps(c, np.cos(angles)).max() <= 2.0
    assert np.all(s * s + c * c - 1.0 <= 4 * np.finfo(float).eps)
    assert fast_sin_cos(1e-200) == (1e-200, 1.0)


@pytest.mark.numba
def test_compiled_sin_and_cos_are_the_inline_arithmetic(angles):
    """Compiled kernels get fast_sin_cos (products may be fused there), numpy gets numpy's."""
    import numba

    _jit.register_kernels()

    @numba.njit(**_jit.KERNEL_OPTIONS)
    def compiled(x):
        s, c = np.empty_like(x), np.empty_like(x)
        for i in range(x.size):
            s[i], c[i] = sin(x[i]), cos(x[i])
        return s, c

    s, c = compiled(angles)
    assert ulps(s, np.sin(angles)).max() <= 2.0 and ulps(c, np.cos(angles)).max() <= 2.0
    assert sin(0.3) == np.sin(0.3) and cos(0.3) == np.cos(0.3)  # numpy's in numpy
