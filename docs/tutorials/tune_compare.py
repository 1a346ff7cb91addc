"""Tutorial: tune a law under a turn-rate limit, then compare the laws side by side.

Tuning (:func:`glass_guidance.analysis.tuning.tune_law`) picks the gain that enters the tube
soonest from the given starts while the commanded turn rate along the ideal trajectory never
exceeds ω_max. Comparing (:func:`glass_guidance.compare.run_compare`) runs several laws on one
vehicle, curve and set of starts, with gains either *matched* (the same near-orbit convergence
rate ρ for every law) or *tuned* (each law's best feasible gain).

Run it from the repository root: ``python docs/tutorials/tune_compare.py``; the comparison is
written to ``out/tutorials/tune_compare/`` (or ``$GLASS_TUTORIAL_OUT/tune_compare``).
"""

import os
from pathlib import Path

import numpy as np

from glass_guidance import Circle, Glass, Kinematic, Nelson, simulate
from glass_guidance.analysis.tuning import tune_law
from glass_guidance.compare import parse_compare, run_compare, summary_markdown, write_compare

OUT = Path(os.environ.get("GLASS_TUTORIAL_OUT", "out/tutorials")) / "tune_compare"
SPEED, OMEGA_MAX, TUBE = 20.0, 0.5, 0.05
START = [[450.0, -250.0]]  # the paper's outside start


def main() -> None:
    # 1. the best GLASS gain under ω_max = 0.5 rad/s from the paper's outside start
    circle = Circle(radius=200.0)
    best = tune_law(Glass(curve=circle), SPEED, OMEGA_MAX, START, tube=TUBE, t_final=80.0)
    print(f"GLASS : k_G = {best.gain:.5f} 1/m, tube entry {best.tube_time_s:.3f} s, "
          f"peak turn rate {best.peak_turn_rate_rad_s:.5f} rad/s (feasible: {best.feasible})")
    assert best.feasible and best.peak_turn_rate_rad_s <= OMEGA_MAX * (1 + 1e-9)
    # the limit is what stops the gain: a 5 % larger gain turns faster than ω_max
    bigger = Glass(curve=circle, k=1.05 * best.gain)
    run = simulate(bigger, Kinematic(speed=SPEED), START, t_final=80.0, tube=TUBE)
    assert run.metric("peak_turn_rate_rad_s")[0] > OMEGA_MAX
    # the same for a baseline: Nelson's vector field
    nelson = tune_law(Nelson(curve=circle), SPEED, OMEGA_MAX, START, tube=TUBE, t_final=120.0)
    print(f"Nelson: k   = {nelson.gain:.5f} 1/m, tube entry {nelson.tube_time_s:.3f} s, "
          f"peak turn rate {nelson.peak_turn_rate_rad_s:.5f} rad/s")
    assert np.isfinite(nelson.tube_time_s)

    # 2. every law on the paper's course loop (with feed-forward), gains matched to the same
    #    near-orbit rate ρ = V k_G of GLASS at k_G = 0.02, from four starts
    spec = parse_compare({
        "curve": {"type": "circle", "radius": 200.0},
        "vehicle": {"model": "course-loop", "speed": SPEED, "k_chi": 50.0,
                    "omega_max": OMEGA_MAX, "feedforward": True},
        "laws": {"names": ["glass", "arcsine", "lyapunov", "nelson", "l1", "npfg"]},
        "gains": {"mode": "matched", "reference": "glass", "reference_gain": 0.02},
        "starts": {"mode": "grid", "range_m": [60.0, 514.78], "bearing_deg": [-29.05, 60.0]},
        "run": {"t_final": 100.0, "tube": 0.5},
    }, source="tutorial-compare")
    result = run_compare(spec)
    write_compare(result, OUT)
    gains = result.gains[["law", "gain_name", "gain", "near_orbit_rate_1_s"]]
    print(gains.to_string(index=False))
    print(summary_markdown(result))
    table = result.table
    assert len(table) == 6 * 4
    glass_rows = table[table.law == "glass"]
    assert (glass_rows.status == "ok").all() and glass_rows.tube_entry_time_s.notna().all()
    print(f"-> {OUT}")


if __name__ == "__main__":
    main()
