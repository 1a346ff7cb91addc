"""Simulation: integrate law + vehicle, locate tube events, batch runs."""

from glass_guidance.sim.layout import METRIC_NAMES
from glass_guidance.sim.result import RunTimeSeries, SimResult
from glass_guidance.sim.simulate import initial_states, simulate, simulate_packed

__all__ = ["simulate", "simulate_packed", "initial_states", "SimResult", "RunTimeSeries",
           "METRIC_NAMES"]
