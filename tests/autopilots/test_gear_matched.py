"""The autopilots on a real steering gear: the settings rule, the limit-cycle detector and
the closed loop over gear rates from the SOLAS minimum to 20 deg/s."""

import math
from dataclasses import replace

import numpy as np
import pytest

from coursekeeper.apps.config import default_config
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.autopilots import registry
from coursekeeper.autopilots.gear_matched import (
    DEFAULT_CANCELLATION_RATE,
    FEEDFORWARD_RATE_MARGIN,
    GEAR_HEADING_DAMPING,
    GEAR_RATE_PER_BANDWIDTH,
    cancellation_rate,
    feedforward_share,
    gear_bandwidth,
    gear_matched_settings,
    rate_feedback_gain,
)
from coursekeeper.engine.metrics import limit_cycle
from coursekeeper.engine.simulate import simulate
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.steering import SteeringModel
from coursekeeper.ship.vessel import NAVAL_VESSEL
from coursekeeper.validation import InputError

SOLAS_RATE_DEG_S = 65.0 / 28.0  # SOLAS II-1/29: 35 deg one side to 30 deg the other in 28 s
RATES_DEG_S = (SOLAS_RATE_DEG_S, 5.0, 10.0, 20.0)
LAWS = ("smc", "asmc", "asmc_ndo", "pid")
SHIP = NAVAL_VESSEL.steering_model()
LEVEL = 1.01  # "level with PID": within 1 %, less than the three-seed interval of the tables


def gear(rate_deg_s, lag=None):
    return RudderActuator(max_rate=math.radians(rate_deg_s), time_constant=lag)


def test_gear_bandwidth_closed_forms():
    assert gear_bandwidth(RudderActuator()) == math.inf
    assert gear_bandwidth(gear(5.0)) == pytest.approx(math.radians(5.0) / GEAR_RATE_PER_BANDWIDTH)
    assert gear_bandwidth(gear(5.0)) == pytest.approx(1.0 / 6.0)  # 5 deg/s over 30 per 1/s
    # a slow lag bounds it too: a twelfth of the gear's corner 1/T
    assert gear_bandwidth(gear(100.0, lag=2.0)) == pytest.approx(1.0 / 24.0)
    assert gear_bandwidth(RudderActuator(time_constant=0.5)) == pytest.approx(1.0 / 6.0)
    with pytest.raises(InputError, match="actuator must be a RudderActuator"):
        gear_bandwidth("fast")


@pytest.mark.parametrize("rate", RATES_DEG_S)
def test_matched_gains_within_the_gear_budget(rate):
    """Balance condition: k + eta / phi <= Lambda_gear for the largest gain each law can
    reach, k the share of module eq 3; the observer kept fast, and the share of eq 46's
    cancellation what the gear follows (module eq 1)."""
    budget = gear_bandwidth(gear(rate))
    for name, top in (("smc", "eta"), ("asmc", "eta_max"), ("asmc_ndo", "eta_max")):
        s = gear_matched_settings(name, {}, gear(rate), design=SHIP)
        full = {**registry.defaults(name), **s}
        assert full["k"] == min(0.1, rate_feedback_gain(SHIP, budget))  # the paper's, or lowered
        assert full["k"] > SHIP.a1  # a stable surface, h2 = k - a1 > 0
        assert full["k"] + full[top] / full["phi"] <= budget * (1 + 1e-12)
        assert full["phi"] >= registry.defaults(name)["phi"]  # only ever widened
        registry.make(name, SHIP, **s)  # settings the law takes
    s = gear_matched_settings("asmc_ndo", {}, gear(rate), design=SHIP)
    assert "a" not in s  # the observer stays fast: its estimate must not lag the waves
    assert s["c"] == pytest.approx(math.radians(rate) / (3.0 * DEFAULT_CANCELLATION_RATE))
    assert 0.0 < s["c"] < 1.0


