"""Table 3: heading mismatch with the first-order, rate-limited course loop.

Paper mode: χ̇ = sat(k_χ (χ_d − χ), ω_max) without feed-forward, as in the paper and the authors'
script; it leaves the steady bias of errata item 5. Improved mode: the same loop with χ̇_d fed
forward, which removes the bias.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from glass_guidance.analysis.closed_form import course_loop_bias, tube_entry_time
from glass_guidance.core.angles import wrap_angle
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
    steps,
)
from glass_guidance.sim import simulate
from glass_guidance.vehicles.planar import CourseLoop

__all__ = ["section", "TOLERANCE_S", "MODES"]

#: Required agreement with the errata's interpolated authors'-code times [s].
TOLERANCE_S = 0.02

#: (mode name, feed-forward flag)
MODES = (("paper", False), ("feedforward", True))


def section(out_dir: Path, progress: bool = False) -> str:
    """Simulate the six Table 3 cases in both modes and for ε = 0.5 and 0.05 m."""
    curve = Circle(radius=ref.R_D)
    law = Glass(curve, k=ref.K_TABLE3)
    cases = ref.PAPER_TABLE3
    pos = np.array([[c[1], c[2]] for c in cases])
    chi0 = np.radians([c[3] for c in cases])
    gamma0 = np.arctan2(pos[:, 1], pos[:, 0])
    lam0 = np.degrees(wrap_angle(chi0 - gamma0))
    e0 = curve.error(pos[:, 0], pos[:, 1])
    sims, runs = {}, []
    jobs = [(m, ff, eps) for m, ff in MODES for eps in (ref.TUBE_TABLE3, ref.TUBE)]
    for mode, ff, eps in steps(jobs, progress, "Table 3 runs"):
        veh = CourseLoop(speed=ref.SPEED, k_chi=ref.K_CHI, omega_max=ref.OMEGA_MAX,
                         feedforward=ff)
        res = simulate(law, veh, pos, chi0, t_final=ref.T_FINAL_TABLE3, tube=eps,
                       record=eps == ref.TUBE_TABLE3, record_dt=0.02)
        sims[mode, eps] = res
        runs.append(run_rows(res, case=[c[0] for c in cases], chi0_deg=[c[3] for c in cases],
                             mode=mode, tube_m=eps, k_G=ref.K_TABLE3))
    save_runs(pd.concat(runs, ignore_index=True), out_dir, "table3_runs")

    def metric(mode: str, eps: float, name: str) -> np.ndarray:
        return sims[mode, eps].metric(name)

    t_ana = tube_entry_time(e0, ref.K_TABLE3, ref.SPEED, ref.TUBE_TABLE3)
    t_ana_005 = tube_entry_time(e0, ref.K_TABLE3, ref.SPEED, ref.TUBE)
    t_sim = metric("paper", ref.TUBE_TABLE3, "tube_entry_time_s")
    df = pd.DataFrame({
        "case": [c[0] for c in cases],
        "x0_m": pos[:, 0], "y0_m": pos[:, 1],
        "chi0_deg": [c[3] for c in cases],
        "lambda0_deg": lam0, "lambda0_paper_deg": [c[4] for c in cases],
        "e0_m": e0,
        "T_ana_s": t_ana, "T_ana_paper_s": [c[5] for c in cases],
        "T_sim_s": t_sim,
        "T_sim_paper_s": [c[6] for c in cases],
        "T_authors_code_s": [c[7] for c in cases],
        "sim_minus_authors_s": t_sim - np.array([c[7] for c in cases]),
        "sim_minus_paper_s": t_sim - np.array([c[6] for c in cases]),
        "T_sim_feedforward_s": metric("feedforward", ref.TUBE_TABLE3, "tube_entry_time_s"),
        "final_error_m": metric("paper", ref.TUBE_TABLE3, "final_error_m"),
        "final_error_feedforward_m": metric("feedforward", ref.TUBE_TABLE3, "final_error_m"),
        "peak_turn_rate_rad_s": metric("paper", ref.TUBE_TABLE3, "peak_turn_rate_rad_s"),
        "T_ana_eps005_s": t_ana_005,
        "T_ana_eps005_errata_s": [ref.ERRATA_TABLE3_TANA_EPS005[c[0]] for c in cases],
        "T_sim_eps005_s": metric("paper", ref.TUBE, "tube_entry_time_s"),
        "T_sim_feedforward_eps005_s": metric("feedforward", ref.TUBE, "tube_entry_time_s"),
        "last_exit_eps005_s": metric("paper", ref.TUBE, "tube_last_exit_time_s"),
        "final_reentry_eps005_s": metric("paper", ref.TUBE, "tube_settle_time_s"),
    })
    save_table(df, out_dir, "table3_heading_mismatch")

    show = pd.DataFrame({
        "case": df.case,
        "(x0, y0) [m]": [f"({x:g}, {y:g})" for x, y in zip(df.x0_m, df.y0_m, strict=True)],
        "χ0 [deg]": [fmt(v, ".2f") for v in df.chi0_deg],
        "λ0 ours (paper) [deg]": [f"{a:.2f} ({b:.2f})"
                                  for a, b in zip(lam0, df.lambda0_paper_deg, strict=True)],
        "T_ana ours (paper) [s]": [f"{a:.3f} ({b:.3f})"
                                   for a, b in zip(t_ana, df.T_ana_paper_s, strict=True)],
        "T_sim ours, paper mode [s]": df.T_sim_s,
        "T_sim paper [s]": df.T_sim_paper_s,
        "T_sim authors' code [s]": df.T_authors_code_s,
        "ours − authors' [s]": [fmt(v, "+.4f") for v in df.sim_minus_authors_s],
        "ours − paper [s]": [fmt(v, "+.3f") for v in df.sim_minus_paper_s],
        "T_sim with feed-forward [s]": df.T_sim_feedforward_s,
        "note": ["errata item 3 (rows 2, 3 swapped)" if i in (1, 2) else ""
                 for i in range(len(df))],
    })
    worst = float(np.nanmax(np.abs(df.sim_minus_authors_s)))
    verdict = "within" if worst <= TOLERANCE_S else "OUTSIDE"
    # erratum 3: compare our outside rows 2 and 3 with the paper's rows swapped
    swap = (abs(t_sim[1] - cases[2][6]), abs(t_sim[2] - cases[1][6]))
    straight = (abs(t_sim[1] - cases[1][6]), abs(t_sim[2] - cases[2][6]))

    bias_cf = course_loop_bias(ref.SPEED, ref.R_D, ref.K_CHI, ref.K_TABLE3)
    bias_lin = (ref.SPEED / ref.R_D) / (ref.K_CHI * ref.K_TABLE3)
    e_end = df.final_error_m.to_numpy()
    e_end_ff = df.final_error_feedforward_m.to_numpy()
    bias_tab = pd.DataFrame([
        {"quantity": "steady error, paper mode (no feed-forward)",
         "ours": f"{e_end.min():.5f} … {e_end.max():.5f} m (sim, 6 runs at "
                 f"{ref.T_FINAL_TABLE3:g} s); closed form {bias_cf:.5f} m; "
                 f"first order (V/r_d)/(k_χ k_G) = {bias_lin:.5f} m",
         "reference": f"{ref.ERRATA_BIAS_AUTHORS} m authors' code at 120 s; "
                      f"≈ {ref.ERRATA_BIAS_ESTIMATE} m (errata item 5)",
         "difference": f"{e_end.mean() - ref.ERRATA_BIAS_AUTHORS:+.1e} m"},
        {"quantity": "steady error, with feed-forward of χ̇_d",
         "ours": f"largest abs(e) = {np.abs(e_end_ff).max():.1e} m at {ref.T_FINAL_TABLE3:g} s",
         "reference": "→ 0 (errata item 5)", "difference": "—"},
    ])
    held = df.final_reentry_eps005_s.notna() & (np.abs(df.final_error_m) <= ref.TUBE)
    eps_tab = pd.DataFrame({
        "case": df.case, "χ0 [deg]": [fmt(v, ".2f") for v in df.chi0_deg],
        "T_ana ours [s]": df.T_ana_eps005_s,
        "T_ana errata [s]": df.T_ana_eps005_errata_s,
        "paper mode: first entry [s]": [fmt(v, ".3f", "never entered")
                                        for v in df.T_sim_eps005_s],
        "paper mode: last exit [s]": [fmt(v, ".3f") for v in df.last_exit_eps005_s],
        "paper mode: tube held?": [
            "held" if h else f"never held (settles at e = {e:+.5f} m)"
            for h, e in zip(held, df.final_error_m, strict=True)],
        "feed-forward: first entry [s]": df.T_sim_feedforward_eps005_s,
        "note": ["errata items 2, 5"] * len(df),
    })
    passing = df[df.T_sim_eps005_s.notna() & ~held]
    if len(passing):
        passed = (f"the {', '.join(dict.fromkeys(passing.case))} starts pass through it "
                  f"(their error crosses zero on the way to the orbit; first entry "
                  f"{passing.T_sim_eps005_s.min():.3f}–{passing.T_sim_eps005_s.max():.3f} s) "
                  f"and leave it for good at {passing.last_exit_eps005_s.min():.3f}–"
                  f"{passing.last_exit_eps005_s.max():.3f} s (last exit)")
    else:
        passed = "no start passes through it"
    never = ", ".join(dict.fromkeys(df[df.T_sim_eps005_s.isna()].case)) or "no"

    figs = []
    labels = [f"χ0 = {c[3]:g}°" for c in cases]
    res = sims["paper", ref.TUBE_TABLE3]
    for name, idx, fig_no in (("outside", [0, 1, 2], 4), ("inside", [3, 4, 5], 5)):
        fig = four_panel([res.run(i) for i in idx], curve, [labels[i] for i in idx],
                         tube=ref.TUBE_TABLE3, omega_max=ref.OMEGA_MAX,
                         title=f"Course loop k_χ = {ref.K_CHI:g} 1/s, ω_max = "
                               f"{ref.OMEGA_MAX:g} rad/s, k_G = {ref.K_TABLE3:g}, "
                               f"{name} start (paper mode)")
        figs.append(save_figure(fig, out_dir, f"course_loop_{name}",
                                f"Course loop, {name} initial position, heading mismatch "
                                f"(paper Fig. {fig_no} layout)"))
    return (
        f"First-order course loop χ̇ = sat(k_χ(χ_d − χ), ω_max), k_χ = {ref.K_CHI:g} 1/s, "
        f"ω_max = {ref.OMEGA_MAX:g} rad/s, k_G = {ref.K_TABLE3:g} 1/m, ε = "
        f"{ref.TUBE_TABLE3:g} m (errata item 2), {ref.T_FINAL_TABLE3:g} s simulated. "
        "*Paper mode* has no feed-forward (paper and authors' script); *feed-forward* adds "
        "χ̇_d to the loop.\n\n"
        + md_table(show)
        + f"\nLargest |ours − authors' code (interpolated crossing)| = {worst:.4f} s "
        f"({verdict} the {TOLERANCE_S:g} s tolerance). The paper's own T_sim differs from the "
        "interpolated crossing by up to 0.05 s because the authors' script reads the crossing "
        "off ode45's output samples.\n\n"
        "*Errata item 3 (outside rows 2 and 3 swapped):* against the paper's printed order our "
        f"rows 2 and 3 differ by {straight[0]:.3f} s and {straight[1]:.3f} s; against the "
        f"swapped order by {swap[0]:.3f} s and {swap[1]:.3f} s. The 90° mismatch "
        "(χ0 = −119.27°, λ0 = −90.21°) takes longer than the 60° one. The row label "
        "\"−119.27.7\" is a typo for −119.27.\n\n"
        "*Errata item 2 (tube size):* the text says ε = 0.05 m, but T_ana = 25.519 / 16.977 s "
        "are the ε = 0.5 m values. With ε = 0.05 m:\n\n"
        + md_table(eps_tab)
        + "\n*Errata item 5 (steady bias):* without feed-forward χ lags χ_d by (V/r_d)/k_χ on "
        f"the orbit, so the error settles at a bias of {e_end.mean():.5f} m, larger than "
        f"ε = {ref.TUBE:g} m: in paper mode the {ref.TUBE:g} m tube is **never held**. The "
        f"{never} starts never enter it; {passed}, then settle at "
        f"{e_end.mean():.5f} m outside the curve. Feeding χ̇_d forward removes the bias "
        "(every start enters and stays).\n\n"
        + md_table(bias_tab)
        + "\n" + "\n".join(figs)
        + ("" if math.isfinite(worst) else "\n**Some runs never entered the tube.**\n")
    )
