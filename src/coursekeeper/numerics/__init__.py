"""Numerical plumbing: the kernel registry (numpy or numba), inline elementary functions."""
