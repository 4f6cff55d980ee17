"""Wave excitation with diffraction from the capytaine panel solver: the ``bem`` source.

The third wave-load source beside the strip-theory Froude-Krylov moment
(:mod:`coursekeeper.waves.strip`) and the VERES force RAO (:mod:`coursekeeper.waves.rao`):
the first-order wave excitation (Froude-Krylov plus diffraction) of a hull,
computed by the boundary element method (BEM) of capytaine (Ancellin & Dias
2019, *J. Open Source Software* 4(36), 1341) over a grid of wave frequencies and
headings, and tabulated as a :class:`~coursekeeper.waves.rao.ForceRAO` so that the
same machinery as the VERES table reads it (polar interpolation, phases shared
across channels, encounter frequency; :func:`coursekeeper.waves.rao_loads.rao_wave_loads`).

The packaged table ``data/naval_vessel_bem_excitation.json`` holds the solution
for the naval vessel's stand-in hull (:func:`coursekeeper.ship.hull.naval_vessel_sections`),
so ordinary runs need no solver; ``coursekeeper hydro`` computes the table of a
user's hull (a section CSV or a mesh file), which needs the optional extra
``coursekeeper[bem]``.

Conventions (each tested in ``tests/test_bem.py``)
-------------------------------------------------

* **Frames.** capytaine works in a right-handed frame with z up; the hull is
  meshed with x forward (the body frame's x, origin at the body origin of eq 2,
  23.79 m forward of the AP for the naval vessel), y to **port** and z up, z = 0
  the calm waterline. This package's body frame is x forward, y starboard,
  z down: the rotation by pi about x. So surge and roll keep their sign, sway,
  heave, pitch and yaw change it (:data:`FRAME_SIGN`).
* **Heading.** capytaine's ``wave_direction`` is the direction of propagation
  measured from its +x axis towards its +y axis (the incident potential is
  ``-i g / w exp(k z) exp(i k (x cos b + y sin b))``): 0 are waves travelling
  along +x, i.e. following seas when the bow points +x. This package's encounter
  angle ``beta`` (pi head seas) is the propagation direction measured towards
  starboard, i.e. towards capytaine's -y, so ``wave_direction = -beta``.
* **Phase.** capytaine's complex amplitudes multiply ``exp(-i w t)`` (its
  undisturbed elevation is ``i w / g phi = exp(i k (x cos b + y sin b))``, unit
  amplitude, in phase with ``cos(w t)`` at the origin). A force ``Re{F exp(-i w t)}
  = |F| cos(w t - arg F)`` leads the elevation at the origin by ``-arg F``; this
  package's RAO ``H`` (``F(t) = |H| cos(w t + arg H)`` against ``zeta = cos(w t)``,
  :class:`~coursekeeper.waves.rao.ForceRAO`) is therefore ``H_j = s_j conj(F_j)`` with
  the frame signs ``s_j``.
* **Reference point.** Moments are about the body origin of eq 2 on the calm
  waterline (capytaine's ``rotation_center = (0, 0, 0)``): the same point as the
  strip moment of eq 14, the rudder moment and the truth model's loads. The VERES
  table's point is not stated: it is loaded as about the body origin, and the evidence
  puts it at the CG (see :mod:`coursekeeper.waves.rao`, notes 4); the comparison of the
  sources (:func:`coursekeeper.apps.wave_sources.source_comparison`) also shows it as if
  tabulated about the CG or midships
  (:meth:`~coursekeeper.waves.rao.ForceRAO.moved_reference`).
* **Forward speed.** The BEM problems are solved at zero speed (the table's speed
  axis is the single value 0 m/s). Forward speed enters only through the
  encounter frequency of eq 13, as for the VERES table: the table is looked up at
  the wave frequency, the load oscillates at the encounter frequency. This is
  exact for the Froude-Krylov part and an approximation for the diffraction part.
* **Water.** Deep water; density and gravity of the vessel data (1014 kg/m^3,
  9.81 m/s^2).

The hull mesh
-------------
:func:`hull_mesh` lofts the section table into a closed surface of the immersed
hull: rectangular sections (the strip theory's boxes) whose breadth and draught
vary linearly in x between the section centres (held over the half sections at
the ends, which are closed by flat transverse faces). Rectangular sections keep
the strip source's geometry, so the Froude-Krylov parts of the two sources agree
to the small slope of the lofted sides (tested), and the difference between the
``strip`` and ``bem`` sources is the diffraction. A lid on the waterplane
(capytaine's ``lid_mesh``) removes the irregular frequencies (the first lies near
2.3 rad/s for a 8.6 m by 2.3 m box section, inside the table's range).
"""

