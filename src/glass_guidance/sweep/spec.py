"""Sweep files: a base scenario plus a ``[grid]`` and/or a seeded ``[monte_carlo]``.

A sweep file is TOML::

    name = "gain study"            # optional
    base = "table3_row1_outside_feedforward.toml"   # optional; relative to the sweep file
    seed = 7                       # optional root seed (or monte_carlo.seed), default 0

    [vehicle]                      # optional inline scenario sections: the base itself, or
    k_chi = 20.0                   # key-by-key overrides of the ``base`` file

    [grid]                         # cartesian product, first field outermost
    "guidance.k" = [0.01, 0.02, 0.04]
    "vehicle.k_chi" = { start = 10.0, stop = 50.0, num = 5 }    # also {start, stop, step}

    [monte_carlo]                  # n seeded draws per grid point
    n = 1000
    seed = 42
    "initial.position" = { dist = "annulus", r_min = 20.0, r_max = 600.0 }
    "initial.course_deg" = { dist = "uniform", low = -180.0, high = 180.0 }

Field names are dotted scenario fields (``section.key``): every field of the scenario schema,
which is generated from the plug-in declarations (e.g. ``vehicle.wind`` = [w_x, w_y] constant
wind [m/s] of the planar vehicles, ``run.position_noise_std`` = σ [m], white Gaussian noise on
the position the law sees, held over each integration step and drawn from the run's seed).

Distributions: ``uniform`` (low, high), ``loguniform`` (low > 0, high), ``normal`` (mean, std),
``choice`` (values), ``annulus`` (r_min, r_max, optional center; uniform in area; 2-D points).
``low``/``high``/``mean``/``std`` may be lists for vector fields (component-wise draws). An
annulus on ``initial.position`` of a 3-D vehicle (``os4``) keeps the base start's altitude z.
Each distribution's support is checked against the field's valid range before anything runs
(its endpoints, every choice value; a normal, being unbounded, only on unbounded fields).

Run ``i`` (0-based; grid point ``i // n_mc``, draw ``i % n_mc``) draws from
``SeedSequence(seed).spawn(n_runs)[i]`` (with ``common_random_numbers = true``, from child
``i % n_mc``, so every grid point sees the same starts), so results never depend on chunking.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from glass_guidance.io.limits import check_runs, step_count
from glass_guidance.io.scenario import (
    CURVE_SPECS,
    LAW_SPECS,
    VEHICLE_SPECS,
    InitialSpec,
    RunSpec,
    ScenarioError,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["SweepError", "SweepSpec", "Distribution", "read_sweep_dict", "SECTIONS"]

SECTIONS = ("curve", "guidance", "vehicle", "initial", "run")
_TOP_KEYS = {"name", "description", "base", "seed", "grid", "monte_carlo", *SECTIONS}
_MC_KEYS = {"n", "seed", "common_random_numbers"}
_DISTS = {
    "uniform": ({"low", "high"}, set()),
    "loguniform": ({"low", "high"}, set()),
    "normal": ({"mean", "std"}, set()),
    "choice": ({"values"}, set()),
    "annulus": ({"r_min", "r_max"}, {"center"}),
}


class SweepError(ScenarioError):
    """An invalid sweep file; the message is one line naming the offending field."""


def _is_int(v: Any) -> bool:
    return isinstance(v, int | np.integer) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return (isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)
            and math.isfinite(float(v)))


def _num_or_vec(name: str, v: Any) -> np.ndarray:
    arr = np.asarray(v, dtype=object)
    flat = [v] if arr.ndim == 0 else list(arr.ravel())
    if arr.ndim > 1 or not flat or not all(_is_num(x) for x in flat):
        raise SweepError(f"{name}: must be a finite number or a list of finite numbers")
    return np.asarray(v, dtype=float)


@dataclass(frozen=True)
class Distribution:
    """One Monte Carlo distribution; :meth:`draw` takes the run's own generator."""

    kind: str
    params: dict[str, Any]

    @classmethod
    def parse(cls, name: str, table: Any) -> Distribution:
        """Validate ``{dist = ..., ...}`` for field ``name`` (error names ``name``)."""
        if not isinstance(table, dict) or "dist" not in table:
            raise SweepError(f"{name}: must be a table with 'dist' (one of "
                             f"{', '.join(sorted(_DISTS))})")
        kind = table["dist"]
        if not isinstance(kind, str) or kind not in _DISTS:
            raise SweepError(f"{name}.dist: unknown distribution {kind!r} (expected one of "
                             f"{', '.join(sorted(_DISTS))})")
        need, opt = _DISTS[kind]
        keys = set(table) - {"dist"}
        if keys - need - opt:
            raise SweepError(f"{name}.{sorted(keys - need - opt)[0]}: unknown field")
        if need - keys:
            raise SweepError(f"{name}.{sorted(need - keys)[0]}: missing required field")
        p = {k: table[k] for k in keys}
        if kind in ("uniform", "loguniform"):
            lo, hi = _num_or_vec(f"{name}.low", p["low"]), _num_or_vec(f"{name}.high", p["high"])
            if lo.shape != hi.shape or np.any(hi < lo):
                raise SweepError(f"{name}: empty range (need low <= high, same shape)")
            if kind == "loguniform" and np.any(lo <= 0):
                raise SweepError(f"{name}.low: must be > 0 for a loguniform distribution")
        elif kind == "normal":
            mu, sd = _num_or_vec(f"{name}.mean", p["mean"]), _num_or_vec(f"{name}.std", p["std"])
            if np.any(sd < 0) or (sd.shape and mu.shape and sd.shape != mu.shape):
                raise SweepError(f"{name}.std: must be >= 0 (and match mean's shape)")
        elif kind == "choice":
            if not isinstance(p["values"], list) or not p["values"]:
                raise SweepError(f"{name}.values: empty range (need a non-empty list)")
        else:  # annulus
            r0, r1 = p["r_min"], p["r_max"]
            if not (_is_num(r0) and _is_num(r1)) or r0 < 0 or r1 < r0:
                raise SweepError(f"{name}: empty range (need 0 <= r_min <= r_max)")
            if "center" in p:
                c = _num_or_vec(f"{name}.center", p["center"])
                if c.shape != (2,):
                    raise SweepError(f"{name}.center: must be two numbers [x, y]")
        return cls(kind, p)

    def draw(self, rng: np.random.Generator, center: tuple[float, float] = (0.0, 0.0)) -> Any:
        """One value (float or list of floats) from ``rng``; ``center`` for ``annulus``."""
        p = self.params
        if self.kind == "uniform":
            if not isinstance(p["low"], list) and not isinstance(p["high"], list):
                return float(p["low"]) + (float(p["high"]) - float(p["low"])) * rng.random()
            lo, hi = np.asarray(p["low"], float), np.asarray(p["high"], float)
            return _plain(rng.uniform(lo, hi))
        if self.kind == "loguniform":
            lo, hi = np.log(np.asarray(p["low"], float)), np.log(np.asarray(p["high"], float))
            return _plain(np.exp(rng.uniform(lo, hi)))
        if self.kind == "normal":
            mu, sd = np.asarray(p["mean"], float), np.asarray(p["std"], float)
            return _plain(mu + sd * rng.standard_normal(np.broadcast_shapes(mu.shape, sd.shape)))
        if self.kind == "choice":
            return copy.deepcopy(p["values"][int(rng.integers(len(p["values"])))])
        r0, r1 = float(p["r_min"]), float(p["r_max"])
        cx, cy = p.get("center", center)
        u, v = rng.random(2)
        th = math.pi * (2.0 * v - 1.0)
        r = math.sqrt(r0 * r0 + u * (r1 * r1 - r0 * r0))
        return [float(cx) + r * math.cos(th), float(cy) + r * math.sin(th)]


