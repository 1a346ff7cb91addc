"""Standoff curves in polar form d = r(gamma) about a centre (no time, no vehicle)."""

from glass_guidance.geometry.curves import CURVES, Circle, Curve, Ellipse, Lame, curve_from_params

__all__ = ["CURVES", "Curve", "Circle", "Ellipse", "Lame", "curve_from_params"]
