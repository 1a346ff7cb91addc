"""Compute any set of sweep runs: expand, group into vectorised kernel batches, summarise.

:func:`compute_runs` is the unit of work of every executor (local chunks, Dask tasks) and the
runner ``glass compare`` may share: give it a spec and run indices, get one table row per run.
Runs that share a law kernel, vehicle model and run settings go through one
:func:`~glass_guidance.sim.simulate_packed` call with one parameter row per run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from glass_guidance.io.scenario import ScenarioError
from glass_guidance.sim.result import SUMMARY_METRICS
from glass_guidance.sim.simulate import initial_states, simulate_packed
from glass_guidance.sweep.expand import apply_overrides, build_scenario, run_inputs
from glass_guidance.sweep.spec import SweepSpec

__all__ = ["compute_runs", "ChunkResult", "METRIC_COLUMNS", "input_columns"]

NOISE_FIELD = "run.position_noise_std"
#: metric columns of the sweep table (the scenario summary's metrics), SI units
#: ``analytic_applies`` is 1.0 where the closed form's model (ideal kinematics: χ = χ_d at
#: constant speed) is the vehicle that flew, 0.0 where the closed form is only a reference,
#: NaN where the law has none
METRIC_COLUMNS = tuple(SUMMARY_METRICS) + ("analytic_tube_entry_time_s", "analytic_applies")


@dataclass
class ChunkResult:
    """Rows of a set of runs.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per run: ``run, seed``, grid/draw indices, input columns, metrics, ``status``,
        ``message``.
    timeseries : pandas.DataFrame or None
        Long table (``run, t, x, y, e, ...``) when asked for, else None.
    """

    table: pd.DataFrame
    timeseries: pd.DataFrame | None = None


def _hashable(v: Any) -> Any:
    return tuple(_hashable(x) for x in v) if isinstance(v, list) else v


def input_columns(spec: SweepSpec, values: list[dict[str, Any]]) -> dict[str, NDArray]:
    """Flatten the varied inputs: numbers -> float64, vectors -> ``field[k]`` columns."""
    cols: dict[str, NDArray] = {}
    for name in spec.fields:
        vals = [v[name] for v in values]
        first = vals[0] if vals else None
        if isinstance(first, list):
            width = max(len(v) for v in vals)
            arr = np.full((len(vals), width), np.nan)
            for j, v in enumerate(vals):
                arr[j, :len(v)] = v
            for k in range(width):
                cols[f"{name}[{k}]"] = arr[:, k]
        elif all(isinstance(v, int | float) and not isinstance(v, bool) for v in vals):
            cols[name] = np.asarray(vals, dtype=float)
        else:
            cols[name] = np.asarray([str(v) for v in vals], dtype=object)
    return cols


@dataclass
class _Batch:
    law_type: Any
    vehicle_type: Any
    t_final: float
    dt: float
    steady_window: float
    record_dt: float
    rows: list[int]
    lp: list[NDArray]
    cp: list[NDArray]
    vp: list[NDArray]
    s0: list[NDArray]
    tube: list[float]
    noise: list[float]
    seed: list[int]
    laws: list[Any]
    speed: list[float]


def compute_runs(spec: SweepSpec, index: NDArray[np.int64], keep_timeseries: bool = False,
                 threads: int | None = None) -> ChunkResult:
    """Simulate runs ``index`` of ``spec`` and return their table rows (and series if asked).

    Parameters
    ----------
    spec : SweepSpec
        Validated sweep.
    index : array of int
        Global run indices (any order, any subset).
    keep_timeseries : bool
        Also return every run's time series, sampled every ``run.record_dt`` seconds.
    threads : int, optional
        Kernel threads (default: the simulator's, one per core); never changes a result.

    Returns
    -------
    ChunkResult
        Rows in the order of ``index``. Runs whose drawn inputs make an invalid scenario get
        ``status = "invalid"`` and the validation message; the others the simulator's status.
    """
    index = np.asarray(index, dtype=np.int64)
    n = index.size
    values, seeds = run_inputs(spec, index)
    met = {name: np.full(n, np.nan) for name in METRIC_COLUMNS}
    status = np.array(["invalid"] * n, dtype=object)
    message = np.array([""] * n, dtype=object)

    groups: dict[tuple, list[int]] = {}
    for j, v in enumerate(values):
        key = tuple((f, _hashable(x)) for f, x in v.items()
                    if not f.startswith("initial.") and f != NOISE_FIELD)
        groups.setdefault(key, []).append(j)

    batches: dict[tuple, _Batch] = {}
    for rows in groups.values():
        first = values[rows[0]]
        data = apply_overrides(spec.base, first)
        try:
            scn = build_scenario(data, f"run {int(index[rows[0]])}")
            law, vehicle = scn.build()
        except ScenarioError as exc:
            message[rows] = str(exc).splitlines()[0]
            continue
        base_noise = float(scn.run.position_noise_std)
        dim = scn.vehicle.position_dim  # what the vehicle takes: [x, y] or [x, y, z]
        ok_rows, pos, crs, noise = [], [], [], []
        for j in rows:
            p = values[j].get("initial.position", scn.initial.position)
            c = values[j].get("initial.course_deg", scn.initial.course_deg)
            s = values[j].get(NOISE_FIELD, base_noise)
            if not (isinstance(p, list) and len(p) == dim
                    and all(isinstance(x, int | float) and not isinstance(x, bool)
                            and math.isfinite(x) for x in p)):
                message[j] = (f"run {int(index[j])}: initial.position: vehicle model "
                              f"{scn.vehicle.plugin_cls.name!r} takes {dim} finite coordinates "
                              f"(got {p!r})")
            elif bool(law.curve.at_centre(p[0], p[1])):
                message[j] = (f"run {int(index[j])}: initial.position: start is at the curve "
                              "centre, where the line-of-sight angle is undefined")
            elif c is not None and not math.isfinite(c):
                message[j] = f"run {int(index[j])}: initial.course_deg: must be finite"
            elif not (math.isfinite(s) and s >= 0):
                message[j] = f"run {int(index[j])}: {NOISE_FIELD}: must be >= 0"
            else:
                ok_rows.append(j)
                pos.append(p)
                crs.append(math.nan if c is None else math.radians(c))
                noise.append(float(s))
        if not ok_rows:
            continue
        s0 = initial_states(law, vehicle, np.asarray(pos, float), np.asarray(crs, float))
        run = scn.run
        dt = float(vehicle.default_dt() if run.dt is None else run.dt)
        bkey = (type(law), law.rate_native, type(vehicle), run.t_final, dt,
                run.steady_window, run.record_dt)
        b = batches.get(bkey)
        if b is None:
            b = batches[bkey] = _Batch(type(law), type(vehicle), run.t_final,
                                       dt, run.steady_window, run.record_dt,
                                       *[[] for _ in range(10)])
        lp, cp, vp = law.params(), law.curve.params(), vehicle.params()
        for k, j in enumerate(ok_rows):
            b.rows.append(j)
            b.lp.append(lp)
            b.cp.append(cp)
            b.vp.append(vp)
            b.s0.append(s0[k])
            b.tube.append(run.tube)
            b.noise.append(noise[k])
            b.seed.append(int(seeds[j]))
            b.laws.append(law)
            b.speed.append(float(vehicle.speed))

    series = []
    for b in batches.values():
        batch_rows = np.asarray(b.rows)
        kw: dict[str, Any] = {} if threads is None else {"threads": int(threads)}
        noise_std = np.asarray(b.noise)
        if np.any(noise_std > 0):
            kw.update(noise_std=noise_std, noise_seed=np.asarray(b.seed, dtype=np.uint64))
        res = simulate_packed(b.law_type, b.vehicle_type, np.vstack(b.lp),
                              np.vstack(b.cp), np.vstack(b.vp), np.vstack(b.s0),
                              np.asarray(b.tube), b.t_final, b.dt, record=keep_timeseries,
                              record_dt=b.record_dt, steady_window=b.steady_window,
                              speed=np.asarray(b.speed), **kw)
        m = res.metrics
        for name in SUMMARY_METRICS:
            met[name][batch_rows] = m[name].to_numpy()
        status[batch_rows] = m["status"].to_numpy()
        e0 = m["initial_error_m"].to_numpy()
        s0 = np.vstack(b.s0)
        cp = np.vstack(b.cp)
        d0 = np.hypot(s0[:, 0] - cp[:, 1], s0[:, 1] - cp[:, 2])
        speed = np.asarray(b.speed)
        tube = np.asarray(b.tube)
        # laws in a batch share a kernel but may differ in gain: evaluate per law object
        by_law: dict[int, list[int]] = {}
        for k, law in enumerate(b.laws):
            by_law.setdefault(id(law), []).append(k)
        for ks in by_law.values():
            ks_a = np.asarray(ks)
            closed = b.laws[ks[0]].closed_form_tube_time(speed[ks_a], e0[ks_a], d0[ks_a],
                                                         tube[ks_a])
            closed = np.where(np.isfinite(e0[ks_a]), closed, np.nan)
            met["analytic_tube_entry_time_s"][batch_rows[ks_a]] = closed
            applies = bool(b.vehicle_type.ideal_course and not b.law_type.rate_native)
            met["analytic_applies"][batch_rows[ks_a]] = np.where(np.isfinite(closed),
                                                                 float(applies), np.nan)
        if keep_timeseries:
            ts = res.to_pandas()
            ts["run"] = index[batch_rows][ts["run"].to_numpy()]
            series.append(ts)

    table: dict[str, Any] = {"run": index, "seed": seeds}
    if spec.grid:
        table["grid_index"] = index // spec.n_mc
    if spec.mc_n:
        table["mc_index"] = index % spec.n_mc
    table.update(input_columns(spec, values))
    table.update(met)
    table["status"] = status.astype(str)
    table["message"] = message.astype(str)
    df = pd.DataFrame(table)
    ts_df = None
    if keep_timeseries:
        ts_df = (pd.concat(series, ignore_index=True) if series
                 else pd.DataFrame({"run": np.array([], dtype=np.int64)}))
        ts_df = ts_df.sort_values(["run", "t"], kind="stable").reset_index(drop=True)
    return ChunkResult(df, ts_df)
