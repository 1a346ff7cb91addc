"""Frew–Lawrence–Morris Lyapunov guidance vector field (LGVF) on a circle.

Source: E. W. Frew, D. A. Lawrence, S. Morris, "Coordinated Standoff Tracking of Moving Targets
Using Lyapunov Guidance Vector Fields", J. Guidance, Control, and Dynamics 31(2):290–306, 2008
(stationary-target field).

With relative position (x, y) about the centre, range d, radius r_d, the desired velocity is

    ẋ_d = −(V/d)·[x (d² − r_d²) + s·y·c d r_d] / N,
    ẏ_d = −(V/d)·[y (d² − r_d²) − s·x·c d r_d] / N,

``N = sqrt((d² − r_d²)² + c² d² r_d²)``, so |v_d| = V. Its look-angle form (λ = χ − γ) is

    λ_d = s·atan2(c d r_d, r_d² − d²),   χ_d = γ + λ_d,
    ḋ = −V (d² − r_d²)/N   (contraction),   d γ̇ = s V c d r_d / N   (circulation).

``c = 2`` is Frew et al.'s field (then N = d² + r_d², λ_d = 2 atan(d/r_d), along-field heading rate
4 V r_d³/(d² + r_d²)²). Other constant ``c`` (the "circulation gain", exposed so the field can be
tuned or rate-matched; a constant-c generalisation, not in Frew et al.) trade circulation against
contraction: the near-orbit error dynamics are ė ≈ −(2V/(c r_d)) e.

The course rate returned is χ̇_d = γ̇ + s·λ_d'(d)·ḋ along the vehicle's actual velocity, with
λ_d'(d) = c r_d (r_d² + d²)/N² (closed form). Sign conventions: math frame, s = +1 CCW. Defined
on circles only (the field is radial).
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
from glass_guidance.laws.base import LAWS, GuidanceLaw, circle_radius, look_angle_command

__all__ = ["Lyapunov", "lyapunov_kernel"]


@nb.njit(cache=True, inline="always")  # inlined into each integrator stage
def lyapunov_kernel(lp, cp, x, y, chi, speed, ideal):
    """Compiled LGVF course command; ``lp = [c, s]`` (c: circulation gain, 2 = Frew)."""
    c = lp[0]
    s = lp[1]
    rd = cp[4]
    px = x - cp[1]
    py = y - cp[2]
    d = norm2(px, py)
    if d == 0.0:
        return math.nan, math.nan
    g = math.atan2(py, px)
    num = c * d * rd
    den = rd * rd - d * d
    lam = math.atan2(num, den)
    dlam = c * rd * (rd * rd + d * d) / (den * den + num * num)
    return look_angle_command(s, lam, dlam, g, d, chi, speed, ideal)


@LAWS.register
@dataclass(frozen=True)
class Lyapunov(GuidanceLaw):
    """Frew–Lawrence–Morris Lyapunov guidance vector field (circles only).

    Parameters
    ----------
    curve : Circle
        Standoff circle.
    direction : int
        +1 CCW, −1 CW.
    c : float
        Circulation gain (dimensionless, > 0); 2 is the published field.
    """

    c: float = param(2.0, gt=0, doc="circulation gain (2: the published field)")

    name: ClassVar[str] = "lyapunov"
    rate_native: ClassVar[bool] = False
    kernel: ClassVar[Any] = lyapunov_kernel
    packed_layout: ClassVar[tuple[str, ...]] = ("c", "s")
    circle_only: ClassVar[bool] = True
    gain_field: ClassVar[str] = "c"
    gain_bounds: ClassVar[tuple[float, float]] = (0.05, 50.0)

    def near_orbit_rate(self, speed: float) -> float:
        """ρ = 2V / (c r_d) [1/s]."""
        return 2.0 * float(speed) / (self.c * circle_radius(self.curve))

    @classmethod
    def gain_for_rate(cls, rate, curve, speed, params):  # noqa: D102
        return 2.0 * float(speed) / (float(rate) * circle_radius(curve))

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array([float(self.c), float(self.direction)])

