"""Run configuration: a TOML file in people's units, checked before any work starts.

Degrees, knots and seconds live here (the edge); :func:`build_scenario` turns a
checked configuration into SI objects. Every problem in a configuration is
reported at once, one line per problem naming the key and the value, by
:class:`ConfigError`.

The default configuration is the paper's Section IV (see :func:`paper_config`).
"""

from __future__ import annotations

import copy
import json
import math
import tomllib
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import tomli_w

from coursekeeper.autopilots import registry
from coursekeeper.validation import InputError

if TYPE_CHECKING:  # the scenario's types, imported only where it is built
    from coursekeeper.ship.actuator import RudderActuator
    from coursekeeper.ship.steering import SteeringModel
    from coursekeeper.ship.truth import FourDofVessel
    from coursekeeper.ship.vessel import Vessel
    from coursekeeper.waves.sea import WaveComponents
    from coursekeeper.waves.spectra import SeaState
    from coursekeeper.waves.wave_load import WaveLoad

CONTROLLER_NAMES = registry.NAMES
"""Autopilots known to the configuration (``pid`` is the baseline, not in the paper)."""

MAX_COMPONENTS = 10_000
"""Most wave components a sea may have (60 in the paper; 10,000 resolve any spectrum)."""

MAX_STORED_VALUES = 200_000_000
"""Most stored signal values of one run (about 1.6 GB of float64, more as CSV text)."""

MAX_OBSERVER_A_DT = 2.5
"""Largest ``a dt`` of the NDO in the fixed-step engines (classical RK4 is stable on
``x' = -a x`` for ``a dt < 2.785``; the closed loop adds coupling)."""

MAX_WORK = 1e12
"""Most integration work of one run, in step x (components + 45) units.

The compiled engine does about 3e8 of these a second on one core (measured on the
2-core development machine), so this is about an hour; the numpy engine is slower.
"""

WORK_RATE = 3e8
"""Step x (components + 45) units per second of the compiled engine, for estimates."""

SIGNALS_PER_CONTROLLER = 16
"""Stored signals of one controller's run (an upper bound, for the memory estimate)."""


class ConfigError(InputError):
    """A configuration with one or more problems; ``problems`` lists them.

    Parameters
    ----------
    problems : list of str
        One line per problem, each naming ``section.key`` (joined into the message).
    """

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


def _described(check, text: str):
    check.text = text  # the valid values, for the configuration reference
    return check


def _num(low=-math.inf, high=math.inf, low_open=False):
    left = "(" if low_open else "["
    span = f"{left}{low:g}, {high:g}]"

    def check(v):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return "must be a number"
        if not math.isfinite(v):
            return "must be finite"
        if (v <= low if low_open else v < low) or v > high:
            return f"must be in {span}"
        return None
    return _described(check, f"number in {span}")


def _int(low=1, high=None):
    def check(v):
        if isinstance(v, bool) or not isinstance(v, int):
            return "must be an integer"
        if high is not None and not low <= v <= high:
            return f"must be in [{low}, {high}]"
        return None if v >= low else f"must be >= {low}"
    return _described(check, f"integer in [{low}, {high}]" if high is not None
                      else f"integer >= {low}")


def _choice(*choices):
    def check(v):
        return None if v in choices else f"must be one of {list(choices)}"
    return _described(check, "one of " + ", ".join(f"`{c}`" for c in choices))


def _bool(v):
    return None if isinstance(v, bool) else "must be true or false"


_bool.text = "`true` or `false`"


def _optional(check):
    def wrapped(v):
        return None if v is None else check(v)
    return _described(wrapped, f"{check.text} (optional)")


def _text(v):
    return None if isinstance(v, str) and v and len(v) <= 100 else (
        "must be a non-empty name of at most 100 characters")


_text.text = "text, 1 to 100 characters"


def _path(v):
    return None if isinstance(v, str) and v else "must be a path"


_path.text = "path of a CSV file"


def _json_path(v):
    return _path(v)


def _rao_reference(v):
    from coursekeeper.waves.rao import MAX_REFERENCE_X, RAO_REFERENCES

    if isinstance(v, str):
        return None if v in RAO_REFERENCES else f"must be one of {list(RAO_REFERENCES)} " \
            "or a number in m"
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return f"must be one of {list(RAO_REFERENCES)} or a number in m"
    if not math.isfinite(v) or abs(v) > MAX_REFERENCE_X:
        return f"must be a finite number in [-{MAX_REFERENCE_X:g}, {MAX_REFERENCE_X:g}] m"
    return None


_rao_reference.text = ("`\"cg\"`, `\"tabulated\"` or the x of the point in m, in [-100, 100] "
                       "(optional; unset: `\"cg\"`, the `paper` command: `\"tabulated\"`)")


_json_path.text = "path of a JSON excitation table (from `coursekeeper hydro`)"


POSITIVE = _num(0.0, low_open=True)
FINITE = _num()


def _in(low, high, low_open=False):
    return _num(low, high, low_open=low_open)


SETTING_KEYS = {"bandwidth_rad_s": "bandwidth"}
"""Configuration keys that differ from the autopilot's keyword (a unit suffix)."""


def _controller_section(name: str, checks: dict) -> dict:
    """A controller's schema section: defaults from its class (the registry), checks here."""
    settings = registry.defaults(name)
    params = {SETTING_KEYS.get(key, key) for key in checks}
    if params != set(settings):  # every setting has a range, every range a setting
        raise RuntimeError(f"[{name}] checks {sorted(params)} != settings {sorted(settings)}")
    return {key: (settings[SETTING_KEYS.get(key, key)], check) for key, check in checks.items()}


