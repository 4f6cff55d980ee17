"""Benchmark of the Gymnasium environment against Pendulum-v1, measured in the same run.

Usage::

    python bench/bench_env.py            # indented JSON on stdout
    python bench/bench_env.py --json     # one line of JSON
    python bench/bench_env.py --quick    # fewer steps (a smoke test)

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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="one line of JSON")
    parser.add_argument("--quick", action="store_true", help="fewer steps and rounds")
    parser.add_argument("--num-envs", type=int, default=64)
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
    print(json.dumps(result, indent=None if args.json else 2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
