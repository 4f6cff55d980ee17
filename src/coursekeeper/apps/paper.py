"""The paper's Section IV as one function, with every output file it promises.

:func:`run_paper` simulates each configured autopilot in the configured sea, in two
readings of the rudder's lever arm (:func:`arm_readings`: the paper's eq 7 literally,
``LCG`` = 20.41 m, as the main result; the arm about the body origin, 23.79 m, beside
it), with the VERES table's moments as tabulated (:func:`paper_reading`: as MSS and the
paper used it; the library moves them from the CG), runs every law over several sea
realisations with the batch engine
(:func:`seed_study`) and judges each of Section IV's claims over those seeds
(:func:`claims_over_seeds`). :func:`write_paper_outputs` writes Figures 3-6, Table 1,
``metrics.json``, ``timeseries.csv``, ``config.toml`` and ``report.md``. The output
folder appears whole or not at all, and never replaces what the program did not write
(:mod:`coursekeeper.apps.output_folder`).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np

from coursekeeper.apps import plots
from coursekeeper.apps.config import disturbance_source, dumps_config, merge, rao_reference
from coursekeeper.apps.output_folder import OutputFolder
from coursekeeper.apps.scenario import Scenario, build_scenario
from coursekeeper.engine.simulate import simulate
from coursekeeper.ship.actuator import SOLAS_MIN_RATE
from coursekeeper.units import m_s_to_knots
from coursekeeper.validation import InputError

PAPER_CLAIMS = {
    "ndo_yaw_reduction_pct": 50.1,
    "ndo_rudder_increase_pct": 3.0,
    "ndo_error_fraction": 0.05,
}
"""Section IV's quantitative claims about ASMC+NDO against ASMC."""

METRIC_COLUMNS = ("yaw_cost", "rudder_cost", "psi_rms_deg", "psi_max_deg", "delta_rms_deg",
                  "delta_max_deg", "saturated_fraction", "rudder_travel_deg",
                  "ndo_error_fraction")


def run_scenario(scenario: Scenario, *, progress=None) -> dict:
    """Simulate every autopilot of ``scenario``; returns ``{name: SimulationResult}``.

    With ``simulation.plant = "4dof"`` the autopilots (designed on eq 9) steer the
    surge-sway-roll-yaw truth model (:func:`coursekeeper.engine.truth_loop.simulate_truth`) in
    the sway, roll and yaw wave forces of the configured table (RAO or BEM) for the
    same sea realisation (``scenario.truth_loads``); the results then also carry
    ``u``, ``v``, ``p`` and ``phi``.

    Parameters
    ----------
    scenario : Scenario
        Sea, plant and autopilots (:func:`~coursekeeper.apps.config.build_scenario`).
    progress : callable, optional
        Called with one line of text per run (progress messages); None: silent.
    """
    truth, loads = scenario.truth, scenario.truth_loads
    turning = scenario.turning  # sea.follow_heading: the loads of each instant's heading
    if turning is not None:
        loads = turning
    results = {}
    for i, (name, autopilot) in enumerate(scenario.autopilots.items(), 1):
        t0 = time.perf_counter()
        if truth is not None:
            from coursekeeper.engine.truth_loop import simulate_truth

            results[name] = simulate_truth(
                truth, autopilot, loads=loads, actuator=scenario.actuator,
                duration=scenario.duration, dt=scenario.dt, output_dt=scenario.output_dt,
                psi0=scenario.psi0, setpoint=scenario.setpoint)
        else:
            results[name] = simulate(
                scenario.plant, autopilot, load=scenario.load if turning is None else turning,
                actuator=scenario.actuator, duration=scenario.duration, dt=scenario.dt,
                output_dt=scenario.output_dt, integrator=scenario.integrator,
                psi0=scenario.psi0, setpoint=scenario.setpoint,
            )
        if progress:
            progress(f"[{i}/{len(scenario.autopilots)}] {name}: "
                     f"{time.perf_counter() - t0:.2f} s")
    return results


def controller_metrics(results: dict) -> dict:
    """Metrics of each run, fit for ``metrics.json``.

    Parameters
    ----------
    results : dict of str to SimulationResult
        The runs, by controller name.

    Returns
    -------
    dict of str to dict
        Per controller, every metric (computed at the integration rate) as a float,
        or ``None`` where undefined with the reason under ``"undefined"``
        (:func:`coursekeeper.engine.metrics.document_metrics`).
    """
    from coursekeeper.engine.metrics import document_metrics

    return {name: document_metrics(res.metrics()) for name, res in results.items()}


def pct_change(new: float, old: float) -> float:
    """Relative change from ``old`` to ``new``, %: ``100 (new - old) / old``.

    Parameters
    ----------
    new, old : float
        The two values, of one unit.

    Returns
    -------
    float
        The change, %; NaN when ``old`` is 0 (undefined: a calm sea's zero cost).
    """
    return 100.0 * (new - old) / old if old != 0 else float("nan")


CLEAR_MARGIN_PCT = 10.0
"""A "fastest" claim needs a lead of at least this share of the runner-up's time, %."""


def clear_winner(times: dict, resolution: float = 0.0,
                 margin_pct: float = CLEAR_MARGIN_PCT) -> tuple:
    """The entry of ``times`` smallest by a clear margin, or None if there is none.

    The smallest time wins when the runner-up's is larger by more than the margin
    ``max(margin_pct / 100 * runner-up, resolution)``: a lead of one output sample, or
    of a few per cent, decides nothing. Entries of None (never settled) lose to any
    number; a single number wins alone.

    Parameters
    ----------
    times : dict of str to float or None
        Times to compare, s (None: never reached).
    resolution : float, optional
        Smallest time difference that means anything, s (the output sample interval).
    margin_pct : float, optional
        Relative margin, % of the runner-up's time.

    Returns
    -------
    winner : str or None
        The clear winner's key; None if no entry leads by the margin (or none settled).
    margin : float
        The margin the lead had to exceed, s (0 without a runner-up).
    """
    ranked = sorted((float(v), k) for k, v in times.items() if v is not None)
    if not ranked:
        return None, 0.0
    if len(ranked) == 1:
        return ranked[0][1], 0.0
    (best, key), (second, _) = ranked[0], ranked[1]
    margin = max(margin_pct / 100.0 * second, float(resolution))
    return (key if second - best > margin else None), margin


