"""How many runs a compare file asks for (starts × laws), from the list lengths only."""

from __future__ import annotations

import math
from typing import Any

from glass_guidance.io.limits import check_runs

__all__ = ["compare_size", "check_compare_size"]


def compare_size(starts: Any, n_laws: int) -> tuple[int, int]:
    """``(n_starts, n_runs)`` of a ``[starts]`` section (a ``StartsSpec``) and ``n_laws``
    laws, computed without building the start table."""
    if starts.mode == "random":
        n = int(starts.n or 0)
    else:
        heads = starts.heading_deg if starts.heading_deg is not None else [None]
        n = math.prod(len(v) for v in (starts.range_m, starts.bearing_deg, heads))
    return n, n * int(n_laws)


def check_compare_size(starts: Any, n_laws: int, source: str) -> None:
    """Refuse a comparison above :data:`~glass_guidance.io.limits.MAX_RUNS` runs, with the
    count (one line naming the file and ``starts``)."""
    n_starts, n_runs = compare_size(starts, n_laws)
    if starts.mode == "random":
        detail = f"{n_starts} starts x {n_laws} laws"
    else:
        heads = len(starts.heading_deg) if starts.heading_deg is not None else 1
        detail = (f"range_m {len(starts.range_m)} x bearing_deg {len(starts.bearing_deg)} x "
                  f"heading_deg {heads} starts x {n_laws} laws")
    check_runs(n_runs, f"{source}: starts", "runs", detail)
