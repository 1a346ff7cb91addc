"""The vector path's call-free elementary functions, tested as a maths library would be.

Each function is compiled into a loop over an array (as the vector integrator uses it) and
compared with NumPy (glibc) over its whole supported range, sampled uniformly and
log-uniformly in magnitude; the error is in ulp of the reference. Special values (signed
zeros, infinities, NaN, the range limits) are checked one by one.
"""

from __future__ import annotations

import math
import re

import numba as nb
import numpy as np
import pytest

from glass_guidance.core.angles import wrap_angle
from glass_guidance.sim import fastmath as fm

_RNG = np.random.default_rng(20261215)
_N = 400_000


def _loop1(f):
    @nb.njit(error_model="numpy")
    def run(x, out):
        for i in range(x.size):
            out[i] = f(x[i])

    def call(x):
        x = np.asarray(x, dtype=float)
        out = np.empty_like(x)
        run(x, out)
        return out

    call.run = run
    return call


def _loop2(f):
    @nb.njit(error_model="numpy")
    def run(y, x, out):
        for i in range(x.size):
            out[i] = f(y[i], x[i])

    def call(y, x):
        y, x = np.broadcast_arrays(np.asarray(y, float), np.asarray(x, float))
        y, x = np.ascontiguousarray(y), np.ascontiguousarray(x)
        out = np.empty_like(x)
        run(y, x, out)
        return out

    call.run = run
    return call


EXP_NEG = _loop1(fm.exp_neg)
FUNCS = {name: _loop1(getattr(fm, name)) for name in ("exp", "tanh", "sin", "cos", "atan",
                                                        "acos", "wrap_angle_small",
                                                        "atan_exp")}
ATAN2 = _loop2(fm.atan2)
ATAN2_BOUNDED = _loop2(fm.atan2_bounded)


def _ulp(got, ref):
    ref = np.asarray(ref, dtype=float)
    spacing = np.spacing(np.abs(ref))
    spacing = np.where(spacing == 0.0, np.spacing(0.0), spacing)
    return np.abs(got - ref) / spacing


def _uniform(lo, hi):
    return _RNG.uniform(lo, hi, _N)


def _log_magnitude(emin, emax):
    return _RNG.choice([-1.0, 1.0], _N) * 10.0 ** _RNG.uniform(emin, emax, _N)


# (function, NumPy reference, samples covering the supported range, bound in ulp)
CASES = [
    ("exp", np.exp, [_uniform(-745.1, 709.78), _uniform(-1.0, 1.0),
                     _uniform(-745.1, -708.0)], 1.0),
    ("tanh", np.tanh, [_uniform(-1.0, 1.0), _uniform(-25.0, 25.0),
                       _log_magnitude(-320, 3)], 3.0),
    ("sin", np.sin, [_uniform(-10.0, 10.0), _uniform(-fm.TRIG_LIMIT, fm.TRIG_LIMIT),
                     _log_magnitude(-320, 6)], 1.0),
    ("cos", np.cos, [_uniform(-10.0, 10.0), _uniform(-fm.TRIG_LIMIT, fm.TRIG_LIMIT),
                     _log_magnitude(-320, 6)], 1.0),
    ("atan", np.arctan, [_uniform(-3.0, 3.0), _log_magnitude(-320, 308)], 1.0),
    # atan(e^u) against NumPy's composition (itself rounded twice), over every u where e^u is
    # not 0 (subnormal results included) and into the range where it rounds to π/2
    ("atan_exp", lambda x: np.arctan(np.exp(x)), [_uniform(-745.1, 50.0), _uniform(-5.0, 5.0),
                                                  _uniform(-745.1, -700.0),
                                                  _log_magnitude(-320, 1)], 4.0),
    ("acos", np.arccos, [_uniform(-1.0, 1.0), 1.0 - 10.0 ** _RNG.uniform(-16, 0, _N),
                         -1.0 + 10.0 ** _RNG.uniform(-16, 0, _N)], 3.0),
]


@pytest.mark.parametrize("name, ref, samples, bound", CASES, ids=[c[0] for c in CASES])
def test_max_error_over_the_supported_range(name, ref, samples, bound):
    worst = max(float(np.max(_ulp(FUNCS[name](x), ref(x)))) for x in samples)
    assert worst <= bound, f"{name}: {worst} ulp"


