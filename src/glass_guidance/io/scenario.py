"""Scenario files (TOML): validated schema, builder, and the run that the CLI and API share.

Shape (every section is validated; unknown keys are errors)::

    [curve]     type = "circle" | "ellipse" | "lame"; radius | a, b | a, b, n; center = [x, y];
                rotation_deg = 0
    [guidance]  law = "glass" | "arcsine" | ...; k; direction = "ccw" | "cw"
    [vehicle]   model = "kinematic" | "course-loop" | ...; speed; k_chi, omega_max, tau_filter,
                feedforward (course-loop)
    [initial]   position = [x, y]; course_deg (optional, default: the law's commanded course)
    [run]       t_final = 80.0; tube = 0.05; dt (optional); record_dt = 0.05; steady_window = 20.0

New laws and vehicles register a spec class with :func:`register_law` / :func:`register_vehicle`.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from glass_guidance.geometry.curves import Circle, Curve, Ellipse, Lame
from glass_guidance.laws.arcsine import Arcsine
from glass_guidance.laws.base import GuidanceLaw
from glass_guidance.laws.glass import Glass
from glass_guidance.vehicles.base import Vehicle
from glass_guidance.vehicles.planar import CourseLoop, Kinematic

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "ScenarioError", "Scenario", "load_scenario", "parse_scenario", "register_law",
    "register_vehicle", "LAW_SPECS", "VEHICLE_SPECS", "Spec", "read_toml",
]


class ScenarioError(ValueError):
    """A scenario (or other input file) is invalid; the message is one line naming the field."""


class Spec(BaseModel):
    """Base of every section: unknown keys, NaN/inf and silent type coercion are rejected."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True, frozen=True)


Pos = Annotated[float, Field(gt=0)]
NonNeg = Annotated[float, Field(ge=0)]
Point2 = Annotated[list[float], Field(min_length=2, max_length=2)]


# ----------------------------------------------------------------------------- curves
class CircleSpec(Spec):
    type: Literal["circle"]
    radius: Pos
    center: Point2 = [0.0, 0.0]
    rotation_deg: float = 0.0

    def build(self) -> Curve:
        return Circle(radius=self.radius, center=tuple(self.center),
                      rotation=math.radians(self.rotation_deg))


class EllipseSpec(Spec):
    type: Literal["ellipse"]
    a: Pos
    b: Pos
    center: Point2 = [0.0, 0.0]
    rotation_deg: float = 0.0

    def build(self) -> Curve:
        return Ellipse(a=self.a, b=self.b, center=tuple(self.center),
                       rotation=math.radians(self.rotation_deg))


class LameSpec(Spec):
    type: Literal["lame"]
    a: Pos
    b: Pos
    n: Annotated[float, Field(ge=2)]
    center: Point2 = [0.0, 0.0]
    rotation_deg: float = 0.0

    def build(self) -> Curve:
        return Lame(a=self.a, b=self.b, n=self.n, center=tuple(self.center),
                    rotation=math.radians(self.rotation_deg))


CURVE_SPECS: dict[str, type[Spec]] = {"circle": CircleSpec, "ellipse": EllipseSpec,
                                      "lame": LameSpec}


# ----------------------------------------------------------------------------- laws
class LawSpec(Spec):
    """Base of guidance sections; subclasses set ``law`` and implement :meth:`build`."""

    direction: Literal["ccw", "cw"] = "ccw"

    @property
    def sign(self) -> int:
        return 1 if self.direction == "ccw" else -1

    def build(self, curve: Curve) -> GuidanceLaw:  # pragma: no cover - abstract
        raise NotImplementedError


class GlassSpec(LawSpec):
    law: Literal["glass"]
    k: Pos = 0.02
    paper_sign: bool = False

    def build(self, curve: Curve) -> GuidanceLaw:
        return Glass(curve=curve, direction=self.sign, k=self.k, paper_sign=self.paper_sign)


class ArcsineSpec(LawSpec):
    law: Literal["arcsine"]
    k: float = -1.0

    def build(self, curve: Curve) -> GuidanceLaw:
        if not isinstance(curve, Circle):
            raise ScenarioError("guidance.law: 'arcsine' is defined for curve.type = 'circle' only")
        if self.k == 0.0:
            raise ScenarioError("guidance.k: must be non-zero for the arcsine law")
        return Arcsine(curve=curve, direction=self.sign, k=self.k)


