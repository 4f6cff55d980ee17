"""A Gymnasium environment: keep the naval vessel on course in an irregular sea.

``CourseKeepingEnv`` is the paper's closed loop with the autopilot taken out: the
agent is the autopilot. It sees the heading error, the yaw rate and the rudder
angle reached, and orders a rudder angle; the plant is eq 9 (the 1-DOF steering
model of :mod:`coursekeeper.steering`) under the wave yaw moment of eq 14, the
twin rudders saturate at their limit, and optional rudder machinery adds a rate
limit and a lag. Everything is SI and radians.

Dynamics
    Between two actions (every ``control_dt`` seconds, zero-order hold) the plant,
    the machinery and the heading are integrated by fixed-step RK4 at ``dt``
    (:class:`~coursekeeper.stepper.HeldRudderShip`: the kernels of
    :mod:`coursekeeper.closed_loop`, the same functions as every other engine of
    the package, and the wave moment advanced by its phase recurrence).

Observation, ``Box(3,)`` float64
    ``[wrap(psi - psi_d) (rad, [-pi, pi)), r (rad/s, within +-1), delta (rad, applied)]``.

Action, ``Box(1,)`` float32 in ``[-1, 1]``
    Rudder order as a fraction of the rudder limit (35 deg); values outside are
    clipped, so the rudder never exceeds its limit.

Reward
    ``-(e^2 + rudder_weight delta^2) control_dt`` with the heading error ``e`` and
    the applied rudder ``delta`` (rad) at the end of the step: the return of an
    episode approximates ``-(J_yaw + rudder_weight J_rudder)``, the paper's yaw and
    rudder costs ``J = integral of e^2 (resp. delta^2) dt`` (Table 1).

Episode
    :meth:`reset` draws a new sea realisation (``sea``, with the environment's
    seeded generator: the same seed gives the same sea and start) and an initial
    heading error uniform in ``+-initial_error`` (rad); the episode is truncated
    after ``episode_s`` seconds; it never terminates (there is no failure state).
    ``options={"psi0": ..., "setpoint": ...}`` (rad) fixes the start instead.

Rendering
    ``render_mode="ansi"`` returns one line of text per step.

Example
-------
>>> import gymnasium
>>> import coursekeeper.gym_env  # registers "coursekeeper/CourseKeeping-v0"
>>> env = gymnasium.make("coursekeeper/CourseKeeping-v0")
>>> obs, info = env.reset(seed=1)
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .actuator import RudderActuator
from .hull import HullSections, naval_vessel_sections, parametric_hull
from .sea import realise
from .spectra import SeaState
from .stepper import HeldRudderShip
from .strip import strip_wave_load
from .units import wrap_angle
from .validation import finite, non_negative, positive
from .vessel import NAVAL_VESSEL, Vessel

ENV_ID = "coursekeeper/CourseKeeping-v0"

PAPER_SEA = SeaState()
"""The paper's sea (ITTC, Hs 4 m, T1 8 s, 135 deg, 60 components): the default."""

MAX_YAW_RATE = 1.0
"""Bound of the yaw-rate observation, rad/s (57 deg/s: far beyond any ship's turn;
the observation is clipped to it so that it always lies in the space)."""


