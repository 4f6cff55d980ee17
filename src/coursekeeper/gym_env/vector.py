"""Many ships advanced together: :class:`CourseKeepingVectorEnv`."""


from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector.utils import batch_space

from coursekeeper.engine.closed_loop import ACT_DYN, ACT_MAX, RESYNC_EVERY
from coursekeeper.engine.stepper import HeldRudderFleet
from coursekeeper.gym_env import fleet_step
from coursekeeper.gym_env.env import MAX_YAW_RATE, CourseKeepingEnv, _wrap
from coursekeeper.gym_env.fleet_step import (
    _F32,
    _F64,
    I_DELTA,
    I_MAX_STEPS,
    I_N_SUB,
    I_PSI,
    I_R,
    I_RESYNC,
    I_STEP0,
    N_STEP_SETTINGS,
    S_CONTROL_DT,
    S_DT,
    S_DYN,
    S_MAX_ANGLE,
    S_MAX_ORDER,
    S_REWARD_SCALE,
    S_SCALE,
    S_WEIGHT,
    _StepEntries,
)
from coursekeeper.gym_env.render import top_view
from coursekeeper.ship.truth import FourDofVessel
from coursekeeper.units import wrap
from coursekeeper.validation import InputError, one_of, per_ship

STAGGER_STREAM = 0x57A6
"""Extra word of the seed sequence of the staggered first episodes' ages (``stagger``): their
own stream beside the ships' generators, which the offsets leave untouched."""


class CourseKeepingVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` course-keeping environments advanced together.

    With the compiled engine and no sensor noise or wave filter, a step is one compiled
    call (:func:`_vector_step_1dof`: orders, the fleet's RK4 steps, observations,
    rewards, truncations and infos); otherwise the fleet is advanced compiled and the
    observations are numpy over ships.

    The ships share one :class:`~coursekeeper.engine.stepper.HeldRudderFleet`; each has its
    own seeded generator, sea and start, drawn exactly as :class:`CourseKeepingEnv`
    draws them, so environment ``i`` after ``reset(seed=s)`` follows the single
    environment reset with seed ``s + i``, step for step. A truncated environment
    restarts (its new sea phase-shifted onto the fleet's clock, equal to a fresh
    episode to rounding) either on the next call to :meth:`step` (Gymnasium's
    ``NEXT_STEP`` autoreset, the default: that call ignores its action and returns its
    first observation with reward 0) or within the same call (``SAME_STEP``: the call
    returns the new episode's first observation, the last one of the episode in
    ``infos["final_obs"]`` where ``infos["_final_obs"]``, its infos in
    ``infos["final_info"]``), as Stable-Baselines3 expects (:class:`SB3VecEnv`).

    Parameters
    ----------
    num_envs : int
        Number of environments.
    autoreset_mode : {'next_step', 'same_step'} or gymnasium.vector.AutoresetMode
        When a truncated environment restarts (above). Through ``gymnasium.make_vec(...,
        vectorization_mode="vector_entry_point")`` pass it as a keyword, as every setting
        (Gymnasium refuses ``vector_kwargs`` for a vector entry point).
    stagger : bool
        False (default): every ship's first episode after :meth:`reset` is a whole
        episode, so all of them end together (every ``episode_s``). True: at each
        :meth:`reset` ship ``i`` starts its first episode already ``k_i`` steps old, ``k_i``
        uniform in ``[0, max_steps)``, so that episodes end spread over an episode
        length and statistics arrive steadily, as RL users stagger vector envs. The
        first episode of each ship is then shorter; the offsets come from a generator of
        their own seeded by ``reset``'s seeds (the ships' seas and starts are unchanged).
    render_mode : {None, 'rgb_array', 'ansi'}
        :meth:`render` returns one top view (:func:`~coursekeeper.gym_env.render.top_view`)
        or one text line per ship, as a tuple (as Gymnasium's vector envs do).
    **settings
        As :class:`CourseKeepingEnv` (sea, vessel, actuator, control_dt, dt, ...). With a
        ``wave_filter`` every ship observes through its own filter of the same settings,
        reset with its episode (a Python step per ship: the compiled observation is for
        the unfiltered, noise-free case).
    """

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP,
                "render_modes": ["rgb_array", "ansi"]}

    def __init__(self, num_envs: int = 8, autoreset_mode="next_step", *, stagger: bool = False,
                 render_mode: str | None = None, **settings):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise InputError(f"num_envs must be a positive integer, got {num_envs!r}")
        modes = {"next_step": gym.vector.AutoresetMode.NEXT_STEP,
                 "same_step": gym.vector.AutoresetMode.SAME_STEP}
        mode = autoreset_mode.value if isinstance(autoreset_mode, gym.vector.AutoresetMode) \
            else autoreset_mode
        self.autoreset_mode = modes[one_of("autoreset_mode", mode, tuple(modes))]
        """Gymnasium's autoreset mode of this environment (NEXT_STEP or SAME_STEP)."""
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise InputError(f"render_mode must be None, 'rgb_array' or 'ansi' for the vector "
                             f"environment, got {render_mode!r}")
        self.render_mode = render_mode
        if not isinstance(stagger, (bool, np.bool_)):
            raise InputError(f"stagger must be True or False, got {stagger!r}")
        self.stagger = bool(stagger)
        """True when each reset starts the ships' first episodes at random ages (``stagger``)."""
        # settings checked once; spaces; the helpers (its render_mode draws one ship's lines)
        self.env = CourseKeepingEnv(render_mode=render_mode, **settings)
        from coursekeeper.ship.plant import Plant

        if isinstance(self.env.plant, Plant):
            raise InputError("the vector environment steers the built-in plants; a Plant of "
                             "the plant door runs in CourseKeepingEnv")
        self._filters = None  # one WaveFilter per ship, built from env.wave_filter's settings
        self.num_envs = num_envs
        self.single_observation_space = self.env.observation_space
        self.single_action_space = self.env.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.fleet = None
        """The :class:`~coursekeeper.engine.stepper.HeldRudderFleet` of the current episodes."""
        self._rngs = None
        self._ints = np.zeros(7, dtype=np.int64)
        self._info_rows = None  # the infos of the last compiled step, (4, ships)
        self._configure()

    @property
    def setpoints(self) -> np.ndarray:
        """Heading setpoint of each environment, rad (read-only view; assign to change).

        Assigning one value or one per environment changes the setpoints at once (a
        course change within the episodes); each value is checked finite.
        """
        if self.fleet is None:
            raise RuntimeError("call reset() before reading setpoints")
        view = self._setpoints.view()
        view.flags.writeable = False
        return view

    @setpoints.setter
    def setpoints(self, value) -> None:
        if self.fleet is None:
            raise RuntimeError("call reset() before setting setpoints")
        self._setpoints = np.ascontiguousarray(per_ship("setpoints", value, self.num_envs),
                                               dtype=float)

    def _settings_key(self) -> tuple:
        """The settings the compiled step copies (compared every step: a change, e.g. by
        :meth:`SB3VecEnv.set_attr`, takes effect at once, as on the Python path)."""
        env = self.env
        return (env.rudder_weight, env.control_dt, env.reward_scale, env.max_steps,
                env.heading_noise, env.rate_noise, env.wave_filter is None, env.engine,
                None if env.obs_scale is None else tuple(env.obs_scale), env.follow_heading)

    def _configure(self) -> None:
        """Choose the step's path and pack the compiled step's settings from the env's."""
        env = self.env
        self._key = self._settings_key()
        # one compiled call per step where observations need no Python (no noise, no filter)
        self._fast = (None if env.engine != "numba" or env.heading_noise or env.rate_noise
                      or env.wave_filter is not None or env.follow_heading
                      else _StepEntries(isinstance(env.plant, FourDofVessel)))
        self._max_order = float(env.actuator.max_angle)
        real = np.zeros(N_STEP_SETTINGS)
        real[[S_MAX_ORDER, S_DT, S_MAX_ANGLE, S_DYN, S_WEIGHT, S_CONTROL_DT, S_REWARD_SCALE]] = (
            self._max_order, env.dt, env.actuator.kernel_params()[ACT_MAX],
            env.actuator.kernel_params()[ACT_DYN], env.rudder_weight, env.control_dt,
            env.reward_scale)
        if env.obs_scale is not None:
            real[S_SCALE:] = env.obs_scale
        self._real = real
        if self.fleet is not None and self._fast is not None:
            f = self.fleet
            self._loop_args = f.loop_arguments()
            self._ints[[I_N_SUB, I_RESYNC, I_R, I_PSI, I_DELTA, I_MAX_STEPS]] = (
                env._n_sub, RESYNC_EVERY, f.i_r, f.i_psi, f.i_delta, env.max_steps)

    def reset(self, *, seed=None, options: dict | None = None):
        """Start every environment; returns ``(observations, infos)``.

        Parameters
        ----------
        seed : int or list of int, optional
            One seed (environment ``i`` gets ``seed + i``) or one per environment;
            None: each environment's generator continues (fresh from the operating
            system's entropy before the first reset), as Gymnasium's vector
            environments do.
        options : dict, optional
            ``"setpoint"``: heading setpoint, rad (default 0); ``"psi0"``: initial
            heading, rad (default: the setpoint plus a uniform draw within
            ``initial_error``).
            The same for every environment.
        """
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise InputError(f"seed must be an int or {self.num_envs} seeds, got {seed!r}")
        if self._rngs is None:
            self._rngs = [None] * self.num_envs
        self._rngs = [seeding.np_random(s)[0] if s is not None or g is None else g
                      for s, g in zip(seeds, self._rngs, strict=True)]
        drawn = [self.env._draw_episode(rng, options) for rng in self._rngs]
        self._setpoints = np.array([d[0] for d in drawn], dtype=float)
        self.fleet = HeldRudderFleet(self.env.plant, [d[2] for d in drawn], self.env.actuator,
                                     dt=self.env.dt, psi0=[d[1] for d in drawn],
                                     engine=self.env.engine)
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        if self.stagger:  # first episodes of random ages, from a stream of their own
            stream = (None if any(s is None for s in seeds) else
                      np.random.SeedSequence([*seeds, STAGGER_STREAM]))
            self._steps[:] = np.random.default_rng(stream).integers(
                0, self.env.max_steps, self.num_envs)
        self._restart = np.zeros(self.num_envs, dtype=bool)
        self._restart_pending = False
        self._info_rows = None
        self._configure()
        if self.env.wave_filter is not None:  # fresh filters: each ship's own memory
            self._filters = [copy.deepcopy(self.env.wave_filter) for _ in range(self.num_envs)]
            for f in self._filters:  # each its own copy (its class and settings), fresh
                f.reset()
        return self._observations(), self._infos()

    def step(self, actions):
        """Advance every environment by ``control_dt``; the Gymnasium vector 5-tuple.

        Parameters
        ----------
        actions : array_like, shape (num_envs, 1)
            Rudder orders as fractions of the rudder limit, in ``[-1, 1]`` (clipped).
        """
        obs, rewards, truncated, final = self._advance(actions, infos=True)
        terminated = np.zeros(self.num_envs, dtype=bool)
        rows = self._info_rows
        if final is None and rows is not None:  # the compiled step's infos, as views
            return obs, rewards, terminated, truncated, {"psi": rows[0], "psi_d": rows[1],
                                                         "d": rows[2], "delta_cmd": rows[3]}
        if final is None:
            return obs, rewards, terminated, truncated, self._infos()
        final_obs, final_info = final
        infos = self._infos()
        infos["final_obs"], infos["_final_obs"] = final_obs, truncated.copy()
        infos["final_info"], infos["_final_info"] = final_info, truncated.copy()
        return obs, rewards, terminated, truncated, infos

    def _advance(self, actions, infos: bool = False):
        """The step without its infos: ``(obs, rewards, truncated, final)``.

        ``final`` is None, or in ``SAME_STEP`` mode when an episode ended ``(final_obs,
        final_info)``: the observations at the end of the episodes (zero rows elsewhere)
        and, with ``infos``, the infos before the restart (else None).
        """
        if self.fleet is None:
            raise RuntimeError("call reset() before step()")
        self._info_rows = None
        if self._settings_key() != self._key:  # changed since (set_attr): pack them again
            self._configure()
        a = self._action_array(actions)
        if self._fast is not None and not self._restart_pending:
            return self._advance_compiled(a, actions, infos)
        fleet = self.fleet
        a = np.asarray(a, dtype=float)  # float32 actions widened first, as the compiled step does
        if not np.all(np.isfinite(a)):
            raise InputError(f"actions must be {self.num_envs} finite numbers, got {actions!r}")
        fleet.order[:] = np.minimum(np.maximum(a[:, 0], -1.0), 1.0) * self._max_order
        fleet.advance_steps(self.env._n_sub)
        restarted = self._restart
        if restarted.any():  # NEXT_STEP autoreset: a new episode, no reward
            self._restart_ships(np.flatnonzero(restarted))
            self._steps[~restarted] += 1
        else:
            self._steps += 1
        obs, rewards = self._observe_all(reward=True)
        rewards[restarted] = 0.0
        truncated = self._steps >= self.env.max_steps
        if restarted.any():
            truncated &= ~restarted
        return self._autoreset(obs, rewards, truncated, infos)

    def _action_array(self, actions) -> np.ndarray:
        """The actions as a C-contiguous ``(num_envs, 1)`` array (float64, or the action
        space's float32 as it is), or one :class:`InputError` line."""
        n = self.num_envs
        a = actions
        if (type(a) is np.ndarray and a.shape == (n, 1) and a.flags.c_contiguous
                and (a.dtype is _F64 or a.dtype is _F32)):
            return a
        a = np.asarray(actions)
        # numbers only, one per ship, shaped (n, 1) or (n,): a (2, 2) for 4 ships is a mistake
        if a.dtype.kind not in "fiu" or a.shape not in ((n, 1), (n,)):
            raise InputError(f"actions must be {n} finite numbers of shape ({n}, 1), "
                             f"got {actions!r}")
        return np.ascontiguousarray(a, dtype=float).reshape(n, 1)

    def _advance_compiled(self, a, actions, infos: bool):
        """:meth:`_advance` in one compiled call (:func:`_vector_step_1dof`) on the checked
        actions ``a`` (:meth:`_action_array`), when no ship restarts in this step."""
        n = self.num_envs
        fleet = self.fleet
        self._ints[I_STEP0] = fleet.steps_taken
        obs, rewards = np.empty((n, 3)), np.empty(n)
        truncated, rows = np.empty(n, dtype=bool), np.empty((4, n))
        count = self._fast[a.dtype](a, *self._loop_args, self._setpoints, self._steps,
                                    self._real, self._ints, obs, rewards, truncated, rows)
        if count < 0:
            raise InputError(f"actions must be {n} finite numbers, got {actions!r}")
        fleet.record_steps(self.env._n_sub)
        self._info_rows = rows
        if count == 0:
            return obs, rewards, truncated, None
        return self._autoreset(obs, rewards, truncated, infos)

    def _autoreset(self, obs, rewards, truncated, infos: bool):
        """The step's autoreset: flag the truncated ships (``NEXT_STEP``) or restart them
        now (``SAME_STEP``); returns :meth:`_advance`'s tuple."""
        if self.autoreset_mode == gym.vector.AutoresetMode.NEXT_STEP:
            self._restart = truncated.copy()
            self._restart_pending = bool(self._restart.any())
            return obs, rewards, truncated, None
        if not truncated.any():
            return obs, rewards, truncated, None
        # SAME_STEP autoreset: the new episode's first observation
        self._info_rows = None
        done = np.flatnonzero(truncated)
        final_obs = np.zeros_like(obs)
        final_obs[done] = obs[done]
        final_info = self._infos() if infos else None
        self._restart_ships(done)
        obs[done] = self._observe_all(ships=done)[0]
        return obs, rewards, truncated, (final_obs, final_info)

    def _restart_ships(self, ships):
        """New episodes for ``ships`` (indices), drawn from their generators."""
        env = self.env
        if env.sea is not None and not env.sea.random_frequencies:
            # only the phases are new: drawn as _draw_episode draws them, set in place
            starts = [env._draw_phases(self._rngs[i], None) for i in ships]
            self.fleet.rephase_ships(ships, [d[2] for d in starts],
                                     psi0=[d[1] for d in starts])
        else:
            starts = [env._draw_episode(self._rngs[i], None) for i in ships]
            self.fleet.restart_ships(ships, [d[2] for d in starts], psi0=[d[1] for d in starts])
        self._setpoints[ships] = [d[0] for d in starts]
        self._steps[ships] = 0
        if self._filters is not None:
            for i in ships:
                self._filters[i].reset()

    def _observe_all(self, reward: bool = False, ships=None):
        """Observations of every ship (or of ``ships``, indices), and with ``reward`` the
        rewards (numpy over ships).

        The arithmetic of :meth:`CourseKeepingEnv._observe` and ``_reward``, elementwise;
        the sensor noise drawn from the observed ships' generators only.
        """
        f, env = self.fleet, self.env
        if self._fast is not None and ships is None:
            obs, rewards = np.empty((self.num_envs, 3)), np.empty(self.num_envs)
            real = self._real
            fleet_step._OBSERVE_C(f.state, f.order, f.i_r, f.i_psi, f.i_delta, real[S_MAX_ANGLE],
                       real[S_DYN], self._setpoints, real[S_WEIGHT], real[S_CONTROL_DT],
                       real[S_REWARD_SCALE], real[S_SCALE:], obs, rewards)
            return obs, (rewards if reward else None)
        rudder = f.rudder
        psi, r, setpoints = f.state[:, f.i_psi], f.state[:, f.i_r], self._setpoints
        rngs = self._rngs
        if ships is not None:
            rudder, psi, r, setpoints = rudder[ships], psi[ships], r[ships], setpoints[ships]
            rngs = [rngs[i] for i in ships]
        rewards = None
        if reward:
            rewards = env._reward(psi, rudder, setpoints)
        if env.heading_noise or env.rate_noise:
            obs = env._observe(psi, r, rudder, setpoints, rngs)
        else:
            obs = np.empty((psi.size, 3))
            obs[:, 0] = wrap(psi - setpoints)
            obs[:, 1] = np.minimum(np.maximum(r, -MAX_YAW_RATE), MAX_YAW_RATE)
            obs[:, 2] = rudder
        if self._filters is not None:  # each ship's measurements through its own filter
            for row, i in enumerate(range(self.num_envs) if ships is None else ships):
                psi_lf, r_lf = self._filters[i].step(
                    self._steps[i] * env.control_dt, setpoints[row] + float(obs[row, 0]),
                    float(obs[row, 1]), float(rudder[row]))
                obs[row, 0] = _wrap(psi_lf - setpoints[row])
                obs[row, 1] = min(max(r_lf, -MAX_YAW_RATE), MAX_YAW_RATE)
        if env.obs_scale is not None:
            obs *= env.obs_scale
        return obs, rewards

    def random_actions(self, rng: np.random.Generator) -> np.ndarray:
        """Uniform random actions of every ship in one draw: ``(num_envs, 1)`` float32 in
        ``[-1, 1)``.

        What ``action_space.sample()`` gives, for random exploration or a baseline, at a
        fraction of its cost: Gymnasium's ``Box.sample`` takes about as long as the whole
        64-ship step (docs/reinforcement_learning.md measures both).

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of the draw (the same generator state gives the same actions).
        """
        if not isinstance(rng, np.random.Generator):
            raise InputError(f"rng must be a numpy.random.Generator, got {rng!r}")
        a = rng.random((self.num_envs, 1), dtype=np.float32)
        return a * np.float32(2.0) - np.float32(1.0)

    def render(self):
        """Every ship as ``render_mode`` asks: a tuple of one item per ship (None before
        :meth:`reset` or without a render mode).

        ``'rgb_array'``: top views, ``(RENDER_SIZE, RENDER_SIZE, 3)`` uint8 each (as
        :meth:`CourseKeepingEnv.render`); ``'ansi'``: one line of text each.
        """
        if self.render_mode is None or self.fleet is None:
            return None
        return self.frames() if self.render_mode == "rgb_array" else self.lines()

    def frames(self) -> tuple:
        """Top views of every ship (:func:`~coursekeeper.gym_env.render.top_view`), a tuple
        of ``(RENDER_SIZE, RENDER_SIZE, 3)`` uint8 arrays (any render mode; after reset)."""
        if self.fleet is None:
            raise RuntimeError("call reset() before frames()")
        fleet, env = self.fleet, self.env
        psi, rudder = fleet.psi_all, fleet.rudder
        frames = []
        for i in range(self.num_envs):
            beta = None if env.sea is None else env.sea.heading
            if beta is not None and env.follow_heading:  # the waves keep their direction
                beta = beta - float(psi[i])
            frames.append(top_view(float(psi[i]), float(self._setpoints[i]),
                                   float(rudder[i]), beta))
        return tuple(frames)

    def lines(self) -> tuple:
        """One text line per ship (time, heading error, yaw rate, rudder, in degrees), as
        the single environment's ``'ansi'`` render (after reset)."""
        if self.fleet is None:
            raise RuntimeError("call reset() before lines()")
        f = self.fleet
        e = np.rad2deg(wrap(f.psi_all - self._setpoints))
        r, delta = np.rad2deg(f.r_all), np.rad2deg(f.rudder)
        t = self._steps * self.env.control_dt
        return tuple(f"t={t[i]:7.1f} s  error={e[i]:+7.2f} deg  r={r[i]:+6.3f} deg/s  "
                     f"rudder={delta[i]:+6.2f} deg" for i in range(self.num_envs))

    def _observations(self) -> np.ndarray:
        return self._observe_all()[0]

    def _infos(self) -> dict:
        return {"psi": self.fleet.psi_all.copy(), "psi_d": self._setpoints.copy(),
                "d": self.fleet.d.copy(), "delta_cmd": self.fleet.order.copy()}


__all__ = ["STAGGER_STREAM", "CourseKeepingVectorEnv"]
