"""The reproduction report, ``report.md``: the paper's claims beside ours, and the experiments.

:func:`render_report` writes the report of a ``paper`` run: the claims over seeds in both
readings of the rudder arm (:func:`claims_lines`, :func:`holds_text`), the laws on a real
steering gear (:func:`~coursekeeper.apps.real_gear.real_gear_lines`), and the experiments
that show what each gap depends on (:mod:`coursekeeper.apps.report_experiments`; the gain
units, :mod:`coursekeeper.apps.gain_units`), every claim under each wave-load source and
the sources compared.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.apps import plots
from coursekeeper.apps.gain_units import _units_lines
from coursekeeper.apps.real_gear import real_gear_lines
from coursekeeper.apps.report_experiments import SOURCES_FIGURE, _comparison_arrays, summarise


def format_ours(claim, unit: bool = True) -> str:
    """A claim's measured value as printed: rounded to what it means, with its unit.

    Numbers get three significant digits; a settling-time comparison lists each
    autopilot's time to 0.1 s (the output sample of the paper's runs) beside the verdict.

    Parameters
    ----------
    claim : dict
        One claim of :func:`~coursekeeper.apps.claims.evaluate_claims`.
    unit : bool, optional
        Append the claim's unit (False where a table's caption states it).
    """
    ours = claim["ours"]
    text = ours if isinstance(ours, str) else f"{ours:.3g}"
    times = claim.get("settling_time_s")
    if times:
        listed = ", ".join(f"{plots.LABELS.get(k, k)} "
                           f"{'never' if v is None else f'{v:.1f} s'}" for k, v in times.items())
        mean = f"mean over {claim['seeds']} seeds: " if claim.get("seeds", 1) > 1 else ""
        return f"{text} ({mean}{listed})"
    if "ours_ci" in claim:
        lo, hi = claim["ours_ci"]
        text += f" [{lo:.3g}, {hi:.3g}]"
    return f"{text} {claim['unit']}" if unit else text


def _fmt(x, nd=3):
    return f"{x:.{nd}g}" if isinstance(x, float) else str(x)


def _reference_text(document) -> str:
    """How the run took the VERES table's moments (``metrics.json`` ``sea.rao_reference``)."""
    ref = document.get("sea", {}).get("rao_reference", "cg")
    if ref == "tabulated":
        return ("as tabulated (`sea.rao_reference = \"tabulated\"`, the paper's reading, as "
                "MSS applies the table; the library moves them from the CG)")
    if ref == "cg":
        return "moved from the CG to the body origin (`sea.rao_reference = \"cg\"`)"
    return f"moved from x = {ref} m to the body origin (`sea.rao_reference = {ref}`)"


def _source_lines(exp, document):
    """The claims-under-each-source and source-comparison sections of ``report.md``."""
    variants = exp.get("source_claims", {})
    lines = ["", "### Every claim under each wave-load source", "",
             "The headline run above uses the VERES RAO (`sea.disturbance = \"auto\"` for "
             "the naval vessel) with its moments "
             + _reference_text(document) + ": its yaw moment is the vessel's own, and under "
             "it the rudder reaches its stops as the paper says. The same claims under the "
             "strip moment (eq 14 corrected, and as printed) and under the BEM excitation:",
             ""]
    ok = [k for k, v in variants.items() if "claims" in v]
    if ok:
        lines += ["| claim | paper | " + " | ".join(
            f"{variants[k]['label']} ({variants[k]['yaw_moment_rms_n_m'] / 1e6:.3g} MN m)"
            for k in ok) + " |", "|---|---|" + "---|" * len(ok)]
        names = [c["claim"] for c in variants[ok[0]]["claims"]]
        for i, name in enumerate(names):
            cells = []
            for k in ok:
                match = [c for c in variants[k]["claims"] if c["claim"] == name]
                if not match:
                    cells.append("n/a")
                    continue
                c = match[0]
                cells.append(f"{format_ours(c, unit=False)}: "
                             f"{'holds' if c['holds'] else 'does not hold'}")
            paper = variants[ok[0]]["claims"][i]["paper"]
            lines.append(f"| {name} | {paper} | " + " | ".join(cells) + " |")
    for v in variants.values():
        if "unavailable" in v:
            lines.append(f"\n{v['label']}: not run ({v['unavailable']}).")
    lines += ["", "Yaw and rudder claims in % (yaw-cost reduction, rudder-cost change), the "
              "rudder claim in % of the time on the stops (the larger of ASMC and ASMC+NDO); "
              "the tests are those of the claims table above.", ""]
    if "wave_sources" in exp:
        from coursekeeper.apps.wave_sources import comparison_markdown

        data = _comparison_arrays(exp["wave_sources"])
        lines += ["### The wave-load sources compared", "",
                  f"![wave-load sources]({SOURCES_FIGURE})", "",
                  f"Yaw-moment RMS [MN m] against encounter angle ({data['sea']}), strip "
                  "theory and BEM on the naval vessel's stand-in hull, VERES about the CG "
                  "(where the evidence puts its point, the library's default) and, for "
                  "comparison, as tabulated (taken as about the body origin, as MSS and the "
                  "paper use it) or as if about midships; "
                  "docs/wave_loads.md states each source's conventions.", "",
                  comparison_markdown(data)]
    return lines


