"""6-DOF study: GLASS on the OS4 quadrotor (paper section "6DOF simulation results", Figs. 7–8).

Paper mode is the authors' cascade as in their script (errata item 6: phase-locked speed
schedule, commanded U1..U4 applied unsaturated); improved mode is the library default
(feed-forward, exact tilt/thrust inversion, rotor-aware mixer, saturated rotors; no radial
correction and no phase lock, so it flies GLASS's own convergence). Both fly the same vehicle
from (40, 0, 2) m at rest around r_d = 20 m at z_d = 10 m with k_G = 0.08.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.geometry.curves import Circle
from glass_guidance.laws.glass import Glass
from glass_guidance.plots.series import common_unwrap_deg
from glass_guidance.reproduce._common import fmt, md_table, run_rows, save_figure, save_runs, steps
from glass_guidance.sim.result import RunTimeSeries, SimInfo, SimResult
from glass_guidance.sim.simulate import initial_states, simulate, simulate_packed
from glass_guidance.vehicles.os4 import OS4
from glass_guidance.vehicles.os4_model import P_JR

__all__ = ["section", "fly", "trajectory_3d_figure", "tracking_figure", "TOLERANCE_M",
           "START", "R_D", "K_G", "T_FINAL", "DT"]

R_D = 20.0  #: standoff radius [m]
K_G = 0.08  #: GLASS gain [1/m]
START = (40.0, 0.0, 2.0)  #: start at rest [m]
T_FINAL = 140.0  #: flight time [s]
DT = 0.05  #: RK4 step [s] (halving it changes the steady error by ~1e-10 m, bench_os4.py)
TUBE = 0.5  #: tube for first entry / last exit [m]
TOLERANCE_M = 0.02  #: required agreement with the authors' standoff error [m]

#: errata "6-DOF, authors' code" reference values
ERRATA_E140 = 0.281
ERRATA_E140_NO_LOCK = 0.273
ERRATA_FIRST_ENTRY = 2.8
ERRATA_LAST_EXIT = 18.7
ERRATA_ALTITUDE = 9.999
ERRATA_PEAK_TILT = 40.2

#: robustness starts (x, y, z) [m]: outside, inside, far outside/high, near the centre
STARTS = ((40.0, 0.0, 2.0), (5.0, 0.0, 2.0), (-10.0, 35.0, 14.0), (0.5, -0.5, 10.0))


def fly(vehicle: OS4, starts, direction: int = 1, authors_gyro_sign: bool = False,
        record: bool = True) -> SimResult:
    """Fly ``vehicle`` from ``starts`` (N, 3) [m] on the study's orbit for 140 s.

    ``authors_gyro_sign`` flips the gyroscopic term (J_r → −J_r), which is exactly the authors'
    Ω_r = Ω2 + Ω4 − Ω1 − Ω3 paired with this model's U4 (see ``vehicles/os4_model.py``).
    """
    law = Glass(Circle(radius=R_D), k=K_G, direction=direction)
    pos = np.atleast_2d(np.asarray(starts, dtype=float))
    if not authors_gyro_sign:
        return simulate(law, vehicle, pos, t_final=T_FINAL, tube=TUBE, dt=DT, record=record,
                        record_dt=DT)
    vp = vehicle.params()
    vp[P_JR] = -vp[P_JR]
    s0 = initial_states(law, vehicle, pos)
    return simulate_packed(type(law), type(vehicle), law.params(), law.curve.params(),
                           vp, s0, TUBE, T_FINAL, DT, record=record, record_dt=DT,
                           speed=vehicle.speed,
                           info=SimInfo(dt=DT, t_final=T_FINAL, vehicle=vehicle.describe()))


def _reference_xy(run: RunTimeSeries, vehicle: OS4, direction: int) -> tuple[np.ndarray, ...]:
    """The orbit point the cascade steers to: the phase-locked one (γ0 + s V0 t / r_d) with the
    phase lock, else the point on the orbit at the vehicle's own LOS angle γ."""
    if vehicle.resolved_phase_lock:
        g0 = math.atan2(run["y"][0], run["x"][0])
        g = g0 + direction * vehicle.speed / R_D * run["t"]
    else:
        g = run["gamma"]
    return R_D * np.cos(g), R_D * np.sin(g)


