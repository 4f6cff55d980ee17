"""Tests of the VERES force-RAO table and the wave loads built from it (coursekeeper.waves.rao,
rao_file, rao_loads)."""

from __future__ import annotations

import json
import math
import os
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coursekeeper.ship.hull import NAVAL_VESSEL_XG
from coursekeeper.units import G_STANDARD
from coursekeeper.waves.rao import (
    DOFS,
    RAO_REFERENCES,
    VERES_REFERENCE_X,
    ForceRAO,
    interpolate,
    rao_reference_x,
)
from coursekeeper.waves.rao_file import default_force_rao, load_force_rao
from coursekeeper.waves.rao_loads import rao_wave_load, rao_wave_loads
from coursekeeper.waves.sea import WaveComponents
from coursekeeper.waves.wave_load import WaveLoad

RHO = 1014.0  # kg/m^3, the vessel data's density
U_PAPER = 15.0 * 1852.0 / 3600.0  # 7.7167 m/s
BETA_PAPER = math.radians(135.0)
HEAVE, SURGE, SWAY, ROLL, PITCH, YAW = (
    DOFS.index(n) for n in ("heave", "surge", "sway", "roll", "pitch", "yaw")
)


@pytest.fixture(scope="module")
def rao() -> ForceRAO:
    return load_force_rao()


def _wrap_deg(a):
    return np.rad2deg(np.mod(a + math.pi, 2.0 * math.pi) - math.pi)


def ittc_components(seed, n=60, hs=4.0, t1=8.0, w_lo=0.3, w_hi=3.0):
    """A duck-typed sea realisation: ITTC eq 10 (with hs^2), n equal bands, random phases."""
    edges = np.linspace(w_lo, w_hi, n + 1)
    dw = np.diff(edges)
    w = 0.5 * (edges[1:] + edges[:-1])
    s = 173.0 * hs**2 / (t1**4 * w**5) * np.exp(-691.0 / (t1**4 * w**4))
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, n)
    return SimpleNamespace(omega=w, amplitude=np.sqrt(2.0 * s * dw), phase=phase)


def box_fk_yaw(omega, beta, length=51.5, breadth=8.6, draught=2.3, n=100, rho=RHO):
    """Froude-Krylov yaw moment of a box hull (moments about midship), per unit amplitude.

    Side-wall pressure of ``zeta_a cos(w_e t - k(x cos b + y sin b) + eps)``:
    ``N = C cos(.) + S sin(.)`` with ``C = 2 rho g sum x D sin(kB sin b/2) sin(k x cos b) dx``
    and ``S = -2 rho g sum x D sin(kB sin b/2) cos(k x cos b) dx``, ``D = (1-e^{-kT})/k``.
    Returns ``(C, S)`` in N m/m.
    """
    x = ((np.arange(n) + 0.5) / n - 0.5) * length
    dx = length / n
    k = np.asarray(omega, dtype=float)[:, None] ** 2 / G_STANDARD
    d = (1.0 - np.exp(-k * draught)) / k
    w = 2.0 * rho * G_STANDARD * x * d * np.sin(k * breadth * math.sin(beta) / 2.0) * dx
    return np.sum(w * np.sin(k * x * math.cos(beta)), 1), -np.sum(
        w * np.cos(k * x * math.cos(beta)), 1
    )


# --------------------------------------------------------------------------- loading


def test_packaged_table_loads_with_its_shape_and_axes(rao):
    assert rao.amp.shape == rao.phase.shape == (6, 40, 12, 5)
    assert rao.freq[0] == pytest.approx(0.25) and rao.freq[-1] == pytest.approx(2.618)
    np.testing.assert_allclose(rao.speed, [0.0, 5.1, 6.2, 7.7, 8.7])
    assert rao.heading_labels == "mss_reversed"
    expected = [0, 30, 45, 60, 75, 90, 105, 120, 135, 150, 165, 180]
    np.testing.assert_allclose(np.rad2deg(rao.heading), expected, atol=1e-12)
    assert not rao.amp.flags.writeable and not rao.phase.flags.writeable
    with pytest.raises(AttributeError):
        rao.freq = rao.freq  # frozen