def test_rate_feedback_gain_places_the_heading_poles():
    """Module eq 3: inside the layer the heading loop's poles are -(k - a1) and
    -(Lambda - k); their sum is the budget's, their damping ratio GEAR_HEADING_DAMPING;
    critical damping would be the stiffest split (the largest product for that sum)."""
    for rate in RATES_DEG_S:
        budget = gear_bandwidth(gear(rate))
        k = rate_feedback_gain(SHIP, budget)
        slow, fast = sorted((budget - k, k - SHIP.a1))  # lambda and h2 / h1
        assert budget - k == pytest.approx(slow)  # the slower pole on the boundary layer
        assert slow + fast == pytest.approx(budget - SHIP.a1, rel=1e-12)
        zeta = (slow + fast) / (2.0 * math.sqrt(slow * fast))
        assert zeta == pytest.approx(GEAR_HEADING_DAMPING, rel=1e-12)
        # the stiffness is a fixed share of the largest the budget allows, 1 / zeta^2
        best = ((budget - SHIP.a1) / 2.0) ** 2
        assert slow * fast == pytest.approx(best / GEAR_HEADING_DAMPING**2, rel=1e-12)
    # the SOLAS gear takes back part of the hull's yaw damping (k < 0), still k > a1
    assert SHIP.a1 < rate_feedback_gain(SHIP, gear_bandwidth(gear(SOLAS_RATE_DEG_S))) < 0.0
    # the surface of the closed loop: the matched law's linear part has these poles
    budget = gear_bandwidth(gear(5.0))
    law = registry.make("smc", SHIP, **gear_matched_settings("smc", {}, gear(5.0),
                                                             design=SHIP))
    poles = np.sort(np.roots([1.0, law.eta / law.phi + law.surface.h2 / law.surface.h1,
                              law.eta / law.phi * law.surface.h2 / law.surface.h1]).real)
    k = rate_feedback_gain(SHIP, budget)
    np.testing.assert_allclose(poles, np.sort([-(k - SHIP.a1), -(budget - k)]), rtol=1e-9)
    unstable = SteeringModel(a1=0.2, a2=0.0, a3=SHIP.a3, a4=SHIP.a4)
    with pytest.raises(InputError, match="too slow for this ship"):
        rate_feedback_gain(unstable, 0.1)
    with pytest.raises(InputError, match="design must be a SteeringModel"):
        rate_feedback_gain("ship", 0.1)


def test_cancellation_rate_and_share_closed_forms():
    """Module eqs 1-2: one component's rate through the observer, shares of the gear."""
    from coursekeeper.ship.vessel import NAVAL_VESSEL
    from coursekeeper.waves.wave_load import WaveLoad

    design = NAVAL_VESSEL.steering_model()
    w, amp, a = 1.1, 1.0e6, 30.0
    one = WaveLoad(np.array([w]), np.array([0.6 * amp]), np.array([0.8 * amp]), np.zeros(1))
    expected = abs(design.a4 / design.a3) * amp * w * a / math.sqrt(2.0 * (w * w + a * a))
    assert cancellation_rate(design, one, a) == pytest.approx(expected, rel=1e-12)
    # two components add in power; a slow observer filters the estimate's rate
    two = WaveLoad(np.array([w, 2 * w]), np.array([amp, amp]), np.zeros(2), np.zeros(2))
    assert cancellation_rate(design, two, 1e9) == pytest.approx(
        abs(design.a4 / design.a3) * amp * w * math.sqrt(5.0 / 2.0), rel=1e-6)
    assert cancellation_rate(design, one, 0.1) < 0.1 * cancellation_rate(design, one, 30.0)
    rate = math.radians(20.0)
    assert feedforward_share(gear(5.0), rate) == pytest.approx(5.0 / (3.0 * 20.0))
    assert FEEDFORWARD_RATE_MARGIN == 3.0
    assert feedforward_share(gear(100.0), rate) == 1.0  # a gear that follows it all
    assert feedforward_share(RudderActuator(time_constant=0.5), rate) == 1.0  # no rate limit
    s = gear_matched_settings("asmc_ndo", {}, gear(5.0), design=design, load=one)
    assert s["c"] == pytest.approx(math.radians(5.0) / (3.0 * expected))
    k5 = rate_feedback_gain(design, 1.0 / 6.0)
    assert gear_matched_settings("asmc_ndo", {"c": 0.01}, gear(5.0), design=design) == {
        "c": 0.01, "k": pytest.approx(k5),
        "phi": pytest.approx(10.0 / (1.0 / 6.0 - k5))}  # kept (eta_max 10 deg/s^2)
    for bad, match in (((design, "sea", a), "load"), (("ship", one, a), "design"),
                       ((design, one, -1.0), "a")):
        with pytest.raises(InputError, match=match):
            cancellation_rate(*bad)
    with pytest.raises(InputError, match="rate"):
        feedforward_share(gear(5.0), -1.0)
    with pytest.raises(InputError, match="c must lie"):
        registry.make("asmc_ndo", design, c=1.5)


