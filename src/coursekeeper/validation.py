"""Small checks that turn bad parameters into clear ``ValueError`` messages.

Every message names the field and the offending value, so a user who wrote a
negative wave height in a config file is told ``hs_m = -1.0`` rather than meeting
a NaN three modules later.

The one validation mechanism of the package: the functions below check one value, and the
field checks (:class:`Number`, :class:`Integer`, :class:`Choice`, :class:`Flag`,
:class:`Text`, :class:`Optional`, :class:`NameList`) are the same checks bound to a field's
range, with the valid values described for the documentation and as JSON Schema. The
configuration schema (:data:`coursekeeper.apps.config.SCHEMA`), the campaign file and the
command-line options all check through them; :func:`collect` gathers every problem of a
table at once.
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
    except OverflowError:  # an integer beyond any float (TOML allows 1 and 400 zeros)
        raise InputError(f"{name} must be finite, got an integer of "
                         f"{len(str(abs(value)))} digits") from None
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


def _short(x: float) -> str:
    """``x`` in its shortest form (``60``, ``1e+07``) unless that would round it."""
    text = f"{x:g}"
    return text if float(text) == x else repr(float(x))


def _span(low: float, high: float, low_open: bool = False, high_open: bool = False) -> str:
    return (f"{'(' if low_open else '['}{_short(low)}, {_short(high)}"
            f"{')' if high_open else ']'}")


def in_range(name: str, value, low: float, high: float, *, low_open: bool = False,
             high_open: bool = False, unit: str = "") -> float:
    """Return ``value`` as a float in ``[low, high]`` or raise :class:`InputError`.

    Parameters
    ----------
    name : str
        Name of the quantity, for the error message (an option or configuration key).
    value : object
        Value to check.
    low, high : float
        Bounds, inclusive unless open, in the unit of ``value``.
    low_open, high_open : bool, optional
        Exclude the lower (upper) bound itself.
    unit : str, optional
        The unit of ``value``, for the error message (``"s"``, ``"deg"``).
    """
    x = _as_float(name, value)
    if (x <= low if low_open else x < low) or (x >= high if high_open else x > high):
        where = _span(low, high, low_open, high_open) + (f" {unit}" if unit else "")
        raise InputError(f"{name} must be in {where}, got {value!r}")
    return x


def int_in_range(name: str, value, low: int, high: int | None = None, *, note: str = "") -> int:
    """Return ``value`` as an int in ``[low, high]`` (``>= low`` without ``high``) or raise
    :class:`InputError`.

    Parameters
    ----------
    name : str
        Name of the quantity, for the error message (an option or configuration key).
    value : object
        Value to check (a bool or a float is no integer).
    low : int
        Smallest value admitted.
    high : int, optional
        Largest value admitted (none if None).
    note : str, optional
        Why the range is what it is, for the error message (``" (4 per CPU core)"``).
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} must be an integer, got {value!r}")
    if high is not None and not low <= value <= high:
        raise InputError(f"{name} must be in [{low}, {high}]{note}, got {value!r}")
    if value < low:
        raise InputError(f"{name} must be >= {low}{note}, got {value!r}")
    return int(value)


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


# --- field checks: the functions above bound to one field's range -------------------------
class Check:
    """A field check: ``check(name, value)`` returns the value or raises :class:`InputError`.

    The message is one line naming ``name`` (a ``section.key`` or an option) and the value.
    :attr:`text` describes the valid values for the documentation, :meth:`json_schema`
    the same as JSON Schema (draft 2020-12). Subclasses hold the field's range and call the
    checks of this module.
    """

    text = "any value"

    def __call__(self, name: str, value):
        """Return ``value`` (as given) if it is valid, else raise :class:`InputError`.

        Parameters
        ----------
        name : str
            Where the value was given (``section.key``, ``grid.key`` or ``--option``).
        value : object
            Value to check.
        """
        return value

    def json_schema(self) -> dict:
        """The valid values as a JSON Schema fragment (its ``description`` is :attr:`text`)."""
        return {"description": self.text}


class Number(Check):
    """A finite number in ``[low, high]`` (either end open); ints and floats, no bools or text.

    Parameters
    ----------
    low, high : float, optional
        Bounds, in the field's unit (unbounded by default).
    low_open, high_open : bool, optional
        Exclude the bound itself.
    unit : str, optional
        The unit, for the error message of a command-line option (a configuration key
        carries its unit in its name).
    """

    def __init__(self, low: float = -math.inf, high: float = math.inf, *, low_open=False,
                 high_open=False, unit: str = ""):
        self.low, self.high = float(low), float(high)
        self.low_open, self.high_open, self.unit = low_open, high_open, unit
        self.text = f"number in {_span(self.low, self.high, low_open, high_open)}"

    def __call__(self, name: str, value):
        in_range(name, value, self.low, self.high, low_open=self.low_open,
                 high_open=self.high_open, unit=self.unit)
        return value

    def json_schema(self) -> dict:
        out = {"type": "number", "description": self.text}
        if math.isfinite(self.low):
            out["exclusiveMinimum" if self.low_open else "minimum"] = self.low
        if math.isfinite(self.high):
            out["exclusiveMaximum" if self.high_open else "maximum"] = self.high
        return out


