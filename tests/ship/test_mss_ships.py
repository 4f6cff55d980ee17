"""The Mariner, the container ship and the tanker against their sources, MSS ``mariner.m``,
``container.m`` and ``tanker.m`` run in GNU Octave.

``data/<ship>_octave.json`` holds a turning circle and zig-zags of each model (run
unchanged, RK4 at 0.05 s, its own steering gear and shaft), with their measures from
every step; ``tools/octave/mss_ship_reference.m`` made them (``tools/octave/README.md``).
These tests need no Octave: they run the package's model of each ship with the gear of its
``actuator()`` through the same manoeuvres (the same integrator, step and switching rule;
the rudder in each source's sign turned into this package's, positive to port) and
compare every stored state and the measures.
"""

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

from coursekeeper.numerics.rk4 import rk4_step
from coursekeeper.ship.actuator import rudder_rate_kernel
from coursekeeper.ship.container import CONTAINER_SHIP, ContainerShip, container_rates
from coursekeeper.ship.mariner import MARINER, Mariner, mariner_forces, mariner_rates
from coursekeeper.ship.tanker import TANKER, Tanker, tanker_rates
from coursekeeper.validation import InputError

DATA = {name: json.loads((Path(__file__).parent / "data" / f"{name}_octave.json").read_text())
        for name in ("mariner", "container", "tanker")}
I_PSI_FILE, I_R_FILE = 5, 2  # psi and r columns of every file (x = [u v r x y psi ...])


@dataclass(frozen=True)
class Adapter:
    """How one source's states and rudder map onto the package's model."""

    name: str
    n_hull: int
    order_sign: float  # the package's rudder order = order_sign x the source's

    def ship(self, spec):
        if self.name == "mariner":
            return MARINER
        if self.name == "container":
            return CONTAINER_SHIP
        return replace(TANKER, depth=spec["depth_m"])

    def hull_rates(self, ship, t, hull, delta):
        if self.name == "mariner":
            return mariner_rates(t, hull, delta, ship)
        u = np.stack(np.broadcast_arrays(delta, 70.0 / 60.0), axis=-1)  # shaft 70 rpm
        if self.name == "container":
            return container_rates(t, hull, u, ship)
        return tanker_rates(t, hull, u, ship)

    def start(self, meta):
        x0 = np.asarray(meta["initial_state"], dtype=float)
        if self.name == "mariner":  # [u' v r x y psi delta], u' about U0
            return np.append(x0[:6] + [MARINER.speed, 0, 0, 0, 0, 0], x0[6])
        if self.name == "container":  # [u v r x y psi p phi delta n_rpm]
            return np.append(np.append(x0[:8], x0[9] / 60.0), -x0[8])
        return np.append(np.append(x0[:6], x0[7] / 60.0), x0[6])  # [... delta n_rpm]

    def to_file(self, y):
        """The file's columns from the package's states ``[hull..., delta]`` (rows)."""
        if self.name == "mariner":
            out = y.copy()
            out[:, 0] -= MARINER.speed
            return out
        if self.name == "container":
            return np.column_stack([y[:, :8], -y[:, 9], 60.0 * y[:, 8]])
        return np.column_stack([y[:, :6], y[:, 7], 60.0 * y[:, 6]])


ADAPTERS = {"mariner": Adapter("mariner", 6, -1.0), "container": Adapter("container", 9, -1.0),
            "tanker": Adapter("tanker", 7, 1.0)}
CASES = [(ship, run) for ship, data in DATA.items() for run in data if run != "meta"]


def manoeuvres(adapter, specs, meta, ship=None):
    """Every step of manoeuvres run here, all at once (one ship, one set of coefficients):
    per spec ``(t, file columns (n, k), orders)``, the orders in the source's sign."""
    ship = adapter.ship(specs[0]) if ship is None else ship
    gear = ship.actuator()
    h = meta["step_s"]
    steps = np.array([round(spec["duration_s"] / h) for spec in specs])
    rudder = np.radians([spec["rudder_deg"] for spec in specs])
    switch = np.radians([spec["switch_deg"] for spec in specs])
    zigzag = np.array([spec["kind"] == "zigzag" for spec in specs])
    k = adapter.n_hull

    def rates(t, y, cmd):
        hull = adapter.hull_rates(ship, t, y[:, :k], y[:, k])
        rate = rudder_rate_kernel(y[:, k], cmd, gear.max_angle, gear.lag, gear.max_rate)
        return np.column_stack([hull, rate])

    y = np.tile(adapter.start(meta), (len(specs), 1))
    order = rudder.copy()
    states, orders = np.zeros((steps.max() + 1, *y.shape)), np.zeros((steps.max() + 1,
                                                                      len(specs)))
    for i in range(steps.max() + 1):
        side = meta["turn_sign"] * np.sign(order)  # +1 while the order turns to starboard
        flip = zigzag & (side * y[:, 5] >= switch) & (side * y[:, 2] > 0)
        order = np.where(flip, -order, order)
        states[i], orders[i] = y, order
        if i < steps.max():
            cmd = (adapter.order_sign * order,)
            y = rk4_step(rates, i * h, y, h, (cmd, cmd, cmd))
    return [(np.arange(n + 1) * h, adapter.to_file(states[: n + 1, j]), orders[: n + 1, j])
            for j, n in enumerate(steps)]


