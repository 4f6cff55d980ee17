"""
Identify the steering model from the ship's own data
====================================================

``coursekeeper identify LOG.csv`` estimates eq 9 (``a1, a2, a3`` and Nomoto's ``K, T``)
from recorded heading, rate of turn and rudder, with confidence intervals. Here the
record is a 20/20 zig-zag of the naval vessel's eq 9 with gyro noise, and the fit is
compared with the truth.
"""

import matplotlib.pyplot as plt
import numpy as np

from coursekeeper.apps.manoeuvres import zigzag
from coursekeeper.ship.identification import identify
from coursekeeper.ship.output_error import simulate_response
from coursekeeper.ship.vessel import NAVAL_VESSEL

truth = NAVAL_VESSEL.steering_model()
test = zigzag(truth, speed=NAVAL_VESSEL.speed, duration=150.0, dt=0.05)
rng = np.random.default_rng(3)
psi = test.psi + rng.normal(0.0, np.deg2rad(0.05), test.psi.shape)  # gyrocompass noise
r = test.r + rng.normal(0.0, np.deg2rad(0.02), test.r.shape)  # rate gyro noise
fit = identify(test.t, psi, r, test.delta)
intervals = fit.intervals()
for name in ("a1", "a2", "a3"):
    low, high = intervals[name]
    print(f"{name}: true {getattr(truth, name):+.4f}, identified {getattr(fit, name):+.4f} "
          f"[{low:+.4f}, {high:+.4f}]")

# %%
# The identified model, driven by the recorded rudder, against the record.
psi_model, _ = simulate_response(test.t, test.delta, fit.a1, fit.a2, fit.a3, fit.b)
fig, ax = plt.subplots(figsize=(7, 3.2), layout="constrained")
ax.plot(test.t, np.rad2deg(psi), lw=1, label="record (with noise)")
ax.plot(test.t, np.rad2deg(psi_model), "--", label="identified eq 9")
ax.plot(test.t, np.rad2deg(test.delta), lw=0.8, color="0.5", label="rudder")
ax.set(xlabel="time [s]", ylabel="[deg]", title="20/20 zig-zag: record and identified model")
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
ax.grid(alpha=0.3)