# section -> key -> (default, check). ``None`` defaults are optional keys. Every number has
# a physical range: wide enough for any ship and sea this toolkit models, narrow enough that
# a typo (a wave height of 1e308, a speed of -15) is refused here with its key and value.
SCHEMA = {
    "vessel": {
        "name": ("naval_vessel", _text),
        "speed_kn": (15.0, _in(0.0, 60.0, low_open=True)),
        "rudder_arm_m": (None, _optional(_in(0.0, 500.0, low_open=True))),
        "rudder_stall": (False, _bool),
        # Your own ship: any of these replaces the naval vessel's value (SI units).
        "lpp_m": (None, _optional(_in(1.0, 500.0))),
        "beam_m": (None, _optional(_in(0.1, 100.0))),
        "draught_m": (None, _optional(_in(0.1, 40.0))),
        "displacement_m3": (None, _optional(_in(0.0, 1e6, low_open=True))),
        "rho_kg_m3": (None, _optional(_in(950.0, 1100.0))),
        "izz_kg_m2": (None, _optional(_in(0.0, 1e15, low_open=True))),
        "xg_m": (None, _optional(_in(-250.0, 250.0))),
        "lcg_m": (None, _optional(_in(-500.0, 500.0))),
        "rudder_count": (None, _optional(_int(1, 8))),
        "rudder_area_m2": (None, _optional(_in(0.0, 500.0, low_open=True))),
        "rudder_lift_slope_per_deg": (None, _optional(_in(0.0, 1.0, low_open=True))),
        "rudder_stall_deg": (None, _optional(_in(0.0, 90.0, low_open=True))),
        **{name: (None, _optional(_in(-1e15, 1e15))) for name in (
            "Y_vdot", "Y_rdot", "Y_uv", "Y_ur", "Y_vv", "Y_vr", "Y_rv", "Y_rr",
            "N_vdot", "N_rdot", "N_uv", "N_ur", "N_rr", "N_rv", "N_vv")},

        # An identified steering model (coursekeeper identify), SI: replaces the eq 9
        # coefficients derived from the data above, as the design model and 1-DOF plant.
        "a1": (None, _optional(_in(-100.0, 100.0))),
        "a2": (None, _optional(_in(-1e4, 1e4))),
        "a3": (None, _optional(_in(-100.0, 100.0))),
        "a4": (None, _optional(_in(0.0, 1.0, low_open=True))),
    },
    "sea": {
        "spectrum": ("ittc", _choice("ittc", "pm", "jonswap")),
        "hs_m": (4.0, _in(0.0, 30.0)),
        "period_s": (8.0, _in(1.0, 30.0)),
        "heading_deg": (135.0, _in(0.0, 360.0)),
        "components": (60, _int(1, MAX_COMPONENTS)),
        "seed": (1, _int(0, 2**63 - 1)),
        "random_frequencies": (False, _bool),
        "gamma": (3.3, _in(1.0, 20.0)),
        # "auto": the VERES RAO table for the naval vessel (both plants: the paper's regime,
        # see disturbance_source()), strip theory for a user's own vessel ([vessel] overrides).
        # "bem": the capytaine excitation table (coursekeeper.waves.bem; bem_table or packaged).
        "disturbance": ("auto", _choice("auto", "strip", "rao", "bem")),
        "depth_factor": ("exact", _choice("exact", "paper")),
        # true: the loads follow the heading (coursekeeper.waves.turning), in every engine
        "follow_heading": (False, _bool),
        "hull_csv": (None, _optional(_path)),
        "bem_table": (None, _optional(_json_path)),
        # Where the VERES table's moments are taken (coursekeeper.waves.rao.rao_reference_x):
        # "cg" (unset: the evidence's point, moved to the body origin), "tabulated" (as MSS
        # and the paper use it; the paper command's choice when unset), or x in m.
        "rao_reference": (None, _rao_reference),
    },
    "actuator": {
        "max_angle_deg": (35.0, _in(0.0, 90.0, low_open=True)),
        "max_rate_deg_s": (None, _optional(_in(0.1, 100.0))),
        "time_constant_s": (None, _optional(_in(0.0, 100.0, low_open=True))),
        # true: the sliding-mode laws' boundary layer and observer are fit to a real gear
        # (coursekeeper.autopilots.gear_matched; no change on the ideal rudder)
        "match_autopilots": (True, _bool),
    },
    "simulation": {
        "duration_s": (600.0, _in(0.0, 1e7, low_open=True)),
        "dt_s": (0.01, _in(0.0, 1.0, low_open=True)),
        "output_dt_s": (0.1, _in(0.0, 1e7, low_open=True)),
        "integrator": ("rk4", _choice("rk4", "solve_ivp")),
        "plant": ("1dof", _choice("1dof", "4dof")),
        "psi0_deg": (0.0, _in(-360.0, 360.0)),
        "setpoint_deg": (0.0, _in(-360.0, 360.0)),
        "controllers": (list(CONTROLLER_NAMES), None),  # checked separately
    },
    "smc": _controller_section("smc", {
        "eta": _in(0.0, 1e6, low_open=True), "k": _in(-1e6, 1e6),
        "phi": _in(0.0, 1e6, low_open=True), "switching": _choice("tanh", "sign"),
        "gain_units": _choice("deg", "rad")}),
    "asmc": _controller_section("asmc", {
        "eta0": _in(0.0, 1e6, low_open=True), "alpha": _in(0.0, 1e6, low_open=True),
        "eta_min": _in(0.0, 1e6, low_open=True), "eta_max": _in(0.0, 1e6, low_open=True),
        "dead_zone": _in(0.0, 1e6), "k": _in(-1e6, 1e6), "phi": _in(0.0, 1e6, low_open=True),
        "switching": _choice("tanh", "sign"), "gain_units": _choice("deg", "rad")}),
    "asmc_ndo": _controller_section("asmc_ndo", {
        "eta0": _in(0.0, 1e6, low_open=True), "alpha": _in(0.0, 1e6, low_open=True),
        "eta_min": _in(0.0, 1e6, low_open=True), "eta_max": _in(0.0, 1e6, low_open=True),
        "dead_zone": _in(0.0, 1e6), "a": _in(0.0, 1e4, low_open=True), "c": _in(0.0, 1.0),
        "k": _in(-1e6, 1e6),
        "phi": _in(0.0, 1e6, low_open=True), "switching": _choice("tanh", "sign"),
        "gain_units": _choice("deg", "rad")}),
    "pid": {
        **_controller_section("pid", {
            "bandwidth_rad_s": _in(0.0, 100.0, low_open=True),
            "damping": _in(0.0, 100.0, low_open=True),
            "integral_ratio": _in(0.0, 100.0, low_open=True)}),
        # explicit gains replace the tuning rule (all three or none)
        "kp": (None, _optional(_in(0.0, 1e6, low_open=True))),
        "ki": (None, _optional(_in(0.0, 1e6))),
        "kd": (None, _optional(_in(0.0, 1e6))),
    },
    # The course-changing reference model (autopilots.reference_model, docs/course_changing.md):
    # a change of setpoint (simulation.setpoint_deg != psi0_deg, an NMEA HSC or --setpoint)
    # is turned through it, at most max_rate_deg_s (or speed / turn_radius_m when that is
    # given) and max_acceleration_deg_s2, and the autopilots feed its rate and acceleration
    # forward. Disabled: a change is a step of the setpoint.
    "reference_model": {
        "enabled": (False, _bool),
        "omega_rad_s": (0.2, _in(0.001, 5.0)),
        "zeta": (1.0, _in(0.1, 10.0)),
        "max_rate_deg_s": (1.0, _in(0.0, 30.0, low_open=True)),
        "max_acceleration_deg_s2": (0.5, _in(0.0, 30.0, low_open=True)),
        "turn_radius_m": (None, _optional(_in(1.0, 1e5))),
    },
    # The wave filter (autopilots.wave_filter, docs/wave_filter.md): every autopilot is fed
    # the LF heading and rate of a Kalman filter instead of the measurements. Without
    # peak_frequency_rad_s, w0 is the encounter frequency of the spectrum peak.
    # peak_frequency = "online": w0 estimated from the measured heading (real time and the
    # simulator; autopilots.wave_frequency), starting from the above, in [online_min, max].
    "wave_filter": {
        "enabled": (False, _bool),
        "peak_frequency": ("sea_state", _choice("sea_state", "online")),
        "peak_frequency_rad_s": (None, _optional(_in(0.05, 5.0))),
        "online_min_rad_s": (0.2, _in(0.05, 2.0)),
        "online_max_rad_s": (2.5, _in(0.2, 10.0)),
        "online_time_constant_s": (60.0, _in(1.0, 3600.0)),
        "damping": (0.1, _in(0.01, 1.0)),
        "wave_rms_deg": (1.0, _in(0.0, 30.0, low_open=True)),
        "heading_noise_deg": (0.1, _in(0.0, 10.0, low_open=True)),
        "rate_noise_deg_min": (2.0, _in(0.0, 600.0, low_open=True)),
        "use_rate": (True, _bool),
        "rate_process_noise": (1e-4, _in(0.0, 1.0, low_open=True)),
        "bias_process_noise": (1e-4, _in(0.0, 1.0)),
        "sample_time_s": (0.1, _in(0.0, 10.0, low_open=True)),
    },
}


