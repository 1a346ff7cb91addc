"""Guidance laws: relative state -> course command and its rate (pure, vectorized).

GLASS supports circles, ellipses and Lamé curves; the baselines are defined on circles.
"""

from glass_guidance.laws.arcsine import Arcsine, matched_arcsine_gain
from glass_guidance.laws.base import GuidanceLaw, LawCommand
from glass_guidance.laws.glass import Glass
from glass_guidance.laws.l1_loiter import L1Loiter
from glass_guidance.laws.lyapunov import Lyapunov
from glass_guidance.laws.nelson import Nelson
from glass_guidance.laws.npfg import Npfg

__all__ = ["GuidanceLaw", "LawCommand", "Glass", "Arcsine", "matched_arcsine_gain", "Lyapunov",
           "Nelson", "L1Loiter", "Npfg"]
