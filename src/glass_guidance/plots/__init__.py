"""Figures from result objects only (never run a simulation, never pick a path)."""

from glass_guidance.plots.figures import PANEL_TITLES, collect_runs, four_panel, scenario_figure

__all__ = ["four_panel", "scenario_figure", "collect_runs", "PANEL_TITLES"]
