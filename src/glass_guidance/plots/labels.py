"""Human names with units for metric columns, and plain-text renderings of parameter mappings.

Tables, figure axes and ``summary.md`` files show these instead of the column names of the
result tables (``tube_entry_time_s`` -> ``tube-entry time [s]``) and instead of Python reprs
(``{'type': 'circle', ...}`` -> ``type circle, radius 200``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

__all__ = ["METRIC_LABELS", "metric_label", "plain"]

#: Result-table column -> human label with its unit.
METRIC_LABELS: dict[str, str] = {
    "tube_entry_time_s": "tube-entry time [s]",
    "analytic_tube_entry_time_s": "closed-form tube-entry time [s]",
    "tube_last_exit_time_s": "last tube exit [s]",
    "tube_settle_time_s": "final tube re-entry [s]",
    "initial_error_m": "initial error e0 [m]",
    "final_error_m": "final error [m]",
    "steady_state_error_m": "steady-state error [m]",
    "peak_turn_rate_rad_s": "peak turn rate [rad/s]",
    "saturated_fraction": "time at the turn-rate limit [fraction]",
    "path_length_m": "path length [m]",
    "turn_effort_rad2_s": "turn effort ∫χ̇² dt [rad²/s]",
    "min_range_m": "minimum range [m]",
    "max_range_m": "maximum range [m]",
    "end_time_s": "end time [s]",
}

_UNITS = (("_rad2_s", "rad²/s"), ("_rad_s", "rad/s"), ("_1_s", "1/s"), ("_deg", "deg"),
          ("_s", "s"), ("_m", "m"))


def metric_label(name: str) -> str:
    """Human label of a metric column: :data:`METRIC_LABELS`, else the name with its unit
    suffix turned into ``[unit]`` (``rotor_speed_max_rad_s`` -> ``rotor speed max [rad/s]``)."""
    if name in METRIC_LABELS:
        return METRIC_LABELS[name]
    for suffix, unit in _UNITS:
        if name.endswith(suffix) and len(name) > len(suffix):
            return f"{name[: -len(suffix)].replace('_', ' ')} [{unit}]"
    return name.replace("_", " ")


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:g}" if math.isfinite(v) else "—"
    if isinstance(v, list | tuple):
        return "(" + ", ".join(_value(x) for x in v) + ")"
    if isinstance(v, Mapping):
        return "(" + plain(v) + ")"
    return str(v)


def plain(params: Mapping[str, Any], sep: str = ", ") -> str:
    """A parameter mapping as plain text: ``key value`` pairs, sequences as ``(a, b)``.

    >>> plain({"type": "circle", "radius": 200.0, "center": [0.0, 0.0]})
    'type circle, radius 200, center (0, 0)'
    """
    return sep.join(f"{k} {_value(v)}" for k, v in params.items())
