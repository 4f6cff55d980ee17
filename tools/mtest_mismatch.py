"""Issue 22 item 2: false alarms of the model innovation test when the pilot's model is not
the ship. Honest sensors (gyro 0.2 deg, rate gyro 5 deg/min, 20 Hz), ASMC designed on the
paper's eq 9 at 15 kn; the simulated ship differs. Each refusal is counted and the operator
resumes at once, so a run gives refusals per hour. Prints one line per case.

    python tools/mtest_mismatch.py [seconds] [hs ...] [--only NAME ...]
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from coursekeeper.apps.config import default_config, merge, validate
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot
from coursekeeper.engine.stepper import HeldRudderShip
from coursekeeper.nmea.autopilot import NmeaAutopilot
from coursekeeper.nmea.sentences import ROT_UNIT
from coursekeeper.nmea.simulated_ship import NmeaShip
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.waves.wave_load import WaveLoad

DEG = np.pi / 180
RATE = 20.0


def scenario(hs, seed, **over):
    cfg = {"sea": {"hs_m": hs, "seed": seed}}
    for key, value in over.items():
        section, name = key.split(".")
        cfg.setdefault(section, {})[name] = value
    return build_scenario(validate(merge(default_config(), cfg)))


def with_moment(load, moment):
    """``load`` plus a steady yaw moment, N m (a component at zero frequency)."""
    return WaveLoad(np.append(load.omega_e, 0.0), np.append(load.cos_amp, moment),
                    np.append(load.sin_amp, 0.0), np.append(load.phase, 0.0))


def ship_for(case, hs, seed, psi0=0.0):
    """(pilot's design model, HeldRudderShip, pilot's gear_rate) of a mismatch case."""
    design = scenario(hs, seed)
    model, load = design.plant, design.load if hs > 0 else None
    gear = None
    act = None
    plant = model
    kind, _, arg = case.partition(":")
    if kind == "a3":
        plant = model.scaled(f3=float(arg))
    elif kind == "a12":
        plant = model.scaled(f1=float(arg), f2=float(arg))
    elif kind == "speed":
        s = scenario(hs, seed, **{"vessel.speed_kn": float(arg)})
        plant, load = s.plant, s.load if hs > 0 else None
    elif kind in ("gear", "gear_told"):
        act = RudderActuator(max_rate=float(arg) * DEG, time_constant=0.5)
        gear = float(arg) * DEG if kind == "gear_told" else None
    elif kind == "truth":
        s = scenario(hs, seed, **{"simulation.plant": "4dof"})
        plant, load = s.truth, s.truth_loads if hs > 0 else None
    elif kind == "wind":
        base = load if load is not None else WaveLoad(np.zeros(0), np.zeros(0), np.zeros(0),
                                                      np.zeros(0))
        load = with_moment(base, float(arg) * 1e6)
    elif kind != "same":
        raise SystemExit(f"unknown case {case!r}")
    return model, HeldRudderShip(plant, load, act, dt=0.05, psi0=psi0), gear


def run(case, hs, seed, duration):
    """``case`` may end in ``+turn`` (the ship starts 30 deg off the setpoint: a course
    change, full rudder) and ``+norsa`` (no RSA read: the filter drives its gear model with
    the orders)."""
    case, *mods = case.split("+")
    model, hull, gear = ship_for(case, hs, seed, 30 * DEG if "turn" in mods else 0.0)
    ship = NmeaShip(hull, heading_noise=0.2 * DEG, rate_noise=5 * ROT_UNIT, rng=seed)
    pilot = NmeaAutopilot(AdaptiveSlidingModeAutopilot(model), setpoint=0.0, innovation=True,
                          gear_rate=gear)
    test = pilot.model_test
    worst = {"nis": 0.0, "z": 0.0, "sum": 0.0}
    inner = test.test

    def recorded(quantity, value, t, rate=None):
        ok = inner(quantity, value, t, rate)
        if test.last_nis is not None:
            worst["nis"] = max(worst["nis"], test.last_nis / test.gamma)
        if test.last_z is not None:
            worst["z"] = max(worst["z"], abs(test.last_z) / np.sqrt(test.gamma))
            n = len(test._windows[quantity]) + (0 if ok else 1)
            bound = test._sum_bounds.get(n) or test._sum_bounds.get(n - 1)
            if bound:
                worst["sum"] = max(worst["sum"], test.last_sum / bound)
        return ok

    test.test = recorded
    refusals, psi_max = 0, 0.0
    for _ in range(int(duration * RATE)):
        t = ship.ship.t
        lines = ship.sentences()
        if "norsa" in mods:
            lines = [line for line in lines if "RSA" not in line[:6]]
        pilot.feed_text("\n".join(lines), t)
        order = pilot.order(t)
        if pilot.model_hold is not None:
            refusals += 1
            pilot.resume(t)
        psi_max = max(psi_max, abs(ship.ship.psi))
        ship.obey(pilot.sentence_for(order))
        ship.advance(1.0 / RATE)
    return refusals, worst, psi_max, test.x[4], test.x[5], test.untested


CASES = ["same", "a3:0.6", "a3:1.5", "a12:0.5", "a12:2", "speed:10", "speed:20",
         "gear:2.32", "gear:5", "gear_told:2.32", "gear_told:5", "truth", "wind:0.2",
         "gear:2.32+norsa", "gear:5+norsa", "gear_told:2.32+norsa", "gear_told:5+norsa",
         "same+turn", "a3:0.6+turn", "a3:1.5+turn", "a12:0.5+turn", "a12:2+turn",
         "speed:10+turn", "speed:20+turn", "truth+turn", "wind:0.2+turn",
         "gear_told:2.32+turn", "gear:5+turn"]

if __name__ == "__main__":
    args = sys.argv[1:]
    only = None
    if "--only" in args:
        i = args.index("--only")
        only, args = args[i + 1:], args[:i]
    duration = float(args[0]) if args else 120.0
    seas = [float(a) for a in args[1:]] or [4.0, 6.0]
    for hs in seas:
        for case in only or CASES:
            t0 = time.perf_counter()
            seed = int(os.environ.get("SEED", 21 if hs == 4.0 else 22))
            n, worst, psi_max, bias, c, untested = run(case, hs, seed, duration)
            print(f"Hs {hs:g} {case:15s} {duration:6.0f} s: refusals {n:3d} "
                  f"({n * 3600 / duration:7.1f}/h)  nis {worst['nis']:.2f} z {worst['z']:.2f} "
                  f"sum {worst['sum']:.2f} of bound; |psi| max {psi_max / DEG:5.1f} deg; "
                  f"b {bias / DEG:+.3f} deg/s^2, c {c:+.2f}, untested {untested} "
                  f"({time.perf_counter() - t0:.0f} s)", flush=True)
