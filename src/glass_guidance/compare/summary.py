"""Markdown summary of a comparison: per-law medians, 95th percentiles and tube-entry counts."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from glass_guidance.plots.labels import plain

__all__ = ["summary_table", "summary_markdown"]


def _q(x: np.ndarray, q: float) -> float:
    x = x[np.isfinite(x)]
    return float(np.quantile(x, q)) if x.size else math.nan


def summary_table(table: pd.DataFrame) -> pd.DataFrame:
    """Per-law statistics of a compare table (one row per law, in table order).

    Tube-entry statistics are over the runs that entered the tube; turn rate, saturation, effort
    and steady error over the runs that ran to the end (status ``ok`` or ``no-tube-entry``;
    runs stopped as ``infeasible``/``reached-centre``/``error`` are only counted).
    """
    rows = []
    for name, grp_all in table.groupby("law", sort=False):
        entry = grp_all["tube_entry_time_s"].to_numpy(float)
        counts = grp_all["status"].value_counts()
        grp = grp_all[grp_all["status"].isin(("ok", "no-tube-entry"))]  # ran to the end
        peak = grp["peak_turn_rate_rad_s"].to_numpy(float)
        rows.append({
            "law": name, "gain_name": grp_all["gain_name"].iloc[0],
            "gain": grp_all["gain"].iloc[0],
            "near_orbit_rate_1_s": grp_all["near_orbit_rate_1_s"].iloc[0], "runs": len(grp_all),
            "entered": int(np.isfinite(entry).sum()),
            "entered_fraction": float(np.isfinite(entry).mean()),
            "tube_time_median_s": _q(entry, 0.5), "tube_time_p95_s": _q(entry, 0.95),
            "peak_turn_rate_median_rad_s": _q(peak, 0.5),
            "peak_turn_rate_p95_rad_s": _q(peak, 0.95),
            "saturated_fraction_median": _q(grp["saturated_fraction"].to_numpy(float), 0.5),
            "turn_effort_median_rad2_s": _q(grp["turn_effort_rad2_s"].to_numpy(float), 0.5),
            "steady_error_median_m": _q(grp["steady_state_error_m"].to_numpy(float), 0.5),
            "statuses": ", ".join(f"{k} {v}" for k, v in counts.items()),
        })
    return pd.DataFrame(rows)


def _f(v: Any, fmt: str = ".3f") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return format(v, fmt)


def summary_markdown(result: Any, figures: bool = True) -> str:
    """The comparison's Markdown summary (gain mode named, medians/p95 per law, entry counts)."""
    info = result.info
    tab = summary_table(result.table)
    veh = info["vehicle"]
    lines = [f"# Comparison of {len(tab)} guidance laws from {info['n_starts']} starts", ""]
    if info["gain_mode"] == "matched":
        lines.append(f"**Gains: matched** — every law has the same near-orbit linear convergence "
                     f"rate ρ = {info['matched_rate_1_s']:.5g} 1/s "
                     f"({info['matched_rate_source']}).")
    else:
        lines.append(f"**Gains: tuned** — each law's best gain (objective: {info['objective']} "
                     f"tube-entry time over the starts) whose commanded turn rate along its ideal "
                     f"kinematic trajectories never exceeds ω_max = {info['omega_max_rad_s']:g} "
                     f"rad/s. Turn rate: course laws — closed-form χ̇_d along the ideal "
                     f"trajectory; rate-native laws — commanded ω = a_lat/V.")
    fixed = [n for n, m in zip(result.gains["law"], result.gains["gain_mode"], strict=True)
             if m == "fixed"]
    if fixed:
        lines.append(f"Fixed gains (as given, not {info['gain_mode']}): {', '.join(fixed)}.")
    if info.get("ideal_course"):
        lines.append("On this ideal-kinematics vehicle a course law follows χ_d instantly, so the "
                     "initial heading does not matter for it; rate-native laws (l1, npfg) start "
                     "from the given heading and turn at their (unbounded) ω_cmd. Use the "
                     "course-loop vehicle for a like-for-like heading comparison.")
    lines += ["", f"Vehicle: {plain(veh)}. Curve: {plain(info['curve'])}. "
              f"Direction: {info['direction']}. "
              f"Tube ε = {info['tube_m']:g} m, horizon {info['t_final_s']:g} s.", ""]
    lines += ["| law | gain | ρ [1/s] | entered tube | tube time median [s] | p95 [s] | "
              "peak turn rate median [rad/s] | p95 [rad/s] | saturated (median) | "
              "∫ω² dt median [rad²/s] | statuses |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in tab.iterrows():
        lines.append(
            f"| {r['law']} | {r['gain_name']} = {r['gain']:.5g} | {r['near_orbit_rate_1_s']:.4g} "
            f"| {r['entered']}/{r['runs']} ({100 * r['entered_fraction']:.0f} %) "
            f"| {_f(r['tube_time_median_s'])} | {_f(r['tube_time_p95_s'])} "
            f"| {_f(r['peak_turn_rate_median_rad_s'], '.4f')} "
            f"| {_f(r['peak_turn_rate_p95_rad_s'], '.4f')} "
            f"| {_f(r['saturated_fraction_median'])} | {_f(r['turn_effort_median_rad2_s'])} "
            f"| {r['statuses']} |")
    g = result.gains
    if info["gain_mode"] == "tuned":
        lines += ["", "Tuning (ideal kinematics):", "",
                  "| law | gain | feasible under ω_max | worst/mean tube time [s] | "
                  "peak turn rate [rad/s] |", "|---|---|---|---|---|"]
        for _, r in g.iterrows():
            lines.append(f"| {r['law']} | {r['gain_name']} = {r['gain']:.5g} | "
                         f"{'yes' if r['feasible_under_limit'] else 'NO (least violation)'} | "
                         f"{_f(r['tune_tube_time_s'])} | "
                         f"{_f(r['tune_peak_turn_rate_rad_s'], '.4f')} |")
    lines += ["", "Tube-time statistics are over the runs that entered the tube; turn-rate, "
              "saturation and effort statistics over the runs that ran to the end. A run that "
              "did not enter is counted in *statuses* (`no-tube-entry`, `infeasible` = law "
              "undefined, e.g. the arcsine law near the centre, `error`). Full table: "
              "`results.csv` / `results.parquet`."]
    if figures:
        lines += ["", f"![trajectories from start {info['showcase_start']}](trajectories.png)",
                  "", "![tube time and peak turn rate per law](distributions.png)"]
    return "\n".join(lines) + "\n"
