"""Core helpers below every layer: angles, frames, plug-in declarations."""
