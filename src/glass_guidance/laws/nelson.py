"""Nelson–Barber–McLain–Beard vector-field orbit following on a circle.

Source: D. R. Nelson, D. B. Barber, T. W. McLain, R. W. Beard, "Vector Field Path Following for
Miniature Air Vehicles", IEEE Trans. Robotics 23(3):519–529, 2007 (orbit field). Commanded
course, with e = d − r_d (positive outside):

    χ_d = γ + s·(π/2 + atan(k e)),      λ_d'(d) = k / (1 + k² e²),

so along the field ḋ = −V k e / sqrt(1 + k² e²) (near the orbit ė ≈ −V k e). The book form
``k e / r_d`` is the same law with k rescaled by r_d. The course rate is χ̇_d = γ̇ + s λ_d' ḋ along
the actual velocity. Math frame, s = +1 CCW. Defined on circles only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.plugin import param
from glass_guidance.geometry.kernels import norm2
from glass_guidance.laws.base import LAWS, GuidanceLaw, look_angle_command

__all__ = ["Nelson", "nelson_kernel"]


@nb.njit(cache=True, inline="always")  # inlined into each integrator stage
def nelson_kernel(lp, cp, x, y, chi, speed, ideal):
    """Compiled Nelson orbit field; ``lp = [k, s]``, k in 1/m."""
    k = lp[0]
    s = lp[1]
    px = x - cp[1]
    py = y - cp[2]
    d = norm2(px, py)
    if d == 0.0:
        return math.nan, math.nan
    g = math.atan2(py, px)
    ke = k * (d - cp[4])
    lam = 0.5 * math.pi + math.atan(ke)
    dlam = k / (1.0 + ke * ke)
    return look_angle_command(s, lam, dlam, g, d, chi, speed, ideal)


@LAWS.register
@dataclass(frozen=True)
class Nelson(GuidanceLaw):
    """Nelson et al. orbit vector field (circles only).

    Parameters
    ----------
    curve : Circle
        Standoff circle.
    direction : int
        +1 CCW, −1 CW.
    k : float
        Transition gain k [1/m], > 0.
    """

    k: float = param(0.02, unit="1/m", gt=0, doc="transition gain")

    name: ClassVar[str] = "nelson"
    rate_native: ClassVar[bool] = False
    kernel: ClassVar[Any] = nelson_kernel
    packed_layout: ClassVar[tuple[str, ...]] = ("k", "s")
    circle_only: ClassVar[bool] = True
    gain_field: ClassVar[str] = "k"
    gain_bounds: ClassVar[tuple[float, float]] = (1e-4, 1.0)

    def near_orbit_rate(self, speed: float) -> float:
        """ρ = V k [1/s]."""
        return float(speed) * self.k

    @classmethod
    def gain_for_rate(cls, rate, curve, speed, params):  # noqa: D102
        return float(rate) / float(speed)

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array([float(self.k), float(self.direction)])

