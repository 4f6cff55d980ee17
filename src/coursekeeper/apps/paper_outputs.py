"""The output files of a run: figures, Table 1, ``metrics.json``, ``timeseries.csv``.

:func:`write_paper_outputs` writes every output file of a ``paper`` or ``simulate`` run
into a folder, whole or not at all (:mod:`coursekeeper.apps.output_folder`):
Figures 3-6 (:mod:`coursekeeper.apps.plots`), Table 1 (:func:`table1_rows`,
:func:`write_table1`), ``metrics.json``, ``timeseries.csv``, ``config.toml`` and
``report.md``.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from coursekeeper.apps import plots
from coursekeeper.apps.config import dumps_config
from coursekeeper.apps.output_folder import OutputFolder
from coursekeeper.apps.paper import READING_SHORT
from coursekeeper.apps.scenario import Scenario

METRIC_COLUMNS = ("yaw_cost", "rudder_cost", "psi_rms_deg", "psi_max_deg", "delta_rms_deg",
                  "delta_max_deg", "saturated_fraction", "rudder_travel_deg",
                  "ndo_error_fraction")


def table1_rows(document: dict) -> list:
    """The rows of Table 1: one per law and reading of the rudder arm, labelled.

    Without ``readings`` (``coursekeeper simulate``) one row per law. Each row is a dict
    with ``label`` (the row's name in ``table1.md``), ``controller``, ``metrics`` (the
    headline seed's), and for a reading also ``reading``, ``rudder_arm_m`` and
    ``over_seeds`` (:func:`~coursekeeper.apps.claims.seed_costs` of the law); with ``real_gear``
    (:func:`~coursekeeper.apps.real_gear.real_gear_runs`) then one row per law on that gear with
    the paper's settings
    and one fitted to the gear (``gear``: ``"paper_settings"`` or ``"fitted"``; ``reading``
    ``"gear_"`` and that; the main reading's arm). Further
    rows of the same form may be appended before :func:`write_table1`.

    Parameters
    ----------
    document : dict
        The ``metrics.json`` content (:func:`~coursekeeper.apps.paper.metrics_document`).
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
        What was run (:func:`~coursekeeper.apps.scenario.build_scenario`).
    results : dict of str to SimulationResult
        The runs, by controller name (:func:`~coursekeeper.apps.scenario_runs.run_scenario`).
    document : dict
        The ``metrics.json`` content (:func:`~coursekeeper.apps.paper.metrics_document`).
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
        What was run (:func:`~coursekeeper.apps.scenario.build_scenario`).
    results : dict of str to SimulationResult
        The runs, by controller name (:func:`~coursekeeper.apps.scenario_runs.run_scenario`).
    document : dict
        The ``metrics.json`` content (:func:`~coursekeeper.apps.paper.metrics_document`).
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


__all__ = ["METRIC_COLUMNS", "SEED_COST_COLUMNS", "table1_rows", "write_paper_files",
           "write_paper_outputs", "write_table1"]
