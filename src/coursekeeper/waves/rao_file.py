"""Reading force RAO tables: JSON files checked field by field, and the packaged table.

:func:`load_force_rao` reads a table file (default: the packaged naval-vessel VERES table,
``data/naval_vessel_force_rao.json``) into a :class:`~coursekeeper.waves.rao.ForceRAO`,
placing its direction labels (``headings="auto"``: the beam-sea surge null at 90 deg) and
moving its moments to the body origin; :func:`default_force_rao` caches the packaged table
per moment reference point. :func:`read_table_document` reads any packaged or user's JSON
table with the same checks (the BEM table of :mod:`coursekeeper.waves.bem` too). What the
packaged file's labels, axes, phases and reference point mean, and the evidence, is in the
notes of :mod:`coursekeeper.waves.rao`.
"""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path

import numpy as np

from coursekeeper.validation import InputError, finite, finite_array, one_of
from coursekeeper.waves.rao import (
    DOFS,
    VERES_REFERENCE_X,
    ForceRAO,
    _strictly_increasing,
    rao_reference_x,
)

HEADING_CHOICES = ("auto", "as_tabulated", "mss_reversed")


_PACKAGED = "naval_vessel_force_rao.json"


_SNAP_TOL = 1.0e-3  # rad; the file prints radians to three decimals (error <= 5e-4)


def _snap_degrees(angles: np.ndarray) -> np.ndarray:
    """Snap angles printed to 3 decimals in rad onto whole degrees when within 1e-3 rad."""
    whole = np.deg2rad(np.round(np.rad2deg(angles)))
    return np.where(np.abs(angles - whole) <= _SNAP_TOL, whole, angles)


def _beam_null_column(amp: np.ndarray) -> int | None:
    """Column where the surge RAO vanishes (beam seas), or None if there is none."""
    surge = amp[0, :, :, 0]
    scale = surge.max(axis=1, keepdims=True)
    if np.any(scale <= 0.0):
        return None
    rel = (surge / scale).mean(axis=0)
    c = int(np.argmin(rel))
    return c if rel[c] < 1.0e-3 else None


def _resolve_headings(labels: np.ndarray, amp: np.ndarray, headings: str):
    reversed_labels = _snap_degrees(math.pi - labels[::-1])
    if headings == "as_tabulated":
        return labels, "as_tabulated"
    if headings == "mss_reversed":
        return reversed_labels, "mss_reversed"
    c = _beam_null_column(amp)
    if c is not None:
        if abs(labels[c] - math.pi / 2) < 1.0e-2:
            return labels, "as_tabulated"
        if abs(reversed_labels[c] - math.pi / 2) < 1.0e-2:
            return reversed_labels, "mss_reversed"
    raise InputError(
        "headings='auto' could not place the beam-sea surge null at 90 deg with either the "
        "tabulated direction labels or pi - reversed(labels); pass headings='as_tabulated' "
        "or headings='mss_reversed' explicitly"
    )


def load_force_rao(path=None, headings: str = "auto", reference_x: float | None = None
                   ) -> ForceRAO:
    """Load a force RAO table from JSON (default: the packaged naval-vessel table).

    Parameters
    ----------
    path : str or Path, optional
        JSON file with keys ``dof_order`` (the six names of
        :data:`~coursekeeper.waves.rao.DOFS`), ``axes``
        (``freq_rad_s``, ``dir_rad``, ``vel_m_s``), ``amp`` and ``phase`` (nested
        ``[dof][freq][dir][vel]``, N/m or N m/m and rad), optionally ``source``.
        Default: ``coursekeeper/data/naval_vessel_force_rao.json``.
    headings : {"auto", "as_tabulated", "mss_reversed"}
        How to read ``dir_rad``. ``"mss_reversed"`` uses ``pi - reversed(dir_rad)``
        (the MSS column reversal, see the notes of :mod:`coursekeeper.waves.rao`);
        ``"auto"`` picks the labelling that puts the surge null (beam seas) at 90 deg and raises if
        neither does. Direction labels within 1e-3 rad of a whole degree are
        snapped onto it (the MSS file prints radians to three decimals).
    reference_x : float, optional
        x of the table's moment reference point in the body frame, m (forward +); the
        moments are moved from there to the body origin (``N_O = N + reference_x Y``,
        :meth:`~coursekeeper.waves.rao.ForceRAO.moved_reference`). Default:
        :data:`~coursekeeper.waves.rao.VERES_REFERENCE_X` (the CG, -3.38 m, where the
        evidence puts it; notes of :mod:`coursekeeper.waves.rao`, 4) for the packaged table, 0
        for a file (its moments taken as about the body origin). 0 keeps the moments as
        tabulated.

    Returns
    -------
    ForceRAO
        Moments about the body origin (x = 0), roll on the table's waterline.

    Raises
    ------
    ValueError
        If the file is not JSON, lacks a key, or has axes or arrays of the wrong
        shape, non-finite or negative amplitudes; the message names the field.
    """
    one_of("headings", headings, HEADING_CHOICES)
    if reference_x is None:
        reference_x = VERES_REFERENCE_X if path is None else 0.0
    reference_x = finite("reference_x", reference_x)
    raw, where = read_table_document(path, _PACKAGED, "force RAO file")
    table = force_rao_from_dict(raw, where, headings)
    return table if reference_x == 0.0 else table.moved_reference(-reference_x)


