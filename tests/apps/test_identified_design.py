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


def test_four_dof_design_on_its_eq9_fit():
    """The truth model's best eq 9 fit (noise-free 20/20 zig-zag) as the design, against
    the vessel's analytic eq 9, on the 4-DOF plant in the paper's sea (120 s, seed 1):
    SMC's gain 1/a3 rises by the fit's 1/0.49, about twice, so it steers much tighter at
    more rudder (here 0.58x heading, 1.30x rudder; docs/identification.md measures 300 s
    over three seeds: -41 % heading, +31 % rudder, as the a3 x 0.5 design's -39 %, +34 %)."""
    from coursekeeper.ship.output_error import output_error_fit
    from coursekeeper.ship.truth import FourDofVessel

    zz = zigzag(FourDofVessel(), duration=200.0, dt=0.1)
    fit = output_error_fit(zz.t, zz.psi, zz.r, zz.delta)
    factors = (fit.a1 / TRUTH.a1, fit.a2 / TRUTH.a2, fit.a3 / TRUTH.a3, 1.0)
    assert 0.3 < factors[2] < 0.6  # the fit's weaker rudder (tests/ship, identification)
    camp = validate_campaign({"campaign": {"duration_s": 120.0, "dt_s": 0.01},
                              "grid": {"plant": ["4dof"], "controller": ["smc", "asmc"]}})
    runs = []
    for name, f in {"analytic": (1.0, 1.0, 1.0, 1.0), "identified": factors}.items():
        for run in plan_runs(camp):
            runs.append(dict(run, run_id=len(runs), design=name,
                             **{f"design_a{j}_factor": x for j, x in enumerate(f, 1)}))
    out = {(r["design"], r["controller"]): r for r in run_chunk(camp, runs)}
    smc = [out[(d, "smc")] for d in ("analytic", "identified")]
    assert smc[1]["psi_rms_deg"] < 0.7 * smc[0]["psi_rms_deg"]
    assert smc[1]["delta_rms_deg"] > 1.2 * smc[0]["delta_rms_deg"]
    assert out[("identified", "asmc")]["psi_rms_deg"] < out[("analytic", "asmc")]["psi_rms_deg"]
