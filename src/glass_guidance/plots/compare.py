"""Comparison figures (from a :class:`~glass_guidance.compare.runner.CompareResult` only).

* :func:`trajectories_figure` — the paper's four panels (trajectory, error, turn rate, curvature)
  with every law from the same (showcase) start;
* :func:`distribution_figure` — ECDF of tube-entry time and box plots of peak turn rate per law.

Nothing here runs a simulation or writes a file.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from glass_guidance.plots.figures import four_panel

__all__ = ["trajectories_figure", "distribution_figure"]


def trajectories_figure(result: Any) -> Figure:
    """Four-panel figure of every law from the showcase start of ``result``."""
    names = list(result.showcase)
    curve = result.spec.curve.build()
    wmax = result.info.get("omega_max_rad_s")
    if wmax is None:
        wmax = result.info["vehicle"].get("omega_max", result.info["vehicle"].get(
            "omega_course_max"))
    i = result.info["showcase_start"]
    row = result.table[(result.table["start"] == i)].iloc[0]
    head = row["heading0_deg"]
    head = "commanded course" if not np.isfinite(head) else f"look angle {head:.0f}°"
    title = (f"All laws from start {i}: range {row['range0_m']:.0f} m, bearing "
             f"{row['bearing0_deg']:.0f}°, {head}; gains {result.info['gain_mode']}")
    with np.errstate(invalid="ignore"):  # a law undefined at this start has NaN samples
        return four_panel([result.showcase[n] for n in names], curve, names,
                          tube=result.info["tube_m"],
                          omega_max=None if wmax is None else float(wmax), title=title)


def distribution_figure(result: Any) -> Figure:
    """ECDF of tube-entry time (runs that never entered sit at +inf) and peak-turn-rate boxes."""
    tab = result.table
    names = list(dict.fromkeys(tab["law"]))
    fig = Figure(figsize=(11.0, 4.5), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    for n in names:
        t = tab.loc[tab["law"] == n, "tube_entry_time_s"].to_numpy(float)
        total = len(t)
        t = np.sort(t[np.isfinite(t)])
        if t.size:
            y = np.arange(1, t.size + 1) / total
            ax1.step(np.concatenate([[0.0], t]), np.concatenate([[0.0], y]), where="post",
                     label=f"{n} ({t.size}/{total} entered)")
        else:
            ax1.plot([], [], label=f"{n} (0/{total} entered)")
    ax1.set_xlabel("tube-entry time [s]")
    ax1.set_ylabel("fraction of starts")
    ax1.set_ylim(0, 1.02)
    ax1.set_title("ECDF of tube-entry time")
    ax1.legend(fontsize=8)
    data = [tab.loc[tab["law"] == n, "peak_turn_rate_rad_s"].to_numpy(float) for n in names]
    data = [d[np.isfinite(d)] for d in data]
    ax2.boxplot(data, tick_labels=names, showfliers=True)
    wmax = result.info.get("omega_max_rad_s")
    if wmax is not None:
        ax2.axhline(wmax, color="k", ls="--", lw=0.8, label="ω_max")
        ax2.legend(fontsize=8)
    ax2.set_ylabel("peak turn rate [rad/s]")
    ax2.set_title("Peak turn rate per law")
    return fig
