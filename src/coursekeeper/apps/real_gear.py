"""The laws on a real steering gear: the ``paper`` command's real-gear rows and section.

The paper's rudder is ideal. :func:`real_gear_runs` runs every law on a gear turning at
the SOLAS minimum rate (:data:`PAPER_GEAR_RATE_DEG_S`), with the paper's settings and
with settings fitted to the gear (:mod:`coursekeeper.autopilots.gear_matched`), and marks
the runs whose rudder order swings from hard over to hard over (a limit cycle);
:func:`real_gear_lines` is the report's section on them.
"""

from __future__ import annotations

import math
import time

from coursekeeper.apps.config import merge
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.apps.scenario_runs import run_scenario
from coursekeeper.ship.actuator import SOLAS_MIN_RATE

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


def real_gear_lines(document) -> list:
    """The report's section on the laws on a real steering gear (empty without one).

    Parameters
    ----------
    document : dict
        The ``metrics.json`` content; its ``real_gear`` entry
        (:func:`real_gear_runs`), if any.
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


__all__ = ["PAPER_GEAR_RATE_DEG_S", "real_gear_lines", "real_gear_runs"]
