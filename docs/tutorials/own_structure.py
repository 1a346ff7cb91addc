"""Tutorial: your own structure — an ellipse and a Lamé superellipse, flown clockwise.

A structure is described by its standoff curve in polar form d = r(γ) about a centre: a
circle, an ellipse (semi-axes a along the curve's x axis, b along its y axis) or a Lamé
superellipse |x/a|^n + |y/b|^n = 1 (n ≥ 2, a rounded rectangle), each with a centre and a
rotation. GLASS uses r(γ) and r'(γ) through a = r'(γ)/d, so its reduced dynamics
ė = −V tanh(k_G e) — and Theorem 3's closed-form tube-entry time — hold on every such curve.

Run it from the repository root: ``python docs/tutorials/own_structure.py``; it writes its
figures to ``out/tutorials/own_structure/`` (or ``$GLASS_TUTORIAL_OUT/own_structure``).
"""

import math
import os
from pathlib import Path

import numpy as np

from glass_guidance import Ellipse, Glass, Kinematic, Lame, simulate, wrap_angle
from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.io.scenario import parse_scenario
from glass_guidance.io.writers import write_figure
from glass_guidance.plots import four_panel
from glass_guidance.run import run_scenario, write_run

OUT = Path(os.environ.get("GLASS_TUTORIAL_OUT", "out/tutorials")) / "own_structure"
SPEED, K, TUBE = 20.0, 0.03, 0.05


def main() -> None:
    # 1. a 60 m × 30 m building seen from a 40 m standoff, as a Lamé curve (n = 4), and a
    #    rotated ellipse around an off-centre structure; both flown clockwise (direction = -1)
    lame = Lame(a=70.0, b=55.0, n=4.0)
    ellipse = Ellipse(a=300.0, b=150.0, center=(50.0, -20.0), rotation=math.radians(20.0))
    starts = {lame: [[250.0, 100.0], [10.0, 5.0]], ellipse: [[-500.0, 300.0], [60.0, 0.0]]}

    for curve, pos in starts.items():
        law = Glass(curve=curve, k=K, direction=-1)
        res = simulate(law, Kinematic(speed=SPEED), pos, t_final=60.0, tube=TUBE,
                       record_dt=0.05)
        t_sim = res.metric("tube_entry_time_s")
        t_cf = tube_entry_time(res.metric("initial_error_m"), K, SPEED, TUBE)
        print(f"{curve.name:8s} e0 = {np.round(res.metric('initial_error_m'), 2)} m: "
              f"tube entry {np.round(t_sim, 4)} s, closed form {np.round(t_cf, 4)} s")
        # Theorem 3 holds on any curve under ideal kinematics
        assert np.all(np.abs(t_sim - t_cf) < 1e-5)
        # clockwise: the line-of-sight angle decreases once on the curve
        for i in range(len(pos)):
            ts = res.run(i)
            gamma = np.unwrap(ts["gamma"])
            late = ts["t"] > t_sim[i]
            assert np.all(np.diff(gamma[late]) < 0)
        fig = four_panel(res, curve, labels=["outside", "inside"], tube=TUBE,
                         title=f"GLASS, clockwise, on a {curve.name}")
        write_figure(fig, OUT / f"{curve.name}_cw.png")

    # 2. CW mirrors CCW: reflecting the start about the curve's own x axis and flipping the
    #    direction reflects the whole trajectory (here on the Lamé curve, centred, unrotated)
    ccw = simulate(Glass(curve=lame, k=K, direction=1), Kinematic(speed=SPEED),
                   [250.0, -100.0], t_final=30.0, tube=TUBE).run(0)
    cw = simulate(Glass(curve=lame, k=K, direction=-1), Kinematic(speed=SPEED),
                  [250.0, 100.0], t_final=30.0, tube=TUBE).run(0)
    assert np.allclose(cw["x"], ccw["x"], atol=1e-6) and np.allclose(cw["y"], -ccw["y"],
                                                                        atol=1e-6)
    assert np.allclose(wrap_angle(cw["chi"] + ccw["chi"]), 0.0, atol=1e-9)
    print("clockwise run = mirror image of the counter-clockwise run: ok")

    # 3. the same structure as a scenario (what a TOML file holds), on a rate-limited course
    #    loop with feed-forward; write_run writes what `glass run` writes
    scenario = parse_scenario({
        "curve": {"type": "lame", "a": 70.0, "b": 55.0, "n": 4.0, "rotation_deg": 30.0},
        "guidance": {"law": "glass", "k": K, "direction": "cw"},
        "vehicle": {"model": "course-loop", "speed": 10.0, "k_chi": 5.0, "omega_max": 0.6,
                    "feedforward": True},
        "initial": {"position": [200.0, -150.0], "course_deg": 0.0},
        "run": {"t_final": 60.0, "tube": 0.5},
    }, source="lame_building.toml")
    result = run_scenario(scenario)
    write_run(result, OUT / "lame_building")
    s = result.summary
    print(f"scenario: status {s['status']}, tube entry {s['tube_entry_time_s']:.2f} s, peak "
          f"turn rate {s['peak_turn_rate_rad_s']:.3f} rad/s (limit 0.6), final error "
          f"{s['final_error_m']:.1e} m -> {OUT / 'lame_building'}")
    assert s["status"] == "ok" and s["tube_entry_time_s"] is not None
    assert s["peak_turn_rate_rad_s"] <= 0.6 + 1e-12


if __name__ == "__main__":
    main()
