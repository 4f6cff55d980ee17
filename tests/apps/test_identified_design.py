"""An autopilot designed on eq 9 identified from a noisy zig-zag steers the 1-DOF truth
as well as one designed on the truth itself, in a campaign; a wrong rudder effectiveness
is measurably worse (docs/identification.md)."""

import numpy as np
import pytest

from coursekeeper.apps.campaign import plan_runs, run_chunk, validate_campaign
from coursekeeper.apps.manoeuvres import zigzag
from coursekeeper.ship.identification import identify
from coursekeeper.ship.vessel import NAVAL_VESSEL

TRUTH = NAVAL_VESSEL.steering_model()


@pytest.fixture(scope="module")
def rows():
    zz = zigzag(TRUTH, speed=NAVAL_VESSEL.speed, duration=200.0, dt=0.1)
    rng = np.random.default_rng(1)
    fit = identify(zz.t, zz.psi + np.deg2rad(0.1) * rng.standard_normal(zz.t.size),
                   zz.r + np.deg2rad(2.0) / 60 * rng.standard_normal(zz.t.size), zz.delta)
    identified = (fit.a1 / TRUTH.a1, fit.a2 / TRUTH.a2, fit.a3 / TRUTH.a3, 1.0)
    assert all(abs(f - 1) < 0.03 for f in identified)
    designs = {"true": (1.0, 1.0, 1.0, 1.0), "identified": identified,
               "a3 x 2": (1.0, 1.0, 2.0, 1.0), "a3 x 0.5": (1.0, 1.0, 0.5, 1.0)}
    camp = validate_campaign({"campaign": {"duration_s": 120.0, "dt_s": 0.01},
                              "grid": {"controller": ["smc", "asmc"], "seed": [1, 2]}})
    runs = []
    for name, factors in designs.items():
        for run in plan_runs(camp):
            runs.append(dict(run, run_id=len(runs), design=name,
                             **{f"design_a{j}_factor": f for j, f in enumerate(factors, 1)}))
    out = run_chunk(camp, runs)
    return {(r["design"], r["controller"], r["seed"]): r for r in out}


def ratio(rows, design, key):
    return np.array([rows[(design, law, seed)][key] / rows[("true", law, seed)][key]
                     for law in ("smc", "asmc") for seed in (1, 2)])


def test_identified_design_performs_as_the_true_one(rows):
    for key in ("psi_rms_deg", "delta_rms_deg", "psi_max_deg"):
        assert np.all(abs(ratio(rows, "identified", key) - 1) < 0.005), key


def test_a_wrong_rudder_effectiveness_is_measurably_worse(rows):
    assert np.all(ratio(rows, "a3 x 2", "psi_rms_deg") > 1.2)  # half the gain
    smc_rudder = ratio(rows, "a3 x 0.5", "delta_rms_deg")[:2]  # twice the gain
    assert np.all(smc_rudder > 1.1)
