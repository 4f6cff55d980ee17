"""Claims decided with a margin, numbers printed rounded to what they mean."""

import json

import pytest

from coursekeeper.apps.claims import CLEAR_MARGIN_PCT, clear_winner, evaluate_claims
from coursekeeper.apps.report import format_ours

OK = {"yaw_cost": 1.0, "rudder_cost": 1.0, "ndo_error_fraction": None}


def convergence_claim(times, resolution=0.1):
    return evaluate_claims({"asmc": OK, "asmc_ndo": OK}, times, resolution=resolution)[-1]


def test_one_output_sample_decides_nothing():
    # issue 14: 8.1 s against 8.2 s, one output sample of 0.1 s
    claim = convergence_claim({"smc": 9.200000000000001, "asmc": 8.2, "asmc_ndo": 8.1})
    assert claim["ours"] == "no clear winner" and not claim["holds"]
    assert "0.82 s" in claim["criterion"]  # the margin is stated
    json.dumps(claim, allow_nan=False)


def test_a_clear_lead_decides():
    claim = convergence_claim({"smc": 30.0, "asmc": 20.0, "asmc_ndo": 12.5})
    assert claim["ours"] == "asmc_ndo" and claim["holds"]
    claim = convergence_claim({"smc": 30.0, "asmc": 12.5, "asmc_ndo": 20.0})
    assert claim["ours"] == "asmc" and not claim["holds"]


@pytest.mark.parametrize("second, resolution, wins", [
    (11.0, 0.1, False),   # 1 s lead of 11 s: within 10 %
    (11.2, 0.1, True),    # 1.2 s lead > 1.12 s
    (10.15, 0.1, False),  # within 10 %
    (0.35, 0.2, False),   # 0.15 s lead, less than the 0.2 s output sample
    (0.5, 0.2, True),
])
def test_margin_is_the_larger_of_percent_and_one_sample(second, resolution, wins):
    best = 10.0 if second > 1 else 0.2
    winner, margin = clear_winner({"a": best, "b": second}, resolution=resolution)
    assert (winner == "a") is wins
    assert margin == pytest.approx(max(CLEAR_MARGIN_PCT / 100 * second, resolution))


def test_never_settled_loses_and_alone_wins():
    assert clear_winner({"a": None, "b": 40.0}) == ("b", 0.0)
    assert clear_winner({"a": None, "b": None}) == (None, 0.0)
    assert convergence_claim({"asmc": None, "asmc_ndo": None})["ours"] == "none settled"


def test_printed_numbers_are_rounded():
    claim = convergence_claim({"smc": 9.200000000000001, "asmc": 8.2, "asmc_ndo": 8.1})
    text = format_ours(claim)
    assert "9.200000000000001" not in text and "SMC 9.2 s" in text
    assert "ASMC+NDO 8.1 s" in text and text.startswith("no clear winner")
    assert claim["settling_time_s"]["smc"] == 9.2
    yaw = evaluate_claims({"asmc": {**OK, "yaw_cost": 3.0}, "asmc_ndo": {**OK, "yaw_cost": 1.0}})
    assert format_ours(yaw[0]) == "66.7 %" and format_ours(yaw[0], unit=False) == "66.7"
    never = format_ours(convergence_claim({"smc": None, "asmc": 30.0, "asmc_ndo": 12.0}))
    assert "SMC never" in never


# --- the claims over seeds (issue 21) ----------------------------------------------------

import dataclasses  # noqa: E402

import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

from coursekeeper.apps.claims import (  # noqa: E402
    band_claim,
    claims_over_seeds,
    convergence_over_seeds,
    seed_interval,
)
from coursekeeper.apps.cli import main  # noqa: E402
from coursekeeper.apps.config import default_config, merge, rao_reference, validate  # noqa: E402
from coursekeeper.apps.paper import arm_readings  # noqa: E402
from coursekeeper.apps.paper_outputs import table1_rows, write_table1  # noqa: E402
from coursekeeper.apps.scenario import build_scenario  # noqa: E402
from coursekeeper.apps.scenario_runs import (  # noqa: E402
    controller_metrics,
    convergence_times,
    run_scenario,
    seed_study,
)
from coursekeeper.validation import InputError  # noqa: E402
from coursekeeper.waves.rao_file import default_force_rao  # noqa: E402
from coursekeeper.waves.rao_loads import rao_wave_loads  # noqa: E402

SEEDS = range(1, 9)
PAPER = {"vessel": {"rudder_arm_m": 20.41}, "sea": {"rao_reference": "tabulated"},
         "simulation": {"controllers": ["asmc", "asmc_ndo"]}}
"""The paper's reading: its eq 7's arm, the VERES table as tabulated (paper_reading)."""


