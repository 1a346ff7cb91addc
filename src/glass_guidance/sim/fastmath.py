"""Call-free elementary functions for the vectorised batch integrator.

The library's ``math.sin``, ``math.atan2``, ``math.tanh`` ... are calls into the C library, and a
loop with a call in it is never vectorised by LLVM (Numba's SVML path needs Intel's llvmlite,
not the PyPI one). These kernels use only arithmetic, comparisons (which become selects),
``sqrt`` and bit reinterpretation, so a loop over runs built from them compiles to SIMD
instructions. They follow the classical fdlibm algorithms (Cody–Waite argument reduction and
the same minimax polynomials); ``tanh`` uses its Taylor series near 0 and ``exp`` elsewhere.

Accuracy against NumPy (glibc), measured in ``tests/test_fastmath.py`` over each function's
whole supported range (differences from NumPy's results, in ulp of them): ≤ 1 ulp for ``exp``,
``sin``, ``cos``, ``atan``; ≤ 2 ulp for ``atan2``; ≤ 3 ulp for ``tanh`` and ``acos`` (through
``atan2``); ≤ 4 ulp for ``atan_exp`` (atan(e^u) with one division). The polynomial kernels
may fuse multiply-adds (:data:`_FMA`), so the last bit can differ between CPUs with and
without FMA units; the bounds hold on both.

Supported ranges and special values:

* ``exp(x)``: every float; overflow to ``inf`` above 709.78, subnormal results down to
  −745.13 and 0 below; ``exp(nan) = nan``.
* ``exp_neg(x)``: ``exp`` for x <= 0.
* ``sincos(x)``: |x| ≤ :data:`TRIG_LIMIT` (1e6 rad), where the three-part reduction by π/2 is
  exact; outside it (``±inf`` included) both results are NaN (the integrator then hands the run
  to the scalar path). ``sin(±0) = ±0``.
* ``atan_exp(u)``: every float; 0 below −745.13 (where e^u is 0), π/2 at +inf (and from
  u ≈ 37 on, where atan(e^u) rounds to it), ``atan_exp(nan) = nan``.
* ``atan``, ``atan2``, ``tanh``, ``acos``: every float, with the IEEE special values (signed
  zeros, ``atan2`` of infinities, ``tanh(±inf) = ±1``); NaN in, NaN out.
* ``atan2_bounded(y, x)``: ``atan2`` where max(|x|, |y|) lies in [1e-290, 1e300]; a meaningless
  value elsewhere (for callers that check the range themselves).
* ``wrap_angle_small(a)``: :func:`glass_guidance.core.angles.wrap_angle` for |a| ≤ 1e6
  (bit-identical except within an ulp of the branch cut); NaN beyond (where that helper
  switches to the float remainder, a library call).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba import types
from numba.extending import intrinsic

__all__ = ["exp", "exp_neg", "tanh", "tanh_exp", "atan_exp", "sincos", "sin", "cos", "atan",
           "atan2", "atan2_bounded", "acos", "wrap_angle_small", "TRIG_LIMIT", "WRAP_LIMIT",
           "ATAN2_BOUNDED_MIN", "ATAN2_BOUNDED_MAX"]

#: |x| beyond which :func:`sincos` returns NaN (its reduction by π/2 is exact up to here) [rad]
TRIG_LIMIT = 1e6
#: |a| beyond which :func:`wrap_angle_small` returns NaN [rad]
WRAP_LIMIT = 1e6
#: the range of max(|x|, |y|) over which :func:`atan2_bounded` is :func:`atan2`
ATAN2_BOUNDED_MIN = 1e-290
ATAN2_BOUNDED_MAX = 1e300

#: the fast-math flags of the polynomial kernels: a multiply feeding an add may be fused (FMA,
#: one rounding instead of two; the accuracy bounds above are measured with it). Every kernel
#: here states its flags: Numba hands an unset ``fastmath`` down from the caller, so a kernel
#: without its own would compile differently by which caller compiled it first. The
#: error-free steps (the π/2 reduction's exact products and sums, ``wrap_angle_small``'s
#: bit-exact reduction) are written so that a fused multiply-add leaves them exact, or run
#: unfused (``fastmath=False``).
_FMA = {"contract"}
_MAGIC = 6755399441055744.0  # 1.5 · 2^52: x + MAGIC − MAGIC rounds |x| < 2^51 to an integer
_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI
_PI = math.pi
_PI_LO = 1.2246467991473531772e-16  # π − fl(π)
_PIO2_HI = 1.57079632679489655800e+00
_PIO2_LO = 6.12323399573676603587e-17

# exp (fdlibm e_exp.c)
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e+00
_P1 = 1.66666666666666019037e-01
_P2 = -2.77777777770155933842e-03
_P3 = 6.61375632143793436117e-05
_P4 = -1.65339022054652515390e-06
_P5 = 4.13813679705723846039e-08
_EXP_MAX = 709.782712893383973096
_EXP_MIN = -745.13321910194110842

# sin/cos kernels and π/2 reduction (fdlibm k_sin.c, k_cos.c, e_rem_pio2.c)
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11
_INVPIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e+00  # first 33 bits of π/2
_PIO2_2 = 6.07710050630396597660e-11  # next 33 bits
_PIO2_3 = 2.02226624871116645580e-21  # next 33 bits
_PIO2_3T = 8.47842766036889956997e-32

# atan (fdlibm s_atan.c)
_AT0 = 3.33333333333329318027e-01
_AT1 = -1.99999999998764832476e-01
_AT2 = 1.42857142725034663711e-01
_AT3 = -1.11111104054623557880e-01
_AT4 = 9.09088713343650656196e-02
_AT5 = -7.69187620504482999495e-02
_AT6 = 6.66107313738753120669e-02
_AT7 = -5.83357013379057348645e-02
_AT8 = 4.97687799461593236017e-02
_AT9 = -3.65315727442169155270e-02
_AT10 = 1.62858201153657823623e-02
_ATAN_HI0 = 4.63647609000806093515e-01  # atan(0.5)
_ATAN_HI1 = 7.85398163397448278999e-01  # atan(1)
_ATAN_HI2 = 9.82793723247329054082e-01  # atan(1.5)
_ATAN_HI3 = 1.57079632679489655800e+00  # atan(inf)
_ATAN_LO0 = 2.26987774529616870924e-17
_ATAN_LO1 = 3.06161699786838301793e-17
_ATAN_LO2 = 1.39033110312309984516e-17
_ATAN_LO3 = 6.12323399573676603587e-17

# tanh x = x + x·z·(T1 + z·(T2 + ...)), z = x², for |x| < _TANH_SERIES (Taylor coefficients
# 2^2n (2^2n − 1) B_2n / (2n)!; the next term is below 2^-60 of x there)
_TANH_SERIES = 0.4
_T1 = -0.3333333333333333
_T2 = 0.13333333333333333
_T3 = -0.05396825396825397
_T4 = 0.021869488536155203
_T5 = -0.008863235529902197
_T6 = 0.003592128036572481
_T7 = -0.0014558343870513183
_T8 = 0.000590027440945586
_T9 = -0.00023912911424355248
_T10 = 9.691537956929451e-05
_T11 = -3.927832388331683e-05
_T12 = 1.5918905069328964e-05
_T13 = -6.451689215655431e-06
_T14 = 2.6147711512907546e-06
_T15 = -1.0597268320104654e-06
_T16 = 4.294911078273806e-07


@intrinsic
def _int_as_float(typingctx, bits):  # pragma: no cover - compiled
    """The float64 whose IEEE bit pattern is the int64 ``bits``."""
    if not isinstance(bits, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        from llvmlite import ir

        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@intrinsic
def _float_as_int(typingctx, value):  # pragma: no cover - compiled
    """The int64 holding the IEEE bit pattern of the float64 ``value``."""
    if not isinstance(value, types.Float):
        return None

    def codegen(context, builder, signature, args):
        from llvmlite import ir

        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@nb.njit(forceinline=True, error_model="numpy", fastmath=False)
def _pow2(kf):
    # 2^k for an integral float kf = k in [-1022, 1023], from its exponent bits, without a
    # float-to-integer conversion (AVX2 has no packed one): kf + MAGIC holds k in the low bits
    # of its significand (those of MAGIC are zero), and the shift by 52 keeps just the low 12
    # bits of k + 1023, the biased exponent
    return _int_as_float((_float_as_int(kf + _MAGIC) + 1023) << 52)


@nb.njit(forceinline=True, error_model="numpy", fastmath=False)
def _scale2_low(y, kf):
    # y·2^k for y in (0, 4) and an integral float kf <= 968 where y·2^(k + 54) is normal (y >= 1
    # from k = −1076 on, y >= 1/2 from −1075): the product is then exact and the one rounding
    # is that of the final scaling by 2^−54 (a subnormal result is rounded once), with one
    # exponent built instead of two (atan_exp's numerator e^r·(2 − c) lies in [1.1, 3.4])
    return y * _pow2(kf + 54.0) * 2.0**-54


@nb.njit(forceinline=True, error_model="numpy", fastmath=False)
def _scale2(y, kf):
    # y·2^k for an integral float kf in [-1075, 1025], in two normal factors 2^k1·2^(k − k1)
    # (k1 = round(k/2)), so a subnormal result is rounded once
    k1 = (kf * 0.5 + _MAGIC) - _MAGIC
    return y * _pow2(k1) * _pow2(kf - k1)


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def _exp_kernel(xc):
    # fdlibm's reduction xc = k ln 2 + r (|r| <= ln 2 / 2) and rational kernel: (k as a float,
    # e^r in [0.70, 1.42])
    kf = (xc * _INV_LN2 + _MAGIC) - _MAGIC
    hi = xc - kf * _LN2_HI
    lo = kf * _LN2_LO
    r = hi - lo
    t = r * r
    c = r - t * (_P1 + t * (_P2 + t * (_P3 + t * (_P4 + t * _P5))))
    return kf, 1.0 - ((lo - (r * c) / (2.0 - c)) - hi)


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def exp(x):
    """e^x (fdlibm's reduction x = k ln 2 + r and rational kernel; ≤ 1 ulp)."""
    kf, y = _exp_kernel(min(max(x, -746.0), 710.0))
    out = _scale2(y, kf)
    out = math.inf if x > _EXP_MAX else out
    out = 0.0 if x < _EXP_MIN else out
    return out if x == x else x


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def exp_neg(x):
    """e^x for x <= 0: :func:`exp` to the bit (0 below −745.13, NaN for NaN) with one
    exponent built instead of two and no overflow check; for x > 0 it is outside its range."""
    kf, y = _exp_kernel(max(x, -746.0))
    out = _scale2_low(y, kf)  # y·2^(k + 54) is normal from k = −1075 on, where x >= −745.13
    out = 0.0 if x < _EXP_MIN else out
    return out if x == x else x


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def atan_exp(u):
    """atan(e^u) (≤ 4 ulp; 0 below −745.13, π/2 for large u), with one division: exp's
    rational kernel e^r = N/D is handed to the arc tangent as the ratio (2^k N)/D instead of
    being divided out first, for −|u| (a ratio <= 1), and atan(e^|u|) = π/2 − atan(e^−|u|).
    ``2·atan_exp(u) = acos(−tanh u)``, GLASS's approach angle."""
    uc = max(-abs(u), -746.0)  # e^uc <= 1
    kf = (uc * _INV_LN2 + _MAGIC) - _MAGIC
    hi = uc - kf * _LN2_HI
    lo = kf * _LN2_LO
    r = hi - lo
    t = r * r
    c = r - t * (_P1 + t * (_P2 + t * (_P3 + t * (_P4 + t * _P5))))
    den = 2.0 - c
    num = (1.0 - (lo - hi)) * den + r * c  # e^r = 1 + r + r c/(2 − c) = num/den
    a = _atan_ratio(_scale2_low(num, kf), den, False)  # k <= 0
    a = (_PIO2_HI - (a - _PIO2_LO)) if u > 0.0 else a
    return a if u == u else u


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def _tanh_series(x):
    z = x * x
    p = _T12 + z * (_T13 + z * (_T14 + z * (_T15 + z * _T16)))
    p = _T6 + z * (_T7 + z * (_T8 + z * (_T9 + z * (_T10 + z * (_T11 + z * p)))))
    p = _T1 + z * (_T2 + z * (_T3 + z * (_T4 + z * (_T5 + z * p))))
    return x + x * z * p


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def tanh_exp(x):
    """``(tanh x, exp(−2|x|))``: the hyperbolic tangent (≤ 3 ulp) and the exponential it is
    built from (callers derive sech² x = 4E/(1 + E)² from it without cancellation)."""
    ax = abs(x)
    big_e = exp(-2.0 * ax)
    far = (1.0 - big_e) / (1.0 + big_e)
    t = math.copysign(_tanh_series(x) if ax < _TANH_SERIES else far, x)  # tanh(-0) = -0
    return (t if x == x else x), big_e


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def tanh(x):
    """Hyperbolic tangent (≤ 3 ulp; ``tanh(±inf) = ±1``)."""
    t, _ = tanh_exp(x)
    return t


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def _ksin(x, y):
    # sin(x + y) on |x| <= π/4, y the tail of x (fdlibm __kernel_sin with iy = 1)
    z = x * x
    v = z * x
    r = _S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))
    return x - ((z * (0.5 * y - v * r) - y) - v * _S1)


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def _kcos(x, y):
    # cos(x + y) on |x| <= π/4 (fdlibm __kernel_cos)
    z = x * x
    w = z * z
    r = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def sincos(x):
    """``(sin x, cos x)`` with one reduction by π/2 (≤ 1 ulp; NaN for |x| > :data:`TRIG_LIMIT`)."""
    ok = abs(x) <= TRIG_LIMIT
    xc = x if ok else 0.0
    fn = (xc * _INVPIO2 + _MAGIC) - _MAGIC
    # x − fn·π/2 with π/2 = P1 + P2 + P3 + P3T (33-bit parts: the products are exact for
    # |fn| < 2^20) by two error-free sums, to ~150 bits before the final rounding
    t1 = xc - fn * _PIO2_1  # exact (Sterbenz)
    a2 = fn * _PIO2_2
    s = t1 - a2
    bb = s - t1
    err = (t1 - (s - bb)) - (a2 + bb)
    tail = (err - fn * _PIO2_3) - fn * _PIO2_3T
    y0 = s + tail
    bb = y0 - s
    y1 = (s - (y0 - bb)) + (tail - bb)
    fq = fn - 4.0 * np.floor(fn * 0.25)  # the quadrant 0..3, as a float (no switch)
    sv = _ksin(y0, y1)
    cv = _kcos(y0, y1)
    odd = (fq == 1.0) | (fq == 3.0)
    sn = cv if odd else sv
    cs = sv if odd else cv
    sn = -sn if fq >= 2.0 else sn
    cs = -cs if (fq == 1.0) | (fq == 2.0) else cs
    sn = sn if ok else math.nan
    cs = cs if ok else math.nan
    return (x if x == 0.0 else sn), cs  # sin(±0) = ±0


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def sin(x):
    """Sine (≤ 1 ulp; NaN for |x| > :data:`TRIG_LIMIT`)."""
    s, _ = sincos(x)
    return s


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def cos(x):
    """Cosine (≤ 1 ulp; NaN for |x| > :data:`TRIG_LIMIT`)."""
    _, c = sincos(x)
    return c


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def _atan_ratio(p, q, wide):
    # atan(p/q) for 0 <= p, 0 < q (q = inf allowed), with one division; the intervals of
    # t = p/q are chosen by comparisons of p and q (a choice off by an ulp at a boundary is
    # harmless: each reduction is accurate beyond its interval) and the reduced argument is
    # formed from p and q directly. ``wide`` (compile-time) True: fdlibm's five intervals;
    # False: the caller guarantees p <= q, and two intervals do: t < 7/16 unreduced, else
    # atan t = π/4 + atan((t − 1)/(t + 1)), whose argument lies in [−0.392, 0], inside the
    # polynomial's interval |x| < 7/16 (four selects instead of twelve)
    if wide:
        i3 = p >= 2.4375 * q
        i2 = p >= 1.1875 * q
        i1 = p >= 0.6875 * q
        i0 = p >= 0.4375 * q
        num = -q if i3 else (p - 1.5 * q if i2 else (p - q if i1 else (2.0 * p - q if i0
                                                                         else p)))
        den = p if i3 else (q + 1.5 * p if i2 else (p + q if i1 else (2.0 * q + p if i0
                                                                        else q)))
        hi = _ATAN_HI3 if i3 else (_ATAN_HI2 if i2 else (_ATAN_HI1 if i1 else (
            _ATAN_HI0 if i0 else 0.0)))
        lo = _ATAN_LO3 if i3 else (_ATAN_LO2 if i2 else (_ATAN_LO1 if i1 else (
            _ATAN_LO0 if i0 else 0.0)))
    else:
        i1 = p >= 0.4375 * q
        num = p - q if i1 else p
        den = p + q if i1 else q
        hi = _ATAN_HI1 if i1 else 0.0
        lo = _ATAN_LO1 if i1 else 0.0
    xr = num / den
    z = xr * xr
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    return hi - ((xr * (s1 + s2) - lo) - xr)


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def _atan_abs(ax):
    # atan(|x|) for ax >= 0 (ax = inf gives π/2 through −1/ax = −0)
    return _atan_ratio(ax, 1.0, True)


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def atan(x):
    """Arc tangent (≤ 1 ulp), in (−π/2, π/2); ``atan(±inf) = ±π/2``."""
    a = math.copysign(_atan_abs(abs(x)), x)
    return a if x == x else x


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def atan2_bounded(y, x):
    """:func:`atan2` for points whose larger coordinate magnitude lies in
    [:data:`ATAN2_BOUNDED_MIN`, :data:`ATAN2_BOUNDED_MAX`] (≤ 2 ulp, the same result there),
    without its scaling and special-value selects; outside that range (zero, infinities and
    NaN included) the result is a finite angle or NaN of no meaning, for callers that discard
    it (the polar lanes, whose range check rejects such points)."""
    ax = abs(x)
    ay = abs(y)
    swap = ay > ax
    num = ax if swap else ay
    den = ay if swap else ax
    a = _atan_ratio(num, den, False)  # num <= den
    a = (_PIO2_HI - (a - _PIO2_LO)) if swap else a
    a = (_PI - (a - _PI_LO)) if math.copysign(1.0, x) < 0.0 else a
    return math.copysign(a, y)


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def atan2(y, x):
    """Angle of (x, y) in [−π, π] (≤ 2 ulp), with IEEE signed zeros and infinities."""
    big = max(abs(x), abs(y))
    both_inf = (abs(x) == math.inf) & (abs(y) == math.inf)
    # exact power-of-two scaling of both coordinates keeps 2·den finite and the reductions out
    # of the subnormals; both infinite (or both zero) reduce to the unit signs (or ±0 over ±1)
    scale = 2.0**-600 if big > ATAN2_BOUNDED_MAX else (
        2.0**600 if big < ATAN2_BOUNDED_MIN else 1.0)
    xs = math.copysign(1.0, x) if (both_inf | (big == 0.0)) else x * scale
    ys = math.copysign(1.0, y) if both_inf else y * scale
    a = atan2_bounded(ys, xs)
    return a if ((x == x) & (y == y)) else x + y


