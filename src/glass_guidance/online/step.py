"""The compiled scalar update behind :class:`~glass_guidance.online.Guidance`.

:func:`update_kernel` builds, once per law kernel and process, one Numba function that does a
whole guidance update on plain floats: frame conversion, input checks, the speed threshold, the
law (its kernel inlined), the setpoints (velocity, feed-forward, altitude hold, yaw) and the
status. It takes one packed float64 block (:func:`pack`) and the measured state as positional
floats, and returns the setpoint as a flat tuple in :class:`~glass_guidance.online.Setpoint`'s
field order. The block holds, at the offsets named below, the configuration, the guidance
memory (updated in place) and the law's and the curve's packed parameters::

    [ned, speed, min_speed, yaw_code, altitude, k_z, vz_max, n_lp,     configuration
     wind_x_slot, wind_y_slot, rate_native,                           the law's wind
     hold_yaw, last_course, last_yaw, law_state,                      memory (ENU, rad)
     lp..., cp...]                                                    law, curve

``hold_yaw`` is NaN until the first valid update, ``law_state`` the stateful law's state
(L1: the last ν; 0.0 after a reset). One array and eight scalars keep the Python-side call
cheap: the dispatcher's cost grows with every argument it must type. ``wind_*_slot`` are the
indices in ``lp`` of the wind (w_x, w_y) the law works in
(:meth:`~glass_guidance.laws.GuidanceLaw.wind_slots`; −1: the law takes no wind); writing those
two entries changes the wind of the next update.

**In a wind** (w ≠ 0 in the slots) a law's kernel returns, for a course law and for any law
from hover (ideal kinematics), the *heading* ψ_d through the air mass that flies its ground
course, and its rate; a rate law moving returns the current ground course and the *heading*
rate. The update turns that back into the ground course, which is what the setpoint's course
and velocity hold: with V_a the air speed (|v − w| moving, the nominal speed from hover),
ψ the heading (the kernel's, or for a moving rate law the current one, atan2(v − w))

    g = V_a (cos ψ, sin ψ) + w,   χ = atan2(g),   χ̇ = V_a ψ̇ cos(ψ − χ) / |g|

and the heading and its rate go to ``heading``/``heading_rate`` (without a wind they equal the
course and its rate). From hover a course law is given the ground speed along the current
course at which the air speed is the nominal speed, so its wind triangle uses V_a = V.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.angles import saturate, wrap_angle
from glass_guidance.core.frames import course_ne_from_enu, enu_from_ned, ned_from_enu
from glass_guidance.geometry.kernels import CENTRE_FRACTION, polar_state
from glass_guidance.online.setpoint import (
    STATUS_AT_CENTRE,
    STATUS_INFEASIBLE,
    STATUS_INVALID_INPUT,
    STATUS_OK,
)

__all__ = ["update_kernel", "pack", "UPDATE_SIGNATURE", "YAW_CODES", "CENTRE_RANGE", "MEMORY",
           "MEMORY_RESET", "LAW_PARAMS"]

#: yaw behaviour names -> codes of the compiled update
YAW_CODES: dict[str, int] = {"face-centre": 0, "face-curve": 1, "hold": 2, "tangent": 3,
                             "uncontrolled": 4}
_FACE_CENTRE, _FACE_CURVE, _HOLD, _TANGENT, _UNCONTROLLED = range(5)

#: range from the curve centre [m] below which the status is ``at-centre``
CENTRE_RANGE = 1e-6

# offsets in the packed block
_NED, _SPEED, _MIN_SPEED, _YAW, _ALT, _KZ, _VZMAX, _NLP = range(8)
_WIND_X, _WIND_Y, _RATE_NATIVE = range(8, 11)
_HOLD_YAW, _LAST_COURSE, _LAST_YAW, _LAW_STATE = range(11, 15)
_LP = 15
#: offset of the law's packed parameters ``lp`` in the block
LAW_PARAMS = _LP
#: slice of the memory in the packed block, and its value after a reset
MEMORY = slice(_HOLD_YAW, _LP)
MEMORY_RESET = (math.nan, 0.0, math.nan, 0.0)

_f8 = nb.float64
#: (block, t, p0, p1, p2, v0, v1, v2, has_z): Python ints passed for floats are converted by
#: the dispatcher, and no other specialisation is ever compiled
UPDATE_SIGNATURE = (nb.float64[::1], _f8, _f8, _f8, _f8, _f8, _f8, _f8, nb.boolean)


def pack(lp: NDArray[np.float64], cp: NDArray[np.float64], *, ned: bool, speed: float,
         min_speed: float, yaw_code: int, altitude: float, k_z: float, vz_max: float,
         wind_slots: tuple[int, int] | None = None, rate_native: bool = False
         ) -> NDArray[np.float64]:
    """The packed block of the compiled update (see the module docstring), memory reset.

    ``wind_slots``: indices in ``lp`` of the law's wind (w_x, w_y), None for a law without
    one; ``rate_native``: the law returns the current course and a turn rate."""
    wx, wy = (-1, -1) if wind_slots is None else wind_slots
    head = [1.0 if ned else 0.0, speed, min_speed, float(yaw_code), altitude, k_z, vz_max,
            float(len(lp)), float(wx), float(wy), 1.0 if rate_native else 0.0,
            *MEMORY_RESET]
    return np.ascontiguousarray(np.concatenate([head, lp, cp]), dtype=np.float64)


@functools.cache
def update_kernel(law_kernel: Any, stateful: bool) -> Any:
    """The compiled update for one law kernel (a Numba dispatcher; bound methods unwrapped).

    ``stateful``: ``law_kernel`` has the stateful signature
    ``(lp, cp, x, y, chi, speed, ideal, state) -> (chi_d, rate, state)`` (e.g.
    :func:`~glass_guidance.laws.l1_loiter.l1_loiter_latched_kernel`); otherwise the law
    kernel's ``(lp, cp, x, y, chi, speed, ideal) -> (chi_d, rate)`` and the state passes
    through. The kernel is a compile-time constant of the closure and is inlined. Compiled
    eagerly for :data:`UPDATE_SIGNATURE` (about a second) and kept for the process; not cached
    on disk: a closure's cache key pickles the kernels it closes over, which differs in every
    process, so each process would append a new, never reused cache entry.
    """
    law_kernel = getattr(law_kernel, "__func__", law_kernel)
    if stateful:
        law = law_kernel
    else:
        @nb.njit(inline="always")
        def law(lp, cp, x, y, chi, speed, ideal, state):  # pragma: no cover - compiled
            chi_d, rate = law_kernel(lp, cp, x, y, chi, speed, ideal)
            return chi_d, rate, state

    @nb.njit
    def update(block, t, p0, p1, p2, v0, v1, v2, has_z):  # pragma: no cover - compiled
        ned = block[_NED] != 0.0
        speed = block[_SPEED]
        min_speed = block[_MIN_SPEED]
        yaw_code = int(block[_YAW])
        altitude = block[_ALT]
        k_z = block[_KZ]
        vz_max = block[_VZMAX]
        n_lp = int(block[_NLP])
        lp = block[_LP:_LP + n_lp]
        cp = block[_LP + n_lp:]
        hold = block[_HOLD_YAW]
        last_course = block[_LAST_COURSE]
        last_yaw = block[_LAST_YAW]
        law_state = block[_LAW_STATE]
        wx = 0.0
        wy = 0.0
        if block[_WIND_X] >= 0.0:
            wx = lp[int(block[_WIND_X])]
            wy = lp[int(block[_WIND_Y])]
        windy = wx != 0.0 or wy != 0.0
        rate_native = block[_RATE_NATIVE] != 0.0
        if ned:
            x, y, z = enu_from_ned(p0, p1, p2)
            vx, vy, vz = enu_from_ned(v0, v1, v2)
        else:
            x, y, z, vx, vy, vz = p0, p1, p2, v0, v1, v2
        finite = (math.isfinite(t) and math.isfinite(x) and math.isfinite(y)
                  and math.isfinite(vx) and math.isfinite(vy))
        if has_z:
            finite = finite and math.isfinite(z) and math.isfinite(vz)
        nan = math.nan
        controlled = yaw_code != _UNCONTROLLED
        if not finite:
            # position or velocity unknown: stop, keep the last course and yaw
            status = STATUS_INVALID_INPUT
            course = last_course
            yaw = last_yaw if math.isfinite(last_yaw) else last_course
            sp_x = 0.0
            sp_y = 0.0
            sp_z = 0.0
            ax = 0.0
            ay = 0.0
            rate = 0.0
            yaw_rate = 0.0
            heading = course
            heading_rate = 0.0
            e = nan
            g = nan
            d = nan
            used = nan
        else:
            heading = nan
            heading_rate = 0.0
            vh = math.sqrt(vx * vx + vy * vy)
            moving = vh > min_speed
            if moving:  # the law along the measured motion
                chi_now = math.atan2(vy, vx)
                used = vh
            else:  # from hover: as if flying the command at the nominal speed
                chi_now = last_course
                used = speed
                if windy and not rate_native:  # the ground speed at air speed V along χ
                    cn = math.cos(chi_now)
                    sn = math.sin(chi_now)
                    cw = wy * cn - wx * sn
                    q = speed * speed - cw * cw
                    used = math.sqrt(q) + wx * cn + wy * sn if q > 0.0 else nan
            d, g, e, r, r1, r2 = polar_state(cp, x, y)
            state_new = law_state
            if d <= CENTRE_FRACTION * r or d < CENTRE_RANGE:  # the kernels' centre rule
                status = STATUS_AT_CENTRE
                chi_d = nan
                rate = nan
            else:
                chi_d, rate, state_new = law(lp, cp, x, y, chi_now, used, not moving, law_state)
                status = STATUS_OK if math.isfinite(chi_d) and math.isfinite(rate) \
                    else STATUS_INFEASIBLE
            if status == STATUS_OK and windy:  # heading -> ground course (module docstring)
                if rate_native and moving:
                    psi = math.atan2(vy - wy, vx - wx)
                else:
                    psi = chi_d
                va = math.hypot(vx - wx, vy - wy) if moving else speed
                gx = va * math.cos(psi) + wx
                gy = va * math.sin(psi) + wy
                vg = math.hypot(gx, gy)
                if vg > 0.0 and math.isfinite(vg):
                    heading = wrap_angle(psi)
                    heading_rate = rate
                    chi_d = math.atan2(gy, gx)
                    rate = va * rate * math.cos(psi - chi_d) / vg
                else:  # hovering in the air mass: no ground course
                    status = STATUS_INFEASIBLE
            if status == STATUS_OK:
                law_state = state_new
                course = wrap_angle(chi_d)
                if not windy:
                    heading = course
                    heading_rate = rate
            else:  # hold the current course at the nominal speed
                course = chi_now
                rate = 0.0
                heading = course
                heading_rate = 0.0
            c = math.cos(course)
            s = math.sin(course)
            sp_x = speed * c
            sp_y = speed * s
            ax = -speed * rate * s
            ay = speed * rate * c
            sp_z = saturate(k_z * (altitude - z), vz_max) if has_z and math.isfinite(altitude) \
                else 0.0
            if math.isnan(hold):  # the heading held by "hold": the first valid update's
                hold = chi_now if moving else course
            if status != STATUS_OK:
                yaw = last_yaw if math.isfinite(last_yaw) else course
                yaw_rate = 0.0
            elif yaw_code == _FACE_CENTRE or yaw_code == _FACE_CURVE:
                px = x - cp[1]
                py = y - cp[2]
                gdot = (px * vy - py * vx) / (d * d)  # γ̇ along the measured motion
                if yaw_code == _FACE_CENTRE:
                    yaw = g + math.pi
                    yaw_rate = gdot
                else:
                    # inward normal of the polar curve at the LOS point: γ + π − atan(r'/r)
                    yaw = g + math.pi - math.atan(r1 / r)
                    yaw_rate = gdot * (1.0 - (r2 * r - r1 * r1) / (r * r + r1 * r1))
            elif yaw_code == _HOLD:
                yaw = hold
                yaw_rate = 0.0
            elif yaw_code == _TANGENT:
                yaw = course
                yaw_rate = rate
            else:  # uncontrolled: report the current course, rate 0
                yaw = chi_now if moving else course
                yaw_rate = 0.0
            yaw = wrap_angle(yaw)
        block[_HOLD_YAW] = hold
        block[_LAST_COURSE] = course
        block[_LAST_YAW] = yaw
        block[_LAW_STATE] = law_state
        if ned:
            # (+ 0.0 and 0.0 − w turn the −0.0 of a negated zero into 0.0)
            sp_x, sp_y, sp_z = ned_from_enu(sp_x, sp_y, sp_z)
            sp_z += 0.0
            ax, ay, az = ned_from_enu(ax, ay, 0.0)
            az += 0.0
            course = course_ne_from_enu(course)
            yaw = course_ne_from_enu(yaw)
            heading = course_ne_from_enu(heading)
            heading_rate = 0.0 - heading_rate
            rate = 0.0 - rate
            yaw_rate = 0.0 - yaw_rate
            if math.isfinite(g):
                g = course_ne_from_enu(g)
        else:
            az = 0.0
        return (t, course, rate, (sp_x, sp_y, sp_z), (ax, ay, az), altitude, yaw, yaw_rate,
                controlled, e, g, d, used, status, heading, heading_rate)

    update.compile(UPDATE_SIGNATURE)
    update.disable_compile()
    return update
