"""The reproduction report's experiments: one small seeded study for each gap.

Each from the same configuration (:func:`run_experiments` runs them all):

* the NDO's benefit (yaw-cost reduction, rudder-cost change) against significant
  wave height, over several seeds, and against the rudder limit (saturation)
  (:func:`sweep`, :func:`summarise`);
* what the printed (uncorrected) eqs 10, 13 and 14 would give
  (:func:`printed_equation_loads`);
* the gains read in degree and in radian units
  (:func:`~coursekeeper.apps.gain_units.gain_units_experiment`);
* every Section IV claim under each wave-load source (:func:`source_claims`: the
  VERES RAO of the headline, strip theory with eq 14 corrected and as printed, BEM);
* the three sources' yaw moments compared (:mod:`coursekeeper.apps.wave_sources`).

:func:`experiment_figures` draws their figures; :mod:`coursekeeper.apps.report` writes
them up.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from coursekeeper.apps import plots
from coursekeeper.apps.config import merge
from coursekeeper.apps.gain_units import gain_units_experiment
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
    from coursekeeper.apps.claims import pct_change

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
    (:func:`~coursekeeper.apps.scenario_runs.seed_study`), and judges the claims over them as
    the headline does (:func:`~coursekeeper.apps.claims.claims_over_seeds`). A variant the
    configuration cannot run (the naval vessel's tables for another ship) is reported
    with its reason instead.

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).
    seeds : sequence of int, optional
        Sea seeds (at least two); default the
        :data:`~coursekeeper.apps.claims.CLAIM_SEEDS` seeds from the configured one.

    Returns
    -------
    dict of str to dict
        Per variant key: ``label``, ``source``, ``yaw_moment_rms_n_m`` (of the first
        seed's sea), ``claims`` and ``saturated_fraction`` (per controller, the mean
        over the seeds); or ``label`` and ``unavailable``.
    """
    from coursekeeper.apps.claims import CLAIM_SEEDS, claims_over_seeds
    from coursekeeper.apps.config import ConfigError
    from coursekeeper.apps.scenario_runs import seed_study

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


__all__ = ["SOURCES_FIGURE", "SOURCE_VARIANTS", "experiment_figures", "printed_equation_loads",
           "run_experiments", "source_claims", "summarise", "sweep"]
