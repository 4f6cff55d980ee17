"""examples/train_ppo.py end to end with a tiny budget (only where SB3 is installed)."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")

EXAMPLE = Path(__file__).parent.parent / "examples" / "train_ppo.py"


def load_example():
    spec = importlib.util.spec_from_file_location("train_ppo", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_baselines_through_the_environment_without_sb3():
    """The example's evaluation: PD on held-out seas, return in cost units whatever the
    reward option, and a worse return for the idle policy."""
    ex = load_example()
    pd = ex.evaluate(ex.pd_policy, 2, episode_s=200.0)
    pd_degrees = ex.evaluate(ex.pd_policy, 2, episode_s=200.0, reward="degrees")
    idle = ex.evaluate(lambda obs, t, venv: np.zeros((2, 1)), 2, episode_s=200.0)
    assert pd["return"] == pytest.approx(pd_degrees["return"], rel=1e-12)
    assert idle["rudder_rms_deg"] == 0.0 and idle["heading_rms_deg"] > pd["heading_rms_deg"]
    assert pd["return"] > idle["return"]


@pytest.mark.slow
def test_example_trains_and_writes_its_table(tmp_path):
    pytest.importorskip("stable_baselines3")
    ex = load_example()
    out = tmp_path / "results"
    assert ex.main(["--steps", "256", "--num-envs", "4", "--episodes", "1", "--episode-s", "30",
                    "--out", str(out)]) == 0
    rows = json.loads(out.with_suffix(".json").read_text())["rows"]
    assert set(rows) == {"PPO observation=raw reward=cost", "ASMC+NDO, sampled every 0.5 s",
                         "ASMC+NDO, sampled every 0.05 s", "PD (2 e + 20 r)"}
    text = out.with_suffix(".md").read_text()
    assert "| PD (2 e + 20 r) |" in text
    assert "PPO 512 env-steps (asked for 256" in text  # one rollout: 128 steps x 4 ships
    assert "30 s each; RMS after 15 s" in text


def test_the_table_header_says_what_ran():
    """The header names the env-steps PPO ran (whole rollouts: more than asked for), the
    episode length as given (0.5 s is not "0 s") and the RMS window actually used (issue
    23: "1 env-steps" for 128 run, "0 s each", a fixed 100 s window)."""
    ex = load_example()
    pd = ex.evaluate(ex.pd_policy, 1, episode_s=30.0)
    assert pd["rms_after_s"] == 15.0  # half of a 30 s episode, not the 100 s of long ones
    meta = {"machine": "m", "steps": 1, "steps_run": 128, "num_envs": 1, "seeds": [0],
            "episodes": 1, "episode_s": 0.5, "rms_after_s": 0.25}
    head = ex.table({"PD (2 e + 20 r)": pd}, meta).splitlines()[0]
    assert "PPO 128 env-steps (asked for 1" in head
    assert "0.5 s each" in head and "RMS after 0.25 s" in head
