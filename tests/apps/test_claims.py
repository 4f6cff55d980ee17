"""Claims decided with a margin, numbers printed rounded to what they mean."""

import json

import pytest

from coursekeeper.apps.paper import CLEAR_MARGIN_PCT, clear_winner, evaluate_claims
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
