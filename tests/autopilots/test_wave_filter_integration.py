"""The wave filter from the configuration, the CLI, campaigns and the NMEA autopilot."""

import numpy as np
import pytest

from coursekeeper.apps.campaign import validate_campaign
from coursekeeper.apps.config import ConfigError, default_config, merge, validate
from coursekeeper.apps.scenario import make_autopilot, wave_filter_peak_frequency
from coursekeeper.autopilots.wave_filter import DEG, WaveFilter
from coursekeeper.autopilots.wave_filtered_autopilot import WaveFilteredAutopilot
from coursekeeper.engine.stepper import HeldRudderShip
from coursekeeper.nmea.autopilot import NmeaAutopilot
from coursekeeper.nmea.realtime import run_lockstep
from coursekeeper.nmea.simulated_ship import NmeaShip


def test_config_switch_wraps_every_autopilot(model):
    off = validate(default_config())
    assert not isinstance(make_autopilot("smc", off, model), WaveFilteredAutopilot)
    on = validate(merge(default_config(), {"wave_filter": {"enabled": True}}))
    for name in ("smc", "asmc", "asmc_ndo", "pid"):
        ap = make_autopilot(name, on, model)
        assert isinstance(ap, WaveFilteredAutopilot) and ap.kernel_kind is None
    assert wave_filter_peak_frequency(on) == pytest.approx(0.810, abs=0.002)
    given = validate(merge(on, {"wave_filter": {"peak_frequency_rad_s": 0.5}}))
    assert make_autopilot("pid", given, model).wave_filter.peak_frequency == 0.5
    with pytest.raises(ConfigError, match="wave_filter.damping"):
        validate(merge(on, {"wave_filter": {"damping": -1.0}}))


def test_campaign_condition_is_checked():
    ok = validate_campaign({"campaign": {"duration_s": 10.0},
                            "grid": {"controller": ["pid"], "wave_filter": [False, True]}})
    assert ok["grid"]["wave_filter"] == [False, True]
    with pytest.raises(ConfigError, match="wave_filter"):
        validate_campaign({"campaign": {}, "grid": {"wave_filter": [2]}})


def test_nmea_autopilot_steers_on_the_filter_with_noise(model, paper_load):
    """Lockstep with a noisy gyro and rate gyro: the filtered law moves the rudder far
    less and holds the heading inside the off-heading alarm."""
    def run(wave_filter):
        ship = NmeaShip(HeldRudderShip(model, paper_load, dt=0.05), heading_noise=0.2 * DEG,
                        rate_noise=5 * DEG / 60, rng=4)
        pilot = NmeaAutopilot(make_autopilot("smc", validate(default_config()), model),
                              setpoint=0.0, wave_filter=wave_filter)
        out = run_lockstep(pilot, ship, rate=10.0, duration=120.0)
        keep = out["t"] > 20
        return (np.sqrt(np.mean(out["rudder"][keep] ** 2)),
                np.max(abs(np.angle(np.exp(1j * out["psi"][keep])))))
    plain = run(None)
    filtered = run(WaveFilter(model, 0.81, heading_noise=0.2 * DEG, rate_noise=5 * DEG / 60))
    assert filtered[0] < 0.3 * plain[0]
    assert filtered[1] < 2.0 * DEG


def test_cli_simulate_wave_filter(tmp_path):
    from coursekeeper.apps.cli import main

    out = tmp_path / "run"
    code = main(["simulate", "--wave-filter", "--controllers", "pid", "--duration", "20",
                 "--dt", "0.05", "--out", str(out), "--quiet"])
    assert code in (0, None)
    text = "\n".join(p.read_text() for p in out.rglob("*.toml"))
    assert "[wave_filter]" in text and "enabled = true" in text