LAW_SPECS: dict[str, type[LawSpec]] = {"glass": GlassSpec, "arcsine": ArcsineSpec}


# ----------------------------------------------------------------------------- vehicles
class VehicleSpec(Spec):
    """Base of vehicle sections; subclasses set ``model`` and implement :meth:`build`."""

    speed: Pos = 20.0

    #: dimension of [initial] position this vehicle takes
    position_dim: ClassVar[int] = 2

    def build(self) -> Vehicle:  # pragma: no cover - abstract
        raise NotImplementedError


class KinematicSpec(VehicleSpec):
    model: Literal["kinematic"]

    def build(self) -> Vehicle:
        return Kinematic(speed=self.speed)


class CourseLoopSpec(VehicleSpec):
    model: Literal["course-loop"]
    k_chi: Pos = 50.0
    omega_max: Pos = 0.5
    tau_filter: NonNeg = 0.0
    feedforward: bool = False

    def build(self) -> Vehicle:
        return CourseLoop(speed=self.speed, k_chi=self.k_chi, omega_max=self.omega_max,
                          tau_filter=self.tau_filter, feedforward=self.feedforward)


class Os4Spec(VehicleSpec):
    """``[vehicle] model = "os4"``: the OS4 6-DOF quadrotor (defaults: the paper's values).

    ``[initial] position = [x, y, z]`` (z up, m). Parameters: see
    :class:`~glass_guidance.vehicles.OS4`.
    """

    model: Literal["os4"]
    position_dim: ClassVar[int] = 3
    speed: Pos = 2.0
    mode: Literal["improved", "paper"] = "improved"
    rotor_limits: Literal["saturated", "ideal-commands"] | None = None
    phase_lock: bool | None = None
    target_altitude: float = 10.0
    mass: Pos = 0.24
    ixx: Pos = 2.3e-3
    iyy: Pos = 2.3e-3
    izz: Pos = 4.0e-3
    arm: Pos = 0.20
    thrust_factor: Pos = 3.0e-6
    drag_factor: Pos = 1.0e-7
    rotor_inertia: NonNeg = 2.0e-5
    gravity: Pos = 9.81
    omega_min: NonNeg = 0.0
    omega_max: Pos = 600.0
    k_chi: Pos = 3.0
    omega_course_max: Pos = 0.8
    tau_filter: Pos = 0.6
    k_v: Pos = 2.5
    a_max: Pos = 8.0
    k_rad: NonNeg = 0.8
    phi_max_deg: Pos = 40.0
    theta_max_deg: Pos = 40.0
    k_gamma: NonNeg = 0.6
    v_min: NonNeg = 0.5
    v_max: Pos = 4.0
    k_z: NonNeg = 2.0
    k_vz: NonNeg = 4.0
    kp_phi: NonNeg | None = None
    kd_phi: NonNeg | None = None
    kp_theta: NonNeg | None = None
    kd_theta: NonNeg | None = None
    kp_psi: NonNeg = 20.0
    kd_psi: NonNeg = 10.0
    az_max: Pos = 3.0
    yaw_accel_max: Pos = 2.0

    def build(self) -> Vehicle:
        from glass_guidance.vehicles.os4 import OS4

        return OS4(**self.model_dump(exclude={"model"}))


VEHICLE_SPECS: dict[str, type[VehicleSpec]] = {"kinematic": KinematicSpec,
                                               "course-loop": CourseLoopSpec,
                                               "os4": Os4Spec}


def register_law(name: str, spec: type[LawSpec]) -> None:
    """Make ``[guidance] law = name`` available in scenario files."""
    LAW_SPECS[name] = spec


def register_vehicle(name: str, spec: type[VehicleSpec]) -> None:
    """Make ``[vehicle] model = name`` available in scenario files."""
    VEHICLE_SPECS[name] = spec


# ----------------------------------------------------------------------------- the rest
class InitialSpec(Spec):
    position: Annotated[list[float], Field(min_length=2, max_length=3)]
    course_deg: float | None = None


