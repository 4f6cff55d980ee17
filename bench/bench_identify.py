"""Benchmark of ``coursekeeper identify``: time and memory against the log's length.

Usage::

    python bench/bench_identify.py            # 4k, 16k, 64k rows
    python bench/bench_identify.py --quick    # 2k, 8k rows (a smoke test)

Two kinds of log, each at every size, each identified in a fresh process (so the peak
resident memory, Linux's ``VmHWM``, is that run's; the compiled simulation is loaded
from numba's cache after a warm-up run):

* a noisy 20/20 zig-zag of the 1-DOF ship at 10 Hz (identified, exit 0);
* ``simulate``'s PID course keeping in Hs 4 m at 10 Hz with all four controllers' columns
  (refused, exit 2, after both fits: the case that was quadratic, 4k rows 73 s).

Prints one JSON object: per log and size the wall time (s), the peak memory (MB) and the
time per row relative to the smallest size (``ratio``: 1 for a linear cost, 16 for a
quadratic one from 4k to 64k rows). Writes nothing else.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

RUN = """
import sys, time
from coursekeeper.apps.cli import main
t0 = time.perf_counter()
code = main(["identify", sys.argv[1], "--controller", sys.argv[2], "--out", sys.argv[3],
             "--overwrite", "--quiet"])
peak = next(line.split()[1] for line in open("/proc/self/status") if line.startswith("VmHWM"))
print(code, time.perf_counter() - t0, peak)
"""


def zigzag_log(path: Path, rows: int) -> None:
    """A noisy 20/20 zig-zag of the 1-DOF truth at 10 Hz (0.1 deg, 2 deg/min noise)."""
    from coursekeeper.apps.manoeuvres import zigzag
    from coursekeeper.ship.vessel import NAVAL_VESSEL

    zz = zigzag(NAVAL_VESSEL.steering_model(), speed=NAVAL_VESSEL.speed,
                duration=(rows - 1) * 0.1, dt=0.1)
    rng = np.random.default_rng(1)
    cols = [zz.t, np.rad2deg(zz.psi) + rng.normal(0.0, 0.1, zz.t.size),
            np.rad2deg(zz.r) + rng.normal(0.0, 2.0 / 60.0, zz.t.size), np.rad2deg(zz.delta)]
    np.savetxt(path, np.column_stack(cols), delimiter=",", comments="", fmt="%.10g",
               header="t_s,zz_psi_deg,zz_r_deg_s,zz_delta_deg")


def course_keeping_log(folder: Path, rows: int) -> Path:
    """``simulate``'s timeseries.csv of four controllers in Hs 4 m at 10 Hz."""
    from coursekeeper.apps.cli import main

    out = folder / f"sim{rows}"
    code = main(["simulate", "--duration", f"{(rows - 1) * 0.1:g}", "--output-dt", "0.1",
                 "--hs", "4", "--out", str(out), "--quiet"])
    assert code == 0
    return out / "timeseries.csv"


def identify(log: Path, prefix: str, out: Path) -> dict:
    """One ``identify`` in a fresh process: exit code, wall time (s), peak memory (MB)."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    line = subprocess.run([sys.executable, "-c", RUN, str(log), prefix, str(out)], env=env,
                          capture_output=True, text=True, check=True).stdout.split()
    return {"exit": int(line[0]), "seconds": float(line[1]),
            "peak_mb": float(line[2]) / 1024.0, "bytes": log.stat().st_size}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2k and 8k rows")
    sizes = [2000, 8000] if parser.parse_args().quick else [4000, 16000, 64000]
    result = {"sizes": sizes}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        logs = {}
        for n in sizes:
            zigzag_log(folder / f"zz{n}.csv", n)
            logs[("zigzag", n)] = (folder / f"zz{n}.csv", "zz")
            logs[("course_keeping_pid", n)] = (course_keeping_log(folder, n), "pid")
        identify(*logs[("zigzag", sizes[0])], folder / "warm.toml")  # compile once
        for kind in ("zigzag", "course_keeping_pid"):
            runs = {n: identify(*logs[(kind, n)], folder / "out.toml") for n in sizes}
            base = runs[sizes[0]]["seconds"] / sizes[0]
            for n, run in runs.items():
                run["ratio"] = round(run["seconds"] / n / base, 3)
            result[kind] = runs
    result["date"] = time.strftime("%Y-%m-%d")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
