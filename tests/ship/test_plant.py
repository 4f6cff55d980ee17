"""The plant door: the example's first-order Nomoto ship against its closed form and
against eq 9 with ``a2 = 0`` run by the built-in engine (the same ship two ways)."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from coursekeeper.autopilots.base import Autopilot
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.autopilots.pid import PIDAutopilot
from coursekeeper.engine.batch import simulate_batch
from coursekeeper.engine.simulate import simulate
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.steering import SteeringModel
from coursekeeper.ship.vessel import NAVAL_VESSEL
from coursekeeper.validation import InputError

EXAMPLE = Path(__file__).parents[2] / "examples" / "custom_plant.py"
MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180


@pytest.fixture(scope="module")
def ex():
    spec = importlib.util.spec_from_file_location("custom_plant", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


class HeldRudder(Autopilot):
    """A constant rudder order, rad (no state): the open-loop step input."""

    def __init__(self, delta):
        self.delta = delta

    def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        return self.delta + 0.0 * r


def test_nomoto_step_response_is_the_exact_exponential(ex):
    ship = ex.NomotoShip(ex.NomotoParams(T=8.0, K=-0.05, inertia=1e8))
    delta = 5 * DEG
    res = simulate(ship, HeldRudder(delta), duration=60.0, dt=0.05, output_dt=0.5)
    t, (T, K) = res.t, (8.0, -0.05)
    r_exact = K * delta * (1.0 - np.exp(-t / T))
    psi_exact = K * delta * (t - T * (1.0 - np.exp(-t / T)))
    np.testing.assert_allclose(res.r, r_exact, rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(res.psi, psi_exact, rtol=1e-7, atol=1e-12)
    assert res.r[-1] == pytest.approx(K * delta, rel=1e-3)  # 7.5 T: at the steady turn


@pytest.mark.parametrize("law", [PIDAutopilot.tuned(MODEL), AsmcNdoAutopilot(MODEL)],
                         ids=["pid", "asmc_ndo"])
def test_nomoto_equals_eq9_without_quadratic_damping(ex, law, paper_load):
    linear = SteeringModel(MODEL.a1, 0.0, MODEL.a3, MODEL.a4)
    ship = ex.NomotoShip.from_steering(linear)
    actuator = RudderActuator(max_rate=np.deg2rad(5.0), time_constant=1.0)
    kw = dict(loads=paper_load, actuator=actuator, duration=60.0, dt=0.02,
              setpoints=[0.0, 10 * DEG], output="timeseries")
    engine = simulate_batch(linear, law, **kw)  # the compiled (or numpy) engine
    door = simulate_batch(ship, law, **kw)  # the generic path
    assert engine.info["engine"] != "generic" and door.info["engine"] == "generic"
    for name in ("psi", "r", "delta"):
        np.testing.assert_allclose(door.signals[name], engine.signals[name], rtol=1e-8,
                                   atol=1e-12, err_msg=name)
    for i in range(2):
        for name, value in engine.ship_metrics(i).items():
            assert door.ship_metrics(i)[name] == pytest.approx(value, rel=1e-8, abs=1e-12)
    # and eq 9 with its quadratic damping is another ship: the check can tell them apart
    other = simulate_batch(MODEL, law, **kw)
    assert not np.allclose(other.signals["r"], door.signals["r"], rtol=1e-4)


def test_nomoto_params_are_validated(ex):
    with pytest.raises(InputError, match="nomoto.T"):
        ex.NomotoParams(T=-1.0, K=-0.1, inertia=1.0)
    with pytest.raises(InputError, match="nomoto.K"):
        ex.NomotoParams(T=1.0, K=0.0, inertia=1.0)


def test_a_registered_plant_runs_in_a_campaign(ex):
    from coursekeeper.apps.campaign import plan_runs, run_chunk, validate_campaign
    from coursekeeper.ship.plant import register_plant, unregister_plant

    register_plant("nomoto_t", ex.NomotoShip.from_steering)
    try:
        campaign = validate_campaign({"campaign": {"duration_s": 30.0, "dt_s": 0.05},
                                      "grid": {"controller": ["pid"], "plant": ["nomoto_t"],
                                               "seed": [1]}})
        runs = plan_runs(campaign)
        row = run_chunk(campaign, runs)[0]
        from coursekeeper.apps.campaign import _build_run

        _, scenario, law = _build_run(campaign, runs[0])
        ref = simulate(ex.NomotoShip.from_steering(scenario.plant), law, load=scenario.load,
                       actuator=scenario.actuator, duration=30.0, dt=0.05,
                       psi0=scenario.psi0, setpoint=scenario.setpoint).metrics()
        assert row["plant"] == "nomoto_t"
        assert row["psi_rms_deg"] == pytest.approx(ref["psi_rms_deg"], rel=1e-12)
        # loads that follow the heading are refused up front, not run at a fixed angle
        from coursekeeper.apps.config import ConfigError

        with pytest.raises(ConfigError, match="sea.follow_heading must be false"):
            validate_campaign({"campaign": {"duration_s": 30.0, "dt_s": 0.05},
                               "grid": {"controller": ["pid"], "plant": ["nomoto_t"],
                                        "seed": [1], "sea.follow_heading": [True]}})
    finally:
        unregister_plant("nomoto_t")
    from coursekeeper.apps.config import ConfigError

    with pytest.raises(ConfigError, match="grid.plant"):
        validate_campaign({"grid": {"plant": ["nomoto_t"]}})


def test_the_env_steers_a_user_plant(ex):
    pytest.importorskip("gymnasium")
    from coursekeeper.gym_env import AutopilotPolicy, CourseKeepingEnv, CourseKeepingVectorEnv

    ship = ex.NomotoShip.from_steering(SteeringModel(MODEL.a1, 0.0, MODEL.a3, MODEL.a4))
    env = CourseKeepingEnv(plant=ship, sea=None, episode_s=20.0)
    env.reset(seed=1, options={"psi0": 0.0})
    for _ in range(20):  # a held 5 deg order in calm water: the Nomoto step response
        env.step(np.array([5.0 / 35.0], dtype=np.float32))
    T, K = ship.params.T, ship.params.K
    assert env.ship.r == pytest.approx(K * 5 * DEG * (1 - np.exp(-10.0 / T)), rel=1e-6)
    policy = AutopilotPolicy(PIDAutopilot.tuned(MODEL), env)
    obs, _ = env.reset(seed=2)
    for _ in range(40):
        obs, *_ = env.step(policy(obs))
    assert abs(obs[0]) < 2 * DEG  # from up to 10 deg off, back on course in 20 s
    with pytest.raises(InputError, match="vector environment"):
        CourseKeepingVectorEnv(2, plant=ship)
