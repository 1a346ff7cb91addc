"""Regenerate docs/assets/overview.png (the figure of the home page and the README).

GLASS (k_G = 0.03 1/m, counter-clockwise) on a Lamé curve around a rectangular structure, ideal
kinematics at 20 m/s, from eight starts inside and outside; right: |e| against time on a log
axis, with Theorem 3's closed-form tube-entry times marked.

Run from the repository root: ``python docs/assets/make_overview_figure.py``.
"""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from glass_guidance import Glass, Kinematic, Lame, simulate
from glass_guidance.analysis.closed_form import tube_entry_time

K, V, TUBE = 0.03, 20.0, 0.05


def main() -> None:
    curve = Lame(a=160.0, b=100.0, n=4.0)
    angles = np.radians([20.0, 75.0, 140.0, 200.0, 250.0, 320.0])
    starts = [(420.0 * np.cos(a), 300.0 * np.sin(a)) for a in angles] + [(120.0, 10.0),
                                                                          (-40.0, -80.0)]
    res = simulate(Glass(curve=curve, k=K), Kinematic(speed=V), starts, t_final=40.0,
                   tube=TUBE, record_dt=0.05)
    fig = Figure(figsize=(10.0, 4.2), layout="constrained")
    ax, ax_e = fig.subplots(1, 2, width_ratios=(1.3, 1.0))
    pts = curve.points(721)
    ax.fill(pts[:, 0] * 0.45, pts[:, 1] * 0.4, color="0.8", label="structure")
    ax.plot(pts[:, 0], pts[:, 1], "k--", lw=1.2, label="standoff curve")
    t_cf = tube_entry_time(res.metric("initial_error_m"), K, V, TUBE)
    for i in range(len(starts)):
        ts = res.run(i)
        (line,) = ax.plot(ts["x"], ts["y"], lw=1.3)
        ax.plot(*starts[i], "o", color=line.get_color(), ms=4)
        ax_e.semilogy(ts["t"], np.abs(ts["e"]), color=line.get_color(), lw=1.3)
        ax_e.plot(t_cf[i], TUBE, "|", color=line.get_color(), ms=12, mew=2)
    ax.set(aspect="equal", xlabel="x [m] (East)", ylabel="y [m] (North)",
           title="GLASS onto a Lamé standoff curve (CCW)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=8,
              frameon=False)
    ax_e.axhline(TUBE, color="k", ls=":", lw=1)
    ax_e.text(39.0, TUBE * 1.3, "tube ε = 0.05 m", ha="right", va="bottom", fontsize=8)
    ax_e.set(xlabel="t [s]", ylabel="|e| [m]", ylim=(1e-3, 1e3),
             title="|standoff error|; ticks: Theorem 3")
    out = Path(__file__).with_name("overview.png")
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
