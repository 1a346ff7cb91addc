"""The compare file (TOML): which laws, on which vehicle, curve and starts, with which gains.

Shape (every section validated; unknown keys are errors; messages are one line naming the
field)::

    [curve]    as in scenario files (type = "circle", radius = 200, ...)
    [vehicle]  as in scenario files (model = "kinematic" | "course-loop" | "os4", ...)
    [laws]     names = ["glass", "arcsine", "lyapunov", "nelson", "l1", "npfg"]
               direction = "ccw" | "cw"
               [laws.params.<name>]  fixed parameters of a law (e.g. l1 damping); in "tuned"
               and "matched" modes the primary gain is set by the mode
    [gains]    mode = "matched" | "tuned"
               fixed = ["lyapunov", ...]: laws that keep the gains of [laws.params] (or their
                        published defaults, e.g. Frew's c = 2, ArduPilot's T = 17 s) in any mode
               matched: rate = ρ [1/s], or reference = "glass" with reference_gain = 0.02
                        (ρ = the reference law's near-orbit rate at the vehicle speed)
               tuned:   omega_max [rad/s] (default: the vehicle's turn-rate limit),
                        objective = "max" | "mean", t_final, tube (default: [run])
    [starts]   mode = "grid":   range_m = [...], bearing_deg = [...], heading_deg = [...]
               mode = "random": range_m = [lo, hi], bearing_deg = [lo, hi],
                                heading_deg = [lo, hi], n, seed
               heading_deg is the initial look angle λ0 = χ0 − γ0 [deg] (0: flying straight
               out, 180: straight at the centre); omit it to start every law on its own
               commanded course. showcase = index of the start drawn in the trajectory figure.
    [run]      t_final, tube, dt (optional), steady_window
    [wind]     optional: speed_m_s = [0, 5, 10], direction_deg = [0, 90] (the direction the
               wind blows toward, CCW from +x = East); every speed × direction is a wind case
               (speed 0 once). The vehicle drifts with it; GLASS knows it and corrects for it
               unless correction = false (planar vehicles: the heading through the air mass; a
               multirotor compensates in its own loop). Gains are chosen in calm air.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, ValidationError, field_validator, model_validator

from glass_guidance.compare.size import check_compare_size
from glass_guidance.core.angles import wrap_angle
from glass_guidance.io.scenario import (
    CURVE_SPECS,
    VEHICLE_SPECS,
    ScenarioError,
    Spec,
    _format_error,
    _pick,
    read_toml,
)
from glass_guidance.laws.registry import LAW_INFO

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass

__all__ = ["CompareSpec", "LawsSpec", "GainsSpec", "StartsSpec", "CompareRunSpec", "WindCasesSpec",
           "load_compare", "parse_compare"]

Pos = Annotated[float, Field(gt=0)]


def _known_law(n: str, what: str = "law") -> None:
    if n not in LAW_INFO:
        raise ValueError(f"unknown {what} {n!r} (expected one of {', '.join(LAW_INFO)})")


class LawsSpec(Spec):
    names: Annotated[list[str], Field(min_length=1)] = list(LAW_INFO)
    direction: Literal["ccw", "cw"] = "ccw"
    params: dict[str, dict[str, float]] = {}

    @field_validator("names")
    @classmethod
    def _names(cls, names: list[str]) -> list[str]:
        for n in names:
            _known_law(n)
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"law {dup[0]!r} listed twice (names must be unique)")
        return names

    @field_validator("params")
    @classmethod
    def _params(cls, params: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
        for n in params:
            _known_law(n)
        return params

    @property
    def sign(self) -> int:
        return 1 if self.direction == "ccw" else -1


class GainsSpec(Spec):
    mode: Literal["matched", "tuned"] = "matched"
    fixed: list[str] = []
    rate: Pos | None = None
    reference: str = "glass"
    reference_gain: float | None = None
    omega_max: Pos | None = None
    objective: Literal["max", "mean"] = "max"
    t_final: Pos | None = None
    tube: Pos | None = None
    dt: Pos = 0.01

    @field_validator("reference")
    @classmethod
    def _reference(cls, name: str) -> str:
        _known_law(name, "reference law")
        return name

    @field_validator("fixed")
    @classmethod
    def _fixed(cls, names: list[str]) -> list[str]:
        for n in names:
            _known_law(n)
        return names

    @model_validator(mode="after")
    def _check(self) -> GainsSpec:
        if self.mode == "matched" and self.rate is None and self.reference_gain is None:
            raise ValueError("rate: matched mode needs rate (1/s) or reference_gain")
        return self


class StartsSpec(Spec):
    mode: Literal["grid", "random"] = "grid"
    range_m: Annotated[list[Pos], Field(min_length=1)]
    bearing_deg: Annotated[list[float], Field(min_length=1)] = [-29.0]
    heading_deg: Annotated[list[float], Field(min_length=1)] | None = None
    n: Annotated[int, Field(gt=0, le=100000)] | None = None
    seed: Annotated[int, Field(ge=0)] = 0
    showcase: Annotated[int, Field(ge=0)] = 0

    @model_validator(mode="after")
    def _check(self) -> StartsSpec:
        if self.mode == "random":
            for name in ("range_m", "bearing_deg", "heading_deg"):
                v = getattr(self, name)
                if v is not None and (len(v) != 2 or v[0] > v[1]):
                    raise ValueError(f"{name}: random mode takes [low, high]")
            if self.n is None:
                raise ValueError("n: random mode needs the number of starts")
        elif self.n is not None:
            raise ValueError("n: only used in random mode")
        return self


class WindCasesSpec(Spec):
    """``[wind]`` of a compare file: wind speeds [m/s] × directions [deg, where the wind blows
    toward, CCW from East], and whether GLASS corrects for the known wind."""

    speed_m_s: Annotated[list[Annotated[float, Field(ge=0)]], Field(min_length=1)]
    direction_deg: Annotated[list[float], Field(min_length=1)] = [0.0]
    correction: bool = True

    def cases(self) -> list[tuple[float, float]]:
        """The wind cases ``(speed [m/s], direction [deg])``: speed × direction, a zero speed
        once (direction 0)."""
        out: list[tuple[float, float]] = []
        for v in self.speed_m_s:
            for a in ([0.0] if v == 0.0 else self.direction_deg):
                if (float(v), float(a)) not in out:
                    out.append((float(v), float(a)))
        return out

    @staticmethod
    def velocity(speed: float, direction_deg: float) -> tuple[float, float]:
        """Wind vector (w_x, w_y) [m/s] of one case (math frame)."""
        a = math.radians(direction_deg)
        return (speed * math.cos(a), speed * math.sin(a))


class CompareRunSpec(Spec):
    t_final: Pos = 150.0
    tube: Pos = 0.5
    dt: Pos | None = None
    steady_window: Pos = 20.0


@dataclass(frozen=True)
class CompareSpec:
    """A validated compare file."""

    curve: Spec
    vehicle: Spec
    laws: LawsSpec
    gains: GainsSpec
    starts: StartsSpec
    run: CompareRunSpec
    source: str = "<compare>"
    wind: WindCasesSpec | None = None

    def wind_cases(self) -> list[tuple[float, float]]:
        """Wind cases ``(speed [m/s], direction [deg])``; ``[(0, 0)]`` without ``[wind]``."""
        return [(0.0, 0.0)] if self.wind is None else self.wind.cases()

    def starts_table(self) -> dict[str, np.ndarray]:
        """Start states: ``x, y`` [m], ``range_m``, ``bearing_deg``, ``heading_deg`` (look
        angle; NaN = the law's commanded course), ``course`` [rad, NaN = commanded]."""
        st = self.starts
        curve = self.curve.build()  # type: ignore[attr-defined]
        cx, cy = curve.center
        if st.mode == "grid":
            heads = [math.nan] if st.heading_deg is None else st.heading_deg
            r, b, h = (a.ravel() for a in np.meshgrid(st.range_m, st.bearing_deg, heads,
                                                      indexing="ij"))
        else:
            rng = np.random.default_rng(st.seed)
            n = int(st.n)  # type: ignore[arg-type]
            r = rng.uniform(st.range_m[0], st.range_m[1], n)
            b = rng.uniform(st.bearing_deg[0], st.bearing_deg[1], n)
            h = (np.full(n, math.nan) if st.heading_deg is None
                 else rng.uniform(st.heading_deg[0], st.heading_deg[1], n))
        gam = np.radians(b)
        course = np.where(np.isnan(h), np.nan, gam + np.radians(h))
        with np.errstate(invalid="ignore"):  # NaN (the commanded course) stays NaN
            course = wrap_angle(course)
        return {"x": cx + r * np.cos(gam), "y": cy + r * np.sin(gam), "range_m": r,
                "bearing_deg": b, "heading_deg": h, "course": course}

    def to_dict(self) -> dict[str, Any]:
        """Resolved compare file (defaults filled in), TOML-ready."""
        out = {name: getattr(self, name).model_dump(exclude_none=True)
               for name in ("curve", "vehicle", "laws", "gains", "starts", "run")}
        if self.wind is not None:
            out["wind"] = self.wind.model_dump()
        return out


def _section_error(exc: ValidationError, source: str, section: str) -> str:
    """One line naming ``section.field``; our own checks name the bad value themselves, so
    the input (possibly the whole table) is not echoed for them."""
    err = exc.errors()[0]
    if err["type"] != "value_error":
        return _format_error(exc, source, set()).replace(f"{source}: ", f"{source}: {section}.",
                                                         1)
    msg = err["msg"].removeprefix("Value error, ")
    loc = ".".join(str(p) for p in err["loc"] if not isinstance(p, int))
    if not loc:  # a cross-field check: its message starts with "field: "
        return f"{source}: {section}.{msg}"
    return f"{source}: {section}.{loc}: {msg}"


_SECTIONS = {"laws": LawsSpec, "gains": GainsSpec, "starts": StartsSpec, "run": CompareRunSpec}


def parse_compare(data: dict[str, Any], source: str = "<compare>") -> CompareSpec:
    """Validate a compare file given as nested dicts.

    Raises
    ------
    ScenarioError
        (a ``ValueError``) with one line naming the offending field.
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: must be a TOML table")
    allowed = {"curve", "vehicle", "wind", *_SECTIONS}
    for key in data:
        if key not in allowed:
            raise ScenarioError(f"{source}: [{key}]: unknown section")
    for key in ("curve", "vehicle", "starts"):
        if key not in data:
            raise ScenarioError(f"{source}: [{key}]: missing section")
    parts: dict[str, Spec] = {}
    classes: dict[str, type[Spec]] = {
        "curve": _pick(data["curve"], "type", CURVE_SPECS, "curve", source),
        "vehicle": _pick(data["vehicle"], "model", VEHICLE_SPECS, "vehicle", source),
        **_SECTIONS,  # type: ignore[dict-item]
    }
    if "wind" in data:
        classes["wind"] = WindCasesSpec
    for name, cls in classes.items():
        table = data.get(name, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"{source}: [{name}] must be a table")
        try:
            parts[name] = cls.model_validate(table)
        except ValidationError as exc:
            raise ScenarioError(_section_error(exc, source, name)) from None
    spec = CompareSpec(source=source, **parts)  # type: ignore[arg-type]
    try:
        curve = spec.curve.build()  # type: ignore[attr-defined]
        vehicle = spec.vehicle.build()  # type: ignore[attr-defined]
    except ValueError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    if vehicle.external:
        raise ScenarioError(f"{source}: vehicle.model: {vehicle.name!r} is flown by an external "
                            "simulator, one run at a time (glass run); comparisons need a "
                            "vehicle of the compiled integrator")
    kind = curve.name
    for n in spec.laws.names:
        if kind not in LAW_INFO[n].curves:
            raise ScenarioError(f"{source}: laws.names: {n!r} does not support curve.type = "
                                f"{kind!r} (supported: {', '.join(LAW_INFO[n].curves)})")
    if spec.wind is not None:
        if "wind" not in {f.name for f in dataclasses.fields(vehicle)}:
            raise ScenarioError(f"{source}: wind: vehicle model {vehicle.name!r} has no wind "
                                "model")
        fast = max(spec.wind.speed_m_s)
        if fast >= vehicle.speed:
            raise ScenarioError(f"{source}: wind.speed_m_s: {fast:g} m/s must be below the "
                                f"vehicle's speed {vehicle.speed:g} m/s")
    n_cases = len(spec.wind_cases())  # every wind case flies every law from every start
    check_compare_size(spec.starts, len(spec.laws.names) * n_cases, source)  # before any start
    n_starts = len(spec.starts_table()["x"])
    if spec.starts.showcase >= n_starts:
        raise ScenarioError(f"{source}: starts.showcase: index {spec.starts.showcase} out of "
                            f"range (there are {n_starts} starts)")
    return spec


def load_compare(path: str | Path) -> CompareSpec:
    """Read and validate a compare file (TOML); ``ScenarioError`` (ValueError) on bad input."""
    path = Path(path)
    return parse_compare(read_toml(path), str(path))
