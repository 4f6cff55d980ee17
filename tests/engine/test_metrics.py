"""Metrics are properties of the run, not of its sampling; undefined ones say why.

Every simulator computes the metrics at every integration step, so a run stored
every 0.01, 0.1 or 1 s has the same metrics; sampled metrics of the same run do
change with the output interval (the bug these tests guard against).
"""

import json

import numpy as np
import pytest

from coursekeeper.apps.bench import make_loads
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.autopilots.pid import PIDAutopilot
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot, SlidingModeAutopilot
from coursekeeper.engine.batch import simulate_batch
from coursekeeper.engine.metrics import (
    STEP_METRICS,
    UNDEFINED_REASONS,
    MetricStream,
    compute_metrics,
    document_metrics,
    step_response_metrics,
)
from coursekeeper.engine.simulate import simulate
from coursekeeper.engine.truth_loop import simulate_truth
from coursekeeper.numerics import jit as _jit
from coursekeeper.ship.truth import FourDofVessel
from coursekeeper.ship.vessel import NAVAL_VESSEL
from coursekeeper.waves.rao_loads import rao_wave_loads
from coursekeeper.waves.wave_load import WaveLoad

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180
HAS_NUMBA = _jit.numba_available()
OUTPUT_DTS = (0.01, 0.1, 1.0)
CHANGE = 10 * DEG

CONTROLLERS = {
    "smc": SlidingModeAutopilot,
    "asmc": AdaptiveSlidingModeAutopilot,
    "asmc_ndo": AsmcNdoAutopilot,
    "pid": lambda design: PIDAutopilot.tuned(design),
}


def make(name, kernel=True):
    """A controller; ``kernel=False`` hides its batch kernel (the Python RK4 loop)."""
    ap = CONTROLLERS[name](MODEL)
    if not kernel:
        ap.__class__ = type(f"NoKernel{type(ap).__name__}", (type(ap),), {"kernel_kind": None})
    return ap


@pytest.fixture(scope="module")
def load():
    arrays = make_loads(1, components=60, seed=3)
    return WaveLoad(*(a[0] for a in arrays))


@pytest.fixture(scope="module")
def rao_loads(rao_loads_of):
    return rao_loads_of(2)


def assert_same_metrics(runs, step=CHANGE, rel=1e-9):
    """The metrics (with the step metrics) of ``runs`` all equal those of the first."""
    ref = runs[0].metrics(step_change=step)
    for res in runs[1:]:
        got = res.metrics(step_change=step)
        assert set(got) == set(ref)
        for name in ref:
            assert got[name] == pytest.approx(ref[name], rel=rel, abs=1e-300, nan_ok=True), name
    return ref


def assert_sampling_would_differ(coarse, ref):
    """Guard: metrics of the 1 s samples of the same run differ (the test can fail)."""
    sampled = compute_metrics(coarse.t, coarse.signals, coarse.max_angle)
    assert any(sampled[k] != pytest.approx(ref[k], rel=1e-6) for k in sampled)


def runs_1dof(name, load, kernel, duration):
    return [simulate(MODEL, make(name, kernel), load=load, duration=duration, dt=0.01,
                     output_dt=odt, setpoint=CHANGE) for odt in OUTPUT_DTS]


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_engine_metrics_do_not_depend_on_output_dt(name, load):
    runs = runs_1dof(name, load, kernel=True, duration=60.0)
    ref = assert_same_metrics(runs)
    assert_sampling_would_differ(runs[-1], ref)
    # the definitions: at output_dt = dt the run metrics are the metrics of its samples
    fine = runs[0]
    post = compute_metrics(fine.t, fine.signals, fine.max_angle, step_change=CHANGE)
    for key, value in post.items():
        assert ref[key] == pytest.approx(value, rel=1e-9, abs=1e-300, nan_ok=True), key


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_python_loop_metrics_do_not_depend_on_output_dt(name, load):
    """Autopilots without a kernel: the Python RK4 loop streams the same metrics."""
    runs = runs_1dof(name, load, kernel=False, duration=8.0)
    assert runs[0].info["autopilot"].startswith("NoKernel")
    ref = assert_same_metrics(runs)
    assert_sampling_would_differ(runs[-1], ref)
    engine = simulate(MODEL, make(name), load=load, duration=8.0, output_dt=1.0,
                      setpoint=CHANGE).metrics(step_change=CHANGE)
    assert set(engine) == set(ref)
    for key in ref:  # same physics, compiled against numpy: equal to rounding
        assert engine[key] == pytest.approx(ref[key], rel=1e-9, abs=1e-12, nan_ok=True), key


