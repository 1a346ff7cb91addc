"""GLASS on an ellipse and a Lamé curve: the paper claims them but never shows them.

Several starts outside and inside each curve; in ideal kinematics the reduced dynamics
ė = −V tanh(k_G e) hold on any star-shaped curve, so the simulated tube entry must equal the
Theorem 3 closed form. The course loop (Table 3 gains, with and without feed-forward) shows what a
finite turn rate does on a curve of varying curvature.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.geometry.curves import Curve, Ellipse, Lame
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

__all__ = ["section", "CURVES", "STARTS", "K_CURVES", "TOLERANCE_S"]

#: The two curves: (slug, title, curve).
CURVES: tuple[tuple[str, str, Curve], ...] = (
    ("ellipse", "ellipse a = 300 m, b = 150 m", Ellipse(a=300.0, b=150.0)),
    ("lame", "Lamé curve a = 300 m, b = 150 m, n = 4", Lame(a=300.0, b=150.0, n=4.0)),
)
#: Starts [m]: outside and inside both curves.
STARTS = {
    "outside": ((450.0, -250.0), (-400.0, 300.0), (50.0, 500.0), (-550.0, -150.0)),
    "inside": ((45.0, -25.0), (-120.0, 40.0), (0.0, -90.0), (160.0, 60.0)),
}
K_CURVES = 0.02  #: k_G [1/m]
T_FINAL = 60.0  #: simulated time [s]
TOLERANCE_S = 1e-3  #: required |simulated − closed form| in ideal kinematics [s]


def section(out_dir: Path, progress: bool = False) -> str:
    """Simulate every curve × side × vehicle; check ideal tube entry against the closed form."""
    vehicles = (
        ("ideal", Kinematic(speed=ref.SPEED), ref.TUBE),
        ("course loop, paper mode",
         CourseLoop(speed=ref.SPEED, k_chi=ref.K_CHI, omega_max=ref.OMEGA_MAX), ref.TUBE_TABLE3),
        ("course loop, feed-forward",
         CourseLoop(speed=ref.SPEED, k_chi=ref.K_CHI, omega_max=ref.OMEGA_MAX, feedforward=True),
         ref.TUBE_TABLE3),
    )
    rows, runs, figs = [], [], []
    jobs = [(c, side, v) for c in CURVES for v in vehicles for side in STARTS]
    for (slug, title, curve), side, (vname, veh, eps) in steps(jobs, progress, "curve runs"):
        pos = np.array(STARTS[side])
        e0 = curve.error(pos[:, 0], pos[:, 1])
        if side == "inside" and np.any(e0 >= 0) or side == "outside" and np.any(e0 <= 0):
            raise ValueError(f"{slug}: a {side} start is not {side} the curve (e0 = {e0})")
        plot = vname != "course loop, feed-forward"
        res = simulate(Glass(curve, k=K_CURVES), veh, pos, t_final=T_FINAL, tube=eps,
                       record=plot, record_dt=0.05)
        runs.append(run_rows(res, curve=slug, side=side, vehicle=vname, tube_m=eps,
                             k_G=K_CURVES))
        t_cf = tube_entry_time(e0, K_CURVES, ref.SPEED, eps)
        for i, (x, y) in enumerate(pos):
            m = res.metrics.iloc[i]
            rows.append({
                "curve": slug, "side": side, "vehicle": vname, "x0_m": x, "y0_m": y,
                "e0_m": e0[i], "tube_m": eps, "T_closed_form_s": t_cf[i],
                "T_sim_s": m["tube_entry_time_s"],
                "sim_minus_closed_form_s": m["tube_entry_time_s"] - t_cf[i],
                "last_exit_s": m["tube_last_exit_time_s"],
                "peak_turn_rate_rad_s": m["peak_turn_rate_rad_s"],
                "saturated_fraction": m["saturated_fraction"],
                "final_error_m": m["final_error_m"], "status": m["status"],
            })
        if plot:
            omega = None if vname == "ideal" else ref.OMEGA_MAX
            fig = four_panel(res, curve, [f"({x:g}, {y:g})" for x, y in pos], tube=eps,
                             omega_max=omega, title=f"GLASS on the {title}, {vname}, "
                                                    f"{side} starts, k_G = {K_CURVES:g}")
            name = f"{slug}_{'ideal' if vname == 'ideal' else 'course_loop'}_{side}"
            figs.append(save_figure(fig, out_dir, name,
                                    f"{title}: {vname}, {side} starts"))
    df = pd.DataFrame(rows)
    save_runs(pd.concat(runs, ignore_index=True), out_dir, "curves_runs")
    save_table(df, out_dir, "curves_tube_entry", formats={"sim_minus_closed_form_s": ".1e",
                                                          "final_error_m": ".2e"})

    summary = []
    for (slug, title, curve), (vname, _, eps) in [(c, v) for c in CURVES for v in vehicles]:
        sub = df[(df.curve == slug) & (df.vehicle == vname)]
        gam = np.linspace(-np.pi, np.pi, 4001)
        summary.append({
            "curve": title, "vehicle": vname, "ε [m]": fmt(eps, "g"),
            "runs": len(sub),
            "entered": int(sub.T_sim_s.notna().sum()),
            "largest abs(T_sim − T_closed form) [s]":
                fmt(sub.sim_minus_closed_form_s.abs().max(), ".2e"),
            "largest peak turn rate [rad/s]": fmt(sub.peak_turn_rate_rad_s.max(), ".3f"),
            "largest abs(final e) [m]": fmt(sub.final_error_m.abs().max(), ".2e"),
            "turn rate to fly the curve, κ_max·V [rad/s]":
                fmt(float(np.max(curve.curvature(gam))) * ref.SPEED, ".3f"),
        })
    ideal = df[df.vehicle == "ideal"]
    ff = df[df.vehicle == "course loop, feed-forward"]
    notes = []
    for slug, title, _ in CURVES:
        peak = float(ideal[ideal.curve == slug].peak_turn_rate_rad_s.max())
        dev = float(ff[ff.curve == slug].sim_minus_closed_form_s.abs().max())
        if peak > ref.OMEGA_MAX:
            notes.append(f"on the {title} the ideal capture demands up to {peak:.3f} rad/s, "
                         f"above ω_max = {ref.OMEGA_MAX:g} rad/s, so the course loop saturates "
                         f"and even with feed-forward its tube entry deviates from the closed "
                         f"form by up to {dev:.3f} s")
        else:
            notes.append(f"on the {title} the ideal capture stays below ω_max (peak "
                         f"{peak:.3f} rad/s) and the course loop with feed-forward enters within "
                         f"{dev:.1e} s of the closed form")
    worst = float(ideal.sim_minus_closed_form_s.abs().max())
    verdict = "within" if worst <= TOLERANCE_S else "OUTSIDE"
    per_run = pd.DataFrame({
        "curve": ideal.curve, "side": ideal.side,
        "(x0, y0) [m]": [f"({x:g}, {y:g})" for x, y in zip(ideal.x0_m, ideal.y0_m,
                                                          strict=True)],
        "e0 [m]": ideal.e0_m, "T closed form [s]": ideal.T_closed_form_s,
        "T sim [s]": ideal.T_sim_s,
        "sim − closed form [s]": [fmt(v, "+.1e") for v in ideal.sim_minus_closed_form_s],
    })
    return (
        f"GLASS (k_G = {K_CURVES:g}, CCW, V = {ref.SPEED:g} m/s) on an ellipse and a Lamé "
        "curve centred at the origin, four starts outside and four inside each, every run "
        "starting on its commanded course. The paper states the law and Theorem 3 for these "
        "curves but shows no result; here the ideal-kinematics tube entry (ε = "
        f"{ref.TUBE:g} m) is checked against the closed form run by run, and the Table 3 "
        f"course loop (ε = {ref.TUBE_TABLE3:g} m) is added.\n\n"
        + md_table(pd.DataFrame(summary))
        + f"\nIdeal kinematics: largest |simulated − closed form| = {worst:.1e} s ({verdict} "
        f"the {TOLERANCE_S:g} s tolerance). The last column is the turn rate needed to fly "
        "each curve itself at V. Course loop: " + "; ".join(notes) + ". Without feed-forward "
        "the steady lag leaves a bias (errata item 5), so the entry comes later.\n\n"
        + md_table(per_run)
        + "\n" + "\n".join(figs)
    )
