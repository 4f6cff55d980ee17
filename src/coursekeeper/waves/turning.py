"""Wave loads that turn with the ship: the encounter angle at each instant (eqs 12-14).

A :class:`~coursekeeper.waves.wave_load.WaveLoad` is one sea seen at one fixed encounter
angle ``beta`` and speed ``U``: its components oscillate at ``w_e = w - k U cos(beta)``
(eq 13) with fixed amplitudes. A ship that turns changes both. A :class:`TurningLoad`
keeps what does not change, the sea's components (wave frequency ``w_i``, deep-water wave
number ``k_i = w_i^2 / g``, phase ``eps_i``) and the earth-frame direction ``chi`` the
waves travel towards, and, per load channel, the source's complex transfer times the wave
amplitude on a grid of encounter angles round the whole circle. At time ``t`` a ship at
the earth position ``(N, E)`` with heading ``psi`` feels

    F(t) = Re sum_i G_i(beta(t)) exp(i (w_i t - k_i S(t) + eps_i)),
    beta(t) = chi - psi(t),   S(t) = N(t) cos(chi) + E(t) sin(chi),

where ``S`` is the ship's advance along the wave direction and ``G_i = zeta_i H_i`` is
the component's load per unit time-phasor (N or N m). ``beta`` follows the project's
convention (:mod:`coursekeeper.waves.sea`): 0 following seas, pi head seas, pi/2 waves
travelling towards starboard. With ``S' = U cos(psi - chi) = U cos(beta)`` at constant
heading and speed, ``w_i t - k_i S = (w_i - k_i U cos(beta)) t`` (from ``S(0) = 0``) and
``F`` is the fixed-angle WaveLoad of eq 14 exactly: ``C_i - i S_i = G_i(beta)``.

Heading grid and interpolation. ``G`` is tabulated on ``n_h`` equally spaced encounter
angles ``beta_m = 2 pi m / n_h`` (default 144: 2.5 deg) and interpolated between them by
the periodic cubic Hermite (Catmull-Rom) rule on the complex values: exact at every grid
angle (an angle within 1e-9 of a grid step is snapped onto it), continuous with its first
derivative, periodic round the circle, four neighbours per evaluation.

* Strip theory (:func:`strip_turning_load`): the grid values are eq 14 (corrected, see
  :mod:`coursekeeper.waves.strip`) at each grid angle; the moment is odd in ``beta``
  (port-starboard mirror of the box hull) by construction.
* Force tables, VERES and BEM (:func:`table_turning_loads`): the grid values are the
  tables' own interpolation (:func:`coursekeeper.waves.rao.interpolate`: polar-linear in
  heading, the mirror ``H_j(2 pi - beta) = s_j H_j(beta)`` of a port-starboard symmetric
  hull above pi, the table's speed). Every tabulated heading must be a grid angle, so the
  turning load equals the fixed-angle load there; at every other grid angle it equals the
  fixed-angle load of the same source too (same interpolation), and between grid angles it
  is the cubic rule, within the table's kinks (its polar-linear rule has corners at the
  tabulated headings, which the cubic rounds over one 2.5 deg step).

The engines integrate ``S`` (or the earth position) with the ship and evaluate ``F`` at
the state of each stage: :func:`coursekeeper.engine.simulate.simulate` (1-DOF, state ``S``
added, ``S' = U cos(psi - chi)``) and :func:`coursekeeper.engine.truth_loop.simulate_truth`
(4-DOF, from its own ``x``, ``y``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coursekeeper.units import G_STANDARD
from coursekeeper.validation import InputError, finite, finite_array, positive_int, with_phase
from coursekeeper.waves.sea import encounter_frequency, wave_number
from coursekeeper.waves.wave_load import WaveLoad

DEFAULT_HEADINGS = 144
"""Default number of grid encounter angles round the circle (2.5 deg apart)."""

_SNAP = 1e-9  # grid steps: an angle this close to a grid angle is taken as that angle


def heading_grid(n_headings: int = DEFAULT_HEADINGS) -> np.ndarray:
    """Equally spaced encounter angles ``2 pi m / n``, ``m = 0 .. n - 1``, rad.

    Parameters
    ----------
    n_headings : int
        Number of grid angles round the circle (>= 4).
    """
    n = positive_int("n_headings", n_headings)
    if n < 4:
        raise InputError(f"n_headings must be >= 4 (a cubic rule), got {n}")
    return 2.0 * math.pi * np.arange(n) / n


def catmull_rom_weights(beta, n_headings: int):
    """Grid index and the four weights of the periodic cubic (Catmull-Rom) rule.

    Parameters
    ----------
    beta : float or array_like
        Encounter angle, rad (any value; wrapped round the circle).
    n_headings : int
        Number of equally spaced grid angles.

    Returns
    -------
    idx : ndarray of int, shape (..., 4)
        Grid indices ``j - 1, j, j + 1, j + 2`` (mod ``n``) of the bracketing cell.
    weights : ndarray, shape (..., 4)
        Their weights (sum 1; ``(0, 1, 0, 0)`` on a grid angle), dimensionless.
    """
    u = np.asarray(beta, dtype=float) * (n_headings / (2.0 * math.pi))
    near = np.rint(u)
    u = np.where(np.abs(u - near) < _SNAP, near, u)
    j = np.floor(u)
    f = (u - j)[..., None]
    j = j.astype(np.int64)
    idx = np.mod(j[..., None] + np.arange(-1, 3), n_headings)
    f2, f3 = f * f, f * f * f
    w = np.concatenate([0.5 * (-f3 + 2.0 * f2 - f), 0.5 * (3.0 * f3 - 5.0 * f2 + 2.0),
                        0.5 * (-3.0 * f3 + 4.0 * f2 + f), 0.5 * (f3 - f2)], axis=-1)
    return idx, w


def _scalar_weights(beta: float, n: int):
    """:func:`catmull_rom_weights` of one angle, in plain floats (the same arithmetic)."""
    u = beta * (n / (2.0 * math.pi))
    near = round(u)
    if abs(u - near) < _SNAP:
        u = float(near)
    j = math.floor(u)
    f = u - j
    f2, f3 = f * f, f * f * f
    idx = [(j - 1) % n, j % n, (j + 1) % n, (j + 2) % n]
    return idx, np.array([0.5 * (-f3 + 2.0 * f2 - f), 0.5 * (3.0 * f3 - 5.0 * f2 + 2.0),
                          0.5 * (-3.0 * f3 + 4.0 * f2 + f), 0.5 * (f3 - f2)])


@dataclass(frozen=True)
class TurningLoad:
    """Wave loads of one sea realisation on a ship whose heading and position change.

    Parameters
    ----------
    channels : tuple of str
        Load names, e.g. ``("yaw",)`` or ``("sway", "roll", "yaw")``.
    omega : ndarray, shape (n,)
        Wave (absolute) frequency of each component, rad/s.
    wave_number : ndarray, shape (n,)
        Wave number ``k_i``, rad/m (deep water ``w^2 / g``).
    phase : ndarray, shape (n,)
        Random phase ``eps_i``, rad (eq 12).
    gain : ndarray of complex, shape (len(channels), n_h, n)
        ``G_i(beta_m) = zeta_i H_i(beta_m)`` on the grid :func:`heading_grid` ``(n_h)``:
        N for forces, N m for moments (eq 14: ``C_i - i S_i``).
    direction : float
        Earth-frame direction ``chi`` the waves travel towards, rad (clockwise from north,
        as the heading).
    speed : float
        Ship speed through the water ``U``, m/s: the advance ``S' = U cos(psi - chi)`` of
        the 1-DOF plant (the 4-DOF model uses its own surge and sway).
    """

    channels: tuple
    omega: np.ndarray
    wave_number: np.ndarray
    phase: np.ndarray
    gain: np.ndarray
    direction: float
    speed: float

    def __post_init__(self):
        channels = tuple(self.channels)
        if not channels or not all(isinstance(c, str) for c in channels) or len(
                set(channels)) != len(channels):
            raise InputError(f"TurningLoad.channels must be distinct names, got {channels!r}")
        object.__setattr__(self, "channels", channels)
        shapes = set()
        for name in ("omega", "wave_number", "phase"):
            a = finite_array(f"TurningLoad.{name}", getattr(self, name), ndim=1).copy()
            a.setflags(write=False)
            object.__setattr__(self, name, a)
            shapes.add(a.shape)
        if len(shapes) != 1:
            raise InputError(f"TurningLoad arrays must share one shape, got {sorted(shapes)}")
        n = shapes.pop()[0]
        gain = np.array(self.gain, dtype=complex)
        if gain.ndim != 3 or gain.shape[0] != len(channels) or gain.shape[2] != n:
            raise InputError(f"TurningLoad.gain must have shape ({len(channels)}, n_h, {n}), "
                             f"got {gain.shape}")
        if not np.all(np.isfinite(gain)):
            raise InputError("TurningLoad.gain must be finite")
        heading_grid(gain.shape[1])  # checks n_h
        gain.setflags(write=False)
        object.__setattr__(self, "gain", gain)
        if np.any(self.wave_number < 0.0):
            raise InputError(f"TurningLoad.wave_number must be >= 0, got {self.wave_number!r}")
        object.__setattr__(self, "direction", finite("TurningLoad.direction", self.direction))
        object.__setattr__(self, "speed", finite("TurningLoad.speed", self.speed))

    @property
    def n_components(self) -> int:
        """Number of regular wave components."""
        return self.omega.shape[0]

    @property
    def n_headings(self) -> int:
        """Number of grid encounter angles."""
        return self.gain.shape[1]

    def channel_index(self, name: str) -> int:
        """Row of channel ``name`` in :attr:`gain`.

        Parameters
        ----------
        name : str
            A channel of :attr:`channels`.
        """
        if name not in self.channels:
            raise InputError(f"channel must be one of {self.channels}, got {name!r}")
        return self.channels.index(name)

    def with_phases(self, phase) -> TurningLoad:
        """The same sea with other random phases (a new realisation), arrays shared.

        Parameters
        ----------
        phase : array_like, shape (n,)
            Random phases ``eps_i``, rad (eq 12).
        """
        return with_phase(self, "TurningLoad", phase, self.omega.shape)

    def encounter_angle(self, psi):
        """Encounter angle ``beta = chi - psi``, rad (not wrapped).

        Parameters
        ----------
        psi : float or array_like
            Heading, rad.
        """
        return self.direction - np.asarray(psi, dtype=float)

    def advance_rate(self, psi, speed=None):
        """Rate of the advance along the wave direction, ``S' = U cos(psi - chi)``, m/s.

        Parameters
        ----------
        psi : float or array_like
            Heading, rad.
        speed : float or array_like, optional
            Speed ``U``, m/s (default :attr:`speed`).
        """
        u = self.speed if speed is None else speed
        return u * np.cos(np.asarray(psi, dtype=float) - self.direction)

    def transfer(self, beta) -> np.ndarray:
        """``G_i(beta)`` of every channel and component (periodic cubic in heading).

        Parameters
        ----------
        beta : float or array_like
            Encounter angle, rad.

        Returns
        -------
        ndarray of complex, shape ``beta.shape + (channels, n)``
            N or N m per channel (eq 14's ``C - i S`` at that angle).
        """
        idx, w = catmull_rom_weights(beta, self.n_headings)
        g = self.gain[:, idx, :]  # (channels, ..., 4, n)
        out = np.einsum("c...kn,...k->...cn", g, w)
        return out

    def __call__(self, t, psi, advance):
        """The loads at time ``t`` on a ship at heading ``psi`` and advance ``S``.

        Parameters
        ----------
        t : float or array_like
            Time, s.
        psi : float or array_like
            Heading, rad; broadcast with ``t`` and ``advance``.
        advance : float or array_like
            ``S = N cos(chi) + E sin(chi)``, m (0 where the run starts).

        Returns
        -------
        ndarray, shape ``broadcast shape + (channels,)``
            Forces in N and moments in N m, in the order of :attr:`channels`.
        """
        t, psi, s = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (t, psi, advance)))
        if t.size == 1:  # one ship at one instant (the Python loops' stages): no broadcasting
            shape = t.shape + (len(self.channels),)
            idx, w = _scalar_weights(self.direction - float(psi.flat[0]), self.n_headings)
            g = w @ self.gain[:, idx, :]  # (channels, n)
            theta = self.omega * float(t.flat[0]) - self.wave_number * float(s.flat[0]) + self.phase
            return (g.real @ np.cos(theta) - g.imag @ np.sin(theta)).reshape(shape)
        g = self.transfer(self.direction - psi)  # (..., channels, n)
        theta = self.omega * t[..., None] - self.wave_number * s[..., None] + self.phase
        return np.einsum("...cn,...n->...c", g.real, np.cos(theta)) - np.einsum(
            "...cn,...n->...c", g.imag, np.sin(theta))  # Re(G exp(i theta)), eqs 12, 14

    def at_heading(self, psi, channel: str = "yaw", t0: float = 0.0,
                   advance0: float = 0.0) -> WaveLoad:
        """The fixed-angle load of a ship that keeps heading ``psi`` at speed :attr:`speed`.

        The ship passes the advance ``advance0`` at time ``t0``; the result's time is the
        same clock as this load's. With the defaults it is what today's fixed-angle
        builders give for ``beta = chi - psi`` (eq 13 frequencies, eq 14 amplitudes).

        Parameters
        ----------
        psi : float
            Heading, rad.
        channel : str, optional
            Load channel.
        t0 : float, optional
            Time at which the ship is at ``advance0``, s.
        advance0 : float, optional
            Its advance along the wave direction then, m.

        Returns
        -------
        WaveLoad
            ``omega_e = w - k U cos(beta)`` (eq 13), ``C = Re G``, ``S = -Im G`` (eq 14)
            and phases ``eps - k (advance0 - U cos(beta) t0)``.
        """
        psi, t0, advance0 = (finite(n, v) for n, v in (("psi", psi), ("t0", t0),
                                                        ("advance0", advance0)))
        beta = self.direction - psi
        g = self.transfer(beta)[self.channel_index(channel)]
        omega_e = encounter_frequency(self.omega, self.speed, beta)  # eq 13
        u_b = self.speed * math.cos(beta)
        phase = self.phase - self.wave_number * (advance0 - u_b * t0)
        return WaveLoad(omega_e, g.real, -g.imag, phase)


def _components(components):
    for name in ("omega", "amplitude", "phase"):
        if not hasattr(components, name):
            raise InputError(f"components must have attributes omega, amplitude and phase, "
                             f"got {components!r}")
    return (finite_array("components.omega", components.omega, ndim=1),
            finite_array("components.amplitude", components.amplitude, ndim=1),
            finite_array("components.phase", components.phase, ndim=1))


def strip_turning_load(components, direction, speed, hull, rho=None, g=G_STANDARD,
                       depth_factor="exact", n_headings=DEFAULT_HEADINGS) -> TurningLoad:
    """The strip-theory yaw moment (eq 14, corrected) of a turning ship.

    Parameters
    ----------
    components : coursekeeper.waves.sea.WaveComponents
        Sea realisation (wave frequencies rad/s, amplitudes m, phases rad).
    direction : float
        Earth-frame direction ``chi`` the waves travel towards, rad (a ship at heading
        ``psi`` meets them at ``beta = chi - psi``).
    speed : float
        Ship speed ``U``, m/s.
    hull : HullSections
        Box sections of the yaw equation's body frame, m.
    rho : float, optional
        Water density, kg/m^3 (default the naval vessel's).
    g : float, optional
        Gravity, m/s^2.
    depth_factor : {"exact", "paper"}, optional
        See :func:`coursekeeper.waves.strip.depth_factor_values`.
    n_headings : int, optional
        Grid encounter angles round the circle.

    Returns
    -------
    TurningLoad
        One channel, ``"yaw"``, N m.
    """
    from coursekeeper.waves.strip import RHO_NAVAL_VESSEL, strip_yaw_coefficients

    omega, zeta, eps = _components(components)
    beta = heading_grid(n_headings)
    k = wave_number(omega, g)
    d1, d2 = strip_yaw_coefficients(k[None, :], beta[:, None], hull,
                                    RHO_NAVAL_VESSEL if rho is None else rho, g,
                                    depth_factor)  # eq 14 at every grid angle
    gain = (zeta * (d1 - 1j * d2))[None]
    return TurningLoad(("yaw",), omega, k, eps, gain, finite("direction", direction),
                       finite("speed", speed))


def table_turning_loads(components, direction, speed, rao=None, dofs=("sway", "roll", "yaw"),
                        g=G_STANDARD, n_headings=DEFAULT_HEADINGS) -> TurningLoad:
    """First-order loads of a force table (VERES RAO or BEM) on a turning ship.

    Parameters
    ----------
    components : coursekeeper.waves.sea.WaveComponents
        Sea realisation (wave frequencies rad/s, amplitudes m, phases rad).
    direction : float
        Earth-frame direction ``chi`` the waves travel towards, rad.
    speed : float
        Ship speed ``U``, m/s (the table's speed, and the 1-DOF advance).
    rao : ForceRAO, optional
        The table (default the packaged VERES table, its moments moved from the CG to the
        body origin, :func:`coursekeeper.waves.rao_file.default_force_rao`; pass
        :func:`coursekeeper.waves.bem.default_bem_table` for the BEM one).
    dofs : sequence of str
        Channels, names of :data:`coursekeeper.waves.rao.DOFS`.
    g : float, optional
        Gravity, m/s^2.
    n_headings : int, optional
        Grid encounter angles round the circle; every tabulated heading (and its mirror)
        must be one of them.

    Returns
    -------
    TurningLoad
        Forces in N, moments in N m, about the table's reference point.

    Raises
    ------
    InputError
        If a tabulated heading is not a grid angle.
    """
    from coursekeeper.waves.rao import interpolate
    from coursekeeper.waves.rao_file import default_force_rao

    omega, zeta, eps = _components(components)
    rao = default_force_rao() if rao is None else rao
    speed = finite("speed", speed)
    beta = heading_grid(n_headings)
    u = rao.heading * (n_headings / (2.0 * math.pi))
    if np.any(np.abs(u - np.rint(u)) > _SNAP):
        raise InputError(f"n_headings = {n_headings} does not place every tabulated heading "
                         f"{np.rad2deg(rao.heading).round(3).tolist()} deg on the grid")
    gain = np.stack([zeta * interpolate(rao, dof, omega[None, :], beta[:, None], speed)
                     for dof in dofs])
    return TurningLoad(tuple(dofs), omega, wave_number(omega, g), eps, gain,
                       finite("direction", direction), speed)


__all__ = ["DEFAULT_HEADINGS", "TurningLoad", "catmull_rom_weights", "heading_grid",
           "strip_turning_load", "table_turning_loads"]
