"""Closed forms of the GLASS analysis (paper Theorems 1–3) and of the arcsine baseline.

All times in seconds, lengths in metres, gains k_G in 1/m.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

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


def _check(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def _check_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    v = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(v) & (v > 0.0)):
        raise ValueError(f"{name} must be finite numbers > 0, got {value!r}")
    return v


def tube_entry_time(e0: ArrayLike, k: float, speed: ArrayLike, tube: ArrayLike
                    ) -> NDArray[np.float64]:
    """GLASS tube-entry time (paper Theorem 3) under ė = −V tanh(k_G e).

    ``T_ε = ln( sinh(k_G|e0|) / sinh(k_G ε) ) / (k_G V)`` for |e0| > ε, else 0.

    Parameters
    ----------
    e0 : array_like
        Initial standoff error [m].
    k : float
        Shaping gain k_G [1/m].
    speed : float or array_like
        Ground speed V [m/s] (broadcast with ``e0``).
    tube : float or array_like
        Tube half-width ε [m] (broadcast with ``e0``).
    """
    k = _check("k", k)
    speed = _check_array("speed", speed)
    tube = _check_array("tube", tube)
    a = np.abs(np.asarray(e0, dtype=float))
    # ln sinh(x) computed stably for large x: x + ln((1 - exp(-2x))/2)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = k * a
        lsinh = x + np.log1p(-np.exp(-2.0 * x)) - math.log(2.0)
        lsinh_eps = k * tube + np.log1p(-np.exp(-2.0 * k * tube)) - math.log(2.0)
        t = (lsinh - lsinh_eps) / (k * speed)
    return np.where(a > tube, t, np.where(np.isnan(a), np.nan, 0.0))


def error_trajectory(t: ArrayLike, e0: float, k: float, speed: float) -> NDArray[np.float64]:
    """Exact solution e(t) of ė = −V tanh(k_G e): ``sinh(k e) = sinh(k e0) exp(−k V t)``."""
    t = np.asarray(t, dtype=float)
    return np.arcsinh(np.sinh(k * e0) * np.exp(-k * speed * t)) / k


def lyapunov(e: ArrayLike, k: float) -> NDArray[np.float64]:
    """Lyapunov function V(e) = ∫₀ᵉ tanh(k s) ds = ln(cosh(k e))/k [m] (stable for large |e|)."""
    x = np.abs(k * np.asarray(e, dtype=float))
    return (x + np.log1p(np.exp(-2.0 * x)) - math.log(2.0)) / k


def lyapunov_rate(e: ArrayLike, k: float, speed: float) -> NDArray[np.float64]:
    """V̇ = tanh(k e)·ė = −V tanh²(k e) [m/s] along the reduced dynamics (≤ 0)."""
    return -speed * np.tanh(k * np.asarray(e, dtype=float)) ** 2


def look_angle_slope_bound(k: float, a: ArrayLike = 0.0) -> NDArray[np.float64]:
    """Bound on |dλ_d/de| of Theorem 1: k_G/√(1+a²) [rad/m]."""
    a = np.asarray(a, dtype=float)
    return k / np.sqrt(1.0 + a * a)


def arcsine_gain_bound(e_d0: float) -> float:
    """Largest admissible |k_D| of the arcsine law for initial normalised error e_D(0).

    The law needs |k_D e_D| < 1 at the start, so |k_D| < 1/|e_D(0)|.
    """
    if e_d0 == 0.0:
        return math.inf
    return 1.0 / abs(e_d0)


def arcsine_tube_time(d0: float, r_d: float, k_d: float, speed: float, tube: float) -> float:
    """Arcsine tube-entry time from outside with e_D = r_d/d − 1 (errata's closed form).

    ``T = [(d0 − r_d − ε) + r_d ln((d0 − r_d)/ε)] / (V |k_D|)`` for d0 − r_d > ε and k_D < 0.
    """
    if not d0 - r_d > tube:
        raise ValueError("arcsine_tube_time needs an outside start with d0 - r_d > tube")
    if not k_d < 0.0:
        raise ValueError("arcsine_tube_time needs k_D < 0 (with e_D = r_d/d − 1 the law diverges "
                         "for k_D > 0)")
    return ((d0 - r_d - tube) + r_d * math.log((d0 - r_d) / tube)) / (speed * abs(k_d))


def course_loop_bias(speed: float, r_d: float, k_chi: float, k: float, tau: float = 0.0,
                     feedforward: bool = False) -> float:
    """Steady standoff bias of the course loop on a circle (errata item 5) [m].

    On the orbit (d = r_d + e, χ̇ = V/d) the flown course lags the law's command by
    δ = (V/d)(τ + 1/k_χ) without feed-forward, or δ = (V/d) τ with it (the first-order filter's
    own lag is not fed forward). With ė = 0 the flown look angle is π/2, so the commanded one is
    π/2 + δ and ``tanh(k_G e_ss) = sin δ``, solved here by fixed-point iteration; to first order
    ``e_ss ≈ (V/r_d)/(k_χ k_G)`` for the paper's loop (τ = 0, no feed-forward).
    """
    lag_time = tau + (0.0 if feedforward else 1.0 / k_chi)
    e = 0.0
    for _ in range(50):
        e = math.atanh(math.sin(speed / (r_d + e) * lag_time)) / k
    return e
