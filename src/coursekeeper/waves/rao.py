"""First-order wave excitation force RAOs of the naval vessel (VERES, via MSS).

The packaged table ``data/naval_vessel_force_rao.json`` holds the six-DOF wave
excitation force RAOs of the 51.5 m naval vessel from a VERES strip-theory run,
as printed in the Marine Systems Simulator (MSS,
``CRAFT/SHIP/models/navalVesselRAOs/forceRAO_navalvessel.m``, "Processed VERES
data from file input.re8"): 40 frequencies x 12 directions x 5 speeds. It is a
second, independent source of the wave yaw moment ``d`` of eq 14, beside the
box-section Froude-Krylov sum of :mod:`coursekeeper.waves.strip`.

The file states neither its heading convention, nor its frequency axis, nor its
phase convention, nor the moment reference point. What the data show, and what
this module assumes, is below; ``tests/test_rao.py`` checks each finding.

This module holds the table (:class:`ForceRAO`, its axes and conventions) and its
interpolation (:func:`interpolate`); reading a table file and the packaged table are
:mod:`coursekeeper.waves.rao_file`, the wave loads built from a table
:mod:`coursekeeper.waves.rao_loads`.

1. Headings: the printed direction labels are wrong; 0 = following seas
   ------------------------------------------------------------------------
   The file labels its 12 columns ``0, 15, 30, ..., 150, 180`` deg (printed as
   radians to three decimals: ``0.262 ... 2.618 3.142``). The data contradict
   those labels:

   * Surge excitation must vanish in beam seas for any hull (the pressure does
     not vary along ``x``), and the surge amplitude is below 0.04 N/m, against
     1e4-1e5 N/m elsewhere, in the column labelled **75 deg**, at every frequency
     and speed. Sway and heave peak in that same column at every frequency up to
     0.74 rad/s, roll up to 0.64 rad/s.
   * Surge amplitudes are *exactly* equal in the column pairs (0, 11), (1, 9),
     (2, 8), (3, 7), (4, 6): mirror images about the beam-sea column 5, as
     Froude-Krylov surge ``|X(beta)| = |X(pi - beta)|`` requires. Column 10 has
     no partner.
   * In long waves (0.25 rad/s) sway ~ ``sin(beta)`` and surge ~ ``|cos(beta)|``.
     The sway amplitude of column 1 relative to column 5 is 0.499, of column 10
     0.258; ``sin 30 = 0.500``, ``sin 165 = 0.259``, while the labels would give
     ``sin 15 = 0.259`` and ``sin 150 = 0.500``. Surge: 0.867 (``cos 30``) and
     0.966 (``cos 165``). Every column matches to three digits.

   So the columns are at ``0, 30, 45, 60, 75, 90, 105, 120, 135, 150, 165,
   180`` deg, which is ``180 deg - reversed(labels)``: VERES measures the heading
   from the bow (0 = head seas), MSS from the stern (0 = following seas), and
   the MSS processing reverses the column order (see MSS ``read_veres_TF.m``) but
   this file kept the VERES label vector, which is not symmetric under
   ``h -> 180 - h`` because the VERES 165 deg (MSS 15 deg) column is missing.
   :func:`~coursekeeper.waves.rao_file.load_force_rao` relabels by default
   (``headings="auto"`` detects the beam-sea surge null; see there).

   After relabelling, column 0 is following seas (waves travelling along +x)
   and column 11 head seas, as the MSS convention says ("beta_wave: 0
   following sea, pi head sea", ``LIBRARY/environment/waveForceRAO.m``), and as
   this project uses. The physical check (with the phase convention of 3):
   Froude-Krylov surge in long waves leads the elevation by +90 deg in following
   seas and lags by 90 deg in head seas; the table has +90.3 deg in column 0 and
   -90.3 deg in column 11. Sway leads by +90 deg at ``0 < beta < pi`` (waves
   travelling towards +y, starboard). Heave is at -177 deg: the force is
   downwards-positive (``z`` down) and upwards under a crest. The yaw phase of a
   box-hull Froude-Krylov estimate (moments about midship) is 0 deg for
   ``beta < 90 deg`` and 180 deg for ``beta > 90 deg``; the table gives +2 deg
   at 30 deg and +166 deg at 135 deg (0.91 rad/s) as tabulated, -14 and -172 deg
   about the body origin (as loaded, see 4; the BEM and eq 14 give -35/-30 and
   -142 deg), drifting towards -90 deg (+90 deg as tabulated) in long waves with
   the sway force's lever about the reference point. At zero
   speed a time reversal maps (lead, following) onto (lag, head), so the sign
   checks confirm the pair "MSS lead convention + MSS heading". The forward-speed
   data agree with column 0 being following seas: above 1 rad/s, near and beyond
   ``w = g / U`` (1.13-1.92 rad/s) where a following sea's encounter frequency
   passes through zero and strip theory breaks down, the pitch amplitude varies
   non-monotonically with U at 13 of 13 frequencies in column 0 (12 in column 1,
   30 deg), against 5 (4) in columns 11 and 10, whose encounter frequency grows.

   Port-starboard symmetry fills ``pi < beta < 2 pi``: mirroring ``y -> -y``
   maps waves at ``beta`` onto waves at ``2 pi - beta`` and flips the sign of
   sway, roll and yaw while leaving surge, heave and pitch unchanged, so
   ``H_j(2 pi - beta) = s_j H_j(beta)`` with ``s = (+1, -1, +1, -1, +1, -1)``
   (MSS fills 180..360 deg the same way). Sway, roll and yaw vanish at 0 and
   180 deg (tabulated: < 4 N m/m against 1e6), so the extension is continuous.

2. The frequency axis is the wave frequency
   -----------------------------------------
   The surge amplitudes *and* phases are identical to all printed digits at all
   five speeds (0 .. 8.7 m/s) and all headings, while the other DOFs change with
   speed (pitch by up to 78 %). VERES computes surge from the Froude-Krylov
   pressure only, and the Froude-Krylov force depends on the wave number ``k =
   w^2 / g`` and the heading but not on the speed, *when tabulated against the
   wave frequency*; tabulated against the encounter frequency it would change
   with U at every heading but 90 deg. So the table is a true multi-speed table
   whose abscissa is the wave frequency, as MSS treats it (``freqs =
   vessel.forceRAO.w; % RAO wave frequencies``).
   :func:`~coursekeeper.waves.rao_loads.rao_wave_load` therefore looks the RAO up at the
   wave frequency ``w_i`` and makes the moment oscillate at the encounter frequency
   ``w_e,i`` of eq 13.

3. Phase convention: a lead against the elevation at the origin, unwrapped
   ----------------------------------------------------------------------
   MSS builds the load as ``tau_j = sum |H_j| zeta_i cos(w_e t + angle(H_j) +
   eps_i)`` against ``zeta = sum zeta_i cos(w_e t + eps_i)`` (``waveForceRAO.m``,
   Fossen 2021 eq 10.96), i.e. ``F = Re{H zeta_a e^{i w_e t}}`` with the phase a
   *lead* on the wave elevation at the hydrodynamic origin. This module uses
   the same (and the sign checks of 1 confirm it). The tabulated phases run
   from -42 to +85 rad: MSS ``unwrap``-ed them along the frequency axis of the
   concatenated heading columns, so each column is continuous in frequency
   (adjacent steps < pi) but carries an arbitrary multiple of 2 pi, different
   between columns and speeds. The phases are kept as tabulated; only
   ``exp(i phase)`` is physical.

   One difference from MSS: MSS uses ``|w_e|``; here the signed ``w_e`` of eq 13
   is kept (a following-sea component with ``w_e < 0`` runs backwards in time).
   For the quasi-static Froude-Krylov part ``F(t) = Re{H zeta(t)}`` holds for
   either sign, so the signed form keeps the force and the elevation in step.

4. Moment reference point: the CG; the yaw sign as tabulated
   ---------------------------------------------------------
   The file does not say about which point roll, pitch and yaw are taken. VERES
   takes them about the origin of its "motion coordinate system": in both VERES
   runs shipped with MSS (``HYDRO/vessels_shipx``, S175 and supply vessel) that is
   the CG longitudinally (``xmtn = LCG``), and MSS's own reader of VERES matrices
   says they are "computed in waterline just above CG" (``read_veres_ABC.m``; its
   force-RAO reader moves nothing). The table's long-wave limits (beam seas,
   0.25 rad/s, zero speed) place it the same way: the yaw moment is in phase with
   the sway force with ``N / Y = +2.35 m`` (the lateral force acts 2.35 m forward
   of the reference) and pitch/heave = ``+1.75 m`` puts the centre of flotation
   1.75 m aft of it (``M = -x_F Z`` for z down). About the CG (= LCB, xG =
   -3.38 m) the LCF then lies 3.4 % of L aft of the LCB and the lateral force
   centre 4.6 % of L ahead of it, as in the two VERES runs (LCF 2.5 and 6.1 % aft,
   lateral centre 1.2-2.4 % ahead of the LCB); about the body origin the LCF
   would lie 1.63 m *ahead* of the LCB, about midships 3.6 m ahead.

   The yaw row's sign is the table's own (MSS flips yaw with surge, heave and roll,
   ``T = diag(-1, 1, -1, -1, 1, -1)``, ``read_veres_TF.m``). The evidence that does
   not depend on the reference point: (i) in oblique seas the part of the yaw
   moment in phase with the elevation (the lengthwise phase variation, ``d1`` of
   eq 14) has the sign of the BEM and strip-theory moments at every grid point
   (and the opposite sign at every one if the row were negated), whatever the
   reference between -8 and +4 m; (ii) the lateral force centre lies 4.1 m ahead
   of the centre of flotation (``N/Y + M/Z``), as in the VERES runs (6-9 m); a
   negated row would put it 0.6 m aft. ``docs/wave_loads.md`` lists the numbers.

   So the yaw sign is kept, and the moments are read as about the CG: the packaged
   table (:func:`~coursekeeper.waves.rao_file.default_force_rao`,
   :func:`~coursekeeper.waves.rao_file.load_force_rao` without ``path``) has them moved
   from the CG to the body origin, ``N_O = N_CG + xG Y``
   (``ForceRAO.moved_reference(-xG)``; pitch likewise, roll and the forces unchanged),
   the point of eq 2 and of the other sources. ``reference="tabulated"`` keeps the
   moments as tabulated, taken as about the body origin: what MSS's ``waveForceRAO.m``
   does and what the paper used, so ``coursekeeper paper`` runs it
   (``sea.rao_reference``, ``docs/wave_loads.md``). Roll is taken on the waterline, as
   MSS reads VERES.

Interpolation
-------------
:func:`interpolate` is linear in amplitude and in phase (polar form), over
frequency, heading and speed. Polar interpolation keeps the amplitude between
its neighbours and follows the phase rotation between grid points; linear
interpolation of real and imaginary parts (MSS's choice) would cut the
amplitude by ``cos(dphi / 2)`` where the phase turns by ``dphi`` between
neighbours, and 5-10 % of the tabulated frequency steps turn by more than
pi/2. Along frequency the tabulated phases are continuous; across headings and
speeds each neighbour's phase is first moved by whole turns to within pi of
the other's. Grid points are reproduced exactly.

Outside the table:

* ``w < w_min`` (0.25 rad/s): amplitude ``A(w_min) (w / w_min)^n_j`` with the
  long-wave (Froude-Krylov, ``F ~ k ~ w^2``) exponent ``n = (2, 2, 0, 2, 0, 2)``
  (heave and pitch tend to their finite hydrostatic values); the tabulated
  slopes between the first two frequencies are 1.95-2.0, 2.0-2.8, -0.2, 2.0,
  0-0.8 and 2.0-2.5. Phase held. Below 0.25 rad/s an ITTC sea with ``T1 = 8 s``
  has a spectral density of ~exp(-43) of its peak.
* ``w > w_max`` (2.618 rad/s): amplitude and phase held at the last point
  (conservative; that tail carries 0.4 % of the wave variance at ``T1 = 8 s``).
* speed: linear between tabulated speeds, clamped to [0, 8.7] m/s.
* heading: any angle, wrapped to [0, 2 pi), symmetry above pi.

No warnings are issued; the policy is fixed and documented here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coursekeeper.ship.hull import NAVAL_VESSEL_XG
from coursekeeper.validation import InputError, finite, finite_array, one_of

DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
"""Degree-of-freedom names, in the table's order (body frame, x fwd, y stbd, z down)."""


