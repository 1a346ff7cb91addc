import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from glass_guidance.core.angles import saturate, wrap_angle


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
