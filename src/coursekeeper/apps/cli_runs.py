"""The commands that run simulations and write files: ``paper``, ``simulate``,
``manoeuvres``, ``identify``, ``hydro`` and ``bench``.

Their options are checked by the field checks of :mod:`coursekeeper.validation` (the
scenario options with the configuration, :func:`coursekeeper.apps.cli_args._config_from_args`).
"""

from __future__ import annotations

import json

from coursekeeper.apps.cli_args import UsageError, _config_from_args, _needs
from coursekeeper.validation import Integer, Number

PAPER_MIN_DURATION_S = 20.0
"""Shortest run ``paper`` judges the claims on, s: the convergence claim compares the
settling times of a 10 deg course change (about 8 s), and the costs need more than two
wave periods (T1 = 8 s)."""


def _cmd_paper(args, say):
    from coursekeeper.apps.output_folder import OutputFolder
    from coursekeeper.apps.paper import run_paper
    from coursekeeper.apps.paper_outputs import write_paper_files
    from coursekeeper.apps.report import format_ours, render_report
    from coursekeeper.apps.report_experiments import experiment_figures, run_experiments

    Integer(1, 100)("--report-seeds", args.report_seeds)
    Integer(2, 1000)("--claim-seeds", args.claim_seeds)
    config = _config_from_args(args)
    duration = config["simulation"]["duration_s"]
    if duration < PAPER_MIN_DURATION_S:
        raise UsageError(f"paper judges the claims over each run: simulation.duration_s "
                         f"(--duration) {duration:g} s is shorter than "
                         f"{PAPER_MIN_DURATION_S:g} s (a 10 deg course change settles in "
                         f"about 8 s, a wave period is 8 s); run short cases with simulate")
    if duration < 300.0:
        say(f"warning: the claims are judged on {duration:g} s runs (Section IV's are 600 s); "
            f"their intervals are wide")
    if config["simulation"]["plant"] != "1dof":
        raise UsageError("paper reproduces Section IV on the 1-DOF model (simulation.plant = "
                         "'1dof'); run the truth model with: coursekeeper simulate --plant 4dof")
    if config["sea"].get("follow_heading"):
        raise UsageError("paper reproduces Section IV at the paper's fixed encounter angle "
                         "(sea.follow_heading = false); steer in loads that follow the "
                         "heading with: coursekeeper simulate")
    with OutputFolder(args.out, "paper", overwrite=args.overwrite) as staging:
        scenario, results, document = run_paper(config, progress=say, seeds=args.claim_seeds)
        seeds = tuple(range(config["sea"]["seed"], config["sea"]["seed"] + args.report_seeds))
        first = config["sea"]["seed"]
        exp = run_experiments(scenario.config, seeds=seeds, progress=say,  # the main reading
                              claim_seeds=range(first, first + args.claim_seeds))
        document["report_experiments"] = exp
        write_paper_files(staging, scenario, results, document,
                          render_report(document, exp, scenario.config),
                          extra_figures=experiment_figures(exp))
    out = args.out
    for c in document["claims"]:
        say(f"claim: {c['claim']}: paper {c['paper']}, ours {format_ours(c)} "
            f"-> {'holds' if c['holds'] else 'does not hold'}")
    for c in document.get("claims_skipped", []):
        say(f"claim not judged: {c['claim']}: {c['reason']}")
    say(f"wrote {out}")


def _cmd_simulate(args, say):
    from coursekeeper.apps.output_folder import OutputFolder
    from coursekeeper.apps.paper import metrics_document
    from coursekeeper.apps.paper_outputs import write_paper_files
    from coursekeeper.apps.scenario import build_scenario
    from coursekeeper.apps.scenario_runs import controller_metrics, run_scenario
    from coursekeeper.units import wrap_angle

    config = _config_from_args(args)
    scenario = build_scenario(config)
    with OutputFolder(args.out, "simulate", overwrite=args.overwrite) as staging:
        results = run_scenario(scenario, progress=say)
        metrics = controller_metrics(results)
        step = float(wrap_angle(scenario.setpoint_heading - scenario.psi0))  # 350 deg is -10
        if step != 0.0:
            for name, res in results.items():
                m = res.metrics(step_change=step)
                metrics[name].update({k: m[k] for k in ("rise_time_s", "overshoot_pct",
                                                        "settling_time_s")})
        document = metrics_document(scenario, metrics, [])
        summary = [_run_summary(name, metrics[name], step) for name in results]
        lines = ["# Simulation", "", f"Configuration: see config.toml. Controllers: "
                 f"{', '.join(results)}.", "", *[f"* {line}" for line in summary], "",
                 "See table1.md for the metrics.", ""]
        write_paper_files(staging, scenario, results, document, "\n".join(lines), paper=False)
    for line in summary:
        say(line)
    say(f"wrote {args.out}")