MIRROR_SIGN = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
"""``s_j`` of ``H_j(2 pi - beta) = s_j H_j(beta)`` for a port-starboard symmetric hull."""


LONG_WAVE_EXPONENT = np.array([2.0, 2.0, 0.0, 2.0, 0.0, 2.0])
"""Exponent ``n_j`` of the amplitude taper ``(w / w_min)^n_j`` below the table."""


VERES_REFERENCE_X = NAVAL_VESSEL_XG
"""x of the packaged VERES table's moment reference point in the body frame as the evidence
places it, m: the CG (xG = -3.38 m), the origin of VERES's motion coordinates (module
notes, 4); the packaged table is loaded with it by default."""


RAO_REFERENCES = {"cg": VERES_REFERENCE_X, "tabulated": 0.0}
"""Named reference points of the packaged table's moments, x in the body frame, m:
``"cg"`` (the default, the evidence's) and ``"tabulated"`` (the moments as tabulated, taken
as about the body origin: MSS's ``waveForceRAO.m`` and the paper's reading)."""


MAX_REFERENCE_X = 100.0
"""Largest ``|x|`` of a numeric moment reference point, m (twice the vessel's length)."""


def rao_reference_x(reference) -> float:
    """The x of a moment reference point of the packaged table, m (body frame, forward +).

    Parameters
    ----------
    reference : {"cg", "tabulated"} or float
        A name of :data:`RAO_REFERENCES`, or the x of the point in m, within
        +-:data:`MAX_REFERENCE_X`.

    Returns
    -------
    float
        The point's x, m: -3.38 for ``"cg"``, 0 for ``"tabulated"``.

    Raises
    ------
    InputError
        Another name, a non-finite number or one out of range, in one line.
    """
    if isinstance(reference, str):
        if reference not in RAO_REFERENCES:
            raise InputError(f"rao reference must be one of {list(RAO_REFERENCES)} or a "
                             f"number in m, got {reference!r}")
        return float(RAO_REFERENCES[reference])
    if isinstance(reference, bool) or not isinstance(reference, (int, float, np.floating,
                                                                 np.integer)):
        raise InputError(f"rao reference must be one of {list(RAO_REFERENCES)} or a number "
                         f"in m, got {reference!r}")
    x = finite("rao reference", reference)
    if abs(x) > MAX_REFERENCE_X:
        raise InputError(f"rao reference must lie within +-{MAX_REFERENCE_X:g} m, got {x!r}")
    return x


