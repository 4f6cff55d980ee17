"""A ship model that is not in the package, through every door: a first-order Nomoto ship.

The model (Nomoto's first-order steering equation, with the wave yaw moment)::

    T r' + r = K delta + T tau / I        psi' = r

``T`` (s) is the ship's yaw time constant, ``K`` (1/s) its rudder gain (negative here:
positive rudder turns to port, as in eq 9), ``I`` (kg m^2) its yaw inertia with added mass,
``delta`` (rad) the rudder reached and ``tau`` (N m) the wave yaw moment of eq 14. It is
eq 9 without the quadratic damping: ``a1 = -1/T``, ``a3 = K/T``, ``a4 = 1/I`` with
``a2 = 0`` (:meth:`NomotoShip.from_steering` goes that way from the vessel's eq 9).

A plant of the plant door (``coursekeeper.ship.plant.Plant``) gives its state names, the
heading and yaw-rate indices, its parameters as a frozen validated dataclass and the pure
vectorised rates ``f(t, x, u, params)`` with ``u = [delta, tau]``. The file then runs it
through ``simulate``, a batch (the generic numpy path), a campaign (registered by name)
and the Gym environment, each under the package's PID, and prints one line of numbers for
each. Public API only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coursekeeper import (
    NAVAL_VESSEL,
    PIDAutopilot,
    SeaState,
    naval_vessel_sections,
    realise,
    simulate,
    simulate_batch,
    strip_wave_load,
)
from coursekeeper.ship.plant import Plant, register_plant
from coursekeeper.validation import InputError

DEG = np.pi / 180.0


@dataclass(frozen=True)
class NomotoParams:
    """Parameters of the first-order Nomoto ship.

    Parameters
    ----------
    T : float
        Yaw time constant, s (> 0: a course-stable ship).
    K : float
        Rudder gain, 1/s (non-zero; negative: positive rudder turns to port).
    inertia : float
        Yaw inertia with added mass, kg m^2 (> 0).
    """

    T: float
    K: float
    inertia: float

    def __post_init__(self):
        for name in ("T", "K", "inertia"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"nomoto.{name} must be a finite number, got {value!r}")
        if self.T <= 0.0:
            raise InputError(f"nomoto.T must be > 0 s, got {self.T!r}")
        if self.K == 0.0:
            raise InputError("nomoto.K must be non-zero (the rudder must act), got 0.0")
        if self.inertia <= 0.0:
            raise InputError(f"nomoto.inertia must be > 0 kg m^2, got {self.inertia!r}")


class NomotoShip(Plant):
    """The first-order Nomoto ship (module docstring), state ``[r, psi]``.

    Parameters
    ----------
    params : NomotoParams
        Its time constant, rudder gain and yaw inertia.
    """

    state_names = ("r", "psi")
    rate_index = 0
    heading_index = 1

    def __init__(self, params: NomotoParams):
        self.params = params

    @classmethod
    def from_steering(cls, model) -> NomotoShip:
        """The Nomoto ship of an eq 9 model without its quadratic damping:
        ``T = -1/a1``, ``K = -a3/a1``, ``I = 1/a4``.

        Parameters
        ----------
        model : SteeringModel
            Eq 9 coefficients (``a1 < 0``).
        """
        return cls(NomotoParams(T=-1.0 / model.a1, K=-model.a3 / model.a1,
                                inertia=1.0 / model.a4))

    def rates(self, t, x, u, params):
        """``[r', psi'] = [(K delta - r) / T + tau / I, r]`` on arrays ``(..., 2)``."""
        r, delta, tau = x[..., 0], u[..., 0], u[..., 1]
        r_dot = (params.K * delta - r) / params.T + tau / params.inertia
        return np.stack([r_dot, r], axis=-1)


def main() -> None:
    model = NAVAL_VESSEL.steering_model()  # eq 9 of the paper's vessel at 15 kn
    ship = NomotoShip.from_steering(model)
    p = ship.params
    print(f"nomoto T_s={p.T:.4f} K_per_s={p.K:.5f}")
    law = PIDAutopilot.tuned(model)
    sea = SeaState()  # the paper's sea
    hull = naval_vessel_sections()
    loads = [strip_wave_load(realise(sea, np.random.default_rng(seed)), sea.heading,
                             NAVAL_VESSEL.speed, hull) for seed in (1, 2, 3, 4)]

    # 1. simulate: a 10 deg course change in calm water, then course keeping in the sea
    turn = simulate(ship, law, duration=200.0, dt=0.05, setpoint=10 * DEG)
    keep = simulate(ship, law, load=loads[0], duration=300.0, dt=0.05).metrics()
    print(f"simulate final_heading_deg={turn.psi[-1] / DEG:.4f} "
          f"psi_rms_deg={keep['psi_rms_deg']:.4f}")

    # 2. a batch: four seas, and a ship with a 20 % longer time constant
    slow = NomotoShip(NomotoParams(T=1.2 * p.T, K=p.K, inertia=p.inertia))
    batch = simulate_batch([ship, ship, ship, slow], law, loads=loads, duration=300.0,
                           dt=0.05)
    print(f"batch engine={batch.info['engine']} ships={len(batch)} "
          f"psi_rms_deg_max={batch.metrics['psi_rms_deg'].max():.4f}")

    # 3. a campaign: the plant by name, next to the built-in eq 9 ship
    from coursekeeper.apps.campaign import plan_runs, run_chunk, validate_campaign

    register_plant("nomoto", NomotoShip.from_steering)
    campaign = validate_campaign({"campaign": {"duration_s": 120.0, "dt_s": 0.05},
                                  "grid": {"controller": ["pid"], "plant": ["nomoto", "1dof"],
                                           "seed": [1, 2]}})
    rows = run_chunk(campaign, plan_runs(campaign))
    for plant in ("nomoto", "1dof"):
        values = [row["psi_rms_deg"] for row in rows if row["plant"] == plant]
        print(f"campaign plant={plant} runs={len(values)} psi_rms_deg_mean={np.mean(values):.4f}")

    # 4. the Gym environment steering the Nomoto ship, PID as the policy
    from coursekeeper.gym_env import AutopilotPolicy, CourseKeepingEnv

    env = CourseKeepingEnv(plant=ship, episode_s=300.0)
    policy = AutopilotPolicy(PIDAutopilot.tuned(model), env)
    obs, _ = env.reset(seed=3, options={"psi0": 0.0})
    errors, done = [], False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        errors.append(info["psi"] - info["psi_d"])
        done = terminated or truncated
    print(f"gym steps={len(errors)} psi_rms_deg={np.sqrt(np.mean(np.square(errors))) / DEG:.4f}")


if __name__ == "__main__":
    main()