def evaluate_claims(metrics: dict, convergence: dict | None = None, *,
                    resolution: float = 0.0) -> list:
    """Section IV's claims side by side with ours for one run, each with its test.

    One run has no seed interval, so a number of :data:`SEED_CLAIMS` holds only within
    its tolerance of the paper's (a strict point check; :func:`claims_over_seeds`
    judges the claims over seeds, as ``coursekeeper paper`` does); the rudder holds on
    its stops some of the time (``ours`` is the larger of ASMC's and ASMC+NDO's time on
    the stops, %); ASMC+NDO settles first after a heading change, ahead of the next by
    a clear margin (:func:`clear_winner`; else ``ours`` is ``"no clear winner"``).

    Parameters
    ----------
    metrics : dict of str to dict
        Per-controller metrics (:func:`controller_metrics`).
    convergence : dict, optional
        Settling times after a heading change (:func:`convergence_times`); without
        them the convergence claim is not judged.
    resolution : float, optional
        Output sample interval of the runs, s: the smallest lead in settling time that
        can decide the convergence claim (:func:`clear_winner`).
    """
    claims = []
    if "asmc" in metrics and "asmc_ndo" in metrics:
        asmc, ndo = metrics["asmc"], metrics["asmc_ndo"]
        values = {"yaw_reduction_pct": -pct_change(ndo["yaw_cost"], asmc["yaw_cost"]),
                  "rudder_increase_pct": pct_change(ndo["rudder_cost"], asmc["rudder_cost"])}
        if ndo.get("ndo_error_fraction") is not None:
            values["ndo_error_pct"] = 100.0 * ndo["ndo_error_fraction"]
        for key, text, paper, tol, unit in SEED_CLAIMS:
            if key in values:
                ours = float(values[key])
                claims.append({"claim": text, "paper": paper, "ours": ours, "unit": unit,
                               "criterion": (f"one run: |ours - paper| <= {tol:g} {unit} (no "
                                             "seed interval; judged over seeds by "
                                             "claims_over_seeds)"),
                               "holds": bool(abs(ours - paper) <= tol)})
        sat = [m["saturated_fraction"] for m in (asmc, ndo)
               if m.get("saturated_fraction") is not None]
        if sat:
            on_stops = 100.0 * max(sat)
            claims.append({"claim": "the rudder order reaches its limit and saturates",
                           "paper": "yes", "ours": on_stops, "unit": "% of the time on the stops",
                           "criterion": "ASMC or ASMC+NDO on its stops some of the time (> 0 %)",
                           "holds": bool(on_stops > 0.0)})
    if convergence:
        winner, margin = clear_winner(convergence, resolution=resolution)
        settled = {k: v for k, v in convergence.items() if v is not None}
        fastest = winner or ("no clear winner" if settled else "none settled")
        claim = {"claim": "ASMC+NDO converges fastest to the reference heading",
                 "paper": "asmc_ndo", "ours": fastest, "unit": "fastest settling",
                 "criterion": ("smallest settling time after a 10 deg heading change, ahead "
                               f"of the next by more than {margin:.3g} s "
                               f"(the larger of {CLEAR_MARGIN_PCT:g} % and one output sample "
                               f"of {resolution:g} s)"),
                 "margin_s": margin,
                 "settling_time_s": {k: (None if v is None else round(float(v), 6))
                                     for k, v in convergence.items()},
                 "holds": fastest == "asmc_ndo"}
        never = [k for k, v in convergence.items() if v is None]
        if never:
            from coursekeeper.engine.metrics import UNDEFINED_REASONS

            claim["undefined"] = {k: UNDEFINED_REASONS["settling_time_s"] for k in never}
        claims.append(claim)
    return claims


def convergence_times(scenario: Scenario, change_deg: float = 10.0, *, load=None) -> dict:
    """Settling time of each sliding-mode autopilot after a heading change in the sea.

    Parameters
    ----------
    scenario : Scenario
        The sea, plant and autopilots (run for at most 120 s).
    change_deg : float
        Heading change, deg.
    load : WaveLoad, optional
        Yaw moment to run in instead of ``scenario.load`` (another source's).

    Returns
    -------
    dict of str to float or None
        Settling time, s, at the integration rate; None for a run that never settles.
    """
    out = {}
    for name, autopilot in scenario.autopilots.items():
        if name == "pid":
            continue
        res = simulate(scenario.plant, autopilot, load=scenario.load if load is None else load,
                       actuator=scenario.actuator, duration=min(scenario.duration, 120.0),
                       dt=scenario.dt, output_dt=scenario.output_dt,
                       setpoint=np.deg2rad(change_deg))
        m = res.metrics(step_change=np.deg2rad(change_deg))
        out[name] = float(m["settling_time_s"]) if np.isfinite(m["settling_time_s"]) else None
    return out


CLAIM_SEEDS = 8
"""Sea realisations (seeds) each claim is judged over by the ``paper`` command."""

CLAIM_LEVEL = 0.95
"""Confidence level of the seed intervals (t-based)."""

SEED_CLAIMS = (
    # key, claim as the paper states it, the paper's number, tolerance, unit
    ("yaw_reduction_pct", "the NDO reduces the ASMC's yaw cost by 50.1 %", 50.1, 0.1, "%"),
    ("rudder_increase_pct", "at 3 % more rudder cost", 3.0, 1.0, "%"),
    ("ndo_error_pct", "the NDO's mean estimation error is about 5 % of the disturbance's mean "
                      "amplitude", 5.0, 1.0, "%"),
)
"""Section IV's numerical claims: key, text, the paper's number and its tolerance.

The tolerance is one unit of the last digit the paper prints (0.1 for 50.1 %, 1 for
3 % and for "approximately 5 %"): the paper's numbers are rounded (the rudder's from
Table 1's rounded costs, the NDO error read off Figure 6), so a number of ours one
unit away may still be the paper's.
"""

READING_LABELS = {
    "paper": "paper's eq 7, arm LCG from the CG",
    "body_origin": "arm about the body origin, LCG - xG",
    "configured": "configured arm (vessel.rudder_arm_m)",
}
"""What each reading of the rudder's lever arm is (:func:`arm_readings`)."""

READING_SHORT = {"paper": "paper's eq 7", "body_origin": "body origin",
                 "configured": "configured"}
"""Short names of the readings, for table rows."""


PAPER_RAO_REFERENCE = "tabulated"
"""The VERES table's moment reference of the ``paper`` command when ``sea.rao_reference``
is unset: the moments as tabulated, taken as about the body origin, as MSS's
``waveForceRAO.m`` and the paper used the table (the library's default is ``"cg"``,
``docs/wave_loads.md``)."""


def paper_reading(config: dict) -> dict:
    """The configuration in the paper's reading of the wave table: ``sea.rao_reference``
    set to :data:`PAPER_RAO_REFERENCE` unless the configuration sets it.

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).

    Returns
    -------
    dict
        A copy with ``sea.rao_reference`` set (so ``config.toml`` records the choice).
    """
    if config.get("sea", {}).get("rao_reference") is not None:
        return merge(config, {})
    return merge(config, {"sea": {"rao_reference": PAPER_RAO_REFERENCE}})


