"""Steps per second of the single runs in loads that follow the heading, against the same
runs in the fixed-angle load, measured in one process (warm, best of three; the paper's
scenario, ASMC+NDO, 60 components, dt = 0.01 s)::

    PYTHONPATH=src python tools/turning_speed.py
"""

import json
import time

import numpy as np

from coursekeeper.apps.config import default_config, merge
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.engine import batch
from coursekeeper.engine.simulate import simulate
from coursekeeper.engine.truth_loop import simulate_truth


def rate(run, duration, dt, repeat=3):
    """Steps per second of ``run(duration)``, best of ``repeat``."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        run(duration)
        best = min(best, time.perf_counter() - t0)
    return duration / dt / best


def main():
    out = {}
    sc = build_scenario(merge(default_config(), {"sea": {"follow_heading": True}}))
    ap, dt = sc.autopilots["asmc_ndo"], sc.dt

    def one(load):
        return lambda d: simulate(sc.plant, ap, load=load, duration=d, dt=dt, output_dt=0.1)

    one(sc.load)(1.0)
    one(sc.turning)(1.0)  # compile, or load the caches
    out["1dof_fixed_compiled"] = rate(one(sc.load), 600.0, dt)
    out["1dof_turning_compiled"] = rate(one(sc.turning), 600.0, dt)
    batch.USE_NUMBA = False
    out["1dof_turning_python"] = rate(one(sc.turning), 20.0, dt, 1)
    batch.USE_NUMBA = None
    st = build_scenario(merge(default_config(), {"sea": {"follow_heading": True},
                                                 "simulation": {"plant": "4dof"}}))

    def four(loads, engine):
        return lambda d: simulate_truth(st.truth, ap, loads=loads, duration=d, dt=dt,
                                        output_dt=0.1, engine=engine)

    four(st.truth_loads, "numba")(1.0)
    four(st.turning, "numba")(1.0)
    out["4dof_fixed_compiled"] = rate(four(st.truth_loads, "numba"), 600.0, dt)
    out["4dof_turning_compiled"] = rate(four(st.turning, "numba"), 600.0, dt)
    out["4dof_fixed_python"] = rate(four(st.truth_loads, "numpy"), 20.0, dt, 1)
    out["4dof_turning_python"] = rate(four(st.turning, "numpy"), 20.0, dt, 1)
    for plant in ("1dof", "4dof"):
        out[f"{plant}_turning_vs_fixed"] = (out[f"{plant}_turning_compiled"]
                                            / out[f"{plant}_fixed_compiled"])
        out[f"{plant}_compiled_vs_python"] = (out[f"{plant}_turning_compiled"]
                                              / out[f"{plant}_turning_python"])
    print(json.dumps({k: float(f"{v:.3g}") for k, v in out.items()}, indent=1))


if __name__ == "__main__":
    main()
