"""Angle wrapping and saturation: the one helper for each idea.

Both functions are Numba ufuncs, so the same code runs on Python scalars, NumPy
arrays and inside compiled kernels.
"""

from __future__ import annotations

import math

import numba as nb

__all__ = ["wrap_angle", "saturate", "TWO_PI"]

TWO_PI = 2.0 * math.pi


@nb.vectorize(cache=True)
def wrap_angle(angle):  # pragma: no cover - compiled
    """Wrap an angle to the half-open interval [-pi, pi).

    Parameters
    ----------
    angle : float or ndarray
        Angle in radians (any real value).

    Returns
    -------
    float or ndarray
        Equivalent angle in [-pi, pi), radians. +pi maps to -pi.
    """
    if not abs(angle) <= 1e6:  # huge (or NaN): the exact float remainder
        w = (angle + math.pi) % TWO_PI - math.pi
    else:  # floor, not the float modulo (an fmod call, several times slower in the kernels)
        w = angle - TWO_PI * math.floor((angle + math.pi) / TWO_PI)
    if w >= math.pi:  # rounding at the ends of the interval
        w -= TWO_PI
    elif w < -math.pi:
        w += TWO_PI
    return w


@nb.vectorize(cache=True)
def saturate(value, limit):  # pragma: no cover - compiled
    """Clip ``value`` to the symmetric band [-limit, limit].

    Parameters
    ----------
    value : float or ndarray
        Quantity to clip (any unit).
    limit : float or ndarray
        Non-negative bound in the same unit; ``inf`` disables the limit.

    Returns
    -------
    float or ndarray
        ``min(max(value, -limit), limit)``.
    """
    if value > limit:
        return limit
    if value < -limit:
        return -limit
    return value