def arm_readings(config: dict) -> list:
    """The two readings of the rudder's lever arm that ``paper`` runs, the main one first.

    Eq 7 writes the rudder moment with the arm ``LCG``, "the distance from the center
    of gravity to the rudder stock" (20.41 m for the naval vessel), while eq 2 takes
    its moments about the body origin, from which the rudder stock lies ``LCG - xG``
    aft (23.79 m; the vessel's default,
    :attr:`~coursekeeper.ship.vessel.Vessel.rudder_arm`). The main reading is the
    configured ``vessel.rudder_arm_m`` when one is given, else the paper's literal
    ``LCG``; the other is the body origin's arm (or the paper's, when the body
    origin's is the configured one).

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).

    Returns
    -------
    list of dict
        Two readings, each with ``key`` (``"paper"``, ``"body_origin"`` or
        ``"configured"``), ``label``, ``rudder_arm_m`` (m) and ``config`` (the
        configuration with that arm set, and the wave table in the paper's reading,
        :func:`paper_reading`).
    """
    from dataclasses import fields

    from coursekeeper.ship.vessel import Vessel

    v = config["vessel"]
    default = {f.name: f.default for f in fields(Vessel)}
    lcg = v["lcg_m"] if v.get("lcg_m") is not None else default["lcg"]
    xg = v.get("xg_m") if v.get("xg_m") is not None else default["xg"]
    arms = {"paper": float(lcg), "body_origin": float(lcg - xg)}
    given = v.get("rudder_arm_m")
    if given is None:
        main = "paper"
    else:
        main = next((k for k, arm in arms.items() if abs(arm - given) <= 1e-9 * arm),
                    "configured")
        arms.setdefault(main, float(given))
    other = "paper" if main == "body_origin" else "body_origin"
    out = []
    for key in (main, other):
        if arms[key] <= 0.0:
            raise InputError(f"vessel.rudder_arm_m of the {READING_SHORT[key]} reading must be "
                             f"> 0 m, got {arms[key]!r} (from vessel.lcg_m and vessel.xg_m)")
        out.append({"key": key, "label": READING_LABELS[key], "rudder_arm_m": arms[key],
                    "config": merge(paper_reading(config),
                                    {"vessel": {"rudder_arm_m": arms[key]}})})
    return out


def seed_interval(values, level: float = CLAIM_LEVEL) -> dict:
    """Mean of per-seed values with its t-interval, and the band of one more seed.

    ``ci`` is the interval of the mean, ``mean +- t s / sqrt(n)``; ``pi`` is the
    prediction interval of the value of one further, independent seed,
    ``mean +- t s sqrt(1 + 1/n)``, with ``t`` the two-sided Student quantile of
    ``n - 1`` degrees of freedom and ``s`` the sample standard deviation.

    Parameters
    ----------
    values : array_like
        One value per seed (at least two).
    level : float, optional
        Confidence level, in (0, 1).

    Returns
    -------
    dict
        ``n``, ``mean``, ``sd``, ``ci`` and ``pi`` (each ``[low, high]``), in the
        values' unit.
    """
    from scipy import stats

    v = np.asarray(values, dtype=float).ravel()
    if v.size < 2 or not np.all(np.isfinite(v)):
        raise InputError(f"seed_interval needs at least two finite values, got {v.tolist()!r}")
    if not 0.0 < level < 1.0:
        raise InputError(f"level must be in (0, 1), got {level!r}")
    n, mean, sd = v.size, float(v.mean()), float(v.std(ddof=1))
    t = float(stats.t.ppf(0.5 + level / 2.0, n - 1))
    half, wide = t * sd / np.sqrt(n), t * sd * np.sqrt(1.0 + 1.0 / n)
    return {"n": int(n), "mean": mean, "sd": sd, "ci": [float(mean - half), float(mean + half)],
            "pi": [float(mean - wide), float(mean + wide)]}


def band_claim(claim: str, paper: float, values, tolerance: float, unit: str = "%",
               level: float = CLAIM_LEVEL) -> dict:
    """A numerical claim judged over seeds: does the paper's number fall in our band?

    The paper ran one sea realisation, so its number is one draw of what its model
    gives over seas: the band is the prediction interval of one seed
    (:func:`seed_interval`) widened by ``tolerance`` on both sides, and the claim holds
    when the paper's number lies inside it. A model whose per-seed values centre
    elsewhere fails once its band excludes the paper's number.

    Parameters
    ----------
    claim : str
        The claim, as the paper states it.
    paper : float
        The paper's number, in ``unit``.
    values : array_like
        Our value of each seed, in ``unit``.
    tolerance : float
        Added to each side of the band, in ``unit`` (>= 0; the paper's rounding).
    unit : str, optional
        Unit of the numbers.
    level : float, optional
        Confidence level of the intervals.

    Returns
    -------
    dict
        ``claim``, ``paper``, ``ours`` (the mean), ``ours_ci`` (its interval), ``band``,
        ``tolerance``, ``seeds``, ``sd``, ``per_seed``, ``unit``, ``criterion`` and
        ``holds``.
    """
    if not (np.isfinite(tolerance) and tolerance >= 0.0):
        raise InputError(f"tolerance must be a finite number >= 0, got {tolerance!r}")
    st = seed_interval(values, level)
    band = [st["pi"][0] - tolerance, st["pi"][1] + tolerance]
    pct = f"{100 * level:g} %"
    return {"claim": claim, "paper": paper, "ours": st["mean"], "ours_ci": st["ci"],
            "band": band, "tolerance": tolerance, "seeds": st["n"], "sd": st["sd"],
            "per_seed": [float(x) for x in np.asarray(values, dtype=float).ravel()],
            "unit": unit,
            "criterion": (f"paper in [{band[0]:.3g}, {band[1]:.3g}] {unit}: the {pct} "
                          f"prediction interval of one seed (t, {st['n']} seeds) "
                          f"+- {tolerance:g} {unit}"),
            "holds": bool(band[0] <= paper <= band[1])}


