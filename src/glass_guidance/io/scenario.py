"""Scenario files (TOML): validated schema, builder, and the run that the CLI and API share.

Shape (every section is validated; unknown keys are errors)::

    [curve]     type = "circle" | "ellipse" | "lame"; radius | a, b | a, b, n; center = [x, y];
                rotation_deg = 0
    [guidance]  law = "glass" | "arcsine" | ...; k; direction = "ccw" | "cw"
    [vehicle]   model = "kinematic" | "course-loop" | ...; speed; k_chi, omega_max, tau_filter,
                feedforward (course-loop)
    [initial]   position = [x, y]; course_deg (optional, default: the law's commanded course)
    [run]       t_final = 80.0; tube = 0.05; dt (optional); record_dt = 0.05; steady_window = 20.0
    [wind]      velocity = [w_x, w_y] (optional): a known steady wind [m/s]

``[wind] velocity`` drifts the vehicle and is known to the law (GLASS corrects for it unless
``[guidance] wind_correction = false``); ``[vehicle] wind`` stays a drift the law does not know
(given with ``[wind]``, the vehicle drifts with their sum). ``[curve] velocity = [v_x, v_y]``
moves the curve's centre at a constant velocity: the run is flown in the frame moving with the
centre, where it is a wind −v_c on the vehicle (and on the law), so positions in the results
are relative to that frame (which coincides with the world frame at t = 0).

The ``[curve]``, ``[guidance]`` and ``[vehicle]`` sections are generated from the registered
plug-in dataclasses (:func:`spec_for`): a new law or vehicle needs no code here.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError, create_model

from glass_guidance.core.limits import MAX_LENGTH
from glass_guidance.core.plugin import ParamField, Registry, param_fields
from glass_guidance.geometry import CURVES, Curve
from glass_guidance.geometry.kernels import CENTRE_FRACTION
from glass_guidance.io.mission import (
    LEG_SECTIONS,
    CentreTrack,
    LegSpec,
    WindSpec,
    check_track_centre,
    load_track,
)
from glass_guidance.io.spec_base import NonNeg, Point2, Pos, ScenarioError, Spec, read_toml
from glass_guidance.laws import LAWS, GuidanceLaw
from glass_guidance.sim.simulate import MAX_STEPS
from glass_guidance.vehicles import VEHICLES, Vehicle

__all__ = [
    "ScenarioError", "Scenario", "load_scenario", "parse_scenario", "spec_for", "CURVE_SPECS",
    "LAW_SPECS", "VEHICLE_SPECS", "Spec", "PluginSpec", "CurveSpec", "LawSpec", "VehicleSpec",
    "read_toml",
]


# ----------------------------------------------------------------------------- plug-in sections
class PluginSpec(Spec):
    """Base of the sections generated from a plug-in dataclass (see :func:`spec_for`)."""

    #: the plug-in class the section builds
    plugin_cls: ClassVar[Any] = object
    #: name of the discriminator field (``type``, ``law``, ``model``)
    tag: ClassVar[str] = ""

    def plugin_kwargs(self) -> dict[str, Any]:
        """The section's values as keyword arguments of the plug-in class (units converted)."""
        out: dict[str, Any] = {}
        for pf in param_fields(self.plugin_cls):
            if not pf.info.scenario:
                continue
            if pf.info.scenario_deg:
                out[pf.name] = math.radians(getattr(self, f"{pf.name}_deg"))
                continue
            v = getattr(self, pf.name)
            out[pf.name] = tuple(v) if isinstance(v, list) else v
        return out


class CurveSpec(PluginSpec):
    """``[curve]``: one registered curve type and its parameters, and the optional motion of
    its centre: a constant velocity [m/s] (``velocity = [v_x, v_y]``) or a piecewise-linear
    track (``track = "file.csv"``, see :mod:`glass_guidance.io.mission`)."""

    velocity: Point2 | None = None
    track: str | None = None

    def build(self) -> Curve:
        """The curve."""
        return self.plugin_cls(**self.plugin_kwargs())  # type: ignore[no-any-return]


