"""The batch integrator's run loop, as a template instantiated once per law × vehicle pair.

:mod:`glass_guidance.sim.integrator` replaces the bindings block below with the kernels of
one law and one vehicle and the pair's compile-time flags, and either writes the result as a
module into the package's compile cache (``cache=True``: compiled once per machine, keyed on
the sources compiled code depends on) or executes it in memory (kernels defined outside
the package).
Numba sees the bound kernels as compile-time constants, so the stages and the law kernel are
inlined into the run loop. The file is also valid Python as it stands (its bindings are
placeholders), so linters read it like any module; it is never called as it stands.

Layout: :func:`run_batch` (the batch: scratch arrays, one :func:`run_one` per run) →
:func:`run_one` (one run's loop) → small ``forceinline`` helpers, each one piece of a step:
:func:`_stage` (a step end: law, vehicle, geometry, ė), :func:`_first_sample` (the metrics'
start values), :func:`_stop_status` (the early stops), :func:`_accumulate` (tube events and
metrics), :func:`_inner_stages` (RK4 stages 2-4), :func:`_advance` (the RK4 update),
:func:`_noise` (the step's measurement noise) and :func:`_finish` (the metrics row); those
that do not depend on the pair (all but :func:`_stage` and :func:`_inner_stages`) live in
:mod:`glass_guidance.sim.step_parts`, compiled once per machine instead of once per pair. The
helpers are inlined, so the compiled loop is what one long function would be; the running
metrics travel as a :class:`~glass_guidance.sim.kernel.Tally` of scalars (kept in registers).

The helpers are inlined by LLVM (``forceinline=True``: compiled once each, then marked
``alwaysinline``), not by Numba (``inline="always"``, which copies a function's whole IR,
everything it has inlined included, into every caller, at every level): the law kernel is then
inlined at the IR level once, into :func:`_command`, and the pair compiles in about half the
time for the same speed per stage (measured: 110–113 vs 110–126 ns). Only arrays borrowed
from the batch (:mod:`glass_guidance.sim.borrow`) cross these calls, so they cost no
reference counting.
"""

# >>> bindings (generated per integrator; see glass_guidance.sim.integrator)
LAW_S = POSE = RHS = GEO = None
STAGE_RATE = True
CACHE = False
# <<< bindings

import math  # noqa: E402

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

from glass_guidance.sim.borrow import borrowed  # noqa: E402
from glass_guidance.sim.kernel import (  # noqa: E402
    STATUS_INFEASIBLE,
    STATUS_OK,
    Tally,
    _geometry,
    _record,
)
from glass_guidance.sim.step_parts import (  # noqa: E402
    _accumulate,
    _advance,
    _extremes,
    _finish,
    _first_sample,
    _noise,
    _stop_status,
)
from glass_guidance.vehicles.base import U_LEN  # noqa: E402


@nb.njit(forceinline=True)
def _command(opts, lp, cp, vp, s, u, nx, ny, ls):
    # the law's command at state s into u[0:3]; (nx, ny): measurement noise on the position the
    # law sees [m] (e and the events use the truth); ls: the law's memory
    x, y, chi, spd = POSE(vp, s)
    chi_d, rate, ls_new = LAW_S(lp, cp, x + nx, y + ny, chi, spd, opts.ideal, ls)
    u[0] = chi_d
    u[1] = rate
    u[2] = opts.rate_native
    return x, y, chi_d, rate, ls_new


@nb.njit(forceinline=True)
def _inner_stage(opts, lp, cp, vp, t, s, u, sdot, aux, nx, ny, ls):
    # an inner Runge–Kutta stage: the derivative only (the geometry only for vehicles that
    # read it in u); returns (turn rate, command, its rate); the law's memory is not advanced
    x, y, chi_d, rate, _ = _command(opts, lp, cp, vp, s, u, nx, ny, ls)
    if not STAGE_RATE:  # a compile-time constant: the unread rate becomes dead code
        rate = 0.0
        u[1] = 0.0
    GEO(cp, x, y, u)
    w, sat = RHS(vp, t, s, u, sdot, aux)
    return w, chi_d, rate


@nb.njit(forceinline=True)
def _stage(opts, lp, cp, vp, t, s, u, sdot, aux, nx, ny, ls):
    # a step end: the derivative, the geometry and ė (for the events and metrics), and the
    # law's memory after this control cycle
    x, y, chi_d, rate, ls_new = _command(opts, lp, cp, vp, s, u, nx, ny, ls)
    d, g, e, r1 = _geometry(cp, x, y, u)  # r(γ) = d − e
    w, sat = RHS(vp, t, s, u, sdot, aux)
    px = x - cp[1]
    py = y - cp[2]
    if d > 0.0:
        ddot = (px * sdot[0] + py * sdot[1]) / d
        gdot = (px * sdot[1] - py * sdot[0]) / (d * d)
    else:
        ddot = math.nan
        gdot = math.nan
    edot = ddot - r1 * gdot
    return e, edot, d, g, w, sat, chi_d, rate, ls_new







