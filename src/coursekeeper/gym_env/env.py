"""The single environment, :class:`CourseKeepingEnv` (the package docstring says what it
observes, orders and rewards)."""


from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from coursekeeper.autopilots.wave_filter import WaveFilter
from coursekeeper.engine.stepper import CHANNELS, ENGINES, HeldRudderShip
from coursekeeper.gym_env.render import top_view
from coursekeeper.numerics.jit import numba_available
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.hull import HullSections, stand_in_hull
from coursekeeper.ship.truth import FourDofVessel
from coursekeeper.ship.vessel import NAVAL_VESSEL, Vessel
from coursekeeper.units import INV_TWO_PI, TWO_PI, wrap
from coursekeeper.validation import InputError, finite, non_negative, one_of, positive
from coursekeeper.waves.rao_loads import rao_wave_loads
from coursekeeper.waves.sea import draw_phases, realise
from coursekeeper.waves.spectra import SeaState
from coursekeeper.waves.strip import strip_wave_load

PAPER_SEA = SeaState()
"""The paper's sea (ITTC, Hs 4 m, T1 8 s, 135 deg, 60 components): the default."""

MAX_YAW_RATE = 1.0
"""Bound of the yaw-rate observation, rad/s (57 deg/s: far beyond any ship's turn;
the observation is clipped to it so that it always lies in the space)."""


HEADING_SCALE = math.radians(1.0)
"""Scale of the heading error in the ``observation="scaled"`` observation, rad (1 deg:
under a good autopilot in the paper's sea the error's std is about 0.4 deg, and the
initial error is within +-10 deg)."""

RATE_SCALE = math.radians(0.25)
"""Scale of the yaw rate in the ``observation="scaled"`` observation, rad/s (0.25 deg/s:
the yaw-rate std in the paper's sea is about 0.3 deg/s)."""

OBSERVATIONS = ("raw", "scaled")
"""Observation options: SI (rad, rad/s, rad), or divided by :data:`HEADING_SCALE`,
:data:`RATE_SCALE` and the rudder limit (each of order 1)."""

REWARDS = ("cost", "degrees")
"""Reward options: the paper's cost rate in rad^2 s, or the same in deg^2 s (times
``(180/pi)^2``: the same task and optimum, rewards of order 1)."""

def checked_action(action) -> np.ndarray:
    """A single environment's action as a float array of shape (1,), or InputError.

    Parameters
    ----------
    action : array_like
        One finite real number (fraction of the rudder limit), shape ``(1,)`` or ``()``.
    """
    a = np.asarray(action)
    if a.dtype.kind not in "fiu" or a.shape not in ((), (1,)):
        raise InputError(f"action must be one finite number of shape (1,), got {action!r}")
    a = a.astype(float).reshape(1)
    if not math.isfinite(a[0]):
        raise InputError(f"action must be one finite number of shape (1,), got {action!r}")
    return a


def _wrap(angle: float) -> float:
    """:func:`~coursekeeper.units.wrap` on a Python float (the same operations), rad."""
    return angle - TWO_PI * math.floor((angle + math.pi) * INV_TWO_PI)


