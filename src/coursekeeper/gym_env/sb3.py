"""The vector environment as a Stable-Baselines3 ``VecEnv`` (no SB3 needed to build it)."""


from __future__ import annotations

import numpy as np

from coursekeeper.gym_env.vector import CourseKeepingVectorEnv
from coursekeeper.validation import InputError


class SB3VecEnv:
    """The vector environment as a Stable-Baselines3 ``VecEnv`` (no SB3 needed to build it).

    Wraps a :class:`CourseKeepingVectorEnv` in ``SAME_STEP`` autoreset and speaks SB3's
    vectorised API: ``reset() -> obs``, ``step_async(actions)`` then ``step_wait() ->
    (obs, rewards, dones, infos)`` with one info dict per environment, where a finished
    environment's info carries ``"terminal_observation"`` (the last observation of its
    episode) and ``"TimeLimit.truncated"``, and its entry of ``obs`` is already the
    first observation of its next episode; ``seed``, ``set_options``, ``get_attr``,
    ``set_attr``, ``env_method``, ``env_is_wrapped``, ``get_images``, ``close``. Seeds
    follow SB3: ``seed(s)`` then ``reset()`` starts environment ``i`` as
    ``CourseKeepingEnv`` reset with ``s + i``; a ``reset()`` without a new seed continues
    each environment's generator.

    Build it with :func:`make_sb3_vec_env`, which makes it an instance of SB3's
    ``VecEnv`` when SB3 is installed (SB3's algorithms check ``isinstance``); this class
    alone is the same API duck-typed. The ships share their settings, so ``get_attr``
    and ``env_method`` answer from the one settings environment
    (:attr:`CourseKeepingVectorEnv.env`) for every index, and ``set_attr`` changes
    every ship (it refuses a subset).

    Parameters
    ----------
    num_envs : int
        Number of ships.
    **settings
        As :class:`CourseKeepingEnv` (sea, observation, reward, episode_s, ...).
    """

    def __init__(self, num_envs: int = 64, **settings):
        settings.pop("autoreset_mode", None)
        self.venv = CourseKeepingVectorEnv(num_envs, autoreset_mode="same_step", **settings)
        """The :class:`CourseKeepingVectorEnv` (SAME_STEP) that runs the ships."""
        self.num_envs = num_envs
        self.observation_space = self.venv.single_observation_space
        self.action_space = self.venv.single_action_space
        self.render_mode = None
        self.metadata = {"render_modes": []}
        self.reset_infos = [{} for _ in range(num_envs)]
        self._seeds = [None] * num_envs
        self._options = [{} for _ in range(num_envs)]
        self._actions = None

    def __reduce__(self):  # by state, and SB3's class found again (:func:`_unpickled`)
        return (_unpickled, (type(self) is not SB3VecEnv, self.__dict__))

    # --- SB3 VecEnv API ----------------------------------------------------------------
    def reset(self):
        """Start every environment (with the seeds and options set, used once); the observations.

        Returns
        -------
        ndarray, shape (num_envs, 3)
            First observations (units as ``observation``).
        """
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = [o for o in self._options if o]
        if options and (len(options) < self.num_envs or any(o != options[0] for o in options)):
            raise InputError(f"options must be the same for every ship, got {self._options!r}")
        obs, _ = self.venv.reset(seed=seeds, options=options[0] if options else None)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._seeds = [None] * self.num_envs
        self._options = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions) -> None:
        """Hold the actions for the next :meth:`step_wait`.

        Parameters
        ----------
        actions : ndarray, shape (num_envs, 1) or (num_envs,)
            Rudder orders as fractions of the limit (clipped to ``[-1, 1]``).
        """
        self._actions = actions

    def step_wait(self):
        """Advance every ship by ``control_dt``: ``(obs, rewards, dones, infos)`` (class docstring).

        Returns
        -------
        tuple
            Observations (num_envs, 3), rewards (num_envs,) float32, dones (num_envs,)
            bool, and a list of one info dict per environment.
        """
        if self._actions is None:
            raise RuntimeError("call step_async() before step_wait()")
        actions, self._actions = self._actions, None
        obs, rewards, dones, final = self.venv._advance(actions)  # never terminated
        out = [{"TimeLimit.truncated": False} for _ in range(self.num_envs)]
        if final is not None:
            for i in np.flatnonzero(dones):
                out[i] = {"TimeLimit.truncated": True, "terminal_observation": final[0][i].copy()}
        return obs, rewards.astype(np.float32), dones, out

    def step(self, actions):
        """:meth:`step_async` then :meth:`step_wait`.

        Parameters
        ----------
        actions : ndarray, shape (num_envs, 1) or (num_envs,)
            Rudder orders as fractions of the limit (clipped to ``[-1, 1]``).
        """
        self.step_async(actions)
        return self.step_wait()

    def seed(self, seed: int | None = None):
        """Seeds of the next :meth:`reset`: ``seed + i`` for environment ``i``.

        Parameters
        ----------
        seed : int, optional
            Base seed (None: drawn from numpy's global generator, as SB3 does).
        """
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))
        self._seeds = [int(seed) + i for i in range(self.num_envs)]
        return self._seeds

    def set_options(self, options=None) -> None:
        """Reset options of the next :meth:`reset` (one dict for all, or one per environment).

        Parameters
        ----------
        options : dict or list of dict, optional
            ``{"setpoint": rad, "psi0": rad}`` (:meth:`CourseKeepingEnv.reset`).
        """
        options = {} if options is None else options
        self._options = ([dict(options) for _ in range(self.num_envs)]
                         if isinstance(options, dict) else [dict(o) for o in options])

    def _indices(self, indices):
        if indices is None:
            return list(range(self.num_envs))
        return [indices] if isinstance(indices, (int, np.integer)) else list(indices)

    def get_attr(self, attr_name: str, indices=None) -> list:
        """The settings environment's attribute, once per index.

        Parameters
        ----------
        attr_name : str
            Attribute of :class:`CourseKeepingEnv` (``render_mode``, ``max_steps``, ...).
        indices : int or sequence of int, optional
            Environments (all by default).
        """
        value = getattr(self.venv.env, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        """Set an attribute of the settings environment (every ship; a subset is refused).

        Parameters
        ----------
        attr_name : str
            Attribute of :class:`CourseKeepingEnv`.
        value : object
            Its new value.
        indices : int or sequence of int, optional
            Must name every environment (the default).
        """
        if sorted(self._indices(indices)) != list(range(self.num_envs)):
            raise InputError(f"indices must name every ship (they share their settings), "
                             f"got {indices!r}")
        setattr(self.venv.env, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        """Call a method of the settings environment, once per index.

        Parameters
        ----------
        method_name : str
            Method of :class:`CourseKeepingEnv`.
        *method_args
            Its positional arguments.
        indices : int or sequence of int, optional
            Environments (all by default).
        **method_kwargs
            Its keyword arguments.
        """
        method = getattr(self.venv.env, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list:
        """False for every index: the ships are not Gymnasium environments to wrap.

        Parameters
        ----------
        wrapper_class : type
            A ``gymnasium.Wrapper`` class.
        indices : int or sequence of int, optional
            Environments (all by default).
        """
        return [False for _ in self._indices(indices)]

    def get_images(self) -> list:
        """Top views of every ship (:meth:`CourseKeepingVectorEnv.frames`),
        ``(RENDER_SIZE, RENDER_SIZE, 3)`` uint8 (None for each before the first reset)."""
        if self.venv.fleet is None:
            return [None] * self.num_envs
        return list(self.venv.frames())

    def close(self) -> None:
        """Nothing to release (kept for the API)."""
        self.venv.close()

    def getattr_depth_check(self, name: str, already_found: bool):
        """SB3's wrapper check: this class's name if it has ``name`` and a wrapper has it too.

        Parameters
        ----------
        name : str
            Attribute name.
        already_found : bool
            Whether a wrapper above has it.
        """
        if hasattr(self, name) and already_found:
            return f"{type(self).__module__}.{type(self).__name__}"
        return None

    @property
    def unwrapped(self):
        """This environment (SB3's ``VecEnv.unwrapped``)."""
        return self


def make_sb3_vec_env(num_envs: int = 64, **settings):
    """The fast vector environment for Stable-Baselines3 (:class:`SB3VecEnv`).

    Parameters
    ----------
    num_envs : int
        Number of ships.
    **settings
        As :class:`CourseKeepingEnv`.

    Returns
    -------
    SB3VecEnv
        An instance of SB3's ``VecEnv`` too when stable-baselines3 is installed (imported
        here, not with this module), so that ``PPO("MlpPolicy", make_sb3_vec_env())``
        trains on it; the duck-typed :class:`SB3VecEnv` otherwise.
    """
    cls = _sb3_class()
    return (SB3VecEnv if cls is None else cls)(num_envs, **settings)


def _sb3_class():
    """:class:`SB3VecEnv` made a subclass of SB3's ``VecEnv`` (built once), or None
    without stable-baselines3."""
    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError:
        return None
    if "VecEnv" not in _SB3_CLASSES:
        _SB3_CLASSES["VecEnv"] = type("SB3VecEnv", (SB3VecEnv, VecEnv),
                                      {"__module__": __name__, "__doc__": SB3VecEnv.__doc__})
    return _SB3_CLASSES["VecEnv"]


def _unpickled(as_sb3: bool, state: dict):
    """An adapter from its pickled ``state``, of SB3's ``VecEnv`` class again if it was
    one (the class is made at run time, so pickle cannot find it by name)."""
    cls = _sb3_class() if as_sb3 else SB3VecEnv
    if cls is None:
        raise ImportError("this SB3VecEnv was pickled as a stable-baselines3 VecEnv: "
                          "install stable-baselines3 to load it")
    obj = cls.__new__(cls)
    obj.__dict__.update(state)
    return obj


_SB3_CLASSES: dict = {}


__all__ = ["SB3VecEnv", "make_sb3_vec_env"]
