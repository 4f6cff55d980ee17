"""The Stable-Baselines3 adapter of the vector environment, and SB3 on the registered id.

The adapter's contract is tested without SB3 against single environments (what SB3's
DummyVecEnv would run); with SB3 installed, also against DummyVecEnv itself and PPO.
"""

import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from coursekeeper.gym_env import (  # noqa: E402
    ENV_ID,
    CourseKeepingEnv,
    CourseKeepingVectorEnv,
    SB3VecEnv,
    make_sb3_vec_env,
)

SETTINGS = {"episode_s": 3.0, "heading_noise": 1e-3, "rate_noise": 1e-4}  # 6 steps


def reference_run(n, seed, actions, **settings):
    """What SB3's DummyVecEnv does with single environments: step, and on done keep the
    terminal observation and reset (continuing the environment's generator)."""
    envs = [CourseKeepingEnv(**settings) for _ in range(n)]
    first = np.array([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])
    out = []
    for a in actions:
        obs, rew, done, term = [], [], [], []
        for i, e in enumerate(envs):
            o, r, terminated, truncated, _ = e.step(a[i])
            term.append(o if terminated or truncated else None)
            if terminated or truncated:
                o, _ = e.reset()
            obs.append(o)
            rew.append(r)
            done.append(terminated or truncated)
        out.append((np.array(obs), np.array(rew), np.array(done), term))
    return first, out


def actions_of(n, steps, seed=0):
    return np.random.default_rng(seed).uniform(-1.5, 1.5, size=(steps, n, 1)).astype(np.float32)


def test_adapter_follows_single_envs_through_episode_boundaries():
    n, steps = 3, 14  # episodes of 6 steps: done at steps 6 and 12
    actions = actions_of(n, steps)
    venv = SB3VecEnv(n, **SETTINGS)
    venv.seed(20)
    obs = venv.reset()
    first, want = reference_run(n, 20, actions, **SETTINGS)
    np.testing.assert_array_equal(obs, first)
    for k, (a, (w_obs, w_rew, w_done, w_term)) in enumerate(zip(actions, want, strict=True)):
        obs, rewards, dones, infos = venv.step(a)
        assert rewards.dtype == np.float32 and dones.dtype == bool and len(infos) == n
        np.testing.assert_array_equal(dones, w_done)
        assert dones.all() == (k in (5, 11)) and dones.any() == (k in (5, 11))
        np.testing.assert_allclose(rewards, w_rew, rtol=1e-6)
        np.testing.assert_allclose(obs, w_obs, rtol=1e-9, atol=1e-12)  # new episode's first
        for i, info in enumerate(infos):
            if w_done[i]:
                assert info["TimeLimit.truncated"] is True
                np.testing.assert_allclose(info["terminal_observation"], w_term[i],
                                           rtol=1e-9, atol=1e-12)
                assert not np.allclose(info["terminal_observation"], obs[i])
            else:
                assert "terminal_observation" not in info and not info["TimeLimit.truncated"]


def test_terminal_observation_is_the_episodes_last_observation():
    """Step by step, the observation before a done is the one before the terminal one,
    and the terminal observation is what the episode's last step observed."""
    venv = SB3VecEnv(2, episode_s=2.0)  # 4 steps
    venv.seed(3)
    venv.reset()
    single = CourseKeepingEnv(episode_s=2.0)
    single.reset(seed=4)  # environment 1
    a = np.full((2, 1), 0.3, dtype=np.float32)
    for k in range(4):
        obs, _, dones, infos = venv.step(a)
        last, *_ = single.step(a[1])
        assert dones.all() == (k == 3)
    np.testing.assert_array_equal(infos[1]["terminal_observation"], last)


def test_adapter_is_deterministic_by_seed_and_reset_continues_the_generators():
    def run(seed, resets=1):
        venv = SB3VecEnv(4, **SETTINGS)
        venv.seed(seed)
        out = [venv.reset()]
        for _ in range(resets - 1):
            out.append(venv.reset())  # no new seed: the next episodes
        for a in actions_of(4, 8, seed=1):
            out.append(venv.step(a)[0])
        return np.array(out)

    np.testing.assert_array_equal(run(5), run(5))
    assert not np.allclose(run(5), run(6))
    two = run(5, resets=2)
    assert not np.allclose(two[0], two[1])  # a reset without a seed draws new episodes
    np.testing.assert_array_equal(two, run(5, resets=2))


