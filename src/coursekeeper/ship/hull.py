"""Hull section tables for strip theory (the ``x_j``, ``B_j``, ``T_j`` of eq 14).

Each section ``j`` is a box of breadth ``B_j`` and draught ``T_j`` centred at
``x_j`` in the body frame of the yaw equation (x forward, positive ahead of the
origin). Section tables are read from CSV files with x measured from the aft
perpendicular (AP) and shifted to the body frame, or built by
:func:`parametric_hull`.

The body origin of the naval vessel data (MSS ``navalvessel.m``) is not the CG:
``xG = -3.38 m`` puts the CG 3.38 m *aft* of the origin, and the CG lies at
``LCG = 20.41 m`` from the AP (at the rudder stock), so the origin lies at
``20.41 - (-3.38) = 23.79 m`` from the AP (:data:`NAVAL_VESSEL_X_ORIGIN_FROM_AP`).
"""

from __future__ import annotations

import csv
import functools
import math
import os
from dataclasses import dataclass
from importlib import resources

import numpy as np

from coursekeeper.validation import InputError, finite, finite_array, positive, positive_int

NAVAL_VESSEL_LCG_FROM_AP = 20.41
"""LCG of the naval vessel from the aft perpendicular (at the rudder stock), m."""
NAVAL_VESSEL_XG = -3.38
"""CG of the naval vessel in the body frame of its manoeuvring data, m."""
NAVAL_VESSEL_X_ORIGIN_FROM_AP = NAVAL_VESSEL_LCG_FROM_AP - NAVAL_VESSEL_XG
"""Body-frame origin of the naval vessel data from the AP, m: LCG - xG = 23.79 m."""

NAVAL_VESSEL_SECTIONS_CSV = "naval_vessel_parametric_sections.csv"
"""Packaged example section table (the parametric stand-in), x from the AP."""

CSV_COLUMNS = ("x", "breadth", "draught")


@dataclass(frozen=True)
class HullSections:
    """A strip-theory section table of box sections.

    Parameters
    ----------
    x : array_like, shape (n,)
        Longitudinal coordinate of each section centre in the body frame of the
        vessel's yaw equation, m (positive forward, strictly increasing, n >= 2).
    breadth : array_like, shape (n,)
        Waterline breadth ``B_j`` of each section, m (>= 0).
    draught : array_like, shape (n,)
        Draught ``T_j`` of each section, m (>= 0). For a non-rectangular real
        section, the box-equivalent draught (area / breadth) keeps its volume.
    name : str, optional
        Label for reports.
    """

    x: np.ndarray
    breadth: np.ndarray
    draught: np.ndarray
    name: str = "custom"

    def __post_init__(self):
        shapes = set()
        for field in ("x", "breadth", "draught"):
            a = finite_array(field, getattr(self, field), ndim=1).copy()
            a.setflags(write=False)
            object.__setattr__(self, field, a)
            shapes.add(a.shape)
        if len(shapes) != 1:
            raise InputError(f"x, breadth and draught must share one length, got {sorted(shapes)}")
        if self.x.shape[0] < 2:
            raise InputError(f"x must hold at least 2 sections, got {self.x.shape[0]}")
        if np.any(np.diff(self.x) <= 0.0):
            raise InputError(f"x must be strictly increasing, got {self.x!r}")
        for field in ("breadth", "draught"):
            a = getattr(self, field)
            if np.any(a < 0.0):
                raise InputError(f"{field} must be >= 0, got {a!r}")
        if not isinstance(self.name, str):
            raise InputError(f"name must be a str, got {self.name!r}")

    @property
    def n_sections(self) -> int:
        """Number of sections."""
        return self.x.shape[0]

    @property
    def edges(self) -> np.ndarray:
        """Section boundaries, m, shape (n + 1,): midpoints between centres.

        The end boundaries lie half the adjacent spacing beyond the end centres,
        so an equally spaced table gets equal lengths ``dx``.
        """
        mid = 0.5 * (self.x[1:] + self.x[:-1])
        first = self.x[0] - 0.5 * (self.x[1] - self.x[0])
        last = self.x[-1] + 0.5 * (self.x[-1] - self.x[-2])
        return np.concatenate(([first], mid, [last]))

    @property
    def dx(self) -> np.ndarray:
        """Length ``dx_j`` of each section, m."""
        return np.diff(self.edges)

    @property
    def length(self) -> float:
        """Length covered by the sections, ``sum dx``, m."""
        e = self.edges
        return float(e[-1] - e[0])

    @property
    def section_area(self) -> np.ndarray:
        """Submerged area ``B_j T_j`` of each box section, m^2."""
        return self.breadth * self.draught

    @property
    def displacement(self) -> float:
        """Displaced volume of the box sections, ``sum B_j T_j dx_j``, m^3."""
        return float(np.sum(self.section_area * self.dx))

    @property
    def lcb(self) -> float:
        """Longitudinal centre of buoyancy in the body frame, m."""
        v = self.section_area * self.dx
        return float(np.sum(self.x * v) / np.sum(v))

    def refined(self, factor: int) -> HullSections:
        """The same box-stepped hull with each section cut into ``factor`` equal parts.

        Each old section is split into ``factor`` equal sub-sections with its
        own breadth and draught, so the geometry (and the exact pressure
        integral) is unchanged while the strip sum is refined.

        Parameters
        ----------
        factor : int
            Number of sub-sections per section (>= 1).

        Returns
        -------
        HullSections
        """
        m = positive_int("factor", factor)
        e = self.edges
        frac = (np.arange(m) + 0.5) / m
        x = (e[:-1, None] + frac[None, :] * self.dx[:, None]).ravel()
        return HullSections(x, np.repeat(self.breadth, m), np.repeat(self.draught, m), self.name)


