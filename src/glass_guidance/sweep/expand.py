"""Run expansion: run index -> (seed, field values) -> validated scenario.

Everything here is a pure function of the spec and the run index, so any subset of runs can be
computed anywhere (a chunk on this machine, a Dask task elsewhere) with identical results.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from glass_guidance.io.scenario import (
    CURVE_SPECS,
    LAW_SPECS,
    VEHICLE_SPECS,
    RunSpec,
    Scenario,
    ScenarioError,
    parse_scenario,
)
from glass_guidance.sweep.spec import EXTENSION_FIELDS, SweepError, SweepSpec
from glass_guidance.vehicles.base import Vehicle

__all__ = ["run_seeds", "run_inputs", "apply_overrides", "build_scenario", "apply_extensions",
           "validate_spec", "Extensions"]

_DISC = {"curve": ("type", CURVE_SPECS), "guidance": ("law", LAW_SPECS),
         "vehicle": ("model", VEHICLE_SPECS)}


def run_seeds(root: int, index: NDArray[np.int64]) -> NDArray[np.uint64]:
    """64-bit seed of each run: first word of ``SeedSequence(root).spawn(n)[index]``.

    ``SeedSequence(root, spawn_key=(i,))`` is exactly child ``i`` of ``spawn``, computed without
    spawning the other children, so a run's seed depends on ``(root, i)`` only.
    """
    out = np.empty(len(index), dtype=np.uint64)
    for j, i in enumerate(np.asarray(index, dtype=np.int64)):
        out[j] = np.random.SeedSequence(root, spawn_key=(int(i),)).generate_state(1, np.uint64)[0]
    return out


def run_inputs(spec: SweepSpec, index: NDArray[np.int64]
               ) -> tuple[list[dict[str, Any]], NDArray[np.uint64]]:
    """Field values and seeds of runs ``index`` (grid outermost, Monte Carlo draws innermost).

    Returns
    -------
    values : list of dict
        ``{field: value}`` per run (grid values, then draws in ``spec.mc_fields`` order).
    seeds : ndarray of uint64
        Each run's seed (it also seeds the run's measurement noise).
    """
    index = np.asarray(index, dtype=np.int64)
    g = index // spec.n_mc
    m = index % spec.n_mc
    seeds = run_seeds(spec.seed, m if spec.common_random_numbers else index)
    names = list(spec.grid)
    gidx = np.unravel_index(g, spec.grid_shape) if names else ()
    centre = tuple(spec.base.get("curve", {}).get("center", (0.0, 0.0)))
    values: list[dict[str, Any]] = []
    for j in range(index.size):
        row = {name: copy.deepcopy(spec.grid[name][int(gidx[k][j])])
               for k, name in enumerate(names)}
        if spec.mc_fields:
            rng = np.random.default_rng(int(seeds[j]))
            for name, dist in spec.mc_fields.items():
                row[name] = dist.draw(rng, centre)
        values.append(row)
    return values, seeds


def apply_overrides(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """A copy of the raw scenario ``base`` with dotted ``overrides`` applied.

    A new discriminator (``vehicle.model`` etc.) keeps only the keys its spec knows.
    """
    data = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for name, value in overrides.items():
        sec, key = name.split(".")
        table = data.setdefault(sec, {})
        if sec in _DISC and key == _DISC[sec][0] and table.get(key) != value:
            reg = _DISC[sec][1]
            if value in reg:
                known = set(reg[value].model_fields)
                table = {k: v for k, v in table.items() if k in known
                         or f"{sec}.{k}" in EXTENSION_FIELDS}
                data[sec] = table
        table[key] = value
    return data


@dataclasses.dataclass(frozen=True)
class Extensions:
    """Sweep-level inputs the scenario schema does not carry (see :mod:`~.spec`)."""

    wind: tuple[float, float] | None = None
    position_noise_std: float = 0.0


def _split_extensions(data: dict[str, Any]) -> tuple[dict[str, Any], Extensions]:
    wind = None
    noise = 0.0
    for name in EXTENSION_FIELDS:
        sec, key = name.split(".")
        table = data.get(sec)
        if not isinstance(table, dict) or key not in table:
            continue
        if sec in _DISC:
            disc, reg = _DISC[sec]
            cls = reg.get(table.get(disc))
            if cls is not None and key in cls.model_fields:
                continue  # the schema knows it: leave it to the scenario
        elif key in RunSpec.model_fields:
            continue
        data = {**data, sec: {k: v for k, v in table.items() if k != key}}
        v = table[key]
        if name == "vehicle.wind":
            arr = np.asarray(v, dtype=object)
            if arr.shape != (2,) or not all(isinstance(x, int | float) and not isinstance(x, bool)
                                            and math.isfinite(x) for x in arr):
                raise ScenarioError(f"vehicle.wind: must be two finite numbers [w_x, w_y] m/s "
                                    f"(got {v!r})")
            wind = (float(v[0]), float(v[1]))
        else:
            if (not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v)
                    or v < 0):
                raise ScenarioError(f"run.position_noise_std: must be a finite number >= 0 "
                                    f"(got {v!r})")
            noise = float(v)
    return data, Extensions(wind, noise)


def build_scenario(data: dict[str, Any], source: str) -> tuple[Scenario, Extensions]:
    """Validate raw scenario ``data`` (extension fields split off first)."""
    clean, ext = _split_extensions(data)
    return parse_scenario(clean, source), ext


def apply_extensions(vehicle: Vehicle, ext: Extensions) -> Vehicle:
    """The vehicle with the sweep's wind applied (error if the model has no wind)."""
    if ext.wind is None or ext.wind == (0.0, 0.0):
        return vehicle
    if "wind" not in {f.name for f in dataclasses.fields(vehicle)}:
        raise ScenarioError(f"vehicle.wind: not supported by vehicle model {vehicle.name!r}")
    return dataclasses.replace(vehicle, wind=ext.wind)


def _check(data: dict[str, Any], source: str) -> None:
    scn, ext = build_scenario(data, source)
    law, vehicle = scn.build()
    apply_extensions(vehicle, ext)


def validate_spec(spec: SweepSpec) -> None:
    """Check the base, every grid value and the first Monte Carlo draw before anything runs.

    Raises
    ------
    SweepError
        One line naming the field and the value that failed.
    """
    try:
        _check(spec.base, "base scenario")
    except ScenarioError as exc:
        raise SweepError(str(exc)) from None
    for name, values in spec.grid.items():
        for v in values:
            try:
                _check(apply_overrides(spec.base, {name: v}), f"grid.{name} = {v!r}")
            except ScenarioError as exc:
                raise SweepError(str(exc)) from None
    if spec.mc_fields:
        vals, _ = run_inputs(spec, np.array([0]))
        try:
            _check(apply_overrides(spec.base, vals[0]), "monte_carlo (run 0)")
        except ScenarioError as exc:
            raise SweepError(str(exc)) from None
