"""Train PPO (Stable-Baselines3) on the fast vector environment; compare it with autopilots.

Usage::

    pip install -e ".[examples]"
    python examples/train_ppo.py --steps 200000              # PPO with the default options
    python examples/train_ppo.py --steps 200000 --compare    # every observation/reward option

PPO trains on ``num_envs`` ships of :func:`coursekeeper.gym_env.make_sb3_vec_env` (the
compiled fleet, SAME_STEP autoreset, SB3's ``VecEnv``), then the policy (deterministic),
ASMC+NDO and the README's PD policy steer the same held-out seas (seeds
``EVAL_SEED + i``, never used in training) through the same environment, one 600 s
episode per seed; ASMC+NDO also at ``control_dt`` = 0.05 s, its 20 Hz design rate
(sampled at the agent's 0.5 s the sliding-mode law chatters). The table gives per
policy the mean over the seeds of the return in the paper's cost units
(``-(J_yaw + rudder_weight J_rudder)``, whatever the reward option), the heading error
RMS and the rudder RMS (deg) after the first 100 s (the initial error of up to 10 deg
decayed). Writes the table (markdown) and the numbers (JSON) to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from coursekeeper.gym_env import (  # noqa: E402
    OBSERVATIONS,
    REWARDS,
    CourseKeepingVectorEnv,
    make_sb3_vec_env,
)
from coursekeeper.units import wrap  # noqa: E402

EVAL_SEED = 10_000
"""First held-out sea seed (training draws its seas from seeds 0, 1, ... of --seed)."""

STEADY_S = 100.0
"""RMS are taken after this time, s (the initial heading error has decayed)."""


def train(steps: int, num_envs: int, seed: int, observation: str, reward: str, **settings):
    """A PPO policy trained for ``steps`` env-steps; returns ``(model, seconds)``."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    torch.set_num_threads(1)
    venv = VecMonitor(make_sb3_vec_env(num_envs, observation=observation, reward=reward,
                                       **settings))
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=min(1024, 128 * num_envs),
                n_epochs=10, gamma=0.99,
                learning_rate=3e-4, seed=seed, device="cpu", verbose=0)
    t0 = time.perf_counter()
    model.learn(steps)
    return model, time.perf_counter() - t0  # model.num_timesteps: the env-steps it ran


def evaluate(policy, episodes: int, observation: str = "raw", **settings) -> dict:
    """One episode per held-out seed: mean return (cost units), heading and rudder RMS (deg).

    ``policy(obs, t, venv)`` returns the actions (fractions of the rudder limit) of every
    ship from the observations of the ``observation`` option.
    """
    venv = CourseKeepingVectorEnv(episodes, observation=observation, **settings)
    obs, _ = venv.reset(seed=EVAL_SEED)
    env = venv.env
    steady = min(STEADY_S, 0.5 * env.max_steps * env.control_dt)
    total = np.zeros(episodes)
    errors, rudders = [], []
    for k in range(env.max_steps):
        obs, rewards, _, truncated, info = venv.step(policy(obs, k * env.control_dt, venv))
        total += rewards / env.reward_scale
        if (k + 1) * env.control_dt > steady:
            errors.append(wrap(info["psi"] - info["psi_d"]))
            rudders.append(venv.fleet.rudder.copy())
    assert truncated.all()
    rms = lambda a: np.rad2deg(np.sqrt(np.mean(np.square(a), axis=0)))  # noqa: E731
    return {"return": float(total.mean()), "return_std": float(total.std()),
            "heading_rms_deg": float(rms(errors).mean()),
            "rudder_rms_deg": float(rms(rudders).mean()), "rms_after_s": steady}


def pd_policy(obs, t, venv):
    """The README's PD baseline on the raw observation: ``2 e + 20 r`` (fraction of limit)."""
    return (2.0 * obs[:, 0] + 20.0 * obs[:, 1])[:, None]


def asmc_ndo_policy(episodes):
    """ASMC+NDO (the paper's gains) per ship, sampled every ``control_dt``."""
    from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
    from coursekeeper.ship.vessel import NAVAL_VESSEL

    ship = NAVAL_VESSEL.steering_model()
    pilots = [AsmcNdoAutopilot(ship) for _ in range(episodes)]

    def policy(obs, t, venv):
        psi, psi_d = venv.fleet.psi_all, venv.setpoints
        r, rudder = venv.fleet.r_all, venv.fleet.rudder
        limit = venv.env.actuator.max_angle
        return np.array([[p.step(t, psi[i], r[i], psi_d[i], delta_applied=rudder[i]) / limit]
                         for i, p in enumerate(pilots)])
    return policy


