"""GLASS: Geometric Look-Angle Shaping Strategy (corrected sign, errata item 1).

For a standoff curve d = r(γ), with e = d − r(γ), a = r'(γ)/d and σ(e) = −tanh(k_G e), the
commanded look angle solves the GLASS constraint

    cos λ − a sin λ = σ(e)   ⇒   λ_d = −atan(a) + s·acos(σ/√(1+a²)),

and χ_d = γ + λ_d. Along the polar kinematics ḋ = V cos λ, γ̇ = (V/d) sin λ this gives the reduced
error dynamics ė = −V tanh(k_G e). The paper prints the right-hand side as −σ(e), which makes the
error diverge; ``paper_sign=True`` reproduces that printed law, labelled as such, for the record.

Direction: s = +1 orbits counter-clockwise (sin λ_d > 0 for all e, a), s = −1 clockwise.

Wind (``wind = (w_x, w_y)``, a known steady wind with |w| < V, corrected when
``wind_correction`` is on, the default): χ_d above is the commanded *ground* course; the law
outputs the heading through the air mass that produces it (the wind triangle)

    c = t̂ × w = w_y cos χ_d − w_x sin χ_d,   ψ_d = χ_d − asin(c/V),
    V_g(χ_d) = √(V² − c²) + w·t̂,              ψ̇_d = χ̇_d V_g / √(V² − c²),

with t̂ = (cos χ_d, sin χ_d), V the air speed (|ground velocity − w|, from the measured ground
velocity) and χ̇_d evaluated along the actual ground velocity (ideal: along χ_d at V_g(χ_d)).
Then ė = −V_g tanh(k_G e) with V − |w| ≤ V_g ≤ V + |w|. Where V ≤ |w| the heading is undefined
and the law returns NaN (the run stops as ``infeasible``).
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
from glass_guidance.geometry.kernels import norm2, polar_rates, polar_state
from glass_guidance.laws.base import LAWS, GuidanceLaw

__all__ = ["Glass", "glass_kernel"]


@nb.njit(cache=True, inline="always")  # inlined into each integrator stage
def glass_kernel(lp, cp, x, y, chi, speed, ideal):
    """Compiled GLASS course command and its analytic rate (see module docstring).

    ``lp = [k_G, s, sign, w_x, w_y]`` with ``sign = +1`` for the corrected law, −1 for the
    paper's print, and (w_x, w_y) the wind it corrects for [m/s] (zero: no correction).
    """
    k = lp[0]
    s = lp[1]
    sgn = lp[2]
    wx = lp[3]
    wy = lp[4]
    windy = wx != 0.0 or wy != 0.0
    va = 0.0
    cross = 0.0
    root = 1.0
    vg = speed
    if windy:  # air speed from the measured ground velocity and the known wind
        va = norm2(speed * math.cos(chi) - wx, speed * math.sin(chi) - wy)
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
    # −atan(a), without the library call where r' = 0 (a circle; atan(±0) = ±0, so to the bit)
    lam_d = (-math.atan(a) if a != 0.0 else -a) + s * math.atan2(den, sig)
    chi_d = g + lam_d
    if windy:  # the wind triangle along the commanded ground course
        cd = math.cos(chi_d)
        sd = math.sin(chi_d)
        cross = wy * cd - wx * sd
        q = va * va - cross * cross
        root = math.sqrt(q) if q > 0.0 else 0.0
        vg = root + wx * cd + wy * sd
        if root <= 0.0 or vg <= 0.0:  # |w| >= V: no heading flies this course
            return math.nan, math.nan
        if ideal:
            speed = vg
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
    if windy:  # the heading that flies χ_d, and its rate
        return wrap_angle(chi_d - math.atan2(cross, root)), rate * vg / root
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
    wind : tuple of float
        Known steady wind (w_x, w_y) [m/s] (math frame). Scenario files set it from
        ``[wind] velocity`` (and a moving centre's velocity), together with the vehicle's.
    wind_correction : bool
        Command the heading that flies the law's ground course in ``wind`` (module docstring);
        False: the uncorrected law, which commands χ_d as the heading.

    Notes
    -----
    With a wind, :meth:`command` takes the measured *ground* course and *ground* speed when a
    course is given, and the *air* speed when ``course`` is None (ideal kinematics along the
    command); the returned course is then the heading ψ_d and its rate ψ̇_d.
    """

    k: float = param(0.02, unit="1/m", gt=0, doc="shaping gain k_G")
    paper_sign: bool = param(False, doc="the constraint as printed in the paper (diverges)")
    wind: tuple[float, float] = param(
        (0.0, 0.0), unit="m/s", length=2, scenario=False,
        doc="known steady wind (w_x, w_y) the law corrects for (scenario: [wind] velocity)")
    wind_correction: bool = param(
        True, doc="command the heading that flies the ground course in the known wind")

    name: ClassVar[str] = "glass"
    rate_native: ClassVar[bool] = False
    kernel: ClassVar[Any] = glass_kernel
    packed_layout: ClassVar[tuple[str, ...]] = ("k_G", "s", "sign", "w_x", "w_y")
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

    @property
    def corrected_wind(self) -> tuple[float, float]:
        """The wind (w_x, w_y) [m/s] the law corrects for ((0, 0) with the correction off)."""
        if not self.wind_correction:
            return (0.0, 0.0)
        return (float(self.wind[0]), float(self.wind[1]))

    def closed_form_tube_time(self, speed, e0, d0, tube):
        """Theorem 3 (corrected sign, any curve); NaN for ``paper_sign`` (it diverges) and in a
        corrected wind (the time then lies between :meth:`closed_form_tube_time_bounds`)."""
        if self.paper_sign or self.corrected_wind != (0.0, 0.0):
            return super().closed_form_tube_time(speed, e0, d0, tube)
        return np.asarray(tube_entry_time(e0, self.k, speed, tube), dtype=float)

    def closed_form_tube_time_bounds(self, speed, e0, tube):
        """Bounds [s] on the tube-entry time in the corrected wind w at air speed ``speed``:
        Theorem 3 at V + |w| (lower) and at V − |w| (upper), since ė = −V_g tanh(k_G e)
        with V − |w| ≤ V_g ≤ V + |w|. ``ValueError`` if |w| ≥ V."""
        w = math.hypot(*self.corrected_wind)
        v = float(speed)
        if w >= v:
            raise ValueError(f"wind: |w| = {w:g} m/s must be below the air speed {v:g} m/s")
        return (np.asarray(tube_entry_time(e0, self.k, v + w, tube), dtype=float),
                np.asarray(tube_entry_time(e0, self.k, v - w, tube), dtype=float))

    def command(self, x, y, course=None, speed=1.0):
        """:meth:`GuidanceLaw.command`; in a corrected wind ``speed`` is the air speed when
        ``course`` is None (see the class notes), and the output is the heading and its rate."""
        wx, wy = self.corrected_wind
        if course is None and (wx != 0.0 or wy != 0.0):
            # the kernel reads the air speed from the ground velocity along course 0 (the
            # course the base passes in ideal mode): ground speed wx + √(V² − wy²) there
            # (NaN where |w| >= V: no heading flies every course, the law is undefined)
            v = np.asarray(speed, dtype=float)
            with np.errstate(invalid="ignore"):
                speed = np.where(v > math.hypot(wx, wy), wx + np.sqrt(v * v - wy * wy), np.nan)
        return super().command(x, y, course, speed)

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        wx, wy = self.corrected_wind
        return np.array([float(self.k), float(self.direction), -1.0 if self.paper_sign else 1.0,
                         wx, wy])

