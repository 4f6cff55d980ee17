"""The Gymnasium environment: API conformance, determinism, and its physics."""

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

gymnasium = pytest.importorskip("gymnasium")

from coursekeeper.gym_env import ENV_ID, CourseKeepingEnv  # noqa: E402
from coursekeeper.ship.actuator import RudderActuator  # noqa: E402
from coursekeeper.ship.steering import yaw_acceleration  # noqa: E402
from coursekeeper.ship.vessel import NAVAL_VESSEL  # noqa: E402

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180


def test_passes_the_gymnasium_checker_and_is_registered():
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning either
        check_env(gymnasium.make(ENV_ID, episode_s=5.0).unwrapped)
    env = gymnasium.make(ENV_ID, episode_s=5.0)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)


def test_same_seed_same_episode_other_seed_other_sea():
    def episode(seed):
        env = CourseKeepingEnv(episode_s=20.0)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for k in range(40):
            obs, *_ = env.step(np.array([np.sin(0.3 * k)], dtype=np.float32))
            out.append(obs)
        return np.array(out)

    np.testing.assert_array_equal(episode(5), episode(5))
    assert not np.allclose(episode(5), episode(6))


def constant_rudder_reference(delta, psi0, t_end, load=None):
    """Eq 9 under a constant rudder by an adaptive integrator (an independent method)."""
    def rhs(t, y):
        d = 0.0 if load is None else load(t)
        return [yaw_acceleration(y[0], delta, d, MODEL), y[0]]

    sol = solve_ivp(rhs, (0.0, t_end), [0.0, psi0], method="DOP853", rtol=1e-11, atol=1e-13)
    return sol.y[:, -1]


@pytest.mark.parametrize("waves", [False, True], ids=["calm", "waves"])
def test_held_rudder_matches_an_adaptive_integrator(waves):
    env = CourseKeepingEnv(sea=CourseKeepingEnv().sea if waves else None, episode_s=60.0)
    env.reset(seed=2, options={"psi0": 0.05})
    action = np.array([-0.4], dtype=np.float32)
    for _ in range(120):  # 60 s
        obs, *_ = env.step(action)
    delta = float(action[0]) * env.actuator.max_angle
    r_ref, psi_ref = constant_rudder_reference(delta, 0.05, 60.0, env.load if waves else None)
    assert obs[1] == pytest.approx(r_ref, rel=1e-6, abs=1e-10)
    assert env.unwrapped.ship.psi == pytest.approx(psi_ref, rel=1e-6, abs=1e-9)
    assert obs[2] == pytest.approx(delta)


def test_rudder_never_exceeds_its_limit_and_machinery_limits_the_rate():
    machinery = RudderActuator(max_rate=np.deg2rad(5.0), time_constant=0.2)
    env = CourseKeepingEnv(actuator=machinery, control_dt=0.1, episode_s=30.0)
    env.reset(seed=0)
    rudders = []
    for k in range(300):
        obs, *_ = env.step(np.array([5.0 if (k // 100) % 2 else -5.0], dtype=np.float32))
        rudders.append(obs[2])
    rudders = np.array(rudders)
    assert np.max(np.abs(rudders)) <= machinery.max_angle
    assert np.max(np.abs(np.diff(rudders))) <= np.deg2rad(5.0) * 0.1 * (1 + 1e-9)
    assert np.max(np.abs(rudders)) == pytest.approx(machinery.max_angle, rel=1e-3)


def test_reward_is_the_paper_cost_rate_and_the_episode_truncates():
    env = CourseKeepingEnv(episode_s=10.0, rudder_weight=0.3)
    env.reset(seed=1)
    total, steps, truncated = 0.0, 0, False
    while not truncated:
        obs, reward, terminated, truncated, info = env.step(np.array([0.1], dtype=np.float32))
        assert not terminated
        assert reward == pytest.approx(-(obs[0] ** 2 + 0.3 * obs[2] ** 2) * 0.5, rel=1e-12)
        total += reward
        steps += 1
    assert steps == 20 and info["t"] == pytest.approx(10.0)
    assert total < 0


def test_a_heading_autopilot_scores_better_than_doing_nothing():
    """A proportional-derivative policy on the observation beats the zero policy."""
    def run(policy):
        env = CourseKeepingEnv(episode_s=120.0)
        obs, _ = env.reset(seed=4, options={"psi0": 10 * DEG})
        total = 0.0
        for _ in range(240):
            obs, reward, *_ = env.step(np.array([policy(obs)], dtype=np.float32))
            total += reward
        return total, abs(obs[0])

    idle, idle_error = run(lambda obs: 0.0)
    pd, pd_error = run(lambda obs: 2.0 * obs[0] + 20.0 * obs[1])  # rudder to port for +error
    assert pd > idle and pd_error < 1 * DEG < idle_error


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"control_dt": 0.07}, "control_dt"),
        ({"rudder_weight": -1.0}, "rudder_weight"),
        ({"dt": float("nan")}, "dt"),
        ({"sea": "rough"}, "sea"),
        ({"render_mode": "video"}, "render_mode"),
    ],
)
def test_bad_settings_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CourseKeepingEnv(**kwargs)


