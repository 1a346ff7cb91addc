"""Python entry points of the simulator: pack law + vehicle + starts, call the kernel."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from glass_guidance.core.checks import check_bool, check_number, check_numbers
from glass_guidance.core.interrupts import interrupts_outside_compiled_code
from glass_guidance.geometry.curves import MAX_LENGTH, Curve
from glass_guidance.geometry.kernels import CENTRE_FRACTION
from glass_guidance.laws.base import GuidanceLaw
from glass_guidance.sim import integrator as _integrator
from glass_guidance.sim import kernel as _k
from glass_guidance.sim import vector as _vector
from glass_guidance.sim.layout import BASE_CHANNELS, METRIC_NAMES, STATUSES
from glass_guidance.sim.result import AuxStat, SimInfo, SimResult
from glass_guidance.vehicles.base import Vehicle

_STATUS_ARRAY = np.array(STATUSES, dtype=object)  # status code -> name

__all__ = ["simulate", "simulate_packed", "initial_states", "aux_metric_columns", "MAX_STEPS",
           "MAX_RECORD_BYTES"]

#: Largest number of RK4 steps per run accepted (a guard against mistyped t_final or dt).
MAX_STEPS = 1e9
#: Largest memory for recorded time series [bytes].
MAX_RECORD_BYTES = 4e9


def _kernel_array(a: ArrayLike) -> NDArray[Any]:
    # C-contiguous and writeable: a read-only input (a broadcast view, which is what one run
    # gives) would otherwise make Numba compile the integrator a second time for that type
    return np.require(a, requirements=["C", "W"])


def _as_rows(a: ArrayLike, n: int, name: str) -> NDArray[np.float64]:
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 1:
        arr = np.broadcast_to(arr, (n, arr.size))
    if arr.shape[0] != n:
        raise ValueError(f"{name}: expected {n} rows, got {arr.shape[0]}")
    return _kernel_array(arr)


def initial_states(
    law: GuidanceLaw, vehicle: Vehicle, positions: ArrayLike, courses: ArrayLike | None = None
) -> NDArray[np.float64]:
    """Initial state vectors for starts at ``positions`` [m] with ``courses`` [rad].

    ``positions`` has shape (D,) or (N, D) with D = ``vehicle.position_dim`` (2, or 3 for a
    6-DOF vehicle), coordinates within ±:data:`~glass_guidance.geometry.curves.MAX_LENGTH`.
    ``courses=None`` (or NaN entries) start on the law's commanded course; otherwise one course
    (for every start) or one per start. A start at the curve centre (range at most
    :data:`~glass_guidance.geometry.kernels.CENTRE_FRACTION` of the curve's range, where the
    simulator stops a run as ``reached-centre``) is rejected: the LOS angle is undefined there.

    Raises
    ------
    TypeError, ValueError
        An argument of the wrong kind, shape or range (the message names it).
    """
    if not isinstance(law, GuidanceLaw):
        raise TypeError(f"law must be a GuidanceLaw (e.g. Glass(curve=...)), got {law!r}")
    if not isinstance(vehicle, Vehicle):
        raise TypeError(f"vehicle must be a Vehicle (e.g. Kinematic(speed=...)), got {vehicle!r}")
    pos = check_numbers("positions", positions)
    dim = int(vehicle.position_dim)
    if pos.ndim == 1:
        pos = pos[None, :]
    # a 3-D vehicle also takes planar starts (then at its initial altitude)
    if pos.ndim != 2 or pos.shape[0] == 0 or pos.shape[1] not in {dim, 2}:
        raise ValueError(f"positions: the {vehicle.name} vehicle takes starts of shape ({dim},) "
                         f"or (N, {dim}) with N >= 1, got shape {np.shape(positions)}")
    n = pos.shape[0]
    if np.any(np.abs(pos) > MAX_LENGTH):
        far = np.flatnonzero(np.any(np.abs(pos) > MAX_LENGTH, axis=1))[0]
        raise ValueError(f"positions: coordinates must be within ±{MAX_LENGTH:g} m, got "
                         f"{pos[far].tolist()} (start {far})")
    centre = law.curve.at_centre(pos[:, 0], pos[:, 1])
    if np.any(centre):
        i = int(np.flatnonzero(centre)[0])
        raise ValueError(f"positions: start {i} {pos[i].tolist()} is at the curve centre (range "
                         f"<= {CENTRE_FRACTION:g} of the curve's), where the line-of-sight angle "
                         "is undefined")
    if courses is not None:
        crs = check_numbers("courses", courses, allow_nan=True)
        if crs.ndim > 1 or crs.size not in (1, n):
            raise ValueError(f"courses: expected one course or one per start ({n}), got shape "
                             f"{crs.shape}")
    cmd = law.command(pos[:, 0], pos[:, 1], None, vehicle.speed).course
    if courses is None:
        chi0 = cmd.copy()
    else:
        chi0 = np.broadcast_to(crs.ravel(), (n,)).copy()
        chi0 = np.where(np.isnan(chi0), cmd, chi0)
    if law.rate_native:
        cmd = chi0
    rows = zip(pos, chi0, cmd, strict=True)
    return np.array([vehicle.initial_state(p, c, m) for p, c, m in rows])


_COMBINE: dict[str, Any] = {"max": np.max, "min": np.min, "mean": np.mean,
                            "steady_abs_mean": np.mean}


def aux_metric_columns(vehicle_type: type[Vehicle], aux_stats: dict[str, AuxStat]
                       ) -> dict[str, NDArray[np.float64]]:
    """The vehicle's declared :attr:`~Vehicle.aux_metrics` as metric columns (one value per run).

    Parameters
    ----------
    vehicle_type : type
        Vehicle class (its ``aux_metrics`` declarations).
    aux_stats : dict
        ``{aux name: AuxStat}`` of the batch.
    """
    out = {}
    for am in vehicle_type.aux_metrics:
        if len(am.channels) == 1 and am.stat in ("max", "min"):  # the statistic itself
            col = getattr(aux_stats[am.channels[0]], am.stat)
        else:
            stack = np.stack([getattr(aux_stats[c], am.stat) for c in am.channels])
            col = _COMBINE[am.stat](stack, axis=0)
        out[am.name] = am.scale * col
    return out


def _per_run(name: str, values: NDArray[Any], n: int) -> NDArray[Any]:
    """``values`` (one for all runs or one per run) broadcast to ``n`` runs."""
    if values.ndim > 1 or values.size not in (1, n):
        raise ValueError(f"{name}: expected one value or one per run ({n}), got shape "
                         f"{values.shape}")
    return np.broadcast_to(values.ravel(), (n,))


def _seeds(noise_seed: ArrayLike | None) -> NDArray[np.uint64]:
    """Noise seeds as uint64 (integers in [0, 2^64))."""
    if noise_seed is None:
        return np.zeros(1, dtype=np.uint64)
    arr = np.asarray(noise_seed)
    ok = arr.dtype.kind == "u" or (arr.dtype.kind == "i" and bool(np.all(arr >= 0)))
    if arr.dtype.kind == "O":  # Python ints beyond int64
        ok = all(isinstance(v, int) and not isinstance(v, bool) and 0 <= v < 2**64
                 for v in arr.flat)
    if not ok:
        raise ValueError(f"noise_seed must be integers in [0, 2^64), got {noise_seed!r}")
    return arr.astype(np.uint64)


def _check_layout(what: str, arr: NDArray[np.float64], layout: tuple[str, ...], owner: str
                  ) -> None:
    """Packed rows must have exactly the declared layout's width."""
    if not layout:
        raise ValueError(f"{owner} declares no packed {what} layout")
    if arr.ndim != 2 or arr.shape[1] != len(layout):
        raise ValueError(f"{what}: {owner} packs {len(layout)} values per run "
                         f"({', '.join(layout)}), got shape {arr.shape}")


