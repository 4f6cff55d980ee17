"""A law as a policy of the Gym environment (AutopilotPolicy), and a user's plant in it."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from coursekeeper.autopilots.pid import PIDAutopilot  # noqa: E402
from coursekeeper.gym_env import AutopilotPolicy, CourseKeepingEnv  # noqa: E402
from coursekeeper.ship.vessel import NAVAL_VESSEL  # noqa: E402

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180
EXAMPLES = Path(__file__).parent.parent / "examples"


def load_example(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def heading_rms(env, policy, seed=5):
    """RMS heading error, deg, of one episode from zero error in the paper's sea."""
    obs, _ = env.reset(seed=seed, options={"psi0": 0.0})
    if policy is not None:
        policy.reset()
    errors, done = [], False
    while not done:
        action = np.zeros(1, np.float32) if policy is None else policy(obs)
        assert env.action_space.contains(action)
        obs, _, terminated, truncated, info = env.step(action)
        errors.append(info["psi"] - info["psi_d"])
        done = terminated or truncated
    return float(np.sqrt(np.mean(np.square(errors))) / DEG)


@pytest.mark.parametrize("observation", ["raw", "scaled"])
def test_pid_as_a_policy_keeps_the_heading(observation):
    env = CourseKeepingEnv(episode_s=200.0, observation=observation)
    pid = heading_rms(env, AutopilotPolicy(PIDAutopilot.tuned(MODEL), env))
    idle = heading_rms(env, None)  # rudder amidships: the waves turn the ship away
    assert pid < 0.6 < idle  # the paper's sea: about 0.4 deg under PID


def test_the_custom_lqr_as_a_policy_keeps_the_heading():
    lqr = load_example("custom_autopilot").LqrAutopilot(MODEL)
    env = CourseKeepingEnv(episode_s=200.0)
    assert heading_rms(env, AutopilotPolicy(lqr, env)) < 0.6


def test_the_policy_maps_units_and_clips():
    env = CourseKeepingEnv(episode_s=10.0)
    policy = AutopilotPolicy(PIDAutopilot(kp=2.0, ki=0.0, kd=0.0, design=MODEL), env)
    # 5 deg of heading error: -kp e rad of rudder... as a fraction of the 35 deg limit
    cmd = PIDAutopilot(kp=2.0, ki=0.0, kd=0.0, design=MODEL).step(0.0, 5 * DEG, 0.0, 0.0)
    np.testing.assert_allclose(policy(np.array([5 * DEG, 0.0, 0.0])),
                               [cmd / (35 * DEG)], rtol=1e-6)
    assert policy(np.array([90 * DEG, 0.0, 0.0]))[0] in (-1.0, 1.0)  # clipped


def test_a_batch_of_observations_is_refused_in_one_line():
    """One law keeps one ship's memory: a vector env's (n, 3) batch is not one observation."""
    from coursekeeper.validation import InputError

    env = CourseKeepingEnv(episode_s=10.0)
    policy = AutopilotPolicy(PIDAutopilot(kp=2.0, ki=0.0, kd=0.0, design=MODEL), env)
    with pytest.raises(InputError, match="one AutopilotPolicy per environment"):
        policy.predict(np.zeros((2, 3)))
    assert policy(np.zeros((1, 3))).shape == (1,)  # one observation with a batch axis of 1
