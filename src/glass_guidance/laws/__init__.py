"""Guidance laws: relative state -> course command and its rate (pure, vectorized)."""

from glass_guidance.laws.arcsine import Arcsine, matched_arcsine_gain
from glass_guidance.laws.base import GuidanceLaw, LawCommand
from glass_guidance.laws.glass import Glass

__all__ = ["GuidanceLaw", "LawCommand", "Glass", "Arcsine", "matched_arcsine_gain"]
