"""The batch integrator's run loop, as a template instantiated once per vehicle.

:mod:`glass_guidance.sim.integrator` replaces the bindings block below with the kernels of one
vehicle, the compiled dispatch on the laws it flies, and the vehicle's compile-time flags, and
either writes the result as a module into the package's compile cache (``cache=True``: compiled
once per machine, keyed on the sources compiled code depends on) or executes it in memory
(kernels the cache cannot key: a closure, a notebook's, one without ``cache=True``).
``LAW_ID(opts.law, ...)`` is the law: every built-in law behind a branch on the law's index
(one integrator per vehicle serves them all, the index read at run time), or the one law of an
integrator specialised on it (a user's plug-in).
Numba sees the bound kernels as compile-time constants, so the stages and the law kernels are
inlined into the run loop. The file is also valid Python as it stands (its bindings are
placeholders), so linters read it like any module; it is never called as it stands.

Layout: :func:`run_batch` (the batch: scratch arrays, one :func:`run_one` per run) →
:func:`run_one` (one run's loop over the four RK4 stages of each step) → small helpers, each
one piece of a step: :func:`_stage_input` (the state a stage is evaluated at), :func:`_stage`
(one stage: :func:`_command`, the law's command, then the vehicle; at a step end also the
geometry and ė), :func:`_stage_sums` (the stage's RK-weighted speed and ω²),
:func:`_first_sample` (the metrics' start values), :func:`_stop_status` (the early stops),
:func:`_accumulate` (tube events and metrics), :func:`_advance` (the RK4 update),
:func:`_noise` (the step's measurement noise) and :func:`_finish` (the metrics row); those
that do not depend on the vehicle or law live in :mod:`glass_guidance.sim.step_parts`,
compiled once per machine. The loop has one call site of :func:`_stage`, so the laws and the
vehicle are compiled once into it, not once for the step end and once for the inner stages.
The helpers are inlined, so the compiled loop is what one long function would be; the running
metrics travel as a :class:`~glass_guidance.sim.kernel.Tally` of scalars (kept in registers).

How each piece is inlined
    Every compiled function is a library of its own, and finalising one runs LLVM's module
    passes and machine-code generation over everything linked into it: a helper compiled
    apart is optimised and generated once on its own and again in every function above it.
    So the two with one caller each and nothing to share, :func:`run_one` (called once, by
    :func:`run_batch`) and :func:`_command` (once, by :func:`_stage`), are inlined by Numba
    (``inline="always"``: one copy of their IR, no library of their own). The others are
    inlined by LLVM (``forceinline=True``: compiled once each, then marked ``alwaysinline``):
    the step parts, compiled once per machine for every vehicle, and :func:`_stage` and
    :func:`_stage_input`: the two Numba-inlined as well made the OS4's loop slower (4.2–4.6 ms
    against 3.4–3.6 ms a flight). Numba's inlining copies a function's whole IR, everything
    it has inlined included, into each caller, so nothing with several callers is inlined
    that way; the law kernels are inlined at the IR level once, into the dispatch ``LAW_ID``
    that every loop shares (:func:`glass_guidance.laws.dispatch.law_dispatch`), which LLVM
    inlines into :func:`_stage`. Only arrays borrowed from the batch
    (:mod:`glass_guidance.sim.borrow`) cross the LLVM-inlined calls, so they cost no reference
    counting.
"""

# >>> bindings (generated per integrator; see glass_guidance.sim.integrator)
LAW_ID = POSE = RHS = None
STAGE_RATE = USES_GEOMETRY = True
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
    _stage_sums,
    _stop_status,
)
from glass_guidance.vehicles.base import U_LEN  # noqa: E402


@nb.njit(inline="always")
def _command(opts, lp, cp, vp, s, u, nx, ny, ls):
    # the law's command at state s into u[0:3]; (nx, ny): measurement noise on the position the
    # law sees [m] (e and the events use the truth); ls: the law's memory
    x, y, chi, spd = POSE(vp, s)
    chi_d, rate, ls_new = LAW_ID(opts.law, lp, cp, x + nx, y + ny, chi, spd, opts.ideal,
                                  ls)
    u[0] = chi_d
    u[1] = rate
    u[2] = opts.rate_native
    return x, y, chi_d, rate, ls_new


