"""``coursekeeper identify``: read a recorded log, identify eq 9, write a configuration.

A log is a CSV file with a header line and the columns

* ``t_s``: time, s;
* ``<prefix>psi_deg``: heading, deg (unwrapped here, so 359 -> 1 deg is a 2 deg turn);
* ``<prefix>r_deg_s``: rate of turn, deg/s;
* ``<prefix>delta_deg``: rudder angle reached (applied), deg, eq-9 sign (positive to port),

where the prefix is empty (the NMEA autopilot's ``--log``) or ``<name>_``: a controller
of ``simulate``'s ``timeseries.csv`` or a manoeuvre of ``manoeuvres``' (``zigzag20_1dof``
...). Every problem is an :class:`~coursekeeper.validation.InputError` naming the file
and the column.
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import numpy as np

from coursekeeper.validation import InputError

SIGNALS = ("psi_deg", "r_deg_s", "delta_deg")
"""Column suffixes a log must have for one prefix (heading, rate, rudder reached)."""

MAX_LOG_BYTES = 1 << 30
"""Largest log read (1 GiB)."""


MAX_HEADER_CHARS = 100_000
"""Longest header line read, characters."""

LIMITS = {"t_s": 1e10, "psi_deg": 1e7, "r_deg_s": 360.0, "delta_deg": 90.0}
"""Largest magnitude read in each column (by suffix): a rate beyond a turn a second or a
rudder beyond 90 deg is not a ship's, and larger numbers overflow ``r |r|``."""


def _columns(name, header, controller):
    """The prefix, the four columns and their positions in ``header``."""
    if "t_s" not in header:
        raise InputError(f"{name} has no column 't_s' (columns: {', '.join(header[:8])[:200]})")
    prefixes = sorted({h[: -len(s)] for h in header for s in SIGNALS if h.endswith(s)
                       and all(h[: -len(s)] + x in header for x in SIGNALS)})
    if controller is not None:
        prefix = controller + "_"
        if prefix not in prefixes:
            missing = [prefix + s for s in SIGNALS if prefix + s not in header]
            raise InputError(f"{name} has no column {missing[0]!r} (runs: "
                             f"{', '.join(q.rstrip('_') or '-' for q in prefixes) or 'none'})")
    elif "" in prefixes:
        prefix = ""
    elif len(prefixes) == 1:
        prefix = prefixes[0]
    elif prefixes:
        raise InputError(f"{name} holds several runs ({', '.join(q.rstrip('_') for q in prefixes)}"
                         f"): pick one with --controller")
    else:
        raise InputError(f"{name} has no columns {', '.join(SIGNALS)} (with or without a "
                         f"'<controller>_' prefix)")
    columns = ["t_s"] + [prefix + s for s in SIGNALS]
    return prefix, columns, [header.index(c) for c in columns]


def _read_rows(name, fh, columns, index, size, progress):
    """The four columns of the rows after the header, checked, as an (n, 4) array.

    Read row by row into growing float buffers (32 bytes a row, whatever the other
    columns hold); ``progress`` (a callable taking one line, or None) hears every 10 s.
    """
    import time
    from array import array

    buffers = [array("d") for _ in columns]
    limits = [next(v for k, v in LIMITS.items() if c.endswith(k)) for c in columns]
    last = time.monotonic()
    for i, row in enumerate(csv.reader(fh)):
        for c, k, limit, buf in zip(columns, index, limits, buffers, strict=True):
            try:
                value = float(row[k])
            except (IndexError, ValueError):
                raise InputError(f"{name} column {c!r} row {i + 2}: not a number") from None
            if not math.isfinite(value):
                raise InputError(f"{name} column {c!r} row {i + 2}: {row[k]!r} is not finite")
            if abs(value) > limit:
                raise InputError(f"{name} column {c!r} row {i + 2}: {row[k][:40]!r} is beyond "
                                 f"+-{limit:g}")
            buf.append(value)
        if progress is not None and i % 4096 == 0 and time.monotonic() - last > 10.0:
            last = time.monotonic()
            progress(f"identify: read {i + 1} rows of {size / 1e6:.0f} MB")
    return np.column_stack([np.frombuffer(b, dtype=float) for b in buffers]) if buffers[0] \
        else np.empty((0, len(columns)))


def read_log(path, controller: str | None = None, progress=None):
    """The heading, rate and rudder of one prefix of a log, SI units.

    Parameters
    ----------
    path : str or Path
        The CSV log.
    controller : str, optional
        Prefix of the columns (``"asmc_ndo"``, ``"zigzag20_1dof"``); needed only when the
        log has several.
    progress : callable, optional
        Told one line of how far the reading is, every 10 s of it.

    Returns
    -------
    t, psi, r, delta : ndarray
        Time (s), unwrapped heading (rad), rate (rad/s), rudder reached (rad).
    """
    name = f"log {os.fspath(path)!r}"
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{name} does not exist" if not p.exists() else f"{name} is not a file")
    size = p.stat().st_size
    if size > MAX_LOG_BYTES:
        raise InputError(f"{name} is larger than {MAX_LOG_BYTES >> 20} MiB")
    try:
        with open(p, newline="", encoding="utf-8") as fh:
            try:
                first = fh.readline(MAX_HEADER_CHARS + 1)
                if len(first) > MAX_HEADER_CHARS:
                    raise InputError(f"{name}: the header line is longer than "
                                     f"{MAX_HEADER_CHARS} characters")
                if not first.strip():
                    raise InputError(f"{name} is empty" if not first else
                                     f"{name}: the first line (the header) is empty")
                header = [h.strip() for h in next(csv.reader([first]))]
                prefix, columns, index = _columns(name, header, controller)
                data = _read_rows(name, fh, columns, index, size, progress)
            except csv.Error as exc:
                raise InputError(f"{name} is not a CSV file the reader accepts: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{name} cannot be read: {exc}") from None
    if data.shape[0] < 50:
        raise InputError(f"{name} column {columns[1]!r}: {data.shape[0]} rows, too short to "
                         f"identify (at least 50)")
    t = data[:, 0]
    if np.any(np.diff(t) <= 0):
        raise InputError(f"{name} column 't_s' must increase, it does not at row "
                         f"{int(np.argmax(np.diff(t) <= 0)) + 3}")
    psi = np.unwrap(np.deg2rad(data[:, 1]))
    return t, psi, np.deg2rad(data[:, 2]), np.deg2rad(data[:, 3])