def test_seed_interval_is_the_t_interval_and_its_prediction_band_covers_a_new_seed():
    v = [1.0, 2.0, 4.0, 7.0]
    st = seed_interval(v)
    t, s = stats.t.ppf(0.975, 3), np.std(v, ddof=1)
    assert st["ci"] == pytest.approx([3.5 - t * s / 2, 3.5 + t * s / 2], rel=1e-12)
    assert st["pi"] == pytest.approx([3.5 - t * s * np.sqrt(1.25), 3.5 + t * s * np.sqrt(1.25)])
    # coverage: the band of 8 draws holds a ninth draw of the same law 95 % of the time,
    # and the mean's interval holds the true mean 95 % of the time
    rng = np.random.default_rng(7)
    draws = rng.normal(50.0, 7.0, size=(4000, 9))
    inside_pi = inside_ci = 0
    for row in draws:
        st = seed_interval(row[:8])
        inside_pi += st["pi"][0] <= row[8] <= st["pi"][1]
        inside_ci += st["ci"][0] <= 50.0 <= st["ci"][1]
    assert inside_pi / 4000 == pytest.approx(0.95, abs=0.012)
    assert inside_ci / 4000 == pytest.approx(0.95, abs=0.012)
    with pytest.raises(InputError, match="at least two"):
        seed_interval([1.0])


def test_band_claim_holds_inside_the_widened_band_only():
    values = [3.8, 3.9, 3.85, 3.75, 3.95]
    st = seed_interval(values)
    inside = band_claim("c", st["pi"][1] + 0.9, values, 1.0)
    outside = band_claim("c", st["pi"][1] + 1.1, values, 1.0)
    assert inside["holds"] and not outside["holds"]
    assert inside["band"] == pytest.approx([st["pi"][0] - 1.0, st["pi"][1] + 1.0])
    assert not band_claim("c", st["pi"][1] + 0.9, values, 0.0)["holds"]  # no tolerance
    json.dumps(inside, allow_nan=False)


def _claims(overrides, load_of=None):
    cfg = validate(merge(default_config(), merge(PAPER, overrides)))
    study = seed_study(cfg, SEEDS, load_of=load_of)
    return {c["claim"][:18]: c for c in claims_over_seeds(study, resolution=0.1)}


@pytest.fixture(scope="module")
def paper_reading():
    return _claims({})


def test_the_papers_reading_passes_its_numbers(paper_reading):
    yaw, rudder = paper_reading["the NDO reduces th"], paper_reading["at 3 % more rudder"]
    assert yaw["holds"] and yaw["seeds"] == 8 and 45.0 < yaw["ours"] < 60.0
    assert rudder["holds"] and 3.0 < rudder["ours"] < 5.0
    assert paper_reading["the rudder order r"]["holds"]


def printed_eq10(cfg):
    """Eq 10 as printed, S ~ Hs instead of Hs^2: every amplitude / sqrt(Hs)."""
    sc = build_scenario(cfg)
    comp = dataclasses.replace(sc.components,
                               amplitude=sc.components.amplitude / np.sqrt(sc.sea.hs))
    table = default_force_rao(rao_reference(cfg))
    return rao_wave_loads(comp, sc.sea.heading, sc.vessel.speed, rao=table)["yaw"]


@pytest.mark.parametrize("wrong, overrides, load_of, fails", [
    ("the other arm (body origin, 23.79 m)", {"vessel": {"rudder_arm_m": 23.79}}, None,
     ["the NDO reduces th"]),
    ("the table moved from the CG (the library's reading)", {"sea": {"rao_reference": "cg"}},
     None, ["the NDO reduces th", "at 3 % more rudder"]),
    ("a detuned NDO (a = 3)", {"asmc_ndo": {"a": 3.0}}, None,
     ["the NDO reduces th", "at 3 % more rudder", "the NDO's mean est"]),
    ("an NDO all but off (a = 0.3)", {"asmc_ndo": {"a": 0.3}}, None,
     ["the NDO reduces th", "at 3 % more rudder", "the NDO's mean est"]),
    ("the printed spectrum (no square)", {}, printed_eq10,
     ["the NDO reduces th", "at 3 % more rudder"]),
])
def test_a_wrong_model_fails_the_bands(paper_reading, wrong, overrides, load_of, fails):
    claims = _claims(overrides, load_of)
    for key in fails:
        assert paper_reading[key]["holds"] or key == "the NDO's mean est"
        assert not claims[key]["holds"], (wrong, key, claims[key]["ours"], claims[key]["band"])


def test_printed_eq10_is_the_sea_of_sqrt_hs():
    # the wrong model above is eq 10 without the square: 4 sqrt(m0) = sqrt(Hs) = 2 m
    cfg = validate(merge(default_config(), PAPER))
    printed = printed_eq10(cfg)
    half = build_scenario(merge(cfg, {"sea": {"hs_m": 2.0}})).load
    assert np.sqrt(printed.variance) == pytest.approx(np.sqrt(half.variance), rel=1e-12)


@pytest.mark.parametrize("extra", [
    {},
    # a configured heading change, turned through the reference model
    {"simulation": {"psi0_deg": 5.0, "setpoint_deg": 15.0}, "reference_model": {"enabled": True}},
])
def test_a_seed_of_the_batch_is_its_single_run(extra):
    cfg = validate(merge(merge(default_config(), {
        "vessel": {"rudder_arm_m": 20.41}, "sea": {"seed": 5},
        "simulation": {"duration_s": 60.0, "controllers": ["smc", "asmc", "asmc_ndo", "pid"]}}),
        extra))
    study = seed_study(cfg, [5, 6])
    sc = build_scenario(cfg)
    single = controller_metrics(run_scenario(sc))
    for name in single:
        assert study["keeping"][name][0] == single[name]  # bit for bit
    times = convergence_times(sc)
    assert {k: v[0] for k, v in study["settling_time_s"].items()} == times