def test_solve_ivp_metrics_come_from_its_dense_output_at_every_step(load):
    runs = [simulate(MODEL, make("asmc_ndo"), load=load, duration=20.0, dt=0.01,
                     output_dt=odt, setpoint=CHANGE, integrator="solve_ivp")
            for odt in (0.01, 1.0)]
    ref = assert_same_metrics(runs)
    rk4 = simulate(MODEL, make("asmc_ndo"), load=load, duration=20.0, dt=0.01, output_dt=1.0,
                   setpoint=CHANGE).metrics(step_change=CHANGE)
    for key in ("yaw_cost", "rudder_cost", "rudder_travel_deg", "delta_max_deg",
                "ndo_error_fraction", "settling_time_s"):
        assert ref[key] == pytest.approx(rk4[key], rel=1e-4), key


@pytest.mark.parametrize("name", list(CONTROLLERS))
@pytest.mark.parametrize("engine", [
    pytest.param("numba", marks=pytest.mark.numba),
    "numpy"])
def test_truth_model_metrics_do_not_depend_on_output_dt(name, engine, rao_loads):
    duration = 30.0 if engine == "numba" else 4.0
    runs = [simulate_truth(FourDofVessel(), make(name), loads=rao_loads, duration=duration,
                           dt=0.01, output_dt=odt, setpoint=CHANGE, engine=engine)
            for odt in OUTPUT_DTS]
    assert runs[0].info["engine"] == engine
    ref = assert_same_metrics(runs)
    assert_sampling_would_differ(runs[-1], ref)
    fine = runs[0]
    post = compute_metrics(fine.t, fine.signals, fine.max_angle, step_change=CHANGE)
    for key, value in post.items():
        assert ref[key] == pytest.approx(value, rel=1e-9, abs=1e-300, nan_ok=True), key


def test_single_run_at_any_output_dt_equals_its_batch_ship(load):
    aps = [make("asmc_ndo"), AsmcNdoAutopilot(MODEL, eta0=3.0)]
    res = simulate_batch(MODEL, aps, loads=[load, load], duration=30.0, setpoints=[0.0, CHANGE])
    for i, sp in enumerate([0.0, CHANGE]):
        for odt in (0.01, 1.0):
            single = simulate(MODEL, aps[i], load=load, duration=30.0, output_dt=odt,
                              setpoint=sp)
            want = res.ship_metrics(i)
            got = single.metrics()
            assert set(got) == set(want)
            for key in want:
                assert got[key] == pytest.approx(want[key], rel=1e-12, abs=1e-300), key


def test_step_metrics_resolve_the_integration_step_not_the_output_interval(load):
    res = simulate(MODEL, make("asmc_ndo"), load=load, duration=60.0, dt=0.01, output_dt=1.0,
                   setpoint=CHANGE)
    assert res.heading_trace.shape == (6001,)
    m = res.metrics(step_change=CHANGE)
    # the 10 % and 90 % crossings are found to the step: times are multiples of dt, and
    # the rise time is not a whole number of output intervals
    rise_steps = m["rise_time_s"] / 0.01
    assert rise_steps == pytest.approx(round(rise_steps), abs=1e-6)
    assert m["rise_time_s"] % 1.0 != pytest.approx(0.0, abs=1e-6)
    # ... and they are where the heading trace crosses the levels
    trace = res.heading_trace
    progress = (trace - trace[0]) / CHANGE
    t10 = np.flatnonzero(progress >= 0.1)[0] * 0.01
    t90 = np.flatnonzero(progress >= 0.9)[0] * 0.01
    assert m["rise_time_s"] == pytest.approx(t90 - t10, abs=1e-9)
    # a 1 s sampling of the same heading would have said something else
    coarse = step_response_metrics(res.t, res.psi, res.psi[0], res.psi[0] + CHANGE)
    assert coarse["rise_time_s"] != pytest.approx(m["rise_time_s"], abs=1e-3)


def test_heading_trace_only_for_a_heading_change(load):
    keep = simulate(MODEL, make("smc"), load=load, duration=5.0, output_dt=1.0)
    assert keep.heading_trace is None
    with pytest.raises(ValueError, match="heading_trace"):
        keep.metrics(step_change=CHANGE)
    asked = simulate(MODEL, make("smc"), load=load, duration=5.0, output_dt=1.0,
                     heading_trace=True)
    assert asked.heading_trace.shape == (501,)
    # samples every step are the trace: a batch ship at output_dt = dt has step metrics
    res = simulate_batch(MODEL, make("smc"), loads=load, duration=30.0, setpoints=CHANGE,
                         output="timeseries")
    single = simulate(MODEL, make("smc"), load=load, duration=30.0, setpoint=CHANGE)
    want = single.metrics(step_change=CHANGE)
    assert np.isfinite(want["settling_time_s"])
    assert res.ship(0).metrics(step_change=CHANGE) == want


