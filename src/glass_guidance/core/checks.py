"""Argument checks of the Python API: one-line errors naming the argument.

The scenario schema checks a file's fields; these helpers give a function's arguments the same
treatment. A value of the wrong kind (a string, a boolean, ``None`` where a number is needed) is
a ``TypeError``; a number out of range (NaN, ±inf unless admitted, outside the bounds) is a
``ValueError``. Either message starts with the argument's name.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.plugin import Param

__all__ = ["check_number", "check_numbers", "check_bool"]


def check_number(name: str, value: Any, *, gt: float | None = None, ge: float | None = None,
                 lt: float | None = None, le: float | None = None,
                 allow_inf: bool = False) -> float:
    """``value`` as a float, checked like a declared parameter (see :class:`Param`).

    Raises
    ------
    TypeError
        ``value`` is not a real number (strings, booleans and ``None`` included).
    ValueError
        NaN, infinite (``+inf`` admitted with ``allow_inf``) or outside the bounds.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    return float(Param(gt=gt, ge=ge, lt=lt, le=le, allow_inf=allow_inf).check(name, value))


def check_numbers(name: str, value: Any, *, gt: float | None = None, ge: float | None = None,
                  lt: float | None = None, le: float | None = None, allow_nan: bool = False,
                  allow_inf: bool = False) -> NDArray[np.float64]:
    """``value`` (a number or an array of numbers) as a float array, every entry checked.

    NaN entries are admitted with ``allow_nan`` (they skip the bounds), ``+inf`` with
    ``allow_inf``. The message quotes the first offending entry, so it stays one line for
    large arrays.

    Raises
    ------
    TypeError
        Not numbers (strings, booleans, objects, ``None``).
    ValueError
        An entry is NaN, infinite or outside the bounds.
    """
    if value is None or isinstance(value, str | bytes):
        raise TypeError(f"{name} must be numbers, got {value!r}")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):  # ragged nested lists
        raise TypeError(f"{name} must be numbers (a number or an array), got {value!r}") from None
    if arr.dtype.kind == "O" and all(isinstance(v, numbers.Real) and not isinstance(v, bool)
                                     for v in arr.flat):
        arr = arr.astype(float)  # e.g. Fractions, Decimals
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be numbers, got {_short(value)}")
    arr = arr.astype(float)
    if arr.size and _finite_within(arr, gt, ge, lt, le):
        return arr  # the usual case, in four NumPy calls (the full check below takes ~15)
    info = Param(gt=gt, ge=ge, lt=lt, le=le)
    with np.errstate(invalid="ignore"):
        nan = np.isnan(arr)
        inf = np.isinf(arr) & ~(allow_inf & (arr > 0))
        bad = inf | (nan & (not allow_nan))
        out = np.zeros(arr.shape, dtype=bool)
        if gt is not None:
            out |= ~(arr > gt)
        if ge is not None:
            out |= ~(arr >= ge)
        if lt is not None:
            out |= ~(arr < lt)
        if le is not None:
            out |= ~(arr <= le)
        out &= ~nan  # NaN (admitted or already reported) skips the bounds
    if np.any(bad):
        first = arr[bad].flat[0]
        what = "finite numbers" + (" or NaN" if allow_nan else "")
        raise ValueError(f"{name} must be {what}, got {_entry(first, arr)}")
    if np.any(out):
        first = arr[out].flat[0]
        raise ValueError(f"{name} must be numbers {info.describe_range()}, got "
                         f"{_entry(first, arr)}")
    return arr


def _finite_within(arr: NDArray[np.float64], gt: float | None, ge: float | None,
                   lt: float | None, le: float | None) -> bool:
    """True when every entry of the non-empty ``arr`` is finite and within the bounds (then
    :func:`check_numbers` accepts it whatever it admits besides); False says "look closer"."""
    if not np.isfinite(arr).all():
        return False
    lo = arr.min()  # float64 scalars: compared with a bound as the array itself would be
    hi = arr.max()
    return ((gt is None or lo > gt) and (ge is None or lo >= ge)
            and (lt is None or hi < lt) and (le is None or hi <= le))


def check_bool(name: str, value: Any) -> bool:
    """``value`` as a bool (``True``/``False``/NumPy booleans only, else ``TypeError``)."""
    return bool(Param().check(name, value, bool))


def _entry(v: float, arr: NDArray[np.float64]) -> str:
    return repr(float(v)) if arr.ndim == 0 else f"{float(v)!r} (in an array of shape {arr.shape})"


def _short(value: Any) -> str:
    text = repr(value).replace("\n", " ")
    return text if len(text) <= 80 else text[:77] + "..."