from __future__ import annotations

import functools
import json
import logging
import math
import platform
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from coursekeeper.ship.hull import HullSections, naval_vessel_sections
from coursekeeper.units import G_STANDARD, KNOT
from coursekeeper.validation import InputError, finite, positive, positive_int
from coursekeeper.waves.rao import DOFS, ForceRAO
from coursekeeper.waves.rao_file import force_rao_from_dict, read_table_document
from coursekeeper.waves.rao_loads import rao_wave_loads

RHO = 1014.0
"""Water density of the naval vessel data, kg/m^3."""

CAPYTAINE_DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")
"""capytaine's rigid-body DOF names, in the order of :data:`coursekeeper.waves.rao.DOFS`."""

FRAME_SIGN = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])
"""Sign ``s_j`` from capytaine's frame (x fwd, y port, z up) to the body frame (y stbd, z down)."""

DEFAULT_FREQUENCIES = np.round(np.linspace(0.2, 3.0, 41), 6)
"""Wave frequencies of the packaged table, rad/s (0.07 rad/s steps)."""

DEFAULT_HEADINGS_DEG = np.arange(0.0, 181.0, 15.0)
"""Encounter angles of the packaged table, deg (0 following, 180 head seas)."""

DEFAULT_HEADINGS = np.deg2rad(DEFAULT_HEADINGS_DEG)
"""The same, rad."""

COMPARISON_FREQUENCIES = np.linspace(0.2, 3.0, 113)
"""Wave frequencies of the amplitude curves of the source comparison, rad/s."""

DEFAULT_RESOLUTION = (60, 8, 4)
"""Panels ``(n_x, n_y, n_z)`` of the packaged table: along the hull, across the
bottom (and the lid), down each side."""

MIDSHIP_FROM_ORIGIN = 51.5 / 2.0 - 23.79
"""Midships in the naval vessel's body frame, m (Lpp / 2 from the AP, origin 23.79 m)."""

PAPER_SPEED = 15.0 * KNOT
"""The paper's speed (15 kn), m/s."""

_PACKAGED = "naval_vessel_bem_excitation.json"
_PARTS = ("excitation", "froude_krylov")


# ----------------------------------------------------------------------------- mesh


def _stations(hull: HullSections, n_x: int):
    """Stations ``x`` and the lofted breadth and draught there, m (see the module notes)."""
    e = hull.edges
    xs = np.concatenate(([e[0]], hull.x, [e[-1]]))
    bs = np.concatenate(([hull.breadth[0]], hull.breadth, [hull.breadth[-1]]))
    ts = np.concatenate(([hull.draught[0]], hull.draught, [hull.draught[-1]]))
    x = np.linspace(e[0], e[-1], n_x + 1)
    b, t = np.interp(x, xs, bs), np.interp(x, xs, ts)
    # a section of zero breadth or draught would give panels of zero area
    return x, np.maximum(b, 1e-3 * b.max()), np.maximum(t, 1e-3 * t.max())


