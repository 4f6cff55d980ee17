"""The ship under a held rudder order: eq 9 and the truth model, one ship or a fleet."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from coursekeeper.apps.bench import make_loads
from coursekeeper.engine.stepper import HeldRudderFleet, HeldRudderShip
from coursekeeper.numerics.jit import numba_available
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.truth import FourDofVessel, four_dof_rhs, initial_state
from coursekeeper.ship.vessel import NAVAL_VESSEL
from coursekeeper.waves.wave_load import WaveLoad

MODEL = NAVAL_VESSEL.steering_model()
TRUTH = FourDofVessel()
DEG = np.pi / 180


@pytest.fixture(scope="module")
def rao_loads(rao_loads_of):
    return rao_loads_of(3)


@pytest.mark.parametrize("waves", [False, True], ids=["calm", "waves"])
def test_truth_model_under_a_held_rudder_matches_dop853(waves, rao_loads):
    loads = rao_loads if waves else None
    ship = HeldRudderShip(TRUTH, loads, dt=0.05, psi0=0.1)
    ship.advance(-10 * DEG, 60.0)

    def rhs(t, x):
        w = [0.0] * 3 if loads is None else [loads[c](t) for c in ("sway", "roll", "yaw")]
        return four_dof_rhs(t, x, np.array([-10 * DEG, *w]), TRUTH)

    sol = solve_ivp(rhs, (0.0, 60.0), initial_state(TRUTH, 0.1), method="DOP853", rtol=1e-11,
                    atol=1e-12)
    np.testing.assert_allclose(ship.state[0, :8], sol.y[:, -1], rtol=1e-6, atol=1e-9)
    assert ship.psi == pytest.approx(sol.y[5, -1], rel=1e-6)
    assert ship.r == pytest.approx(sol.y[3, -1], rel=1e-6)


def test_a_fleet_ship_is_the_ship_alone_bit_for_bit(rao_loads):
    arrays = make_loads(3, components=60, seed=2)
    loads = [WaveLoad(*(a[i] for a in arrays)) for i in range(3)]
    machinery = RudderActuator(max_rate=np.deg2rad(5), time_constant=0.3)
    fleet = HeldRudderFleet(MODEL, loads, machinery, dt=0.05, psi0=[0.0, 0.1, -0.2])
    alone = HeldRudderShip(MODEL, loads[1], machinery, dt=0.05, psi0=0.1)
    truth_fleet = HeldRudderFleet(TRUTH, [None, rao_loads], dt=0.05)
    truth_alone = HeldRudderShip(TRUTH, rao_loads, dt=0.05)
    for k in range(40):
        orders = np.array([0.1, -0.3 * np.sin(0.2 * k), 0.2])
        fleet.advance(orders, 0.5)
        alone.advance(orders[1], 0.5)
        truth_fleet.advance(orders[:2], 0.5)
        truth_alone.advance(orders[1], 0.5)
    np.testing.assert_array_equal(fleet.state[1], alone.state[0])
    np.testing.assert_array_equal(truth_fleet.state[1], truth_alone.state[0])
    assert np.all(np.abs(fleet.rudder) <= machinery.max_angle)


def test_a_restarted_ship_follows_a_fresh_one(rao_loads):
    """A ship restarted at fleet time T (its sea phase-shifted) = a fresh ship from 0."""
    arrays = make_loads(2, components=60, seed=4)
    first, second = (WaveLoad(*(a[i] for a in arrays)) for i in range(2))
    for plant, load_a, load_b in ((MODEL, first, second), (TRUTH, rao_loads, None)):
        fleet = HeldRudderFleet(plant, [load_a, load_a], dt=0.05)
        fleet.advance([0.1, -0.1], 37.5)
        fleet.restart(1, load_b, psi0=0.2)
        fresh = HeldRudderShip(plant, load_b, dt=0.05, psi0=0.2)
        for _ in range(30):
            fleet.advance([0.1, 0.05], 0.5)
            fresh.advance(0.05, 0.5)
        np.testing.assert_allclose(fleet.state[1], fresh.state[0], rtol=1e-9, atol=1e-12)


def test_bad_fleets_are_refused():
    with pytest.raises(ValueError, match="plant"):
        HeldRudderFleet("ship", [None])
    with pytest.raises(ValueError, match="at least one ship"):
        HeldRudderFleet(MODEL, [])
    with pytest.raises(ValueError, match="psi0"):
        HeldRudderFleet(MODEL, [None, None], psi0=[0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="dicts with keys"):
        HeldRudderFleet(TRUTH, [{"heave": None}])
    with pytest.raises(ValueError, match="whole number of dt"):
        HeldRudderShip(MODEL).advance(0.0, 0.07)


@pytest.mark.numba
@pytest.mark.parametrize("plant", ["1dof", "4dof"])
def test_compiled_stepper_equals_the_numpy_reference_over_an_episode(plant, rao_loads):
    """The compiled loop and numpy over ships integrate the same kernels: equal to 1e-12."""
    if plant == "1dof":
        arrays = make_loads(3, components=60, seed=5)
        model, loads = MODEL, [WaveLoad(*(a[i] for a in arrays)) for i in range(3)]
    else:
        model, loads = TRUTH, [rao_loads, None, rao_loads]
    machinery = RudderActuator(max_rate=np.deg2rad(5), time_constant=0.3)
    fleets = [HeldRudderFleet(model, loads, machinery, dt=0.05, psi0=[0.0, 0.1, -0.2],
                              engine=e) for e in ("numpy", "numba")]
    assert [f.engine for f in fleets] == ["numpy", "numba"]
    for k in range(250):  # 125 s = 2500 steps: past two wave resynchronisations (every 1000)
        orders = 0.3 * np.sin(0.05 * k + np.arange(3))
        for f in fleets:
            f.advance(orders, 0.5)
        if k == 120:
            for f in fleets:
                f.restart(1, loads[0], psi0=0.05)
    ref, got = fleets
    scale = np.maximum(np.abs(ref.state).max(axis=0), 1.0)
    np.testing.assert_allclose(got.state / scale, ref.state / scale, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.d, ref.d, rtol=1e-12, atol=1e-12 * np.abs(ref.d).max())
    np.testing.assert_array_equal(got.rudder, ref.rudder)
    assert got.t == ref.t


@pytest.mark.numba
def test_a_big_compiled_fleet_computes_each_ship_as_alone_bit_for_bit():
    """Vectorised over ships, every lane computes what the ship alone would."""
    arrays = make_loads(37, components=60, seed=3)
    loads = [WaveLoad(*(a[i] for a in arrays)) for i in range(37)]
    fleet = HeldRudderFleet(MODEL, loads, dt=0.05, psi0=np.linspace(-0.2, 0.2, 37))
    alone = HeldRudderShip(MODEL, loads[21], dt=0.05, psi0=float(fleet.psi_all[21]))
    for k in range(50):
        orders = 0.2 * np.cos(0.3 * k + np.arange(37))
        fleet.advance(orders, 0.5)
        alone.advance(float(orders[21]), 0.5)
    np.testing.assert_array_equal(fleet.state[21], alone.state[0])
    assert fleet.d[21] == alone.wave_moment


@pytest.mark.numba
def test_a_big_truth_model_fleet_computes_each_ship_as_alone_bit_for_bit(rao_loads):
    """The truth model vectorised over ships (inline sine and cosine): lane = ship alone."""
    fleet = HeldRudderFleet(TRUTH, [rao_loads] * 19, dt=0.05, psi0=np.linspace(-3, 40, 19))
    alone = HeldRudderShip(TRUTH, rao_loads, dt=0.05, psi0=float(fleet.psi_all[13]))
    for k in range(40):
        orders = 0.3 * np.cos(0.2 * k + np.arange(19))
        fleet.advance(orders, 0.5)
        alone.advance(float(orders[13]), 0.5)
    np.testing.assert_array_equal(fleet.state[13], alone.state[0])


def test_engine_is_checked():
    with pytest.raises(ValueError, match="engine"):
        HeldRudderFleet(MODEL, [None], engine="fortran")


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_ships_restarted_together_equal_ships_restarted_one_by_one(engine):
    if engine == "numba" and not numba_available():
        pytest.skip("numba not installed")
    arrays = make_loads(6, components=20, seed=8)
    loads = [WaveLoad(*(a[i] for a in arrays)) for i in range(6)]
    fresh = make_loads(2, components=20, seed=9)
    new = [WaveLoad(*(a[i] for a in fresh)) for i in range(2)]
    fleets = [HeldRudderFleet(MODEL, loads, dt=0.05, psi0=0.1, engine=engine) for _ in range(2)]
    for f in fleets:
        f.advance(0.1, 12.0)
    fleets[0].restart_ships([4, 1], new, psi0=[0.3, -0.2], r0=0.01)
    fleets[1].restart(4, new[0], psi0=0.3, r0=0.01)
    fleets[1].restart(1, new[1], psi0=-0.2, r0=0.01)
    for f in fleets:
        f.advance(np.linspace(-0.2, 0.2, 6), 30.0)
    np.testing.assert_array_equal(fleets[0].state, fleets[1].state)
    np.testing.assert_array_equal(fleets[0].d, fleets[1].d)


@pytest.mark.parametrize("truth", [False, True], ids=["1dof", "4dof"])
@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_ships_rephased_equal_ships_restarted_in_their_loads_with_new_phases(
        engine, truth, rao_loads):
    """rephase_ships (new phases set in place) = restart_ships with the loads' with_phases,
    bit for bit, and the ships not restarted are untouched."""
    if engine == "numba" and not numba_available():
        pytest.skip("numba not installed")
    plant, own = (TRUTH, rao_loads) if truth else (MODEL, rao_loads["yaw"])
    fleets = [HeldRudderFleet(plant, [own] * 4, dt=0.05, psi0=0.1, engine=engine)
              for _ in range(2)]
    for f in fleets:
        f.advance(0.1, 7.35)
    m = rao_loads["yaw"].n_components
    phases = np.random.default_rng(5).uniform(0.0, 2 * np.pi, size=(2, m))
    new = [({k: w.with_phases(p) for k, w in own.items()} if truth else own.with_phases(p))
           for p in phases]
    fleets[0].rephase_ships([3, 0], phases, psi0=[0.3, -0.2], r0=0.01)
    fleets[1].restart_ships([3, 0], new, psi0=[0.3, -0.2], r0=0.01)
    for f in fleets:
        f.advance(np.linspace(-0.2, 0.2, 4), 20.0)
    np.testing.assert_array_equal(fleets[0].state, fleets[1].state)
    np.testing.assert_array_equal(fleets[0].d, fleets[1].d)
    alone = HeldRudderFleet(plant, [own], dt=0.05, psi0=0.1, engine=engine)
    alone.advance(0.1, 7.35)
    alone.advance(np.linspace(-0.2, 0.2, 4)[1], 20.0)
    np.testing.assert_array_equal(fleets[0].state[1], alone.state[0])  # not restarted
    with pytest.raises(ValueError, match=r"phases must have shape \(2, m <= "):
        fleets[0].rephase_ships([3, 0], np.zeros((3, m)))
    with pytest.raises(ValueError, match="phases must be finite"):
        fleets[0].rephase_ships([1], np.full((1, m), np.nan))
    with pytest.raises(ValueError, match="distinct"):
        fleets[0].rephase_ships([1, 1], phases)


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_rephasing_a_truth_fleet_with_channels_of_other_widths(engine, rao_loads):
    """Calm sway and roll beside a 60-component yaw, or a narrower sway: each channel takes
    the first of the phases (as with_phases on each load would); a bad call changes nothing."""
    if engine == "numba" and not numba_available():
        pytest.skip("numba not installed")
    yaw = rao_loads["yaw"]
    m = yaw.n_components
    narrow = WaveLoad(*(getattr(rao_loads["sway"], f)[:20]
                        for f in ("omega_e", "cos_amp", "sin_amp", "phase")))
    phases = np.random.default_rng(6).uniform(0.0, 2 * np.pi, size=(1, m))
    for own in ({"yaw": yaw}, {"sway": narrow, "yaw": yaw}):
        fleets = [HeldRudderFleet(TRUTH, [own] * 2, dt=0.05, engine=engine) for _ in range(2)]
        for f in fleets:
            f.advance(0.05, 3.0)
        new = {k: w.with_phases(phases[0, :w.n_components]) for k, w in own.items()}
        fleets[0].rephase_ships([1], phases, psi0=0.2)
        fleets[1].restart_ships([1], [new], psi0=0.2)
        for f in fleets:
            f.advance(-0.1, 10.0)
        np.testing.assert_array_equal(fleets[0].state, fleets[1].state)
        before = fleets[0].state.copy(), [w.phase.copy() for w in fleets[0]._waves]
        with pytest.raises(ValueError, match=rf"m <= {m}\), got \(1, {m + 1}\)"):
            fleets[0].rephase_ships([1], np.zeros((1, m + 1)))
        with pytest.raises(ValueError, match="psi0"):
            fleets[0].rephase_ships([1], phases, psi0=np.nan)
        np.testing.assert_array_equal(fleets[0].state, before[0])
        for w, phase in zip(fleets[0]._waves, before[1], strict=True):
            np.testing.assert_array_equal(w.phase, phase)


@pytest.mark.parametrize("ships, loads, kwargs, match", [
    ([1, 1], [None, None], {}, "distinct"),
    ([7], [None], {}, "below 6"),
    ([0.5], [None], {}, "indices"),
    ([0, 2], [None], {}, "one entry per ship"),
    ([0, 2], [None, None], {"psi0": [0.1, np.nan]}, "psi0"),
])
def test_bad_restarts_are_refused(ships, loads, kwargs, match):
    fleet = HeldRudderFleet(MODEL, [None] * 6)
    with pytest.raises(ValueError, match=match):
        fleet.restart_ships(ships, loads, **kwargs)


def test_per_ship_values_are_checked_with_one_clear_line():
    with pytest.raises(ValueError, match="psi0 must be numeric"):
        HeldRudderFleet(MODEL, [None] * 3, psi0="north")
    with pytest.raises(ValueError, match="order must be finite, one value or one per ship"):
        HeldRudderFleet(MODEL, [None] * 3).advance([0.1, 0.2], 0.5)



@pytest.mark.numba
@pytest.mark.parametrize("truth", [False, True], ids=["1dof", "4dof"])
def test_a_ship_alone_equals_it_in_a_fleet_of_other_component_counts(truth, rao_loads):
    """The sums over components group the same way whatever the fleet's widest sea."""
    counts = [13, 60, 7, 100, 30]
    loads = []
    for i, m in enumerate(counts):
        load = WaveLoad(*(a[0] for a in make_loads(1, components=m, seed=i)))
        loads.append({"sway": load, "roll": load, "yaw": load} if truth else load)
    plant = TRUTH if truth else MODEL
    fleet = HeldRudderFleet(plant, loads, dt=0.05, psi0=0.1)
    alone = [HeldRudderShip(plant, load, dt=0.05, psi0=0.1) for load in loads]
    for k in range(30):
        orders = 0.2 * np.sin(0.3 * k + np.arange(len(counts)))
        fleet.advance(orders, 0.5)
        for i, ship in enumerate(alone):
            ship.advance(float(orders[i]), 0.5)
    for i, ship in enumerate(alone):
        np.testing.assert_array_equal(fleet.state[i], ship.state[0])
