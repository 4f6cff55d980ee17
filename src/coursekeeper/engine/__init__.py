"""Simulation engines: the closed-loop kernels, the batch engine, single runs, the held-rudder
stepper, the truth-model loop, metrics and labelled results.

The single-run function is not re-exported here: ``coursekeeper.engine.simulate`` stays the
module (``from coursekeeper.engine.simulate import simulate``, or ``coursekeeper.simulate``).
"""

from coursekeeper.engine.batch import BatchResult, simulate_batch
from coursekeeper.engine.metrics import compute_metrics
from coursekeeper.engine.results import SimulationResult
from coursekeeper.engine.stepper import HeldRudderFleet, HeldRudderShip
from coursekeeper.engine.truth_loop import simulate_truth

__all__ = [
    "BatchResult", "HeldRudderFleet", "HeldRudderShip", "SimulationResult", "compute_metrics",
    "simulate_batch", "simulate_truth",
]