def lofted_sections(hull: HullSections, n_x: int = 400) -> HullSections:
    """The lofted hull of :func:`hull_mesh` as a fine box-section table (for strip sums).

    ``n_x`` equal sections between the end edges, with the lofted breadth and draught at
    their centres: the strip sum of eq 14 on this table approximates the Froude-Krylov
    yaw moment on the meshed hull (up to the slope of its sides and its end faces).

    Parameters
    ----------
    hull : HullSections
        Section table, m.
    n_x : int
        Number of sections.

    Returns
    -------
    HullSections
    """
    n_x = positive_int("n_x", n_x)
    e = hull.edges
    xs = np.concatenate(([e[0]], hull.x, [e[-1]]))
    x = e[0] + (np.arange(n_x) + 0.5) * (e[-1] - e[0]) / n_x
    bs = np.concatenate(([hull.breadth[0]], hull.breadth, [hull.breadth[-1]]))
    ts = np.concatenate(([hull.draught[0]], hull.draught, [hull.draught[-1]]))
    return HullSections(x, np.interp(x, xs, bs), np.interp(x, xs, ts), f"{hull.name} (lofted)")


def _machine() -> str:
    """CPU model and count, for the table's metadata."""
    import os

    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} logical CPUs, {platform.system()}"


def hull_mesh(hull: HullSections, n_x: int = 60, n_y: int = 8, n_z: int = 4):
    """Quadrilateral panels of the immersed hull lofted from a section table.

    Rectangular sections of breadth ``B(x)`` and draught ``T(x)``, linear in
    ``x`` between the section centres, held over the end half sections, closed
    by flat transverse faces at both ends. capytaine's frame: x forward (body
    frame, origin at the body origin), y to port, z up, z = 0 the waterline;
    normals point out of the hull, into the water.

    Parameters
    ----------
    hull : HullSections
        Section table in the body frame, m.
    n_x : int
        Panels along the hull.
    n_y : int
        Panels across the bottom (and across each end face).
    n_z : int
        Panels down each side (and down each end face).

    Returns
    -------
    vertices : ndarray, shape (n_v, 3)
        Vertex coordinates, m.
    faces : ndarray of int, shape (n_f, 4)
        Vertex indices of each panel, ordered counter-clockwise seen from the water.
    """
    if not isinstance(hull, HullSections):
        raise InputError(f"hull must be a HullSections, got {type(hull).__name__}")
    n_x, n_y, n_z = (positive_int(k, v) for k, v in (("n_x", n_x), ("n_y", n_y), ("n_z", n_z)))
    x, b, t = _stations(hull, n_x)
    side = np.linspace(0.0, 1.0, n_z + 1)
    across = np.linspace(0.0, 1.0, n_y + 1)
    # girth: port waterline, down the port side, across the bottom, up the starboard side
    ring = np.array([(0.5, -s) for s in side] + [(0.5 - s, -1.0) for s in across[1:]]
                    + [(-0.5, s - 1.0) for s in side[1:]])
    m = len(ring)
    verts = np.empty((n_x + 1, m, 3))
    verts[..., 0] = x[:, None]
    verts[..., 1] = ring[None, :, 0] * b[:, None]
    verts[..., 2] = ring[None, :, 1] * t[:, None]
    idx = np.arange((n_x + 1) * m).reshape(n_x + 1, m)
    i, j = np.meshgrid(np.arange(n_x), np.arange(m - 1), indexing="ij")
    faces = [np.stack([idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]],
                      axis=-1).reshape(-1, 4)]
    vertices = [verts.reshape(-1, 3)]
    offset = idx.size
    a, c = np.meshgrid(np.arange(n_y), np.arange(n_z), indexing="ij")
    for end in (0, n_x):
        grid = np.empty((n_y + 1, n_z + 1, 3))
        grid[..., 0] = x[end]
        grid[..., 1] = ((0.5 - across) * b[end])[:, None]
        grid[..., 2] = (-side * t[end])[None, :]
        g = offset + np.arange((n_y + 1) * (n_z + 1)).reshape(n_y + 1, n_z + 1)
        offset += g.size
        quad = np.stack([g[a, c], g[a + 1, c], g[a + 1, c + 1], g[a, c + 1]], axis=-1)
        faces.append((quad if end else quad[..., ::-1]).reshape(-1, 4))
        vertices.append(grid.reshape(-1, 3))
    return np.concatenate(vertices), np.concatenate(faces)


