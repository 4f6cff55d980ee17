"""
Your own vessel
===============

A ship of your own goes in the configuration's ``[vessel]`` table (SI units; every key
given replaces the naval vessel's value). Its steering model ``a1..a4`` (eq 9) is derived
from those data, and its wave yaw moment comes from strip theory on a parametric hull of
its dimensions. Here: a 90 m ship at 12 kn in the paper's sea, steered by ASMC+NDO and by
the PID baseline, each designed on the ship's own model.
"""

import matplotlib.pyplot as plt
import numpy as np

from coursekeeper.apps.config import default_config, disturbance_source, merge
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.engine.simulate import simulate

config = merge(default_config(), {
    "vessel": {"name": "coaster 90 m", "speed_kn": 12.0, "lpp_m": 90.0, "beam_m": 14.0,
               "draught_m": 5.0, "displacement_m3": 4400.0, "lcg_m": 44.0, "xg_m": 0.0},
    "simulation": {"duration_s": 120.0, "controllers": ["asmc_ndo", "pid"]},
})
scenario = build_scenario(config)  # checked: a bad value is one line naming its key
plant = scenario.plant
print(f"{scenario.vessel.name}: a1 = {plant.a1:.3f} 1/s, a3 = {plant.a3:.4f} 1/s^2; "
      f"wave yaw moment by {disturbance_source(scenario.config)!r}")

# %%
# Each autopilot in the same sea realisation, from a 5 deg heading error.
fig, ax = plt.subplots(figsize=(7, 3.2), layout="constrained")
for name, autopilot in scenario.autopilots.items():
    result = simulate(plant, autopilot, load=scenario.load, actuator=scenario.actuator,
                      duration=scenario.duration, dt=0.02, output_dt=0.2,
                      psi0=np.deg2rad(5.0))
    rms = result.metrics()["psi_rms_deg"]
    ax.plot(result.t, np.rad2deg(result.signals["heading_error"]),
            label=f"{name} (RMS {rms:.2f} deg)")
ax.set(xlabel="time [s]", ylabel="heading error [deg]",
       title="your own vessel in the paper's sea")
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
ax.grid(alpha=0.3)
