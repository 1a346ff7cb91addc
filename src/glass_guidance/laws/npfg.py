"""PX4 NPFG (nonlinear path-following guidance) loiter, no-wind form, as a rate-native law.

Source: T. Stastny, R. Siegwart, "On Flying Backwards: Preventing Run-away of Small, Low-speed,
Fixed-wing UAVs in Strong Winds", IROS 2019, as implemented in PX4 ``src/lib/npfg/npfg.cpp``
(``navigateLoiter``, ``guideToPath``). Parameters:
period T (``NPFG_PERIOD``, default 10 s), damping ζ (``NPFG_DAMPING``, default 0.7071); period
adaptation disabled (roll time constant 0), no wind (air velocity = ground velocity).

Computed in PX4's frame (North-East vectors, ``loiter_direction`` dir = +1 clockwise = −s,
a × b = a_N b_E − a_E b_N, acceleration positive to the right), converted at the kernel edge
with :mod:`glass_guidance.core.frames`:

    u = (p − c)/d,  t̂ = dir·(−u_E, u_N),  e = −dir (d − R)  (+ = right of path),  κ = dir/R
    k_p = 4πζ/T,  e_b = V ζ T,  ē = min(|e|/e_b, 1),  θ = (π/2)(ē − 1)²,  P = sin²θ
    n̂ = (−t̂_E, t̂_N),  ê = −sign(e) n̂,  b̂ = cos θ ê + sin θ t̂          (bearing vector)
    a_fb = k_p (v × b̂)          if v·b̂ ≥ 0,  else  k_p V sign(v × b̂)    (heading-error feedback)
    κ_pf = κ / max(1 − κ e, |κ| r_min) = dir/d (r_min = 0.5 m),  a_ff = V² κ_pf max(v̂·t̂, 0)
    a = a_fb + P a_ff

On the orbit a = dir V²/R. The library receives ω_cmd = −a/V (CCW-positive) and the current
course (``rate_native = True``). Near the orbit ë + k_p ė + (2π/T)² e = 0 (natural frequency 2π/T,
damping ζ). ``command(..., course=None)`` evaluates the law along the bearing b̂ itself (which is
also the default initial course). Circles only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb

from glass_guidance.core.frames import (
    course_enu_from_ne,
    lat_accel_left_from_right,
    loiter_direction_ne_from_s,
    ne_from_enu,
)
from glass_guidance.core.plugin import param
from glass_guidance.laws.base import LAWS, LoiterLaw

__all__ = ["Npfg", "npfg_kernel", "npfg_loiter_ne"]

_R_MIN = 0.5


@nb.njit(cache=True)
def npfg_loiter_ne(period, damping, direction, radius, an, ae, speed, vn, ve):
    """No-wind NPFG loiter in PX4's frame: ``(a_lat [m/s², + right], bn, be)`` (bearing b̂)."""
    d = math.hypot(an, ae)
    if d > 1e-6:
        un = an / d
        ue = ae / d
    else:
        sp = math.hypot(vn, ve)
        if sp > 1e-6:
            un = vn / sp
            ue = ve / sp
        else:
            un = 1.0
            ue = 0.0
    tn = -direction * ue
    te = direction * un
    e = -direction * (d - radius)
    kappa = direction / radius
    kp = 4.0 * math.pi * damping / period
    tb = damping * period
    if speed > 1.0:
        eb = speed * tb
    else:
        eb = 0.5 * tb * (speed * speed + 1.0)
    ebar = min(abs(e) / eb, 1.0)
    theta = 0.5 * math.pi * (ebar - 1.0) ** 2
    prox = math.sin(theta) ** 2
    nn = -te
    ne = tn
    sg = 1.0 if e > 0.0 else (-1.0 if e < 0.0 else 0.0)
    bn = math.cos(theta) * (-sg * nn) + math.sin(theta) * tn
    be = math.cos(theta) * (-sg * ne) + math.sin(theta) * te
    bnorm = math.hypot(bn, be)
    bn /= bnorm
    be /= bnorm
    cross = vn * be - ve * bn
    if vn * bn + ve * be >= 0.0:
        a_fb = kp * cross
    else:
        a_fb = kp * speed * (1.0 if cross >= 0.0 else -1.0)
    kpf = kappa / max(1.0 - kappa * e, abs(kappa) * _R_MIN)
    sp = max(math.hypot(vn, ve), 1e-9)
    along = (vn * tn + ve * te) / sp
    a_ff = speed * speed * kpf * max(along, 0.0)
    return a_fb + prox * a_ff, bn, be


@nb.njit(cache=True, inline="always")  # inlined into each integrator stage
def npfg_kernel(lp, cp, x, y, chi, speed, ideal):
    """Compiled NPFG loiter law; ``lp = [period, damping, s]``. Returns (χ, ω_cmd)."""
    s = lp[2]
    an, ae = ne_from_enu(x - cp[1], y - cp[2])
    dirn = loiter_direction_ne_from_s(s)
    if ideal:
        _, bn, be = npfg_loiter_ne(lp[0], lp[1], dirn, cp[4], an, ae, speed, 0.0, 0.0)
        chi = course_enu_from_ne(math.atan2(be, bn))
    vn, ve = ne_from_enu(speed * math.cos(chi), speed * math.sin(chi))
    a_right, _, _ = npfg_loiter_ne(lp[0], lp[1], dirn, cp[4], an, ae, speed, vn, ve)
    return chi, lat_accel_left_from_right(a_right) / max(speed, 1e-9)


@LAWS.register
@dataclass(frozen=True)
class Npfg(LoiterLaw):
    """PX4 NPFG loiter, no wind (rate-native: ω_cmd = a_lat/V; circles only).

    Parameters
    ----------
    curve : Circle
        Loiter circle.
    direction : int
        +1 CCW, −1 CW (PX4 loiter direction = −direction).
    period : float
        ``NPFG_PERIOD`` T [s], > 0 (PX4 default 10).
    damping : float
        ``NPFG_DAMPING`` ζ, > 0 (PX4 default 0.7071).
    """

    period: float = param(10.0, unit="s", gt=0, doc="period T")
    damping: float = param(0.7071, gt=0, doc="damping ratio ζ")

    name: ClassVar[str] = "npfg"
    kernel: ClassVar[Any] = npfg_kernel

