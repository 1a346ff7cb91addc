"""Vehicle dynamics driven by a guidance command (no guidance inside)."""

from glass_guidance.vehicles.base import Vehicle
from glass_guidance.vehicles.os4 import OS4
from glass_guidance.vehicles.planar import CourseLoop, Kinematic

__all__ = ["Vehicle", "Kinematic", "CourseLoop", "OS4"]
