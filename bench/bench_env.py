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

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from coursekeeper.apps.bench import run_env_benchmark  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="one line of JSON")
    parser.add_argument("--quick", action="store_true", help="fewer steps and rounds")
    parser.add_argument("--num-envs", type=int, default=64)
    args = parser.parse_args(argv)
    kw = {"steps": 300, "rounds": 1} if args.quick else {}
    result = run_env_benchmark(num_envs=args.num_envs, **kw)
    print(json.dumps(result, indent=None if args.json else 2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
