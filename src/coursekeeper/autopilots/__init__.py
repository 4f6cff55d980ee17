"""The autopilots: base class, sliding surface, SMC, ASMC, ASMC+NDO, PID; the wave filter;
the heading reference model for course changes."""

from coursekeeper.numerics.lazy import lazy_exports  # noqa: E402

__all__ = [
    "AdaptiveGainBounds", "AdaptiveSlidingModeAutopilot", "AsmcNdoAutopilot", "Autopilot",
    "HeadingReference",
    "NonlinearDisturbanceObserver", "PIDAutopilot", "SlidingModeAutopilot", "SlidingSurface",
    "SteadyStateWaveFilter", "WaveFilter", "WaveFilteredAutopilot",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "Autopilot": "coursekeeper.autopilots.base",
    "AsmcNdoAutopilot": "coursekeeper.autopilots.ndo",
    "NonlinearDisturbanceObserver": "coursekeeper.autopilots.ndo",
    "PIDAutopilot": "coursekeeper.autopilots.pid",
    "HeadingReference": "coursekeeper.autopilots.reference_model",
    "AdaptiveGainBounds": "coursekeeper.autopilots.sliding",
    "SlidingSurface": "coursekeeper.autopilots.sliding",
    "AdaptiveSlidingModeAutopilot": "coursekeeper.autopilots.smc",
    "SlidingModeAutopilot": "coursekeeper.autopilots.smc",
    "SteadyStateWaveFilter": "coursekeeper.autopilots.wave_filter",
    "WaveFilter": "coursekeeper.autopilots.wave_filter",
    "WaveFilteredAutopilot": "coursekeeper.autopilots.wave_filtered_autopilot",
})