def test_config_online_peak_frequency(model):
    """wave_filter.peak_frequency = "online": the filter estimates w0 from the sea
    state's value within the configured range (real time, and scheduled in the simulator)."""
    from coursekeeper.autopilots.wave_frequency import WaveFrequencyEstimator

    on = {"wave_filter": {"enabled": True, "peak_frequency": "online",
                          "online_min_rad_s": 0.3, "online_max_rad_s": 2.0,
                          "online_time_constant_s": 90.0}}
    cfg = validate(merge(default_config(), on))
    ap = make_autopilot("smc", cfg, model)
    est = ap.wave_filter.frequency_estimator
    assert isinstance(est, WaveFrequencyEstimator)
    assert (est.minimum, est.maximum, est.time_constant) == (0.3, 2.0, 90.0)
    assert est.initial == pytest.approx(0.810, abs=0.002) == ap.wave_filter.peak_frequency
    assert est.heading_noise == pytest.approx(0.1 * DEG)
    slow = validate(merge(cfg, {"wave_filter": {"peak_frequency_rad_s": 0.1}}))
    assert make_autopilot("smc", slow, model).wave_filter.peak_frequency == 0.3  # clipped
    fixed = validate(merge(default_config(), {"wave_filter": {"enabled": True}}))
    assert make_autopilot("smc", fixed, model).wave_filter.frequency_estimator is None
    # following seas met at zero frequency: a fixed w0 is refused, online starts mid-range
    surf = {"sea": {"heading_deg": 0.0, "period_s": 5.0}, "vessel": {"speed_kn": 15.0}}
    from coursekeeper.waves.sea import encounter_frequency
    from coursekeeper.waves.spectra import SeaState
    wp = SeaState(period=5.0).peak_frequency
    speed = float(9.81 / wp / 0.514444)  # kn: the phase speed g/w of the peak (eq 13: 0)
    surf["vessel"]["speed_kn"] = round(speed, 2)
    assert abs(encounter_frequency(wp, round(speed, 2) * 0.514444, 0.0)) < 0.05
    with pytest.raises(ConfigError, match="peak_frequency_rad_s"):
        make_autopilot("smc", validate(merge(fixed, surf)), model)
    assert make_autopilot("smc", validate(merge(cfg, surf)), model).wave_filter \
        .peak_frequency == pytest.approx((0.3 * 2.0) ** 0.5)
    with pytest.raises(ConfigError, match="wave_filter.peak_frequency"):
        validate(merge(default_config(), {"wave_filter": {"peak_frequency": "auto"}}))
    with pytest.raises(ConfigError, match="online_max_rad_s"):
        make_autopilot("smc", validate(merge(cfg, {"wave_filter": {"online_max_rad_s": 0.5}})),
                       model)
    from coursekeeper.autopilots.scheduled_wave_filter import ScheduledWaveFilter
    assert isinstance(ap.continuous, ScheduledWaveFilter)  # the simulator's twin


def test_filtered_law_on_the_truth_plant():
    """The sway-yaw-roll truth model in the paper's sea (VERES RAO loads, seed 1):
    through the filter ASMC+NDO moves its rudder far less, the heading stays inside a
    few-degree off-heading alarm, and the rudder never passes its 35 deg limit (40 s at
    20 ms steps: the filtered law runs in the Python loop)."""
    from coursekeeper.apps.scenario import build_scenario
    from coursekeeper.engine.truth_loop import simulate_truth

    def run(filtered):
        cfg = validate(merge(default_config(), {"simulation": {"plant": "4dof"},
                                                "wave_filter": {"enabled": filtered}}))
        sc = build_scenario(cfg)
        ap = make_autopilot("asmc_ndo", cfg, sc.plant)
        assert isinstance(ap, WaveFilteredAutopilot) == filtered
        res = simulate_truth(sc.truth, ap, loads=sc.truth_loads, actuator=sc.actuator,
                             duration=40.0, dt=0.02, output_dt=0.1)
        keep = res.t >= 15.0
        e, d = res.signals["heading_error"][keep], res.signals["delta"][keep]
        return np.sqrt(np.mean(e**2)), np.max(abs(e)), np.sqrt(np.mean(d**2)), \
            np.max(abs(res.signals["delta"]))
    plain, filtered = run(False), run(True)
    assert filtered[2] < 0.3 * plain[2]
    assert filtered[0] < 1.5 * DEG and filtered[1] < 3.0 * DEG
    assert filtered[3] <= 35 * DEG + 1e-12 and plain[3] <= 35 * DEG + 1e-12


def test_nmea_autopilot_with_online_peak_frequency(model, paper_load):
    """The NMEA autopilot builds its filter through the configuration: with
    peak_frequency = "online" the estimate leaves its sea-state start in real time, stays
    in its range, and the filtered law still moves the rudder far less."""
    cfg = validate(merge(default_config(), {"wave_filter": {
        "enabled": True, "peak_frequency": "online", "online_time_constant_s": 30.0}}))

    def run(config):
        law = make_autopilot("smc", config, model)
        ship = NmeaShip(HeldRudderShip(model, paper_load, dt=0.05), heading_noise=0.1 * DEG,
                        rate_noise=2 * DEG / 60, rng=4)
        out = run_lockstep(NmeaAutopilot(law, setpoint=0.0), ship, rate=10.0, duration=150.0)
        keep = out["t"] > 30
        return law, np.sqrt(np.mean(out["rudder"][keep] ** 2))

    law, rudder = run(cfg)
    est = law.wave_filter.frequency_estimator
    assert abs(law.wave_filter.peak_frequency / est.initial - 1) > 0.05
    assert est.minimum <= law.wave_filter.peak_frequency <= est.maximum
    assert rudder < 0.3 * run(validate(default_config()))[1]
