"""sea.rao_reference: where the VERES table's moments are taken (issue 21, item 5).

The default moves them from the CG to the body origin; the paper command keeps them as
tabulated (MSS's and the paper's reading) and records that in its configuration.
"""

from __future__ import annotations

import math
import tomllib
from types import SimpleNamespace

import numpy as np
import pytest

from coursekeeper.apps.config import (
    ConfigError,
    default_config,
    dumps_config,
    merge,
    rao_reference,
    validate,
)
from coursekeeper.apps.paper import (
    PAPER_RAO_REFERENCE,
    arm_readings,
    metrics_document,
    paper_reading,
)
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.ship.hull import NAVAL_VESSEL_XG
from coursekeeper.waves.rao_file import default_force_rao
from coursekeeper.waves.rao_loads import rao_wave_loads

SHORT = {"simulation": {"duration_s": 60.0, "controllers": ["asmc_ndo"]}}


def _scenario(reference=None, **sim):
    sea = {} if reference is None else {"rao_reference": reference}
    return build_scenario(merge(default_config(), {"sea": sea, **SHORT, **sim}))


@pytest.mark.parametrize("bad, why", [
    ("origin", "must be one of ['cg', 'tabulated'] or a number in m"),
    (True, "must be one of ['cg', 'tabulated'] or a number in m"),
    ([1.0], "must be one of ['cg', 'tabulated'] or a number in m"),
    (150.0, "must be a finite number in [-100, 100] m"),
    (float("nan"), "must be a finite number in [-100, 100] m"),
])
def test_bad_values_are_refused_in_one_line_naming_the_key(bad, why):
    with pytest.raises(ConfigError) as info:
        validate(merge(default_config(), {"sea": {"rao_reference": bad}}))
    assert info.value.problems == [f"sea.rao_reference {why}, got {bad!r}"]


def test_unset_is_the_cg_and_each_choice_builds_its_own_table():
    assert rao_reference(validate(default_config())) == "cg"
    for given in ("cg", "tabulated", 1.96, -3):
        cfg = validate(merge(default_config(), {"sea": {"rao_reference": given}}))
        assert rao_reference(cfg) == given
    default, cg, tabulated = _scenario(), _scenario("cg"), _scenario("tabulated")
    ref = rao_wave_loads(default.components, default.sea.heading, default.vessel.speed,
                         dofs=("yaw",), rao=default_force_rao("cg"))["yaw"]
    for sc in (default, cg):
        np.testing.assert_array_equal(sc.load.cos_amp, ref.cos_amp)
        np.testing.assert_array_equal(sc.load.sin_amp, ref.sin_amp)
    # the paper sea's yaw moment: 1.51 MN m about the CG, 1.79 MN m as tabulated
    assert math.sqrt(default.load.variance) == pytest.approx(1.514e6, rel=2e-3)
    assert math.sqrt(tabulated.load.variance) == pytest.approx(1.793e6, rel=2e-3)


