"""An autopilot designed on the identified eq 9 against one designed on the true model,
in a campaign (docs/identification.md, "Designed on the identified model").

1-DOF: eq 9 of the naval vessel at 15 kn is the truth; a 20/20 zig-zag of 200 s at 20 Hz
with 0.1 deg heading and 2 deg/min rate noise (seed 1) is identified (output error), and
the fit becomes the design-error factors ``design_aj_factor = a_j(fit) / a_j(truth)`` of
the campaign's runs (``a4`` is not identified: factor 1). 4-DOF: the sway-yaw-roll truth
model's noise-free 20/20 zig-zag is fitted the same way, and the factors are taken
against the vessel's analytic eq 9 (the default design of the 4-DOF runs). Each design
(true/default, identified, and deliberately bad ones with ``a3 x 0.5`` and ``x 2``) steers the same
campaign: the sliding-mode laws x sea seeds in the paper's sea (Hs 4 m, T1 8 s, 135 deg,
default VERES RAO loads), ``run_chunk`` of :mod:`coursekeeper.apps.campaign`. Convergence:
settling time (2 %) and overshoot of a 10 deg course change in calm water (``simulate``).
Usage: PYTHONPATH=src python tools/identified_design.py [1dof|4dof] [DURATION_S]
"""

import sys

import numpy as np

from coursekeeper.apps.campaign import plan_runs, run_chunk, validate_campaign
from coursekeeper.apps.config import validate
from coursekeeper.apps.manoeuvres import zigzag
from coursekeeper.apps.scenario import build_scenario, make_autopilot
from coursekeeper.ship.identification import identify
from coursekeeper.ship.vessel import NAVAL_VESSEL

HEADING_NOISE = np.deg2rad(0.1)  # rad
RATE_NOISE = np.deg2rad(2.0) / 60.0  # rad/s
LAWS = ("smc", "asmc", "asmc_ndo")


def identified_factors(plant="1dof", seed=1, method="output_error"):
    """``(f1, f2, f3, f4)`` of the identified eq 9 against the design of ``plant``'s runs,
    and the fit."""
    design = NAVAL_VESSEL.steering_model()
    if plant == "1dof":
        zz = zigzag(design, speed=NAVAL_VESSEL.speed, duration=200.0, dt=0.05)
        rng = np.random.default_rng(seed)
        rec = (zz.t, zz.psi + HEADING_NOISE * rng.standard_normal(zz.t.size),
               zz.r + RATE_NOISE * rng.standard_normal(zz.t.size), zz.delta)
    else:
        from coursekeeper.ship.truth import FourDofVessel

        zz = zigzag(FourDofVessel(), duration=200.0, dt=0.1)
        rec = (zz.t, zz.psi, zz.r, zz.delta)
    fit = identify(*rec, method=method)
    return (fit.a1 / design.a1, fit.a2 / design.a2, fit.a3 / design.a3, 1.0), fit


def design_campaign(designs, *, plant="1dof", laws=LAWS, seeds=(1, 2, 3), duration=300.0,
                    dt=0.01):
    """Rows of a campaign in which every design ``{name: (f1, f2, f3, f4)}`` steers the
    same runs (laws x seeds, the paper's sea); each row carries ``design``."""
    camp = validate_campaign({"campaign": {"duration_s": duration, "dt_s": dt},
                              "grid": {"plant": [plant], "controller": list(laws),
                                       "seed": list(seeds)}})
    runs = []
    for name, factors in designs.items():
        for run in plan_runs(camp):
            run = dict(run, run_id=len(runs), design=name)
            for j, f in enumerate(factors, 1):
                run[f"design_a{j}_factor"] = float(f)
            runs.append(run)
    return run_chunk(camp, runs)


def course_change(factors, law, *, plant="1dof", change_deg=10.0):
    """Settling time (s) and overshoot (%) of a calm-water course change."""
    from coursekeeper.engine.simulate import simulate
    from coursekeeper.engine.truth_loop import simulate_truth

    cfg = validate({"simulation": {"plant": plant}, "sea": {"hs_m": 0.0}})
    sc = build_scenario(cfg)
    ap = make_autopilot(law, cfg, sc.plant.scaled(*factors))
    change = np.deg2rad(change_deg)
    if plant == "1dof":
        res = simulate(sc.plant, ap, actuator=sc.actuator, duration=120.0, dt=0.01,
                       setpoint=change)
    else:
        res = simulate_truth(sc.truth, ap, actuator=sc.actuator, duration=120.0, dt=0.01,
                             setpoint=change)
    m = res.metrics(step_change=change)
    return m.get("settling_time_s", np.nan), m.get("overshoot_pct", np.nan)


def table(rows, designs, plant="1dof"):
    """Markdown: per law and design, mean heading RMS, rudder RMS over the seeds (and the
    change against the first design), and the calm course change."""
    first = next(iter(designs))
    out = ["| autopilot | design | heading RMS (deg) | rudder RMS (deg) | settling 10 deg (s) "
           "| overshoot (%) |", "|---|---|---|---|---|---|"]
    for law in LAWS:
        ref = None
        for name, factors in designs.items():
            sel = [r for r in rows if r["controller"] == law and r["design"] == name]
            if not sel:
                continue
            h = np.mean([r["psi_rms_deg"] for r in sel])
            d = np.mean([r["delta_rms_deg"] for r in sel])
            if name == first:
                ref = (h, d)
            ts, ov = course_change(factors, law, plant=plant)
            rel = ("", "") if name == first else (f" ({100 * (h / ref[0] - 1):+.2f} %)",
                                                  f" ({100 * (d / ref[1] - 1):+.2f} %)")
            out.append(f"| {law} | {name} | {h:.4f}{rel[0]} | {d:.3f}{rel[1]} | {ts:.1f} "
                       f"| {ov:.1f} |")
    return "\n".join(out)


def main(plant="1dof", duration=300.0):
    factors, fit = identified_factors(plant)
    print(f"identified ({plant}): a1 {fit.a1:.5g}, a2 {fit.a2:.4g}, a3 {fit.a3:.5g}; factors "
          + ", ".join(f"{f:.4f}" for f in factors[:3]))
    truth = "true" if plant == "1dof" else "analytic (default)"
    designs = {truth: (1.0, 1.0, 1.0, 1.0), "identified": factors,
               "a3 x 0.5": (1.0, 1.0, 0.5, 1.0), "a3 x 2": (1.0, 1.0, 2.0, 1.0)}
    rows = design_campaign(designs, plant=plant, duration=duration)
    print(table(rows, designs, plant))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "1dof",
         float(sys.argv[2]) if len(sys.argv) > 2 else 300.0)