def _packed_rows(law_type: type[GuidanceLaw], vehicle_type: type[Vehicle], lp: ArrayLike,
                 cp: ArrayLike, vp: ArrayLike, s0: ArrayLike
                 ) -> tuple[NDArray[np.float64], ...]:
    """The packed parameters and initial states as kernel arrays, checked against their
    declared layouts."""
    s0 = _kernel_array(np.atleast_2d(np.asarray(s0, dtype=float)))
    n = s0.shape[0]
    if n == 0:
        raise ValueError("initial states: no runs (0 rows)")
    lp = _as_rows(lp, n, "law parameters")
    cp = _as_rows(cp, n, "curve parameters")
    vp = _as_rows(vp, n, "vehicle parameters")
    _check_layout("law parameters", lp, law_type.packed_layout, law_type.__name__)
    _check_layout("curve parameters", cp, Curve.packed_layout, "a curve")
    _check_layout("vehicle parameters", vp, vehicle_type.packed_layout, vehicle_type.__name__)
    _check_layout("initial states", s0, vehicle_type.state_names, vehicle_type.__name__)
    return lp, cp, vp, s0


def _checked_options(t_final: float, dt: float, record: bool, record_dt: float | None,
                     steady_window: float, threads: int | None
                     ) -> tuple[float, float, bool, float | None, float]:
    """The run options, checked (one-line errors naming the argument)."""
    t_final = check_number("t_final", t_final, gt=0.0)
    dt = check_number("dt", dt, gt=0.0)
    record = check_bool("record", record)
    if record_dt is not None:
        record_dt = check_number("record_dt", record_dt, gt=0.0)
    steady_window = check_number("steady_window", steady_window, gt=0.0)
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        raise ValueError(f"threads must be a positive integer or None, got {threads!r}")
    return t_final, dt, record, record_dt, steady_window