def lid_mesh(hull: HullSections, n_x: int = 60, n_y: int = 8):
    """Panels of the waterplane inside the hull (z = 0), for irregular-frequency removal.

    Same stations as :func:`hull_mesh`; normals point down (into the hull), as
    capytaine expects of a ``lid_mesh``.

    Parameters
    ----------
    hull : HullSections
        Section table, body frame, m.
    n_x : int, optional
        Panels along the hull.
    n_y : int, optional
        Panels across the waterplane.

    Returns
    -------
    vertices : ndarray, shape (n_v, 3)
        m.
    faces : ndarray of int, shape (n_f, 4)
    """
    n_x, n_y = positive_int("n_x", n_x), positive_int("n_y", n_y)
    x, b, _ = _stations(hull, n_x)
    across = np.linspace(0.0, 1.0, n_y + 1)
    verts = np.zeros((n_x + 1, n_y + 1, 3))
    verts[..., 0] = x[:, None]
    verts[..., 1] = (0.5 - across)[None, :] * b[:, None]
    idx = np.arange(verts.shape[0] * verts.shape[1]).reshape(n_x + 1, n_y + 1)
    i, j = np.meshgrid(np.arange(n_x), np.arange(n_y), indexing="ij")
    faces = np.stack([idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]], axis=-1)
    return verts.reshape(-1, 3), faces.reshape(-1, 4)


def _capytaine():
    try:
        import capytaine
    except ImportError:
        raise InputError("the BEM solver needs capytaine: "
                         "pip install 'coursekeeper[bem]'") from None
    return capytaine


@contextmanager
def _quiet_capytaine(quiet: bool = True):
    """Silence capytaine's logger (its mesh-resolution and tabulation notices)."""
    log = logging.getLogger("capytaine")
    level = log.level
    if quiet:
        log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)


def floating_body(hull: HullSections | None = None, *, mesh_file=None, mesh_x_origin=0.0,
                  resolution=DEFAULT_RESOLUTION, lid: bool = True):
    """A capytaine ``FloatingBody`` of a hull, with rigid-body DOFs about the body origin.

    Parameters
    ----------
    hull : HullSections, optional
        Section table (body frame, m), meshed by :func:`hull_mesh`. Default: the
        naval vessel's stand-in hull, unless ``mesh_file`` is given.
    mesh_file : str or Path, optional
        A mesh file capytaine reads (``capytaine.load_mesh``: GDF, NEMOH, STL, OBJ,
        or any meshio format), in capytaine's frame: x forward, y to port, z up,
        z = 0 the calm waterline. Only its immersed part is kept.
    mesh_x_origin : float
        x of the body origin in the mesh file's coordinates, m (subtracted).
    resolution : tuple of int
        ``(n_x, n_y, n_z)`` of :func:`hull_mesh` (section tables only).
    lid : bool
        Add a waterplane lid against irregular frequencies.

    Returns
    -------
    capytaine.FloatingBody
    """
    cpt = _capytaine()
    with _quiet_capytaine():
        if mesh_file is not None:
            try:
                mesh = cpt.load_mesh(str(mesh_file))
            except Exception as exc:  # any reader error: one line, naming the file
                raise InputError(f"cannot read mesh file {mesh_file}: {exc}") from None
            mesh = mesh.translated_x(-finite("mesh_x_origin", mesh_x_origin))
            mesh = mesh.immersed_part()
            if mesh.nb_faces == 0:
                raise InputError(f"mesh file {mesh_file} has no panels below z = 0")
            lid_m = mesh.generate_lid(z=0.0) if lid else None
            name = Path(mesh_file).name
        else:
            hull = naval_vessel_sections() if hull is None else hull
            n_x, n_y, n_z = resolution
            mesh = cpt.Mesh(*hull_mesh(hull, n_x, n_y, n_z), name=hull.name)
            lid_m = None
            if lid:
                lid_m = cpt.Mesh(*lid_mesh(hull, n_x, n_y), name=f"lid of {hull.name}",
                                 auto_check=False)
            name = hull.name
        if lid_m is not None and lid_m.nb_faces == 0:
            lid_m = None
        return cpt.FloatingBody(mesh=mesh, lid_mesh=lid_m, name=name,
                                dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)))


