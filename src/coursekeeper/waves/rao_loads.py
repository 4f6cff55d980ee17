"""First-order wave loads from a force RAO table (eq 14 in any DOF, consistently phased).

:func:`rao_wave_loads` turns one sea realisation into the wave loads of several DOFs: each
component's RAO is looked up at its wave frequency
(:func:`~coursekeeper.waves.rao.interpolate`) and the load oscillates at its encounter
frequency (eq 13), with the random phases of the components shared by every DOF. The
table is by default the packaged VERES table of the naval vessel
(:func:`~coursekeeper.waves.rao_file.default_force_rao`); its conventions are the notes of
:mod:`coursekeeper.waves.rao`.
"""

from __future__ import annotations

import numpy as np

from coursekeeper.units import G_STANDARD
from coursekeeper.validation import InputError, finite, finite_array
from coursekeeper.waves.rao import ForceRAO, interpolate
from coursekeeper.waves.rao_file import default_force_rao
from coursekeeper.waves.sea import encounter_frequency
from coursekeeper.waves.wave_load import WaveLoad


def _components(components):
    try:
        omega = finite_array("components.omega", components.omega, ndim=1)
        amplitude = finite_array("components.amplitude", components.amplitude, ndim=1)
        phase = finite_array("components.phase", components.phase, ndim=1)
    except AttributeError as exc:
        raise InputError(
            f"components must have attributes omega, amplitude and phase ({exc})"
        ) from None
    if not (omega.shape == amplitude.shape == phase.shape):
        raise InputError(
            "components.omega, amplitude and phase must share one shape, got "
            f"{omega.shape}, {amplitude.shape}, {phase.shape}"
        )
    if np.any(omega < 0.0):
        raise InputError("components.omega must be >= 0 (wave frequencies)")
    if np.any(amplitude < 0.0):
        raise InputError("components.amplitude must be >= 0")
    return omega, amplitude, phase


def rao_wave_loads(
    components,
    heading,
    speed,
    dofs=("sway", "roll", "yaw"),
    rao: ForceRAO | None = None,
    g: float = G_STANDARD,
) -> dict[str, WaveLoad]:
    """First-order wave loads of one sea realisation in several DOFs, consistently phased.

    For each DOF ``j``: ``F_j(t) = sum_i zeta_i |H_j,i| cos(w_e,i t + eps_i +
    phi_j,i)``, written as eq 14 with ``C_i = zeta_i |H| cos(phi)`` and ``S_i =
    -zeta_i |H| sin(phi)``; ``H`` is looked up at the wave frequency ``w_i``, the
    load oscillates at the encounter frequency ``w_e,i`` (eq 13). All loads share
    ``omega_e`` and the random phases ``eps_i`` of the components.

    Parameters
    ----------
    components : object
        Sea realisation with 1-D arrays ``omega`` (wave frequency, rad/s),
        ``amplitude`` (m) and ``phase`` (rad), e.g. ``coursekeeper.waves.sea.WaveComponents``.
    heading : float
        Encounter angle ``beta``, rad (pi head seas).
    speed : float
        Forward speed, m/s.
    dofs : sequence of str
        DOF names of :data:`~coursekeeper.waves.rao.DOFS`.
    rao : ForceRAO, optional
        Table; default the packaged naval-vessel table, its moments moved from the CG
        (:func:`~coursekeeper.waves.rao_file.default_force_rao`).
    g : float
        Acceleration of gravity, m/s^2.

    Returns
    -------
    dict of str to WaveLoad
        Forces in N, moments in N m, about the table's reference point (the body origin
        for the packaged table, its moments moved there from the CG,
        :func:`~coursekeeper.waves.rao_file.default_force_rao`).
    """
    omega, zeta, eps = _components(components)
    heading = finite("heading", heading)
    speed = finite("speed", speed)
    rao = default_force_rao() if rao is None else rao
    omega_e = np.asarray(encounter_frequency(omega, speed, heading, g), dtype=float)
    loads = {}
    for dof in dofs:
        h = np.atleast_1d(interpolate(rao, dof, omega, heading, speed))
        loads[dof] = WaveLoad(omega_e, zeta * h.real, -zeta * h.imag, eps)
    return loads


def rao_wave_load(
    components,
    heading,
    speed,
    rao: ForceRAO | None = None,
    dof: str = "yaw",
    g: float = G_STANDARD,
) -> WaveLoad:
    """First-order wave load of one DOF (default: the yaw moment ``d`` of eq 14).

    See :func:`rao_wave_loads`; this returns its single entry.

    Parameters
    ----------
    components : object
        Sea realisation with 1-D arrays ``omega`` (wave frequency, rad/s),
        ``amplitude`` (m) and ``phase`` (rad), e.g. ``coursekeeper.waves.sea.WaveComponents``.
    heading : float
        Encounter angle ``beta``, rad (pi head seas).
    speed : float
        Forward speed, m/s.
    rao : ForceRAO, optional
        Table; default the packaged naval-vessel table, its moments moved from the CG
        (:func:`~coursekeeper.waves.rao_file.default_force_rao`).
    dof : str, optional
        DOF name of :data:`~coursekeeper.waves.rao.DOFS` (default "yaw").
    g : float, optional
        Acceleration of gravity, m/s^2.

    Returns
    -------
    WaveLoad
        The yaw moment in N m (or the chosen DOF's force/moment).
    """
    return rao_wave_loads(components, heading, speed, dofs=(dof,), rao=rao, g=g)[dof]


__all__ = ["rao_wave_load", "rao_wave_loads"]