def box_hull(length, breadth, draught, n_sections, x_centre=0.0, name="box"):
    """A rectangular barge of equal box sections.

    Parameters
    ----------
    length, breadth, draught : float
        Overall dimensions, m (> 0).
    n_sections : int
        Number of equal sections (>= 2).
    x_centre : float, optional
        Body-frame x of the barge's midlength, m.
    name : str, optional
        Label.

    Returns
    -------
    HullSections
    """
    length = positive("length", length)
    n = positive_int("n_sections", n_sections)
    x = finite("x_centre", x_centre) + length * ((np.arange(n) + 0.5) / n - 0.5)
    return HullSections(
        x,
        np.full(n, positive("breadth", breadth)),
        np.full(n, positive("draught", draught)),
        name,
    )


def _shape(xi, p, q):
    """Normalised section scale ``sin(pi xi^q)^p / max``, dimensionless, at ``xi`` in (0, 1)."""
    c = np.sin(math.pi * xi**q)
    c = c / np.max(c)
    return c**p


def parametric_hull(
    lpp=51.5,
    beam=8.6,
    draught=2.3,
    displacement=357.0,
    x_origin_from_ap=NAVAL_VESSEL_X_ORIGIN_FROM_AP,
    n_sections=20,
    lcb_from_ap=None,
    name="naval vessel parametric stand-in",
):
    """A smooth box-section hull matching length, beam, draught and displacement.

    The real section table of the 51.5 m naval vessel is not public, so this is
    a documented stand-in; replace it with a table of your own via
    :func:`load_sections_csv`.

    Shape. ``n`` equal sections span the AP to the FP; with ``xi_j = (j + 1/2)/n``
    the fraction of ``lpp`` from the AP,

        B_j = beam c_j^p,   T_j = draught c_j^p,   c_j = sin(pi xi_j^q) / max_j sin(pi xi_j^q)

    so every section is an affine copy of the largest (``B_j / T_j = beam / draught``),
    the largest section has exactly ``beam`` and ``draught``, and the ends are fine.
    ``p`` (fullness) is solved with :func:`scipy.optimize.brentq` so that the
    box-section displacement ``sum B_j T_j dx`` equals ``displacement``; ``p = 0``
    is the box barge ``lpp beam draught``, larger ``p`` is finer. ``q = 1`` is
    symmetric fore and aft (LCB at midship); if ``lcb_from_ap`` is given, ``q``
    is solved (outer brentq) to place the LCB there.

    Parameters
    ----------
    lpp : float
        Length between perpendiculars, m.
    beam : float
        Maximum breadth, m.
    draught : float
        Maximum draught, m.
    displacement : float
        Displaced volume, m^3 (< ``lpp beam draught``).
    x_origin_from_ap : float
        Position of the body-frame origin from the AP, m, subtracted from the
        section positions. Default 23.79 m = LCG (20.41 m, from the AP at the
        rudder stock) - xG (-3.38 m): the body origin of the naval vessel data
        lies 3.38 m ahead of the CG.
    n_sections : int
        Number of equal sections (>= 2).
    lcb_from_ap : float or None
        Target longitudinal centre of buoyancy from the AP, m; ``None`` keeps
        the hull symmetric (LCB at ``lpp / 2``, 1.96 m ahead of the body origin
        and 5.34 m ahead of the vessel's LCG for the defaults).
    name : str
        Label.

    Returns
    -------
    HullSections
        With attributes ``x`` in the body frame. The solved ``p`` and ``q`` are
        returned by :func:`parametric_hull_parameters`.

    Raises
    ------
    ValueError
        If the displacement cannot be reached (``>= lpp beam draught`` or below
        the volume of the largest section alone), or the LCB is out of reach.
    """
    p, q = parametric_hull_parameters(
        lpp, beam, draught, displacement, n_sections, lcb_from_ap
    )
    n = int(n_sections)
    xi = (np.arange(n) + 0.5) / n
    f = _shape(xi, p, q)
    x = xi * lpp - finite("x_origin_from_ap", x_origin_from_ap)
    return HullSections(x, beam * f, draught * f, name)


