"""The reproduction report: the paper's claims beside ours, and experiments for each gap.

Experiments (each one small and seeded, all from the same configuration):

* the NDO's benefit (yaw-cost reduction, rudder-cost change) against significant
  wave height, over several seeds, and against the rudder limit (saturation);
* what the printed (uncorrected) eqs 10, 13 and 14 would give;
* the gains read in degree and in radian units: adaptive gain against its bounds,
  time in the boundary layer, saturation, 10 and 45 deg heading changes, and the
  reasoning that keeps the degree reading (:func:`units_text`);
* every Section IV claim under each wave-load source (:func:`source_claims`: the
  VERES RAO of the headline, strip theory with eq 14 corrected and as printed, BEM);
* the three sources' yaw moments compared (:mod:`coursekeeper.apps.wave_sources`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from coursekeeper.apps import plots
from coursekeeper.apps.config import merge
from coursekeeper.apps.scenario import build_scenario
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
    from coursekeeper.apps.paper import pct_change

    # NaN where ASMC's cost is 0 (calm water, Hs 0): the relative change is not defined
    yaw = -pct_change(out["asmc_ndo"]["yaw_cost"], out["asmc"]["yaw_cost"])
    rudder = pct_change(out["asmc_ndo"]["rudder_cost"], out["asmc"]["rudder_cost"])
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

    All are strip-theory moments (``"corrected (strip)"`` is eq 14 as corrected), whatever
    ``sea.disturbance`` says; returns the strip scenario and the loads by label.

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).
    """
    sc = build_scenario(merge(config, {"sea": {"disturbance": "strip"}}))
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
    return sc, {"corrected (strip)": sc.load, "eq 10 as printed (no Hs^2)": printed10,
                "eq 13 as printed (no U)": printed13,
                "eq 14 as printed (sin(beta/2))": printed14}


SOURCE_VARIANTS = (
    ("rao", "rao", "VERES RAO (headline)"),
    ("strip", "strip", "strip, corrected eq 14"),
    ("strip_printed", "strip", "strip, eq 14 as printed"),
    ("bem", "bem", "BEM FK + diffraction"),
)
"""The wave-load variants the report judges each claim under: key, source, label."""


def source_claims(config, seeds=None) -> dict:
    """Every Section IV claim under each wave-load variant of :data:`SOURCE_VARIANTS`.

    Each variant runs SMC, ASMC and ASMC+NDO over the configured duration and through a
    10 deg heading change in each of the seeds' seas
    (:func:`~coursekeeper.apps.paper.seed_study`), and judges the claims over them as
    the headline does (:func:`~coursekeeper.apps.paper.claims_over_seeds`). A variant the
    configuration cannot run (the naval vessel's tables for another ship) is reported
    with its reason instead.

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).
    seeds : sequence of int, optional
        Sea seeds (at least two); default the
        :data:`~coursekeeper.apps.paper.CLAIM_SEEDS` seeds from the configured one.

    Returns
    -------
    dict of str to dict
        Per variant key: ``label``, ``source``, ``yaw_moment_rms_n_m`` (of the first
        seed's sea), ``claims`` and ``saturated_fraction`` (per controller, the mean
        over the seeds); or ``label`` and ``unavailable``.
    """
    from coursekeeper.apps.config import ConfigError
    from coursekeeper.apps.paper import CLAIM_SEEDS, claims_over_seeds, seed_study

    first = config["sea"]["seed"]
    seeds = list(range(first, first + CLAIM_SEEDS)) if seeds is None else list(seeds)

    def printed14(cfg):
        return printed_equation_loads(cfg)[1]["eq 14 as printed (sin(beta/2))"]

    out = {}
    for key, source, label in SOURCE_VARIANTS:
        cfg = merge(config, {"sea": {"disturbance": source},
                             "simulation": {"controllers": ["smc", "asmc", "asmc_ndo"]}})
        try:
            study = seed_study(cfg, seeds, load_of=printed14 if key == "strip_printed" else None)
        except ConfigError as exc:
            out[key] = {"label": label, "source": source, "unavailable": "; ".join(exc.problems)}
            continue
        claims = claims_over_seeds(study, resolution=config["simulation"]["output_dt_s"])
        out[key] = {"label": label, "source": source,
                    "yaw_moment_rms_n_m": study["yaw_moment_rms_n_m"][0], "claims": claims,
                    "saturated_fraction": {
                        n: float(np.mean([m["saturated_fraction"] for m in runs]))
                        for n, runs in study["keeping"].items() if n != "smc"}}
    return out


