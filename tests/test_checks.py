"""``check_numbers`` / ``check_number``: every entry checked, at the bounds exactly, with NaN
and infinities admitted only when asked (the quick path for finite in-range arrays and the
full check must agree)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from glass_guidance.core.checks import check_number, check_numbers


@pytest.mark.parametrize("bounds, value, ok", [
    ({"gt": 0.0}, 0.0, False), ({"gt": 0.0}, 1e-300, True),
    ({"ge": 0.0}, 0.0, True), ({"ge": 0.0}, -1e-300, False),
    ({"lt": 1.0}, 1.0, False), ({"le": 1.0}, 1.0, True), ({"le": 1.0}, 1.0 + 2e-16, False),
    ({"gt": -1.0, "lt": 1.0}, -1.0, False), ({"gt": -1.0, "lt": 1.0}, 0.5, True),
])
def test_bounds_exactly(bounds, value, ok):
    for v in (value, [value], np.full((2, 3), value)):
        if ok:
            assert np.all(check_numbers("x", v, **bounds) == np.asarray(v, dtype=float))
        else:
            with pytest.raises(ValueError, match=r"^x must be numbers"):
                check_numbers("x", v, **bounds)


def test_one_bad_entry_among_many_is_found_and_named():
    a = np.linspace(1.0, 2.0, 10_000)
    a[7321] = -3.0
    with pytest.raises(ValueError, match=r"got -3\.0 \(in an array of shape \(10000,\)\)"):
        check_numbers("speed", a, gt=0.0)
    a[7321] = math.nan
    with pytest.raises(ValueError, match=r"^speed must be finite numbers, got nan"):
        check_numbers("speed", a, gt=0.0)
    out = check_numbers("speed", a, gt=0.0, allow_nan=True)  # NaN admitted skips the bounds
    assert np.isnan(out[7321]) and out.dtype == float


def test_infinities_only_when_admitted():
    with pytest.raises(ValueError, match="finite"):
        check_numbers("t", [1.0, math.inf])
    assert check_numbers("t", [1.0, math.inf], allow_inf=True)[1] == math.inf
    with pytest.raises(ValueError, match="finite"):  # -inf is never admitted
        check_numbers("t", [1.0, -math.inf], allow_inf=True)
    assert check_number("t", math.inf, allow_inf=True) == math.inf


def test_kinds_and_empty():
    assert check_numbers("n", np.arange(3), ge=0.0).dtype == float  # ints become floats
    assert check_numbers("n", np.array([], dtype=float), gt=0.0).shape == (0,)
    for bad in ("1.0", None, [True, False], [1.0, "a"]):
        with pytest.raises(TypeError, match="^n must be numbers"):
            check_numbers("n", bad)