def sb3_policy(model):
    """The trained model's deterministic actions."""
    return lambda obs, t, venv: model.predict(obs, deterministic=True)[0]


def table(rows, meta) -> str:
    seeds = ", ".join(map(str, meta["seeds"]))
    ran = meta["steps_run"]
    asked = ("" if ran == meta["steps"] else
             f" (asked for {meta['steps']:,}: PPO collects whole rollouts)")
    lines = [f"Machine: {meta['machine']}; PPO {ran:,} env-steps{asked} on {meta['num_envs']} "
             f"ships, training seeds {seeds} (PPO rows: mean over them, +- their std; "
             f"autopilots: +- the std over the seas), evaluated on {meta['episodes']} held-out "
             f"seas (seeds {EVAL_SEED}-{EVAL_SEED + meta['episodes'] - 1}), "
             f"{meta['episode_s']:g} s each; RMS "
             f"after {meta['rms_after_s']:g} s.", "",
             "| policy | return (cost units) | heading RMS (deg) | rudder RMS (deg) | "
             "training (s) |", "| --- | --- | --- | --- | --- |"]
    for name, r in rows.items():
        secs = f"{r['train_s']:.0f}" if "train_s" in r else ""
        lines.append(f"| {name} | {r['return']:.4f} +- {r['return_std']:.4f} | "
                     f"{r['heading_rms_deg']:.3f} | {r['rudder_rms_deg']:.2f} | {secs} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200_000, help="PPO env-steps")
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--episodes", type=int, default=16, help="held-out seas")
    parser.add_argument("--episode-s", type=float, default=600.0,
                        help="episode length, s (training and evaluation)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0],
                        help="training seeds (one PPO run each)")
    parser.add_argument("--observation", choices=OBSERVATIONS, default=None)
    parser.add_argument("--reward", choices=REWARDS, default=None)
    parser.add_argument("--compare", action="store_true",
                        help="train with every observation and reward option")
    parser.add_argument("--skip-baselines", action="store_true",
                        help="PPO rows only (no ASMC+NDO, PD)")
    parser.add_argument("--out", default="train_ppo_results",
                        help="stem of the .md and .json written")
    args = parser.parse_args(argv)
    for name in ("steps", "num_envs", "episodes"):
        if getattr(args, name) < 1:
            option = name.replace("_", "-")
            parser.error(f"--{option} must be at least 1, got {getattr(args, name)}")
    from coursekeeper.gym_env import CourseKeepingEnv

    default = CourseKeepingEnv(sea=None)
    options = ([(o, r) for o in OBSERVATIONS for r in REWARDS] if args.compare else
               [(args.observation or default.observation, args.reward or default.reward)])
    rows, runs = {}, {}
    for observation, reward in options:
        name = f"PPO observation={observation} reward={reward}"
        runs[name] = []
        for seed in args.seeds:
            model, seconds = train(args.steps, args.num_envs, seed, observation, reward,
                                   episode_s=args.episode_s)
            runs[name].append({**evaluate(sb3_policy(model), args.episodes, observation,
                                          episode_s=args.episode_s),
                               "train_s": seconds, "seed": seed,
                               "steps_run": int(model.num_timesteps)})
            print(json.dumps({name: runs[name][-1]}), flush=True)
        rows[name] = {k: float(np.mean([r[k] for r in runs[name]]))
                      for k in ("return", "heading_rms_deg", "rudder_rms_deg", "train_s")}
        # the spread of a PPO row is over its training seeds (of the held-out means)
        rows[name]["return_std"] = float(np.std([r["return"] for r in runs[name]]))
    length = {"episode_s": args.episode_s}
    if not args.skip_baselines:
        rows["ASMC+NDO, sampled every 0.5 s"] = evaluate(asmc_ndo_policy(args.episodes),
                                                         args.episodes, **length)
        rows["ASMC+NDO, sampled every 0.05 s"] = evaluate(
            asmc_ndo_policy(args.episodes), args.episodes, control_dt=0.05, **length)
        rows["PD (2 e + 20 r)"] = evaluate(pd_policy, args.episodes, **length)
    first = next(iter(runs.values()))[0]
    meta = {"machine": f"{platform.node()} {platform.processor() or platform.machine()}, "
                       f"{os.cpu_count()} cores", "steps": args.steps, "num_envs": args.num_envs,
            "steps_run": first["steps_run"], "rms_after_s": first["rms_after_s"],
            "seeds": args.seeds, "episodes": args.episodes, "episode_s": args.episode_s}
    text = table(rows, meta)
    print(text)
    with open(args.out + ".md", "w") as fh:
        fh.write(text)
    with open(args.out + ".json", "w") as fh:
        json.dump({"meta": meta, "rows": rows, "runs": runs}, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
