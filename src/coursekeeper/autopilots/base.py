"""The autopilot interface shared by every controller.

An autopilot is written twice over the same equations, without copying them:

* as **pure laws** on arrays (any leading batch shape), used by the simulator,
  which integrates the controller's continuous states together with the plant::

      delta_cmd = command(t, xc, psi, r, psi_d, r_d, rdot_d)
      xc'       = derivative(t, xc, psi, r, psi_d, delta_applied, r_d, rdot_d)

* as a **stateful step** for real time (:meth:`Autopilot.step`), which keeps the
  controller state privately and advances it by the time elapsed since the last
  call (classical RK4 over the measured interval, the measurements of the previous call
  held, in steps of at most :attr:`Autopilot.max_step`, projected after each step).

The setpoint is a heading reference: the heading ``psi_d`` (rad) with its rate ``r_d``
(rad/s) and acceleration ``rdot_d`` (rad/s^2), as a course-changing reference model
(:mod:`coursekeeper.autopilots.reference_model`) gives them. Course keeping is
``r_d = rdot_d = 0``, the default, and then every law is the paper's exactly; during a
turn the sliding surface tracks the reference (``s = h1 (r - r_d) + h2 (psi - psi_d)``) and
the laws feed the reference's rate and acceleration forward.

``delta_applied`` is the rudder angle actually reached, after saturation and
machinery, as a rudder-angle sensor reports it: observers and anti-windup must see
that, not the command.

Both forms call the same *kernels* (plain-arithmetic functions in
:mod:`coursekeeper.autopilots.sliding`, :mod:`~coursekeeper.autopilots.smc`,
:mod:`~coursekeeper.autopilots.ndo`, :mod:`~coursekeeper.autopilots.pid`), and so does
the batch engine (:mod:`coursekeeper.engine.batch`),
which runs many ships with different settings in one compiled loop. For that, an
autopilot packs itself into an integer :attr:`Autopilot.kernel_kind` and a flat
float vector :meth:`Autopilot.kernel_params` laid out as :data:`CONTROL_PARAMS`.
"""

from __future__ import annotations

import functools
import inspect
import math

import numpy as np

from coursekeeper.numerics.rk4 import rk4_step
from coursekeeper.validation import InputError, finite

KIND_SMC, KIND_ASMC, KIND_ASMC_NDO, KIND_PID, KIND_NDO = 1, 2, 3, 4, 5
"""Integer kinds of the built-in controllers (:attr:`Autopilot.kernel_kind`)."""

KIND_NAMES = {KIND_SMC: "smc", KIND_ASMC: "asmc", KIND_ASMC_NDO: "asmc_ndo", KIND_PID: "pid",
              KIND_NDO: "ndo"}
"""Short name of each kind."""

KIND_N_STATES = {KIND_SMC: 0, KIND_ASMC: 1, KIND_ASMC_NDO: 2, KIND_PID: 1, KIND_NDO: 1}
"""Number of controller states of each kind."""

CONTROL_PARAMS = (
    "a1", "a2", "a3", "a4",  # design model (eq 9): 1/s, 1/rad, 1/s^2, 1/(kg m^2)
    "k", "h1", "h2", "phi", "use_sign",  # surface (1/s, -, 1/s), boundary layer rad/s, 0|1
    "eta", "eta_min", "eta_max", "alpha", "eta0",  # switching gains rad/s^2, alpha s^2
    "a",  # NDO gain, 1/s
    "kp", "ki", "kd", "tracking_time",  # PID: rad/rad, 1/s, s, s
    "dead_zone",  # adaptation dead zone on |s|, rad/s (0: the paper's law)
    "ff_gain",  # PID: reference feedforward gain 1/a3 of its design model, s^2 (0: none)
    "c",  # ASMC+NDO: share of eq 46's cancellation fed forward, dimensionless (1: the paper's)
)
"""Layout of :meth:`Autopilot.kernel_params`: one vector for every kind, unused
entries zero. Angles and gains are in radians whatever ``gain_units`` was used."""

(P_A1, P_A2, P_A3, P_A4, P_K, P_H1, P_H2, P_PHI, P_USE_SIGN, P_ETA, P_ETA_MIN, P_ETA_MAX,
 P_ALPHA, P_ETA0, P_A, P_KP, P_KI, P_KD, P_TT, P_DEAD_ZONE, P_FF_GAIN,
 P_C) = range(len(CONTROL_PARAMS))
N_CONTROL_PARAMS = len(CONTROL_PARAMS)


def pack_params(**values) -> np.ndarray:
    """A :data:`CONTROL_PARAMS` vector with the named entries set, the others zero."""
    p = np.zeros(N_CONTROL_PARAMS)
    for name, value in values.items():
        p[CONTROL_PARAMS.index(name)] = value
    p.setflags(write=False)
    return p


