"""The wave filter's trade over sea states and sensor noise (docs/wave_filter.md).

Each run: the NMEA lockstep path (nmea.realtime.run_lockstep), the naval vessel at
15 kn in an ITTC sea (T1 8 s, 135 deg, strip-theory yaw moment of the default
configuration, seed 1), control and sensors at 20 Hz (at 10 Hz the NDO's a = 30 1/s
is beyond the sample rate, a dt = 3, and ASMC+NDO chatters between the stops with or
without filter), sensor noise seeded, 660 s of which the first 60 s are dropped.
Usage: PYTHONPATH=src python tools/wave_filter_table.py [HS ...]
"""

import sys
import time

import numpy as np

from coursekeeper.apps.config import build_scenario, default_config, merge
from coursekeeper.autopilots import registry
from coursekeeper.autopilots.wave_filter import (
    DEG,
    ROT_UNIT,
    WaveFilter,
    WaveFilteredAutopilot,
    encounter_peak_frequency,
)
from coursekeeper.engine.stepper import HeldRudderShip
from coursekeeper.nmea.autopilot import NmeaAutopilot
from coursekeeper.nmea.realtime import NmeaShip, run_lockstep

NOISES = {"none": (0.0, 0.0), "0.1 deg + 2 deg/min": (0.1 * DEG, 2 * ROT_UNIT),
          "0.2 deg + 5 deg/min": (0.2 * DEG, 5 * ROT_UNIT)}
DURATION, SKIP, RATE = 660.0, 60.0, 20.0


def one_run(name, hs, noise, filtered):
    cfg = merge(default_config(), {"sea": {"hs_m": hs}})
    sc = build_scenario(cfg)
    plant = sc.plant
    law = registry.make(name, plant)
    if filtered:
        sea = cfg["sea"]
        w0 = encounter_peak_frequency(sea["period_s"], cfg["vessel"]["speed_kn"] * 1852 / 3600,
                                      np.deg2rad(sea["heading_deg"]))
        sp, sr = NOISES[noise]
        law = WaveFilteredAutopilot(law, WaveFilter(
            plant, w0, heading_noise=max(sp, 0.1 * DEG), rate_noise=max(sr, 2 * ROT_UNIT),
            sample_time=1 / RATE))
    ship = NmeaShip(HeldRudderShip(plant, sc.load, sc.actuator, dt=0.01),
                    heading_noise=NOISES[noise][0], rate_noise=NOISES[noise][1], rng=7)
    pilot = NmeaAutopilot(law, setpoint=0.0)
    out = run_lockstep(pilot, ship, rate=RATE, duration=DURATION)
    keep = out["t"] >= SKIP
    e = (out["psi"][keep] + np.pi) % (2 * np.pi) - np.pi
    d = out["rudder"][keep]
    minutes = (DURATION - SKIP) / 60
    return (np.sqrt(np.mean(e**2)) / DEG, np.max(abs(e)) / DEG, np.sqrt(np.mean(d**2)) / DEG,
            np.sum(abs(np.diff(d))) / DEG / minutes, int(np.isnan(out["order"][keep]).sum()))


def main(heights=(2.0, 4.0, 6.0)):
    rows = []
    for hs in heights:
        for noise in NOISES:
            for name in registry.NAMES:
                t0 = time.time()
                a, b = one_run(name, hs, noise, False), one_run(name, hs, noise, True)
                rows.append((hs, noise, name, a, b))
                print(f"{hs} {noise} {name} {a} {b} {time.time() - t0:.1f}s", file=sys.stderr,
                      flush=True)
    print("| Hs (m) | sensor noise | autopilot | heading RMS (deg) | max \\|e\\| (deg) "
          "| rudder RMS (deg) | rudder travel (deg/min) |")
    print("|---|---|---|---|---|---|---|")
    for hs, noise, name, a, b in rows:
        print(f"| {hs:g} | {noise} | {registry.spec(name).label} | {a[0]:.3f} -> {b[0]:.3f} "
              f"| {a[1]:.2f} -> {b[1]:.2f} | {a[2]:.2f} -> {b[2]:.2f} | {a[3]:.0f} -> {b[3]:.0f} |")
        if a[4] or b[4]:
            print(f"<!-- not steering: {a[4]} / {b[4]} ticks -->")


if __name__ == "__main__":
    main(tuple(float(a) for a in sys.argv[1:]) or (2.0, 4.0, 6.0))