# ----------------------------------------------------------------------------- solve


def capytaine_to_rao(forces) -> np.ndarray:
    """This package's RAO ``H`` (lead on the elevation, body frame) from capytaine forces.

    Parameters
    ----------
    forces : dict of str to complex
        capytaine's complex forces per unit wave amplitude (``exp(-i w t)``
        convention, its frame), keyed by :data:`CAPYTAINE_DOFS`; N/m or N m/m.

    Returns
    -------
    ndarray of complex, shape (6,)
        ``H_j = s_j conj(F_j)`` in the order of :data:`coursekeeper.waves.rao.DOFS`.
    """
    f = np.array([complex(forces[d]) for d in CAPYTAINE_DOFS])
    return FRAME_SIGN * np.conj(f)


def solve_excitation(body, omegas=DEFAULT_FREQUENCIES, headings=DEFAULT_HEADINGS,
                     rho: float = RHO, g: float = G_STANDARD, progress: bool = False,
                     froude_krylov_only: bool = False):
    """Excitation RAOs of a body over a frequency x heading grid (zero speed, deep water).

    Parameters
    ----------
    body : capytaine.FloatingBody
        With the six rigid-body DOFs about the body origin (:func:`floating_body`).
    omegas : array_like
        Wave frequencies, rad/s (> 0).
    headings : array_like
        Encounter angles ``beta``, rad (pi head seas, 0 following seas).
    rho, g : float
        Water density (kg/m^3) and gravity (m/s^2).
    progress : bool
        Show a tqdm progress bar over the frequencies.
    froude_krylov_only : bool
        Only the Froude-Krylov part (no BEM solve: pressure of the undisturbed wave
        integrated over the hull, ``capytaine.bem.airy_waves.froude_krylov_force``).

    Returns
    -------
    total, froude_krylov : ndarray of complex, shape (6, n_omega, n_heading)
        ``H`` per unit wave amplitude, N/m or N m/m, body frame, lead convention
        (``total`` is None if ``froude_krylov_only``).
    seconds : float
        Wall-clock time of the solve, s.
    """
    cpt = _capytaine()
    from capytaine.bem.airy_waves import froude_krylov_force
    from tqdm import tqdm

    omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
    headings = np.atleast_1d(np.asarray(headings, dtype=float))
    if np.any(omegas <= 0.0) or not np.all(np.isfinite(omegas)):
        raise InputError(f"frequencies must be finite and > 0 rad/s, got {omegas!r}")
    rho, g = positive("rho", rho), positive("g", g)
    shape = (len(DOFS), omegas.size, headings.size)
    fk = np.zeros(shape, dtype=complex)
    total = None if froude_krylov_only else np.zeros(shape, dtype=complex)
    solver = None if froude_krylov_only else cpt.BEMSolver()
    t0 = time.perf_counter()
    bar = tqdm(total=omegas.size, desc="BEM frequencies", unit="freq", disable=not progress)
    with _quiet_capytaine(), bar:
        for i, w in enumerate(omegas):
            problems = [cpt.DiffractionProblem(body=body, omega=float(w), rho=rho, g=g,
                                               wave_direction=float(np.mod(-b, 2.0 * math.pi)))
                        for b in headings]
            if solver is not None:
                results = solver.solve_all(problems, progress_bar=False)
                by_direction = {round(float(r.problem.wave_direction), 12): r for r in results}
                results = [by_direction[round(float(p.wave_direction), 12)] for p in problems]
            for h, pb in enumerate(problems):
                fk[:, i, h] = capytaine_to_rao(froude_krylov_force(pb))
                if solver is not None:
                    total[:, i, h] = fk[:, i, h] + capytaine_to_rao(results[h].forces)
            bar.update(1)
    return total, fk, time.perf_counter() - t0