def _without_reference(method, n_args: int, owner: str):
    """``method`` of the interface before the reference rate and acceleration (``n_args``
    positional arguments after ``self``), accepting and ignoring them while they are zero."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        extra = list(args[n_args:]) + [kwargs.pop(k) for k in ("r_d", "rdot_d") if k in kwargs]
        if any(np.any(np.asarray(v) != 0.0) for v in extra):
            raise InputError(f"{owner}.{method.__name__} takes no reference rate and "
                             f"acceleration (r_d, rdot_d): give it a heading schedule, or add "
                             f"the arguments r_d=0.0, rdot_d=0.0")
        return method(self, *args[:n_args], **kwargs)

    return wrapper


_LAW_ARGUMENTS = {"command": 5, "derivative": 6, "diagnostics": 5}
"""Positional arguments (after ``self``) of each law before ``r_d, rdot_d`` were added."""


class Autopilot:
    """Base class: subclasses define the laws and the size of their state.

    A subclass written to the interface before the heading reference (``command(t, xc,
    psi, r, psi_d)``, without ``r_d, rdot_d``) still works for course keeping and heading
    schedules; given a turning reference it is refused with an :class:`InputError`.
    """

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        for name, n_args in _LAW_ARGUMENTS.items():
            method = cls.__dict__.get(name)
            if method is None:
                continue
            params = inspect.signature(method).parameters
            takes_all = any(p.kind == p.VAR_POSITIONAL for p in params.values())
            if "r_d" not in params and not takes_all:
                setattr(cls, name, _without_reference(method, n_args, cls.__name__))

    n_states: int = 0
    state_names: tuple[str, ...] = ()
    kernel_kind: int | None = None
    """Integer kind of the batch engine (``KIND_*``); None for a controller that has
    no kernel (it can still be simulated one ship at a time in Python)."""
    signal_names: tuple[str, ...] = ()
    """Names of the signals :meth:`diagnostics` returns (logged by every engine)."""

    @property
    def max_step(self) -> float:
        """Longest step, s, by which :meth:`step` integrates the controller state at once
        (``inf``: any; an observer of gain ``a`` needs steps of about ``1/a``)."""
        return math.inf

    def kernel_params(self) -> np.ndarray:
        """Settings (with the design model ``a1..a4``) as a :data:`CONTROL_PARAMS` vector.

        Returns
        -------
        ndarray, shape (N_CONTROL_PARAMS,)
            Read-only float vector; gains in radian units.
        """
        raise NotImplementedError(f"{type(self).__name__} has no batch kernel")

    # --- pure laws (override) -------------------------------------------------
    def initial_state(self) -> np.ndarray:
        """Initial controller state, shape ``(n_states,)``."""
        return np.zeros(self.n_states)

    def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        """Commanded rudder angle, rad, before saturation.

        Parameters
        ----------
        t : float
            Time, s.
        xc : ndarray, shape (..., n_states)
            Controller state (see :attr:`state_names`).
        psi : float or ndarray
            Heading, rad.
        r : float or ndarray
            Yaw rate, rad/s.
        psi_d : float or ndarray
            Heading setpoint, rad.
        r_d : float or ndarray
            Reference turn rate, rad/s (0 for course keeping).
        rdot_d : float or ndarray
            Reference turn acceleration, rad/s^2 (0 for course keeping).

        Returns
        -------
        float or ndarray
            Rudder command, rad, of the broadcast shape of the inputs.
        """
        raise NotImplementedError

    def derivative(self, t, xc, psi, r, psi_d, delta_applied, r_d=0.0, rdot_d=0.0):
        """Time derivative of the controller state, shape ``(..., n_states)``.

        Parameters
        ----------
        t : float
            Time, s.
        xc : ndarray, shape (..., n_states)
            Controller state (see :attr:`state_names`).
        psi : float or ndarray
            Heading, rad.
        r : float or ndarray
            Yaw rate, rad/s.
        psi_d : float or ndarray
            Heading setpoint, rad.
        delta_applied : float or ndarray
            Rudder angle reached after saturation and machinery, rad.
        r_d : float or ndarray
            Reference turn rate, rad/s.
        rdot_d : float or ndarray
            Reference turn acceleration, rad/s^2.

        Returns
        -------
        ndarray, shape (..., n_states)
            ``d xc / dt``, in the state's units per second.
        """
        return np.zeros(np.shape(xc))

    def project(self, xc):
        """Map a state back onto its admissible set (e.g. adaptive-gain bounds).

        Parameters
        ----------
        xc : ndarray, shape (..., n_states)
            Controller state.

        Returns
        -------
        ndarray, shape (..., n_states)
            The projected state (``xc`` itself when there is nothing to project).
        """
        return xc

    def diagnostics(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0) -> dict:
        """Internal signals for logging (sliding variable, gain, estimate ...).

        Parameters
        ----------
        t : float
            Time, s.
        xc : ndarray, shape (..., n_states)
            Controller state.
        psi : float or ndarray
            Heading, rad.
        r : float or ndarray
            Yaw rate, rad/s.
        psi_d : float or ndarray
            Heading setpoint, rad.
        r_d : float or ndarray
            Reference turn rate, rad/s (0 for course keeping).
        rdot_d : float or ndarray
            Reference turn acceleration, rad/s^2 (0 for course keeping).

        Returns
        -------
        dict of str to ndarray
            One entry per name of :attr:`signal_names`, SI units.
        """
        return {}

    # --- stateful real-time use ----------------------------------------------
    def reset(self) -> None:
        """Forget all memory: the next :meth:`step` starts from the initial state."""
        self._xc = self.initial_state()
        self._last = None  # (t, psi, r, (psi_d, r_d, rdot_d), delta_applied, cmd) of the last call

    def step(self, t: float, psi: float, r: float, psi_d: float, delta_applied=None, *,
             r_d: float = 0.0, rdot_d: float = 0.0) -> float:
        """Advance to time ``t`` and return the rudder command.

        Parameters
        ----------
        t : float
            Time of the measurements, s (monotonically non-decreasing).
        psi : float
            Measured heading, rad (gyrocompass).
        r : float
            Measured yaw rate, rad/s (rate gyro).
        psi_d : float
            Heading setpoint, rad.
        delta_applied : float, optional
            Rudder angle reached, rad, as the rudder-angle sensor reads it. Without
            it, the previous command is assumed to have been reached.
        r_d : float
            Reference turn rate, rad/s (0: course keeping).
        rdot_d : float
            Reference turn acceleration, rad/s^2 (0: course keeping).

        Returns
        -------
        float
            Commanded rudder angle, rad (saturate it in the actuator).
        """
        if not hasattr(self, "_xc"):
            self.reset()
        t = finite("t", t)
        psi, r, psi_d = finite("psi", psi), finite("r", r), finite("psi_d", psi_d)
        ref = (psi_d, finite("r_d", r_d), finite("rdot_d", rdot_d))
        if self._last is None:  # engaging: the state may start from the first measurement
            self._xc = np.asarray(self.engage_state(self._xc, psi, r), dtype=float)
        else:
            t0, psi0, r0, ref0, applied0, cmd0 = self._last
            if t < t0:
                raise InputError(f"t must not go backwards: got {t!r} after {t0!r}")
            if delta_applied is not None:  # the sensor reading describes the interval
                applied0 = finite("delta_applied", delta_applied)
            elif applied0 is None:
                applied0 = cmd0
            self._xc = self._integrate_state(t0, t, psi0, r0, ref0, applied0)
        cmd = float(self.command(t, self._xc, psi, r, *ref))
        self._last = (t, psi, r, ref, delta_applied, cmd)
        return cmd

    def engage_state(self, xc, psi, r):
        """The controller state with which :meth:`step` engages on its first measurements.

        ``xc`` (the initial state) by default; an observer starts from the measured yaw
        rate so that its estimate starts at zero (no rudder kick when it engages on a
        ship that is already turning).

        Parameters
        ----------
        xc : ndarray, shape (n_states,)
            The initial controller state.
        psi : float
            Measured heading, rad.
        r : float
            Measured yaw rate, rad/s.

        Returns
        -------
        ndarray, shape (n_states,)
        """
        return xc

    def _integrate_state(self, t0, t, psi, r, ref, applied) -> np.ndarray:
        """Controller state at ``t`` from ``t0``, the measurements and the reference
        ``ref = (psi_d, r_d, rdot_d)`` held (zero-order hold).

        Classical RK4 in ``ceil((t - t0) / max_step)`` equal steps, projected after
        each: a stiff observer (``a = 30`` 1/s) stays stable and accurate at any
        control rate, where one Euler step of 0.1 s would diverge (``a dt > 2``).
        """
        span = t - t0
        xc = np.asarray(self._xc, dtype=float)
        if span <= 0.0 or self.n_states == 0:
            return xc
        n = max(1, math.ceil(span / self.max_step - 1e-9))
        h = span / n
        def f(ti, x):  # the measurements are held over the sample interval
            return np.asarray(self.derivative(ti, x, psi, r, ref[0], applied, ref[1], ref[2]),
                              dtype=float)

        for i in range(n):
            xc = np.asarray(self.project(rk4_step(f, t0 + i * h, xc, h)), dtype=float)
        return xc

    @property
    def state(self) -> np.ndarray:
        """A copy of the private controller state of the real-time :meth:`step`."""
        if not hasattr(self, "_xc"):
            self.reset()
        return np.array(self._xc, copy=True)


__all__ = ["CONTROL_PARAMS", "KIND_ASMC", "KIND_ASMC_NDO", "KIND_NAMES", "KIND_NDO",
           "KIND_N_STATES", "KIND_PID", "KIND_SMC", "N_CONTROL_PARAMS", "P_A", "P_A1", "P_A2",
           "P_C",
           "P_A3", "P_A4", "P_ALPHA", "P_DEAD_ZONE", "P_ETA", "P_ETA0", "P_ETA_MAX", "P_ETA_MIN",
           "P_FF_GAIN", "P_H1", "P_H2", "P_K", "P_KD", "P_KI", "P_KP", "P_PHI", "P_TT",
           "P_USE_SIGN",
           "Autopilot", "pack_params"]
