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
#: a point whose range is at most this fraction of the curve's range r(γ) is at the centre:
#: the LOS angle, γ̇ = V sin λ / d and every law are unresolvable there (the simulator stops such
#: a run as ``reached-centre``; the API rejects such a start and returns NaN commands there)
CENTRE_FRACTION = 1e-6


@nb.njit(cache=True)
def _superellipse(c, s, a, b, n):
    # r, r', r'' of r = (|c/a|^n + |s/b|^n)^(-1/n) with c = cos θ, s = sin θ, n >= 2, in a form
    # that neither underflows nor cancels for any n: with u = c/a, w = s/b, m = max(|u|, |w|)
    # and q = min(|u|, |w|)/m <= 1,
    #   r = m^-1 (1 + q^n)^(-1/n),
    #   r'/r = -l,  l = (sum_i (|u_i|/m)^(n-1) sgn(u_i) u_i' / m) / (1 + q^n)  (weighted mean of
    #                   the log-derivatives u_i'/u_i with weights (|u_i|/m)^n),
    #   r''/r = 1 + 2 l^2 - (n-1) Var,  Var = q^(n-2) / ((1 + q^n) a b m^2)^2
    # (the weighted variance of u'/u, w'/w, using u'w - w'u = -1/(ab)). Only q^(n-2) is a power;
    # it underflows to 0 harmlessly where the curve is the rectangle |x| = a or |y| = b.
    ac = abs(c) * b  # |u| a b
    aw = abs(s) * a  # |w| a b
    if ac >= aw:  # the x term leads: m = |c|/a (> 0: cos and sin are not both 0)
        q = aw / ac
        inv_m = a / abs(c)
        lead = -s / c  # sgn(u) u'/m
        cross = a / b if s * c >= 0.0 else -a / b  # sgn(w) w'/m over q^(n-1)
        abm2 = b * c * c / a  # a b m^2
    else:  # the y term leads: m = |s|/b
        q = ac / aw
        inv_m = b / abs(s)
        lead = c / s
        cross = -b / a if s * c >= 0.0 else b / a
        abm2 = a * s * s / b
    v = 1.0 if n == 2.0 else q ** (n - 2.0)  # 0^0 = 1: the ellipse's second term at q = 0
    t = v * q
    f = 1.0 + t * q
    r = inv_m * f ** (-1.0 / n)
    el = (lead + t * cross) / f
    var = v / (f * abm2) ** 2
    return r, -r * el, r * (1.0 + 2.0 * el * el - (n - 1.0) * var)


@nb.njit(cache=True)
def curve_polar(cp, gamma):
    """Return (r, dr/dγ, d²r/dγ²) of the packed curve ``cp`` at global polar angle ``gamma``.

    The Lamé form is evaluated factored by its larger term (no underflow of ``|cos θ/a|^n``,
    no cancellation in r''), accurate to a few ulp for every exponent ``n >= 2``.
    """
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
    return _superellipse(c, s, a, b, cp[6])


@nb.njit(cache=True, forceinline=True)
def norm2(x, y):
    """√(x² + y²), the length of the vector (x, y) (any unit; NaN if either is NaN and the
    other finite, like ``math.hypot``).

    The square root of the squares' sum, not ``math.hypot``: within 1 ulp of it and 4-7x
    faster (glibc's hypot is a correctly rounded library call), where the squares neither
    under- nor overflow; ``math.hypot`` beyond (lengths below 1e-150 or above 1e150).

    Inlined by LLVM (``forceinline``), not by Numba: it has two dozen call sites in the law,
    curve and vehicle kernels and the online update, and Numba's inlining typed a copy of its
    IR at each of them (about a sixth of the law dispatch's compile time); compiled once, it
    leaves as many calls in the integrators' machine code and the same results to the bit.
    """
    d = math.sqrt(x * x + y * y)
    if not 1e-150 < d < 1e150:
        d = math.hypot(x, y)
    return d


@nb.njit(cache=True, inline="always")
def polar_state(cp, x, y):
    """Range, LOS angle and standoff error of the point (x, y) [m] w.r.t. the packed curve.

    Returns ``(d, gamma, e, r, r1, r2)``; ``e = d - r(gamma)`` (positive outside).
    """
    px = x - cp[1]
    py = y - cp[2]
    d = norm2(px, py)
    g = math.atan2(py, px)
    r, r1, r2 = curve_polar(cp, g)
    return d, g, d - r, r, r1, r2


@nb.njit(cache=True)
def polar_rates(chi, gamma, d, speed):
    """Polar kinematics ḋ = V cos λ [m/s], γ̇ = (V/d) sin λ [rad/s] with λ = χ − γ."""
    lam = chi - gamma
    return speed * math.cos(lam), speed * math.sin(lam) / d
