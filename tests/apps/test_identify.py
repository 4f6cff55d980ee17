"""``coursekeeper identify``: a log in, a configuration the other commands accept out."""

import json

import numpy as np
import pytest

from coursekeeper.apps.cli import main
from coursekeeper.apps.config import load_config
from coursekeeper.apps.manoeuvres import zigzag
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.ship.vessel import NAVAL_VESSEL

TRUTH = NAVAL_VESSEL.steering_model()


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    """A two-run log in the layout of ``timeseries.csv`` (prefixes ``a_`` and ``b_``)."""
    zz = zigzag(TRUTH, speed=NAVAL_VESSEL.speed, duration=150.0, dt=0.1)
    cols = {"t_s": zz.t}
    for run in ("a", "b"):
        cols[f"{run}_psi_deg"] = np.rad2deg(zz.psi) + 350.0  # through 360: unwrapped
        cols[f"{run}_r_deg_s"] = np.rad2deg(zz.r)
        cols[f"{run}_delta_deg"] = np.rad2deg(zz.delta)
    path = tmp_path_factory.mktemp("log") / "timeseries.csv"
    np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",",
               header=",".join(cols), comments="", fmt="%.10g")
    return path


def test_identify_writes_a_configuration_and_json(log, tmp_path, capsys):
    out = tmp_path / "id.toml"
    assert main(["identify", str(log), "--controller", "a", "--out", str(out), "--json",
                 "--quiet"]) == 0
    doc = json.loads(capsys.readouterr().out)
    est = doc["fits"]["output_error"]["estimates"]
    assert est["a1"]["value"] == pytest.approx(TRUTH.a1, rel=0.01)
    assert est["a1"]["low"] < est["a1"]["value"] < est["a1"]["high"]
    assert doc["fits"]["equation_error"]["estimates"]["K"]["value"] == pytest.approx(
        -TRUTH.a3 / TRUTH.a1, rel=0.01)
    plant = build_scenario(load_config(out)).plant
    assert plant.a3 == pytest.approx(TRUTH.a3, rel=0.01)
    assert plant.a4 == TRUTH.a4  # not identified: the vessel's
    # refused the second time, replaced with --overwrite
    assert main(["identify", str(log), "--controller", "a", "--out", str(out), "--quiet"]) == 2
    assert main(["identify", str(log), "--controller", "a", "--out", str(out), "--quiet",
                 "--overwrite"]) == 0