def test_cancellation_rate_against_the_observer_in_the_time_domain():
    """Eq 2 of the module (spectral) against the observer of eqs 41-42 run on the paper's
    sea (time domain, open loop): the RMS of d/dt of -(a4/a3) d_hat over 600 s."""
    from coursekeeper.autopilots.ndo import NonlinearDisturbanceObserver

    config = default_config()
    config["simulation"]["controllers"] = ["asmc_ndo"]
    sc = build_scenario(config)
    observer = NonlinearDisturbanceObserver(sc.plant, a=30.0)
    res = simulate(sc.plant, observer, load=sc.load, actuator=sc.actuator, duration=600.0,
                   dt=sc.dt)
    ff = -(sc.plant.a4 / sc.plant.a3) * res.d_hat
    late = res.t[1:] > 20.0
    measured = np.sqrt(np.mean((np.diff(ff) / np.diff(res.t))[late] ** 2))
    spectral = cancellation_rate(sc.plant, sc.load, 30.0)
    # the default assumed without a design sea is this sea's (the paper's, CG table)
    assert spectral == pytest.approx(DEFAULT_CANCELLATION_RATE, rel=0.01)
    assert measured == pytest.approx(spectral, rel=0.08)


def test_a_calm_design_sea_does_not_give_the_whole_cancellation():
    """Designed in calm water the whole cancellation needs no rudder rate, which would set
    c = 1: on a 5 deg/s gear in Hs 4 m that is 2.4 deg of heading RMS against ASMC's
    0.4 (the review's measurement). A calm design sea is taken as the default sea."""
    config = default_config()
    config["sea"]["hs_m"] = 0.0
    sc = build_scenario(config)
    s = gear_matched_settings("asmc_ndo", {}, gear(5.0), design=sc.plant, load=sc.load)
    assert s["c"] == pytest.approx(math.radians(5.0) / (3.0 * DEFAULT_CANCELLATION_RATE))


def test_matching_keeps_gentler_settings_and_the_ideal_rudder():
    def fit(name, settings, actuator):
        return gear_matched_settings(name, settings, actuator, design=SHIP)

    assert fit("asmc_ndo", {"phi": 2.0}, RudderActuator()) == {"phi": 2.0}
    assert fit("pid", {"bandwidth": 0.3}, gear(2.3)) == {"bandwidth": 0.3}
    wide = fit("smc", {"phi": 500.0, "eta": 2.0}, gear(20.0))
    assert wide["phi"] == 500.0 and "k" not in wide  # already gentler than the gear needs
    # the user's own gains count: a larger eta needs a wider layer, a large k is lowered
    assert (fit("smc", {"eta": 4.0}, gear(5.0))["phi"]
            == pytest.approx(2 * fit("smc", {"eta": 2.0}, gear(5.0))["phi"]))
    assert fit("asmc", {"k": 1.0}, gear(20.0))["k"] == pytest.approx(
        rate_feedback_gain(SHIP, gear_bandwidth(gear(20.0))))