class CourseKeepingEnv(gym.Env):
    """Course keeping of the naval vessel in waves, as a Gymnasium environment.

    Parameters
    ----------
    sea : SeaState or None
        Sea state of every episode (the paper's ITTC Hs 4 m, T1 8 s, 135 deg by
        default); None for calm water.
    vessel : Vessel
        The ship (the paper's naval vessel at 15 kn).
    plant : {'1dof', '4dof'} or Plant
        Eq 9 under the strip-theory yaw moment, or the surge-sway-roll-yaw truth
        model (:class:`~coursekeeper.ship.truth.FourDofVessel`) under the RAO table's
        sway, roll and yaw loads of the same sea (the paper's vessel only), or a user's
        :class:`~coursekeeper.ship.plant.Plant` (the plant door) under the yaw moment of
        ``'1dof'``, stepped by :class:`~coursekeeper.engine.generic.HeldRudderPlant` (numpy;
        not with ``follow_heading`` nor in the vector environment).
    actuator : RudderActuator, optional
        Rudder machinery (35 deg saturation only, by default).
    hull : HullSections, optional
        Section table for the wave moment (the packaged one for the naval vessel,
        a level-floating parametric hull of the vessel's size otherwise).
    control_dt : float
        Time between actions, s (a whole number of ``dt``).
    dt : float
        RK4 step, s.
    episode_s : float
        Episode length, s (a whole number, at least one, of ``control_dt``).
    initial_error : float
        Half-width of the uniform initial heading error, rad.
    rudder_weight : float
        Weight ``lambda`` of the rudder term of the reward (dimensionless, >= 0).
    heading_noise, rate_noise : float
        Standard deviations of white Gaussian noise on the observed heading error
        (rad) and yaw rate (rad/s), as a gyrocompass and a rate gyro would add
        (0: exact observations). The reward uses the true heading error.
    render_mode : {None, 'ansi', 'rgb_array', 'human'}
        Text line, top-view image, or that image in a window (module docstring).
    loads_source : {'auto', 'strip', 'rao', 'bem'}
        Wave-load source: ``'auto'`` is the VERES RAO table for the paper's vessel
        (both plants; its moments moved from the CG to the body origin,
        :func:`coursekeeper.waves.rao_file.default_force_rao`) and the strip moment for another
        vessel or
        a given ``hull`` (as ``sea.disturbance = "auto"``); ``'bem'`` the capytaine excitation table
        (:mod:`coursekeeper.waves.bem`, the paper's vessel only); ``'strip'`` only on ``'1dof'``.
    engine : {'auto', 'numba', 'numpy'}
        Engine of the stepper (:data:`~coursekeeper.engine.stepper.ENGINES`): the compiled
        loop when numba is installed (``auto``, about a hundred times faster), or numpy
        (the reference; equal to rounding).
    wave_filter : WaveFilter, optional
        Observe through this wave filter (:class:`~coursekeeper.autopilots.wave_filter.
        WaveFilter`): the heading error and yaw rate observed are its low-frequency
        estimates from the (noisy) measurements and the applied rudder, at every
        ``control_dt`` (build it with ``sample_time=control_dt``); reset with each
        episode. The reward keeps the true heading error. Single environment only.
    observation : {'raw', 'scaled'}
        ``'raw'``: the observation in SI (rad, rad/s, rad); ``'scaled'``: heading error
        over :data:`HEADING_SCALE`, yaw rate over :data:`RATE_SCALE`, rudder over its
        limit (:data:`OBSERVATIONS`).
    reward : {'cost', 'degrees'}
        ``'cost'``: the paper's cost rate in rad^2 s; ``'degrees'``: the same in deg^2 s
        (:data:`REWARDS`; :attr:`reward_scale` is the factor).
    follow_heading : bool
        False (default): the loads keep the encounter angle ``sea.heading`` whatever the
        heading (the fixed-angle loads of eq 14, the fast path). True: the same source's
        loads follow the ship (:class:`~coursekeeper.waves.turning.TurningLoad`): the
        waves travel towards the earth direction ``sea.heading`` (the encounter angle of
        a ship heading north, ``psi = 0``), and at each RK4 stage the loads are those of
        the encounter angle ``sea.heading - psi`` and the ship's advance along the waves,
        so that a ship that turns meets the sea from its new side.
    """

    metadata = {"render_modes": ["ansi", "rgb_array", "human"], "render_fps": 2}

    def __init__(self, *, sea: SeaState | None = PAPER_SEA, vessel: Vessel = NAVAL_VESSEL,
                 plant: str = "1dof", actuator: RudderActuator | None = None,
                 hull: HullSections | None = None,
                 control_dt: float = 0.5, dt: float = 0.05, episode_s: float = 600.0,
                 initial_error: float = np.deg2rad(10.0), rudder_weight: float = 0.1,
                 heading_noise: float = 0.0, rate_noise: float = 0.0,
                 render_mode: str | None = None, loads_source: str = "auto",
                 engine: str = "auto", wave_filter: WaveFilter | None = None,
                 observation: str = "raw", reward: str = "cost",
                 follow_heading: bool = False):
        if sea is not None and not isinstance(sea, SeaState):
            raise InputError(f"sea must be a SeaState or None, got {sea!r}")
        if not isinstance(vessel, Vessel):
            raise InputError(f"vessel must be a Vessel, got {vessel!r}")
        if wave_filter is not None and not isinstance(wave_filter, WaveFilter):
            raise InputError(f"wave_filter must be a WaveFilter or None, got {wave_filter!r}")
        self.wave_filter = wave_filter
        if not isinstance(follow_heading, (bool, np.bool_)):
            raise InputError(f"follow_heading must be True or False, got {follow_heading!r}")
        self.follow_heading = bool(follow_heading)
        """True when the loads follow the heading (TurningLoads; ``follow_heading``)."""
        self.actuator = RudderActuator() if actuator is None else actuator
        if not isinstance(self.actuator, RudderActuator):
            raise InputError(f"actuator must be a RudderActuator, got {actuator!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise InputError(f"render_mode must be None, 'ansi', 'rgb_array' or 'human', "
                             f"got {render_mode!r}")
        engine = one_of("engine", engine, ENGINES)
        if engine == "numba" and not numba_available():
            raise InputError("engine='numba' needs numba")
        self.engine = "numba" if engine != "numpy" and numba_available() else "numpy"
        """The stepper's engine in use, ``'numba'`` or ``'numpy'``."""
        self.dt = positive("dt", dt)
        self.control_dt = positive("control_dt", control_dt)
        n_sub = int(round(self.control_dt / self.dt))
        if n_sub < 1 or abs(n_sub * self.dt - self.control_dt) > 1e-9 * control_dt:
            raise InputError(f"control_dt must be a whole number of dt={dt!r}, got {control_dt!r}")
        self._n_sub = n_sub
        episode_s = positive("episode_s", episode_s)
        self.max_steps = int(round(episode_s / self.control_dt))
        whole = abs(self.max_steps * self.control_dt - episode_s) <= 1e-9 * episode_s
        if self.max_steps < 1 or not whole:
            raise InputError(f"episode_s must be a whole number (>= 1) of control_dt="
                             f"{self.control_dt!r} s, got {episode_s!r}")
        self.initial_error = non_negative("initial_error", initial_error)
        self.rudder_weight = non_negative("rudder_weight", rudder_weight)
        self.heading_noise = non_negative("heading_noise", heading_noise)
        self.rate_noise = non_negative("rate_noise", rate_noise)
        self.sea, self.vessel, self.render_mode = sea, vessel, render_mode
        own_hull = hull is not None
        if hull is None:  # the packaged table, or a stand-in of the vessel's size
            hull = stand_in_hull(vessel)
        if not isinstance(hull, HullSections):
            raise InputError(f"hull must be HullSections, got {hull!r}")
        self.hull = hull
        from coursekeeper.ship.plant import Plant, check_plant

        if isinstance(plant, Plant):  # the plant door: a user's ship model, the yaw moment
            if self.follow_heading:
                raise InputError("follow_heading needs a built-in plant ('1dof' or '4dof')")
            self.plant, plant = check_plant(plant), "1dof"
        else:
            plant = one_of("plant", plant, ("1dof", "4dof"))
            if plant == "4dof" and vessel != NAVAL_VESSEL:
                raise InputError("plant='4dof' needs the paper's vessel (the truth model's "
                                 "surge and roll coefficients are the naval vessel's)")
            self.plant = (vessel.steering_model() if plant == "1dof"
                          else FourDofVessel(vessel=vessel))
        source = one_of("loads_source", loads_source, ("auto", "strip", "rao", "bem"))
        if source == "auto":
            source = "rao" if vessel == NAVAL_VESSEL and not own_hull else "strip"
        if source == "strip" and plant == "4dof":
            raise InputError("loads_source='strip' gives only the yaw moment; plant='4dof' "
                             "needs 'rao' or 'bem'")
        if source in ("rao", "bem") and vessel != NAVAL_VESSEL:
            raise InputError(f"loads_source={source!r} uses the naval vessel's tables; "
                             "use 'strip' for another vessel")
        self.loads_source = source
        """The simulated ship: eq 9 (SteeringModel), the truth model (FourDofVessel) or a
        user's Plant."""
        limit = self.actuator.max_angle
        self.observation = one_of("observation", observation, OBSERVATIONS)
        self.obs_scale = (None if self.observation == "raw" else
                          np.array([1.0 / HEADING_SCALE, 1.0 / RATE_SCALE, 1.0 / limit]))
        """Factors of the observation's entries (None: raw, SI)."""
        self.reward = one_of("reward", reward, REWARDS)
        self.reward_scale = 1.0 if self.reward == "cost" else (180.0 / math.pi) ** 2
        """Reward over the paper's cost rate ``-(e^2 + lambda delta^2) control_dt`` (rad)."""
        high = np.array([np.pi, MAX_YAW_RATE, limit])
        if self.obs_scale is not None:
            high = high * self.obs_scale
        self.observation_space = spaces.Box(low=-high, high=high, dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.ship = None
        """The :class:`~coursekeeper.engine.stepper.HeldRudderShip` of the current episode."""

    # --- Gymnasium API -----------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """New sea realisation and start; returns ``(observation, info)``.

        Parameters
        ----------
        seed : int, optional
            Seed of the episode's random generator (sea phases, initial heading).
        options : dict, optional
            ``"setpoint"``: heading setpoint, rad (default 0); ``"psi0"``: initial
            heading, rad (default: the setpoint plus a uniform draw within
            ``initial_error``).
        """
        super().reset(seed=seed)
        self.setpoint, psi0, self.load = self._draw_episode(self.np_random, options)
        from coursekeeper.ship.plant import Plant

        if isinstance(self.plant, Plant):
            from coursekeeper.engine.generic import HeldRudderPlant

            self.ship = HeldRudderPlant(self.plant, self.load, self.actuator, dt=self.dt,
                                        psi0=psi0)
        else:
            self.ship = HeldRudderShip(self.plant, self.load, self.actuator, dt=self.dt,
                                       psi0=psi0, engine=self.engine)
        self._steps = 0
        if self.wave_filter is not None:
            self.wave_filter.reset()
        return self._observation(), self._info()

    def _draw_start(self, rng, options):
        """``(setpoint, psi0)`` of a new episode, drawn from ``rng`` (the first draw)."""
        if not options:
            return 0.0, rng.uniform(-self.initial_error, self.initial_error)
        options = dict(options)
        unknown = set(options) - {"psi0", "setpoint"}
        if unknown:
            raise InputError(f"reset options must be 'psi0' and/or 'setpoint', "
                             f"got {sorted(unknown)}")
        setpoint = finite("options.setpoint", options.get("setpoint", 0.0))
        if "psi0" in options:
            return setpoint, finite("options.psi0", options["psi0"])
        return setpoint, setpoint + rng.uniform(-self.initial_error, self.initial_error)

    def _draw_episode(self, rng, options):
        """``(setpoint, psi0, load)`` of a new episode, drawn from ``rng`` (start, then sea)."""
        if self.sea is not None and not self.sea.random_frequencies:
            # only the phases change: the transfer is kept
            setpoint, psi0, phase = self._draw_phases(rng, options)
            return setpoint, psi0, self._loads_with_phases(phase)
        setpoint, psi0 = self._draw_start(rng, options)
        if self.sea is None:
            return setpoint, psi0, None
        return (setpoint, psi0) + (self._loads_of(realise(self.sea, rng)),)

    def _draw_phases(self, rng, options):
        """``(setpoint, psi0, phases)`` of a new episode in a sea of fixed frequencies,
        drawn from ``rng`` in :meth:`_draw_episode`'s order (start, then phases)."""
        setpoint, psi0 = self._draw_start(rng, options)
        return setpoint, psi0, draw_phases(self.sea, rng)

    def _loads_with_phases(self, phase):
        """The episode's loads for the sea's fixed components with the random ``phase``.

        The loads of one realisation (:meth:`_loads_of`) with their phases replaced: the
        same numbers as computing them afresh (the transfer functions depend on the
        frequencies only; tested), without the table look-ups.
        """
        if getattr(self, "_template", None) is None:
            self._template = self._loads_of(realise(self.sea, np.random.default_rng(0)))
        t = self._template
        if not isinstance(t, dict):  # a WaveLoad, or a TurningLoad (follow_heading)
            return t.with_phases(phase)
        return {k: w.with_phases(phase) for k, w in t.items()}

    def _loads_of(self, components):
        """The plant's wave loads of one sea realisation (yaw moment, or the truth's three;
        with ``follow_heading`` the TurningLoad of the same source)."""
        if self.follow_heading:
            from coursekeeper.waves.turning import strip_turning_load, table_turning_loads

            chi = self.sea.heading  # the waves' earth direction: beta on the course psi = 0
            if self.loads_source == "strip":
                return strip_turning_load(components, chi, self.vessel.speed, self.hull,
                                          rho=self.vessel.rho, g=self.vessel.g)
            from coursekeeper.waves.bem import default_bem_table

            table = default_bem_table() if self.loads_source == "bem" else None
            dofs = CHANNELS if isinstance(self.plant, FourDofVessel) else ("yaw",)
            return table_turning_loads(components, chi, self.vessel.speed, table, dofs=dofs)
        if self.loads_source in ("rao", "bem"):
            from coursekeeper.waves.bem import bem_wave_loads

            make = rao_wave_loads if self.loads_source == "rao" else bem_wave_loads
            loads = make(components, self.sea.heading, self.vessel.speed)
            if isinstance(self.plant, FourDofVessel):  # sway, roll and yaw, shared phases
                return loads
            return loads["yaw"]
        return strip_wave_load(components, self.sea.heading, self.vessel.speed, self.hull,
                               rho=self.vessel.rho, g=self.vessel.g)  # yaw moment, eq 14

    def _observe(self, psi, r, rudder, setpoint, rng) -> np.ndarray:
        """The observation of a ship state, with the sensor noise drawn from ``rng``.

        Floats, or arrays of ships with one generator each in ``rng`` (the same
        numbers either way: elementwise arithmetic, the noise drawn generator by
        generator in the same order).
        """
        if self.heading_noise or self.rate_noise:
            if isinstance(rng, list):
                noise = np.array([(g.standard_normal(), g.standard_normal()) for g in rng])
                psi = psi + self.heading_noise * noise[:, 0]
                r = r + self.rate_noise * noise[:, 1]
            else:
                psi += self.heading_noise * rng.standard_normal()
                r += self.rate_noise * rng.standard_normal()
        if isinstance(rng, list):
            return np.stack([wrap(psi - setpoint), np.minimum(np.maximum(r, -MAX_YAW_RATE),
                                                              MAX_YAW_RATE), rudder], axis=1)
        return np.array([_wrap(psi - setpoint), min(max(r, -MAX_YAW_RATE), MAX_YAW_RATE),
                         rudder])

    def _reward(self, psi, rudder, setpoint):
        """``-(e^2 + rudder_weight delta^2) control_dt`` on the true heading error.

        Floats, or arrays of ships (elementwise, the same numbers).
        """
        e = wrap(psi - setpoint) if isinstance(psi, np.ndarray) else _wrap(psi - setpoint)
        cost = -(e * e + self.rudder_weight * rudder * rudder) * self.control_dt
        return cost if self.reward_scale == 1.0 else cost * self.reward_scale

    def step(self, action):
        """Hold the rudder order for ``control_dt``; returns the Gymnasium 5-tuple.

        Parameters
        ----------
        action : array_like, shape (1,)
            Rudder order as a fraction of the rudder limit, in ``[-1, 1]`` (clipped): one
            finite real number, shape ``(1,)`` or a scalar (text, booleans and other
            shapes are refused).
        """
        if self.ship is None:
            raise RuntimeError("call reset() before step()")
        a = checked_action(action)
        ship = self.ship
        ship.order[0] = min(max(float(a[0]), -1.0), 1.0) * self.actuator.max_angle
        ship.advance_steps(self._n_sub)
        self._steps += 1
        reward = self._reward(ship.psi, ship.rudder, self.setpoint)
        truncated = self._steps >= self.max_steps
        return self._observation(), reward, False, truncated, self._info()

    def render(self):
        """The current state as ``render_mode`` asks (module docstring).

        ``'ansi'``: one line (time, heading error, yaw rate and rudder, in degrees);
        ``'rgb_array'``: the top view, ``(RENDER_SIZE, RENDER_SIZE, 3)`` uint8;
        ``'human'``: the top view in a window (returns None).
        """
        if self.render_mode is None or self.ship is None:
            return None
        if self.render_mode in ("rgb_array", "human"):
            beta = None if self.sea is None else self.sea.heading
            if beta is not None and self.follow_heading:  # the waves keep their direction
                beta = beta - self.ship.psi
            image = top_view(self.ship.psi, self.setpoint, self.ship.rudder, beta)
            if self.render_mode == "rgb_array":
                return image
            self._show(image)
            return None
        ship = self.ship  # the true state (no sensor noise drawn, no filter stepped)
        e, r, delta = np.rad2deg([_wrap(ship.psi - self.setpoint), ship.r, ship.rudder])
        return (f"t={self._steps * self.control_dt:7.1f} s  error={e:+7.2f} deg  "
                f"r={r:+6.3f} deg/s  rudder={delta:+6.2f} deg")

    def _show(self, image):
        import matplotlib.pyplot as plt

        if getattr(self, "_window", None) is None:
            plt.ion()
            fig, ax = plt.subplots(figsize=(3, 3))
            ax.set_axis_off()
            self._window = (fig, ax.imshow(image))
        fig, artist = self._window
        artist.set_data(image)
        fig.canvas.draw_idle()
        fig.canvas.flush_events()

    def close(self):
        """Close the ``'human'`` window, if any."""
        if getattr(self, "_window", None) is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None

    # --- internals -------------------------------------------------------------------
    def _observation(self) -> np.ndarray:
        obs = self._observe(self.ship.psi, self.ship.r, self.ship.rudder, self.setpoint,
                            self.np_random)
        if self.wave_filter is not None:
            # the measured heading (setpoint + the noisy error) and rate go through the filter
            psi_lf, r_lf = self.wave_filter.step(self.ship.t, self.setpoint + float(obs[0]),
                                                 float(obs[1]), self.ship.rudder)
            obs = np.array([_wrap(psi_lf - self.setpoint),
                            min(max(r_lf, -MAX_YAW_RATE), MAX_YAW_RATE), obs[2]])
        return obs if self.obs_scale is None else obs * self.obs_scale

    def _info(self) -> dict:
        return {"t": self.ship.t, "psi": self.ship.psi, "psi_d": self.setpoint,
                "d": self.ship.wave_moment, "delta_cmd": self.ship.rudder_order}


__all__ = ["HEADING_SCALE", "MAX_YAW_RATE", "OBSERVATIONS", "PAPER_SEA", "RATE_SCALE", "REWARDS",
           "checked_action",
           "CourseKeepingEnv"]
