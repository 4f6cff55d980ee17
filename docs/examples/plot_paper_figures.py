"""
Reproduce the paper's Figures 3 and 4 (short run)
=================================================

``coursekeeper paper`` runs Section IV for 600 s; here the same scenario (the naval
vessel at 15 kn in the ITTC sea of Hs 4 m, T 8 s, 60 components, 135 deg, the VERES
yaw moment) runs for 30 s and draws the heading error (Fig. 3) and the rudder angle
(Fig. 4) of each autopilot, one panel each.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from coursekeeper.apps import plots
from coursekeeper.apps.config import default_config, merge, validate
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.apps.scenario_runs import controller_metrics, run_scenario

config = validate(merge(default_config(), {"simulation": {"duration_s": 30.0}}))
scenario = build_scenario(config)
results = run_scenario(scenario)

for name, m in controller_metrics(results).items():
    print(f"{name:9s} heading error RMS {m['psi_rms_deg']:.2f} deg, "
          f"rudder RMS {m['delta_rms_deg']:.1f} deg")

# %%
# The figures are files (``fig3_yaw.png``, ``fig4_rudder.png`` in the command's
# output folder); shown here as images.
folder = Path(tempfile.mkdtemp())
for name, draw in (("fig3_yaw.png", lambda p: plots.figure_yaw(results, p)),
                   ("fig4_rudder.png",
                    lambda p: plots.figure_rudder(results, p, scenario.actuator.max_angle))):
    draw(folder / name)
    fig, ax = plt.subplots(figsize=(8, 7))
    ax.imshow(plt.imread(folder / name))
    ax.set_axis_off()
