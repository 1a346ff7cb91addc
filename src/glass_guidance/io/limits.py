"""Size limits of studies, checked from the counts before anything is allocated.

A sweep (grid points × Monte Carlo draws) or a comparison (starts × laws) holds at most
:data:`MAX_RUNS` = 10^7 runs: about a day on two cores with the compiled simulator, and a
table of a few GB. Larger studies are split into several sweeps (each resumable).
"""

from __future__ import annotations

import math

__all__ = ["MAX_RUNS", "MAX_RUNS_TEXT", "StudySizeError", "check_runs", "step_count"]

#: most runs a sweep or a comparison may hold
MAX_RUNS = 10**7
MAX_RUNS_TEXT = "10^7"


class StudySizeError(ValueError):
    """A study larger than :data:`MAX_RUNS` (one line with the count)."""


def check_runs(n: int | float, where: str, what: str = "runs", detail: str = "",
               error: type[ValueError] = StudySizeError) -> None:
    """Raise ``error`` (default :class:`StudySizeError`) with ``"{where}: {n} {what}
    ({detail}) exceed the limit of 10^7 runs"`` if ``n > MAX_RUNS``; ``n`` may be a float
    (``inf`` reads "more than 1e308")."""
    if n > MAX_RUNS:
        count = str(int(n)) if math.isfinite(n) else "more than 1e308"
        extra = f" ({detail})" if detail else ""
        raise error(f"{where}: {count} {what}{extra} exceed the limit of "
                             f"{MAX_RUNS_TEXT} runs")


def step_count(start: float, stop: float, step: float) -> int | float:
    """Number of points of ``start, start + step, ...`` up to ``stop`` (inclusive, with a
    1e-9 relative slack), without making them; ``inf`` if it does not fit a float, ``<= 0``
    for an empty range."""
    q = (stop - start) / step
    if not math.isfinite(q):
        return math.inf
    return math.floor(q + 1e-9) + 1