def test_metric_stream_in_chunks_equals_the_whole():
    rng = np.random.default_rng(0)
    e, delta = rng.normal(0, 0.1, 1001), np.clip(rng.normal(0, 0.3, 1001), -0.5, 0.5)
    d, d_hat = rng.normal(0, 1e5, 1001), rng.normal(0, 1e5, 1001)
    whole = MetricStream(0.5, 0.01, with_ndo=True)
    whole.add(e, delta, d, d_hat)
    parts = MetricStream(0.5, 0.01, with_ndo=True)
    for lo, hi in ((0, 1), (1, 400), (400, 1001)):
        parts.add(e[lo:hi], delta[lo:hi], d[lo:hi], d_hat[lo:hi])
    t = np.arange(1001) * 0.01
    post = compute_metrics(t, {"heading_error": e, "delta": delta, "d": d, "d_hat": d_hat}, 0.5)
    for key, value in post.items():
        assert whole.metrics()[key] == pytest.approx(value, rel=1e-12), key
        assert parts.metrics()[key] == pytest.approx(value, rel=1e-12), key
    assert post["saturated_fraction"] > 0.05  # the clip puts samples on the stops


def test_ndo_error_in_calm_water_is_undefined_with_its_reason():
    res = simulate(MODEL, make("asmc_ndo"), duration=10.0, setpoint=CHANGE)  # no waves
    m = res.metrics()
    assert np.isnan(m["ndo_error_fraction"])
    doc = document_metrics(m)
    assert doc["ndo_error_fraction"] is None
    assert doc["undefined"] == {"ndo_error_fraction": UNDEFINED_REASONS["ndo_error_fraction"]}
    assert all(isinstance(doc[k], float) for k in m if k != "ndo_error_fraction")
    assert document_metrics(doc) == doc  # idempotent
    json.dumps(doc, allow_nan=False)
    assert "undefined" not in document_metrics({"yaw_cost": 1.0})


def test_a_change_that_never_settles_has_no_settling_or_rise_time(load):
    # 3 s is too short to turn 30 deg: never at 90 %, never in the band
    res = simulate(MODEL, make("asmc"), load=load, duration=3.0, setpoint=30 * DEG)
    m = res.metrics(step_change=30 * DEG)
    assert np.isnan(m["rise_time_s"]) and np.isnan(m["settling_time_s"])
    doc = document_metrics(m)
    assert doc["rise_time_s"] is None and doc["settling_time_s"] is None
    assert set(doc["undefined"]) == {"rise_time_s", "settling_time_s"}
    assert doc["overshoot_pct"] == 0.0
    assert set(STEP_METRICS) <= set(doc)


def _scenario(sea=None, **simulation):
    from coursekeeper.apps.config import default_config, merge
    from coursekeeper.apps.scenario import build_scenario

    return build_scenario(merge(default_config(), {"sea": sea or {},
                                                   "simulation": {"duration_s": 20.0,
                                                                  **simulation}}))


def test_metrics_document_states_what_was_run():
    from coursekeeper.apps.paper import metrics_document
    from coursekeeper.apps.scenario_runs import controller_metrics, run_scenario

    # 4dof: the truth model runs in the RAO loads, whatever sea.disturbance says
    sc = _scenario(plant="4dof", controllers=["asmc_ndo"], output_dt_s=1.0)
    results = run_scenario(sc)
    doc = metrics_document(sc, controller_metrics(results), [])
    assert doc["simulation"] == {"plant": "4dof", "integrator": "rk4", "dt_s": 0.01,
                                 "output_dt_s": 1.0, "duration_s": 20.0,
                                 "metrics_sampling": "every integration step (dt_s)"}
    assert doc["sea"]["disturbance"] == "rao"
    assert doc["sea"]["disturbance_configured"] == sc.config["sea"]["disturbance"]
    yaw = rao_wave_loads(sc.components, sc.sea.heading, sc.vessel.speed)["yaw"]
    assert doc["sea"]["yaw_moment_rms_n_m"] == pytest.approx(np.sqrt(yaw.variance), rel=1e-12)
    sc1 = _scenario({"disturbance": "strip"}, controllers=["smc"], integrator="solve_ivp")
    strip_rms = np.sqrt(sc1.load.variance)
    assert abs(doc["sea"]["yaw_moment_rms_n_m"] / strip_rms - 1.0) > 0.2  # not the strip one
    # the RMS recorded is that of the moment the run applied (sampled every 1 s here)
    applied = results["asmc_ndo"].d
    assert np.sqrt(np.mean(applied**2)) == pytest.approx(doc["sea"]["yaw_moment_rms_n_m"],
                                                         rel=0.5)
    # 1dof: the configured source (here strip theory) and its load
    doc1 = metrics_document(sc1, {}, [])
    assert doc1["simulation"]["plant"] == "1dof"
    assert doc1["simulation"]["integrator"] == "solve_ivp"
    assert doc1["sea"]["disturbance"] == "strip"
    assert doc1["sea"]["yaw_moment_rms_n_m"] == pytest.approx(strip_rms, rel=1e-12)