def _steps(t_final: float, dt: float, record_dt: float | None) -> tuple[int, float, int]:
    """``(n_steps, step h [s], steps between recorded samples)``: ``dt`` shortened so that
    ``n_steps`` whole steps end at ``t_final``."""
    if dt > t_final:
        raise ValueError(f"run.dt: step {dt!r} s is longer than run.t_final {t_final!r} s")
    if t_final / dt > MAX_STEPS:
        raise ValueError(f"run.t_final: {t_final!r} s at dt = {dt!r} s needs more than "
                         f"{MAX_STEPS:.0e} steps")
    n_steps = max(1, int(math.ceil(t_final / dt - 1e-9)))
    h = t_final / n_steps
    # a record_dt beyond t_final records the start and the end
    rec_every = 1 if record_dt is None else max(1, int(round(min(record_dt / h, n_steps))))
    return n_steps, h, rec_every


def _outputs(n: int, n_state: int, opts: _k.RunOptions) -> _k.RunOutputs:
    """The batch's output arrays (the record only when recording, within MAX_RECORD_BYTES)."""
    nch = _k.N_BASE_CHANNELS + n_state + opts.naux
    n_rec = opts.n_steps // opts.rec_every + 1
    if opts.do_rec and n * n_rec * nch * 8 > MAX_RECORD_BYTES:
        raise ValueError(
            f"run.record_dt: recording {n} run(s) x {n_rec} samples x {nch} channels needs "
            f"{n * n_rec * nch * 8 / 1e9:.1f} GB (limit {MAX_RECORD_BYTES / 1e9:.0f} GB); "
            "record less often or do not record")
    amax = np.zeros((n, max(opts.naux, 1)))
    return _k.RunOutputs(np.empty((n, _k.N_METRICS)), amax, np.zeros_like(amax),
                         np.zeros_like(amax), np.zeros_like(amax), np.zeros(n, dtype=np.int64),
                         np.full((n, n_rec, nch) if opts.do_rec else (1, 1, nch), np.nan))


def _batch_key(law_type: type[GuidanceLaw], vehicle_type: type[Vehicle],
               vp: NDArray[np.float64]) -> _integrator.IntegratorKey:
    """The compiled integrator a batch of ``law_type`` × ``vehicle_type`` runs on."""
    stage_rate = bool(law_type.rate_native) or vehicle_type.reads_command_rate(vp)
    stateful = law_type.stateful_kernel is not None
    return _integrator.integrator_key(law_type.stateful_kernel if stateful else law_type.kernel,
                                      vehicle_type, stage_rate=stage_rate, stateful=stateful)


