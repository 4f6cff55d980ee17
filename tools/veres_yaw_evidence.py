"""Evidence on the VERES yaw row's sign and reference point (docs/wave_loads.md).

Prints, for the packaged VERES force-RAO table (zero speed unless stated):

1. long-wave limits (0.25 rad/s, beam seas): the lateral force centre ``N / Y`` and the
   centre of flotation ``-M / Z`` relative to the table's reference point, and their
   difference (which does not depend on the reference point), beside the stand-in
   hull's LCB and LCF and the BEM table's ratios;
2. the sign of the yaw moment's part in phase with the elevation (``d1`` of eq 14, set by
   the lengthwise phase variation) in oblique seas, against the BEM and strip moments,
   for the row as tabulated and negated, and for reference points from -8 to +4 m;
3. the yaw-moment RMS at the paper sea under each hypothesis;
4. with ``--veres FILE.re8 [...]``: the same long-wave limits of raw VERES output files
   (e.g. MSS ``HYDRO/vessels_shipx/{s175,supply}/input.re8``; fetch them yourself), in
   VERES's own axes (x aft, y starboard, z up, moments about its motion origin) and as
   fractions of Lpp;
5. with ``--simulate SEEDS`` (e.g. ``1,2,3``): heading RMS of ASMC and ASMC+NDO on the
   1-DOF and 4-DOF plants at the paper sea for the table as tabulated (about the body
   origin, the default), moved from the CG (where the evidence puts it) and negated.

Usage: PYTHONPATH=src python tools/veres_yaw_evidence.py [--veres F.re8 ...] [--simulate 1,2]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import coursekeeper.waves.rao_file as rao_file_mod
from coursekeeper.ship.hull import NAVAL_VESSEL_XG, naval_vessel_sections
from coursekeeper.waves.bem import MIDSHIP_FROM_ORIGIN, default_bem_table
from coursekeeper.waves.rao import ForceRAO, interpolate, rao_reference_x
from coursekeeper.waves.rao_file import load_force_rao
from coursekeeper.waves.sea import wave_number
from coursekeeper.waves.strip import strip_yaw_coefficients

SURGE, SWAY, HEAVE, ROLL, PITCH, YAW = range(6)


def long_wave_centres(table: ForceRAO, f: int = 0, v: int = 0) -> dict:
    """``N/Y``, ``-M/Z`` (m, about the table's point) and ``K/Y`` at beam seas, freq index f."""
    beam = int(np.argmin(np.abs(table.heading - math.pi / 2)))
    h = table.complex[:, f, beam, v]
    return {"omega": float(table.freq[f]), "lateral": float((h[YAW] / h[SWAY]).real),
            "flotation": float(-(h[PITCH] / h[HEAVE]).real),
            "roll_lever": float((h[ROLL] / h[SWAY]).real)}


def negated_yaw(table: ForceRAO) -> ForceRAO:
    """The table with its yaw row negated (phase + pi)."""
    phase = np.array(table.phase)
    phase[YAW] += math.pi
    return ForceRAO(table.freq, table.heading, table.speed, table.amp, phase,
                    f"{table.source} [yaw negated]", table.heading_labels)


def oblique_grid(table: ForceRAO, w_max: float = 1.2, away_from_beam_deg: float = 20.0):
    """Wave frequencies and headings of the table's oblique-sea grid points (meshgrid)."""
    w = table.freq[table.freq <= w_max]
    b = table.heading[np.abs(table.heading - math.pi / 2) > math.radians(away_from_beam_deg)]
    b = b[(b > 0.0) & (b < math.pi)]
    return np.meshgrid(w, b, indexing="ij")


def in_phase_sign_agreement(table: ForceRAO, reference_x: float, other) -> float:
    """Share of oblique grid points where Re N (moved from ``reference_x`` to the body
    origin) has the sign of Re of ``other(w, b)`` (a yaw RAO about the body origin)."""
    ww, bb = oblique_grid(table)
    n = interpolate(table, "yaw", ww, bb, 0.0) + reference_x * interpolate(
        table, "sway", ww, bb, 0.0)
    return float(np.mean(np.sign(n.real) == np.sign(other(ww, bb).real)))


def strip_yaw(ww, bb):
    """Strip-theory (eq 14) yaw RAO of the stand-in hull, lead convention, N m/m."""
    d1, d2 = strip_yaw_coefficients(wave_number(ww), bb, naval_vessel_sections())
    return d1 - 1j * d2


def bem_yaw(ww, bb):
    """BEM yaw RAO of the stand-in hull (FK + diffraction), N m/m."""
    return interpolate(default_bem_table(), "yaw", ww, bb, 0.0)


def read_veres_re8(path) -> dict:
    """Raw VERES transfer functions of an ``.re8``/``.re1`` file (its own axes).

    Returns ``lpp``, ``lcg`` (VERES: from Lpp/2, positive aft), ``motion_origin`` (x from
    Lpp/2, z from the baseline, per speed), ``headings_deg``, ``freq`` and ``H`` of shape
    ``(speed, dof, freq, heading)`` (complex, ``re + i im`` as printed).
    """
    lines = open(path, encoding="latin-1").read().splitlines()
    lpp = float(lines[7].split()[0])
    lcg = float(lines[8].split()[0])
    nvel, nhead, nfreq, ndof = (int(t) for t in lines[9].split())
    i, origins, runs, heads, freqs = 10, [], [], [], []
    for _ in range(nvel):
        vel = [float(t) for t in lines[i].split()]
        origins.append((vel[3], vel[4]))
        i += 1
        h = np.zeros((ndof, nfreq, nhead), complex)
        heads = []
        for jh in range(nhead):
            heads.append(float(lines[i]))
            i += 1
            freqs = []
            for jf in range(nfreq):
                freqs.append(float(lines[i]))
                i += 1
                for _ in range(ndof):
                    dof, re, im = lines[i].split()
                    h[int(dof) - 1, jf, jh] = float(re) + 1j * float(im)
                    i += 1
        runs.append(h)
    return {"lpp": lpp, "lcg": lcg, "motion_origin": origins, "headings_deg": np.array(heads),
            "freq": np.array(freqs), "H": np.array(runs)}


def veres_long_wave(path) -> None:
    """Print the long-wave beam-sea limits of a raw VERES file (zero speed run)."""
    d = read_veres_re8(path)
    beam = int(np.argmin(np.abs(d["headings_deg"] - 90.0)))
    xo, zo = d["motion_origin"][0]
    print(f"  {path}: Lpp {d['lpp']:g} m, LCG {d['lcg']:+.3f} m aft of Lpp/2, motion origin "
          f"x {xo:+.3f} m aft of Lpp/2, z {zo:.3f} m above base")
    for f in range(3):
        h = d["H"][0, :, f, beam]
        lat_aft = (h[YAW] / h[SWAY]).real     # VERES: N = x Y with x aft
        flo_aft = -(h[PITCH] / h[HEAVE]).real  # VERES: M = -x Z with x aft, z up
        print(f"    w {d['freq'][f]:.3f} rad/s: lateral force centre {-lat_aft:+.2f} m "
              f"({-100 * lat_aft / d['lpp']:+.1f} % L) ahead of the motion origin, centre of "
              f"flotation {flo_aft:+.2f} m ({100 * flo_aft / d['lpp']:+.1f} % L) aft of it; "
              f"arg Y {np.angle(h[SWAY], deg=True):+.1f} deg, arg Z "
              f"{np.angle(h[HEAVE], deg=True):+.1f} deg")
    # MSS's conversion (read_veres_TF.m): beta = 180 deg - VERES heading, yaw negated.
    k = d["freq"] ** 2 / 9.81
    sel = (k * d["lpp"] > 0.3) & (k * d["lpp"] < 3.0)
    share = {}
    for side, betas in (("following quarter", range(20, 61, 10)),
                        ("bow quarter", range(120, 161, 10))):
        cols = [int(np.argmin(np.abs(d["headings_deg"] - (180.0 - b)))) for b in betas]
        share[side] = float(np.mean(-d["H"][0, YAW][np.ix_(sel, cols)].real > 0.0))
    print(f"    converted as MSS does, Re N > 0 (eq 14's d1 sign: + following, - bow quarter) "
          f"at 0.3 < kL < 3: {share['following quarter']:.2f} of the following-quarter and "
          f"{share['bow quarter']:.2f} of the bow-quarter grid points")


def yaw_rms_paper_sea(table: ForceRAO, seed: int = 1) -> float:
    """Yaw-moment RMS (N m) at ITTC Hs 4 m, T1 8 s, 60 components, 15 kn, 135 deg."""
    from coursekeeper.waves.rao_loads import rao_wave_load
    from coursekeeper.waves.sea import realise
    from coursekeeper.waves.spectra import SeaState

    c = realise(SeaState(), np.random.default_rng(seed))
    return math.sqrt(rao_wave_load(c, math.radians(135.0), 15 * 1852 / 3600, table).variance)


def simulate(seeds) -> None:
    """Heading RMS of ASMC and ASMC+NDO, 1-DOF and 4-DOF, under each yaw-row hypothesis."""
    from coursekeeper.apps.config import default_config, merge
    from coursekeeper.apps.scenario import build_scenario
    from coursekeeper.apps.scenario_runs import run_scenario

    tabulated = load_force_rao(reference_x=0.0)
    variants = {"as tabulated (about the body origin, the paper command's)": ("tabulated", None),
                "moved from the CG (the default)": ("cg", None),
                "negated, about the body origin": ("tabulated", negated_yaw(tabulated))}
    saved = dict(rao_file_mod._DEFAULT)
    try:
        for plant in ("1dof", "4dof"):
            for label, (reference, table) in variants.items():
                rao_file_mod._DEFAULT.clear()
                rao_file_mod._DEFAULT.update(saved)
                if table is not None:  # the cached table of that reference point, replaced
                    rao_file_mod._DEFAULT[rao_reference_x(reference)] = table
                rms = {}
                for seed in seeds:
                    cfg = merge(default_config(), {
                        "sea": {"seed": seed, "rao_reference": reference},
                        "simulation": {"plant": plant, "controllers": ["asmc", "asmc_ndo"]}})
                    for name, res in run_scenario(build_scenario(cfg)).items():
                        rms.setdefault(name, []).append(res.metrics()["psi_rms_deg"])
                text = ", ".join(f"{k} " + " ".join(f"{x:.4f}" for x in v) + f" (mean "
                                 f"{np.mean(v):.4f})" for k, v in rms.items())
                print(f"  {plant}, {label}: heading RMS deg per seed {text}")
    finally:
        rao_file_mod._DEFAULT.clear()
        rao_file_mod._DEFAULT.update(saved)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--veres", nargs="*", default=[], help="raw VERES .re8 files")
    ap.add_argument("--simulate", default="", help="comma-separated seeds")
    args = ap.parse_args()
    tab = load_force_rao(reference_x=0.0)
    hull = naval_vessel_sections()
    c = long_wave_centres(tab)
    print("1. Long-wave limits, VERES table as tabulated (0.25 rad/s, beam seas, 0 m/s):")
    print(f"   lateral force centre N/Y = {c['lateral']:+.3f} m, centre of flotation -M/Z = "
          f"{c['flotation']:+.3f} m (both from the table's point); difference "
          f"{c['lateral'] - c['flotation']:+.3f} m (negated yaw: "
          f"{-c['lateral'] - c['flotation']:+.3f} m); K/Y = {c['roll_lever']:+.3f} m")
    for name, x in (("CG (xG)", NAVAL_VESSEL_XG), ("body origin", 0.0),
                    ("midships", MIDSHIP_FROM_ORIGIN)):
        print(f"   if about the {name} (x = {x:+.2f} m): LCF at {x + c['flotation']:+.2f} m "
              f"({100 * c['flotation'] / 51.5 + 100 * (x - NAVAL_VESSEL_XG) / 51.5:+.1f} % L "
              f"from the LCB), lateral centre at {x + c['lateral']:+.2f} m "
              f"({100 * (x + c['lateral'] - NAVAL_VESSEL_XG) / 51.5:+.1f} % L from the LCB)")
    lcf = float(np.sum(hull.x * hull.breadth * hull.dx) / np.sum(hull.breadth * hull.dx))
    print(f"   stand-in hull: LCB {hull.lcb:+.2f} m, LCF {lcf:+.2f} m")
    for part in ("excitation", "froude_krylov"):
        b = long_wave_centres(default_bem_table(part))
        print(f"   BEM {part} ({b['omega']:.2f} rad/s): N/Y {b['lateral']:+.3f} m, -M/Z "
              f"{b['flotation']:+.3f} m, K/Y {b['roll_lever']:+.3f} m")
    print("2. In-phase yaw part in oblique seas (w <= 1.2 rad/s, |beta - 90| > 20 deg): share "
          "of grid points with the sign of BEM / strip")
    for label, t in (("as tabulated", tab), ("negated", negated_yaw(tab))):
        for x in (-8.0, NAVAL_VESSEL_XG, 0.0, MIDSHIP_FROM_ORIGIN, 4.0):
            print(f"   {label}, reference x = {x:+.2f} m: BEM "
                  f"{in_phase_sign_agreement(t, x, bem_yaw):.2f}, strip "
                  f"{in_phase_sign_agreement(t, x, strip_yaw):.2f}")
    print("3. Yaw-moment RMS at the paper sea (135 deg, seed 1):")
    for label, x in (("about the CG (evidence, the default)", NAVAL_VESSEL_XG),
                     ("about the body origin (as tabulated, the paper command's)", 0.0),
                     ("about midships", MIDSHIP_FROM_ORIGIN)):
        print(f"   {label}: {yaw_rms_paper_sea(tab.moved_reference(-x)) / 1e6:.3f} MN m")
    if args.veres:
        print("4. Raw VERES files:")
        for path in args.veres:
            veres_long_wave(path)
    if args.simulate:
        print("5. Heading RMS at the paper sea:")
        simulate([int(s) for s in args.simulate.split(",")])


if __name__ == "__main__":
    main()
