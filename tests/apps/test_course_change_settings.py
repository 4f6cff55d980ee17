"""The course-changing reference model as a setting: configuration, CLI, campaigns and the
NMEA autopilot (issue 12)."""

import csv
import json

import numpy as np
import pytest

from coursekeeper.apps.campaign import run_campaign, validate_campaign
from coursekeeper.apps.cli import main
from coursekeeper.apps.config import ConfigError, default_config, merge, validate
from coursekeeper.apps.scenario import build_scenario, make_heading_reference, make_setpoint
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.autopilots.reference_model import HeadingReference, ReferenceSetpoint
from coursekeeper.engine.stepper import HeldRudderShip
from coursekeeper.nmea.autopilot import NmeaAutopilot
from coursekeeper.nmea.realtime import run_lockstep
from coursekeeper.nmea.simulated_ship import NmeaShip
from coursekeeper.units import KNOT
from coursekeeper.waves.wave_load import WaveLoad

DEG = np.pi / 180


def config_with(**reference):
    return validate(merge(default_config(), {"simulation": {"setpoint_deg": 40.0},
                                             "reference_model": reference}))


def test_reference_settings_become_the_model_in_si():
    assert make_heading_reference(default_config(), 7.7) is None  # disabled by default
    assert make_setpoint(config_with(), 7.7) == pytest.approx(40 * DEG)  # a step
    ref = make_heading_reference(config_with(enabled=True, max_rate_deg_s=2.0), 7.7)
    assert isinstance(ref, HeadingReference)
    assert ref.max_rate == pytest.approx(2 * DEG) and ref.max_acceleration == pytest.approx(
        0.5 * DEG)
    radius = make_heading_reference(config_with(enabled=True, turn_radius_m=400.0), 8.0)
    assert radius.max_rate == pytest.approx(8.0 / 400.0)  # r = U / R replaces the rate
    setpoint = make_setpoint(config_with(enabled=True), 15 * KNOT)
    assert isinstance(setpoint, ReferenceSetpoint)
    assert setpoint(0.0) == 0.0 and setpoint(1e4) == pytest.approx(40 * DEG)
    assert np.max(setpoint.rate(np.arange(0, 100, 0.1))) == pytest.approx(1 * DEG, rel=1e-3)
    assert build_scenario(config_with(enabled=True)).setpoint_heading == pytest.approx(40 * DEG)


@pytest.mark.parametrize("key, value", [("turn_radius_m", -5.0), ("max_rate_deg_s", 0.0),
                                        ("omega_rad_s", float("nan")), ("enabled", "yes")])
def test_bad_reference_settings_are_refused_by_key(key, value):
    with pytest.raises(ConfigError, match=f"reference_model.{key}"):
        config_with(**{key: value})


def test_cli_turns_through_the_reference_model(tmp_path):
    """The same 30 deg change as a step and through the reference model (calm water):
    the reference asks for a fraction of the rudder and keeps the turn rate at its limit."""
    common = ["--controllers", "asmc_ndo", "--hs", "0", "--setpoint", "30", "--duration",
              "80", "--dt", "0.02", "--quiet"]
    assert main(["simulate", "--out", str(tmp_path / "step"), *common]) == 0
    assert main(["simulate", "--out", str(tmp_path / "ref"), *common, "--reference-model",
                 "--turn-rate", "1.5"]) == 0
    step, ref = (json.loads((tmp_path / name / "metrics.json").read_text())["controllers"]
                 ["asmc_ndo"] for name in ("step", "ref"))
    assert ref["delta_max_deg"] < 0.3 * step["delta_max_deg"]
    assert ref["overshoot_pct"] == pytest.approx(0.0, abs=0.01)
    assert ref["rise_time_s"] > 1.5 * step["rise_time_s"]  # the price: it turns slower
    assert main(["simulate", "--out", str(tmp_path / "bad"), *common,
                 "--turn-radius", "-3"]) == 2


