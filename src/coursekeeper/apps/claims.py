"""Section IV's claims judged: against one run, and over sea realisations (seeds).

The paper ran one sea realisation; its numbers are one draw of what its model gives over
seas. :func:`evaluate_claims` puts the claims beside one run's numbers (a strict point
check); :func:`claims_over_seeds` judges each over the seeds of a
:func:`~coursekeeper.apps.scenario_runs.seed_study`: a number of :data:`SEED_CLAIMS`
holds when the paper's lies in the band of one more seed (:func:`band_claim`, from
:func:`seed_interval`), the rudder saturates when the interval of its mean time on the
stops lies above 0, and ASMC+NDO converges fastest when its lead over every other law is
clear (:func:`convergence_over_seeds`, :func:`clear_winner`). :func:`skipped_claims`
says which claims a study cannot judge, and why.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.validation import InputError

PAPER_CLAIMS = {
    "ndo_yaw_reduction_pct": 50.1,
    "ndo_rudder_increase_pct": 3.0,
    "ndo_error_fraction": 0.05,
}
"""Section IV's quantitative claims about ASMC+NDO against ASMC."""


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
        Per-controller metrics (:func:`~coursekeeper.apps.scenario_runs.controller_metrics`).
    convergence : dict, optional
        Settling times after a heading change
        (:func:`~coursekeeper.apps.scenario_runs.convergence_times`); without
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


def seed_values(study: dict) -> dict:
    """The per-seed numbers each claim is judged on, from a seed study.

    Parameters
    ----------
    study : dict
        The study (:func:`~coursekeeper.apps.scenario_runs.seed_study`).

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
        The study (:func:`~coursekeeper.apps.scenario_runs.seed_study`).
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
    """Every Section IV claim judged over the seeds of a seed study.

    The numerical claims of :data:`SEED_CLAIMS` by :func:`band_claim`; the rudder
    reaching its stops when the t-interval of the mean time on the stops lies above 0;
    ASMC+NDO converging fastest by :func:`convergence_over_seeds`.

    Parameters
    ----------
    study : dict
        The study (:func:`~coursekeeper.apps.scenario_runs.seed_study`), at least two seeds.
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
        The study (:func:`~coursekeeper.apps.scenario_runs.seed_study`).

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
        The study (:func:`~coursekeeper.apps.scenario_runs.seed_study`), at least two seeds.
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


CLAIMS_METHOD = (
    "Each claim over the seeds of the main reading (readings.*.claims for both): a number "
    "holds when the paper's lies in the 95 % t-prediction interval of one seed, widened by "
    "one unit of the paper's last printed digit; the rudder saturates when the 95 % "
    "t-interval of the mean time on the stops lies above 0; ASMC+NDO converges fastest "
    "when the 95 % t-interval of its mean lead in settling time over each other law lies "
    "above one output sample.")
"""How ``metrics.json``'s claims are judged (:func:`claims_over_seeds`)."""


__all__ = ["CLAIMS_METHOD", "CLAIM_LEVEL", "CLAIM_SEEDS", "CLEAR_MARGIN_PCT", "PAPER_CLAIMS",
           "SEED_CLAIMS", "band_claim", "claims_over_seeds", "clear_winner",
           "convergence_over_seeds", "evaluate_claims", "pct_change", "seed_costs",
           "seed_interval", "seed_values", "skipped_claims"]
