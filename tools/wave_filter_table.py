"""The wave filter's trade over sea states and sensor noise (docs/wave_filter.md).

Each run: the NMEA lockstep path (nmea.realtime.run_lockstep), the naval vessel at
15 kn in an ITTC sea (T1 8 s, 135 deg, strip-theory yaw moment, sea.disturbance =
"strip", seed 1; the --online tables use the default VERES RAO loads), control and
sensors at 20 Hz (at 10 Hz the NDO's a = 30 1/s is beyond the sample rate, a dt = 3,
and ASMC+NDO chatters between the stops with or without filter), sensor noise seeded,
660 s of which the first 60 s are dropped.
Usage: PYTHONPATH=src python tools/wave_filter_table.py [HS ...]

``--online``: the peak frequency w0 given by the sea state, estimated online
(``WaveFilter(..., "online")``) or deliberately wrong (0.5x, 2x), at Hs 4 m with
0.1 deg + 2 deg/min of sensor noise: ``PYTHONPATH=src python tools/wave_filter_table.py
--online``. ``--online-4dof``: the same on the 4-DOF truth plant.
"""

import sys
import time

import numpy as np

from coursekeeper.apps.config import default_config, merge
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.autopilots import registry
from coursekeeper.autopilots.wave_filter import (
    DEG,
    ROT_UNIT,
    WaveFilter,
    encounter_peak_frequency,
)
from coursekeeper.autopilots.wave_filtered_autopilot import WaveFilteredAutopilot
from coursekeeper.engine.stepper import HeldRudderShip
from coursekeeper.nmea.autopilot import NmeaAutopilot
from coursekeeper.nmea.realtime import run_lockstep
from coursekeeper.nmea.simulated_ship import NmeaShip

NOISES = {"none": (0.0, 0.0), "0.1 deg + 2 deg/min": (0.1 * DEG, 2 * ROT_UNIT),
          "0.2 deg + 5 deg/min": (0.2 * DEG, 5 * ROT_UNIT)}
DURATION, SKIP, RATE = 660.0, 60.0, 20.0


def one_run(name, hs, noise, filtered, peak=1.0, plant_kind="1dof", w0_log=None,
            disturbance="auto"):
    """One lockstep run; ``peak``: a factor on the sea state's w0, or ``"online"``;
    ``w0_log``: a list that receives the filter's w0 at every control step;
    ``disturbance``: ``sea.disturbance`` (the trade table uses ``"strip"``)."""
    cfg = merge(default_config(), {"sea": {"hs_m": hs, "disturbance": disturbance},
                                   "simulation": {"plant": plant_kind}})
    sc = build_scenario(cfg)
    plant = sc.plant
    law = registry.make(name, plant)
    wf = None
    if filtered:
        sea = cfg["sea"]
        w0 = encounter_peak_frequency(sea["period_s"], cfg["vessel"]["speed_kn"] * 1852 / 3600,
                                      np.deg2rad(sea["heading_deg"]))
        sp, sr = NOISES[noise]
        wf = WaveFilter(plant, "online" if peak == "online" else peak * w0,
                        heading_noise=max(sp, 0.1 * DEG), rate_noise=max(sr, 2 * ROT_UNIT),
                        sample_time=1 / RATE)
        law = WaveFilteredAutopilot(law, wf)
        if w0_log is not None:
            inner = law.step

            def logged(*args, **kw):
                out = inner(*args, **kw)
                w0_log.append(wf.peak_frequency)
                return out
            law.step = logged
    if plant_kind == "4dof":
        stepper = HeldRudderShip(sc.truth, sc.truth_loads, sc.actuator, dt=0.01)
    else:
        stepper = HeldRudderShip(plant, sc.load, sc.actuator, dt=0.01)
    ship = NmeaShip(stepper, heading_noise=NOISES[noise][0], rate_noise=NOISES[noise][1], rng=7)
    pilot = NmeaAutopilot(law, setpoint=0.0)
    out = run_lockstep(pilot, ship, rate=RATE, duration=DURATION)
    keep = out["t"] >= SKIP
    e = (out["psi"][keep] + np.pi) % (2 * np.pi) - np.pi
    d = out["rudder"][keep]
    minutes = (DURATION - SKIP) / 60
    return (np.sqrt(np.mean(e**2)) / DEG, np.max(abs(e)) / DEG, np.sqrt(np.mean(d**2)) / DEG,
            np.sum(abs(np.diff(d))) / DEG / minutes, int(np.isnan(out["order"][keep]).sum()))


