"""Report section: GLASS against the field's standard loiter/standoff laws (``glass compare``).

Two comparisons on the paper's rate-limited course loop (V = 20 m/s, k_χ = 50 1/s,
ω_max = 0.5 rad/s, with feed-forward so no law carries the errata-5 bias), r_d = 200 m,
ε = 0.5 m, from the same 18 starts (three ranges incl. the paper's outside start, two
bearings, three initial look angles):

* **matched** gains — every law has GLASS's near-orbit linear convergence rate at k_G = 0.02
  (ρ = V k_G = 0.4 1/s);
* **tuned** gains — each law's best gain under ω_max along its ideal trajectories
  (:mod:`glass_guidance.analysis.tuning`).

Plus the tuned GLASS gain from the paper's outside start (ε = 0.05 m). Every number is computed
when the section runs.
"""

from __future__ import annotations

import math
from pathlib import Path

from glass_guidance.analysis.tuning import tune_law
from glass_guidance.compare.runner import run_compare
from glass_guidance.compare.spec import parse_compare
from glass_guidance.compare.summary import summary_table
from glass_guidance.geometry.curves import Circle
from glass_guidance.laws.registry import LAW_INFO, make_law
from glass_guidance.plots.compare import distribution_figure, trajectories_figure
from glass_guidance.reproduce._common import md_table, save_figure, save_runs, save_table, steps

__all__ = ["section", "comparison_spec"]

SOURCES = {
    "glass": "this paper (errata item 1 sign)",
    "arcsine": "arcsine look-angle law of the paper's comparative study",
    "lyapunov": "Frew, Lawrence & Morris, JGCD 2008 (LGVF; gain = circulation c, 2 = published)",
    "nelson": "Nelson, Barber, McLain & Beard, IEEE T-RO 2007 (orbit vector field)",
    "l1": "ArduPilot AP_L1_Control::update_loiter (Park–Deyst–How L1; T = 17 s, ζ = 0.75 "
          "defaults)",
    "npfg": "PX4 NPFG loiter, no wind (Stastny & Siegwart; T = 10 s, ζ = 0.7071 defaults)",
}


def comparison_spec(mode: str) -> dict:
    """The compare file of this section (same as ``examples/compare.toml``) in ``mode``."""
    # RK4 at dt = 0.02 s: k_χ dt = 1 for the course loop; tube-entry times move by < 2e-4 s
    # against dt = 0.01 s (tests/test_sim.py::test_event_located_inside_step and the sweep
    # benchmark's accuracy figures), at half the cost
    gains = ({"mode": "matched", "reference": "glass", "reference_gain": 0.02}
             if mode == "matched" else {"mode": "tuned", "objective": "max", "dt": 0.02})
    return {
        "curve": {"type": "circle", "radius": 200.0},
        "vehicle": {"model": "course-loop", "speed": 20.0, "k_chi": 50.0, "omega_max": 0.5,
                    "feedforward": True},
        "laws": {"names": list(LAW_INFO), "direction": "ccw"},
        "gains": gains,
        "starts": {"mode": "grid", "range_m": [60.0, 514.78, 650.0],
                   "bearing_deg": [-29.05, 60.0], "heading_deg": [180.0, 90.0, -90.0],
                   "showcase": 6},
        "run": {"t_final": 150.0, "tube": 0.5, "dt": 0.02, "steady_window": 20.0},
    }


_COLS = {"law": "law", "gain_name": "gain parameter", "gain": "gain value",
         "near_orbit_rate_1_s": "near-orbit rate ρ [1/s]", "entered": "entered tube",
         "runs": "runs", "tube_time_median_s": "tube-entry time, median [s]",
         "tube_time_p95_s": "tube-entry time, 95th pct [s]",
         "peak_turn_rate_median_rad_s": "peak turn rate, median [rad/s]",
         "peak_turn_rate_p95_rad_s": "peak turn rate, 95th pct [rad/s]",
         "statuses": "run statuses"}
