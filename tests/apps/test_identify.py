"""``coursekeeper identify``: a log in, a configuration the other commands accept out."""

import json

import numpy as np
import pytest

from coursekeeper.apps.cli import main
from coursekeeper.apps.config import build_scenario, load_config
from coursekeeper.apps.manoeuvres import zigzag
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