def _as_force_rao(h, omegas, headings, source) -> ForceRAO:
    """A zero-speed :class:`ForceRAO` from complex RAOs of shape (6, nf, nh)."""
    amp = np.abs(h)[..., None]
    phase = np.unwrap(np.angle(h), axis=1)[..., None]
    return ForceRAO(np.asarray(omegas, float), np.asarray(headings, float), np.array([0.0]),
                    amp, phase, source=source, heading_labels="as_tabulated")


def _rounded(a, digits=7):
    return [float(f"{v:.{digits}g}") for v in np.ravel(a)]


def _nested(a, digits=7):
    return np.reshape(_rounded(a, digits), np.shape(a)).tolist()


def table_document(total, froude_krylov, omegas, headings, *, source: str, meta: dict | None = None
                   ) -> dict:
    """The JSON object of an excitation table (the RAO file's keys plus a superset).

    Keys read by :func:`coursekeeper.waves.rao_file.load_force_rao`: ``dof_order``, ``axes``
    (``freq_rad_s``, ``dir_rad`` (0 following .. pi head seas, no relabelling),
    ``vel_m_s = [0]``), ``amp``, ``phase`` (shape ``[6][freq][dir][1]``, the total
    excitation, phase unwrapped along frequency). Added: ``froude_krylov`` (its
    own ``amp`` and ``phase``), ``reference_point``, ``conventions`` and ``meta``.

    Parameters
    ----------
    total, froude_krylov : ndarray of complex, shape (6, n_omega, n_heading)
        Excitation per unit wave amplitude, N/m or N m/m, body frame, lead convention
        (:func:`solve_excitation`): the total, and its Froude-Krylov part.
    omegas : array_like, shape (n_omega,)
        Wave frequencies, rad/s.
    headings : array_like, shape (n_heading,)
        Encounter angles ``beta``, rad (0 following .. pi head seas).
    source : str
        Description of where the table comes from (hull, mesh, solver).
    meta : dict, optional
        Extra provenance (mesh, solve time, machine, versions), stored under ``meta``.
    """
    exc = _as_force_rao(total, omegas, headings, source)
    fkr = _as_force_rao(froude_krylov, omegas, headings, source)
    return {
        "source": source,
        "quantity": "first-order wave excitation (Froude-Krylov + diffraction) per unit wave "
                    "amplitude, zero speed, deep water: amplitude [N/m for DOF 1-3, N m/m for "
                    "DOF 4-6] and phase [rad, lead on the elevation at the body origin, "
                    "unwrapped along frequency]",
        "dof_order": list(DOFS),
        "axes": {"freq_rad_s": _rounded(omegas, 10), "dir_rad": _rounded(headings, 15),
                 "vel_m_s": [0.0]},
        "layout": "amp[dof][freq][dir][vel], phase likewise",
        "reference_point": "body origin of eq 2 (x = 0 of the body frame; 23.79 m forward of "
                           "the AP for the naval vessel) on the calm waterline (z = 0)",
        "conventions": "body frame x forward, y starboard, z down; dir = encounter angle beta, "
                       "0 following seas, pi/2 waves towards starboard, pi head seas; "
                       "F_j(t) = zeta_a amp_j cos(w t + phase_j) against zeta = zeta_a cos(w t) "
                       "at the body origin; forward speed only through the encounter frequency",
        "amp": _nested(exc.amp), "phase": _nested(exc.phase),
        "froude_krylov": {"amp": _nested(fkr.amp), "phase": _nested(fkr.phase)},
        "meta": dict(meta or {}),
    }


