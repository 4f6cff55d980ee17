"""Campaigns: planning, bad input, resumability, summary statistics, Dask execution."""

import os
import signal

import numpy as np
import pytest

from coursekeeper.apps.campaign import (
    load_campaign,
    plan_runs,
    run_campaign,
    summarise,
    validate_campaign,
)
from coursekeeper.apps.cli import main
from coursekeeper.apps.config import ConfigError

SMALL = {
    "campaign": {"duration_s": 20.0, "dt_s": 0.05, "chunk_size": 3, "uncertainty": 0.2,
                 "seed": 5, "samples": 2},
    "grid": {"hs_m": [2.0, 5.0], "heading_deg": [90.0, 135.0], "controller": ["asmc", "asmc_ndo"],
             "seed": [1, 2]},
    "random": {"hs_m": [1.0, 6.0], "heading_deg": [0.0, 180.0]},
}


@pytest.fixture(scope="module")
def small():
    return validate_campaign(SMALL)


@pytest.fixture(scope="module")
def reference(small, tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "camp"
    run_campaign(small, out, progress=False)
    return out


def test_plan_is_the_grid_product_plus_samples(small):
    runs = plan_runs(small)
    assert len(runs) == 2 * 2 * 2 * 2 + 2
    assert [r["run_id"] for r in runs] == list(range(len(runs)))
    assert plan_runs(small) == runs  # a pure function of the file
    factors = np.array([[r[f"design_a{j}_factor"] for j in range(1, 5)] for r in runs])
    assert np.all(np.abs(factors - 1.0) <= 0.2) and factors.std() > 0.05
    for r in runs[-2:]:
        assert 1.0 <= r["hs_m"] <= 6.0 and 0.0 <= r["heading_deg"] <= 180.0


def test_outputs(reference):
    for name in ("runs.csv", "summary.csv", "plan.json", "yaw_rms_polar.png",
                 "yaw_rms_vs_hs.png", "rudder_vs_yaw_cost.png"):
        assert (reference / name).is_file(), name
    lines = (reference / "runs.csv").read_text().splitlines()
    assert len(lines) == 1 + 18
    assert "psi_rms_deg" in lines[0] and "design_a3_factor" in lines[0]


def test_interrupted_campaign_resumes_to_the_same_table(small, reference, tmp_path):
    out = tmp_path / "camp"

    def stop(index):
        if index == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(small, out, progress=False, on_chunk=stop)
    done = sorted(p.name for p in (out / "chunks").glob("chunk-*.json"))
    assert done == ["chunk-00000.json", "chunk-00001.json"]
    assert not (out / "runs.csv").exists()
    # a process killed while writing leaves only a hidden temporary file behind
    (out / "chunks" / ".chunk-00002.json.x1y2z3.tmp").write_text('{"rows": [tru')
    # a damaged finished chunk is computed again, not trusted
    (out / "chunks" / "chunk-00000.json").write_text('{"digest": "x", "rows": [tru')
    run_campaign(small, out, progress=False)
    assert (out / "runs.csv").read_bytes() == (reference / "runs.csv").read_bytes()
    assert (out / "summary.csv").read_bytes() == (reference / "summary.csv").read_bytes()


def test_resuming_with_another_plan_is_refused(small, reference):
    other = validate_campaign({**SMALL, "campaign": {**SMALL["campaign"], "seed": 6}})
    with pytest.raises(ConfigError, match="another campaign"):
        run_campaign(other, reference, progress=False)


def test_summary_confidence_interval_closed_form():
    rows = [{"controller": "asmc", "plant": "1dof", "hs_m": 4.0, "psi_rms_deg": v,
             "yaw_cost": v, "rudder_cost": v, "delta_rms_deg": v, "saturated_fraction": v}
            for v in (1.0, 2.0, 3.0, 4.0)]
    (row,) = summarise(rows)
    assert row["runs"] == 4 and row["psi_rms_deg_mean"] == 2.5
    # t(0.975, 3) = 3.182446, s = 1.290994
    assert row["psi_rms_deg_ci95"] == pytest.approx(3.182446 * 1.290994 / 2.0, rel=1e-5)


def test_truth_model_runs_in_a_campaign(tmp_path):
    camp = validate_campaign({"campaign": {"duration_s": 10.0, "dt_s": 0.05},
                              "grid": {"plant": ["1dof", "4dof"], "controller": ["asmc_ndo"]}})
    run_campaign(camp, tmp_path / "c", progress=False)
    lines = (tmp_path / "c" / "runs.csv").read_text().splitlines()
    header = lines[0].split(",")
    plants = [line.split(",")[header.index("plant")] for line in lines[1:]]
    assert plants == ["1dof", "4dof"]


def test_grid_runs_beside_random_ones_that_vary_another_condition(tmp_path):
    """Grid runs leave heading_deg at the default (an empty cell) while random runs draw
    it: the figures used to sort None with floats and crash after the runs were done."""
    camp = validate_campaign({"campaign": {"duration_s": 5.0, "dt_s": 0.05, "samples": 3},
                              "grid": {"controller": ["smc"], "hs_m": [2.0, 4.0]},
                              "random": {"heading_deg": [30.0, 180.0]}})
    run_campaign(camp, tmp_path / "c", progress=False)
    assert {p.name for p in (tmp_path / "c").glob("*.png")} == {
        "yaw_rms_polar.png", "yaw_rms_vs_hs.png", "rudder_vs_yaw_cost.png"}


@pytest.mark.parametrize(
    "table, needle",
    [
        ({"grid": {"hs_m": [-1.0]}}, "grid.hs_m"),
        ({"grid": {"heading_deg": [400.0]}}, "grid.heading_deg"),
        ({"grid": {"hs_m": []}}, "grid.hs_m must be a non-empty list"),
        ({"grid": {"wind": [3]}}, "unknown key grid.wind"),
        ({"campaign": {"chunk_size": "ten"}}, "campaign.chunk_size"),
        ({"campaign": {"duraton_s": 5.0}}, "unknown key campaign.duraton_s"),
        ({"grid": {"controller": ["lqr"]}}, "grid.controller"),
        ({"grid": {"plant": ["6dof"]}}, "grid.plant"),
        ({"random": {"hs_m": [3.0, 1.0]}, "campaign": {"samples": 2}}, "random.hs_m"),
        ({"asmc": {"eta0": -1.0}}, "asmc.eta0"),
        ({"ship": {}}, "[ship]"),
    ],
)
def test_bad_campaigns_are_rejected_before_any_work(table, needle):
    with pytest.raises(ConfigError) as err:
        validate_campaign(table)
    assert any(needle in p for p in err.value.problems), err.value.problems


def test_every_problem_is_listed_and_cli_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[grid]\nhs_m = [-2.0]\nheading_deg = [200.5, 500.0]\n'
                   '[campaign]\nchunk_size = 0\n')
    assert main(["campaign", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "grid.hs_m" in err and "500.0" in err and "campaign.chunk_size" in err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()
    with pytest.raises(ConfigError):
        load_campaign(tmp_path / "missing.toml")


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


@pytest.mark.slow
def test_dask_cluster_gives_the_in_process_table(small, reference, dask_client, tmp_path):
    out = tmp_path / "dask"
    run_campaign(small, out, client=dask_client, progress=False)
    assert (out / "runs.csv").read_bytes() == (reference / "runs.csv").read_bytes()


def test_killed_worker_loses_and_duplicates_nothing(small, reference, dask_client, tmp_path):
    out = tmp_path / "killed"
    killed = []

    def kill_one(index):
        if not killed:
            pids = dask_client.run(os.getpid)
            victim = sorted(pids.values())[0]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    run_campaign(small, out, client=dask_client, progress=False, on_chunk=kill_one)
    assert killed
    header, *rows = (out / "runs.csv").read_text().splitlines()
    ids = [int(r.split(",")[header.split(",").index("run_id")]) for r in rows]
    assert ids == list(range(len(plan_runs(small))))  # none lost, none twice
    assert (out / "runs.csv").read_bytes() == (reference / "runs.csv").read_bytes()


def test_every_grid_combination_is_checked_before_any_run(tmp_path):
    """An invalid combination (4-DOF with strip loads, eta0 outside its bounds) is refused
    by the campaign check, before a chunk is written."""
    from coursekeeper.apps.config import ConfigError

    for grid in ({"plant": ["1dof", "4dof"], "sea.disturbance": ["strip"]},
                 {"controller": ["asmc"], "asmc.eta0": [5.0, 50.0]}):
        with pytest.raises(ConfigError, match="is not valid"):
            validate_campaign({"campaign": {"duration_s": 2.0}, "grid": grid})


def test_runs_built_together_equal_runs_built_alone():
    """The chunk builder shares what runs of one scenario shape share (configuration, sea
    state, frequencies and amplitudes) and draws each run's phases from its own seed: the
    rows equal those of every run built and simulated alone, to the last bit."""
    from coursekeeper.apps.campaign import run_chunk

    camp = validate_campaign({
        "campaign": {"duration_s": 5.0, "dt_s": 0.05, "uncertainty": 0.2, "seed": 3,
                     "samples": 2},
        "grid": {"controller": ["asmc", "pid"], "seed": [1, 2, 3], "heading_deg": [135.0],
                 "sea.disturbance": ["strip", "rao"], "wave_filter": [False, True]},
        "random": {"hs_m": [1.0, 5.0], "seed": [1, 9]}})
    runs = plan_runs(camp)
    together = run_chunk(camp, runs)
    alone = [run_chunk(camp, [run])[0] for run in runs]
    assert together == alone
    assert len({r["psi_rms_deg"] for r in together}) == len(runs)  # every run its own sea


def test_summary_keeps_conditions_apart():
    """Runs that differ in a condition or a setting are never pooled."""
    base = {"controller": "asmc", "plant": "1dof", "psi_rms_deg": 1.0, "yaw_cost": 1.0,
            "rudder_cost": 1.0, "delta_rms_deg": 1.0, "saturated_fraction": 0.0}
    rows = [{**base, "wave_filter": w, "asmc.k": k} for w in (False, True) for k in (0.1, 0.2)]
    assert len(summarise(rows)) == 4


def test_campaign_curves_join_grid_values_only_and_legends_sit_outside(tmp_path, monkeypatch):
    """Random-sample runs are points, never joined into a grid curve; legends outside."""
    import matplotlib.figure

    from coursekeeper.apps.campaign import campaign_figures

    saved = {}

    def record(fig, path, **kwargs):
        ax = fig.axes[0]
        saved[path.name] = ([line.get_xdata() for line in ax.get_lines()],
                            ax.get_legend().get_bbox_to_anchor().transformed(
                                ax.transAxes.inverted()).x0)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", record)
    base = {"yaw_cost": 1e-4, "rudder_cost": 0.1, "heading_deg": 135.0}
    rows = [{**base, "controller": c, "hs_m": hs, "psi_rms_deg": 0.1 * hs}
            for c in ("asmc", "pid") for hs in (2.0, 4.0, 1.37, 5.21)]
    campaign_figures(rows, tmp_path, grid={"hs_m": [2.0, 4.0], "heading_deg": [135.0]})
    lines, legend_x = saved["yaw_rms_vs_hs.png"]
    assert all(set(x) <= {2.0, 4.0} for x in lines) and len(lines) == 2
    assert all(x0 >= 1.0 for _, x0 in saved.values())  # right of every axes


def test_no_empty_polar_figure_when_the_encounter_angle_is_not_varied(tmp_path):
    """yaw_rms_polar.png was an empty grid when heading_deg was not varied (issue 23)."""
    camp = validate_campaign({"campaign": {"duration_s": 5.0, "dt_s": 0.05},
                              "grid": {"controller": ["smc"], "hs_m": [2.0, 4.0]}})
    run_campaign(camp, tmp_path / "c", progress=False)
    assert {p.name for p in (tmp_path / "c").glob("*.png")} == {
        "yaw_rms_vs_hs.png", "rudder_vs_yaw_cost.png"}