UNITS_CHANGES_DEG = (10.0, 45.0)
"""Heading changes of the gain-units experiment, deg."""


def _first_time(t, mask):
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


def gain_units_experiment(config, changes_deg=UNITS_CHANGES_DEG) -> list:
    """The paper's gains read in degree and in radian units, side by side.

    For SMC, ASMC and ASMC+NDO in each reading: course keeping over the configured
    duration (heading and rudder RMS, time on the stops, time inside the boundary
    layer ``|s| < phi``, and the adaptive gain's start, end, time to ``eta_max`` and
    travel as a fraction of ``[eta_min, eta_max]`` and of its start value), and a
    heading change of each of ``changes_deg`` in the same sea (time on the stops, peak
    rudder, overshoot, settling time).

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).
    changes_deg : sequence of float, optional
        Heading changes, deg.

    Returns
    -------
    list of dict
        One row per reading and controller; gains in rad/s^2.
    """
    rows = []
    for reading in ("deg", "rad"):
        cfg = merge(config, {c: {"gain_units": reading} for c in ("smc", "asmc", "asmc_ndo")})
        sc = build_scenario(merge(cfg, {"simulation": {"controllers": ["smc", "asmc",
                                                                       "asmc_ndo"]}}))
        for name, ap in sc.autopilots.items():
            keep = simulate(sc.plant, ap, load=sc.load, actuator=sc.actuator,
                            duration=sc.duration, dt=sc.dt, output_dt=sc.output_dt)
            m = keep.metrics()
            eta = np.asarray(keep.eta_hat, dtype=float)
            bounds = getattr(ap, "bounds", None)
            low, high = (bounds.low, bounds.high) if bounds is not None else (eta[0], eta[0])
            span = high - low
            row = {"reading": reading, "controller": name, "psi_rms_deg": m["psi_rms_deg"],
                   "rudder_authority_rad_s2": float(abs(sc.plant.a3) * sc.actuator.max_angle),
                   "delta_rms_deg": m["delta_rms_deg"],
                   "saturated_fraction": float(m["saturated_fraction"]),
                   "phi_rad_s": float(ap.phi_rad),
                   "inside_boundary_layer": float(np.mean(np.abs(keep.signals["s"])
                                                          < ap.phi_rad)),
                   "eta_start_rad_s2": float(eta[0]), "eta_final_rad_s2": float(eta[-1]),
                   "eta_min_rad_s2": float(low), "eta_max_rad_s2": float(high),
                   "eta_travel_of_range": float((eta[-1] - eta[0]) / span) if span > 0 else 0.0,
                   "eta_travel_of_start": float(eta[-1] / eta[0] - 1.0),
                   "eta_max_reached_s": (_first_time(keep.t, eta >= high * (1.0 - 1e-9))
                                         if bounds is not None else None),
                   "changes": {}}
            for change in changes_deg:
                duration = min(sc.duration, 120.0 if change <= 10.0 else 240.0)
                turn = simulate(sc.plant, ap, load=sc.load, actuator=sc.actuator,
                                duration=duration, dt=sc.dt, output_dt=sc.output_dt,
                                setpoint=np.deg2rad(change))
                tm = turn.metrics(step_change=np.deg2rad(change))
                settle = tm["settling_time_s"]
                row["changes"][f"{change:g}"] = {
                    "saturated_fraction": float(tm["saturated_fraction"]),
                    "inside_boundary_layer": float(np.mean(np.abs(turn.signals["s"])
                                                           < ap.phi_rad)),
                    "delta_max_deg": float(tm["delta_max_deg"]),
                    "overshoot_pct": float(tm["overshoot_pct"]),
                    "settling_time_s": float(settle) if np.isfinite(settle) else None}
            rows.append(row)
    return rows


