"""Nonlinear disturbance observer (paper eqs 32-42) and the ASMC+NDO autopilot (eqs 43-46).

The autopilot feeds forward the share ``c`` (0 to 1) of eq 46's cancellation,
``-(c a4 / a3) d_hat``: ``c = 1`` is the paper's law; on a rate-limited steering gear
:mod:`coursekeeper.autopilots.gear_matched` sets ``c`` to what the gear can follow.

The observer of Chen et al. (2000, 2004), with ``L(r, psi) = a`` (eq 38) and
``p = a r / a4`` (eq 39)::

    z'    = -a z + a [ -(a1 + a) r / a4 - a2 r|r| / a4 - a3 delta / a4 ]    (eq 41)
    d_hat = z + a r / a4                                                    (eq 42)

so that, for a constant disturbance, ``d - d_hat`` decays as ``exp(-a t)`` (eq 37).
Eqs 41-42 are in moment units (N m, ``a4 ~ 1e-8``). The state integrated here is
``zbar = a4 z`` (rad/s^2): the same equations multiplied by ``a4``, so that all
states have comparable magnitudes for the integrators' tolerances. ``delta`` is the
rudder angle actually applied, after saturation.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.autopilots.base import KIND_ASMC_NDO, KIND_NDO, Autopilot, pack_params
from coursekeeper.autopilots.base import P_A as CONTROL_A
from coursekeeper.autopilots.base import P_C as CONTROL_C
from coursekeeper.autopilots.sliding import clip_kernel
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot
from coursekeeper.numerics.jit import kernel
from coursekeeper.ship.steering import SteeringModel
from coursekeeper.validation import InputError, finite, positive


@kernel
def ndo_derivative_kernel(zbar, r, delta_applied, a1, a2, a3, a):
    """Observer state derivative, eq 41 scaled by ``a4``, from flat coefficients (kernel).

    Parameters
    ----------
    zbar : float or ndarray
        Scaled observer state ``a4 z``, rad/s^2.
    r : float or ndarray
        Measured yaw rate, rad/s.
    delta_applied : float or ndarray
        Applied rudder angle, rad.
    a1, a2, a3 : float
        Design coefficients of eq 9 (1/s, 1/rad, 1/s^2).
    a : float
        Observer gain, 1/s.

    Returns
    -------
    float or ndarray
        ``zbar'``, rad/s^3.
    """
    return -a * zbar + a * (-(a1 + a) * r - a2 * r * np.abs(r) - a3 * delta_applied)  # eq 41 (x a4)


def ndo_derivative(zbar, r, delta_applied, model: SteeringModel, a: float):
    """Observer state derivative, eq 41 scaled by ``a4``, rad/s^3.

    Parameters
    ----------
    zbar : float or ndarray
        Scaled observer state ``a4 z``, rad/s^2.
    r : float or ndarray
        Measured yaw rate, rad/s.
    delta_applied : float or ndarray
        Applied rudder angle, rad.
    model : SteeringModel
        Design model (eq 9).
    a : float
        Observer gain, 1/s.
    """
    return ndo_derivative_kernel(zbar, r, delta_applied, model.a1, model.a2, model.a3, a)


@kernel
def ndo_estimate(zbar, r, a):
    """Scaled estimate ``a4 d_hat = zbar + a r`` (eq 42 x a4), rad/s^2.

    Parameters
    ----------
    zbar : float or ndarray
        Scaled observer state ``a4 z``, rad/s^2.
    r : float or ndarray
        Measured yaw rate, rad/s.
    a : float
        Observer gain, 1/s.
    """
    return zbar + a * r


class NonlinearDisturbanceObserver(Autopilot):
    """The NDO of eqs 32-42 on its own, as a filter of (yaw rate, applied rudder).

    Parameters
    ----------
    design : SteeringModel
        Design model (eq 9).
    a : float
        Observer gain ``L(r, psi) = a`` of eq 38, 1/s (the paper's 30).

    Notes
    -----
    It shares the :class:`~coursekeeper.autopilots.base.Autopilot` state machinery;
    :meth:`command` returns no rudder (zero) and :meth:`estimate` returns ``d_hat``.
    """

    n_states = 1
    state_names = ("zbar",)
    kernel_kind = KIND_NDO
    signal_names = ("d_hat",)

    def __init__(self, design: SteeringModel, *, a: float = 30.0):
        if not isinstance(design, SteeringModel):
            raise InputError(f"design must be a SteeringModel, got {design!r}")
        self.design = design
        self.a = positive("a", a)
        self.reset()

    @property
    def max_step(self) -> float:
        """The real-time step integrates the observer in steps of at most ``1/a``, s."""
        return 1.0 / self.a

    def kernel_params(self) -> np.ndarray:
        """Settings as a :data:`~coursekeeper.autopilots.base.CONTROL_PARAMS` vector."""
        d = self.design
        return pack_params(a1=d.a1, a2=d.a2, a3=d.a3, a4=d.a4, a=self.a)

    def initial_state(self) -> np.ndarray:
        # z(0) = -a r(0)/a4 would make d_hat(0) = 0 exactly; with r(0) = 0 both are zero.
        return np.zeros(1)

    def engage_state(self, xc, psi, r):
        """``zbar = -a r``: the estimate starts at zero on a ship already turning (eq 42)."""
        return np.array([-self.a * r])

    def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        return np.zeros(np.shape(r))

    def derivative(self, t, xc, psi, r, psi_d, delta_applied, r_d=0.0, rdot_d=0.0):
        return ndo_derivative(np.asarray(xc)[..., 0], r, delta_applied, self.design, self.a)[
            ..., None
        ]

    def estimate(self, xc, r):
        """Disturbance estimate ``d_hat``, N m (eq 42).

        Parameters
        ----------
        xc : ndarray, shape (..., 1)
            Observer state ``[zbar]``, rad/s^2.
        r : float or ndarray
            Measured yaw rate, rad/s.
        """
        return ndo_estimate(np.asarray(xc)[..., 0], r, self.a) * (1.0 / self.design.a4)

    def diagnostics(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0) -> dict:
        return {"d_hat": self.estimate(xc, r)}


class AsmcNdoAutopilot(AdaptiveSlidingModeAutopilot):
    """Adaptive sliding-mode control with the nonlinear disturbance observer, eq 46.

    State ``[eta0_hat, zbar]``. The switching gain ``eta0_hat`` adapts by the same law
    and projection as ASMC (eqs 26-27), now only against the estimation error.

    Parameters
    ----------
    design : SteeringModel
        Design model (eq 9).
    eta0 : float
        Initial gain ``eta0_hat(0)``, in ``gain_units``/s^2 (the paper's 2).
    a : float
        Observer gain, 1/s (30).
    c : float
        Share of the estimated disturbance that eq 46 cancels, dimensionless, in [0, 1]
        (1: the paper's law; a rate-limited gear follows only a share of the first-order
        wave moment in phase: :func:`~coursekeeper.autopilots.gear_matched.feedforward_share`).
    **settings
        ``alpha``, ``eta_min``, ``eta_max``, ``k``, ``phi``, ``h1``, ``switching``,
        ``gain_units`` as for :class:`~coursekeeper.autopilots.smc.AdaptiveSlidingModeAutopilot`.
    """

    n_states = 2
    state_names = ("eta_hat", "zbar")
    kernel_kind = KIND_ASMC_NDO
    signal_names = ("s", "eta_hat", "d_hat")

    def __init__(self, design: SteeringModel, *, eta0: float = 2.0, a: float = 30.0,
                 c: float = 1.0, **settings):
        self.a = positive("a", a)
        self.c = finite("c", c)
        if not 0.0 <= self.c <= 1.0:
            raise InputError(f"c must lie in [0, 1], got {c!r}")
        super().__init__(design, eta0=eta0, **settings)

    @property
    def max_step(self) -> float:
        """The real-time step integrates the observer in steps of at most ``1/a``, s."""
        return 1.0 / self.a

    def kernel_params(self) -> np.ndarray:
        """Settings as a :data:`~coursekeeper.autopilots.base.CONTROL_PARAMS` vector (rad units)."""
        p = np.array(super().kernel_params())
        p[CONTROL_A] = self.a
        p[CONTROL_C] = self.c
        p.setflags(write=False)
        return p

    def initial_state(self) -> np.ndarray:
        return np.array([self.eta0 * self._scale, 0.0])

    def engage_state(self, xc, psi, r):
        """The initial gain and ``zbar = -a r``: the estimate starts at zero (eq 42)."""
        return np.array([xc[0], -self.a * r])

    def project(self, xc):
        xc = np.array(xc, dtype=float, copy=True)
        xc[..., 0] = clip_kernel(xc[..., 0], self.bounds.low, self.bounds.high)
        return xc

    def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        """Rudder command of eq 46 (the share ``c`` of the estimate cancelled), rad."""
        xc = np.asarray(xc)
        return self._law(r, psi, psi_d, r_d, rdot_d, self._gain(xc),
                         ndo_estimate(xc[..., 1], r, self.a) * self.c)

    def derivative(self, t, xc, psi, r, psi_d, delta_applied, r_d=0.0, rdot_d=0.0):
        xc = np.asarray(xc)
        d_eta = super().derivative(t, xc, psi, r, psi_d, delta_applied, r_d, rdot_d)[..., 0]
        d_z = ndo_derivative(xc[..., 1], r, delta_applied, self.design, self.a)
        return np.stack(np.broadcast_arrays(d_eta, d_z), axis=-1)

    def diagnostics(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0) -> dict:
        out = super().diagnostics(t, xc, psi, r, psi_d, r_d, rdot_d)
        out["d_hat"] = ndo_estimate(np.asarray(xc)[..., 1], r, self.a) * (1.0 / self.design.a4)
        return out


__all__ = ["AsmcNdoAutopilot", "NonlinearDisturbanceObserver", "ndo_derivative",
           "ndo_derivative_kernel", "ndo_estimate"]