class LawSpec(PluginSpec):
    """``[guidance]``: one registered law, its parameters and the orbit direction."""

    direction: Literal["ccw", "cw"] = "ccw"

    @property
    def sign(self) -> int:
        """Orbit direction s: +1 CCW, −1 CW."""
        return 1 if self.direction == "ccw" else -1

    def build(self, curve: Curve) -> GuidanceLaw:
        """The law on ``curve``."""
        return self.plugin_cls(curve=curve, direction=self.sign,  # type: ignore[no-any-return]
                               **self.plugin_kwargs())


class VehicleSpec(PluginSpec):
    """``[vehicle]``: one registered vehicle model and its parameters."""

    @property
    def position_dim(self) -> int:
        """Dimension of ``[initial] position`` this vehicle takes (2 or 3)."""
        return int(self.plugin_cls.position_dim)  # type: ignore[attr-defined]

    def build(self) -> Vehicle:
        """The vehicle."""
        return self.plugin_cls(**self.plugin_kwargs())  # type: ignore[no-any-return]


def _nonzero(v: float | None) -> float | None:
    if v is not None and v == 0.0:
        raise ValueError("must be non-zero")
    return v


def _bounds(info: Any) -> dict[str, float]:
    return {k: getattr(info, k) for k in ("gt", "ge", "lt", "le") if getattr(info, k) is not None}


def _annotation(pf: ParamField) -> tuple[Any, Any]:
    """Pydantic annotation and default of one declared parameter."""
    info = pf.info
    args = typing.get_args(pf.type)
    optional = type(None) in args
    base = next((a for a in args if a is not type(None)), pf.type) if args else pf.type
    default: Any = pf.default
    if info.choices is not None:
        ann: Any = Literal[info.choices]  # type: ignore[valid-type]
    elif base is bool:
        ann = bool
    elif base is str:
        ann = str
    elif info.length is not None:
        item = Annotated[float, Field(**_bounds(info))]  # type: ignore[call-overload]
        ann = Annotated[list[item], Field(min_length=info.length,  # type: ignore[valid-type]
                                          max_length=info.length)]
        default = list(default)
    else:
        ann = Annotated[float, Field(**_bounds(info))]  # type: ignore[call-overload]
        if info.nonzero:
            ann = Annotated[ann, AfterValidator(_nonzero)]
        if info.scenario_deg:
            default = math.degrees(default)
    if optional:
        ann = ann | None
    return ann, (... if info.required else default)


_SPEC_CACHE: dict[type, type[PluginSpec]] = {}


def spec_for(cls: type, base: type[PluginSpec], tag: str) -> type[PluginSpec]:
    """The scenario section of plug-in class ``cls``, generated from its declared parameters.

    Every :func:`~glass_guidance.core.plugin.param` field with ``scenario=True`` becomes a
    field with the same name, default and bounds (angles declared ``scenario_deg`` as
    ``<name>_deg`` in degrees); ``tag`` (``type``/``law``/``model``) takes the class's name.
    """
    if cls in _SPEC_CACHE:
        return _SPEC_CACHE[cls]
    fields: dict[str, Any] = {tag: (Literal[cls.name], ...)}  # type: ignore[attr-defined]
    for pf in param_fields(cls):
        if pf.info.scenario:
            key = f"{pf.name}_deg" if pf.info.scenario_deg else pf.name
            fields[key] = _annotation(pf)
    model = create_model(f"{cls.__name__}Spec", __base__=base, **fields)
    model.plugin_cls = cls
    model.tag = tag
    model.__doc__ = f"``[{base.__name__[:-4].lower()}] {tag} = {cls.name!r}`` ({cls.__name__})."  # type: ignore
    _SPEC_CACHE[cls] = model
    return model


