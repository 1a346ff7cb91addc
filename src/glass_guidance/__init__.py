"""glass-guidance: GLASS standoff-inspection guidance (library, simulators, reproduction)."""

# first: every compiled function of the package is cached per source tree (never stale)
from glass_guidance.core import jit_cache as _jit_cache  # noqa: F401  (installs the locator)

# isort: split
from glass_guidance.analysis.law_check import check_law
from glass_guidance.analysis.trajectory import TrajectoryMetrics, evaluate_trajectory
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

__version__ = "0.1.0"

__all__ = [
    "wrap_angle", "saturate",
    "Curve", "Circle", "Ellipse", "Lame",
    "GuidanceLaw", "Glass", "Arcsine", "matched_arcsine_gain", "Lyapunov", "Nelson", "L1Loiter",
    "Npfg", "check_law",
    "Vehicle", "Kinematic", "CourseLoop", "OS4", "RotorPy",
    "Guidance", "Setpoint",
    "simulate", "SimResult", "load_scenario", "run_scenario", "write_run",
    "evaluate_trajectory", "TrajectoryMetrics",
]
