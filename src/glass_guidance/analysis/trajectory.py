"""Metrics of any trajectory: the simulator's named metrics from sampled positions.

:func:`evaluate_trajectory` takes a trajectory that came from anywhere (a flight log, another
simulator, a ``timeseries.csv`` of ``glass run``) as samples ``t`` and positions in the math
frame (x East, y North, z up) and returns the metrics of ``summary.json``
(:data:`glass_guidance.sim.result.SUMMARY_METRICS`) for a standoff curve and tube.

How each metric is obtained from samples:

* standoff geometry ``d``, ``γ``, ``e = d − r(γ)`` (positive outside) with the compiled curve
  kernel the simulator uses (:func:`glass_guidance.geometry.kernels.polar_state`);
* ``ė`` at every sample: from the velocities when given (``ė = ḋ − r'(γ) γ̇``, the simulator's
  formula), otherwise the derivative of the not-a-knot cubic spline of e(t);
* tube entry / last exit / settle: located inside each sample interval on the cubic Hermite
  interpolant of e(t) with ė at both ends, with the simulator's event code (a sign change of e
  crosses the whole tube; an interval with both ends outside is searched for a graze);
* velocity (when not given): the derivative of the cubic spline of the positions; course
  ``χ = atan2(v_y, v_x)``;
* turn rate χ̇ from differences of the unwrapped course: of the velocities' course when they are
  given, else of the chords between samples (the course of the mean velocity over each
  interval). Each difference is the mean χ̇ over an interval, so a transient shorter than the
  sampling (a course loop leaving saturation) is smoothed but never overshoots a turn-rate
  limit, which the spline's second derivative does; curvature ``χ̇ / V``.

The first non-finite sample (or one at the curve centre) ends the evaluation there, and the
result's status says so (``non-finite`` / ``reached-centre``), never ``ok``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from glass_guidance.core.angles import wrap_angles
from glass_guidance.geometry.curves import Curve
from glass_guidance.geometry.kernels import polar_state
from glass_guidance.sim import kernel as _k
from glass_guidance.sim.events import tube_step
from glass_guidance.sim.result import STATUS_NAMES, SUMMARY_METRICS

if TYPE_CHECKING:
    import pandas as pd


def _frame(cols: dict[str, Any]) -> pd.DataFrame:
    import pandas as pd  # imported where used: `import glass_guidance` stays light

    return pd.DataFrame(cols)


def _empty_frame() -> pd.DataFrame:
    return _frame({})

__all__ = ["TrajectoryMetrics", "evaluate_trajectory", "SATURATION_RTOL"]

#: Relative tolerance of the saturation test |χ̇| >= (1 − rtol)·ω_max: a turn rate estimated
#: from samples sits a little below a limit the vehicle was actually held at.
SATURATION_RTOL = 1e-3

#: Extra named values of :meth:`TrajectoryMetrics.as_dict`, after ``SUMMARY_METRICS``.
EXTRA_METRICS = ("altitude_min_m", "altitude_max_m")


@dataclass(frozen=True)
class TrajectoryMetrics:
    """Metrics of one trajectory (SI units, radians; NaN where undefined).

    The metric fields are those of ``summary.json`` (same names and meaning, see
    :data:`glass_guidance.sim.result.SUMMARY_METRICS`), plus ``status`` and the altitude range
    (NaN for a planar trajectory). ``series`` holds the computed time series, one row per
    evaluated sample: ``t, x, y[, z], vx, vy, speed, e, edot, d, gamma, chi, lambda, turn_rate,
    curvature`` (the columns the figures of :mod:`glass_guidance.plots.figures` read).
    """

    tube_entry_time_s: float
    tube_last_exit_time_s: float
    tube_settle_time_s: float
    initial_error_m: float
    final_error_m: float
    steady_state_error_m: float
    peak_turn_rate_rad_s: float
    saturated_fraction: float
    path_length_m: float
    turn_effort_rad2_s: float
    min_range_m: float
    max_range_m: float
    end_time_s: float
    status: str
    altitude_min_m: float = math.nan
    altitude_max_m: float = math.nan
    series: pd.DataFrame = field(default_factory=_empty_frame, repr=False, compare=False)

    def as_dict(self) -> dict[str, Any]:
        """Named metrics as plain floats (``None`` for NaN), ordered like ``SUMMARY_METRICS``,
        then ``status`` and the altitude range."""
        out: dict[str, Any] = {name: _plain(getattr(self, name)) for name in SUMMARY_METRICS}
        out["status"] = self.status
        for name in EXTRA_METRICS:
            out[name] = _plain(getattr(self, name))
        return out


def _plain(v: float) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


# ----------------------------------------------------------------------------- compiled parts
@nb.njit(cache=True)
def _polar_series(cp, x, y, vx, vy, have_v):
    # d, γ, e at every sample and, with velocities, ė = ḋ − r'(γ) γ̇
    n = x.size
    d = np.empty(n)
    g = np.empty(n)
    e = np.empty(n)
    ed = np.full(n, np.nan)
    for i in range(n):
        di, gi, ei, r, r1, r2 = polar_state(cp, x[i], y[i])
        d[i] = di
        g[i] = gi
        e[i] = ei
        if have_v and di > 0.0:
            px = x[i] - cp[1]
            py = y[i] - cp[2]
            ddot = (px * vx[i] + py * vy[i]) / di
            gdot = (px * vy[i] - py * vx[i]) / (di * di)
            ed[i] = ddot - r1 * gdot
    return d, g, e, ed


@nb.njit(cache=True)
def _tube_events(t, e, ed, eps):
    inside = abs(e[0]) <= eps
    first = float(t[0]) if inside else math.nan  # a start inside: entered at the first sample
    settle = first
    last_exit = math.nan
    for i in range(1, t.size):
        inside, first, last_exit, settle = tube_step(inside, first, last_exit, settle, t[i - 1],
                                                     t[i] - t[i - 1], e[i - 1], ed[i - 1], e[i],
                                                     ed[i], eps)
    return first, last_exit, settle


# ----------------------------------------------------------------------------- input checks
def _samples(name: str, a: ArrayLike, n: int | None) -> NDArray[np.float64]:
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected numbers") from None
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise ValueError(f"{name}: expected an (N, 2) or (N, 3) array, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise ValueError(f"{name}: expected {n} rows (one per sample of t), got {arr.shape[0]}")
    return arr


def _check_times(t: ArrayLike) -> NDArray[np.float64]:
    try:
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("t: expected numbers") from None
    if t.ndim != 1:
        raise ValueError(f"t: expected a 1-D array of sample times, got shape {t.shape}")
    if t.size < 2:
        raise ValueError(f"t: at least 2 samples are needed, got {t.size}")
    if not np.all(np.isfinite(t)):
        i = int(np.flatnonzero(~np.isfinite(t))[0])
        raise ValueError(f"t: sample {i} is not finite ({float(t[i])!r})")
    bad = np.flatnonzero(np.diff(t) <= 0.0)
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"t: sample times must be strictly increasing "
                         f"(t[{i}] = {float(t[i])!r}, t[{i + 1}] = {float(t[i + 1])!r})")
    return t


def _check_positive(name: str, v: float, allow_inf: bool = False) -> float:
    v = float(v)
    if not (v > 0.0 and (math.isfinite(v) or (allow_inf and v == math.inf))):
        what = "a number > 0 (inf: none)" if allow_inf else "a finite number > 0"
        raise ValueError(f"{name}: must be {what}, got {v!r}")
    return v


# ----------------------------------------------------------------------------- the function
def evaluate_trajectory(
    t: ArrayLike,
    positions: ArrayLike,
    curve: Curve,
    *,
    tube: float,
    steady_window: float = 20.0,
    velocities: ArrayLike | None = None,
    turn_rate_limit: float = math.inf,
    speed: float | None = None,
    min_speed: float = 0.1,
) -> TrajectoryMetrics:
    """The named metrics of ``summary.json`` for a sampled trajectory about a standoff curve.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s], finite and strictly increasing, N >= 2 (any spacing).
    positions : array_like, shape (N, 2) or (N, 3)
        Positions [m] in the math frame (x East, y North[, z up]). A z column is ignored by the
        planar metrics and gives ``altitude_min_m`` / ``altitude_max_m``. Convert a north-east-down
        log first with :mod:`glass_guidance.core.frames` (x = east, y = north, z = −down).
    curve : Curve
        Standoff curve (:class:`~glass_guidance.geometry.Circle`, ``Ellipse``, ``Lame``).
    tube : float
        Tube half-width ε [m] of the entry/exit events.
    steady_window : float
        Length [s] of the final window of ``steady_state_error_m`` (time-weighted mean of |e|
        over the samples with t >= t_end − window; the whole record if it is shorter).
    velocities : array_like, shape (N, 2) or (N, 3), optional
        Ground velocities [m/s] in the same frame. Default: the derivative of the positions'
        cubic spline. With them, ė is exact at the samples.
    turn_rate_limit : float
        ω_max [rad/s] of ``saturated_fraction`` (fraction of samples with
        |χ̇| >= (1 − :data:`SATURATION_RTOL`) ω_max); ``inf`` (default): NaN.
    speed : float, optional
        Nominal speed V [m/s] of ``curvature = χ̇ / V``; default: the measured horizontal speed.
    min_speed : float
        Horizontal speed [m/s] below which the course is undefined (a hover, a start from
        rest): χ, turn rate and curvature are NaN there and those samples are left out of
        ``peak_turn_rate_rad_s``, ``saturated_fraction`` and ``turn_effort_rad2_s``.

    Returns
    -------
    TrajectoryMetrics
        ``status`` is ``ok``, ``non-finite`` (a NaN/inf position or velocity: the evaluation stops
        before it) or ``reached-centre`` (a sample at the curve centre, where γ is undefined).
        Path length is horizontal ∫|v| dt: a trapezoid sum of the given speeds, or Simpson's rule
        on the speed of the positions' cubic spline. Turn effort ∫χ̇² dt is a trapezoid sum.

    Raises
    ------
    ValueError
        One line naming the argument: ``t`` not finite or not strictly increasing, fewer than 2
        samples, arrays of the wrong shape, a non-positive tube or window.
    """
    t = _check_times(t)
    n = t.size
    pos = _samples("positions", positions, n)
    vel = None if velocities is None else _samples("velocities", velocities, n)
    if not isinstance(curve, Curve):
        raise ValueError(f"curve: expected a Curve (Circle, Ellipse, Lame), got "
                         f"{type(curve).__name__}")
    eps = _check_positive("tube", tube)
    window = _check_positive("steady_window", steady_window)
    limit = _check_positive("turn_rate_limit", turn_rate_limit, allow_inf=True)
    nominal = None if speed is None else _check_positive("speed", speed)
    min_speed = float(min_speed)
    if not (math.isfinite(min_speed) and min_speed >= 0.0):
        raise ValueError(f"min_speed: must be a finite number >= 0, got {min_speed!r}")

    # the usable prefix: up to the first non-finite sample, or one at the centre
    status = _k.STATUS_OK
    finite = np.all(np.isfinite(pos), axis=1)
    if vel is not None:
        finite &= np.all(np.isfinite(vel), axis=1)
    m = n if finite.all() else int(np.argmin(finite))
    if m < n:
        status = _k.STATUS_NONFINITE
    cx, cy = curve.center
    at_centre = np.flatnonzero(np.hypot(pos[:m, 0] - cx, pos[:m, 1] - cy) < 1e-9)
    if at_centre.size:
        m = int(at_centre[0])
        status = _k.STATUS_CENTRE
    if m < 2:
        return _undefined(t, pos, curve, m, status)
    t, pos = t[:m], pos[:m]
    vel = None if vel is None else vel[:m]

    x = np.ascontiguousarray(pos[:, 0])
    y = np.ascontiguousarray(pos[:, 1])
    from scipy.interpolate import CubicSpline  # imported where used

    spline = CubicSpline(t, pos[:, :2], axis=0) if vel is None else None
    v = spline(t, 1) if spline is not None else vel[:, :2]  # type: ignore[index]
    vx = np.ascontiguousarray(v[:, 0])
    vy = np.ascontiguousarray(v[:, 1])
    cp = np.ascontiguousarray(curve.params())
    d, g, e, ed = _polar_series(cp, x, y, vx, vy, vel is not None)
    if vel is None:
        ed = CubicSpline(t, e)(t, 1)
    first, last_exit, settle = _tube_events(t, e, np.ascontiguousarray(ed), eps)

    spd = np.hypot(vx, vy)
    moving = spd >= max(min_speed, 1e-12)
    chi = np.where(moving, np.arctan2(vy, vx), np.nan)
    if vel is None:
        rate = _chord_turn_rate(t, x, y, min_speed)
    else:
        rate = _course_turn_rate(t, chi)
    rate = np.where(moving, rate, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        curvature = rate / (spd if nominal is None else nominal)
    defined = np.isfinite(rate)
    w_abs = np.abs(rate[defined])
    peak = float(w_abs.max()) if w_abs.size else math.nan
    if math.isinf(limit) or not w_abs.size:
        sat = math.nan
    else:
        sat = float(np.mean(w_abs >= (1.0 - SATURATION_RTOL) * limit))
    h = np.diff(t)
    both = defined[1:] & defined[:-1]
    w2 = np.where(defined, rate, 0.0) ** 2
    effort = float(np.sum(np.where(both, 0.5 * (w2[1:] + w2[:-1]) * h, 0.0)))
    if spline is not None:  # Simpson on the spline's speed, per interval
        v_mid = spline(t[:-1] + 0.5 * h, 1)
        s_mid = np.hypot(v_mid[:, 0], v_mid[:, 1])
        path = float(np.sum(h / 6.0 * (spd[:-1] + 4.0 * s_mid + spd[1:])))
    else:
        path = float(np.sum(0.5 * (spd[1:] + spd[:-1]) * h))
    steady = _window_mean(t, np.abs(e), window)

    cols: dict[str, NDArray[np.float64]] = {"t": t, "x": x, "y": y}
    if pos.shape[1] == 3:
        cols["z"] = pos[:, 2]
    cols.update(vx=vx, vy=vy, speed=spd, e=e, edot=ed, d=d, gamma=g, chi=chi,
                **{"lambda": np.where(moving, wrap_angles(np.nan_to_num(chi - g)), np.nan)},
                turn_rate=rate, curvature=curvature)
    z_min, z_max = ((float(pos[:, 2].min()), float(pos[:, 2].max())) if pos.shape[1] == 3
                    else (math.nan, math.nan))
    return TrajectoryMetrics(
        tube_entry_time_s=float(first), tube_last_exit_time_s=float(last_exit),
        tube_settle_time_s=float(settle), initial_error_m=float(e[0]),
        final_error_m=float(e[-1]), steady_state_error_m=steady, peak_turn_rate_rad_s=peak,
        saturated_fraction=sat, path_length_m=path, turn_effort_rad2_s=effort,
        min_range_m=float(d.min()), max_range_m=float(d.max()), end_time_s=float(t[-1]),
        status=STATUS_NAMES[status], altitude_min_m=z_min, altitude_max_m=z_max,
        series=_frame(cols),
    )


def _course_turn_rate(t: NDArray[np.float64], chi: NDArray[np.float64]) -> NDArray[np.float64]:
    """χ̇ [rad/s] at the samples from the course samples (NaN: undefined).

    The rate over each interval is its wrapped course increment over its length (the mean χ̇
    over the interval); a sample takes the length-weighted combination of the rates on its
    two sides (:func:`numpy.gradient`'s second-order formula, but never larger than the
    largest of them, so an unresolved transient cannot overshoot a turn-rate limit), or the
    one side that is defined.
    """
    h = np.diff(t)
    with np.errstate(invalid="ignore"):  # NaN: an undefined course
        r = wrap_angles(np.diff(chi)) / h
    return _combine(r, h[:-1], h[1:])


def _chord_turn_rate(t: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64],
                     min_speed: float) -> NDArray[np.float64]:
    """χ̇ [rad/s] at the samples from positions only: the turn between consecutive chords.

    A chord's course is the course of the mean velocity over its interval (exactly the course
    at the interval's middle on a uniform turn); the wrapped course change between two chords
    over the time between their middles is χ̇ at the sample they share. A chord slower than
    ``min_speed`` has no course.
    """
    h = np.diff(t)
    dx, dy = np.diff(x), np.diff(y)
    c = np.where(np.hypot(dx, dy) >= max(min_speed, 1e-12) * h, np.arctan2(dy, dx), np.nan)
    with np.errstate(invalid="ignore"):  # NaN: an undefined course
        r = wrap_angles(np.diff(c)) / (0.5 * (h[1:] + h[:-1]))  # at samples 1 .. N-2
    out = np.full(t.size, np.nan)
    out[1:-1] = r
    if t.size > 2:
        out[0], out[-1] = r[0], r[-1]
    return out


def _combine(r: NDArray[np.float64], h_left: NDArray[np.float64],
             h_right: NDArray[np.float64]) -> NDArray[np.float64]:
    # per-sample value from per-interval rates r (N-1): the ends take their one interval, an
    # interior sample (h_right r_left + h_left r_right) / (h_left + h_right), or its defined side
    out = np.empty(r.size + 1)
    out[0], out[-1] = r[0], r[-1]
    left, right = r[:-1], r[1:]
    both = (h_right * left + h_left * right) / (h_left + h_right)
    out[1:-1] = np.where(np.isnan(left), right, np.where(np.isnan(right), left, both))
    return out


def _window_mean(t: NDArray[np.float64], f: NDArray[np.float64], window: float) -> float:
    """Time-weighted (trapezoid) mean of ``f`` over the samples with t >= t_end − window."""
    sel = t >= t[-1] - window - 1e-12
    ts, fs = t[sel], f[sel]
    if ts.size == 1:
        return float(fs[0])
    return float(np.sum(0.5 * (fs[1:] + fs[:-1]) * np.diff(ts)) / (ts[-1] - ts[0]))


def _undefined(t: NDArray[np.float64], pos: NDArray[np.float64], curve: Curve, m: int,
               status: int) -> TrajectoryMetrics:
    # fewer than two usable samples: nothing but the start can be said
    nan = math.nan
    e0 = end = nan
    if m == 1:
        e0 = float(curve.error(pos[0, 0], pos[0, 1]))
        end = float(t[0])
    return TrajectoryMetrics(nan, nan, nan, e0, nan, nan, nan, nan, nan, nan, nan, nan, end,
                             STATUS_NAMES[status])