def test_atan2_max_error_over_all_quadrants_and_magnitudes():
    pairs = [(_log_magnitude(-300, 300), _log_magnitude(-300, 300)),
             (_uniform(-1.0, 1.0), _uniform(-1.0, 1.0)),
             (_uniform(-1e-3, 1e-3), _uniform(-1.0, 1.0)),
             (_uniform(-1.0, 1.0), _uniform(-1e-3, 1e-3))]
    worst = max(float(np.max(_ulp(ATAN2(y, x), np.arctan2(y, x)))) for y, x in pairs)
    assert worst <= 2.0


def test_atan2_bounded_is_atan2_over_its_range():
    # points whose larger coordinate lies in the bounded range, every quadrant, any ratio
    big = 10.0 ** _RNG.uniform(math.log10(fm.ATAN2_BOUNDED_MIN), math.log10(fm.ATAN2_BOUNDED_MAX),
                               _N)
    small = big * 10.0 ** _RNG.uniform(-330.0, 0.0, _N)  # down to 0 (underflow)
    sign = _RNG.choice([-1.0, 1.0], (2, _N))
    swap = _RNG.random(_N) < 0.5
    y = sign[0] * np.where(swap, big, small)
    x = sign[1] * np.where(swap, small, big)
    y = np.concatenate([y, _uniform(-1.0, 1.0), [1e300, -1e-290, 0.0, -0.0]])
    x = np.concatenate([x, _uniform(-1.0, 1.0), [-1e300, 1e-290, -1e-290, 1e-290]])
    got = ATAN2_BOUNDED(y, x)
    assert np.array_equal(got, ATAN2(y, x))
    assert np.max(_ulp(got, np.arctan2(y, x))) <= 2.0


def test_exp_neg_is_exp_for_non_positive_arguments():
    x = np.concatenate([_uniform(-745.2, 0.0), _uniform(-1.0, 0.0), _uniform(-745.2, -707.0),
                        -(10.0 ** _RNG.uniform(-320, 0, _N)), [0.0, -0.0, -745.13, -746.0,
                                                               -math.inf, math.nan]])
    got = EXP_NEG(x)
    assert np.array_equal(got, FUNCS["exp"](x), equal_nan=True)
    assert np.max(_ulp(got[:-1], np.exp(x[:-1]))) <= 1.0


def test_every_kernel_states_its_fast_math_flags():
    # Numba hands an unset fastmath down from the caller: a kernel without its own would
    # compile with or without fused multiply-adds by which caller compiled it first
    kernels = [v for v in vars(fm).values() if isinstance(v, nb.core.registry.CPUDispatcher)]
    assert len(kernels) >= 15
    for k in kernels:
        assert "fastmath" in k.targetoptions, k.py_func.__name__
    assert not fm.wrap_angle_small.targetoptions["fastmath"]  # bit-exact: never fused


def test_the_reduction_near_multiples_of_half_pi():
    # the hard cases of the reduction: x within a few ulp of k·π/2, up to the range limit
    k = np.unique(np.round(10.0 ** _RNG.uniform(0, 5.8, 20_000)))
    x = (k * (math.pi / 2)) + np.spacing(k * (math.pi / 2)) * _RNG.integers(-4, 5, k.size)
    x = x[np.abs(x) <= fm.TRIG_LIMIT]
    assert np.max(_ulp(FUNCS["sin"](x), np.sin(x))) <= 1.0
    assert np.max(_ulp(FUNCS["cos"](x), np.cos(x))) <= 1.0


