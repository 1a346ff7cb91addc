"""Compiled batch integrator joining a law and a vehicle (the only place they meet).

Fixed-step classical Runge–Kutta (RK4). Each run is integrated independently (slices of runs
go to a pool of threads, :func:`call_run_batch`), so a result never depends on how runs are
batched. Tube events (|e| = ε) are located inside the step by
:func:`glass_guidance.sim.events.tube_step` on the cubic Hermite interpolant of e(t) built from
e and ė at both ends of the step (ė from the exact state derivative), to ~1e-10 of the step.
The hot loop passes borrowed (not reference-counted) array views, see
:mod:`glass_guidance.sim.borrow`.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numba as nb
import numpy as np

from glass_guidance.geometry.kernels import polar_state
from glass_guidance.sim.borrow import borrowed
from glass_guidance.sim.events import tube_step
from glass_guidance.sim.noise import position_noise
from glass_guidance.vehicles.base import U_LEN

# metric columns (see glass_guidance.sim.result.METRIC_NAMES)
M_FIRST, M_LAST_EXIT, M_SETTLE, M_PEAK, M_SATFRAC, M_PATH, M_EFFORT = range(7)
M_E0, M_EF, M_ESS, M_STATUS, M_TEND, M_MINR, M_MAXR = range(7, 14)
N_METRICS = 14

STATUS_OK = 0
STATUS_INFEASIBLE = 1
STATUS_CENTRE = 2
STATUS_NONFINITE = 3
STATUS_LOST = 4

# recorded channels before the state and aux blocks
R_X, R_Y, R_CHI, R_CHI_D, R_RATE, R_OMEGA, R_E, R_D, R_GAMMA = range(9)
N_BASE_CHANNELS = 9


@nb.njit(inline="always")
def _geometry(cp, x, y, u):
    # the standoff geometry of (x, y) into u[3:7]
    d, g, e, r, r1, r2 = polar_state(cp, x, y)
    u[3] = e
    u[4] = g
    u[5] = d
    u[6] = r1
    return d, g, e, r1


@nb.njit(inline="always")
def _no_geometry(cp, x, y, u):
    # inner stages of vehicles that do not read the geometry in u
    return 0.0, 0.0, 0.0, 0.0


@nb.njit(cache=True)
def _record(rec, j, s, aux, e, d, g, w, chi_d, rate, sdot, ns, naux):
    rec[j, R_X] = s[0]
    rec[j, R_Y] = s[1]
    rec[j, R_CHI] = math.atan2(sdot[1], sdot[0])
    rec[j, R_CHI_D] = chi_d
    rec[j, R_RATE] = rate
    rec[j, R_OMEGA] = w
    rec[j, R_E] = e
    rec[j, R_D] = d
    rec[j, R_GAMMA] = g
    for m in range(ns):
        rec[j, N_BASE_CHANNELS + m] = s[m]
    for m in range(naux):
        rec[j, N_BASE_CHANNELS + ns + m] = aux[m]


@functools.cache
def batch_kernel(law: Any, pose: Any, rhs: Any, uses_geometry: bool, stage_rate: bool = True
                 ) -> Any:
    """The compiled batch integrator ``run_batch`` for one law kernel and one vehicle.

    ``law``, ``pose`` and ``rhs`` are the law's and the vehicle's compiled kernels; with
    ``uses_geometry`` the inner stages also write the standoff geometry into ``u`` (vehicles
    that read it), otherwise they skip it. Without ``stage_rate`` the inner stages pass the
    vehicle a zero command rate and the compiler drops the law's rate computation there: only
    for batches whose vehicles never read it (:meth:`Vehicle.reads_command_rate`), and then the
    inner stages check only the command for NaN (a law marks infeasibility in it, see
    :mod:`glass_guidance.laws.base`); step ends always compute and check both.

    The kernels enter the integrator's closures as compile-time constants, so Numba inlines the
    stages and the law kernel (``inline="always"``) into the run loop, which has one call site
    for the inner stages and one for the step ends; the vehicle and curve kernels stay
    (borrowed-view) calls. As arguments (first-class
    functions) all of them stayed calls, each passing a dozen arrays, which measured 1.6x slower
    per stage. Built once per combination and process (``functools.cache``); Numba compiles it
    on first use.
    """
    geo = _geometry if uses_geometry else _no_geometry

    @nb.njit(inline="always")
    def _command(ideal, rate_native, lp, cp, vp, s, u, nx, ny):
        # the law's command at state s into u[0:3]; (nx, ny): measurement noise on the position the
        # law sees [m] (e and the events use the truth)
        x, y, chi, spd = pose(vp, s)
        chi_d, rate = law(lp, cp, x + nx, y + ny, chi, spd, ideal)
        u[0] = chi_d
        u[1] = rate
        u[2] = rate_native
        return x, y, chi_d, rate

    @nb.njit(inline="always")
    def _inner_stage(ideal, rate_native, lp, cp, vp, t, s, u, sdot, aux, nx, ny):
        # an inner Runge–Kutta stage: the derivative only (the geometry only for vehicles that
        # read it in u); returns (turn rate, command, its rate)
        x, y, chi_d, rate = _command(ideal, rate_native, lp, cp, vp, s, u, nx, ny)
        if not stage_rate:  # a compile-time constant: the unread rate becomes dead code
            rate = 0.0
            u[1] = 0.0
        geo(cp, x, y, u)
        w, sat = rhs(vp, t, s, u, sdot, aux)
        return w, chi_d, rate

    @nb.njit(inline="always")
    def _stage(ideal, rate_native, lp, cp, vp, t, s, u, sdot, aux, nx, ny):
        # a step end: the derivative, the geometry and ė (for the events and metrics)
        x, y, chi_d, rate = _command(ideal, rate_native, lp, cp, vp, s, u, nx, ny)
        d, g, e, r1 = _geometry(cp, x, y, u)
        w, sat = rhs(vp, t, s, u, sdot, aux)
        px = x - cp[1]
        py = y - cp[2]
        if d > 0.0:
            ddot = (px * sdot[0] + py * sdot[1]) / d
            gdot = (px * sdot[1] - py * sdot[0]) / (d * d)
        else:
            ddot = math.nan
            gdot = math.nan
        edot = ddot - r1 * gdot
        return e, edot, d, g, w, sat, chi_d, rate

    @nb.njit
    def run_one(ideal, rate_native, lp, cp, vp, s0, eps, n_steps, dt,
                rec_every, do_rec, rec, t_ss, naux, met, aux_max, aux_min, aux_mean, aux_ss,
                noise_std, noise_seed, work, u, aux):
        """Integrate one run; fill ``met`` (metrics), aux statistics and, if asked, ``rec``.

        ``noise_std`` > 0 [m] adds white Gaussian noise to the position the law sees, drawn per
        step from ``noise_seed`` (:func:`glass_guidance.sim.noise.position_noise`) and held over the
        step's four stages; 0 turns it off. ``work`` (6 × state size), ``u`` (:data:`U_LEN`) and
        ``aux`` are scratch arrays owned by the caller; every array is used through a borrowed
        (not reference-counted) view, see :mod:`glass_guidance.sim.borrow`.
        """
        ns = s0.size
        lp = borrowed(lp)
        cp = borrowed(cp)
        vp = borrowed(vp)
        rec = borrowed(rec)
        met = borrowed(met)
        aux_max = borrowed(aux_max)
        aux_min = borrowed(aux_min)
        aux_mean = borrowed(aux_mean)
        aux_ss = borrowed(aux_ss)
        u = borrowed(u)
        aux = borrowed(aux)
        w6 = borrowed(work)
        s = w6[0]
        tmp = w6[1]
        k1 = w6[2]
        k2 = w6[3]
        k3 = w6[4]
        k4 = w6[5]
        for m in range(ns):
            s[m] = s0[m]
        aux[:] = 0.0
        t_final = n_steps * dt
        noisy = noise_std > 0.0
        nx = 0.0
        ny = 0.0
        if noisy:
            nx, ny = position_noise(noise_seed, 0, noise_std)

        status = STATUS_OK
        e = 0.0
        ed = 0.0
        inside = False
        first = math.nan
        last_exit = math.nan
        settle = math.nan
        peak = 0.0
        nsat = 0.0
        nsamp = 0.0
        path = 0.0
        effort = 0.0
        ss_sum = 0.0
        ss_n = 0.0
        minr = 0.0
        maxr = 0.0
        e0 = 0.0
        t = 0.0
        i = 0
        while True:
            # step end i (i = 0: the start): derivative, geometry and ė, then the events and
            # metrics; one call site, so the law and vehicle are inlined once here
            e_old = e
            ed_old = ed
            e, ed, d, g, w, sat, chi_d, rate = _stage(ideal, rate_native, lp, cp, vp, i * dt, s,
                                                     u, k1, aux, nx, ny)
            if i == 0:
                if not math.isfinite(chi_d) or not math.isfinite(rate):
                    status = STATUS_INFEASIBLE
                inside = abs(e) <= eps
                first = 0.0 if inside else math.nan
                settle = 0.0 if inside else math.nan
                peak = abs(w)
                nsat = sat
                nsamp = 1.0
                if t_final - t_ss <= 0.0:
                    ss_sum = abs(e)
                    ss_n = 1.0
                for m in range(naux):
                    aux_ss[m] = abs(aux[m]) if t_final - t_ss <= 0.0 else 0.0
                minr = d
                maxr = d
                e0 = e
                for m in range(naux):
                    aux_max[m] = aux[m]
                    aux_min[m] = aux[m]
                    aux_mean[m] = aux[m]
                if do_rec:
                    _record(rec, 0, s, aux, e, d, g, w, chi_d, rate, k1, ns, naux)
            else:
                if not (math.isfinite(chi_d) and math.isfinite(rate)):
                    status = STATUS_INFEASIBLE
                    break
                if sat < 0.0:
                    status = STATUS_LOST
                    break
                finite = True
                for m in range(ns):
                    if not math.isfinite(s[m]):
                        finite = False
                if not finite or not math.isfinite(e):
                    status = STATUS_NONFINITE
                    break
                # the LOS angle is undefined at the centre and γ̇ = V sin λ / d is unresolvable
                # once the vehicle is within two steps of it: stop the run with an explicit status
                if d < 2.0 * dt * math.sqrt(k1[0] * k1[0] + k1[1] * k1[1]) or d < 1e-9:
                    status = STATUS_CENTRE
                    break
                inside, first, last_exit, settle = tube_step(inside, first, last_exit, settle,
                                                             t, dt, e_old, ed_old, e, ed, eps)
                t = i * dt
                aw = abs(w)
                if aw > peak:
                    peak = aw
                nsat += sat
                nsamp += 1.0
                if t >= t_final - t_ss - 1e-12:
                    ss_sum += abs(e)
                    ss_n += 1.0
                    for m in range(naux):
                        aux_ss[m] += abs(aux[m])
                if d < minr:
                    minr = d
                if d > maxr:
                    maxr = d
                for m in range(naux):
                    a = aux[m]
                    if a > aux_max[m]:
                        aux_max[m] = a
                    if a < aux_min[m]:
                        aux_min[m] = a
                    aux_mean[m] += a
                if do_rec and i % rec_every == 0:
                    _record(rec, i // rec_every, s, aux, e, d, g, w, chi_d, rate, k1, ns, naux)
            if i >= n_steps or status != STATUS_OK:
                break
            # the three inner stages in one loop (one copy of the inlined law and vehicle):
            # stage q + 2 at t + c·dt from s + c·dt·k_(q+1), weights 2, 2, 1
            sp_sum = math.sqrt(k1[0] * k1[0] + k1[1] * k1[1])
            w2_sum = w * w
            feasible = True
            for q in range(3):
                c = 1.0 if q == 2 else 0.5
                kq = w6[2 + q]
                kn = w6[3 + q]
                for m in range(ns):
                    tmp[m] = s[m] + c * dt * kq[m]
                wq, cq, rq = _inner_stage(ideal, rate_native, lp, cp, vp, t + c * dt, tmp, u, kn,
                                          aux, nx, ny)
                wt = 1.0 if q == 2 else 2.0
                sp_sum += wt * math.sqrt(kn[0] * kn[0] + kn[1] * kn[1])
                w2_sum += wt * wq * wq
                feasible = feasible and math.isfinite(cq) and math.isfinite(rq)
            if not feasible:
                status = STATUS_INFEASIBLE
                break
            for m in range(ns):
                s[m] = s[m] + dt / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])
            path += dt / 6.0 * sp_sum
            effort += dt / 6.0 * w2_sum
            i += 1
            if noisy:
                nx, ny = position_noise(noise_seed, i, noise_std)
        for m in range(naux):
            aux_mean[m] /= nsamp
            aux_ss[m] = aux_ss[m] / ss_n if ss_n > 0 else math.nan
        met[M_FIRST] = first
        met[M_LAST_EXIT] = last_exit
        met[M_SETTLE] = settle
        met[M_PEAK] = peak
        met[M_SATFRAC] = nsat / nsamp
        met[M_PATH] = path
        met[M_EFFORT] = effort
        met[M_E0] = e0
        met[M_EF] = e
        met[M_ESS] = ss_sum / ss_n if ss_n > 0 else math.nan
        met[M_STATUS] = status
        met[M_TEND] = t
        met[M_MINR] = minr
        met[M_MAXR] = maxr
        return i

    @nb.njit(nogil=True)
    def run_batch(ideal, rate_native, lp, cp, vp, s0, eps, n_steps, dt,
                  rec_every, do_rec, rec, t_ss, naux, met, aux_max, aux_min, aux_mean, aux_ss,
                  n_done, noise_std, noise_seed):
        """Integrate ``s0.shape[0]`` independent runs (see :func:`run_one`); releases the GIL.

        ``noise_std`` [m] (float64) and ``noise_seed`` (uint64) are per-run arrays. The scratch
        arrays live here for the whole batch, which keeps the borrowed views inside
        :func:`run_one` valid.
        """
        n = s0.shape[0]
        work = np.empty((6, s0.shape[1]))
        u = np.empty(U_LEN)
        aux = np.zeros(max(naux, 1))
        for j in range(n):
            rj = rec[j] if do_rec else rec[0]
            n_done[j] = run_one(ideal, rate_native, lp[j], cp[j], vp[j], s0[j],
                                eps[j], n_steps, dt, rec_every, do_rec, rj, t_ss, naux, met[j],
                                aux_max[j], aux_min[j], aux_mean[j], aux_ss[j], noise_std[j],
                                noise_seed[j], work, u, aux)

    return run_batch


def call_run_batch(*args, threads: int | None = None) -> None:
    """Run the batch integrator (:func:`batch_kernel`) over slices of the runs on a pool of
    threads (GIL released).

    ``args`` are the kernels ``(law, pose, rhs)``, ``ideal``, ``rate_native``, the
    ``uses_geometry`` and ``stage_rate`` flags of :func:`batch_kernel`, then ``run_batch``'s
    arguments. Runs are independent, so the split never changes a result.
    """
    import os
    from concurrent.futures import ThreadPoolExecutor

    law, pose, rhs, ideal, rate_native, uses_geometry, stage_rate = args[:7]
    (lp, cp, vp, s0, eps, n_steps, dt, rec_every, do_rec, rec, t_ss, naux, met, aux_max,
     aux_min, aux_mean, aux_ss, n_done, noise_std, noise_seed) = args[7:]
    # ``law_object.kernel`` is a bound method (a Dispatcher is a descriptor): key the compiled
    # integrator on the dispatcher itself, or every new law object would recompile it
    law, pose, rhs = (getattr(f, "__func__", f) for f in (law, pose, rhs))
    run_batch = batch_kernel(law, pose, rhs, bool(uses_geometry), bool(stage_rate))
    n = s0.shape[0]
    threads = threads or min(os.cpu_count() or 1, 8)
    threads = max(1, min(threads, n))
    if threads == 1:
        run_batch(ideal, rate_native, *args[7:])
        return
    bounds = np.linspace(0, n, threads + 1).astype(np.int64)

    def part(i: int) -> None:
        a, b = bounds[i], bounds[i + 1]
        run_batch(ideal, rate_native, lp[a:b], cp[a:b], vp[a:b], s0[a:b], eps[a:b], n_steps, dt,
                  rec_every, do_rec, rec[a:b] if do_rec else rec, t_ss, naux, met[a:b],
                  aux_max[a:b], aux_min[a:b], aux_mean[a:b], aux_ss[a:b], n_done[a:b],
                  noise_std[a:b], noise_seed[a:b])

    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(part, range(threads)))