def test_matching_refuses_what_it_cannot_fit():
    with pytest.raises(InputError, match="asmc.switching"):
        gear_matched_settings("asmc", {"switching": "sign"}, gear(5.0), design=SHIP)
    assert gear_matched_settings("asmc", {"switching": "sign"}, RudderActuator(),
                                 design=SHIP) == {
        "switching": "sign"}  # the ideal rudder: the paper's sgn law as it is
    with pytest.raises(InputError, match="too slow"):
        gear_matched_settings("smc", {}, RudderActuator(max_rate=1e-12), design=SHIP)


def test_limit_cycle_detector_on_known_signals():
    t = np.arange(0.0, 600.0, 0.1)
    limit, rate = math.radians(35.0), math.radians(20.0)
    hard_over = 2.0 * limit * np.sign(np.sin(2 * np.pi * t / 6.0))  # 6 s period, beyond stops
    assert limit_cycle(t, hard_over, limit)
    rng = np.random.default_rng(3)
    assert not limit_cycle(t, math.radians(3.0) * rng.standard_normal(t.size), limit)
    # swings that die out before the final window are no limit cycle
    assert not limit_cycle(t, hard_over * (t < 250.0), limit)
    # two swings only: a course change to one side and back
    assert not limit_cycle(t, limit * ((t > 100) & (t < 200)) - limit * (t > 500), limit)
    # a large forced response, followed by an ideal rudder: swings, but never on a limit
    forced = 0.9 * limit * np.sin(2 * np.pi * t / 9.0)
    assert not limit_cycle(t, forced, limit, delta=forced, max_rate=rate)
    # a +-15 deg triangle at the gear's rate limit: the rate limiter's cycle
    period = 3.0  # s: slope 4 A / period = rate for A = rate period / 4 = 15 deg
    tri = rate * period / 4 * (2 / np.pi) * np.arcsin(np.sin(2 * np.pi * t / period))
    assert math.radians(13.0) < tri.max() <= math.radians(15.0)
    assert limit_cycle(t, 3.0 * tri, limit, delta=tri, max_rate=rate)
    assert not limit_cycle(t, 3.0 * tri, limit)  # on an ideal gear the same order is no cycle
    assert limit_cycle(t, np.where(t > 500, np.nan, 0.0), limit)  # diverged
    for bad, match in (({"level": 1.5}, "level"), ({"window": -5.0}, "window"),
                       ({"min_swings": 0}, "min_swings"), ({"busy": 0.0}, "busy")):
        with pytest.raises(InputError, match=match):
            limit_cycle(t, hard_over, limit, **bad)


def _cycle(res, sc):
    a = sc.actuator
    return limit_cycle(res.t, res.delta_cmd, a.max_angle, delta=res.delta, max_rate=a.max_rate)


def _runs(rate=None, matched=True, controllers=LAWS, duration=600.0, lag=None, plant="1dof"):
    config = default_config()
    config["actuator"]["max_rate_deg_s"] = rate
    config["actuator"]["time_constant_s"] = lag
    config["simulation"]["plant"] = plant
    config["actuator"]["match_autopilots"] = matched
    config["simulation"]["controllers"] = list(controllers)
    sc = build_scenario(config)
    from coursekeeper.apps.scenario_runs import run_scenario

    return run_scenario(replace(sc, duration=duration)), sc


@pytest.fixture(scope="module")
def ideal():
    return {k: v.metrics()["psi_rms_deg"] for k, v in _runs()[0].items()}


GEARS = [(r, None) for r in RATES_DEG_S] + [(None, 0.5), (5.0, 1.0)]  # (deg/s, s)