class RunSpec(Spec):
    t_final: Pos = 80.0
    tube: Pos = 0.05
    dt: Pos | None = None
    record_dt: Pos = 0.05
    steady_window: Pos = 20.0


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the specs of its five sections."""

    curve: Spec
    guidance: LawSpec
    vehicle: VehicleSpec
    initial: InitialSpec
    run: RunSpec
    source: str = "<scenario>"

    def build(self) -> tuple[GuidanceLaw, Vehicle]:
        """Instantiate the law (on its curve) and the vehicle."""
        try:
            curve = self.curve.build()
            law = self.guidance.build(curve)
            vehicle = self.vehicle.build()
        except ScenarioError:
            raise
        except ValueError as exc:
            raise ScenarioError(f"{self.source}: {exc}") from None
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
        return out

    def replace(self, **fields: dict[str, Any]) -> Scenario:
        """Return a new validated scenario with some fields of sections replaced.

        ``scenario.replace(guidance={"k": 0.05})`` re-validates the changed sections.
        """
        data = self.to_dict()
        for section, changes in fields.items():
            data[section] = {**data[section], **changes}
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
        msg = err["msg"]
        if "input" in err and kind not in ("model_type",):
            msg += f" (got {err['input']!r})"
    return f"{source}: {field}: {msg}"


def _pick(table: dict[str, Any], key: str, specs: dict[str, type[Spec]], section: str,
          source: str) -> type[Spec]:
    if not isinstance(table, dict):
        raise ScenarioError(f"{source}: [{section}] must be a table")
    if key not in table:
        raise ScenarioError(f"{source}: {section}.{key}: missing required field "
                            f"(one of {', '.join(sorted(specs))})")
    name = table[key]
    if name not in specs:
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


def parse_scenario(data: dict[str, Any], source: str = "<scenario>") -> Scenario:
    """Validate a scenario given as nested dicts (e.g. parsed TOML).

    Raises
    ------
    ScenarioError
        One line naming the offending field.
    """
    try:
        _Doc.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        field = ".".join(str(p) for p in err["loc"])
        what = "unknown section" if err["type"] == "extra_forbidden" else (
            "missing section" if err["type"] == "missing" else "must be a table")
        raise ScenarioError(f"{source}: [{field}]: {what}") from None
    parts: dict[str, Spec] = {}
    classes = {
        "curve": _pick(data["curve"], "type", CURVE_SPECS, "curve", source),
        "guidance": _pick(data["guidance"], "law", LAW_SPECS, "guidance", source),
        "vehicle": _pick(data["vehicle"], "model", VEHICLE_SPECS, "vehicle", source),
        "initial": InitialSpec,
        "run": RunSpec,
    }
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
    scn = Scenario(source=source, **parts)  # type: ignore[arg-type]
    # cross-field checks that need the built objects
    law, _ = scn.build()
    x, y = pos[0], pos[1]
    cx, cy = law.curve.center
    if x == cx and y == cy:
        raise ScenarioError(f"{source}: initial.position: start is exactly at the curve centre, "
                            "where the line-of-sight angle is undefined")
    check = getattr(law, "check_feasible", None)
    if check is not None:
        try:
            check(x, y)
        except ValueError as exc:
            raise ScenarioError(f"{source}: {exc}") from None
    return scn


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a TOML scenario file.

    Raises
    ------
    ScenarioError
        If the file is missing, not valid TOML, or fails validation (one-line message).
    """
    path = Path(path)
    return parse_scenario(read_toml(path), str(path))


def read_toml(path: str | Path, error: type[ValueError] = ScenarioError) -> dict[str, Any]:
    """Parse a TOML file; a missing, unreadable or malformed file raises ``error`` (one line)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise error(f"{path}: file not found") from None
    except OSError as exc:
        raise error(f"{path}: cannot read file ({exc.strerror})") from None
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise error(f"{path}: not valid TOML ({exc})") from None


# the baseline laws (lyapunov, nelson, l1, npfg) register their [guidance] sections
from glass_guidance.io import law_specs as _baseline_laws  # noqa: E402,F401
