"""glass-guidance: GLASS standoff-inspection guidance (library, simulators, reproduction).

The public names below are imported on first use (PEP 562), so ``import glass_guidance``
stays light; ``from glass_guidance import Glass`` loads only what ``Glass`` needs.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

# first: every compiled function of the package is cached per source tree (never stale)
from glass_guidance.core import jit_cache as _jit_cache  # noqa: F401  (installs the locator)

__version__ = "0.1.0"

#: public name -> the module that defines it
_EXPORTS = {
    "wrap_angle": "glass_guidance.core.angles",
    "saturate": "glass_guidance.core.angles",
    "Curve": "glass_guidance.geometry",
    "Circle": "glass_guidance.geometry",
    "Ellipse": "glass_guidance.geometry",
    "Lame": "glass_guidance.geometry",
    "GuidanceLaw": "glass_guidance.laws",
    "Glass": "glass_guidance.laws",
    "Arcsine": "glass_guidance.laws",
    "matched_arcsine_gain": "glass_guidance.laws",
    "Lyapunov": "glass_guidance.laws",
    "Nelson": "glass_guidance.laws",
    "L1Loiter": "glass_guidance.laws",
    "Npfg": "glass_guidance.laws",
    "check_law": "glass_guidance.analysis.law_check",
    "check_vehicle": "glass_guidance.analysis.vehicle_check",
    "Vehicle": "glass_guidance.vehicles",
    "Kinematic": "glass_guidance.vehicles",
    "CourseLoop": "glass_guidance.vehicles",
    "OS4": "glass_guidance.vehicles",
    "RotorPy": "glass_guidance.vehicles",
    "Guidance": "glass_guidance.online",
    "Setpoint": "glass_guidance.online",
    "simulate": "glass_guidance.sim",
    "SimResult": "glass_guidance.sim",
    "load_scenario": "glass_guidance.io.scenario",
    "run_scenario": "glass_guidance.run",
    "write_run": "glass_guidance.run",
    "evaluate_trajectory": "glass_guidance.analysis.trajectory",
    "TrajectoryMetrics": "glass_guidance.analysis.trajectory",
}

__all__ = [
    "wrap_angle", "saturate", "Curve", "Circle", "Ellipse", "Lame", "GuidanceLaw", "Glass",
    "Arcsine", "matched_arcsine_gain", "Lyapunov", "Nelson", "L1Loiter", "Npfg", "check_law",
    "Vehicle", "Kinematic", "CourseLoop", "OS4", "RotorPy", "Guidance", "Setpoint", "simulate",
    "SimResult", "load_scenario", "run_scenario", "write_run", "evaluate_trajectory",
    "TrajectoryMetrics", "check_vehicle",
]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'glass_guidance' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])


if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs
    from glass_guidance.analysis.law_check import check_law
    from glass_guidance.analysis.trajectory import TrajectoryMetrics, evaluate_trajectory
    from glass_guidance.analysis.vehicle_check import check_vehicle
    from glass_guidance.core.angles import saturate, wrap_angle
    from glass_guidance.geometry import Circle, Curve, Ellipse, Lame
    from glass_guidance.io.scenario import load_scenario
    from glass_guidance.laws import (
        Arcsine,
        Glass,
        GuidanceLaw,
        L1Loiter,
        Lyapunov,
        Nelson,
        Npfg,
        matched_arcsine_gain,
    )
    from glass_guidance.online import Guidance, Setpoint
    from glass_guidance.run import run_scenario, write_run
    from glass_guidance.sim import SimResult, simulate
    from glass_guidance.vehicles import OS4, CourseLoop, Kinematic, RotorPy, Vehicle
