"""The command line end to end: files, reproducibility from config.toml, bad input."""

import csv
import json
import os
import tomllib

import numpy as np
import pytest

from coursekeeper.apps.cli import main
from coursekeeper.apps.config import ConfigError, default_config, validate

SHORT = ["--duration", "20", "--dt", "0.02", "--output-dt", "0.1", "--report-seeds", "1",
         "--quiet"]


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "results"
    assert main(["paper", "--out", str(out), *SHORT]) == 0
    return out


def test_paper_writes_every_file(paper_run):
    expected = ["fig3_yaw.png", "fig4_rudder.png", "fig5_sliding.png", "fig6_ndo.png",
                "table1.md", "table1.csv", "metrics.json", "timeseries.csv", "config.toml",
                "report.md", "ndo_vs_hs.png", "ndo_vs_rudder_limit.png",
                "wave_load_sources.png"]
    for name in expected:
        assert (paper_run / name).is_file(), name
    for png in paper_run.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((paper_run / "metrics.json").read_text())
    assert set(doc["controllers"]) == {"smc", "asmc", "asmc_ndo", "pid"}
    for m in doc["controllers"].values():
        for key in ("yaw_cost", "rudder_cost", "psi_rms_deg", "psi_max_deg", "delta_rms_deg",
                    "saturated_fraction"):
            assert np.isfinite(m[key])
    assert "ndo_error_fraction" in doc["controllers"]["asmc_ndo"]
    assert doc["sea"]["spectrum"] == "ittc" and doc["sea"]["components"] == 60
    assert doc["sea"]["hs_from_m0_m"] == pytest.approx(4.0, rel=2e-3)
    assert doc["vessel"]["a3"] < 0 and doc["vessel"]["speed_m_s"] == pytest.approx(7.7167, 1e-4)
    assert {c["claim"] for c in doc["claims"]} and all(
        isinstance(c["holds"], bool) for c in doc["claims"])
    rows = list(csv.DictReader((paper_run / "table1.csv").open()))
    laws = ["smc", "asmc", "asmc_ndo", "pid"]
    assert [r["controller"] for r in rows] == laws * 4
    # the paper's reading of eq 7 (arm LCG) first, the body origin's arm beside it, then
    # the laws on the SOLAS-minimum steering gear, as set and fitted to it (paper's arm)
    assert [r["reading"] for r in rows] == (["paper"] * 4 + ["body_origin"] * 4
                                            + ["gear_paper_settings"] * 4 + ["gear_fitted"] * 4)
    assert [float(r["rudder_arm_m"]) for r in rows] == (
        [20.41] * 4 + [pytest.approx(23.79)] * 4 + [20.41] * 8)
    assert all(int(r["seeds"]) == 8 for r in rows[:8]) and all(not r["seeds"] for r in rows[8:])
    assert doc["real_gear"]["paper_settings"]["asmc_ndo"]["limit_cycle"]
    assert not any(m["limit_cycle"] for m in doc["real_gear"]["fitted"].values())
    assert doc["vessel"]["rudder_arm_m"] == 20.41 and list(doc["readings"]) == [
        "paper", "body_origin"]
    main, other = doc["readings"]["paper"], doc["readings"]["body_origin"]
    assert main["main"] and not other["main"] and main["claims"] == doc["claims"]
    assert other["a3"] / main["a3"] == pytest.approx(23.79 / 20.41, rel=1e-9)  # eq 7: a3 ~ arm
    assert main["controllers"] == doc["controllers"]
    assert main["seeds"] == other["seeds"] == list(range(1, 9))
    table = (paper_run / "table1.md").read_text()
    assert "ASMC+NDO, paper's eq 7 (20.41 m)" in table
    assert "ASMC+NDO, body origin (23.79 m)" in table
    ts = np.loadtxt(paper_run / "timeseries.csv", delimiter=",", skiprows=1)
    header = (paper_run / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert ts.shape == (201, len(header)) and header[0] == "t_s"
    assert "asmc_ndo_d_hat_N_m" in header
    assert np.max(np.abs(ts[:, header.index("smc_delta_deg")])) <= 35.0
    cfg = tomllib.loads((paper_run / "config.toml").read_text())
    assert cfg["sea"]["heading_deg"] == 135.0 and cfg["simulation"]["duration_s"] == 20.0
    report = (paper_run / "report.md").read_text()
    assert "50.1" in report and "printed" in report
    assert "**Main result: paper's eq 7, arm LCG from the CG, 20.41 m**" in report
    claims = report.split("## The claims")[1].split("##")[0]
    rows = [ln for ln in claims.splitlines() if ln.startswith("| ")][1:]
    assert len(rows) == len(doc["claims"])
    assert all(ln.count("**holds**") + ln.count("**does not hold**") == 2 for ln in rows)
    # the headline runs in the paper's regime: the VERES RAO for the naval vessel
    assert doc["sea"]["disturbance"] == "rao" and doc["sea"]["disturbance_configured"] == "auto"


def test_paper_report_judges_every_claim_under_each_source(paper_run):
    from coursekeeper.apps.report_experiments import SOURCE_VARIANTS

    doc = json.loads((paper_run / "metrics.json").read_text())
    per = doc["report_experiments"]["source_claims"]
    assert list(per) == [key for key, _, _ in SOURCE_VARIANTS]
    # the headline column is the headline run itself
    headline = {c["claim"]: c for c in doc["claims"]}
    for c in per["rao"]["claims"]:
        h = headline[c["claim"]]
        assert c["holds"] == h["holds"]
        assert (c["ours"] == h["ours"] if isinstance(c["ours"], str)
                else c["ours"] == pytest.approx(h["ours"], rel=1e-9))
    rms = {k: v["yaw_moment_rms_n_m"] for k, v in per.items()}
    assert rms["rao"] == pytest.approx(doc["sea"]["yaw_moment_rms_n_m"], rel=1e-12)
    assert rms["strip"] < rms["bem"] < rms["rao"]  # FK < FK + diffraction < VERES
    report = (paper_run / "report.md").read_text()
    section = report.split("### Every claim under each wave-load source")[1]
    table = [ln for ln in section.split("###")[0].splitlines() if ln.startswith("| ")]
    assert all(label in table[0] for _, _, label in SOURCE_VARIANTS)
    claims = [ln for ln in table[1:] if not ln.startswith("|---")]
    assert len(claims) == len(doc["claims"])  # one row per claim, one cell per source
    assert all(ln.count(": holds") + ln.count(": does not hold") == len(SOURCE_VARIANTS)
               for ln in claims)
    # the source comparison: its table in the report, its figure in the folder
    assert "![wave-load sources](wave_load_sources.png)" in report
    assert "VERES RAO, if about midships" in report
    assert len(doc["report_experiments"]["wave_sources"]["headings_deg"]) == 13
    # the gain-units evidence: both readings, with the adaptive gain and heading changes
    units = doc["report_experiments"]["units"]
    assert {(u["reading"], u["controller"]) for u in units} == {
        (r, c) for r in ("deg", "rad") for c in ("smc", "asmc", "asmc_ndo")}
    assert all(set(u["changes"]) == {"10", "45"} for u in units)
    assert "We keep the **degree reading**" in report


def test_report_names_a_source_an_own_ship_cannot_run():
    from coursekeeper.apps.config import merge
    from coursekeeper.apps.report_experiments import source_claims

    cfg = validate(merge(default_config(), {"vessel": {"lpp_m": 55.0},
                                            "simulation": {"duration_s": 10.0, "dt_s": 0.05,
                                                           "output_dt_s": 0.5}}))
    per = source_claims(cfg)
    assert "claims" in per["strip"] and "claims" in per["strip_printed"]
    assert "rao" in per["rao"]["unavailable"] and "bem" in per["bem"]["unavailable"]


def test_config_toml_reproduces_metrics_exactly(paper_run, tmp_path):
    again = tmp_path / "again"
    assert main(["paper", "--config", str(paper_run / "config.toml"), "--out", str(again),
                 "--report-seeds", "1", "--quiet"]) == 0
    assert (again / "metrics.json").read_text() == (paper_run / "metrics.json").read_text()


def test_simulate_heading_change(tmp_path):
    out = tmp_path / "sim"
    assert main(["simulate", "--out", str(out), "--controllers", "asmc_ndo,pid", "--hs", "0",
                 "--setpoint", "10", "--duration", "150", "--dt", "0.02", "--quiet"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc["controllers"]) == {"asmc_ndo", "pid"}
    assert doc["controllers"]["asmc_ndo"]["settling_time_s"] < 30.0
    assert (out / "fig3_yaw.png").is_file()


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--hs", "-1"], "--hs"),
        (["--hs", "nan"], "hs_m"),
        (["--controllers", "smc,lqr"], "--controllers"),
        (["--integrator", "euler"], "--integrator"),
        (["--heading", "400"], "--heading"),
        (["--dt", "0.03", "--duration", "10"], "dt_s"),
        (["--speed", "abc"], "--speed"),
        (["--report-seeds", "0"], "--report-seeds"),
    ],
)
def test_bad_options_exit_2_without_output(tmp_path, capsys, args, needle):
    out = tmp_path / "never"
    assert main(["paper", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []  # no temporary folder left behind either


def test_malformed_config_file(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[sea]\nhs_m = -2.0\nwave = 3\n[simulation]\ncontrollers = []\n[ship]\nx=1\n')
    assert main(["simulate", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert any("sea.hs_m" in line and "-2.0" in line for line in err)
    assert any("sea.wave" in line for line in err)
    assert any("simulation.controllers" in line for line in err)
    assert any("[ship]" in line for line in err)
    garbage = tmp_path / "garbage.toml"
    garbage.write_text("this is = not [toml")
    assert main(["simulate", "--config", str(garbage), "--out", str(tmp_path / "o")]) == 2
    assert main(["simulate", "--config", str(tmp_path / "missing.toml")]) == 2
    assert not (tmp_path / "o").exists()


def test_validate_reports_every_problem_at_once():
    with pytest.raises(ConfigError) as err:
        validate({"sea": {"hs_m": -1.0, "components": 0}, "asmc": {"eta0": 50.0}})
    assert len(err.value.problems) == 3
    full = validate({})
    assert full == default_config()


def test_help_is_fast_and_lists_commands(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for cmd in ("paper", "simulate", "bench"):
        assert cmd in out


def test_bench_json_shape(capsys):
    assert main(["bench", "--json", "--ships", "4", "--duration", "0.5"]) == 0
    doc = json.loads(capsys.readouterr().out)
    for key in ("batch", "single_run_s", "baselines", "ratios", "peak_rss_mb", "machine"):
        assert key in doc
    assert doc["batch"]["ships"] == 4 and doc["batch"]["components"] == 60
    assert set(doc["baselines"]) >= {"python_loop_steps_per_s", "solve_ivp_steps_per_s"}
    assert set(doc["ratios"]) >= {"batch_vs_python_loop", "single_vs_python_loop"}
    assert main(["bench", "--ships", "0"]) == 2


def test_help_does_not_import_the_compiler():
    import subprocess
    import sys

    code = ("import sys, contextlib, io\nfrom coursekeeper.apps.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n        main(['--help'])\n    except SystemExit:\n        pass\n"
            "import coursekeeper.engine.batch, coursekeeper.engine.simulate\n"
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"


def test_simulate_your_own_vessel(tmp_path, capsys):
    cfg = tmp_path / "own.toml"
    cfg.write_text('[vessel]\nname = "patrol"\nspeed_kn = 12.0\nlpp_m = 40.0\nbeam_m = 7.0\n'
                   'draught_m = 2.0\ndisplacement_m3 = 200.0\nizz_kg_m2 = 2.0e7\nlcg_m = 18.0\n'
                   'xg_m = -1.0\nN_rdot = -1.5e7\nN_ur = -2.5e6\nrudder_area_m2 = 1.0\n'
                   '[simulation]\ncontrollers = ["asmc_ndo"]\nduration_s = 40.0\n'
                   'dt_s = 0.02\n')
    assert main(["simulate", "--config", str(cfg), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    doc = json.loads((tmp_path / "o" / "metrics.json").read_text())
    v = doc["vessel"]
    assert v["name"] == "patrol"
    inertia = 2.0e7 + 1.5e7  # a1..a4 derived from the given data, not the naval vessel's
    u = 12.0 * 1852 / 3600
    assert v["a4"] == pytest.approx(1 / inertia)
    assert v["a1"] == pytest.approx((-2.5e6 * u + 200.0 * 1014.0 * 1.0 * u) / inertia)
    assert v["a3"] == pytest.approx(
        -0.5 * 1014.0 * 2.0 * (0.054 * 180 / np.pi) * u**2 * 19.0 / inertia)
    bad = tmp_path / "rao.toml"
    bad.write_text('[vessel]\nname = "patrol"\nlpp_m = 40.0\n[sea]\ndisturbance = "rao"\n')
    assert main(["simulate", "--config", str(bad), "--out", str(tmp_path / "r")]) == 2
    assert "disturbance" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_simulate_the_truth_model(tmp_path, capsys):
    """--plant 4dof: the same outputs from the truth model, with surge, sway, roll."""
    from coursekeeper.apps.scenario import build_scenario
    from coursekeeper.engine.truth_loop import simulate_truth
    from coursekeeper.ship.truth import FourDofVessel
    from coursekeeper.waves.rao_loads import rao_wave_loads

    out = tmp_path / "truth"
    assert main(["simulate", "--plant", "4dof", "--controllers", "asmc_ndo", "--duration", "30",
                 "--out", str(out), "--quiet"]) == 0
    rows = list(csv.DictReader((out / "timeseries.csv").open()))
    assert {"asmc_ndo_u_m_s", "asmc_ndo_phi_deg", "asmc_ndo_v_m_s"} <= set(rows[0])
    assert float(rows[0]["asmc_ndo_u_m_s"]) == pytest.approx(7.7167, rel=1e-3)  # 15 kn
    doc = json.loads((out / "metrics.json").read_text())
    config = tomllib.loads((out / "config.toml").read_text())
    assert config["simulation"]["plant"] == "4dof"
    scenario = build_scenario(validate(config))
    direct = simulate_truth(FourDofVessel(), scenario.autopilots["asmc_ndo"],
                            loads=rao_wave_loads(scenario.components, scenario.sea.heading,
                                                 scenario.vessel.speed),
                            duration=30.0, dt=scenario.dt, output_dt=scenario.output_dt)
    assert doc["controllers"]["asmc_ndo"]["psi_rms_deg"] == pytest.approx(
        direct.metrics()["psi_rms_deg"], rel=1e-12)
    assert main(["simulate", "--plant", "4dof", "--integrator", "solve_ivp",
                 "--out", str(tmp_path / "x")]) == 2
    assert main(["paper", "--plant", "4dof", "--out", str(tmp_path / "y")]) == 2
    assert "integrator must be 'rk4'" in capsys.readouterr().err


@pytest.mark.parametrize("options, names", [
    (["--duration", "1e12"], "simulation.duration_s"),
    (["--duration", "1e6", "--output-dt", "0.01"], "would store"),
    (["--dt", "0.001", "--duration", "1e7", "--output-dt", "1000"], "hours"),
    (["--components", "100000000"], "sea.components"),
    (["--hs", "1e308"], "sea.hs_m"),
    (["--hs", "nan"], "sea.hs_m"),
    (["--speed", "-15"], "vessel.speed_kn"),
    (["--rudder-limit", "inf"], "actuator.max_angle_deg"),
    (["--plant", "4dof", "--disturbance", "strip"], "sea.disturbance"),
    (["--controllers", "smc,lqr"], "simulation.controllers"),
    (["--seed", "-1"], "sea.seed"),
])
def test_absurd_values_are_one_line_each(options, names, tmp_path, capsys):
    """Refused up front, one short line naming the key, no folder, no traceback."""
    assert main(["simulate", "--out", str(tmp_path / "o"), "--quiet", *options]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and names in err[0] and len(err[0]) < 400, err
    assert err[0].startswith("error: ") and "Traceback" not in err[0]
    assert not (tmp_path / "o").exists()


def test_hostile_config_files(tmp_path, capsys):
    folder = tmp_path / "cfg"
    folder.mkdir()
    binary = tmp_path / "binary.toml"
    binary.write_bytes(bytes(range(256)) * 4)
    big = tmp_path / "big.toml"
    big.write_text("# padding\n" * 200_000)
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)  # opening it would block: it must be refused before
    cases = {str(folder): "is a folder", str(binary): "not UTF-8", str(big): "more than",
             "/dev/zero": "not a regular file", str(fifo): "not a regular file",
             "": "does not exist", str(tmp_path / "none.toml"): "does not exist"}
    for path, why in cases.items():
        assert main(["simulate", "--config", path, "--out", str(tmp_path / "o")]) == 2, path
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and why in err[0], (path, err)
    assert not (tmp_path / "o").exists()


def test_a_bug_keeps_its_traceback(tmp_path, monkeypatch):
    """Only input errors become exit 2: a ValueError from a bug propagates."""
    import coursekeeper.apps.scenario_runs

    def bug(*args, **kwargs):
        raise ValueError("an internal bug")
    monkeypatch.setattr(coursekeeper.apps.scenario_runs, "run_scenario", bug)
    with pytest.raises(ValueError, match="an internal bug"):
        main(["simulate", "--out", str(tmp_path / "o"), "--quiet"])
    assert not (tmp_path / "o").exists()


def test_configuration_reference_is_the_schema():
    """docs/configuration.md documents every key's range: the table is the schema's own."""
    from pathlib import Path

    from coursekeeper.apps.config import reference_table

    doc = (Path(__file__).parents[2] / "docs" / "configuration.md").read_text()
    assert reference_table() in doc


@pytest.mark.parametrize("source", ["rao", "bem"])
def test_the_truth_model_runs_in_the_configured_table(source, tmp_path):
    """--plant 4dof uses the chosen table's sway, roll and yaw loads, and says so."""
    from coursekeeper.apps.scenario import build_scenario
    from coursekeeper.waves.bem import bem_wave_loads
    from coursekeeper.waves.rao_loads import rao_wave_loads

    out = tmp_path / source
    assert main(["simulate", "--plant", "4dof", "--disturbance", source, "--controllers",
                 "smc", "--duration", "2", "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    scenario = build_scenario(validate(tomllib.loads((out / "config.toml").read_text())))
    make = rao_wave_loads if source == "rao" else bem_wave_loads
    expected = make(scenario.components, scenario.sea.heading, scenario.vessel.speed)
    for channel in ("sway", "roll", "yaw"):
        np.testing.assert_array_equal(scenario.truth_loads[channel].cos_amp,
                                      expected[channel].cos_amp)
    assert doc["sea"]["disturbance"] == source
    assert doc["sea"]["yaw_moment_rms_n_m"] == pytest.approx(np.sqrt(expected["yaw"].variance))


def test_review_edge_cases_are_one_line_each(tmp_path, capsys):
    """A renamed vessel on the truth model; an unstable observer step; a wrapped setpoint."""
    own = tmp_path / "own.toml"
    own.write_text('[vessel]\nname = "mine"\n[simulation]\nplant = "4dof"\n')
    assert main(["simulate", "--config", str(own), "--out", str(tmp_path / "o")]) == 2
    assert "needs the paper's vessel" in capsys.readouterr().err
    assert main(["simulate", "--dt", "0.1", "--duration", "10", "--controllers", "asmc_ndo",
                 "--out", str(tmp_path / "o")]) == 2  # a dt = 3 > 2.5
    assert "asmc_ndo.a * simulation.dt_s" in capsys.readouterr().err
    runs = {}
    for sp in ("350", "-10"):
        out = tmp_path / f"sp{sp}"
        assert main(["simulate", "--setpoint", sp, "--controllers", "smc", "--duration", "60",
                     "--out", str(out), "--quiet"]) == 0
        runs[sp] = json.loads((out / "metrics.json").read_text())["controllers"]["smc"]
    assert runs["350"]["settling_time_s"] == runs["-10"]["settling_time_s"] is not None


def test_hostile_hull_tables_are_one_line_each(tmp_path, capsys):
    cases = {"missing.csv": None, "folder": "dir", "nan.csv": "x,breadth,draught\n0,1,1\nnan,1,1\n",
             "negative.csv": "x,breadth,draught\n0,1,1\n1,-1,1\n",
             "header.csv": "a,b,c\n0,1,1\n1,1,1\n"}
    for name, text in cases.items():
        path = tmp_path / name
        if text == "dir":
            path.mkdir()
        elif text is not None:
            path.write_text(text)
        cfg = tmp_path / f"{name}.toml"
        cfg.write_text(f'[vessel]\nname = "mine"\n[sea]\nhull_csv = "{path}"\n')
        assert main(["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2, name
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and name in err[0], (name, err)
    assert not (tmp_path / "o").exists()


def test_env_bench_reports_rates_and_ratios_against_pendulum(capsys, monkeypatch):
    pytest.importorskip("gymnasium")
    from coursekeeper.apps import bench

    doc = bench.run_env_benchmark(steps=40, num_envs=4, rounds=1)
    assert set(doc["rates"]) == {"pendulum", "coursekeeping_1dof", "coursekeeping_4dof",
                                 "pendulum_sync_vector_4", "coursekeeping_vector_4",
                                 "pendulum_sync_vector_4_sampled", "coursekeeping_vector_4_sampled",
                                 "coursekeeping_vector_4_random_actions"}
    assert all(v > 0 for v in doc["rates"].values())  # rates only: no wall-clock assertion
    assert set(doc["ratios"]) >= {"single_1dof_over_pendulum", "vector_over_pendulum_sync_vector",
                                  "one_dof_over_four_dof",
                                  "vector_sampled_over_pendulum_sync_vector_sampled",
                                  "vector_random_actions_over_pendulum_sync_vector_sampled"}
    assert doc["machine"]["cores"] >= 1
    monkeypatch.setattr(bench, "run_env_benchmark", lambda: {"rates": {}})
    assert main(["bench", "--env", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"rates": {}}


def test_campaign_bench_reports_the_ratio_to_the_bare_engine(capsys):
    from coursekeeper.apps import bench

    doc = bench.run_campaign_benchmark(runs=3, duration=1.0, dt=0.05, chunk_size=2,
                                       four_dof_runs=1)
    assert set(doc["seconds"]) == {"campaign_1dof", "engine_1dof", "campaign_4dof",
                                   "engine_4dof"}
    seconds, ratios = doc["seconds"], doc["ratios"]
    assert ratios["campaign_over_engine"] == pytest.approx(
        seconds["campaign_1dof"] / seconds["engine_1dof"], rel=0.1)  # rounded s
    # the 4-DOF lanes against the 1-DOF engine: 1 run against 3 of the same length
    assert ratios["four_dof_over_one_dof_ship_steps"] == pytest.approx(
        seconds["engine_1dof"] / (3 * seconds["engine_4dof"]), rel=0.1)
    assert ratios["four_dof_campaign_over_engine"] == pytest.approx(
        seconds["campaign_4dof"] / seconds["engine_4dof"], rel=0.1)
    assert doc["machine"]["cores"] >= 1
    assert main(["bench", "--campaign", "--runs", "0"]) == 2
