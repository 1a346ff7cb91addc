"""Analysis: closed forms, law and vehicle checks, gain tuning and metrics of any trajectory."""

from glass_guidance.analysis.trajectory import TrajectoryMetrics, evaluate_trajectory

__all__ = ["TrajectoryMetrics", "evaluate_trajectory"]
