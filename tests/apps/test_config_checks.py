"""One validation mechanism (issue 24): the configuration file, the campaign file and the
command-line options are checked by the same field checks (coursekeeper.validation), every
problem is reported at once with its location, and the JSON Schema states those checks."""

import json
import math

import pytest

from coursekeeper.apps.campaign import CAMPAIGN_SCHEMA, validate_campaign
from coursekeeper.apps.cli import main
from coursekeeper.apps.config import SCHEMA, ConfigError, json_schema, reference_table, validate
from coursekeeper.validation import InputError, Integer, Number


def refusal(check, name, value) -> str:
    """The one-line message ``check`` refuses ``value`` with, given as ``name``."""
    with pytest.raises(InputError) as err:
        check(name, value)
    return str(err.value)


def test_several_problems_are_reported_at_once_with_their_locations():
    bad = {"sea": {"hs_m": -1.0, "spectrum": "jonswop", "wave": 3},
           "vessel": {"speed_kn": "fast"}, "simulation": {"controllers": ["smc", "smc"]},
           "pid": {"damping": float("nan")}, "ship": {}}
    with pytest.raises(ConfigError) as err:
        validate(bad)
    problems = err.value.problems
    starts = ["sea.hs_m ", "sea.spectrum ", "unknown key sea.wave", "vessel.speed_kn ",
              "simulation.controllers ", "pid.damping ", "unknown section [ship]"]
    values = ["-1.0", "'jonswop'", "3", "'fast'", "['smc', 'smc']", "nan", "[ship]"]
    assert len(problems) == len(starts), problems
    for line, start, value in zip(problems, starts, values, strict=True):
        assert line.startswith(start) and value in line and "\n" not in line, line
    assert "; ".join(problems) == str(err.value)  # one line, every problem


