"""Names of the simulator's per-run metrics, statuses and recorded channels (one tuple each).

The compiled integrator's array indices are generated from these tuples
(:mod:`glass_guidance.sim.kernel`), and the result objects label their columns with them, so
the two can never disagree.
"""

from __future__ import annotations

__all__ = ["METRIC_NAMES", "STATUSES", "BASE_CHANNELS"]

#: metric columns, in the order of the kernel's metric array; SI units
METRIC_NAMES = (
    "tube_entry_time_s",        # first time |e| <= ε (NaN: never)
    "tube_last_exit_time_s",    # last time |e| rose above ε after an entry (NaN: never left)
    "tube_settle_time_s",       # start of the final stay inside the tube (NaN: outside at end)
    "peak_turn_rate_rad_s",     # max |χ̇| over the samples
    "saturated_fraction",       # fraction of samples at the turn-rate limit
    "path_length_m",            # ∫|v| dt
    "turn_effort_rad2_s",       # ∫χ̇² dt
    "initial_error_m",
    "final_error_m",            # e at end_time_s
    "steady_state_error_m",     # mean |e| over the last ``steady_window`` seconds
    "status_code",
    "end_time_s",               # time of the last integrated state (the stop time)
    "min_range_m",
    "max_range_m",
)

#: run statuses by code; each is decided from the quantity it names
STATUSES = (
    "ok",               # integrated to t_final
    "infeasible",       # the law is undefined at the state (returned NaN)
    "reached-centre",   # the range to the curve centre fell below 1e-6 of the curve's range
    "non-finite",       # a state or the error became NaN/inf
    "lost-control",     # the vehicle says so (e.g. a quadrotor turned over)
    "step-too-coarse",  # within two steps of the centre: the step cannot resolve γ̇ = V sin λ/d
    "diverged",         # the ground speed exceeded the run's bound (an unstable integration)
)

#: recorded channels before the vehicle's state and auxiliary blocks
BASE_CHANNELS = ("x", "y", "chi", "chi_d", "chi_d_rate", "turn_rate", "e", "d", "gamma")