def identified_config(fit) -> dict:
    """The configuration overrides of an identified model: ``[vessel]`` ``a1, a2, a3``.

    ``a4`` is left to the vessel (the record measures no moment).

    Parameters
    ----------
    fit : IdentifiedModel
        The identification.
    """
    from coursekeeper.apps.config import validate

    overrides = {"vessel": {"a1": fit.a1, "a2": fit.a2, "a3": fit.a3}}
    validate(overrides)  # the ranges of the schema
    return overrides


def write_new_file(path, text: str, *, overwrite: bool = False) -> Path:
    """Write ``text`` to a plain output file: refused if it exists, unless ``overwrite``.

    Parameters
    ----------
    path : str or Path
        The file.
    text : str
        Its content.
    overwrite : bool, optional
        Replace an existing file that ``identify`` wrote (its first line
        :data:`~coursekeeper.apps.output_folder.IDENTIFY_HEADER`); any other file is
        refused, kept as it is.
    """
    from coursekeeper.apps.output_folder import IDENTIFY_HEADER, check_output_file, first_line

    p = check_output_file(path, "--out", overwrite=overwrite,
                          written_by=lambda f: first_line(f).startswith(IDENTIFY_HEADER),
                          what="a configuration written by coursekeeper identify")
    if not p.parent.is_dir():
        raise InputError(f"--out {os.fspath(p)!r}: no folder {os.fspath(p.parent)!r}")
    tmp = p.with_name(f".{p.name}.tmp{os.getpid()}")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, p)
    return p


def run_identify(path, *, controller: str | None = None, method: str = "output_error",
                 smoothing: float = 1.0, quadratic: bool = True, level: float = 0.95,
                 progress=None) -> dict:
    """Identify eq 9 from a log: both estimators, the chosen one written.

    Parameters
    ----------
    path : str or Path
        The CSV log (:func:`read_log`).
    controller : str, optional
        Prefix of the columns.
    method : str, optional
        ``"output_error"`` (default) or ``"equation_error"``: the one in ``"config"``.
    smoothing : float, optional
        Kernel of the equation error, s.
    quadratic : bool, optional
        Fit ``a2`` (default).
    level : float, optional
        Confidence level, dimensionless.
    progress : callable, optional
        Told one line at each stage (and every 10 s of reading a long log).

    Returns
    -------
    dict
        ``{"log", "controller", "method", "fits": {method: IdentifiedModel.to_dict()},
        "identifiability": {"explained", "warnings"}, "config": overrides}``; ``"_fit"``
        holds the chosen IdentifiedModel.

    Raises
    ------
    InputError
        A bad log, or one that does not determine eq 9
        (:func:`~coursekeeper.ship.identification.identifiability`: closed-loop course
        keeping in waves, too little excitation), with the reasons on one line.
    """
    from coursekeeper.ship.equation_error import equation_error_fit
    from coursekeeper.ship.identification import identifiability
    from coursekeeper.ship.identification_record import uniform_record
    from coursekeeper.ship.output_error import output_error_fit

    if method not in ("output_error", "equation_error"):
        raise InputError(f"--method must be output_error or equation_error, got {method!r}")
    say = progress or (lambda line: None)
    name = f"log {os.fspath(path)!r}"
    t, psi, r, delta = uniform_record(*read_log(path, controller, progress=progress),
                                      name=name)
    say(f"identify: {t.size} samples of {t[1] - t[0]:g} s ({t[-1] - t[0]:.0f} s); "
        f"equation error")
    try:
        ee = equation_error_fit(t, r, delta, smoothing=smoothing, quadratic=quadratic,
                                level=level)
        say("identify: output error")
        oe = output_error_fit(t, psi, r, delta, quadratic=quadratic, level=level, initial=ee)
    except InputError as exc:
        raise InputError(f"{name}: {exc}") from None
    except (np.linalg.LinAlgError, FloatingPointError, OverflowError) as exc:
        raise InputError(f"{name} does not determine eq 9: the fit failed ({exc}); identify "
                         f"from a zig-zag or course changes") from None
    verdict = identifiability(t, psi, r, delta, ee, oe, method)
    if not verdict.usable:
        # the advice first: a long path and reasons are cut at the CLI's 300 characters
        raise InputError(f"{name} does not determine eq 9 ({method.replace('_', ' ')}); use a "
                         f"zig-zag or course changes: {'; '.join(verdict.refusals[:2])}")
    for line in verdict.warnings:
        say(f"warning: {line}")
    fit = oe if method == "output_error" else ee
    return {"log": os.fspath(path), "controller": controller, "method": method,
            "fits": {"equation_error": ee.to_dict(), "output_error": oe.to_dict()},
            "identifiability": {"explained": verdict.explained,
                                "warnings": list(verdict.warnings)},
            "config": identified_config(fit), "_fit": fit}


__all__ = ["MAX_LOG_BYTES", "SIGNALS", "identified_config", "read_log", "run_identify",
           "write_new_file"]
