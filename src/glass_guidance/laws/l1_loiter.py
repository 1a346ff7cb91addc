"""ArduPilot's L1 loiter controller (``AP_L1_Control::update_loiter``) as a rate-native law.

Source: S. Park, J. Deyst, J. P. How, "A New Nonlinear Guidance Logic for Trajectory Tracking",
AIAA GNC 2004, as implemented in ArduPilot ``libraries/AP_L1_Control/AP_L1_Control.cpp``
(``update_loiter``). Parameters: period T
(``L1_PERIOD``, default 17 s), damping ζ (``L1_DAMPING``, default 0.75).

The kernel converts the state to ArduPilot's frame at its edge with
:mod:`glass_guidance.core.frames`
(North-East vectors, ``loiter_direction`` dir = +1 clockwise = −s, lateral acceleration positive
to the right) and computes, with ``a × b = a_N b_E − a_E b_N``:

    ω = 2π/T,  K_x = ω²,  K_v = 2ζω,  K_L1 = 4ζ²,  V_g = max(V, 1),  L1 = ζ T V_g / π
    u = (p − c)/|p − c|  (velocity direction if |p − c| < 0.1 m)
    xtrack = u × v (tangential speed, > 0 moving CW),  ltrack = −v·u (radial speed inbound)
    ν = clamp(atan2(xtrack, ltrack), ±π/2),  a_cap = K_L1 V_g²/L1 · sin ν  (steer at the centre)
    e_r = |p − c| − R,  a_PD = K_x e_r + K_v (−ltrack);  a_PD = max(a_PD, 0) if ltrack < 0 and
    dir·xtrack < 0 (do not turn the wrong way);  a_ctr = (dir·xtrack)²/max(R/2, R + e_r)
    a_circ = dir·(a_PD + a_ctr)   (PD circle mode + centripetal term)
    a = a_cap if e_r > 0 and dir·a_cap < dir·a_circ (capture mode) else a_circ

On the circle a = dir·V²/R. The library receives ω_cmd = a_left/V = −a/V [rad/s, CCW-positive]
and the current course (``rate_native = True``). Near the orbit the error obeys
ë + K_v ė + K_x e = 0 (natural frequency 2π/T, damping ζ).

The anti-indecision latch on ν (``_prevent_indecision``: keep the previous turn decision while
the aircraft points away from the centre and ν flips sign near ±π) needs state, so the stateless
kernel omits it; :func:`l1_loiter_latched_kernel` (the law's ``stateful_kernel``) carries the last
ν and applies it (:func:`l1_prevent_indecision`). Omitted (documented): the loiter-radius scaling
with bank limit/altitude, and the roll/pitch conversion. ``command(..., course=None)`` (no course
given) evaluates the law along the tangent of the concentric circle, χ = γ + s·π/2, which is also
the default initial course. Defined on circles only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb

from glass_guidance.core.angles import saturate, wrap_angle
from glass_guidance.core.frames import (
    course_ne_from_enu,
    lat_accel_left_from_right,
    loiter_direction_ne_from_s,
    ne_from_enu,
)
from glass_guidance.core.plugin import param
from glass_guidance.geometry.kernels import norm2
from glass_guidance.laws.base import LAWS, LoiterLaw

__all__ = ["L1Loiter", "l1_loiter_kernel", "l1_loiter_accel_ne", "l1_loiter_accel_latched_ne",
           "l1_loiter_latched_kernel", "l1_prevent_indecision", "NU_LATCH", "BEARING_LATCH"]

#: |ν| [rad] beyond which the anti-indecision latch may act (ArduPilot: 0.9 π)
NU_LATCH = 0.9 * math.pi
#: |target bearing − yaw| [rad] beyond which the aircraft points away from the centre (120°)
BEARING_LATCH = 2.0 * math.pi / 3.0


@nb.njit(cache=True)
def l1_prevent_indecision(nu, last_nu, bearing_error):
    """ArduPilot's anti-indecision latch on the L1 angle ν [rad] (pure).

    Returns ``last_nu`` instead of ``nu`` when both exceed :data:`NU_LATCH` in magnitude, have
    opposite signs, and the aircraft points away from the centre: |``bearing_error``| (the
    wrapped bearing to the centre minus the yaw, [rad]) > :data:`BEARING_LATCH`. Otherwise
    returns ``nu``. ``last_nu = 0`` (the state after a reset) never latches.
    """
    if (abs(nu) > NU_LATCH and abs(last_nu) > NU_LATCH and abs(bearing_error) > BEARING_LATCH
            and nu * last_nu < 0.0):
        return last_nu
    return nu


@nb.njit(cache=True)
def l1_loiter_accel_ne(period, damping, direction, radius, an, ae, vn, ve):
    """``update_loiter`` in ArduPilot's frame: lateral acceleration [m/s², + right].

    Parameters are the L1 period [s] and damping, ``direction`` (+1 CW), the loiter radius [m],
    the centre→aircraft vector (an, ae) [m] and ground velocity (vn, ve) [m/s], all North-East.
    Returns ``(a_lat, capture)`` with ``capture`` 1.0 in capture mode, 0.0 in circle mode.
    Stateless: :func:`l1_loiter_accel_latched_ne` with ``last_nu = 0`` (the latch never acts).
    """
    a, capture, _ = l1_loiter_accel_latched_ne(period, damping, direction, radius, an, ae, vn, ve,
                                               0.0, 0.0)
    return a, capture


@nb.njit(cache=True)
def l1_loiter_accel_latched_ne(period, damping, direction, radius, an, ae, vn, ve, yaw, last_nu):
    """:func:`l1_loiter_accel_ne` with the anti-indecision latch: ``(a_lat, capture, nu)``.

    ``yaw`` [rad, from North, clockwise] is the aircraft's heading (the planar vehicles pass their
    course), ``last_nu`` [rad] the ν this function returned at the previous update (0 after a
    reset). ``nu`` is the capture angle after the latch and before its clamp to ±π/2: the
    caller keeps it as the next ``last_nu``.
    """
    omega = 2.0 * math.pi / period
    kx = omega * omega
    kv = 2.0 * damping * omega
    k_l1 = 4.0 * damping * damping
    vg = max(norm2(vn, ve), 1.0)
    l1 = damping * period * vg / math.pi
    dist = norm2(an, ae)
    if dist > 0.1:
        un = an / dist
        ue = ae / dist
    else:
        sp = norm2(vn, ve)
        if sp > 0.1:
            un = vn / sp
            ue = ve / sp
        else:
            un = 1.0
            ue = 0.0
    xtrack = un * ve - ue * vn
    ltrack = -(vn * un + ve * ue)
    nu_raw = math.atan2(xtrack, ltrack)
    if last_nu != 0.0:
        # bearing from the aircraft to the centre (from North, clockwise) minus the yaw
        nu_raw = l1_prevent_indecision(nu_raw, last_nu, wrap_angle(math.atan2(-ae, -an) - yaw))
    nu = saturate(nu_raw, 0.5 * math.pi)
    a_cap = k_l1 * vg * vg / l1 * math.sin(nu)
    e_r = dist - radius
    a_pd = kx * e_r + kv * (-ltrack)
    v_t = xtrack * direction
    if ltrack < 0.0 and v_t < 0.0:
        a_pd = max(a_pd, 0.0)
    a_ctr = v_t * v_t / max(0.5 * radius, radius + e_r)
    a_circ = direction * (a_pd + a_ctr)
    if e_r > 0.0 and direction * a_cap < direction * a_circ:
        return a_cap, 1.0, nu_raw
    return a_circ, 0.0, nu_raw


@nb.njit(cache=True, inline="always")  # inlined into each integrator stage
def l1_loiter_kernel(lp, cp, x, y, chi, speed, ideal):
    """Compiled L1 loiter law; ``lp = [period, damping, s]``. Returns (χ, ω_cmd)."""
    s = lp[2]
    px = x - cp[1]
    py = y - cp[2]
    if ideal:
        chi = wrap_angle(math.atan2(py, px) + s * 0.5 * math.pi)
    an, ae = ne_from_enu(px, py)
    vn, ve = ne_from_enu(speed * math.cos(chi), speed * math.sin(chi))
    a_right, _ = l1_loiter_accel_ne(lp[0], lp[1], loiter_direction_ne_from_s(s), cp[4],
                                    an, ae, vn, ve)
    w = lat_accel_left_from_right(a_right) / max(speed, 1e-9)
    return chi, w


@nb.njit(cache=True, inline="always")
def l1_loiter_latched_kernel(lp, cp, x, y, chi, speed, ideal, last_nu):
    """:func:`l1_loiter_kernel` with the anti-indecision latch: ``(χ, ω_cmd, ν)``.

    Same arguments plus ``last_nu`` [rad], the ν returned by the previous call (0.0 after a
    reset: no latch, the result then equals :func:`l1_loiter_kernel`'s); the caller stores the
    returned ν for the next call. The heading the latch compares with the bearing to the centre
    is the course ``chi`` (no sideslip).
    """
    s = lp[2]
    px = x - cp[1]
    py = y - cp[2]
    if ideal:
        chi = wrap_angle(math.atan2(py, px) + s * 0.5 * math.pi)
    an, ae = ne_from_enu(px, py)
    vn, ve = ne_from_enu(speed * math.cos(chi), speed * math.sin(chi))
    a_right, _, nu = l1_loiter_accel_latched_ne(lp[0], lp[1], loiter_direction_ne_from_s(s),
                                                cp[4], an, ae, vn, ve, course_ne_from_enu(chi),
                                                last_nu)
    w = lat_accel_left_from_right(a_right) / max(speed, 1e-9)
    return chi, w, nu


@LAWS.register
@dataclass(frozen=True)
class L1Loiter(LoiterLaw):
    """ArduPilot L1 loiter (rate-native: produces ω_cmd = a_lat/V; circles only).

    Parameters
    ----------
    curve : Circle
        Loiter circle.
    direction : int
        +1 CCW, −1 CW (ArduPilot ``loiter_direction`` = −direction).
    period : float
        ``L1_PERIOD`` T [s], > 0 (ArduPilot default 17).
    damping : float
        ``L1_DAMPING`` ζ, > 0 (ArduPilot default 0.75).
    """

    period: float = param(17.0, unit="s", gt=0, doc="period T")
    damping: float = param(0.75, gt=0, doc="damping ratio ζ")

    name: ClassVar[str] = "l1"
    kernel: ClassVar[Any] = l1_loiter_kernel
    #: ``kernel(lp, cp, x, y, chi, speed, ideal, state) -> (chi, rate, state)``: with the
    #: anti-indecision latch, ``state`` = the last ν (0.0 after a reset)
    stateful_kernel: ClassVar[Any] = l1_loiter_latched_kernel