def test_metrics_document_carries_null_with_reason_in_calm_water():
    from coursekeeper.apps.config import default_config, merge
    from coursekeeper.apps.paper import metrics_document
    from coursekeeper.apps.scenario import build_scenario
    from coursekeeper.apps.scenario_runs import controller_metrics, run_scenario

    sc = build_scenario(merge(default_config(), {
        "sea": {"hs_m": 0.0}, "simulation": {"duration_s": 10.0,
                                             "controllers": ["asmc", "asmc_ndo"]}}))
    metrics = controller_metrics(run_scenario(sc))
    # a NaN added afterwards (as the simulate command adds step metrics) becomes null too
    metrics["asmc"]["settling_time_s"] = float("nan")
    doc = metrics_document(sc, metrics, [])
    text = json.dumps(doc, allow_nan=False)  # valid JSON: no NaN anywhere
    ndo = json.loads(text)["controllers"]["asmc_ndo"]
    assert ndo["ndo_error_fraction"] is None
    assert ndo["undefined"]["ndo_error_fraction"] == "no wave yaw moment (mean |d| = 0)"
    assert isinstance(ndo["yaw_cost"], float)
    asmc = doc["controllers"]["asmc"]
    assert asmc["settling_time_s"] is None and "settling_time_s" in asmc["undefined"]
    assert "ndo_error_fraction" not in asmc


def test_claims_with_a_run_that_never_settles():
    from coursekeeper.apps.claims import evaluate_claims

    ok = {"yaw_cost": 1.0, "rudder_cost": 1.0, "ndo_error_fraction": None}
    claims = evaluate_claims({"asmc": ok, "asmc_ndo": ok},
                             {"smc": None, "asmc": 30.0, "asmc_ndo": 12.5})
    assert [c["claim"] for c in claims][-1].startswith("ASMC+NDO converges")
    assert not any("estimation error" in c["claim"] for c in claims)  # undefined: no claim
    conv = claims[-1]
    assert conv["ours"] == "asmc_ndo" and conv["holds"]
    assert conv["settling_time_s"]["smc"] is None and set(conv["undefined"]) == {"smc"}
    json.dumps(claims, allow_nan=False)
    none = evaluate_claims({}, {"asmc": None, "asmc_ndo": None})[-1]
    assert none["ours"] == "none settled" and not none["holds"]


def test_auto_source_is_the_rao_for_the_naval_vessel_and_strip_for_an_own_ship():
    from coursekeeper.apps.config import default_config, disturbance_source, merge, validate

    naval = validate(default_config())
    assert naval["sea"]["disturbance"] == "auto"
    assert disturbance_source(naval) == "rao"  # the paper's regime, 1-DOF
    four = validate(merge(default_config(), {"simulation": {"plant": "4dof"}}))
    assert disturbance_source(four) == "rao"  # and the truth model
    for own in ({"lpp_m": 60.0}, {"name": "my_ship", "lpp_m": 60.0}, {"N_rr": -1e8}):
        cfg = validate(merge(default_config(), {"vessel": own}))
        assert disturbance_source(cfg) == "strip", own
    explicit = validate(merge(default_config(), {"sea": {"disturbance": "bem"}}))
    assert disturbance_source(explicit) == "bem"
    # the scenario runs what disturbance_source says: the RAO yaw moment by default
    sc = _scenario(controllers=["smc"])
    yaw = rao_wave_loads(sc.components, sc.sea.heading, sc.vessel.speed)["yaw"]
    assert np.sqrt(sc.load.variance) == pytest.approx(np.sqrt(yaw.variance), rel=1e-12)


def test_a_diverged_run_says_so():
    from coursekeeper.engine.metrics import DIVERGED, document_metrics

    doc = document_metrics({"yaw_cost": float("nan"), "rudder_cost": 1.0,
                            "ndo_error_fraction": float("nan")})
    assert doc["yaw_cost"] is None and doc["undefined"]["ndo_error_fraction"] == DIVERGED
    calm = document_metrics({"yaw_cost": 0.1, "ndo_error_fraction": float("nan")})
    assert "no wave yaw moment" in calm["undefined"]["ndo_error_fraction"]
