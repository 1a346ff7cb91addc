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

Everything here is derived from the law classes registered in :data:`~glass_guidance.laws.base.LAWS`
(their ``gain_field``, ``gain_sign``, ``gain_bounds``, :meth:`near_orbit_rate` and
:meth:`gain_for_rate`); no law is named in this module.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from glass_guidance.core.plugin import param_fields
from glass_guidance.geometry.curves import Curve
from glass_guidance.laws.base import LAWS, GuidanceLaw

__all__ = ["LAWS", "LAW_INFO", "LawInfo", "law_class", "make_law", "law_names", "law_gain",
           "with_gain", "near_orbit_rate", "gain_for_rate", "matched_law"]


@dataclass(frozen=True)
class LawInfo:
    """What tuning and matching need to know of one law (a view of its class declarations).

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

    @classmethod
    def of(cls, law_cls: type[GuidanceLaw]) -> LawInfo:
        """The view of a registered law class."""
        units = {pf.name: pf.info.unit for pf in param_fields(law_cls)}
        return cls(law_cls, law_cls.gain_field, units.get(law_cls.gain_field, "") or "-",
                   law_cls.gain_sign, law_cls.gain_bounds, law_cls.supported_curves(),
                   lambda law, v: law.near_orbit_rate(v), law_cls.gain_for_rate)


class _LawInfoView(Mapping[str, LawInfo]):
    """``LAW_INFO[name]``: the :class:`LawInfo` of each registered law (live view)."""

    def __getitem__(self, name: str) -> LawInfo:
        if name not in LAWS:
            raise KeyError(name)
        return LawInfo.of(LAWS[name])

    def __iter__(self) -> Iterator[str]:
        return iter(LAWS.names())

    def __len__(self) -> int:
        return len(LAWS)


LAW_INFO: Mapping[str, LawInfo] = _LawInfoView()


def law_names() -> list[str]:
    """Registered law names, in registry order."""
    return LAWS.names()


def _info(name: str) -> LawInfo:
    if name not in LAWS:
        raise ValueError(f"law: unknown law {name!r} (expected one of {', '.join(LAWS)})")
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
    changes: dict[str, Any] = {_info(law.name).gain: float(value)}
    return dataclasses.replace(law, **changes)


def near_orbit_rate(law: GuidanceLaw, speed: float) -> float:
    """Near-orbit linear convergence rate ρ [1/s] of ``law`` at ground speed ``speed`` [m/s]."""
    return float(law.near_orbit_rate(float(speed)))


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