def test_arm_readings():
    cfg = validate(default_config())
    assert [(r["key"], r["rudder_arm_m"]) for r in arm_readings(cfg)] == [
        ("paper", 20.41), ("body_origin", pytest.approx(23.79))]
    body = validate(merge(cfg, {"vessel": {"rudder_arm_m": 23.79}}))
    assert [r["key"] for r in arm_readings(body)] == ["body_origin", "paper"]
    own = arm_readings(validate(merge(cfg, {"vessel": {"rudder_arm_m": 30.0, "lcg_m": 25.0,
                                                       "xg_m": -1.0}})))
    assert [(r["key"], r["rudder_arm_m"]) for r in own] == [("configured", 30.0),
                                                             ("body_origin", 26.0)]
    assert own[0]["config"]["vessel"]["rudder_arm_m"] == 30.0


def _study(times, run=120.0):
    return {"seeds": list(range(len(next(iter(times.values()))))), "change_deg": 10.0,
            "settling_run_s": run, "settling_time_s": times}


def test_convergence_over_seeds_needs_a_lead_beyond_the_seeds_noise():
    clear = convergence_over_seeds(_study({"asmc": [9.0, 9.5, 10.0, 9.2],
                                           "asmc_ndo": [8.0, 8.2, 8.4, 8.1]}), resolution=0.1)
    assert clear["holds"] and clear["ours"] == "asmc_ndo"
    assert clear["lead_ci_s"]["asmc"][0] > 0.1
    # one late sea of ASMC makes the mean lead large but its interval wide: no winner
    noisy = convergence_over_seeds(_study({"asmc": [8.0, 100.0, 8.1, 7.9],
                                           "asmc_ndo": [8.2, 8.1, 8.3, 8.0]}), resolution=0.1)
    assert not noisy["holds"] and noisy["ours"] == "no clear winner"
    # never settled counts the run's length
    never = convergence_over_seeds(_study({"asmc": [None, None, None],
                                           "asmc_ndo": [8.0, 8.5, 8.2]}))
    assert never["holds"] and never["settling_time_s"]["asmc"] == 120.0
    assert never["never_settled"] == {"asmc": 3}


def test_table1_takes_extra_labelled_rows(tmp_path):
    m = {"yaw_cost": 1.0, "rudder_cost": 2.0}
    over = {"yaw_cost": seed_interval([1.0, 1.2]), "rudder_cost": seed_interval([2.0, 2.4])}
    doc = {"readings": {"paper": {"rudder_arm_m": 20.41, "seed_costs": {"asmc": over},
                                  "controllers": {"asmc": m}}}}
    rows = table1_rows(doc)
    rows.append({"label": "ASMC, rate-limited gear", "controller": "asmc", "metrics": m})
    write_table1(tmp_path / "t.md", tmp_path / "t.csv", rows)
    md = (tmp_path / "t.md").read_text()
    assert "| ASMC, paper's eq 7 (20.41 m) | 1 | 2 | 1.1 [" in md
    assert "| ASMC, rate-limited gear | 1 | 2 |  |  |" in md
    lines = (tmp_path / "t.csv").read_text().splitlines()
    assert len(lines) == 3 and lines[2].startswith('asmc,,,"ASMC, rate-limited gear",1.0,2.0')


def test_paper_refuses_fewer_than_two_claim_seeds(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path / "x"), "--claim-seeds", "1", "--quiet"]) == 2
    assert "--claim-seeds" in capsys.readouterr().err and not (tmp_path / "x").exists()


def test_one_run_judges_a_number_only_within_its_tolerance():
    # no seed interval: the paper's number +- one unit of its last digit, strict
    near = evaluate_claims({"asmc": {**OK, "yaw_cost": 2.0},
                            "asmc_ndo": {**OK, "yaw_cost": 0.999, "rudder_cost": 1.035}})
    far = evaluate_claims({"asmc": {**OK, "yaw_cost": 4.0},
                           "asmc_ndo": {**OK, "yaw_cost": 1.0, "rudder_cost": 1.05}})
    assert [c["holds"] for c in near[:2]] == [True, True]  # 50.05 %, +3.5 %
    assert [c["holds"] for c in far[:2]] == [False, False]  # 75 %, +5 %


def test_a_calm_sea_leaves_the_undefined_numbers_out():
    from coursekeeper.apps.claims import seed_values

    calm = {"yaw_cost": 0.0, "rudder_cost": 0.0, "saturated_fraction": 0.0,
            "ndo_error_fraction": None}
    values = seed_values({"keeping": {"asmc": [calm, calm], "asmc_ndo": [calm, calm]}})
    assert values == {"on_stops_pct": [0.0, 0.0]}  # yaw, rudder and NDO error undefined