def reference_table() -> str:
    """Every configuration key with its default and valid values, as a Markdown table.

    ``docs/configuration.md`` holds this table (a test keeps the two equal).
    """
    lines = ["| key | default | valid values |", "|---|---|---|"]
    for section, keys in SCHEMA.items():
        for key, (default, check) in keys.items():
            valid = ("non-empty list of distinct names from " + ", ".join(
                f"`{n}`" for n in CONTROLLER_NAMES)) if check is None else check.text
            shown = "-" if default is None else f"`{json.dumps(default)}`"
            lines.append(f"| `{section}.{key}` | {shown} | {valid} |")
    return "\n".join(lines) + "\n"


def schema() -> dict:
    """:data:`SCHEMA` with a section for every controller registered now
    (:func:`coursekeeper.autopilots.registry.register`: defaults from its class, its ranges).
    """
    out = dict(SCHEMA)
    for name in registry.names():
        if name not in out:
            spec = registry.spec(name)
            defaults = registry.defaults(name)
            out[name] = {key: (defaults[key],
                               _in(*values) if not isinstance(values[0], str)
                               else _choice(*values)) for key, values in spec.ranges}
    return out


def default_config() -> dict:
    """The complete default configuration (the paper's Section IV), as a plain dict
    (with a section for each registered controller, :func:`schema`)."""
    return {sec: {k: copy.deepcopy(v[0]) for k, v in keys.items() if v[0] is not None}
            for sec, keys in schema().items()}


paper_config = default_config