def _same(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return bool(np.all((a == b) & (np.signbit(a) == np.signbit(b)) | (np.isnan(a) & np.isnan(b))))


def test_special_values():
    inf, nan = math.inf, math.nan
    specials = np.array([0.0, -0.0, inf, -inf, nan])
    assert _same(FUNCS["exp"](specials), [1.0, 1.0, inf, 0.0, nan])
    edges = np.array([709.78, 709.79, -745.13, -745.14])
    with np.errstate(over="ignore"):
        assert _same(FUNCS["exp"](edges), np.exp(edges))
    assert _same(FUNCS["tanh"](specials), [0.0, -0.0, 1.0, -1.0, nan])
    assert _same(FUNCS["atan"](specials), [0.0, -0.0, math.pi / 2, -math.pi / 2, nan])
    assert _same(FUNCS["atan_exp"](specials), [math.pi / 4, math.pi / 4, math.pi / 2, 0.0, nan])
    assert _same(FUNCS["atan_exp"]([-746.0, 40.0, 1e300]), [0.0, math.pi / 2, math.pi / 2])
    assert _same(FUNCS["sin"]([0.0, -0.0, nan]), [0.0, -0.0, nan])
    assert _same(FUNCS["cos"]([0.0, -0.0, nan]), [1.0, 1.0, nan])
    assert _same(FUNCS["acos"]([1.0, -1.0, 1.5, nan]), [0.0, math.pi, nan, nan])
    ys = np.array([0.0, -0.0, 0.0, -0.0, 1.0, -1.0, inf, inf, -inf, 1.0, nan, 1.0, inf, 0.0])
    xs = np.array([0.0, 0.0, -0.0, -0.0, inf, -inf, inf, -inf, 2.0, nan, 1.0, 0.0, 3.0, -2.0])
    assert _same(ATAN2(ys, xs), np.arctan2(ys, xs))


def test_outside_the_trig_range_is_nan():
    # beyond TRIG_LIMIT the reduction is not exact: NaN (the vector integrator then hands the
    # run to the scalar path), never a wrong number
    x = np.array([fm.TRIG_LIMIT * 1.0000001, -2e6, 1e300, math.inf, -math.inf])
    assert np.all(np.isnan(FUNCS["sin"](x))) and np.all(np.isnan(FUNCS["cos"](x)))
    edge = np.array([fm.TRIG_LIMIT, -fm.TRIG_LIMIT])
    assert np.max(_ulp(FUNCS["sin"](edge), np.sin(edge))) <= 1.0


def test_wrap_angle_small_is_wrap_angle_and_nan_beyond():
    a = np.concatenate([_uniform(-fm.WRAP_LIMIT, fm.WRAP_LIMIT), _uniform(-10.0, 10.0),
                        [0.0, -0.0]])
    assert np.array_equal(FUNCS["wrap_angle_small"](a), wrap_angle(a))  # to the bit
    # at the branch cut (odd multiples of π) both lie in [−π, π) and name the same angle
    cut = np.arange(-51, 52, 2) * math.pi
    got = FUNCS["wrap_angle_small"](cut)
    assert np.all((got >= -math.pi) & (got < math.pi))
    assert np.all(np.abs(np.remainder(got - wrap_angle(cut) + math.pi, 2 * math.pi) - math.pi)
                  <= 1e-13)
    beyond = FUNCS["wrap_angle_small"](np.array([1.0000001e6, -5e7, math.inf, math.nan]))
    assert np.all(np.isnan(beyond))


def test_the_functions_are_call_free_so_a_loop_of_them_vectorises():
    @nb.njit(error_model="numpy")
    def loop(x, out):
        for i in range(x.size):
            s, c = fm.sincos(x[i])
            t, e = fm.tanh_exp(x[i])
            out[i] = s + c + t + e + fm.atan2(s, c) + fm.atan(x[i]) + fm.atan_exp(x[i])

    x = np.linspace(-3.0, 3.0, 64)
    out = np.empty_like(x)
    loop(x, out)
    asm = loop.inspect_asm(loop.signatures[0])
    assert re.search(r"\bv\w+pd\s[^\n]*%[yz]mm", asm), "no packed double instructions"
    for name in ("sin", "cos", "atan2", "atan", "tanh", "exp"):
        assert not re.search(rf"call\w*\s+\S*\b{name}\b", asm), f"calls {name}"
    expected = (np.sin(x) + np.cos(x) + np.tanh(x) + np.exp(-2 * np.abs(x))
                + np.arctan2(np.sin(x), np.cos(x)) + np.arctan(x) + np.arctan(np.exp(x)))
    assert np.allclose(out, expected, rtol=1e-14, atol=1e-14)


def test_twice_atan_exp_is_glass_approach_angle():
    # the identity the circle lane uses: 2·atan(e^u) = acos(−tanh u), here in the scalar law's
    # well-conditioned form atan2(sech u, −tanh u) (tanh rounds to ±1 long before it ends)
    u = np.concatenate([_uniform(-30.0, 30.0), _uniform(-1.0, 1.0)])
    ref = np.arctan2(1.0 / np.cosh(u), -np.tanh(u))
    assert np.max(_ulp(2.0 * FUNCS["atan_exp"](u), ref)) <= 8.0
