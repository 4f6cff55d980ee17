"""The autopilot door: a user's law registered by name, then named by a configuration and a
campaign grid (the registry read at call time)."""

import numpy as np
import pytest

from coursekeeper.apps.campaign import plan_runs, run_chunk, validate_campaign
from coursekeeper.apps.config import ConfigError, default_config, validate
from coursekeeper.apps.scenario import make_autopilot
from coursekeeper.autopilots import registry
from coursekeeper.autopilots.base import Autopilot
from coursekeeper.engine.simulate import simulate
from coursekeeper.validation import InputError


class RateHeading(Autopilot):
    """A user's law: ``delta = gain (psi - psi_d) / a3 + damping r / a3`` on the design."""

    def __init__(self, design, gain=-0.01, damping=-0.4, mode="plain"):
        self.design, self.gain, self.damping, self.mode = design, gain, damping, mode

    def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        return (self.gain * (psi - psi_d) + self.damping * (r - r_d)) / self.design.a3


@pytest.fixture
def registered():
    spec = registry.register("rate_heading", RateHeading, settings=("gain", "damping", "mode"),
                             ranges={"gain": (-1.0, 0.0), "damping": (-10.0, 0.0),
                                     "mode": ("plain", "other")})
    yield spec
    registry.unregister("rate_heading")


def test_a_registered_law_is_named_by_a_configuration(registered, model):
    assert "rate_heading" in registry.names() and registered.kind is None
    assert registry.defaults("rate_heading") == {"gain": -0.01, "damping": -0.4,
                                                 "mode": "plain"}
    config = validate({"simulation": {"controllers": ["rate_heading", "pid"]},
                       "rate_heading": {"gain": -0.02}})
    law = make_autopilot("rate_heading", config, model)
    assert isinstance(law, RateHeading) and (law.gain, law.damping) == (-0.02, -0.4)
    with pytest.raises(ConfigError, match=r"rate_heading\.gain .*got 0\.5"):
        validate({"rate_heading": {"gain": 0.5}})
    with pytest.raises(ConfigError, match=r"rate_heading\.mode"):
        validate({"rate_heading": {"mode": "fast"}})
    assert "rate_heading" in default_config()
    # the published schema is the one validate uses: the registered law's section is in it
    from coursekeeper.apps.config import json_schema

    published = json_schema()["properties"]
    assert published["rate_heading"]["properties"]["gain"]["default"] == -0.01
    assert "rate_heading" in published["simulation"]["properties"]["controllers"]["items"]["enum"]


def test_an_unregistered_name_is_refused_at_call_time(model):
    with pytest.raises(ConfigError, match="simulation.controllers"):
        validate({"simulation": {"controllers": ["rate_heading"]}})
    registry.register("rate_heading", RateHeading, settings=("gain", "damping", "mode"),
                      ranges={"gain": (-1.0, 0.0), "damping": (-10.0, 0.0),
                              "mode": ("plain", "other")})
    try:
        validate({"simulation": {"controllers": ["rate_heading"]}})
    finally:
        registry.unregister("rate_heading")
    with pytest.raises(ConfigError, match="simulation.controllers"):
        validate({"simulation": {"controllers": ["rate_heading"]}})
    assert "rate_heading" not in default_config()


def test_a_campaign_grid_names_a_registered_law(registered, model, paper_load):
    campaign = validate_campaign({"campaign": {"duration_s": 30.0, "dt_s": 0.05},
                                  "grid": {"controller": ["rate_heading"], "seed": [1]},
                                  "rate_heading": {"damping": -0.8}})
    runs = plan_runs(campaign)
    assert [r["controller"] for r in runs] == ["rate_heading"]
    row = run_chunk(campaign, runs)[0]
    # the same run built by hand: the configured law on the configured ship and sea
    from coursekeeper.apps.campaign import _build_run

    config, scenario, law = _build_run(campaign, runs[0])
    assert isinstance(law, RateHeading) and law.damping == -0.8
    ref = simulate(scenario.plant, law, load=scenario.load, actuator=scenario.actuator,
                   duration=30.0, dt=0.05, output_dt=30.0, psi0=scenario.psi0,
                   setpoint=scenario.setpoint).metrics()
    assert row["psi_rms_deg"] == pytest.approx(ref["psi_rms_deg"], rel=1e-12)
    assert 0.0 < row["psi_rms_deg"] < 5.0
    with pytest.raises(ConfigError, match="grid.controller"):
        validate_campaign({"grid": {"controller": ["lqr9"]}})


def test_register_refuses_what_a_configuration_could_not_use():
    with pytest.raises(InputError, match="built in"):
        registry.register("pid", RateHeading)
    # a section's name would shadow the section (the review's "grid" broke every campaign)
    from coursekeeper.apps.campaign import CAMPAIGN_SCHEMA  # noqa: F401 (the file's sections)
    from coursekeeper.apps.config import SCHEMA

    sections = {s for s in SCHEMA if s not in registry.NAMES} | {"campaign", "grid", "random"}
    assert sections == set(registry.RESERVED_NAMES)
    for name in sorted(sections):
        with pytest.raises(InputError, match="section of the configuration"):
            registry.register(name, RateHeading, settings=("gain",),
                              ranges={"gain": (-1.0, 0.0)})
        assert name not in registry.names()
    with pytest.raises(InputError, match="missing \\['damping'\\]"):
        registry.register("x", RateHeading, settings=("gain", "damping"),
                          ranges={"gain": (-1.0, 0.0)})

    class NoDefault(Autopilot):
        def __init__(self, design, gain):
            self.gain = gain

    with pytest.raises(InputError, match="no default"):
        registry.register("x", NoDefault, settings=("gain",), ranges={"gain": (-1.0, 0.0)})
    assert "x" not in registry.names()
    with pytest.raises(InputError, match="Autopilot subclass"):
        registry.register("x", dict)
    np.testing.assert_equal(registry.NAMES, ("smc", "asmc", "asmc_ndo", "pid"))
