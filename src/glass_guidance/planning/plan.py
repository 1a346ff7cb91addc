"""Inspection plan: footprint -> standoff curve -> layers -> tuned gain -> scenarios, plan.json.

:func:`make_plan` is the whole ``glass plan`` pipeline without any file output;
:func:`write_plan` writes ``plan.json``, the figure and the mission ``mission.toml``.

What the mission flies
    ``mission.toml`` is a multi-leg scenario (:mod:`glass_guidance.io.mission`) that ``glass
    run`` flies in one go, reporting each leg's metrics: the leg ``approach`` from the start
    point at the first layer's altitude, GLASS onto the standoff curve (the predicted
    tube-entry time, 20 % and 10 s more); then one leg per layer, ``layer N``: the altitude
    change to the layer (on the OS4: its target altitude; the leg is longer by the altitude
    loop's settling time, see :func:`climb_allowance`) and one orbit. The vehicle is the OS4
    quadrotor (default; its course-rate limit set to ω_max), RotorPy's Hummingbird (the
    ``rotorpy`` extra; RotorPy's own controller, without a course-rate limit) or ideal
    kinematics (planar: the layers are then the same orbit, altitude not modelled). The planar
    problem is the same for every layer, so every layer gets the same tuned gain and the same
    predicted times.

Yaw
    The camera should look at the structure: the plan names the ``"face-curve"`` yaw behaviour
    of :class:`glass_guidance.online.Guidance` (along the curve's inward normal) for a flight
    stack. The OS4 model of ``glass run`` yaws along its course; the scenario cannot choose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from glass_guidance.geometry.curves import Circle, Curve, Ellipse, Lame
from glass_guidance.planning.fit import (
    N_CHECK,
    FitResult,
    fit_standoff_curve,
    polar_samples,
)
from glass_guidance.planning.footprint import Footprint
from glass_guidance.planning.layers import camera_layers, image_height

__all__ = ["Plan", "make_plan", "write_plan", "shapely_metrics", "curve_table", "VEHICLES",
           "climb_allowance", "MISSION_FILE"]

#: the mission file :func:`write_plan` writes
MISSION_FILE = "mission.toml"

VEHICLES = ("os4", "rotorpy", "kinematic")
#: the plan's yaw behaviour (see :mod:`glass_guidance.online.guidance`)
YAW = "face-curve"


def _check(name: str, value: float, *, gt: float | None = None, ge: float | None = None
           ) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or (gt is not None and v <= gt) or (ge is not None and v < ge):
        bound = f"> {gt:g}" if gt is not None else f">= {ge:g}"
        raise ValueError(f"{name} must be a finite number {bound}, got {value!r}")
    return v


def shapely_metrics(curve: Curve, polygon: Any, standoff: float, n: int = N_CHECK
                    ) -> dict[str, float]:
    """Metrics of ``curve`` against the (possibly non-convex) footprint ``polygon``.

    Distances by shapely on ``n`` polar samples [m]; path length and radius of curvature from
    the closed-form r, r', r''.
    """
    import shapely

    s = polar_samples(curve.params(), n)
    d = shapely.distance(shapely.points(s["x"], s["y"]), polygon)
    kmax = float(np.max(s["kappa"]))
    return {"min_distance_m": float(d.min()), "max_distance_m": float(d.max()),
            "max_excess_m": float(d.max() - standoff),
            "path_length_m": float(np.sum(s["ds"]) * 2 * math.pi / n),
            "min_radius_of_curvature_m": math.inf if kmax <= 0 else 1.0 / kmax}


def curve_table(curve: Curve) -> dict[str, Any]:
    """The ``[curve]`` table of a scenario for ``curve`` (degrees for the rotation)."""
    t: dict[str, Any] = {"type": curve.name, "center": [float(c) for c in curve.center],
                         "rotation_deg": math.degrees(float(curve.rotation))}
    if isinstance(curve, Circle):
        t["radius"] = float(curve.radius)
    elif isinstance(curve, Lame):
        t.update(a=float(curve.a), b=float(curve.b), n=float(curve.n))
    elif isinstance(curve, Ellipse):
        t.update(a=float(curve.a), b=float(curve.b))
    return t


@dataclass
class Plan:
    """A complete inspection plan (see :func:`make_plan`); :meth:`as_dict` is plan.json."""

    footprint: Footprint
    fit: FitResult
    standoff: float
    speed: float
    omega_max: float
    metrics: dict[str, float]
    circle_metrics: dict[str, float]
    start: tuple[float, float]
    initial_error_m: float
    gain: dict[str, Any]
    layers: list[dict[str, Any]]
    layer_source: dict[str, Any]
    vehicle: str
    direction: str
    tube: float
    scenarios: dict[str, dict[str, Any]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    status: str = "ok"

    @property
    def curve(self) -> Curve:
        """The planned standoff curve."""
        return self.fit.curve

    def as_dict(self) -> dict[str, Any]:
        """plan.json content (SI units, angles in degrees where the key says so)."""
        m, c = self.metrics, self.circle_metrics
        return {
            "status": self.status,
            "inputs": {"standoff_m": self.standoff, "speed_m_s": self.speed,
                       "omega_max_rad_s": self.omega_max,
                       "min_radius_of_curvature_m": self.speed / self.omega_max,
                       "direction": self.direction, "tube_m": self.tube,
                       "vehicle": self.vehicle},
            "footprint": self.footprint.as_dict(),
            "curve": {**curve_table(self.curve), "metrics": m},
            "best_circle": {**curve_table(self.fit.circle), "metrics": c},
            "saving": {
                "path_length_m": c["path_length_m"] - m["path_length_m"],
                "path_length_fraction": 1.0 - m["path_length_m"] / c["path_length_m"],
                "max_excess_reduction_m": c["max_excess_m"] - m["max_excess_m"]},
            "candidates": {k: {**curve_table(cv), "metrics": shapely_metrics(
                cv, self.footprint.polygon, self.standoff)}
                for k, (cv, _mm) in self.fit.candidates.items()},
            "fit_status": self.fit.status,
            "metrics_note": (f"distances by shapely to the footprint on {N_CHECK} polar samples "
                             "of the curve; max_excess_m = max distance - standoff"),
            "start": {"position_m": list(self.start), "initial_error_m": self.initial_error_m},
            "gain": self.gain,
            "layers": self.layers,
            "layer_source": self.layer_source,
            "mission": {
                "file": MISSION_FILE,
                "legs": [{"name": leg.get("name"), "duration_s": leg["duration"],
                          **({"target_altitude_m": leg["vehicle"]["target_altitude"]}
                             if "vehicle" in leg else {})}
                         for leg in self.scenarios[MISSION_FILE]["leg"]],
                "note": ("glass run flies it: the approach from the start at the first layer's "
                         "altitude, then one orbit per layer with its altitude change; "
                         "summary.json reports each leg's metrics")},
            "notes": self.notes,
        }


def make_plan(
    footprint: Footprint,
    *,
    standoff: float,
    speed: float,
    omega_max: float,
    layers: list[float] | None = None,
    camera_vfov_deg: float | None = None,
    overlap: float = 0.3,
    height: float | None = None,
    start: tuple[float, float] | None = None,
    vehicle: str = "os4",
    direction: str = "ccw",
    tube: float = 0.5,
    max_excess: float | None = None,
) -> Plan:
    """Plan an inspection of ``footprint`` (see the module docstring).

    Parameters
    ----------
    footprint : Footprint
        From :func:`glass_guidance.planning.footprint.read_footprint`.
    standoff : float
        Standoff D [m], > 0.
    speed : float
        Ground speed V [m/s], > 0.
    omega_max : float
        Turn-rate limit [rad/s], > 0; the curve's radius of curvature is kept >= V/ω_max.
    layers : list of float, optional
        Layer altitudes above the ground [m] (e.g. from ``parse_layers``).
    camera_vfov_deg, overlap : float, optional
        Camera vertical field of view [deg] and image overlap fraction: layers from the camera
        (needs the structure height). Exactly one of ``layers`` and ``camera_vfov_deg``, or
        neither (one layer at half the height, or at D when the height is unknown).
    height : float, optional
        Structure height H [m]; overrides the footprint's.
    start : (float, float), optional
        Start of the approach (x, y) [m]; default 2 D outside the curve on its major axis.
    vehicle : {"os4", "rotorpy", "kinematic"}
        Vehicle model of the scenarios.
    direction : {"ccw", "cw"}
        Orbit direction.
    tube : float
        Tube half-width ε [m] for the predicted tube-entry time and the scenarios.
    max_excess : float, optional
        Largest acceptable excess of the distance over D [m]. A larger turn radius V/ω_max
        only ever allows a rounder, larger curve, so some curve always exists; with this bound
        a turn-rate limit that forces the excess above it is refused (``ValueError``) with the
        largest V/ω_max that meets it.
    """
    from glass_guidance.analysis.closed_form import tube_entry_time
    from glass_guidance.analysis.tuning import tune_law
    from glass_guidance.laws.glass import Glass

    standoff = _check("--standoff", standoff, gt=0)
    speed = _check("--speed", speed, gt=0)
    omega_max = _check("--omega-max", omega_max, gt=0)
    tube = _check("--tube", tube, gt=0)
    if vehicle not in VEHICLES:
        raise ValueError(f"--vehicle must be one of {', '.join(VEHICLES)}, got {vehicle!r}")
    if direction not in ("ccw", "cw"):
        raise ValueError(f"--direction must be ccw or cw, got {direction!r}")
    if layers is not None and camera_vfov_deg is not None:
        raise ValueError("--layers and --camera-vfov are exclusive: give one")
    if height is not None:
        height = _check("--height", height, gt=0)
    h_struct = height if height is not None else footprint.height_m
    notes = list(footprint.notes)

    # ---- curve
    if max_excess is not None:
        max_excess = _check("--max-excess", max_excess, ge=0)
    rmin = speed / omega_max
    verts = np.asarray(footprint.polygon.exterior.coords)[:-1]
    fit = fit_standoff_curve(verts, standoff, rmin)
    if max_excess is not None and fit.metrics.max_excess_m > max_excess:
        _refuse(verts, standoff, rmin, speed, max_excess, fit.metrics.max_excess_m)
    curve = fit.curve
    metrics = shapely_metrics(curve, footprint.polygon, standoff)
    cmetrics = shapely_metrics(fit.circle, footprint.polygon, standoff)
    status = "ok" if fit.status == "ok" else f"curve-{fit.status}"
    if metrics["min_distance_m"] < standoff - 0.01:
        status = "standoff-violated"
    if fit.circle.radius > standoff + 1e-9 and rmin > fit.circle.radius - standoff:
        notes.append(f"the turn-rate limit sets the circle's radius: V/omega_max = {rmin:.2f} m")

    # ---- layers
    if layers is not None:
        alts = [float(z) for z in layers]
        source: dict[str, Any] = {"method": "explicit", "altitudes_m": alts}
    elif camera_vfov_deg is not None:
        vfov = math.radians(_check("--camera-vfov", camera_vfov_deg, gt=0))
        if h_struct is None:
            raise ValueError("--camera-vfov needs the structure height: give --height (or a "
                             "GeoJSON 'height' property, or a point cloud)")
        alts = camera_layers(h_struct, standoff, vfov, float(overlap))
        hi = image_height(standoff, vfov)
        spacing = alts[1] - alts[0] if len(alts) > 1 else 0.0
        source = {"method": "camera", "vfov_deg": float(camera_vfov_deg),
                  "overlap": float(overlap), "structure_height_m": h_struct,
                  "image_height_m": hi, "layer_spacing_m": spacing,
                  "achieved_overlap": (1.0 - spacing / hi) if spacing else None}
    else:
        z = h_struct / 2.0 if h_struct is not None else standoff
        alts = [z]
        source = {"method": "default: one layer at half the structure height"
                  if h_struct is not None else "default: one layer at the standoff (height "
                  "unknown)"}
    if not alts:
        raise ValueError("no layers")

    # ---- start, gain, predictions
    if start is None:
        ang = float(curve.rotation)
        rr = float(curve.r(ang)) + 2.0 * standoff
        start = (curve.center[0] + rr * math.cos(ang), curve.center[1] + rr * math.sin(ang))
    start = (float(start[0]), float(start[1]))
    e0 = float(curve.error(start[0], start[1]))
    sgn = 1 if direction == "ccw" else -1
    law = Glass(curve=curve, k=0.05, direction=sgn)
    # |ė| <= V: no gain enters before |e0|/V; the best ones enter within a few seconds more
    t_final = 3.0 * abs(e0) / speed + 20.0
    tuned = tune_law(law, speed, omega_max, [start], tube=min(tube, 0.05), t_final=t_final,
                     dt=0.01, n_grid=17, n_refine=5)
    k = float(tuned.gain)
    if not tuned.feasible:
        status = "gain-infeasible" if status == "ok" else status
    t_entry = float(tube_entry_time(e0, k, speed, tube))
    orbit = metrics["path_length_m"] / speed
    gain = {"law": "glass", "k": k, "feasible": tuned.feasible,
            "tuned_tube_m": min(tube, 0.05),
            "tuned_tube_entry_time_s": tuned.tube_time_s,
            "peak_turn_rate_rad_s": tuned.peak_turn_rate_rad_s,
            "rate_method": tuned.rate_method,
            "note": "tune_law under omega_max from the start (ideal kinematics); the planar "
                    "problem is the same for every layer, so is the gain"}

    layer_rows = []
    for i, z in enumerate(alts):
        layer_rows.append({"index": i + 1, "altitude_m": z,
                           "altitude_abs_m": footprint.ground_m + z, "yaw": YAW,
                           "k": k, "predicted_tube_entry_time_s": t_entry,
                           "orbit_time_s": orbit, "leg": f"layer {i + 1}"})
    scenarios = {MISSION_FILE: _mission(curve, k, direction, vehicle, speed, omega_max,
                                        [footprint.ground_m + z for z in alts], start,
                                        tube, t_entry, orbit)}
    return Plan(footprint=footprint, fit=fit, standoff=standoff, speed=speed,
                omega_max=omega_max, metrics=metrics, circle_metrics=cmetrics, start=start,
                initial_error_m=e0, gain=gain, layers=layer_rows, layer_source=source,
                vehicle=vehicle, direction=direction, tube=tube, scenarios=scenarios,
                notes=notes, status=status)


def _refuse(verts: np.ndarray, standoff: float, rmin: float, speed: float, max_excess: float,
            excess: float) -> None:
    """Raise the one-line error of a turn-rate limit that no curve within the excess meets,
    with the largest feasible V/ω_max found by bisection (to 1 %)."""
    free = fit_standoff_curve(verts, standoff, 0.0).metrics.max_excess_m
    if free > max_excess:
        raise ValueError(f"--max-excess: no circle, ellipse or Lamé curve keeps the distance "
                         f"within D + {max_excess:g} m even without a turn-rate limit (best "
                         f"excess {free:.2f} m)")
    lo, hi = 0.0, rmin
    while hi - lo > 0.01 * hi:
        mid = 0.5 * (lo + hi)
        if fit_standoff_curve(verts, standoff, mid).metrics.max_excess_m <= max_excess:
            lo = mid
        else:
            hi = mid
    raise ValueError(f"--omega-max: no curve with radius of curvature >= V/omega_max = "
                     f"{rmin:.2f} m keeps the distance within D + {max_excess:g} m (best excess "
                     f"{excess:.2f} m); the largest feasible V/omega_max is about {lo:.2f} m, "
                     f"i.e. omega_max >= {speed / max(lo, 1e-12):.3g} rad/s at {speed:g} m/s")


def climb_allowance(dz: float, tube: float, k_z: float, k_vz: float) -> float:
    """Time [s] an altitude loop z̈ = k_z (z_d − z) − k_vz ż (the OS4's, RotorPy's SE3) needs
    to bring an altitude step ``dz`` [m] within ``tube`` [m]: ln(|dz|/tube) over its slowest
    pole (the loop's real part when the poles are complex), plus 2 s; 0 for a step within the
    tube."""
    if abs(dz) <= tube:
        return 0.0
    disc = k_vz * k_vz - 4.0 * k_z
    slow = 0.5 * (k_vz - math.sqrt(disc)) if disc >= 0.0 else 0.5 * k_vz
    return math.log(abs(dz) / tube) / slow + 2.0


def _mission(curve: Curve, k: float, direction: str, vehicle: str, speed: float,
             omega_max: float, altitudes: list[float], start: tuple[float, float], tube: float,
             t_entry: float, orbit: float) -> dict[str, Any]:
    """The mission scenario: approach at the first layer, then one orbit per layer."""
    from glass_guidance.vehicles.os4 import OS4

    z0 = altitudes[0]
    gains = (OS4.k_z, OS4.k_vz)
    if vehicle == "os4":
        veh: dict[str, Any] = {"model": "os4", "speed": speed, "target_altitude": z0,
                               "omega_course_max": omega_max}
        pos = [start[0], start[1], z0]
        run: dict[str, Any] = {"tube": tube, "dt": 0.05}
    elif vehicle == "rotorpy":  # RotorPy's Hummingbird: its velocity loop, no course limit
        from glass_guidance.sim.rotorpy_flight import altitude_gains

        gains = altitude_gains("hummingbird")
        veh = {"model": "rotorpy", "speed": speed, "target_altitude": z0}
        pos = [start[0], start[1], z0]
        run = {"tube": tube}
    else:
        veh = {"model": "kinematic", "speed": speed}
        pos = [start[0], start[1]]
        run = {"tube": tube}
    legs: list[dict[str, Any]] = [{"name": "approach",
                                   "duration": float(math.ceil(1.2 * t_entry + 10.0))}]
    prev = z0
    for i, z in enumerate(altitudes):
        leg: dict[str, Any] = {"name": f"layer {i + 1}"}
        climb = 0.0
        if vehicle != "kinematic" and i > 0:
            leg["vehicle"] = {"target_altitude": z}
            climb = climb_allowance(z - prev, tube, *gains)
        leg["duration"] = float(math.ceil(climb + orbit + 1.0))
        legs.append(leg)
        prev = z
    return {"curve": curve_table(curve),
            "guidance": {"law": "glass", "k": k, "direction": direction},
            "vehicle": veh, "initial": {"position": pos}, "run": run, "leg": legs}


def write_plan(plan: Plan, out: Path, figure: bool = True) -> list[Path]:
    """Write ``plan.json``, ``plan.png`` and ``mission.toml`` into ``out``; return them.

    The mission is validated by the scenario parser before anything is written.
    """
    import tomli_w

    from glass_guidance.io.scenario import parse_scenario
    from glass_guidance.io.writers import write_figure_safely, write_json, write_text

    texts = {}
    for name, data in plan.scenarios.items():
        parse_scenario(data, name)  # raises ScenarioError (one line) if glass run would
        zs = ", ".join(f"{ly['altitude_abs_m']:.2f}" for ly in plan.layers)
        header = (f"# glass plan: the inspection mission ({plan.vehicle}"
                  f"{', planar: altitude not modelled' if plan.vehicle == 'kinematic' else ''}): "
                  "approach from the start, GLASS onto the standoff curve, then one orbit at\n"
                  f"# each layer (altitudes {zs} m); `glass run` flies it and reports each "
                  "leg's metrics\n")
        texts[name] = header + tomli_w.dumps(data)
    out = Path(out)
    files = [write_json(plan.as_dict(), out / "plan.json")]
    for name, text in texts.items():
        files.append(write_text(text, out / name))
    if figure:
        from glass_guidance.plots.plan import plan_figure

        fig = write_figure_safely(lambda: plan_figure(plan), out / "plan.png")
        if fig is not None:
            files.append(fig)
    return files
