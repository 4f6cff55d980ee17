"""One source for every controller fact: the registry, the classes' defaults, the config."""

import numpy as np
import pytest

from coursekeeper.apps import plots
from coursekeeper.apps.config import CONTROLLER_NAMES, SCHEMA, default_config
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.autopilots import registry
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.autopilots.pid import PIDAutopilot
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot, SlidingModeAutopilot
from coursekeeper.engine.batch import KIND_SIGNALS
from coursekeeper.ship.vessel import NAVAL_VESSEL
from coursekeeper.validation import InputError

MODEL = NAVAL_VESSEL.steering_model()
CLASS_DEFAULTS = {"smc": SlidingModeAutopilot(MODEL), "asmc": AdaptiveSlidingModeAutopilot(MODEL),
                  "asmc_ndo": AsmcNdoAutopilot(MODEL), "pid": PIDAutopilot.tuned(MODEL)}


@pytest.mark.parametrize("name", registry.NAMES)
def test_a_configuration_built_autopilot_equals_the_class_default(name):
    built = build_scenario(default_config()).autopilots[name]
    assert type(built) is type(CLASS_DEFAULTS[name])
    np.testing.assert_array_equal(built.kernel_params(), CLASS_DEFAULTS[name].kernel_params())


def test_the_paper_gains_are_the_class_defaults():
    """Section IV's gains, read from the classes through the registry."""
    assert registry.defaults("smc") == {"eta": 2.0, "k": 0.1, "phi": 1.0, "switching": "tanh",
                                        "gain_units": "deg"}
    ndo = registry.defaults("asmc_ndo")
    assert (ndo["eta0"], ndo["alpha"], ndo["eta_min"], ndo["eta_max"], ndo["a"]) == (
        2.0, 0.5, 1.0, 10.0, 30.0)
    assert registry.defaults("asmc")["eta0"] == 2.5
    assert registry.defaults("pid") == {"bandwidth": 0.2, "damping": 1.0, "integral_ratio": 0.1}


def test_every_list_of_controllers_is_the_registry():
    assert CONTROLLER_NAMES == registry.NAMES == ("smc", "asmc", "asmc_ndo", "pid")
    assert set(plots.LABELS) == set(plots.COLOURS) == set(registry.NAMES)
    for name in registry.NAMES:
        spec = registry.spec(name)
        assert set(SCHEMA[name]) >= {k if k != "bandwidth" else "bandwidth_rad_s"
                                     for k in spec.settings}
        assert KIND_SIGNALS[spec.kind] == spec.signals
        assert set(spec.signals) == set(CLASS_DEFAULTS[name].diagnostics(
            0.0, CLASS_DEFAULTS[name].initial_state(), 0.0, 0.0, 0.0))


def test_unknown_names_and_settings_are_refused():
    with pytest.raises(InputError, match="controller must be one of"):
        registry.make("lqr", MODEL)
    with pytest.raises(InputError, match="no setting 'eta'"):
        registry.make("asmc", MODEL, eta=3.0)
    with pytest.raises(InputError, match="together"):
        registry.make("pid", MODEL, kp=1.0)
    pid = registry.make("pid", MODEL, kp=1.0, ki=0.01, kd=2.0)
    assert (pid.kp, pid.ki, pid.kd) == (1.0, 0.01, 2.0)