def _verdict(claim) -> str:
    return "holds" if claim["holds"] else "does not hold"


def claims_lines(document) -> list:
    """The claims section of ``report.md``: every claim over seeds, in both readings.

    Parameters
    ----------
    document : dict
        The ``metrics.json`` content (:func:`~coursekeeper.apps.paper.metrics_document`);
        without ``readings`` (one run) the claims of ``claims`` alone.
    """
    readings = document.get("readings")
    if not readings:
        lines = ["## The claims", "", "| claim | paper | ours | test | holds |",
                 "|---|---|---|---|---|"]
        lines += [f"| {c['claim']} | {c['paper']} | {format_ours(c)} | {c['criterion']} | "
                  f"{'yes' if c['holds'] else 'no'} |" for c in document["claims"]]
        return lines
    keys = list(readings)
    main, other = readings[keys[0]], readings[keys[-1]]
    n = len(main["seeds"])
    lines = ["## The claims", "",
             f"Each claim over {n} sea realisations (seeds {main['seeds'][0]} to "
             f"{main['seeds'][-1]}), in two readings of the rudder's lever arm in eq 7. "
             f"**Main result: {main['label']}, {main['rudder_arm_m']:.2f} m** "
             f"(a3 = {main['a3']:.4g} 1/s^2); beside it {other['label']}, "
             f"{other['rudder_arm_m']:.2f} m (a3 = {other['a3']:.4g} 1/s^2, "
             f"{100 * (other['a3'] / main['a3'] - 1):+.0f} % rudder authority). "
             "Ours: the mean over the seeds with its 95 % t-interval. "
             + document.get("claims_method", ""), "",
             "| claim | paper | " + " | ".join(
                 f"{r['label']} ({r['rudder_arm_m']:.2f} m)" for r in readings.values())
             + " | test |", "|---|---|" + "---|" * (len(readings) + 1)]
    for c in main["claims"]:
        cells = []
        for r in readings.values():
            match = [x for x in r["claims"] if x["claim"] == c["claim"]]
            if not match:
                cells.append("n/a")
                continue
            x = match[0]
            band = (f"; band [{x['band'][0]:.3g}, {x['band'][1]:.3g}]" if "band" in x else "")
            cells.append(f"{format_ours(x)}{band}: **{_verdict(x)}**")
        test = c["criterion"].split(": ", 1)[-1] if "band" in c else c["criterion"]
        lines.append(f"| {c['claim']} | {c['paper']} | " + " | ".join(cells) + f" | {test} |")
    skipped = document.get("claims_skipped") or []
    if skipped:
        lines += ["", "Not judged: " + "; ".join(f"\"{c['claim']}\" ({c['reason']})"
                                                for c in skipped) + "."]
    lines += ["", *holds_text(readings)]
    return lines


