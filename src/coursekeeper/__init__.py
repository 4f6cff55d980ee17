"""coursekeeper: ship course-keeping autopilots on credible physics.

Implements the system of "Ship Adaptive Course Keeping Control With Nonlinear
Disturbance Observer" (IEEE Access 5, 2017, doi:10.1109/ACCESS.2017.2742001):
a sway-yaw steering model, an ITTC wave sea with a strip-theory yaw moment, and
sliding-mode autopilots (SMC, ASMC, ASMC+NDO) on a saturated twin rudder, plus a
PID baseline.

The names a user needs are re-exported here (``from coursekeeper import NAVAL_VESSEL,
SeaState, realise, strip_wave_load, AsmcNdoAutopilot, simulate``); each subpackage
re-exports its own main names. Importing the package needs neither numba, matplotlib nor
any optional dependency (pynmea2, gymnasium, capytaine, dask).
"""

__version__ = "0.2.0"

from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.autopilots.pid import PIDAutopilot
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot, SlidingModeAutopilot
from coursekeeper.engine.batch import BatchResult, simulate_batch
from coursekeeper.engine.results import SimulationResult
from coursekeeper.engine.simulate import simulate
from coursekeeper.ship.hull import naval_vessel_sections
from coursekeeper.ship.vessel import NAVAL_VESSEL, Vessel
from coursekeeper.units import wrap_angle
from coursekeeper.validation import InputError
from coursekeeper.waves.rao import rao_wave_load
from coursekeeper.waves.sea import realise
from coursekeeper.waves.spectra import SeaState
from coursekeeper.waves.strip import strip_wave_load

__all__ = [
    "NAVAL_VESSEL", "AdaptiveSlidingModeAutopilot", "AsmcNdoAutopilot", "BatchResult",
    "InputError", "PIDAutopilot", "SeaState", "SimulationResult", "SlidingModeAutopilot",
    "Vessel", "__version__", "naval_vessel_sections", "rao_wave_load", "realise", "simulate",
    "simulate_batch", "strip_wave_load", "wrap_angle",
]