def _result(vehicle_type: type[Vehicle], opts: _k.RunOptions, out: _k.RunOutputs,
            meta: SimInfo) -> SimResult:
    """The batch's outputs as a :class:`SimResult` (metrics table, records, aux statistics)."""
    nch = out.rec.shape[2]
    channels = BASE_CHANNELS + tuple(f"state_{s}" for s in vehicle_type.state_names) \
        + vehicle_type.aux_names
    aux_stats = {name: AuxStat(out.aux_max[:, m], out.aux_min[:, m], out.aux_mean[:, m],
                               out.aux_ss[:, m])
                 for m, name in enumerate(vehicle_type.aux_names)}
    # the metrics and the vehicle's declared metrics as one float block, then the status (the
    # DataFrame of SimResult.metrics is made only when asked for)
    extra = aux_metric_columns(vehicle_type, aux_stats)
    block = np.column_stack([out.met, *extra.values()]) if extra else out.met
    n_rec = opts.n_steps // opts.rec_every + 1
    return SimResult(
        metric_values=block,
        metric_names=(*METRIC_NAMES, *extra),
        status=_STATUS_ARRAY[out.met[:, _k.M_STATUS].astype(np.intp)],
        time=np.arange(n_rec, dtype=np.float64) * (opts.dt * opts.rec_every)
        if opts.do_rec else None,
        records=out.rec if opts.do_rec else None,
        channels=channels if len(channels) == nch else tuple(f"c{i}" for i in range(nch)),
        aux_stats=aux_stats,
        info=meta,
    )


def simulate_packed(
    law_type: type[GuidanceLaw],
    vehicle_type: type[Vehicle],
    lp: ArrayLike,
    cp: ArrayLike,
    vp: ArrayLike,
    s0: ArrayLike,
    tube: ArrayLike,
    t_final: float,
    dt: float,
    record: bool = False,
    record_dt: float | None = None,
    steady_window: float = 20.0,
    speed: ArrayLike = math.nan,
    info: SimInfo | None = None,
    noise_std: ArrayLike | None = None,
    noise_seed: ArrayLike | None = None,
    threads: int | None = None,
) -> SimResult:
    """Low-level batch simulation on packed parameter rows (one row per run).

    All runs share one law class and one vehicle class but may differ in every parameter: this
    is what sweeps use. See :func:`simulate` for the meaning of the arguments. Every packed array
    is checked against its declared layout (``law_type.packed_layout``,
    ``Curve.packed_layout``, ``vehicle_type.packed_layout``, ``vehicle_type.state_names``)
    before the compiled code sees it. ``speed`` [m/s] is each run's nominal speed (scalar or
    per run): it scales the recorded curvature χ̇/V and bounds the ground speed (a run faster
    than 100 V + 100 m/s stops as ``diverged``).

    ``noise_std`` [m] (scalar or per run, default 0 = off) adds white Gaussian noise to the
    position the law sees (not to the error or the events), drawn per integration step from the
    run's ``noise_seed`` (uint64) with a counter-based generator, so it depends on the seed only,
    never on batching or ``threads`` (number of worker threads; default one per core).
    """
    lp, cp, vp, s0 = _packed_rows(law_type, vehicle_type, lp, cp, vp, s0)
    n = s0.shape[0]
    speeds = _per_run("speed", check_numbers("speed", speed, gt=0.0, allow_nan=True), n).copy()
    v_max = _kernel_array(np.where(np.isfinite(speeds) & (speeds > 0), 100.0 * speeds + 100.0,
                                   np.inf))
    eps = _kernel_array(_per_run("tube", check_numbers("tube", tube, gt=0.0), n))
    t_final, dt, record, record_dt, steady_window = _checked_options(
        t_final, dt, record, record_dt, steady_window, threads)
    nstd = _kernel_array(_per_run("noise_std", check_numbers(
        "noise_std", 0.0 if noise_std is None else noise_std, ge=0.0), n))
    nseed = _kernel_array(_per_run("noise_seed", _seeds(noise_seed), n))
    n_steps, h, rec_every = _steps(t_final, dt, record_dt)
    rate_native = bool(law_type.rate_native)
    opts = _k.RunOptions(bool(vehicle_type.ideal_course and not rate_native),
                         1.0 if rate_native else 0.0, n_steps, h, rec_every, record,
                         float(steady_window), len(vehicle_type.aux_names))
    out = _outputs(n, s0.shape[1], opts)
    runs = _k.RunInputs(lp, cp, vp, s0, eps, v_max, nstd, nseed)
    # the vector path when the batch allows it
    ran = _vector.call_batch(_batch_key(law_type, vehicle_type, vp), opts, runs, out,
                             threads=threads)
    meta = info if info is not None else SimInfo(dt=h, t_final=float(t_final))
    meta.dt = h
    meta.t_final = float(t_final)
    meta.speed = speeds
    meta.steady_window = float(steady_window)
    meta.extra.update(ran)  # "path": "vector" | "scalar" (sim/vector.py)
    return _result(vehicle_type, opts, out, meta)