@nb.njit(forceinline=True, error_model="numpy", fastmath=_FMA)
def acos(x):
    """Arc cosine through :func:`atan2` (NaN outside [−1, 1])."""
    s = math.sqrt((1.0 - x) * (1.0 + x))
    return atan2(s, x)


@nb.njit(forceinline=True, error_model="numpy", fastmath=False)
def wrap_angle_small(angle):
    """:func:`~glass_guidance.core.angles.wrap_angle` for |angle| ≤ :data:`WRAP_LIMIT`,
    branch-free and without its division (a multiplication by 1/2π), NaN beyond. The result
    is the same to the bit except where (angle + π)/2π is within an ulp of an integer (angle
    at the branch cut ±π mod 2π): then both lie in [−π, π) and differ by at most 1 ulp of 2π."""
    w = angle - _TWO_PI * np.floor((angle + math.pi) * _INV_TWO_PI)  # a float floor
    w = w - _TWO_PI if w >= math.pi else (w + _TWO_PI if w < -math.pi else w)
    return w if abs(angle) <= WRAP_LIMIT else math.nan


@nb.njit(forceinline=True, error_model="numpy", fastmath=False)
def saturate_small(value, limit):
    """:func:`~glass_guidance.core.angles.saturate` as selects (the same result)."""
    return limit if value > limit else (-limit if value < -limit else value)