def holds_text(readings) -> list:
    """What holds of the paper's claims, in words, with the measured numbers.

    Parameters
    ----------
    readings : dict
        ``metrics.json``'s ``readings`` (:func:`~coursekeeper.apps.paper.reading_document`).
    """
    keys = list(readings)
    main, other = readings[keys[0]], readings[keys[-1]]

    def claim(r, start):
        return next((c for c in r["claims"] if c["claim"].startswith(start)), None)

    out = []
    ym, yo = claim(main, "the NDO reduces"), claim(other, "the NDO reduces")
    rm, ro = claim(main, "at 3 %"), claim(other, "at 3 %")
    if ym and yo and rm and ro:
        out.append(
            f"In the main reading ({main['rudder_arm_m']:.2f} m) the NDO cuts the ASMC's yaw "
            f"cost by {ym['ours']:.1f} % (seed SD {ym['sd']:.1f} %, single seeds "
            f"{min(ym['per_seed']):.1f} to {max(ym['per_seed']):.1f} %; paper 50.1 %) at "
            f"{rm['ours']:+.1f} % rudder cost (paper +3 %). With the arm of the other reading "
            f"({other['rudder_arm_m']:.2f} m) the rudder has "
            f"{100 * (other['a3'] / main['a3'] - 1):.0f} % more authority, saturates less "
            "and leaves the NDO more room: the cut is "
            f"{yo['ours']:.1f} % (SD {yo['sd']:.1f} %) at {ro['ours']:+.1f} % rudder. "
            "The paper's numbers are what its literal eq 7 gives; the gap between the "
            "readings is the size of the rudder, not the observer or the sea state.")
    em = claim(main, "the NDO's mean")
    if em:
        out += ["", f"The NDO's error is {em['ours']:.2f} % of the disturbance's mean amplitude "
                f"(SD {em['sd']:.2f} % over the seeds, and the same in both readings: the "
                "observer's lag at `a = 30` sets it, not the rudder), against the paper's "
                "\"approximately 5 %\": "
                + ("within its band." if em["holds"] else
                   "outside its band. The claim does not hold as stated; the error is of the "
                   "paper's size, not its number (the paper reads it off Figure 6; the "
                   "integration does not explain it, docs/paper.md).")]
    cm = claim(main, "ASMC+NDO converges")
    if cm:
        lead = ", ".join(f"{plots.LABELS.get(k, k)} [{lo:.2g}, {hi:.2g}] s"
                         for k, (lo, hi) in cm.get("lead_ci_s", {}).items())
        out += ["", "ASMC+NDO's mean lead in settling time after a 10 deg heading change "
                f"(95 % interval) over {lead}: " +
                ("it converges fastest." if cm["holds"] else
                 "no clear winner: in waves the 2 % band of a 10 deg change (0.5 deg) is "
                 "crossed by the wave-driven heading error, and one law or another settles "
                 "late in some seas.")]
    return out


def _sweep_note(rows) -> str:
    """What the brackets of the sweep tables are: the interval over the report's seeds."""
    seeds = sorted({r["seed"] for r in rows})
    if len(seeds) < 2:
        return (f"Each row is one sea realisation (seed {seeds[0]}): the brackets repeat the "
                f"value, no interval (run with --report-seeds 2 or more for one).")
    return (f"Each cell of the sweep tables below is the mean over {len(seeds)} sea "
            f"realisations (seeds {seeds[0]} to {seeds[-1]}, `--report-seeds`), and the "
            f"brackets its {len(seeds)}-seed 95 % interval (mean +- 1.96 standard errors; "
            f"with so few seeds a rough one).")


def _pct(value) -> str:
    """A relative change, %, or "not defined" (NaN: relative to a zero cost, calm water)."""
    return f"{value:.1f}" if np.isfinite(value) else "not defined"


