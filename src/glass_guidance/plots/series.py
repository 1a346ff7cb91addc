"""Series transforms for plotting: unwrapped angles and the sign split of a log-scaled error.

Pure NumPy, no Matplotlib: every function maps recorded samples to the arrays a panel draws, so
the tests can check what is plotted without rendering anything.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from glass_guidance.core.angles import wrap_angles

__all__ = ["unwrapped_deg", "common_unwrap_deg", "sign_split", "log_limits", "decade_floor"]


def unwrapped_deg(angle: ArrayLike, anchor: str = "start") -> NDArray[np.float64]:
    """Unwrapped angle [deg] of an angle series [rad], shifted by a whole number of turns.

    NaN samples (an undefined course, e.g. at rest) stay NaN without cutting the unwrapping of
    the rest, so a wrap of ±180° is never drawn as a jump.

    Parameters
    ----------
    angle : array_like
        Angle samples [rad] (any branch).
    anchor : {'start', 'end'}
        The sample whose value lands in (−180°, 180°]: the first finite one (``start``) or the
        last finite one (``end``, so a settled angle reads as its principal value).

    Returns
    -------
    ndarray
        Unwrapped angle [deg], NaN where ``angle`` is NaN.
    """
    a = np.asarray(angle, dtype=float)
    out = np.full(a.shape, np.nan)
    ok = np.isfinite(a)
    if not ok.any():
        return out
    u = np.unwrap(a[ok])
    if anchor == "start":
        ref = u[0]
    elif anchor == "end":
        ref = u[-1]
    else:
        raise ValueError(f"anchor must be 'start' or 'end', got {anchor!r}")
    u = u + (float(wrap_angles(ref)) - ref)  # whole turns only: ref moves into (−π, π]
    out[ok] = np.degrees(u)
    return out


def common_unwrap_deg(chi: ArrayLike, chi_d: ArrayLike
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Course and commanded course [deg] on one common unwrapping.

    The course is unwrapped from its first sample; the command is drawn as the course plus the
    tracking error χ_d − χ, itself unwrapped (no jump when the error passes ±180°) and shifted
    by whole turns so that its last value lies in (−180°, 180°]. A vehicle locked on its
    command therefore shows two overlapping lines (never two parallel lines 360° apart), and
    the vertical gap between the lines is the tracking error.

    Parameters
    ----------
    chi, chi_d : array_like
        Course and commanded course [rad], same length.

    Returns
    -------
    chi_deg, chi_d_deg : ndarray
        The two lines [deg]; NaN where either input is NaN (the command) or ``chi`` is NaN.
    """
    c = np.asarray(chi, dtype=float)
    cd = np.asarray(chi_d, dtype=float)
    if c.shape != cd.shape:
        raise ValueError(f"chi and chi_d differ in shape: {c.shape} vs {cd.shape}")
    chi_deg = unwrapped_deg(c, "start")
    err_deg = unwrapped_deg(wrap_angles(cd - c), "end")
    return chi_deg, chi_deg + err_deg


def sign_split(x: ArrayLike, e: ArrayLike, *others: ArrayLike
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                          tuple[NDArray[np.float64], ...]]:
    """Split a signed error series into its positive and negative branches for a log |e| axis.

    Between two samples of opposite sign a zero-crossing sample (e = 0, the abscissa and every
    series in ``others`` linearly interpolated) is inserted, so each branch runs down to
    |e| = 0 at the crossing: on a log axis the line leaves through the bottom there instead of
    jumping between branches.

    Parameters
    ----------
    x : array_like
        Abscissa of the samples (e.g. time [s]).
    e : array_like
        Signed error [m] (positive outside the curve).
    *others : array_like
        Further series sampled with ``x`` (e.g. curvature), carried through the insertion.

    Returns
    -------
    x_out : ndarray
        Abscissa with the crossings inserted.
    outside, inside : ndarray
        |e| where e ≥ 0 (resp. e ≤ 0), NaN elsewhere; both are 0 at an inserted crossing.
    others_out : tuple of ndarray
        ``others`` with the crossings inserted.
    """
    xs = np.asarray(x, dtype=float)
    es = np.asarray(e, dtype=float)
    rest = [np.asarray(o, dtype=float) for o in others]
    if xs.shape != es.shape or any(o.shape != es.shape for o in rest):
        raise ValueError("sign_split: x, e and the other series must have one length")
    with np.errstate(invalid="ignore"):
        flip = np.flatnonzero(es[:-1] * es[1:] < 0.0)  # NaN products are not crossings
    cols = [xs, es, *rest]
    if flip.size:
        w = es[flip] / (es[flip] - es[flip + 1])  # fraction of the step at the crossing
        ins = [c[flip] + w * (c[flip + 1] - c[flip]) for c in cols]
        ins[1] = np.zeros(flip.size)
        cols = [np.insert(c, flip + 1, v) for c, v in zip(cols, ins, strict=True)]
    x_out, e_out, *rest_out = cols
    mag = np.abs(e_out)
    outside = np.where(e_out >= 0.0, mag, np.nan)
    inside = np.where(e_out <= 0.0, mag, np.nan)
    return x_out, outside, inside, tuple(rest_out)


def log_limits(values: ArrayLike, floor: float) -> tuple[float, float]:
    """Limits of a log axis that the finite positive ``values`` fill, never below ``floor``.

    Returns ``(lo, hi)`` with a quarter-decade margin; ``(floor, 10 floor)`` without data.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0.0)]
    if not v.size:
        return floor, 10.0 * floor
    hi = float(v.max())
    lo = max(float(v.min()), floor)
    if lo >= hi:
        lo = hi / 10.0
    pad = 10.0 ** 0.25
    return lo / pad, hi * pad


def decade_floor(top: float, tube: float | None, decades_below_tube: float = 3.0,
                 max_decades: float = 8.0) -> float:
    """Lowest |e| [m] a log error axis shows: ``decades_below_tube`` under the tube ε, and at
    most ``max_decades`` under the largest error ``top``."""
    lo = top * 10.0 ** (-max_decades) if math.isfinite(top) and top > 0 else 1e-9
    if tube is not None and tube > 0:
        lo = max(lo, min(tube, top if top > 0 else tube) * 10.0 ** (-decades_below_tube))
    return lo
