"""The independent numpy batch: the batch engine's ships integrated in plain numpy.

The speed baseline of ``coursekeeper bench --targets`` (issue 24: the batch engine at least
20 times it) and a check of the engine (the same heading RMS to 1e-9): eq 9 under one
autopilot for many ships, each its own wave components, by classical RK4 over numpy arrays
of the batch dimension, with nothing of :mod:`coursekeeper.engine` (a test scans this
module for it). The control law comes from the autopilot's own vectorised ``command``,
``derivative`` and ``project``.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.ship.actuator import RudderActuator

WAVE_FORMS = ("recurrence", "direct")
"""How :func:`numpy_batch` evaluates the wave moment: by rotating each component's phasor
one step at a time (``recurrence``) or from eq 14's cosines and sines at every RK4 stage
time (``direct``)."""


def numpy_batch(model, autopilot, loads, duration: float, dt: float = 0.01, *,
                actuator: RudderActuator | None = None, waves: str = "recurrence") -> dict:
    """The independent numpy batch: the batch engine's ships, integrated in plain numpy.

    The speed baseline of issue 24 (and a check of the engine): ``ships`` closed loops of
    eq 9 under one autopilot, each ship its own wave components, by classical RK4 at the
    step ``dt``, written with numpy arrays over the batch dimension and nothing of
    :mod:`coursekeeper.engine`. Eq 9 and the rudder saturation are written out here; the
    control law and its states come from the autopilot's own vectorised methods
    (``command``, ``derivative``, ``project``: eqs 46, 26-27 and 41-42 for ASMC+NDO); the
    wave yaw moment is eq 14's sum ``sum_j C_j cos(w_j t + e_j) + S_j sin(w_j t + e_j)``
    at ``t``, ``t + dt/2`` and ``t + dt`` of every step. The ships start on course
    (heading, yaw rate and setpoint zero, the autopilot's initial state), as
    :func:`~coursekeeper.engine.batch.simulate_batch` starts them by default, and the
    heading RMS is the trapezoidal integral of the wrapped heading error squared over
    every step, as the engine's metrics are.

    Parameters
    ----------
    model : SteeringModel
        The ships' plant (eq 9), one for all.
    autopilot : Autopilot
        The controller of every ship (its methods take arrays of ships).
    loads : tuple of 4 ndarray, each shape (ships, n)
        ``(omega_e (rad/s), cos_amp (N m), sin_amp (N m), phase (rad))`` of each ship's
        components (:func:`make_loads`).
    duration : float
        Simulated time per ship, s (a whole number of steps).
    dt : float, optional
        RK4 step, s.
    actuator : RudderActuator, optional
        Rudder saturation (default 35 deg); machinery dynamics are not modelled here.
    waves : {"recurrence", "direct"}, optional
        The wave moment by turning each component's phasor ``(C - iS) exp(i(w t + e))``
        by ``exp(i w dt/2)`` and ``exp(i w dt)`` each step (complex numpy arrays), or by
        eq 14's cosines and sines at every stage time (:data:`WAVE_FORMS`).

    Returns
    -------
    dict
        ``psi_rms_deg`` (heading RMS of each ship, deg), ``yaw_cost`` (integral of the
        heading error squared, rad^2 s) and ``steps``.
    """
    from coursekeeper.validation import InputError, one_of

    waves = one_of("waves", waves, WAVE_FORMS)
    actuator = RudderActuator() if actuator is None else actuator
    if actuator.has_dynamics:
        raise InputError("numpy_batch models the rudder's saturation only, got an actuator "
                         "with machinery dynamics")
    omega, cos_amp, sin_amp, phase = (np.atleast_2d(np.asarray(a, dtype=float)) for a in loads)
    ships = omega.shape[0]
    n_steps = int(round(duration / dt))
    if n_steps < 1 or abs(n_steps * dt - duration) > 1e-9 * duration:
        raise InputError(f"duration must be a whole number of steps dt={dt!r}, got {duration!r}")
    a1, a2, a3, a4 = model.a1, model.a2, model.a3, model.a4
    stall = np.inf if model.stall_angle is None else model.stall_angle
    max_angle = actuator.max_angle

    def moment(t):  # eq 14
        theta = omega * t + phase
        return (cos_amp * np.cos(theta) + sin_amp * np.sin(theta)).sum(axis=1)

    def limit(x, bound):  # minimum(maximum()): np.clip costs twice as much on small arrays
        return x if bound == np.inf else np.minimum(np.maximum(x, -bound), bound)

    def rates(t, r, psi, xc, d):
        delta = limit(autopilot.command(t, xc, psi, r, 0.0), max_angle)
        r_dot = a1 * r + a2 * r * np.abs(r) + a3 * limit(delta, stall) + a4 * d  # eq 9
        return r_dot, r, autopilot.derivative(t, xc, psi, r, 0.0, delta)

    def error2(psi):
        e = psi - 2.0 * np.pi * np.floor((psi + np.pi) / (2.0 * np.pi))  # in [-pi, pi)
        return e * e

    r, psi = np.zeros(ships), np.zeros(ships)
    xc = np.tile(np.asarray(autopilot.initial_state(), dtype=float), (ships, 1))
    phasor = (cos_amp - 1j * sin_amp) * np.exp(1j * phase)
    half, full = np.exp(0.5j * dt * omega), np.exp(1j * dt * omega)
    d0 = moment(0.0) if waves == "direct" else phasor.real.sum(axis=1)
    h, w = 0.5 * dt, dt / 6.0
    e2 = error2(psi)
    sum_e2 = 0.5 * e2
    for k in range(n_steps):
        t = k * dt
        if waves == "direct":
            d_half, d1 = moment(t + h), moment(t + dt)
        else:
            d_half = (phasor * half).real.sum(axis=1)
            phasor = phasor * full
            d1 = phasor.real.sum(axis=1)
        k1 = rates(t, r, psi, xc, d0)
        k2 = rates(t + h, r + h * k1[0], psi + h * k1[1], xc + h * k1[2], d_half)
        k3 = rates(t + h, r + h * k2[0], psi + h * k2[1], xc + h * k2[2], d_half)
        k4 = rates(t + dt, r + dt * k3[0], psi + dt * k3[1], xc + dt * k3[2], d1)
        r = r + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
        psi = psi + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
        xc = autopilot.project(xc + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]))
        d0 = d1
        e2 = error2(psi)
        sum_e2 = sum_e2 + e2
    yaw_cost = dt * (sum_e2 - 0.5 * e2)  # trapezoid over every step
    return {"psi_rms_deg": np.rad2deg(np.sqrt(yaw_cost / (n_steps * dt))),
            "yaw_cost": yaw_cost, "steps": n_steps}


__all__ = ["WAVE_FORMS", "numpy_batch"]
