"""What RL users meet (issue 23): pickling, staggered episodes, the drawn rudder, vector
rendering through ``gymnasium.make_vec``, checked actions and episode lengths."""

import copy
import pickle

import gymnasium
import numpy as np
import pytest

from coursekeeper.gym_env import (
    ENV_ID,
    CourseKeepingEnv,
    CourseKeepingVectorEnv,
    make_sb3_vec_env,
    top_view,
)
from coursekeeper.gym_env.render import RENDER_SIZE


def _roundtrip(obj):
    return pickle.loads(pickle.dumps(obj))


@pytest.mark.parametrize("settings", [{}, {"plant": "4dof"}, {"follow_heading": True},
                                      {"engine": "numpy"}],
                         ids=["1dof", "4dof", "turning", "numpy"])
def test_a_reset_env_pickles_and_goes_on_as_the_original(settings):
    """A live env (its compiled stepper inside) survives pickle and deepcopy: the copy
    steps on with the same numbers as the original."""
    env = CourseKeepingEnv(episode_s=20.0, **settings)
    env.reset(seed=3)
    for _ in range(3):
        env.step(np.array([0.3]))
    original = _roundtrip(env)
    copied = copy.deepcopy(env)
    for _ in range(4):
        a = np.array([-0.4])
        o1, r1, *_ = original.step(a)
        o2, r2, *_ = copied.step(a)
        o3, r3, *_ = env.step(a)
        np.testing.assert_array_equal(o1, o3)
        np.testing.assert_array_equal(o2, o3)
        assert r1 == r2 == r3


def test_a_wrapped_env_from_make_pickles():
    env = gymnasium.make(ENV_ID, episode_s=10.0)
    env.reset(seed=1)
    twin = _roundtrip(env)
    a = np.array([0.2], dtype=np.float32)
    np.testing.assert_array_equal(twin.step(a)[0], env.step(a)[0])


@pytest.mark.parametrize("settings", [{}, {"plant": "4dof"}, {"heading_noise": 1e-3}],
                         ids=["compiled", "4dof", "python"])
def test_the_vector_env_pickles_mid_episode_and_goes_on_as_the_original(settings):
    venv = CourseKeepingVectorEnv(3, episode_s=2.0, **settings)
    venv.reset(seed=5)
    for _ in range(3):
        venv.step(np.full((3, 1), 0.5))
    twin = _roundtrip(venv)
    for _ in range(6):  # through an autoreset
        a = np.full((3, 1), -0.25)
        o1, r1, _, t1, _ = twin.step(a)
        o2, r2, _, t2, _ = venv.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(t1, t2)


def test_the_sb3_adapter_pickles():
    venv = make_sb3_vec_env(2, episode_s=2.0)
    venv.reset()
    twin = _roundtrip(venv)
    assert type(twin) is type(venv)
    a = np.full((2, 1), 0.1)
    np.testing.assert_array_equal(twin.step(a)[0], venv.step(a)[0])


def test_async_vector_env_hands_out_the_ship():
    """``AsyncVectorEnv.get_attr("ship")`` pickles the ship back from the workers (it
    killed them before)."""
    envs = gymnasium.make_vec(ENV_ID, num_envs=2, vectorization_mode="async",
                              episode_s=5.0)
    try:
        envs.reset(seed=2)
        ships = envs.get_attr("ship")
        assert len(ships) == 2 and ships[0].t == 0.0
        envs.step(np.zeros((2, 1), dtype=np.float32))  # the workers are still alive
    finally:
        envs.close()


def test_staggered_episodes_end_spread_over_an_episode_and_are_seeded():
    n, steps = 16, 20
    venv = CourseKeepingVectorEnv(n, episode_s=steps * 0.5, stagger=True)
    plain = CourseKeepingVectorEnv(n, episode_s=steps * 0.5)
    venv.reset(seed=7)
    plain.reset(seed=7)
    ends = np.zeros(n, dtype=int)
    for k in range(steps):
        *_, truncated, _ = venv.step(np.zeros((n, 1)))
        ends[truncated & (ends == 0)] = k + 1
        *_, plain_truncated, _ = plain.step(np.zeros((n, 1)))
    assert plain_truncated.all()  # lockstep: all end together at the episode length
    assert ends.min() >= 1 and ends.max() <= steps
    assert len(set(ends.tolist())) >= n // 2  # spread, not together
    again = CourseKeepingVectorEnv(n, episode_s=steps * 0.5, stagger=True)
    again.reset(seed=7)
    np.testing.assert_array_equal(again._steps, steps - ends)  # the same ages for one seed
    # the ships' seas and starts are those of the unstaggered env: only the ages differ
    a, _ = CourseKeepingVectorEnv(n, episode_s=10.0, stagger=True).reset(seed=3)
    b, _ = CourseKeepingVectorEnv(n, episode_s=10.0).reset(seed=3)
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="stagger"):
        CourseKeepingVectorEnv(2, stagger="yes")