def _run_laws(scenarios, names, *, duration, setpoint=0.0, psi0=0.0, keep_heading=False):
    """Each law of ``names`` over the scenarios (one seed each): metrics, and headings.

    One batch per law (:func:`~coursekeeper.engine.batch.simulate_batch`, RK4); a law
    without a batch kernel (a wave-filtered autopilot) runs seed by seed
    (:func:`~coursekeeper.engine.simulate.simulate`).
    """
    from coursekeeper.engine.batch import simulate_batch

    sc0 = scenarios[0]
    out = {}
    for name in names:
        aps = [sc.autopilots[name] for sc in scenarios]
        kw = {"actuator": sc0.actuator, "duration": duration, "dt": sc0.dt}
        if all(ap.kernel_kind is not None for ap in aps):
            b = simulate_batch([sc.plant for sc in scenarios], aps,
                               loads=[sc.load for sc in scenarios], setpoints=setpoint,
                               psi0=psi0, output="timeseries" if keep_heading else "metrics",
                               output_dt=sc0.dt if keep_heading else None, **kw)
            runs = [(b.ship_metrics(i), b.signals["psi"][i] if keep_heading else None)
                    for i in range(len(scenarios))]
            t = b.t
        else:
            runs, t = [], None
            for sc, ap in zip(scenarios, aps, strict=True):
                res = simulate(sc.plant, ap, load=sc.load, setpoint=setpoint, psi0=psi0,
                               output_dt=sc0.dt if keep_heading else sc0.output_dt,
                               **kw)
                runs.append((res.metrics(), res.psi if keep_heading else None))
                t = res.t
        out[name] = (runs, t)
    return out


def seed_study(config: dict, seeds, *, change_deg: float = 10.0, load_of=None) -> dict:
    """Every configured law over several sea realisations, by the batch engine.

    For each seed the scenario of ``config`` with ``sea.seed`` set is built
    (:func:`~coursekeeper.apps.config.build_scenario`: its own sea, the same plant,
    autopilots, initial heading and setpoint) and every law keeps course over the
    configured duration; every law but PID also makes a heading change of
    ``change_deg`` in the same sea (at most 120 s, as :func:`convergence_times`). RK4
    at the configured step, whatever ``simulation.integrator`` says; the run of a seed
    equals its single run (:func:`~coursekeeper.engine.simulate.simulate`) bit for bit.

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).
    seeds : sequence of int
        Sea seeds (independent realisations).
    change_deg : float, optional
        Heading change, deg.
    load_of : callable, optional
        Called with each seed's configuration, returns the yaw moment
        (:class:`~coursekeeper.waves.wave_load.WaveLoad`) to run instead of the
        scenario's (a printed form of an equation, say).

    Returns
    -------
    dict
        ``seeds``; ``keeping``: per law, one metrics dict per seed
        (:func:`~coursekeeper.engine.metrics.document_metrics`); ``settling_time_s``:
        per law, one settling time per seed (s; None: never settled within
        ``settling_run_s``).
    """
    from coursekeeper.engine.metrics import document_metrics, step_response_metrics

    seeds = [int(s) for s in seeds]
    if not seeds:
        raise InputError("seed_study needs at least one seed, got []")
    configs = [merge(config, {"sea": {"seed": s}}) for s in seeds]
    scenarios = [build_scenario(c) for c in configs]
    if load_of is not None:
        scenarios = [dataclasses.replace(sc, load=load_of(c))
                     for sc, c in zip(scenarios, configs, strict=True)]
    sc0 = scenarios[0]
    names = list(sc0.autopilots)
    keeping = _run_laws(scenarios, names, duration=sc0.duration, setpoint=sc0.setpoint,
                        psi0=sc0.psi0)
    turn = min(sc0.duration, 120.0)
    change = float(np.deg2rad(change_deg))
    turning = _run_laws(scenarios, [n for n in names if n != "pid"], duration=turn,
                        setpoint=change, keep_heading=True)
    settling = {}
    for name, (runs, t) in turning.items():
        times = []
        for _, psi in runs:
            m = step_response_metrics(t, psi, float(psi[0]), float(psi[0]) + change)
            times.append(float(m["settling_time_s"]) if np.isfinite(m["settling_time_s"])
                         else None)
        settling[name] = times
    return {"seeds": seeds, "change_deg": float(change_deg), "settling_run_s": float(turn),
            "a3": float(sc0.plant.a3), "rudder_arm_m": float(sc0.vessel.arm),
            "yaw_moment_rms_n_m": [float(np.sqrt(sc.load.variance)) for sc in scenarios],
            "keeping": {name: [document_metrics(m) for m, _ in runs]
                        for name, (runs, _) in keeping.items()},
            "settling_time_s": settling}


def seed_values(study: dict) -> dict:
    """The per-seed numbers each claim is judged on, from a :func:`seed_study`.

    Parameters
    ----------
    study : dict
        The study (:func:`seed_study`).

    Returns
    -------
    dict of str to list of float
        ``yaw_reduction_pct`` (``100 (1 - J_yaw(ASMC+NDO) / J_yaw(ASMC))``),
        ``rudder_increase_pct``, ``ndo_error_pct`` (``100 x ndo_error_fraction``) and
        ``on_stops_pct`` (the larger of ASMC's and ASMC+NDO's
        time on the stops), each one value per seed; a number undefined in any seed (a
        calm sea's zero costs) is left out; empty without ASMC and ASMC+NDO.
    """
    k = study["keeping"]
    if "asmc" not in k or "asmc_ndo" not in k:
        return {}
    pairs = list(zip(k["asmc"], k["asmc_ndo"], strict=True))
    out = {"yaw_reduction_pct": [-pct_change(n["yaw_cost"], a["yaw_cost"]) for a, n in pairs],
           "rudder_increase_pct": [pct_change(n["rudder_cost"], a["rudder_cost"])
                                   for a, n in pairs],
           "on_stops_pct": [100.0 * max(a["saturated_fraction"], n["saturated_fraction"])
                            for a, n in pairs]}
    errors = [n.get("ndo_error_fraction") for _, n in pairs]
    if all(e is not None for e in errors):
        out["ndo_error_pct"] = [100.0 * e for e in errors]
    return {k: v for k, v in out.items() if all(np.isfinite(x) for x in v)}  # defined only