def test_the_default_moment_is_the_tabulated_one_moved_from_the_cg_term_by_term():
    """N_O = N_CG + xG Y on the loads themselves. At the table's grid points (frequencies,
    135 deg, 7.7 m/s) every component of the default yaw moment is the tabulated one plus
    xG times the sway force of the same sea, to rounding (eq 14's C_i, S_i are linear in
    the RAO); the forces and roll are unchanged. Between grid points the polar
    interpolation of the moved table differs from moving the interpolated one, by 0.2 % of
    the yaw RMS at the paper sea (the truth model's loads)."""
    table = default_force_rao("tabulated")
    sea = SimpleNamespace(omega=np.array(table.freq), amplitude=np.linspace(0.1, 1.0, 40),
                          phase=np.linspace(0.0, 6.0, 40))
    beta, speed = math.radians(135.0), 7.7
    assert np.any(np.isclose(table.heading, beta)) and np.any(np.isclose(table.speed, speed))
    cg = rao_wave_loads(sea, beta, speed, dofs=("sway", "roll", "yaw"))  # the default table
    tab = rao_wave_loads(sea, beta, speed, dofs=("sway", "roll", "yaw"), rao=table)
    for dof in ("sway", "roll"):
        np.testing.assert_array_equal(cg[dof].cos_amp, tab[dof].cos_amp)
        np.testing.assert_array_equal(cg[dof].sin_amp, tab[dof].sin_amp)
    y, scale = tab["sway"], np.max(np.abs(tab["yaw"].cos_amp))
    for part in ("cos_amp", "sin_amp"):
        np.testing.assert_allclose(getattr(cg["yaw"], part),
                                   getattr(tab["yaw"], part) + NAVAL_VESSEL_XG * getattr(y, part),
                                   rtol=0, atol=1e-9 * scale)
    four = {"simulation": {"plant": "4dof", "duration_s": 60.0, "controllers": ["asmc_ndo"]}}
    a = _scenario(None, **four).truth_loads
    b = _scenario("tabulated", **four).truth_loads
    c = b["yaw"].cos_amp + NAVAL_VESSEL_XG * b["sway"].cos_amp
    s = b["yaw"].sin_amp + NAVAL_VESSEL_XG * b["sway"].sin_amp
    assert math.sqrt(a["yaw"].variance) == pytest.approx(
        math.sqrt(0.5 * np.sum(c**2 + s**2)), rel=5e-3)
    assert not np.allclose(a["yaw"].cos_amp, b["yaw"].cos_amp, rtol=0.05)


def test_follow_heading_loads_take_the_same_table():
    for reference in (None, "tabulated"):
        sc = _scenario(reference)
        turning = build_scenario(merge(sc.config, {"sea": {"follow_heading": True}})).turning
        fixed = turning.at_heading(0.0, "yaw")  # psi0 = 0: the encounter angle of the start
        assert math.sqrt(fixed.variance) == pytest.approx(math.sqrt(sc.load.variance),
                                                          rel=1e-9)


def test_heading_rms_of_the_1dof_runs_under_each_reference():
    """docs/wave_loads.md's consequence table, seed 1, 600 s: the smaller moment about
    the CG gives the smaller heading error (ASMC+NDO 0.047 -> 0.011 deg)."""
    from coursekeeper.apps.scenario_runs import run_scenario

    rms = {}
    for reference in ("tabulated", "cg"):
        sc = _scenario(reference, simulation={"duration_s": 600.0,
                                              "controllers": ["asmc", "asmc_ndo"]})
        rms[reference] = {n: r.metrics()["psi_rms_deg"] for n, r in run_scenario(sc).items()}
    assert rms["tabulated"]["asmc"] == pytest.approx(0.0931, abs=5e-4)
    assert rms["tabulated"]["asmc_ndo"] == pytest.approx(0.0470, abs=5e-4)
    assert rms["cg"]["asmc"] == pytest.approx(0.0587, abs=5e-4)
    assert rms["cg"]["asmc_ndo"] == pytest.approx(0.0106, abs=5e-4)


def test_the_paper_command_reads_the_table_as_tabulated_and_records_it():
    assert PAPER_RAO_REFERENCE == "tabulated"
    cfg = validate(default_config())
    assert paper_reading(cfg)["sea"]["rao_reference"] == "tabulated"
    assert "rao_reference" not in cfg["sea"] or cfg["sea"]["rao_reference"] is None
    for reading in arm_readings(cfg):  # both arms, the paper's and the body origin's
        assert reading["config"]["sea"]["rao_reference"] == "tabulated"
    chosen = validate(merge(default_config(), {"sea": {"rao_reference": "cg"}}))
    assert all(r["config"]["sea"]["rao_reference"] == "cg" for r in arm_readings(chosen))
    # config.toml carries the choice, and reading it back builds the same moment
    main = arm_readings(cfg)[0]["config"]
    text = dumps_config(main)
    assert 'rao_reference = "tabulated"' in text
    again = build_scenario(merge(validate(tomllib.loads(text)), SHORT))
    assert math.sqrt(again.load.variance) == pytest.approx(1.793e6, rel=2e-3)
    doc = metrics_document(again, {}, [])
    assert doc["sea"]["rao_reference"] == "tabulated"
    assert "rao_reference" not in metrics_document(
        _scenario(None, sea={"disturbance": "strip"}), {}, [])["sea"]
