"""Markdown tables of the steering-gear campaign (docs/steering_gear.md).

    coursekeeper campaign docs/campaigns/steering_gear.toml --out results/gear
    python tools/steering_gear_table.py results/gear/summary.csv

The first table is the summary (heading RMS, mean +- 95 % interval over the seeds, rudder
RMS in brackets). With the campaign's ``runs.csv`` beside ``summary.csv`` a second one
compares ASMC+NDO with ASMC paired by seed (the same sea): the mean of the per-seed
relative difference of heading RMS, % (negative: ASMC+NDO lower), with its 95 % interval
(Student t over the seeds).
"""

import csv
import sys
from pathlib import Path

import numpy as np
from scipy.special import stdtrit

LABELS = {"smc": "SMC", "asmc": "ASMC", "asmc_ndo": "ASMC+NDO", "pid": "PID"}


def summary_table(rows):
    rates = sorted({float(r["max_rate_deg_s"]) for r in rows})
    cell = {(r["controller"], float(r["hs_m"]), float(r["max_rate_deg_s"])): r for r in rows}
    lines = ["| Hs (m) | law | " + " | ".join(f"{g:g} deg/s" for g in rates) + " |",
             "|---|---|" + "---|" * len(rates)]
    for hs in sorted({float(r["hs_m"]) for r in rows}):
        for law in LABELS:
            vals = []
            for g in rates:
                r = cell.get((law, hs, g))
                vals.append("-" if r is None else
                            f"{float(r['psi_rms_deg_mean']):.3f} +- "
                            f"{float(r['psi_rms_deg_ci95']):.3f} "
                            f"({float(r['delta_rms_deg_mean']):.1f})")
            lines.append(f"| {hs:g} | {LABELS[law]} | " + " | ".join(vals) + " |")
    return lines


def paired_table(runs, a="asmc_ndo", b="asmc"):
    """Per-seed relative difference of heading RMS of law ``a`` against law ``b``, %."""
    psi = {(r["controller"], float(r["hs_m"]), float(r["max_rate_deg_s"]), r["seed"]):
           float(r["psi_rms_deg"]) for r in runs}
    rates = sorted({k[2] for k in psi})
    lines = ["| Hs (m) | " + " | ".join(f"{g:g} deg/s" for g in rates) + " |",
             "|---|" + "---|" * len(rates)]
    for hs in sorted({k[1] for k in psi}):
        vals = []
        for g in rates:
            seeds = sorted(k[3] for k in psi if k[:3] == (a, hs, g) and (b, hs, g, k[3]) in psi)
            d = 100.0 * np.array([psi[(a, hs, g, s)] / psi[(b, hs, g, s)] - 1.0 for s in seeds])
            half = (stdtrit(d.size - 1, 0.975) * d.std(ddof=1) / np.sqrt(d.size)
                    if d.size > 1 else float("nan"))
            vals.append(f"{d.mean():+.1f} +- {half:.1f}" if d.size else "-")
        lines.append(f"| {hs:g} | " + " | ".join(vals) + " |")
    return lines


def main(path):
    path = Path(path)
    print("\n".join(summary_table(list(csv.DictReader(open(path))))))
    runs = path.with_name("runs.csv")
    if runs.exists():
        print()
        print("\n".join(paired_table(list(csv.DictReader(open(runs))))))


if __name__ == "__main__":
    main(sys.argv[1])
