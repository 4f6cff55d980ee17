"""The ship: vessel data, rudders and their machinery, the steering model (eq 9), hull
sections, the 4-DOF truth model.
"""

from coursekeeper.numerics.lazy import lazy_exports  # noqa: E402

__all__ = [
    "NAVAL_VESSEL", "FourDofVessel", "HullSections", "RudderActuator", "SteeringModel",
    "TwinRudder", "Vessel", "box_hull", "load_sections_csv", "naval_vessel_sections",
    "nomoto_time_constant",
    "parametric_hull", "turning_rate_gain",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "RudderActuator": "coursekeeper.ship.actuator",
    "HullSections": "coursekeeper.ship.hull",
    "box_hull": "coursekeeper.ship.hull",
    "load_sections_csv": "coursekeeper.ship.hull",
    "naval_vessel_sections": "coursekeeper.ship.hull",
    "parametric_hull": "coursekeeper.ship.hull",
    "TwinRudder": "coursekeeper.ship.rudder",
    "SteeringModel": "coursekeeper.ship.steering",
    "FourDofVessel": "coursekeeper.ship.truth",
    "NAVAL_VESSEL": "coursekeeper.ship.vessel",
    "Vessel": "coursekeeper.ship.vessel",
    "nomoto_time_constant": "coursekeeper.ship.vessel",
    "turning_rate_gain": "coursekeeper.ship.vessel",
})