def parametric_hull_parameters(
    lpp=51.5, beam=8.6, draught=2.3, displacement=357.0, n_sections=20, lcb_from_ap=None
):
    """The shape exponents ``(p, q)`` of :func:`parametric_hull` (dimensionless).

    Parameters
    ----------
    lpp : float
        Length between perpendiculars, m.
    beam : float
        Maximum breadth, m.
    draught : float
        Maximum draught, m.
    displacement : float
        Displaced volume, m^3 (< ``lpp beam draught``).
    n_sections : int
        Number of equal sections (>= 2).
    lcb_from_ap : float or None
        Target longitudinal centre of buoyancy from the AP, m; None for ``q = 1``
        (symmetric, LCB at midship).

    Returns
    -------
    tuple of float
        ``(p, q)``: fullness and fore-aft asymmetry exponents.
    """
    from scipy import optimize  # imported where used (1 s)
    lpp = positive("lpp", lpp)
    beam = positive("beam", beam)
    draught = positive("draught", draught)
    volume = positive("displacement", displacement)
    n = positive_int("n_sections", n_sections)
    if n < 2:
        raise InputError(f"n_sections must be >= 2, got {n_sections!r}")
    xi = (np.arange(n) + 0.5) / n
    box = lpp * beam * draught

    def solve_p(q):
        from scipy import optimize  # imported where used (1 s)
        def excess(p):
            return box / n * np.sum(_shape(xi, 2.0 * p, q)) - volume

        # As p grows only the largest section(s) keep volume: that is the finest hull.
        finest = box / n * np.sum(_shape(xi, 2.0 * 400.0, q))
        if volume > box:
            raise InputError(
                f"displacement must be <= lpp*beam*draught = {box:.6g} m^3, got {displacement!r}"
            )
        if volume <= finest:
            raise InputError(
                f"displacement must be > {finest:.6g} m^3 (largest section alone), "
                f"got {displacement!r}"
            )
        if volume == box:
            return 0.0
        return optimize.brentq(excess, 0.0, 400.0, xtol=1e-14, rtol=1e-14, maxiter=500)

    if lcb_from_ap is None:
        return float(solve_p(1.0)), 1.0
    target = finite("lcb_from_ap", lcb_from_ap)

    def lcb_excess(log_q):
        q = math.exp(log_q)
        w = _shape(xi, 2.0 * solve_p(q), q)
        return float(np.sum(xi * lpp * w) / np.sum(w)) - target

    lo, hi = math.log(0.25), math.log(4.0)
    a, b = lcb_excess(lo), lcb_excess(hi)
    if not a < 0.0 < b:
        raise InputError(
            f"lcb_from_ap must lie in ({a + target:.4g}, {b + target:.4g}) m, got {lcb_from_ap!r}"
        )
    log_q = optimize.brentq(lcb_excess, lo, hi, xtol=1e-13)
    q = math.exp(log_q)
    return float(solve_p(q)), float(q)


