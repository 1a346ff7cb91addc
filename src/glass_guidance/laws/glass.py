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
from numpy.typing import ArrayLike, NDArray

from glass_guidance.angles import wrap_angle
from glass_guidance.geometry.kernels import polar_state
from glass_guidance.laws.base import GuidanceLaw

__all__ = ["Glass", "glass_kernel", "glass_look_angle"]


@nb.njit(cache=True)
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
    ch = math.cosh(k * e)
    sech2 = 1.0 / (ch * ch) if ch < 1e150 else 0.0
    sig = -th * sgn
    onea = 1.0 + a * a
    sq = math.sqrt(onea)
    q = sig / sq
    if q > 1.0:
        q = 1.0
    elif q < -1.0:
        q = -1.0
    lam_d = -math.atan(a) + s * math.acos(q)
    chi_d = g + lam_d
    if ideal:
        chi = chi_d
    lam = chi - g
    ddot = speed * math.cos(lam)
    gdot = speed * math.sin(lam) / d
    edot = ddot - r1 * gdot
    adot = (r2 * gdot * d - r1 * ddot) / (d * d)
    sigdot = -k * sech2 * edot * sgn
    # d/dt acos(q) = -q̇/√(1-q²), with √(1-q²) = √(a² + 1 - σ²)/√(1+a²) computed without cancellation
    den = math.sqrt(a * a + sech2) if sgn > 0 else math.sqrt(max(onea - sig * sig, 0.0))
    num = sigdot - sig * a * adot / onea
    dacos = 0.0 if den == 0.0 else -num / den
    rate = gdot - adot / onea + s * dacos
    return wrap_angle(chi_d), rate


def glass_look_angle(
    e: ArrayLike, a: ArrayLike, k: float, direction: int = 1
) -> NDArray[np.float64]:
    """Commanded GLASS look angle λ_d [rad] for standoff error ``e`` [m] and coupling ``a``.

    Parameters
    ----------
    e : array_like
        Standoff error d − r(γ) [m], positive outside.
    a : array_like
        Geometry coupling r'(γ)/d [1/rad].
    k : float
        Shaping gain k_G [1/m].
    direction : int
        +1 CCW, −1 CW.
    """
    e = np.asarray(e, dtype=float)
    a = np.asarray(a, dtype=float)
    sig = -np.tanh(k * e)
    return -np.arctan(a) + direction * np.arccos(np.clip(sig / np.sqrt(1 + a * a), -1.0, 1.0))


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

    k: float = 0.02
    paper_sign: bool = False

    name: ClassVar[str] = "glass"
    rate_native: ClassVar[bool] = False
    kernel: ClassVar[Any] = glass_kernel

    def __post_init__(self) -> None:
        super().__post_init__()
        if not math.isfinite(float(self.k)) or float(self.k) <= 0.0:
            raise ValueError(f"k must be a finite number > 0, got {self.k!r}")

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array([float(self.k), float(self.direction), -1.0 if self.paper_sign else 1.0])

    def describe(self) -> dict[str, Any]:  # noqa: D102
        return {**super().describe(), "k": float(self.k), "paper_sign": self.paper_sign}
