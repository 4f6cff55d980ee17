"""What a user sees on the command line: summaries, --version, help, names (issue 14)."""

import json

import numpy as np
import pytest

from coursekeeper.apps.cli import main


def test_simulate_prints_the_step_response(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", "--out", str(out), "--controllers", "asmc_ndo", "--hs", "0",
                 "--setpoint", "10", "--duration", "60", "--dt", "0.05"]) == 0
    err = capsys.readouterr().err
    doc = json.loads((out / "metrics.json").read_text())["controllers"]["asmc_ndo"]
    line = next(x for x in err.splitlines() if "asmc_ndo:" in x and "rise time" in x)
    assert f"rise time {doc['rise_time_s']:.1f} s" in line
    assert f"overshoot {doc['overshoot_pct']:.1f} %" in line
    settle = doc["settling_time_s"]
    assert (f"settling time {settle:.1f} s" if settle is not None else "never") in line
    assert "+10.0 deg change" in line
    assert "rise time" in (out / "report.md").read_text()


def test_simulate_without_a_change_prints_no_step_response(tmp_path, capsys):
    assert main(["simulate", "--out", str(tmp_path / "s"), "--controllers", "pid",
                 "--duration", "5", "--dt", "0.05"]) == 0
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if "pid:" in x and "RMS" in x)
    assert "rise time" not in line


def subparsers():
    from coursekeeper.apps.cli import build_parser

    parser = build_parser()
    sub = parser._subparsers._group_actions[0]
    return parser, sub.choices


def test_every_option_of_every_command_has_help():
    parser, commands = subparsers()
    missing = []
    for name, p in [("coursekeeper", parser), *commands.items()]:
        for action in p._actions:
            if action.option_strings or action.dest not in ("help", "command"):
                if not (action.help or "").strip():
                    missing.append(f"{name} {'/'.join(action.option_strings) or action.dest}")
    assert missing == []
    assert len(commands) >= 9


def test_version(capsys):
    import tomllib
    from pathlib import Path

    import coursekeeper

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    out = capsys.readouterr().out.strip()
    assert out == f"coursekeeper {coursekeeper.__version__}"
    project = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())
    # one version source: pyproject reads it from the package (the wheel test checks it)
    assert "version" in project["project"]["dynamic"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {
        "attr": "coursekeeper.__version__"}


def test_psi0_and_the_old_and_new_rudder_limit_names(tmp_path):
    runs = {}
    for flag in ("--max-angle", "--rudder-limit"):
        out = tmp_path / flag.strip("-")
        assert main(["simulate", "--out", str(out), "--controllers", "pid", "--hs", "0",
                     "--psi0", "-20", "--duration", "2", "--dt", "0.05", flag, "20",
                     "--quiet"]) == 0
        import tomllib

        runs[flag] = cfg = tomllib.loads((out / "config.toml").read_text())
        assert cfg["simulation"]["psi0_deg"] == -20.0
        assert cfg["actuator"]["max_angle_deg"] == 20.0
        ts = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
        header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
        assert ts[0, header.index("pid_psi_deg")] == pytest.approx(-20.0)
    assert runs["--max-angle"] == runs["--rudder-limit"]


def test_bad_psi0_names_the_option(tmp_path, capsys):
    assert main(["simulate", "--out", str(tmp_path / "x"), "--psi0", "400", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--psi0" in err and "simulation.psi0_deg" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_options_table_of_the_configuration_reference_is_the_parser():
    from pathlib import Path

    from coursekeeper.apps.cli import option_table

    doc = (Path(__file__).parents[2] / "docs" / "configuration.md").read_text()
    assert option_table() in doc
    assert "| `--max-angle` | `actuator.max_angle_deg` | `--rudder-limit` |" in option_table()


def test_campaign_accepts_controllers_as_controller():
    from coursekeeper.apps.campaign import validate_campaign
    from coursekeeper.apps.config import ConfigError

    old = validate_campaign({"grid": {"controller": ["pid", "asmc"]}})
    new = validate_campaign({"grid": {"controllers": ["pid", "asmc"]}})
    assert new["grid"] == old["grid"] and new["grid"]["controller"] == ["pid", "asmc"]
    with pytest.raises(ConfigError, match="one key"):
        validate_campaign({"grid": {"controller": ["pid"], "controllers": ["asmc"]}})
    with pytest.raises(ConfigError, match="controller"):
        validate_campaign({"grid": {"controllers": ["lqr"]}})