def validate(config: dict) -> dict:
    """Check a (partial) configuration and return it completed with the defaults.

    Parameters
    ----------
    config : dict
        Configuration: sections of keys, in the configuration file's units (degrees,
        knots at the edges).

    Raises
    ------
    ConfigError
        Listing every unknown section or key, wrong type and out-of-range value,
        each naming ``section.key`` and the value.
    """
    problems = []
    if not isinstance(config, dict):
        raise ConfigError([f"configuration must be a table, got {config!r}"])
    full = default_config()
    known = schema()  # the registry at call time: registered controllers have sections
    for section, table in config.items():
        if section not in known:
            problems.append(f"unknown section [{section}] (known: {', '.join(known)})")
            continue
        if not isinstance(table, dict):
            problems.append(f"[{section}] must be a table, got {table!r}")
            continue
        for key, value in table.items():
            if key not in known[section]:
                problems.append(f"unknown key {section}.{key} = {value!r}")
                continue
            check = known[section][key][1]
            why = check(value) if check is not None else None
            if why:
                problems.append(f"{section}.{key} {why}, got {value!r}")
            else:
                full[section][key] = value
    names = full["simulation"]["controllers"]
    if (not isinstance(names, list) or not names
            or any(n not in registry.names() for n in names) or len(set(names)) != len(names)):
        problems.append(f"simulation.controllers must be a non-empty list of distinct names "
                        f"from {list(registry.names())}, got {names!r}")
    sim = full["simulation"]
    for key in ("duration_s", "output_dt_s"):
        ratio = sim[key] / sim["dt_s"]
        if abs(ratio - round(ratio)) > 1e-6 * max(ratio, 1.0) or round(ratio) < 1:
            problems.append(f"simulation.{key} must be a whole multiple of simulation.dt_s "
                            f"= {sim['dt_s']!r}, got {sim[key]!r}")
    if sim["plant"] == "4dof" and sim["integrator"] != "rk4":
        problems.append(f"simulation.integrator must be 'rk4' with simulation.plant = '4dof', "
                        f"got {sim['integrator']!r}")
    if sim["plant"] == "4dof" and is_own_ship(full):
        problems.append("simulation.plant = '4dof' needs the paper's vessel (the truth model's "
                        "surge and roll coefficients are the naval vessel's), got vessel.name = "
                        f"{full['vessel']['name']!r} and [vessel] overrides "
                        f"{sorted(_vessel_overrides(full['vessel']))}")
    if sim["output_dt_s"] > sim["duration_s"]:
        problems.append(f"simulation.output_dt_s must not exceed simulation.duration_s, "
                        f"got {sim['output_dt_s']!r}")
    sea = full["sea"]
    vessel = full["vessel"]
    if (vessel["name"] not in KNOWN_VESSELS and not _vessel_overrides(vessel)
            and not sea.get("hull_csv")):
        problems.append(f"vessel.name {vessel['name']!r} is not a vessel coursekeeper knows "
                        f"({', '.join(KNOWN_VESSELS)}) and [vessel] gives none of its data "
                        f"(lpp_m, beam_m, ...) nor sea.hull_csv; a new name alone would switch "
                        f"the loads to strip theory on the naval vessel's stand-in hull")
    if sea.get("hull_csv") and disturbance_source(full) != "strip":
        problems.append(f"sea.hull_csv is read only with sea.disturbance = 'strip' (here "
                        f"{disturbance_source(full)!r}), got {sea['hull_csv']!r}: drop it or "
                        f"set sea.disturbance = 'strip'")
    if sim["plant"] == "4dof" and not is_own_ship(full) and disturbance_source(full) == "strip":
        problems.append(f"sea.disturbance must be 'rao', 'bem' (or 'auto') with "
                        f"simulation.plant = '4dof': the truth model needs the sway force and "
                        f"roll moment of a force table, got {sea['disturbance']!r}")
    if not problems:
        problems.extend(run_size_problems(full))
    for name in ("asmc", "asmc_ndo"):
        c = full[name]
        if c["eta_min"] > c["eta_max"]:
            problems.append(f"{name}.eta_min must be <= {name}.eta_max, got "
                            f"{c['eta_min']!r} > {c['eta_max']!r}")
        elif not c["eta_min"] <= c["eta0"] <= c["eta_max"]:
            problems.append(f"{name}.eta0 must lie in [eta_min, eta_max], got {c['eta0']!r}")
    a_dt = full["asmc_ndo"]["a"] * sim["dt_s"]
    if "asmc_ndo" in names and a_dt > MAX_OBSERVER_A_DT:  # RK4 diverges near 2.8
        problems.append(f"asmc_ndo.a * simulation.dt_s must be <= {MAX_OBSERVER_A_DT} (the "
                        f"observer's RK4 stability), got {full['asmc_ndo']['a']!r} * "
                        f"{sim['dt_s']!r} = {a_dt:.3g}: lower a or dt_s")
    if full["vessel"].get("a3") == 0:
        problems.append("vessel.a3 must be non-zero (the rudder must act), got 0")
    pid = full["pid"]
    given = [pid.get(k) is not None for k in ("kp", "ki", "kd")]
    if any(given) and not all(given):
        problems.append("pid.kp, pid.ki and pid.kd must be given together (or none, to tune)")
    if problems:
        raise ConfigError(problems)
    return full


