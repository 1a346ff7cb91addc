"""Scenario-file sections (``[guidance] law = ...``) of the baseline laws.

Imported at the end of :mod:`glass_guidance.io.scenario`, which registers them with
:func:`~glass_guidance.io.scenario.register_law`.
"""

from __future__ import annotations

from typing import Literal

from glass_guidance.geometry.curves import Circle, Curve
from glass_guidance.io.scenario import LawSpec, Pos, ScenarioError, register_law
from glass_guidance.laws.base import GuidanceLaw
from glass_guidance.laws.l1_loiter import L1Loiter
from glass_guidance.laws.lyapunov import Lyapunov
from glass_guidance.laws.nelson import Nelson
from glass_guidance.laws.npfg import Npfg

__all__ = ["LyapunovSpec", "NelsonSpec", "L1Spec", "NpfgSpec"]


def _circle(name: str, curve: Curve) -> Curve:
    if not isinstance(curve, Circle):
        raise ScenarioError(f"guidance.law: {name!r} is defined for curve.type = 'circle' only")
    return curve


class LyapunovSpec(LawSpec):
    law: Literal["lyapunov"]
    c: Pos = 2.0

    def build(self, curve: Curve) -> GuidanceLaw:
        return Lyapunov(curve=_circle("lyapunov", curve), direction=self.sign, c=self.c)


class NelsonSpec(LawSpec):
    law: Literal["nelson"]
    k: Pos = 0.02

    def build(self, curve: Curve) -> GuidanceLaw:
        return Nelson(curve=_circle("nelson", curve), direction=self.sign, k=self.k)


class L1Spec(LawSpec):
    law: Literal["l1"]
    period: Pos = 17.0
    damping: Pos = 0.75

    def build(self, curve: Curve) -> GuidanceLaw:
        return L1Loiter(curve=_circle("l1", curve), direction=self.sign, period=self.period,
                        damping=self.damping)


class NpfgSpec(LawSpec):
    law: Literal["npfg"]
    period: Pos = 10.0
    damping: Pos = 0.7071

    def build(self, curve: Curve) -> GuidanceLaw:
        return Npfg(curve=_circle("npfg", curve), direction=self.sign, period=self.period,
                    damping=self.damping)


for _name, _spec in (("lyapunov", LyapunovSpec), ("nelson", NelsonSpec), ("l1", L1Spec),
                     ("npfg", NpfgSpec)):
    register_law(_name, _spec)