class Integer(Check):
    """An integer in ``[low, high]`` (``>= low`` without ``high``); no bools or floats.

    Parameters
    ----------
    low : int, optional
        Smallest value (default 1).
    high : int, optional
        Largest value (unbounded if None).
    note : str, optional
        Why the range is what it is, for the error message.
    """

    def __init__(self, low: int = 1, high: int | None = None, *, note: str = ""):
        self.low, self.high, self.note = low, high, note
        self.text = f"integer in [{low}, {high}]" if high is not None else f"integer >= {low}"

    def __call__(self, name: str, value):
        int_in_range(name, value, self.low, self.high, note=self.note)
        return value

    def json_schema(self) -> dict:
        out = {"type": "integer", "description": self.text, "minimum": self.low}
        if self.high is not None:
            out["maximum"] = self.high
        return out


class Choice(Check):
    """One of a few names (or values).

    Parameters
    ----------
    *choices : str
        The admissible values, in the order the documentation lists them.
    """

    def __init__(self, *choices):
        self.choices = tuple(choices)
        self.text = "one of " + ", ".join(f"`{c}`" for c in choices)

    def __call__(self, name: str, value):
        if isinstance(value, bool) or value not in self.choices:
            raise InputError(f"{name} must be one of {list(self.choices)}, got {value!r}")
        return value

    def json_schema(self) -> dict:
        return {"enum": list(self.choices), "description": self.text}


class Flag(Check):
    """``true`` or ``false`` (a bool; 0 and 1 are not)."""

    text = "`true` or `false`"

    def __call__(self, name: str, value):
        if not isinstance(value, bool):
            raise InputError(f"{name} must be true or false, got {value!r}")
        return value

    def json_schema(self) -> dict:
        return {"type": "boolean", "description": self.text}


class Text(Check):
    """Non-empty text of at most ``max_length`` characters (a name or a path).

    Parameters
    ----------
    text : str
        What the text is, for the documentation.
    max_length : int, optional
        Longest text admitted (unbounded if None).
    what : str, optional
        What the text must be, for the error message.
    """

    def __init__(self, text: str, max_length: int | None = None, what: str = "a path"):
        self.text, self.max_length, self.what = text, max_length, what

    def __call__(self, name: str, value):
        if not (isinstance(value, str) and value
                and (self.max_length is None or len(value) <= self.max_length)):
            raise InputError(f"{name} must be {self.what}, got {value!r}")
        return value

    def json_schema(self) -> dict:
        out = {"type": "string", "minLength": 1, "description": self.text}
        if self.max_length is not None:
            out["maxLength"] = self.max_length
        return out


class Optional(Check):
    """``check``'s values, or None (an optional key left unset).

    Parameters
    ----------
    check : Check
        The check of a value that is given.
    """

    def __init__(self, check: Check):
        self.check = check
        self.text = f"{check.text} (optional)"

    def __call__(self, name: str, value):
        return value if value is None else self.check(name, value)

    def json_schema(self) -> dict:
        return {"anyOf": [self.check.json_schema(), {"type": "null"}],
                "description": self.text}


class NameList(Check):
    """A non-empty list of distinct names, each one of ``choices``.

    Parameters
    ----------
    choices : iterable of str
        The admissible names.
    """

    def __init__(self, choices):
        self.choices = tuple(choices)
        self.text = ("non-empty list of distinct names from "
                     + ", ".join(f"`{n}`" for n in self.choices))

    def __call__(self, name: str, value):
        if (not isinstance(value, list) or not value
                or any(isinstance(n, bool) or n not in self.choices for n in value)
                or len(set(value)) != len(value)):
            raise InputError(f"{name} must be a non-empty list of distinct names from "
                             f"{list(self.choices)}, got {value!r}")
        return value

    def json_schema(self) -> dict:
        return {"type": "array", "items": {"enum": list(self.choices)}, "minItems": 1,
                "uniqueItems": True, "description": self.text}


def collect(problems: list, check, name: str, value):
    """``check(name, value)``, its :class:`InputError` appended to ``problems`` instead.

    The way a table is checked with every problem reported at once.

    Parameters
    ----------
    problems : list of str
        Where a refusal's one-line message is appended.
    check : callable
        A field check (:class:`Check`).
    name : str
        Where the value was given (``section.key``, ``--option``).
    value : object
        Value to check.

    Returns
    -------
    bool
        True if the value passed.
    """
    try:
        check(name, value)
    except InputError as exc:
        problems.append(str(exc))
        return False
    return True


__all__ = ["Check", "Choice", "Flag", "InputError", "Integer", "NameList", "Number", "Optional",
           "Text", "collect", "finite", "finite_array", "in_range", "int_in_range",
           "non_negative", "one_of", "per_ship", "positive", "positive_int", "with_phase"]
