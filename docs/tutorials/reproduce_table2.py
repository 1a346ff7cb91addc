"""Tutorial: reproduce the paper's Table 2 through the Python API.

Table 2 of the paper: ideal kinematics (χ = χ_d), V = 20 m/s, a circle of r_d = 200 m,
tube ε = 0.05 m, counter-clockwise, starting on the commanded course from an inside start
(45, −25) m and an outside start (450, −250) m, for five gains k_G. Each tube-entry time is
simulated and compared with Theorem 3's closed form and with the value printed in the paper.

Run it from the repository root: ``python docs/tutorials/reproduce_table2.py``.
``glass reproduce --out DIR`` does this and every other table and figure of the paper.
"""

import numpy as np
import pandas as pd

from glass_guidance import Circle, Glass, Kinematic, simulate
from glass_guidance.analysis.closed_form import tube_entry_time

SPEED, R_D, TUBE = 20.0, 200.0, 0.05
STARTS = {"inside": (45.0, -25.0), "outside": (450.0, -250.0)}
# Table 2 as printed in the paper [s]
PAPER = {
    0.02: (22.956, 31.276),
    0.04: (14.328, 22.641),
    0.06: (11.689, 20.002),
    0.08: (10.444, 18.757),
    0.10: (9.729, 18.042),
}


def main() -> None:
    rows = []
    for k, paper in PAPER.items():
        law = Glass(curve=Circle(radius=R_D), k=k, direction=1)
        # both starts in one call: one compiled integrator, one run per row
        res = simulate(law, Kinematic(speed=SPEED), list(STARTS.values()), t_final=60.0,
                       tube=TUBE, record=False)
        e0 = res.metric("initial_error_m")
        closed = tube_entry_time(e0, k, SPEED, TUBE)  # Theorem 3
        for i, start in enumerate(STARTS):
            rows.append({"start": start, "k_G [1/m]": k, "e0 [m]": e0[i],
                         "simulated [s]": res.metric("tube_entry_time_s")[i],
                         "closed form [s]": closed[i], "paper [s]": paper[i]})
    table = pd.DataFrame(rows)
    table["sim − closed form [s]"] = table["simulated [s]"] - table["closed form [s]"]
    table["sim − paper [s]"] = table["simulated [s]"] - table["paper [s]"]
    with pd.option_context("display.width", 140, "display.float_format", "{:.6g}".format):
        print(table.to_string(index=False))

    worst_cf = np.abs(table["sim − closed form [s]"]).max()
    worst_paper = np.abs(table["sim − paper [s]"]).max()
    print(f"\nworst |sim − closed form| = {worst_cf:.1e} s, worst |sim − paper| = "
          f"{worst_paper:.1e} s")
    # the simulation solves the closed-loop ODE, Theorem 3 the reduced one: they must agree
    assert worst_cf < 1e-6
    # the paper prints three decimals
    assert worst_paper < 1e-3
    # a larger gain enters sooner, from both starts
    for start in STARTS:
        t = table[table.start == start]["simulated [s]"].to_numpy()
        assert np.all(np.diff(t) < 0)


if __name__ == "__main__":
    main()
