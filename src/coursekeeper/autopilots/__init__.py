"""The autopilots: base class, sliding surface, SMC, ASMC, ASMC+NDO, PID; the wave filter;
the heading reference model for course changes."""

from coursekeeper.autopilots.base import Autopilot
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot, NonlinearDisturbanceObserver
from coursekeeper.autopilots.pid import PIDAutopilot
from coursekeeper.autopilots.reference_model import HeadingReference
from coursekeeper.autopilots.sliding import AdaptiveGainBounds, SlidingSurface
from coursekeeper.autopilots.smc import AdaptiveSlidingModeAutopilot, SlidingModeAutopilot
from coursekeeper.autopilots.wave_filter import (
    SteadyStateWaveFilter,
    WaveFilter,
    WaveFilteredAutopilot,
)

__all__ = [
    "AdaptiveGainBounds", "AdaptiveSlidingModeAutopilot", "AsmcNdoAutopilot", "Autopilot",
    "HeadingReference",
    "NonlinearDisturbanceObserver", "PIDAutopilot", "SlidingModeAutopilot", "SlidingSurface",
    "SteadyStateWaveFilter", "WaveFilter", "WaveFilteredAutopilot",
]