def convergence_over_seeds(study: dict, *, resolution: float = 0.0,
                           level: float = CLAIM_LEVEL) -> dict:
    """The claim "ASMC+NDO converges fastest", judged over the seeds of a study.

    For each other sliding-mode law, the per-seed difference of settling times
    ``T(other) - T(ASMC+NDO)`` after the same heading change in the same sea (a run
    that never settles counts the run's length, a lower bound). A law converges
    fastest when, against every other, the t-interval of the mean difference lies
    above ``resolution`` (one output sample: a lead within it decides nothing). With
    one seed the single run's :func:`clear_winner` decides instead.

    Parameters
    ----------
    study : dict
        The study (:func:`seed_study`).
    resolution : float, optional
        Smallest meaningful lead, s (the output sample interval).
    level : float, optional
        Confidence level of the intervals.

    Returns
    -------
    dict
        The claim, as :func:`evaluate_claims` makes it, with the mean settling times
        (``settling_time_s``), the intervals of the differences (``lead_ci_s``) and the
        per-seed times.
    """
    times = {k: v for k, v in study["settling_time_s"].items() if k != "pid"}
    run = study["settling_run_s"]
    filled = {k: np.array([run if x is None else x for x in v]) for k, v in times.items()}
    n = len(study["seeds"])
    claim = {"claim": "ASMC+NDO converges fastest to the reference heading",
             "paper": "asmc_ndo", "unit": "fastest settling", "seeds": n,
             "settling_time_s": {k: round(float(v.mean()), 6) for k, v in filled.items()},
             "per_seed_s": times}
    if n < 2:
        winner, margin = clear_winner({k: v[0] for k, v in times.items()},
                                      resolution=resolution)
        settled = any(v[0] is not None for v in times.values())
        claim.update(ours=winner or ("no clear winner" if settled else "none settled"),
                     criterion=f"one seed: ahead of the next by more than {margin:.3g} s",
                     holds=winner == "asmc_ndo")
        return claim
    leads, winner = {}, None
    for law in filled:
        cis = {o: seed_interval(filled[o] - filled[law], level)["ci"]
               for o in filled if o != law}
        leads[law] = cis
        if cis and all(lo > resolution for lo, _ in cis.values()):
            winner = law
    claim["lead_ci_s"] = {o: [float(x) for x in ci]
                          for o, ci in leads.get("asmc_ndo", {}).items()}
    claim.update(ours=winner or "no clear winner",
                 criterion=(f"mean lead over each other law after a {study['change_deg']:g} "
                            f"deg heading change, {100 * level:g} % t-interval over {n} seeds, "
                            f"above {resolution:g} s (one output sample); never settled = "
                            f"{run:g} s"),
                 holds=winner == "asmc_ndo")
    never = [k for k, v in times.items() if any(x is None for x in v)]
    if never:
        claim["never_settled"] = {k: sum(x is None for x in times[k]) for k in never}
    return claim


def claims_over_seeds(study: dict, *, resolution: float = 0.0,
                      level: float = CLAIM_LEVEL) -> list:
    """Every Section IV claim judged over the seeds of a :func:`seed_study`.

    The numerical claims of :data:`SEED_CLAIMS` by :func:`band_claim`; the rudder
    reaching its stops when the t-interval of the mean time on the stops lies above 0;
    ASMC+NDO converging fastest by :func:`convergence_over_seeds`.

    Parameters
    ----------
    study : dict
        The study (:func:`seed_study`), at least two seeds.
    resolution : float, optional
        Output sample interval, s (the convergence claim's smallest lead).
    level : float, optional
        Confidence level of the intervals.

    Returns
    -------
    list of dict
        One claim each (``claim``, ``paper``, ``ours``, ``criterion``, ``holds``, ...).
    """
    values = seed_values(study)
    claims = []
    for key, text, paper, tol, unit in SEED_CLAIMS:
        if key in values:
            claims.append(band_claim(text, paper, values[key], tol, unit, level))
    if "on_stops_pct" in values:
        st = seed_interval(values["on_stops_pct"], level)
        claims.append({"claim": "the rudder order reaches its limit and saturates",
                       "paper": "yes", "ours": st["mean"], "ours_ci": st["ci"],
                       "seeds": st["n"], "per_seed": values["on_stops_pct"],
                       "unit": "% of the time on the stops",
                       "criterion": (f"ASMC or ASMC+NDO on its stops: {100 * level:g} % "
                                     f"t-interval of the mean above 0 ({st['n']} seeds)"),
                       "holds": bool(st["ci"][0] > 0.0)})
    if "asmc_ndo" in study["settling_time_s"]:
        claims.append(convergence_over_seeds(study, resolution=resolution, level=level))
    return claims


def skipped_claims(study: dict) -> list:
    """The Section IV claims :func:`claims_over_seeds` could not judge, and why.

    The numerical claims and the rudder's saturation compare ASMC+NDO with ASMC, so they
    need both laws; the yaw and rudder changes are relative to ASMC's costs, not defined
    when those are 0 (calm water, Hs 0); the convergence claim needs ASMC+NDO and another
    law.

    Parameters
    ----------
    study : dict
        The study (:func:`seed_study`).

    Returns
    -------
    list of dict
        ``{"claim", "reason"}`` for each claim left out (empty: all judged).
    """
    laws = list(study["keeping"])
    ran = f"ran: {', '.join(laws)}"
    values = seed_values(study)
    pair = "asmc" in laws and "asmc_ndo" in laws
    out = []
    for key, text, *_ in SEED_CLAIMS:
        if key in values:
            continue
        if not pair:
            why = f"needs ASMC and ASMC+NDO ({ran})"
        elif key == "ndo_error_pct":
            why = "the NDO's error is not defined in every seed (no disturbance)"
        else:
            why = "not defined: ASMC's cost is 0 (calm water), so there is no relative change"
        out.append({"claim": text, "reason": why})
    if "on_stops_pct" not in values:
        out.append({"claim": "the rudder order reaches its limit and saturates",
                    "reason": f"needs ASMC and ASMC+NDO ({ran})"})
    if "asmc_ndo" not in study["settling_time_s"] or len(study["settling_time_s"]) < 2:
        out.append({"claim": "ASMC+NDO converges fastest to the reference heading",
                    "reason": f"needs ASMC+NDO and another law ({ran})"})
    return out


def seed_costs(study: dict, level: float = CLAIM_LEVEL) -> dict:
    """Mean yaw and rudder costs of each law over the seeds, with their t-intervals.

    Parameters
    ----------
    study : dict
        The study (:func:`seed_study`), at least two seeds.
    level : float, optional
        Confidence level of the intervals.

    Returns
    -------
    dict
        Per law, ``yaw_cost`` and ``rudder_cost`` (rad^2 s) as :func:`seed_interval`
        dicts.
    """
    return {name: {c: seed_interval([m[c] for m in runs], level)
                   for c in ("yaw_cost", "rudder_cost")}
            for name, runs in study["keeping"].items()}


def _applied_loads(scenario: Scenario) -> tuple[str, object]:
    """The disturbance source and yaw-moment load a scenario's runs actually apply.

    ``sea.disturbance = "auto"`` is the RAO table for the naval vessel (both plants)
    and strip theory for a user's own vessel (:func:`disturbance_source`); the yaw moment is
    ``scenario.load`` (the truth model's yaw channel for 4dof).
    """
    return disturbance_source(scenario.config), scenario.load


CLAIMS_METHOD = (
    "Each claim over the seeds of the main reading (readings.*.claims for both): a number "
    "holds when the paper's lies in the 95 % t-prediction interval of one seed, widened by "
    "one unit of the paper's last printed digit; the rudder saturates when the 95 % "
    "t-interval of the mean time on the stops lies above 0; ASMC+NDO converges fastest "
    "when the 95 % t-interval of its mean lead in settling time over each other law lies "
    "above one output sample.")