def test_adapter_api_attributes_methods_and_images():
    venv = SB3VecEnv(3, episode_s=5.0, observation="scaled")
    assert venv.get_attr("max_steps") == [10, 10, 10] and venv.get_attr("dt", indices=1) == [0.05]
    assert venv.env_is_wrapped(gymnasium.Wrapper) == [False] * 3
    assert venv.env_method("render", indices=[0, 2]) == [None, None]
    venv.set_attr("rudder_weight", 0.5)
    assert venv.venv.env.rudder_weight == 0.5
    with pytest.raises(ValueError, match="indices"):
        venv.set_attr("rudder_weight", 0.2, indices=[1])
    with pytest.raises(RuntimeError, match="step_async"):
        venv.step_wait()
    assert venv.get_images() == [None] * 3
    venv.set_options({"psi0": 0.1})
    obs = venv.reset()
    np.testing.assert_allclose(obs[:, 0], np.rad2deg(0.1))  # scaled: degrees of error
    images = venv.get_images()
    assert len(images) == 3 and images[0].shape == (128, 128, 3)
    venv.set_options([{"psi0": 0.1}, {}, {}])
    with pytest.raises(ValueError, match="options"):
        venv.reset()
    venv.close()


def test_same_step_vector_env_reports_the_final_observation():
    n = 2
    venv = gymnasium.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                              autoreset_mode="same_step", **SETTINGS)
    assert venv.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.SAME_STEP
    venv.reset(seed=0)
    first, want = reference_run(n, 0, actions_of(n, 7), **SETTINGS)
    for k, a in enumerate(actions_of(n, 7)):
        obs, rewards, terminated, truncated, infos = venv.step(a)
        assert truncated.all() == (k == 5) and rewards.all()  # no zero-reward step
        np.testing.assert_allclose(obs, want[k][0], rtol=1e-9, atol=1e-12)
        if k == 5:
            assert infos["_final_obs"].all()
            np.testing.assert_allclose(infos["final_obs"], np.array(want[k][3]), rtol=1e-9)
            assert infos["final_info"]["psi"].shape == (n,)
        else:
            assert "final_obs" not in infos
    with pytest.raises(ValueError, match="autoreset_mode"):
        CourseKeepingVectorEnv(2, autoreset_mode="never")


def test_make_sb3_vec_env_without_sb3_is_the_duck_typed_adapter(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import fails
    monkeypatch.setitem(sys.modules, "stable_baselines3.common.vec_env", None)
    venv = make_sb3_vec_env(2, episode_s=5.0)
    assert type(venv) is SB3VecEnv and venv.reset().shape == (2, 3)


def test_sb3_make_vec_env_path_without_sb3():
    """What SB3's make_vec_env does with an id, step by step: gymnasium.make with
    render_mode="rgb_array", the action space seeded, reset with a seed, rendering."""
    env = gymnasium.make(ENV_ID, render_mode="rgb_array", episode_s=2.0)
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs) and env.render().shape == (128, 128, 3)
    for _ in range(4):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
    assert truncated and not terminated and env.render().dtype == np.uint8
    obs, _ = env.reset()  # SB3 resets without a seed after the first episode
    assert env.observation_space.contains(obs)


# --- with Stable-Baselines3, when installed ------------------------------------------------
def test_sb3_make_vec_env_check_env_and_dummy_vec_env_equivalence():
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gymnasium.make(ENV_ID, episode_s=5.0))
        users = make_vec_env(ENV_ID, n_envs=2, seed=0, env_kwargs={"episode_s": 5.0})
        assert users.reset().shape == (2, 3) and users.render_mode == "rgb_array"
        assert users.render().ndim == 3  # SB3 tiles the rgb_array frames
    n, actions = 3, actions_of(3, 13)
    ours = make_sb3_vec_env(n, **SETTINGS)
    theirs = DummyVecEnv([lambda: CourseKeepingEnv(**SETTINGS) for _ in range(n)])
    assert isinstance(ours, VecEnv) and isinstance(ours, SB3VecEnv)
    for venv in (ours, theirs):
        venv.seed(11)
    np.testing.assert_array_equal(ours.reset(), theirs.reset())
    for a in actions:
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = theirs.step(a)
        np.testing.assert_allclose(o1, o2, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(r1, r2, rtol=1e-6)
        np.testing.assert_array_equal(d1, d2)
        for x, y in zip(i1, i2, strict=True):
            assert x["TimeLimit.truncated"] == y["TimeLimit.truncated"]
            if "terminal_observation" in y:
                np.testing.assert_allclose(x["terminal_observation"], y["terminal_observation"],
                                           rtol=1e-9, atol=1e-12)
    assert sb3.__version__


def test_sb3_ppo_trains_on_the_adapter():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    venv = VecMonitor(make_sb3_vec_env(4, episode_s=10.0, observation="scaled"))
    model = PPO("MlpPolicy", venv, n_steps=20, batch_size=40, n_epochs=1, seed=0, device="cpu")
    model.learn(240)  # three episodes of each ship
    assert len(model.ep_info_buffer) == 12
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (4, 1)
