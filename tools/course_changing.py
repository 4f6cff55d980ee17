"""Measure course changes (10, 45, 90 deg) with a step setpoint and with the heading
reference model, in calm water and in the paper's waves, for every autopilot.

The reference is fed to the autopilots whole (heading, rate and acceleration: the laws
feed the rate and acceleration forward) and, for comparison, as its heading only (a plain
schedule ``psi_d(t)``: feedback-only tracking, as before the feedforward existed).

Writes the markdown table of docs/course_changing.md to stdout::

    PYTHONPATH=src python tools/course_changing.py [calm|waves]

(a sea named: only its rows).
"""

import sys
import time

import numpy as np

from coursekeeper.apps.config import default_config
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.autopilots.reference_model import HeadingReference
from coursekeeper.engine.simulate import simulate
from coursekeeper.units import wrap_angle

DEG = np.pi / 180
T0, DURATION, OMEGA, ZETA = 10.0, 250.0, 0.2, 1.0
CHANGES = (0, 10, 45, 90)  # 0: the course-keeping baseline (waves only)
NAMES = {"smc": "SMC", "asmc": "ASMC", "asmc_ndo": "ASMC+NDO", "pid": "PID"}


def step_setpoint(change):
    return lambda t: change if t >= T0 else 0.0


def heading_only(reference):
    """The reference's heading as a plain schedule: no rate or acceleration to feed forward."""
    return lambda t: reference(t)


def measure(result, change, reference):
    t = result.t
    psi, r, delta = (np.asarray(result.signals[k]) for k in ("psi", "r", "delta"))
    after = t >= T0
    e = wrap_angle(psi - change)
    if change == 0.0:  # course keeping: the largest heading error in the same window
        overshoot = float(np.max(np.abs(e[after]))) / DEG
    else:
        overshoot = max(0.0, float(np.max(np.sign(change) * e[after]))) / DEG
    inside = np.nonzero(after & (np.abs(e) <= 1 * DEG))[0]
    reach = (t[inside[0]] - T0) if inside.size else float("nan")
    outside = np.nonzero(after & (np.abs(e) > 1 * DEG))[0]
    settle = (t[outside[-1]] - T0) if outside.size else 0.0
    if outside.size and outside[-1] == len(t) - 1:
        settle = float("nan")
    row = dict(overshoot=overshoot, reach=reach, settle=settle,
               rudder=float(np.max(np.abs(delta))) / DEG,
               max_r=float(np.max(np.abs(r[after]))) / DEG)
    if reference is not None:
        ref_psi = reference(t)
        turn = after & (np.abs(wrap_angle(ref_psi - change)) > 1 * DEG)
        row["rate_error"] = float(np.mean(np.abs(r[turn] - reference.rate(t[turn])))) / DEG
    return row


def main():
    scenario = build_scenario(default_config())
    speed = scenario.vessel.speed
    references = {
        "reference, 1 deg/s": HeadingReference(OMEGA, ZETA, 1 * DEG, 0.5 * DEG),
        "reference, R = 500 m": HeadingReference.for_turn_radius(speed, 500.0, OMEGA, ZETA,
                                                                 0.5 * DEG),
    }
    seas = {"calm": None, "waves": scenario.load}
    if len(sys.argv) > 1:  # one sea's rows only
        seas = {sys.argv[1]: seas[sys.argv[1]]}
    print("| sea | change (deg) | autopilot | setpoint | overshoot (deg) | time to new course "
          "(s, first within 1 deg) | last exit from 1 deg (s) | max rudder (deg) | "
          "max turn rate (deg/s) | mean abs(r - r_d) in the turn (deg/s) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    start = time.time()
    for sea, load in seas.items():
        for change_deg in CHANGES:
            change = change_deg * DEG
            setpoints = {"step": (step_setpoint(change), None)}
            if change_deg == 0:
                setpoints = {"none (course keeping)": (0.0, None)}
            for label, model in references.items() if change_deg else ():
                sp = model.setpoint(0.0, change, t0=T0)
                setpoints[label] = (sp, sp)
                if label == "reference, 1 deg/s":
                    setpoints["reference, 1 deg/s, heading only"] = (heading_only(sp), sp)
            for key, autopilot in scenario.autopilots.items():
                for label, (sp, ref) in setpoints.items():
                    if change_deg == 0 and load is None:
                        continue
                    result = simulate(scenario.plant, autopilot, load=load,
                                      actuator=scenario.actuator, duration=DURATION,
                                      dt=scenario.dt, setpoint=sp, output_dt=0.1)
                    m = measure(result, change, ref)
                    rate = f"{m['rate_error']:.3f}" if "rate_error" in m else "-"
                    print(f"| {sea} | {change_deg} | {NAMES[key]} | {label} | "
                          f"{m['overshoot']:.2f} | {m['reach']:.1f} | {m['settle']:.1f} | "
                          f"{m['rudder']:.1f} | "
                          f"{m['max_r']:.2f} | {rate} |", flush=True)
    print(f"\n(reference model: omega = {OMEGA} rad/s, zeta = {ZETA}, rdot_max = 0.5 deg/s^2; "
          f"R = 500 m at {speed:.2f} m/s is r_max = {speed / 500 / DEG:.3f} deg/s; "
          f"{time.time() - start:.0f} s)")


if __name__ == "__main__":
    main()
