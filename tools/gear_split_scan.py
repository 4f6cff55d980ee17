"""How the gear's budget is shared between ``k`` and the boundary layer: a scan of the
heading loop's damping ratio ``zeta`` (module eq 3 of
:mod:`coursekeeper.autopilots.gear_matched`; docs/steering_gear.md, "Choosing zeta").

For each ``zeta`` a campaign steers the eq 9 ship and the surge-sway-roll-yaw truth model
(laws designed on eq 9) on the SOLAS-minimum and 5 deg/s gears in the paper's sea (Hs 4 m,
VERES table about the CG, seeds 1-3, 600 s), and prints, per plant and gear, each law's
mean heading RMS and the worst sliding-mode law over PID's.

Usage: PYTHONPATH=src python tools/gear_split_scan.py [ZETA ...]
"""

import sys

import numpy as np

from coursekeeper.apps.campaign import plan_runs, run_chunk, validate_campaign
from coursekeeper.autopilots import gear_matched

LAWS = ("smc", "asmc", "asmc_ndo", "pid")
RATES = (2.32, 5.0)


def scan(zeta):
    """Rows ``(plant, rate, {law: heading RMS deg}, worst sliding law / PID)``."""
    gear_matched.GEAR_HEADING_DAMPING = float(zeta)  # read by rate_feedback_gain per call
    camp = validate_campaign({
        "campaign": {"duration_s": 600.0, "dt_s": 0.01},
        "grid": {"plant": ["1dof", "4dof"], "controller": list(LAWS), "seed": [1, 2, 3],
                 "max_rate_deg_s": list(RATES)}})
    rows = run_chunk(camp, plan_runs(camp))
    out = []
    for plant in ("1dof", "4dof"):
        for rate in RATES:
            rms = {law: float(np.mean([r["psi_rms_deg"] for r in rows
                                       if r["plant"] == plant and r["controller"] == law
                                       and r["max_rate_deg_s"] == rate])) for law in LAWS}
            out.append((plant, rate, rms, max(rms[law] for law in LAWS[:3]) / rms["pid"]))
    return out


def main(zetas):
    print("| zeta | plant | gear (deg/s) | SMC | ASMC | ASMC+NDO | PID | worst / PID |")
    print("|---|---|---|---|---|---|---|---|")
    for zeta in zetas:
        for plant, rate, rms, worst in scan(zeta):
            print(f"| {zeta:g} | {plant} | {rate:g} | " + " | ".join(
                f"{rms[law]:.3f}" for law in LAWS) + f" | {worst:.3f} |")


if __name__ == "__main__":
    main([float(z) for z in sys.argv[1:]] or [1.0, 1.1, 1.25, 1.5])