"""How ``metrics.json``'s claims are judged (:func:`claims_over_seeds`)."""


def metrics_document(scenario: Scenario, metrics: dict, claims: list,
                     readings: dict | None = None) -> dict:
    """The ``metrics.json`` content: what was run, and its metrics and claims.

    ``simulation`` records the plant, integrator, step and output interval (the
    metrics are computed at every step, whatever the output interval);
    ``sea.disturbance`` and ``sea.yaw_moment_rms_n_m`` are those of the load the runs
    applied (``"auto"`` resolved by
    :func:`~coursekeeper.apps.config.disturbance_source`), with ``sea.rao_reference`` for
    the RAO source (:func:`~coursekeeper.apps.config.rao_reference`). Controller metrics
    are floats,
    or ``null`` with a reason
    (:func:`coursekeeper.engine.metrics.document_metrics`).

    Parameters
    ----------
    scenario : Scenario
        What was run.
    metrics : dict of str to dict
        Per-controller metrics (:func:`controller_metrics`).
    claims : list
        The claims judged (:func:`claims_over_seeds`, or :func:`evaluate_claims`).
    readings : dict, optional
        Per reading of the rudder arm, its runs over the seeds (:func:`reading_document`);
        stored under ``readings`` with :data:`CLAIMS_METHOD`.
    """
    from coursekeeper.engine.metrics import document_metrics

    s, sea, plant = scenario.config["sea"], scenario.sea, scenario.plant
    sim = scenario.config["simulation"]
    four_dof = sim["plant"] == "4dof"
    disturbance, yaw_load = _applied_loads(scenario)
    doc = {
        "simulation": {"plant": sim["plant"],
                       "integrator": "rk4" if four_dof else scenario.integrator,
                       "dt_s": scenario.dt, "output_dt_s": scenario.output_dt,
                       "duration_s": scenario.duration,
                       "metrics_sampling": "every integration step (dt_s)"},
        "vessel": {"name": scenario.vessel.name, "source": scenario.vessel.source,
                   "speed_m_s": scenario.vessel.speed,
                   "speed_kn": float(m_s_to_knots(scenario.vessel.speed)),
                   "rudder_arm_m": float(scenario.vessel.arm),
                   "a1": plant.a1, "a2": plant.a2, "a3": plant.a3, "a4": plant.a4},
        "sea": {"spectrum": sea.spectrum, "hs_m": sea.hs, "period_s": sea.period,
                "heading_deg": float(np.rad2deg(sea.heading)),
                "components": sea.n_components, "seed": s["seed"],
                "disturbance": disturbance, "disturbance_configured": s["disturbance"],
                **({"rao_reference": rao_reference(scenario.config)}
                   if disturbance == "rao" else {}),
                "hs_from_m0_m": float(4.0 * np.sqrt(scenario.components.variance)),
                "yaw_moment_rms_n_m": float(np.sqrt(yaw_load.variance))},
        "controllers": {name: document_metrics(m) for name, m in metrics.items()},
        "claims": claims,
    }
    if readings:
        doc["claims_method"] = CLAIMS_METHOD
        doc["readings"] = readings
    return doc


def reading_document(reading: dict, study: dict, *, resolution: float = 0.0,
                     main: bool = False, controllers: dict | None = None) -> dict:
    """One reading of the rudder arm in ``metrics.json``: its runs and claims over seeds.

    Parameters
    ----------
    reading : dict
        The reading (:func:`arm_readings`).
    study : dict
        Its runs over the seeds (:func:`seed_study`).
    resolution : float, optional
        Output sample interval, s (:func:`claims_over_seeds`).
    main : bool, optional
        Whether it is the main reading (the figures' and ``controllers``' runs).
    controllers : dict, optional
        The headline seed's metrics per law (default: the study's first seed).

    Returns
    -------
    dict
        ``label``, ``rudder_arm_m`` (m), ``a3`` (1/s^2), ``main``, ``seeds``,
        ``controllers`` (the first seed's metrics), ``seed_costs``
        (:func:`seed_costs`), ``claims`` (:func:`claims_over_seeds`) and ``per_seed``
        (the study's metrics of every seed).
    """
    from coursekeeper.engine.metrics import document_metrics

    first = {name: runs[0] for name, runs in study["keeping"].items()}
    return {"label": reading["label"], "rudder_arm_m": reading["rudder_arm_m"],
            "a3": study["a3"], "main": bool(main), "seeds": study["seeds"],
            "controllers": ({n: document_metrics(m) for n, m in controllers.items()}
                            if controllers is not None else first),
            "seed_costs": seed_costs(study),
            "claims": claims_over_seeds(study, resolution=resolution),
            "per_seed": {"keeping": study["keeping"],
                         "settling_time_s": study["settling_time_s"]}}


def table1_rows(document: dict) -> list:
    """The rows of Table 1: one per law and reading of the rudder arm, labelled.

    Without ``readings`` (``coursekeeper simulate``) one row per law. Each row is a dict
    with ``label`` (the row's name in ``table1.md``), ``controller``, ``metrics`` (the
    headline seed's), and for a reading also ``reading``, ``rudder_arm_m`` and
    ``over_seeds`` (:func:`seed_costs` of the law); with ``real_gear``
    (:func:`real_gear_runs`) then one row per law on that gear with the paper's settings
    and one fitted to the gear (``gear``: ``"paper_settings"`` or ``"fitted"``; ``reading``
    ``"gear_"`` and that; the main reading's arm). Further
    rows of the same form may be appended before :func:`write_table1`.

    Parameters
    ----------
    document : dict
        The ``metrics.json`` content (:func:`metrics_document`).
    """
    readings = document.get("readings")
    rows = [] if readings else [{"label": plots.LABELS.get(n, n), "controller": n, "metrics": m}
                                for n, m in document["controllers"].items()]
    for key, r in (readings or {}).items():
        short = READING_SHORT.get(key, key)
        for name, m in r["controllers"].items():
            rows.append({"label": f"{plots.LABELS.get(name, name)}, {short} "
                                  f"({r['rudder_arm_m']:.2f} m)",
                         "controller": name, "reading": key, "rudder_arm_m": r["rudder_arm_m"],
                         "metrics": m, "over_seeds": r["seed_costs"].get(name)})
    gear = document.get("real_gear")
    for key, how in (("paper_settings", "paper's settings"), ("fitted", "fitted to it")):
        for name, m in (gear or {}).get(key, {}).items():
            rows.append({"label": f"{plots.LABELS.get(name, name)}, "
                                  f"{gear['max_rate_deg_s']:g} deg/s gear, {how}",
                         "controller": name, "gear": key, "reading": f"gear_{key}",
                         "rudder_arm_m": document.get("vessel", {}).get("rudder_arm_m"),
                         "metrics": m})
    return rows


