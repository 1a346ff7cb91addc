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

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from glass_guidance.geometry.curves import Curve
from glass_guidance.sim.result import RunTimeSeries, SimResult

__all__ = ["four_panel", "scenario_figure", "collect_runs", "PANEL_TITLES"]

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


def _linthresh(tube: float | None, e_abs_max: float) -> float:
    return tube if tube is not None and tube > 0 else max(e_abs_max * 1e-3, 1e-6)


def _symlog(ax: Axes, axis: str, lin: float, lo_val: float, hi_val: float) -> None:
    """Symmetric-log scale, linear in ±``lin``; ticks at 0 and decades inside the data range."""
    (ax.set_yscale if axis == "y" else ax.set_xscale)("symlog", linthresh=lin)
    p0 = math.ceil(math.log10(lin) - 1e-9)
    ticks = [0.0]
    for sign, extent in ((1.0, hi_val), (-1.0, -lo_val)):
        if extent > lin:
            ticks += [sign * 10.0 ** p for p in range(p0, math.floor(math.log10(extent)) + 1)]
    (ax.set_yticks if axis == "y" else ax.set_xticks)(sorted(ticks))
    ax.minorticks_off()


def _error_scale(ax: Axes, scale: str, tube: float | None, lo: float, hi: float) -> None:
    if scale == "symlog":
        _symlog(ax, "y", _linthresh(tube, max(abs(lo), abs(hi))), lo, hi)
    elif scale != "linear":
        raise ValueError(f"error_scale must be 'linear' or 'symlog', got {scale!r}")


def _draw_curve(ax: Axes, curve: Curve) -> None:
    pts = curve.points(721)
    ax.plot(pts[:, 0], pts[:, 1], "k--", lw=1.2, label="standoff curve", zorder=5)
    ax.plot(*curve.center, "k+", ms=8)


def _draw_panels(
    axes: Sequence[Axes],
    runs: list[RunTimeSeries],
    names: list[str],
    curve: Curve,
    tube: float | None,
    omega_max: float | None,
    error_scale: str,
) -> None:
    """Draw the four paper panels on ``axes`` (trajectory, error, turn rate, curvature)."""
    ax_traj, ax_err, ax_rate, ax_curv = axes
    _draw_curve(ax_traj, curve)
    e_lo, e_hi = 0.0, 0.0
    for run, name in zip(runs, names, strict=True):
        df = run.to_pandas()
        t = df["t"].to_numpy()
        e = df["e"].to_numpy()
        if np.isfinite(e).any():
            e_lo = min(e_lo, float(np.nanmin(e)))
            e_hi = max(e_hi, float(np.nanmax(e)))
        (line,) = ax_traj.plot(df["x"], df["y"], lw=1.3, label=name)
        color = line.get_color()
        ax_traj.plot(df["x"].iloc[0], df["y"].iloc[0], "o", color=color, ms=4)
        ax_err.plot(t, e, color=color, lw=1.3, label=name)
        ax_rate.plot(t, df["turn_rate"], color=color, lw=1.3, label=name)
        ax_curv.plot(e, df["curvature"], color=color, lw=1.3, label=name)
    ax_traj.set_aspect("equal", adjustable="datalim")
    ax_traj.set(xlabel="x [m]", ylabel="y [m]", title=PANEL_TITLES[0])
    ax_traj.legend(fontsize="small", loc="best")
    if tube is not None:
        for sgn in (1.0, -1.0):
            ax_err.axhline(sgn * tube, color="0.4", ls=":", lw=1.0,
                           label=f"±ε = {tube:g} m" if sgn > 0 else None)
    _error_scale(ax_err, error_scale, tube, e_lo, e_hi)
    ax_err.set(xlabel="t [s]", ylabel="e [m]", title=PANEL_TITLES[1])
    ax_err.legend(fontsize="small", loc="best")
    if omega_max is not None and math.isfinite(omega_max):
        for sgn in (1.0, -1.0):
            ax_rate.axhline(sgn * omega_max, color="0.4", ls=":", lw=1.0,
                            label=f"±ω_max = {omega_max:g} rad/s" if sgn > 0 else None)
        ax_rate.legend(fontsize="small", loc="best")
    ax_rate.set(xlabel="t [s]", ylabel="turn rate χ̇ [rad/s]", title=PANEL_TITLES[2])
    if error_scale == "symlog":
        _symlog(ax_curv, "x", _linthresh(tube, max(-e_lo, e_hi)), e_lo, e_hi)
    ax_curv.set(xlabel="e [m]", ylabel="curvature κ = χ̇/V [1/m]", title=PANEL_TITLES[3])


