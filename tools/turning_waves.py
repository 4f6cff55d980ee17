"""Course changes in the paper's waves: loads fixed at the initial encounter angle against
loads that follow the heading (``sea.follow_heading``, :mod:`coursekeeper.waves.turning`).

The default scenario (naval vessel at 15 kn, eq 9 plant, the paper's ITTC sea Hs 4 m,
T1 8 s meeting the ship at 135 deg at the start, the `rao` load, seeds 1-5); the change is
commanded at t = 10 s from 0 deg through the reference model at 1 deg/s; 900 s runs,
dt = 0.01 s. Writes the markdown table of docs/course_changing.md to stdout::

    PYTHONPATH=src python tools/turning_waves.py
"""

import sys
import time
from pathlib import Path

import numpy as np

from coursekeeper.apps.config import default_config, merge
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.autopilots.reference_model import HeadingReference
from coursekeeper.engine.simulate import simulate

sys.path.insert(0, str(Path(__file__).parent))
from course_changing import DEG, NAMES, OMEGA, T0, ZETA  # noqa: E402

DURATION, AFTER = 900.0, 250.0  # run length; the statistics window starts here (s)
CHANGES = (45, 90, 180)
SEEDS = (1, 2, 3, 4, 5)


def measure(result, final):
    """Overshoot beyond the final heading (rad, in the sense of the turn; the heading is
    continuous, not wrapped, so a 180 deg turn is measured too), time from the command to
    the first sample within 1 deg of it (s) and the largest applied rudder (rad)."""
    t, psi, delta = result.t, result.psi, result.delta
    after = t >= T0
    e = psi - final
    overshoot = max(0.0, float(np.max(np.sign(final) * e[after])))
    inside = np.nonzero(after & (np.abs(e) <= 1 * DEG))[0]
    return dict(overshoot=overshoot / DEG,
                reach=(t[inside[0]] - T0) if inside.size else float("nan"),
                rudder=float(np.max(np.abs(delta))) / DEG)


def main():
    start = time.time()
    print("| change (deg) | autopilot | loads | overshoot (deg) | time to new course (s) | "
          "max rudder (deg) | heading RMS after 250 s (deg) | yaw moment RMS after 250 s "
          "(MN m) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    model = HeadingReference(OMEGA, ZETA, 1 * DEG, 0.5 * DEG)
    for change_deg in CHANGES:
        change = change_deg * DEG
        sp = model.setpoint(0.0, change, t0=T0)
        for key in ("asmc_ndo", "pid"):
            for label, follow in (("fixed at 135 deg", False), ("follow the heading", True)):
                rows = []
                for seed in SEEDS:
                    sc = build_scenario(merge(default_config(), {
                        "sea": {"seed": seed, "follow_heading": follow}}))
                    load = sc.turning if follow else sc.load
                    res = simulate(sc.plant, sc.autopilots[key], load=load, actuator=sc.actuator,
                                   duration=DURATION, dt=sc.dt, setpoint=sp, output_dt=0.1)
                    m = measure(res, float(sp(np.inf)))
                    late = res.t >= AFTER
                    m["psi_rms"] = float(np.sqrt(np.mean((res.psi[late] - sp(res.t[late]))**2)))
                    m["d_rms"] = float(np.sqrt(np.mean(res.d[late] ** 2)))
                    rows.append(m)
                mean = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
                print(f"| {change_deg} | {NAMES[key]} | {label} | {mean['overshoot']:.2f} | "
                      f"{mean['reach']:.1f} | {mean['rudder']:.1f} | "
                      f"{mean['psi_rms'] / DEG:.3f} | {mean['d_rms'] / 1e6:.3f} |", flush=True)
    print(f"\n(means over seeds {', '.join(map(str, SEEDS))}; {time.time() - start:.0f} s)")


if __name__ == "__main__":
    main()