def _run_summary(name, m, step) -> str:
    """One line of a simulate run's metrics, rounded; the step response after a change."""
    import math

    def num(key, fmt, unit, never="never"):
        v = m.get(key)
        return never if v is None or not math.isfinite(v) else f"{v:{fmt}} {unit}"

    text = (f"{name}: heading error RMS {num('psi_rms_deg', '.2f', 'deg')}, rudder RMS "
            f"{num('delta_rms_deg', '.1f', 'deg')}")
    if step != 0.0:
        text += (f"; {math.degrees(step):+.1f} deg change: rise time "
                 f"{num('rise_time_s', '.1f', 's')}, overshoot "
                 f"{num('overshoot_pct', '.1f', '%', 'n/a')}, settling time "
                 f"{num('settling_time_s', '.1f', 's')}")
    return text


def _cmd_manoeuvres(args, say):
    from coursekeeper.apps.manoeuvres import manoeuvre_report

    doc = manoeuvre_report(args.out, overwrite=args.overwrite, progress=say)
    for label, d in doc.items():
        ok = all(row["passes"] for row in d["imo"].values())
        say(f"{label}: tactical diameter {d['tactical_diameter_m']:.0f} m, "
            f"IMO criteria {'met' if ok else 'NOT met'}")
    say(f"wrote {args.out}")


def _cmd_identify(args, say):
    from coursekeeper.apps.config import dumps_config
    from coursekeeper.apps.identify import run_identify, write_new_file

    Number(0.01, 100.0, unit="s")("--smoothing", args.smoothing)
    from coursekeeper.apps.output_folder import IDENTIFY_HEADER, check_output_file, first_line

    check_output_file(args.out, "--out", overwrite=args.overwrite,  # before any work
                      written_by=lambda f: first_line(f).startswith(IDENTIFY_HEADER),
                      what="a configuration written by coursekeeper identify")
    doc = run_identify(args.log, controller=args.controller, method=args.method,
                       smoothing=args.smoothing, quadratic=not args.linear, progress=say)
    fit = doc.pop("_fit")
    header = (f"{IDENTIFY_HEADER} ({args.method}) from {args.log}\n"
              f"# a4 and the speed stay the configured vessel's; use with --config\n")
    write_new_file(args.out, header + dumps_config(doc["config"]), overwrite=args.overwrite)
    ci = fit.intervals()
    for k in ("a1", "a2", "a3", "K", "T"):
        say(f"{k} = {getattr(fit, k):.5g} [{ci[k][0]:.5g}, {ci[k][1]:.5g}]")
    say(f"wrote {args.out}")
    if args.json:
        print(json.dumps(doc, indent=2))


def _grid(text, option, low, high):
    """``MIN:MAX:N`` of an option as an evenly spaced grid within [low, high]."""
    import numpy as np

    try:
        lo, hi, n = text.split(":")
        lo, hi, n = float(lo), float(hi), int(n)
    except ValueError:
        raise UsageError(f"{option} must be MIN:MAX:N, got {text!r}") from None
    if not (low <= lo and hi <= high and (lo < hi if n > 1 else lo == hi) and 1 <= n <= 500):
        raise UsageError(f"{option} must have {low} <= MIN < MAX <= {high} and 1 <= N <= 500, "
                         f"got {text!r}")
    return np.linspace(lo, hi, n)