def compute_table(hull: HullSections | None = None, *, mesh_file=None, mesh_x_origin=0.0,
                  omegas=DEFAULT_FREQUENCIES, headings_deg=DEFAULT_HEADINGS_DEG,
                  resolution=DEFAULT_RESOLUTION, lid: bool = True, rho: float = RHO,
                  g: float = G_STANDARD, progress: bool = False) -> dict:
    """Mesh a hull, solve the diffraction problems and return the table's JSON object.

    Parameters
    ----------
    hull : HullSections, optional
        Section table (body frame, m), meshed by :func:`hull_mesh`. Default: the
        naval vessel's stand-in hull, unless ``mesh_file`` is given.
    mesh_file : str or Path, optional
        A mesh file capytaine reads, in capytaine's frame (see :func:`floating_body`).
    mesh_x_origin : float, optional
        x of the body origin in the mesh file's coordinates, m.
    omegas : array_like, optional
        Wave frequencies, rad/s (> 0; default :data:`DEFAULT_FREQUENCIES`).
    headings_deg : array_like, optional
        Encounter angles, deg (0 following .. 180 head seas, within [0, 180]; the
        configuration edge, converted to rad inside).
    resolution : tuple of int, optional
        ``(n_x, n_y, n_z)`` of :func:`hull_mesh` (section tables only).
    lid : bool, optional
        Add a waterplane lid against irregular frequencies (default True).
    rho : float, optional
        Water density, kg/m^3.
    g : float, optional
        Gravity, m/s^2.
    progress : bool, optional
        Show a progress bar over the frequencies.

    Returns
    -------
    dict
        :func:`table_document`, with ``meta`` holding the mesh, the solve time (s),
        the machine and the capytaine version.
    """
    import capytaine

    heads = np.asarray(headings_deg, dtype=float)
    if heads.ndim != 1 or np.any(np.diff(heads) <= 0) or heads[0] < 0 or heads[-1] > 180:
        raise InputError(f"headings must increase strictly within [0, 180] deg, got {heads!r}")
    body = floating_body(hull, mesh_file=mesh_file, mesh_x_origin=mesh_x_origin,
                         resolution=resolution, lid=lid)
    total, fk, seconds = solve_excitation(body, omegas, np.deg2rad(heads), rho, g, progress)
    what = f"mesh file {Path(mesh_file).name}" if mesh_file is not None else (
        f"section table '{(hull or naval_vessel_sections()).name}' lofted with rectangular "
        f"sections, {resolution[0]} x {resolution[1]} x {resolution[2]} panels")
    meta = {
        "hull_panels": int(body.mesh.nb_faces),
        "lid_panels": 0 if body.lid_mesh is None else int(body.lid_mesh.nb_faces),
        "resolution": list(resolution) if mesh_file is None else None,
        "displaced_volume_m3": float(body.mesh.volume),
        "rho_kg_m3": rho, "g_m_s2": g, "water_depth": "infinite",
        "solve_seconds": round(seconds, 2),
        "machine": _machine(),
        "capytaine": capytaine.__version__,
    }
    return table_document(total, fk, np.asarray(omegas, float), np.deg2rad(heads),
                          source=f"capytaine {capytaine.__version__} BEM (zero speed, deep "
                                 f"water) of the {what}", meta=meta)


def save_table(document: dict, path) -> Path:
    """Write a table's JSON object (compact) to ``path``; returns the path.

    Parameters
    ----------
    document : dict
        JSON object of :func:`table_document`.
    path : str or Path
        File to write.
    """
    path = Path(path)
    path.write_text(json.dumps(document, separators=(",", ":")) + "\n", encoding="utf-8")
    return path


# ----------------------------------------------------------------------------- read, loads


