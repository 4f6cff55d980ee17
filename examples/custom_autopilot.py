"""A law that is not in the package, through every door: an LQR autopilot on eq 9.

The law. Linearise eq 9 about straight running (``a2 |r| r`` dropped, no wave moment):
``r' = a1 r + a3 delta``, ``psi' = r``. On the state ``x = [r - r_d, psi - psi_d]``
(rad/s, rad) with ``A = [[a1, 0], [1, 0]]`` and ``B = [[a3], [0]]`` the LQR gain
``K = R^-1 B^T P`` comes from the continuous algebraic Riccati equation
``A^T P + P A - P B R^-1 B^T P + Q = 0`` (``scipy.linalg.solve_continuous_are``), and the
law is ``delta = (rdot_d - a1 r_d) / a3 - K x`` (the reference's turn fed forward; zero for
course keeping).

The weights, by Bryson's rule (each term divided by the square of what is acceptable):
``Q = diag(1 / rate_scale^2, 1 / heading_scale^2)``, ``R = 1 / rudder_scale^2`` with
``heading_scale = 1 deg``, ``rate_scale = 0.5 deg/s`` and ``rudder_scale = 10 deg`` by
default: one degree of heading error costs as much as ten degrees of rudder.

The file then runs the law through ``simulate``, a batch (the generic numpy path: the law
has no kernel kind), a campaign (registered by name) and the Gym environment (as a
policy), and prints one line of numbers for each. Public API only.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_continuous_are

from coursekeeper import (
    NAVAL_VESSEL,
    SeaState,
    naval_vessel_sections,
    realise,
    simulate,
    simulate_batch,
    strip_wave_load,
    wrap_angle,
)
from coursekeeper.autopilots.base import Autopilot
from coursekeeper.autopilots.registry import register

DEG = np.pi / 180.0


class LqrAutopilot(Autopilot):
    """LQR on the linearised eq 9 (module docstring), no controller state.

    Parameters
    ----------
    design : SteeringModel
        Design model (eq 9): ``a1`` (1/s) and ``a3`` (1/s^2) are used.
    heading_scale : float
        Acceptable heading error, rad (Bryson's rule weight of ``psi - psi_d``).
    rate_scale : float
        Acceptable yaw-rate error, rad/s.
    rudder_scale : float
        Acceptable rudder angle, rad.
    """

    n_states = 0
    signal_names = ()

    def __init__(self, design, heading_scale=1.0 * DEG, rate_scale=0.5 * DEG,
                 rudder_scale=10.0 * DEG):
        self.design = design
        a = np.array([[design.a1, 0.0], [1.0, 0.0]])
        b = np.array([[design.a3], [0.0]])
        q = np.diag([1.0 / rate_scale**2, 1.0 / heading_scale**2])
        r = np.array([[1.0 / rudder_scale**2]])
        p = solve_continuous_are(a, b, q, r)
        self.gain = (np.linalg.solve(r, b.T @ p)).ravel()  # K = R^-1 B^T P, [k_r, k_psi]

    def command(self, t, xc, psi, r, psi_d, r_d=0.0, rdot_d=0.0):
        """Rudder command, rad: ``(rdot_d - a1 r_d) / a3 - K [r - r_d, wrap(psi - psi_d)]``."""
        feedforward = (rdot_d - self.design.a1 * r_d) / self.design.a3
        return feedforward - self.gain[0] * (r - r_d) - self.gain[1] * wrap_angle(psi - psi_d)


def main() -> None:
    design = NAVAL_VESSEL.steering_model()
    law = LqrAutopilot(design)
    sea = SeaState()  # the paper's sea: ITTC, Hs 4 m, T1 8 s, 135 deg, 60 components
    hull = naval_vessel_sections()
    loads = [strip_wave_load(realise(sea, np.random.default_rng(seed)), sea.heading,
                             NAVAL_VESSEL.speed, hull) for seed in (1, 2, 3, 4)]
    print(f"gains k_r_s={law.gain[0]:.3f} k_psi={law.gain[1]:.3f}")  # s, rad/rad

    # 1. simulate: one ship, the paper's sea, 300 s
    run = simulate(design, law, load=loads[0], duration=300.0, dt=0.05)
    m = run.metrics()
    print(f"simulate psi_rms_deg={m['psi_rms_deg']:.4f} delta_rms_deg={m['delta_rms_deg']:.4f}")

    # 2. a batch: four seas and a 10 % slower rudder on one ship, one call of the law a stage
    plants = [design, design, design, design.scaled(f3=0.9)]
    batch = simulate_batch(plants, law, loads=loads, duration=300.0, dt=0.05)
    rms = batch.metrics["psi_rms_deg"]
    print(f"batch engine={batch.info['engine']} ships={len(batch)} "
          f"psi_rms_deg_max={rms.max():.4f}")

    # 3. a campaign, by name: register the class with its settings' ranges
    from coursekeeper.apps.campaign import plan_runs, run_chunk, validate_campaign

    register("lqr", LqrAutopilot, settings=("heading_scale", "rate_scale", "rudder_scale"),
             ranges={"heading_scale": (1e-4, 1.0), "rate_scale": (1e-4, 1.0),
                     "rudder_scale": (1e-3, 1.0)})
    campaign = validate_campaign({"campaign": {"duration_s": 120.0, "dt_s": 0.05},
                                  "grid": {"controller": ["lqr", "pid"], "seed": [1, 2]},
                                  "lqr": {"rudder_scale": 0.2}})
    rows = run_chunk(campaign, plan_runs(campaign))
    for law_name in ("lqr", "pid"):
        values = [row["psi_rms_deg"] for row in rows if row["controller"] == law_name]
        print(f"campaign controller={law_name} runs={len(values)} "
              f"psi_rms_deg_mean={np.mean(values):.4f}")

    # 4. the Gym environment: the law as a policy (a baseline for RL)
    from coursekeeper.gym_env import AutopilotPolicy, CourseKeepingEnv

    env = CourseKeepingEnv(episode_s=300.0)
    policy = AutopilotPolicy(LqrAutopilot(design), env)
    obs, _ = env.reset(seed=3, options={"psi0": 0.0})
    errors, total, done = [], 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        errors.append(obs[0])
        total += reward
        done = terminated or truncated
    print(f"gym steps={len(errors)} psi_rms_deg={np.sqrt(np.mean(np.square(errors))) / DEG:.4f}"
          f" return={total:.5f}")


if __name__ == "__main__":
    main()