class _Specs(Mapping[str, type[PluginSpec]]):
    """Live view ``name -> section class`` over a plug-in registry."""

    def __init__(self, registry: Registry[Any], base: type[PluginSpec], tag: str) -> None:
        self._registry = registry
        self._base = base
        self._tag = tag

    def __getitem__(self, name: str) -> type[PluginSpec]:
        if name not in self._registry:
            raise KeyError(name)
        return spec_for(self._registry[name], self._base, self._tag)

    def __iter__(self) -> Iterator[str]:
        return iter(self._registry.names())

    def __len__(self) -> int:
        return len(self._registry)


#: scenario sections of the registered curves, laws and vehicles (derived from their classes)
CURVE_SPECS: Mapping[str, type[PluginSpec]] = _Specs(CURVES, CurveSpec, "type")
LAW_SPECS: Mapping[str, type[PluginSpec]] = _Specs(LAWS, LawSpec, "law")
VEHICLE_SPECS: Mapping[str, type[PluginSpec]] = _Specs(VEHICLES, VehicleSpec, "model")


# ----------------------------------------------------------------------------- the rest
class InitialSpec(Spec):
    position: Annotated[list[Annotated[float, Field(ge=-MAX_LENGTH, le=MAX_LENGTH)]],
                        Field(min_length=2, max_length=3)]
    course_deg: float | None = None


