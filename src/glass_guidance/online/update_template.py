"""The compiled guidance update: the template of :func:`glass_guidance.online.step.update_kernel`.

Bound by :func:`glass_guidance.core.specialise.specialise` to the compiled dispatch on a
table of law kernels (every built-in law, or one plug-in law; compiled once per machine and
cached, like the integrators), so the kernels are compile-time constants and are inlined.
``LAW_ID(law, ...)`` is law ``law`` of the table with the stateful signature
(:func:`~glass_guidance.laws.dispatch.law_dispatch`), its index read from the block. The
packed block, the offsets and the returned tuple are described in
:mod:`glass_guidance.online.step`.
"""

# >>> bindings (generated per law table; see glass_guidance.core.specialise)
LAW_ID = None
CACHE = False
# <<< bindings

import math  # noqa: E402

import numba as nb  # noqa: E402

from glass_guidance.core.angles import saturate, wrap_angle  # noqa: E402
from glass_guidance.core.frames import course_ne_from_enu, enu_from_ned, ned_from_enu  # noqa: E402
from glass_guidance.geometry.kernels import CENTRE_FRACTION, norm2, polar_state  # noqa: E402
from glass_guidance.online.setpoint import (  # noqa: E402
    STATUS_AT_CENTRE,
    STATUS_INFEASIBLE,
    STATUS_INVALID_INPUT,
    STATUS_OK,
)
from glass_guidance.online.step import (  # noqa: E402
    _ALT,
    _FACE_CENTRE,
    _FACE_CURVE,
    _HOLD,
    _HOLD_YAW,
    _KZ,
    _LAST_COURSE,
    _LAST_YAW,
    _LAW,
    _LAW_STATE,
    _LP,
    _MIN_SPEED,
    _NED,
    _NLP,
    _RATE_NATIVE,
    _SPEED,
    _TANGENT,
    _UNCONTROLLED,
    _VZMAX,
    _WIND_X,
    _WIND_Y,
    _YAW,
    CENTRE_RANGE,
)


@nb.njit(cache=CACHE)
def update(block, t, p0, p1, p2, v0, v1, v2, has_z):  # pragma: no cover - compiled
    """One guidance update (see :mod:`glass_guidance.online.step`)."""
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
    law = int(block[_LAW])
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
            chi_d, rate, state_new = LAW_ID(law, lp, cp, x, y, chi_now, used, not moving,
                                            law_state)
            status = STATUS_OK if math.isfinite(chi_d) and math.isfinite(rate) \
                else STATUS_INFEASIBLE
        if status == STATUS_OK and windy:  # heading -> ground course (module docstring)
            if rate_native and moving:
                psi = math.atan2(vy - wy, vx - wx)
            else:
                psi = chi_d
            va = norm2(vx - wx, vy - wy) if moving else speed
            gx = va * math.cos(psi) + wx
            gy = va * math.sin(psi) + wy
            vg = norm2(gx, gy)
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
