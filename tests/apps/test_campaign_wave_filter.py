"""The wave filter in campaigns on the 4-DOF truth plant (run_chunk's Python RK4 path)."""

from coursekeeper.apps.campaign import plan_runs, run_chunk, validate_campaign


def test_wave_filter_condition_on_the_truth_plant():
    camp = validate_campaign({"campaign": {"duration_s": 20.0, "dt_s": 0.05},
                              "grid": {"plant": ["4dof"], "controller": ["smc"],
                                       "wave_filter": [False, True]}})
    runs = plan_runs(camp)
    rows = run_chunk(camp, runs)
    assert [r["wave_filter"] for r in rows] == [False, True] and rows == run_chunk(camp, runs)
    plain, filtered = rows
    assert filtered["delta_rms_deg"] < 0.5 * plain["delta_rms_deg"]
    assert filtered["psi_max_deg"] < 5.0 and filtered["delta_max_deg"] <= 35.0 + 1e-9


def test_online_peak_frequency_in_a_campaign():
    """The condition "wave_filter.peak_frequency" = ["online"] runs (the scheduled
    continuous filter), on both plants, reproducibly."""
    camp = validate_campaign({"campaign": {"duration_s": 10.0, "dt_s": 0.05},
                              "grid": {"plant": ["1dof", "4dof"], "controller": ["pid"],
                                       "wave_filter": [True],
                                       "wave_filter.peak_frequency": ["online"]}})
    runs = plan_runs(camp)
    rows = run_chunk(camp, runs)
    assert rows == run_chunk(camp, runs) and len(rows) == 2
    for row in rows:
        assert 0.0 < row["delta_rms_deg"] and row["delta_max_deg"] <= 35.0 + 1e-9
        assert row["psi_max_deg"] < 5.0
