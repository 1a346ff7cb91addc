"""The batch integrator's run loop, as a template instantiated once per law × vehicle pair.

:mod:`glass_guidance.sim.integrator` replaces the bindings block below with the kernels of
one law and one vehicle and the pair's compile-time flags, and either writes the result as a
module into the package's compile cache (``cache=True``: compiled once per machine, keyed on the
package's sources) or executes it in memory (kernels defined outside importable modules).
Numba sees the bound kernels as compile-time constants, so the stages and the law kernel are
inlined into the run loop. The file is also valid Python as it stands (its bindings are
placeholders), so linters read it like any module; it is never called as it stands.

Layout: :func:`run_batch` (the batch: scratch arrays, one :func:`run_one` per run) →
:func:`run_one` (one run's loop) → small ``forceinline`` helpers, each one piece of a step:
:func:`_stage` (a step end: law, vehicle, geometry, ė), :func:`_first_sample` (the metrics'
start values), :func:`_stop_status` (the early stops), :func:`_accumulate` (tube events and
metrics), :func:`_inner_stages` (RK4 stages 2-4), :func:`_advance` (the RK4 update),
:func:`_noise` (the step's measurement noise) and :func:`_finish` (the metrics row). The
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
from glass_guidance.sim.events import tube_step  # noqa: E402
from glass_guidance.sim.kernel import (  # noqa: E402
    CENTRE_FRACTION,
    M_E0,
    M_EF,
    M_EFFORT,
    M_ESS,
    M_FIRST,
    M_LAST_EXIT,
    M_MAXR,
    M_MINR,
    M_PATH,
    M_PEAK,
    M_SATFRAC,
    M_SETTLE,
    M_STATUS,
    M_TEND,
    STATUS_CENTRE,
    STATUS_COARSE,
    STATUS_DIVERGED,
    STATUS_INFEASIBLE,
    STATUS_LOST,
    STATUS_NONFINITE,
    STATUS_OK,
    Tally,
    _geometry,
    _record,
)
from glass_guidance.sim.noise import position_noise  # noqa: E402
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
def _in_window(opts, t):
    # t [s] lies in the final window of the steady-state statistics
    return t >= opts.n_steps * opts.dt - opts.t_ss - 1e-12


@nb.njit(forceinline=True)
def _first_sample(opts, eps, e, d, w, sat, chi_d, rate, aux, stats):
    # the statistics' start values at t = 0 and the start's status (the law undefined there:
    # infeasible, which stops the run before its first step)
    status = STATUS_OK
    if not math.isfinite(chi_d) or not math.isfinite(rate):
        status = STATUS_INFEASIBLE
    inside = abs(e) <= eps
    at0 = 0.0 if inside else math.nan
    in_ss = opts.n_steps * opts.dt - opts.t_ss <= 0.0
    aux_max, aux_min, aux_mean, aux_ss = stats
    for m in range(opts.naux):
        aux_ss[m] = abs(aux[m]) if in_ss else 0.0
        aux_max[m] = aux[m]
        aux_min[m] = aux[m]
        aux_mean[m] = aux[m]
    tally = Tally(inside, at0, math.nan, at0, abs(w), float(sat), 1.0, 0.0, 0.0,
                  abs(e) if in_ss else 0.0, 1.0 if in_ss else 0.0, d, d, e)
    return status, tally


@nb.njit(forceinline=True)
def _stop_status(s, e, d, sat, chi_d, rate, sdot, dt, v_max):
    # the status of a step end at which the run stops (the first cause that applies), else ok
    if not (math.isfinite(chi_d) and math.isfinite(rate)):
        return STATUS_INFEASIBLE
    if sat < 0.0:
        return STATUS_LOST
    finite = True
    for m in range(s.size):
        if not math.isfinite(s[m]):
            finite = False
    if not finite or not math.isfinite(e):
        return STATUS_NONFINITE
    gspeed = math.sqrt(sdot[0] * sdot[0] + sdot[1] * sdot[1])
    if gspeed > v_max:
        return STATUS_DIVERGED
    # the LOS angle is undefined at the centre, and γ̇ = V sin λ / d is unresolvable once the
    # vehicle is within two steps of it: stop with the status that says which
    if d <= CENTRE_FRACTION * (d - e):
        return STATUS_CENTRE
    if d < 2.0 * dt * gspeed:
        return STATUS_COARSE
    return STATUS_OK


@nb.njit(forceinline=True)
def _extremes(tally, d):
    # the range's extremes, which also describe the step end an early stop refers to
    tl = tally
    return Tally(tl.inside, tl.first, tl.last_exit, tl.settle, tl.peak, tl.nsat, tl.nsamp,
                 tl.path, tl.effort, tl.ss_sum, tl.ss_n, d if d < tl.minr else tl.minr,
                 d if d > tl.maxr else tl.maxr, tl.e0)


@nb.njit(forceinline=True)
def _accumulate(opts, tally, i, eps, e_old, ed_old, e, ed, w, sat, aux, stats):
    # step end i > 0: the tube events over the step just taken and the running statistics
    tl = tally
    dt = opts.dt
    inside, first, last_exit, settle = tube_step(tl.inside, tl.first, tl.last_exit, tl.settle,
                                                 (i - 1) * dt, dt, e_old, ed_old, e, ed, eps)
    aw = abs(w)
    ss_sum = tl.ss_sum
    ss_n = tl.ss_n
    aux_max, aux_min, aux_mean, aux_ss = stats
    in_ss = _in_window(opts, i * dt)
    if in_ss:
        ss_sum += abs(e)
        ss_n += 1.0
    for m in range(opts.naux):
        a = aux[m]
        if in_ss:
            aux_ss[m] += abs(a)
        if a > aux_max[m]:
            aux_max[m] = a
        if a < aux_min[m]:
            aux_min[m] = a
        aux_mean[m] += a
    return Tally(inside, first, last_exit, settle, aw if aw > tl.peak else tl.peak,
                 tl.nsat + sat, tl.nsamp + 1.0, tl.path, tl.effort, ss_sum, ss_n, tl.minr,
                 tl.maxr, tl.e0)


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


@nb.njit(forceinline=True)
def _advance(tally, w6, dt, sp_sum, w2_sum):
    # the RK4 update of the state, the path length and the turn effort
    s, k1, k2, k3, k4 = w6[0], w6[2], w6[3], w6[4], w6[5]
    for m in range(s.size):
        s[m] = s[m] + dt / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])
    tl = tally
    return Tally(tl.inside, tl.first, tl.last_exit, tl.settle, tl.peak, tl.nsat, tl.nsamp,
                 tl.path + dt / 6.0 * sp_sum, tl.effort + dt / 6.0 * w2_sum, tl.ss_sum,
                 tl.ss_n, tl.minr, tl.maxr, tl.e0)


@nb.njit(forceinline=True)
def _noise(std, seed, i):
    # the measurement noise (n_x, n_y) [m] held over step i (std 0: off)
    if std > 0.0:
        return position_noise(seed, i, std)
    return 0.0, 0.0


@nb.njit(forceinline=True)
def _finish(met, tally, stats, naux, status, t, e):
    # the metrics row of a run that stopped at t [s] with error e [m]
    tl = tally
    aux_max, aux_min, aux_mean, aux_ss = stats
    for m in range(naux):
        aux_mean[m] /= tl.nsamp
        aux_ss[m] = aux_ss[m] / tl.ss_n if tl.ss_n > 0 else math.nan
    met[M_FIRST] = tl.first
    met[M_LAST_EXIT] = tl.last_exit
    met[M_SETTLE] = tl.settle
    met[M_PEAK] = tl.peak
    met[M_SATFRAC] = tl.nsat / tl.nsamp
    met[M_PATH] = tl.path
    met[M_EFFORT] = tl.effort
    met[M_E0] = tl.e0
    met[M_EF] = e
    met[M_ESS] = tl.ss_sum / tl.ss_n if tl.ss_n > 0 else math.nan
    met[M_STATUS] = status
    met[M_TEND] = t
    met[M_MINR] = tl.minr
    met[M_MAXR] = tl.maxr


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
