"""Errata item 1: the GLASS constraint with the paper's printed sign diverges.

With ``cos λ − a sin λ = −σ(e)`` (``Glass(..., paper_sign=True)``) the reduced dynamics become
ė = +V tanh(k_G e): an outside start flies away, an inside start is driven into the centre. Its
exact solution is ``sinh(k e(t)) = sinh(k e0) exp(+k V t)``, the corrected law's solution with V
replaced by −V, so :func:`~glass_guidance.analysis.closed_form.error_trajectory` evaluated with
``speed = −V`` predicts the divergence the simulation must show.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from glass_guidance.analysis.closed_form import error_trajectory
from glass_guidance.geometry.curves import Circle
from glass_guidance.laws.glass import Glass
from glass_guidance.plots import four_panel
from glass_guidance.reproduce import references as ref
from glass_guidance.reproduce._common import (
    fmt,
    md_table,
    run_rows,
    save_figure,
    save_runs,
    save_table,
)
from glass_guidance.sim import simulate
from glass_guidance.vehicles.planar import Kinematic

__all__ = ["section", "centre_arrival_time", "K_SIGN", "T_FINAL", "T_CHECK", "CENTRE_RADIUS"]

K_SIGN = 0.02  #: k_G of the demonstration [1/m]
T_FINAL = 40.0  #: simulated time [s]
T_CHECK = 2.0  #: time [s] at which simulated and closed-form e(t) are compared (before the
#: inside start of the printed sign reaches the centre, where the closed form stops applying)
CENTRE_RADIUS = 1.0  #: "reached the centre" when d < this [m]


def centre_arrival_time(e0: float, k: float, speed: float, r_d: float, d_end: float) -> float:
    """Time [s] for ė = +V tanh(k e) to take an inside start from e0 to e = d_end − r_d.

    ``t = ln( sinh(k (r_d − d_end)) / sinh(k |e0|) ) / (k V)`` (circle, e0 < d_end − r_d < 0).
    """
    return math.log(math.sinh(k * (r_d - d_end)) / math.sinh(k * abs(e0))) / (k * speed)


def _first_crossing(t: np.ndarray, d: np.ndarray, level: float) -> float:
    """First time ``d`` falls below ``level``, interpolated between samples (NaN: never)."""
    below = np.flatnonzero(d < level)
    if below.size == 0 or below[0] == 0:
        return math.nan if below.size == 0 else float(t[0])
    j = int(below[0])
    return float(np.interp(level, [d[j], d[j - 1]], [t[j], t[j - 1]]))


def section(out_dir: Path, progress: bool = False) -> str:
    """Simulate the printed and the corrected sign from Table 2's starts."""
    curve = Circle(radius=ref.R_D)
    vehicle = Kinematic(speed=ref.SPEED)
    starts = [ref.START_OUTSIDE, ref.START_INSIDE]
    names = ["outside", "inside"]
    res = {}
    for label, printed in (("paper's printed sign", True), ("corrected sign", False)):
        res[label] = simulate(Glass(curve, k=K_SIGN, paper_sign=printed), vehicle, starts,
                              t_final=T_FINAL, tube=ref.TUBE, record_dt=0.02)
    save_runs(pd.concat([run_rows(r, law=lab, start=names) for lab, r in res.items()],
                        ignore_index=True), out_dir, "paper_sign_runs")
    rows = []
    for label, r in res.items():
        for i, name in enumerate(names):
            ts = r.run(i).to_pandas()
            e0 = float(ts.e.iloc[0])
            speed = -ref.SPEED if label.startswith("paper") else ref.SPEED
            row = {"law": label, "start": name, "e0_m": e0,
                   "tube_entry_s": float(r.metrics.tube_entry_time_s.iloc[i]),
                   "e_check_sim_m": float(np.interp(T_CHECK, ts.t, ts.e)),
                   "e_check_closed_form_m": float(error_trajectory(T_CHECK, e0, K_SIGN, speed)),
                   "final_error_m": float(ts.e.iloc[-1]),
                   "status": r.metrics.status.iloc[i],
                   "end_time_s": float(r.metrics.end_time_s.iloc[i]),
                   "min_range_m": float(r.metrics.min_range_m.iloc[i])}
            row["e_check_diff_m"] = row["e_check_sim_m"] - row["e_check_closed_form_m"]
            row["centre_time_sim_s"] = _first_crossing(ts.t.to_numpy(), ts.d.to_numpy(),
                                                       CENTRE_RADIUS)
            row["centre_time_closed_form_s"] = (
                centre_arrival_time(e0, K_SIGN, ref.SPEED, ref.R_D, CENTRE_RADIUS)
                if label.startswith("paper") and name == "inside" else math.nan)
            rows.append(row)
    df = pd.DataFrame(rows)
    save_table(df, out_dir, "paper_sign", formats={"e_check_diff_m": ".1e"})
    show = pd.DataFrame({
        "law": df.law, "start": df.start, "e0 [m]": df.e0_m,
        f"e({T_CHECK:g} s) sim [m]": df.e_check_sim_m,
        f"e({T_CHECK:g} s) closed form [m]": df.e_check_closed_form_m,
        "sim − closed form [m]": [f"{v:+.1e}" for v in df.e_check_diff_m],
        "e at end [m]": df.final_error_m,
        "status (end [s])": [f"{a} ({b:g})" for a, b in zip(df.status, df.end_time_s,
                                                             strict=True)],
        "tube entry [s]": [fmt(v, ".3f", "never") for v in df.tube_entry_s],
        f"d = {CENTRE_RADIUS:g} m at, sim [s]": [fmt(v) for v in df.centre_time_sim_s],
        "closed form [s]": [fmt(v) for v in df.centre_time_closed_form_s],
    })
    fig = four_panel([res[lab].run(i) for lab in res for i in range(2)], curve,
                     [f"{lab}, {n}" for lab in res for n in names], tube=ref.TUBE,
                     title=f"Printed vs corrected GLASS sign, k_G = {K_SIGN:g}, ideal kinematics")
    paper = df[df.law.str.startswith("paper")]
    printed = res["paper's printed sign"].metrics
    inside_status = printed.status.iloc[1]
    inside_end = float(printed.end_time_s.iloc[1])
    inside_min = float(printed.min_range_m.iloc[1])
    grow = paper[paper.start == "outside"].final_error_m.iloc[0]
    return (
        "The paper prints the constraint as cos λ − a sin λ = −σ(e) with σ(e) = −tanh(k_G e). "
        "Simulated as printed (ideal kinematics, Table 2 starts), the error runs away: "
        f"outside it grows from {paper.e0_m.iloc[0]:.2f} m to {grow:.1f} m in "
        f"{T_FINAL:g} s, and the inside start is driven into the centre, where the "
        "line-of-sight angle is undefined: the run ends with status "
        f"`{inside_status}` at t = {inside_end:.2f} s (minimum range {inside_min:.3f} m). "
        "The corrected law "
        "(errata item 1, λ_d = −atan(a) + s·acos(σ/√(1+a²))) converges from the same starts. "
        "Closed forms: corrected e(t) from sinh(k e) = sinh(k e0)e^{−kVt}; printed sign "
        "e^{+kVt}.\n\n"
        + md_table(show)
        + "\n" + save_figure(fig, out_dir, "paper_sign_divergence",
                             "The printed sign diverges; the corrected sign converges")
    )
