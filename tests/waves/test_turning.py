"""TurningLoad: wave loads at the encounter angle of each instant, every source."""

import math

import numpy as np
import pytest

from coursekeeper import NAVAL_VESSEL, SeaState, naval_vessel_sections, realise
from coursekeeper.validation import InputError
from coursekeeper.waves.bem import bem_wave_loads, default_bem_table
from coursekeeper.waves.rao import DOFS, MIRROR_SIGN
from coursekeeper.waves.rao_file import default_force_rao
from coursekeeper.waves.rao_loads import rao_wave_loads
from coursekeeper.waves.strip import strip_wave_load, strip_yaw_coefficients
from coursekeeper.waves.turning import (
    TurningLoad,
    catmull_rom_weights,
    heading_grid,
    strip_turning_load,
    table_turning_loads,
)

U = NAVAL_VESSEL.speed
CHI = math.radians(135.0)  # the paper's sea for a ship heading north
SEA = SeaState(hs=4.0, period=8.0, heading=CHI)
COMPONENTS = realise(SEA, 1)
HULL = naval_vessel_sections()
T = np.linspace(0.0, 300.0, 601)


def _sources():
    """(name, turning load, fixed-angle builder beta -> dict of WaveLoad)."""
    return [
        ("strip", strip_turning_load(COMPONENTS, CHI, U, HULL),
         lambda b: {"yaw": strip_wave_load(COMPONENTS, b, U, HULL)}),
        ("rao", table_turning_loads(COMPONENTS, CHI, U),
         lambda b: rao_wave_loads(COMPONENTS, b, U)),
        ("bem", table_turning_loads(COMPONENTS, CHI, U, default_bem_table()),
         lambda b: bem_wave_loads(COMPONENTS, b, U)),
    ]


SOURCES = _sources()


