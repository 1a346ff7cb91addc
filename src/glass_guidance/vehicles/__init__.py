"""Vehicle dynamics driven by a guidance command (no guidance inside).

Each vehicle is one module whose class registers itself (``@VEHICLES.register``); a new
vehicle is one new module plus its name in :data:`VEHICLE_MODULES`.
"""

import importlib

from glass_guidance.vehicles.base import VEHICLES, AuxMetric, Vehicle

#: the vehicle modules; importing one registers its vehicles (registry order = this order)
VEHICLE_MODULES = ("planar", "os4", "rotorpy_vehicle")
for _module in VEHICLE_MODULES:
    importlib.import_module(f"{__name__}.{_module}")

from glass_guidance.vehicles.os4 import OS4  # noqa: E402
from glass_guidance.vehicles.planar import CourseLoop, Kinematic  # noqa: E402
from glass_guidance.vehicles.rotorpy_vehicle import RotorPy  # noqa: E402

__all__ = ["VEHICLES", "VEHICLE_MODULES", "AuxMetric", "Vehicle", "Kinematic", "CourseLoop",
           "OS4", "RotorPy"]