def _plain(a: np.ndarray) -> Any:
    return float(a) if np.ndim(a) == 0 else [float(x) for x in np.ravel(a)]


def _grid_values(name: str, v: Any) -> list[Any]:
    if isinstance(v, list):
        if not v:
            raise SweepError(f"grid.{name}: empty range (no values)")
        return list(v)
    if not isinstance(v, dict):
        raise SweepError(f"grid.{name}: must be a list of values or a table "
                         "{start, stop, num} / {start, stop, step}")
    keys = set(v)
    if keys == {"values"}:
        return _grid_values(name, v["values"])
    for k in ("start", "stop"):
        if k not in v:
            raise SweepError(f"grid.{name}.{k}: missing required field")
        if not _is_num(v[k]):
            raise SweepError(f"grid.{name}.{k}: must be a finite number")
    extra = keys - {"start", "stop", "num", "step", "log"}
    if extra:
        raise SweepError(f"grid.{name}.{sorted(extra)[0]}: unknown field")
    a, b = float(v["start"]), float(v["stop"])
    if ("num" in v) == ("step" in v):
        raise SweepError(f"grid.{name}: give exactly one of 'num' or 'step'")
    if "num" in v:
        n = v["num"]
        if not _is_int(n):
            raise SweepError(f"grid.{name}.num: must be an integer")
        if n < 0:
            raise SweepError(f"grid.{name}.num: must not be negative (got {n})")
        if n == 0:
            raise SweepError(f"grid.{name}: empty range (num = 0)")
        check_runs(n, f"grid.{name}", "points", error=SweepError)
        if v.get("log", False):
            if a <= 0 or b <= 0:
                raise SweepError(f"grid.{name}: log spacing needs start, stop > 0")
            vals = np.geomspace(a, b, int(n))
        else:
            vals = np.linspace(a, b, int(n))
    else:
        step = v["step"]
        if not _is_num(step) or step == 0:
            raise SweepError(f"grid.{name}.step: must be a finite non-zero number")
        count = step_count(a, b, float(step))
        if count <= 0:
            raise SweepError(f"grid.{name}: empty range (start {a} to stop {b} by step {step})")
        check_runs(count, f"grid.{name}", "points", error=SweepError)  # before np.arange
        vals = a + float(step) * np.arange(count)
    return [float(x) for x in vals]


