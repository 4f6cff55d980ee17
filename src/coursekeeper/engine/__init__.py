"""Simulation engines: the closed-loop kernels, the batch engine, single runs, the held-rudder
stepper, the truth-model loop, metrics and labelled results.

The single-run function is not re-exported here: ``coursekeeper.engine.simulate`` stays the
module (``from coursekeeper.engine.simulate import simulate``, or ``coursekeeper.simulate``).
"""

from coursekeeper.numerics.lazy import lazy_exports  # noqa: E402

__all__ = [
    "BatchResult", "HeldRudderFleet", "HeldRudderShip", "SimulationResult", "compute_metrics",
    "simulate_batch", "simulate_truth",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "BatchResult": "coursekeeper.engine.batch",
    "simulate_batch": "coursekeeper.engine.batch",
    "compute_metrics": "coursekeeper.engine.metrics",
    "SimulationResult": "coursekeeper.engine.results",
    "HeldRudderFleet": "coursekeeper.engine.stepper",
    "HeldRudderShip": "coursekeeper.engine.stepper",
    "simulate_truth": "coursekeeper.engine.truth_loop",
})
