"""The paper's comparative study: GLASS vs the arcsine look-angle law at matched initial heading.

d0 = 650 m, r_d = 200 m, k_G = 0.007; the arcsine gain k_D is mapped from k_G so both laws command
the same initial look angle. Tube times for ε = 0.05 and 0.5 m, closed form and simulated, peak
turn rates; in ideal kinematics and in the Table 3 course loop (without and with feed-forward).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from glass_guidance.analysis.closed_form import arcsine_tube_time, tube_entry_time
from glass_guidance.geometry.curves import Circle
from glass_guidance.laws.arcsine import Arcsine, matched_arcsine_gain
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
    steps,
)
from glass_guidance.sim import simulate
from glass_guidance.vehicles.planar import CourseLoop, Kinematic

__all__ = ["section", "start_position", "VEHICLES"]

#: Vehicles of the study: (name, factory).
VEHICLES = (
    ("ideal", lambda: Kinematic(speed=ref.SPEED)),
    ("course loop, paper mode", lambda: CourseLoop(speed=ref.SPEED, k_chi=ref.K_CHI,
                                                   omega_max=ref.OMEGA_MAX)),
    ("course loop, feed-forward", lambda: CourseLoop(speed=ref.SPEED, k_chi=ref.K_CHI,
                                                     omega_max=ref.OMEGA_MAX, feedforward=True)),
)


def start_position() -> tuple[float, float]:
    """Start at range d0 on the LOS of the paper's outside start (γ0 = −29.05°).

    The paper gives only d0 = 650 m; on a circle the results do not depend on γ0.
    """
    g0 = math.atan2(ref.START_OUTSIDE[1], ref.START_OUTSIDE[0])
    return ref.D0_COMPARE * math.cos(g0), ref.D0_COMPARE * math.sin(g0)


def section(out_dir: Path, progress: bool = False) -> str:
    """Run the comparative study and return its Markdown."""
    curve = Circle(radius=ref.R_D)
    start = start_position()
    k_d = matched_arcsine_gain(ref.K_COMPARE, ref.D0_COMPARE, ref.R_D)
    laws = {"GLASS": Glass(curve, k=ref.K_COMPARE), "arcsine": Arcsine(curve, k=k_d)}
    # matched heading check: both commands at the start
    chi0 = {n: float(law.command(start[0], start[1], None, ref.SPEED).course[()])
            for n, law in laws.items()}
    e0 = ref.D0_COMPARE - ref.R_D
    e0d = ref.R_D / ref.D0_COMPARE - 1.0
    closed = {("GLASS", eps): float(tube_entry_time(e0, ref.K_COMPARE, ref.SPEED, eps))
              for eps in ref.TUBES_COMPARE}
    closed.update({("arcsine", eps): arcsine_tube_time(ref.D0_COMPARE, ref.R_D, k_d,
                                                       ref.SPEED, eps)
                   for eps in ref.TUBES_COMPARE})

    rows, runs, series = [], [], {}
    jobs = [(v, lname, eps) for v in VEHICLES for lname in laws for eps in ref.TUBES_COMPARE]
    for (vname, make), lname, eps in steps(jobs, progress, "comparative runs"):
        res = simulate(laws[lname], make(), [start], t_final=ref.T_FINAL_COMPARE, tube=eps,
                       record=eps == ref.TUBES_COMPARE[0], record_dt=0.05)
        runs.append(run_rows(res, law=lname, vehicle=vname, tube_m=eps))
        m = res.metrics.iloc[0]
        t_ref = ref.ERRATA_COMPARE[eps][0 if lname == "GLASS" else 1]
        rows.append({
            "law": lname, "gain": ref.K_COMPARE if lname == "GLASS" else k_d,
            "vehicle": vname, "tube_m": eps,
            "T_closed_form_s": closed[lname, eps],
            "T_sim_s": float(m["tube_entry_time_s"]),
            "T_errata_s": t_ref,
            "sim_minus_errata_s": float(m["tube_entry_time_s"]) - t_ref,
            "sim_minus_closed_form_s": float(m["tube_entry_time_s"]) - closed[lname, eps],
            "peak_turn_rate_rad_s": float(m["peak_turn_rate_rad_s"]),
            "saturated_fraction": float(m["saturated_fraction"]),
            "final_error_m": float(m["final_error_m"]),
            "status": m["status"],
        })
        if res.records is not None:
            series[vname, lname] = res.run(0)
    df = pd.DataFrame(rows)
    save_runs(pd.concat(runs, ignore_index=True), out_dir, "comparative_runs")
    save_table(df, out_dir, "comparative_study",
               formats={"sim_minus_errata_s": ".1e", "sim_minus_closed_form_s": ".1e",
                        "gain": ".5f", "saturated_fraction": ".3f", "final_error_m": ".2e"})

    gain_tab = pd.DataFrame([
        {"quantity": "tanh(k_G (d0 − r_d))", "ours": fmt(math.tanh(ref.K_COMPARE * e0), ".4f"),
         "paper": fmt(ref.PAPER_TANH_SHAPING, ".4f"), "errata": "—"},
        {"quantity": "e_{0,D} = r_d/d0 − 1", "ours": fmt(e0d, ".4f"),
         "paper": fmt(ref.PAPER_E0D, ".4f"), "errata": "—"},
        {"quantity": "matched k_D", "ours": fmt(k_d, ".5f"), "paper": fmt(ref.PAPER_K_D, ".3f"),
         "errata": fmt(ref.ERRATA_K_D, ".5f")},
        {"quantity": "initial command χ_d(0), GLASS vs arcsine [deg]",
         "ours": f"{math.degrees(chi0['GLASS']):.6f} vs {math.degrees(chi0['arcsine']):.6f}",
         "paper": "equal by construction", "errata": "—"},
    ])
    ideal = df[df.vehicle == "ideal"]
    disp = []
    for eps in ref.TUBES_COMPARE:
        row = {"ε [m]": fmt(eps, "g")}
        for lname in laws:
            r = ideal[(ideal.law == lname) & (ideal.tube_m == eps)].iloc[0]
            row[f"{lname} closed form [s]"] = fmt(r.T_closed_form_s)
            row[f"{lname} sim [s]"] = fmt(r.T_sim_s)
            row[f"{lname} errata [s]"] = fmt(r.T_errata_s)
            row[f"{lname} sim − errata [s]"] = fmt(r.sim_minus_errata_s, "+.1e")
        disp.append(row)
    all_disp = pd.DataFrame({
        "law": df.law, "vehicle": df.vehicle, "ε [m]": [fmt(v, "g") for v in df.tube_m],
        "T closed form [s]": df.T_closed_form_s,
        "T sim [s]": [fmt(v, ".3f", "never entered") for v in df.T_sim_s],
        "peak turn rate [rad/s]": df.peak_turn_rate_rad_s,
        "saturated fraction": [fmt(v, ".3f") for v in df.saturated_fraction],
        "final e [m]": [fmt(v, ".2e") for v in df.final_error_m],
    })
    worst = float(np.nanmax(np.abs(ideal.sim_minus_errata_s)))
    ff = df[df.vehicle == "course loop, feed-forward"].set_index(["law", "tube_m"]).T_sim_s
    ff_dev = float(np.nanmax(np.abs(ff - ideal.set_index(["law", "tube_m"]).T_sim_s)))
    paper_mode = df[df.vehicle == "course loop, paper mode"]
    missed = ", ".join(f"{r.law} ε = {r.tube_m:g} m" for r in paper_mode.itertuples()
                       if not np.isfinite(r.T_sim_s)) or "none"
    speedup = {eps: closed["arcsine", eps] - closed["GLASS", eps] for eps in ref.TUBES_COMPARE}

    figs = []
    for vname, fig_no in (("ideal", None), ("course loop, paper mode", 6)):
        lbl = [f"GLASS k_G = {ref.K_COMPARE:g}", f"arcsine k_D = {k_d:.5f}"]
        fig = four_panel([series[vname, "GLASS"], series[vname, "arcsine"]], curve, lbl,
                         tube=ref.TUBES_COMPARE[0],
                         omega_max=None if vname == "ideal" else ref.OMEGA_MAX,
                         title=f"GLASS vs arcsine, d0 = {ref.D0_COMPARE:g} m, {vname}")
        slug = "comparison_" + ("ideal" if vname == "ideal" else "course_loop")
        cap = f"Comparative study, {vname}" + (f" (paper Fig. {fig_no} layout)" if fig_no else "")
        figs.append(save_figure(fig, out_dir, slug, cap))
    return (
        f"Start at d0 = {ref.D0_COMPARE:g} m ({start[0]:.2f}, {start[1]:.2f}) m on the outside "
        f"start's LOS, r_d = {ref.R_D:g} m, V = {ref.SPEED:g} m/s, k_G = {ref.K_COMPARE:g}; "
        "arcsine law λ_d = π/2 + asin(k_D e_D), e_D = r_d/d − 1, with the paper's gain mapping. "
        "Both runs start on their (identical) commanded course.\n\n"
        + md_table(gain_tab)
        + "\nTube-entry times in ideal kinematics (the errata's reference values):\n\n"
        + md_table(pd.DataFrame(disp))
        + f"\nLargest |simulated − errata| = {worst:.1e} s. GLASS enters the tube "
        f"{speedup[0.05]:.3f} s (ε = 0.05 m) and {speedup[0.5]:.3f} s (ε = 0.5 m) earlier "
        "than the arcsine law (closed forms). All runs, including the course loop "
        f"(k_χ = {ref.K_CHI:g} 1/s, ω_max = {ref.OMEGA_MAX:g} rad/s); the closed forms assume "
        "ideal kinematics:\n\n"
        + md_table(all_disp)
        + "\nIn paper mode (no feed-forward) the course loop's steady bias (errata item 5; "
        f"≈ (V/r_d)/(k_χ k_G) = {(ref.SPEED / ref.R_D) / (ref.K_CHI * ref.K_COMPARE):.3f} m "
        f"for GLASS at k_G = {ref.K_COMPARE:g}) keeps runs out of the tube (never entered: "
        f"{missed}); with feed-forward the course-loop entry times differ from the ideal ones by "
        f"at most {ff_dev:.1e} s.\n\n"
        + "\n".join(figs)
    )