def test_tabulated_labels_put_the_beam_sea_null_at_75_degrees():
    raw = load_force_rao(headings="as_tabulated")
    np.testing.assert_allclose(
        np.rad2deg(raw.heading), [0, 15, 30, 45, 60, 75, 90, 105, 120, 135, 150, 180], atol=1e-12
    )
    null = int(np.argmin(raw.amp[SURGE, :, :, 0].mean(axis=0)))
    assert math.degrees(raw.heading[null]) == pytest.approx(75.0)  # impossible physically
    assert np.array_equal(raw.amp, load_force_rao(headings="mss_reversed").amp)


# --------------------------------------------------------------------------- conventions


def test_beam_sea_column_is_where_surge_vanishes_and_sway_roll_heave_peak(rao):
    beam = int(np.argmin(np.abs(rao.heading - math.pi / 2)))
    surge = rao.amp[SURGE]
    assert np.all(surge[:, beam, :] < 1e-6 * surge.max(axis=1))  # ~1e-2 against ~1e5 N/m
    for j in (SWAY, HEAVE):
        assert np.all(np.argmax(rao.amp[j, :15, :, 0], axis=1) == beam)  # w <= 0.74 rad/s
    assert np.all(np.argmax(rao.amp[ROLL, :8, :, 0], axis=1) == beam)


def test_long_wave_sway_and_surge_follow_sin_and_cos_of_the_relabelled_heading(rao):
    beam = 5
    sway = rao.amp[SWAY, 0, :, 0] / rao.amp[SWAY, 0, beam, 0]
    surge = rao.amp[SURGE, 0, :, 0] / rao.amp[SURGE, 0, 0, 0]
    np.testing.assert_allclose(sway, np.abs(np.sin(rao.heading)), atol=3e-3)
    np.testing.assert_allclose(surge, np.abs(np.cos(rao.heading)), atol=3e-3)
    raw = load_force_rao(headings="as_tabulated")  # the file's labels fail the same check
    assert np.max(np.abs(sway - np.abs(np.sin(raw.heading)))) > 0.2


def test_surge_is_mirror_symmetric_about_beam_seas(rao):
    # Froude-Krylov surge: |X(beta)| = |X(pi - beta)|; 165 deg has no 15 deg partner.
    pairs = [
        (i, int(np.argmin(np.abs(rao.heading - (math.pi - b))))) for i, b in enumerate(rao.heading)
    ]
    pairs = [(i, m) for i, m in pairs if abs(rao.heading[i] + rao.heading[m] - math.pi) < 1e-9]
    assert len(pairs) == 11
    for i, m in pairs:
        np.testing.assert_array_equal(rao.amp[SURGE][:, i, :], rao.amp[SURGE][:, m, :])


def test_frequency_axis_is_wave_frequency_surge_independent_of_speed(rao):
    # Froude-Krylov surge depends on k and beta only when tabulated against wave frequency.
    for v in range(1, rao.speed.size):
        assert np.array_equal(rao.amp[SURGE, ..., v], rao.amp[SURGE, ..., 0])
        assert np.array_equal(rao.phase[SURGE, ..., v], rao.phase[SURGE, ..., 0])
    for j in (SWAY, HEAVE, ROLL, PITCH, YAW):  # a true multi-speed table otherwise
        change = np.abs(rao.amp[j, ..., -1] - rao.amp[j, ..., 0]).max() / rao.amp[j].max()
        assert change > 0.1


def test_long_wave_phases_match_froude_krylov_signs_lead_convention(rao):
    # zeta = cos(w t) at the origin, F = |H| cos(w t + phi), x fwd, y stbd, z down.
    ph = rao.phase[:, 0, :, 0]  # 0.25 rad/s, zero speed
    assert _wrap_deg(ph[SURGE, 0]) == pytest.approx(90.0, abs=2)  # following: lead 90
    assert _wrap_deg(ph[SURGE, -1]) == pytest.approx(-90.0, abs=2)  # head: lag 90
    np.testing.assert_allclose(_wrap_deg(ph[SWAY, 1:-1]), 90.0, atol=2)  # towards starboard
    np.testing.assert_allclose(np.abs(_wrap_deg(ph[HEAVE])), 180.0, atol=4)  # z down


