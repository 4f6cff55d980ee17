"""coursekeeper: ship course-keeping autopilots on credible physics.

Implements the system of "Ship Adaptive Course Keeping Control With Nonlinear
Disturbance Observer" (IEEE Access 5, 2017, doi:10.1109/ACCESS.2017.2742001):
a sway-yaw steering model, an ITTC wave sea with a strip-theory yaw moment, and
sliding-mode autopilots (SMC, ASMC, ASMC+NDO) on a saturated twin rudder, plus a
PID baseline.
"""

__version__ = "0.1.0"