@pytest.mark.parametrize(("rate", "lag"), GEARS)
def test_every_law_steers_on_every_gear(rate, lag, ideal):
    """No limit cycle; heading RMS within 1.5x of the ideal-rudder run, or level with PID,
    which leaves the first-order waves alone (within 1 %: on the slowest gears every law
    sits on the floor of the first-order heading the gear cannot follow, docs/steering_gear.md);
    orders within limits; the adaptive gain inside its projection bounds."""
    runs, sc = _runs(rate, lag=lag)
    limit = sc.actuator.max_angle
    pid = runs["pid"].metrics()["psi_rms_deg"]
    for name, res in runs.items():
        assert not _cycle(res, sc), (name, rate)
        rms = res.metrics()["psi_rms_deg"]
        assert rms <= max(1.5 * ideal[name], LEVEL * pid), (name, rate, rms, pid)
        assert np.all(np.abs(res.delta) <= limit * (1 + 1e-12))
        assert np.all(np.isfinite(res.delta_cmd))
        if name in ("asmc", "asmc_ndo"):
            b = sc.autopilots[name].bounds
            assert np.all((res.eta_hat >= b.low - 1e-12) & (res.eta_hat <= b.high + 1e-12))
    if rate is not None:  # the gear's own rate is never exceeded by the rudder it turns
        rate_seen = np.abs(np.diff(runs["asmc_ndo"].delta)) / np.diff(runs["asmc_ndo"].t)
        assert rate_seen.max() <= math.radians(rate) * (1 + 1e-6)
    # the NDO better than ASMC on the same sea (seed 1): its in-phase share c of the wave
    # moment lowers the heading response by about c (by at least c / 2 here; measured
    # 2.5 % at c = 0.026 on the SOLAS gear, 16 % at c = 0.23 on 20 deg/s; the old slow
    # observer was within 0.3 % of ASMC either side); a gear lag T turns the share by
    # atan(w_e T) at w_e = 1.1 rad/s, leaving its in-phase part c cos(atan(w_e T)); a lag
    # alone (c = 1) leaves |1 - exp(-j atan(w T))|: 0.5 at w_e, more above (measured 0.71)
    c = sc.autopilots["asmc_ndo"].c
    in_phase = c / math.hypot(1.0, 1.1 * (lag or 0.0))
    ndo, asmc = (runs[n].metrics()["psi_rms_deg"] for n in ("asmc_ndo", "asmc"))
    assert 0.0 < c <= 1.0
    bound = 1.0 - 0.5 * in_phase if rate is not None else 0.8
    assert ndo <= bound * asmc, (rate, lag, c, ndo, asmc)


def test_the_paper_laws_limit_cycle_on_a_real_gear():
    """What the matching is for: the paper's settings on a 20 deg/s gear swing hard over;
    on the ideal rudder the same laws, answering the same waves, are in no limit cycle."""
    runs, sc = _runs(20.0, matched=False, controllers=("asmc", "asmc_ndo"))
    for name, res in runs.items():
        assert _cycle(res, sc), name
        assert res.metrics()["psi_rms_deg"] > 1.0
    ideal, sc = _runs(None, controllers=("smc", "asmc", "asmc_ndo"))
    for name, res in ideal.items():
        assert not _cycle(res, sc), name


def test_the_ndo_against_a_steady_moment_on_a_slow_gear():
    """A steady yaw moment (wind, current) in waves on a 5 deg/s gear: the fast observer
    estimates it whole, and eq 46 cancels its share c, so the standing heading error left
    to the wide boundary layer is (1 - c) times ASMC's (equilibrium of eq 46 with r = 0:
    ``eta tanh(s / phi) = h1 (1 - c) a4 M``, linear inside the layer) - below ASMC, but
    only by c (the price of one observer state: module docstring)."""
    from coursekeeper.waves.wave_load import WaveLoad

    config = default_config()
    config["actuator"]["max_rate_deg_s"] = 5.0
    config["simulation"]["controllers"] = ["asmc", "asmc_ndo"]
    sc = build_scenario(config)
    L = sc.load
    steady = 2e5  # N m, a beam wind's yaw moment on a ship of this size
    load = WaveLoad(np.r_[L.omega_e, 0.0], np.r_[L.cos_amp, steady], np.r_[L.sin_amp, 0.0],
                    np.r_[L.phase, 0.0])
    mean, rms = {}, {}
    for name, ap in sc.autopilots.items():
        res = simulate(sc.plant, ap, load=load, actuator=sc.actuator, duration=600.0, dt=sc.dt)
        late = res.t > 300.0
        mean[name] = float(np.mean(res.psi[late]))
        rms[name] = float(np.sqrt(np.mean(np.rad2deg(res.psi[late]) ** 2)))
        assert not _cycle(res, sc)
    c = sc.autopilots["asmc_ndo"].c
    assert abs(mean["asmc"]) > math.radians(2.0)  # the wide layer's standing error
    assert mean["asmc_ndo"] / mean["asmc"] == pytest.approx(1.0 - c, abs=0.01), (mean, c)
    assert rms["asmc_ndo"] < rms["asmc"]