def _known_keys(section: str, base: dict[str, Any], varied: set[str]) -> set[str]:
    """Field names valid in ``section`` (all registered specs if the discriminator varies)."""
    fixed: dict[str, list[type[Any]]] = {"initial": [InitialSpec], "run": [RunSpec]}
    if section in fixed:
        classes = fixed[section]
    else:
        reg, disc = {"curve": (CURVE_SPECS, "type"), "guidance": (LAW_SPECS, "law"),
                     "vehicle": (VEHICLE_SPECS, "model")}[section]
        chosen = base.get(section, {}).get(disc)
        if f"{section}.{disc}" in varied or chosen not in reg:
            classes = list(reg.values())  # type: ignore[attr-defined]
        else:
            classes = [reg[chosen]]
    keys: set[str] = set()
    for cls in classes:
        keys |= set(cls.model_fields)
    return keys


def _check_field(where: str, name: str, base: dict[str, Any], varied: set[str]) -> None:
    parts = name.split(".")
    if len(parts) != 2 or parts[0] not in SECTIONS:
        raise SweepError(f"{where}.{name}: unknown field (expected 'section.key' with section "
                         f"one of {', '.join(SECTIONS)})")
    if parts[1] not in _known_keys(parts[0], base, varied):
        raise SweepError(f"{where}.{name}: unknown field")


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for sec, table in over.items():
        if not isinstance(table, dict):
            raise SweepError(f"[{sec}]: must be a table")
        if sec in out and isinstance(out[sec], dict):
            # a new discriminator replaces the whole section
            disc = {"curve": "type", "guidance": "law", "vehicle": "model"}.get(sec)
            if disc and disc in table and table[disc] != out[sec].get(disc):
                out[sec] = dict(table)
            else:
                out[sec] = {**out[sec], **table}
        else:
            out[sec] = dict(table)
    return out


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: base scenario (raw, resolved), grid axes and Monte Carlo fields.

    Attributes
    ----------
    base : dict
        Base scenario as nested dicts (may hold the extension fields).
    grid : dict
        ``{field: [values]}``, cartesian product, first field outermost.
    mc_n : int
        Monte Carlo draws per grid point (0: no Monte Carlo).
    mc_fields : dict
        ``{field: Distribution}``, drawn in this order from each run's generator.
    seed : int
        Root seed of ``SeedSequence``.
    """

    base: dict[str, Any]
    grid: dict[str, list[Any]] = field(default_factory=dict)
    mc_n: int = 0
    mc_fields: dict[str, Distribution] = field(default_factory=dict)
    seed: int = 0
    common_random_numbers: bool = False
    name: str = "sweep"
    source: str = "<sweep>"

    @property
    def grid_shape(self) -> tuple[int, ...]:
        """Number of values of each grid field."""
        return tuple(len(v) for v in self.grid.values())

    @property
    def n_grid(self) -> int:
        """Number of grid points (1 without a grid)."""
        return int(np.prod(self.grid_shape)) if self.grid else 1

    @property
    def n_mc(self) -> int:
        """Draws per grid point (1 without Monte Carlo)."""
        return max(self.mc_n, 1)

    @property
    def n_runs(self) -> int:
        """Total number of runs."""
        return self.n_grid * self.n_mc

    @property
    def fields(self) -> list[str]:
        """Every varied field, grid first."""
        return list(self.grid) + [f for f in self.mc_fields if f not in self.grid]

    def to_dict(self) -> dict[str, Any]:
        """Canonical, JSON-ready description (what the resume manifest stores)."""
        return {"name": self.name, "base": self.base, "grid": self.grid,
                "monte_carlo": {"n": self.mc_n, "seed": self.seed,
                                "common_random_numbers": self.common_random_numbers,
                                "fields": {k: {"dist": d.kind, **d.params}
                                           for k, d in self.mc_fields.items()}}}

    def digest(self) -> str:
        """SHA-256 of :meth:`to_dict` (identifies a sweep's results on disk)."""
        text = json.dumps(self.to_dict(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()


def read_sweep_dict(data: dict[str, Any], source: str = "<sweep>",
                    base_dir: str | Path | None = None) -> SweepSpec:
    """Check the structure of a sweep given as nested dicts (parsed TOML) and build its spec.

    The scenario-level checks (every grid value, every distribution's support) are
    :func:`glass_guidance.sweep.expand.validate_spec`'s; :func:`glass_guidance.sweep.parse_sweep`
    runs both.

    Raises
    ------
    SweepError
        One line naming the offending field.
    """

    def fail(msg: str) -> SweepError:
        return SweepError(f"{source}: {msg}")

    try:
        extra = set(data) - _TOP_KEYS
        if extra:
            raise SweepError(f"{sorted(extra)[0]}: unknown field")
        base: dict[str, Any] = {}
        if "base" in data:
            b = data["base"]
            if isinstance(b, str):
                path = Path(b)
                if not path.is_absolute() and base_dir is not None:
                    path = Path(base_dir) / path
                try:
                    base = tomllib.loads(path.read_text("utf-8"))
                except FileNotFoundError:
                    raise SweepError(f"base: file not found: {path}") from None
                except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
                    raise SweepError(f"base: cannot read {path} ({exc})") from None
            elif isinstance(b, dict):
                base = copy.deepcopy(b)
            else:
                raise SweepError("base: must be a file path or a table")
        base = _merge(base, {k: data[k] for k in SECTIONS if k in data})
        name = data.get("name", Path(source).stem if source != "<sweep>" else "sweep")
        if not isinstance(name, str):
            raise SweepError("name: must be a string")

        grid_raw = data.get("grid", {})
        if not isinstance(grid_raw, dict):
            raise SweepError("[grid]: must be a table")
        mc_raw = data.get("monte_carlo", None)
        if mc_raw is not None and not isinstance(mc_raw, dict):
            raise SweepError("[monte_carlo]: must be a table")
        mc_raw = mc_raw or {}
        mc_field_names = [k for k in mc_raw if k not in _MC_KEYS]
        varied = set(grid_raw) | set(mc_field_names)
        grid: dict[str, list[Any]] = {}
        for fname, v in grid_raw.items():
            _check_field("grid", fname, base, varied)
            grid[fname] = _grid_values(fname, v)

        seeds = []
        for where, table in (("seed", data), ("monte_carlo.seed", mc_raw)):
            if "seed" in table:
                s = table["seed"]
                if not _is_int(s) or s < 0:
                    raise SweepError(f"{where}: must be a non-negative integer (got {s!r})")
                seeds.append(int(s))
        if len(seeds) == 2 and seeds[0] != seeds[1]:
            raise SweepError("seed: given both at top level and in [monte_carlo], differently")
        seed = seeds[0] if seeds else 0

        mc_n = 0
        mc_fields: dict[str, Distribution] = {}
        crn = False
        if "monte_carlo" in data:
            if "n" not in mc_raw:
                raise SweepError("monte_carlo.n: missing required field")
            n = mc_raw["n"]
            if not _is_int(n):
                raise SweepError(f"monte_carlo.n: must be an integer (got {n!r})")
            if n < 0:
                raise SweepError(f"monte_carlo.n: must not be negative (got {n})")
            if n == 0:
                raise SweepError("monte_carlo.n: empty range (n = 0)")
            mc_n = int(n)
            crn = mc_raw.get("common_random_numbers", False)
            if not isinstance(crn, bool):
                raise SweepError("monte_carlo.common_random_numbers: must be true or false")
            for fname in mc_field_names:
                _check_field("monte_carlo", fname, base, varied)
                if fname in grid:
                    raise SweepError(f"monte_carlo.{fname}: also a grid field")
                mc_fields[fname] = Distribution.parse(f"monte_carlo.{fname}", mc_raw[fname])
        n_grid = math.prod(len(v) for v in grid.values())
        check_runs(n_grid * max(mc_n, 1), "sweep", "runs", error=SweepError,
                   detail=" x ".join([*(f"grid.{k} {len(v)}" for k, v in grid.items()),
                                      *([f"monte_carlo.n {mc_n}"] if mc_n else [])]))
        if not grid and not mc_n:
            raise SweepError("nothing to sweep: add a [grid] or a [monte_carlo] table")
        spec = SweepSpec(base=base, grid=grid, mc_n=mc_n, mc_fields=mc_fields, seed=seed,
                         common_random_numbers=crn, name=name, source=source)
    except SweepError as exc:
        if str(exc).startswith(f"{source}: "):
            raise
        raise fail(str(exc)) from None
    except ScenarioError as exc:
        raise fail(str(exc)) from None
    return spec
