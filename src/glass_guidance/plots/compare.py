"""Comparison figures (from a :class:`~glass_guidance.compare.runner.CompareResult` only).

* :func:`trajectories_figure` — the paper's four panels (trajectory, error, turn rate, curvature)
  with every law from the same (showcase) start;
* :func:`distribution_figure` — ECDF of tube-entry time and box plots of peak turn rate per law.

A law that produced nothing to draw (undefined from the start, e.g. the arcsine law near the
centre) is named in a note instead of getting an empty legend entry or an empty box; a panel with
no data at all is left out; ω_max is drawn on every turn-rate panel. Nothing here runs a
simulation or writes a file.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from glass_guidance.plots.figures import figure_legend, four_panel

__all__ = ["trajectories_figure", "distribution_figure", "turn_rate_limit", "law_notes",
           "law_colors"]


def turn_rate_limit(result: Any) -> float | None:
    """ω_max [rad/s] of a comparison: the tuning limit, else the vehicle's (None: unlimited)."""
    info = result.info
    w = info.get("omega_max_rad_s")
    if w is None:
        veh = info.get("vehicle", {})
        w = veh.get("omega_max", veh.get("omega_course_max"))
    if w is None:
        return None
    w = float(w)
    return w if math.isfinite(w) else None


def law_notes(table: Any, laws: list[str], start: int | None = None) -> dict[str, str]:
    """Why a law has nothing to draw: its statuses (at ``start``, or over every start) when no
    run of it entered the tube, e.g. ``{"arcsine": "infeasible from all 18 starts"}``."""
    notes = {}
    for n in laws:
        sub = table[table["law"] == n]
        if start is not None:
            sub = sub[sub["start"] == start]
        if not len(sub) or np.isfinite(sub["tube_entry_time_s"].to_numpy(float)).any():
            continue
        counts = sub["status"].value_counts()
        where = f"from start {start}" if start is not None else \
            f"from all {len(sub)} starts" if len(counts) == 1 else f"over {len(sub)} starts"
        notes[n] = ", ".join(f"{k} {v}" if len(counts) > 1 else str(k)
                             for k, v in counts.items()) + f" {where}"
    return notes


def law_colors(result: Any) -> dict[str, str]:
    """One colour per law, by its place in the table: the same in every comparison figure."""
    return {n: f"C{k % 10}" for k, n in enumerate(dict.fromkeys(result.table["law"]))}


def _drawable(run: Any) -> bool:
    e = np.asarray(run["e"], dtype=float)
    return bool(np.isfinite(e).sum() > 1)


def trajectories_figure(result: Any) -> Figure:
    """Four-panel figure of every law from the showcase start of ``result``.

    A law whose showcase run has no finite samples (undefined there) is left out of the panels
    and named, with its status, in the title.
    """
    curve = result.spec.curve.build()
    wmax = turn_rate_limit(result)
    i = result.info["showcase_start"]
    row = result.table[(result.table["start"] == i)].iloc[0]
    head = row["heading0_deg"]
    head = "commanded course" if not np.isfinite(head) else f"look angle {head:.0f}°"
    title = (f"All laws from start {i}: range {row['range0_m']:.0f} m, bearing "
             f"{row['bearing0_deg']:.0f}°, {head}; gains {result.info['gain_mode']}")
    runs = {n: result.showcase[n].run(0) for n in result.showcase}
    drawn = [n for n, r in runs.items() if _drawable(r)]
    missing = [n for n in result.table["law"].unique() if n not in drawn]
    if missing:
        every = law_notes(result.table, missing)
        here = law_notes(result.table, missing, start=i)
        title += "\nnot drawn (nothing to draw from this start): " + ", ".join(
            f"{n} ({every.get(n) or here.get(n) or 'no record'})" for n in missing)
    if not drawn:
        raise ValueError("trajectories_figure: no law has a drawable run from the showcase start")
    with np.errstate(invalid="ignore"):  # a law undefined part of the way has NaN samples
        return four_panel([runs[n] for n in drawn], curve, drawn, tube=result.info["tube_m"],
                          omega_max=wmax, title=title, colors=[law_colors(result)[n]
                                                               for n in drawn])


