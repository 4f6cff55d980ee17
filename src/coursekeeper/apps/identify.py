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


def read_log(path, controller: str | None = None):
    """The heading, rate and rudder of one prefix of a log, SI units.

    Parameters
    ----------
    path : str or Path
        The CSV log.
    controller : str, optional
        Prefix of the columns (``"asmc_ndo"``, ``"zigzag20_1dof"``); needed only when the
        log has several.

    Returns
    -------
    t, psi, r, delta : ndarray
        Time (s), unwrapped heading (rad), rate (rad/s), rudder reached (rad).
    """
    name = f"log {os.fspath(path)!r}"
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{name} does not exist" if not p.exists() else f"{name} is not a file")
    if p.stat().st_size > MAX_LOG_BYTES:
        raise InputError(f"{name} is larger than {MAX_LOG_BYTES >> 20} MiB")
    try:
        with open(p, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{name} cannot be read: {exc}") from None
    if not rows:
        raise InputError(f"{name} is empty")
    header = [h.strip() for h in rows[0]]
    if "t_s" not in header:
        raise InputError(f"{name} has no column 't_s' (columns: {', '.join(header[:8])})")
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
    index = [header.index(c) for c in columns]
    data = np.empty((len(rows) - 1, 4))
    for i, row in enumerate(rows[1:]):
        for j, (c, k) in enumerate(zip(columns, index, strict=True)):
            try:
                value = float(row[k])
            except (IndexError, ValueError):
                raise InputError(f"{name} column {c!r} row {i + 2}: not a number") from None
            if not math.isfinite(value):
                raise InputError(f"{name} column {c!r} row {i + 2}: {row[k]!r} is not finite")
            data[i, j] = value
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
        Replace an existing regular file.
    """
    p = Path(path)
    if p.is_dir() or p.is_symlink():
        raise InputError(f"--out {os.fspath(p)!r} is a folder or a link, not a file")
    if p.exists() and not overwrite:
        raise InputError(f"--out {os.fspath(p)!r} exists; pass --overwrite to replace it")
    if not p.parent.is_dir():
        raise InputError(f"--out {os.fspath(p)!r}: no folder {os.fspath(p.parent)!r}")
    tmp = p.with_name(f".{p.name}.tmp{os.getpid()}")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, p)
    return p


def run_identify(path, *, controller: str | None = None, method: str = "output_error",
                 smoothing: float = 1.0, quadratic: bool = True, level: float = 0.95) -> dict:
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

    Returns
    -------
    dict
        ``{"log", "controller", "method", "fits": {method: IdentifiedModel.to_dict()},
        "config": overrides}``; ``"_fit"`` holds the chosen IdentifiedModel.
    """
    from coursekeeper.ship.identification import (
        equation_error_fit,
        output_error_fit,
        uniform_record,
    )

    if method not in ("output_error", "equation_error"):
        raise InputError(f"--method must be output_error or equation_error, got {method!r}")
    t, psi, r, delta = uniform_record(*read_log(path, controller), name=f"log {path}")
    ee = equation_error_fit(t, r, delta, smoothing=smoothing, quadratic=quadratic, level=level)
    oe = output_error_fit(t, psi, r, delta, quadratic=quadratic, level=level, initial=ee)
    fit = oe if method == "output_error" else ee
    return {"log": os.fspath(path), "controller": controller, "method": method,
            "fits": {"equation_error": ee.to_dict(), "output_error": oe.to_dict()},
            "config": identified_config(fit), "_fit": fit}


__all__ = ["MAX_LOG_BYTES", "SIGNALS", "identified_config", "read_log", "run_identify",
           "write_new_file"]
