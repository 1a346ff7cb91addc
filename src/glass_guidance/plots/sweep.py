"""Sweep figures, from result tables only (no simulation here, no file paths).

* :func:`heatmap_figure` — median tube-entry time over a 2-D grid (other grid fields and Monte
  Carlo draws pooled per cell).
* :func:`ecdf_figure` — empirical CDFs of the tube-entry time and of the final |error|.
* :func:`bands_figure` — percentile bands (5–95 %, 25–75 %, median) of the standoff error
  |e(t)| [m] on a log axis over a set of runs' time series, with the fraction of runs outside
  the curve below.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from glass_guidance.plots.labels import metric_label
from glass_guidance.plots.series import decade_floor, log_limits
from glass_guidance.plots.ticks import set_log_scale

__all__ = ["heatmap_figure", "ecdf_figure", "bands_figure", "error_matrix"]


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def heatmap_figure(table: pd.DataFrame, x: str, y: str,
                   value: str = "tube_entry_time_s", title: str = "") -> Any:
    """Median of ``value`` per (``x``, ``y``) grid cell; cells never entering the tube in grey.

    Parameters
    ----------
    table : DataFrame
        Sweep table with numeric columns ``x``, ``y`` (grid fields) and ``value``.
    """
    plt = _plt()
    piv = table.pivot_table(index=y, columns=x, values=value, aggfunc="median", dropna=False)
    xs, ys = piv.columns.to_numpy(float), piv.index.to_numpy(float)
    z = np.ma.masked_invalid(piv.to_numpy(float))
    fig, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.8")
    im = ax.imshow(z, origin="lower", aspect="auto", cmap=cmap,
                   extent=(-0.5, len(xs) - 0.5, -0.5, len(ys) - 0.5))
    ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs], rotation=45 if len(xs) > 8 else 0)
    ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    if z.size <= 150:
        for i in range(len(ys)):
            for j in range(len(xs)):
                v = z[i, j]
                ax.text(j, i, "never" if np.ma.is_masked(v) else f"{v:.3g}", ha="center",
                        va="center", fontsize=7, color="w" if not np.ma.is_masked(v) else "k")
    fig.colorbar(im, ax=ax, label=f"median {metric_label(value)}")
    ax.set_title(title or f"median {metric_label(value)} over the grid")
    return fig


def _ecdf(v: NDArray) -> tuple[NDArray, NDArray]:
    v = np.sort(v[np.isfinite(v)])
    return v, np.arange(1, v.size + 1) / max(v.size, 1)


def ecdf_figure(table: pd.DataFrame, title: str = "") -> Any:
    """ECDFs of ``tube_entry_time_s`` (runs never entering count as missing mass) and of
    ``|final_error_m|`` (log scale)."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    n = len(table)
    t = table["tube_entry_time_s"].to_numpy(float)
    x, f = _ecdf(t)
    a1.step(x, f * (x.size / max(n, 1)), where="post")
    a1.set_xlabel("tube-entry time [s]")
    a1.set_ylabel("fraction of runs")
    a1.set_ylim(0, 1.02)
    a1.set_title(f"tube entry ({n - x.size} of {n} runs never enter)")
    a1.grid(alpha=0.3)
    e = np.abs(table["final_error_m"].to_numpy(float))
    x, f = _ecdf(e)
    a2.step(np.maximum(x, 1e-12), f, where="post")
    if x.size and x[0] > 0 and x[-1] / x[0] > 10.0:  # log axis only over a wide range
        set_log_scale(a2, "x")
    else:
        a2.ticklabel_format(axis="x", style="sci", scilimits=(-3, 3), useOffset=False)
    a2.set_xlabel("|final error| [m]")
    a2.set_ylabel("fraction of runs")
    a2.grid(alpha=0.3, which="both")
    a2.set_title("final standoff error")
    if title:
        fig.suptitle(title)
    return fig


def error_matrix(ts: pd.DataFrame) -> tuple[NDArray, NDArray]:
    """Common time grid [s] and matrix (runs × samples) of e [m] from a long series table;
    samples after a run ended are NaN."""
    t = np.unique(ts["t"].to_numpy(float))
    runs = np.unique(ts["run"].to_numpy())
    m = np.full((runs.size, t.size), np.nan)
    ri = np.searchsorted(runs, ts["run"].to_numpy())
    ti = np.searchsorted(t, ts["t"].to_numpy(float))
    m[ri, ti] = ts["e"].to_numpy(float)
    return t, m


def bands_figure(t: NDArray, e: NDArray, tube: float | None = None, title: str = "") -> Any:
    """Percentile bands of |e(t)| [m] over runs (rows of ``e``) on a log axis, and below them
    the fraction of runs outside the curve (e > 0) — the sign a log axis cannot show.

    A log axis has no linear region, so the bands do not kink at the tube edge (a symlog axis,
    linear inside ±ε, would make every band bend there). Samples after a run ended are NaN and
    left out of the percentiles.
    """
    plt = _plt()
    fig, (ax, ax_s) = plt.subplots(2, 1, figsize=(7.5, 5.6), sharex=True,
                                   height_ratios=(3.2, 1.0), layout="constrained")
    mag = np.abs(e)
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            p = np.nanpercentile(mag, [5, 25, 50, 75, 95], axis=0)
            n_ok = np.sum(np.isfinite(e), axis=0)
            outside = np.where(n_ok > 0, np.sum(e > 0, axis=0) / np.maximum(n_ok, 1), np.nan)
    h = [ax.fill_between(t, p[0], p[4], alpha=0.25, color="C0", lw=0, label="5–95 %"),
         ax.fill_between(t, p[1], p[3], alpha=0.45, color="C0", lw=0, label="25–75 %"),
         ax.plot(t, p[2], color="C0", lw=1.5, label="median")[0]]
    if tube:
        h.append(ax.axhline(tube, color="k", lw=0.9, ls=":", label=f"tube ε = {tube:g} m"))
    finite = p[np.isfinite(p)]
    top = float(finite.max()) if finite.size else 1.0
    set_log_scale(ax, "y")
    ax.set_ylim(*log_limits(p, decade_floor(top, tube)))
    ax.set_ylabel("standoff error |e| [m] (log)")
    ax.grid(alpha=0.3, which="major")
    ax.set_title(title or f"error percentiles over {e.shape[0]} runs")
    ax.legend(handles=h, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False,
              fontsize="small", borderaxespad=0.0)
    ax_s.plot(t, outside, color="C1", lw=1.2)
    ax_s.set_ylim(-0.02, 1.02)
    ax_s.set_ylabel("fraction\ne > 0")
    ax_s.set_xlabel("t [s]")
    ax_s.grid(alpha=0.3)
    return fig