MAX_TABLE_BYTES = 64 << 20
"""Largest RAO or excitation table read (64 MiB; the packaged ones are well below 1 MiB)."""


def read_table_document(path, packaged: str, what: str) -> tuple[dict, str]:
    """Read a JSON table: the packaged one (``path`` None) or a user's file, checked.

    Parameters
    ----------
    path : str or path-like or None
        The file; None reads ``coursekeeper/data/<packaged>``.
    packaged : str
        File name of the packaged table.
    what : str
        What the table is, for messages (``"force RAO file"``).

    Returns
    -------
    raw : object
        The parsed JSON.
    where : str
        The file's name, for messages.

    Raises
    ------
    InputError
        A missing, unreadable, non-regular or oversized file (a FIFO or device is never
        opened), or one that is not JSON, in one line naming it.
    """
    import os
    import stat

    if path is None:
        ref = resources.files("coursekeeper").joinpath("data", packaged)
        text, where = ref.read_text(encoding="utf-8"), f"coursekeeper/data/{packaged}"
    else:
        where = str(path)
        try:
            info = os.stat(path)
            if not stat.S_ISREG(info.st_mode):
                raise InputError(f"{what} {where} is not a regular file")
            if info.st_size > MAX_TABLE_BYTES:
                raise InputError(f"{what} {where} is larger than {MAX_TABLE_BYTES >> 20} MiB")
            text = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"cannot read {what} {where}: {exc}") from None
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{what} {where} is not valid JSON: {exc}") from None
    return raw, where


def force_rao_from_dict(raw, where: str = "force RAO table", headings: str = "auto") -> ForceRAO:
    """Check and convert the parsed JSON object of a force RAO file.

    Parameters
    ----------
    raw : dict
        The keys of :func:`load_force_rao`'s file (extra keys are ignored).
    where : str
        Name of the source, for messages.
    headings : {"auto", "as_tabulated", "mss_reversed"}
        See :func:`load_force_rao`.

    Returns
    -------
    ForceRAO
    """
    one_of("headings", headings, HEADING_CHOICES)
    if not isinstance(raw, dict):
        raise InputError(f"force RAO file {where} must hold a JSON object")
    for key in ("dof_order", "axes", "amp", "phase"):
        if key not in raw:
            raise InputError(f"force RAO file {where} lacks the key {key!r}")
    if list(raw["dof_order"]) != list(DOFS):
        raise InputError(f"{where}: dof_order must be {list(DOFS)}, got {raw['dof_order']!r}")
    axes = raw["axes"]
    if not isinstance(axes, dict):
        raise InputError(f"{where}: axes must be an object")
    for key in ("freq_rad_s", "dir_rad", "vel_m_s"):
        if key not in axes:
            raise InputError(f"{where}: axes lacks the key {key!r}")
    freq = finite_array(f"{where}: axes.freq_rad_s", axes["freq_rad_s"], ndim=1)
    labels = _snap_degrees(finite_array(f"{where}: axes.dir_rad", axes["dir_rad"], ndim=1))
    speed = finite_array(f"{where}: axes.vel_m_s", axes["vel_m_s"], ndim=1)
    _strictly_increasing(f"{where}: axes.dir_rad", labels)
    shape = (len(DOFS), freq.size, labels.size, speed.size)
    arrays = {}
    for key in ("amp", "phase"):
        try:
            a = np.asarray(raw[key], dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                f"{where}: {key} must be a numeric array of shape {shape} (ragged or "
                "non-numeric entries found)"
            ) from None
        if a.shape != shape:
            raise InputError(f"{where}: {key} must have shape {shape}, got {a.shape}")
        arrays[key] = finite_array(f"{where}: {key}", a)
    if np.any(arrays["amp"] < 0.0):
        raise InputError(f"{where}: amp must be >= 0")
    heading, how = _resolve_headings(labels, arrays["amp"], headings)
    return ForceRAO(
        freq,
        heading,
        speed,
        arrays["amp"],
        arrays["phase"],
        source=str(raw.get("source", where)),
        heading_labels=how,
    )


_DEFAULT: dict[float, ForceRAO] = {}


def default_force_rao(reference="cg") -> ForceRAO:
    """The packaged naval-vessel table, loaded once per reference point and cached.

    Parameters
    ----------
    reference : {"cg", "tabulated"} or float, optional
        Where the table's moments are taken to be
        (:func:`~coursekeeper.waves.rao.rao_reference_x`): ``"cg"`` (the default, the
        evidence's point; notes of :mod:`coursekeeper.waves.rao`, 4) moves them from the CG to
        the body origin, ``N_O = N_CG + xG Y`` (pitch likewise, roll and forces
        unchanged); ``"tabulated"`` keeps them as tabulated (MSS's and the paper's
        reading); a number is the point's x in the body frame, m.

    Returns
    -------
    ForceRAO
        Moments about the body origin, the yaw sign as tabulated.
    """
    x = rao_reference_x(reference)
    table = _DEFAULT.get(x)
    if table is None:
        table = load_force_rao(reference_x=x)
        if len(_DEFAULT) < 8:  # the named points and a few others: the cache stays bounded
            _DEFAULT[x] = table
    return table


__all__ = ["HEADING_CHOICES", "MAX_TABLE_BYTES", "default_force_rao", "force_rao_from_dict",
           "load_force_rao", "read_table_document"]
