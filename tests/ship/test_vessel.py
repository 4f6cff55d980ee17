"""Steering coefficients a1..a4 of eq 9 against a hand calculation from the data table."""

import numpy as np
import pytest

from coursekeeper.ship.rudder import TwinRudder, rudder_force_and_moment
from coursekeeper.ship.steering import SteeringModel, steering_rhs, yaw_acceleration
from coursekeeper.ship.vessel import NAVAL_VESSEL, Vessel, nomoto_time_constant
from coursekeeper.units import KNOT


def test_coefficients_match_hand_calculation():
    # Hand calculation from NOTES.md's table at 15 kn (U = 15 x 1852/3600 m/s).
    U = 7.716666666666667
    m = 357.0 * 1014.0  # 361 998 kg
    inertia = 47.934e6 + 38.7e6  # Izz - N_rdot
    a1 = (-4.71e6 * U - m * (-3.38) * U) / inertia
    a2 = -202e6 / inertia
    # Two rudders of 1.5 m^2, 0.054 per deg, arm = LCG - xG = 20.41 + 3.38 m about the origin.
    n_delta = -0.5 * 1014.0 * 3.0 * (0.054 * 180 / np.pi) * U**2 * 23.79
    model = NAVAL_VESSEL.steering_model()
    assert model.a1 == pytest.approx(a1, rel=1e-12)
    assert model.a2 == pytest.approx(a2, rel=1e-12)
    assert model.a3 == pytest.approx(n_delta / inertia, rel=1e-12)
    assert model.a4 == pytest.approx(1 / inertia, rel=1e-12)
    # Numbers a reader can check at a glance.
    assert model.a1 == pytest.approx(-0.3105, abs=1e-4)
    assert model.a2 == pytest.approx(-2.3316, abs=1e-4)
    assert model.a3 == pytest.approx(-0.07695, abs=1e-5)
    assert model.a4 == pytest.approx(1.1543e-8, rel=1e-4)
    assert nomoto_time_constant(model) == pytest.approx(3.22, abs=0.01)


def test_paper_arm_about_cg_is_available():
    paper = Vessel(rudder_arm=20.41).steering_model()
    ours = NAVAL_VESSEL.steering_model()
    assert paper.a3 / ours.a3 == pytest.approx(20.41 / 23.79, rel=1e-12)
    assert paper.a1 == ours.a1


def test_speed_dependence():
    slow = NAVAL_VESSEL.with_speed(10 * KNOT).steering_model()
    fast = NAVAL_VESSEL.steering_model()
    assert slow.a3 / fast.a3 == pytest.approx((10 / 15) ** 2, rel=1e-12)  # U^2 in eq 6
    assert slow.a1 / fast.a1 == pytest.approx(10 / 15, rel=1e-12)  # linear in U
    assert slow.a2 == fast.a2


def test_rudder_sign_convention_and_stall():
    rudder = TwinRudder()
    y, n = rudder_force_and_moment(np.deg2rad(10), 7.7, rudder, 1014.0, 23.79)
    assert y > 0 and n < 0  # positive rudder: starboard force aft, bow to port
    stalled = TwinRudder(stall=True)
    assert stalled.lift_coefficient(np.deg2rad(30)) == pytest.approx(
        stalled.lift_slope * np.deg2rad(23)
    )
    assert rudder.aspect_ratio == pytest.approx(1.5)  # span^2/area of the stated geometry
    model = Vessel(rudder=stalled).steering_model()
    assert model.stall_angle == pytest.approx(np.deg2rad(23))
    assert model.rudder_acceleration(np.deg2rad(35)) == pytest.approx(
        model.a3 * np.deg2rad(23)
    )


def test_rhs_vectorises_and_matches_eq9():
    model = NAVAL_VESSEL.steering_model()
    rng = np.random.default_rng(0)
    x = rng.normal(size=(5, 2)) * [0.05, 0.3]
    u = rng.normal(size=(5, 2)) * [0.3, 1e6]
    dx = steering_rhs(0.0, x, u, model)
    r = x[:, 0]
    expected = model.a1 * r + model.a2 * r * np.abs(r) + model.a3 * u[:, 0] + model.a4 * u[:, 1]
    np.testing.assert_allclose(dx[:, 0], expected, rtol=1e-14)
    np.testing.assert_array_equal(dx[:, 1], r)
    assert yaw_acceleration(0.0, 0.0, 0.0, model) == 0.0


@pytest.mark.parametrize(
    "field, value",
    [("speed", float("nan")), ("speed", -1.0), ("izz", 0.0), ("N_ur", float("inf")),
     ("rudder_arm", -2.0)],
)
def test_bad_vessel_input_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        Vessel(**{field: value})


def test_bad_steering_model():
    with pytest.raises(ValueError, match="a3"):
        SteeringModel(-0.3, -2.0, 0.0, 1e-8)
    with pytest.raises(ValueError, match="a1"):
        SteeringModel(float("nan"), -2.0, -0.07, 1e-8)
