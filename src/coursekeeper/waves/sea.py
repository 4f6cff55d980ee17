"""Random-phase realisation of a long-crested sea (paper eqs 11-13).

A :class:`~coursekeeper.waves.spectra.SeaState` is turned into ``n`` regular wave
components by :func:`realise`; :func:`elevation` sums them (eq 12), seen from a
ship moving with speed ``U`` at encounter angle ``beta``.

Frames and signs. The body frame has x forward, y starboard, z down, and moves
with the ship at speed ``U`` along +x. A component propagating in the direction
``(cos beta, sin beta)`` of that frame has, at the body point ``(x, y)``, the phase

    theta = w_e t - k (x cos beta + y sin beta) + eps,  w_e = w - k U cos beta,

because the earth-fixed point is ``X = x + U t``. With deep water ``k = w^2 / g``
this is the corrected eq 13 (the print drops ``U``). Head seas (``beta = pi``)
raise the encounter frequency; in following seas it falls, and turns negative
when the ship overtakes the waves (``U > g / w``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coursekeeper.units import G_STANDARD
from coursekeeper.validation import InputError, finite, finite_array, positive, with_phase
from coursekeeper.waves.spectra import SeaState


def wave_number(omega, g=G_STANDARD):
    """Deep-water wave number ``k = omega^2 / g``.

    Parameters
    ----------
    omega : float or array_like
        Wave frequency (absolute, earth-fixed), rad/s.
    g : float, optional
        Gravity, m/s^2.

    Returns
    -------
    float or ndarray
        Wave number, rad/m.
    """
    w = np.asarray(omega, dtype=float)
    return w * w / positive("g", g)


def encounter_frequency(omega, speed, heading, g=G_STANDARD):
    """Encounter frequency, corrected eq 13: ``w_e = w - w^2 U cos(beta) / g``.

    Vectorised: ``omega``, ``speed`` and ``heading`` broadcast together.

    Parameters
    ----------
    omega : float or array_like
        Absolute wave frequency, rad/s.
    speed : float or array_like
        Ship speed ``U`` along its x axis, m/s.
    heading : float or array_like
        Encounter angle ``beta``, rad (``pi`` head seas, ``0`` following seas).
    g : float, optional
        Gravity, m/s^2.

    Returns
    -------
    float or ndarray
        Encounter frequency, rad/s (negative when the ship overtakes the waves).
    """
    w = np.asarray(omega, dtype=float)
    return w - wave_number(w, g) * np.asarray(speed, dtype=float) * np.cos(heading)  # eq 13


@dataclass(frozen=True)
class WaveComponents:
    """Regular components of one sea realisation (eqs 11-12).

    Parameters
    ----------
    omega : ndarray, shape (n,)
        Absolute wave frequency of each component, rad/s (> 0).
    amplitude : ndarray, shape (n,)
        Wave amplitude ``zeta_i = sqrt(2 S(omega_i) d_omega_i)``, m (eq 11).
    phase : ndarray, shape (n,)
        Random phase ``eps_i`` in ``[0, 2 pi)``, rad (eq 12).
    d_omega : ndarray, shape (n,)
        Width of the band each component represents, rad/s.
    """

    omega: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    d_omega: np.ndarray

    def __post_init__(self):
        shapes = set()
        for name in ("omega", "amplitude", "phase", "d_omega"):
            a = finite_array(f"WaveComponents.{name}", getattr(self, name), ndim=1).copy()
            a.setflags(write=False)
            object.__setattr__(self, name, a)
            shapes.add(a.shape)
        if len(shapes) != 1:
            raise InputError(f"WaveComponents arrays must share one shape, got {sorted(shapes)}")
        if np.any(self.omega <= 0.0):
            raise InputError(f"WaveComponents.omega must be > 0, got {self.omega!r}")
        if np.any(self.amplitude < 0.0):
            raise InputError(f"WaveComponents.amplitude must be >= 0, got {self.amplitude!r}")
        if np.any(self.d_omega <= 0.0):
            raise InputError(f"WaveComponents.d_omega must be > 0, got {self.d_omega!r}")

    def with_phases(self, phase) -> WaveComponents:
        """The same components with other random phases (a new realisation of one sea).

        Only ``phase`` is checked: the other arrays are this realisation's, already
        checked and read-only, and are shared, not copied.

        Parameters
        ----------
        phase : array_like, shape (n,)
            Random phases ``eps_i``, rad (eq 12).
        """
        return with_phase(self, "WaveComponents", phase, self.omega.shape)

    @property
    def n_components(self) -> int:
        """Number of regular components."""
        return self.omega.shape[0]

    @property
    def variance(self) -> float:
        """Variance of the elevation over time, ``sum zeta_i^2 / 2``, m^2 (~ m0 of the band)."""
        return float(0.5 * np.sum(self.amplitude**2))

    @property
    def wave_number(self) -> np.ndarray:
        """Deep-water wave number of each component, rad/m."""
        return wave_number(self.omega)


def draw_phases(sea: SeaState, rng: np.random.Generator) -> np.ndarray:
    """The random phases of a realisation of ``sea``: ``realise``'s first draw (eq 12).

    A fixed-frequency sea's realisations differ in these alone, so callers that keep its
    components may draw only them (the same numbers as :func:`realise`).

    Parameters
    ----------
    sea : SeaState
        The sea (its number of components).
    rng : numpy.random.Generator
        Random generator, advanced by the draw.
    """
    return rng.uniform(0.0, 2.0 * math.pi, size=sea.n_components)  # eq 12


def realise(sea: SeaState, rng) -> WaveComponents:
    """Draw one random-phase realisation of a sea state (eqs 11-12).

    The band ``sea.band`` is cut into ``n`` equal bands of width ``d_omega``;
    each component sits at its band centre, or, if ``sea.random_frequencies``,
    at a uniformly random frequency inside its band. Its amplitude is
    ``sqrt(2 S(omega_i) d_omega)`` (eq 11) and its phase uniform in ``[0, 2 pi)``.
    The phases are drawn first, so switching ``random_frequencies`` keeps them.

    Parameters
    ----------
    sea : SeaState
        Spectrum, height, period and discretisation.
    rng : numpy.random.Generator or int
        Random generator, or an integer seed for :func:`numpy.random.default_rng`.

    Returns
    -------
    WaveComponents
        The ``n`` components (zero amplitudes if ``sea.hs == 0``).
    """
    if not isinstance(rng, np.random.Generator):
        if isinstance(rng, bool) or not isinstance(rng, (int, np.integer)):
            raise InputError(f"rng must be a numpy.random.Generator or an int seed, got {rng!r}")
        rng = np.random.default_rng(int(rng))
    n = sea.n_components
    lo, hi = sea.band
    edges = np.linspace(lo, hi, n + 1)
    d_omega = np.diff(edges)
    phase = draw_phases(sea, rng)  # eq 12
    offset = rng.uniform(0.0, 1.0, size=n) if sea.random_frequencies else np.full(n, 0.5)
    omega = edges[:-1] + offset * d_omega
    amplitude = np.sqrt(2.0 * sea.spectrum_values(omega) * d_omega)  # eq 11
    return WaveComponents(omega, amplitude, phase, d_omega)


def elevation(components: WaveComponents, t, x=0.0, y=0.0, heading=0.0, speed=0.0,
              g=G_STANDARD):
    """Wave elevation seen from the moving body frame, eq 12.

    ``zeta = sum_i zeta_i cos(w_e,i t - k_i (x cos beta + y sin beta) + eps_i)``

    Parameters
    ----------
    components : WaveComponents
        The sea realisation.
    t : float or array_like
        Time, s.
    x, y : float or array_like, optional
        Body-frame point (x forward, y starboard), m; broadcast with ``t``.
    heading : float, optional
        Encounter angle ``beta``, rad. Irrelevant at ``x = y = 0`` and ``U = 0``.
    speed : float, optional
        Ship speed ``U``, m/s (0 gives the earth-fixed elevation).
    g : float, optional
        Gravity, m/s^2.

    Returns
    -------
    float or ndarray
        Elevation (positive up), m, of the broadcast shape of ``t``, ``x``, ``y``.
    """
    beta = finite("heading", heading)
    speed = finite("speed", speed)
    tt, xx, yy = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (t, x, y)))
    k = wave_number(components.omega, g)
    w_e = encounter_frequency(components.omega, speed, beta, g)  # eq 13
    arg = (
        tt[..., None] * w_e
        - k * (xx[..., None] * math.cos(beta) + yy[..., None] * math.sin(beta))
        + components.phase
    )
    zeta = np.cos(arg) @ components.amplitude  # eq 12
    return float(zeta) if zeta.ndim == 0 else zeta


__all__ = ["WaveComponents", "draw_phases", "elevation", "encounter_frequency", "realise",
           "wave_number"]
