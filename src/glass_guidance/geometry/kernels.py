"""Compiled polar-curve kernels shared by the laws and the simulator.

A curve is packed in a float64 array ``cp`` of length :data:`CURVE_PARAM_LEN`::

    cp = [kind, cx, cy, rotation, a, b, n]

``kind`` is :data:`CIRCLE`, :data:`ELLIPSE` or :data:`LAME`; ``(cx, cy)`` is the centre [m];
``rotation`` [rad, CCW] turns the curve about its centre; ``a``/``b`` are the semi-axes along the
curve's own x/y axes [m] (a circle has a = b = radius); ``n`` is the Lamé exponent (2 for the
circle and ellipse).
"""

from __future__ import annotations

import math

import numba as nb

CIRCLE = 0
ELLIPSE = 1
LAME = 2
CURVE_PARAM_LEN = 7


@nb.njit(cache=True, inline="always")
def _lame_terms(u, du, n):
    # |u|^n, d|u|^n/dθ, d²|u|^n/dθ² with u'' = -u  (u = cosθ/a or sinθ/b)
    au = abs(u)
    if au == 0.0:
        p_nm2 = 1.0 if n == 2.0 else 0.0
        return 0.0, 0.0, n * (n - 1.0) * p_nm2 * du * du
    p_n = au**n
    p_nm1 = p_n / au
    p_nm2 = p_nm1 / au
    sgn = 1.0 if u > 0.0 else -1.0
    f = p_n
    f1 = n * p_nm1 * sgn * du
    f2 = n * (n - 1.0) * p_nm2 * du * du - n * p_n
    return f, f1, f2


@nb.njit(cache=True)
def curve_polar(cp, gamma):
    """Return (r, dr/dγ, d²r/dγ²) of the packed curve ``cp`` at global polar angle ``gamma``."""
    kind = int(cp[0])
    if kind == CIRCLE:
        return cp[4], 0.0, 0.0
    th = gamma - cp[3]
    a = cp[4]
    b = cp[5]
    c = math.cos(th)
    s = math.sin(th)
    if kind == ELLIPSE:
        # r = ab D^{-1/2},  D = b²cos²θ + a²sin²θ
        dd = b * b * c * c + a * a * s * s
        d1 = (a * a - b * b) * 2.0 * s * c
        d2 = 2.0 * (a * a - b * b) * (c * c - s * s)
        r = a * b / math.sqrt(dd)
        r1 = -0.5 * r * d1 / dd
        r2 = r * (0.75 * d1 * d1 / (dd * dd) - 0.5 * d2 / dd)
        return r, r1, r2
    n = cp[6]
    fu, fu1, fu2 = _lame_terms(c / a, -s / a, n)
    fw, fw1, fw2 = _lame_terms(s / b, c / b, n)
    f = fu + fw
    f1 = fu1 + fw1
    f2 = fu2 + fw2
    inv_n = 1.0 / n
    r = f**-inv_n
    r1 = -inv_n * r * f1 / f
    r2 = inv_n * (inv_n + 1.0) * r * f1 * f1 / (f * f) - inv_n * r * f2 / f
    return r, r1, r2


@nb.njit(cache=True, inline="always")
def polar_state(cp, x, y):
    """Range, LOS angle and standoff error of the point (x, y) [m] w.r.t. the packed curve.

    Returns ``(d, gamma, e, r, r1, r2)``; ``e = d - r(gamma)`` (positive outside).
    """
    px = x - cp[1]
    py = y - cp[2]
    d = math.sqrt(px * px + py * py)  # not hypot: ~4x faster, and |p| < 1e150 m here
    g = math.atan2(py, px)
    r, r1, r2 = curve_polar(cp, g)
    return d, g, d - r, r, r1, r2


@nb.njit(cache=True)
def polar_rates(chi, gamma, d, speed):
    """Polar kinematics ḋ = V cos λ [m/s], γ̇ = (V/d) sin λ [rad/s] with λ = χ − γ."""
    lam = chi - gamma
    return speed * math.cos(lam), speed * math.sin(lam) / d