def _strictly_increasing(name: str, a: np.ndarray) -> None:
    if a.size < 1 or np.any(np.diff(a) <= 0.0):
        raise InputError(f"{name} must be strictly increasing, got {a!r}")


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class ForceRAO:
    """A six-DOF first-order wave excitation force RAO table.

    ``H_j(w, beta, U) = amp[j] exp(i phase[j])`` is the complex force (DOF 1-3,
    N per m of wave amplitude) or moment (DOF 4-6, N m/m) such that a regular
    wave ``zeta(t) = zeta_a cos(w_e t + eps)`` at the origin excites
    ``F_j(t) = zeta_a |H_j| cos(w_e t + eps + arg H_j)`` (phase = lead).

    Parameters
    ----------
    freq : ndarray, shape (nf,)
        Wave frequency ``w`` (not the encounter frequency), rad/s, increasing, > 0.
    heading : ndarray, shape (nh,)
        Encounter angle ``beta``, rad, increasing, in ``[0, pi]``: 0 following
        seas, pi/2 waves travelling towards starboard, pi head seas.
    speed : ndarray, shape (nv,)
        Forward speed ``U``, m/s, increasing, >= 0.
    amp : ndarray, shape (6, nf, nh, nv)
        Amplitude ``|H_j|``, N/m (surge, sway, heave) or N m/m (roll, pitch, yaw).
    phase : ndarray, shape (6, nf, nh, nv)
        Phase ``arg H_j``, rad, continuous along frequency; any multiple of 2 pi.
    source : str
        Where the numbers come from.
    heading_labels : str
        How the headings were obtained from the file: ``"as_tabulated"`` or
        ``"mss_reversed"`` (``pi - reversed(labels)``, see the module notes).
    """

    freq: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    amp: np.ndarray
    phase: np.ndarray
    source: str = ""
    heading_labels: str = "as_tabulated"

    def __post_init__(self):
        freq = finite_array("ForceRAO.freq", self.freq, ndim=1)
        heading = finite_array("ForceRAO.heading", self.heading, ndim=1)
        speed = finite_array("ForceRAO.speed", self.speed, ndim=1)
        for name, a in (("freq", freq), ("heading", heading), ("speed", speed)):
            _strictly_increasing(f"ForceRAO.{name}", a)
        if freq[0] <= 0.0:
            raise InputError(f"ForceRAO.freq must be > 0, got {freq[0]!r}")
        if heading[0] < 0.0 or heading[-1] > math.pi:
            raise InputError(f"ForceRAO.heading must lie in [0, pi] rad, got {heading!r}")
        if speed[0] < 0.0:
            raise InputError(f"ForceRAO.speed must be >= 0, got {speed[0]!r}")
        shape = (len(DOFS), freq.size, heading.size, speed.size)
        amp = finite_array("ForceRAO.amp", self.amp)
        phase = finite_array("ForceRAO.phase", self.phase)
        for name, a in (("amp", amp), ("phase", phase)):
            if a.shape != shape:
                raise InputError(
                    f"ForceRAO.{name} must have shape (dof, freq, dir, vel) = {shape}, "
                    f"got {a.shape}"
                )
        if np.any(amp < 0.0):
            raise InputError("ForceRAO.amp must be >= 0 (the phase carries the sign)")
        one_of("ForceRAO.heading_labels", self.heading_labels, ("as_tabulated", "mss_reversed"))
        for name, a in (
            ("freq", freq),
            ("heading", heading),
            ("speed", speed),
            ("amp", amp),
            ("phase", phase),
        ):
            object.__setattr__(self, name, _readonly(a))

    @property
    def complex(self) -> np.ndarray:
        """Complex RAO ``amp exp(i phase)``, shape (6, nf, nh, nv)."""
        return self.amp * np.exp(1j * self.phase)

    @staticmethod
    def dof_index(dof: str) -> int:
        """Index of a DOF name in :data:`DOFS`.

        Parameters
        ----------
        dof : str
            One of :data:`DOFS` ("surge", "sway", "heave", "roll", "pitch", "yaw").
        """
        return DOFS.index(one_of("dof", dof, DOFS))

    def moved_reference(self, dx: float, dz: float = 0.0) -> ForceRAO:
        """The same RAO with the moments taken about another point.

        For the point ``(dx, 0, dz)`` of the table's frame (x forward, z down):
        ``K' = K + dz Y``, ``M' = M + dx Z - dz X``, ``N' = N - dx Y``; forces
        unchanged.

        Parameters
        ----------
        dx : float
            Longitudinal position of the new reference point, m (forward +).
        dz : float, optional
            Vertical position of the new reference point, m (down +).

        Returns
        -------
        ForceRAO
            A new table; the moved moments' phases are unwrapped along frequency (roll
            kept as tabulated if ``dz = 0``).
        """
        dx = finite("dx", dx)
        dz = finite("dz", dz)
        h = self.complex
        x, y, z, k, m, n = h
        moved = {3: k + dz * y, 4: m + dx * z - dz * x, 5: n - dx * y}
        if dz == 0.0:  # roll unchanged: keep its tabulated amplitudes and phases
            del moved[3]
        amp = np.array(self.amp)
        phase = np.array(self.phase)
        for j, hj in moved.items():
            amp[j] = np.abs(hj)
            phase[j] = np.unwrap(np.angle(hj), axis=0)
        return ForceRAO(
            self.freq,
            self.heading,
            self.speed,
            amp,
            phase,
            source=f"{self.source} [moments moved to dx={dx} m, dz={dz} m]",
            heading_labels=self.heading_labels,
        )