def four_panel(
    results: RunLike | Sequence[RunLike],
    curve: Curve,
    labels: Sequence[str] | None = None,
    *,
    tube: float | None = None,
    omega_max: float | None = None,
    title: str | None = None,
    error_scale: str = "symlog",
    figsize: tuple[float, float] = (11.0, 8.5),
) -> Figure:
    """Paper-style four-panel figure of one or several runs.

    Panels: (a) trajectories with the standoff curve, (b) standoff error vs time with the
    ±ε tube, (c) turn rate vs time with ±ω_max, (d) trajectory curvature vs standoff error.

    Parameters
    ----------
    results : SimResult, RunTimeSeries or sequence of them
        Recorded runs to draw (every run of a SimResult is drawn).
    curve : Curve
        Standoff curve drawn in the trajectory panel.
    labels : sequence of str, optional
        One legend label per run (default ``run i``).
    tube : float, optional
        Tube half-width ε [m]; draws ±ε in the error panel.
    omega_max : float, optional
        Turn-rate limit [rad/s]; draws ±ω_max in the turn-rate panel (skipped when infinite).
    title : str, optional
        Figure title.
    error_scale : {'symlog', 'linear'}
        Scale of the error axes; ``symlog`` (linear inside ±ε) keeps the tube visible next to
        errors of hundreds of metres.
    figsize : tuple of float
        Figure size [in].

    Returns
    -------
    matplotlib.figure.Figure
        Figure with exactly four axes, in the order of :data:`PANEL_TITLES`.
    """
    runs = collect_runs(results)
    names = _labels(labels, len(runs))
    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    _draw_panels(axes, runs, names, curve, tube, omega_max, error_scale)
    if title:
        fig.suptitle(title)
    return fig


def _unwrapped_deg(angle: np.ndarray) -> np.ndarray:
    """Unwrapped angle [deg] of an angle series [rad]; NaN samples (an undefined course) stay
    NaN without cutting the unwrapping of the rest."""
    out = np.full(angle.shape, np.nan)
    ok = np.isfinite(angle)
    out[ok] = np.degrees(np.unwrap(angle[ok]))
    return out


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
        commanded course vs time [deg] (the command only when the run has a ``chi_d`` column),
        then look angle vs time [deg].
    """
    runs = collect_runs(run)
    if len(runs) != 1:
        raise ValueError(f"scenario_figure draws one run, got {len(runs)}")
    series = runs[0]
    fig = Figure(figsize=(15.0, 8.5), layout="constrained")
    gs = fig.add_gridspec(2, 3)
    # creation order = fig.axes order: the four paper panels first, then course, look angle
    cells = (gs[0, 0], gs[0, 1], gs[1, 0], gs[1, 1], gs[0, 2], gs[1, 2])
    axes = [fig.add_subplot(cell) for cell in cells]
    _draw_panels(axes[:4], [series], [label], curve, tube, omega_max, "symlog")
    df = series.to_pandas()
    t = df["t"].to_numpy()
    ax_chi, ax_lam = axes[4], axes[5]
    ax_chi.plot(t, _unwrapped_deg(df["chi"].to_numpy()), lw=1.3, label="course χ")
    if "chi_d" in df:  # a trajectory evaluated from samples has no command
        ax_chi.plot(t, _unwrapped_deg(df["chi_d"].to_numpy()), "--", lw=1.1,
                    label="command χ_d")
    ax_chi.set(xlabel="t [s]", ylabel="[deg] (unwrapped)",
               title="Course and command" if "chi_d" in df else "Course")
    ax_chi.legend(fontsize="small", loc="best")
    ax_lam.plot(t, np.degrees(df["lambda"].to_numpy()), lw=1.3)
    ax_lam.set(xlabel="t [s]", ylabel="λ = χ − γ [deg]", title="Look angle")
    if title:
        fig.suptitle(title)
    return fig
