"""Command line: ``coursekeeper paper``, ``simulate``, ``campaign``, ``manoeuvres``, ``bench``,
``autopilot`` and ``shipsim`` (NMEA 0183 over UDP), ``hydro`` (BEM excitation table),
``identify`` (eq 9 from a log).

Bad input exits with code 2 and one line per problem naming the option or key,
without a traceback and before any output folder is created.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from coursekeeper.autopilots.registry import NAMES as CONTROLLER_NAMES
from coursekeeper.validation import InputError

OPTION_KEYS = {
    # option dest: (section, key)
    "seed": ("sea", "seed"), "hs": ("sea", "hs_m"), "period": ("sea", "period_s"),
    "heading": ("sea", "heading_deg"), "spectrum": ("sea", "spectrum"),
    "components": ("sea", "components"), "disturbance": ("sea", "disturbance"),
    "speed": ("vessel", "speed_kn"), "duration": ("simulation", "duration_s"),
    "dt": ("simulation", "dt_s"), "output_dt": ("simulation", "output_dt_s"),
    "integrator": ("simulation", "integrator"), "setpoint": ("simulation", "setpoint_deg"),
    "max_angle": ("actuator", "max_angle_deg"), "plant": ("simulation", "plant"),
    "gear_rate": ("actuator", "max_rate_deg_s"), "gear_lag": ("actuator", "time_constant_s"),
    "wave_filter": ("wave_filter", "enabled"), "psi0": ("simulation", "psi0_deg"),
    "reference_model": ("reference_model", "enabled"),
    "turn_rate": ("reference_model", "max_rate_deg_s"),
    "turn_radius": ("reference_model", "turn_radius_m"),
}


PAPER_MIN_DURATION_S = 20.0
"""Shortest run ``paper`` judges the claims on, s: the convergence claim compares the
settling times of a 10 deg course change (about 8 s), and the costs need more than two
wave periods (T1 = 8 s)."""

OPTION_ALIASES = {"--rudder-limit": "--max-angle"}
"""Older option names still accepted: old -> the name of the configuration key's concept."""


class UsageError(InputError):
    """Bad command-line input: printed as one line per problem, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: same exit code 2, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def _controllers(text):
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(f"an empty name in {text!r} (a comma list such as "
                                         f"smc,asmc_ndo)")
    return names


def _strict(kind):
    """``int`` or ``float`` without Python's digit separators: ``1_0`` is refused (Python
    reads it as 10)."""
    def parse(text):
        if "_" in text:
            raise argparse.ArgumentTypeError(f"invalid {kind.__name__} value: {text!r}")
        try:
            return kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid {kind.__name__} value: "
                                             f"{text!r}") from None
    parse.__name__ = kind.__name__
    return parse


def _strict_numbers(parser):
    """Every ``int`` and ``float`` option of ``parser`` and its subcommands read by
    :func:`_strict`."""
    for action in parser._actions:
        if action.type in (int, float):
            action.type = _strict(action.type)
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _strict_numbers(sub)


def _add_scenario_options(p):
    p.add_argument("--config", help="TOML configuration file (defaults: the paper's Section IV)")
    p.add_argument("--out", default="results", help="output folder (default: results); "
                   "made if missing, refused if it holds anything coursekeeper did not write")
    p.add_argument("--overwrite", action="store_true",
                   help="replace a previous output of the same command in --out")
    p.add_argument("--seed", type=int, help="sea realisation seed")
    p.add_argument("--hs", type=float, help="significant wave height, m")
    p.add_argument("--period", type=float, help="wave period, s (T1 for ITTC, Tp otherwise)")
    p.add_argument("--heading", type=float, help="encounter angle, deg (180 = head seas)")
    p.add_argument("--spectrum", help="ittc | pm | jonswap")
    p.add_argument("--components", type=int, help="number of wave components")
    p.add_argument("--speed", type=float, help="ship speed, kn")
    p.add_argument("--duration", type=float, help="simulated time, s")
    p.add_argument("--dt", type=float, help="RK4 step, s")
    p.add_argument("--output-dt", dest="output_dt", type=float, help="stored sample step, s")
    p.add_argument("--integrator", help="rk4 | solve_ivp")
    p.add_argument("--disturbance", help="auto | strip | rao | bem (wave yaw moment source: "
                   "strip theory, VERES RAO table, capytaine BEM table; auto: rao for the "
                   "naval vessel, strip for your own)")
    p.add_argument("--controllers", type=_controllers,
                   help="comma list of " + ",".join(CONTROLLER_NAMES))
    p.add_argument("--setpoint", type=float, help="heading setpoint, deg (heading change)")
    p.add_argument("--psi0", type=float, help="initial heading, deg (a heading change is "
                   "--setpoint minus --psi0)")
    p.add_argument("--max-angle", "--rudder-limit", dest="max_angle", type=float,
                   help="rudder limit, deg (--rudder-limit: its older name)")
    p.add_argument("--gear-rate", dest="gear_rate", type=float,
                   help="steering gear rate limit, deg/s (SOLAS minimum about 2.3; default: "
                   "ideal rudder)")
    p.add_argument("--gear-lag", dest="gear_lag", type=float,
                   help="steering gear time constant, s (default: none)")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    _name_config_keys(p)


def _name_config_keys(p):
    """Append to each scenario option's help the configuration key it sets."""
    for action in p._actions:
        if action.dest in OPTION_KEYS and action.help:
            section, key = OPTION_KEYS[action.dest]
            action.help += f" [{section}.{key}]"
        elif action.dest == "controllers" and action.help:
            action.help += " [simulation.controllers]"