def test_a_key_a_grid_value_and_an_option_fail_through_the_same_check(tmp_path, capsys):
    """sea.hs_m = -1 in a file, as a campaign grid value and as --hs: one check's message."""
    check = SCHEMA["sea"]["hs_m"][1]
    with pytest.raises(ConfigError) as err:
        validate({"sea": {"hs_m": -1.0}})
    assert err.value.problems == [refusal(check, "sea.hs_m", -1.0)]
    with pytest.raises(ConfigError) as err:
        validate_campaign({"grid": {"hs_m": [2.0, -1.0]}})
    assert err.value.problems == [refusal(check, "grid.hs_m", -1.0)]
    assert main(["simulate", "--hs", "-1", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err_lines = capsys.readouterr().err.strip().splitlines()
    assert err_lines == [f"error: {refusal(check, 'sea.hs_m', -1.0)} "
                         f"(option --hs or key sea.hs_m)"]
    # the campaign's own run length and step are the run configuration's keys and checks
    with pytest.raises(ConfigError) as err:
        validate_campaign({"campaign": {"duration_s": 0.0, "dt_s": 2.0}})
    assert err.value.problems == [
        refusal(SCHEMA["simulation"]["duration_s"][1], "campaign.duration_s", 0.0),
        refusal(SCHEMA["simulation"]["dt_s"][1], "campaign.dt_s", 2.0)]
    assert CAMPAIGN_SCHEMA["seed"][1] is SCHEMA["sea"]["seed"][1]


@pytest.mark.parametrize("argv, check, option, value", [
    (["identify", "log.csv", "--smoothing", "0"], Number(0.01, 100.0, unit="s"),
     "--smoothing", 0.0),
    (["identify", "log.csv", "--smoothing", "nan"], Number(0.01, 100.0, unit="s"),
     "--smoothing", math.nan),
    (["paper", "--claim-seeds", "1"], Integer(2, 1000), "--claim-seeds", 1),
    (["hydro", "--out", "t.json", "--rho", "2000"], Number(500.0, 1100.0, unit="kg/m^3"),
     "--rho", 2000.0),
])
def test_the_options_of_other_commands_fail_through_the_field_checks(
        argv, check, option, value, tmp_path, capsys, monkeypatch):
    """An option that sets no configuration key is refused by a field check too: the same
    one line, exit 2, no traceback, nothing written."""
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {refusal(check, option, value)}"]
    assert list(tmp_path.iterdir()) == []


def _inside_and_outside(field):
    """Values the JSON Schema fragment ``field`` admits, and values it refuses."""
    for part in field.get("anyOf", [field]):
        kind = part.get("type")
        if kind in ("number", "integer"):
            step = 1 if kind == "integer" else None
            for bound, sign, closed in (("minimum", -1, True), ("exclusiveMinimum", -1, False),
                                        ("maximum", 1, True), ("exclusiveMaximum", 1, False)):
                if bound not in part:
                    continue
                edge = part[bound]
                beyond = edge + sign * (step or max(abs(edge), 1.0) * 1e-9)
                if kind == "number":
                    edge = float(edge)
                yield (edge, True) if closed else (edge, False)
                yield beyond, False
            yield ("text" if kind == "number" else 1.5), False
            yield True, False
        elif kind == "boolean":
            yield from ((True, True), (False, True), (1, False), ("true", False))
        elif kind == "string":
            yield from (("x", True), ("", False), (3, False))
            if "maxLength" in part:
                yield "x" * part["maxLength"], True
                yield "x" * (part["maxLength"] + 1), False
        elif kind == "array":
            names = part["items"]["enum"]
            yield from ((names[:1], True), (names, True), ([], False), (names[:1] * 2, False),
                        (["nonsense"], False))
        elif "enum" in part:
            yield from ((v, True) for v in part["enum"])
            yield "nonsense", False


def test_the_json_schema_states_every_check():
    """Each key's JSON Schema is what its check does: at each stated bound and just past it,
    for each listed name and an unlisted one, the check and the schema agree; the defaults
    pass their own checks; no section admits other keys."""
    schema = json_schema()
    assert schema["additionalProperties"] is False
    assert list(schema["properties"]) == list(SCHEMA)
    tried = 0
    for section, table in schema["properties"].items():
        assert table["additionalProperties"] is False
        assert list(table["properties"]) == list(SCHEMA[section])
        for key, field in table["properties"].items():
            default, check = SCHEMA[section][key]
            name = f"{section}.{key}"
            assert check(name, default) == default
            assert field.get("default") == default
            others = [p for p in field.get("anyOf", [field])
                      if p.get("type") != "null"]  # a value refused by one part may fit another
            for value, admitted in _inside_and_outside(field):
                if not admitted and len(others) > 1:
                    continue
                try:
                    check(name, value)
                    passed = True
                except InputError as exc:
                    passed = False
                    assert str(exc).startswith(name + " ") and "\n" not in str(exc)
                assert passed == admitted, (name, value, field)
                tried += 1
    assert tried > 600  # every key was tried, not a few


def test_a_wrong_value_of_any_key_is_one_line_naming_key_and_value():
    for section, keys in SCHEMA.items():
        for key in keys:
            with pytest.raises(ConfigError) as err:
                validate({section: {key: [1, 2]}})
            (line,) = err.value.problems
            assert line.startswith(f"{section}.{key} ") and "[1, 2]" in line, line
            assert "\n" not in line


def test_the_config_command_prints_the_schema_and_the_table(capsys):
    assert main(["config", "schema"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(json_schema()))
    assert main(["config", "table"]) == 0
    assert capsys.readouterr().out == reference_table()


def test_an_integer_beyond_any_float_is_refused_in_one_line():
    """TOML allows 1 followed by 400 zeros: a one-line refusal, not an OverflowError."""
    with pytest.raises(ConfigError, match=r"sea\.hs_m must be finite, got an integer of 401"):
        validate({"sea": {"hs_m": 10**400}})


def test_random_bounds_go_through_the_keys_own_check_as_written():
    """``[random]`` bounds as the user wrote them: an integer key's bounds are integers
    (not truncated), infinity is refused in one line (it crashed the sampler), and an
    integer key is drawn as an integer."""
    from coursekeeper.apps.campaign import plan_runs, validate_campaign

    with pytest.raises(ConfigError) as info:
        validate_campaign({"campaign": {"samples": 2}, "random": {"seed": [1.5, 3.7]}})
    assert info.value.problems == ["random.seed must be an integer, got 1.5",
                                   "random.seed must be an integer, got 3.7"]
    with pytest.raises(ConfigError, match=r"random\.seed must be a \[low, high\] pair"):
        validate_campaign({"campaign": {"samples": 2}, "random": {"seed": [0, float("inf")]}})
    camp = validate_campaign({"campaign": {"samples": 20},
                              "random": {"sea.components": [20, 40], "hs_m": [1, 2]}})
    drawn = [r for r in plan_runs(camp) if "sea.components" in r]
    assert len(drawn) == 20
    assert all(isinstance(r["sea.components"], int) and 20 <= r["sea.components"] <= 40
               for r in drawn)
    assert all(isinstance(r["hs_m"], float) and 1.0 <= r["hs_m"] <= 2.0 for r in drawn)
