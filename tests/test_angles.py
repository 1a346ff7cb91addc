import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from glass_guidance.core.angles import saturate, wrap_angle, wrap_angles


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