@interrupts_outside_compiled_code()
def simulate(
    law: GuidanceLaw,
    vehicle: Vehicle,
    positions: ArrayLike,
    courses: ArrayLike | None = None,
    *,
    t_final: float = 80.0,
    tube: float = 0.05,
    dt: float | None = None,
    record: bool | None = None,
    record_dt: float | None = None,
    steady_window: float = 20.0,
    noise_std: ArrayLike | None = None,
    noise_seed: ArrayLike | None = None,
) -> SimResult:
    """Simulate ``law`` on ``vehicle`` from one or many starts (one code path for both).

    Parameters
    ----------
    law : GuidanceLaw
        Guidance law (carries the standoff curve).
    vehicle : Vehicle
        Vehicle model.
    positions : array_like, shape (D,) or (N, D)
        Start positions [m] (math frame), D = ``vehicle.position_dim`` (2; 3 for the 6-DOF
        OS4: x, y, z), within ±1e7 m and not at the curve centre (see :func:`initial_states`).
    courses : array_like, optional
        Initial courses [rad], one or one per start; default (or NaN): the law's commanded
        course at the start.
    t_final : float
        Simulated time [s], > 0.
    tube : float
        Tube half-width ε [m] for the entry/exit events, > 0.
    dt : float, optional
        Fixed RK4 step [s]; default :meth:`Vehicle.default_dt`.
    record : bool, optional
        Keep time series (memory N × samples × channels). Default: for one run, or when a
        ``record_dt`` is given, yes; for a batch without ``record_dt``, no (its metrics need
        no series, and 10,000 runs then stay far below 500 MB).
    record_dt : float, optional
        Sampling interval of the recorded series [s], > 0 (default: every step).
    steady_window : float
        Length [s] of the final window for ``steady_state_error_m``, > 0.
    noise_std : float or array_like, optional
        Standard deviation σ [m] of white Gaussian noise on the position the law sees (per run;
        default 0 = off), held over each step (see :func:`simulate_packed`).
    noise_seed : int or array_like, optional
        Seed (uint64) of each run's noise.

    Returns
    -------
    SimResult

    Raises
    ------
    TypeError, ValueError
        An argument of the wrong kind, shape or range: one line naming it.
    """
    s0 = initial_states(law, vehicle, positions, courses)
    t_final = check_number("t_final", t_final, gt=0.0)
    tube = check_number("tube", tube, gt=0.0)
    if dt is not None:
        dt = check_number("dt", dt, gt=0.0)
        vehicle.check_step(dt)
    info = SimInfo(dt=math.nan, t_final=t_final, tube=tube, law=law.describe(),
                   vehicle=vehicle.describe())
    return simulate_packed(
        type(law), type(vehicle), law.params(), law.curve.params(),
        vehicle.params(), s0, tube, t_final, vehicle.default_dt() if dt is None else dt,
        record=(s0.shape[0] == 1 or record_dt is not None) if record is None else record,
        record_dt=record_dt,
        steady_window=steady_window, speed=float(vehicle.speed), info=info, noise_std=noise_std,
        noise_seed=noise_seed,
    )
