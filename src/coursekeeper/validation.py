"""Small checks that turn bad parameters into clear ``ValueError`` messages.

Every message names the field and the offending value, so a user who wrote a
negative wave height in a config file is told ``hs_m = -1.0`` rather than meeting
a NaN three modules later.
"""

from __future__ import annotations

import math

import numpy as np


class InputError(ValueError):
    """Bad input from a user: a parameter, an option, a configuration or a file.

    The command line turns exactly this type (and its subclasses) into a one-line
    message and exit code 2; any other exception is a bug and keeps its traceback.
    It is a ``ValueError``, so library callers may catch either.
    """


def _as_float(name: str, value) -> float:
    # text is not a number here (float("0.5") would pass it): configuration layers parse it
    if isinstance(value, (bool, str, bytes)):
        raise InputError(f"{name} must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise InputError(f"{name} must be finite, got {value!r}")
    return x


def finite(name: str, value) -> float:
    """Return ``value`` as a finite float or raise :class:`InputError` naming ``name``.

    Parameters
    ----------
    name : str
        Name of the quantity, for the error message (an option or configuration key).
    value : object
        Value to check.
    """
    return _as_float(name, value)


def positive(name: str, value) -> float:
    """Return ``value`` as a finite float > 0 or raise :class:`InputError` naming ``name``.

    Parameters
    ----------
    name : str
        Name of the quantity, for the error message (an option or configuration key).
    value : object
        Value to check.
    """
    x = _as_float(name, value)
    if x <= 0.0:
        raise InputError(f"{name} must be > 0, got {value!r}")
    return x


def non_negative(name: str, value) -> float:
    """Return ``value`` as a finite float >= 0 or raise :class:`InputError` naming ``name``.

    Parameters
    ----------
    name : str
        Name of the quantity, for the error message (an option or configuration key).
    value : object
        Value to check.
    """
    x = _as_float(name, value)
    if x < 0.0:
        raise InputError(f"{name} must be >= 0, got {value!r}")
    return x


def in_range(name: str, value, low: float, high: float) -> float:
    """Return ``value`` as a float in ``[low, high]`` or raise :class:`InputError`.

    Parameters
    ----------
    name : str
        Name of the quantity, for the error message (an option or configuration key).
    value : object
        Value to check.
    low, high : float
        Bounds, inclusive, in the unit of ``value``.
    """
    x = _as_float(name, value)
    if not (low <= x <= high):
        raise InputError(f"{name} must be in [{low}, {high}], got {value!r}")
    return x


def positive_int(name: str, value) -> int:
    """Return ``value`` as an int >= 1 or raise :class:`InputError` naming ``name``.

    Parameters
    ----------
    name : str
        Name of the quantity, for the error message (an option or configuration key).
    value : object
        Value to check.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} must be a positive integer, got {value!r}")
    if value < 1:
        raise InputError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def one_of(name: str, value, choices) -> str:
    """Return ``value`` if it is one of ``choices`` or raise :class:`InputError`.

    Parameters
    ----------
    name : str
        Name of the quantity, for the error message (an option or configuration key).
    value : object
        Value to check.
    choices : iterable of str
        Admissible values.
    """
    if value not in choices:
        raise InputError(f"{name} must be one of {sorted(choices)}, got {value!r}")
    return value


def finite_array(name: str, value, ndim: int | None = None) -> np.ndarray:
    """Return ``value`` as a float array with only finite entries, or raise :class:`InputError`.

    Parameters
    ----------
    name : str
        Name of the quantity, for the error message (an option or configuration key).
    value : object
        Value to check.
    ndim : int, optional
        Number of dimensions required (any if None).
    """
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numeric, got {value!r}") from None
    if ndim is not None and a.ndim != ndim:
        raise InputError(f"{name} must be {ndim}-dimensional, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite, got {a!r}")
    return a


def with_phase(obj, name: str, phase, shape: tuple):
    """A copy of the frozen dataclass ``obj`` whose ``phase`` field is ``phase``, checked.

    Only the new phases are checked (finite, of ``shape``; stored as a read-only copy, never
    the caller's array); the other fields are ``obj``'s own, already checked and read-only,
    and are shared: the copy skips ``__post_init__``.

    Parameters
    ----------
    obj : dataclass instance
        A frozen dataclass with a ``phase`` field (a wave realisation or load).
    name : str
        Its class name, for the error message.
    phase : array_like
        The new phases, rad.
    shape : tuple
        Their required shape.
    """
    import dataclasses

    phase = finite_array(f"{name}.phase", phase).copy()
    if phase.shape != shape:
        raise InputError(f"{name}.phase must have shape {shape}, got {phase.shape}")
    phase.setflags(write=False)
    out = object.__new__(type(obj))
    for field in dataclasses.fields(obj):
        object.__setattr__(out, field.name, getattr(obj, field.name))
    object.__setattr__(out, "phase", phase)
    return out


def per_ship(name: str, value, n: int) -> np.ndarray:
    """``value`` (one number, or one per ship) as ``n`` finite floats, or raise :class:`InputError`.

    Parameters
    ----------
    name : str
        Name of the quantity, for the error message.
    value : float or array_like
        One value for all ships, or ``n`` values.
    n : int
        Number of ships.
    """
    try:
        a = np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numeric, got {value!r}") from None
    if a.size not in (1, n) or not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite, one value or one per ship, got {value!r}")
    return np.broadcast_to(a, (n,)).copy()


__all__ = ["InputError", "finite", "finite_array", "in_range", "non_negative", "one_of",
           "per_ship", "positive", "positive_int", "with_phase"]