@pytest.mark.parametrize("body, words", [
    (None, ["does not exist"]),
    ("t_s,x\n1,2\n", ["no columns"]),
    ("t_s,psi_deg,r_deg_s,delta_deg\n" + "".join(f"{i},0,0,0\n" for i in range(10)),
     ["'psi_deg'", "too short"]),
    ("t_s,psi_deg,r_deg_s,delta_deg\n" + "".join(f"{i},0,{'nan' if i == 7 else 0},0\n"
                                                 for i in range(60)), ["'r_deg_s'", "row 9"]),
])
def test_bad_logs_exit_2_naming_file_and_column(body, words, tmp_path, capsys):
    path = tmp_path / "log.csv"
    if body is not None:
        path.write_text(body)
    assert main(["identify", str(path), "--out", str(tmp_path / "o.toml"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "log.csv" in err
    for w in words:
        assert w in err
    assert not (tmp_path / "o.toml").exists()


def test_several_runs_need_controller(log, tmp_path, capsys):
    assert main(["identify", str(log), "--out", str(tmp_path / "o.toml"), "--quiet"]) == 2
    assert "--controller" in capsys.readouterr().err
    assert main(["identify", str(log), "--controller", "zz", "--out",
                 str(tmp_path / "o.toml"), "--quiet"]) == 2
    assert "zz_psi_deg" in capsys.readouterr().err


def test_identified_coefficients_replace_the_derived_ones():
    from coursekeeper.apps.config import ConfigError, validate

    scenario = build_scenario({"vessel": {"a1": -0.2, "a3": -0.05}})
    assert (scenario.plant.a1, scenario.plant.a2, scenario.plant.a3) == (-0.2, TRUTH.a2, -0.05)
    with pytest.raises(ConfigError, match="vessel.a3"):
        validate({"vessel": {"a3": 0.0}})


# --------------------------------------------------------------------------------------
# Identifiability: closed-loop course keeping in waves is refused (issue 23)


@pytest.fixture(scope="module")
def course_keeping_log(tmp_path_factory):
    """300 s of course keeping in the paper's sea (Hs 4 m), PID, SMC and ASMC+NDO, 10 Hz,
    in the layout of ``simulate``'s timeseries.csv."""
    from coursekeeper.apps.config import default_config, merge, validate
    from coursekeeper.apps.scenario_runs import run_scenario

    config = validate(merge(default_config(), {
        "sea": {"hs_m": 4.0}, "simulation": {"duration_s": 300.0, "output_dt_s": 0.1,
                                             "controllers": ["pid", "smc", "asmc_ndo"]}}))
    results = run_scenario(build_scenario(config))
    cols = {"t_s": next(iter(results.values())).t}
    for name, res in results.items():
        cols[f"{name}_psi_deg"] = np.rad2deg(res.signals["psi"])
        cols[f"{name}_r_deg_s"] = np.rad2deg(res.signals["r"])
        cols[f"{name}_delta_deg"] = np.rad2deg(res.signals["delta"])
    path = tmp_path_factory.mktemp("ck") / "timeseries.csv"
    np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",",
               header=",".join(cols), comments="", fmt="%.10g")
    return path


@pytest.mark.parametrize("controller", ["pid", "smc", "asmc_ndo"])
@pytest.mark.parametrize("method", ["output_error", "equation_error"])
def test_course_keeping_logs_in_waves_are_refused(course_keeping_log, controller, method,
                                                  tmp_path, capsys):
    """On main these wrote a3 = +15 (PID, wrong sign), T = 0.03 s, or a3 100 times too
    small (ASMC+NDO) with exit 0: the rudder in closed loop is a function of the wave-driven
    heading, so the log does not determine eq 9."""
    out = tmp_path / "id.toml"
    assert main(["identify", str(course_keeping_log), "--controller", controller,
                 "--method", method, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "does not determine eq 9" in err
    assert "zig-zag" in err
    assert not out.exists()


def test_the_verdict_names_the_reasons_and_passes_a_zigzag(course_keeping_log):
    from coursekeeper.apps.identify import read_log
    from coursekeeper.ship.equation_error import equation_error_fit
    from coursekeeper.ship.identification import identifiability
    from coursekeeper.ship.identification_record import uniform_record
    from coursekeeper.ship.output_error import output_error_fit

    def verdict(*record):
        t, psi, r, d = uniform_record(*record)
        ee = equation_error_fit(t, r, d)
        return identifiability(t, psi, r, d, ee, output_error_fit(t, psi, r, d, initial=ee))

    zz = zigzag(TRUTH, speed=NAVAL_VESSEL.speed, duration=150.0, dt=0.1)
    good = verdict(zz.t, zz.psi, zz.r, zz.delta)
    assert good.usable and not good.warnings and good.explained > 0.999
    pid = verdict(*read_log(course_keeping_log, "pid"))
    assert not pid.usable
    assert any("wrong sign" in x or "disagree" in x for x in pid.refusals)
    ndo = verdict(*read_log(course_keeping_log, "asmc_ndo"))
    assert not ndo.usable and ndo.explained < 0.5  # the waves, not the rudder, turn it


def test_a_directionally_unstable_ship_is_identified_with_a_warning(tmp_path, capsys):
    """a1 > 0 is a real (unstable) ship: written, with a warning, not refused."""
    from coursekeeper.ship.steering import SteeringModel

    unstable = SteeringModel(0.05, -2.0, TRUTH.a3, TRUTH.a4)
    zz = zigzag(unstable, speed=NAVAL_VESSEL.speed, duration=150.0, dt=0.1)
    path = tmp_path / "log.csv"
    np.savetxt(path, np.column_stack([zz.t, np.rad2deg(zz.psi), np.rad2deg(zz.r),
                                      np.rad2deg(zz.delta)]), delimiter=",", comments="",
               header="t_s,psi_deg,r_deg_s,delta_deg", fmt="%.10g")
    assert main(["identify", str(path), "--out", str(tmp_path / "id.toml"), "--json"]) == 0
    cap = capsys.readouterr()
    doc = json.loads(cap.out)
    assert doc["fits"]["output_error"]["estimates"]["a1"]["value"] == pytest.approx(0.05,
                                                                                    rel=0.02)
    assert "warning: a1 = +0.0" in cap.err and "unstable" in cap.err, cap.err
    assert doc["identifiability"]["warnings"]


@pytest.mark.parametrize("body, words", [
    ("t_s,psi_deg,r_deg_s,delta_deg\n" + "".join(f"{i},0,0,0\n" for i in range(200)),
     ["never changes"]),
    ("t_s,psi_deg,r_deg_s,delta_deg\n" + "".join(f"{i},{i},1e300,1e300\n" for i in range(200)),
     ["'r_deg_s'", "row 2", "beyond"]),
    ("t_s,psi_deg,r_deg_s,delta_deg\n" + "".join(f"{i},0,{np.sin(i)},0\n" for i in range(200)),
     ["rudder", "never changes"]),
    ("t_s," + "x" * 5_000_000 + ",psi_deg,r_deg_s,delta_deg\n1,2,3,4,5\n", ["header line"]),
    ("t_s,psi_deg,r_deg_s,delta_deg\n1,\"" + "9" * 200_000 + "\",0,0\n", ["CSV"]),
])
def test_degenerate_logs_exit_2_on_one_line(body, words, tmp_path, capsys):
    """All-zero and 1e300 signals gave LinAlgError / LAPACK noise on main, a 5 MB header
    line _csv.Error: each is now one line and exit 2."""
    path = tmp_path / "log.csv"
    path.write_text(body)
    assert main(["identify", str(path), "--out", str(tmp_path / "o.toml"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "log.csv" in err and "Traceback" not in err
    for w in words:
        assert w in err


def test_reading_a_wide_log_keeps_only_its_four_columns(tmp_path):
    """Memory is bounded by the four columns read (a 57 MB log grew to 665 MB on main,
    which held every row of every column as strings)."""
    import tracemalloc

    from coursekeeper.apps.identify import read_log

    rows, width = 20_000, 24
    path = tmp_path / "wide.csv"
    header = ["t_s", "psi_deg", "r_deg_s", "delta_deg"] + [f"x{j}" for j in range(width - 4)]
    line = ",".join(["1.2345678901"] * (width - 4))
    path.write_text(",".join(header) + "\n" + "".join(
        f"{i * 0.1:.1f},{np.sin(i / 50):.6f},{np.cos(i / 50):.6f},{np.sin(i / 70):.6f},{line}\n"
        for i in range(rows)))
    tracemalloc.start()
    t, *_ = read_log(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert t.size == rows
    assert peak < 200 * rows  # bytes: the four float columns and their copies, not the text