MAX_CSV_BYTES = 16 << 20
"""Largest section table read (16 MiB; a table is a few KiB)."""


def _row_error(path, line, column, message):
    col = f", column '{column}'" if column else ""
    return InputError(f"{os.fspath(path)} line {line}{col}: {message}")


def load_sections_csv(path, x_origin_from_ap=NAVAL_VESSEL_X_ORIGIN_FROM_AP, name=None):
    """Read a section table from a CSV file.

    The file has a header naming the columns ``x,breadth,draught`` (any order),
    then one row per section, in metres, with ``x`` measured from the aft
    perpendicular and increasing forward. Blank lines and lines starting with
    ``#`` are ignored.

    Parameters
    ----------
    path : str or os.PathLike
        CSV file.
    x_origin_from_ap : float
        Body-frame origin from the AP, m; ``x_body = x_csv - x_origin_from_ap``.
        Default 23.79 m, the naval vessel's (module docstring).
    name : str, optional
        Label; defaults to the file name.

    Returns
    -------
    HullSections

    Raises
    ------
    InputError
        Naming the file, line and column of any malformed entry; a missing, unreadable,
        non-regular (a folder, FIFO or device) or oversized file in one line.
    """
    import io
    import stat

    origin = finite("x_origin_from_ap", x_origin_from_ap)
    where = os.fspath(path)
    try:
        info = os.stat(path)  # before opening: a FIFO would block
        if not stat.S_ISREG(info.st_mode):
            raise InputError(f"section table {where!r} is not a regular file")
        if info.st_size > MAX_CSV_BYTES:
            raise InputError(f"section table {where!r} is larger than {MAX_CSV_BYTES >> 20} MiB")
        with open(path, newline="", encoding="utf-8") as fh:
            content = fh.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read section table {where!r}: "
                         f"{getattr(exc, 'strerror', None) or exc}") from None
    rows = {c: [] for c in CSV_COLUMNS}
    lines = []
    header = None
    for line_no, fields in enumerate(csv.reader(io.StringIO(content, newline="")), start=1):
        if not fields or not "".join(fields).strip() or fields[0].lstrip().startswith("#"):
            continue
        fields = [f.strip() for f in fields]
        if header is None:
            header = [f.lower() for f in fields]
            if sorted(header) != sorted(CSV_COLUMNS):
                raise _row_error(
                    path, line_no, None,
                    f"header must name the columns {','.join(CSV_COLUMNS)}, got {fields!r}",
                )
            continue
        if len(fields) != len(header):
            raise _row_error(
                path, line_no, None, f"expected {len(header)} fields, got {len(fields)}"
            )
        for column, text in zip(header, fields, strict=True):
            try:
                value = float(text)
            except ValueError:
                raise _row_error(path, line_no, column, f"not a number: {text!r}") from None
            if not math.isfinite(value):
                raise _row_error(path, line_no, column, f"must be finite, got {text!r}")
            if column != "x" and value < 0.0:
                raise _row_error(path, line_no, column, f"must be >= 0, got {text!r}")
            if column == "x" and rows["x"] and value <= rows["x"][-1]:
                raise _row_error(
                    path, line_no, column,
                    f"x must increase strictly, got {text!r} after {rows['x'][-1]!r}",
                )
            rows[column].append(value)
        lines.append(line_no)
    if header is None:
        raise InputError(f"{os.fspath(path)}: no header line {','.join(CSV_COLUMNS)} found")
    if len(lines) < 2:
        raise InputError(f"{os.fspath(path)}: needs at least 2 sections, got {len(lines)}")
    label = name if name is not None else os.path.basename(os.fspath(path))
    return HullSections(
        np.array(rows["x"]) - origin, np.array(rows["breadth"]), np.array(rows["draught"]), label
    )