def _add_reference_options(p, text):
    p.add_argument("--reference-model", dest="reference_model", action="store_const",
                   const=True, help=text)
    p.add_argument("--turn-rate", dest="turn_rate", type=float,
                   help="reference model's turn-rate limit, deg/s (reference_model."
                   "max_rate_deg_s, default 1; implies --reference-model)")
    p.add_argument("--turn-radius", dest="turn_radius", type=float,
                   help="reference model's turn radius, m (reference_model.turn_radius_m; "
                   "replaces --turn-rate: rate = speed / radius; implies --reference-model)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``coursekeeper`` command and its subcommands (``paper``,
    ``simulate``, ``campaign``, ``manoeuvres``, ``autopilot``, ``shipsim`` ...)."""
    from coursekeeper import __version__

    parser = _Parser(prog="coursekeeper", description="Ship course-keeping autopilots: "
                     "SMC, ASMC, ASMC+NDO and PID on a naval vessel in an ITTC sea.")
    parser.add_argument("--version", action="version", version=f"coursekeeper {__version__}",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    paper = sub.add_parser("paper", help="reproduce the paper's Section IV (figures, "
                           "Table 1, metrics, report)")
    _add_scenario_options(paper)
    paper.add_argument("--report-seeds", dest="report_seeds", type=int, default=3,
                       help="seeds per point of the report's sweeps (default 3)")
    paper.add_argument("--claim-seeds", dest="claim_seeds", type=int, default=8,
                       help="sea realisations each claim is judged over, in each reading of "
                       "the rudder arm (default 8, at least 2)")
    sim = sub.add_parser("simulate", help="one run of any configuration")
    _add_scenario_options(sim)
    sim.add_argument("--plant", help="1dof (eq 9, default) | 4dof (surge-sway-roll-yaw truth "
                     "model in RAO wave forces)")
    sim.add_argument("--wave-filter", dest="wave_filter", action="store_const", const=True,
                     help="feed every autopilot the wave filter's LF heading and rate "
                     "([wave_filter] settings; docs/wave_filter.md)")
    _add_reference_options(sim, "turn to --setpoint through the course-changing reference "
                           "model instead of a step ([reference_model] settings; "
                           "docs/course_changing.md)")
    camp = sub.add_parser("campaign", help="many runs over a grid/random sample of conditions "
                          "(resumable; local or Dask)")
    camp.add_argument("config", help="campaign TOML file")
    camp.add_argument("--out", required=True, help="output folder (resumes if it holds "
                      "this campaign)")
    camp.add_argument("--overwrite", action="store_true",
                      help="start over in an --out that holds another campaign")
    camp.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. "
                      "tcp://10.0.0.5:8786")
    camp.add_argument("--workers", type=int, help="start a local Dask cluster of N workers")
    camp.add_argument("--quiet", action="store_true", help="no progress bar")
    man = sub.add_parser("manoeuvres", help="turning circle and zig-zags of both plant "
                         "models with the IMO criteria")
    man.add_argument("--out", default="manoeuvres", help="output folder (default: "
                     "manoeuvres)")
    man.add_argument("--overwrite", action="store_true",
                     help="replace a previous manoeuvres output in --out")
    man.add_argument("--quiet", action="store_true", help="no progress messages")
    ap = sub.add_parser("autopilot", help="real-time autopilot on NMEA 0183 over UDP "
                        "(HDT/HDG, ROT, RSA, HSC in; ROR out)")
    ap.add_argument("--listen", default="127.0.0.1:10110", help="HOST:PORT to receive "
                    "sentences on (default 127.0.0.1:10110, this machine; 0.0.0.0:PORT for "
                    "every interface)")
    ap.add_argument("--allow", metavar="ADDR,...", help="senders read, comma list of IP "
                    "addresses or networks (default: this machine only, 127.0.0.1 and ::1)")
    ap.add_argument("--accept-hsc", dest="accept_hsc", action="store_true",
                    help="take HSC heading commands from allowed senders as the setpoint "
                    "(default: ignored); each change is logged and raises an ALR alarm")
    for flag, what in (("--heading-talker", "HDT/HDG"), ("--rate-talker", "ROT"),
                       ("--rudder-talker", "RSA")):
        ap.add_argument(flag, metavar="TALKER,...", help=f"read {what} only from these "
                        f"talkers, comma list (e.g. HE,HC; default: any)")
    for flag, what in (("heading", "HDT/HDG"), ("rate", "ROT"), ("rudder", "RSA"),
                       ("setpoint", "HSC")):
        ap.add_argument(f"--{flag}-source", metavar="SOURCE", help=f"the one source of {what}: "
                        f"TALKER/SENTENCE[/s:TAG][@HOST[:PORT]] (e.g. HE/HDT@10.0.0.5:4000, "
                        f"II/HDT/s:GP0001); other sources are compared and alarmed, never "
                        f"read (default: the first valid source seen)")
        if flag != "setpoint":
            ap.add_argument(f"--{flag}-backup", metavar="SOURCE", help=f"a backup source of "
                            f"{what}, taken only on the operator's 'use backup {flag}' typed "
                            f"on standard input")
    ap.add_argument("--model-test", dest="model_test", action=argparse.BooleanOptionalAction,
                    default=True,
                    help="test every heading and rate-of-turn sample against the steering "
                    "model and the rudder (docs/nmea.md); a refused sample stops the steering "
                    "until the operator types 'resume' (default: on; it needs RSA or "
                    "--gear-rate to test)")
    ap.add_argument("--max-setpoint-rate", dest="max_setpoint_rate", type=float,
                    help="fastest change of the setpoint steered, deg/s: a new HSC (or "
                    "setpoint) is approached at this rate (default: the ship's steady turn rate "
                    "at full rudder, 5.2 deg/s for the naval vessel)")
    ap.add_argument("--max-rot", dest="max_rot", type=float, help="largest rate of turn "
                    "read, deg/min (default: 3 times the design model's steady turn at "
                    "full rudder)")
    ap.add_argument("--send", required=True, help="HOST:PORT the rudder orders go to")
    ap.add_argument("--controller", default="asmc_ndo", help=" | ".join(CONTROLLER_NAMES))
    ap.add_argument("--config", help="TOML configuration (controller settings, design model)")
    ap.add_argument("--wave-filter", dest="wave_filter", action="store_true",
                    help="steer on the wave filter's LF heading and rate ([wave_filter] "
                    "settings of --config; docs/wave_filter.md)")
    ap.add_argument("--gear-rate", dest="gear_rate", type=float,
                    help="the ship's steering gear rate limit, deg/s: the law is fitted to "
                    "it (docs/steering_gear.md) [actuator.max_rate_deg_s]")
    ap.add_argument("--gear-lag", dest="gear_lag", type=float,
                    help="the ship's steering gear time constant, s [actuator.time_constant_s]")
    _add_reference_options(ap, "turn to each new setpoint (an accepted HSC) through the "
                           "course-changing reference model, which the law feeds forward "
                           "([reference_model] settings of --config)")
    ap.add_argument("--setpoint", type=float, help="heading setpoint, deg true (default: the "
                    "heading when it engages; an accepted HSC overrides)")
    ap.add_argument("--rate", type=float, default=20.0, help="control rate, Hz (default 20)")
    ap.add_argument("--duration", type=float, help="stop after this many seconds")
    ap.add_argument("--timeout", type=float, default=1.0,
                    help="sensor age beyond which it stops steering, s (default 1)")
    ap.add_argument("--log", help="CSV file to record t, heading, rate of turn, rudder and "
                    "order while steering (for coursekeeper identify); refused if it exists "
                    "unless --overwrite")
    ap.add_argument("--overwrite", action="store_true", help="replace an existing --log file")
    ap.add_argument("--quiet", action="store_true", help="no status lines")
    _add_link_options(ap)
    ship = sub.add_parser("shipsim", help="simulated ship on NMEA 0183 over UDP (sends HDT, "
                          "ROT, RSA and its position, RMC, GGA, VTG; obeys ROR), for trying "
                          "an autopilot")
    ship.add_argument("--listen", default="127.0.0.1:10111", help="HOST:PORT for rudder "
                      "orders (default 127.0.0.1:10111, this machine)")
    ship.add_argument("--allow", metavar="ADDR,...", help="senders obeyed, comma list of "
                      "IP addresses or networks (default: this machine only, 127.0.0.1 "
                      "and ::1)")
    ship.add_argument("--send", required=True, help="HOST:PORT the sensor sentences go to")
    ship.add_argument("--config", help="TOML configuration (vessel, sea, actuator)")
    for flag, kind, text in (("--seed", int, "sea realisation seed"),
                             ("--hs", float, "significant wave height, m"),
                             ("--period", float, "wave period, s"),
                             ("--heading", float, "encounter angle, deg (180 = head seas)"),
                             ("--spectrum", str, "ittc | pm | jonswap"),
                             ("--components", int, "number of wave components"),
                             ("--disturbance", str, "strip | rao | bem"),
                             ("--speed", float, "ship speed, kn"),
                             ("--duration", float, "stop after this many seconds"),
                             ("--dt", float, "RK4 step, s (default: 1/rate in steps of at "
                              "most 0.05 s)")):
        ship.add_argument(flag, type=kind, help=text)
    ship.add_argument("--start", metavar="LAT,LON", help="start position, deg (north and "
                      "east positive; default 63.44,10.40): the ship sends RMC, GGA and VTG "
                      "of a simulated fix once a second, dead-reckoned along its heading")
    ship.add_argument("--no-position", dest="no_position", action="store_true",
                      help="send no position sentences (RMC, GGA, VTG)")
    ship.add_argument("--max-angle", "--rudder-limit", dest="max_angle", type=float,
                      help="rudder limit, deg (--rudder-limit: its older name)")
    ship.add_argument("--gear-rate", dest="gear_rate", type=float,
                      help="steering gear rate limit, deg/s (SOLAS minimum about 2.3; default: "
                      "ideal rudder)")
    ship.add_argument("--gear-lag", dest="gear_lag", type=float,
                      help="steering gear time constant, s (default: none)")
    ship.add_argument("--plant", help="1dof (eq 9, default) | 4dof (surge-sway-roll-yaw truth "
                      "model in RAO wave forces)")
    ship.add_argument("--quiet", action="store_true", help="no status lines")
    ship.add_argument("--psi0", type=float, default=10.0, help="initial heading, deg")
    ship.add_argument("--rate", type=float, default=20.0, help="sentence rate, Hz (default 20)")
    ship.add_argument("--heading-noise", dest="heading_noise", type=float, default=0.0,
                      help="gyro noise, standard deviation in deg (default 0)")
    ship.add_argument("--rot-noise", dest="rot_noise", type=float, default=0.0,
                      help="rate-of-turn noise, standard deviation in deg/min (default 0)")
    ship.add_argument("--order-timeout", dest="order_timeout", type=float, default=2.0,
                      help="watchdog: with no valid rudder order (ROR status A) for this "
                      "long, s, the rudder goes amidships and the ship sends an ALR alarm "
                      "(default 2)")
    ship.add_argument("--noise-seed", dest="noise_seed", type=int, default=0,
                      help="seed of the sensor noise (default 0)")
    _add_link_options(ship)
    hydro = sub.add_parser("hydro", help="BEM wave excitation table of a hull (capytaine; "
                           "pip install 'coursekeeper[bem]')")
    hydro.add_argument("--out", required=True, help="JSON table to write (read by "
                       "sea.bem_table)")
    hydro.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    src = hydro.add_mutually_exclusive_group()
    src.add_argument("--hull-csv", dest="hull_csv", help="section table CSV (x,breadth,draught; "
                     "x from the AP); default: the naval vessel's stand-in hull")
    src.add_argument("--mesh", help="mesh file capytaine reads (x forward, y port, z up, z = 0 "
                     "waterline); its immersed part is used")
    hydro.add_argument("--x-origin", dest="x_origin", type=float, default=None,
                       help="body origin: from the AP for --hull-csv (default 23.79 m), or its "
                       "x in the mesh file's coordinates for --mesh (default 0)")
    hydro.add_argument("--omega", default="0.2:3.0:41",
                       help="wave frequencies MIN:MAX:N, rad/s (default 0.2:3.0:41)")
    hydro.add_argument("--headings", default="0:180:13",
                       help="encounter angles MIN:MAX:N, deg (0 following, 180 head seas; "
                       "default 0:180:13)")
    hydro.add_argument("--panels", default="60,8,4",
                       help="panels NX,NY,NZ along, across, down (sections; default 60,8,4)")
    hydro.add_argument("--rho", type=float, default=1014.0, help="water density, kg/m^3")
    hydro.add_argument("--no-lid", dest="lid", action="store_false",
                       help="no waterplane lid (irregular frequencies are then not removed)")
    hydro.add_argument("--quiet", action="store_true", help="no progress bar")
    ident = sub.add_parser("identify", help="identify eq 9 (a1, a2, a3; Nomoto K, T) from a "
                           "log: simulate/manoeuvres timeseries.csv or autopilot --log")
    ident.add_argument("log", help="CSV log (t_s, [NAME_]psi_deg, r_deg_s, delta_deg)")
    ident.add_argument("--controller", help="column prefix when the log holds several runs "
                       "(a controller, or a manoeuvre such as zigzag20_1dof)")
    ident.add_argument("--method", default="output_error", help="output_error (default) | "
                       "equation_error: the estimate written to --out")
    ident.add_argument("--smoothing", type=float, default=1.0, help="equation-error filter "
                       "kernel, standard deviation in s (default 1)")
    ident.add_argument("--linear", action="store_true", help="hold a2 at 0 (records with "
                       "small rates of turn)")
    ident.add_argument("--out", default="identified.toml", help="configuration to write "
                       "(default identified.toml; refused if it exists unless --overwrite)")
    ident.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    ident.add_argument("--json", action="store_true", help="print the estimates and their "
                       "95 %% intervals as one JSON object")
    ident.add_argument("--quiet", action="store_true", help="no progress messages")
    bench = sub.add_parser("bench", help="measure simulation speed")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument("--ships", type=int,
                       help="ships simulated side by side in the batch engine (default 2000; "
                       "not with --env or --campaign)")
    bench.add_argument("--duration", type=float,
                       help="simulated time per ship, s (default 60; not with --env)")
    bench.add_argument("--env", action="store_true",
                       help="time the Gymnasium environment against Pendulum-v1 instead")
    bench.add_argument("--campaign", action="store_true",
                       help="time a campaign of --runs runs of --duration s end to end "
                       "against the bare batch engine on the same runs instead")
    bench.add_argument("--runs", type=int,
                       help="runs of the --campaign benchmark (default 5000; its 4-DOF part "
                       "runs at most 500 of them); only with --campaign")
    _strict_numbers(parser)
    return parser


def option_table() -> str:
    """The Markdown table of scenario options and the configuration keys they set.

    One name per concept: an option is its key without the unit (``--hs`` sets
    ``sea.hs_m``); older names still accepted are listed beside the current ones
    (:data:`OPTION_ALIASES`).
    """
    sim = build_parser()._subparsers._group_actions[0].choices["simulate"]
    old = {new: alias for alias, new in OPTION_ALIASES.items()}
    rows = ["| option | configuration key | also accepted |", "|---|---|---|"]
    for action in sim._actions:
        if action.dest in OPTION_KEYS or action.dest == "controllers":
            flag = max((o for o in action.option_strings if o not in OPTION_ALIASES), key=len)
            section, key = OPTION_KEYS.get(action.dest, ("simulation", "controllers"))
            rows.append(f"| `{flag}` | `{section}.{key}` | "
                        f"{'`' + old[flag] + '`' if flag in old else '-'} |")
    return "\n".join(rows)


def _config_from_args(args, skip=()) -> dict:
    """The checked configuration of ``--config`` and the scenario options (but ``skip``)."""
    from coursekeeper.apps.config import merge, read_toml, validate

    # the file is validated together with the options, once: an option may settle what
    # the file left to its default (sea.disturbance = "auto" follows [vessel])
    config = read_toml(args.config, "config") if args.config is not None else {}
    overrides = {}
    for dest, (section, key) in OPTION_KEYS.items():
        value = None if dest in skip else getattr(args, dest, None)
        if value is not None:
            overrides.setdefault(section, {})[key] = value
    if getattr(args, "controllers", None) is not None:
        overrides.setdefault("simulation", {})["controllers"] = args.controllers
    reference = _reference_overrides(args)
    if reference:
        overrides["reference_model"] = reference
    return validate(merge(config, overrides))


def _reference_overrides(args) -> dict:
    """The ``[reference_model]`` keys of ``--reference-model``, ``--turn-rate`` and
    ``--turn-radius`` (any of them absent from ``args``: none); a turn option implies
    ``--reference-model``."""
    out = {OPTION_KEYS[dest][1]: getattr(args, dest)
           for dest in ("reference_model", "turn_rate", "turn_radius")
           if getattr(args, dest, None) is not None}
    if set(out) - {"enabled"}:
        out.setdefault("enabled", True)
    return out


def _option_names(problems):
    """Name the command-line option beside the configuration key it set."""
    flags = {f"{s}.{k}": "--" + d.replace("_", "-") for d, (s, k) in OPTION_KEYS.items()}
    flags["simulation.controllers"] = "--controllers"
    out = []
    for p in problems:
        key = next((k for k in flags if p.startswith(k + " ")), None)
        out.append(f"{p} (option {flags[key]} or key {key})" if key else p)
    return out


def _cmd_paper(args, say):
    from coursekeeper.apps.output_folder import OutputFolder
    from coursekeeper.apps.paper import run_paper
    from coursekeeper.apps.paper_outputs import write_paper_files
    from coursekeeper.apps.report import format_ours, render_report
    from coursekeeper.apps.report_experiments import experiment_figures, run_experiments

    if not 1 <= args.report_seeds <= 100:
        raise UsageError(f"--report-seeds must be in [1, 100], got {args.report_seeds}")
    if not 2 <= args.claim_seeds <= 1000:
        raise UsageError(f"--claim-seeds must be in [2, 1000], got {args.claim_seeds}")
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
    from coursekeeper.apps.config import build_scenario
    from coursekeeper.apps.output_folder import OutputFolder
    from coursekeeper.apps.paper import metrics_document
    from coursekeeper.apps.paper_outputs import write_paper_files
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


def _cmd_campaign(args, say):
    from coursekeeper.apps.campaign import campaign_folder, load_campaign, run_campaign

    if args.scheduler and args.workers:
        raise UsageError("give --scheduler or --workers, not both")
    if args.workers is not None and not 1 <= args.workers <= max_local_workers():
        raise UsageError(f"--workers must be in [1, {max_local_workers()}] (4 per CPU core "
                         f"of this machine), got {args.workers}")
    if args.scheduler is not None:
        _scheduler_address(args.scheduler)
    campaign = load_campaign(args.config)
    folder = campaign_folder(args.out, overwrite=args.overwrite)  # before any cluster starts
    client = cluster = None
    interrupt = _PersistentInterrupt()
    try:
        interrupt.install()
        if args.scheduler or args.workers:
            try:
                from distributed import Client, LocalCluster
            except ImportError:
                raise UsageError("--scheduler/--workers need dask: pip install "
                                 "'coursekeeper[dask]'") from None
            if args.scheduler:
                try:
                    client = Client(args.scheduler, timeout=SCHEDULER_TIMEOUT_S)
                except (OSError, TimeoutError, ValueError) as exc:
                    raise UsageError(f"--scheduler {args.scheduler}: cannot connect within "
                                     f"{SCHEDULER_TIMEOUT_S:g} s ({_one_line(exc)})") from None
            else:
                cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                       processes=True, host="127.0.0.1",
                                       dashboard_address=None)
                client = Client(cluster)
            say(f"dask: {client}")
        out = run_campaign(campaign, folder, client=client, progress=not args.quiet)
    except KeyboardInterrupt:
        interrupt.handled = True
        print("interrupted: finished chunks are kept; run the same command to resume",
              file=sys.stderr)
        _silence_cluster_logs()
        _close_quietly(client, cluster)
        client = cluster = None
        _close_half_started_clusters()
        raise
    finally:
        interrupt.handled = True
        _close_quietly(client, cluster)
        interrupt.restore()
    say(f"wrote {out}/runs.csv, summary.csv and figures")


class _PersistentInterrupt:
    """A Ctrl-C that is not lost: distributed runs code (a garbage-collection callback) in
    which a KeyboardInterrupt is swallowed ("Exception ignored in ..."), and the campaign
    then ran on to its end. The handler raises KeyboardInterrupt and, until the command
    has handled it, raises it again every second (``_thread.interrupt_main``)."""

    def __init__(self):
        self.handled = False
        self._old = None

    def install(self):
        import signal

        try:
            self._old = signal.signal(signal.SIGINT, self._on_sigint)
        except ValueError:  # not the main thread: Python's own handling
            self._old = None

    def restore(self):
        import signal

        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
            self._old = None

    def _on_sigint(self, signum, frame):
        import _thread
        import threading

        if not self.handled:
            timer = threading.Timer(1.0, lambda: None if self.handled
                                    else _thread.interrupt_main())
            timer.daemon = True
            timer.start()
        raise KeyboardInterrupt


SCHEDULER_TIMEOUT_S = 10.0
"""How long ``campaign --scheduler`` waits for the scheduler, s."""


def max_local_workers() -> int:
    """Most workers ``campaign --workers`` starts: 4 per CPU core (each is a process of
    about 150 MB; more only queue on the cores)."""
    import os

    return 4 * (os.cpu_count() or 1)


def _scheduler_address(text):
    """Refuse a ``--scheduler`` that is no ``[tcp://]HOST:PORT`` address, before connecting."""
    import re

    m = re.fullmatch(r"(?:(tcp|tls|inproc|ucx|ws|wss)://)?(\[[0-9a-fA-F:]+\]|[^:/\s]+):(\d+)",
                     text.strip())
    if m is None or not 0 < int(m.group(3)) < 65536:
        raise UsageError(f"--scheduler must be an address such as tcp://10.0.0.5:8786, got "
                         f"{text!r}")


def _silence_cluster_logs():
    """Mute the cluster's own shutdown noise once the user stopped it (workers cancelled
    mid-start: "Task exception was never retrieved", nanny warnings)."""
    import logging

    for name in ("asyncio", "distributed", "tornado"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


def _close_half_started_clusters():
    """Close, quietly, a local cluster a Ctrl-C caught while it was starting (not yet
    returned to us), and take back distributed's exit hook, which would otherwise close it
    again at exit and print its traceback (``AssertionError: Status.init``)."""
    import atexit

    _silence_cluster_logs()
    try:
        from distributed.deploy import spec
    except ImportError:  # pragma: no cover - no cluster was started without dask
        return
    for cluster in list(spec.SpecCluster._instances):
        _close_quietly(None, cluster)
    atexit.unregister(spec.close_clusters)


def _close_quietly(client, cluster):
    """Close the Dask client and local cluster; an interrupt (a second Ctrl-C) or an error
    of the shutdown itself (distributed's ``dictionary changed size during iteration``)
    ends it without a traceback."""
    for thing in (client, cluster):
        if thing is None:
            continue
        try:
            thing.close()
        except (Exception, KeyboardInterrupt):  # noqa: BLE001 - shutting down anyway
            pass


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

    if not 0.01 <= args.smoothing <= 100.0:  # also refuses NaN
        raise UsageError(f"--smoothing must be in [0.01, 100] s, got {args.smoothing}")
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
    if not 500.0 <= args.rho <= 1100.0:
        raise UsageError(f"--rho must be in [500, 1100] kg/m^3, got {args.rho}")
    if args.x_origin is not None:
        _in_range("--x-origin", args.x_origin, -500.0, 500.0, "m")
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


def _cmd_bench(args, say):
    mode = "--env" if args.env else "--campaign" if args.campaign else None
    unused = {"--env": ("--campaign", "--ships", "--duration", "--runs"),
              "--campaign": ("--ships",), None: ("--runs",)}[mode]
    given = [flag for flag in unused if getattr(args, flag[2:]) not in (None, False)]
    if given:
        raise UsageError(f"bench {mode or '(batch engine)'} does not use {', '.join(given)}"
                         + ("" if mode else ": --runs sets the --campaign benchmark"))
    ships = 2000 if args.ships is None else args.ships
    duration = 60.0 if args.duration is None else args.duration
    if args.env:
        _needs("gymnasium", "bench --env", "rl")
        from coursekeeper.apps.bench import run_env_benchmark

        print(json.dumps(run_env_benchmark(), indent=None if args.json else 2))
        return
    if args.campaign:
        from coursekeeper.apps.bench import run_campaign_benchmark

        runs = 5000 if args.runs is None else args.runs
        if not 1 <= runs <= 1_000_000:
            raise UsageError(f"--runs must be in [1, 1000000], got {runs}")
        if not 0 < duration <= 3600:
            raise UsageError(f"--duration must be in (0, 3600] s, got {duration}")
        result = run_campaign_benchmark(runs=runs, duration=duration,
                                        four_dof_runs=min(500, runs))
        print(json.dumps(result, indent=None if args.json else 2))
        return
    try:
        from coursekeeper.apps.bench import run_benchmark
    except ImportError as exc:
        raise UsageError(f"bench: the benchmark needs the batch engine ({exc})") from None
    if not 1 <= ships <= 1_000_000:
        raise UsageError(f"--ships must be in [1, 1000000], got {ships}")
    if not 0 < duration <= 3600:  # also refuses NaN
        raise UsageError(f"--duration must be in (0, 3600] s, got {duration}")
    result = run_benchmark(ships=ships, duration=duration)
    print(json.dumps(result, indent=None if args.json else 2))


def _add_link_options(parser):
    """Options of both real-time commands: alarm displays, acknowledgement, buffer."""
    parser.add_argument("--alarm-to", dest="alarm_to", action="append", default=[],
                        metavar="HOST:PORT", help="a display the alarms (ALR, ALF, ALC) also "
                        "go to; repeatable. ACK/ACN from these hosts acknowledge them")
    parser.add_argument("--ack-talker", dest="ack_talker", metavar="TALKER,...",
                        help="talkers whose ACK/ACN are read, comma list (default IN,CA,BN)")
    parser.add_argument("--receive-buffer", dest="receive_buffer", type=int,
                        help="socket receive buffer to ask for, bytes (default 4194304: half "
                        "a second of a 20,000 datagram/s flood)")
    parser.add_argument("--require-receive-buffer", dest="require_buffer", action="store_true",
                        help="refuse to start (exit 2) if the kernel grants less receive "
                        "buffer than asked for (default: a warning)")


def _alerts(args, make, nmea):
    """The alert manager of a real-time command's ``--alarm-to`` and ``--ack-talker``."""
    from coursekeeper.nmea import sentences  # loaded with nmea (pynmea2 checked there)

    displays = tuple(_address(text, "--alarm-to") for text in args.alarm_to)
    talkers = {} if args.ack_talker is None else {
        "ack_talkers": sentences.parse_talkers(args.ack_talker, "--ack-talker")}
    return make(displays=displays, **talkers)


def _open_link(listen, send, allow, args, say):
    """The UDP link, its receive buffer checked (a warning, or exit 2 if required)."""
    from coursekeeper.nmea import udp_link

    size = udp_link.RECEIVE_BUFFER if args.receive_buffer is None else args.receive_buffer
    _in_range("--receive-buffer", size, 4096, 1 << 30, "bytes")
    link = udp_link.UdpLink(listen, send, allow=allow, receive_buffer=size)
    for host, port in (_address(text, "--alarm-to") for text in args.alarm_to):
        if not link.allows(host):
            say(f"warning: --alarm-to {host}:{port} is not among the senders read (--allow): "
                f"its ACK/ACN will not be heard")
    warning = link.buffer_warning()
    if warning is not None:
        if args.require_buffer:
            link.close()
            raise UsageError(f"--require-receive-buffer: {warning}")
        say(f"warning: {warning}")
    return link


def _needs(module, what, extra):
    """Refuse in one line when an optional dependency is not installed."""
    import importlib

    try:
        importlib.import_module(module)
    except ImportError:
        raise UsageError(f"{what} needs {module}, which is not installed: pip install "
                         f"'coursekeeper[{extra}]'") from None


def _in_range(option, value, low, high, unit, low_open=False):
    """Refuse an option outside ``[low, high]`` (or ``(low, high]``), NaN included."""
    ok = (low < value if low_open else low <= value) and value <= high
    if not ok:
        left = "(" if low_open else "["
        raise UsageError(f"{option} must be in {left}{low:g}, {high:g}] {unit}, got {value}")


def _real_time_options(args):
    """The options every real-time loop has: its rate and its duration."""
    _in_range("--rate", args.rate, 0.1, 1000.0, "Hz")
    if args.duration is not None:
        _in_range("--duration", args.duration, 0.0, 1e9, "s", low_open=True)


def _start(args):
    """``--start LAT,LON`` (deg) as radians, or None for the default start."""
    import math

    if args.start is None:
        return None
    parts = args.start.split(",")
    try:
        lat, lon = (float(x) for x in parts)
    except ValueError:
        raise UsageError(f"--start must be LAT,LON in degrees, got {args.start!r}") from None
    if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 85.0
            and abs(lon) <= 180.0):
        raise UsageError(f"--start must be a latitude within +-85 deg and a longitude within "
                         f"+-180 deg, got {args.start!r}")
    return math.radians(lat), math.radians(lon)


def _address(text, option):
    from coursekeeper.nmea.udp_link import parse_address

    try:
        address = parse_address(text, option)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if option == "--send" and int(address[1]) == 0:  # port 0 means "any" only to listen
        raise UsageError(f"--send {text!r}: port 0 is no destination (give the receiver's "
                         f"port, 1-65535)")
    return address


def _nmea_modules():
    try:
        from coursekeeper.nmea import autopilot as nmea
        from coursekeeper.nmea import realtime
    except ImportError as exc:
        raise UsageError(f"NMEA needs pynmea2 ({exc}): pip install 'coursekeeper[nmea]'") from None
    return nmea, realtime


def _cmd_autopilot(args, say):
    import numpy as np

    from coursekeeper.apps.config import (
        build_scenario,
        default_config,
        load_config,
        make_autopilot,
        make_heading_reference,
        merge,
        validate,
    )

    nmea, realtime = _nmea_modules()
    from coursekeeper.nmea import status_lines, udp_link
    from coursekeeper.nmea.alarms import ADOPTED_ALARM, autopilot_alerts

    listen, send = _address(args.listen, "--listen"), _address(args.send, "--send")
    _real_time_options(args)
    config = validate(load_config(args.config) if args.config else default_config())
    if args.wave_filter:
        config = validate(merge(config, {"wave_filter": {"enabled": True}}))
    gear = {k: v for k, v in (("max_rate_deg_s", args.gear_rate),
                              ("time_constant_s", args.gear_lag)) if v is not None}
    if gear:
        config = validate(merge(config, {"actuator": gear}))
    reference = _reference_overrides(args)
    if reference:
        config = validate(merge(config, {"reference_model": reference}))
    if args.controller not in CONTROLLER_NAMES:
        raise UsageError(f"--controller must be one of {', '.join(CONTROLLER_NAMES)}, got "
                         f"{args.controller!r}")
    _in_range("--timeout", args.timeout, 0.0, 60.0, "s", low_open=True)
    if args.max_rot is not None:
        _in_range("--max-rot", args.max_rot, 0.0, 10_000.0, "deg/min", low_open=True)
    if args.max_setpoint_rate is not None:
        _in_range("--max-setpoint-rate", args.max_setpoint_rate, 0.0, 30.0, "deg/s",
                  low_open=True)
    if args.setpoint is not None:
        _in_range("--setpoint", args.setpoint, -360.0, 360.0, "deg")
    allow = None if args.allow is None else udp_link.parse_networks(args.allow, "--allow")
    from coursekeeper.nmea import sentences

    talkers = {q: sentences.parse_talkers(text, flag) for q, text, flag in (
        ("heading", args.heading_talker, "--heading-talker"),
        ("yaw_rate", args.rate_talker, "--rate-talker"),
        ("rudder", args.rudder_talker, "--rudder-talker")) if text is not None}
    from coursekeeper.nmea.sources import SourceSelector, parse_source

    names = {"heading": "heading", "rate": "yaw_rate", "rudder": "rudder", "setpoint": "setpoint"}
    try:
        chosen = {q: parse_source(getattr(args, f"{f}_source"), q, f"--{f}-source")
                  for f, q in names.items() if getattr(args, f"{f}_source") is not None}
        backups = {q: parse_source(getattr(args, f"{f}_backup"), q, f"--{f}-backup")
                   for f, q in names.items() if getattr(args, f"{f}_backup", None) is not None}
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    selector = SourceSelector(chosen, backups, timeout=args.timeout, log=say)
    scenario = build_scenario(config)
    design = scenario.plant  # the design model of the configured vessel
    law = make_autopilot(args.controller, config, design, scenario.load)
    if args.rate * law.max_step < 0.5:
        say(f"warning: observer gain {1 / law.max_step:g} 1/s at {args.rate:g} Hz "
            f"(a T = {1 / (law.max_step * args.rate):.1f} > 2): the sampled loop oscillates; "
            f"raise --rate above {0.5 / law.max_step:g} Hz")
    setpoint = None if args.setpoint is None else float(np.deg2rad(args.setpoint))
    gear_rate = config["actuator"].get("max_rate_deg_s")  # orders no faster than the gear
    pilot = nmea.NmeaAutopilot(law, setpoint=setpoint, timeout=args.timeout, design=design,
                               max_angle=float(np.deg2rad(config["actuator"]["max_angle_deg"])),
                               accept_hsc=args.accept_hsc, talkers=talkers,
                               reference=make_heading_reference(config, scenario.vessel.speed),
                               max_rate=None if args.max_rot is None
                               else float(np.deg2rad(args.max_rot)) / 60.0,
                               gear_rate=None if gear_rate is None
                               else float(np.deg2rad(gear_rate)),
                               max_setpoint_rate=None if args.max_setpoint_rate is None
                               else float(np.deg2rad(args.max_setpoint_rate)),
                               sources=selector, innovation=bool(args.model_test))
    last, changes = [-1.0], [0]
    commands = _operator_commands()
    log = _VoyageLog(args.log, overwrite=args.overwrite) if args.log is not None else None

    def report(t, p):
        while commands:
            say(_operator_command(commands.popleft(), p, t))
        if log is not None:
            log.record(t, p)
        if args.setpoint is None and p.setpoint is not None and not changes[1:]:
            changes.append(t)  # once: the heading it engaged on is its setpoint now
            say(f"no --setpoint: holding the heading it engaged on, {np.rad2deg(p.setpoint):.1f}"
                f" deg (ALR {ADOPTED_ALARM[0]:03d} until acknowledged)")
        if p.hsc_changes != changes[0]:  # every accepted heading command, at once
            changes[0] = p.hsc_changes
            _, old, new, sender = p.last_hsc
            was = "-" if old is None else f"{np.rad2deg(old):.1f}"
            say(f"setpoint {was} -> {np.rad2deg(new):.1f} deg by HSC from {sender[0]}")
        if t - last[0] >= 1.0:
            last[0] = t
            say(f"{status_lines.autopilot_status(p, t)}; refused sentences {p.errors}, "
                f"ignored {p.ignored}, datagrams refused {link.refused}")

    alerts = _alerts(args, lambda **kw: autopilot_alerts(pilot, **kw), nmea)
    with _open_link(listen, send, allow, args, say) as link:
        say(f"autopilot {args.controller}: listening on {link.address[0]}:{link.address[1]} "
            f"(senders {', '.join(map(str, link.allow))}), orders to {send[0]}:{send[1]}, "
            f"{args.rate:g} Hz, HSC {'accepted' if args.accept_hsc else 'ignored'}"
            f"{_alarm_text(alerts)}")
        say(status_lines.SIGN_CONVENTION)
        try:
            if log is not None:
                log.start()
            realtime.run_autopilot(pilot, link, rate=args.rate, duration=args.duration,
                                   on_tick=report, on_skip=_skip_logger(say, args.rate),
                                   alerts=alerts)
        finally:
            if log is not None:
                log.close()


def _operator_commands():
    """Lines typed on standard input, read by a thread into a queue (the operator's console:
    only whoever started the program can type there; nothing on the network can)."""
    import collections
    import sys
    import threading

    queue = collections.deque(maxlen=16)

    def read():
        try:
            for line in sys.stdin:
                if line.strip():
                    queue.append(line)
        except (OSError, ValueError):  # no standard input (closed, a daemon)
            return

    threading.Thread(target=read, daemon=True).start()
    return queue


def _operator_command(line, pilot, t) -> str:
    """Apply one operator command (``use backup heading``, ``resume``); one line back."""
    from coursekeeper.nmea.sources import parse_command

    if line.strip() == "resume":
        return pilot.resume(t)
    try:
        quantity, which = parse_command(line)
        return pilot.use_source(quantity, which, t)
    except ValueError as exc:
        return f"operator command refused: {exc}"


class _VoyageLog:
    """The autopilot's record of one voyage: a CSV that ``coursekeeper identify`` reads.

    One row per tick while steering: ``t_s``, ``psi_deg`` (unwrapped, so a turn through
    north stays continuous), ``r_deg_s``, ``delta_deg`` (rudder reached, eq-9 sign) and
    ``order_deg``. A file that exists is refused unless ``overwrite``, and then replaced
    only if it is a previous voyage log (its header line).
    """

    def __init__(self, path, *, overwrite: bool):
        import os

        from coursekeeper.apps.output_folder import (
            VOYAGE_LOG_HEADER,
            check_output_file,
            first_line,
        )

        if not isinstance(path, str) or not path.strip():
            raise UsageError(f"--log must name a file, got {path!r}")
        if os.path.lexists(path) and not overwrite:
            raise UsageError(f"--log {path!r} exists: add --overwrite to replace it")
        check_output_file(path, "--log", overwrite=overwrite,
                          written_by=lambda f: first_line(f) == VOYAGE_LOG_HEADER,
                          what="a voyage log written by coursekeeper autopilot")
        self._path, self._header = path, VOYAGE_LOG_HEADER
        self._fh = None  # opened by start(): a pilot that cannot start truncates nothing
        self._psi = None  # last logged heading, rad, unwrapped

    def start(self):
        """Open the log (replacing a previous voyage log) once the link is up."""
        try:
            self._fh = open(self._path, "w", newline="", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            raise UsageError(f"--log {self._path!r} cannot be written ({exc.strerror})") from None
        self._fh.write(self._header + "\n")

    def record(self, t, pilot):
        import math

        from coursekeeper.units import wrap_angle

        m = pilot.measurements(t)
        order = pilot.last_order
        if pilot.status != "steering" or None in m.values() or order is None:
            return
        if self._fh is None:
            return
        psi = m["heading"] if self._psi is None else (
            self._psi + float(wrap_angle(m["heading"] - self._psi)))
        self._psi = psi
        self._fh.write(",".join(f"{v:.6f}" for v in (
            t, math.degrees(psi), math.degrees(m["yaw_rate"]), math.degrees(m["rudder"]),
            math.degrees(order))) + "\n")

    def close(self):
        if self._fh is not None:
            self._fh.close()


def _alarm_text(alerts):
    """The start line's part on alarm displays."""
    if not alerts.displays:
        return ", alarms to the peer only"
    return (f", alarms also to {', '.join(f'{h}:{p}' for h, p in alerts.displays)} "
            f"(acknowledged by {','.join(sorted(alerts.ack_talkers))} from there)")


def _skip_logger(say, rate):
    """``on_skip`` of the real-time loops: one line for each stall."""
    def log(t, skipped):
        say(f"stalled: {skipped} ticks ({skipped / rate:.2f} s) skipped at t {t:.2f} s, "
            f"no catch-up")
    return log


def _cmd_shipsim(args, say):
    import math

    import numpy as np

    from coursekeeper.apps.config import build_scenario
    from coursekeeper.engine.stepper import HeldRudderShip

    nmea, realtime = _nmea_modules()
    from coursekeeper.nmea import simulated_ship, status_lines, udp_link

    listen, send = _address(args.listen, "--listen"), _address(args.send, "--send")
    _real_time_options(args)
    _in_range("--psi0", args.psi0, -360.0, 360.0, "deg")
    _in_range("--heading-noise", args.heading_noise, 0.0, 10.0, "deg")
    _in_range("--rot-noise", args.rot_noise, 0.0, 600.0, "deg/min")
    if args.noise_seed < 0:
        raise UsageError(f"--noise-seed must be >= 0, got {args.noise_seed}")
    _in_range("--order-timeout", args.order_timeout, 0.0, 60.0, "s", low_open=True)
    if args.dt is not None:
        _in_range("--dt", args.dt, 0.0, 1.0, "s", low_open=True)
        if args.dt > 1.0 / args.rate * (1.0 + 1e-9):
            raise UsageError(f"--dt {args.dt:g} s is longer than a sentence period (1/--rate "
                             f"= {1.0 / args.rate:g} s): the ship steps at least once a "
                             f"sentence; give --dt <= {1.0 / args.rate:g} or a lower --rate")
    allow = None if args.allow is None else udp_link.parse_networks(args.allow, "--allow")
    # the ship runs in real time: its step and run length are its own, not simulate's
    config = _config_from_args(args, skip=("dt", "duration"))
    scenario = build_scenario(config)
    period = 1.0 / args.rate
    dt = period / math.ceil(period / (args.dt or 0.05) - 1e-9)  # divides the period
    if args.heading_noise < 0 or args.rot_noise < 0:
        raise UsageError(f"--heading-noise and --rot-noise must be >= 0, got "
                         f"{args.heading_noise}, {args.rot_noise}")
    plant, load = scenario.simulated_plant, scenario.simulated_loads
    if scenario.turning is not None:  # sea.follow_heading: the loads turn with the ship
        from dataclasses import replace

        # heading_deg is the encounter angle where this ship starts (--psi0)
        load = replace(scenario.turning, direction=scenario.turning.direction
                       - scenario.psi0 + math.radians(args.psi0))
    ship = simulated_ship.NmeaShip(
        HeldRudderShip(plant, load, scenario.actuator, dt=dt, psi0=np.deg2rad(args.psi0)),
        heading_noise=np.deg2rad(args.heading_noise),
        rate_noise=np.deg2rad(args.rot_noise) / 60.0, rng=args.noise_seed,
        order_timeout=args.order_timeout,
        speed=None if args.no_position else scenario.vessel.speed, start=_start(args))
    last, alarm = [-1.0], [False]

    def report(t, s):
        if t - last[0] >= 1.0 or s.watchdog != alarm[0]:  # a watchdog change at once
            last[0], alarm[0] = t, s.watchdog
            say(status_lines.ship_status(s))

    alerts = _alerts(args, lambda **kw: simulated_ship.ship_alerts(ship, **kw), nmea)
    with _open_link(listen, send, allow, args, say) as link:
        say(f"ship: listening on {link.address[0]}:{link.address[1]} (senders "
            f"{', '.join(map(str, link.allow))}), sensors to "
            f"{send[0]}:{send[1]}, {args.rate:g} Hz, watchdog {args.order_timeout:g} s"
            f"{_alarm_text(alerts)}")
        say(status_lines.SIGN_CONVENTION)
        realtime.run_ship(ship, link, rate=args.rate, duration=args.duration, on_tick=report,
                          on_skip=_skip_logger(say, args.rate), alerts=alerts)


def _one_line(exc) -> str:
    """An error message on one line, at most 300 characters (values may be long)."""
    text = " ".join(str(exc).split())
    return text if len(text) <= 300 else text[:297] + "..."


def main(argv=None) -> int:
    """The ``coursekeeper`` command: parse the arguments and run the subcommand.

    Parameters
    ----------
    argv : list of str, optional
        Arguments after the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 on success, 2 for bad input (one line per problem on stderr),
        130 when interrupted.
    """
    from coursekeeper.apps.config import ConfigError

    t0 = time.perf_counter()
    try:
        args = build_parser().parse_args(argv)
        say = (lambda msg: None) if getattr(args, "quiet", False) else (
            lambda msg: print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr))
        from coursekeeper.numerics.jit import set_compile_notice

        # a first run says what it is waiting for: numba compiling the engine
        set_compile_notice(None if getattr(args, "quiet", False) else say)
        commands = {"paper": _cmd_paper, "simulate": _cmd_simulate, "campaign": _cmd_campaign,
                    "manoeuvres": _cmd_manoeuvres, "bench": _cmd_bench,
                    "autopilot": _cmd_autopilot, "shipsim": _cmd_shipsim,
                    "hydro": _cmd_hydro, "identify": _cmd_identify}
        commands[args.command](args, say)
    except UsageError as exc:
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except ConfigError as exc:
        for line in _option_names(exc.problems):
            print(f"error: {_one_line(line)}", file=sys.stderr)
        return 2
    except InputError as exc:  # a validated dataclass or file reader refused a value
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["OPTION_ALIASES", "OPTION_KEYS", "PAPER_MIN_DURATION_S", "SCHEDULER_TIMEOUT_S",
           "max_local_workers", "UsageError", "build_parser", "main",
           "option_table"]