def manoeuvre(adapter, spec, meta, ship=None):
    """One manoeuvre run here (see :func:`manoeuvres`)."""
    return manoeuvres(adapter, [spec], meta, ship)[0]


def at_heading(a, level, q):
    """``q`` where ``a`` first reaches ``level``, interpolated (the script's rule)."""
    if not np.any(a >= level):
        return None
    i = int(np.argmax(a >= level))
    w = (level - a[i - 1]) / (a[i] - a[i - 1])
    return q[i - 1] + w * (q[i] - q[i - 1])


def measures(spec, t, cols, orders, speed):
    """The file's measures (``meta.rules``) from every step of a run."""
    psi = cols[:, I_PSI_FILE]
    if spec["kind"] == "turn":
        return {"advance_m": at_heading(np.abs(psi), np.pi / 2, cols[:, 3]),
                "transfer_m": at_heading(np.abs(psi), np.pi / 2, cols[:, 4]),
                "tactical_diameter_m": at_heading(np.abs(psi), np.pi, cols[:, 4]),
                "steady_speed_m_s": speed(cols[-1]),
                "steady_yaw_rate_rad_s": float(cols[-1, I_R_FILE])}
    flips = np.flatnonzero(np.diff(orders) != 0) + 1
    sw = math.radians(spec["switch_deg"])
    over = [math.degrees(np.max(np.sign(psi[a]) * psi[a:b]) - sw)
            for a, b in zip(flips[:-1], flips[1:], strict=True)]
    return {"overshoots_deg": over, "reversal_times_s": list(t[flips])}


def speed_of(ship_name):
    if ship_name == "mariner":
        return lambda c: float(np.hypot(MARINER.speed + c[0], c[1]))
    return lambda c: float(np.hypot(c[0], c[1]))


@pytest.fixture(scope="module")
def runs():
    out = {}
    for ship, data in DATA.items():  # the runs of one set of coefficients together
        groups = {}
        for name in data:
            if name != "meta":
                groups.setdefault(data[name]["spec"].get("depth_m"), []).append(name)
        for names in groups.values():
            done = manoeuvres(ADAPTERS[ship], [data[n]["spec"] for n in names], data["meta"])
            out.update({(ship, n): run for n, run in zip(names, done, strict=True)})
    return out


def test_the_files_are_what_their_metadata_say():
    for data in DATA.values():
        meta = data["meta"]
        assert meta["step_s"] == 0.05 and meta["generator"] == "tools/octave/mss_ship_reference.m"
        assert meta["model_sha256"] and meta["mss_version"].startswith("736a3d1")
        for name, run in data.items():
            if name == "meta":
                continue
            t = np.asarray(run["t"])
            every = meta["step_s"] * meta["store_every"]
            np.testing.assert_allclose(t, np.arange(len(t)) * every, atol=1e-9)
            assert len(t) == round(run["spec"]["duration_s"] / every) + 1
            assert set(meta["states"]) | {"t", "order", "spec", "measures"} == set(run)
    # the manoeuvres manoeuvre: full turns, several reversals of every zig-zag
    for ship, run in CASES:
        spec, m = DATA[ship][run]["spec"], DATA[ship][run]["measures"]
        if spec["kind"] == "turn":
            assert np.max(np.abs(DATA[ship][run]["psi"])) > np.pi, (ship, run)
        else:
            assert len(m["overshoots_deg"]) >= 3, (ship, run)