def _bracket(axis: np.ndarray, x: np.ndarray):
    """Lower index and weight of linear interpolation on ``axis``, clamped at the ends."""
    if axis.size == 1:
        return np.zeros(x.shape, dtype=int), np.zeros(x.shape)
    xc = np.clip(x, axis[0], axis[-1])
    i = np.clip(np.searchsorted(axis, xc, side="right") - 1, 0, axis.size - 2)
    w = (xc - axis[i]) / (axis[i + 1] - axis[i])
    return i, w


def _wrap(a):
    return np.mod(a + math.pi, 2.0 * math.pi) - math.pi


def interpolate(rao: ForceRAO, dof: str, omega, heading, speed):
    """Complex RAO of one DOF at wave frequency, heading and speed.

    Linear in amplitude and phase (see the module notes for the policy outside
    the table and across the symmetric half ``pi < beta < 2 pi``).

    Parameters
    ----------
    rao : ForceRAO
        The table.
    dof : str
        One of :data:`DOFS`.
    omega : float or array_like
        Wave frequency, rad/s, >= 0.
    heading : float or array_like
        Encounter angle ``beta``, rad (pi head seas, 0 following seas); any value,
        wrapped to ``[0, 2 pi)``.
    speed : float or array_like
        Forward speed, m/s; clamped to the tabulated range.

    Returns
    -------
    complex or ndarray of complex
        ``H = |H| exp(i phi)``, N/m or N m/m, of the broadcast shape of the inputs.
    """
    j = ForceRAO.dof_index(dof)
    w_in = np.asarray(omega, dtype=float)
    b_in = np.asarray(heading, dtype=float)
    u_in = np.asarray(speed, dtype=float)
    for name, a in (("omega", w_in), ("heading", b_in), ("speed", u_in)):
        if not np.all(np.isfinite(a)):
            raise InputError(f"{name} must be finite, got {a!r}")
    if np.any(w_in < 0.0):
        raise InputError(f"omega must be >= 0 (a wave frequency), got {w_in!r}")
    w, b, u = np.broadcast_arrays(w_in, b_in, u_in)
    scalar = w.ndim == 0
    w, b, u = (np.atleast_1d(a).ravel() for a in (w, b, u))

    # Heading: wrap to [0, 2 pi), fold the upper half with the mirror sign.
    b = np.mod(b, 2.0 * math.pi)
    upper = b > math.pi
    b = np.where(upper, 2.0 * math.pi - b, b)
    sign = np.where(upper, MIRROR_SIGN[j], 1.0)

    amp, phase = rao.amp[j], rao.phase[j]  # (nf, nh, nv)
    fi, fw = _bracket(rao.freq, w)
    hi, hw = _bracket(rao.heading, b)
    vi, vw = _bracket(rao.speed, u)

    corners_a, corners_p, weights = [], [], []
    for dh, wh in ((0, 1.0 - hw), (1, hw)):
        for dv, wv in ((0, 1.0 - vw), (1, vw)):
            h_idx = np.minimum(hi + dh, rao.heading.size - 1)
            v_idx = np.minimum(vi + dv, rao.speed.size - 1)
            f1 = np.minimum(fi + 1, rao.freq.size - 1)
            a = (1.0 - fw) * amp[fi, h_idx, v_idx] + fw * amp[f1, h_idx, v_idx]
            p = (1.0 - fw) * phase[fi, h_idx, v_idx] + fw * phase[f1, h_idx, v_idx]
            corners_a.append(a)
            corners_p.append(p)
            weights.append(wh * wv)
    ref = corners_p[0]
    a = sum(wt * ca for wt, ca in zip(weights, corners_a, strict=True))
    p = sum(wt * (ref + _wrap(cp - ref)) for wt, cp in zip(weights, corners_p, strict=True))

    # Long-wave taper below the first tabulated frequency (above: held by the clamp).
    below = w < rao.freq[0]
    a = np.where(below, a * (w / rao.freq[0]) ** LONG_WAVE_EXPONENT[j], a)

    h = sign * a * np.exp(1j * p)
    return (
        complex(h[0])
        if scalar
        else h.reshape(np.broadcast_shapes(w_in.shape, b_in.shape, u_in.shape))
    )


__all__ = ["DOFS", "LONG_WAVE_EXPONENT", "MAX_REFERENCE_X", "MIRROR_SIGN", "RAO_REFERENCES",
           "VERES_REFERENCE_X", "ForceRAO", "interpolate", "rao_reference_x"]