def _comparison_json(data):
    """:func:`~coursekeeper.apps.wave_sources.source_comparison` as plain lists (JSON)."""
    return {"sources": list(data["sources"]), "labels": dict(data["labels"]),
            "speed_m_s": float(data["speed_m_s"]), "sea": data["sea"],
            "frequency_rad_s": np.asarray(data["frequency_rad_s"]).tolist(),
            "rao_amplitude": {f"{h:g}": {s: np.asarray(v).tolist() for s, v in per.items()}
                              for h, per in data["rao_amplitude"].items()},
            "headings_deg": np.asarray(data["headings_deg"]).tolist(),
            "yaw_rms": {s: np.asarray(v).tolist() for s, v in data["yaw_rms"].items()},
            "veres_band": np.asarray(data["veres_band"]).tolist()}


def _comparison_arrays(plain):
    """Inverse of :func:`_comparison_json`, for drawing."""
    return {**plain, "frequency_rad_s": np.asarray(plain["frequency_rad_s"]),
            "rao_amplitude": {float(h): {s: np.asarray(v) for s, v in per.items()}
                              for h, per in plain["rao_amplitude"].items()},
            "headings_deg": np.asarray(plain["headings_deg"]),
            "yaw_rms": {s: np.asarray(v) for s, v in plain["yaw_rms"].items()},
            "veres_band": np.asarray(plain["veres_band"])}


def run_experiments(config, *, seeds=(1, 2, 3), hs_values=(1.0, 2.0, 4.0, 6.0, 8.0, 10.0),
                    limits_deg=(10.0, 15.0, 20.0, 35.0), claim_seeds=None, progress=None):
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
    claim_seeds : sequence of int, optional
        Seeds the claims under each wave-load source are judged over
        (:func:`source_claims`; default its own).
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
    exp["units"] = gain_units_experiment(config)
    say("report: each claim under each wave-load source")
    exp["source_claims"] = source_claims(config, claim_seeds)
    say("report: wave-load sources compared")
    from coursekeeper.apps.wave_sources import source_comparison

    exp["wave_sources"] = _comparison_json(source_comparison(config))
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
    def sources_figure(folder):
        from coursekeeper.apps.wave_sources import draw

        draw(folder, _comparison_arrays(exp["wave_sources"]), name=SOURCES_FIGURE)

    return [hs_figure] + ([sources_figure] if "wave_sources" in exp else [])


SOURCES_FIGURE = "wave_load_sources.png"
"""File name of the wave-load source comparison figure in the ``paper`` output."""


