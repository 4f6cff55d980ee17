"""The generic batch path (the doors of issue 24): a user's law and a user's plant, many
ships together in numpy, against the single run and against the compiled engine."""

import numpy as np
import pytest

from coursekeeper.apps.bench import make_loads
from coursekeeper.autopilots.base import Autopilot
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.autopilots.pid import PIDAutopilot
from coursekeeper.engine.batch import simulate_batch
from coursekeeper.engine.generic import simulate_generic
from coursekeeper.engine.simulate import simulate
from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.plant import Plant, SteeringPlant
from coursekeeper.ship.vessel import NAVAL_VESSEL
from coursekeeper.validation import InputError
from coursekeeper.waves.wave_load import WaveLoad

MODEL = NAVAL_VESSEL.steering_model()
DEG = np.pi / 180


class IntegralPD(Autopilot):
    """A law that is not in the package: PD on heading and rate plus an integrator state,
    written to the pure interface only (no kernel kind)."""

    n_states = 1
    state_names = ("integral",)
    signal_names = ("integral",)

    def __init__(self, kp=1.5, kd=12.0, ki=0.01):
        self.kp, self.kd, self.ki = kp, kd, ki

    def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        e = psi - psi_d
        return self.kp * e + self.kd * (r - r_d) + self.ki * xc[..., 0]

    def derivative(self, t, xc, psi, r, psi_d, delta_applied, r_d=0.0, rdot_d=0.0):
        return (psi - psi_d)[..., None] + 0.0 * xc

    def diagnostics(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        return {"integral": xc[..., 0] + 0.0 * psi}


@pytest.fixture(scope="module")
def loads():
    arrays = make_loads(3, components=60, seed=7)
    return [WaveLoad(*(a[i] for a in arrays)) for i in range(3)]


def assert_metrics_close(got, want, rel=1e-9):
    assert set(got) == set(want)
    for name in want:
        assert got[name] == pytest.approx(want[name], rel=rel, abs=1e-12), name


def test_a_user_law_runs_in_simulate_and_in_a_batch_ship_by_ship(loads):
    # (a) simulate runs a subclass without kernel_kind; (b) the batch equals it ship by ship
    law = IntegralPD()
    assert law.kernel_kind is None
    plants = [MODEL, MODEL.scaled(f3=0.8), MODEL.scaled(f1=1.3)]
    setpoints, psi0 = [0.0, 5 * DEG, -10 * DEG], [0.0, 0.0, 2 * DEG]
    actuator = RudderActuator(max_rate=np.deg2rad(5.0), time_constant=1.0)
    res = simulate_batch(plants, law, loads=loads, actuator=actuator, duration=40.0, dt=0.02,
                         setpoints=setpoints, psi0=psi0, output="timeseries", output_dt=0.1)
    assert res.info["engine"] == "generic" and res.info["groups"] == 3
    for i in range(3):
        single = simulate(plants[i], law, load=loads[i], actuator=actuator, duration=40.0,
                          dt=0.02, setpoint=setpoints[i], psi0=psi0[i], output_dt=0.1)
        assert single.info["autopilot"] == "IntegralPD"
        assert_metrics_close(res.ship_metrics(i), single.metrics())
        ship = res.ship(i)
        for name in ("psi", "r", "delta", "delta_cmd", "d", "integral"):
            np.testing.assert_allclose(ship.signals[name], single.signals[name], rtol=1e-9,
                                       atol=1e-12, err_msg=name)
    # the law did work: every ship ends near its setpoint
    assert np.all(np.abs(res.signals["heading_error"][:, -1]) < 3 * DEG)


def test_a_list_of_instances_is_grouped_by_instance(loads):
    a, b = IntegralPD(), IntegralPD(kp=3.0)
    grouped = simulate_batch(MODEL, [a, b, a], loads=loads, duration=20.0, dt=0.05)
    assert grouped.info["groups"] == 2
    alone = [simulate_batch(MODEL, law, loads=loads[i], duration=20.0, dt=0.05)
             for i, law in enumerate([a, b, a])]
    for i in range(3):
        assert_metrics_close(grouped.ship_metrics(i), alone[i].ship_metrics(0), rel=1e-12)
    assert grouped.ship_metrics(0)["yaw_cost"] != grouped.ship_metrics(1)["yaw_cost"]


@pytest.mark.parametrize("law", [PIDAutopilot.tuned(MODEL), AsmcNdoAutopilot(MODEL)],
                         ids=["pid", "asmc_ndo"])
@pytest.mark.parametrize("which", ["numpy", "auto"])
def test_a_built_in_law_down_the_generic_path_equals_the_engine(loads, law, which):
    # an independent check of both: the engine's packed kernels against the classes' laws
    actuator = RudderActuator(max_rate=np.deg2rad(5.0), time_constant=1.0)
    plants = [MODEL, MODEL.scaled(f2=0.5, f3=0.9), MODEL.scaled(f1=1.2)]
    kw = dict(loads=loads, actuator=actuator, duration=30.0, dt=0.01,
              setpoints=[0.0, 3 * DEG, 0.0], psi0=[2 * DEG, 0.0, -1 * DEG])
    engine = simulate_batch(plants, law, engine=which, output="timeseries", **kw)
    generic = simulate_generic([SteeringPlant(p) for p in plants], law, output="timeseries",
                               **kw)
    assert engine.info["engine"] != "generic" and generic.info["engine"] == "generic"
    for i in range(3):
        assert_metrics_close(generic.ship_metrics(i), engine.ship_metrics(i))
    for name in ("psi", "r", "delta", "d"):
        np.testing.assert_allclose(generic.signals[name], engine.signals[name], rtol=1e-9,
                                   atol=1e-12, err_msg=name)


class Broken(Plant):
    state_names = ("r", "psi")
    heading_index = 2
    params = None


def test_the_doors_refuse_what_they_cannot_run(loads):
    with pytest.raises(InputError, match="heading_index"):
        simulate(Broken(), IntegralPD(), duration=1.0)
    with pytest.raises(InputError, match="one class"):
        simulate_batch(MODEL, [IntegralPD(), PIDAutopilot.tuned(MODEL)], duration=1.0)
    with pytest.raises(InputError, match="integrator"):
        simulate(SteeringPlant(MODEL), IntegralPD(), duration=1.0, integrator="solve_ivp")


def test_ships_of_equal_plant_parameters_share_a_group(loads):
    # two SteeringPlant objects of one eq 9 model: one group, one call a stage
    law = IntegralPD()
    res = simulate_batch([SteeringPlant(MODEL), SteeringPlant(MODEL), MODEL.scaled(f1=1.1)],
                         law, loads=loads, duration=2.0, dt=0.05)
    assert res.info["groups"] == 2
