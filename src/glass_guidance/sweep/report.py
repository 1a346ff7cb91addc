"""Markdown summary and figures of a finished sweep (reads only the columns it needs)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from glass_guidance.io.writers import write_csv, write_figure_safely, write_text
from glass_guidance.plots.labels import metric_label, plain
from glass_guidance.sweep.spec import SweepSpec
from glass_guidance.sweep.store import SweepStore

__all__ = ["write_report", "band_runs", "metric_stats", "BAND_SAMPLE", "CSV_MAX_RUNS"]

#: runs re-simulated (deterministically, with series) for the error-band figure
BAND_SAMPLE = 400
#: ``runs.csv`` is written next to ``runs.parquet`` up to this many runs
CSV_MAX_RUNS = 200_000
_STAT_METRICS = ("tube_entry_time_s", "analytic_tube_entry_time_s", "tube_last_exit_time_s",
                 "initial_error_m", "final_error_m", "peak_turn_rate_rad_s",
                 "saturated_fraction", "path_length_m")


def _f(v: float) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v:.4g}"


def metric_stats(table: pd.DataFrame, metrics: tuple[str, ...] = _STAT_METRICS) -> pd.DataFrame:
    """Per-metric count of finite values, mean, 5/50/95th percentiles and max."""
    rows: list[tuple[Any, ...]] = []
    for name in metrics:
        if name not in table:
            continue
        v = table[name].to_numpy(float)
        v = v[np.isfinite(v)]
        if v.size:
            p5, p50, p95 = np.percentile(v, [5, 50, 95])
            rows.append((name, v.size, v.mean(), p5, p50, p95, v.max()))
        else:
            rows.append((name, 0, math.nan, math.nan, math.nan, math.nan, math.nan))
    return pd.DataFrame(rows, columns=["metric", "finite", "mean", "p5", "p50", "p95", "max"])


def _md_table(df: pd.DataFrame) -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(_f(v) if isinstance(v, float) else str(v) for v in row)
                     + " |")
    return "\n".join(lines)


def _numeric_grid_fields(spec: SweepSpec) -> list[str]:
    return [k for k, v in spec.grid.items()
            if all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)]


def band_runs(spec: SweepSpec) -> NDArray[np.int64]:
    """Indices of the (at most :data:`BAND_SAMPLE`) evenly spaced runs whose series the
    error-band figure shows; empty for a sweep without Monte Carlo draws."""
    if not spec.mc_n:
        return np.zeros(0, dtype=np.int64)
    return np.unique(np.linspace(0, spec.n_runs - 1, min(spec.n_runs, BAND_SAMPLE))
                     .astype(np.int64))


def write_report(spec: SweepSpec, store: SweepStore, outcome: Any,
                 band_series: pd.DataFrame | None = None) -> tuple[Path, list[Path]]:
    """Write ``summary.md``, ``runs.csv`` (small sweeps) and the figures; return their paths."""
    out = store.out
    grid_cols = _numeric_grid_fields(spec)
    cols = ["run", "status", "grid_index", *grid_cols, *_STAT_METRICS]
    table = store.read_columns(cols).to_pandas()
    figures: list[Path] = []
    if spec.n_runs <= CSV_MAX_RUNS:
        write_csv(pd.read_parquet(out / "runs.parquet"), out / "runs.csv")

    lines = [f"# Sweep `{spec.name}`", "",
             f"- source: `{spec.source}`",
             f"- runs: {spec.n_runs}"
             + (f" = grid {' × '.join(map(str, spec.grid_shape))}" if spec.grid else "")
             + ((" ×" if spec.grid else " =") + f" {spec.mc_n} Monte Carlo draws"
                if spec.mc_n else ""),
             f"- root seed: {spec.seed} (run i: `SeedSequence({spec.seed}).spawn(n)[i]`"
             + (", common random numbers across grid points" if spec.common_random_numbers
                else "") + ")",
             f"- this invocation: {outcome.n_computed} runs computed in {outcome.n_chunks} "
             f"chunks, {outcome.wall_s:.2f} s"
             + (f" ({outcome.n_computed / outcome.wall_s:.0f} runs/s)"
                if outcome.n_computed and outcome.wall_s > 0 else ""),
             "- table: `runs.parquet` (one row per run)"
             + ("" if spec.n_runs > CSV_MAX_RUNS else ", `runs.csv`"),
             ""]
    if spec.grid:
        lines += ["## Grid", ""]
        for k, v in spec.grid.items():
            shown = ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v)
            lines.append(f"- `{k}`: {shown}")
        lines.append("")
    if spec.mc_fields:
        lines += ["## Monte Carlo draws", ""] + [
            f"- `{k}`: {d.kind}, {plain(d.params)}"
            for k, d in spec.mc_fields.items()] + [""]
    counts = table["status"].value_counts()
    lines += ["## Status", "", _md_table(pd.DataFrame({"status": counts.index.astype(str),
                                                       "runs": counts.to_numpy()})), ""]
    entered = np.isfinite(table["tube_entry_time_s"].to_numpy(float))
    lines += [f"Runs entering the tube: {int(entered.sum())} of {len(table)} "
              f"({100.0 * entered.mean():.2f} %).", ""]
    stats = metric_stats(table)
    stats["metric"] = [metric_label(m) for m in stats["metric"]]
    stats = stats.rename(columns={"finite": "runs with a value", "p5": "5th pct",
                                  "p50": "median", "p95": "95th pct"})
    lines += ["## Metrics over all runs", "", _md_table(stats), ""]
    if "analytic_applies" in table:
        applies = table["analytic_applies"].to_numpy(float)
        known = np.isfinite(applies)
        if known.any():
            what = ("is the model these runs flew" if np.all(applies[known] == 1.0) else
                    "is not the vehicle these runs flew, so it is a reference, not a "
                    "prediction" if np.all(applies[known] == 0.0) else
                    "applies to the runs with analytic_applies = 1 only")
            lines += [f"The closed-form tube-entry time assumes ideal kinematics (χ = χ_d at "
                      f"constant speed): that {what}.", ""]
    if spec.grid and spec.n_grid <= 200:
        g = table.groupby("grid_index", sort=True)
        per = pd.DataFrame({
            "runs": g.size(),
            "entered": g["tube_entry_time_s"].apply(lambda s: int(np.isfinite(s).sum())),
            "median tube-entry time [s]": g["tube_entry_time_s"].median(),
            "95th pct tube-entry time [s]": g["tube_entry_time_s"].quantile(0.95),
            "median closed-form time [s]": g["analytic_tube_entry_time_s"].median(),
            "median abs final error [m]": g["final_error_m"].apply(lambda s: s.abs().median()),
        })
        keys = g[grid_cols].first() if grid_cols else pd.DataFrame(index=per.index)
        per = pd.concat([keys, per], axis=1).reset_index(drop=True)
        lines += ["## By grid point", "", _md_table(per), ""]

    if len(grid_cols) >= 2:
        from glass_guidance.plots.sweep import heatmap_figure

        p = write_figure_safely(lambda: heatmap_figure(
            table, grid_cols[0], grid_cols[1], title=f"{spec.name}: median tube-entry time [s]"),
            out / "figures" / "heatmap_tube_time.png")
        if p is not None:
            figures.append(p)
    if spec.mc_n:
        from glass_guidance.plots.sweep import bands_figure, ecdf_figure, error_matrix

        p = write_figure_safely(lambda: ecdf_figure(table, title=spec.name),
                                out / "figures" / "ecdf.png")
        if p is not None:
            figures.append(p)
        ts = band_series
        if ts is not None and len(ts):
            t, e = error_matrix(ts)
            tube = spec.base.get("run", {}).get("tube", 0.05)
            p = write_figure_safely(lambda: bands_figure(
                t, e, tube=tube, title=f"{spec.name}: error percentiles over "
                f"{e.shape[0]} evenly spaced runs"), out / "figures" / "error_bands.png")
            if p is not None:
                figures.append(p)
    if figures:
        lines += ["## Figures", ""] + [f"![{p.stem}]({p.relative_to(out)})" for p in figures]
        lines.append("")
    path = write_text("\n".join(lines), out / "summary.md")
    return path, figures
