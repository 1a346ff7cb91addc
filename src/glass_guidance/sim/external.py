"""Vehicles flown by another simulator (``Vehicle.external``): their flight functions by name.

A module that flies such a vehicle registers its function with :func:`register_flight`; the
run layer calls :func:`fly_external` and never names the simulator. A flight function takes
``(law, vehicle, start_position, t_final)`` (and, to continue a flight, the keywords
``initial_state`` = a previous record's ``final_state`` and ``t0``) and returns a record with
``evaluate(curve, tube=..., steady_window=...) -> (summary dict, timeseries DataFrame)``,
``t``, ``status``, ``final_state`` and a class method ``chain(records)``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

__all__ = ["register_flight", "fly_external", "fly_external_record", "chain_records",
           "FLIGHT_MODULES"]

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
    record = fly_external_record(law, vehicle, start_position, t_final)
    return record.evaluate(law.curve, tube=tube, steady_window=steady_window)


def fly_external_record(law: Any, vehicle: Any, start_position: Any, t_final: float, *,
                        initial_state: Any = None, t0: float = 0.0) -> Any:
    """Fly ``vehicle`` with ``law`` and return the simulator's flight record: from rest at
    ``start_position``, or continuing a previous record's ``final_state`` (``initial_state``)
    with times from ``t0`` [s]. The record has ``t``, ``final_state``, ``status`` and
    ``evaluate(curve, tube=..., steady_window=...)``; :func:`chain_records` joins records."""
    for mod in FLIGHT_MODULES:
        importlib.import_module(mod)
    if vehicle.name not in _FLIGHTS:
        raise ValueError(f"vehicle.model: no simulator flies {vehicle.name!r}")
    if initial_state is None and t0 == 0.0:
        return _FLIGHTS[vehicle.name](law, vehicle, start_position, t_final)
    return _FLIGHTS[vehicle.name](law, vehicle, start_position, t_final,
                                  initial_state=initial_state, t0=t0)


def chain_records(records: Any) -> Any:
    """One record of consecutive flights (each continued from the one before)."""
    return type(records[0]).chain(records)