def load_bem_table(path=None, part: str = "excitation") -> ForceRAO:
    """Read an excitation table written by ``coursekeeper hydro`` (default: the packaged one).

    Parameters
    ----------
    path : str or Path, optional
        JSON file of :func:`table_document`. Default: the naval vessel's stand-in
        hull, ``coursekeeper/data/naval_vessel_bem_excitation.json``.
    part : {"excitation", "froude_krylov"}
        The total excitation, or its Froude-Krylov part.

    Returns
    -------
    ForceRAO
        Zero-speed table (speed axis ``[0]``), headings as tabulated.
    """
    if part not in _PARTS:
        raise InputError(f"part must be one of {_PARTS}, got {part!r}")
    raw, where = read_table_document(path, _PACKAGED, "excitation table")
    if part == "froude_krylov":
        if not isinstance(raw, dict) or not isinstance(raw.get("froude_krylov"), dict):
            raise InputError(f"excitation table {where} has no 'froude_krylov' part")
        raw = {**raw, **raw["froude_krylov"]}
    return force_rao_from_dict(raw, where, headings="as_tabulated")


@functools.lru_cache(maxsize=2)
def default_bem_table(part: str = "excitation") -> ForceRAO:
    """The packaged naval-vessel excitation table, loaded once and cached.

    Parameters
    ----------
    part : {"excitation", "froude_krylov"}, optional
        The total excitation (default), or its Froude-Krylov part.
    """
    return load_bem_table(None, part)


def bem_wave_loads(components, heading, speed, table: ForceRAO | None = None,
                   dofs=("sway", "roll", "yaw"), g: float = G_STANDARD):
    """First-order BEM wave loads of one sea realisation, consistently phased.

    The same machinery as :func:`coursekeeper.waves.rao_loads.rao_wave_loads` on the BEM
    table: looked up at the wave frequency, oscillating at the encounter frequency
    (eq 13) of the ship at ``speed`` (the BEM itself is at zero speed).

    Parameters
    ----------
    components : coursekeeper.waves.sea.WaveComponents
        Sea realisation (wave frequencies rad/s, amplitudes m, phases rad).
    heading : float
        Encounter angle ``beta``, rad (pi head seas).
    speed : float
        Forward speed, m/s (encounter frequency only).
    table : ForceRAO, optional
        Excitation table; default the packaged naval-vessel table.
    dofs : sequence of str
        DOF names of :data:`coursekeeper.waves.rao.DOFS`.
    g : float
        Gravity, m/s^2.

    Returns
    -------
    dict of str to WaveLoad
        Forces in N, moments in N m about the body origin (waterline).
    """
    table = default_bem_table() if table is None else table
    return rao_wave_loads(components, heading, speed, dofs=dofs, rao=table, g=g)


def bem_wave_load(components, heading, speed, table: ForceRAO | None = None, dof: str = "yaw",
                  g: float = G_STANDARD):
    """First-order BEM wave load of one DOF (default the yaw moment ``d`` of eq 14), N m.

    See :func:`bem_wave_loads`; this returns its single entry.

    Parameters
    ----------
    components : coursekeeper.waves.sea.WaveComponents
        Sea realisation (wave frequencies rad/s, amplitudes m, phases rad).
    heading : float
        Encounter angle ``beta``, rad (pi head seas).
    speed : float
        Forward speed, m/s (encounter frequency only).
    table : ForceRAO, optional
        Excitation table; default the packaged naval-vessel table.
    dof : str, optional
        DOF name of :data:`coursekeeper.waves.rao.DOFS` (default "yaw").
    g : float, optional
        Gravity, m/s^2.

    Returns
    -------
    WaveLoad
        Force in N or moment in N m about the body origin (waterline).
    """
    return bem_wave_loads(components, heading, speed, table, dofs=(dof,), g=g)[dof]


__all__ = ["CAPYTAINE_DOFS", "COMPARISON_FREQUENCIES", "DEFAULT_FREQUENCIES", "DEFAULT_HEADINGS",
           "DEFAULT_HEADINGS_DEG", "DEFAULT_RESOLUTION", "FRAME_SIGN", "MIDSHIP_FROM_ORIGIN",
           "PAPER_SPEED", "RHO", "bem_wave_load", "bem_wave_loads", "capytaine_to_rao",
           "compute_table", "default_bem_table", "floating_body", "hull_mesh", "lid_mesh",
           "load_bem_table", "lofted_sections", "save_table", "solve_excitation", "table_document"]