def _size_text(n_bytes: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n_bytes < 1024 or unit == "PiB":
            return f"{n_bytes:.3g} {unit}"
        n_bytes /= 1024
    raise AssertionError("unreachable")


def _time_text(seconds: float) -> str:
    for unit, size in (("days", 86400.0), ("hours", 3600.0), ("minutes", 60.0)):
        if seconds >= size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def run_size_problems(config: dict) -> list[str]:
    """Refuse a run whose memory or time would be absurd, with the estimate.

    Parameters
    ----------
    config : dict
        A completed configuration (every key present).

    Returns
    -------
    list of str
        One line per problem (empty if the run is of a sane size): the stored
        values against :data:`MAX_STORED_VALUES` and the integration work against
        :data:`MAX_WORK`, each naming the keys to change.
    """
    sim, sea = config["simulation"], config["sea"]
    n_ctrl = len(sim["controllers"])
    problems = []
    samples = sim["duration_s"] / sim["output_dt_s"] + 1.0
    values = samples * n_ctrl * SIGNALS_PER_CONTROLLER
    if values > MAX_STORED_VALUES:
        problems.append(
            f"simulation.duration_s = {sim['duration_s']:g} with simulation.output_dt_s = "
            f"{sim['output_dt_s']:g} would store {samples * n_ctrl:.3g} samples "
            f"({_size_text(values * 8.0)}, more as CSV): lower it or raise output_dt_s")
    steps = sim["duration_s"] / sim["dt_s"]
    work = steps * n_ctrl * (sea["components"] + 45)
    if work > MAX_WORK:
        problems.append(
            f"simulation.duration_s = {sim['duration_s']:g} at simulation.dt_s = "
            f"{sim['dt_s']:g} with sea.components = {sea['components']} and "
            f"{n_ctrl} controller(s) is {steps * n_ctrl:.3g} integration steps, about "
            f"{_time_text(work / WORK_RATE)} even on the compiled engine: shorten it, raise "
            f"dt_s or use fewer components")
    return problems


MAX_CONFIG_BYTES = 1 << 20
"""Largest configuration or campaign file read (1 MiB; real ones are a few KiB)."""


def disturbance_source(config: dict) -> str:
    """The wave-load source a checked configuration runs: ``"strip"``, ``"rao"`` or ``"bem"``.

    ``sea.disturbance = "auto"`` (the default) is the VERES force-RAO table for the
    naval vessel, on the 1-DOF model and on the 4-DOF truth model alike, and strip
    theory (eq 14, corrected) for a user's own vessel (any ``[vessel]`` override or
    another ``vessel.name``; the 4-DOF model refuses those). The RAO is the vessel's own
    VERES moment, with diffraction: at the paper's sea its yaw moment about the body
    origin (moved from the CG, ``sea.rao_reference``; :func:`rao_reference`) has an RMS
    of 1.51 MN m and the rudder reaches its 35 deg stops (ASMC 0.66 % of the time, the
    NDO -96.8 % yaw cost at +5.9 % rudder cost); with the moments as tabulated, as the
    ``paper`` command runs them, 1.79 MN m, 3.0 % and -74.5 % at +4.4 % (paper: -50.1 % at
    +3 %). The strip moment, Froude-Krylov only (0.767 MN m), never saturates the rudder
    (-99.1 % at +7.7 %); the BEM table, Froude-Krylov plus diffraction on the stand-in hull
    (1.29 MN m), lies 15 % below VERES and saturates 0.1 % of the time
    (docs/wave_loads.md; the ``paper`` report shows every claim under each source).

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`validate`).
    """
    chosen = config["sea"]["disturbance"]
    if chosen != "auto":
        return chosen
    return "strip" if is_own_ship(config) else "rao"


KNOWN_VESSELS = ("naval_vessel",)
"""Vessel names with packaged data; any other ``vessel.name`` labels a ship of your own
and needs its data (``[vessel]`` keys or ``sea.hull_csv``)."""


def rao_reference(config: dict):
    """The moment reference point of the VERES table a checked configuration runs.

    ``sea.rao_reference`` unset is ``"cg"`` (the evidence's point,
    :func:`coursekeeper.waves.rao.default_force_rao`); the ``paper`` command sets
    ``"tabulated"`` when it is unset (:func:`coursekeeper.apps.paper.paper_reading`).

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`validate`).

    Returns
    -------
    str or float
        ``"cg"``, ``"tabulated"`` or the point's x in m (body frame, forward +).
    """
    chosen = config["sea"].get("rao_reference")
    return "cg" if chosen is None else chosen


def is_own_ship(config: dict) -> bool:
    """True if the configuration names a ship other than the naval vessel.

    Parameters
    ----------
    config : dict
        A completed configuration: another ``vessel.name`` or any ``[vessel]`` data
        override makes it the user's own ship (the RAO table, the packaged BEM table
        and the truth model are the naval vessel's).
    """
    v = config["vessel"]
    return bool(_vessel_overrides(v)) or v["name"] != "naval_vessel"


def read_toml(path, what: str = "config") -> dict:
    """Parse a TOML file; any problem with the file is a :class:`ConfigError`.

    A missing file, a folder, a device, an unreadable, oversized or non-UTF-8 file
    and malformed TOML are each refused in one line naming the file.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str, optional
        What the file is, for the messages (``"config"``, ``"campaign"`` ...).
    """
    import os
    import stat

    name = f"{what} file {os.fspath(path)!r}"
    try:
        info = os.stat(path)  # before opening: opening a FIFO would block
        if stat.S_ISDIR(info.st_mode):
            raise IsADirectoryError
        if not stat.S_ISREG(info.st_mode):
            raise ConfigError([f"{name} is not a regular file"])
        if info.st_size > MAX_CONFIG_BYTES:
            raise ConfigError([f"{name} is {_size_text(info.st_size)}, more than a "
                               f"configuration can be ({_size_text(MAX_CONFIG_BYTES)})"])
        with open(path, "rb") as fh:
            data = fh.read(MAX_CONFIG_BYTES + 1)
    except ConfigError:
        raise
    except (FileNotFoundError, NotADirectoryError):
        raise ConfigError([f"{name} does not exist"]) from None
    except IsADirectoryError:
        raise ConfigError([f"{name} is a folder, not a file"]) from None
    except PermissionError:
        raise ConfigError([f"{name} cannot be read (permission denied)"]) from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the path
        raise ConfigError([f"{name} cannot be read: {getattr(exc, 'strerror', None) or exc}"]
                          ) from None
    if len(data) > MAX_CONFIG_BYTES:
        raise ConfigError([f"{name} grew beyond {_size_text(MAX_CONFIG_BYTES)} while read"])
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError([f"{name} is not UTF-8 text (byte {exc.start}); is it a TOML "
                           f"file?"]) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"{name} is not valid TOML: {exc}"]) from None


def load_config(path) -> dict:
    """Read, check and complete a TOML configuration file.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    """
    return validate(read_toml(path, "config"))


def dumps_config(config: dict) -> str:
    """The configuration as TOML text (optional keys left unset are omitted).

    Parameters
    ----------
    config : dict
        Configuration: sections of keys, in the configuration file's units (degrees,
        knots at the edges).
    """
    clean = {s: {k: v for k, v in t.items() if v is not None} for s, t in config.items()}
    return tomli_w.dumps(clean)


def merge(config: dict, overrides: dict) -> dict:
    """A copy of ``config`` with ``{section: {key: value}}`` overrides applied.

    Parameters
    ----------
    config : dict
        Configuration: sections of keys, in the configuration file's units (degrees,
        knots at the edges).
    overrides : dict
        ``{section: {key: value}}``, in the same units.
    """
    out = copy.deepcopy(config)
    for section, table in overrides.items():
        out.setdefault(section, {}).update(table)
    return out