def save_sections_csv(hull, path, x_origin_from_ap=NAVAL_VESSEL_X_ORIGIN_FROM_AP, comment=None):
    """Write a section table as CSV (x from the AP, m), readable by :func:`load_sections_csv`.

    Parameters
    ----------
    hull : HullSections
        Table to write (x in the body frame, m).
    path : str or os.PathLike
        Output file.
    x_origin_from_ap : float
        Body-frame origin from the AP, m; ``x_csv = x_body + x_origin_from_ap``.
    comment : str, optional
        Text written first as ``#`` lines.
    """
    origin = finite("x_origin_from_ap", x_origin_from_ap)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        if comment:
            for line in comment.splitlines():
                fh.write(f"# {line}\n")
        fh.write(",".join(CSV_COLUMNS) + "\n")
        for x, b, t in zip(hull.x + origin, hull.breadth, hull.draught, strict=True):
            # 15 significant digits: round-trips to ~1e-15 and hides x +- origin round-off.
            fh.write(f"{x:.15g},{b:.15g},{t:.15g}\n")


@functools.lru_cache(maxsize=8)
def naval_vessel_sections(x_origin_from_ap=NAVAL_VESSEL_X_ORIGIN_FROM_AP):
    """The packaged default table (:data:`NAVAL_VESSEL_SECTIONS_CSV`), in the body frame.

    Read once per origin and cached (the table is immutable: a frozen dataclass of
    read-only arrays), so campaigns do not parse it for every run.

    It is ``parametric_hull(lcb_from_ap=20.41)``: the centre of buoyancy sits at the
    LCG, as it must for the ship to float without trim. (The symmetric default of
    :func:`parametric_hull` puts it at midship, 5.34 m ahead of the LCG, and gives an
    18 % smaller yaw moment RMS in the paper's sea.)

    Parameters
    ----------
    x_origin_from_ap : float, optional
        Position of the body-frame origin from the AP, m, subtracted from the section
        positions (default :data:`NAVAL_VESSEL_X_ORIGIN_FROM_AP`, 23.79 m).

    Returns
    -------
    HullSections
    """
    ref = resources.files("coursekeeper") / "data" / NAVAL_VESSEL_SECTIONS_CSV
    with resources.as_file(ref) as p:
        return load_sections_csv(p, x_origin_from_ap, name="naval vessel parametric stand-in")


def stand_in_hull(vessel, name: str | None = None) -> HullSections:
    """The section table a vessel's strip-theory moment uses when none is given.

    The packaged table of the naval vessel (:func:`naval_vessel_sections`) for a vessel
    of its dimensions (at any speed), and otherwise a parametric hull of the vessel's
    length, beam, draught and displacement that floats level (its centre of buoyancy
    under the centre of gravity, ``lcb = lcg``).

    Parameters
    ----------
    vessel : Vessel
        The ship (``lpp``, ``beam``, ``draught``, ``displacement`` in m and m^3; ``lcg``
        from the aft perpendicular and ``xg`` in the body frame, m).
    name : str, optional
        Name of a parametric hull (default: the vessel's name + " parametric").

    Returns
    -------
    HullSections
        Sections in the body frame of eq 2 (x from the body origin, ``lcg - xg`` from
        the aft perpendicular).
    """
    from coursekeeper.ship.vessel import NAVAL_VESSEL

    keys = ("lpp", "beam", "draught", "displacement", "lcg", "xg")
    if all(getattr(vessel, k) == getattr(NAVAL_VESSEL, k) for k in keys):
        return naval_vessel_sections()
    return parametric_hull(vessel.lpp, vessel.beam, vessel.draught, vessel.displacement,
                           x_origin_from_ap=vessel.lcg - vessel.xg, lcb_from_ap=vessel.lcg,
                           name=name or f"{vessel.name} parametric")


__all__ = ["MAX_CSV_BYTES", "stand_in_hull", "CSV_COLUMNS", "NAVAL_VESSEL_LCG_FROM_AP",
           "NAVAL_VESSEL_SECTIONS_CSV",
           "NAVAL_VESSEL_XG", "NAVAL_VESSEL_X_ORIGIN_FROM_AP", "HullSections", "box_hull",
           "load_sections_csv", "naval_vessel_sections", "parametric_hull",
           "parametric_hull_parameters", "save_sections_csv"]
