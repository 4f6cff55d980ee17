"""The reproduction report: the paper's claims beside ours, and experiments for each gap.

Experiments (each one small and seeded, all from the same configuration):

* the NDO's benefit (yaw-cost reduction, rudder-cost change) against significant
  wave height, over several seeds, and against the rudder limit (saturation);
* what the printed (uncorrected) eqs 10, 13 and 14 would give;
* what reading the gains as radian based would do to the rudder;
* the two disturbance sources (strip theory, VERES RAO) side by side.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from coursekeeper.apps import plots
from coursekeeper.apps.config import build_scenario, merge
from coursekeeper.engine.simulate import simulate
from coursekeeper.waves.sea import encounter_frequency, wave_number
from coursekeeper.waves.strip import printed_strip_yaw_coefficients
from coursekeeper.waves.wave_load import WaveLoad


def _pair(config, load=None):
    """ASMC and ASMC+NDO metrics in one configuration (optionally another load)."""
    sc = build_scenario(merge(config, {"simulation": {"controllers": ["asmc", "asmc_ndo"]}}))
    load = sc.load if load is None else load
    out = {}
    for name, ap in sc.autopilots.items():
        res = simulate(sc.plant, ap, load=load, actuator=sc.actuator, duration=sc.duration,
                       dt=sc.dt, output_dt=sc.output_dt)
        out[name] = res.metrics()
    yaw = -100.0 * (out["asmc_ndo"]["yaw_cost"] / out["asmc"]["yaw_cost"] - 1.0)
    rudder = 100.0 * (out["asmc_ndo"]["rudder_cost"] / out["asmc"]["rudder_cost"] - 1.0)
    return {"yaw_reduction_pct": yaw, "rudder_change_pct": rudder,
            "saturated_asmc": out["asmc"]["saturated_fraction"],
            "saturated_asmc_ndo": out["asmc_ndo"]["saturated_fraction"],
            "psi_rms_asmc_deg": out["asmc"]["psi_rms_deg"],
            "psi_rms_asmc_ndo_deg": out["asmc_ndo"]["psi_rms_deg"],
            "ndo_error_fraction": out["asmc_ndo"].get("ndo_error_fraction", float("nan"))}


def _stats(values):
    v = np.asarray(values, dtype=float)
    half = 1.96 * v.std(ddof=1) / np.sqrt(v.size) if v.size > 1 else 0.0
    return float(v.mean()), float(v.mean() - half), float(v.mean() + half)


def sweep(config, section, key, values, seeds):
    """ASMC vs ASMC+NDO over ``values`` of ``section.key`` and ``seeds``.

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).
    section, key : str
        Configuration entry swept (e.g. ``"sea"``, ``"hs_m"``).
    values : sequence
        Its values, in the configuration's units.
    seeds : sequence of int
        Sea seeds run at each value.

    Returns
    -------
    list of dict
        One row per value and seed, with both controllers' metrics.
    """
    rows = []
    for value in values:
        for seed in seeds:
            overrides = {"sea": {"seed": seed}}
            overrides.setdefault(section, {})[key] = value
            cfg = merge(config, overrides)
            rows.append({key: value, "seed": seed, **_pair(cfg)})
    return rows


def summarise(rows, key, field):
    """Mean and 95 % interval of ``field`` per value of ``key``.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`sweep`.
    key : str
        Swept key, grouping the rows.
    field : str
        Metric summarised.
    """
    values = sorted({r[key] for r in rows})
    stats = [_stats([r[field] for r in rows if r[key] == v]) for v in values]
    return values, stats


def printed_equation_loads(config):
    """Yaw-moment loads with each printed (uncorrected) equation, for comparison.

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).
    """
    sc = build_scenario(config)
    comp, sea, u = sc.components, sc.sea, sc.vessel.speed
    from coursekeeper.ship.hull import naval_vessel_sections
    from coursekeeper.waves.strip import strip_wave_load

    hull = naval_vessel_sections()
    k = wave_number(comp.omega)
    d1, d2 = printed_strip_yaw_coefficients(k, sea.heading, hull, rho=sc.vessel.rho)
    printed14 = WaveLoad(encounter_frequency(comp.omega, u, sea.heading),
                         d1 * comp.amplitude, d2 * comp.amplitude, comp.phase)
    # eq 10 without the square: S scales with Hs instead of Hs^2
    comp10 = dataclasses.replace(comp, amplitude=comp.amplitude / np.sqrt(max(sea.hs, 1e-12)))
    printed10 = strip_wave_load(comp10, sea.heading, u, hull, rho=sc.vessel.rho)
    # eq 13 without U: the encounter frequency of a ship at 1 m/s
    printed13 = strip_wave_load(comp, sea.heading, 1.0, hull, rho=sc.vessel.rho)
    return sc, {"corrected": sc.load, "eq 10 as printed (no Hs^2)": printed10,
                "eq 13 as printed (no U)": printed13,
                "eq 14 as printed (sin(beta/2))": printed14}


def run_experiments(config, *, seeds=(1, 2, 3), hs_values=(1.0, 2.0, 4.0, 6.0, 8.0, 10.0),
                    limits_deg=(10.0, 15.0, 20.0, 35.0), progress=None):
    """Run every report experiment; returns a dict of tables.

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).
    seeds : sequence of int, optional
        Sea seeds per point of each sweep.
    hs_values : sequence of float, optional
        Significant wave heights of the NDO-benefit sweep, m.
    limits_deg : sequence of float, optional
        Rudder limits of the rudder-limit sweep, deg (configuration edge).
    progress : callable, optional
        Called with one line of text per step; None: silent.
    """
    say = progress or (lambda msg: None)
    exp = {}
    say("report: NDO benefit against wave height")
    exp["hs"] = sweep(config, "sea", "hs_m", hs_values, seeds)
    say("report: NDO benefit against rudder limit (Hs 6 m)")
    heavy = merge(config, {"sea": {"hs_m": 6.0}})
    exp["limit"] = sweep(heavy, "actuator", "max_angle_deg", limits_deg, seeds)
    say("report: printed equations")
    sc, loads = printed_equation_loads(config)
    exp["printed"] = []
    for label, load in loads.items():
        row = {"variant": label, "yaw_moment_rms_n_m": float(np.sqrt(load.variance))}
        row.update(_pair(config, load))
        exp["printed"].append(row)
    exp["hs_from_m0_printed_m"] = float(np.sqrt(sc.sea.hs))  # 4 sqrt(Hs/16)
    say("report: gain units")
    exp["units"] = []
    for reading in ("deg", "rad"):
        cfg = merge(config, {c: {"gain_units": reading} for c in ("smc", "asmc", "asmc_ndo")})
        sc = build_scenario(merge(cfg, {"simulation": {"controllers": ["smc", "asmc",
                                                                       "asmc_ndo"]}}))
        for name, ap in sc.autopilots.items():
            keep = simulate(sc.plant, ap, load=sc.load, actuator=sc.actuator,
                            duration=sc.duration, dt=sc.dt, output_dt=sc.output_dt)
            turn = simulate(sc.plant, ap, load=sc.load, actuator=sc.actuator,
                            duration=min(sc.duration, 120.0), dt=sc.dt, output_dt=sc.output_dt,
                            setpoint=np.deg2rad(10.0))
            m = keep.metrics()
            exp["units"].append({
                "reading": reading, "controller": name, "psi_rms_deg": m["psi_rms_deg"],
                "delta_rms_deg": m["delta_rms_deg"],
                "eta_final_deg_s2": float(np.rad2deg(keep.eta_hat[-1])),
                "turn_saturated_fraction": turn.metrics()["saturated_fraction"]})
    say("report: disturbance sources")
    exp["sources"] = {}
    for source in ("strip", "rao"):
        cfg = merge(config, {"sea": {"disturbance": source}})
        s = build_scenario(cfg)
        exp["sources"][source] = {"yaw_moment_rms_n_m": float(np.sqrt(s.load.variance)),
                                  **_pair(cfg)}
    return exp


def experiment_figures(exp):
    """Callables that draw the report's figures into a folder.

    Parameters
    ----------
    exp : dict
        Tables of :func:`run_experiments`.
    """
    def hs_figure(folder):
        for key, name, label in (("hs", "ndo_vs_hs.png", "significant wave height Hs [m]"),
                                 ("limit", "ndo_vs_rudder_limit.png", "rudder limit [deg]")):
            xkey = "hs_m" if key == "hs" else "max_angle_deg"
            x, yaw = summarise(exp[key], xkey, "yaw_reduction_pct")
            _, rud = summarise(exp[key], xkey, "rudder_change_pct")
            series = [("yaw-cost reduction", *map(list, zip(*yaw, strict=True))),
                      ("rudder-cost change", *map(list, zip(*rud, strict=True)))]
            plots.figure_sweep(x, series, folder / name, label,
                               f"NDO benefit over ASMC ({len(set(r['seed'] for r in exp[key]))}"
                               " seeds, 95 % interval)")
    return [hs_figure]


def _fmt(x, nd=3):
    return f"{x:.{nd}g}" if isinstance(x, float) else str(x)


def render_report(document, exp, config) -> str:
    """The ``report.md`` text.

    Parameters
    ----------
    document : dict
        The ``metrics.json`` content (:func:`~coursekeeper.apps.paper.metrics_document`).
    exp : dict
        Tables of :func:`run_experiments`.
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
             f"{sim['dt_s']} s ({sim['integrator']}). Gains are read in degree units "
             "(docs/physics.md explains why).", "",
             "## The claims", "", "| claim | paper | ours | test | holds |",
             "|---|---|---|---|---|"]
    for c in document["claims"]:
        ours = _fmt(c["ours"]) if not isinstance(c["ours"], str) else c["ours"]
        lines.append(f"| {c['claim']} | {c['paper']} | {ours} {c['unit']} | {c['criterion']} | "
                     f"{'yes' if c['holds'] else 'no'} |")
    lines += ["", "## Why the numbers differ, shown by experiment", "",
              "The paper's Table 1 lost its numbers, its hull section table is not public, "
              "and its sea realisation (phases) is unknown, so only the claims' substance can "
              "be compared. The experiments below show what the size of the NDO's benefit "
              "depends on.", "",
              "### Sea state", "",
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
              "### The printed equations", "",
              f"Eq 10 as printed (without the square) gives 4 sqrt(m0) = "
              f"{exp['hs_from_m0_printed_m']:.3g} m for Hs = {document['sea']['hs_m']} m.", "",
              "| variant | yaw moment RMS [N m] | ASMC psi RMS [deg] | ASMC+NDO psi RMS [deg] "
              "| yaw-cost reduction [%] |", "|---|---|---|---|---|"]
    for r in exp["printed"]:
        lines.append(f"| {r['variant']} | {r['yaw_moment_rms_n_m']:.3g} | "
                     f"{r['psi_rms_asmc_deg']:.3g} | {r['psi_rms_asmc_ndo_deg']:.3g} | "
                     f"{r['yaw_reduction_pct']:.1f} |")
    lines += ["", "### Gain units", "",
              "| controller | gains read as | psi RMS [deg] | rudder RMS [deg] | final eta_hat "
              "[deg/s^2] | on stops in a 10 deg turn |", "|---|---|---|---|---|---|"]
    for u in exp["units"]:
        lines.append(f"| {plots.LABELS.get(u['controller'], u['controller'])} | {u['reading']} | "
                     f"{u['psi_rms_deg']:.3g} | {u['delta_rms_deg']:.3g} | "
                     f"{u['eta_final_deg_s2']:.4g} | {100 * u['turn_saturated_fraction']:.2f} % |")
    lines += ["", "Inside the boundary layer the switching term is linear with gain eta/phi, the "
              "same number in both readings, so SMC hardly tells them apart. The adaptive "
              "controllers do: eta_hat grows by |s|/alpha in rad/s^2 whatever the reading, so "
              "relative to a gain of 2.5 deg/s^2 it grows 57 times faster than relative to "
              "2.5 rad/s^2, and in the degree reading ASMC reaches its bound eta_max. The "
              "degree reading is the physical one: the rudder's authority is 2.7 deg/s^2, "
              "which the bounds [1, 10] deg/s^2 bracket, while [1, 10] rad/s^2 lies 21 to 210 "
              "times beyond anything the rudder can give.",
              "", "### Disturbance sources", "",
              "| source | yaw moment RMS [N m] | ASMC psi RMS [deg] | ASMC+NDO psi RMS [deg] | "
              "yaw-cost reduction [%] | rudder-cost change [%] |", "|---|---|---|---|---|---|"]
    for name, r in exp["sources"].items():
        lines.append(f"| {name} | {r['yaw_moment_rms_n_m']:.3g} | {r['psi_rms_asmc_deg']:.3g} | "
                     f"{r['psi_rms_asmc_ndo_deg']:.3g} | {r['yaw_reduction_pct']:.1f} | "
                     f"{r['rudder_change_pct']:.1f} |")
    lines += ["", "The strip-theory moment is Froude-Krylov only (no diffraction or radiation) "
              "on a parametric stand-in hull; the VERES RAO includes diffraction, which is why it "
              "is about twice as large.", ""]
    return "\n".join(lines)


__all__ = ["experiment_figures", "printed_equation_loads", "render_report", "run_experiments",
           "summarise", "sweep"]