def test_matching_keeps_the_whole_cancellation_behind_a_wave_filter():
    s = gear_matched_settings("asmc_ndo", {}, gear(5.0), wave_filtered=True, design=SHIP)
    assert "a" not in s and "c" not in s and s["phi"] == pytest.approx(gear_matched_settings(
        "asmc_ndo", {}, gear(5.0), design=SHIP)["phi"])


def _filtered_runs(rate):
    """The wave-filtered laws (Python loop: 300 s at 0.02 s) and unfiltered PID on a gear."""
    config = default_config()
    config["actuator"]["max_rate_deg_s"] = rate
    config["simulation"]["controllers"] = list(LAWS)
    config["simulation"]["dt_s"] = 0.02
    pid_alone = build_scenario(config).autopilots["pid"]
    config["wave_filter"]["enabled"] = True
    sc = build_scenario(config)
    run = {name: simulate(sc.plant, ap, load=sc.load, actuator=sc.actuator, duration=300.0,
                          dt=sc.dt) for name, ap in [("pid_alone", pid_alone),
                                                     *sc.autopilots.items()]}
    return run, sc


@pytest.fixture(scope="module")
def filtered_ideal():
    run, _ = _filtered_runs(None)
    return {name: res.metrics()["psi_rms_deg"] for name, res in run.items()}


@pytest.mark.slow
@pytest.mark.parametrize("rate", (SOLAS_RATE_DEG_S, 20.0))
def test_wave_filtered_laws_steer_on_the_slowest_and_fastest_gear(rate, filtered_ideal):
    """The wave-filtered laws on both ends of the gear range: no limit cycle, heading RMS
    within 1.5x of the same filtered law's on the ideal rudder or no worse than unfiltered
    PID's on the same gear."""
    run, sc = _filtered_runs(rate)
    reference = run.pop("pid_alone").metrics()["psi_rms_deg"]
    for name, res in run.items():
        assert type(sc.autopilots[name]).__name__ == "WaveFilteredAutopilot"
        assert not _cycle(res, sc), (name, rate)
        rms = res.metrics()["psi_rms_deg"]
        assert rms <= max(1.5 * filtered_ideal[name], reference), (name, rate, rms)
    if rate >= 5.0:  # behind the filter the observer keeps its gain, and earns its place
        ndo, asmc = (run[n].metrics()["psi_rms_deg"] for n in ("asmc_ndo", "asmc"))
        assert ndo < 0.98 * asmc, (ndo, asmc)