def trajectory_3d_figure(runs: list[tuple[str, RunTimeSeries]], z_d: float) -> Figure:
    """Figure 7: 3-D trajectories with the desired orbit at z_d (z up).

    The desired orbit is a wide light band under the trajectories (they converge onto it, a thin
    line would be hidden); the legend sits below the axes.
    """
    fig = Figure(figsize=(7.5, 6.8), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    ang = np.linspace(0.0, 2.0 * math.pi, 400)
    handles = ax.plot(R_D * np.cos(ang), R_D * np.sin(ang), np.full_like(ang, z_d), "-",
                      color="tab:red", alpha=0.35, lw=6.0, label=f"desired orbit (z_d = {z_d:g} m)")
    for label, run in runs:
        handles += ax.plot(run["x"], run["y"], run[_channel(run, "z")], lw=1.2, label=label)
    first = runs[0][1]
    handles.append(ax.scatter([first["x"][0]], [first["y"][0]], [first[_channel(first, "z")][0]],
                              c="g", s=30, label="start", depthshade=False))
    ax.set(xlabel="x [m]", ylabel="y [m]", title="OS4 trajectory (Fig. 7)")
    ax.zaxis.set_rotate_label(False)  # reads bottom-to-top, like a 2-D y label
    ax.set_zlabel("z [m]", rotation=90)
    fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    ax.view_init(elev=30, azim=45)
    return fig


def _channel(run: RunTimeSeries, name: str) -> str:
    """Column of state ``name`` (``state_<name>``) or auxiliary output ``name`` of ``run``."""
    cols = run.to_pandas().columns
    return f"state_{name}" if f"state_{name}" in cols else name


def tracking_figure(run: RunTimeSeries, vehicle: OS4, direction: int, title: str) -> Figure:
    """Figure 8: x, y, z vs reference; φ, θ, ψ vs commands; U1; U2..U4; rotor speeds.

    ψ and its command share one unwrapping (no ±180° jumps); U2, U3 [N] and U4 [N m] are shown
    over their whole range (U4 on its own right-hand axis); rotor speeds with Ω_min and Ω_max.
    One legend for the figure sits below the panels.
    """
    fig = Figure(figsize=(13.0, 9.6), layout="constrained")
    ax = fig.subplots(3, 3, sharex=True)
    t = run["t"]
    xr, yr = _reference_xy(run, vehicle, direction)
    for i, (name, ref) in enumerate((("x", xr), ("y", yr))):
        ax[i, 0].plot(t, run[name], label="actual")
        ax[i, 0].plot(t, ref, "r--", lw=1, label="reference / command")
        ax[i, 0].set_ylabel(f"{name} [m]")
    ax[2, 0].plot(t, run[_channel(run, "z")], label="actual")
    ax[2, 0].axhline(vehicle.target_altitude, color="r", ls="--", lw=1)
    ax[2, 0].set_ylabel("z [m] (z_d dashed)")
    for i, (st, cmd, sym) in enumerate((("phi", "phi_cmd", "φ"), ("theta", "theta_cmd", "θ"),
                                        ("psi", "psi_cmd", "ψ"))):
        a, c = run[_channel(run, st)], run[_channel(run, cmd)]
        if sym == "ψ":
            a, c = common_unwrap_deg(a, c)
            ax[i, 1].set_ylabel("ψ [deg] (unwrapped)")
        else:
            a, c = np.degrees(a), np.degrees(c)
            ax[i, 1].set_ylabel(f"{sym} [deg]")
        ax[i, 1].plot(t, a)
        ax[i, 1].plot(t, c, "r--", lw=1)
    ax[0, 2].plot(t, run["U1"])
    ax[0, 2].axhline(vehicle.mass * vehicle.gravity, color="k", ls=":", lw=1, label="m g")
    ax[0, 2].set_ylabel("U1 [N]")
    for name, color in (("U2", "tab:green"), ("U3", "tab:purple")):
        ax[1, 2].plot(t, run[name], color=color, lw=1.0, label=f"{name} [N]")
    ax[1, 2].set_ylabel("U2, U3 [N]")
    u4 = ax[1, 2].twinx()
    u4.plot(t, run["U4"], color="tab:brown", lw=1.0, label="U4 [N m] (right axis)")
    u4.set_ylabel("U4 [N m]", color="tab:brown")
    for k in range(1, 5):
        ax[2, 2].plot(t, run[f"omega_{k}"], lw=1, label=f"Ω{k}")
    ax[2, 2].axhline(vehicle.omega_max, color="k", ls="--", lw=1,
                     label=f"Ω_max = {vehicle.omega_max:g} rad/s")
    ax[2, 2].axhline(vehicle.omega_min, color="k", ls="-.", lw=1,
                     label=f"Ω_min = {vehicle.omega_min:g} rad/s")
    ax[2, 2].set_ylabel("rotor speed [rad/s]")
    for a in ax[2]:
        a.set_xlabel("t [s]")
    entries: dict[str, Any] = {}
    for a in (ax[0, 0], ax[0, 2], ax[1, 2], u4, ax[2, 2]):
        for h, lab in zip(*a.get_legend_handles_labels(), strict=True):
            entries.setdefault(lab, h)
    fig.legend(list(entries.values()), list(entries), loc="outside lower center", ncol=6,
               fontsize=8, frameon=False)
    fig.suptitle(title)
    return fig


#: report headers (with units) of the columns of :func:`_row`
_HEADERS = {
    "case": "case", "mode": "mode", "rotor_limits": "rotor limits", "direction": "direction",
    "start": "start [m]", "inside": "inside start", "status": "status",
    "e_140s_m": "error at 140 s [m]", "steady_error_m": "steady error [m]",
    "first_entry_s": "first tube entry [s]", "altitude_error_m": "altitude error [m]",
    "peak_tilt_deg": "peak tilt [deg]", "peak_tilt_cmd_deg": "peak commanded tilt [deg]",
    "rotor_cmd_min_rad_s": "lowest commanded rotor speed [rad/s]",
    "rotor_cmd_max_rad_s": "highest commanded rotor speed [rad/s]",
    "rotor_limit_fraction": "time at a rotor limit [fraction]",
}


def _human_table(df: pd.DataFrame, formats: dict[str, str]) -> str:
    """Markdown table of ``df`` with the :data:`_HEADERS` headers (``formats`` by column)."""
    return md_table(df.rename(columns=_HEADERS),
                    {_HEADERS.get(k, k): v for k, v in formats.items()})


def _row(label: str, res: SimResult, veh: OS4, i: int = 0) -> dict:
    m = res.metrics.iloc[i]
    ts = res.run(i)
    return {
        "case": label,
        "rotor_limits": veh.resolved_rotor_limits,
        "e_140s_m": float(m["final_error_m"]),
        "steady_error_m": float(m["steady_state_error_m"]),
        "first_entry_s": float(m["tube_entry_time_s"]),
        "last_exit_s": float(m["tube_last_exit_time_s"]),
        "settle_s": float(m["tube_settle_time_s"]),
        "z_140s_m": float(ts["state_z"][-1]),
        "altitude_error_m": float(m["altitude_error_m"]),
        "peak_tilt_deg": float(m["peak_tilt_deg"]),
        "peak_tilt_cmd_deg": float(m["peak_tilt_command_deg"]),
        "rotor_min_rad_s": float(m["rotor_speed_min_rad_s"]),
        "rotor_max_rad_s": float(m["rotor_speed_max_rad_s"]),
        "rotor_cmd_min_rad_s": float(m["rotor_command_speed_min_rad_s"]),
        "rotor_cmd_max_rad_s": float(m["rotor_command_speed_max_rad_s"]),
        "rotor_limit_fraction": float(m["rotor_saturated_fraction"]),
    }


def section(out_dir: Path, progress: bool = False) -> str:
    """Fly the paper's 6-DOF scenario in both modes; tables, robustness, Figures 7–8."""
    paper = OS4(mode="paper")
    cases = [
        ("paper, phase lock (authors' script)", paper, False),
        ("paper, phase lock off", OS4(mode="paper", phase_lock=False), False),
        ("paper, saturated rotors", OS4(mode="paper", rotor_limits="saturated"), False),
        ("paper, authors' gyro sign", paper, True),
        ("improved (default)", OS4(), False),
    ]
    results = {}
    for label, veh, flip in steps(cases, progress, "OS4 flights"):
        results[label] = (fly(veh, [START], authors_gyro_sign=flip), veh)
    rows = pd.DataFrame([_row(k, r, v) for k, (r, v) in results.items()])
    save_runs(rows, out_dir, "os4_modes")

    robust = []
    for mode in steps(("paper", "improved"), progress, "OS4 robustness"):
        veh = OS4(mode=mode)
        for s, dname in ((1, "ccw"), (-1, "cw")):
            res = fly(veh, STARTS, direction=s)
            for i, p in enumerate(STARTS):
                r = _row(mode, res, veh, i)
                r["mode"] = r.pop("case")
                r.update(direction=dname, start=f"({p[0]:g}, {p[1]:g}, {p[2]:g})",
                         inside=bool(math.hypot(p[0], p[1]) < R_D), status=res.metrics.status[i])
                robust.append(r)
            save_runs(run_rows(res, mode=mode, direction=dname,
                               start=[str(p) for p in STARTS]), out_dir,
                      f"os4_robustness_{mode}_{dname}")
    rob = pd.DataFrame(robust)
    save_runs(rob, out_dir, "os4_robustness")

    on = rows.iloc[0]
    off = rows.iloc[1]
    imp = rows.iloc[4]
    closed = float(tube_entry_time(START[0] - R_D, K_G, OS4().speed, TUBE))
    ref_tab = pd.DataFrame([
        ("standoff error at 140 s [m]", on.e_140s_m, ERRATA_E140, on.e_140s_m - ERRATA_E140),
        ("  same, phase lock off [m]", off.e_140s_m, ERRATA_E140_NO_LOCK,
         off.e_140s_m - ERRATA_E140_NO_LOCK),
        ("first entry into the 0.5 m tube [s]", on.first_entry_s, ERRATA_FIRST_ENTRY,
         on.first_entry_s - ERRATA_FIRST_ENTRY),
        ("last tube crossing (final re-entry) [s]", on.settle_s, ERRATA_LAST_EXIT,
         on.settle_s - ERRATA_LAST_EXIT),
        ("altitude at 140 s [m]", on.z_140s_m, ERRATA_ALTITUDE, on.z_140s_m - ERRATA_ALTITUDE),
        ("peak roll/pitch [deg]", on.peak_tilt_deg, ERRATA_PEAK_TILT,
         on.peak_tilt_deg - ERRATA_PEAK_TILT),
        ("  same with the authors' gyro sign [deg]", rows.iloc[3].peak_tilt_deg,
         ERRATA_PEAK_TILT, rows.iloc[3].peak_tilt_deg - ERRATA_PEAK_TILT),
    ], columns=["quantity", "ours (paper mode)", "authors' code (errata)", "difference"])
    ok = abs(on.e_140s_m - ERRATA_E140) <= TOLERANCE_M and \
        abs(off.e_140s_m - ERRATA_E140_NO_LOCK) <= TOLERANCE_M

    show = rows[["case", "rotor_limits", "e_140s_m", "steady_error_m", "first_entry_s",
                 "altitude_error_m", "peak_tilt_deg", "peak_tilt_cmd_deg"]].copy()
    show["rotor speed range [rad/s]"] = [f"{a:.0f} – {b:.0f}" for a, b in
                                         zip(rows.rotor_min_rad_s, rows.rotor_max_rad_s,
                                             strict=True)]
    show["commanded range [rad/s]"] = [f"{a:.0f} – {b:.0f}" for a, b in
                                       zip(rows.rotor_cmd_min_rad_s, rows.rotor_cmd_max_rad_s,
                                           strict=True)]
    show["time at a rotor limit"] = [f"{100 * f:.2f} %" for f in rows.rotor_limit_fraction]
    rob_show = rob[["mode", "direction", "start", "inside", "status", "steady_error_m",
                    "first_entry_s", "altitude_error_m", "peak_tilt_cmd_deg",
                    "rotor_cmd_min_rad_s", "rotor_cmd_max_rad_s", "rotor_limit_fraction"]]
    imp_rob = rob[rob["mode"] == "improved"]
    rob_ok = bool((imp_rob.steady_error_m < 1e-3).all() and (imp_rob.altitude_error_m < 1e-3).all()
                  and (imp_rob.peak_tilt_cmd_deg <= 40.0 + 1e-9).all()
                  and (imp_rob.rotor_cmd_max_rad_s <= 600.0).all()
                  and (imp_rob.rotor_cmd_min_rad_s >= 0.0).all())

    figs = []
    ts_paper = results[cases[0][0]][0].run(0)
    ts_imp = results[cases[4][0]][0].run(0)
    figs.append(save_figure(
        trajectory_3d_figure([("paper mode (ideal-commands)", ts_paper),
                              ("improved mode (saturated rotors)", ts_imp)], 10.0),
        out_dir, "os4_fig7_trajectory_3d",
        "Fig. 7: OS4 3-D trajectory from (40, 0, 2) m, paper mode with rotor_limits = "
        "\"ideal-commands\" (the authors' setting) and improved mode with rotor_limits = "
        "\"saturated\""))
    figs.append(save_figure(
        tracking_figure(ts_paper, paper, 1, "Paper mode, phase lock on, rotor_limits = "
                        "\"ideal-commands\" (as the authors' script)"),
        out_dir, "os4_fig8_paper",
        "Fig. 8 (paper mode, rotor_limits = \"ideal-commands\"): x, y, z against the "
        "phase-locked reference; φ, θ, ψ against their commands; U1; U2–U4; rotor speeds "
        "(realised, clipped to [0, 600] rad/s — the body receives the unclipped commands)"))
    figs.append(save_figure(
        tracking_figure(ts_imp, OS4(), 1, "Improved mode (no phase lock, no radial "
                        "correction), rotor_limits = \"saturated\""),
        out_dir, "os4_fig8_improved",
        "Fig. 8 (improved mode, rotor_limits = \"saturated\"): same panels"))

    return (
        "OS4 quadrotor (m = 0.24 kg, I = diag(2.3, 2.3, 4.0)·10⁻³ kg m², l = 0.20 m, "
        "b = 3·10⁻⁶ N s², d = 10⁻⁷ N m s², J_r = 2·10⁻⁵ kg m², Ω ∈ [0, 600] rad/s) from "
        f"{START} m at rest, r_d = {R_D:g} m, z_d = 10 m, k_G = {K_G:g} 1/m, CCW, "
        f"{T_FINAL:g} s, fixed-step RK4 dt = {DT:g} s. *Paper mode* = the authors' cascade as "
        "in their script (errata item 6: phase-locked speed schedule; commanded U1..U4 applied "
        "to the body, rotor speeds only in the gyroscopic term = rotor_limits "
        "\"ideal-commands\"). *Improved mode* = the library default: course-rate feed-forward "
        "in the filter and course loop, centripetal acceleration feed-forward, exact "
        "tilt/thrust inversion with the tilt limit on the thrust vector, faster roll/pitch loop "
        "(48, 12) with the bank angle's rate and acceleration fed forward, yaw-rate and "
        "yaw-acceleration feed-forward, gyroscopic compensation and a rotor mixer that keeps "
        "every rotor in [0, 600] rad/s; the body receives only what the saturated rotors "
        "deliver (rotor_limits \"saturated\"). Improved mode has no radial correction and no "
        "phase lock (both remain options): it flies the law's own convergence, "
        "ė = −V tanh(k_G e), once it is up to speed, so its tube entry is GLASS's closed form "
        f"({closed:.2f} s from e0 = {START[0] - R_D:g} m at full speed from t = 0) plus the "
        f"time to get up to speed from rest (here {imp.first_entry_s - closed:+.2f} s); the "
        "paper cascade's radial correction converges faster than the law it is given "
        f"({on.first_entry_s:.2f} s).\n\n"
        "**Against the authors' code (errata):**\n\n"
        + md_table(ref_tab, {"difference": "+.3f"})
        + f"\nStandoff error within ±{TOLERANCE_M:g} m of the authors' 0.281 m / 0.273 m: "
        f"**{'yes' if ok else 'NO'}**. The standing error does not depend on the step "
        "(see `benchmarks/bench_os4.py`) or the gyro convention (it is set by the cascade's "
        "lags, which the gyroscopic term does not touch on a steady orbit). The errata's "
        "\"last exit 18.7 s\" matches our final re-entry into the tube; our last *exit* is "
        f"at {fmt(on.last_exit_s, '.2f')} s. Sign convention: this model pairs the usual U4 "
        "with Ω_r = Ω1 − Ω2 + Ω3 − Ω4 (physically consistent; the authors' script uses "
        "Ω2 + Ω4 − Ω1 − Ω3); the authors' sign changes only the transient (peak tilt row).\n\n"
        "**Both modes side by side** (same start; the body feels the rotor limits in every "
        "row except those marked ideal-commands):\n\n"
        + _human_table(show, {"steady_error_m": ".2e", "altitude_error_m": ".2e",
                              "e_140s_m": ".4f", "first_entry_s": ".2f", "peak_tilt_deg": ".2f",
                              "peak_tilt_cmd_deg": ".2f"})
        + f"\nImproved mode: steady error {imp.steady_error_m:.1e} m (mean |e| over the last "
        f"20 s; paper mode {on.steady_error_m:.3f} m, a factor "
        f"{on.steady_error_m / max(imp.steady_error_m, 1e-300):.1e} smaller), altitude error "
        f"{imp.altitude_error_m:.1e} m. The improved cascade has an exact relative equilibrium "
        "on the orbit (every steady lag is fed forward), so what remains is the law's own tail: "
        "near the orbit ė = −V tanh(k_G e) decays as exp(−k_G V t), "
        f"k_G V = {K_G * OS4().speed:g} 1/s.\n\n"
        "**Robustness** (inside and outside starts, CW and CCW, both modes):\n\n"
        + _human_table(rob_show, {"steady_error_m": ".2e", "altitude_error_m": ".2e",
                                  "first_entry_s": ".2f", "peak_tilt_cmd_deg": ".1f",
                                  "rotor_cmd_min_rad_s": ".0f", "rotor_cmd_max_rad_s": ".0f",
                                  "rotor_limit_fraction": ".4f"})
        + "\nImproved mode meets steady error < 1 mm, altitude error < 1 mm, commanded tilt "
        f"≤ 40° and rotor commands inside [0, 600] rad/s in every case: "
        f"**{'yes' if rob_ok else 'NO'}**.\n\n"
        + "\n".join(figs)
    )