@nb.njit(forceinline=True)
def _inner_stages(opts, lp, cp, vp, t, w6, u, aux, nx, ny, ls, w):
    # RK4 stages 2-4 in one loop (one copy of the inlined law and vehicle): stage q + 2 at
    # t + c·dt from s + c·dt·k_(q+1), weights 2, 2, 1; returns the step's speed and ω² sums
    # (RK weights, stage 1 included) and whether the law was defined at every stage
    s = w6[0]
    tmp = w6[1]
    k1 = w6[2]
    dt = opts.dt
    sp_sum = math.sqrt(k1[0] * k1[0] + k1[1] * k1[1])
    w2_sum = w * w
    feasible = True
    for q in range(3):
        c = 1.0 if q == 2 else 0.5
        kq = w6[2 + q]
        kn = w6[3 + q]
        for m in range(s.size):
            tmp[m] = s[m] + c * dt * kq[m]
        wq, cq, rq = _inner_stage(opts, lp, cp, vp, t + c * dt, tmp, u, kn, aux, nx, ny, ls)
        wt = 1.0 if q == 2 else 2.0
        sp_sum += wt * math.sqrt(kn[0] * kn[0] + kn[1] * kn[1])
        w2_sum += wt * wq * wq
        feasible = feasible and math.isfinite(cq) and math.isfinite(rq)
    return sp_sum, w2_sum, feasible





@nb.njit(cache=CACHE)
def run_one(opts, runs, out, j, work, u, aux):
    """Integrate run ``j`` of ``runs``; fill its row of ``out`` (metrics, aux statistics and,
    if ``opts.do_rec``, the record) and return the steps integrated.

    The run stops early with the status that names the cause: the law undefined
    (``infeasible``), a NaN/inf state or error (``non-finite``), the vehicle lost
    (``lost-control``), the range below :data:`CENTRE_FRACTION` of the curve's range
    (``reached-centre``), within two steps of the centre where the step cannot resolve
    γ̇ = V sin λ / d (``step-too-coarse``), or the ground speed above ``v_max`` [m/s]
    (``diverged``: an unstable integration). Every metric then refers to the stop time
    ``end_time_s``.

    ``noise_std`` > 0 [m] adds white Gaussian noise to the position the law sees, drawn per
    step from ``noise_seed`` (:func:`glass_guidance.sim.noise.position_noise`) and held over the
    step's four stages; 0 turns it off. ``work`` (6 × state size), ``u`` (:data:`U_LEN`) and
    ``aux`` are scratch arrays owned by the caller; every array is used through a borrowed
    (not reference-counted) view, see :mod:`glass_guidance.sim.borrow`.
    """
    lp, cp, vp = borrowed(runs.lp[j]), borrowed(runs.cp[j]), borrowed(runs.vp[j])
    eps, v_max, dt = runs.eps[j], runs.v_max[j], opts.dt
    std, seed = runs.noise_std[j], runs.noise_seed[j]
    rec = borrowed(out.rec[j] if opts.do_rec else out.rec[0])
    met = borrowed(out.met[j])
    stats = (borrowed(out.aux_max[j]), borrowed(out.aux_min[j]), borrowed(out.aux_mean[j]),
             borrowed(out.aux_ss[j]))
    u, aux, w6 = borrowed(u), borrowed(aux), borrowed(work)
    s, k1 = w6[0], w6[2]
    # element loops, not slice assignment: an array slice assignment compiles Numba's
    # shape-mismatch error message (string formatting, ~5 s once per process)
    for m in range(s.size):
        s[m] = runs.s0[j, m]
    for m in range(aux.size):
        aux[m] = 0.0
    nx, ny = _noise(std, seed, 0)
    status, ls, e, ed, t, i = STATUS_OK, 0.0, 0.0, 0.0, 0.0, 0
    tally = Tally(False, math.nan, math.nan, math.nan, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                  0.0, 0.0)
    while True:
        # step end i (i = 0: the start): derivative, geometry and ė, then the events and
        # metrics; one call site, so the law and vehicle are inlined once here
        e_old, ed_old = e, ed
        e, ed, d, g, w, sat, chi_d, rate, ls = _stage(opts, lp, cp, vp, i * dt, s, u, k1, aux,
                                                     nx, ny, ls)
        if opts.do_rec and i % opts.rec_every == 0:  # also the sample an early stop describes
            _record(rec, i // opts.rec_every, s, aux, e, d, g, w, chi_d, rate, k1, s.size,
                    opts.naux)
        if i == 0:
            status, tally = _first_sample(opts, eps, e, d, w, sat, chi_d, rate, aux, stats)
        else:
            t = i * dt  # the metrics of an early stop refer to this step
            tally = _extremes(tally, d)
            status = _stop_status(s, e, d, sat, chi_d, rate, k1, dt, v_max)
            if status != STATUS_OK:
                break
            tally = _accumulate(opts, tally, i, eps, e_old, ed_old, e, ed, w, sat, aux, stats)
        if i >= opts.n_steps or status != STATUS_OK:
            break
        sp_sum, w2_sum, feasible = _inner_stages(opts, lp, cp, vp, t, w6, u, aux, nx, ny, ls,
                                                 w)
        if not feasible:
            status = STATUS_INFEASIBLE
            break
        tally = _advance(tally, w6, dt, sp_sum, w2_sum)
        i += 1
        nx, ny = _noise(std, seed, i)
    _finish(met, tally, stats, opts.naux, status, t, e)
    return i


@nb.njit(nogil=True, cache=CACHE)
def run_batch(opts, runs, out):
    """Integrate the ``runs.s0.shape[0]`` independent runs of ``runs``
    (:class:`~glass_guidance.sim.kernel.RunInputs`) into ``out``
    (:class:`~glass_guidance.sim.kernel.RunOutputs`) with the shared ``opts``
    (:class:`~glass_guidance.sim.kernel.RunOptions`), see :func:`run_one`; releases the GIL.

    The scratch arrays live here for the whole batch, which keeps the borrowed views inside
    :func:`run_one` valid.
    """
    n = runs.s0.shape[0]
    work = np.empty((6, runs.s0.shape[1]))
    u = np.empty(U_LEN)
    aux = np.zeros(max(opts.naux, 1))
    for j in range(n):
        out.n_done[j] = run_one(opts, runs, out, j, work, u, aux)
