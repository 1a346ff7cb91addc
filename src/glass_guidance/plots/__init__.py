"""Figures from result objects only (never run a simulation, never pick a path)."""

from glass_guidance.plots.figures import (
    ERROR_SCALES,
    PANEL_TITLES,
    collect_runs,
    figure_legend,
    four_panel,
    scenario_figure,
)
from glass_guidance.plots.vehicle_states import has_vehicle_states, vehicle_state_figure

__all__ = ["four_panel", "scenario_figure", "vehicle_state_figure", "has_vehicle_states",
           "collect_runs",
           "figure_legend", "PANEL_TITLES", "ERROR_SCALES"]
