"""The one converter between the library frame (ENU, CCW-positive) and NE / clockwise-positive.

The library works in the math frame: x East (right), y North (up), angles counter-clockwise from
+x, orbit direction s = +1 CCW. ArduPilot and PX4 work in a north-east frame: first axis North,
second East, angles measured from North, positive clockwise seen from above, positive lateral
acceleration = turn **right**, ``loiter_direction`` +1 = clockwise. The mapping is

* position / velocity: ``(north, east) = (y, x)`` (a swap; its own inverse);
* 3-D position / velocity (NED, z down): ``(north, east, down) = (y, x, -z)``;
* course: ``chi_ne = wrap(pi/2 - chi_enu)`` (its own inverse);
* turn rate and lateral acceleration: ``w_ne = -w_enu``, ``a_right = -a_left``;
* loiter direction: ``dir_ne = -s`` (``dir_ne = +1`` clockwise ⇔ ``s = -1``).

Every function is compiled (Numba), works on Python scalars and NumPy arrays, and may be called
from inside other compiled kernels. Each conversion is an involution, so one function serves both
ways; the ``*_from_ne`` aliases exist so call sites read the right way round.
"""

from __future__ import annotations

import math

import numba as nb

from glass_guidance.core.angles import wrap_angle

__all__ = [
    "ne_from_enu", "enu_from_ne", "ned_from_enu", "enu_from_ned",
    "course_ne_from_enu", "course_enu_from_ne",
    "rate_ne_from_enu", "rate_enu_from_ne",
    "lat_accel_right_from_left", "lat_accel_left_from_right",
    "loiter_direction_ne_from_s", "s_from_loiter_direction_ne",
]


@nb.njit(cache=True)
def ne_from_enu(x, y):
    """(north, east) [m or m/s] of an ENU vector (x East, y North): a swap."""
    return y, x


@nb.njit(cache=True)
def enu_from_ne(north, east):
    """(x, y) ENU of a north-east vector (north, east): a swap."""
    return east, north


@nb.njit(cache=True)
def ned_from_enu(x, y, z):
    """(north, east, down) [m or m/s] of a 3-D ENU vector (x East, y North, z up)."""
    return y, x, -z


@nb.njit(cache=True)
def enu_from_ned(north, east, down):
    """(x, y, z) ENU (z up) [m or m/s] of a 3-D north-east-down vector."""
    return east, north, -down


@nb.vectorize(cache=True)
def course_ne_from_enu(chi):  # pragma: no cover - compiled
    """Course from North, clockwise-positive [rad, in [-π, π)] of an ENU/CCW course ``chi``."""
    return wrap_angle(0.5 * math.pi - chi)


@nb.vectorize(cache=True)
def course_enu_from_ne(chi_ne):  # pragma: no cover - compiled
    """ENU course (CCW from East) [rad, in [-π, π)] of a course measured CW from North."""
    return wrap_angle(0.5 * math.pi - chi_ne)


@nb.vectorize(cache=True)
def rate_ne_from_enu(w):  # pragma: no cover - compiled
    """Clockwise-positive turn rate [rad/s] of a CCW-positive one: ``-w``."""
    return -w


@nb.vectorize(cache=True)
def rate_enu_from_ne(w_ne):  # pragma: no cover - compiled
    """CCW-positive turn rate [rad/s] of a clockwise-positive one: ``-w_ne``."""
    return -w_ne


@nb.vectorize(cache=True)
def lat_accel_right_from_left(a_left):  # pragma: no cover - compiled
    """Lateral acceleration positive to the right [m/s²] from one positive to the left."""
    return -a_left


@nb.vectorize(cache=True)
def lat_accel_left_from_right(a_right):  # pragma: no cover - compiled
    """Lateral acceleration positive to the left (ENU, CCW turn) [m/s²] from right-positive."""
    return -a_right


@nb.vectorize(cache=True)
def loiter_direction_ne_from_s(s):  # pragma: no cover - compiled
    """ArduPilot/PX4 ``loiter_direction`` (+1 clockwise) of the library direction s (+1 CCW)."""
    return -s


@nb.vectorize(cache=True)
def s_from_loiter_direction_ne(direction):  # pragma: no cover - compiled
    """Library direction s (+1 CCW) of an ArduPilot/PX4 ``loiter_direction`` (+1 clockwise)."""
    return -direction
