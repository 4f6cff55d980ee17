"""The ship: vessel data, rudders and their machinery, the steering model (eq 9), hull
sections, the 4-DOF truth model.
"""

from coursekeeper.ship.actuator import RudderActuator
from coursekeeper.ship.hull import (
    HullSections,
    box_hull,
    load_sections_csv,
    naval_vessel_sections,
    parametric_hull,
)
from coursekeeper.ship.rudder import TwinRudder
from coursekeeper.ship.steering import SteeringModel
from coursekeeper.ship.truth import FourDofVessel
from coursekeeper.ship.vessel import (
    NAVAL_VESSEL,
    Vessel,
    nomoto_time_constant,
    turning_rate_gain,
)

__all__ = [
    "NAVAL_VESSEL", "FourDofVessel", "HullSections", "RudderActuator", "SteeringModel",
    "TwinRudder", "Vessel", "box_hull", "load_sections_csv", "naval_vessel_sections",
    "nomoto_time_constant",
    "parametric_hull", "turning_rate_gain",
]
