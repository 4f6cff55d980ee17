"""Numerical plumbing: the kernel registry (numpy or numba), inline elementary functions."""

from coursekeeper.numerics.jit import kernel, numba_available

__all__ = ["kernel", "numba_available"]
