"""Sliding-mode autopilots: SMC (eq 24) and adaptive SMC with projection (eqs 25-31).

Both design on the 1-DOF model of eq 9 (``design``) and see only heading and yaw
rate. The rudder law shared by all three sliding-mode autopilots is::

    delta = (1/a3) [ -k r - (1/h1) eta tanh(s/phi) - a2 r|r| ] - (a4/a3) d_hat

with ``d_hat = 0`` for SMC and ASMC (eqs 24, 31) and the NDO estimate for ASMC+NDO
(eq 46). Given a heading reference with rate ``r_d`` and acceleration ``rdot_d`` (a
course change, :mod:`coursekeeper.autopilots.reference_model`), the surface tracks it,
``s = h1 (r - r_d) + h2 (psi - psi_d)``, and the law adds the feedforward
``(h2/h1) r_d + rdot_d`` inside the bracket, which keeps ``s' = -eta tanh(s/phi)`` on the
linearised model: from ``r' = a1 r + u``,
``s' = h1 (a1 r + u - rdot_d) + h2 (r - r_d)``, and ``h2 = (k - a1) h1`` (eq 18) gives
``s' = -eta tanh(s/phi)`` for ``u = -k r + (h2/h1) r_d + rdot_d - (eta/h1) tanh(s/phi)``.
With ``r_d = rdot_d = 0`` it is the paper's law exactly.

That law is the kernel :func:`sliding_mode_rudder`, and the adaptation law with projection
(eqs 26-27) the kernel :func:`adaptation_rate`.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.autopilots.base import KIND_ASMC, KIND_SMC, Autopilot, pack_params
from coursekeeper.autopilots.sliding import (
    SWITCHING,
    SWITCHING_CODE,
    AdaptiveGainBounds,
    SlidingSurface,
    angle_scale,
    clip_kernel,
    linearising_rudder_kernel,
    project_rate,
    sliding_variable,
    switching_kernel,
)
from coursekeeper.numerics.jit import kernel, maximum
from coursekeeper.ship.steering import SteeringModel
from coursekeeper.validation import InputError, finite, non_negative, one_of, positive


@kernel
def sliding_mode_rudder(r, psi, psi_d, r_d, rdot_d, eta, accel_estimate, k, h1, h2, phi,
                        use_sign, a2, a3):
    """Rudder law shared by SMC, ASMC and ASMC+NDO, eqs 19, 15 (24, 31, 46) (kernel).

    With a moving reference the feedforward ``(h2/h1) r_d + rdot_d`` is added to eq 19's
    ``u`` (module docstring); it is exactly zero for course keeping.

    Parameters
    ----------
    r : float or ndarray
        Yaw rate, rad/s.
    psi, psi_d : float or ndarray
        Heading and setpoint, rad.
    r_d : float or ndarray
        Reference turn rate, rad/s.
    rdot_d : float or ndarray
        Reference turn acceleration, rad/s^2.
    eta : float or ndarray
        Switching gain, rad/s^2.
    accel_estimate : float or ndarray
        ``a4 d_hat``, rad/s^2 (zero for eqs 24, 31).
    k, h1, h2 : float
        Feedback gain (1/s) and surface coefficients (-, 1/s).
    phi : float
        Boundary layer, rad/s.
    use_sign : float
        0 for ``tanh(s/phi)``, 1 for ``sgn(s)``.
    a2, a3 : float
        Design coefficients of eq 9 (1/rad, 1/s^2).

    Returns
    -------
    float or ndarray
        Commanded rudder angle, rad, before saturation.
    """
    s = sliding_variable(r, psi, psi_d, r_d, h1, h2)
    u = (-k * r + (h2 * (1.0 / h1) * r_d + rdot_d)  # eq 19, reference fed forward
         - eta * (1.0 / h1) * switching_kernel(s, phi, use_sign))  # eq 25
    return linearising_rudder_kernel(u - accel_estimate, r, a2, a3)  # eq 15 (46)


@kernel
def adaptation_rate(s, eta, alpha, low, high, dead_zone):
    """Adaptive-gain rate ``Proj(|s| / alpha)`` of eqs 26-27 (kernel), rad/s^3.

    With a dead zone ``s0 > 0`` (an extension, not in the paper) the rate is
    ``Proj(max(|s| - s0, 0) / alpha)``: the gain stops growing while the sliding
    variable stays within ``s0``, the classic remedy against the drift of an
    adaptive gain driven by a persistent disturbance (Ioannou & Sun, *Robust
    Adaptive Control*, 1996, sec. 8.5.4). ``s0 = 0`` is the paper's law exactly.

    Parameters
    ----------
    s : float or ndarray
        Sliding variable, rad/s (eq 18).
    eta : float or ndarray
        Current adaptive gain ``eta_hat``, rad/s^2.
    alpha : float
        Adaptation constant of eq 26, s^2 (> 0; larger adapts slower).
    low, high : float
        Projection bounds ``eta_min``, ``eta_max`` of eq 27, rad/s^2.
    dead_zone : float
        Dead zone ``s0`` on ``|s|``, rad/s (0: the paper's law).
    """
    return project_rate(eta, maximum(np.abs(s) - dead_zone, 0.0) * (1.0 / alpha), low, high)


class _SlidingModeLaw(Autopilot):
    """Common settings and the rudder law of eqs 24, 31, 46."""

    def __init__(
        self,
        design: SteeringModel,
        *,
        k: float = 0.1,
        phi: float = 1.0,
        h1: float = 1.0,
        switching: str = "tanh",
        gain_units: str = "deg",
    ):
        if not isinstance(design, SteeringModel):
            raise InputError(f"design must be a SteeringModel, got {design!r}")
        self.design = design
        self.k = finite("k", k)
        self.gain_units = one_of("gain_units", gain_units, ("deg", "rad"))
        self._scale = angle_scale(gain_units)
        self.phi = positive("phi", phi)
        self.switching = one_of("switching", switching, tuple(SWITCHING))
        self._use_sign = SWITCHING_CODE[switching]
        self.surface = SlidingSurface.from_design(design, self.k, h1)
        self.reset()

    def _common_params(self) -> dict:
        d = self.design
        return {"a1": d.a1, "a2": d.a2, "a3": d.a3, "a4": d.a4, "k": self.k,
                "h1": self.surface.h1, "h2": self.surface.h2, "phi": self.phi_rad,
                "use_sign": self._use_sign}

    @property
    def phi_rad(self) -> float:
        """Boundary-layer thickness in rad/s."""
        return self.phi * self._scale

    def _law(self, r, psi, psi_d, r_d, rdot_d, eta, accel_estimate=0.0):
        """Rudder angle (rad) for switching gain ``eta`` (rad/s^2), eqs 19, 15.

        ``accel_estimate`` is ``a4 d_hat`` in rad/s^2 (eq 46); zero for eqs 24, 31.
        """
        return sliding_mode_rudder(r, psi, psi_d, r_d, rdot_d, eta, accel_estimate, self.k,
                                   self.surface.h1,
                                   self.surface.h2, self.phi_rad, self._use_sign,
                                   self.design.a2, self.design.a3)


class SlidingModeAutopilot(_SlidingModeLaw):
    """Sliding-mode controller with a fixed switching gain, eq 24.

    Parameters
    ----------
    design : SteeringModel
        Design model (eq 9 coefficients).
    eta : float
        Switching gain, in ``gain_units``/s^2 (deg/s^2 by default; the paper's 2).
    k : float
        State feedback gain on the yaw rate, 1/s (0.1).
    phi : float
        Boundary-layer thickness, in ``gain_units``/s (deg/s by default; 1).
    h1 : float
        Scale of the sliding surface (1).
    switching : {'tanh', 'sign'}
        ``tanh(s/phi)`` boundary layer (default) or the ideal ``sgn(s)``.
    gain_units : {'deg', 'rad'}
        Angle unit in which ``eta`` and ``phi`` are given (see
        :data:`coursekeeper.autopilots.sliding.GAIN_UNITS` for why 'deg' is the paper's).
    """

    kernel_kind = KIND_SMC
    signal_names = ("s", "eta_hat")

    def __init__(self, design: SteeringModel, *, eta: float = 2.0, **settings):
        super().__init__(design, **settings)
        self.eta = positive("eta", eta)

    def kernel_params(self) -> np.ndarray:
        """Settings as a :data:`~coursekeeper.autopilots.base.CONTROL_PARAMS` vector (rad units)."""
        return pack_params(**self._common_params(), eta=self.eta * self._scale)

    def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        """Rudder command of eq 24, rad."""
        return self._law(r, psi, psi_d, r_d, rdot_d, self.eta * self._scale)

    def diagnostics(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0) -> dict:
        s = self.surface(r, psi, psi_d, r_d)
        return {"s": s, "eta_hat": np.full(np.shape(s), self.eta * self._scale)}


class AdaptiveSlidingModeAutopilot(_SlidingModeLaw):
    """Adaptive sliding-mode controller with projection, eqs 25-27 and 31.

    The switching gain adapts as ``eta_hat' = Proj(|s| / alpha)`` within
    ``[eta_min, eta_max]``.

    Parameters
    ----------
    design : SteeringModel
        Design model (eq 9 coefficients).
    eta0 : float
        Initial gain ``eta_hat(0)``, in ``gain_units``/s^2 (the paper's 2.5).
    alpha : float
        Adaptation gain of eq 26, s^2 (0.5; independent of the angle unit).
    eta_min, eta_max : float
        Projection bounds of eq 27, in ``gain_units``/s^2 (1 and 10).
    dead_zone : float
        Adaptation dead zone on ``|s|``, in ``gain_units``/s (0, the paper's law:
        the gain then creeps up towards ``eta_max`` under any persistent wave
        disturbance; see :func:`adaptation_rate`).
    **settings
        ``k``, ``phi``, ``h1``, ``switching``, ``gain_units`` as for
        :class:`SlidingModeAutopilot`.
    """

    n_states = 1
    state_names = ("eta_hat",)
    kernel_kind = KIND_ASMC
    signal_names = ("s", "eta_hat")

    def __init__(
        self,
        design: SteeringModel,
        *,
        eta0: float = 2.5,
        alpha: float = 0.5,
        eta_min: float = 1.0,
        eta_max: float = 10.0,
        dead_zone: float = 0.0,
        **settings,
    ):
        self.alpha = positive("alpha", alpha)
        self.dead_zone = non_negative("dead_zone", dead_zone)
        self.eta0 = positive("eta0", eta0)
        scale = angle_scale(settings.get("gain_units", "deg"))
        self.bounds = AdaptiveGainBounds(
            positive("eta_min", eta_min) * scale, positive("eta_max", eta_max) * scale
        )
        if not (eta_min <= eta0 <= eta_max):
            raise InputError(f"eta0 must lie in [eta_min, eta_max] = [{eta_min}, {eta_max}], "
                             f"got {eta0!r}")
        super().__init__(design, **settings)

    def kernel_params(self) -> np.ndarray:
        """Settings as a :data:`~coursekeeper.autopilots.base.CONTROL_PARAMS` vector (rad units)."""
        return pack_params(**self._common_params(), eta_min=self.bounds.low,
                           eta_max=self.bounds.high, alpha=self.alpha,
                           eta0=self.eta0 * self._scale, dead_zone=self.dead_zone_rad)

    @property
    def dead_zone_rad(self) -> float:
        """Adaptation dead zone in rad/s."""
        return self.dead_zone * self._scale

    def initial_state(self) -> np.ndarray:
        return np.array([self.eta0 * self._scale])

    def project(self, xc):
        return clip_kernel(np.asarray(xc, dtype=float), self.bounds.low, self.bounds.high)

    def _gain(self, xc):
        return clip_kernel(np.asarray(xc, dtype=float)[..., 0], self.bounds.low, self.bounds.high)

    def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        """Rudder command of eq 31, rad."""
        return self._law(r, psi, psi_d, r_d, rdot_d, self._gain(xc))

    def derivative(self, t, xc, psi, r, psi_d, delta_applied, r_d=0.0, rdot_d=0.0):
        """Adaptation law with projection, eqs 26-27."""
        eta = self._gain(xc)
        rate = adaptation_rate(self.surface(r, psi, psi_d, r_d), eta, self.alpha, self.bounds.low,
                               self.bounds.high, self.dead_zone_rad)  # eqs 26-27
        return np.asarray(rate)[..., None]

    def diagnostics(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0) -> dict:
        return {"s": self.surface(r, psi, psi_d, r_d), "eta_hat": self._gain(xc)}


__all__ = ["AdaptiveSlidingModeAutopilot", "SlidingModeAutopilot", "adaptation_rate",
           "sliding_mode_rudder"]
