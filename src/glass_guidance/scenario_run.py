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
from typing import Any

import pandas as pd
import tomli_w

from glass_guidance.analysis.closed_form import arcsine_tube_time, tube_entry_time
from glass_guidance.io.scenario import Scenario
from glass_guidance.io.writers import write_csv, write_figure, write_json, write_text
from glass_guidance.laws.arcsine import Arcsine
from glass_guidance.laws.base import GuidanceLaw
from glass_guidance.laws.glass import Glass
from glass_guidance.sim.result import SimResult
from glass_guidance.sim.simulate import simulate
from glass_guidance.vehicles.base import Vehicle

__all__ = ["ScenarioResult", "run_scenario", "write_run", "analytic_tube_entry_time"]

SUMMARY_METRICS = (
    "tube_entry_time_s", "tube_last_exit_time_s", "tube_settle_time_s", "initial_error_m",
    "final_error_m", "steady_state_error_m", "peak_turn_rate_rad_s", "saturated_fraction",
    "path_length_m", "turn_effort_rad2_s", "min_range_m", "max_range_m", "end_time_s",
)


def analytic_tube_entry_time(law: GuidanceLaw, speed: float, e0: float, d0: float,
                             tube: float) -> float | None:
    """Closed-form tube-entry time for the law, where one exists (else ``None``).

    GLASS (corrected sign): Theorem 3, any curve. Arcsine: the errata's closed form from an
    outside start with a converging gain (k_D < 0). Both assume ideal kinematics.
    """
    if isinstance(law, Glass) and not law.paper_sign:
        return float(tube_entry_time(e0, law.k, speed, tube))
    if isinstance(law, Arcsine) and d0 - law.curve.radius > tube and law.k < 0:
        return arcsine_tube_time(d0, law.curve.radius, law.k, speed, tube)
    return None


@dataclass
class ScenarioResult:
    """Outcome of :func:`run_scenario`.

    Attributes
    ----------
    scenario : Scenario
        The validated scenario that was run.
    summary : dict
        Named metrics in SI units (``None``/NaN where undefined), see ``SUMMARY_METRICS``.
    timeseries : pandas.DataFrame
        One row per recorded sample.
    sim : SimResult
        The raw simulation result.
    law, vehicle :
        The objects built from the scenario.
    """

    scenario: Scenario
    summary: dict[str, Any]
    timeseries: pd.DataFrame
    sim: SimResult
    law: GuidanceLaw
    vehicle: Vehicle


def run_scenario(scenario: Scenario) -> ScenarioResult:
    """Simulate a validated scenario and summarise it."""
    law, vehicle = scenario.build()
    pos, course = scenario.start()
    run = scenario.run
    sim = simulate(law, vehicle, pos[None, :], None if course is None else [course],
                   t_final=run.t_final, tube=run.tube, dt=run.dt, record=True,
                   record_dt=run.record_dt, steady_window=run.steady_window)
    row = sim.metrics.iloc[0]
    summary: dict[str, Any] = {name: float(row[name]) for name in SUMMARY_METRICS}
    summary["status"] = str(row["status"])
    cx, cy = law.curve.center
    d0 = math.hypot(pos[0] - cx, pos[1] - cy)
    summary["analytic_tube_entry_time_s"] = analytic_tube_entry_time(
        law, vehicle.speed, summary["initial_error_m"], d0, run.tube)
    summary["tube_m"] = run.tube
    summary["dt_s"] = sim.info["dt"]
    summary["turn_rate_limit_rad_s"] = vehicle.turn_rate_limit()
    summary.update(vehicle.extra_summary(sim, 0))
    summary["law"] = law.describe()
    summary["vehicle"] = vehicle.describe()
    for k, v in list(summary.items()):
        if isinstance(v, float) and not math.isfinite(v):
            summary[k] = None
    return ScenarioResult(scenario, summary, sim.run(0).to_pandas(), sim, law, vehicle)


def write_run(result: ScenarioResult, out_dir: str | Path, figure: bool = True) -> list[Path]:
    """Write ``summary.json``, ``timeseries.csv``, ``figure.png`` and ``scenario.toml``."""
    out = Path(out_dir)
    written = [
        write_json(result.summary, out / "summary.json"),
        write_csv(result.timeseries, out / "timeseries.csv"),
        write_text(tomli_w.dumps(result.scenario.to_dict()), out / "scenario.toml"),
    ]
    if figure:
        from glass_guidance.plots import scenario_figure

        fig = scenario_figure(result.sim.run(0), result.law.curve,
                              tube=result.scenario.run.tube,
                              omega_max=result.vehicle.turn_rate_limit(),
                              title=Path(result.scenario.source).name)
        written.append(write_figure(fig, out / "figure.png"))
    return written
