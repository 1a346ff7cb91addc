"""Gain selection under a turn-rate limit: fastest tube entry whose turn rate never exceeds ω_max.

For a law (its curve and direction fixed), a ground speed V, a turn-rate limit ω_max and a set
of starting states, :func:`tune_law` searches the law's primary gain (see
:mod:`glass_guidance.laws.registry`) for the value that minimises the tube-entry time (the worst
case over the starts, or their mean) subject to

    max over starts and time of |ω_cmd(t)| <= ω_max   along the ideal (kinematic) trajectories.

How the turn rate is evaluated
    Every candidate is simulated under ideal kinematics (:class:`~glass_guidance.Kinematic`,
    fixed-step RK4). For a course law (GLASS, arcsine, Lyapunov, Nelson) the vehicle follows
    χ = χ_d and its turn rate is the law's **closed-form** course rate χ̇_d (for GLASS:
    ``Glass.command(x, y).course_rate``), evaluated by the law kernel at every step; for a
    rate-native law (L1, NPFG) it is the commanded ω = a_lat/V along the trajectory (χ̇ = ω).
    For the selected gain the peak is recomputed from the recorded trajectory through the public
    ``law.command(x, y, course=None).course_rate`` (course laws), which must agree.

Search
    A log-spaced grid over the gain range, then repeated local refinement around the best
    feasible grid point (each round shrinks the bracket four-fold), so a constraint boundary is
    located to ~1e-4 relative. A gain is *feasible* when every run ends ``ok``, enters the tube,
    and respects ω_max.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from glass_guidance.laws.base import GuidanceLaw
from glass_guidance.laws.registry import LAW_INFO, with_gain
from glass_guidance.sim.simulate import initial_states, simulate, simulate_packed
from glass_guidance.vehicles.planar import Kinematic

__all__ = ["TuneResult", "tune_law", "evaluate_gains", "RATE_METHOD"]

RATE_METHOD = {
    False: ("closed-form commanded course rate chi_d_dot (law kernel, ideal kinematics chi = "
            "chi_d) at every RK4 step of the simulated ideal trajectory"),
    True: ("commanded turn rate omega = a_lat/V (rate-native law) at every RK4 step of the "
           "simulated kinematic trajectory (chi_dot = omega)"),
}


@dataclass
class TuneResult:
    """Outcome of :func:`tune_law`.

    Attributes
    ----------
    law : GuidanceLaw
        The law with its best gain (or, if none is feasible, the gain of least violation).
    gain_name : str
        Name of the tuned parameter.
    gain : float
        Its value.
    feasible : bool
        Whether the constraint holds at ``gain``.
    tube_time_s : float
        Objective at ``gain``: worst-case (or mean) tube-entry time over the starts [s].
    peak_turn_rate_rad_s : float
        Peak |turn rate| over starts at ``gain`` [rad/s].
    peak_turn_rate_check_rad_s : float
        The same peak recomputed from the recorded trajectories via ``law.command`` (course
        laws; NaN for rate-native laws).
    omega_max : float
        The limit [rad/s].
    rate_method : str
        How the turn rate was evaluated.
    objective : str
        ``"max"`` or ``"mean"`` over starts.
    evaluations : pandas.DataFrame
        Every gain tried: gain, objective (inf unless every start entered the tube), peak turn
        rate, number of starts that entered, objective over those, feasible. If no gain is
        feasible the least-violating one is returned (``feasible=False``): within ω_max with the
        most starts entering the tube (then fastest), else the smallest peak turn rate.
    per_start : pandas.DataFrame
        Metrics of each start at the selected gain.
    """

    law: GuidanceLaw
    gain_name: str
    gain: float
    feasible: bool
    tube_time_s: float
    peak_turn_rate_rad_s: float
    peak_turn_rate_check_rad_s: float
    omega_max: float
    rate_method: str
    objective: str
    evaluations: pd.DataFrame = field(repr=False)
    per_start: pd.DataFrame = field(repr=False)


def _prep(law: GuidanceLaw, speed: float, positions: ArrayLike, courses: ArrayLike | None):
    pos = np.atleast_2d(np.asarray(positions, dtype=float))
    if pos.ndim != 2 or pos.shape[1] != 2 or pos.shape[0] == 0:
        raise ValueError("positions must be an (N, 2) array of start positions [m]")
    crs = None if courses is None else np.broadcast_to(np.asarray(courses, float),
                                                       (pos.shape[0],))
    return pos, crs


def evaluate_gains(
    law: GuidanceLaw,
    gains: ArrayLike,
    speed: float,
    positions: ArrayLike,
    courses: ArrayLike | None = None,
    *,
    tube: float,
    t_final: float,
    dt: float = 0.01,
) -> pd.DataFrame:
    """Simulate ``law`` at each of ``gains`` from every start under ideal kinematics.

    Returns one row per (gain, start) with the simulator's metrics plus ``gain`` and ``start``.
    Gains the law rejects (``ValueError``) give rows with status ``invalid-gain``.
    """
    pos, crs = _prep(law, speed, positions, courses)
    veh = Kinematic(speed=speed)
    lps, s0s, keys, bad = [], [], [], []
    for g in np.asarray(gains, dtype=float):
        try:
            lg = with_gain(law, float(g))
        except ValueError:
            bad.append(float(g))
            continue
        s0 = initial_states(lg, veh, pos, crs)
        for j in range(pos.shape[0]):
            lps.append(lg.params())
            s0s.append(s0[j])
            keys.append((float(g), j))
    frames = []
    if lps:
        res = simulate_packed(type(law), Kinematic, np.array(lps),
                              law.curve.params(), veh.params(), np.array(s0s), tube, t_final,
                              dt, record=False, speed=speed)
        m = res.metrics.copy()
        m.insert(0, "gain", [k[0] for k in keys])
        m.insert(1, "start", [k[1] for k in keys])
        frames.append(m)
    for g in bad:
        frames.append(pd.DataFrame({"gain": [g] * pos.shape[0], "start": range(pos.shape[0]),
                                    "status": "invalid-gain"}))
    return pd.concat(frames, ignore_index=True)


def _score(rows: pd.DataFrame, omega_max: float, objective: str) -> pd.DataFrame:
    out = []
    for g, grp in rows.groupby("gain", sort=True):
        entry = grp["tube_entry_time_s"].to_numpy(dtype=float) if "tube_entry_time_s" in grp \
            else np.full(len(grp), np.nan)
        peak = grp["peak_turn_rate_rad_s"].to_numpy(dtype=float) \
            if "peak_turn_rate_rad_s" in grp else np.full(len(grp), np.nan)
        entered = (grp["status"] == "ok").to_numpy() & np.isfinite(entry)
        ok = bool(np.all(entered))
        pk = float(np.nanmax(peak)) if np.any(np.isfinite(peak)) else math.inf
        sub = entry[entered]
        partial = (float(np.max(sub)) if objective == "max" else float(np.mean(sub))) \
            if sub.size else math.inf
        out.append({"gain": float(g), "objective_s": partial if ok else math.inf,
                    "peak_turn_rate_rad_s": pk, "entered": int(entered.sum()),
                    "entered_all": ok, "objective_entered_s": partial,
                    "feasible": ok and pk <= omega_max * (1.0 + 1e-12)})
    return pd.DataFrame(out)


def tune_law(
    law: GuidanceLaw,
    speed: float,
    omega_max: float,
    positions: ArrayLike,
    courses: ArrayLike | None = None,
    *,
    tube: float = 0.05,
    t_final: float = 120.0,
    dt: float = 0.01,
    bounds: tuple[float, float] | None = None,
    objective: Literal["max", "mean"] = "max",
    n_grid: int = 25,
    n_refine: int = 6,
) -> TuneResult:
    """Best gain of ``law`` under the turn-rate limit ``omega_max`` (see module docstring).

    Parameters
    ----------
    law : GuidanceLaw
        Registered law (curve and direction as wanted; its current gain is ignored).
    speed : float
        Ground speed V [m/s].
    omega_max : float
        Turn-rate limit [rad/s], > 0.
    positions : array_like, shape (N, 2)
        Start positions [m].
    courses : array_like, optional
        Initial courses [rad] (matter for rate-native laws only); default: the law's command.
    tube : float
        Tube half-width ε [m].
    t_final : float
        Simulated time per run [s]; a start that does not enter the tube in it is infeasible.
    dt : float
        RK4 step [s].
    bounds : (float, float), optional
        Search range of |gain|; default the registry's range.
    objective : {"max", "mean"}
        Minimise the worst-case or the mean tube-entry time over the starts.
    n_grid, n_refine : int
        Grid size and number of local refinement rounds.
    """
    if law.name not in LAW_INFO:
        raise ValueError(f"law: {law.name!r} is not a registered law")
    if not (math.isfinite(omega_max) and omega_max > 0):
        raise ValueError(f"omega_max must be a finite number > 0, got {omega_max!r}")
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"speed must be a finite number > 0, got {speed!r}")
    if objective not in ("max", "mean"):
        raise ValueError(f"objective must be 'max' or 'mean', got {objective!r}")
    info = LAW_INFO[law.name]
    lo, hi = info.bounds if bounds is None else (float(bounds[0]), float(bounds[1]))
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"bounds must satisfy 0 < low < high, got {(lo, hi)!r}")
    pos, crs = _prep(law, speed, positions, courses)
    sign = info.sign

    def run(mags):
        rows = evaluate_gains(law, sign * np.asarray(mags), speed, pos, crs, tube=tube,
                              t_final=t_final, dt=dt)
        return rows, _score(rows, omega_max, objective)

    grid = np.geomspace(lo, hi, n_grid)
    rows, table = run(grid)
    all_rows = [rows]
    scores = [table]
    for _ in range(n_refine):
        cur = pd.concat(scores, ignore_index=True).drop_duplicates("gain")
        cur["mag"] = np.abs(cur["gain"])
        cur = cur.sort_values("mag").reset_index(drop=True)
        feas = cur[cur["feasible"]]
        if feas.empty:
            break
        i = int(feas["objective_s"].idxmin())
        a = cur["mag"].iloc[max(i - 1, 0)]
        b = cur["mag"].iloc[min(i + 1, len(cur) - 1)]
        if b / a < 1 + 1e-6:
            break
        new = np.geomspace(a, b, 9)[1:-1]
        rows, table = run(new)
        all_rows.append(rows)
        scores.append(table)
    evals = pd.concat(scores, ignore_index=True).drop_duplicates("gain")
    evals = evals.reindex(evals["gain"].abs().sort_values().index).reset_index(drop=True)
    feas = evals[evals["feasible"]]
    if feas.empty:
        # least violation: within the turn-rate limit if possible, then most starts entered,
        # then the fastest of those; otherwise the smallest peak turn rate
        within = evals[evals["peak_turn_rate_rad_s"] <= omega_max * (1.0 + 1e-12)]
        if within.empty:
            best = evals.loc[evals["peak_turn_rate_rad_s"].idxmin()]
        else:
            order = within.sort_values(["entered", "objective_entered_s"],
                                       ascending=[False, True])
            best = order.iloc[0]
    else:
        best = feas.loc[feas["objective_s"].idxmin()]
    g = float(best["gain"])
    tuned = with_gain(law, g)
    rows = pd.concat(all_rows, ignore_index=True)
    per = rows[rows["gain"] == g].drop_duplicates("start").drop(columns=["gain"])
    per = per.reset_index(drop=True)
    check = _closed_form_peak(tuned, speed, pos, crs, tube, t_final, dt)
    return TuneResult(
        law=tuned, gain_name=info.gain, gain=g, feasible=bool(best["feasible"]),
        tube_time_s=float(best["objective_s"]),
        peak_turn_rate_rad_s=float(best["peak_turn_rate_rad_s"]),
        peak_turn_rate_check_rad_s=check, omega_max=float(omega_max),
        rate_method=RATE_METHOD[law.rate_native], objective=objective,
        evaluations=evals, per_start=per,
    )


def _closed_form_peak(law, speed, pos, crs, tube, t_final, dt) -> float:
    """Peak |χ̇_d| via ``law.command(x, y).course_rate`` on recorded ideal trajectories."""
    if law.rate_native:
        return math.nan
    with np.errstate(invalid="ignore"):  # runs where the law is undefined hold NaN samples
        res = simulate(law, Kinematic(speed=speed), pos, crs, t_final=t_final, tube=tube,
                       dt=dt, record=True)
    peak = 0.0
    for i in range(len(res)):
        with np.errstate(invalid="ignore"):
            run = res.run(i)
        rate = np.abs(law.command(run["x"], run["y"], None, speed).course_rate)
        rate = rate[np.isfinite(rate)]
        if rate.size:
            peak = max(peak, float(rate.max()))
    return peak
