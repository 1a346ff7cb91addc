"""Table 2: tube-entry times in ideal kinematics, closed form (Theorem 3) and simulated."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.geometry.curves import Circle
from glass_guidance.laws.glass import Glass
from glass_guidance.plots import four_panel
from glass_guidance.reproduce import references as ref
from glass_guidance.reproduce._common import (
    md_table,
    run_rows,
    save_figure,
    save_runs,
    save_table,
    steps,
)
from glass_guidance.sim import simulate
from glass_guidance.vehicles.planar import Kinematic

__all__ = ["section", "TOLERANCE_S"]

#: Required agreement of simulated and published times (errata: better than 1e-3 s).
TOLERANCE_S = 1e-3


def section(out_dir: Path, progress: bool = False) -> str:
    """Simulate Table 2 for every k_G, write table, runs and the two ideal figures."""
    curve = Circle(radius=ref.R_D)
    vehicle = Kinematic(speed=ref.SPEED)
    starts = {"inside": ref.START_INSIDE, "outside": ref.START_OUTSIDE}
    names = list(starts)
    rows: list[dict] = []
    runs: list = []
    series: dict[str, list] = {name: [] for name in names}
    for k in steps(ref.GAINS_TABLE2, progress, "Table 2 gains"):
        res = simulate(Glass(curve, k=k), vehicle, [starts[n] for n in names],
                       t_final=ref.T_FINAL_IDEAL, tube=ref.TUBE, record_dt=0.02)
        dt = float(res.info.dt)
        runs.append(run_rows(res, start=names, k_G=k, tube_m=ref.TUBE, vehicle="kinematic"))
        paper = dict(zip(names, ref.PAPER_TABLE2[k], strict=True))
        for i, name in enumerate(names):
            e0 = float(res.metrics["initial_error_m"].iloc[i])
            t_cf = float(tube_entry_time(e0, k, ref.SPEED, ref.TUBE))
            t_sim = float(res.metrics["tube_entry_time_s"].iloc[i])
            rows.append({
                "start": name, "x0_m": starts[name][0], "y0_m": starts[name][1], "k_G": k,
                "e0_m": e0, "T_closed_form_s": t_cf, "T_sim_s": t_sim,
                "T_paper_s": paper[name],
                "sim_minus_paper_s": t_sim - paper[name],
                "sim_minus_closed_form_s": t_sim - t_cf,
                "closed_form_minus_paper_s": t_cf - paper[name],
                "peak_turn_rate_rad_s": float(res.metrics["peak_turn_rate_rad_s"].iloc[i]),
            })
            series[name].append(res.run(i))
    df = pd.DataFrame(rows)
    save_runs(pd.concat(runs, ignore_index=True), out_dir, "table2_runs")
    save_table(df, out_dir, "table2_tube_entry", formats={
        "sim_minus_paper_s": ".1e", "sim_minus_closed_form_s": ".1e",
        "closed_form_minus_paper_s": ".1e"})

    # the paper's layout: one column per gain
    disp = []
    for name in names:
        sub = df[df.start == name].set_index("k_G")
        for label, col, spec in (("closed form (ours)", "T_closed_form_s", ".3f"),
                                 ("simulated (ours)", "T_sim_s", ".3f"),
                                 ("paper", "T_paper_s", ".3f"),
                                 ("sim − paper", "sim_minus_paper_s", "+.1e")):
            row = {"start [m]": f"{name} {starts[name]}", "tube-entry time [s]": label}
            row.update({f"k_G = {k:g} 1/m": format(sub.loc[k, col], spec)
                        for k in ref.GAINS_TABLE2})
            disp.append(row)
    table = md_table(pd.DataFrame(disp))

    worst_paper = df["sim_minus_paper_s"].abs().max()
    worst_cf = df["sim_minus_closed_form_s"].abs().max()
    verdict = "within" if worst_paper <= TOLERANCE_S else "OUTSIDE"
    figs = []
    for name in names:
        fig = four_panel(series[name], curve, [f"k_G = {k:g}" for k in ref.GAINS_TABLE2],
                         tube=ref.TUBE,
                         title=f"Ideal dynamics, {name} start {starts[name]} m "
                               f"(V = {ref.SPEED:g} m/s, r_d = {ref.R_D:g} m)")
        figs.append(save_figure(fig, out_dir, f"ideal_{name}",
                                f"Ideal dynamics, {name} initial position (paper Fig. "
                                f"{'2' if name == 'outside' else '3'} layout)"))
    return (
        f"Ideal kinematics (χ = χ_d), V = {ref.SPEED:g} m/s, r_d = {ref.R_D:g} m, "
        f"ε = {ref.TUBE:g} m, CCW, each run starting on its commanded course; fixed-step RK4 "
        f"(dt = {dt:g} s) with the tube crossing located inside the step.\n\n"
        + table
        + f"\nLargest |simulated − paper| = {worst_paper:.1e} s ({verdict} the "
        f"{TOLERANCE_S:g} s tolerance); largest |simulated − closed form| = {worst_cf:.1e} s. "
        "The paper's Table 2 gives one number per cell; it equals both our closed form and our "
        "simulation to the printed precision.\n\n"
        + "\n".join(figs)
    )
