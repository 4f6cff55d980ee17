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

from coursekeeper.numerics.lazy import lazy_exports  # noqa: E402

__all__ = [
    "NAVAL_VESSEL", "AdaptiveSlidingModeAutopilot", "AsmcNdoAutopilot", "BatchResult",
    "InputError", "PIDAutopilot", "SeaState", "SimulationResult", "SlidingModeAutopilot",
    "Vessel", "__version__", "naval_vessel_sections", "rao_wave_load", "realise", "simulate",
    "simulate_batch", "strip_wave_load", "wrap_angle",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "AsmcNdoAutopilot": "coursekeeper.autopilots.ndo",
    "PIDAutopilot": "coursekeeper.autopilots.pid",
    "AdaptiveSlidingModeAutopilot": "coursekeeper.autopilots.smc",
    "SlidingModeAutopilot": "coursekeeper.autopilots.smc",
    "BatchResult": "coursekeeper.engine.batch",
    "simulate_batch": "coursekeeper.engine.batch",
    "SimulationResult": "coursekeeper.engine.results",
    "simulate": "coursekeeper.engine.simulate",
    "naval_vessel_sections": "coursekeeper.ship.hull",
    "NAVAL_VESSEL": "coursekeeper.ship.vessel",
    "Vessel": "coursekeeper.ship.vessel",
    "wrap_angle": "coursekeeper.units",
    "InputError": "coursekeeper.validation",
    "rao_wave_load": "coursekeeper.waves.rao_loads",
    "realise": "coursekeeper.waves.sea",
    "SeaState": "coursekeeper.waves.spectra",
    "strip_wave_load": "coursekeeper.waves.strip",
})
