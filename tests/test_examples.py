"""The open doors, proven (issue 24): examples/custom_autopilot.py and
examples/custom_plant.py run end to end in their own interpreter, and what they print is
checked (the law keeps the heading in the paper's sea; the plant is the ship it claims)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")

EXAMPLES = Path(__file__).parent.parent / "examples"


def run_example(name: str) -> dict:
    """Run ``examples/<name>.py``; its printed ``key=value`` lines, by first word."""
    env = dict(os.environ)
    src = str(Path(__file__).parent.parent / "src")
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py")], env=env,
                         capture_output=True, text=True, timeout=1800, check=True).stdout
    lines = {}
    for line in out.splitlines():
        head, *pairs = line.split()
        values = dict(p.split("=", 1) for p in pairs)
        key = head if "controller" not in values and "plant" not in values else \
            f"{head}:{values.get('controller') or values.get('plant')}"
        lines[key] = {k: float(v) if re.fullmatch(r"[-+0-9.e]+", v) else v
                      for k, v in values.items()}
    return lines


@pytest.mark.slow
def test_the_custom_autopilot_example_keeps_the_heading_everywhere():
    out = run_example("custom_autopilot")
    # Bryson's weights: k_psi = -rudder_scale / heading_scale = -10 (the Riccati solution
    # of the double-integrator-like heading loop: sqrt(q_psi / R), sign of a3)
    assert out["gains"]["k_psi"] == pytest.approx(-10.0, rel=1e-6)
    assert out["gains"]["k_r_s"] < 0.0
    assert out["simulate"]["psi_rms_deg"] < 0.3  # the paper's sea, 300 s
    assert out["batch"]["engine"] == "generic" and out["batch"]["ships"] == 4
    assert out["batch"]["psi_rms_deg_max"] < 0.3
    assert out["campaign:lqr"]["runs"] == 2 and out["campaign:pid"]["runs"] == 2
    assert out["campaign:lqr"]["psi_rms_deg_mean"] < 0.5
    assert out["gym"]["steps"] == 600 and out["gym"]["psi_rms_deg"] < 0.6


@pytest.mark.slow
def test_the_custom_plant_example_is_the_ship_it_claims():
    out = run_example("custom_plant")
    # T = -1/a1 and K = -a3/a1 of the naval vessel's eq 9
    from coursekeeper.ship.vessel import NAVAL_VESSEL

    m = NAVAL_VESSEL.steering_model()
    assert out["nomoto"]["T_s"] == pytest.approx(-1.0 / m.a1, rel=1e-4)
    assert out["nomoto"]["K_per_s"] == pytest.approx(-m.a3 / m.a1, rel=1e-4)
    assert out["simulate"]["final_heading_deg"] == pytest.approx(10.0, abs=0.1)
    assert out["simulate"]["psi_rms_deg"] < 0.6
    assert out["batch"]["engine"] == "generic" and out["batch"]["ships"] == 4
    # without the quadratic damping the ship yaws about as eq 9 does at small rates
    nomoto, eq9 = out["campaign:nomoto"], out["campaign:1dof"]
    assert nomoto["runs"] == eq9["runs"] == 2
    assert np.isclose(nomoto["psi_rms_deg_mean"], eq9["psi_rms_deg_mean"], rtol=0.1)
    assert nomoto["psi_rms_deg_mean"] != eq9["psi_rms_deg_mean"]
    assert out["gym"]["steps"] == 600 and out["gym"]["psi_rms_deg"] < 0.6