class RunSpec(Spec):
    t_final: Pos = 80.0
    tube: Pos = 0.05
    dt: Pos | None = None
    record_dt: Pos = 0.05
    steady_window: Pos = 20.0
    position_noise_std: NonNeg = 0.0


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the specs of its five sections."""

    curve: CurveSpec
    guidance: LawSpec
    vehicle: VehicleSpec
    initial: InitialSpec
    run: RunSpec
    source: str = "<scenario>"
    wind: WindSpec | None = None
    #: the legs of a multi-leg flight (empty: one leg, the scenario itself)
    legs: tuple[LegSpec, ...] = ()
    #: the centre's track (``[curve] track``), loaded
    track: CentreTrack | None = None

    @property
    def piecewise(self) -> bool:
        """Whether the flight changes along the way (legs, a centre track or a wind estimate)
        and is flown piece by piece (:mod:`glass_guidance.run.piecewise`)."""
        return bool(self.legs) or self.track is not None or (
            self.wind is not None and self.wind.estimate)

    def check_fixed(self, what: str, *, moving_ok: bool = True,
                    estimate_ok: bool = False) -> None:
        """Refuse what ``what`` (a command or an API) cannot do with this scenario: legs and a
        centre track always (they need ``glass run``'s piecewise flight), a wind estimate
        unless ``estimate_ok``, a constant centre velocity unless ``moving_ok`` (a flight
        stack flies in the world frame, not the centre's).

        Raises
        ------
        ScenarioError
            One line naming the field.
        """
        if self.legs:
            field = "[[leg]]"
        elif self.track is not None:
            field = "curve.track"
        elif not estimate_ok and self.wind is not None and self.wind.estimate:
            field = "wind.estimate"
        elif not moving_ok and self.curve.velocity is not None:
            field = "curve.velocity"
        else:
            return
        raise ScenarioError(f"{self.source}: {field}: {what} flies one run with fixed "
                            "parameters in the world frame; `glass run` flies this scenario")

    def estimates_wind(self, law: GuidanceLaw, vehicle: Vehicle) -> bool:
        """Whether the law flies on a wind estimate: ``[wind] estimate`` for a law that
        corrects for a wind (``wind_slots``) on a vehicle that flies a heading through the
        air."""
        return bool(self.wind is not None and self.wind.estimate
                    and law.wind_slots() is not None
                    and getattr(type(vehicle), "air_relative", False))

    def centre_velocity(self) -> tuple[float, float]:
        """The centre's velocity [m/s] at t = 0: ``[curve] velocity``, the track's first
        segment, or (0, 0)."""
        if self.track is not None:
            return self.track.velocity(0)
        vc = self.curve.velocity if self.curve.velocity is not None else [0.0, 0.0]
        return (float(vc[0]), float(vc[1]))

    def centre_offset(self, t: np.ndarray) -> np.ndarray:
        """The centre's displacement since t = 0 [m] at times ``t`` [s], shape (len(t), 2):
        along the track, at the constant ``[curve] velocity``, or zero."""
        t = np.asarray(t, dtype=float)
        if self.track is not None:
            return self.track.offset(t)
        return np.outer(t, self.centre_velocity())

    def relative_wind(self) -> tuple[float, float]:
        """The wind [m/s] in the frame of the curve's centre at t = 0: ``[wind] velocity``
        minus the centre's velocity ((0, 0) when neither is given)."""
        w = self.wind.velocity if self.wind is not None else [0.0, 0.0]
        vc = self.centre_velocity()
        return (float(w[0]) - vc[0], float(w[1]) - vc[1])

    def build(self, *, centre_velocity: tuple[float, float] | None = None,
              law_wind: tuple[float, float] | None = None) -> tuple[GuidanceLaw, Vehicle]:
        """Instantiate the law (on its curve) and the vehicle, in the frame of the curve's
        centre moving at ``centre_velocity`` [m/s] (default: :meth:`centre_velocity`), the law
        knowing the wind ``law_wind`` [m/s] (default: ``[wind] velocity``, or no wind when it
        is estimated)."""
        section = "curve"
        try:
            curve = self.curve.build()
            section = "guidance"
            law = self.guidance.build(curve)
            section = "vehicle"
            vehicle = self.vehicle.build()
            section = "wind"
            law, vehicle = self._with_wind(law, vehicle, centre_velocity, law_wind)
        except ScenarioError:
            raise
        except ValueError as exc:
            msg = str(exc)
            where = "" if msg.startswith(f"{section}.") else f"{section}: "
            raise ScenarioError(f"{self.source}: {where}{msg}") from None
        return law, vehicle

    def _with_wind(self, law: GuidanceLaw, vehicle: Vehicle,
                   centre_velocity: tuple[float, float] | None,
                   law_wind: tuple[float, float] | None) -> tuple[GuidanceLaw, Vehicle]:
        """Copy the wind (relative to a moving centre) into the vehicle and what the law
        knows of it into the law."""
        moving = self.curve.velocity is not None or self.track is not None
        if self.wind is None and not moving:
            return law, vehicle
        centre = "curve.track" if self.track is not None else "curve.velocity"
        where = "wind.velocity" if self.wind is not None else centre
        names = {f.name for f in dataclasses.fields(vehicle)}
        if "wind" not in names:
            raise ValueError(f"{where}: vehicle model {vehicle.name!r} has no wind model")
        if vehicle.external and moving:
            raise ValueError(f"{centre}: vehicle model {vehicle.name!r} is flown by "
                             "another simulator, in the world frame: no moving centre")
        vcx, vcy = self.centre_velocity() if centre_velocity is None else centre_velocity
        w = self.wind.velocity if self.wind is not None else [0.0, 0.0]
        wx, wy = float(w[0]) - vcx, float(w[1]) - vcy
        if law_wind is None:
            law_wind = (0.0, 0.0) if self.wind is not None and self.wind.estimate else \
                (float(w[0]), float(w[1]))
        lwx, lwy = law_wind[0] - vcx, law_wind[1] - vcy
        # [vehicle] wind stays a drift the law does not know, on top of the known one
        drift = tuple(float(v) for v in vehicle.wind)  # type: ignore[attr-defined]
        vehicle = dataclasses.replace(vehicle, wind=(drift[0] + wx, drift[1] + wy,  # type: ignore[call-arg]
                                                     *drift[2:]))
        law_names = {f.name for f in dataclasses.fields(law)}
        # the law corrects a heading command only on vehicles that fly a heading through the
        # air (planar); a multirotor's course is its ground velocity, compensated in its loop
        if "wind" in law_names and getattr(type(vehicle), "air_relative", False):
            law = dataclasses.replace(law, wind=(lwx, lwy))  # type: ignore[call-arg]
            if getattr(law, "wind_correction", False) and math.hypot(wx, wy) >= vehicle.speed:
                what = ("the wind relative to the moving centre, |w - v_c|"
                        if moving else "the wind, |w|")
                raise ValueError(f"{where}: {what} = {math.hypot(wx, wy):.4g} m/s must be "
                                 "below the "
                                 f"vehicle's air speed {vehicle.speed:g} m/s (no heading flies "
                                 "every course)")
        return law, vehicle

    def start(self) -> tuple[np.ndarray, float | None]:
        """Start position [m] and initial course [rad] (None: the law's command)."""
        pos = np.asarray(self.initial.position, dtype=float)
        course = None if self.initial.course_deg is None else math.radians(self.initial.course_deg)
        return pos, course

    def to_dict(self) -> dict[str, Any]:
        """Fully resolved scenario (defaults filled in), TOML-ready (no ``None`` values)."""
        out = {}
        for name in ("curve", "guidance", "vehicle", "initial", "run"):
            out[name] = getattr(self, name).model_dump(exclude_none=True)
        if self.wind is not None:  # the estimate's settings only when it is on
            out["wind"] = self.wind.model_dump() if self.wind.estimate else \
                {"velocity": list(self.wind.velocity)}
        if self.track is not None:  # resolved: the file stays readable from anywhere
            out["curve"]["track"] = str(Path(self.track.source).resolve())
        if self.legs:
            out["leg"] = [leg.model_dump(exclude_none=True, exclude_defaults=True)
                          | {"duration": leg.duration} for leg in self.legs]
        return out

    def leg_scenarios(self) -> list[tuple[str, Scenario]]:
        """The legs as ``(name, scenario)``: each the scenario with the leg's fields replaced
        and the leg's duration as ``run.t_final``; one leg (the scenario) without legs."""
        if not self.legs:
            return [("leg 1", self)]
        base = self.to_dict()
        del base["leg"]
        out = []
        for i, leg in enumerate(self.legs):
            data = {k: dict(v) for k, v in base.items()}
            for section in LEG_SECTIONS:
                changes = getattr(leg, section)
                if changes:
                    data[section] = {**data.get(section, {}), **changes}
            data["run"]["t_final"] = leg.duration
            name = leg.name or f"leg {i + 1}"
            out.append((name, _parse_one(data, f"{self.source}: leg {i + 1}", leg=True)))
        return out

    def replace(self, **fields: dict[str, Any]) -> Scenario:
        """Return a new validated scenario with some fields of sections replaced.

        ``scenario.replace(guidance={"k": 0.05})`` re-validates the changed sections.
        """
        data = self.to_dict()
        for section, changes in fields.items():
            data[section] = {**data.get(section, {}), **changes}
        return parse_scenario(data, self.source)


def _format_error(exc: ValidationError, source: str, tagged: set[str]) -> str:
    err = exc.errors()[0]
    loc = [str(p) for p in err["loc"]]
    # drop the discriminator tag pydantic inserts into union locations
    loc = [p for i, p in enumerate(loc) if not (i == 1 and loc[0] in tagged)]
    field = ".".join(loc) if loc else "(file)"
    kind = err["type"]
    if kind == "extra_forbidden":
        msg = "unknown field"
    elif kind == "missing":
        msg = "missing required field"
    else:
        msg = err["msg"].removeprefix("Value error, ")
        if "input" in err and kind not in ("model_type",):
            msg += f" (got {err['input']!r})"
    return f"{source}: {field}: {msg}"


def _pick(table: dict[str, Any], key: str, specs: Mapping[str, type[PluginSpec]], section: str,
          source: str) -> type[PluginSpec]:
    if not isinstance(table, dict):
        raise ScenarioError(f"{source}: [{section}] must be a table")
    if key not in table:
        raise ScenarioError(f"{source}: {section}.{key}: missing required field "
                            f"(one of {', '.join(sorted(specs))})")
    name = table[key]
    if not isinstance(name, str) or name not in specs:
        raise ScenarioError(f"{source}: {section}.{key}: unknown value {name!r} "
                            f"(expected one of {', '.join(sorted(specs))})")
    return specs[name]


class _Doc(BaseModel):
    model_config = ConfigDict(extra="forbid")
    curve: dict
    guidance: dict
    vehicle: dict
    initial: dict
    run: dict = {}
    wind: dict = {}
    leg: list = []


def parse_scenario(data: dict[str, Any], source: str = "<scenario>") -> Scenario:
    """Validate a scenario given as nested dicts (e.g. parsed TOML), legs included (a relative
    ``[curve] track`` path is read relative to the directory of ``source``).

    Raises
    ------
    ScenarioError
        One line naming the offending field.
    """
    legs = data.get("leg", [])
    if not legs:
        return _parse_one(data, source)
    if not isinstance(legs, list) or not all(isinstance(leg, dict) for leg in legs):
        raise ScenarioError(f"{source}: [[leg]]: must be an array of tables")
    specs = []
    for i, table in enumerate(legs):
        for section, tag in (("curve", "type"), ("guidance", "law"), ("vehicle", "model")):
            if isinstance(table.get(section), dict) and tag in table[section]:
                raise ScenarioError(f"{source}: leg {i + 1}: {section}.{tag}: a leg cannot "
                                    f"change the {tag} (the flight's state carries over)")
        wind = table.get("wind", {})
        if isinstance(wind, dict) and set(wind) - {"velocity"}:
            bad = sorted(set(wind) - {"velocity"})[0]
            raise ScenarioError(f"{source}: leg {i + 1}: wind.{bad}: a leg can change only "
                                "the wind's velocity")
        try:
            specs.append(LegSpec.model_validate(table))
        except ValidationError as exc:
            raise ScenarioError(_format_error(exc, source, set()).replace(
                f"{source}: ", f"{source}: leg {i + 1}: ", 1)) from None
    total = math.fsum(leg.duration for leg in specs)
    run = dict(data.get("run", {})) if isinstance(data.get("run", {}), dict) else {}
    if "t_final" in run and not math.isclose(run["t_final"], total, rel_tol=1e-12):
        raise ScenarioError(f"{source}: run.t_final: {run['t_final']!r} s differs from the sum "
                            f"of the legs' durations ({total:g} s); leave it out")
    run["t_final"] = total
    scn = _parse_one({k: v for k, v in data.items() if k != "leg"} | {"run": run}, source)
    scn = dataclasses.replace(scn, legs=tuple(specs))
    scn.leg_scenarios()  # every leg validates
    return scn


def _parse_one(data: dict[str, Any], source: str, leg: bool = False) -> Scenario:
    """Validate a scenario without legs (``leg``: one leg of a flight, which may be shorter
    than a step: it is flown in one shorter step)."""
    try:
        _Doc.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        field = ".".join(str(p) for p in err["loc"])
        what = "unknown section" if err["type"] == "extra_forbidden" else (
            "missing section" if err["type"] == "missing" else "must be a table")
        raise ScenarioError(f"{source}: [{field}]: {what}") from None
    parts: dict[str, Spec] = {}
    classes: dict[str, type[Spec]] = {
        "curve": _pick(data["curve"], "type", CURVE_SPECS, "curve", source),
        "guidance": _pick(data["guidance"], "law", LAW_SPECS, "guidance", source),
        "vehicle": _pick(data["vehicle"], "model", VEHICLE_SPECS, "vehicle", source),
        "initial": InitialSpec,
        "run": RunSpec,
    }
    if "wind" in data:
        classes["wind"] = WindSpec
    for name, cls in classes.items():
        table = data.get(name, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"{source}: [{name}] must be a table")
        try:
            parts[name] = cls.model_validate(table)
        except ValidationError as exc:
            raise ScenarioError(_format_error(exc, source, set()).replace(
                f"{source}: ", f"{source}: {name}.", 1)) from None
    veh = parts["vehicle"]
    pos = parts["initial"].position  # type: ignore[attr-defined]
    if len(pos) != veh.position_dim:  # type: ignore[attr-defined]
        raise ScenarioError(
            f"{source}: initial.position: vehicle model {veh.model!r} takes "  # type: ignore
            f"{veh.position_dim} coordinates, got {len(pos)}")  # type: ignore[attr-defined]
    track = _track(parts["curve"], data.get("curve", {}), source)  # type: ignore[arg-type]
    if track is not None:  # the curve is centred on the track's first point
        parts["curve"] = parts["curve"].model_copy(update={"center": track.xy[0].tolist()})
    scn = Scenario(source=source, track=track, **parts)  # type: ignore[arg-type]
    # cross-field checks that need the built objects
    law, vehicle = scn.build()
    run = scn.run
    if not vehicle.external:
        try:
            if run.dt is not None:
                vehicle.check_step(run.dt)
            dt = vehicle.default_dt() if run.dt is None else run.dt
        except ValueError as exc:
            raise ScenarioError(f"{source}: {exc}") from None
        if dt > run.t_final and not leg:
            raise ScenarioError(f"{source}: run.dt: step {dt:g} s is longer than run.t_final "
                                f"{run.t_final:g} s")
        if run.t_final / dt > MAX_STEPS:
            raise ScenarioError(f"{source}: run.t_final: {run.t_final:g} s at dt = {dt:g} s "
                                f"needs more than {MAX_STEPS:.0e} steps")
    x, y = pos[0], pos[1]
    if law.curve.at_centre(x, y):
        raise ScenarioError(f"{source}: initial.position: start is at the curve centre (range "
                            f"<= {CENTRE_FRACTION:g} of the curve's), where the line-of-sight "
                            "angle is undefined")
    if scn.wind is not None and scn.wind.estimate and not scn.estimates_wind(law, vehicle):
        raise ScenarioError(f"{source}: wind.estimate: law {law.name!r} on vehicle "
                            f"{vehicle.name!r} takes no wind (nothing would use the estimate; "
                            "a multirotor compensates the drift in its own loop)")
    if track is not None:  # every segment's relative wind must be flyable
        for k in range(track.t.size):
            scn.build(centre_velocity=track.velocity(k))
    check = getattr(law, "check_feasible", None)
    if check is not None:
        try:
            check(x, y)
        except ValueError as exc:
            raise ScenarioError(f"{source}: {exc}") from None
    return scn


def _track(curve: CurveSpec, table: dict[str, Any], source: str) -> CentreTrack | None:
    """The centre track of ``[curve] track`` (read relative to the scenario's directory)."""
    if curve.track is None:
        return None
    if curve.velocity is not None:
        raise ScenarioError(f"{source}: curve.track: give either curve.velocity or curve.track")
    path = Path(curve.track)
    if not path.is_absolute():
        src = Path(source)
        path = (src.parent if src.suffix else Path.cwd()) / path
    try:
        track = load_track(path)
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    check_track_centre(track, table.get("center"), source)
    return track


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a TOML scenario file.

    Raises
    ------
    ScenarioError
        If the file is missing, not valid TOML, or fails validation (one-line message).
    """
    path = Path(path)
    return parse_scenario(read_toml(path), str(path))
