"""sea.follow_heading: scenarios whose wave loads follow the heading (TurningLoad)."""

import numpy as np
import pytest

from coursekeeper.apps.campaign import validate_campaign
from coursekeeper.apps.config import default_config, merge
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.apps.scenario_runs import run_scenario


def _scenario(**sections):
    return build_scenario(merge(default_config(), sections))


@pytest.mark.parametrize("source", ["strip", "rao", "bem"])
@pytest.mark.parametrize("psi0_deg", [0.0, 30.0])
def test_the_turning_load_starts_as_the_fixed_load_of_the_initial_heading(source, psi0_deg):
    """The configured heading_deg is the encounter angle at the start: the turning load at
    psi0 is the scenario's fixed-angle load (same source, same sea) to rounding."""
    sc = _scenario(sea={"follow_heading": True, "disturbance": source},
                   simulation={"psi0_deg": psi0_deg})
    assert sc.turning.channels == ("yaw",)
    assert np.isclose(sc.turning.direction, np.deg2rad(135.0 + psi0_deg), rtol=0, atol=1e-15)
    got = sc.turning.at_heading(sc.psi0, "yaw")
    t = np.linspace(0.0, 200.0, 401)
    np.testing.assert_allclose(got(t), sc.load(t), rtol=0, atol=1e-11 * sc.load.amplitude.max())
    assert _scenario(sea={"disturbance": source}).turning is None  # off by default


def test_truth_model_scenario_has_the_three_channels_of_its_table():
    sc = _scenario(sea={"follow_heading": True}, simulation={"plant": "4dof"})
    assert sc.turning.channels == ("sway", "roll", "yaw")
    t = np.linspace(0.0, 100.0, 201)
    for ch in sc.turning.channels:
        ref = sc.truth_loads[ch]
        np.testing.assert_allclose(sc.turning.at_heading(0.0, ch)(t), ref(t), rtol=0,
                                   atol=1e-11 * ref.amplitude.max())


def test_run_scenario_steers_in_the_turning_load():
    sc = _scenario(sea={"follow_heading": True},
                   simulation={"duration_s": 20.0, "dt_s": 0.05, "output_dt_s": 0.05,
                               "controllers": ["asmc_ndo"]})
    res = run_scenario(sc)["asmc_ndo"]
    assert res.info["wave_load"] == "turning"
    np.testing.assert_allclose(res.d, sc.turning(res.t, res.psi, res.wave_advance)[:, 0],
                               rtol=0, atol=1e-12 * np.abs(res.d).max())


def test_campaign_runs_follow_heading_in_batches_equal_to_single_runs(tmp_path):
    """A campaign condition: its 1-DOF turning runs go through the batch together (each
    lane the single run's compiled loop) with the run's own phases: every row's metrics
    are the single run's exactly, as they were when these runs went alone."""
    import csv

    from coursekeeper.apps.campaign import plan_runs, run_campaign, run_chunk, run_config
    from coursekeeper.engine.simulate import simulate

    camp = validate_campaign({"campaign": {"duration_s": 20.0, "dt_s": 0.05},
                              "grid": {"controller": ["asmc_ndo"], "seed": [3, 4],
                                       "sea.follow_heading": [False, True]}})
    run_campaign(camp, tmp_path / "c", progress=False)
    with open(tmp_path / "c" / "runs.csv", newline="") as f:
        rows = {(r["seed"], r["sea.follow_heading"]): r for r in csv.DictReader(f)}
    assert len(rows) == 4
    runs = plan_runs(camp)
    chunk = {r["run_id"]: r for r in run_chunk(camp, runs)}
    for run in runs:
        sc = build_scenario(run_config(camp, run))
        load = sc.turning if run["sea.follow_heading"] else sc.load
        single = simulate(sc.plant, sc.autopilots["asmc_ndo"], load=load, duration=20.0,
                          dt=0.05, output_dt=20.0).metrics()
        want = single["psi_rms_deg"]
        got = rows[(str(run["seed"]), str(run["sea.follow_heading"]))]["psi_rms_deg"]
        assert float(got) == pytest.approx(want, rel=1e-9)
        if run["sea.follow_heading"]:
            assert {k: chunk[run["run_id"]][k] for k in single} == single


def test_campaign_truth_runs_follow_heading_in_lanes_equal_to_single_runs():
    """4-DOF turning runs of a chunk go through simulate_truth_batch together (apart from
    the fixed-angle ones): each row's metrics are simulate_truth's in the run's own
    TurningLoad exactly, and the rows do not depend on the chunk they are computed in."""
    from coursekeeper.apps.campaign import plan_runs, run_chunk, run_config
    from coursekeeper.engine.truth_loop import simulate_truth

    camp = validate_campaign({"campaign": {"duration_s": 10.0, "dt_s": 0.05},
                              "grid": {"plant": ["4dof"], "controller": ["asmc_ndo"],
                                       "seed": [3, 4], "sea.disturbance": ["rao"],
                                       "sea.follow_heading": [False, True]}})
    runs = plan_runs(camp)
    rows = run_chunk(camp, runs)
    assert rows == [run_chunk(camp, [run])[0] for run in runs]
    for run, row in zip(runs, rows, strict=True):
        sc = build_scenario(run_config(camp, run))
        loads = sc.turning if run["sea.follow_heading"] else sc.truth_loads
        single = simulate_truth(sc.truth, sc.autopilots["asmc_ndo"], loads=loads,
                                actuator=sc.actuator, duration=10.0, dt=0.05,
                                output_dt=10.0).metrics()
        assert {k: row[k] for k in single} == single


def test_the_nmea_ship_follows_the_heading(tmp_path, monkeypatch):
    """coursekeeper shipsim with sea.follow_heading: its held-rudder ship turns in the
    scenario's TurningLoad, whose encounter angle at the ship's start (--psi0) is the
    configured heading_deg: there it is the scenario's fixed-angle load."""
    from coursekeeper.apps.cli import main
    from coursekeeper.nmea import simulated_ship

    made = []
    original = simulated_ship.NmeaShip.__init__

    def spy(self, ship, **kwargs):
        made.append(ship)
        original(self, ship, **kwargs)

    monkeypatch.setattr(simulated_ship.NmeaShip, "__init__", spy)
    config = tmp_path / "turning.toml"
    config.write_text("[sea]\nfollow_heading = true\n")
    assert main(["shipsim", "--config", str(config), "--send", "127.0.0.1:9", "--listen",
                 "127.0.0.1:0", "--duration", "0.1", "--psi0", "40", "--quiet"]) == 0
    (ship,) = made
    assert ship.turning
    sc = _scenario(sea={"follow_heading": True})
    assert np.isclose(ship.load.direction, sc.sea.heading + np.deg2rad(40.0), rtol=0,
                      atol=1e-15)
    t = np.linspace(0.0, 60.0, 121)
    got = ship.load.at_heading(np.deg2rad(40.0), "yaw")(t)
    np.testing.assert_allclose(got, sc.load(t), rtol=0, atol=1e-9 * np.abs(sc.load(t)).max())