_TUNE_COLS = {"law": "law", "gain_name": "gain parameter", "gain": "gain value",
              "feasible_under_limit": "feasible under ω_max",
              "tune_tube_time_s": "worst tube-entry time, ideal [s]",
              "tune_peak_turn_rate_rad_s": "peak turn rate, ideal [rad/s]"}


def section(out_dir: Path, progress: bool = False) -> str:
    """Run both comparisons and the GLASS tuning; return the section's Markdown."""
    out_dir = Path(out_dir)
    md = ["Every law behind the same protocol on the same vehicle, curve and starts "
          "(`glass compare`; input identical to `examples/compare.toml`). Laws and sources:", ""]
    md += [f"- **{n}** — {SOURCES[n]}; curves: {', '.join(LAW_INFO[n].curves)}; "
           f"{'turn-rate (a_lat/V) command' if LAW_INFO[n].cls.rate_native else 'course command'}"
           for n in LAW_INFO]
    md += ["", "Only GLASS is defined on ellipses and Lamé curves; the baselines are circle laws "
           "(their fields are radial).", ""]
    for mode in steps(("matched", "tuned"), progress, "comparison"):
        spec = parse_compare(comparison_spec(mode), f"comparison ({mode})")
        res = run_compare(spec)
        save_runs(res.table, out_dir, f"comparison_{mode}")
        tab = summary_table(res.table)
        disp = tab[list(_COLS)].rename(columns=_COLS)
        text = save_table(tab, out_dir, f"comparison_{mode}", markdown=disp,
                          formats={"gain value": ".5g", "near-orbit rate ρ [1/s]": ".4g"})
        if mode == "matched":
            head = (f"### Matched gains (near-orbit rate ρ = {res.info['matched_rate_1_s']:.4g} "
                    f"1/s, {res.info['matched_rate_source']})")
        else:
            head = (f"### Tuned gains (best feasible under ω_max = "
                    f"{res.info['omega_max_rad_s']:g} rad/s along ideal trajectories, worst-case "
                    f"tube-entry time over the starts)")
        md += [head, "", text]
        if mode == "tuned":
            g = res.gains[list(_TUNE_COLS)].rename(columns=_TUNE_COLS)
            g["feasible under ω_max"] = ["yes" if v else "no (least violation)"
                                         for v in g["feasible under ω_max"]]
            col = "worst tube-entry time, ideal [s]"
            g[col] = g[col].where(g[col].abs() < math.inf)  # inf (never entered) -> "never"
            md += ["Tuning outcome (ideal kinematics; *no* = no gain satisfies the limit and "
                   "enters the tube from every start, the least violation is used):", "",
                   md_table(g, {"gain value": ".5g"}, missing="never"), ""]
        md.append(save_figure(trajectories_figure(res), out_dir, f"comparison_{mode}_trajectories",
                              f"All laws from the paper's outside start (heading at the centre), "
                              f"{mode} gains"))
        md.append(save_figure(distribution_figure(res), out_dir,
                              f"comparison_{mode}_distributions",
                              f"Tube-entry time ECDF and peak turn rate per law, {mode} gains"))
    glass = tune_law(make_law("glass", Circle(radius=200.0), 1), 20.0, 0.5, [[450.0, -250.0]],
                     tube=0.05, t_final=80.0)
    e0 = math.hypot(450.0, -250.0) - 200.0
    md += ["### GLASS gain selection (`glass tune examples/tune_glass_outside.toml`)", "",
           f"From (450, −250) m (e0 = {e0:.2f} m), V = 20 m/s, ω_max = 0.5 rad/s, ε = 0.05 m: "
           f"best k_G = **{glass.gain:.5f} 1/m**, tube-entry time {glass.tube_time_s:.3f} s, peak "
           f"turn rate {glass.peak_turn_rate_rad_s:.5f} rad/s (closed-form course rate "
           f"`Glass.command(...).course_rate` along the simulated ideal trajectory: "
           f"{glass.peak_turn_rate_check_rad_s:.5f} rad/s).", ""]
    return "\n".join(md) + "\n"