def test_yaw_phase_agrees_with_box_froude_krylov_in_quartering_seas(rao):
    w = np.array([0.8, 0.9, 1.0, 1.1])
    for beta_deg, sign in ((135.0, -1.0), (30.0, 1.0)):
        beta = math.radians(beta_deg)
        c, s = box_fk_yaw(w, beta)
        phi_fk = np.angle(c - 1j * s)  # C = |H| cos(phi), S = -|H| sin(phi)
        assert np.all(np.sign(c) == sign)
        h = interpolate(rao, "yaw", w, beta, 0.0)
        assert np.all(np.abs(_wrap_deg(np.angle(h) - phi_fk)) < 25.0)


def test_speed_corrections_are_erratic_only_where_following_seas_meet_w_e_zero(rao):
    # Column 0 must be following seas: there w_e = w - w^2 U / g passes through zero at
    # w = g / U (1.13..1.92 rad/s), where strip theory's speed terms break down.
    high = rao.freq > 1.0
    steps = np.sign(np.diff(rao.amp[PITCH][high], axis=-1))
    non_monotonic = np.any(steps[..., 1:] != steps[..., :1], axis=-1).sum(axis=0)
    assert non_monotonic[0] == high.sum() and non_monotonic[1] >= 12
    assert non_monotonic[-1] <= 5 and non_monotonic[-2] <= 5


def test_antisymmetric_dofs_vanish_in_head_and_following_seas(rao):
    for j in (SWAY, ROLL, YAW):
        scale = rao.amp[j].max()
        assert rao.amp[j][:, [0, -1], :].max() < 1e-5 * scale


# --------------------------------------------------------------------------- interpolation


