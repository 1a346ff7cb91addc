"""Run one scenario: build law and vehicle, simulate, summarise; and write its files.

This is the Python API behind ``glass run``::

    from glass_guidance import load_scenario, run_scenario, write_run
    result = run_scenario(load_scenario("examples/table2_outside_k0.02.toml"))
    print(result.summary["tube_entry_time_s"])
    write_run(result, "out/run1")
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import tomli_w

from glass_guidance.core.interrupts import interrupts_outside_compiled_code
from glass_guidance.io.scenario import Scenario
from glass_guidance.io.writers import write_csv, write_figure_safely, write_json, write_text
from glass_guidance.laws.base import GuidanceLaw
from glass_guidance.sim.external import fly_external
from glass_guidance.sim.result import SUMMARY_METRICS, RunTimeSeries, SimResult
from glass_guidance.sim.simulate import simulate
from glass_guidance.vehicles.base import Vehicle

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["ScenarioResult", "run_scenario", "write_run", "closed_form_summary",
           "SUMMARY_METRICS"]


def closed_form_summary(law: GuidanceLaw, vehicle: Vehicle, speed: float, e0: float, d0: float,
                        tube: float) -> dict[str, Any]:
    """The law's closed-form tube-entry time and what it is the closed form of.

    Returns ``analytic_tube_entry_time_s`` (``None`` where the law has none),
    ``analytic_model`` (the model it solves) and ``analytic_applies``: whether the vehicle
    that flew is that model (ideal kinematics: χ = χ_d at constant speed). For any other
    vehicle the closed form is a reference, not a prediction of the flown time.
    """
    t = float(law.closed_form_tube_time(speed, e0, d0, tube))
    ok = math.isfinite(t)
    out: dict[str, Any] = {
        "analytic_tube_entry_time_s": t if ok else None,
        "analytic_model": law.closed_form_model if ok else None,
        "analytic_applies": bool(ok and vehicle.ideal_course and not law.rate_native)}
    if not ok and math.isfinite(e0):
        try:
            bounds = law.closed_form_tube_time_bounds(speed, e0, tube)
        except ValueError:
            bounds = None
        if bounds is not None:  # e.g. GLASS in a known wind: between the forms at V ± |w|
            out["analytic_tube_entry_time_bounds_s"] = [float(bounds[0]), float(bounds[1])]
            out["analytic_model"] = law.closed_form_model
    return out


@dataclass
class ScenarioResult:
    """Outcome of :func:`run_scenario`.

    Attributes
    ----------
    scenario : Scenario
        The validated scenario that was run.
    summary : dict
        Named metrics in SI units (``None``/NaN where undefined), see ``SUMMARY_METRICS``.
    series : RunTimeSeries
        The recorded samples by column (``result.series["e"]`` is an array).
    timeseries : pandas.DataFrame
        (property) The same samples as a DataFrame, one row per sample (made on first use).
    sim : SimResult or None
        The raw simulation result (None for a vehicle flown by another simulator).
    law, vehicle :
        The objects built from the scenario.
    """

    scenario: Scenario
    summary: dict[str, Any]
    series: RunTimeSeries
    sim: SimResult | None
    law: GuidanceLaw
    vehicle: Vehicle

    def __post_init__(self) -> None:
        if not isinstance(self.series, RunTimeSeries):  # a DataFrame or a mapping of columns
            self.series = RunTimeSeries(self.series)

    @property
    def timeseries(self) -> pd.DataFrame:
        """The recorded samples as a DataFrame (one row per sample)."""
        return self.series.to_pandas()


@interrupts_outside_compiled_code()
def run_scenario(scenario: Scenario) -> ScenarioResult:
    """Simulate a validated scenario and summarise it."""
    law, vehicle = scenario.build()
    pos, course = scenario.start()
    run = scenario.run
    cx, cy = law.curve.center
    d0 = math.hypot(pos[0] - cx, pos[1] - cy)
    if scenario.piecewise:
        return _run_piecewise(scenario, d0)
    if vehicle.external:
        return _run_external(scenario, law, vehicle, pos, d0)
    sim = simulate(law, vehicle, pos[None, :], None if course is None else [course],
                   t_final=run.t_final, tube=run.tube, dt=run.dt, record=True,
                   record_dt=run.record_dt, steady_window=run.steady_window,
                   noise_std=run.position_noise_std)
    summary: dict[str, Any] = {name: float(sim.metric(name)[0]) for name in SUMMARY_METRICS}
    summary["status"] = str(sim.metric("status")[0])
    _describe_run(summary, law, vehicle, d0, run.tube, sim.info.dt,
                  {am.name: float(sim.metric(am.name)[0]) for am in vehicle.aux_metrics})
    ts = sim.run(0)
    if scenario.curve.velocity is not None:  # positions in the world, too
        off = scenario.centre_offset(ts["t"])
        cols = {name: ts[name] for name in ts.columns}
        cols.update(x_world=cols["x"] + off[:, 0], y_world=cols["y"] + off[:, 1])
        ts = RunTimeSeries(cols)
    return ScenarioResult(scenario, _finish(summary, law, vehicle), ts, sim, law, vehicle)


def _describe_run(summary: dict[str, Any], law: GuidanceLaw, vehicle: Vehicle, d0: float,
                  tube: float, dt: float, aux: dict[str, float] | None = None) -> None:
    """Add what every run's summary says besides its metrics: the closed form, the tube, the
    step, the turn-rate limit, the vehicle's ``aux`` metrics (if given) and its labels."""
    e0 = summary.get("initial_error_m")
    summary.update(closed_form_summary(law, vehicle, vehicle.speed,
                                       math.nan if e0 is None else e0, d0, tube))
    summary["tube_m"] = tube
    summary["dt_s"] = dt
    summary["turn_rate_limit_rad_s"] = vehicle.turn_rate_limit()
    summary.update(aux or {})
    summary.update(vehicle.summary_labels())