@dataclass(frozen=True)
class Scenario:
    """A checked configuration turned into SI objects (see :func:`build_scenario`).

    Every front end (``paper``, ``simulate``, campaigns, ``shipsim``) runs what the
    scenario holds: :attr:`simulated_plant` in :attr:`simulated_loads`, built once here.

    Attributes
    ----------
    config : dict
        The checked, completed configuration.
    vessel : Vessel
        The ship's data (SI).
    plant : SteeringModel
        Eq 9 of the vessel at its speed (or the identified ``vessel.a1..a4`` given): the
        autopilots' design model, and the plant of 1-DOF runs.
    sea : SeaState
        The sea state.
    components : WaveComponents
        Its seeded realisation (eqs 11-12).
    load : WaveLoad
        The wave yaw moment of the configured source (eq 14, the RAO or BEM table).
    actuator : RudderActuator
        The rudder machinery.
    autopilots : dict of str to Autopilot
        The configured autopilots, designed on :attr:`plant`.
    duration, dt, output_dt : float
        Run length, integration step and stored sample step, s.
    integrator : str
        ``"rk4"`` or ``"solve_ivp"``.
    psi0 : float
        Initial heading, rad.
    setpoint : float or ReferenceSetpoint
        Heading setpoint, rad, or the course change through the reference model
        (:func:`make_setpoint`).
    truth : FourDofVessel or None
        The surge-sway-roll-yaw truth model when ``simulation.plant = "4dof"``.
    truth_loads : dict of str to WaveLoad or None
        Its sway, roll and yaw loads (shared phases) from the configured table.
    turning : TurningLoad or None
        With ``sea.follow_heading``: the same source's loads at the encounter angle of
        each instant (:mod:`coursekeeper.waves.turning`), the waves travelling towards
        ``heading_deg + psi0_deg`` (so that ``heading_deg`` is the encounter angle at the
        start); ``yaw`` for the 1-DOF plant, ``sway``, ``roll``, ``yaw`` (a table) for
        the truth model. The runs of :func:`~coursekeeper.apps.paper.run_scenario` then
        use it instead of :attr:`load` / :attr:`truth_loads` (which stay the fixed-angle
        loads of the initial heading), and so do campaigns (as single runs).
    """

    config: dict
    vessel: Vessel
    plant: SteeringModel
    sea: SeaState
    components: WaveComponents
    load: WaveLoad
    actuator: RudderActuator
    autopilots: dict
    duration: float
    dt: float
    output_dt: float
    integrator: str
    psi0: float
    setpoint: object  # float, rad, or a ReferenceSetpoint (make_setpoint)
    truth: FourDofVessel | None = None
    truth_loads: dict | None = None
    turning: object = None  # TurningLoad or None (sea.follow_heading)

    @property
    def setpoint_heading(self) -> float:
        """The commanded heading, rad: the setpoint, or where the reference model's turn ends."""
        import math

        return float(self.setpoint(math.inf) if callable(self.setpoint) else self.setpoint)

    @property
    def simulated_plant(self):
        """The plant the runs steer: :attr:`truth` if set, else :attr:`plant`."""
        return self.plant if self.truth is None else self.truth

    @property
    def simulated_loads(self):
        """The wave loads of :attr:`simulated_plant` (a dict for the truth model)."""
        return self.load if self.truth is None else self.truth_loads


def make_actuator(config: dict):
    """The steering gear of a checked configuration's ``[actuator]`` section.

    Parameters
    ----------
    config : dict
        A checked configuration (degrees and seconds in its ``[actuator]`` section).

    Returns
    -------
    RudderActuator
        Rudder limit, rate limit and time constant in SI units.
    """
    import numpy as np

    from coursekeeper.ship.actuator import RudderActuator

    a = config["actuator"]
    return RudderActuator(
        max_angle=np.deg2rad(a["max_angle_deg"]),
        max_rate=None if a.get("max_rate_deg_s") is None else np.deg2rad(a["max_rate_deg_s"]),
        time_constant=a.get("time_constant_s"),
    )


def make_autopilot(name: str, config: dict, design, load=None):
    """Build the autopilot ``name`` from its configuration section.

    Parameters
    ----------
    name : str
        A controller name (:data:`CONTROLLER_NAMES`).
    config : dict
        A checked configuration; its ``[name]`` section gives the settings.
    design : SteeringModel
        The design model (eq 9).
    load : WaveLoad, optional
        The configured sea's yaw moment (eq 14), the sea the law is designed for: on a
        rate-limited gear it sets the share of ASMC+NDO's cancellation
        (:func:`coursekeeper.autopilots.gear_matched.feedforward_share`).

    Returns
    -------
    Autopilot
        As :func:`coursekeeper.autopilots.registry.make` builds it; with
        ``actuator.match_autopilots`` (the default) its settings fit to the configured gear
        (:func:`coursekeeper.autopilots.gear_matched.gear_matched_settings`).
    """
    settings = {SETTING_KEYS.get(k, k): v for k, v in config[name].items() if v is not None}
    wave_filter = make_wave_filter(config, design)
    if config["actuator"].get("match_autopilots", True):
        from coursekeeper.autopilots.gear_matched import gear_matched_settings

        settings = gear_matched_settings(name, settings, make_actuator(config),
                                         wave_filtered=wave_filter is not None, design=design,
                                         load=load)
    law = registry.make(name, design, **settings)
    if wave_filter is None:
        return law
    from coursekeeper.autopilots.wave_filter import WaveFilteredAutopilot

    return WaveFilteredAutopilot(law, wave_filter)


def wave_filter_peak_frequency(config: dict) -> float:
    """The wave filter's ``w0``, rad/s: ``wave_filter.peak_frequency_rad_s``, or the
    encounter frequency (eq 13) of the configured spectrum's peak at the ship's speed.

    Parameters
    ----------
    config : dict
        A checked configuration.
    """
    import numpy as np

    from coursekeeper.units import KNOT
    from coursekeeper.waves.sea import encounter_frequency
    from coursekeeper.waves.spectra import SeaState

    given = config["wave_filter"].get("peak_frequency_rad_s")
    if given is not None:
        return float(given)
    s = config["sea"]
    sea = SeaState(spectrum=s["spectrum"], hs=max(s["hs_m"], 1e-3), period=s["period_s"],
                   heading=np.deg2rad(s["heading_deg"]), gamma=s["gamma"])
    w0 = abs(float(encounter_frequency(sea.peak_frequency, config["vessel"]["speed_kn"] * KNOT,
                                       sea.heading)))
    if w0 < 0.05:
        raise ConfigError([f"the spectrum peak is met at {w0:.3g} rad/s (following seas at "
                           "the wave speed): set wave_filter.peak_frequency_rad_s"])
    return w0


