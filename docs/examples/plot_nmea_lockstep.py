"""
The NMEA autopilot in lockstep with a simulated ship
====================================================

``coursekeeper autopilot`` and ``coursekeeper shipsim`` talk NMEA 0183 over UDP in real
time. :func:`~coursekeeper.nmea.realtime.run_lockstep` runs the same two in one process
in simulated time, exchanging the very sentences they would send on the wire: the ship
sends ``HDT``, ``ROT`` and ``RSA``; the ASMC+NDO autopilot answers with ``ROR``.
"""

import matplotlib.pyplot as plt
import numpy as np

from coursekeeper.apps.config import default_config
from coursekeeper.apps.scenario import build_scenario
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.engine.stepper import HeldRudderShip
from coursekeeper.nmea.autopilot import NmeaAutopilot
from coursekeeper.nmea.realtime import run_lockstep
from coursekeeper.nmea.simulated_ship import NmeaShip
from coursekeeper.nmea.status_lines import autopilot_status, ship_status
from coursekeeper.ship.vessel import NAVAL_VESSEL

model = NAVAL_VESSEL.steering_model()
sea = build_scenario(default_config()).load  # the paper's sea: the VERES yaw moment
ship = NmeaShip(HeldRudderShip(model, sea, dt=0.05, psi0=np.deg2rad(10.0)))
pilot = NmeaAutopilot(AsmcNdoAutopilot(model), setpoint=0.0, design=model)
out = run_lockstep(pilot, ship, rate=20.0, duration=40.0)

print("the ship says:", *ship.sentences(), sep="\n  ")
print("the autopilot answers:", pilot.sentence_for(pilot.last_order))
print(ship_status(ship))
print(autopilot_status(pilot, float(out["t"][-1])))

# %%
# Heading and rudder through 40 s: the 10 deg error is taken out,
# then the autopilot keeps the course in the waves.
fig, (a, b) = plt.subplots(2, 1, figsize=(7, 4.5), sharex=True)
a.plot(out["t"], np.rad2deg(out["psi"]))
a.set(ylabel="heading [deg]", title="ASMC+NDO over NMEA 0183, 20 Hz")
b.plot(out["t"], np.rad2deg(out["rudder"]), color="tab:red")
b.set(xlabel="time [s]", ylabel="rudder δ [deg]\n(eq 9: + to port)")
for ax in (a, b):
    ax.grid(alpha=0.3)
fig.tight_layout()