def test_interpolation_reproduces_the_table_at_grid_points(rao):
    w, b, u = np.meshgrid(rao.freq, rao.heading, rao.speed, indexing="ij")
    for j, dof in enumerate(DOFS):
        h = interpolate(rao, dof, w, b, u)
        np.testing.assert_allclose(h, rao.complex[j], rtol=1e-12, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(
    dof=st.sampled_from(DOFS),
    w=st.floats(0.25, 2.618),
    beta=st.floats(0.0, math.pi),
    u=st.floats(0.0, 8.7),
)
def test_interpolated_amplitude_lies_between_the_neighbouring_grid_values(rao, dof, w, beta, u):
    j = DOFS.index(dof)

    def around(axis, x):
        i = int(np.clip(np.searchsorted(axis, x, side="right") - 1, 0, axis.size - 2))
        return [i, i + 1]

    block = rao.amp[j][np.ix_(around(rao.freq, w), around(rao.heading, beta), around(rao.speed, u))]
    a = abs(interpolate(rao, dof, w, beta, u))
    assert block.min() * (1 - 1e-12) <= a <= block.max() * (1 + 1e-12)


def test_interpolation_is_linear_in_amplitude_and_phase_between_frequencies(rao):
    i, b, v = 20, 9, 3
    h = interpolate(rao, "yaw", 0.5 * (rao.freq[i] + rao.freq[i + 1]), rao.heading[b], rao.speed[v])
    amp = 0.5 * (rao.amp[YAW, i, b, v] + rao.amp[YAW, i + 1, b, v])
    ph = 0.5 * (rao.phase[YAW, i, b, v] + rao.phase[YAW, i + 1, b, v])
    assert h == pytest.approx(amp * np.exp(1j * ph), rel=1e-12)


@pytest.mark.parametrize("axis", ["heading", "speed"])
def test_phase_between_columns_takes_the_short_arc_despite_2pi_offsets(rao, axis):
    # The tabulated columns carry arbitrary whole turns (phases up to 85 rad); the midpoint's
    # phase must lie on the shorter arc between its two neighbours, for every DOF and freq.
    w = rao.freq[:, None]
    if axis == "heading":
        b, u = 0.5 * (rao.heading[:-1] + rao.heading[1:])[None, :], rao.speed[2]
        pa, pb = rao.phase[:, :, :-1, 2], rao.phase[:, :, 1:, 2]
    else:
        b, u = rao.heading[8], 0.5 * (rao.speed[:-1] + rao.speed[1:])[None, :]
        pa, pb = rao.phase[:, :, 8, :-1], rao.phase[:, :, 8, 1:]
    offsets = np.abs(pb - pa)
    assert offsets.max() > 2 * math.pi  # the test is meaningful on this table
    for j, dof in enumerate(DOFS):
        pm = np.angle(interpolate(rao, dof, w, b, u))
        arc = np.abs(_wrap_deg(pb[j] - pa[j]))
        np.testing.assert_allclose(
            np.abs(_wrap_deg(pm - pa[j])) + np.abs(_wrap_deg(pb[j] - pm)), arc, atol=1e-6
        )


def test_port_starboard_symmetry(rao):
    w = np.linspace(0.3, 2.0, 9)
    for beta in (0.3, 1.0, BETA_PAPER, 2.9):
        for dof, s in zip(DOFS, (1, -1, 1, -1, 1, -1), strict=True):
            np.testing.assert_allclose(
                interpolate(rao, dof, w, 2 * math.pi - beta, 6.0),
                s * interpolate(rao, dof, w, beta, 6.0),
                rtol=1e-12,
                atol=1e-9,
            )
            np.testing.assert_allclose(  # -beta is 2 pi - beta
                interpolate(rao, dof, w, -beta, 6.0),
                interpolate(rao, dof, w, 2 * math.pi - beta, 6.0),
                rtol=1e-12,
                atol=1e-9,
            )


def test_extrapolation_policy(rao):
    w0, w1 = rao.freq[0], rao.freq[-1]
    for dof, n in zip(DOFS, (2, 2, 0, 2, 0, 2), strict=True):
        h0 = interpolate(rao, dof, w0, BETA_PAPER, 3.0)
        assert interpolate(rao, dof, 0.5 * w0, BETA_PAPER, 3.0) == pytest.approx(h0 * 0.5**n)
        assert interpolate(rao, dof, 3 * w1, BETA_PAPER, 3.0) == pytest.approx(
            interpolate(rao, dof, w1, BETA_PAPER, 3.0)
        )
    assert interpolate(rao, "yaw", 0.0, BETA_PAPER, 3.0) == 0.0
    assert abs(interpolate(rao, "heave", 0.0, BETA_PAPER, 3.0)) > 2e6  # hydrostatic limit
    # speed is clamped to the table
    assert interpolate(rao, "yaw", 0.7, 1.0, 20.0) == interpolate(rao, "yaw", 0.7, 1.0, 8.7)
    assert interpolate(rao, "yaw", 0.7, 1.0, -1.0) == interpolate(rao, "yaw", 0.7, 1.0, 0.0)


def test_interpolate_rejects_bad_input(rao):
    with pytest.raises(ValueError, match="dof"):
        interpolate(rao, "heel", 0.5, 1.0, 0.0)
    with pytest.raises(ValueError, match="omega"):
        interpolate(rao, "yaw", -0.5, 1.0, 0.0)
    with pytest.raises(ValueError, match="heading"):
        interpolate(rao, "yaw", 0.5, float("nan"), 0.0)


def test_moved_reference_transfers_the_yaw_moment(tabulated):
    moved = tabulated.moved_reference(2.35)
    h = tabulated.complex
    np.testing.assert_allclose(moved.complex[YAW], h[YAW] - 2.35 * h[SWAY], rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(moved.complex[:3], h[:3])
    back = moved.moved_reference(-2.35)
    np.testing.assert_allclose(back.complex, h, rtol=1e-9, atol=1e-3)
    # Long-wave beam seas: N/Y = 2.35 m, so the moment about 2.35 m forward nearly vanishes.
    assert h[YAW, 0, 5, 0] / h[SWAY, 0, 5, 0] == pytest.approx(2.35, abs=0.01)
    assert abs(moved.complex[YAW, 0, 5, 0]) < 0.01 * abs(h[YAW, 0, 5, 0])


# --------------------------------------------------------------- yaw sign and reference point

L_PP = 51.5
XG = -3.38  # CG = LCB of the naval vessel in the body frame, m
MIDSHIP = 25.75 - 23.79  # midships in the body frame, m
# Two VERES runs shipped with MSS (HYDRO/vessels_shipx, moments about their CG = LCB;
# tools/veres_yaw_evidence.py --veres): long-wave beam seas, share of Lpp.
VERES_HULLS_LCF_AFT_OF_LCB = (0.025, 0.061)  # S175, supply vessel
VERES_HULLS_LATERAL_AHEAD_OF_LCB = (0.016, 0.019)  # S175 (0.10 rad/s), supply (0.25 rad/s)


@pytest.fixture(scope="module")
def tabulated() -> ForceRAO:
    return load_force_rao(reference_x=0.0)


@pytest.fixture(scope="module")
def about_cg() -> ForceRAO:
    """The packaged table with its moments moved from the CG, where the evidence puts them."""
    return load_force_rao(reference_x=VERES_REFERENCE_X)


def _negated_yaw(table):
    phase = np.array(table.phase)
    phase[YAW] += math.pi
    return ForceRAO(table.freq, table.heading, table.speed, table.amp, phase)


def _long_wave(table, f=0):
    """(lateral force centre N/Y, centre of flotation -M/Z, roll lever K/Y) in beam seas, m."""
    beam = int(np.argmin(np.abs(table.heading - math.pi / 2)))
    h = table.complex[:, f, beam, 0]
    return (h[YAW] / h[SWAY]).real, -(h[PITCH] / h[HEAVE]).real, (h[ROLL] / h[SWAY]).real


def test_loader_moves_the_moments_from_the_cg_to_the_body_origin_by_default(
        rao, tabulated, about_cg, tmp_path):
    assert VERES_REFERENCE_X == NAVAL_VESSEL_XG == XG
    assert RAO_REFERENCES == {"cg": XG, "tabulated": 0.0}
    # the default is the table moved from the CG (the evidence's point) to the body origin
    np.testing.assert_array_equal(rao.complex, about_cg.complex)
    np.testing.assert_array_equal(default_force_rao().complex, about_cg.complex)
    np.testing.assert_array_equal(default_force_rao("cg").complex, about_cg.complex)
    np.testing.assert_array_equal(default_force_rao("tabulated").complex, tabulated.complex)
    np.testing.assert_array_equal(default_force_rao(0.0).complex, tabulated.complex)
    assert default_force_rao() is default_force_rao("cg")  # cached per point
    assert not np.array_equal(rao.complex[YAW], tabulated.complex[YAW])
    h, t = about_cg.complex, tabulated.complex
    np.testing.assert_allclose(h[YAW], t[YAW] + XG * t[SWAY], rtol=1e-9, atol=1e-6)  # N_O
    np.testing.assert_allclose(h[PITCH], t[PITCH] - XG * t[HEAVE], rtol=1e-9, atol=1e-6)
    for j in (SURGE, SWAY, HEAVE, ROLL):  # forces and roll (about the x axis) unchanged
        np.testing.assert_array_equal(about_cg.amp[j], tabulated.amp[j])
        np.testing.assert_array_equal(about_cg.phase[j], tabulated.phase[j])
    # a number is the point's x: midships moves N by -x Y
    mid = default_force_rao(MIDSHIP).complex
    np.testing.assert_allclose(mid[YAW], t[YAW] + MIDSHIP * t[SWAY], rtol=1e-9, atol=1e-6)
    # a user's file is taken as about the body origin unless told otherwise
    small = _write(tmp_path, _small_table())
    np.testing.assert_array_equal(load_force_rao(small).complex, load_force_rao(
        small, reference_x=0.0).complex)
    moved = load_force_rao(small, reference_x=2.0).complex
    table = load_force_rao(small).complex
    np.testing.assert_allclose(moved[YAW], table[YAW] + 2.0 * table[SWAY], atol=1e-12)
    with pytest.raises(ValueError, match="reference_x"):
        load_force_rao(reference_x=float("nan"))
    for bad, match in (("origin", "one of"), (True, "one of"), (None, "one of"),
                       (float("inf"), "finite"), (101.0, "within")):
        with pytest.raises(ValueError, match=match):
            rao_reference_x(bad)
    assert rao_reference_x("cg") == XG and rao_reference_x(-2) == -2.0


def test_yaw_in_phase_part_has_the_sign_of_bem_and_strip_whatever_the_reference():
    """The yaw part in phase with the elevation in oblique seas (the lengthwise phase
    variation, eq 14's d1 ~ k^2 cos(b) sum x^2 A) hardly depends on the reference point:
    it must have the sign of the BEM and the strip moment at every grid point, for any
    reference from 8 m aft to 4 m ahead of the origin. A negated yaw row fails everywhere."""
    from coursekeeper.ship.hull import naval_vessel_sections
    from coursekeeper.waves.bem import default_bem_table
    from coursekeeper.waves.sea import wave_number
    from coursekeeper.waves.strip import strip_yaw_coefficients

    table = load_force_rao(reference_x=0.0)
    w = table.freq[table.freq <= 1.2]
    b = table.heading[np.abs(table.heading - math.pi / 2) > math.radians(20.0)][1:-1]
    ww, bb = np.meshgrid(w, b, indexing="ij")
    assert ww.size == 29 * 7  # 0.25..1.14 rad/s; 30, 45, 60, 120, 135, 150, 165 deg
    bem = interpolate(default_bem_table(), "yaw", ww, bb, 0.0).real
    d1, _ = strip_yaw_coefficients(wave_number(ww), bb, naval_vessel_sections())
    assert np.all(np.sign(bem) == np.sign(d1))  # the two independent methods agree
    for x_ref in (-8.0, XG, 0.0, MIDSHIP, 4.0):
        for row_sign, agree in ((1.0, True), (-1.0, False)):
            n = (row_sign * interpolate(table, "yaw", ww, bb, 0.0)
                 + x_ref * interpolate(table, "sway", ww, bb, 0.0)).real
            assert np.all((np.sign(n) == np.sign(bem)) == agree), (x_ref, row_sign)
    for loaded in (load_force_rao(), load_force_rao(reference_x=VERES_REFERENCE_X)):
        assert np.all(np.sign(interpolate(loaded, "yaw", ww, bb, 0.0).real) == np.sign(bem))


def test_lateral_force_centre_lies_ahead_of_the_centre_of_flotation(tabulated):
    """Reference-free: N/Y - (-M/Z) is a distance between two centres. The VERES runs of
    two real hulls put the lateral one 4-8 % of L ahead; so does this table's yaw row
    (4.1 m = 8.0 % L); negated, it would lie 0.6 m aft."""
    lateral, flotation, _ = _long_wave(tabulated)
    assert lateral == pytest.approx(2.35, abs=0.01) and flotation == pytest.approx(-1.75, abs=0.01)
    assert 0.03 < (lateral - flotation) / L_PP < 0.09
    lat_neg, flo_neg, _ = _long_wave(_negated_yaw(tabulated))
    assert flo_neg == flotation and (lat_neg - flo_neg) < 0.0


def test_long_wave_centres_about_the_cg_fit_the_hull_and_the_bem(about_cg, tabulated):
    """About the CG (where the evidence puts the table's point) the LCF lies aft of the
    LCB and the lateral force centre ahead of it by what VERES gives real hulls; in beam
    seas the yaw moment about the body origin is in antiphase with the sway force, as the
    BEM's (both centres aft of the origin). About the body origin or midships the LCF
    would lie ahead of the LCB."""
    from coursekeeper.waves.bem import default_bem_table

    lateral, flotation, _ = _long_wave(about_cg)
    assert lateral == pytest.approx(-1.03, abs=0.01)
    assert flotation == pytest.approx(-5.13, abs=0.01)
    lo, hi = VERES_HULLS_LCF_AFT_OF_LCB
    assert lo <= (XG - flotation) / L_PP <= hi  # 3.4 % L
    assert 0.0 < (lateral - XG) / L_PP < 3.0 * VERES_HULLS_LATERAL_AHEAD_OF_LCB[1]  # 4.6 % L
    assert lateral < 0.0 < MIDSHIP
    bem_lateral, _, _ = _long_wave(default_bem_table())
    assert bem_lateral == pytest.approx(-3.30, abs=0.01)  # the stand-in hull's LCB: -3.38
    assert np.sign(lateral) == np.sign(bem_lateral)
    for x_ref in (0.0, MIDSHIP):  # the other hypotheses
        _, flo, _ = _long_wave(tabulated.moved_reference(-x_ref))
        assert flo > XG  # LCF ahead of the LCB: unlike both VERES hulls


def test_sway_and_roll_signs_agree_with_the_bem_in_beam_seas(rao):
    """Waves towards starboard (0 < beta < pi): sway leads the elevation by 90 deg and the
    roll moment is in phase with it (K/Y > 0) in both tables; from the other side both flip."""
    from coursekeeper.waves.bem import default_bem_table

    bem = default_bem_table()
    w = np.array([0.25, 0.4, 0.5])
    for table in (rao, bem):
        for beta, sign in ((math.pi / 2, 1.0), (1.5 * math.pi, -1.0)):
            y = interpolate(table, "sway", w, beta, 0.0)
            k = interpolate(table, "roll", w, beta, 0.0)
            np.testing.assert_allclose(_wrap_deg(np.angle(sign * y)), 90.0, atol=1.0)
            assert np.all((k / y).real > 0.5)
    assert _long_wave(rao)[2] == pytest.approx(1.12, abs=0.01)  # BEM 0.74, its FK part 1.22


# --------------------------------------------------------------------------- wave loads


def test_wave_load_follows_the_rao_convention_term_by_term(rao):
    c = ittc_components(3, n=12)
    load = rao_wave_load(c, BETA_PAPER, U_PAPER, rao)
    assert isinstance(load, WaveLoad)
    w_e = c.omega - c.omega**2 * U_PAPER * math.cos(BETA_PAPER) / G_STANDARD
    np.testing.assert_allclose(load.omega_e, w_e, rtol=1e-12)
    assert np.all(load.omega_e > c.omega)  # bow-quartering seas raise the frequency
    np.testing.assert_array_equal(load.phase, c.phase)
    h = interpolate(rao, "yaw", c.omega, BETA_PAPER, U_PAPER)  # at the wave frequency
    t = np.linspace(0.0, 100.0, 301)
    direct = np.sum(
        c.amplitude * np.abs(h) * np.cos(np.outer(t, w_e) + c.phase + np.angle(h)), axis=1
    )
    np.testing.assert_allclose(load(t), direct, rtol=1e-9, atol=1e-6 * np.abs(direct).max())


def test_wave_load_variance_is_half_the_sum_of_squared_amplitudes(rao):
    c = ittc_components(1)
    load = rao_wave_load(c, BETA_PAPER, U_PAPER, rao)
    h = interpolate(rao, "yaw", c.omega, BETA_PAPER, U_PAPER)
    expected = 0.5 * np.sum(c.amplitude**2 * np.abs(h) ** 2)
    assert load.variance == pytest.approx(expected, rel=1e-12)
    t = np.arange(0.0, 3600.0, 0.25)
    assert np.sqrt(np.mean(load(t) ** 2)) == pytest.approx(np.sqrt(expected), rel=0.03)


def test_loads_in_several_dofs_share_frequencies_and_phases(rao):
    c = WaveComponents(
        np.array([0.5, 0.7, 0.9]),
        np.array([0.5, 1.0, 0.4]),
        np.array([0.1, 2.0, 4.0]),
        np.full(3, 0.2),
    )
    loads = rao_wave_loads(c, BETA_PAPER, U_PAPER, rao=rao)
    assert set(loads) == {"sway", "roll", "yaw"}
    for load in loads.values():
        np.testing.assert_array_equal(load.omega_e, loads["yaw"].omega_e)
        np.testing.assert_array_equal(load.phase, c.phase)
    yaw = rao_wave_load(c, BETA_PAPER, U_PAPER, rao)
    np.testing.assert_array_equal(yaw.cos_amp, loads["yaw"].cos_amp)
    np.testing.assert_array_equal(yaw.sin_amp, loads["yaw"].sin_amp)
    # Mirrored sea (waves from the other bow): sway, roll and yaw change sign.
    mirrored = rao_wave_loads(c, 2 * math.pi - BETA_PAPER, U_PAPER, rao=rao)
    for dof in ("sway", "roll", "yaw"):
        np.testing.assert_allclose(
            mirrored[dof](np.linspace(0, 50, 11)), -loads[dof](np.linspace(0, 50, 11)), rtol=1e-9
        )


def test_rao_wave_load_rejects_objects_without_components():
    with pytest.raises(ValueError, match="omega"):
        rao_wave_load(SimpleNamespace(amplitude=[1.0], phase=[0.0]), BETA_PAPER, U_PAPER)
    with pytest.raises(ValueError, match="shape"):
        rao_wave_load(
            SimpleNamespace(omega=[0.5, 0.6], amplitude=[1.0], phase=[0.0]), BETA_PAPER, U_PAPER
        )


def test_yaw_moment_rms_is_within_a_factor_three_of_a_box_strip_estimate(rao):
    """Paper's condition: ITTC Hs 4 m, T1 8 s, 60 components, beta 135 deg, 15 kn."""
    c = ittc_components(1)
    assert 4.0 * math.sqrt(0.5 * np.sum(c.amplitude**2)) == pytest.approx(4.0, rel=0.01)
    rms_rao = math.sqrt(rao_wave_load(c, BETA_PAPER, U_PAPER, rao).variance)
    cc, ss = box_fk_yaw(c.omega, BETA_PAPER)
    rms_box = math.sqrt(0.5 * np.sum(c.amplitude**2 * (cc**2 + ss**2)))
    ratio = rms_box / rms_rao
    print(f"yaw RMS: RAO {rms_rao:.4g} N m, box Froude-Krylov {rms_box:.4g} N m, ratio {ratio:.3f}")
    # The box displaces 2.9x the ship's 357 m^3 (C_B = 0.35), so it should exceed the RAO.
    assert 1.0 < ratio < 3.0
    assert 1.0e6 < rms_rao < 3.0e6


# --------------------------------------------------------------------------- malformed files


def _small_table():
    """A 6 x 3 x 3 x 2 table with a surge null at 90 deg, as JSON-ready dict."""
    amp = np.ones((6, 3, 3, 2))
    amp[0, :, 1, :] = 0.0
    return {
        "source": "synthetic",
        "dof_order": list(DOFS),
        "axes": {
            "freq_rad_s": [0.5, 1.0, 1.5],
            "dir_rad": [0.0, 1.5708, 3.1416],
            "vel_m_s": [0.0, 5.0],
        },
        "amp": amp.tolist(),
        "phase": np.zeros((6, 3, 3, 2)).tolist(),
    }


def _write(tmp_path, obj, text=None):
    p = tmp_path / "rao.json"
    p.write_text(text if text is not None else json.dumps(obj))
    return p


def test_small_valid_table_loads_and_keeps_its_labels(tmp_path):
    r = load_force_rao(_write(tmp_path, _small_table()))
    assert r.heading_labels == "as_tabulated"
    np.testing.assert_allclose(r.heading, [0.0, math.pi / 2, math.pi], atol=1e-12)


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda d: d.pop("amp"), "lacks the key 'amp'"),
        (lambda d: d["axes"].pop("vel_m_s"), "vel_m_s"),
        (
            lambda d: d.__setitem__(
                "dof_order", ["sway", "surge", "heave", "roll", "pitch", "yaw"]
            ),
            "dof_order",
        ),
        (lambda d: d.__setitem__("amp", np.ones((6, 3, 2, 2)).tolist()), "amp must have shape"),
        (lambda d: d["phase"][2].pop(), "phase"),
        (lambda d: d["amp"][1][0][0].__setitem__(0, -1.0), "amp must be >= 0"),
        (lambda d: d["amp"][1][0][0].__setitem__(0, float("nan")), "finite"),
        (lambda d: d["axes"].__setitem__("freq_rad_s", [0.5, 0.4, 1.5]), "increasing"),
        (lambda d: d["axes"].__setitem__("dir_rad", [0.0, 0.5, 1.0]), "headings='auto'"),
    ],
)
def test_malformed_files_are_rejected_with_a_clear_message(tmp_path, mutate, match):
    d = _small_table()
    mutate(d)
    with pytest.raises(ValueError, match=match):
        load_force_rao(_write(tmp_path, d))


def test_non_json_and_missing_files_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="not valid JSON"):
        load_force_rao(_write(tmp_path, None, text="{amp: [1, 2"))
    with pytest.raises(ValueError, match="JSON object"):
        load_force_rao(_write(tmp_path, None, text="[1, 2, 3]"))
    with pytest.raises(ValueError, match="cannot read"):
        load_force_rao(tmp_path / "missing.json")
    with pytest.raises(ValueError, match="headings"):
        load_force_rao(headings="bow")


def test_hostile_table_files_are_refused_in_one_line(tmp_path):
    from coursekeeper.validation import InputError
    from coursekeeper.waves.rao_file import read_table_document

    fifo = tmp_path / "table.json"
    os.mkfifo(fifo)  # opening it would block
    bad = tmp_path / "bad.json"
    bad.write_bytes(b"\xff\xfe{")
    for path, why in ((fifo, "not a regular file"), ("/dev/zero", "not a regular file"),
                      (tmp_path, "not a regular file"), (bad, "cannot read"),
                      (tmp_path / "missing.json", "cannot read")):
        with pytest.raises(InputError, match=why):
            read_table_document(path, "x.json", "force RAO file")
