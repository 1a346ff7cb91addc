"""Arcsine look-angle law of the paper's comparative study ("Jha et al. 2024").

λ_d = s·(π/2 + asin(k_D e_D)), e_D = r_d/d − 1 (the normalised error the GLASS paper uses),
χ_d = γ + λ_d, on a circle of radius r_d. With this sign convention a negative k_D converges:
ḋ = −V k_D e_D. The law is only defined while |k_D e_D| < 1; outside the orbit e_D ∈ (−1, 0), but
inside it grows without bound as d → 0, so the law becomes infeasible near the centre. The kernel
returns NaN there and the simulator reports the run as ``infeasible``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np
from numpy.typing import NDArray

from glass_guidance.analysis.closed_form import arcsine_tube_time
from glass_guidance.core.angles import wrap_angle
from glass_guidance.core.plugin import param
from glass_guidance.geometry.kernels import norm2, polar_rates
from glass_guidance.laws.base import LAWS, GuidanceLaw, circle_radius

__all__ = ["Arcsine", "arcsine_kernel", "matched_arcsine_gain", "arcsine_feasible"]


@nb.njit(cache=True, inline="always")  # inlined into each integrator stage
def arcsine_kernel(lp, cp, x, y, chi, speed, ideal):
    """Compiled arcsine course command; ``lp = [k_D, s]``; NaN where |k_D e_D| >= 1."""
    kd = lp[0]
    s = lp[1]
    rd = cp[4]
    px = x - cp[1]
    py = y - cp[2]
    d = norm2(px, py)
    g = math.atan2(py, px)
    u = kd * (rd / d - 1.0)
    if not (abs(u) < 1.0):
        return math.nan, math.nan
    root = math.sqrt(1.0 - u * u)
    lam_d = s * (0.5 * math.pi + math.asin(u))
    chi_d = g + lam_d
    if ideal:
        chi = chi_d
    ddot, gdot = polar_rates(chi, g, d, speed)
    udot = -kd * rd * ddot / (d * d)
    rate = gdot + s * udot / root
    return wrap_angle(chi_d), rate


def arcsine_feasible(k_d: float, d0: float, r_d: float) -> bool:
    """Whether the arcsine law is defined at range ``d0``: |k_D (r_d/d0 − 1)| < 1."""
    return abs(k_d * (r_d / d0 - 1.0)) < 1.0


def matched_arcsine_gain(k_glass: float, d0: float, r_d: float) -> float:
    """Arcsine gain k_D that gives the same initial look angle as GLASS (paper's mapping).

    ``k_D = sin(σ_G(0) − π/2)/e_D(0)`` with ``cos σ_G = −tanh(k_G (d0 − r_d))`` and
    ``e_D(0) = r_d/d0 − 1``. For d0 = 650 m, r_d = 200 m, k_G = 0.007 it is −1.43915.

    Parameters
    ----------
    k_glass : float
        GLASS gain k_G [1/m].
    d0, r_d : float
        Initial range and circle radius [m]; d0 ≠ r_d.
    """
    if d0 == r_d:
        raise ValueError("d0 must differ from r_d to match gains")
    sigma_g = math.acos(-math.tanh(k_glass * (d0 - r_d)))
    return math.sin(sigma_g - 0.5 * math.pi) / (r_d / d0 - 1.0)


@LAWS.register
@dataclass(frozen=True)
class Arcsine(GuidanceLaw):
    """Arcsine look-angle law on a circle (comparative-study baseline).

    Parameters
    ----------
    curve : Circle
        Standoff circle (the law is defined for circles only).
    direction : int
        +1 CCW, −1 CW.
    k : float
        Gain k_D (dimensionless); negative values converge with e_D = r_d/d − 1.
    """

    k: float = param(-1.0, nonzero=True, doc="gain k_D (negative converges)")

    name: ClassVar[str] = "arcsine"
    rate_native: ClassVar[bool] = False
    kernel: ClassVar[Any] = arcsine_kernel
    packed_layout: ClassVar[tuple[str, ...]] = ("k_D", "s")
    circle_only: ClassVar[bool] = True
    gain_field: ClassVar[str] = "k"
    gain_sign: ClassVar[int] = -1
    gain_bounds: ClassVar[tuple[float, float]] = (1e-3, 20.0)
    closed_form_model: ClassVar[str | None] = (
        "ḋ = −V k_D e_D at constant speed V with χ = χ_d (ideal kinematics), outside start, "
        "k_D < 0")

    def near_orbit_rate(self, speed: float) -> float:
        """ρ = −V k_D / r_d [1/s] (e_D = r_d/d − 1)."""
        return -float(speed) * self.k / self.curve.radius  # type: ignore[attr-defined]

    @classmethod
    def gain_for_rate(cls, rate, curve, speed, params):  # noqa: D102
        return -float(rate) * circle_radius(curve) / float(speed)

    def closed_form_tube_time(self, speed, e0, d0, tube):
        """The errata's closed form from an outside start (d0 − r_d > ε) with k_D < 0."""
        out = np.array(super().closed_form_tube_time(speed, e0, d0, tube))
        sp, d, eps = np.broadcast_arrays(np.asarray(speed, float), np.asarray(d0, float),
                                         np.asarray(tube, float))
        r_d = self.curve.radius  # type: ignore[attr-defined]
        for j in np.ndindex(out.shape):
            if d[j] - r_d > eps[j] and self.k < 0:
                out[j] = arcsine_tube_time(d[j], r_d, self.k, sp[j], eps[j])
        return out

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array([float(self.k), float(self.direction)])

    def check_feasible(self, x: float, y: float) -> None:
        """Raise ``ValueError`` if the law is undefined at the start (x, y): |k_D e_D| >= 1."""
        cx, cy = self.curve.center
        d0 = math.hypot(x - cx, y - cy)
        if d0 == 0.0:
            raise ValueError("initial.position: the arcsine law is undefined at the centre")
        r_d = circle_radius(self.curve)
        if not arcsine_feasible(self.k, d0, r_d):
            bound = 1.0 / abs(r_d / d0 - 1.0)
            raise ValueError(
                f"guidance.k: arcsine law infeasible at the start: |k_D e_D(0)| must be < 1, "
                f"i.e. |k| < {bound:.6g} for d0 = {d0:.6g} m"
            )

