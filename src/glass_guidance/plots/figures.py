"""Figures in the paper's four-panel style, built from result objects only.

Every function here takes simulation results (:class:`~glass_guidance.sim.SimResult` or
:class:`~glass_guidance.sim.result.RunTimeSeries`) and returns a :class:`matplotlib.figure.Figure`.
Nothing here runs a simulation or writes a file: the caller (a study, the CLI) decides where a
figure goes (see :func:`glass_guidance.io.writers.write_figure`). Figures are created with the
object-oriented API (no ``pyplot`` state), so they are independent of the active backend.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MultipleLocator

from glass_guidance.geometry.curves import Curve
from glass_guidance.plots.layout import fit_margins, fixed_grid, is_fixed, legend_rows
from glass_guidance.plots.series import (
    common_unwrap_deg,
    decade_floor,
    log_limits,
    sign_split,
    unwrapped_deg,
)
from glass_guidance.plots.ticks import set_log_scale
from glass_guidance.sim.result import RunTimeSeries, SimResult

__all__ = ["four_panel", "scenario_figure", "collect_runs", "figure_legend", "PANEL_TITLES",
           "ERROR_SCALES"]

#: Titles of the four panels, in order (paper's sub-captions).
PANEL_TITLES = (
    "UAV trajectories",
    "Standoff error profiles",
    "Turn rate profiles",
    "Curvature with standoff error",
)

RunLike = RunTimeSeries | SimResult


def collect_runs(results: RunLike | Sequence[RunLike]) -> list[RunTimeSeries]:
    """Flatten results into a list of run time series.

    Parameters
    ----------
    results : SimResult, RunTimeSeries or sequence of them
        A :class:`SimResult` contributes every one of its runs (it must have been recorded).

    Returns
    -------
    list of RunTimeSeries
    """
    items = [results] if isinstance(results, RunTimeSeries | SimResult) else list(results)
    runs: list[RunTimeSeries] = []
    for item in items:
        if isinstance(item, SimResult):
            runs.extend(item.run(i) for i in range(len(item)))
        elif isinstance(item, RunTimeSeries):
            runs.append(item)
        else:
            raise TypeError(f"expected SimResult or RunTimeSeries, got {type(item).__name__}")
    if not runs:
        raise ValueError("no runs to plot")
    return runs


def _labels(labels: Sequence[str] | None, n: int) -> list[str]:
    if labels is None:
        return [f"run {i}" for i in range(n)]
    labels = list(labels)
    if len(labels) != n:
        raise ValueError(f"labels: expected {n} labels (one per run), got {len(labels)}")
    return labels


ERROR_SCALES = ("log", "linear")

#: line style of the two error branches on a log |e| axis
OUTSIDE_STYLE = "-"
INSIDE_STYLE = "--"


def _sign_handles(seen: set[str]) -> list[tuple[Line2D, str]]:
    """Legend proxies of the error branches actually drawn."""
    out = []
    if "outside" in seen:
        out.append((Line2D([], [], color="0.25", ls=OUTSIDE_STYLE, lw=1.3),
                    "|e|, e > 0 (outside the curve)"))
    if "inside" in seen:
        out.append((Line2D([], [], color="0.25", ls=INSIDE_STYLE, lw=1.3),
                    "|e|, e < 0 (inside the curve)"))
    return out


def _draw_curve(ax: Axes, curve: Curve) -> list[tuple[Line2D, str]]:
    pts = curve.points(721)
    (ln,) = ax.plot(pts[:, 0], pts[:, 1], "k--", lw=1.2, zorder=5)
    (cen,) = ax.plot(*curve.center, "k+", ms=9, mew=1.5, ls="none")
    return [(ln, "standoff curve"), (cen, "curve centre")]


def _limit_lines(ax: Axes, value: float, label: str, symmetric: bool = True,
                 style: str = ":") -> tuple[Line2D, str]:
    for sgn in ((1.0, -1.0) if symmetric else (1.0,)):
        ln = ax.axhline(sgn * value, color="0.4", ls=style, lw=1.1)
    return ln, label


def figure_legend(fig: Figure, entries: Sequence[tuple[Any, str]], ncol: int | None = None
                  ) -> int:
    """One legend for the whole figure, outside every axes (below them), duplicates dropped;
    returns its number of rows.

    A legend inside an axes can cover data (the curve, its centre, the start points); placed
    outside, it never does. On a figure of :func:`~glass_guidance.plots.layout.fixed_grid` it
    sits in the bottom margin that :func:`~glass_guidance.plots.layout.fit_margins`
    reserves; otherwise the layout engine makes room for it.
    """
    seen: dict[str, Any] = {}
    for handle, label in entries:
        seen.setdefault(label, handle)
    if not seen:
        return 0
    n = len(seen)
    ncol = ncol or min(n, 5)
    fig.legend(list(seen.values()), list(seen),
               loc="lower center" if is_fixed(fig) else "outside lower center",
               ncol=ncol, fontsize="small", frameon=False)
    return legend_rows(n, ncol)


def _draw_error(ax: Axes, t: np.ndarray, e: np.ndarray, color: Any, scale: str,
                seen: set[str]) -> None:
    if scale == "linear":
        ax.plot(t, e, color=color, lw=1.3)
        return
    tt, out, ins, _ = sign_split(t, e)
    if np.isfinite(out).any():
        ax.plot(tt, out, color=color, lw=1.3, ls=OUTSIDE_STYLE)
        seen.add("outside")
    if np.isfinite(ins).any():
        ax.plot(tt, ins, color=color, lw=1.3, ls=INSIDE_STYLE)
        seen.add("inside")


def _draw_curvature(ax: Axes, e: np.ndarray, kappa: np.ndarray, color: Any, scale: str) -> None:
    if scale == "linear":
        ax.plot(e, kappa, color=color, lw=1.3)
        return
    _, out, ins, (kap,) = sign_split(np.arange(e.size, dtype=float), e, kappa)
    if np.isfinite(out).any():
        ax.plot(out, kap, color=color, lw=1.3, ls=OUTSIDE_STYLE)
    if np.isfinite(ins).any():
        ax.plot(ins, kap, color=color, lw=1.3, ls=INSIDE_STYLE)


def _draw_panels(
    axes: Sequence[Axes],
    runs: list[RunTimeSeries],
    names: list[str],
    curve: Curve,
    tube: float | None,
    omega_max: float | None,
    error_scale: str,
    colors: Sequence[str] | None = None,
) -> list[tuple[Any, str]]:
    """Draw the four paper panels on ``axes``; return the legend entries of the figure."""
    if error_scale not in ERROR_SCALES:
        raise ValueError(f"error_scale must be one of {ERROR_SCALES}, got {error_scale!r}")
    ax_traj, ax_err, ax_rate, ax_curv = axes
    entries: list[tuple[Any, str]] = []
    curve_entries = _draw_curve(ax_traj, curve)
    seen: set[str] = set()
    e_abs = []
    for k, (run, name) in enumerate(zip(runs, names, strict=True)):
        t, e, x, y = (np.asarray(run[c], dtype=float) for c in ("t", "e", "x", "y"))
        e_abs.append(np.abs(e))
        (line,) = ax_traj.plot(x, y, lw=1.3, color=None if colors is None else colors[k])
        color: Any = line.get_color()  # a colour spec: a name or an RGB(A) tuple
        entries.append((line, name))
        ax_traj.plot(x[:1], y[:1], "o", color=color, ms=5, mec="k", mew=0.6, zorder=6)
        _draw_error(ax_err, t, e, color, error_scale, seen)
        ax_rate.plot(t, np.asarray(run["turn_rate"], dtype=float), color=color, lw=1.3)
        _draw_curvature(ax_curv, e, np.asarray(run["curvature"], dtype=float), color,
                        error_scale)
    entries += curve_entries
    entries.append((Line2D([], [], marker="o", color="0.6", mec="k", mew=0.6, ls="none"),
                    "start"))
    ax_traj.set_aspect("equal", adjustable="datalim")
    ax_traj.set(xlabel="x [m]", ylabel="y [m]", title=PANEL_TITLES[0])
    if tube is not None and tube > 0:
        entries.append(_limit_lines(ax_err, tube, f"tube ε = {tube:g} m",
                                    symmetric=error_scale == "linear"))
    if error_scale == "log":
        allv = np.concatenate(e_abs) if e_abs else np.zeros(0)
        finite = allv[np.isfinite(allv)]
        top = float(finite.max()) if finite.size else 1.0
        lims = log_limits(allv, decade_floor(top, tube))
        set_log_scale(ax_err, "y")
        ax_err.set_ylim(*lims)
        set_log_scale(ax_curv, "x")
        ax_curv.set_xlim(*lims)
        ax_err.set(xlabel="t [s]", ylabel="|e| [m] (log scale)", title=PANEL_TITLES[1])
        ax_curv.set(xlabel="|e| [m] (log scale)")
        entries += _sign_handles(seen)
    else:
        ax_err.set(xlabel="t [s]", ylabel="e [m]", title=PANEL_TITLES[1])
        ax_curv.set(xlabel="e [m]")
    if omega_max is not None and math.isfinite(omega_max):
        entries.append(_limit_lines(ax_rate, omega_max, f"±ω_max = {omega_max:g} rad/s",
                                    style="-."))
    ax_rate.set(xlabel="t [s]", ylabel="turn rate χ̇ [rad/s]", title=PANEL_TITLES[2])
    ax_curv.set(ylabel="curvature κ = χ̇/V [1/m]", title=PANEL_TITLES[3])
    return entries


def four_panel(
    results: RunLike | Sequence[RunLike],
    curve: Curve,
    labels: Sequence[str] | None = None,
    *,
    tube: float | None = None,
    omega_max: float | None = None,
    title: str | None = None,
    error_scale: str = "log",
    figsize: tuple[float, float] = (11.0, 9.0),
    colors: Sequence[str] | None = None,
) -> Figure:
    """Paper-style four-panel figure of one or several runs.

    Panels: (a) trajectories with the standoff curve, its centre and the start points, (b)
    standoff error vs time with the tube ε, (c) turn rate vs time with ±ω_max, (d) trajectory
    curvature vs standoff error. One legend for the figure sits below the panels, so it never
    covers a curve, the centre or a start point.

    Parameters
    ----------
    results : SimResult, RunTimeSeries or sequence of them
        Recorded runs to draw (every run of a SimResult is drawn).
    curve : Curve
        Standoff curve drawn in the trajectory panel.
    labels : sequence of str, optional
        One legend label per run (default ``run i``).
    tube : float, optional
        Tube half-width ε [m]; drawn in the error panel.
    omega_max : float, optional
        Turn-rate limit [rad/s]; draws ±ω_max in the turn-rate panel (skipped when infinite).
    title : str, optional
        Figure title.
    error_scale : {'log', 'linear'}
        ``log`` (default): |e| on a logarithmic axis, the sign shown by the line style (solid
        e > 0 outside the curve, dashed e < 0 inside; a zero crossing runs off the bottom of the
        axis). A log axis has no linear region, so nothing kinks at the tube edge; it shows
        errors of hundreds of metres and the tube together, and exponential convergence as a
        straight line. The axis spans the data, down to at most three decades below ε.
        ``linear``: signed e with ±ε.
    figsize : tuple of float
        Figure size [in].
    colors : sequence of str, optional
        One Matplotlib colour per run (default: the colour cycle).

    Returns
    -------
    matplotlib.figure.Figure
        Figure with exactly four axes, in the order of :data:`PANEL_TITLES`.
    """
    runs = collect_runs(results)
    names = _labels(labels, len(runs))
    if error_scale not in ERROR_SCALES:
        raise ValueError(f"error_scale must be one of {ERROR_SCALES}, got {error_scale!r}")
    if colors is not None and len(colors) != len(runs):
        raise ValueError(f"colors: expected {len(runs)} colours (one per run), got {len(colors)}")
    fig = Figure(figsize=figsize)
    gs = fixed_grid(fig, 2, 2)
    axes = [fig.add_subplot(gs[i, j]) for i in range(2) for j in range(2)]
    entries = _draw_panels(axes, runs, names, curve, tube, omega_max, error_scale, colors)
    rows = figure_legend(fig, entries)
    fit_margins(fig, rows, title)
    return fig


def _draw_course(ax: Axes, t: np.ndarray, run: RunTimeSeries) -> list[tuple[Any, str]]:
    """Course (and command, when recorded) on one common unwrapping: tracking = overlap."""
    chi = np.asarray(run["chi"], dtype=float)
    if "chi_d" not in run:  # a trajectory evaluated from samples has no command
        (ln,) = ax.plot(t, unwrapped_deg(chi), lw=1.3, color="C0")
        ax.set(xlabel="t [s]", ylabel="course χ [deg] (unwrapped)", title="Course")
        return [(ln, "course χ")]
    chi_deg, chi_d_deg = common_unwrap_deg(chi, np.asarray(run["chi_d"], dtype=float))
    (ln,) = ax.plot(t, chi_deg, lw=1.6, color="C0")
    (lc,) = ax.plot(t, chi_d_deg, "--", lw=1.2, color="C3")
    ax.set(xlabel="t [s]", ylabel="[deg] (common unwrap)", title="Course and command")
    return [(ln, "course χ"), (lc, "command χ_d (same unwrap as χ)")]


def _draw_look_angle(ax: Axes, t: np.ndarray, lam: np.ndarray) -> None:
    """Look angle, unwrapped (a ±180° wrap is not a jump), settled value in (−180°, 180°]."""
    deg = unwrapped_deg(lam, "end")
    ax.plot(t, deg, lw=1.3, color="C0")
    ok = deg[np.isfinite(deg)]
    if ok.size:  # ticks at multiples of 90°: the orbit values ±90° read directly
        span = float(ok.max() - ok.min())
        ax.yaxis.set_major_locator(MultipleLocator(
            90.0 if span <= 720.0 else 180.0 * math.ceil(span / 1440.0)))
    ax.set(xlabel="t [s]", ylabel="λ = χ − γ [deg] (unwrapped)", title="Look angle")


def scenario_figure(
    run: RunTimeSeries | SimResult,
    curve: Curve,
    *,
    tube: float | None = None,
    omega_max: float | None = None,
    title: str | None = None,
    label: str = "vehicle",
) -> Figure:
    """Figure of a single run (used by ``glass run``): four paper panels plus course and look angle.

    Parameters
    ----------
    run : RunTimeSeries or SimResult
        The run (a SimResult must hold exactly one run).
    curve : Curve
        Standoff curve.
    tube : float, optional
        Tube half-width ε [m].
    omega_max : float, optional
        Turn-rate limit [rad/s].
    title : str, optional
        Figure title.
    label : str
        Legend label of the run.

    Returns
    -------
    matplotlib.figure.Figure
        Figure with six axes: the four of :func:`four_panel` (same order), then course and
        commanded course vs time [deg] on one common unwrapping (the command only when the run
        has a ``chi_d`` column; a locked-on run shows overlapping lines), then the unwrapped
        look angle vs time [deg].
    """
    runs = collect_runs(run)
    if len(runs) != 1:
        raise ValueError(f"scenario_figure draws one run, got {len(runs)}")
    series = runs[0]
    fig = Figure(figsize=(15.0, 9.0))
    gs = fixed_grid(fig, 2, 3)
    # creation order = fig.axes order: the four paper panels first, then course, look angle
    cells = (gs[0, 0], gs[0, 1], gs[1, 0], gs[1, 1], gs[0, 2], gs[1, 2])
    axes = [fig.add_subplot(cell) for cell in cells]
    entries = _draw_panels(axes[:4], [series], [label], curve, tube, omega_max, "log")
    t = np.asarray(series["t"], dtype=float)
    entries += _draw_course(axes[4], t, series)
    _draw_look_angle(axes[5], t, np.asarray(series["lambda"], dtype=float))
    rows = figure_legend(fig, entries, ncol=6)
    fit_margins(fig, rows, title)
    return fig
