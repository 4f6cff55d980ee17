"""The wave filter on the 4-DOF truth plant (docs/wave_filter.md, "The 4-DOF truth plant").

Each run: ``simulate_truth`` (the continuous loop; the wave-filtered law, which has no
compiled kernel, in its Python RK4 loop) of the naval vessel's sway-yaw-roll truth model
at 15 kn in the paper's sea (ITTC, Hs 4 m, T1 8 s, 135 deg, the default VERES RAO loads,
seed 1), no sensor noise, RK4 at 10 ms, DURATION s of which the first SKIP s are dropped;
the filter at its defaults with w0 from the sea state (or a factor of it), designed on
the vessel's analytic eq 9.
Usage: PYTHONPATH=src python tools/wave_filter_4dof.py [--online] [DURATION]
(``--online``: only the rows with the online, gain-scheduled w0.)
"""

import sys
import time

import numpy as np

from coursekeeper.apps.config import default_config, merge, validate
from coursekeeper.apps.scenario import build_scenario, make_autopilot
from coursekeeper.autopilots import registry
from coursekeeper.engine.truth_loop import simulate_truth

DEG = np.pi / 180
SKIP = 60.0


def run_4dof(name, filtered, *, duration=660.0, peak_factor=1.0, hs=4.0, seed=1):
    """Heading RMS, max |e|, rudder RMS (deg), rudder travel (deg/min) and max |rudder|
    (deg) of one 4-DOF run after SKIP s (or 20 s for runs shorter than 2 SKIP)."""
    online = peak_factor == "online"
    cfg = validate(merge(default_config(), {"sea": {"hs_m": hs, "seed": seed},
                                            "simulation": {"plant": "4dof"},
                                            "wave_filter": {"enabled": filtered,
                                                            "peak_frequency": "online" if online
                                                            else "sea_state"}}))
    sc = build_scenario(merge(cfg, {"simulation": {"controllers": [name]}}))
    ap = make_autopilot(name, cfg, sc.plant)
    if filtered and not online and peak_factor != 1.0:
        from coursekeeper.autopilots.wave_filter import WaveFilter
        from coursekeeper.autopilots.wave_filtered_autopilot import WaveFilteredAutopilot
        s = ap.wave_filter.copy_settings()
        s["peak_frequency"] *= peak_factor
        ap = WaveFilteredAutopilot(ap.autopilot, WaveFilter(**s))
    res = simulate_truth(sc.truth, ap, loads=sc.truth_loads, actuator=sc.actuator,
                         duration=duration, dt=0.01, output_dt=0.05)
    skip = SKIP if duration >= 2 * SKIP else 20.0
    keep = res.t >= skip
    e = res.signals["heading_error"][keep]
    d = res.signals["delta"][keep]
    minutes = (duration - skip) / 60
    w0 = res.signals["w0"][keep] if "w0" in res.signals else None
    return (np.sqrt(np.mean(e**2)) / DEG, np.max(abs(e)) / DEG, np.sqrt(np.mean(d**2)) / DEG,
            np.sum(abs(np.diff(d))) / DEG / minutes, np.max(abs(d)) / DEG,
            None if w0 is None else (w0.mean(), w0.min(), w0.max()))


CASES = (("none", False, 1.0), ("w0 sea state", True, 1.0), ("w0 0.5 x", True, 0.5),
         ("w0 online", True, "online"))


def main(duration=660.0, cases=CASES):
    print("| autopilot | filter | heading RMS (deg) | max \\|e\\| (deg) | rudder RMS (deg) "
          "| rudder travel (deg/min) | max \\|rudder\\| (deg) |")
    print("|---|---|---|---|---|---|---|")
    for name in registry.NAMES:
        for label, filtered, factor in cases:
            t0 = time.time()
            m = run_4dof(name, filtered, duration=duration, peak_factor=factor)
            if m[5] is not None:
                label += f" ({m[5][0]:.3f}, {m[5][1]:.3f}-{m[5][2]:.3f} rad/s)"
            print(f"| {registry.spec(name).label} | {label} | {m[0]:.3f} | {m[1]:.2f} "
                  f"| {m[2]:.2f} | {m[3]:.0f} | {m[4]:.1f} |", flush=True)
            print(name, label, f"{time.time() - t0:.1f}s", file=sys.stderr, flush=True)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--online"]:  # only the online rows
        main(*(float(a) for a in sys.argv[2:]), cases=CASES[-1:])
    else:
        main(*(float(a) for a in sys.argv[1:]))
