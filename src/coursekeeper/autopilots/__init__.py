"""The autopilots: the base class, the sliding surface, SMC, ASMC, ASMC+NDO and PID."""

from coursekeeper.autopilots.base import Autopilot
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot, NonlinearDisturbanceObserver
from coursekeeper.autopilots.pid import PIDAutopilot
from coursekeeper.autopilots.sliding import AdaptiveGainBounds, SlidingSurface
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot, SlidingModeAutopilot

__all__ = [
    "AdaptiveGainBounds", "AdaptiveSlidingModeAutopilot", "AsmcNdoAutopilot", "Autopilot",
    "NonlinearDisturbanceObserver", "PIDAutopilot", "SlidingModeAutopilot", "SlidingSurface",
]