SEED_COST_COLUMNS = ("yaw_cost", "rudder_cost")
"""Costs Table 1 also gives as means over the seeds, with their intervals."""


def write_table1(path_md, path_csv, rows: list, *,
                 title: str = "Table 1: cost values of the simulation") -> None:
    """Write Table 1 (``table1.md``, ``table1.csv``) from labelled rows.

    Parameters
    ----------
    path_md, path_csv : str or Path
        Files to write.
    rows : list of dict
        Rows of :func:`table1_rows` (``label``, ``controller``, ``metrics``; optional
        ``reading``, ``rudder_arm_m``, ``over_seeds``).
    title : str, optional
        Heading of ``table1.md`` (the paper's "Table 1" by default).
    """
    metrics = [r["metrics"] for r in rows]
    cols = [c for c in METRIC_COLUMNS if any(c in m for m in metrics)]
    seeded = [r for r in rows if r.get("over_seeds")]
    n_seeds = max((r["over_seeds"]["yaw_cost"]["n"] for r in seeded), default=0)
    with open(path_csv, "w", newline="") as fh:
        w = csv.writer(fh)
        seed_head = [f"{c}_{part}" for c in SEED_COST_COLUMNS
                     for part in ("mean", "ci_low", "ci_high")] + ["seeds"] if seeded else []
        w.writerow(["controller", "reading", "rudder_arm_m", "label", *cols, *seed_head])
        for r in rows:
            m, over = r["metrics"], r.get("over_seeds")
            cells = [repr(m[c]) if m.get(c) is not None else "" for c in cols]
            extra = []
            if seeded:
                extra = ([repr(v) for c in SEED_COST_COLUMNS for v in
                          (over[c]["mean"], *over[c]["ci"])] + [over["yaw_cost"]["n"]]
                         if over else [""] * (3 * len(SEED_COST_COLUMNS) + 1))
            arm = r.get("rudder_arm_m")
            w.writerow([r["controller"], r.get("reading", ""), "" if arm is None else repr(arm),
                        r["label"], *cells, *extra])
    seed_cols = [f"{c} over {n_seeds} seeds" for c in SEED_COST_COLUMNS] if seeded else []
    head = "| controller | " + " | ".join(cols + seed_cols) + " |"
    lines = [f"# {title}", "",
             "Costs are integrals over the run in rad^2 s: yaw cost = int e^2 dt, "
             "rudder cost = int delta^2 dt (applied rudder)."]
    if seeded:
        lines += ["", "The metrics are those of the headline seed (the figures' run); the "
                  f"last columns give the mean over {n_seeds} seeds with its 95 % t-interval. "
                  "Rows name the reading of the rudder arm of eq 7 (the paper's LCG, or the "
                  "arm about the body origin)."]
    lines += ["", head, "|" + "---|" * (len(cols) + len(seed_cols) + 1)]
    for r in rows:
        m, over = r["metrics"], r.get("over_seeds")
        cells = [("n/a" if m[c] is None else f"{m[c]:.4g}") if c in m else "" for c in cols]
        if seeded:
            cells += [f"{over[c]['mean']:.4g} [{over[c]['ci'][0]:.4g}, {over[c]['ci'][1]:.4g}]"
                      if over else "" for c in SEED_COST_COLUMNS]
        lines.append(f"| {r['label']} | " + " | ".join(cells) + " |")
    Path(path_md).write_text("\n".join(lines) + "\n")


def _write_timeseries(path, results):
    names = list(results)
    t = results[names[0]].t
    columns = {"t_s": t}
    units = {"psi": ("deg", np.rad2deg), "r": ("deg_s", np.rad2deg),
             "delta_cmd": ("deg", np.rad2deg), "delta": ("deg", np.rad2deg),
             "d": ("N_m", lambda x: x), "d_hat": ("N_m", lambda x: x),
             "s": ("deg_s", np.rad2deg), "eta_hat": ("deg_s2", np.rad2deg),
             "integral": ("deg", np.rad2deg),
             # truth model (simulation.plant = "4dof")
             "u": ("m_s", lambda x: x), "v": ("m_s", lambda x: x),
             "p": ("deg_s", np.rad2deg), "phi": ("deg", np.rad2deg)}
    for name in names:
        for sig, (unit, conv) in units.items():
            if sig in results[name].signals:
                columns[f"{name}_{sig}_{unit}"] = conv(results[name].signals[sig])
    data = np.column_stack(list(columns.values()))
    np.savetxt(path, data, delimiter=",", header=",".join(columns), comments="", fmt="%.10g")


def write_paper_files(folder, scenario: Scenario, results: dict, document: dict,
                      report_text: str, extra_figures=None, *, paper: bool = True) -> None:
    """Write every output file into the existing folder ``folder``.

    Parameters
    ----------
    folder : Path
        Existing folder.
    scenario : Scenario
        What was run (:func:`~coursekeeper.apps.config.build_scenario`).
    results : dict of str to SimulationResult
        The runs, by controller name (:func:`run_scenario`).
    document : dict
        The ``metrics.json`` content (:func:`metrics_document`).
    report_text : str
        The ``report.md`` content (Markdown).
    extra_figures : iterable of callable, optional
        Each called with the folder, to draw further figures into it.
    paper : bool, optional
        The paper's run (default): the figures and the table are titled with the paper's
        numbers (Fig. 3, Table 1); False for any other run (``simulate``), whose files
        keep their names but not the paper's numbers.
    """
    tmp = Path(folder)
    plots.figure_yaw(results, tmp / "fig3_yaw.png", numbered=paper)
    plots.figure_rudder(results, tmp / "fig4_rudder.png", scenario.actuator.max_angle,
                        numbered=paper)
    bounds = {name: (ap.bounds.low, ap.bounds.high) for name, ap in scenario.autopilots.items()
              if getattr(ap, "bounds", None) is not None}
    plots.figure_sliding(results, tmp / "fig5_sliding.png", bounds=bounds, numbered=paper)
    if "asmc_ndo" in results:
        plots.figure_ndo(results["asmc_ndo"], tmp / "fig6_ndo.png", numbered=paper)
    for draw in extra_figures or ():
        draw(tmp)
    write_table1(tmp / "table1.md", tmp / "table1.csv", table1_rows(document),
                 title=("Table 1: cost values of the simulation" if paper
                        else "Cost values of this run"))
    (tmp / "metrics.json").write_text(json.dumps(document, indent=2) + "\n")
    _write_timeseries(tmp / "timeseries.csv", results)
    (tmp / "config.toml").write_text(dumps_config(scenario.config))
    (tmp / "report.md").write_text(report_text)