def format_ours(claim, unit: bool = True) -> str:
    """A claim's measured value as printed: rounded to what it means, with its unit.

    Numbers get three significant digits; a settling-time comparison lists each
    autopilot's time to 0.1 s (the output sample of the paper's runs) beside the verdict.

    Parameters
    ----------
    claim : dict
        One claim of :func:`~coursekeeper.apps.paper.evaluate_claims`.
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


def _ms(x):
    return "-" if x is None else f"{x:.3g}"


def _units_lines(rows):
    """The gain-units section of ``report.md``."""
    lines = ["", "### Gain units", "",
             "The paper does not state the units of its gains. Both readings of the same "
             "numbers, in the headline sea (gains in rad/s^2, boundary layer phi in rad/s):",
             "", "| controller | read as | phi [rad/s] | time inside the boundary layer | "
             "psi RMS [deg] | rudder RMS [deg] | on stops | eta_hat start -> end [rad/s^2] "
             "| bounds [rad/s^2] | eta_max reached at | travel / start | travel / range |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for u in rows:
        reached = u["eta_max_reached_s"]
        reached = "-" if reached is None else f"{reached:.0f} s"
        lines.append(
            f"| {plots.LABELS.get(u['controller'], u['controller'])} | {u['reading']} | "
            f"{u['phi_rad_s']:.3g} | {100 * u['inside_boundary_layer']:.1f} % | "
            f"{u['psi_rms_deg']:.3g} | {u['delta_rms_deg']:.3g} | "
            f"{100 * u['saturated_fraction']:.2f} % | {u['eta_start_rad_s2']:.3g} -> "
            f"{u['eta_final_rad_s2']:.3g} | [{u['eta_min_rad_s2']:.3g}, "
            f"{u['eta_max_rad_s2']:.3g}] | {reached} | {100 * u['eta_travel_of_start']:.0f} % "
            f"| {100 * u['eta_travel_of_range']:.0f} % |")
    changes = list(rows[0]["changes"]) if rows else []
    lines += ["", "Heading changes in the same sea (time inside the boundary layer, on stops, "
              "peak rudder, overshoot, settling time to 2 % of the change; in waves the "
              "settling time mostly measures when the wave-driven heading error stays inside "
              "that band):", "",
              "| controller | read as | " + " | ".join(f"{c} deg change" for c in changes) + " |",
              "|---|---|" + "---|" * len(changes)]
    for u in rows:
        cells = [f"{100 * c['inside_boundary_layer']:.0f} % in layer, "
                 f"{100 * c['saturated_fraction']:.1f} % on stops, {c['delta_max_deg']:.0f} deg, "
                 f"{c['overshoot_pct']:.1f} %, {_ms(c['settling_time_s'])} s"
                 for c in u["changes"].values()]
        lines.append(f"| {plots.LABELS.get(u['controller'], u['controller'])} | {u['reading']} | "
                     + " | ".join(cells) + " |")
    lines += ["", *units_text(rows)]
    return lines


def units_text(rows) -> list:
    """The gain-units reasoning and decision of ``report.md``, with the measured numbers.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`gain_units_experiment`.
    """
    by = {(u["reading"], u["controller"]): u for u in rows}
    need = [(r, c) for r in ("deg", "rad") for c in ("smc", "asmc", "asmc_ndo")]
    if any(k not in by for k in need):
        return []

    def reached(u):
        t = u["eta_max_reached_s"]
        return "never reaches eta_max" if t is None else f"reaches eta_max at {t:.0f} s"

    def turn(u, change):
        c = u["changes"].get(change)
        return "n/a" if c is None else (f"{100 * c['inside_boundary_layer']:.0f} % of the time "
                                        f"inside the layer, {100 * c['saturated_fraction']:.1f} "
                                        f"% on the stops")

    big = max(by[need[0]]["changes"], key=float, default=None)
    auth = rows[0].get("rudder_authority_rad_s2", float("nan"))  # |a3| delta_max
    auth_deg = f"{np.rad2deg(auth):.2g} deg/s^2"
    da, dn, ra, rn = (by["deg", "asmc"], by["deg", "asmc_ndo"], by["rad", "asmc"],
                      by["rad", "asmc_ndo"])
    return [
        "`phi` scales with `eta`: inside the boundary layer (`|s| < phi`, where course keeping "
        "in waves spends its time, "
        f"{100 * min(u['inside_boundary_layer'] for u in rows):.0f} % or more here) the law is "
        "linear with gain `eta/phi`, the same number in both readings, so the reading does not "
        "decide whether the rudder saturates: the wave moment does (ASMC+NDO on its stops "
        f"{100 * dn['saturated_fraction']:.1f} % of the time in degrees, "
        f"{100 * rn['saturated_fraction']:.1f} % in radians). The bounds `[1, 10] rad/s^2` "
        f"lying {1.0 / auth:.0f} to {10.0 / auth:.0f} times beyond the rudder's authority "
        f"(|a3| x the rudder limit, {auth_deg}) do not make the "
        "radian reading saturate, because inside the layer `eta` only sets a slope.",
        "",
        "The readings differ in two ways. (1) The adaptation: `eta_hat' = |s|/alpha` is in "
        "rad/s^2 per s whatever the reading, so against `eta_hat(0)` and bounds 57 times "
        "smaller the degree-read gain moves 57 times more relative to its value. Degrees: "
        f"ASMC {reached(da)}, ASMC+NDO {reached(dn)} (it travels "
        f"{100 * da['eta_travel_of_range']:.0f} % and {100 * dn['eta_travel_of_range']:.0f} % "
        f"of `[eta_min, eta_max]`). Radians: ASMC {reached(ra)}, ASMC+NDO {reached(rn)} "
        f"({100 * ra['eta_travel_of_range']:.0f} % and {100 * rn['eta_travel_of_range']:.0f} % "
        "of the range). (2) Outside the boundary layer: `phi = 1 deg/s` is of the size of the "
        "yaw rates of a heading change, `phi = 1 rad/s = 57 deg/s` is beyond any the ship "
        f"reaches. In a {big} deg heading change SMC spends "
        f"{turn(by['deg', 'smc'], big)} in degrees and {turn(by['rad', 'smc'], big)} in "
        "radians: in degrees the switching term saturates at `eta`, a yaw-acceleration demand "
        "of the size of the rudder's authority, and the rudder stays off its stops; in radians "
        "the law never leaves its linear range and its demand grows with the heading error. "
        "(ASMC and ASMC+NDO, whose gains grow fast while `|s|` is large, reach the stops in "
        f"both readings: {turn(da, big)} for ASMC in degrees, {turn(ra, big)} in radians.)",
        "",
        "We keep the **degree reading** (`gain_units = \"deg\"`, the default), for the "
        "dynamics: it is the reading in which the paper's design is what the paper says it "
        "is, a sliding mode with a thin boundary layer that large heading changes leave "
        "(the reaching condition `s s' <= -eta |s|` then asks for 1 to 10 deg/s^2, which the "
        f"rudder's {auth_deg} brackets, while 1 to 10 rad/s^2 no rudder can give), and an "
        "adaptive gain that adapts within the run (Fig. 5(b) plots `eta_hat` moving), with "
        "ASMC+NDO's gain staying below ASMC's until it too reaches `eta_max`. In the radian "
        "reading the sliding mode is never entered, so SMC and ASMC are linear controllers "
        "with a fixed (SMC) or slowly drifting (ASMC) slope; what it has for it is that "
        f"ASMC+NDO's final gain ({rn['eta_final_rad_s2']:.3g} rad/s^2) ends below ASMC's "
        f"({ra['eta_final_rad_s2']:.3g}), where in degrees both end on `eta_max`.",
    ]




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


def real_gear_lines(document) -> list:
    """The report's section on the laws on a real steering gear (empty without one).

    Parameters
    ----------
    document : dict
        The ``metrics.json`` content; its ``real_gear`` entry
        (:func:`~coursekeeper.apps.paper.real_gear_runs`), if any.
    """
    gear = document.get("real_gear")
    if not gear:
        return []
    rate = gear["max_rate_deg_s"]
    lines = ["", "## On a real steering gear", "",
             f"The paper's rudder is ideal. On a gear turning at {rate:g} deg/s (the SOLAS "
             "minimum for a main steering gear), the same sea and seed, the paper's settings "
             "and the settings fitted to the gear by the balance condition "
             "(docs/steering_gear.md): heading RMS in deg, rudder RMS in deg, and whether "
             "the rudder order swings hard over to hard over (a limit cycle).", "",
             "| law | paper's settings | limit cycle | fitted to the gear | limit cycle |",
             "|---|---|---|---|---|"]
    for name, fitted in gear["fitted"].items():
        paper = gear["paper_settings"][name]
        cells = []
        for m in (paper, fitted):
            cells += [f"{m['psi_rms_deg']:.3f} ({m['delta_rms_deg']:.1f})",
                      "yes" if m["limit_cycle"] else "no"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return lines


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


__all__ = ["SOURCES_FIGURE", "SOURCE_VARIANTS", "UNITS_CHANGES_DEG", "claims_lines",
           "experiment_figures", "format_ours", "holds_text",
           "gain_units_experiment", "printed_equation_loads", "real_gear_lines",
           "render_report", "run_experiments",
           "source_claims", "summarise", "sweep", "units_text"]