def heading_peak(name="pid", hs=4.0, plant_kind="1dof"):
    """Peak frequency (rad/s) of the wave part of the heading in a noise-free unfiltered
    run (Welch spectrum above 0.3 rad/s): the frequency the filter should notch."""
    from scipy import signal

    cfg = merge(default_config(), {"sea": {"hs_m": hs}, "simulation": {"plant": plant_kind}})
    sc = build_scenario(cfg)
    if plant_kind == "4dof":
        stepper = HeldRudderShip(sc.truth, sc.truth_loads, sc.actuator, dt=0.01)
    else:
        stepper = HeldRudderShip(sc.plant, sc.load, sc.actuator, dt=0.01)
    pilot = NmeaAutopilot(registry.make(name, sc.plant), setpoint=0.0)
    out = run_lockstep(pilot, NmeaShip(stepper, rng=7), rate=RATE, duration=DURATION)
    psi = np.unwrap(out["psi"][out["t"] >= SKIP])
    f, p = signal.welch(psi - psi.mean(), fs=RATE, nperseg=4096)
    w = 2 * np.pi * f
    band = w > 0.3
    return float(w[band][np.argmax(p[band])])


def online_table(plant_kind="1dof", names=None):
    """Markdown table: heading and rudder with w0 from the sea state, online, 0.5x, 2x."""
    noise = "0.1 deg + 2 deg/min"
    peaks = [("sea state", 1.0), ("online", "online"), ("0.5 x sea state", 0.5),
             ("2 x sea state", 2.0)]
    lines = [f"heading spectrum peak (PID, no filter, no noise): "
             f"{heading_peak(plant_kind=plant_kind):.3f} rad/s", "",
             "| autopilot | w0 | w0 used (rad/s) | heading RMS (deg) | max \\|e\\| (deg) "
             "| rudder RMS (deg) | rudder travel (deg/min) |", "|---|---|---|---|---|---|---|"]
    for name in names or registry.NAMES:
        a = one_run(name, 4.0, noise, False, plant_kind=plant_kind)
        lines.append(f"| {registry.spec(name).label} | no filter | - | {a[0]:.3f} | {a[1]:.2f} "
                     f"| {a[2]:.2f} | {a[3]:.0f} |")
        for label, peak in peaks:
            log = []
            t0 = time.time()
            b = one_run(name, 4.0, noise, True, peak=peak, plant_kind=plant_kind, w0_log=log)
            w = np.array(log)[int(SKIP * RATE):]
            used = (f"{w.mean():.3f} ({w.min():.3f}-{w.max():.3f})" if peak == "online"
                    else f"{w[0]:.3f}")
            lines.append(f"| {registry.spec(name).label} | {label} | {used} | {b[0]:.3f} "
                         f"| {b[1]:.2f} | {b[2]:.2f} | {b[3]:.0f} |")
            print(name, label, b, f"{time.time() - t0:.1f}s", file=sys.stderr, flush=True)
    return "\n".join(lines)


def main(heights=(2.0, 4.0, 6.0)):
    rows = []
    for hs in heights:
        for noise in NOISES:
            for name in registry.NAMES:
                t0 = time.time()
                a = one_run(name, hs, noise, False, disturbance="strip")
                b = one_run(name, hs, noise, True, disturbance="strip")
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
    if sys.argv[1:2] == ["--online"]:
        print(online_table())
    elif sys.argv[1:2] == ["--online-4dof"]:
        print(online_table("4dof"))
    else:
        main(tuple(float(a) for a in sys.argv[1:]) or (2.0, 4.0, 6.0))
