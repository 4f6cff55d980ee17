"""A wave yaw moment as a sum of encounter-frequency components (paper eq 14).

Both disturbance sources (the strip-theory Froude-Krylov moment of
:mod:`coursekeeper.waves.strip` and the VERES force RAO of :mod:`coursekeeper.waves.rao`)
reduce to the same object: for each regular wave component ``i``

    d(t) = sum_i  C_i cos(w_e,i t + eps_i) + S_i sin(w_e,i t + eps_i)

with ``C_i = d_i1 zeta_i`` and ``S_i = d_i2 zeta_i`` in N m. The simulator only
ever sees a :class:`WaveLoad`, so the source is chosen once, outside the time loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coursekeeper.validation import InputError, finite_array, with_phase


@dataclass(frozen=True)
class WaveLoad:
    """Yaw moment components of one sea realisation, seen by the moving ship.

    Parameters
    ----------
    omega_e : ndarray, shape (n,)
        Encounter frequency of each component, rad/s (may be negative in
        following seas; eq 13).
    cos_amp : ndarray, shape (n,)
        In-phase amplitude ``d_i1 zeta_i``, N m (eq 14).
    sin_amp : ndarray, shape (n,)
        Quadrature amplitude ``d_i2 zeta_i``, N m (eq 14).
    phase : ndarray, shape (n,)
        Random phase ``eps_i`` of the component, rad (eq 12).
    """

    omega_e: np.ndarray
    cos_amp: np.ndarray
    sin_amp: np.ndarray
    phase: np.ndarray

    def __post_init__(self):
        arrays = {}
        for name in ("omega_e", "cos_amp", "sin_amp", "phase"):
            a = finite_array(f"WaveLoad.{name}", getattr(self, name), ndim=1)
            if a.flags.writeable:  # the caller's array stays theirs (and writable)
                a = a.copy()
                a.setflags(write=False)
            arrays[name] = a
            object.__setattr__(self, name, a)
        n = {a.shape for a in arrays.values()}
        if len(n) != 1:
            raise InputError(f"WaveLoad arrays must share one shape, got {sorted(n)}")

    def with_phases(self, phase) -> WaveLoad:
        """The same components with other random phases (a new realisation of one sea).

        Only ``phase`` is checked: the frequencies and amplitudes are this load's,
        already checked and read-only, and are shared, not copied.

        Parameters
        ----------
        phase : array_like, shape (n,)
            Random phases ``eps_i``, rad (eq 12).
        """
        return with_phase(self, "WaveLoad", phase, self.omega_e.shape)

    @property
    def n_components(self) -> int:
        """Number of regular wave components."""
        return self.omega_e.shape[0]

    @property
    def amplitude(self) -> np.ndarray:
        """Amplitude of each moment component, ``sqrt(C^2 + S^2)``, N m."""
        return np.hypot(self.cos_amp, self.sin_amp)

    @property
    def variance(self) -> float:
        """Expected variance of ``d(t)`` over time, ``sum (C^2 + S^2) / 2``, (N m)^2."""
        return float(0.5 * np.sum(self.cos_amp**2 + self.sin_amp**2))

    def __call__(self, t):
        """Evaluate the yaw moment, eq 14.

        Parameters
        ----------
        t : float or array_like
            Time, s.

        Returns
        -------
        float or ndarray
            Yaw moment ``d(t)``, N m, of the shape of ``t``.
        """
        tt = np.asarray(t, dtype=float)
        arg = tt[..., None] * self.omega_e + self.phase
        d = np.cos(arg) @ self.cos_amp + np.sin(arg) @ self.sin_amp
        return float(d) if tt.ndim == 0 else d

    @classmethod
    def calm(cls) -> WaveLoad:
        """A load with no components: calm water, ``d(t) = 0``."""
        z = np.zeros(0)
        return cls(z, z, z, z)


def stack_loads(loads) -> tuple:
    """The loads of many ships (or channels) as four zero-padded arrays.

    Parameters
    ----------
    loads : sequence of WaveLoad or None
        One load per row; None is calm water (no components).

    Returns
    -------
    tuple of 4 ndarray, each shape (len(loads), n_max)
        ``(omega_e, cos_amp, sin_amp, phase)`` (rad/s, N m, N m, rad), each row padded
        with zeros to the most components of any load: a padding component has zero
        amplitude and adds exact zeros to the wave sum.

    Raises
    ------
    InputError
        If an entry is neither a WaveLoad nor None.
    """
    loads = list(loads)
    for w in loads:
        if w is not None and not isinstance(w, WaveLoad):
            raise InputError(f"loads must be WaveLoad objects or None, got {w!r}")
    n = max((w.n_components for w in loads if w is not None), default=0)
    arrays = tuple(np.zeros((len(loads), n)) for _ in range(4))
    for i, w in enumerate(loads):
        if w is not None:
            for a, src in zip(arrays, (w.omega_e, w.cos_amp, w.sin_amp, w.phase), strict=True):
                a[i, :w.n_components] = src
    return arrays


__all__ = ["WaveLoad", "stack_loads"]
