"""The paper's gains read in degree and in radian units: the experiment and its reasoning.

The paper does not state the units of its gains. :func:`gain_units_experiment` runs SMC,
ASMC and ASMC+NDO in both readings, in course keeping and through heading changes
(:data:`UNITS_CHANGES_DEG`); :func:`units_text` is the report's reasoning, with the
measured numbers, that keeps the degree reading.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.apps import plots
from coursekeeper.apps.config import merge
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.engine.simulate import simulate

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


__all__ = ["UNITS_CHANGES_DEG", "gain_units_experiment", "units_text"]
