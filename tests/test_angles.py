import math

import numba as nb
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from glass_guidance.core.angles import saturate, sin_nonnegative, wrap_angle, wrap_angles


def test_wrap_seam():
    assert wrap_angle(math.pi) == pytest.approx(-math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(-math.pi)
    assert wrap_angle(math.pi - 1e-12) == pytest.approx(math.pi - 1e-12)
    assert wrap_angle(-math.pi + 1e-12) == pytest.approx(-math.pi + 1e-12)
    assert wrap_angle(-1e-300) <= 0.0


@given(st.floats(-1e6, 1e6))
def test_wrap_range_and_equivalence(a):
    w = wrap_angle(a)
    assert -math.pi <= w < math.pi
    # same direction: sin/cos agree
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)


@given(st.floats(-1e18, 1e18))
def test_wrap_range_for_huge_angles(a):
    assert -math.pi <= wrap_angle(a) < math.pi


def test_wrap_propagates_nan_and_inf():
    assert math.isnan(wrap_angle(math.nan))
    with np.errstate(invalid="ignore"):  # inf has no direction: NaN, as with the modulo
        assert math.isnan(wrap_angle(math.inf))
        assert math.isnan(wrap_angle(-math.inf))


def test_wrap_vectorized_and_saturate():
    a = np.array([3 * math.pi, -3.5 * math.pi, 0.1])
    np.testing.assert_allclose(wrap_angle(a), [-math.pi, 0.5 * math.pi, 0.1], atol=1e-12)
    np.testing.assert_array_equal(saturate(np.array([-2.0, 0.3, 9.0]), 1.0), [-1.0, 0.3, 1.0])
    assert saturate(5.0, math.inf) == 5.0


def test_wrap_angles_is_the_ufunc_in_a_compiled_loop():
    a = np.concatenate([np.linspace(-40.0, 40.0, 20001), [math.pi, -math.pi, 1e7, -3e12, 1e300],
                        [math.nan, math.inf, -math.inf, 0.0, -0.0]])
    with np.errstate(invalid="ignore"):
        want = wrap_angle(a)
        got = wrap_angles(a)
        np.testing.assert_array_equal(got, want)  # bit for bit, NaN where the ufunc gives NaN
        assert np.array_equal(np.signbit(got), np.signbit(want))
        grid = a[:20000].reshape(100, 200)[:, ::3]  # any shape and stride, kept
        np.testing.assert_array_equal(wrap_angles(grid), wrap_angle(grid))
    one = wrap_angles(3.5)
    assert isinstance(one, np.float64) and one == wrap_angle(3.5)
    assert wrap_angles([]).shape == (0,)


def _around(x: float, k: int = 3) -> list[float]:
    # x and its k float neighbours on each side
    out = [x]
    lo = hi = x
    for _ in range(k):
        lo, hi = np.nextafter(lo, -np.inf), np.nextafter(hi, np.inf)
        out += [float(lo), float(hi)]
    return out


def test_sin_nonnegative_is_the_sign_of_the_library_sine():
    # where its comparisons replace the call: the zeros of sin near 0, ±π, ±2π and the ends of
    # the compared range, to the last float, plus a dense sample and values beyond it
    pts = [-0.0, 0.0, 5e-324, -5e-324, math.nan, math.inf, -math.inf, 1e300, -1e300]
    for c in (0.0, math.pi, -math.pi, 2.0 * math.pi, -2.0 * math.pi, 3.0 * math.pi,
              -3.0 * math.pi, 0.5 * math.pi, -0.5 * math.pi):
        pts += _around(c, 4)
    pts += np.random.default_rng(3).uniform(-10.0, 10.0, 20_000).tolist()
    x = np.array(pts)
    want = np.array([math.sin(v) >= 0.0 if math.isfinite(v) else False for v in pts])
    with np.errstate(invalid="ignore"):  # the sine of ±inf is NaN, as for np.sin
        got = sin_nonnegative(x)
    assert got.dtype == np.bool_
    np.testing.assert_array_equal(got, want)
    # and inside a compiled kernel, one value at a time
    @nb.njit
    def each(a):
        out = np.empty(a.size, dtype=np.bool_)
        for i in range(a.size):
            out[i] = sin_nonnegative(a[i])
        return out

    np.testing.assert_array_equal(each(x), want)
    # sin(−0) = −0 counts as non-negative; so does sin(π) = 1.2e-16 for the float π
    assert sin_nonnegative(-0.0) and sin_nonnegative(math.pi) and not sin_nonnegative(-math.pi)


@given(st.floats(-2.0 * math.pi, 2.0 * math.pi))
def test_sin_nonnegative_on_the_compared_range(a):
    assert bool(sin_nonnegative(a)) == (math.sin(a) >= 0.0)
