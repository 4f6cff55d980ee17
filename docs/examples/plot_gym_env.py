"""
The Gymnasium environment
=========================

``coursekeeper/CourseKeeping-v0`` is the naval vessel in the paper's sea, steered by an
agent's rudder order (a fraction of the 35 deg limit) every 0.5 s. Here a PD rule steers
one 120 s episode from a 10 deg heading error; the observation's first two entries are
the heading error and the yaw rate (scaled, see :class:`coursekeeper.gym_env.CourseKeepingEnv`).
"""

import gymnasium
import matplotlib.pyplot as plt
import numpy as np

import coursekeeper.gym_env  # noqa: F401  (registers the environment)

env = gymnasium.make("coursekeeper/CourseKeeping-v0", episode_s=120.0)
obs, info = env.reset(seed=1)
t, error, rudder, total = [], [], [], 0.0
for k in range(240):
    action = np.clip(np.array([2.0 * obs[0] + 20.0 * obs[1]], dtype=np.float32), -1, 1)
    obs, reward, terminated, truncated, info = env.step(action)
    total += reward
    t.append(0.5 * (k + 1))
    error.append(obs[0])
    rudder.append(35.0 * float(action[0]))
    if terminated or truncated:
        break
env.close()
print(f"{len(t)} steps, return {total:.1f}")

fig, (a, b) = plt.subplots(2, 1, figsize=(7, 4.5), sharex=True)
a.plot(t, error)
a.set(ylabel="observation 0\n(heading error)", title="A PD rule in the environment")
b.plot(t, rudder, color="tab:red")
b.set(xlabel="time [s]", ylabel="rudder order [deg]")
for ax in (a, b):
    ax.grid(alpha=0.3)
fig.tight_layout()