def make_heading_reference(config: dict, speed: float):
    """The configured course-changing reference model, or None when
    ``reference_model.enabled`` is false.

    Parameters
    ----------
    config : dict
        A checked configuration; its ``[reference_model]`` section gives the settings.
    speed : float
        Ship speed, m/s (for a ``turn_radius_m`` setting: ``r_max = U / R``).

    Returns
    -------
    HeadingReference or None
        :class:`~coursekeeper.autopilots.reference_model.HeadingReference`, radians inside.
    """
    import math

    rm = config.get("reference_model", {})
    if not rm.get("enabled", False):
        return None
    from coursekeeper.autopilots.reference_model import HeadingReference, turn_rate_for_radius

    max_rate = (math.radians(rm["max_rate_deg_s"]) if rm.get("turn_radius_m") is None
                else turn_rate_for_radius(speed, rm["turn_radius_m"]))
    if max_rate > math.radians(30.0):  # the bound of max_rate_deg_s, for a radius too
        raise ConfigError([f"reference_model.turn_radius_m = {rm['turn_radius_m']} at "
                           f"{speed:.2f} m/s is a turn rate of {math.degrees(max_rate):.1f} "
                           f"deg/s, above 30 deg/s"])
    return HeadingReference(rm["omega_rad_s"], rm["zeta"], max_rate=max_rate,
                            max_acceleration=math.radians(rm["max_acceleration_deg_s2"]))


def make_setpoint(config: dict, speed: float):
    """The run's setpoint: ``simulation.setpoint_deg`` as a number (rad), or, with the
    reference model enabled and a change from ``psi0_deg``, the turn to it from t = 0 as a
    :class:`~coursekeeper.autopilots.reference_model.ReferenceSetpoint` (heading, rate and
    acceleration, which the autopilots feed forward).

    Parameters
    ----------
    config : dict
        A checked configuration.
    speed : float
        Ship speed, m/s (for a turn radius).

    Returns
    -------
    float or ReferenceSetpoint
    """
    import math

    sim = config["simulation"]
    psi0, target = math.radians(sim["psi0_deg"]), math.radians(sim["setpoint_deg"])
    reference = make_heading_reference(config, speed)
    if reference is None or target == psi0:
        return target
    # tabulated over the run only (a slow setting need not settle within it)
    return reference.setpoint(psi0, target, t0=0.0, dt=min(sim["dt_s"], 0.05),
                              horizon=sim["duration_s"])


def make_wave_filter(config: dict, design):
    """The configured :class:`~coursekeeper.autopilots.wave_filter.WaveFilter`, or None
    when ``wave_filter.enabled`` is false. With ``wave_filter.peak_frequency = "online"``
    its ``w0`` is estimated from the measured heading, starting from
    :func:`wave_filter_peak_frequency` (clipped to ``[online_min_rad_s, online_max_rad_s]``;
    their geometric mean where the spectrum peak is met at zero frequency, following
    seas); in the simulator through
    :class:`~coursekeeper.autopilots.wave_filter.ScheduledWaveFilter`.

    Parameters
    ----------
    config : dict
        A checked configuration; its ``[wave_filter]`` section gives the settings.
    design : SteeringModel
        The design model (eq 9) of the filter's LF part.
    """
    wf = config.get("wave_filter", {})
    if not wf.get("enabled", False):
        return None
    from coursekeeper.autopilots.wave_filter import DEG, ROT_UNIT, WaveFilter
    from coursekeeper.autopilots.wave_frequency import WaveFrequencyEstimator

    if wf.get("peak_frequency", "sea_state") == "online":
        low, high = wf["online_min_rad_s"], wf["online_max_rad_s"]
        if not high > 2.0 * low:
            raise ConfigError([f"wave_filter.online_max_rad_s must exceed twice "
                               f"wave_filter.online_min_rad_s ({low!r}), got {high!r}"])
        try:
            w0 = wave_filter_peak_frequency(config)
        except ConfigError:  # following seas at the wave speed: start mid-range
            w0 = (low * high) ** 0.5
        w0 = WaveFrequencyEstimator(min(max(w0, low), high), minimum=low, maximum=high,
                                    time_constant=wf["online_time_constant_s"],
                                    heading_noise=wf["heading_noise_deg"] * DEG)
    else:
        w0 = wave_filter_peak_frequency(config)
    return WaveFilter(design, w0, damping=wf["damping"],
                      wave_rms=wf["wave_rms_deg"] * DEG,
                      heading_noise=wf["heading_noise_deg"] * DEG,
                      rate_noise=wf["rate_noise_deg_min"] * ROT_UNIT, use_rate=wf["use_rate"],
                      rate_process_noise=wf["rate_process_noise"],
                      bias_process_noise=wf["bias_process_noise"],
                      sample_time=wf["sample_time_s"])


_VESSEL_KEYS = {"lpp_m": "lpp", "beam_m": "beam", "draught_m": "draught",
                "displacement_m3": "displacement", "rho_kg_m3": "rho", "izz_kg_m2": "izz",
                "xg_m": "xg", "lcg_m": "lcg"}


def _vessel_overrides(v: dict) -> dict:
    """Vessel fields given in the configuration (SI), by their dataclass names."""
    out = {field: v[key] for key, field in _VESSEL_KEYS.items() if v.get(key) is not None}
    out.update({k: val for k, val in v.items() if k[:2] in ("Y_", "N_") and val is not None})
    return out


