"""Run expansion: run index -> (seed, field values) -> validated scenario.

Everything here is a pure function of the spec and the run index, so any subset of runs can be
computed anywhere (a chunk on this machine, a Dask task elsewhere) with identical results.
"""

from __future__ import annotations

import copy
import re
from typing import Any

import numpy as np
from numpy.typing import NDArray

from glass_guidance.io.scenario import (
    CURVE_SPECS,
    LAW_SPECS,
    VEHICLE_SPECS,
    Scenario,
    ScenarioError,
    parse_scenario,
)
from glass_guidance.sweep.spec import Distribution, SweepError, SweepSpec

__all__ = ["run_seeds", "run_inputs", "apply_overrides", "build_scenario", "validate_spec",
           "check_compiled"]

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
    centre = _centre(spec)
    values: list[dict[str, Any]] = []
    for j in range(index.size):
        row = {name: copy.deepcopy(spec.grid[name][int(gidx[k][j])])
               for k, name in enumerate(names)}
        if spec.mc_fields:
            rng = np.random.default_rng(int(seeds[j]))
            for name, dist in spec.mc_fields.items():
                row[name] = _fit(spec, name, dist, dist.draw(rng, centre))
        values.append(row)
    return values, seeds


def _centre(spec: SweepSpec) -> tuple[float, float]:
    return tuple(spec.base.get("curve", {}).get("center", (0.0, 0.0)))  # type: ignore[return-value]


def _fit(spec: SweepSpec, name: str, dist: Distribution, value: Any) -> Any:
    """An annulus draw of a 3-D start ([x, y, z] vehicles) keeps the base's altitude z."""
    if dist.kind == "annulus" and name == "initial.position":
        pos = spec.base.get("initial", {}).get("position")
        if isinstance(pos, list) and len(pos) == 3:
            return [*value, pos[2]]
    return value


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
                table = {k: v for k, v in table.items() if k in known}
                data[sec] = table
        table[key] = value
    return data


def build_scenario(data: dict[str, Any], source: str) -> Scenario:
    """Validate raw scenario ``data`` (one run's: no legs, track or wind estimate)."""
    scn = parse_scenario(data, source)
    scn.check_fixed("a sweep")
    return scn


def _check(data: dict[str, Any], source: str) -> None:
    _, vehicle = build_scenario(data, source).build()
    check_compiled(vehicle, source)


def check_compiled(vehicle: Any, source: str) -> None:
    """Reject a vehicle flown by another simulator: batches need the compiled integrator."""
    if vehicle.external:
        raise ScenarioError(f"{source}: vehicle.model: {vehicle.name!r} is flown by an external "
                            "simulator, one run at a time (glass run); sweeps and comparisons "
                            "need a vehicle of the compiled integrator")


#: a normal's support is probed this many standard deviations out (a draw beyond has
#: probability below 1e-23): a field whose valid range ends closer than that is refused
_SIGMAS = 10.0


def _support_probes(spec: SweepSpec, name: str, dist: Distribution
                    ) -> list[tuple[str, Any, bool]]:
    """Values at the edges of ``dist``'s support: ``(label, value, is_unbounded_tail)``."""
    p = dist.params

    def fit(v: Any) -> Any:
        return _fit(spec, name, dist, v)

    if dist.kind in ("uniform", "loguniform"):
        return [(f"low = {p['low']!r}", fit(copy.deepcopy(p["low"])), False),
                (f"high = {p['high']!r}", fit(copy.deepcopy(p["high"])), False)]
    if dist.kind == "choice":
        return [(f"value {v!r}", fit(copy.deepcopy(v)), False) for v in p["values"]]
    if dist.kind == "annulus":
        cx, cy = (float(c) for c in p.get("center", _centre(spec)))
        radii = [float(r) for r in (p["r_min"], p["r_max"]) if float(r) > 0]
        out = []
        for r in radii:
            for ux, uy in ((1, 0), (0, 1), (-1, 0), (0, -1)):
                out.append((f"point at radius {r:g}", fit([cx + r * ux, cy + r * uy]), False))
        return out
    # normal: the mean, then each component far out in both tails (where std > 0)
    mu, sd = np.asarray(p["mean"], float), np.asarray(p["std"], float)
    shape = np.broadcast_shapes(mu.shape, sd.shape)
    mu, sd = np.broadcast_to(mu, shape), np.broadcast_to(sd, shape)
    out = [(f"mean = {p['mean']!r}", fit(_plain(mu)), False)]
    for k in np.ndindex(shape):
        if sd[k] > 0:
            for sign in (-1.0, 1.0):
                v = mu.copy()
                v[k] = mu[k] + sign * _SIGMAS * sd[k]
                out.append(("tail", fit(_plain(v)), True))
    return out


def _plain(a: NDArray) -> Any:
    return float(a) if np.ndim(a) == 0 else [float(x) for x in np.ravel(a)]


def _check_support(spec: SweepSpec, name: str, dist: Distribution) -> None:
    where = f"monte_carlo.{name}"
    for label, value, tail in _support_probes(spec, name, dist):
        src = f"{where} ({dist.kind} {label})"
        try:
            _check(apply_overrides(spec.base, {name: value}), src)
        except ScenarioError as exc:
            msg = str(exc).splitlines()[0]
            if tail:
                why = re.sub(r" \(got .*\)$", "", msg.removeprefix(f"{src}: "))
                raise SweepError(f"{where}: a normal distribution reaches beyond this field's "
                                 f"valid range within {_SIGMAS:g} standard deviations ({why}); "
                                 "use uniform, loguniform or choice with bounds inside it, or "
                                 "a smaller std") from None
            raise SweepError(msg if msg.startswith(src) else f"{src}: {msg}") from None


def validate_spec(spec: SweepSpec) -> None:
    """Check the base, every grid value, every distribution's support and the first Monte
    Carlo draw before anything runs.

    A support is checked at its edges, one field at a time on the base: uniform/loguniform
    ``low`` and ``high``, every ``choice`` value, annulus points at ``r_min`` and ``r_max``,
    and a normal's mean and far tails (a normal on a field with a bound is rejected).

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
    for name, dist in spec.mc_fields.items():
        _check_support(spec, name, dist)
    if spec.mc_fields:
        vals, _ = run_inputs(spec, np.array([0]))
        try:
            _check(apply_overrides(spec.base, vals[0]), "monte_carlo (run 0)")
        except ScenarioError as exc:
            raise SweepError(str(exc)) from None
