"""Run a comparison: set each law's gain (matched or tuned), simulate all laws from all starts.

Every (law, start) pair gives exactly one row of the tidy table, whatever happens: a law that is
undefined at the start (arcsine near the centre) is a row with status ``infeasible``, one that
never reaches the tube is ``no-tube-entry``, one whose simulation raised is ``error`` with the
message in ``message``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from glass_guidance.analysis.tuning import RATE_METHOD, tune_law
from glass_guidance.compare.size import check_compare_size
from glass_guidance.compare.spec import CompareSpec
from glass_guidance.core.interrupts import interrupts_outside_compiled_code, raise_if_interrupt
from glass_guidance.io.scenario import ScenarioError
from glass_guidance.laws.base import GuidanceLaw
from glass_guidance.laws.registry import (
    LAW_INFO,
    law_gain,
    make_law,
    matched_law,
    near_orbit_rate,
)
from glass_guidance.sim.result import SimResult
from glass_guidance.sim.simulate import simulate

__all__ = ["CompareResult", "run_compare", "write_compare", "select_gains", "TABLE_COLUMNS",
           "WIND_COLUMNS", "wind_summary_table", "wind_summary_markdown", "in_wind"]

TABLE_COLUMNS = (
    "law", "gain_mode", "gain_name", "gain", "near_orbit_rate_1_s", "vehicle", "start",
    "x0_m", "y0_m", "range0_m", "bearing0_deg", "heading0_deg", "course0_deg",
    "tube_entry_time_s", "tube_last_exit_time_s", "peak_turn_rate_rad_s", "saturated_fraction",
    "path_length_m", "turn_effort_rad2_s", "steady_state_error_m", "final_error_m", "status",
    "sim_status", "message",
)
#: columns a comparison with a ``[wind]`` section adds after ``vehicle``
WIND_COLUMNS = ("wind_case", "wind_speed_m_s", "wind_direction_deg", "wind_correction")


@dataclass
class CompareResult:
    """Output of :func:`run_compare`.

    Attributes
    ----------
    spec : CompareSpec
        The validated compare file.
    table : pandas.DataFrame
        One row per law × start, columns :data:`TABLE_COLUMNS` (SI units, degrees where named).
    gains : pandas.DataFrame
        One row per law: gain used, how it was chosen, near-orbit rate, tuning outcome.
    showcase : dict
        Law name -> recorded :class:`SimResult` from the showcase start (for the figures).
    info : dict
        Gain mode, matched rate or turn-rate limit, vehicle, tube.
    """

    spec: CompareSpec
    table: pd.DataFrame
    gains: pd.DataFrame
    showcase: dict[str, SimResult] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)


def _omega_max(spec: CompareSpec, vehicle) -> float:
    w = spec.gains.omega_max
    if w is None:
        w = float(vehicle.turn_rate_limit())
        if not math.isfinite(w):
            raise ScenarioError(f"{spec.source}: gains.omega_max: required in tuned mode when the "
                                "vehicle has no turn-rate limit")
    return float(w)


def select_gains(spec: CompareSpec, progress: Any = None) -> tuple[dict[str, GuidanceLaw],
                                                                      pd.DataFrame, dict]:
    """Build each selected law with its gain per the ``[gains]`` mode.

    Returns the laws, a per-law gain table and an info dict.
    """
    curve = spec.curve.build()  # type: ignore[attr-defined]
    vehicle = spec.vehicle.build()  # type: ignore[attr-defined]
    speed = float(vehicle.speed)
    s = spec.laws.sign
    g = spec.gains
    starts = spec.starts_table()
    laws: dict[str, GuidanceLaw] = {}
    rows = []
    info: dict[str, Any] = {"gain_mode": g.mode, "speed": speed}
    if g.mode == "matched":
        if g.rate is not None:
            rho = float(g.rate)
            info["matched_rate_source"] = "gains.rate"
        else:
            ref_params = dict(spec.laws.params.get(g.reference, {}))
            ref_params[LAW_INFO[g.reference].gain] = float(g.reference_gain)  # type: ignore
            try:
                ref = make_law(g.reference, curve, s, **ref_params)
            except ValueError as exc:
                raise ScenarioError(f"{spec.source}: gains.reference_gain: {exc}") from None
            rho = near_orbit_rate(ref, speed)
            info["matched_rate_source"] = f"{g.reference} {LAW_INFO[g.reference].gain} = " \
                                          f"{g.reference_gain:g}"
        info["matched_rate_1_s"] = rho
    else:
        wmax = _omega_max(spec, vehicle)
        info["omega_max_rad_s"] = wmax
        info["objective"] = g.objective
    for name in spec.laws.names:
        params = dict(spec.laws.params.get(name, {}))
        if name not in g.fixed:
            params.pop(LAW_INFO[name].gain, None)
        try:
            if name in g.fixed:
                law = make_law(name, curve, s, **params)
                row = {"law": name, "gain_mode": "fixed", "feasible_under_limit": None,
                       "tune_tube_time_s": math.nan, "tune_peak_turn_rate_rad_s": math.nan,
                       "rate_method": ""}
            elif g.mode == "matched":
                law = matched_law(name, curve, s, rho, speed, **params)
                row = {"law": name, "gain_mode": "matched", "feasible_under_limit": None,
                       "tune_tube_time_s": math.nan, "tune_peak_turn_rate_rad_s": math.nan,
                       "rate_method": ""}
            else:
                base = make_law(name, curve, s, **params)
                pos = np.column_stack([starts["x"], starts["y"]])
                crs: Any = starts["course"]
                if not base.rate_native:  # ideal course law: the heading does not matter
                    pos = np.unique(pos, axis=0)
                    crs = None
                res = tune_law(base, speed, wmax, pos, crs, tube=g.tube or spec.run.tube,
                               t_final=g.t_final or spec.run.t_final, dt=g.dt,
                               objective=g.objective)
                law = res.law
                row = {"law": name, "gain_mode": "tuned", "feasible_under_limit": res.feasible,
                       "tune_tube_time_s": res.tube_time_s,
                       "tune_peak_turn_rate_rad_s": res.peak_turn_rate_rad_s,
                       "rate_method": RATE_METHOD[base.rate_native]}
        except ValueError as exc:
            raise ScenarioError(f"{spec.source}: laws.params.{name}: {exc}") from None
        laws[name] = law
        row.update({"gain_name": LAW_INFO[name].gain, "gain": law_gain(law),
                    "gain_unit": LAW_INFO[name].gain_unit,
                    "near_orbit_rate_1_s": near_orbit_rate(law, speed),
                    "rate_native": law.rate_native, "params": str(law.describe())})
        rows.append(row)
        if progress is not None:
            progress(f"gain {name}")
    return laws, pd.DataFrame(rows), info


def _rows_for(name, law, spec, vehicle, starts, res: SimResult | None, err: str | None):
    n = len(starts["x"])
    mode = "fixed" if name in spec.gains.fixed else spec.gains.mode
    out = pd.DataFrame({
        "law": name, "gain_mode": mode, "gain_name": LAW_INFO[name].gain,
        "gain": law_gain(law), "near_orbit_rate_1_s": near_orbit_rate(law, vehicle.speed),
        "vehicle": vehicle.name, "start": np.arange(n), "x0_m": starts["x"],
        "y0_m": starts["y"], "range0_m": starts["range_m"], "bearing0_deg": starts["bearing_deg"],
        "heading0_deg": starts["heading_deg"],
    })
    if res is None:
        out["course0_deg"] = np.degrees(starts["course"])
        for c in TABLE_COLUMNS:
            if c not in out:
                out[c] = math.nan
        out["status"] = "error"
        out["sim_status"] = "error"
        out["message"] = err
        return out[list(TABLE_COLUMNS)]
    m = res.metrics
    out["course0_deg"] = np.degrees(res.info.extra["course0"])
    for c in ("tube_entry_time_s", "tube_last_exit_time_s", "peak_turn_rate_rad_s",
              "saturated_fraction", "path_length_m", "turn_effort_rad2_s",
              "steady_state_error_m", "final_error_m"):
        out[c] = m[c].to_numpy()
    sim = m["status"].to_numpy().astype(object)
    status = sim.copy()
    never = (sim == "ok") & ~np.isfinite(out["tube_entry_time_s"].to_numpy())
    status[never] = "no-tube-entry"
    out["status"] = status
    out["sim_status"] = sim
    msg = np.full(n, "", dtype=object)
    msg[sim == "infeasible"] = "law undefined (returned NaN) at or after the start"
    msg[never] = f"did not enter the {spec.run.tube:g} m tube in {spec.run.t_final:g} s"
    out["message"] = msg
    return out[list(TABLE_COLUMNS)]


def _simulate(law, vehicle, starts, spec, record=False, idx=None):
    pos = np.column_stack([starts["x"], starts["y"]])
    crs = starts["course"]
    if idx is not None:
        pos, crs = pos[idx:idx + 1], crs[idx:idx + 1]
    with np.errstate(invalid="ignore"):
        res = simulate(law, vehicle, pos, crs, t_final=spec.run.t_final, tube=spec.run.tube,
                       dt=spec.run.dt, record=record, record_dt=0.1 if record else None,
                       steady_window=spec.run.steady_window)
    cmd = law.command(pos[:, 0], pos[:, 1], None, vehicle.speed).course
    res.info.extra["course0"] = np.where(np.isnan(crs), cmd, crs)
    return res


def in_wind(law: GuidanceLaw, vehicle: Any, wind: tuple[float, float],
            correction: bool = True) -> tuple[GuidanceLaw, Any]:
    """The law and vehicle in a known steady wind ``wind`` (w_x, w_y) [m/s].

    The vehicle drifts with it (its ``wind`` field, added to any drift it already has); a law
    with a ``wind`` field (GLASS, NPFG) is told the wind when the vehicle flies a heading through
    the air mass (``air_relative``), GLASS with its correction on or off per ``correction``.
    Laws without one (L1 and the other baselines: ground velocity only) and multirotors (whose
    course is the ground velocity) are left as they are.
    """
    drift = tuple(float(v) for v in vehicle.wind)
    vehicle = dataclasses.replace(vehicle, wind=(drift[0] + wind[0], drift[1] + wind[1],
                                                 *drift[2:]))
    names = {f.name for f in dataclasses.fields(law)}
    if "wind" in names and getattr(type(vehicle), "air_relative", False):
        extra = {"wind_correction": bool(correction)} if "wind_correction" in names else {}
        law = dataclasses.replace(law, wind=tuple(wind), **extra)  # type: ignore[call-arg,arg-type]
    return law, vehicle


@interrupts_outside_compiled_code()
def run_compare(spec: CompareSpec, progress: bool = False) -> CompareResult:
    """Run the comparison described by ``spec`` (see :mod:`glass_guidance.compare.spec`).

    With a ``[wind]`` section every law flies every start in every wind case (gains chosen in
    calm air); the table then has the :data:`WIND_COLUMNS` and the showcase is flown in the
    last (strongest) wind case.

    Raises
    ------
    StudySizeError
        More than 10^7 runs (starts × laws × wind cases), before any start is made.
    """
    cases = spec.wind_cases()
    check_compare_size(spec.starts, len(spec.laws.names) * len(cases), spec.source)
    calm = spec.vehicle.build()  # type: ignore[attr-defined]
    starts = spec.starts_table()
    bar = None
    if progress:
        from tqdm.auto import tqdm

        n_work = len(spec.laws.names) * (1 + len(cases))  # gain selection + simulations
        bar = tqdm(total=n_work, desc="compare", unit="step")
    tick = (lambda label: (bar.set_postfix_str(label), bar.update(1))) if bar else None
    laws, gains, info = select_gains(spec, tick)
    frames = []
    showcase: dict[str, SimResult] = {}
    correction = spec.wind.correction if spec.wind is not None else True
    for icase, (wspeed, wdir) in enumerate(cases):
        last = icase == len(cases) - 1
        for name, calm_law in laws.items():
            law, vehicle = calm_law, calm
            if spec.wind is not None:
                law, vehicle = in_wind(calm_law, calm, spec.wind.velocity(wspeed, wdir),
                                       correction)
            try:
                res = _simulate(law, vehicle, starts, spec)
                rows = _rows_for(name, law, spec, vehicle, starts, res, None)
                if last:
                    showcase[name] = _simulate(law, vehicle, starts, spec, record=True,
                                               idx=spec.starts.showcase)
            except Exception as exc:  # noqa: BLE001 - becomes a row with status "error"
                raise_if_interrupt(exc)
                rows = _rows_for(name, law, spec, vehicle, starts, None,
                                 f"{type(exc).__name__}: {str(exc).splitlines()[0]}")
            if spec.wind is not None:
                at = list(rows.columns).index("vehicle") + 1
                knows = bool(getattr(law, "wind_correction", True)
                             and "wind" in {f.name for f in dataclasses.fields(law)}
                             and tuple(law.wind) != (0.0, 0.0))  # type: ignore[attr-defined]
                for j, (col, val) in enumerate(zip(WIND_COLUMNS,
                                                   (icase, wspeed, wdir, knows), strict=True)):
                    rows.insert(at + j, col, val)
            frames.append(rows)
            if tick:
                tick(f"simulate {name}" + (f" in wind {wspeed:g} m/s {wdir:g} deg"
                                           if spec.wind is not None else ""))
    vehicle = calm
    if bar is not None:
        bar.close()
    if spec.wind is not None:
        info["wind_cases"] = [{"speed_m_s": v, "direction_deg": a} for v, a in cases]
        info["wind_correction"] = correction
    info.update({"vehicle": vehicle.describe(), "ideal_course": bool(vehicle.ideal_course),
                 "tube_m": spec.run.tube,
                 "t_final_s": spec.run.t_final, "n_starts": len(starts["x"]),
                 "direction": spec.laws.direction, "showcase_start": spec.starts.showcase,
                 "curve": spec.to_dict()["curve"]})
    return CompareResult(spec=spec, table=pd.concat(frames, ignore_index=True), gains=gains,
                         showcase=showcase, info=info)


def write_compare(result: CompareResult, out_dir: str | Path, figures: bool = True) -> list[Path]:
    """Write ``results.parquet``, ``results.csv``, ``gains.csv``, ``summary.md``,
    ``compare.toml`` (resolved input) and, if asked, the figures into ``out_dir``.

    The data files come first; a figure that cannot be drawn is skipped with a
    :class:`~glass_guidance.io.writers.FigureWarning` (and ``summary.md`` then shows none).
    """
    import tomli_w

    from glass_guidance.compare.summary import summary_markdown
    from glass_guidance.io.writers import write_csv, write_parquet, write_text

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [write_parquet(result.table, out / "results.parquet"),
             write_csv(result.table, out / "results.csv"),
             write_csv(result.gains, out / "gains.csv"),
             write_text(tomli_w.dumps(result.spec.to_dict()), out / "compare.toml")]
    if figures:
        from glass_guidance.io.writers import write_figure_safely
        from glass_guidance.plots.compare import distribution_figure, trajectories_figure

        drawn = [write_figure_safely(lambda: trajectories_figure(result),
                                     out / "trajectories.png"),
                 write_figure_safely(lambda: distribution_figure(result),
                                     out / "distributions.png")]
        files += [f for f in drawn if f is not None]
        figures = all(f is not None for f in drawn)
    text = summary_markdown(result, figures=figures)
    if result.spec.wind is not None:
        files.append(write_csv(wind_summary_table(result.table), out / "wind_summary.csv"))
        text += "\n" + wind_summary_markdown(result)
    files.append(write_text(text, out / "summary.md"))
    return files


def wind_summary_table(table: pd.DataFrame) -> pd.DataFrame:
    """Per law and wind case (a table with :data:`WIND_COLUMNS`): runs, tube entries, median
    tube-entry time [s] over the runs that entered, and median and largest steady error [m]
    over the runs that ran to the end."""
    rows = []
    keys = ["law", "wind_case", "wind_speed_m_s", "wind_direction_deg", "wind_correction"]
    for key, grp in table.groupby(keys, sort=False):
        entry = grp["tube_entry_time_s"].to_numpy(float)
        ran = grp[grp["status"].isin(("ok", "no-tube-entry"))]
        ess = ran["steady_state_error_m"].to_numpy(float)
        ess = ess[np.isfinite(ess)]
        fin = entry[np.isfinite(entry)]
        rows.append({**dict(zip(keys, key, strict=True)), "runs": len(grp),
                     "entered": int(fin.size),
                     "tube_time_median_s": float(np.median(fin)) if fin.size else math.nan,
                     "steady_error_median_m": float(np.median(ess)) if ess.size else math.nan,
                     "steady_error_max_m": float(np.max(ess)) if ess.size else math.nan})
    return pd.DataFrame(rows)


def wind_summary_markdown(result: CompareResult) -> str:
    """A Markdown section: tube time and steady error per law and wind case."""
    tab = wind_summary_table(result.table)
    corr = result.info.get("wind_correction", True)
    lines = ["## In wind", "",
             "Each law from every start in each steady wind case (direction: where the wind "
             "blows toward, CCW from East), gains as chosen in calm air. GLASS "
             + ("corrects for the known wind (heading through the wind triangle)" if corr
                else "is flown uncorrected (wind_correction = false)")
             + "; NPFG knows the wind (PX4's wind triangle and bearing feasibility); the other "
             "baselines (L1 as ArduPlane has it) see only the ground velocity. Steady error: "
             "mean |e| over the final window.", "",
             "| law | wind [m/s] | toward [deg] | entered | tube time median [s] | "
             "steady error median [m] | max [m] |", "|---|---|---|---|---|---|---|"]

    def f(v: float, fmt: str) -> str:
        return "–" if not math.isfinite(v) else format(v, fmt)

    for _, r in tab.iterrows():
        lines.append(f"| {r['law']} | {r['wind_speed_m_s']:g} | {r['wind_direction_deg']:g} | "
                     f"{r['entered']}/{r['runs']} | {f(r['tube_time_median_s'], '.3f')} | "
                     f"{f(r['steady_error_median_m'], '.3g')} | "
                     f"{f(r['steady_error_max_m'], '.3g')} |")
    return "\n".join(lines) + "\n"
