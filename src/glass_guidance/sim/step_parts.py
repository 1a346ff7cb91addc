"""The law- and vehicle-independent pieces of the scalar integrator's step, compiled once
per machine.

:mod:`glass_guidance.sim.integrator_template` is instantiated once per vehicle (and once per
plug-in law); what depends on neither lives here, so it is compiled once (``cache=True``) and
not again for every integrator: the statistics' start values (:func:`_first_sample`), the
early stops (:func:`_stop_status`), the tube events and running statistics
(:func:`_accumulate`, :func:`_extremes`), a stage's RK-weighted sums (:func:`_stage_sums`),
the RK4 update (:func:`_advance`), the step's measurement noise (:func:`_noise`) and the
metrics row (:func:`_finish`). LLVM inlines them into each integrator's run loop
(``forceinline``), so the compiled loop is the one long function it would be with them in the
template. Every array they take is a borrowed view (:mod:`glass_guidance.sim.borrow`).
"""

from __future__ import annotations

import math

import numba as nb

from glass_guidance.sim.events import tube_step
from glass_guidance.sim.kernel import (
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
)
from glass_guidance.sim.noise import position_noise

__all__: list[str] = []  # internal: the integrator template's step pieces


@nb.njit(cache=True, forceinline=True)
def _in_window(opts, t):
    # t [s] lies in the final window of the steady-state statistics
    return t >= opts.n_steps * opts.dt - opts.t_ss - 1e-12


@nb.njit(cache=True, forceinline=True)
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


@nb.njit(cache=True, forceinline=True)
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


@nb.njit(cache=True, forceinline=True)
def _extremes(tally, d):
    # the range's extremes, which also describe the step end an early stop refers to
    tl = tally
    return Tally(tl.inside, tl.first, tl.last_exit, tl.settle, tl.peak, tl.nsat, tl.nsamp,
                 tl.path, tl.effort, tl.ss_sum, tl.ss_n, d if d < tl.minr else tl.minr,
                 d if d > tl.maxr else tl.maxr, tl.e0)


@nb.njit(cache=True, forceinline=True)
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


@nb.njit(cache=True, forceinline=True)
def _advance(tally, w6, dt, sp_sum, w2_sum):
    # the RK4 update of the state, the path length and the turn effort
    s, k1, k2, k3, k4 = w6[0], w6[2], w6[3], w6[4], w6[5]
    for m in range(s.size):
        s[m] = s[m] + dt / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])
    tl = tally
    return Tally(tl.inside, tl.first, tl.last_exit, tl.settle, tl.peak, tl.nsat, tl.nsamp,
                 tl.path + dt / 6.0 * sp_sum, tl.effort + dt / 6.0 * w2_sum, tl.ss_sum,
                 tl.ss_n, tl.minr, tl.maxr, tl.e0)


@nb.njit(cache=True, forceinline=True)
def _stage_sums(q, k, w, chi_d, rate, sp_sum, w2_sum, feasible):
    # RK4 stage q's share (weights 1, 2, 2, 1 for q = 0..3) of the step's speed and ω² sums
    # (k: the stage's derivative, w: its turn rate [rad/s]) and whether the law was defined
    # at every inner stage (q = 0 starts the sums)
    if q == 0:
        return math.sqrt(k[0] * k[0] + k[1] * k[1]), w * w, True
    wt = 1.0 if q == 3 else 2.0
    return (sp_sum + wt * math.sqrt(k[0] * k[0] + k[1] * k[1]), w2_sum + wt * w * w,
            feasible and math.isfinite(chi_d) and math.isfinite(rate))


@nb.njit(cache=True, forceinline=True)
def _noise(std, seed, i):
    # the measurement noise (n_x, n_y) [m] held over step i (std 0: off)
    if std > 0.0:
        return position_noise(seed, i, std)
    return 0.0, 0.0


@nb.njit(cache=True, forceinline=True)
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