def _rudder(v: dict, rudder_cls):
    """The twin rudder of the configuration (degrees converted here, at the edge)."""
    import math

    kw = {"stall": v["rudder_stall"]}
    if v.get("rudder_count") is not None:
        kw["count"] = v["rudder_count"]
    if v.get("rudder_area_m2") is not None:
        kw["area"] = v["rudder_area_m2"]
    if v.get("rudder_lift_slope_per_deg") is not None:
        kw["lift_slope"] = v["rudder_lift_slope_per_deg"] * 180.0 / math.pi
    if v.get("rudder_stall_deg") is not None:
        kw["stall_angle"] = math.radians(v["rudder_stall_deg"])
    return rudder_cls(**kw)


def build_scenario(config: dict) -> Scenario:
    """Turn a configuration into vessel, sea realisation, wave load and autopilots (SI).

    Parameters
    ----------
    config : dict
        Checked configuration (:func:`validate`); degrees and knots become radians
        and m/s here.
    """
    import numpy as np

    from coursekeeper.ship.hull import load_sections_csv, stand_in_hull
    from coursekeeper.ship.rudder import TwinRudder
    from coursekeeper.ship.truth import FourDofVessel
    from coursekeeper.ship.vessel import Vessel
    from coursekeeper.units import KNOT
    from coursekeeper.waves.bem import bem_wave_loads, load_bem_table
    from coursekeeper.waves.rao import default_force_rao, rao_wave_loads
    from coursekeeper.waves.sea import realise
    from coursekeeper.waves.spectra import SeaState
    from coursekeeper.waves.strip import strip_wave_load

    config = validate(config)
    v, s, sim = config["vessel"], config["sea"], config["simulation"]
    vessel = Vessel(speed=v["speed_kn"] * KNOT, rudder_arm=v.get("rudder_arm_m"),
                    rudder=_rudder(v, TwinRudder), **_vessel_overrides(v),
                    **({} if v["name"] == "naval_vessel" else
                       {"name": v["name"], "source": "user configuration ([vessel])"}))
    plant = vessel.steering_model()
    identified = {k: v[k] for k in ("a1", "a2", "a3", "a4") if v.get(k) is not None}
    if identified:  # an identified eq 9 replaces the derived coefficients
        plant = replace(plant, **identified)
    sea = SeaState(spectrum=s["spectrum"], hs=s["hs_m"], period=s["period_s"],
                   heading=np.deg2rad(s["heading_deg"]), n_components=s["components"],
                   random_frequencies=s["random_frequencies"], gamma=s["gamma"])
    components = realise(sea, np.random.default_rng(s["seed"]))
    own_ship = is_own_ship(config)
    source = disturbance_source(config)
    if source == "bem":
        if own_ship and not s.get("bem_table"):
            raise ConfigError([f"sea.disturbance = 'bem' without sea.bem_table uses the naval "
                               f"vessel's packaged table; for vessel.name = {v['name']!r} make "
                               f"one with 'coursekeeper hydro' and set sea.bem_table"])
        table = load_bem_table(s["bem_table"]) if s.get("bem_table") else None
        loads = bem_wave_loads(components, sea.heading, vessel.speed, table)
    elif source == "rao":
        if own_ship:
            raise ConfigError([f"sea.disturbance = 'rao' uses the naval vessel's RAO table; "
                               f"for vessel.name = {v['name']!r} with its own data use 'strip'"])
        rao_table = default_force_rao(rao_reference(config))  # resolved once, here
        loads = rao_wave_loads(components, sea.heading, vessel.speed, rao=rao_table)
    else:
        if s.get("hull_csv"):
            hull = load_sections_csv(s["hull_csv"], x_origin_from_ap=vessel.lcg - vessel.xg)
        else:  # the packaged table, or a stand-in of the user's dimensions floating level
            hull = stand_in_hull(vessel, name=f"{v['name']} parametric")
        loads = {"yaw": strip_wave_load(components, sea.heading, vessel.speed, hull,
                                        rho=vessel.rho, depth_factor=s["depth_factor"])}
    truth = FourDofVessel(vessel=vessel) if sim["plant"] == "4dof" else None
    turning = None
    if s["follow_heading"]:  # the same source, at the encounter angle of each instant
        from coursekeeper.waves.turning import strip_turning_load, table_turning_loads

        chi = sea.heading + np.deg2rad(sim["psi0_deg"])  # heading_deg: beta at the start
        if source == "strip":
            turning = strip_turning_load(components, chi, vessel.speed, hull, rho=vessel.rho,
                                         depth_factor=s["depth_factor"])
        else:
            from coursekeeper.waves.bem import default_bem_table

            tab = (table if table is not None else default_bem_table()) if source == "bem" \
                else rao_table
            turning = table_turning_loads(components, chi, vessel.speed, tab,
                                          dofs=("sway", "roll", "yaw") if truth else ("yaw",))
    actuator = make_actuator(config)
    autopilots = {name: make_autopilot(name, config, plant, loads["yaw"])
                  for name in sim["controllers"]}
    return Scenario(
        config=config, vessel=vessel, plant=plant, sea=sea, components=components,
        load=loads["yaw"], truth=truth, truth_loads=None if truth is None else loads,
        actuator=actuator, autopilots=autopilots, duration=sim["duration_s"], dt=sim["dt_s"],
        output_dt=sim["output_dt_s"], integrator=sim["integrator"],
        psi0=np.deg2rad(sim["psi0_deg"]), setpoint=make_setpoint(config, vessel.speed),
        turning=turning,
    )


__all__ = ["MAX_OBSERVER_A_DT", "KNOWN_VESSELS", "is_own_ship", "CONTROLLER_NAMES", "FINITE",
           "MAX_COMPONENTS",
           "MAX_CONFIG_BYTES", "MAX_STORED_VALUES", "MAX_WORK", "POSITIVE", "SCHEMA", "schema",
           "SIGNALS_PER_CONTROLLER", "WORK_RATE", "ConfigError", "Scenario", "build_scenario",
           "default_config", "disturbance_source", "dumps_config", "load_config",
           "rao_reference",
           "make_actuator", "make_autopilot", "make_heading_reference", "make_setpoint", "merge",
           "paper_config",
           "read_toml", "reference_table",
           "run_size_problems", "validate", "make_wave_filter",
           "wave_filter_peak_frequency"]