def _run_piecewise(scenario: Scenario, d0: float) -> ScenarioResult:
    """A flight that changes along the way, flown piece by piece (:mod:`.piecewise`)."""
    from glass_guidance.run import piecewise as pw

    if scenario.build()[1].external:  # legs only: flown by the other simulator, chained
        summary, ts, law, vehicle = pw.fly_external_legs(scenario)
        _describe_run(summary, law, vehicle, d0, scenario.run.tube, vehicle.default_dt())
        return ScenarioResult(scenario, _finish(summary, law, vehicle), RunTimeSeries(ts), None,
                              law, vehicle)
    flight, legs, law, vehicle = pw.fly_piecewise(scenario)
    summary = pw.flight_metrics(flight, law, vehicle, scenario)
    if scenario.estimates_wind(law, vehicle):  # the closed form of the true wind
        assert scenario.wind is not None
        wx, wy = scenario.wind.velocity
        law, _ = legs[0][1].build(law_wind=(wx, wy))
    _describe_run(summary, law, vehicle, d0, scenario.run.tube, flight.dt)
    summary["pieces"] = flight.pieces
    if np.any(np.isfinite(flight.wind_estimate)):
        summary["final_wind_estimate_m_s"] = [float(v) for v in flight.wind_estimate[-1]]
    summary["legs"] = pw.leg_summaries(flight, legs, scenario)
    moving = scenario.track is not None or scenario.curve.velocity is not None
    ts = pw.timeseries(flight, scenario.run.record_dt, float(vehicle.speed), moving)
    return ScenarioResult(scenario, _finish(summary, law, vehicle), RunTimeSeries(ts), None, law,
                          vehicle)


def _finish(summary: dict[str, Any], law: GuidanceLaw, vehicle: Vehicle) -> dict[str, Any]:
    summary["law"] = law.describe()
    summary["vehicle"] = vehicle.describe()
    for k, v in list(summary.items()):
        if isinstance(v, float) and not math.isfinite(v):
            summary[k] = None
    return summary


def _run_external(scenario: Scenario, law: GuidanceLaw, vehicle: Vehicle, pos: Any,
                  d0: float) -> ScenarioResult:
    """A vehicle flown by another simulator: fly it, then evaluate the flown trajectory."""
    run = scenario.run
    if run.position_noise_std > 0.0:
        raise ValueError(f"{scenario.source}: run.position_noise_std: not supported by vehicle "
                         f"model {vehicle.name!r}")
    summary, ts = fly_external(law, vehicle, pos, run.t_final, tube=run.tube,
                               steady_window=run.steady_window)
    _describe_run(summary, law, vehicle, d0, run.tube, vehicle.default_dt())
    return ScenarioResult(scenario, _finish(summary, law, vehicle), RunTimeSeries(ts), None, law,
                          vehicle)


def write_run(result: ScenarioResult, out_dir: str | Path, figure: bool = True) -> list[Path]:
    """Write ``summary.json``, ``timeseries.csv``, ``figure.png`` and ``scenario.toml``, and for
    a vehicle with altitude/attitude/rotor channels (OS4, RotorPy) ``figure_6dof.png``.

    The data files come first; a figure that cannot be drawn is skipped with a
    :class:`~glass_guidance.io.writers.FigureWarning` (it is then not in the returned list).
    """
    out = Path(out_dir)
    written = [
        write_json(result.summary, out / "summary.json"),
        write_csv(result.series, out / "timeseries.csv"),
        write_text(tomli_w.dumps(result.scenario.to_dict()), out / "scenario.toml"),
    ]
    if figure:
        from glass_guidance.plots import has_vehicle_states, scenario_figure, vehicle_state_figure

        title = Path(result.scenario.source).name
        if result.scenario.track is not None or result.scenario.curve.velocity is not None:
            title += " (positions in the frame moving with the curve's centre)"
        fig = write_figure_safely(lambda: scenario_figure(
            result.series, result.law.curve, tube=result.scenario.run.tube,
            omega_max=result.vehicle.turn_rate_limit(), title=title), out / "figure.png")
        if fig is not None:
            written.append(fig)
        desc = result.vehicle.describe()
        if has_vehicle_states(result.series, desc):  # altitude, attitude, rotors
            states = write_figure_safely(lambda: vehicle_state_figure(
                result.series, desc, title=Path(result.scenario.source).name),
                out / "figure_6dof.png")
            if states is not None:
                written.append(states)
    return written
