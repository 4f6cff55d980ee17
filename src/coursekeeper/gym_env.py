"""A Gymnasium environment: keep the naval vessel on course in an irregular sea.

``CourseKeepingEnv`` is the paper's closed loop with the autopilot taken out: the
agent is the autopilot. It sees the heading error, the yaw rate and the rudder
angle reached, and orders a rudder angle; the plant is eq 9 (the 1-DOF steering
model of :mod:`coursekeeper.ship.steering`) under the wave yaw moment of eq 14, the
twin rudders saturate at their limit, and optional rudder machinery adds a rate
limit and a lag. Everything is SI and radians.

Dynamics
    Between two actions (every ``control_dt`` seconds, zero-order hold) the plant,
    the machinery and the heading are integrated by fixed-step RK4 at ``dt``
    (:class:`~coursekeeper.engine.stepper.HeldRudderShip`: the kernels of
    :mod:`coursekeeper.engine.closed_loop`, the same functions as every other engine of
    the package, and the wave moment advanced by its phase recurrence).

Observation, ``Box(3,)`` float64
    ``[wrap(psi - psi_d) (rad, [-pi, pi)), r (rad/s, within +-1), delta (rad, applied)]``
    (``observation="raw"``, the default); ``observation="scaled"`` divides them by
    :data:`HEADING_SCALE` (1 deg), :data:`RATE_SCALE` (0.25 deg/s) and the rudder limit,
    so that in the paper's sea each is of order 1.

Action, ``Box(1,)`` float32 in ``[-1, 1]``
    Rudder order as a fraction of the rudder limit (35 deg); values outside are
    clipped, so the rudder never exceeds its limit.

Reward
    ``-(e^2 + rudder_weight delta^2) control_dt`` with the heading error ``e`` and
    the applied rudder ``delta`` (rad) at the end of the step: the return of an
    episode approximates ``-(J_yaw + rudder_weight J_rudder)``, the paper's yaw and
    rudder costs ``J = integral of e^2 (resp. delta^2) dt`` (Table 1)
    (``reward="cost"``, the default); ``reward="degrees"`` is the same in deg^2 s
    (times ``(180/pi)^2``: the same task, rewards of order 1 instead of 1e-4).

Defaults chosen by training
    ``observation="raw"`` and ``reward="cost"`` are the defaults because they trained
    best: PPO (Stable-Baselines3, 64 ships, 5e5 env-steps, training seeds 0-2 for each
    of the four combinations) evaluated on 16 held-out seas gave mean returns (cost
    units) raw/cost -0.155 +- 0.009, scaled/cost -0.158 +- 0.002, scaled/degrees
    -0.162 +- 0.010, raw/degrees -0.280 +- 0.120 (``examples/train_ppo.py --compare``;
    the table is in the README's reinforcement-learning section). The scaled
    observation is within the training-seed spread of the raw one and stays behind it
    at 1e6 env-steps (raw -0.1197 +- 0.0004, scaled -0.1227 +- 0.0061); the reward in
    degrees squared is worse with either.

Stable-Baselines3
    ``make_vec_env(ENV_ID, n_envs=...)`` works on the registered id (SB3's ``check_env``
    passes without a warning); :func:`make_sb3_vec_env` gives the fast vector
    environment as an SB3 ``VecEnv`` (:class:`SB3VecEnv`, SAME_STEP autoreset).

Episode
    :meth:`reset` draws a new sea realisation (``sea``, with the environment's
    seeded generator: the same seed gives the same sea and start) and an initial
    heading error uniform in ``+-initial_error`` (rad); the episode is truncated
    after ``episode_s`` seconds; it never terminates (there is no failure state).
    ``options={"psi0": ..., "setpoint": ...}`` (rad) fixes the start instead.

Rendering
    ``render_mode="ansi"`` returns one line of text per step; ``"rgb_array"`` a
    top view, ``(RENDER_SIZE, RENDER_SIZE, 3)`` uint8, north up: the hull (white, bow
    marked) on its heading, the setpoint (green line), the rudder (red, at the stern)
    and the waves' direction of travel (yellow arrow, top left), drawn with numpy
    (a few hundred microseconds a frame); ``"human"`` shows that image in a
    matplotlib window (matplotlib needed; drawing stays numpy).

Example
-------
>>> import gymnasium
>>> import coursekeeper.gym_env  # registers "coursekeeper/CourseKeeping-v0"
>>> env = gymnasium.make("coursekeeper/CourseKeeping-v0")
>>> obs, info = env.reset(seed=1)
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""

from __future__ import annotations

import copy
import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector.utils import batch_space

from coursekeeper.autopilots.wave_filter import WaveFilter
from coursekeeper.engine.closed_loop import ACT_DYN, ACT_MAX, RESYNC_EVERY
from coursekeeper.engine.stepper import CHANNELS, ENGINES, HeldRudderFleet, HeldRudderShip
from coursekeeper.numerics.jit import numba_available
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.hull import HullSections, stand_in_hull
from coursekeeper.ship.truth import FourDofVessel
from coursekeeper.ship.vessel import NAVAL_VESSEL, Vessel
from coursekeeper.units import INV_TWO_PI, TWO_PI, wrap
from coursekeeper.validation import InputError, finite, non_negative, one_of, per_ship, positive
from coursekeeper.waves.rao import rao_wave_loads
from coursekeeper.waves.sea import draw_phases, realise
from coursekeeper.waves.spectra import SeaState
from coursekeeper.waves.strip import strip_wave_load

ENV_ID = "coursekeeper/CourseKeeping-v0"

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

RENDER_SIZE = 128
"""Side of the ``rgb_array`` top view, pixels."""

_GRID = np.mgrid[0:RENDER_SIZE, 0:RENDER_SIZE].astype(float) + 0.5  # pixel centres (row, col)
_WATER = np.array([20, 60, 110], dtype=np.uint8)


def _screen(angle):
    """Unit screen vector ``(row, col)`` of a compass direction (rad, north up, clockwise)."""
    return np.array([-math.cos(angle), math.sin(angle)])


def _segment(image, a, b, colour, width=1.5):
    """Paint the pixels within ``width`` of the segment ``a``-``b`` (``(row, col)``)."""
    lo = np.floor(np.minimum(a, b) - width - 1).astype(int).clip(0, RENDER_SIZE)
    hi = np.ceil(np.maximum(a, b) + width + 1).astype(int).clip(0, RENDER_SIZE)
    rows, cols = _GRID[0, lo[0]:hi[0], lo[1]:hi[1]], _GRID[1, lo[0]:hi[0], lo[1]:hi[1]]
    d = b - a
    t = np.clip(((rows - a[0]) * d[0] + (cols - a[1]) * d[1]) / max(d @ d, 1e-12), 0.0, 1.0)
    near = (rows - a[0] - t * d[0]) ** 2 + (cols - a[1] - t * d[1]) ** 2 <= width * width
    image[lo[0]:hi[0], lo[1]:hi[1]][near] = colour


def _polygon(image, points, colour):
    """Fill a convex polygon (vertices ``(row, col)`` in order)."""
    inside = np.ones(_GRID.shape[1:], dtype=bool)
    sense = None
    for p, q in zip(points, np.roll(points, -1, axis=0), strict=True):
        cross = (q[0] - p[0]) * (_GRID[1] - p[1]) - (q[1] - p[1]) * (_GRID[0] - p[0])
        if sense is None:
            sense = 1.0 if np.sum(cross > 0) >= np.sum(cross < 0) else -1.0
        inside &= sense * cross >= 0.0
    image[inside] = colour


def top_view(psi: float, setpoint: float, rudder: float, wave_heading=None) -> np.ndarray:
    """Top view of the ship, north up: ``(RENDER_SIZE, RENDER_SIZE, 3)`` uint8.

    Parameters
    ----------
    psi : float
        Heading, rad (compass: clockwise from north, the image's up).
    setpoint : float
        Heading setpoint, rad (a green line from the centre).
    rudder : float
        Rudder angle reached, rad (a red line at the stern; positive turns the bow
        to starboard, so the blade's trailing edge swings to port).
    wave_heading : float, optional
        Encounter angle ``beta`` of the sea, rad (:class:`~coursekeeper.waves.spectra.SeaState`):
        the waves travel along ``psi + beta`` (yellow arrow, top left); None: calm.
    """
    image = np.empty((RENDER_SIZE, RENDER_SIZE, 3), dtype=np.uint8)
    image[:] = _WATER
    centre = np.full(2, RENDER_SIZE / 2.0)
    fwd, stbd = _screen(psi), _screen(psi + 0.5 * math.pi)
    half_l, half_b = 0.36 * RENDER_SIZE, 0.06 * RENDER_SIZE
    _segment(image, centre, centre + 0.48 * RENDER_SIZE * _screen(setpoint), (60, 200, 90), 1.0)
    hull = np.array([centre + half_l * fwd,  # bow
                     centre + 0.55 * half_l * fwd + half_b * stbd,
                     centre - half_l * fwd + half_b * stbd,
                     centre - half_l * fwd - half_b * stbd,
                     centre + 0.55 * half_l * fwd - half_b * stbd])
    _polygon(image, hull, (235, 235, 235))
    _segment(image, centre + 0.55 * half_l * fwd, centre + half_l * fwd, (40, 40, 40), 1.0)
    stern = centre - half_l * fwd
    _segment(image, stern, stern + 0.12 * RENDER_SIZE * _screen(psi + math.pi - rudder),
             (230, 50, 40), 1.5)
    if wave_heading is not None:
        tip, d = np.array([18.0, 18.0]), _screen(psi + wave_heading)
        _segment(image, tip - 12.0 * d, tip + 12.0 * d, (240, 210, 40), 1.0)
        for side in (0.6, -0.6):
            _segment(image, tip + 12.0 * d, tip + 12.0 * d - 6.0 * _screen(psi + wave_heading
                                                                          + side), (240, 210, 40),
                     1.0)
    return image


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
    plant : {'1dof', '4dof'}
        Eq 9 under the strip-theory yaw moment, or the surge-sway-roll-yaw truth
        model (:class:`~coursekeeper.ship.truth.FourDofVessel`) under the RAO table's
        sway, roll and yaw loads of the same sea (the paper's vessel only).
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
    render_mode : {None, 'ansi', 'rgb_array', 'human'}
        Text line, top-view image, or that image in a window (module docstring).
    loads_source : {'auto', 'strip', 'rao', 'bem'}
        Wave-load source: ``'auto'`` is the VERES RAO table for the paper's vessel
        (both plants; its moments moved from the CG to the body origin,
        :func:`coursekeeper.waves.rao.default_force_rao`) and the strip moment for another vessel or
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
        self.max_steps = int(round(positive("episode_s", episode_s) / self.control_dt))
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
        plant = one_of("plant", plant, ("1dof", "4dof"))
        if plant == "4dof" and vessel != NAVAL_VESSEL:
            raise InputError("plant='4dof' needs the paper's vessel (the truth model's surge and "
                             "roll coefficients are the naval vessel's)")
        self.plant = vessel.steering_model() if plant == "1dof" else FourDofVessel(vessel=vessel)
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
        """The simulated ship: eq 9 (SteeringModel) or the truth model (FourDofVessel)."""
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
        self.ship = HeldRudderShip(self.plant, self.load, self.actuator, dt=self.dt, psi0=psi0,
                                   engine=self.engine)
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
            Rudder order as a fraction of the rudder limit, in ``[-1, 1]`` (clipped).
        """
        if self.ship is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.size != 1 or not math.isfinite(a[0]):
            raise InputError(f"action must be one finite number, got {action!r}")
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


def _fleet_observe(state, order, i_r, i_psi, i_delta, max_angle, dyn, setpoints, weight,
                   control_dt, reward_scale, scale, obs, rewards):
    """Observations and rewards of every ship, without sensor noise (compiled, no fastmath).

    The IEEE operations of :meth:`CourseKeepingEnv._observe`, ``_reward`` and
    :func:`~coursekeeper.engine.closed_loop.applied_rudder` in the same order, ship by
    ship, into ``obs`` (ships, 3) and ``rewards`` (ships,): the same numbers bit for bit.
    ``scale`` (3,) multiplies the observation unless its first entry is 0.
    """
    for i in range(state.shape[0]):
        x = state[i, i_delta] * dyn + order[i] * (1.0 - dyn)
        rudder = min(max(x, -max_angle), max_angle)
        angle = state[i, i_psi] - setpoints[i]
        e = angle - TWO_PI * np.floor((angle + np.pi) * INV_TWO_PI)
        cost = -(e * e + weight * rudder * rudder) * control_dt
        rewards[i] = cost if reward_scale == 1.0 else cost * reward_scale
        r = min(max(state[i, i_r], -MAX_YAW_RATE), MAX_YAW_RATE)
        if scale[0] != 0.0:
            obs[i, 0], obs[i, 1], obs[i, 2] = e * scale[0], r * scale[1], rudder * scale[2]
        else:
            obs[i, 0], obs[i, 1], obs[i, 2] = e, r, rudder


def _fleet_orders(actions, max_angle, order):
    """Rudder orders (rad) of every ship from the actions (ships, 1) into ``order``, if all
    are finite.

    ``min(max(a, -1), 1) max_angle`` in double precision (compiled, no fastmath; float32
    actions are widened exactly first); returns False, leaving ``order`` unchanged, when
    an action is not finite.
    """
    for i in range(actions.shape[0]):
        if not np.isfinite(actions[i, 0]):
            return False
    for i in range(actions.shape[0]):
        order[i] = min(max(np.float64(actions[i, 0]), -1.0), 1.0) * max_angle
    return True


# the vector step's settings, packed into one float and one int array (one argument each)
S_MAX_ORDER, S_DT, S_MAX_ANGLE, S_DYN, S_WEIGHT, S_CONTROL_DT, S_REWARD_SCALE, S_SCALE = range(8)
N_STEP_SETTINGS = S_SCALE + 3
I_N_SUB, I_STEP0, I_RESYNC, I_R, I_PSI, I_DELTA, I_MAX_STEPS = range(7)

# the compiled parts the vector steps call, bound by _compiled_step() before they compile
_OBSERVE_C = _ORDERS_C = _AFTER_C = _ADVANCE_1DOF = _ADVANCE_4DOF = None


def _after_advance(state, order, loads, setpoints, steps, real, ints, obs, rewards, truncated,
                   info):
    """The step's outputs after the fleet moved (compiled): the number truncated.

    Observations and rewards (:func:`_fleet_observe`), each ship's step count plus one
    and its truncation flag, and the infos' rows ``psi, psi_d, d, delta_cmd`` into
    ``info`` (4, ships).
    """
    _OBSERVE_C(state, order, ints[I_R], ints[I_PSI], ints[I_DELTA], real[S_MAX_ANGLE],
               real[S_DYN], setpoints, real[S_WEIGHT], real[S_CONTROL_DT],
               real[S_REWARD_SCALE], real[S_SCALE:], obs, rewards)
    count = 0
    yaw = loads.shape[0] - 1
    for i in range(state.shape[0]):
        steps[i] += 1
        truncated[i] = steps[i] >= ints[I_MAX_STEPS]
        count += truncated[i]
        info[0, i] = state[i, ints[I_PSI]]
        info[1, i] = setpoints[i]
        info[2, i] = loads[yaw, i]
        info[3, i] = order[i]
    return count


def _vector_step_1dof(actions, plant_a, act_a, order, state, tab, par, loads, setpoints, steps,
                      real, ints, obs, rewards, truncated, info):
    """One vector step of eq 9's fleet in one compiled call: -1 if an action is not
    finite (nothing moved), else the number of ships truncated (:func:`_after_advance`)."""
    if not _ORDERS_C(actions, real[S_MAX_ORDER], order):
        return -1
    _ADVANCE_1DOF(plant_a, act_a, order, state, tab, par, loads, ints[I_N_SUB], ints[I_STEP0],
                  ints[I_RESYNC], real[S_DT])
    return _AFTER_C(state, order, loads, setpoints, steps, real, ints, obs, rewards,
                    truncated, info)


def _vector_step_4dof(actions, plant_a, act_a, order, state, tab, par, loads, setpoints, steps,
                      real, ints, obs, rewards, truncated, info):
    """:func:`_vector_step_1dof` for the truth model's fleet."""
    if not _ORDERS_C(actions, real[S_MAX_ORDER], order):
        return -1
    _ADVANCE_4DOF(plant_a, act_a, order, state, tab, par, loads, ints[I_N_SUB], ints[I_STEP0],
                  ints[I_RESYNC], real[S_DT])
    return _AFTER_C(state, order, loads, setpoints, steps, real, ints, obs, rewards,
                    truncated, info)


_STEP_DISPATCHERS: dict = {}  # the vector step of each plant (truth: bool), numba's
_STEP_ENTRIES: dict = {}  # its entry points by (plant, action dtype)
_F64, _F32 = np.dtype(np.float64), np.dtype(np.float32)  # action dtypes taken as they are


def _compiled_parts(truth: bool):
    """The vector step's parts for a plant compiled and bound to the module names its
    source calls; returns the step's dispatcher (cached on disk)."""
    global _OBSERVE_C, _ORDERS_C, _AFTER_C, _ADVANCE_1DOF, _ADVANCE_4DOF
    if truth not in _STEP_DISPATCHERS:
        from coursekeeper.engine.stepper import fleet_loop
        from coursekeeper.numerics import jit

        if _OBSERVE_C is None:
            _OBSERVE_C = jit.njit(_fleet_observe, fastmath=False)
            _ORDERS_C = jit.njit(_fleet_orders, fastmath=False)
            _AFTER_C = jit.njit(_after_advance, fastmath=False)
        if truth:
            _ADVANCE_4DOF = fleet_loop(True)
        else:
            _ADVANCE_1DOF = fleet_loop(False)
        _STEP_DISPATCHERS[truth] = jit.njit(_vector_step_4dof if truth else _vector_step_1dof,
                                            fastmath=False)
    return _STEP_DISPATCHERS[truth]


def _compiled_step(truth: bool, dtype=_F64):
    """The vector step of a plant for actions of ``dtype``, compiled for the arrays of
    :meth:`CourseKeepingVectorEnv._advance_compiled`: its entry point, called without
    numba's type dispatch (about half a microsecond for its 16 arguments)."""
    key = (truth, np.dtype(dtype))
    if key not in _STEP_ENTRIES:
        from coursekeeper.numerics import jit

        numba = jit.import_numba()
        f1, f2, f4 = numba.float64[::1], numba.float64[:, ::1], numba.float64[:, :, :, ::1]
        i1 = numba.int64[::1]
        sig = (numba.from_dtype(key[1])[:, ::1], f1, f1, f1, f2, f4, f4, f2, f1, i1, f1, i1,
               f2, f1, numba.boolean[::1], f2)
        _STEP_ENTRIES[key] = _compiled_parts(truth).compile(sig)
    return _STEP_ENTRIES[key]


class _StepEntries(dict):
    """The compiled vector step's entry points of a plant by action dtype, each compiled
    on its first use (:func:`_compiled_step`)."""

    def __init__(self, truth: bool):
        super().__init__()
        self.truth = truth
        _compiled_parts(truth)  # the observation is compiled too, for the resets

    def __missing__(self, dtype):
        entry = self[dtype] = _compiled_step(self.truth, dtype)
        return entry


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
        When a truncated environment restarts (above).
    **settings
        As :class:`CourseKeepingEnv` (sea, vessel, actuator, control_dt, dt, ...). With a
        ``wave_filter`` every ship observes through its own filter of the same settings,
        reset with its episode (a Python step per ship: the compiled observation is for
        the unfiltered, noise-free case).
    """

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 8, autoreset_mode="next_step", **settings):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise InputError(f"num_envs must be a positive integer, got {num_envs!r}")
        modes = {"next_step": gym.vector.AutoresetMode.NEXT_STEP,
                 "same_step": gym.vector.AutoresetMode.SAME_STEP}
        mode = autoreset_mode.value if isinstance(autoreset_mode, gym.vector.AutoresetMode) \
            else autoreset_mode
        self.autoreset_mode = modes[one_of("autoreset_mode", mode, tuple(modes))]
        """Gymnasium's autoreset mode of this environment (NEXT_STEP or SAME_STEP)."""
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        settings.pop("render_mode", None)
        self.env = CourseKeepingEnv(**settings)  # settings checked once; spaces; the helpers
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
        try:
            a = np.ascontiguousarray(actions, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"actions must be {n} finite numbers, got {actions!r}") from None
        if a.size != n:
            raise InputError(f"actions must be {n} finite numbers, got {actions!r}")
        return a.reshape(n, 1)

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
            _OBSERVE_C(f.state, f.order, f.i_r, f.i_psi, f.i_delta, real[S_MAX_ANGLE],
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

    def _observations(self) -> np.ndarray:
        return self._observe_all()[0]

    def _infos(self) -> dict:
        return {"psi": self.fleet.psi_all.copy(), "psi_d": self._setpoints.copy(),
                "d": self.fleet.d.copy(), "delta_cmd": self.fleet.order.copy()}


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
        """Top views of every ship (:func:`top_view`), ``(RENDER_SIZE, RENDER_SIZE, 3)`` uint8."""
        fleet, env = self.venv.fleet, self.venv.env
        if fleet is None:
            return [None] * self.num_envs
        beta = None if env.sea is None else env.sea.heading
        return [top_view(float(fleet.psi_all[i]), float(self.venv.setpoints[i]),
                         float(fleet.rudder[i]), beta) for i in range(self.num_envs)]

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
    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError:
        return SB3VecEnv(num_envs, **settings)
    if "VecEnv" not in _SB3_CLASSES:
        _SB3_CLASSES["VecEnv"] = type("SB3VecEnv", (SB3VecEnv, VecEnv),
                                      {"__module__": __name__, "__doc__": SB3VecEnv.__doc__})
    return _SB3_CLASSES["VecEnv"](num_envs, **settings)


_SB3_CLASSES: dict = {}


gym.register(id=ENV_ID, entry_point="coursekeeper.gym_env:CourseKeepingEnv",
             vector_entry_point="coursekeeper.gym_env:CourseKeepingVectorEnv")


__all__ = ["ENV_ID", "HEADING_SCALE", "MAX_YAW_RATE", "OBSERVATIONS", "PAPER_SEA", "RATE_SCALE",
           "RENDER_SIZE", "REWARDS", "CourseKeepingEnv", "CourseKeepingVectorEnv", "SB3VecEnv",
           "make_sb3_vec_env", "top_view"]
