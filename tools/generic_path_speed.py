"""Ship-steps per second of the generic batch path against the compiled engine (issue 24).

A batch of 200 ships, 10 s at dt = 0.01 s, the paper's sea (60 components, one sea
realisation per ship): the built-in ASMC+NDO law run by the compiled engine
(``engine="auto"``: numba when installed), by its numpy engine, and by the generic
path (:func:`coursekeeper.engine.generic.simulate_generic` on
:class:`~coursekeeper.ship.plant.SteeringPlant`, the law's own vectorised methods). Each
timing is the best of ``--repeat`` runs after one warm-up run (compilation excluded).

Usage: ``python tools/generic_path_speed.py [--ships 200] [--duration 10] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import platform
import time

from coursekeeper.apps.bench import make_loads
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.engine.batch import resolve_engine, simulate_batch
from coursekeeper.engine.generic import simulate_generic
from coursekeeper.ship.plant import SteeringPlant
from coursekeeper.ship.vessel import NAVAL_VESSEL


def best_of(fn, repeat: int) -> float:
    fn()  # warm-up (compilation, caches)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def machine() -> str:
    """The CPU's model name and the cores this process may use."""
    import os

    name = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            name = next(line.split(":", 1)[1].strip() for line in f
                        if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{name}, {len(os.sched_getaffinity(0))} cores, load {os.getloadavg()[0]:.1f}"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ships", type=int, default=200)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    model = NAVAL_VESSEL.steering_model()
    law = AsmcNdoAutopilot(model)
    loads = make_loads(args.ships, components=60, seed=7)
    dt = 0.01
    kw = dict(loads=loads, duration=args.duration, dt=dt)
    ship_steps = args.ships * round(args.duration / dt)
    rows = {
        f"engine ({resolve_engine('auto')})": lambda: simulate_batch(model, law, **kw),
        "engine (numpy)": lambda: simulate_batch(model, law, engine="numpy", **kw),
        "generic": lambda: simulate_generic(SteeringPlant(model), law, **kw),
    }
    print(f"machine: {machine()}, python {platform.python_version()}; "
          f"{args.ships} ships x {args.duration} s, "
          f"dt {dt} s, best of {args.repeat}")
    rates = {}
    for name, fn in rows.items():
        rates[name] = ship_steps / best_of(fn, args.repeat)
        print(f"{name:16s} {rates[name]:12.4g} ship-steps/s")
    first = next(iter(rates))
    print(f"generic / {first}: {rates['generic'] / rates[first]:.4g}; generic / engine (numpy): "
          f"{rates['generic'] / rates['engine (numpy)']:.4g}")


if __name__ == "__main__":
    main()