def test_bad_actions_and_options_are_refused():
    env = CourseKeepingEnv(episode_s=5.0, render_mode="ansi")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1, dtype=np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan], dtype=np.float32))
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"heading": 1.0})
    with pytest.raises(ValueError, match="options.psi0"):
        env.reset(options={"psi0": float("nan")})
    assert "error=" in env.render()


def test_sensor_noise_is_seeded_and_leaves_the_reward_exact():
    env = CourseKeepingEnv(episode_s=5.0, heading_noise=0.01, rate_noise=0.001, sea=None)
    a, _ = env.reset(seed=9, options={"psi0": 0.0})
    b, _ = CourseKeepingEnv(episode_s=5.0, heading_noise=0.01, rate_noise=0.001,
                            sea=None).reset(seed=9, options={"psi0": 0.0})
    np.testing.assert_array_equal(a, b)
    assert a[0] != 0.0 and abs(a[0]) < 0.05  # noisy observation of a zero error
    obs, reward, *_ = env.step(np.zeros(1, dtype=np.float32))
    assert reward == 0.0  # calm water, no rudder, on course: the true error is zero
    with pytest.raises(ValueError, match="rate_noise"):
        CourseKeepingEnv(rate_noise=-1.0)


def test_vector_env_follows_the_single_envs_through_an_autoreset():
    """Env i of the vector env = the single env seeded s + i; NEXT_STEP autoreset."""
    from coursekeeper.gym_env import CourseKeepingVectorEnv

    n, settings = 3, {"episode_s": 3.0, "heading_noise": 1e-3, "rate_noise": 1e-4}
    venv = gymnasium.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                              **settings)
    assert isinstance(venv.unwrapped, CourseKeepingVectorEnv)
    singles = [CourseKeepingEnv(**settings) for _ in range(n)]
    obs, _ = venv.reset(seed=10)
    np.testing.assert_array_equal(obs, [e.reset(seed=10 + i)[0] for i, e in enumerate(singles)])
    rng = np.random.default_rng(0)
    for k in range(13):  # episodes of 6 steps: truncated at k = 5 and 12, autoreset at k = 6
        actions = rng.uniform(-1.5, 1.5, size=(n, 1)).astype(np.float32)
        obs, rewards, terminated, truncated, _ = venv.step(actions)
        assert not terminated.any()
        if k == 6:  # the autoreset step: first observation, no reward, action ignored
            want = [e.reset()[0] for e in singles]
            assert np.all(rewards == 0.0) and not truncated.any()
        else:
            outs = [e.step(actions[i]) for i, e in enumerate(singles)]
            want = [o[0] for o in outs]
            np.testing.assert_allclose(rewards, [o[1] for o in outs], rtol=1e-9, atol=1e-15)
            np.testing.assert_array_equal(truncated, [o[3] for o in outs])
        if k < 6:
            np.testing.assert_array_equal(obs, want)  # first episode: bit for bit
        else:  # the new sea is phase-shifted onto the fleet clock: equal to rounding
            np.testing.assert_allclose(obs, want, rtol=1e-9, atol=1e-12)
    assert venv.observation_space.shape == (n, 3) and venv.action_space.shape == (n, 1)
    with pytest.raises(ValueError, match="actions"):
        venv.step(np.zeros((n, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="num_envs"):
        CourseKeepingVectorEnv(num_envs=0)


def test_vector_env_observes_through_one_wave_filter_per_ship():
    """With a wave filter each ship of the vector env observes through its own copy (the
    settings of the one given), reset with its episode: ship i equals the single env with
    that filter seeded s + i, through an autoreset."""
    from coursekeeper.autopilots.wave_filter import WaveFilter, encounter_peak_frequency
    from coursekeeper.gym_env import CourseKeepingVectorEnv
    from coursekeeper.ship.vessel import NAVAL_VESSEL

    w0 = encounter_peak_frequency(8.0, NAVAL_VESSEL.speed, np.deg2rad(135.0))

    def wave_filter():
        return WaveFilter(NAVAL_VESSEL.steering_model(), w0, sample_time=0.5)

    n, settings = 3, {"episode_s": 3.0, "heading_noise": 1e-3, "rate_noise": 1e-4}
    venv = CourseKeepingVectorEnv(n, wave_filter=wave_filter(), **settings)
    singles = [CourseKeepingEnv(wave_filter=wave_filter(), **settings) for _ in range(n)]
    obs, _ = venv.reset(seed=4)
    np.testing.assert_array_equal(obs, [e.reset(seed=4 + i)[0] for i, e in enumerate(singles)])
    rng = np.random.default_rng(1)
    filtered = False
    for k in range(13):  # truncated at k = 5 and 12, autoreset at k = 6
        actions = rng.uniform(-1, 1, size=(n, 1)).astype(np.float32)
        obs, *_ = venv.step(actions)
        want = ([e.reset()[0] for e in singles] if k == 6 else
                [e.step(actions[i])[0] for i, e in enumerate(singles)])
        np.testing.assert_allclose(obs, want, rtol=1e-9, atol=1e-12)
        raw = venv.unwrapped.fleet.state[:, venv.fleet.i_r]
        filtered |= not np.allclose(obs[:, 1], raw)
    assert filtered  # the observed rate is the filter's, not the ship's


def test_the_truth_model_environment():
    """plant='4dof': the surge-sway-roll-yaw ship in RAO loads, same API and checks."""
    from gymnasium.utils.env_checker import check_env

    from coursekeeper.ship.truth import FourDofVessel

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gymnasium.make(ENV_ID, plant="4dof", episode_s=5.0).unwrapped)
    env = CourseKeepingEnv(plant="4dof", episode_s=60.0)
    obs, _ = env.reset(seed=2, options={"psi0": 10 * DEG})
    assert isinstance(env.plant, FourDofVessel) and set(env.load) == {"sway", "roll", "yaw"}
    for _ in range(120):
        obs, *_ = env.step(np.array([2.0 * obs[0] + 20.0 * obs[1]], dtype=np.float32))
    assert abs(obs[0]) < 2 * DEG  # the PD policy brings the heading back on the fuller ship
    with pytest.raises(ValueError, match="plant"):
        CourseKeepingEnv(plant="6dof")


def test_auto_loads_are_the_rao_for_the_naval_vessel_and_strip_otherwise():
    import dataclasses

    from coursekeeper.ship.hull import naval_vessel_sections
    from coursekeeper.ship.vessel import NAVAL_VESSEL

    assert CourseKeepingEnv(episode_s=5.0).loads_source == "rao"
    assert CourseKeepingEnv(plant="4dof", episode_s=5.0).loads_source == "rao"
    other = dataclasses.replace(NAVAL_VESSEL, lpp=60.0)
    assert CourseKeepingEnv(vessel=other, episode_s=5.0).loads_source == "strip"
    own_hull = CourseKeepingEnv(hull=naval_vessel_sections(), episode_s=5.0)
    assert own_hull.loads_source == "strip"  # a given section table is used


@pytest.mark.numba
@pytest.mark.parametrize("plant", ["1dof", "4dof"])
def test_compiled_and_numpy_environments_agree_over_an_episode(plant):
    settings = {"plant": plant, "episode_s": 300.0, "heading_noise": 1e-3}
    envs = [CourseKeepingEnv(engine=e, **settings) for e in ("numba", "numpy")]
    obs = [e.reset(seed=4)[0] for e in envs]
    np.testing.assert_array_equal(*obs)
    rng = np.random.default_rng(1)
    total = [0.0, 0.0]
    for _ in range(600):
        action = rng.uniform(-1, 1, size=1).astype(np.float32)
        outs = [e.step(action) for e in envs]
        total = [t + o[1] for t, o in zip(total, outs, strict=True)]
        np.testing.assert_allclose(outs[0][0], outs[1][0], rtol=1e-12, atol=1e-12)
    assert outs[0][3] and outs[1][3]
    assert total[0] == pytest.approx(total[1], rel=1e-12)
    with pytest.raises(ValueError, match="engine"):
        CourseKeepingEnv(engine="gpu")


@pytest.mark.parametrize("psi", [0.0, 0.5 * np.pi, np.pi, -0.7])
def test_rgb_array_top_view_shape_and_bow_follows_the_heading(psi):
    from coursekeeper.gym_env import RENDER_SIZE, top_view

    image = top_view(psi, 0.0, 0.0, None)
    assert image.shape == (RENDER_SIZE, RENDER_SIZE, 3) and image.dtype == np.uint8
    centre = RENDER_SIZE / 2.0

    def offsets(colour):  # (east, north) of the pixels of a colour, from the centre
        rows, cols = np.nonzero(np.all(image == colour, axis=-1))
        return np.stack([cols + 0.5 - centre, centre - rows - 0.5], axis=1)

    ahead = np.array([np.sin(psi), np.cos(psi)])
    assert (offsets(235) @ ahead).mean() < -1.0  # the tapered bow: more hull aft
    bow = offsets(40).mean(axis=0)  # the bow mark, ahead of the centre on the heading
    assert bow @ ahead > 0.2 * RENDER_SIZE
    assert np.arctan2(bow[0], bow[1]) == pytest.approx(np.arctan2(*ahead), abs=0.1)


def test_render_modes_of_the_environment():
    env = CourseKeepingEnv(render_mode="rgb_array")
    assert env.render() is None  # before reset
    env.reset(seed=0)
    env.step(np.array([0.5], dtype=np.float32))
    frame = env.render()
    assert frame.shape == (128, 128, 3) and frame.dtype == np.uint8
    assert np.any(np.all(frame == (230, 50, 40), axis=-1))  # the rudder is drawn
    assert gymnasium.make(ENV_ID, render_mode="rgb_array").metadata["render_modes"] == [
        "ansi", "rgb_array", "human"]


def test_observing_through_the_wave_filter_removes_the_wave_motion():
    """With noisy sensors, the filtered observation's yaw rate is far steadier than the
    measured one, while its heading error stays close to the true heading error."""
    from coursekeeper.autopilots.wave_filter import WaveFilter, encounter_peak_frequency
    from coursekeeper.ship.vessel import NAVAL_VESSEL

    w0 = encounter_peak_frequency(8.0, NAVAL_VESSEL.speed, np.deg2rad(135.0))
    settings = {"heading_noise": np.deg2rad(0.1), "rate_noise": np.deg2rad(2.0) / 60.0,
                "episode_s": 200.0, "initial_error": 0.0}
    raw = CourseKeepingEnv(**settings)
    filtered = CourseKeepingEnv(**settings, wave_filter=WaveFilter(
        NAVAL_VESSEL.steering_model(), w0, sample_time=0.5))
    rates, errors = {"raw": [], "lf": []}, []
    for env, key in ((raw, "raw"), (filtered, "lf")):
        env.reset(seed=3)
        for _ in range(400):
            obs, *_, info = env.step(np.array([0.0], dtype=np.float32))
            rates[key].append(obs[1])
            if key == "lf":
                errors.append(obs[0] - (info["psi"] - info["psi_d"]))
    tail = slice(100, None)  # after the filter's transient
    assert np.std(rates["lf"][tail]) < 0.3 * np.std(rates["raw"][tail])
    assert np.sqrt(np.mean(np.square(errors[tail]))) < np.deg2rad(1.0)
    with pytest.raises(ValueError, match="wave_filter"):
        CourseKeepingEnv(wave_filter="kalman")


@pytest.mark.parametrize("settings", [{}, {"plant": "4dof"}, {"loads_source": "strip"}],
                         ids=["rao", "rao-4dof", "strip"])
def test_episode_loads_equal_the_loads_computed_afresh(settings):
    """Resets keep the sea's transfer and draw only the phases: the same loads, bit for
    bit, as realising the sea and computing its loads from scratch with the same draws."""
    from coursekeeper.waves.sea import realise

    env = CourseKeepingEnv(**settings)
    for seed in (0, 1):
        mine, theirs = np.random.default_rng(seed), np.random.default_rng(seed)
        *_, load = env._draw_episode(mine, None)
        theirs.uniform(-env.initial_error, env.initial_error)  # the start, drawn first
        fresh = env._loads_of(realise(env.sea, theirs))
        pairs = [(load, fresh)] if "plant" not in settings else [
            (load[k], fresh[k]) for k in ("sway", "roll", "yaw")]
        for a, b in pairs:
            for name in ("omega_e", "cos_amp", "sin_amp", "phase"):
                np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        assert mine.random() == theirs.random()  # the same number of draws


@pytest.mark.parametrize("options", [{}, {"observation": "scaled", "reward": "degrees"},
                                     {"plant": "4dof"}], ids=["raw", "scaled", "4dof"])
def test_vector_env_without_noise_equals_single_envs_bit_for_bit(options):
    """The vector env's observation, reward and orders (compiled when numba is there)
    are the single env's numbers exactly; scaled options are the raw ones times factors."""
    from coursekeeper.gym_env import HEADING_SCALE, RATE_SCALE, CourseKeepingVectorEnv

    n, settings = 3, {"episode_s": 5.0, **options}
    venv = CourseKeepingVectorEnv(n, **settings)
    singles = [CourseKeepingEnv(**settings) for _ in range(n)]
    raw = CourseKeepingVectorEnv(n, episode_s=5.0, plant=options.get("plant", "1dof"))
    obs, _ = venv.reset(seed=3)
    raw_obs, _ = raw.reset(seed=3)
    np.testing.assert_array_equal(obs, [e.reset(seed=3 + i)[0] for i, e in enumerate(singles)])
    rng = np.random.default_rng(2)
    for _ in range(10):
        actions = rng.uniform(-1.5, 1.5, size=(n, 1)).astype(np.float32)
        obs, rewards, *_ = venv.step(actions)
        raw_obs, raw_rewards, *_ = raw.step(actions)
        outs = [e.step(actions[i]) for i, e in enumerate(singles)]
        np.testing.assert_array_equal(obs, [o[0] for o in outs])
        np.testing.assert_array_equal(rewards, [o[1] for o in outs])
    if "observation" in options:
        limit = singles[0].actuator.max_angle
        np.testing.assert_allclose(obs, raw_obs / [HEADING_SCALE, RATE_SCALE, limit], rtol=1e-14)
        np.testing.assert_allclose(rewards, raw_rewards * np.rad2deg(1.0) ** 2, rtol=1e-14)
        assert np.max(np.abs(obs[:, 2])) <= 1.0 and venv.single_observation_space.contains(obs[0])
    with pytest.raises(ValueError, match="actions"):
        venv.step(np.array([[0.0], [np.inf], [0.0]], dtype=np.float32))
    with pytest.raises(ValueError, match="observation"):
        CourseKeepingEnv(observation="normalised-ish")
    with pytest.raises(ValueError, match="reward"):
        CourseKeepingEnv(reward="radians")


def test_settings_changed_after_reset_apply_on_every_path_at_once():
    """A reward weight set between steps counts at the next step, compiled or not (the
    compiled step packs its settings; a change is noticed and packed again)."""
    from coursekeeper.gym_env import CourseKeepingVectorEnv

    fresh = CourseKeepingVectorEnv(3, episode_s=5.0, rudder_weight=10.0)
    changed = CourseKeepingVectorEnv(3, episode_s=5.0)
    fresh.reset(seed=4)
    changed.reset(seed=4)
    changed.env.rudder_weight = 10.0
    for _ in range(12):  # through a NEXT_STEP autoreset (the Python path) and back
        a = np.full((3, 1), 0.7)
        np.testing.assert_array_equal(changed.step(a)[1], fresh.step(a)[1])


@pytest.mark.parametrize("actions", [np.full(3, 0.2), [[0.2], [0.2], [0.2]],
                                     np.full((3, 1), 0.2, dtype=np.float32)])
def test_vector_actions_of_shape_n_or_n_by_1_are_taken(actions):
    from coursekeeper.gym_env import CourseKeepingVectorEnv

    venv = CourseKeepingVectorEnv(3, episode_s=1.0)
    venv.reset(seed=1)
    for _ in range(4):  # 2-step episodes: step 3 (the autoreset) runs the Python path
        venv.step(actions)
    want = float(np.asarray(actions, dtype=float).ravel()[0]) * venv.env.actuator.max_angle
    np.testing.assert_array_equal(venv.fleet.order, want)


@pytest.mark.parametrize("actions", ["left", [0.1, 0.2], None, [[0.1, "x", 0.2]],
                                     np.full((1, 3), 0.2), [True, False, True],
                                     np.full((3, 1, 1), 0.2)])
def test_bad_vector_actions_get_one_line(actions):
    from coursekeeper.gym_env import CourseKeepingVectorEnv

    venv = CourseKeepingVectorEnv(3, episode_s=5.0)
    venv.reset(seed=1)
    with pytest.raises(ValueError, match="actions must be 3 finite numbers"):
        venv.step(actions)


@pytest.mark.parametrize("options", [{}, {"heading_noise": 1e-3}], ids=["compiled", "python"])
def test_vector_setpoints_are_checked_and_change_the_course_at_once(options):
    """Assigned setpoints (ints, one per ship, or one for all) are taken as floats on
    either path; bad ones get one line; the array handed out cannot be written."""
    from coursekeeper.gym_env import CourseKeepingVectorEnv

    venv = CourseKeepingVectorEnv(3, episode_s=5.0, **options)
    with pytest.raises(RuntimeError, match="reset"):
        venv.setpoints = 0.0
    venv.reset(seed=4)
    venv.setpoints = [1, -1, 2]  # integers: taken as radians, as floats
    obs, *_, infos = venv.step(np.zeros((3, 1), dtype=np.float32))
    np.testing.assert_array_equal(infos["psi_d"], [1.0, -1.0, 2.0])
    error = (infos["psi"] - [1.0, -1.0, 2.0] + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(obs[:, 0], error, atol=5e-3 if options else 1e-15)
    venv.setpoints = 0.5
    assert venv.setpoints.tolist() == [0.5] * 3
    with pytest.raises(ValueError, match="read-only"):
        venv.setpoints[0] = np.nan
    for bad in ([np.nan, 0.0, 0.0], [0.1, 0.2], "north", np.zeros((3, 2))):
        with pytest.raises(ValueError, match="setpoints must be"):
            venv.setpoints = bad
    obs, rewards, *_ = venv.step(np.zeros((3, 1), dtype=np.float32))
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
