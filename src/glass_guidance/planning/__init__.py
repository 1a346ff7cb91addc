"""Inspection planning: from a structure footprint to standoff curve, layers and missions."""