@nb.njit(forceinline=True)
def _stage(opts, lp, cp, vp, t, s, u, sdot, aux, nx, ny, ls, end):
    # one Runge–Kutta stage at (t, s): the law's command and the derivative into sdot; at a
    # step end (``end``) also the geometry and ė (for the events and metrics). Returns
    # (e, ė, d, γ, turn rate, saturated, command, its rate, the law's memory after the cycle);
    # ė is 0 at an inner stage (e, d and γ too unless USES_GEOMETRY), whose rate is 0 unless
    # the stage passes it; the law computes the rate at every stage (the step end needs it)
    x, y, chi_d, rate, ls_new = _command(opts, lp, cp, vp, s, u, nx, ny, ls)
    if not end and not (STAGE_RATE and opts.stage_rate):
        rate = 0.0
        u[1] = 0.0
    d = g = e = r1 = 0.0
    if end or USES_GEOMETRY:  # inner stages fill the geometry only for vehicles that read it
        d, g, e, r1 = _geometry(cp, x, y, u)  # r(γ) = d − e
    w, sat = RHS(vp, t, s, u, sdot, aux)
    edot = 0.0
    if end:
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
def _stage_input(w6, q, dt):
    # the state RK4 stage q is evaluated at: s (q = 0, the step end) or s + c·dt·k_q in the
    # scratch row (q = 1, 2, 3: c = ½, ½, 1); returns (state, time offset c·dt [s], the row
    # k_(q+1) goes to)
    s = w6[0]
    if q == 0:
        return s, 0.0, w6[2]
    tmp = w6[1]
    kq = w6[1 + q]
    c = 1.0 if q == 3 else 0.5
    for m in range(s.size):
        tmp[m] = s[m] + c * dt * kq[m]
    return tmp, c * dt, w6[2 + q]


@nb.njit(inline="always")
def run_one(opts, runs, out, j, work, u, aux):
    """Integrate run ``j`` of ``runs``; fill its row of ``out`` (metrics, aux statistics and,
    if ``opts.do_rec``, the record) and return the steps integrated.

    The run stops early with the status that names the cause: the law undefined
    (``infeasible``), a NaN/inf state or error (``non-finite``), the vehicle lost
    (``lost-control``), the range below :data:`CENTRE_FRACTION` of the curve's range
    (``reached-centre``), within two steps of the centre where the step cannot resolve γ̇ =
    V sin λ / d (``step-too-coarse``), or the ground speed above ``v_max`` [m/s] (``diverged``:
    an unstable integration). Every metric then refers to the stop time ``end_time_s``.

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
    # int64 and bool from the start: a call typed on the literals 0 and True compiles twice
    i, feasible = np.int64(0), np.bool_(True)
    nx, ny = _noise(std, seed, i)
    status, ls, e, ed, t, q, sp_sum, w2_sum = STATUS_OK, 0.0, 0.0, 0.0, 0.0, 0, 0.0, 0.0
    tally = Tally(False, math.nan, math.nan, math.nan, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                  0.0, 0.0)
    while True:
        # stage q of step i (q = 0: the step end i; i = 0: the start); one call site, so the
        # law and the vehicle are inlined once
        x, c_dt, k = _stage_input(w6, q, dt)
        e_q, ed_q, d, g, w, sat, chi_d, rate, ls_q = _stage(opts, lp, cp, vp, i * dt + c_dt, x,
                                                           u, k, aux, nx, ny, ls, q == 0)
        if q > 0:
            # an inner stage; after the last one, the RK4 update
            sp_sum, w2_sum, feasible = _stage_sums(q, k, w, chi_d, rate, sp_sum, w2_sum,
                                                   feasible)
            if q < 3:
                q += 1
                continue
            if not feasible:
                status = STATUS_INFEASIBLE
                break
            tally = _advance(tally, w6, dt, sp_sum, w2_sum)
            i += 1
            nx, ny = _noise(std, seed, i)
            q = 0
            continue
        # the step end: the record, the events and metrics, the early stops
        e_old, ed_old = e, ed
        e, ed, ls = e_q, ed_q, ls_q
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
        sp_sum, w2_sum, feasible = _stage_sums(0, k1, w, chi_d, rate, 0.0, 0.0, True)
        q = 1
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