@pytest.mark.parametrize(("ship", "run"), CASES)
def test_every_state_equals_the_source(runs, ship, run):
    """Every stored state of every manoeuvre within 1e-6 of the source (relative to the
    signal's range; the two RK4s differ by rounding), the orders the same."""
    t, cols, orders = runs[ship, run]
    ref, meta = DATA[ship][run], DATA[ship]["meta"]
    keep = slice(None, None, meta["store_every"])
    for j, key in enumerate(meta["states"]):
        r = np.asarray(ref[key])
        scale = max(np.ptp(r), 1e-9 * max(np.max(np.abs(r)), 1.0))
        assert np.max(np.abs(cols[keep, j] - r)) <= 1e-6 * scale, key
    np.testing.assert_allclose(orders[keep], np.asarray(ref["order"]), rtol=1e-9)


@pytest.mark.parametrize(("ship", "run"), CASES)
def test_manoeuvre_measures_equal_the_source(runs, ship, run):
    """Advance, transfer, tactical diameter, steady turn and overshoot angles within 1e-6 of
    the source's (the issue's bar was 1 %)."""
    spec, ref = DATA[ship][run]["spec"], DATA[ship][run]["measures"]
    ours = measures(spec, *runs[ship, run], speed_of(ship))
    for key, value in ref.items():
        if value is None:  # not reached within the run (the tanker in shallow water)
            assert ours[key] is None, key
            continue
        np.testing.assert_allclose(ours[key], value, rtol=1e-6, err_msg=key)


def test_a_wrong_coefficient_fails_the_comparison():
    """The comparison can fail: each ship with a rudder 10 % weaker turns wider than 1 %."""
    cases = {"mariner": (replace(MARINER, N_d=0.9 * MARINER.N_d, Y_d=0.9 * MARINER.Y_d),
                         "turning35"),
             "container": (replace(CONTAINER_SHIP, rudder_area=0.9 * CONTAINER_SHIP.rudder_area),
                           "turning10"),
             "tanker": (replace(TANKER, N_ccd=0.9 * TANKER.N_ccd, Y_ccd=0.9 * TANKER.Y_ccd),
                        "turning10_deep")}
    for ship, (weak, run) in cases.items():
        ref = DATA[ship][run]
        # far enough for the advance: until the source's heading has turned 100 deg
        past = float(np.asarray(ref["t"])[np.argmax(np.abs(ref["psi"]) > np.radians(100))])
        spec = dict(ref["spec"], duration_s=past)
        t, cols, orders = manoeuvre(ADAPTERS[ship], spec, DATA[ship]["meta"], ship=weak)
        ours = measures(spec, t, cols, orders, speed_of(ship))["advance_m"]
        assert abs(ours / DATA[ship][run]["measures"]["advance_m"] - 1) > 0.01, ship


def test_shallow_water_turns_wider(runs):
    """Van Berlekom & Goddard's point: in 25 m of water (z = 2.8) the package's tanker
    advances over half again as far as in deep water, and turns slower."""
    speed = speed_of("tanker")
    deep, shallow = (measures(DATA["tanker"][name]["spec"], *runs["tanker", name], speed)
                     for name in ("turning10_deep", "turning10_shallow"))
    assert shallow["advance_m"] > 1.5 * deep["advance_m"]
    assert abs(shallow["steady_yaw_rate_rad_s"]) < abs(deep["steady_yaw_rate_rad_s"])
    assert Tanker(depth=25.0).depth_ratio == pytest.approx(18.46 / 6.54)


def test_positive_rudder_turns_every_ship_to_port():
    """The package's one convention (eq 9: a3 < 0), whatever each source's sign."""
    ships = [(mariner_rates, MARINER, MARINER.initial_state(), 0.1),
             (container_rates, CONTAINER_SHIP, CONTAINER_SHIP.initial_state(),
              np.array([0.1, 70 / 60])),
             (tanker_rates, TANKER, TANKER.initial_state(), np.array([0.1, 1.0]))]
    for rates, ship, x, u in ships:
        assert rates(0.0, x, u, ship)[2] < 0, type(ship).__name__


def test_straight_running_of_the_mariner_is_its_equilibrium():
    """At U0 with the rudder amidships only the small asymmetry terms of the tests act
    (Y_0, N_0: a propeller's side force), and surge holds (X' = 0 at u' = 0)."""
    x = MARINER.initial_state(batch=3)
    rates = mariner_rates(0.0, x, np.zeros(3))
    assert rates.shape == (3, 6) and np.all(rates[:, 0] == 0.0)
    assert mariner_forces(0.0, 0.0, 0.0, 0.0, MARINER) == (0.0, MARINER.Y_0, MARINER.N_0)


