"""The three wave-load sources side by side: strip theory, the VERES RAO, the BEM table.

:func:`source_comparison` computes, for a sea and a speed, each source's yaw-moment
RAO against frequency at chosen headings and its yaw-moment RMS against heading;
:func:`comparison_markdown` and :func:`draw` turn that into the table and the figure of
``docs/wave_loads.md``. A configuration may name the sea (the application layer's
:func:`coursekeeper.apps.config.validate` checks it).
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from coursekeeper.ship.hull import naval_vessel_sections
from coursekeeper.units import G_STANDARD, KNOT
from coursekeeper.validation import InputError
from coursekeeper.waves.bem import (
    COMPARISON_FREQUENCIES,
    DEFAULT_HEADINGS_DEG,
    MIDSHIP_FROM_ORIGIN,
    PAPER_SPEED,
    RHO,
    default_bem_table,
)
from coursekeeper.waves.rao_file import default_force_rao
from coursekeeper.waves.sea import wave_number

SOURCES = ("strip", "veres", "veres_tabulated", "veres_midship", "bem", "bem_fk")
"""Sources of :func:`source_comparison`: strip theory (eq 14), the VERES table with its
moments tabulated about the CG (as :mod:`coursekeeper.waves.rao` finds and loads it by
default), or, for comparison, as if tabulated about the body origin (the moments as
tabulated: MSS's and the paper's reading) or about midships (all transferred to the body
origin), the BEM excitation and its Froude-Krylov part."""

SOURCE_LABELS = {
    "strip": "strip theory FK (eq 14)",
    "veres": "VERES RAO, about the CG (default)",
    "veres_tabulated": "VERES RAO, as tabulated (if about the body origin; paper)",
    "veres_midship": "VERES RAO, if about midships",
    "bem": "BEM FK + diffraction",
    "bem_fk": "BEM FK part",
}


def _sea_and_speed(config_or_sea):
    """SeaState and speed (m/s) from a coursekeeper configuration, a SeaState or None."""
    from coursekeeper.apps.config import default_config, validate
    from coursekeeper.waves.spectra import SeaState

    if isinstance(config_or_sea, SeaState):
        return config_or_sea, PAPER_SPEED
    cfg = validate(default_config() if config_or_sea is None else config_or_sea)
    s = cfg["sea"]
    sea = SeaState(spectrum=s["spectrum"], hs=s["hs_m"], period=s["period_s"],
                   heading=math.radians(s["heading_deg"]), n_components=s["components"],
                   random_frequencies=s["random_frequencies"], gamma=s["gamma"])
    return sea, cfg["vessel"]["speed_kn"] * KNOT


@functools.lru_cache(maxsize=1)
def _tables() -> dict:
    """The tabulated sources, moments about the body origin (VERES under each hypothesis)."""
    return {"veres": default_force_rao("cg"),
            "veres_tabulated": default_force_rao("tabulated"),
            "veres_midship": default_force_rao(MIDSHIP_FROM_ORIGIN),
            "bem": default_bem_table(), "bem_fk": default_bem_table("froude_krylov")}


def _source_rao(source, omega, beta, speed, hull, rho, g):
    from coursekeeper.waves.rao import interpolate
    from coursekeeper.waves.strip import strip_yaw_coefficients

    if source == "strip":
        d1, d2 = strip_yaw_coefficients(wave_number(omega, g), beta, hull, rho, g)
        return d1 - 1j * d2  # N = Re{(d1 - i d2) zeta e^{i theta}}: lead convention
    table = _tables()[source]
    return interpolate(table, "yaw", omega, beta, speed)


def _source_load(source, components, beta, speed, hull, rho, g):
    from coursekeeper.waves.rao_loads import rao_wave_load
    from coursekeeper.waves.strip import strip_wave_load

    if source == "strip":
        return strip_wave_load(components, beta, speed, hull, rho=rho, g=g)
    table = _tables()[source]
    return rao_wave_load(components, beta, speed, rao=table, g=g)


def source_comparison(config=None, seeds=(1,), *, headings_deg=DEFAULT_HEADINGS_DEG,
                      rao_headings_deg=(90.0, 135.0, 180.0),
                      frequencies=COMPARISON_FREQUENCIES, hull=None) -> dict:
    """The three wave yaw-moment sources side by side (RAO amplitude, RMS against heading).

    Parameters
    ----------
    config : dict or coursekeeper.waves.spectra.SeaState, optional
        A coursekeeper configuration (its sea and ``vessel.speed_kn``; default the
        paper's: ITTC, Hs 4 m, T1 8 s, 60 components, 15 kn), or a SeaState (at 15 kn).
        Its heading is replaced by each of ``headings_deg``.
    seeds : sequence of int
        Sea realisations; the RMS is averaged over them (it depends on the seed only
        with random frequencies: the variance ``sum |H|^2 zeta^2 / 2`` has no phases).
    headings_deg : array_like
        Encounter angles of the RMS sweep, deg.
    rao_headings_deg : sequence of float
        Encounter angles of the amplitude curves, deg.
    frequencies : array_like
        Wave frequencies of the amplitude curves, rad/s.
    hull : HullSections, optional
        Section table of the strip source; default the naval vessel's stand-in.

    Returns
    -------
    dict
        ``sources``, ``labels``, ``speed_m_s``, ``sea`` (a description),
        ``frequency_rad_s``, ``rao_amplitude`` (``{heading_deg: {source: |H| in N m/m}}``),
        ``headings_deg``, ``yaw_rms`` (``{source: RMS in N m per heading}``) and
        ``veres_band`` (``(low, high)`` per heading over the three VERES reference
        points, N m).
    """
    from coursekeeper.waves.sea import realise

    sea, speed = _sea_and_speed(config)
    hull = naval_vessel_sections() if hull is None else hull
    g, rho = G_STANDARD, RHO
    omega = np.asarray(frequencies, dtype=float)
    amp = {float(h): {s: np.abs(_source_rao(s, omega, math.radians(h), speed, hull, rho, g))
                      for s in SOURCES} for h in rao_headings_deg}
    heads = np.asarray(headings_deg, dtype=float)
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise InputError("seeds must hold at least one seed")
    rms = {s: np.zeros(heads.size) for s in SOURCES}
    for seed in seeds:
        components = realise(sea, np.random.default_rng(seed))
        for i, h in enumerate(heads):
            for s in SOURCES:
                load = _source_load(s, components, math.radians(h), speed, hull, rho, g)
                rms[s][i] += math.sqrt(load.variance) / len(seeds)
    veres = np.stack([rms["veres"], rms["veres_tabulated"], rms["veres_midship"]])
    band = np.stack([veres.min(axis=0), veres.max(axis=0)], axis=-1)
    return {
        "sources": SOURCES, "labels": dict(SOURCE_LABELS), "speed_m_s": speed,
        "sea": f"{sea.spectrum.upper()} Hs {sea.hs:g} m, T {sea.period:g} s, "
               f"{sea.n_components} components, {speed / KNOT:.3g} kn, seeds {seeds}",
        "frequency_rad_s": omega, "rao_amplitude": amp, "headings_deg": heads,
        "yaw_rms": rms, "veres_band": band,
    }


def comparison_markdown(data: dict) -> str:
    """The yaw-moment RMS of :func:`source_comparison` as a Markdown table (MN m).

    Parameters
    ----------
    data : dict
        What :func:`source_comparison` returns.
    """
    cols = data["sources"]
    lines = ["| heading [deg] | " + " | ".join(data["labels"][s] for s in cols) + " |",
             "|---:|" + "---:|" * len(cols)]
    for i, h in enumerate(data["headings_deg"]):
        lines.append(f"| {h:g} | " + " | ".join(f"{data['yaw_rms'][s][i] / 1e6:.3f}"
                                                 for s in cols) + " |")
    return "\n".join(lines) + "\n"


def draw(folder, data: dict | None = None, name: str = "wave_load_sources.png") -> Path:
    """Figure of :func:`source_comparison`: RAO amplitudes (90, 135, 180 deg) and RMS.

    Parameters
    ----------
    folder : str or Path
        Existing folder the PNG is written to.
    data : dict, optional
        :func:`source_comparison`'s result (computed with its defaults if omitted).
    name : str
        File name.

    Returns
    -------
    Path
        The PNG written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = source_comparison() if data is None else data
    styles = {"strip": ("C0", "-"), "veres": ("C1", "-"), "veres_tabulated": ("C1", "-."),
              "veres_midship": ("C1", "--"),
              "bem": ("C3", "-"), "bem_fk": ("C3", ":")}
    heads = list(data["rao_amplitude"])
    fig, axes = plt.subplots(1, len(heads) + 1, figsize=(4.0 * (len(heads) + 1), 4.3),
                             layout="constrained")
    w = data["frequency_rad_s"]
    table = _tables()["veres"].freq  # beyond its frequencies the table is held flat
    for ax, h in zip(axes, heads, strict=False):
        for s in data["sources"]:
            c, ls = styles.get(s, ("k", "-"))
            # strip theory drawn last and marked: at 90 deg it lies on the BEM's FK part
            top = {"zorder": 3, "marker": "o", "markevery": 6, "ms": 3} if s == "strip" else {}
            ax.plot(w, data["rao_amplitude"][h][s] / 1e6, color=c, ls=ls,
                    label=data["labels"][s], **top)
        for lo, hi in ((w.min(), table.min()), (table.max(), w.max())):
            if hi > lo:
                ax.axvspan(lo, hi, color="0.85", zorder=0, lw=0)
        ax.text(0.99, 0.98, f"grey: beyond the VERES table\n({table.min():.2f}-"
                f"{table.max():.2f} rad/s), held flat", transform=ax.transAxes,
                ha="right", va="top", fontsize=7)
        title = f"yaw moment RAO, beta = {h:g} deg"
        if h % 180 == 0:  # head and following seas: zero by symmetry, any value is noise
            title += "\n(zero by symmetry: numerical noise)"
        ax.set(xlabel="wave frequency [rad/s]", ylabel="|N| per m of wave [MN m/m]",
               title=title)
        ax.grid(alpha=0.3)
    ax = axes[-1]
    hh = data["headings_deg"]
    band = data["veres_band"]
    ax.fill_between(hh, band[:, 0] / 1e6, band[:, 1] / 1e6, color="C1", alpha=0.2,
                    label="VERES reference-point band")
    for s in data["sources"]:
        c, ls = styles.get(s, ("k", "-"))
        ax.plot(hh, data["yaw_rms"][s] / 1e6, color=c, ls=ls, marker=".",
                label=data["labels"][s])
    ax.set(xlabel="encounter angle beta [deg] (180 = head seas)", ylabel="yaw moment RMS [MN m]",
           title="RMS at the paper sea")
    ax.set_xticks(np.arange(0, 181, 45))
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()  # one legend, below the panels
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    fig.suptitle(data["sea"], fontsize=9)
    out = Path(folder) / name
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


__all__ = ["SOURCES", "SOURCE_LABELS", "comparison_markdown", "draw", "source_comparison"]
