"""Tube events located inside a step: one helper for the simulator and for any trajectory.

The tube |e| <= ε is entered or left inside an interval [t0, t0 + h]; the crossing is located
on the cubic Hermite interpolant of e(t) built from e and ė at both ends (to ~1e-10 of the
interval). An interval with both ends outside is checked for a crossing of the whole tube (a
sign change of e) or a graze.
"""

from __future__ import annotations

import math

import numba as nb

__all__ = ["hermite", "hermite_root", "dip_into_tube", "tube_step"]


@nb.njit(cache=True)
def hermite(e0, de0, e1, de1, h, tau):
    """Cubic Hermite interpolant of e on a step of length ``h`` at τ ∈ [0, 1]."""
    t2 = tau * tau
    t3 = t2 * tau
    return ((2 * t3 - 3 * t2 + 1) * e0 + (t3 - 2 * t2 + tau) * h * de0
            + (-2 * t3 + 3 * t2) * e1 + (t3 - t2) * h * de1)


@nb.njit(cache=True)
def hermite_root(e0, de0, e1, de1, h, target, lo, hi):
    """τ ∈ [lo, hi] where the Hermite interpolant crosses ``target`` (bisection; the two ends
    must lie on opposite sides of it)."""
    f_lo = hermite(e0, de0, e1, de1, h, lo) - target
    for _ in range(60):
        tau = 0.5 * (lo + hi)
        p = hermite(e0, de0, e1, de1, h, tau) - target
        if (p > 0.0) == (f_lo > 0.0):
            lo = tau
            f_lo = p
        else:
            hi = tau
    return 0.5 * (lo + hi)


@nb.njit(cache=True)
def dip_into_tube(e0, de0, e1, de1, h, eps):
    """A τ inside the step where |e| <= ε although both ends are outside, or −1.

    A sign change of e means the whole tube was crossed within the step; otherwise the
    interpolant is sampled for a graze (only when an end is close enough to dip in).
    """
    if e0 * e1 < 0.0:
        return hermite_root(e0, de0, e1, de1, h, 0.0, 0.0, 1.0)
    if min(abs(e0), abs(e1)) > eps + 0.5 * h * (abs(de0) + abs(de1)):
        return -1.0
    for q in range(1, 32):
        tau = q / 32.0
        if abs(hermite(e0, de0, e1, de1, h, tau)) <= eps:
            return tau
    return -1.0




@nb.njit(cache=True, inline="always")
def tube_step(inside, first, last_exit, settle, t0, h, e0, de0, e1, de1, eps):
    """Update the tube events over one interval [t0, t0 + h].

    ``inside`` says whether |e| <= ε at t0; (e0, ė0) and (e1, ė1) are e [m] and ė [m/s] at both
    ends. Returns the updated ``(inside, first entry, last exit, settle)`` times [s] (NaN: not
    yet / not inside at the end).
    """
    now_inside = abs(e1) <= eps
    if now_inside != inside:
        if now_inside:
            target = eps if e0 > 0.0 else -eps
        else:
            target = eps if e1 > 0.0 else -eps
        tc = t0 + h * hermite_root(e0, de0, e1, de1, h, target, 0.0, 1.0)
        if now_inside:
            if math.isnan(first):
                first = tc
            settle = tc
        else:
            last_exit = tc
            settle = math.nan
    elif not inside:
        # both ends outside: the interval may still have crossed the tube or grazed it
        mid = dip_into_tube(e0, de0, e1, de1, h, eps)
        if mid >= 0.0:
            t_in = t0 + h * hermite_root(e0, de0, e1, de1, h, eps if e0 > 0.0 else -eps,
                                         0.0, mid)
            t_out = t0 + h * hermite_root(e0, de0, e1, de1, h, eps if e1 > 0.0 else -eps,
                                          mid, 1.0)
            if math.isnan(first):
                first = t_in
            last_exit = t_out
            settle = math.nan
    return now_inside, first, last_exit, settle
