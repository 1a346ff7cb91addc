"""glass-guidance: GLASS standoff-inspection guidance (library, simulators, reproduction)."""

from glass_guidance.angles import saturate, wrap_angle
from glass_guidance.geometry import Circle, Curve, Ellipse, Lame
from glass_guidance.laws import Arcsine, Glass, GuidanceLaw, matched_arcsine_gain
from glass_guidance.sim import SimResult, simulate
from glass_guidance.vehicles import CourseLoop, Kinematic, Vehicle

__version__ = "0.1.0"

__all__ = [
    "wrap_angle", "saturate",
    "Curve", "Circle", "Ellipse", "Lame",
    "GuidanceLaw", "Glass", "Arcsine", "matched_arcsine_gain",
    "Vehicle", "Kinematic", "CourseLoop",
    "simulate", "SimResult",
]
