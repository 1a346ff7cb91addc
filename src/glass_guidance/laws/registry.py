"""Registry of guidance laws: name -> class, plus what gain selection needs to know of each.

Used by scenario files (``[guidance] law = name``), ``glass tune`` and ``glass compare``.

For every law the registry records its *primary gain* (the one parameter that tuning and
matching change), the sign that gain takes, a search range, which curves the law supports, and
its **near-orbit linear convergence rate** ρ [1/s] — the decay rate of the slowest mode of the
standoff error e linearised about the orbit under ideal kinematics at speed V:

============  ======================  =====================================  ==================
law           gain                    ρ (near orbit)                         curves
============  ======================  =====================================  ==================
glass         k_G [1/m]               V k_G   (ė = −V tanh(k_G e))            circle/ellipse/Lamé
arcsine       k_D (< 0)               −V k_D / r_d  (e_D = r_d/d − 1)        circle
lyapunov      c (circulation)         2V / (c r_d)   (c = 2: Frew)            circle
nelson        k [1/m]                 V k                                     circle
l1            period T [s]            ζω_n, ω_n = 2π/T (ζ ≤ 1; else           circle
                                      ω_n(ζ − √(ζ²−1)))
npfg          period T [s]            as l1 (ë + 4πζ/T ė + ω_n² e = 0)         circle
============  ======================  =====================================  ==================

"Matched" gains give every law the same ρ; the derivations are in each law's docstring.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from glass_guidance.geometry.curves import Circle, Curve
from glass_guidance.laws.arcsine import Arcsine
from glass_guidance.laws.base import GuidanceLaw
from glass_guidance.laws.glass import Glass
from glass_guidance.laws.l1_loiter import L1Loiter
from glass_guidance.laws.lyapunov import Lyapunov
from glass_guidance.laws.nelson import Nelson
from glass_guidance.laws.npfg import Npfg

__all__ = ["LAWS", "LAW_INFO", "LawInfo", "law_class", "make_law", "law_names", "law_gain",
           "with_gain", "near_orbit_rate", "gain_for_rate", "matched_law"]


def _radius(curve: Curve) -> float:
    if not isinstance(curve, Circle):
        raise ValueError("near-orbit rate matching of this law needs a circle")
    return float(curve.radius)


def _second_order_factor(zeta: float) -> float:
    # slowest-mode decay rate of s² + 2ζω s + ω² per unit ω
    return zeta if zeta <= 1.0 else zeta - math.sqrt(zeta * zeta - 1.0)


@dataclass(frozen=True)
class LawInfo:
    """What tuning and matching need to know of one law.

    Attributes
    ----------
    cls : type
        The law class.
    gain : str
        Name of the primary gain field.
    gain_unit : str
        Its unit (for tables).
    sign : int
        Sign of admissible gain values (+1, or −1 for the arcsine k_D).
    bounds : tuple of float
        Default search range of |gain|.
    curves : tuple of str
        Curve types the law supports.
    rate : callable
        ``rate(law, speed) -> ρ`` [1/s], near-orbit linear convergence rate.
    gain_from_rate : callable
        ``gain_from_rate(rho, curve, speed, params) -> gain`` inverse of ``rate``.
    """

    cls: type[GuidanceLaw]
    gain: str
    gain_unit: str
    sign: int
    bounds: tuple[float, float]
    curves: tuple[str, ...]
    rate: Callable[[Any, float], float]
    gain_from_rate: Callable[[float, Curve, float, dict[str, Any]], float]


LAW_INFO: dict[str, LawInfo] = {
    "glass": LawInfo(
        Glass, "k", "1/m", 1, (1e-3, 1.0), ("circle", "ellipse", "lame"),
        lambda law, v: v * law.k, lambda rho, c, v, p: rho / v),
    "arcsine": LawInfo(
        Arcsine, "k", "-", -1, (1e-3, 20.0), ("circle",),
        lambda law, v: -v * law.k / _radius(law.curve),
        lambda rho, c, v, p: -rho * _radius(c) / v),
    "lyapunov": LawInfo(
        Lyapunov, "c", "-", 1, (0.05, 50.0), ("circle",),
        lambda law, v: 2.0 * v / (law.c * _radius(law.curve)),
        lambda rho, c, v, p: 2.0 * v / (rho * _radius(c))),
    "nelson": LawInfo(
        Nelson, "k", "1/m", 1, (1e-4, 1.0), ("circle",),
        lambda law, v: v * law.k, lambda rho, c, v, p: rho / v),
    "l1": LawInfo(
        L1Loiter, "period", "s", 1, (1.0, 300.0), ("circle",),
        lambda law, v: 2 * math.pi / law.period * _second_order_factor(law.damping),
        lambda rho, c, v, p: 2 * math.pi * _second_order_factor(p.get("damping", 0.75)) / rho),
    "npfg": LawInfo(
        Npfg, "period", "s", 1, (1.0, 300.0), ("circle",),
        lambda law, v: 2 * math.pi / law.period * _second_order_factor(law.damping),
        lambda rho, c, v, p: 2 * math.pi * _second_order_factor(p.get("damping", 0.7071)) / rho),
}

#: name -> law class
LAWS: dict[str, type[GuidanceLaw]] = {name: info.cls for name, info in LAW_INFO.items()}


def law_names() -> list[str]:
    """Registered law names, in registry order."""
    return list(LAW_INFO)


def _info(name: str) -> LawInfo:
    if name not in LAW_INFO:
        raise ValueError(f"law: unknown law {name!r} (expected one of {', '.join(LAW_INFO)})")
    return LAW_INFO[name]


def law_class(name: str) -> type[GuidanceLaw]:
    """The class registered under ``name`` (``ValueError`` naming the law if unknown)."""
    return _info(name).cls


def make_law(name: str, curve: Curve, direction: int = 1, **params: Any) -> GuidanceLaw:
    """Instantiate law ``name`` on ``curve``; unknown parameters raise ``ValueError``."""
    cls = law_class(name)
    fields = {f.name for f in dataclasses.fields(cls)} - {"curve", "direction"}
    bad = sorted(set(params) - fields)
    if bad:
        raise ValueError(f"{name}.{bad[0]}: unknown parameter (expected one of "
                         f"{', '.join(sorted(fields))})")
    try:
        return cls(curve=curve, direction=direction, **params)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None


def law_gain(law: GuidanceLaw) -> float:
    """Value of the law's primary gain."""
    return float(getattr(law, _info(law.name).gain))


def with_gain(law: GuidanceLaw, value: float) -> GuidanceLaw:
    """Copy of ``law`` with its primary gain set to ``value``."""
    return dataclasses.replace(law, **{_info(law.name).gain: float(value)})


def near_orbit_rate(law: GuidanceLaw, speed: float) -> float:
    """Near-orbit linear convergence rate ρ [1/s] of ``law`` at ground speed ``speed`` [m/s]."""
    return float(_info(law.name).rate(law, float(speed)))


def gain_for_rate(name: str, rate: float, curve: Curve, speed: float, **params: Any) -> float:
    """Primary gain of law ``name`` that gives near-orbit rate ``rate`` [1/s]."""
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"matched rate must be a finite number > 0, got {rate!r}")
    return float(_info(name).gain_from_rate(float(rate), curve, float(speed), params))


def matched_law(name: str, curve: Curve, direction: int, rate: float, speed: float,
                **params: Any) -> GuidanceLaw:
    """Law ``name`` with its gain set so that its near-orbit rate equals ``rate`` [1/s]."""
    info = _info(name)
    gain = gain_for_rate(name, rate, curve, speed, **params)
    return make_law(name, curve, direction, **{**params, info.gain: gain})
