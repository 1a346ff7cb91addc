"""Standoff curves in polar form d = r(gamma) about a centre (no time, no vehicle)."""

from glass_guidance.geometry.curves import Circle, Curve, Ellipse, Lame, curve_from_params

__all__ = ["Curve", "Circle", "Ellipse", "Lame", "curve_from_params"]