def test_reference_model_is_a_campaign_condition(tmp_path):
    camp = validate_campaign({
        "campaign": {"duration_s": 60.0, "dt_s": 0.05},
        "grid": {"controller": ["asmc_ndo", "pid"], "setpoint_deg": [20.0],
                 "reference_model": [False, True], "hs_m": [0.0]}})
    run_campaign(camp, tmp_path / "c", progress=False)
    with open(tmp_path / "c" / "runs.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4
    by = {(r["controller"], r["reference_model"]): r for r in rows}
    for law in ("asmc_ndo", "pid"):
        step, ref = by[(law, "False")], by[(law, "True")]
        assert float(ref["delta_max_deg"]) < 0.7 * float(step["delta_max_deg"])  # PID: 0.53
        assert float(ref["overshoot_pct"]) <= float(step["overshoot_pct"]) + 1e-9
    with pytest.raises(ConfigError, match="grid.reference_model"):
        validate_campaign({"grid": {"reference_model": ["maybe"]}})


def test_nmea_autopilot_turns_with_the_reference_when_the_setpoint_changes(model):
    """In lockstep over NMEA text at 20 Hz, a 45 deg setpoint change: with the reference
    model the ship turns at its rate limit and follows its heading within a tenth of a
    degree, and the off-heading alarm (judged against the reference) stays clear; without
    it the same change is a step that turns at more than 4 deg/s."""
    def voyage(reference, duration=100.0):
        ship = NmeaShip(HeldRudderShip(model, WaveLoad.calm(), dt=0.05, psi0=0.0))
        pilot = NmeaAutopilot(AsmcNdoAutopilot(model), setpoint=45 * DEG, reference=reference)
        return pilot, run_lockstep(pilot, ship, rate=20.0, duration=duration)

    turn = HeadingReference(0.2, 1.0, max_rate=1.0 * DEG, max_acceleration=0.5 * DEG)
    mid, mid_out = voyage(turn, duration=20.0)  # mid-turn: ~15 deg of 45
    assert 5 * DEG < mid_out["psi"][-1] < 30 * DEG
    assert not mid.alarms(20.0)["off_heading"]
    assert abs(mid.heading_error(20.0)) < 0.1 * DEG
    pilot, out = voyage(turn)
    assert np.max(np.abs(out["r"])) < 1.1 * DEG  # sampled at 20 Hz: 6 % over the limit
    assert out["psi"][-1] == pytest.approx(45 * DEG, abs=0.05 * DEG)
    ref = turn.trajectory(out["t"], 0.0, 45 * DEG, t0=0.0)[0]
    # against the same reference started at t = 0 (the pilot's starts at its first tick
    # with a heading, and the loop is sampled): 0.22 deg
    assert np.max(np.abs(out["psi"] - ref)) < 0.3 * DEG
    assert pilot.reference_heading == pytest.approx(45 * DEG, abs=1e-3 * DEG)
    assert not pilot.alarms(100.0)["off_heading"]
    _, step_out = voyage(None)
    assert np.max(np.abs(step_out["r"])) > 4 * DEG
    assert np.all(np.isfinite(out["order"])) and np.max(np.abs(out["order"])) <= 35 * DEG
    with pytest.raises(ValueError, match="reference"):
        NmeaAutopilot(AsmcNdoAutopilot(model), reference="1 deg/s")


def test_nmea_autopilot_engaging_mid_turn_does_not_brake_the_turn(model):
    """Engaging (or re-engaging after a sensor loss) on a ship already turning at 1 deg/s
    towards a new setpoint: the reference starts at the measured rate and the observer at
    a zero estimate, so the orders keep the turn (about -4.6 deg); restarting the
    reference at rest and the observer at z = 0 ordered +21 deg (SMC) and +35 deg
    (ASMC+NDO), the opposite way."""
    from coursekeeper.autopilots.smc import SlidingModeAutopilot
    from coursekeeper.nmea.sentences import ROT_UNIT, format_sentence

    for law in (SlidingModeAutopilot(model), AsmcNdoAutopilot(model)):
        pilot = NmeaAutopilot(law, setpoint=45 * DEG,
                              reference=HeadingReference(0.2, 1.0, 1 * DEG, 0.5 * DEG))
        orders = []
        for k in range(20):
            t = 0.05 * k
            pilot.feed(format_sentence("HE", "HDT", [f"{20 + 1.0 * t:.3f}", "T"]), t)
            pilot.feed(format_sentence("TI", "ROT", [f"{DEG / ROT_UNIT:.3f}", "A"]), t)
            orders.append(pilot.order(t))
        assert max(orders) < 0.0 and min(orders) > -8 * DEG  # keeps turning to starboard


def test_turn_options_imply_the_reference_model_and_a_radius_is_bounded():
    from coursekeeper.apps.cli_args import _config_from_args, build_parser

    args = build_parser().parse_args(["simulate", "--turn-rate", "2", "--setpoint", "30"])
    config = _config_from_args(args)
    assert config["reference_model"]["enabled"] and config["reference_model"][
        "max_rate_deg_s"] == 2
    with pytest.raises(ConfigError, match="turn_radius_m"):
        make_heading_reference(config_with(enabled=True, turn_radius_m=2.0), 7.7)


def test_a_course_change_is_tabulated_over_the_run_only():
    slow = validate(merge(config_with(enabled=True, omega_rad_s=0.003, zeta=0.1),
                          {"simulation": {"duration_s": 60.0}}))
    setpoint = make_setpoint(slow, 7.7)
    assert setpoint.t[-1] <= 60.0 + 0.05 and setpoint.t.size <= 60.0 / 0.01 + 2
