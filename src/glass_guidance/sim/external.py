"""Vehicles flown by another simulator (``Vehicle.external``): their flight functions by name.

A module that flies such a vehicle registers its function with :func:`register_flight`; the
run layer calls :func:`fly_external` and never names the simulator. A flight function takes
``(law, vehicle, start_position, t_final)`` and returns a record with
``evaluate(curve, tube=..., steady_window=...) -> (summary dict, timeseries DataFrame)``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

__all__ = ["register_flight", "fly_external", "FLIGHT_MODULES"]

#: modules that register flights (imported on first use)
FLIGHT_MODULES = ("glass_guidance.sim.rotorpy_flight",)

_FLIGHTS: dict[str, Callable[..., Any]] = {}


def register_flight(model: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Decorator: the function that flies vehicle model ``model``."""

    def deco(fn: Callable[..., Any]) -> Callable[..., Any]:
        _FLIGHTS[model] = fn
        return fn

    return deco


def fly_external(law: Any, vehicle: Any, start_position: Any, t_final: float, *, tube: float,
                 steady_window: float) -> tuple[dict[str, Any], Any]:
    """Fly ``vehicle`` (an ``external`` vehicle) with ``law`` and evaluate the flight.

    Returns
    -------
    summary : dict
        The summary metrics of :func:`glass_guidance.analysis.trajectory.evaluate_trajectory`
        on the flown trajectory plus the simulator's own figures.
    timeseries : pandas.DataFrame
        One row per sample (``t, x, y, z, e, ...``; SI units, math frame).
    """
    for mod in FLIGHT_MODULES:
        importlib.import_module(mod)
    if vehicle.name not in _FLIGHTS:
        raise ValueError(f"vehicle.model: no simulator flies {vehicle.name!r}")
    record = _FLIGHTS[vehicle.name](law, vehicle, start_position, t_final)
    return record.evaluate(law.curve, tube=tube, steady_window=steady_window)
