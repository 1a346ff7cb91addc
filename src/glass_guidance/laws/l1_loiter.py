"""ArduPilot's L1 loiter controller (``AP_L1_Control::update_loiter``) as a rate-native law.

Source: S. Park, J. Deyst, J. P. How, "A New Nonlinear Guidance Logic for Trajectory Tracking",
AIAA GNC 2004, as implemented in ArduPilot ``libraries/AP_L1_Control/AP_L1_Control.cpp``
(``update_loiter``; see ``shared/reference/baselines.md`` §4.2). Parameters: period T
(``L1_PERIOD``, default 17 s), damping ζ (``L1_DAMPING``, default 0.75).

The kernel converts the state to ArduPilot's frame at its edge with :mod:`glass_guidance.core.frames`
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

Omitted (documented): the anti-indecision latch on ν (stateful), the loiter-radius scaling with
bank limit/altitude, and the roll/pitch conversion. ``command(..., course=None)`` (no course
given) evaluates the law along the tangent of the concentric circle, χ = γ + s·π/2, which is also
the default initial course. Defined on circles only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.angles import saturate, wrap_angle
from glass_guidance.core.frames import (
    lat_accel_left_from_right,
    loiter_direction_ne_from_s,
    ne_from_enu,
)
from glass_guidance.laws.base import GuidanceLaw

__all__ = ["L1Loiter", "l1_loiter_kernel", "l1_loiter_accel_ne"]


@nb.njit(cache=True)
def l1_loiter_accel_ne(period, damping, direction, radius, an, ae, vn, ve):
    """``update_loiter`` in ArduPilot's frame: lateral acceleration [m/s², + right].

    Parameters are the L1 period [s] and damping, ``direction`` (+1 CW), the loiter radius [m],
    the centre→aircraft vector (an, ae) [m] and ground velocity (vn, ve) [m/s], all North-East.
    Returns ``(a_lat, capture)`` with ``capture`` 1.0 in capture mode, 0.0 in circle mode.
    """
    omega = 2.0 * math.pi / period
    kx = omega * omega
    kv = 2.0 * damping * omega
    k_l1 = 4.0 * damping * damping
    vg = max(math.hypot(vn, ve), 1.0)
    l1 = damping * period * vg / math.pi
    dist = math.hypot(an, ae)
    if dist > 0.1:
        un = an / dist
        ue = ae / dist
    else:
        sp = math.hypot(vn, ve)
        if sp > 0.1:
            un = vn / sp
            ue = ve / sp
        else:
            un = 1.0
            ue = 0.0
    xtrack = un * ve - ue * vn
    ltrack = -(vn * un + ve * ue)
    nu = saturate(math.atan2(xtrack, ltrack), 0.5 * math.pi)
    a_cap = k_l1 * vg * vg / l1 * math.sin(nu)
    e_r = dist - radius
    a_pd = kx * e_r + kv * (-ltrack)
    v_t = xtrack * direction
    if ltrack < 0.0 and v_t < 0.0:
        a_pd = max(a_pd, 0.0)
    a_ctr = v_t * v_t / max(0.5 * radius, radius + e_r)
    a_circ = direction * (a_pd + a_ctr)
    if e_r > 0.0 and direction * a_cap < direction * a_circ:
        return a_cap, 1.0
    return a_circ, 0.0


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


@dataclass(frozen=True)
class L1Loiter(GuidanceLaw):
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

    period: float = 17.0
    damping: float = 0.75

    name: ClassVar[str] = "l1"
    rate_native: ClassVar[bool] = True
    kernel: ClassVar[Any] = l1_loiter_kernel
    circle_only: ClassVar[bool] = True
    positive_fields: ClassVar[tuple[str, ...]] = ("period", "damping")

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array([float(self.period), float(self.damping), float(self.direction)])

