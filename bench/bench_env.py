"""Benchmark of the Gymnasium environment against Pendulum-v1, measured in the same run.

Usage::

    python bench/bench_env.py            # indented JSON on stdout
    python bench/bench_env.py --json     # one line of JSON
    python bench/bench_env.py --quick    # fewer steps (a smoke test)
    python bench/bench_env.py --against 06c830d   # also: the vector env of that commit

Times one ``CourseKeeping-v0`` (1-DOF and 4-DOF) against one ``Pendulum-v1`` and the
64-ship vector environment against a ``SyncVectorEnv`` of 64 pendulums, in
interleaved rounds (:func:`coursekeeper.apps.bench.run_env_benchmark`), and prints
the rates, the ratios against the targets of issue 13 and the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from coursekeeper.apps.bench import run_env_benchmark  # noqa: E402


def _rate(step, n_envs, steps):
    t0 = time.perf_counter()
    for _ in range(steps):
        step()
    return steps * n_envs / (time.perf_counter() - t0)


def sb3_benchmark(num_envs: int = 64, steps: int = 1200, rounds: int = 5) -> dict:
    """Env-steps/s of the SB3 adapter, DummyVecEnv and SyncVectorEnv of Pendulum-v1, the fleet.

    Interleaved rounds in this process, each case keeps its best; the adapter's episodes
    are 300 s (600 steps), so every round of ``steps`` includes autoresets of every ship.
    """
    import gymnasium
    import numpy as np
    from stable_baselines3.common.env_util import make_vec_env

    from coursekeeper.gym_env import make_sb3_vec_env

    sb3 = make_sb3_vec_env(num_envs, episode_s=300.0)
    sb3.seed(0)
    sb3.reset()
    dummy = make_vec_env("Pendulum-v1", n_envs=num_envs, seed=0)
    dummy.reset()
    sync = gymnasium.make_vec("Pendulum-v1", num_envs=num_envs, vectorization_mode="sync")
    sync.reset(seed=0)
    fleet = sb3.venv.fleet
    n_sub = sb3.venv.env._n_sub
    a_ship = np.zeros((num_envs, 1), dtype=np.float32)
    a_pend = np.zeros((num_envs, 1), dtype=np.float32)
    cases = {"sb3_adapter": lambda: sb3.step(a_ship),
             "pendulum_dummy_vec_env": lambda: dummy.step(a_pend),
             "pendulum_sync_vector": lambda: sync.step(a_pend),
             "fleet_advance_only": lambda: fleet.advance_steps(n_sub)}
    rates = dict.fromkeys(cases, 0.0)
    for fn in cases.values():
        _rate(fn, num_envs, 20)  # warm
    for _ in range(rounds):
        for name, fn in cases.items():
            n = steps if "pendulum" not in name else max(steps // 10, 1)
            rates[name] = max(rates[name], _rate(fn, num_envs, n))
    return {"rates": {k: round(v, 1) for k, v in rates.items()},
            "ratios": {"sb3_adapter_over_dummy_vec_env":
                       round(rates["sb3_adapter"] / rates["pendulum_dummy_vec_env"], 3),
                       "sb3_adapter_over_sync_vector":
                       round(rates["sb3_adapter"] / rates["pendulum_sync_vector"], 3),
                       "fleet_only_over_sync_vector":
                       round(rates["fleet_advance_only"] / rates["pendulum_sync_vector"], 3)},
            "settings": {"num_envs": num_envs, "steps": steps, "rounds": rounds,
                         "episode_steps": 600}}


def against_commit(rev: str, num_envs: int = 64, rounds: int = 7) -> dict:
    """The vector environment now against ``gym_env.py`` of commit ``rev``, same process.

    That file (``git show rev:src/coursekeeper/gym_env.py``) is loaded as a module of its
    own on today's package (so its front end runs on today's stepper: the ratio is the
    front end's alone); both run two 1200-step episodes per round (the autoresets
    included) beside the pendulum ``SyncVectorEnv``, interleaved, best round kept.
    """
    import importlib.util
    import subprocess
    import tempfile
    import warnings
    from pathlib import Path

    import coursekeeper.gym_env as now

    source = subprocess.run(["git", "show", f"{rev}:src/coursekeeper/gym_env.py"],
                            capture_output=True, text=True, check=True,
                            cwd=Path(__file__).parent).stdout
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "gym_env_then.py"
        path.write_text(source)
        spec = importlib.util.spec_from_file_location("gym_env_then", path)
        then = importlib.util.module_from_spec(spec)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # it registers the same id again
            spec.loader.exec_module(then)
        rates = _against_rates(then, now, num_envs, rounds)  # its file must stay for numba
    return _against_result(rev, rates)


def _against_rates(then, now, num_envs, rounds):
    """Best-round env-steps/s of the two vector environments and the pendulums."""
    import gymnasium
    import numpy as np

    cases = {"then": then.CourseKeepingVectorEnv(num_envs),
             "now": now.CourseKeepingVectorEnv(num_envs),
             "pendulum_sync_vector": gymnasium.make_vec("Pendulum-v1", num_envs=num_envs,
                                                        vectorization_mode="sync")}
    for env in cases.values():
        env.reset(seed=0)
    action = np.zeros((num_envs, 1), dtype=np.float32)
    rates = dict.fromkeys(cases, 0.0)
    for _ in range(rounds):
        for name, env in cases.items():
            n = 240 if name.startswith("pendulum") else 2400
            rates[name] = max(rates[name], _rate(lambda e=env: e.step(action), num_envs, n))
    return rates


def _against_result(rev, rates):
    """:func:`against_commit`'s result from its rates."""
    return {"commit": rev, "rates": {k: round(v, 1) for k, v in rates.items()},
            "ratios": {"now_over_then": round(rates["now"] / rates["then"], 3),
                       "then_over_sync_vector": round(rates["then"]
                                                      / rates["pendulum_sync_vector"], 3),
                       "now_over_sync_vector": round(rates["now"]
                                                     / rates["pendulum_sync_vector"], 3)}}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="one line of JSON")
    parser.add_argument("--quick", action="store_true", help="fewer steps and rounds")
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--against", metavar="REV", default=None,
                        help="also time the vector env of gym_env.py at git revision REV")
    args = parser.parse_args(argv)
    kw = {"steps": 300, "rounds": 1} if args.quick else {}
    result = run_env_benchmark(num_envs=args.num_envs, **kw)
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        result["sb3"] = "skipped: stable-baselines3 is not installed"
    else:
        result["sb3"] = sb3_benchmark(args.num_envs, **(
            {"steps": 120, "rounds": 1} if args.quick else {}))
    if args.against:
        result["against"] = against_commit(args.against, args.num_envs)
    print(json.dumps(result, indent=None if args.json else 2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
