"""Benchmark of the batch engine: the issue-4 JSON, scaling in ships/steps/components, a plot.

Usage::

    python bench/bench_batch.py                 # JSON on stdout, bench/scaling.png
    python bench/bench_batch.py --memory        # also 100,000 ships x 600 s, metrics only
    python bench/bench_batch.py --quick         # small sizes (a smoke test)

Writes ``bench/results.json`` (the JSON plus the scaling tables) and
``bench/scaling.png`` (wall time against ships, steps and components, with the
straight line through the origin fitted to each).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # idle BLAS threads would spin on our cores

import numpy as np  # noqa: E402

from coursekeeper.apps.bench import make_loads, measure_memory, run_benchmark, time_batch  # noqa: E402

HERE = Path(__file__).resolve().parent


def scaling(quick: bool = False) -> dict:
    """Wall time of metrics-only ASMC+NDO batches, varying one size at a time."""
    base_ships, base_duration, base_components = (200, 10.0, 60) if quick else (1000, 30.0, 60)
    ships = [250, 500, 1000, 2000, 4000] if not quick else [50, 100, 200]
    durations = [7.5, 15.0, 30.0, 60.0, 120.0] if not quick else [2.5, 5.0, 10.0]
    components = [15, 30, 60, 120, 240] if not quick else [15, 30, 60]
    loads = make_loads(max(ships), max(components))
    time.sleep(0.5)

    def cut(n_ships, n_comp):
        return tuple(np.ascontiguousarray(a[:n_ships, :n_comp]) for a in loads)

    out = {"ships": [], "steps": [], "components": []}
    for s in ships:
        sec = time_batch(s, base_duration, base_components, loads=cut(s, base_components),
                         repeat=2)
        out["ships"].append({"x": s, "seconds": sec})
    for d in durations:
        sec = time_batch(base_ships, d, base_components, loads=cut(base_ships, base_components),
                         repeat=2)
        out["steps"].append({"x": int(round(d / 0.01)), "seconds": sec})
    for c in components:
        sec = time_batch(base_ships, base_duration, c, loads=cut(base_ships, c), repeat=2)
        out["components"].append({"x": c, "seconds": sec})
    out["fixed"] = {"ships": base_ships, "steps": int(round(base_duration / 0.01)),
                    "components": base_components}
    for key in ("ships", "steps", "components"):
        x = np.array([r["x"] for r in out[key]], float)
        y = np.array([r["seconds"] for r in out[key]])
        slope, intercept = np.polyfit(x, y, 1)
        fit = slope * x + intercept
        out[f"{key}_fit"] = {"seconds_per_unit": slope, "intercept_s": intercept,
                             "r2": float(1 - np.sum((y - fit) ** 2) / np.sum((y - y.mean()) ** 2))}
    return out


def plot(scale: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fixed = scale["fixed"]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
    labels = {"ships": "ships", "steps": "RK4 steps (dt = 0.01 s)",
              "components": "wave components"}
    for ax, key in zip(axes, ("ships", "steps", "components"), strict=True):
        x = np.array([r["x"] for r in scale[key]], float)
        y = np.array([r["seconds"] for r in scale[key]])
        fit = scale[f"{key}_fit"]
        xx = np.linspace(0, x.max() * 1.05, 50)
        ax.plot(x, y, "o", label="measured")
        ax.plot(xx, fit["seconds_per_unit"] * xx + fit["intercept_s"], "-",
                label=f"linear fit, R² = {fit['r2']:.4f}")
        ax.set_xlabel(labels[key])
        ax.set_ylabel("wall time, s")
        ax.set_xlim(0, None)
        ax.set_ylim(0, None)
        others = ", ".join(f"{v} {k}" for k, v in fixed.items() if k != key)
        ax.set_title(f"varying {key} ({others})", fontsize=9)
        ax.legend(fontsize=8)
    fig.suptitle("coursekeeper batch engine, ASMC+NDO, metrics only", fontsize=10)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes (smoke test)")
    parser.add_argument("--memory", action="store_true",
                        help="also 100,000 ships x 600 s metrics-only peak RSS (minutes)")
    parser.add_argument("--out", type=Path, default=HERE, help="folder for results and plot")
    args = parser.parse_args(argv)
    if args.quick:
        result = run_benchmark(ships=200, duration=10.0, single_duration=60.0,
                               baseline_duration=2.0, repeat=1)
    else:
        result = run_benchmark()
    if args.memory:
        result["memory"] = measure_memory(100_000, 600.0)
    result["scaling"] = scaling(quick=args.quick)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps(result, indent=2) + "\n")
    plot(result["scaling"], args.out / "scaling.png")
    json.dump(result, sys.stdout, indent=2)
    print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
