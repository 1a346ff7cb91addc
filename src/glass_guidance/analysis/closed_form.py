"""Closed forms of the GLASS analysis (paper Theorems 1–3) and of the arcsine baseline.

All times in seconds, lengths in metres, gains k_G in 1/m. Every function checks its arguments
(``TypeError`` for a non-number, ``ValueError`` for NaN, infinity or a value out of range, the
message naming the argument) and evaluates its closed form without intermediate overflow or
underflow (log space).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from glass_guidance.core.checks import check_bool, check_number, check_numbers

__all__ = [
    "tube_entry_time",
    "error_trajectory",
    "lyapunov",
    "lyapunov_rate",
    "look_angle_slope_bound",
    "arcsine_gain_bound",
    "arcsine_tube_time",
    "course_loop_bias",
]


_LN2 = math.log(2.0)
#: above this argument sinh(x) = e^x/2 (1 − e^{−2x}) is evaluated in log space
_BIG = 20.0


def _log_sinhc(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """ln(sinh(x)/x) for 0 <= x < 20 (0 at x = 0), accurate where x underflows too."""
    x2 = x * x
    # sinh(x)/x − 1 by its series below 0.1 (no cancellation), directly above
    series = x2 / 6.0 * (1.0 + x2 / 20.0 * (1.0 + x2 / 42.0 * (1.0 + x2 / 72.0)))
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        direct = np.log(np.sinh(x) / x)
    return np.where(x < 0.1, np.log1p(series), direct)


def _broadcast(**arrays: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    try:
        return list(np.broadcast_arrays(*arrays.values()))
    except ValueError:
        shapes = ", ".join(f"{k} {np.shape(v)}" for k, v in arrays.items())
        raise ValueError(f"{', '.join(arrays)}: shapes do not broadcast ({shapes})") from None


def tube_entry_time(e0: ArrayLike, k: float, speed: ArrayLike, tube: ArrayLike
                    ) -> NDArray[np.float64]:
    """GLASS tube-entry time (paper Theorem 3) under ė = −V tanh(k_G e).

    ``T_ε = ln( sinh(k_G|e0|) / sinh(k_G ε) ) / (k_G V)`` for |e0| > ε, else 0.

    Evaluated in log space (the ratio of sines, not the sines), so it is finite and accurate
    for every admissible input: gains down to 1e-300 1/m, tubes down to the smallest float,
    far-field errors where sinh overflows. A time beyond the float range is ``inf``.

    Parameters
    ----------
    e0 : array_like
        Initial standoff error [m] (finite).
    k : float
        Shaping gain k_G [1/m], > 0.
    speed : float or array_like
        Ground speed V [m/s], > 0 (broadcast with ``e0``).
    tube : float or array_like
        Tube half-width ε [m], > 0 (broadcast with ``e0``).

    Raises
    ------
    ValueError, TypeError
        An argument is not a finite number in its range (the message names it).
    """
    k = check_number("k", k, gt=0.0)
    a = np.abs(check_numbers("e0", e0))
    v = check_numbers("speed", speed, gt=0.0)
    eps = check_numbers("tube", tube, gt=0.0)
    a, v, eps = _broadcast(e0=a, speed=v, tube=eps)
    outside = a > eps
    with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        a = np.where(outside, a, 2.0 * eps)  # inside the tube T = 0; keep the formulas finite
        xa, xe = k * a, k * eps
        # V T = [ln sinh(k a) − ln sinh(k ε)] / k in the three regimes of (k a, k ε)
        both_big = (a - eps) + (np.log1p(-np.exp(-2.0 * xa)) - np.log1p(-np.exp(-2.0 * xe))) / k
        a_big = a + (np.log1p(-np.exp(-2.0 * xa)) - _LN2 - math.log(k) - np.log(eps)
                     - _log_sinhc(np.minimum(xe, _BIG))) / k
        both_small = (np.log(a) - np.log(eps) + _log_sinhc(np.minimum(xa, _BIG))
                      - _log_sinhc(np.minimum(xe, _BIG))) / k
        vt = np.where(xe >= _BIG, both_big, np.where(xa >= _BIG, a_big, both_small))
        t = vt / v
    return np.where(outside, t, 0.0)


def error_trajectory(t: ArrayLike, e0: float, k: float, speed: float) -> NDArray[np.float64]:
    """Exact solution e(t) of ė = −V tanh(k_G e): ``sinh(k e) = sinh(k e0) exp(−k V t)``.

    Evaluated in log space: finite for far-field errors (where sinh overflows) and tiny gains.

    Parameters
    ----------
    t : array_like
        Times [s] (finite).
    e0 : float
        Error at t = 0 [m] (finite).
    k : float
        Shaping gain k_G [1/m], > 0.
    speed : float
        Ground speed V [m/s] (finite; ``−V`` gives the diverging dynamics ė = +V tanh(k_G e)
        of the paper's printed sign).
    """
    t = check_numbers("t", t)
    e0 = check_number("e0", e0)
    k = check_number("k", k, gt=0.0)
    speed = check_number("speed", speed)
    a = abs(e0)
    if a == 0.0:
        return np.zeros(t.shape)
    x = k * a
    with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        if x < _BIG:
            # m = ln(sinh(k|e0|)/k) − kVt = ln|e(t)| while the error is small against 1/k
            m = math.log(a) + float(_log_sinhc(np.asarray(x))) - k * speed * t
            lg = m + math.log(k)  # ln z, z = sinh(k e)
        else:
            lg = x + math.log1p(-math.exp(-2.0 * x)) - _LN2 - k * speed * t
            m = lg - math.log(k)
        z = np.exp(np.minimum(lg, 0.0))
        # asinh(z)/k: z·(asinh(z)/z)/k for z <= 1, ln(z + sqrt(z² + 1))/k in log space above
        ratio = np.where(z > 0.0, np.arcsinh(z) / z, 1.0)
        small = np.exp(m) * ratio
        large = (lg + np.log1p(np.sqrt(1.0 + np.exp(-2.0 * np.maximum(lg, 0.0))))) / k
        e = np.where(lg <= 0.0, small, large)
    return math.copysign(1.0, e0) * e


def lyapunov(e: ArrayLike, k: float) -> NDArray[np.float64]:
    """Lyapunov function V(e) = ∫₀ᵉ tanh(k s) ds = ln(cosh(k e))/k [m] (stable for any e, k)."""
    ae = np.abs(check_numbers("e", e))
    k = check_number("k", k, gt=0.0)
    x = k * ae
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        tiny = 0.5 * np.where(ae < 1e150, k * (ae * ae), x * ae) * (1.0 - x * x / 6.0)
        mid = np.log1p(2.0 * np.sinh(0.5 * np.minimum(x, _BIG)) ** 2) / k
        big = ae + (np.log1p(np.exp(-2.0 * x)) - _LN2) / k
    return np.where(x < 1e-4, tiny, np.where(x < _BIG, mid, big))


def lyapunov_rate(e: ArrayLike, k: float, speed: float) -> NDArray[np.float64]:
    """V̇ = tanh(k e)·ė = −V tanh²(k e) [m/s] along the reduced dynamics (≤ 0)."""
    e = check_numbers("e", e)
    k = check_number("k", k, gt=0.0)
    speed = check_number("speed", speed, gt=0.0)
    return -speed * np.tanh(k * e) ** 2


def look_angle_slope_bound(k: float, a: ArrayLike = 0.0) -> NDArray[np.float64]:
    """Bound on |dλ_d/de| of Theorem 1: k_G/√(1+a²) [rad/m]."""
    k = check_number("k", k, gt=0.0)
    a = check_numbers("a", a)
    return k / np.hypot(1.0, a)


def arcsine_gain_bound(e_d0: float) -> float:
    """Largest admissible |k_D| of the arcsine law for initial normalised error e_D(0).

    The law needs |k_D e_D| < 1 at the start, so |k_D| < 1/|e_D(0)|.
    """
    e_d0 = check_number("e_d0", e_d0)
    if e_d0 == 0.0:
        return math.inf
    return 1.0 / abs(e_d0)


def arcsine_tube_time(d0: float, r_d: float, k_d: float, speed: float, tube: float) -> float:
    """Arcsine tube-entry time from outside with e_D = r_d/d − 1 (errata's closed form).

    ``T = [(d0 − r_d − ε) + r_d ln((d0 − r_d)/ε)] / (V |k_D|)`` for d0 − r_d > ε and k_D < 0.

    Parameters
    ----------
    d0 : float
        Initial range [m].
    r_d : float
        Circle radius [m], > 0.
    k_d : float
        Arcsine gain k_D, < 0.
    speed : float
        Ground speed V [m/s], > 0.
    tube : float
        Tube half-width ε [m], > 0.
    """
    d0 = check_number("d0", d0, gt=0.0)
    r_d = check_number("r_d", r_d, gt=0.0)
    k_d = check_number("k_d", k_d)
    speed = check_number("speed", speed, gt=0.0)
    tube = check_number("tube", tube, gt=0.0)
    if not d0 - r_d > tube:
        raise ValueError(f"d0: arcsine_tube_time needs an outside start with d0 - r_d > tube "
                         f"(got d0 = {d0!r}, r_d = {r_d!r}, tube = {tube!r})")
    if not k_d < 0.0:
        raise ValueError("k_d: arcsine_tube_time needs k_D < 0 (with e_D = r_d/d − 1 the law "
                         f"diverges for k_D > 0), got {k_d!r}")
    gap = d0 - r_d
    return ((gap - tube) + r_d * (math.log(gap) - math.log(tube))) / speed / abs(k_d)


def course_loop_bias(speed: float, r_d: float, k_chi: float, k: float, tau: float = 0.0,
                     feedforward: bool = False) -> float:
    """Steady standoff bias of the course loop on a circle (errata item 5) [m].

    On the orbit (d = r_d + e, χ̇ = V/d) the flown course lags the law's command by
    δ = (V/d)(τ + 1/k_χ) without feed-forward, or δ = (V/d) τ with it (the first-order filter's
    own lag is not fed forward). With ė = 0 the flown look angle is π/2, so the commanded one is
    π/2 + δ and ``tanh(k_G e_ss) = sin δ``, solved here for e_ss > 0 by bracketed root finding;
    to first order ``e_ss ≈ (V/r_d)/(k_χ k_G)`` for the paper's loop (τ = 0, no feed-forward).

    Parameters
    ----------
    speed : float
        Ground speed V [m/s], > 0.
    r_d : float
        Circle radius [m], > 0.
    k_chi : float
        Course-loop gain k_χ [1/s], > 0 (``inf``: no loop lag).
    k : float
        Shaping gain k_G [1/m], > 0.
    tau : float
        Course-command filter time constant τ [s], >= 0.
    feedforward : bool
        The loop feeds the command rate forward.

    Raises
    ------
    ValueError
        An argument is out of range, or the lag at the orbit is half a turn or more
        (``V (τ + 1/k_χ) / r_d >= π``), where no steady orbit exists.
    """
    from scipy.optimize import brentq  # imported where used

    speed = check_number("speed", speed, gt=0.0)
    r_d = check_number("r_d", r_d, gt=0.0)
    k_chi = check_number("k_chi", k_chi, gt=0.0, allow_inf=True)
    k = check_number("k", k, gt=0.0)
    tau = check_number("tau", tau, ge=0.0)
    feedforward = check_bool("feedforward", feedforward)
    lag_time = tau + (0.0 if feedforward else 1.0 / k_chi)
    if lag_time == 0.0:
        return 0.0
    lag0 = speed / r_d * lag_time
    if not lag0 < math.pi:
        raise ValueError(f"k_chi, tau: the course lag at the orbit V (tau + 1/k_chi) / r_d = "
                         f"{lag0:.6g} rad is not below pi: no steady orbit")

    def gap(e: float) -> float:  # increasing from -sin(lag0) < 0 at e = 0 to 1 at e = inf
        return math.tanh(k * e) - math.sin(speed / (r_d + e) * lag_time)

    hi = max(math.atanh(min(math.sin(lag0), 0.5)) / k, 5e-324)
    while gap(hi) < 0.0:
        hi *= 4.0
    return float(brentq(gap, 0.0, hi, xtol=5e-324, rtol=4.0 * np.finfo(float).eps,
                        maxiter=2000))