def distribution_figure(result: Any) -> Figure:
    """ECDF of tube-entry time and peak-turn-rate boxes per law (with ω_max).

    Laws that never entered the tube get no ECDF line, laws without a finite peak turn rate no
    box: both are named in a note under the panel. A panel without any data is dropped.
    """
    tab = result.table
    names = list(dict.fromkeys(tab["law"]))
    entry = {n: tab.loc[tab["law"] == n, "tube_entry_time_s"].to_numpy(float) for n in names}
    peak = {n: tab.loc[tab["law"] == n, "peak_turn_rate_rad_s"].to_numpy(float) for n in names}
    peak = {n: v[np.isfinite(v)] for n, v in peak.items()}
    never = law_notes(tab, names)
    has_ecdf = any(np.isfinite(v).any() for v in entry.values())
    has_box = any(v.size for v in peak.values())
    panels = [p for p, ok in (("ecdf", has_ecdf), ("box", has_box)) if ok]
    fig = Figure(figsize=(5.8 * max(len(panels), 1) + 0.6, 5.0), layout="constrained")
    if not panels:
        fig.suptitle("No law entered the tube or has a turn-rate record: "
                     + "; ".join(f"{n}: {s}" for n, s in never.items()))
        return fig
    axes = dict(zip(panels, np.atleast_1d(fig.subplots(1, len(panels))), strict=True))
    colors = law_colors(result)
    entries: list[tuple[Any, str]] = []
    if "ecdf" in axes:
        ax = axes["ecdf"]
        for n in names:
            t = entry[n]
            ok = np.sort(t[np.isfinite(t)])
            if not ok.size:
                continue
            y = np.arange(1, ok.size + 1) / t.size
            (ln,) = ax.step(np.concatenate([[0.0], ok]), np.concatenate([[0.0], y]),
                            where="post", color=colors[n])
            entries.append((ln, f"{n} ({ok.size}/{t.size} entered)"))
        ax.set(xlabel="tube-entry time [s]", ylabel="fraction of starts", ylim=(0, 1.02),
               title="ECDF of tube-entry time")
        if never:
            ax.set_xlabel("tube-entry time [s]\nnever entered: "
                          + "; ".join(f"{n} ({s})" for n, s in never.items()))
    if "box" in axes:
        ax = axes["box"]
        shown = [n for n in names if peak[n].size]
        bp = ax.boxplot([peak[n] for n in shown], tick_labels=shown, showfliers=False,
                        patch_artist=True, medianprops={"color": "k"})
        jitter = np.random.default_rng(0)  # fixed: the figure is reproducible
        for k, (patch, n) in enumerate(zip(bp["boxes"], shown, strict=True), 1):
            patch.set(facecolor=colors[n], alpha=0.45)
            # every run as a dot: a box collapsed at ω_max (all runs saturate) stays visible
            ax.plot(k + jitter.uniform(-0.18, 0.18, peak[n].size), peak[n], "o", ms=3.5,
                    color=colors[n], alpha=0.7, mec="none", zorder=3)
        wmax = turn_rate_limit(result)
        if wmax is not None:
            ln = ax.axhline(wmax, color="k", ls="-.", lw=1.0)
            entries.append((ln, f"ω_max = {wmax:g} rad/s"))
        ax.set(ylabel="peak turn rate [rad/s]",
               title=f"Peak turn rate per law ({len(tab) // max(len(names), 1)} starts, one dot "
                     "each)")
        lacking = [n for n in names if not peak[n].size]
        if lacking:
            ax.set_xlabel("no turn-rate record: " + ", ".join(
                f"{n} ({never.get(n, 'no run to the end')})" for n in lacking))
    figure_legend(fig, entries, ncol=min(len(entries), 4))
    return fig
