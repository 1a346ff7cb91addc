"""The batch integrator's run loop, as a template instantiated once per law × vehicle pair.

:mod:`glass_guidance.sim.integrator` replaces the bindings block below with the kernels of
one law and one vehicle and the pair's compile-time flags, and either writes the result as a
module into the package's compile cache (``cache=True``: compiled once per machine, keyed on the
package's sources) or executes it in memory (kernels defined outside importable modules).
Numba sees the bound kernels as compile-time constants, so the stages and the law kernel are
inlined into the run loop. The file is also valid Python as it stands (its bindings are
placeholders), so linters read it like any module; it is never called as it stands.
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
    _geometry,
    _record,
)
from glass_guidance.sim.noise import position_noise  # noqa: E402
from glass_guidance.vehicles.base import U_LEN  # noqa: E402


@nb.njit(inline="always")
def _command(ideal, rate_native, lp, cp, vp, s, u, nx, ny, ls):
    # the law's command at state s into u[0:3]; (nx, ny): measurement noise on the position the
    # law sees [m] (e and the events use the truth); ls: the law's memory
    x, y, chi, spd = POSE(vp, s)
    chi_d, rate, ls_new = LAW_S(lp, cp, x + nx, y + ny, chi, spd, ideal, ls)
    u[0] = chi_d
    u[1] = rate
    u[2] = rate_native
    return x, y, chi_d, rate, ls_new


@nb.njit(inline="always")
def _inner_stage(ideal, rate_native, lp, cp, vp, t, s, u, sdot, aux, nx, ny, ls):
    # an inner Runge–Kutta stage: the derivative only (the geometry only for vehicles that
    # read it in u); returns (turn rate, command, its rate); the law's memory is not advanced
    x, y, chi_d, rate, _ = _command(ideal, rate_native, lp, cp, vp, s, u, nx, ny, ls)
    if not STAGE_RATE:  # a compile-time constant: the unread rate becomes dead code
        rate = 0.0
        u[1] = 0.0
    GEO(cp, x, y, u)
    w, sat = RHS(vp, t, s, u, sdot, aux)
    return w, chi_d, rate


@nb.njit(inline="always")
def _stage(ideal, rate_native, lp, cp, vp, t, s, u, sdot, aux, nx, ny, ls):
    # a step end: the derivative, the geometry and ė (for the events and metrics), and the
    # law's memory after this control cycle
    x, y, chi_d, rate, ls_new = _command(ideal, rate_native, lp, cp, vp, s, u, nx, ny, ls)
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


@nb.njit(cache=CACHE)
def run_one(ideal, rate_native, lp, cp, vp, s0, eps, n_steps, dt,
            rec_every, do_rec, rec, t_ss, naux, met, aux_max, aux_min, aux_mean, aux_ss,
            noise_std, noise_seed, v_max, work, u, aux):
    """Integrate one run; fill ``met`` (metrics), aux statistics and, if asked, ``rec``.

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
    ls = 0.0  # the law's memory (stateful laws)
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
        e, ed, d, g, w, sat, chi_d, rate, ls = _stage(ideal, rate_native, lp, cp, vp, i * dt,
                                                     s, u, k1, aux, nx, ny, ls)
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
            t = i * dt  # the metrics of an early stop refer to this step
            if do_rec and i % rec_every == 0:  # also the sample an early stop describes
                _record(rec, i // rec_every, s, aux, e, d, g, w, chi_d, rate, k1, ns, naux)
            if d < minr:
                minr = d
            if d > maxr:
                maxr = d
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
            gspeed = math.sqrt(k1[0] * k1[0] + k1[1] * k1[1])
            if gspeed > v_max:
                status = STATUS_DIVERGED
                break
            # the LOS angle is undefined at the centre, and γ̇ = V sin λ / d is unresolvable
            # once the vehicle is within two steps of it: stop with the status that says which
            if d <= CENTRE_FRACTION * (d - e):
                status = STATUS_CENTRE
                break
            if d < 2.0 * dt * gspeed:
                status = STATUS_COARSE
                break
            inside, first, last_exit, settle = tube_step(inside, first, last_exit, settle,
                                                         (i - 1) * dt, dt, e_old, ed_old, e,
                                                         ed, eps)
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
            for m in range(naux):
                a = aux[m]
                if a > aux_max[m]:
                    aux_max[m] = a
                if a < aux_min[m]:
                    aux_min[m] = a
                aux_mean[m] += a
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
                                      aux, nx, ny, ls)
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


@nb.njit(nogil=True, cache=CACHE)
def run_batch(ideal, rate_native, lp, cp, vp, s0, eps, n_steps, dt,
              rec_every, do_rec, rec, t_ss, naux, met, aux_max, aux_min, aux_mean, aux_ss,
              n_done, noise_std, noise_seed, v_max):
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
                            noise_seed[j], v_max[j], work, u, aux)