@pytest.mark.parametrize("name, turning, fixed", SOURCES, ids=[s[0] for s in SOURCES])
@pytest.mark.parametrize("psi_deg", [0.0, 45.0, 100.0, 180.0, 247.5, 315.0])
def test_at_a_fixed_grid_heading_it_is_todays_wave_load(name, turning, fixed, psi_deg):
    """On a grid angle (any multiple of 2.5 deg) the turning load at constant heading is
    the fixed-angle WaveLoad of the same source, component by component, to rounding; and
    so is its evaluation with the advance S = U cos(beta) t of straight running."""
    psi = math.radians(psi_deg)
    old = fixed(CHI - psi)
    for ch in turning.channels:
        new = turning.at_heading(psi, ch)
        scale = np.abs(turning.gain[turning.channel_index(ch)]).max()  # of every heading
        np.testing.assert_allclose(new.omega_e, old[ch].omega_e, rtol=0, atol=1e-15)
        np.testing.assert_allclose(new.cos_amp, old[ch].cos_amp, rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(new.sin_amp, old[ch].sin_amp, rtol=0, atol=1e-13 * scale)
        np.testing.assert_array_equal(new.phase, old[ch].phase)
        s = U * math.cos(CHI - psi) * T
        got = turning(T, psi, s)[:, turning.channel_index(ch)]
        np.testing.assert_allclose(got, old[ch](T), rtol=0, atol=1e-11 * scale)


def test_cubic_rule_is_exact_on_the_grid_periodic_and_reproduces_quadratics():
    n = 24
    grid = heading_grid(n)
    idx, w = catmull_rom_weights(grid, n)
    np.testing.assert_array_equal(w, np.tile([0.0, 1.0, 0.0, 0.0], (n, 1)))
    np.testing.assert_array_equal(idx[:, 1], np.arange(n))
    beta = np.random.default_rng(3).uniform(-10.0, 10.0, 200)
    i1, w1 = catmull_rom_weights(beta, n)
    i2, w2 = catmull_rom_weights(beta + 2.0 * math.pi, n)
    np.testing.assert_array_equal(i1, i2)
    np.testing.assert_allclose(w1, w2, atol=1e-12)
    np.testing.assert_allclose(w1.sum(axis=-1), 1.0, atol=1e-15)
    # Catmull-Rom is exact for polynomials of degree <= 2 on a uniform grid (away from
    # the wrap): sample a quadratic in the grid coordinate and compare inside one cell.
    u = np.linspace(5.0, 6.0, 11)
    i, ww = catmull_rom_weights(u * 2.0 * math.pi / n, n)
    q = 0.3 * np.arange(n) ** 2 - 2.0 * np.arange(n) + 1.0
    np.testing.assert_allclose(np.sum(q[i] * ww, axis=-1), 0.3 * u**2 - 2.0 * u + 1.0,
                               rtol=1e-12)


def test_strip_between_grid_angles_converges_to_eq_14_like_h_cubed():
    """Off the grid the interpolated strip moment approaches eq 14 evaluated directly,
    its error falling by ~8x when the grid step halves (a cubic rule)."""
    beta = np.deg2rad(np.array([17.3, 61.1, 123.7, 141.2, 200.9, 333.3]))
    k = COMPONENTS.wave_number
    d1, d2 = strip_yaw_coefficients(k[None, :], beta[:, None], HULL)
    exact = COMPONENTS.amplitude * (d1 - 1j * d2)
    errors = []
    for n in (72, 144, 288):
        got = strip_turning_load(COMPONENTS, CHI, U, HULL, n_headings=n).transfer(beta)[:, 0]
        errors.append(np.max(np.abs(got - exact)) / np.max(np.abs(exact)))
    assert errors[1] < 2e-3
    assert errors[0] / errors[1] > 5.0 and errors[1] / errors[2] > 5.0


@pytest.mark.parametrize("table", [default_force_rao(), default_bem_table()],
                         ids=["rao", "bem"])
def test_tables_keep_the_port_starboard_mirror_everywhere(table):
    """H_j(2 pi - beta) = s_j H_j(beta) holds on and off the grid (the grid values are
    mirrored and the cubic rule is symmetric); within one grid step of head and following
    seas only to the tables' residual odd-DOF loads there (< 1e-4 of their maximum), which
    a symmetric hull would not have."""
    load = table_turning_loads(COMPONENTS, CHI, U, table, dofs=DOFS)
    sign = MIRROR_SIGN[None, :, None]
    top = np.abs(load.gain).max(axis=(1, 2))[None, :, None]
    for deg, tol in (([10.0, 37.1, 90.0, 133.0, 175.0], 1e-12), ([1.2, 178.6], 1e-4)):
        beta = np.deg2rad(np.array(deg))
        a, b = load.transfer(beta), load.transfer(2.0 * math.pi - beta)
        assert np.all(np.abs(b - sign * a) <= tol * top)


def test_strip_moment_is_odd_and_vanishes_head_and_following():
    load = strip_turning_load(COMPONENTS, CHI, U, HULL)
    beta = np.deg2rad(np.array([11.0, 47.3, 95.0, 160.0]))
    np.testing.assert_allclose(load.transfer(-beta), -load.transfer(beta), rtol=0,
                               atol=1e-9 * np.abs(load.gain).max())
    assert np.abs(load.transfer(np.array([0.0, math.pi]))).max() < 1e-9 * np.abs(
        load.gain).max()


@pytest.mark.parametrize("name, turning, fixed", SOURCES, ids=[s[0] for s in SOURCES])
def test_a_turned_ship_sees_the_sea_of_its_new_heading(name, turning, fixed):
    """Sail 400 s at psi1, then turn instantly to psi2: afterwards the load is, sample by
    sample, the fixed-angle load of psi2 of a ship that passed the same advance at the
    same time, and not the old heading's."""
    psi1, psi2, t1 = 0.0, math.pi, 400.0
    s1 = U * math.cos(psi1 - CHI) * t1
    t = np.linspace(t1, t1 + 300.0, 901)
    s = s1 + U * math.cos(psi2 - CHI) * (t - t1)
    got = turning(t, psi2, s)
    for ch in turning.channels:
        scale = turning.at_heading(psi2, ch).amplitude.max()
        want = turning.at_heading(psi2, ch, t0=t1, advance0=s1)(t)
        np.testing.assert_allclose(got[:, turning.channel_index(ch)], want, rtol=0,
                                   atol=1e-10 * scale)
        np.testing.assert_allclose(want, fixed(CHI - psi2)[ch].with_phases(
            turning.phase - turning.wave_number * (s1 - U * math.cos(CHI - psi2) * t1))(t),
            rtol=0, atol=1e-10 * scale)
        old = turning.at_heading(psi1, ch)(t)
        assert np.std(old - want) > 0.3 * np.std(want)


def test_with_phases_shares_the_sea_and_changes_the_realisation():
    load = SOURCES[0][1]
    phase = np.random.default_rng(5).uniform(0, 2 * np.pi, load.n_components)
    other = load.with_phases(phase)
    assert other.gain is load.gain
    np.testing.assert_array_equal(other.at_heading(0.3).phase, load.at_heading(0.3).phase
                                  - load.phase + phase)


def test_bad_input_is_named():
    with pytest.raises(InputError, match="n_headings"):
        table_turning_loads(COMPONENTS, CHI, U, n_headings=100)  # 45 deg off the grid
    with pytest.raises(InputError, match="gain"):
        TurningLoad(("yaw",), [1.0], [0.1], [0.0], np.zeros((1, 8, 2)), 0.0, 1.0)
    with pytest.raises(InputError, match="channels"):
        TurningLoad(("yaw", "yaw"), [1.0], [0.1], [0.0], np.zeros((2, 8, 1)), 0.0, 1.0)
    with pytest.raises(InputError, match="channel"):
        SOURCES[0][1].at_heading(0.0, "roll")
    with pytest.raises(InputError, match="direction"):
        strip_turning_load(COMPONENTS, math.nan, U, HULL)


def test_one_instant_and_many_instants_give_the_same_loads():
    """The loops' scalar path and the vectorised path are two codings of one formula."""
    load = SOURCES[1][1]
    rng = np.random.default_rng(9)
    t, psi, s = rng.uniform(0, 500, 20), rng.uniform(-7, 7, 20), rng.uniform(-3e3, 3e3, 20)
    many = load(t, psi, s)
    one = np.array([load(a, b, c) for a, b, c in zip(t, psi, s, strict=True)])
    np.testing.assert_allclose(one, many, rtol=0, atol=1e-9 * np.abs(many).max())
    assert one.shape == many.shape == (20, 3)