def _red_columns(image):
    red = (image[..., 0] == 230) & (image[..., 1] == 50) & (image[..., 2] == 40)
    return np.nonzero(red)[1]


def test_a_positive_rudder_is_drawn_with_its_trailing_edge_to_port():
    """Positive rudder turns the bow to port in the dynamics (a3 < 0): the blade's
    trailing edge is to port, i.e. left of the stern on a ship heading north."""
    centre = RENDER_SIZE / 2.0
    port = _red_columns(top_view(0.0, 0.0, np.deg2rad(35.0)))
    starboard = _red_columns(top_view(0.0, 0.0, np.deg2rad(-35.0)))
    assert port.min() < centre - 5 and port.max() <= centre + 2
    assert starboard.max() > centre + 5 and starboard.min() >= centre - 2
    # and the dynamics agree: a positive rudder turns the bow to port (psi decreasing)
    env = CourseKeepingEnv(sea=None, episode_s=30.0)
    env.reset(seed=0, options={"psi0": 0.0})
    for _ in range(20):
        env.step(np.array([1.0]))
    assert env.ship.psi < -np.deg2rad(1.0)


@pytest.mark.parametrize("mode", ["rgb_array", "ansi"])
def test_make_vec_with_the_vector_entry_point_renders(mode):
    envs = gymnasium.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point",
                              render_mode=mode, episode_s=5.0)
    assert envs.render() is None  # before reset
    envs.reset(seed=1)
    frames = envs.render()
    assert isinstance(frames, tuple) and len(frames) == 3
    if mode == "rgb_array":
        assert frames[0].shape == (RENDER_SIZE, RENDER_SIZE, 3) and frames[0].dtype == np.uint8
        single = CourseKeepingEnv(render_mode="rgb_array", episode_s=5.0)
        single.reset(seed=2)  # environment 1 is the single env seeded 1 + 1
        np.testing.assert_array_equal(frames[1], single.render())
    else:
        single = CourseKeepingEnv(render_mode="ansi", episode_s=5.0)
        single.reset(seed=3)
        assert frames[2] == single.render()
    with pytest.raises(ValueError, match="render_mode"):
        CourseKeepingVectorEnv(2, render_mode="human")


def test_make_vec_passes_the_autoreset_mode_as_a_keyword():
    envs = gymnasium.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point",
                              autoreset_mode="same_step", episode_s=5.0)
    assert envs.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.SAME_STEP


@pytest.mark.parametrize("action", ["0.5", True, np.array([True]), np.full((1, 1), 0.2),
                                    np.zeros(2), [[0.1]], None, np.array([np.inf])])
def test_single_env_actions_other_than_one_number_are_refused(action):
    env = CourseKeepingEnv(episode_s=5.0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be one finite number"):
        env.step(action)


def test_single_env_takes_a_scalar_or_a_shape_1_action():
    env = CourseKeepingEnv(episode_s=5.0)
    env.reset(seed=0)
    env.step(0.5)
    env.step(np.array([0.5], dtype=np.float32))
    env.step(np.array(1))


@pytest.mark.parametrize("kwargs, match", [
    ({"episode_s": 0.2}, "episode_s must be a whole number"),  # shorter than a step
    ({"episode_s": 5.2}, "episode_s must be a whole number"),  # 10.4 steps
    ({"control_dt": "0.5"}, "control_dt must be a number"),
    ({"dt": "0.05"}, "dt must be a number"),
])
def test_episode_lengths_and_text_settings_get_one_line(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CourseKeepingEnv(**kwargs)
    with pytest.raises(ValueError, match=match):
        CourseKeepingVectorEnv(2, **kwargs)


def test_the_sb3_class_survives_pickling(monkeypatch):
    """With stable-baselines3 installed, :func:`make_sb3_vec_env` makes its class at run
    time (a subclass of SB3's ``VecEnv``), which pickle cannot find by name: the adapter
    pickles by state and is rebuilt of that class. SB3 (and torch) are not test
    dependencies, so a stand-in module gives the base class here; the real SB3 path was
    run with SB3 installed (PPO learning, pickling: see the issue's note)."""
    import sys
    import types

    from coursekeeper.gym_env import sb3

    class VecEnv:  # the stand-in of SB3's base class
        pass

    vec_env = types.ModuleType("stable_baselines3.common.vec_env")
    vec_env.VecEnv = VecEnv
    for name, module in [("stable_baselines3", types.ModuleType("stable_baselines3")),
                         ("stable_baselines3.common", types.ModuleType("x")),
                         ("stable_baselines3.common.vec_env", vec_env)]:
        monkeypatch.setitem(sys.modules, name, module)
    monkeypatch.setattr(sb3, "_SB3_CLASSES", {})
    venv = make_sb3_vec_env(2, episode_s=2.0)
    assert isinstance(venv, VecEnv)
    venv.reset()
    twin = _roundtrip(venv)
    assert type(twin) is type(venv) and isinstance(twin, VecEnv)
    a = np.full((2, 1), 0.1)
    np.testing.assert_array_equal(twin.step(a)[0], venv.step(a)[0])