def write_paper_outputs(out_dir, scenario: Scenario, results: dict, document: dict,
                        report_text: str, extra_figures=None, *, command: str = "paper",
                        overwrite: bool = False) -> Path:
    """Write every output file into ``out_dir``, whole or not at all.

    The folder rules of :class:`~coursekeeper.apps.output_folder.OutputFolder` apply:
    nothing the program did not write is deleted or overwritten, and a previous
    output of ``command`` is replaced only with ``overwrite=True``.

    Parameters
    ----------
    out_dir : str or Path
        Output folder (made if missing).
    scenario : Scenario
        What was run (:func:`~coursekeeper.apps.config.build_scenario`).
    results : dict of str to SimulationResult
        The runs, by controller name (:func:`run_scenario`).
    document : dict
        The ``metrics.json`` content (:func:`metrics_document`).
    report_text : str
        The ``report.md`` content (Markdown).
    extra_figures : iterable of callable, optional
        Each called with the folder, to draw further figures into it.
    command : str, optional
        Name of the command recorded in the folder's manifest.
    overwrite : bool, optional
        Replace a previous output of ``command``.
    """
    with OutputFolder(out_dir, command, overwrite=overwrite) as staging:
        write_paper_files(staging, scenario, results, document, report_text, extra_figures)
    return Path(out_dir).resolve()


def run_paper(config: dict, *, progress=None, seeds: int = CLAIM_SEEDS
              ) -> tuple[Scenario, dict, dict]:
    """Build the scenario, simulate it, and assemble ``metrics.json`` (no files).

    The figures' runs (``results``, ``controllers``) are the main reading of the
    rudder arm (:func:`arm_readings`: the paper's eq 7 unless ``vessel.rudder_arm_m``
    is configured) at the configured seed; then both readings run every law over
    ``seeds`` seeds from the configured one (:func:`seed_study`, batch engine), and
    the claims are judged over them (:func:`claims_over_seeds`): ``claims`` are the
    main reading's, ``readings`` holds both.

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`~coursekeeper.apps.config.validate`).
    progress : callable, optional
        Called with one line of text per run (progress messages); None: silent.
    seeds : int, optional
        Sea realisations per reading (at least 2).
    """
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 2:
        raise InputError(f"seeds must be an integer >= 2 (an interval needs two), got {seeds!r}")
    readings = arm_readings(config)
    scenario = build_scenario(readings[0]["config"])
    results = run_scenario(scenario, progress=progress)
    metrics = controller_metrics(results)
    first = scenario.config["sea"]["seed"]
    seed_list = list(range(first, first + seeds))
    per = {}
    for i, reading in enumerate(readings):
        t0 = time.perf_counter()
        study = seed_study(reading["config"], seed_list)
        per[reading["key"]] = reading_document(
            reading, study, resolution=scenario.output_dt, main=i == 0,
            controllers=metrics if i == 0 else None)
        if i == 0:
            skipped = skipped_claims(study)
        if progress:
            progress(f"{READING_SHORT[reading['key']]} reading ({reading['rudder_arm_m']:.2f} m)"
                     f": {len(study['keeping'])} laws x {seeds} seeds in "
                     f"{time.perf_counter() - t0:.2f} s")
    claims = per[readings[0]["key"]]["claims"]
    document = metrics_document(scenario, metrics, claims, readings=per)
    document["claims_skipped"] = skipped
    if scenario.actuator.max_rate is None and scenario.actuator.time_constant is None:
        document["real_gear"] = real_gear_runs(readings[0]["config"], progress=progress)
    return scenario, results, document


PAPER_GEAR_RATE_DEG_S = round(math.degrees(SOLAS_MIN_RATE), 2)
"""Rate of the steering gear of the paper command's real-gear rows, deg/s: the SOLAS
minimum (2.32 deg/s)."""


def real_gear_runs(config: dict, rate_deg_s: float = PAPER_GEAR_RATE_DEG_S, *,
                   progress=None) -> dict:
    """Every law of ``config`` on a rate-limited steering gear, as set and fitted to it.

    Parameters
    ----------
    config : dict
        Checked configuration of the ideal-rudder run (the main reading).
    rate_deg_s : float, optional
        The gear's rate limit, deg/s (the SOLAS minimum).
    progress : callable, optional
        Called with one line of text when done; None: silent.

    Returns
    -------
    dict
        ``max_rate_deg_s``, and under ``paper_settings`` (the paper's settings unchanged)
        and ``fitted`` (:mod:`coursekeeper.autopilots.gear_matched`) per law its metrics
        (:func:`~coursekeeper.engine.metrics.document_metrics`) with ``limit_cycle``
        (:func:`~coursekeeper.engine.metrics.limit_cycle` of its order).
    """
    from coursekeeper.engine.metrics import document_metrics, limit_cycle

    t0 = time.perf_counter()
    out = {"max_rate_deg_s": float(rate_deg_s)}
    for key, matched in (("paper_settings", False), ("fitted", True)):
        gear = merge(config, {"actuator": {"max_rate_deg_s": float(rate_deg_s),
                                           "match_autopilots": matched}})
        scenario = build_scenario(gear)
        runs = run_scenario(scenario)
        act = scenario.actuator
        out[key] = {name: {**document_metrics(res.metrics()),
                           "limit_cycle": limit_cycle(res.t, res.delta_cmd, act.max_angle,
                                                      delta=res.delta, max_rate=act.max_rate)}
                    for name, res in runs.items()}
    if progress:
        progress(f"{len(out['fitted'])} laws on a {rate_deg_s:g} deg/s gear, as set and "
                 f"fitted: {time.perf_counter() - t0:.2f} s")
    return out


__all__ = ["CLAIMS_METHOD", "CLAIM_LEVEL", "CLAIM_SEEDS", "CLEAR_MARGIN_PCT", "METRIC_COLUMNS",
           "PAPER_CLAIMS", "PAPER_GEAR_RATE_DEG_S", "PAPER_RAO_REFERENCE", "paper_reading",
           "READING_LABELS", "READING_SHORT",
           "SEED_CLAIMS", "real_gear_runs", "skipped_claims",
           "SEED_COST_COLUMNS", "arm_readings", "band_claim", "claims_over_seeds",
           "clear_winner", "controller_metrics", "convergence_over_seeds", "convergence_times",
           "evaluate_claims", "metrics_document", "pct_change", "reading_document",
           "run_paper", "run_scenario", "seed_costs", "seed_interval", "seed_study",
           "seed_values", "table1_rows", "write_paper_files", "write_paper_outputs",
           "write_table1"]