def _cmd_hydro(args, say):

    from coursekeeper.apps.output_folder import check_output_file, is_bem_table
    from coursekeeper.ship.hull import NAVAL_VESSEL_X_ORIGIN_FROM_AP, load_sections_csv
    from coursekeeper.waves.bem import compute_table, save_table

    out = check_output_file(args.out, "--out", overwrite=args.overwrite,
                            written_by=is_bem_table,
                            what="an excitation table written by coursekeeper hydro")
    if out.parent and not out.parent.is_dir():
        raise UsageError(f"--out: no folder {out.parent}")
    omegas = _grid(args.omega, "--omega", 1e-3, 20.0)
    headings = _grid(args.headings, "--headings", 0.0, 180.0)
    try:
        panels = tuple(int(v) for v in args.panels.split(","))
    except ValueError:
        panels = ()
    if len(panels) != 3 or not all(1 <= p <= 400 for p in panels):
        raise UsageError(f"--panels must be NX,NY,NZ with each in [1, 400], got {args.panels!r}")
    Number(500.0, 1100.0, unit="kg/m^3")("--rho", args.rho)
    if args.x_origin is not None:
        Number(-500.0, 500.0, unit="m")("--x-origin", args.x_origin)
    hull = None
    if args.hull_csv is not None:
        origin = NAVAL_VESSEL_X_ORIGIN_FROM_AP if args.x_origin is None else args.x_origin
        try:
            hull = load_sections_csv(args.hull_csv, x_origin_from_ap=origin)
        except OSError as exc:
            raise UsageError(f"--hull-csv: cannot read {args.hull_csv}: {exc}") from None
    _needs("capytaine", "hydro", "bem")
    say(f"hydro: {len(omegas)} frequencies x {len(headings)} headings, "
        f"{'mesh ' + args.mesh if args.mesh else (hull.name if hull else 'naval vessel')}")
    doc = compute_table(hull, mesh_file=args.mesh,
                        mesh_x_origin=0.0 if args.x_origin is None else args.x_origin,
                        omegas=omegas, headings_deg=headings, resolution=panels, lid=args.lid,
                        rho=args.rho, progress=not args.quiet)
    save_table(doc, out)
    say(f"hydro: {doc['meta']['hull_panels']} hull + {doc['meta']['lid_panels']} lid panels, "
        f"solved in {doc['meta']['solve_seconds']:.1f} s; wrote {out}")


def _cmd_config(args, say):
    """``coursekeeper config schema``: the configuration's JSON Schema; ``config table``:
    the Markdown reference table generated from it (docs/configuration.md)."""
    from coursekeeper.apps.config import json_schema, reference_table

    if args.what == "schema":
        print(json.dumps(json_schema(), indent=2))
    else:
        print(reference_table(), end="")


_BENCH_DURATION = Number(0.0, 3600.0, low_open=True, unit="s")


def _cmd_bench(args, say):
    mode = ("--targets" if args.targets else "--env" if args.env
            else "--campaign" if args.campaign else None)
    unused = {"--targets": ("--env", "--campaign"),
              "--env": ("--campaign", "--ships", "--duration", "--runs"),
              "--campaign": ("--ships",), None: ("--runs",)}[mode]
    given = [flag for flag in unused if getattr(args, flag[2:]) not in (None, False)]
    if given:
        raise UsageError(f"bench {mode or '(batch engine)'} does not use {', '.join(given)}"
                         + ("" if mode else ": --runs sets the --campaign and --targets "
                            "benchmarks"))
    ships = 2000 if args.ships is None else args.ships
    duration = 60.0 if args.duration is None else args.duration
    if args.targets:
        _needs("gymnasium", "bench --targets", "rl")
        from coursekeeper.apps.bench import format_targets, run_targets_benchmark

        runs = 5000 if args.runs is None else args.runs
        Integer(1, 1_000_000)("--ships", ships)
        Integer(1, 1_000_000)("--runs", runs)
        _BENCH_DURATION("--duration", duration)
        result = run_targets_benchmark(ships=ships, duration=duration, runs=runs)
        print(json.dumps(result) if args.json else format_targets(result))
        return
    if args.env:
        _needs("gymnasium", "bench --env", "rl")
        from coursekeeper.apps.bench import run_env_benchmark

        print(json.dumps(run_env_benchmark(), indent=None if args.json else 2))
        return
    if args.campaign:
        from coursekeeper.apps.bench import run_campaign_benchmark

        runs = 5000 if args.runs is None else args.runs
        Integer(1, 1_000_000)("--runs", runs)
        _BENCH_DURATION("--duration", duration)
        result = run_campaign_benchmark(runs=runs, duration=duration,
                                        four_dof_runs=min(500, runs))
        print(json.dumps(result, indent=None if args.json else 2))
        return
    try:
        from coursekeeper.apps.bench import run_benchmark
    except ImportError as exc:
        raise UsageError(f"bench: the benchmark needs the batch engine ({exc})") from None
    Integer(1, 1_000_000)("--ships", ships)
    _BENCH_DURATION("--duration", duration)
    result = run_benchmark(ships=ships, duration=duration)
    print(json.dumps(result, indent=None if args.json else 2))


__all__ = ["PAPER_MIN_DURATION_S"]
