"""Lane kernels of the vectorised batch integrator: one run's law, curve and vehicle on scalars.

The scalar kernels (``glass_kernel``, ``curve_polar``, ``course_loop_rhs`` ...) read packed
arrays and call the C library's maths, so a loop over runs built from them stays scalar. The
lane kernels below compute the same quantities from scalars and tuples of scalars (a lane's
packed parameters, padded to :data:`PARAM_SLOTS` entries; no arrays, whose reference counting
would stay a call inside the loop), using the call-free maths of
:mod:`glass_guidance.sim.fastmath`, so the loop over a block's runs vectorises: with the same
operations in the same order, except where a compile-time flag says a quantity is never read
(the law's rate for a vehicle without feed-forward, the command filter no run uses) and the
work for it is left out, or a shorter form of the same angle is cheaper (GLASS about a circle
without its rate). Their results differ from the scalar kernels only in the last bits
(``tests/test_vector_path.py`` compares whole batches, event times and metrics, against the
scalar path).

Signatures (``lp``, ``cp``, ``vp``: the lane's law, curve and vehicle parameters)::

    polar(cp, x, y) -> (d, gamma, e, r1, r2)
    law(lp, d, gamma, e, r1, r2, chi, speed, ideal, round_curve, read_rate) -> (chi_d, rate)
    pose(vp, s0, s1, s2, s3) -> (x, y, chi, speed)
    rhs(vp, s0, s1, s2, s3, chi_d, rate, filtered_any) -> (ds0, ds1, ds2, ds3, turn_rate,
                                                         saturated)

and the direction forms (:data:`DIRECTION_LANES`; ``px, py``: the vehicle's position from the
curve's centre; ``sn, cs``: the sine and cosine of its heading)::

    law_direction(lp, px, py, e) -> (ux, uy)
    heading(vp, s0, s1, s2, s3) -> (sn, cs)
    rhs_direction(vp, s0, s1, s2, s3, sn, cs, ux, uy) -> (ds0, ds1, ds2, ds3, turn_rate,
                                                         saturated)

(``ideal``, ``round_curve``, ``read_rate``, ``filtered_any``: compile-time flags.)

The block has room for four state variables; a vehicle with three ignores the fourth. A pose
lane without wind returns as its speed the magnitude of its rhs lane's (ẋ, ẏ) (the airspeed
along the course, for both vehicles here): the integrator of a calm batch reads the ground
speed from it instead of taking a square root.
:data:`LANES` maps a scalar kernel (by its importable name) to its lane kernel:
:mod:`glass_guidance.sim.vector` vectorises a law × vehicle pair only when all its kernels
have one.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from glass_guidance.sim.fastmath import (
    atan,
    atan2,
    atan2_bounded,
    atan_exp,
    exp_neg,
    sincos,
    tanh_exp,
    wrap_angle_small,
)
from glass_guidance.sim.fastmath import (
    saturate_small as saturate,
)

__all__ = ["LANES", "DIRECTION_LANES", "POLAR_LANES", "BLOCK", "PARAM_SLOTS"]

#: runs per block (lanes); a multiple of the widest SIMD register's 8 doubles
BLOCK = 32
#: packed parameters a lane kernel may read per law, curve and vehicle
PARAM_SLOTS = 8

_CIRCLE, _ELLIPSE = 0, 1  # geometry.kernels.CIRCLE, ELLIPSE (checked in tests)


@nb.njit(inline="always", error_model="numpy")
def _range(px, py):
    # polar_state's range; NaN where it would fall back to hypot (the run goes scalar); in
    # range, max(|px|, |py|) >= d/√2 lies in atan2_bounded's range
    d = math.sqrt(px * px + py * py)
    return d if (d > 1e-150) & (d < 1e150) else math.nan


@nb.njit(inline="always", error_model="numpy")
def circle_polar(cp, x, y):
    """``polar_state`` of a circle (cp rows: kind, cx, cy, rotation, a, b, n)."""
    px = x - cp[1]
    py = y - cp[2]
    d = _range(px, py)
    g = atan2_bounded(py, px)  # discarded with d where d is out of range
    r = cp[4]
    return d, g, d - r, 0.0, 0.0


@nb.njit(inline="always", error_model="numpy")
def ellipse_polar(cp, x, y):
    """``polar_state`` of an ellipse (``curve_polar``'s ellipse branch)."""
    px = x - cp[1]
    py = y - cp[2]
    d = _range(px, py)
    g = atan2_bounded(py, px)  # discarded with d where d is out of range
    th = g - cp[3]
    a = cp[4]
    b = cp[5]
    s, c = sincos(th)
    dd = b * b * c * c + a * a * s * s
    d1 = (a * a - b * b) * 2.0 * s * c
    d2 = 2.0 * (a * a - b * b) * (c * c - s * s)
    r = a * b / math.sqrt(dd)
    r1 = -0.5 * r * d1 / dd
    r2 = r * (0.75 * d1 * d1 / (dd * dd) - 0.5 * d2 / dd)
    return d, g, d - r, r1, r2


@nb.njit(inline="always", error_model="numpy")
def _glass_round_course(k, s, sgn, g, e):
    # the course GLASS commands about a circle without its rate: λ = s·acos(−tanh(k e)·sgn)
    # = s·2·atan(exp(u)), u = k e sgn (cos 2 atan E = (1 − E²)/(1 + E²) = −tanh u), so one
    # atan_exp (a single division) replaces tanh, sech², a square root and atan2
    return g + s * (2.0 * atan_exp(k * e * sgn))


@nb.njit(inline="always", error_model="numpy")
def glass_round_direction(lp, px, py, e):
    """The course GLASS commands about a circle without its rate, as a direction (ux, uy) of
    no particular length: the centre-to-vehicle vector (px, py) turned by the approach angle
    s·λ, λ = 2·atan(e^u), u = k e sgn (the angle of :func:`_glass_round_course`). With
    E = e^(−|u|) <= 1, (1 + E²)·(cos λ, sin λ) = (∓(1 − E²), 2E) (− for u > 0, where
    λ = π − 2·atan E), so it takes one exponential and no arc tangent; the vehicle's direction
    lane measures its heading error from it with one :func:`atan2_bounded` (|(ux, uy)| =
    (1 + E²)·d lies in its range wherever d does)."""
    k = lp[0]
    s = lp[1]
    u = k * e * lp[2]
    big_e = exp_neg(-abs(u))
    c = 1.0 - big_e * big_e
    c = -c if u > 0.0 else c
    sn = s * (2.0 * big_e)
    return px * c - py * sn, py * c + px * sn


def glass_round_forms_hold(lp: Any) -> bool:
    """Whether GLASS's shorter forms about a circle without the rate give every run's command
    (packed rows ``lp``): :func:`glass_round_direction` and :func:`glass_lane`'s shortcut
    (2·atan e^u = acos(−tanh u) needs sign ±1, the turn by exactly ±λ direction ±1). The
    dataclasses build only ±1; packed rows with other values take the general lane."""
    return bool(np.all(np.abs(lp[:, 1:3]) == 1.0))


@nb.njit(inline="always", error_model="numpy")
def glass_lane(lp, d, g, e, r1, r2, chi, speed, ideal, round_curve, read_rate):
    """``glass_kernel`` on one lane (lp: k_G, s, sign). ``round_curve`` (compile-time): the
    curve is a circle, r' = r'' = 0, and the terms in a = r'/d drop out (exactly: they are
    zeros in the scalar kernel). ``read_rate`` (compile-time): False when the vehicle never
    reads the law's rate; on a circle the rate is then 0.0 and the course is taken in the
    shorter form of :func:`_glass_round_course` (the same angle to a few ulp). The course is
    returned unwrapped, in (−3π, 3π]: the vehicle lanes read it only through 2π-periodic
    functions (a wrapped difference, a sine and cosine), so wrapping it first is wasted."""
    k = lp[0]
    s = lp[1]
    sgn = lp[2]
    if round_curve and not read_rate:
        return _glass_round_course(k, s, sgn, g, e), 0.0
    if round_curve:
        a = 0.0
        at = 0.0
    else:
        a = r1 / d
        at = atan(a)
    th, big_e = tanh_exp(k * e)
    # sech² as the scalar law takes it: 1 − th² near the curve, else 1/cosh², here
    # 4E/(1 + E)² = E (1 + |th|)² (E = e^(−2|k e|)), 0 where cosh >= 1e150
    one_th = 1.0 + abs(th)
    far = big_e * one_th * one_th if big_e > 2.5e-301 else 0.0
    sech2 = 1.0 - th * th if abs(th) < 0.5 else far
    sig = -th * sgn
    onea = 1.0 + a * a
    den = math.sqrt(a * a + sech2)
    lam_d = -at + s * atan2(den, sig)
    chi_d = g + lam_d
    if not read_rate:
        return chi_d, 0.0
    if ideal:
        chi = chi_d
    sl, cl = sincos(chi - g)
    ddot = speed * cl
    gdot = speed * sl / d
    edot = ddot - r1 * gdot
    sigdot = -k * sech2 * edot * sgn
    if round_curve:
        dacos = 0.0 if den == 0.0 else -sigdot / den
        rate = gdot + s * dacos
    else:
        adot = (r2 * gdot * d - r1 * ddot) / (d * d)
        num = sigdot - sig * a * adot / onea
        dacos = 0.0 if den == 0.0 else -num / den
        rate = gdot - adot / onea + s * dacos
    return chi_d, rate


@nb.njit(inline="always", error_model="numpy")
def _ground(x, y, chi, v, wx, wy):
    # _ground_pose: the ground course and speed through the wind triangle
    sn, cs = sincos(chi)
    gx = v * cs + wx
    gy = v * sn + wy
    calm = (wx == 0.0) & (wy == 0.0)
    return x, y, (chi if calm else atan2(gy, gx)), (v if calm else math.sqrt(gx * gx + gy * gy))


@nb.njit(inline="always", error_model="numpy")
def course_loop_pose(vp, s0, s1, s2, s3):
    """``course_loop_pose`` of a batch without wind."""
    return s0, s1, s2, vp[0]


@nb.njit(inline="always", error_model="numpy")
def course_loop_pose_wind(vp, s0, s1, s2, s3):
    """``course_loop_pose`` with wind (vp rows 5, 6)."""
    return _ground(s0, s1, s2, vp[0], vp[5],
                   vp[6])


@nb.njit(inline="always", error_model="numpy")
def course_loop_lane(vp, s0, s1, s2, s3, chi_d, rate, filtered_any):
    """``course_loop_rhs`` driven by a course law (vp rows: V, k_chi, omega_max, tau,
    feedforward, w_x, w_y). ``filtered_any`` (compile-time): some run of the batch filters
    its command (τ > 0); if none does, the filter's division and selects are left out."""
    v = vp[0]
    k = vp[1]
    wmax = vp[2]
    if filtered_any:
        tau = vp[3]
        filtered = tau > 0.0
        fdot = wrap_angle_small(chi_d - s3) / tau
        ds3 = fdot if filtered else 0.0
        cmd = s3 if filtered else chi_d
        ff = fdot if filtered else rate
    else:
        ds3 = 0.0
        cmd = chi_d
        ff = rate
    raw = vp[4] * ff + k * wrap_angle_small(cmd - s2)
    w = saturate(raw, wmax)
    sn, cs = sincos(s2)
    ds0 = v * cs + vp[5]
    ds1 = v * sn + vp[6]
    return ds0, ds1, w, ds3, w, (1.0 if abs(raw) >= wmax else 0.0)


@nb.njit(inline="always", error_model="numpy")
def course_loop_heading(vp, s0, s1, s2, s3):
    """The sine and cosine of the course loop's heading χ (state 2)."""
    return sincos(s2)


@nb.njit(inline="always", error_model="numpy")
def course_loop_direction_lane(vp, s0, s1, s2, s3, sn, cs, ux, uy):
    """``course_loop_rhs`` for an unfiltered command without feed-forward given as a direction
    (ux, uy) (:func:`glass_round_direction`), with the heading's sine and cosine
    (:func:`course_loop_heading`): the heading error wrap(χ_d − χ) is the angle from the
    heading h = (cos χ, sin χ) to the command, atan2(h × u, h · u), so the sine and cosine
    the position rates need serve the command too."""
    err = atan2_bounded(cs * uy - sn * ux, cs * ux + sn * uy)
    err = err if err < math.pi else err - 2.0 * math.pi  # wrap_angle's [−π, π): −π at the cut
    raw = vp[1] * err
    wmax = vp[2]
    w = saturate(raw, wmax)
    v = vp[0]
    return v * cs + vp[5], v * sn + vp[6], w, 0.0, w, (1.0 if abs(raw) >= wmax else 0.0)


def course_loop_filters(vp: Any) -> bool:
    """Whether some run of packed rows ``vp`` filters its command (τ > 0)."""
    return bool(np.any(vp[:, 3] > 0.0))


@nb.njit(inline="always", error_model="numpy")
def kinematic_pose(vp, s0, s1, s2, s3):
    """``kinematic_pose`` of a batch without wind."""
    return s0, s1, s2, vp[0]


@nb.njit(inline="always", error_model="numpy")
def kinematic_pose_wind(vp, s0, s1, s2, s3):
    """``kinematic_pose`` with wind (vp rows 1, 2)."""
    return _ground(s0, s1, s2, vp[0], vp[1],
                   vp[2])


@nb.njit(inline="always", error_model="numpy")
def kinematic_lane(vp, s0, s1, s2, s3, chi_d, rate, filtered_any):
    """``kinematic_rhs`` driven by a course law (vp rows: V, w_x, w_y); it turns at the law's
    rate, which it always reads (``filtered_any`` is unused)."""
    v = vp[0]
    sn, cs = sincos(chi_d)
    return (v * cs + vp[1], v * sn + vp[2], rate, 0.0,
            rate, 0.0)


def kinematic_filters(vp: Any) -> bool:
    """Ideal kinematics have no command filter."""
    return False


#: lane kernels by the importable name of the scalar kernel they stand for: a law kernel maps
#: to its lane; a vehicle's rhs kernel to (the pose kernel it must come with, rhs lane, pose
#: lane, pose lane with wind, the packed rows of the wind, whether some run of packed rows
#: filters its command)
LANES: dict[str, Any] = {
    "glass_guidance.laws.glass.glass_kernel": glass_lane,
    "glass_guidance.vehicles.planar.course_loop_rhs": (
        "glass_guidance.vehicles.planar.course_loop_pose", course_loop_lane, course_loop_pose,
        course_loop_pose_wind, (5, 6), course_loop_filters),
    "glass_guidance.vehicles.planar.kinematic_rhs": (
        "glass_guidance.vehicles.planar.kinematic_pose", kinematic_lane, kinematic_pose,
        kinematic_pose_wind, (1, 2), kinematic_filters),
}
#: direction forms by the importable name of the scalar kernel: a law's (its command as a
#: direction, whether it holds for packed rows lp), a vehicle's (its heading's sine and
#: cosine, its rates from a direction); used together, for a circle, when the vehicle reads
#: neither the law's rate nor a filtered command (one exponential, one sine and cosine and
#: one arc tangent a stage, instead of two arc tangents, a wrap and the same sine and cosine)
DIRECTION_LANES: dict[str, Any] = {
    "glass_guidance.laws.glass.glass_kernel": (glass_round_direction, glass_round_forms_hold),
    "glass_guidance.vehicles.planar.course_loop_rhs": (course_loop_heading,
                                                       course_loop_direction_lane),
}
#: polar lanes by curve kind (``geometry.kernels``); Lamé curves run on the scalar path
POLAR_LANES = {_CIRCLE: circle_polar, _ELLIPSE: ellipse_polar}
