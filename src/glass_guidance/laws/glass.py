"""GLASS: Geometric Look-Angle Shaping Strategy (corrected sign, errata item 1).

For a standoff curve d = r(γ), with e = d − r(γ), a = r'(γ)/d and σ(e) = −tanh(k_G e), the
commanded look angle solves the GLASS constraint

    cos λ − a sin λ = σ(e)   ⇒   λ_d = −atan(a) + s·acos(σ/√(1+a²)),

and χ_d = γ + λ_d. Along the polar kinematics ḋ = V cos λ, γ̇ = (V/d) sin λ this gives the reduced
error dynamics ė = −V tanh(k_G e). The paper prints the right-hand side as −σ(e), which makes the
error diverge; ``paper_sign=True`` reproduces that printed law, labelled as such, for the record.

Direction: s = +1 orbits counter-clockwise (sin λ_d > 0 for all e, a), s = −1 clockwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np
from numpy.typing import NDArray

from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.core.angles import wrap_angle
from glass_guidance.core.plugin import param
from glass_guidance.geometry.kernels import polar_rates, polar_state
from glass_guidance.laws.base import LAWS, GuidanceLaw

__all__ = ["Glass", "glass_kernel"]


@nb.njit(cache=True, inline="always")  # inlined into each integrator stage
def glass_kernel(lp, cp, x, y, chi, speed, ideal):
    """Compiled GLASS course command and its analytic rate (see module docstring).

    ``lp = [k_G, s, sign]`` with ``sign = +1`` for the corrected law, −1 for the paper's print.
    """
    k = lp[0]
    s = lp[1]
    sgn = lp[2]
    d, g, e, r, r1, r2 = polar_state(cp, x, y)
    a = r1 / d
    th = math.tanh(k * e)
    if abs(th) < 0.5:  # near the curve 1 − th² is exact to a few ulp (and saves a cosh)
        sech2 = 1.0 - th * th
    else:  # sech² from cosh: (1 − th²) loses all precision in the far field
        ch = math.cosh(k * e)
        sech2 = 1.0 / (ch * ch) if ch < 1e150 else 0.0
    sig = -th * sgn
    onea = 1.0 + a * a
    # acos(σ/√(1+a²)) = atan2(√(1+a²−σ²), σ) and 1 − σ² = sech², so the sine side
    # √(a² + sech²) keeps full precision where tanh rounds to ±1 (far field)
    den = math.sqrt(a * a + sech2)
    lam_d = -math.atan(a) + s * math.atan2(den, sig)
    chi_d = g + lam_d
    if ideal:
        chi = chi_d
    ddot, gdot = polar_rates(chi, g, d, speed)
    edot = ddot - r1 * gdot
    adot = (r2 * gdot * d - r1 * ddot) / (d * d)
    sigdot = -k * sech2 * edot * sgn
    # d/dt acos(q), q = σ/√(1+a²):  −q̇/√(1−q²) = −(σ̇ − σ a ȧ/(1+a²)) / √(a² + 1 − σ²)
    num = sigdot - sig * a * adot / onea
    dacos = 0.0 if den == 0.0 else -num / den
    rate = gdot - adot / onea + s * dacos
    return wrap_angle(chi_d), rate


@LAWS.register
@dataclass(frozen=True)
class Glass(GuidanceLaw):
    """GLASS guidance law on any :class:`~glass_guidance.geometry.Curve`.

    Parameters
    ----------
    curve : Curve
        Standoff curve.
    direction : int
        +1 CCW, −1 CW.
    k : float
        Shaping gain k_G [1/m], > 0.
    paper_sign : bool
        If True, use the constraint exactly as printed in the paper (cos λ − a sin λ = −σ),
        whose error dynamics diverge (errata item 1). For demonstration only.
    """

    k: float = param(0.02, unit="1/m", gt=0, doc="shaping gain k_G")
    paper_sign: bool = param(False, doc="the constraint as printed in the paper (diverges)")

    name: ClassVar[str] = "glass"
    rate_native: ClassVar[bool] = False
    kernel: ClassVar[Any] = glass_kernel
    packed_layout: ClassVar[tuple[str, ...]] = ("k_G", "s", "sign")
    gain_field: ClassVar[str] = "k"
    gain_bounds: ClassVar[tuple[float, float]] = (1e-3, 1.0)
    closed_form_model: ClassVar[str | None] = (
        "Theorem 3: e(t) of ė = −V tanh(k_G e) at constant speed V with χ = χ_d (ideal kinematics)")

    def near_orbit_rate(self, speed: float) -> float:
        """ρ = V k_G [1/s] (ė = −V tanh(k_G e))."""
        return float(speed) * self.k

    @classmethod
    def gain_for_rate(cls, rate, curve, speed, params):  # noqa: D102
        return float(rate) / float(speed)

    def closed_form_tube_time(self, speed, e0, d0, tube):
        """Theorem 3 (corrected sign, any curve); NaN for ``paper_sign`` (it diverges)."""
        if self.paper_sign:
            return super().closed_form_tube_time(speed, e0, d0, tube)
        return np.asarray(tube_entry_time(e0, self.k, speed, tube), dtype=float)

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array([float(self.k), float(self.direction), -1.0 if self.paper_sign else 1.0])

