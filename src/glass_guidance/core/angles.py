"""Angle wrapping, saturation and the side an angle points to: the one helper for each idea.

The three scalar functions are Numba ufuncs, so the same code runs on Python scalars, NumPy
arrays and inside compiled kernels. :func:`wrap_angles` is :func:`wrap_angle` over an array for
Python code on a start-up path: a ufunc called from Python builds its loop in every process
(with Numba's typing and lowering registries, ~0.25 s), a cached compiled loop does not.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

__all__ = ["wrap_angle", "wrap_angles", "saturate", "sin_nonnegative", "TWO_PI"]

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


@nb.njit(cache=True)
def _wrap_flat(angles):  # pragma: no cover - compiled
    out = np.empty_like(angles)
    for i in range(angles.size):
        out[i] = wrap_angle(angles[i])
    return out


def wrap_angles(angles: ArrayLike) -> Any:
    """:func:`wrap_angle` of every element (radians, into [-pi, pi)), as the ufunc returns it:
    an array of the input's shape, or a NumPy float for a scalar.

    The same kernel as ``wrap_angle(angles)``, in a cached compiled loop: a later process loads
    it instead of building a ufunc loop (see the module's note).
    """
    a = np.asarray(angles, dtype=np.float64)
    return _wrap_flat(np.ascontiguousarray(a).ravel()).reshape(a.shape)[()]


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


@nb.vectorize(cache=True)
def sin_nonnegative(angle):  # pragma: no cover - compiled
    """Whether sin(angle) >= 0: ``math.sin(angle) >= 0.0`` for every finite float (±inf and
    NaN: False).

    On [−2π, 2π] (the difference of two wrapped angles) it compares instead of calling the
    library: with π the float ``math.pi`` (just below the real π), sin is ≥ 0 exactly on
    [0, π] and [−2π, −π), and sin(−0) = −0 counts as ≥ 0. Elsewhere (and for NaN: False) it
    calls ``math.sin``.

    Parameters
    ----------
    angle : float or ndarray
        Angle in radians.

    Returns
    -------
    bool or ndarray of bool
        True where sin(angle) ≥ 0 (sin(−0) = −0 counts).
    """
    if -TWO_PI <= angle <= TWO_PI:
        return (0.0 <= angle <= math.pi) or angle < -math.pi
    return math.sin(angle) >= 0.0