def render_report(document, exp, config) -> str:
    """The ``report.md`` text.

    Parameters
    ----------
    document : dict
        The ``metrics.json`` content (:func:`~coursekeeper.apps.paper.metrics_document`).
    exp : dict
        Tables of :func:`~coursekeeper.apps.report_experiments.run_experiments`.
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).
    """
    sim = config["simulation"]
    lines = ["# Reproduction report: Section IV", "",
             f"Scenario: {document['vessel']['name']} at {document['vessel']['speed_kn']:.1f} kn, "
             f"{document['sea']['spectrum'].upper()} sea Hs {document['sea']['hs_m']} m, "
             f"T {document['sea']['period_s']} s, {document['sea']['components']} components, "
             f"encounter angle {document['sea']['heading_deg']:.0f} deg, seed "
             f"{document['sea']['seed']}, {document['sea']['disturbance']} yaw moment "
             f"(RMS {document['sea']['yaw_moment_rms_n_m']:.3g} N m), rudder limit "
             f"{config['actuator']['max_angle_deg']} deg, {sim['duration_s']} s at dt "
             f"{sim['dt_s']} s ({sim['integrator']}), rudder arm "
             f"{document['vessel']['rudder_arm_m']:.2f} m. Gains are read in degree units "
             "(the gain-units section below shows both readings and says why).", "",
             ""]
    lines += claims_lines(document)
    lines += real_gear_lines(document)
    lines += ["", "## Why the numbers differ, shown by experiment", "",
              "The paper's Table 1 lost its numbers, its hull section table is not public, "
              "and its sea realisation (phases) is unknown, so each claim is judged over seeds "
              "against a band (above). The experiments below, in the main reading of the "
              "rudder arm, show what the size of the NDO's benefit depends on.", "",
              "### Sea state", "",
              _sweep_note(exp["hs"]), "",
              "![NDO benefit against Hs](ndo_vs_hs.png)", "",
              "| Hs [m] | yaw-cost reduction [%] | rudder-cost change [%] | ASMC on stops | "
              "NDO error |", "|---|---|---|---|---|"]
    for hs, yaw, rud in zip(*summarise(exp["hs"], "hs_m", "yaw_reduction_pct"),
                            summarise(exp["hs"], "hs_m", "rudder_change_pct")[1], strict=True):
        sat = np.mean([r["saturated_asmc"] for r in exp["hs"] if r["hs_m"] == hs])
        err = np.mean([r["ndo_error_fraction"] for r in exp["hs"] if r["hs_m"] == hs])
        lines.append(f"| {hs} | {yaw[0]:.1f} [{yaw[1]:.1f}, {yaw[2]:.1f}] | {rud[0]:.1f} "
                     f"[{rud[1]:.1f}, {rud[2]:.1f}] | {100 * sat:.1f} % | {100 * err:.1f} % |")
    lines += ["", "### Rudder saturation (Hs 6 m)", "",
              "![NDO benefit against rudder limit](ndo_vs_rudder_limit.png)", "",
              "| rudder limit [deg] | yaw-cost reduction [%] | rudder-cost change [%] | "
              "ASMC+NDO on stops |", "|---|---|---|---|"]
    for lim, yaw, rud in zip(*summarise(exp["limit"], "max_angle_deg", "yaw_reduction_pct"),
                             summarise(exp["limit"], "max_angle_deg", "rudder_change_pct")[1],
                             strict=True):
        sat = np.mean([r["saturated_asmc_ndo"] for r in exp["limit"]
                       if r["max_angle_deg"] == lim])
        lines.append(f"| {lim} | {yaw[0]:.1f} [{yaw[1]:.1f}, {yaw[2]:.1f}] | {rud[0]:.1f} "
                     f"[{rud[1]:.1f}, {rud[2]:.1f}] | {100 * sat:.1f} % |")
    lines += ["", "When the rudder spends time on its stops, the NDO's extra demand cannot be "
              "met and its benefit falls; in moderate seas the rudder has authority to spare "
              "and the NDO removes most of the wave-induced yaw.", "",
              "### The printed equations (strip theory)", "",
              f"Eq 10 as printed (without the square) gives 4 sqrt(m0) = "
              f"{exp['hs_from_m0_printed_m']:.3g} m for Hs = {document['sea']['hs_m']} m.", "",
              "| variant | yaw moment RMS [N m] | ASMC psi RMS [deg] | ASMC+NDO psi RMS [deg] "
              "| yaw-cost reduction [%] |", "|---|---|---|---|---|"]
    for r in exp["printed"]:
        lines.append(f"| {r['variant']} | {r['yaw_moment_rms_n_m']:.3g} | "
                     f"{r['psi_rms_asmc_deg']:.3g} | {r['psi_rms_asmc_ndo_deg']:.3g} | "
                     f"{_pct(r['yaw_reduction_pct'])} |")
    lines += _units_lines(exp["units"])
    lines += _source_lines(exp, document)
    return "\n".join(lines)


__all__ = ["claims_lines", "format_ours", "holds_text", "render_report"]
