"""PX4 NPFG (nonlinear path-following guidance) loiter as a rate-native law, in calm air and in
a known steady wind.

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

**In wind** (``wind = (w_x, w_y)`` known, set from a scenario's ``[wind]``;
:func:`npfg_loiter_wind_ne`) the law works on the air velocity v_a = v − w, V_a = |v_a|, as
PX4's DirectionalGuidance with its course-to-air-velocity mapping does, at the vehicle's
constant air speed (no airspeed increments: minimum ground speed and track keeping off,
V_nom = V_max = V_a):

    e_b from the ground speed |v|; b̂ as above; for a unit vector u: w×u, w·u (the wind triangle)
    feasibility F(u) = sin²((π/2) clamp((V_a − c)/β, 0, 1)), c = |w×u| if w·u ≥ 0 else |w|
        (β = 1.5 m/s, the airspeed buffer); F_t = F(t̂), F_b = F(b̂)
    air-velocity reference: feasible (|w×b̂| < V_a and (w·b̂ > 0 or |w| < V_a))
        a_ref = √(V_a² − (w×b̂)²) b̂ + (w×b̂) n̂_b (the wind triangle along b̂), else the
        mitigation a_ref ∝ √(|w|² − V_a²) b̂ − w (fly into the wind)
    a_fb = k_p (v_a × â_ref)/… as in calm air with v_a for v and â_ref for b̂
    a_ff = V_a (1 + (w·t̂)/√(V_a² − (w×t̂)²)) κ_pf max(v·t̂, 0),   a = a_fb + F_b F_t P a_ff
    period T ← max(T, SF·T_lb) with T_lb = π τ_φ/ζ (calm or ζ < 0.5), else blended with
        4π τ_φ ζ by F_t: the lower bound from the roll time constant τ_φ (``roll_time_constant``,
        0: off; SF = 1.5); k_p = 4πζ/T and e_b follow the adapted period
    |a| ≤ a_max (``lateral_accel_max``, None: none; PX4's roll limit g tan φ_max)

and ω_cmd = −a/V_a is the heading rate through the air mass. With w = 0 (and τ_φ = 0,
a_max = inf) every step reduces to the calm-air law above (tested); the calm kernel is used
then, so calm results are unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.frames import (
    course_enu_from_ne,
    lat_accel_left_from_right,
    loiter_direction_ne_from_s,
    ne_from_enu,
)
from glass_guidance.core.plugin import param
from glass_guidance.geometry.kernels import norm2
from glass_guidance.laws.base import LAWS, LoiterLaw

__all__ = ["Npfg", "npfg_kernel", "npfg_loiter_ne", "npfg_loiter_wind_ne", "AIRSPEED_BUFFER",
           "PERIOD_SAFETY_FACTOR"]

_R_MIN = 0.5


@nb.njit(cache=True, inline="always")
def _loiter_geometry(direction, radius, an, ae, vn, ve):
    """Range d, path tangent (tn, te), track error e (+ right of the path) and curvature κ of
    the loiter circle at the centre→aircraft vector (an, ae), North-East (PX4's convention)."""
    d = norm2(an, ae)
    if d > 1e-6:
        un = an / d
        ue = ae / d
    else:
        sp = norm2(vn, ve)
        if sp > 1e-6:
            un = vn / sp
            ue = ve / sp
        else:
            un = 1.0
            ue = 0.0
    return d, -direction * ue, direction * un, -direction * (d - radius), direction / radius


@nb.njit(cache=True)
def npfg_loiter_ne(period, damping, direction, radius, an, ae, speed, vn, ve):
    """No-wind NPFG loiter in PX4's frame: ``(a_lat [m/s², + right], bn, be)`` (bearing b̂)."""
    d, tn, te, e, kappa = _loiter_geometry(direction, radius, an, ae, vn, ve)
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
    bnorm = norm2(bn, be)
    bn /= bnorm
    be /= bnorm
    cross = vn * be - ve * bn
    if vn * bn + ve * be >= 0.0:
        a_fb = kp * cross
    else:
        a_fb = kp * speed * (1.0 if cross >= 0.0 else -1.0)
    kpf = kappa / max(1.0 - kappa * e, abs(kappa) * _R_MIN)
    sp = max(norm2(vn, ve), 1e-9)
    along = (vn * tn + ve * te) / sp
    a_ff = speed * speed * kpf * max(along, 0.0)
    return a_fb + prox * a_ff, bn, be


#: PX4's airspeed buffer of the bearing feasibility [m/s] and period safety factor
AIRSPEED_BUFFER = 1.5
PERIOD_SAFETY_FACTOR = 1.5


@nb.njit(cache=True)
def _feasibility(w_cross, w_dot, airspeed, wind_speed):
    # continuous bearing feasibility in [0, 1] (1: feasible with the airspeed buffer to spare)
    c = wind_speed if w_dot < 0.0 else abs(w_cross)
    q = min(max((airspeed - c) / AIRSPEED_BUFFER, 0.0), 1.0)
    return math.sin(0.5 * math.pi * q) ** 2


@nb.njit(cache=True)
def npfg_loiter_wind_ne(period, damping, direction, radius, an, ae, vn, ve, wn, we,
                        roll_tc, a_max):
    """NPFG loiter in a known wind, PX4's frame (module docstring, "In wind").

    ``(vn, ve)`` the ground velocity, ``(wn, we)`` the wind [m/s] (North-East), ``roll_tc`` the
    roll time constant [s] (0: no period bound), ``a_max`` the lateral-acceleration limit
    [m/s²]. Returns ``(a_lat [m/s², + right], airspeed, an_ref, ae_ref, feas_b, feas_t)``
    with (an_ref, ae_ref) the air-velocity reference [m/s].
    """
    d, tn, te, e, kappa = _loiter_geometry(direction, radius, an, ae, vn, ve)
    gspeed = norm2(vn, ve)
    avn = vn - wn
    ave = ve - we
    va = norm2(avn, ave)
    ws = norm2(wn, we)
    # on-track wind triangle and feasibility
    wx_t = wn * te - we * tn
    wd_t = wn * tn + we * te
    feas_t = _feasibility(wx_t, wd_t, va, ws)
    # period lower bound from the roll time constant
    per = period
    if roll_tc > 0.0:
        wf = 2.0 if (ws > va or va < 1e-6) else 2.0 * (1.0 - math.sqrt(1.0 - min(1.0, ws / va)))
        turn = abs(kappa * va)
        lb = math.pi * roll_tc / damping
        if turn * wf >= 1e-6 and damping >= 0.5:
            lb = 4.0 * math.pi * roll_tc * damping * feas_t + (1.0 - feas_t) * lb
        per = max(PERIOD_SAFETY_FACTOR * lb, per)
    kp = 4.0 * math.pi * damping / per
    tb = damping * per
    eb = gspeed * tb if gspeed > 1.0 else 0.5 * tb * (gspeed * gspeed + 1.0)
    ebar = min(abs(e) / eb, 1.0)
    theta = 0.5 * math.pi * (ebar - 1.0) ** 2
    prox = math.sin(theta) ** 2
    sg = 1.0 if e > 0.0 else (-1.0 if e < 0.0 else 0.0)
    bn = math.cos(theta) * (sg * te) + math.sin(theta) * tn
    be = math.cos(theta) * (-sg * tn) + math.sin(theta) * te
    bnorm = norm2(bn, be)
    bn /= bnorm
    be /= bnorm
    # wind triangle along the bearing, and the air-velocity reference
    wx_b = wn * be - we * bn
    wd_b = wn * bn + we * be
    feas_b = _feasibility(wx_b, wd_b, va, ws)
    if abs(wx_b) < va and (wd_b > 0.0 or ws < va):
        along = math.sqrt(max(va * va - wx_b * wx_b, 0.0))
        rn = along * bn - wx_b * be
        re = wx_b * bn + along * be
    else:  # bearing infeasible: head into the wind as much as the bearing allows
        k = math.sqrt(max(ws * ws - va * va, 0.0))
        rn = k * bn - wn
        re = k * be - we
        rnorm = max(norm2(rn, re), 1e-9)
        rn *= va / rnorm
        re *= va / rnorm
    rref = max(norm2(rn, re), 1e-9)
    cross = avn * re - ave * rn
    if avn * rn + ave * re < 0.0:
        a_fb = kp * va * (1.0 if cross >= 0.0 else -1.0)
    else:
        a_fb = kp * cross / rref
    kpf = kappa / max(1.0 - kappa * e, abs(kappa) * _R_MIN)
    ratio = 1.0 + wd_t / max(math.sqrt(max(va * va - wx_t * wx_t, 0.0)), 1e-6)
    a_ff = va * ratio * kpf * max(vn * tn + ve * te, 0.0)
    a = a_fb + feas_b * feas_t * prox * a_ff
    a = min(max(a, -a_max), a_max)
    return a, va, rn, re, feas_b, feas_t


@nb.njit(cache=True, inline="always")  # inlined into each integrator stage
def npfg_kernel(lp, cp, x, y, chi, speed, ideal):
    """Compiled NPFG loiter law; ``lp = [period, damping, s, w_x, w_y, roll_tc, a_max]``.

    Returns (χ, ω_cmd). In a wind (w_x, w_y) ≠ 0, or with a roll time constant or an
    acceleration limit, the full law :func:`npfg_loiter_wind_ne` (ω_cmd the heading rate
    a/V_a); else the calm-air law.
    """
    s = lp[2]
    an, ae = ne_from_enu(x - cp[1], y - cp[2])
    dirn = loiter_direction_ne_from_s(s)
    if lp[3] != 0.0 or lp[4] != 0.0 or lp[5] > 0.0 or lp[6] < math.inf:
        wn, we = ne_from_enu(lp[3], lp[4])
        if ideal:  # ``speed`` is the air speed: fly the reference along the bearing
            sp = math.sqrt(max(speed * speed - lp[4] * lp[4], 0.0)) + lp[3]
            vn, ve = ne_from_enu(sp, 0.0)
            for _ in range(2):  # the bearing depends on the ground speed only through e_b
                _, _, rn, re, _, _ = npfg_loiter_wind_ne(lp[0], lp[1], dirn, cp[4], an, ae,
                                                         vn, ve, wn, we, lp[5], lp[6])
                vn = rn + wn
                ve = re + we
            chi = course_enu_from_ne(math.atan2(ve - we, vn - wn))
        else:
            vn, ve = ne_from_enu(speed * math.cos(chi), speed * math.sin(chi))
        a_right, va, _, _, _, _ = npfg_loiter_wind_ne(lp[0], lp[1], dirn, cp[4], an, ae, vn, ve,
                                                       wn, we, lp[5], lp[6])
        return chi, lat_accel_left_from_right(a_right) / max(va, 1e-9)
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
    roll_time_constant: float = param(
        0.0, unit="s", ge=0, doc="roll time constant τ_φ of the period lower bound (0: off)")
    lateral_accel_max: float | None = param(
        None, unit="m/s^2", gt=0,
        doc="lateral-acceleration limit (g tan of the roll limit; None: none)")
    wind: tuple[float, float] = param(
        (0.0, 0.0), unit="m/s", length=2, scenario=False,
        doc="known steady wind (w_x, w_y) (scenario: [wind] velocity)")

    name: ClassVar[str] = "npfg"
    kernel: ClassVar[Any] = npfg_kernel
    packed_layout: ClassVar[tuple[str, ...]] = ("period", "damping", "s", "w_x", "w_y",
                                                "roll_time_constant", "lateral_accel_max")

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array([float(self.period), float(self.damping), float(self.direction),
                         float(self.wind[0]), float(self.wind[1]),
                         float(self.roll_time_constant),
                         math.inf if self.lateral_accel_max is None
                         else float(self.lateral_accel_max)])

    def command(self, x, y, course=None, speed=1.0):
        """:meth:`GuidanceLaw.command`; in a wind, ``speed`` is the air speed when ``course``
        is None (the law is then evaluated along its air-velocity reference, and the returned
        course is that heading), the ground speed otherwise."""
        return super().command(x, y, course, speed)

