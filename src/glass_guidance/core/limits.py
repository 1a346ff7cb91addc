"""Magnitude bounds every input is held to, so that no computation overflows.

A position, radius, semi-axis or altitude beyond :data:`MAX_LENGTH` (10,000 km, far beyond any
inspection) or a speed beyond :data:`MAX_SPEED` (about Mach 30) is refused when the scenario
or the object is validated, instead of surfacing later as an overflow or a NaN.
"""

from __future__ import annotations

__all__ = ["MAX_LENGTH", "MAX_SPEED"]

#: largest |coordinate|, radius, semi-axis or altitude accepted [m]
MAX_LENGTH = 1e7
#: largest speed (vehicle or wind component) accepted [m/s]
MAX_SPEED = 1e4