class CourseKeepingEnv(gym.Env):
    """Course keeping of the naval vessel in waves, as a Gymnasium environment.

    Parameters
    ----------
    sea : SeaState or None
        Sea state of every episode (the paper's ITTC Hs 4 m, T1 8 s, 135 deg by
        default); None for calm water.
    vessel : Vessel
        The ship (the paper's naval vessel at 15 kn).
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
        Episode length, s.
    initial_error : float
        Half-width of the uniform initial heading error, rad.
    rudder_weight : float
        Weight ``lambda`` of the rudder term of the reward (dimensionless, >= 0).
    heading_noise, rate_noise : float
        Standard deviations of white Gaussian noise on the observed heading error
        (rad) and yaw rate (rad/s), as a gyrocompass and a rate gyro would add
        (0: exact observations). The reward uses the true heading error.
    render_mode : {None, 'ansi'}
    """

    metadata = {"render_modes": ["ansi"], "render_fps": 2}

    def __init__(self, *, sea: SeaState | None = PAPER_SEA, vessel: Vessel = NAVAL_VESSEL,
                 actuator: RudderActuator | None = None, hull: HullSections | None = None,
                 control_dt: float = 0.5, dt: float = 0.05, episode_s: float = 600.0,
                 initial_error: float = np.deg2rad(10.0), rudder_weight: float = 0.1,
                 heading_noise: float = 0.0, rate_noise: float = 0.0,
                 render_mode: str | None = None):
        if sea is not None and not isinstance(sea, SeaState):
            raise ValueError(f"sea must be a SeaState or None, got {sea!r}")
        if not isinstance(vessel, Vessel):
            raise ValueError(f"vessel must be a Vessel, got {vessel!r}")
        self.actuator = RudderActuator() if actuator is None else actuator
        if not isinstance(self.actuator, RudderActuator):
            raise ValueError(f"actuator must be a RudderActuator, got {actuator!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'ansi', got {render_mode!r}")
        self.dt = positive("dt", dt)
        self.control_dt = positive("control_dt", control_dt)
        self.n_sub = int(round(self.control_dt / self.dt))
        if self.n_sub < 1 or abs(self.n_sub * self.dt - self.control_dt) > 1e-9 * control_dt:
            raise ValueError(f"control_dt must be a whole number of dt={dt!r}, got {control_dt!r}")
        self.max_steps = int(round(positive("episode_s", episode_s) / self.control_dt))
        self.initial_error = non_negative("initial_error", initial_error)
        self.rudder_weight = non_negative("rudder_weight", rudder_weight)
        self.heading_noise = non_negative("heading_noise", heading_noise)
        self.rate_noise = non_negative("rate_noise", rate_noise)
        self.sea, self.vessel, self.render_mode = sea, vessel, render_mode
        if hull is None and vessel == NAVAL_VESSEL:
            hull = naval_vessel_sections()
        elif hull is None:  # level floating: the centre of buoyancy under the CG
            hull = parametric_hull(vessel.lpp, vessel.beam, vessel.draught, vessel.displacement,
                                   x_origin_from_ap=vessel.lcg - vessel.xg,
                                   lcb_from_ap=vessel.lcg, name="vessel parametric")
        if not isinstance(hull, HullSections):
            raise ValueError(f"hull must be HullSections, got {hull!r}")
        self.hull = hull
        self.plant = vessel.steering_model()
        limit = self.actuator.max_angle
        self.observation_space = spaces.Box(
            low=np.array([-np.pi, -MAX_YAW_RATE, -limit]),
            high=np.array([np.pi, MAX_YAW_RATE, limit]), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.ship = None
        """The :class:`~coursekeeper.stepper.HeldRudderShip` of the current episode."""

    # --- Gymnasium API -----------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """New sea realisation and start; returns ``(observation, info)``."""
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"psi0", "setpoint"}
        if unknown:
            raise ValueError(f"reset options must be 'psi0' and/or 'setpoint', "
                             f"got {sorted(unknown)}")
        self.setpoint = finite("options.setpoint", options.get("setpoint", 0.0))
        if "psi0" in options:
            psi0 = finite("options.psi0", options["psi0"])
        else:
            psi0 = self.setpoint + self.np_random.uniform(-self.initial_error, self.initial_error)
        self.load = None if self.sea is None else strip_wave_load(
            realise(self.sea, self.np_random), self.sea.heading, self.vessel.speed, self.hull,
            rho=self.vessel.rho, g=self.vessel.g)  # the episode's wave yaw moment, eq 14
        self.ship = HeldRudderShip(self.plant, self.load, self.actuator, dt=self.dt, psi0=psi0)
        self._steps = 0
        return self._observation(), self._info()

    def step(self, action):
        """Hold the rudder order for ``control_dt``; returns the Gymnasium 5-tuple."""
        if self.ship is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.size != 1 or not np.isfinite(a[0]):
            raise ValueError(f"action must be one finite number, got {action!r}")
        order = float(np.clip(a[0], -1.0, 1.0)) * self.actuator.max_angle
        self.ship.advance(order, self.control_dt)
        self._steps += 1
        e = float(wrap_angle(self.ship.psi - self.setpoint))
        delta = self.ship.rudder
        reward = -(e * e + self.rudder_weight * delta * delta) * self.control_dt
        truncated = self._steps >= self.max_steps
        return self._observation(), reward, False, truncated, self._info()

    def render(self):
        """One line: time, heading error, yaw rate and rudder, in degrees."""
        if self.render_mode != "ansi" or self.ship is None:
            return None
        e, r, delta = np.rad2deg(self._observation())
        return (f"t={self._steps * self.control_dt:7.1f} s  error={e:+7.2f} deg  "
                f"r={r:+6.3f} deg/s  rudder={delta:+6.2f} deg")

    # --- internals -------------------------------------------------------------------
    def _observation(self) -> np.ndarray:
        psi, r = self.ship.psi, self.ship.r
        if self.heading_noise or self.rate_noise:  # sensors, from the episode's generator
            psi += self.heading_noise * self.np_random.standard_normal()
            r += self.rate_noise * self.np_random.standard_normal()
        e = float(wrap_angle(psi - self.setpoint))
        r = min(max(r, -MAX_YAW_RATE), MAX_YAW_RATE)
        return np.array([e, r, self.ship.rudder])

    def _info(self) -> dict:
        return {"t": self.ship.t, "psi": self.ship.psi, "psi_d": self.setpoint, "d": self.ship.d,
                "delta_cmd": self.ship.order}


gym.register(id=ENV_ID, entry_point="coursekeeper.gym_env:CourseKeepingEnv")
