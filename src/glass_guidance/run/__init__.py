"""Running one scenario end to end: build, simulate, summarise, write its files."""

from glass_guidance.run.scenario_run import (
    SUMMARY_METRICS,
    ScenarioResult,
    closed_form_summary,
    run_scenario,
    write_run,
)

__all__ = ["ScenarioResult", "run_scenario", "write_run", "closed_form_summary",
           "SUMMARY_METRICS"]