def test_external_forces_enter_in_the_prime_system():
    """A yaw moment N (N m) acts as N' = N / (rho/2 L^3 U^2): the same rates as the
    equivalent change of the Mariner's N_0; the container's roll moment likewise."""
    x = MARINER.initial_state()
    n = 1.0e6
    q = 0.5 * MARINER.rho * MARINER.length**3 * MARINER.speed**2
    pushed = mariner_rates(0.0, x, np.array([0.0, 0.0, 0.0, n]))
    shifted = mariner_rates(0.0, x, 0.0, replace(MARINER, N_0=MARINER.N_0 + n / q))
    np.testing.assert_allclose(pushed, shifted, rtol=1e-12, atol=1e-18)
    # the container ship: each external force through the inverse of its mass matrix
    c = CONTAINER_SHIP
    xc = c.initial_state()
    big_l, speed = c.length, 7.0
    q = 0.5 * c.rho * big_l**2 * speed**2
    m22, m32, m42 = c.m + c.m_y, -c.m_y * c.l_y, c.m_y * c.alpha_y
    m33, m44, det = c.i_x + c.j_x, c.i_z + c.j_z, c.mass_determinant
    calm = container_rates(0.0, xc, np.array([0.0, 70 / 60]))
    for i, force in enumerate((1.0e5, 2.0e5, 3.0e6, 4.0e6)):  # X, Y (N), K, N (N m)
        u = np.zeros(6)
        u[:2], u[2 + i] = (0.0, 70 / 60), force
        delta = container_rates(0.0, xc, u) - calm
        prime = force / q / (big_l if i >= 2 else 1.0)
        fx, fy, fk, fn = np.eye(4)[i] * prime
        expect_u = fx * speed**2 / big_l / (c.m + c.m_x)
        expect_v = (m33 * m44 * fy - m32 * m44 * fk - m42 * m33 * fn) / det * speed**2 / big_l
        expect_r = ((-m42 * m33 * fy + m32 * m42 * fk + fn * (m22 * m33 - m32**2)) / det
                    * speed**2 / big_l**2)
        expect_p = ((-m32 * m44 * fy + fk * (m22 * m44 - m42**2) + m32 * m42 * fn) / det
                    * speed**2 / big_l**2)
        np.testing.assert_allclose(delta[[0, 1, 2, 6]], [expect_u, expect_v, expect_r, expect_p],
                                   rtol=1e-9, atol=1e-15, err_msg=str(i))


def test_bad_input_is_refused_in_one_line():
    with pytest.raises(InputError, match="mariner.length"):
        Mariner(length=-1.0)
    with pytest.raises(InputError, match="mariner.N_d"):
        Mariner(N_d=float("nan"))
    with pytest.raises(InputError, match="mass matrix"):
        Mariner(X_udot=MARINER.m)  # no surge inertia left
    with pytest.raises(InputError, match="params must be a Mariner"):
        mariner_rates(0.0, np.zeros(6), 0.0, "mariner")
    with pytest.raises(InputError, match="container.rudder_area"):
        ContainerShip(rudder_area=0.0)
    with pytest.raises(InputError, match="u must end in 2"):
        container_rates(0.0, CONTAINER_SHIP.initial_state(), np.zeros(3))
    with pytest.raises(InputError, match="tanker.depth must be at least 18.5"):
        Tanker(depth=18.47)  # tanker.m's own limit (z would be 1846)
    with pytest.raises(InputError, match="tanker surge speed u must be positive"):
        tanker_rates(0.0, np.zeros(7), np.zeros(2))
    with pytest.raises(InputError, match="shaft speed n must be positive"):
        container_rates(0.0, np.array([7.0, 0, 0, 0, 0, 0, 0, 0, 0]), np.array([0.0, 1.0]))
    with pytest.raises(InputError, match="u must be the rudder angles"):
        mariner_rates(0.0, MARINER.initial_state(), np.zeros(3))  # not 1 and not 4 inputs
    with pytest.raises(InputError, match="mariner speed"):
        mariner_rates(0.0, np.zeros(6), 0.0)
    with pytest.raises(InputError, match="params must be a Tanker"):
        tanker_rates(0.0, TANKER.initial_state(), np.zeros(2), MARINER)
    assert MARINER.actuator().max_rate == pytest.approx(math.radians(5.0))
    assert TANKER.actuator().max_rate == pytest.approx(math.radians(2.33))
    assert CONTAINER_SHIP.actuator().max_angle == pytest.approx(math.radians(10.0))
    assert MARINER.mass_kg == pytest.approx(1.7e7, rel=0.02)