def test_paper_command_rows_on_the_solas_gear():
    """The paper command's real-gear rows: every law on the SOLAS-minimum gear, as set
    (ASMC+NDO in a limit cycle) and fitted (none), in Table 1 and the report."""
    from coursekeeper.apps.paper_outputs import table1_rows
    from coursekeeper.apps.real_gear import PAPER_GEAR_RATE_DEG_S, real_gear_lines, real_gear_runs

    assert PAPER_GEAR_RATE_DEG_S == pytest.approx(SOLAS_RATE_DEG_S, abs=0.005)
    config = default_config()
    config["simulation"]["duration_s"] = 400.0
    config["sea"]["rao_reference"] = "tabulated"  # the paper command's reading of the table
    gear_doc = real_gear_runs(config)
    assert gear_doc["max_rate_deg_s"] == PAPER_GEAR_RATE_DEG_S
    assert gear_doc["paper_settings"]["asmc_ndo"]["limit_cycle"]
    assert not any(m["limit_cycle"] for m in gear_doc["fitted"].values())
    pid = gear_doc["fitted"]["pid"]["psi_rms_deg"]
    assert all(m["psi_rms_deg"] <= pid for m in gear_doc["fitted"].values())
    rows = table1_rows({"controllers": {}, "readings": {}, "real_gear": gear_doc})
    assert [r["gear"] for r in rows] == ["paper_settings"] * 4 + ["fitted"] * 4
    assert rows[-2]["label"] == "ASMC+NDO, 2.32 deg/s gear, fitted to it"
    text = "\n".join(real_gear_lines({"real_gear": gear_doc}))
    assert "| asmc_ndo |" in text and "yes" in text


def test_command_line_gear_options(tmp_path, capsys):
    """--gear-rate and --gear-lag set the gear of a run (and fit its laws); bad values exit
    2 with one line naming the option, and leave nothing behind."""
    import tomllib

    from coursekeeper.apps.cli import main

    out = tmp_path / "run"
    assert main(["simulate", "--gear-rate", "5", "--gear-lag", "0.3", "--controllers",
                 "asmc_ndo", "--duration", "60", "--out", str(out), "--quiet"]) in (0, None)
    config = tomllib.loads((out / "config.toml").read_text())
    assert config["actuator"]["max_rate_deg_s"] == 5.0
    assert config["actuator"]["time_constant_s"] == 0.3
    assert config["actuator"]["match_autopilots"] is True
    bad = {"simulate": ["simulate", "--gear-rate", "-1", "--out", str(tmp_path / "bad")],
           "autopilot": ["autopilot", "--gear-rate", "-1", "--send", "127.0.0.1:9"]}
    for argv in bad.values():
        capsys.readouterr()
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--gear-rate" in err[0] and "-1" in err[0]
    assert not (tmp_path / "bad").exists()


def test_fitted_laws_on_the_truth_model():
    """On the surge-sway-roll-yaw truth plant (laws designed on eq 9), on a 5 deg/s gear and
    on the SOLAS minimum: no limit cycle and every law level with PID or below it. The
    first split of the gear's budget (``k = Lambda_gear / 2``) left the sliding laws 9-14 %
    above PID on the SOLAS gear (its heading loop too soft for the truth's slowly varying
    yaw moments); module eq 3 of gear_matched brings them to it (docs/steering_gear.md)."""
    for rate in (5.0, SOLAS_RATE_DEG_S):
        runs, sc = _runs(rate, plant="4dof", duration=400.0)
        pid = runs["pid"].metrics()["psi_rms_deg"]
        for name, res in runs.items():
            assert not _cycle(res, sc), (name, rate)
            assert res.metrics()["psi_rms_deg"] <= LEVEL * pid, (name, rate)
        assert (runs["asmc_ndo"].metrics()["psi_rms_deg"]
                < runs["asmc"].metrics()["psi_rms_deg"]), rate


def test_paper_refuses_loads_that_follow_the_heading(tmp_path, capsys):
    """The paper's seed study runs fixed-angle loads: a following-load paper run would mix
    the two, so it is refused in one line, with nothing written."""
    from coursekeeper.apps.cli import main

    config = tmp_path / "c.toml"
    config.write_text("[sea]\nfollow_heading = true\n")
    assert main(["paper", "--config", str(config), "--out", str(tmp_path / "p"),
                 "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "follow_heading" in err[0]
    assert not (tmp_path / "p").exists()


def test_a_gear_too_slow_to_steer_with_is_refused(tmp_path, capsys):
    from coursekeeper.apps.cli import main

    assert main(["simulate", "--gear-rate", "1e-310", "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--gear-rate" in err[0] and "0.1" in err[0]
