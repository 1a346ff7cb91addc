"""A law kernel evaluated over flat arrays: the template of :meth:`GuidanceLaw.command`.

Specialised per law kernel by :func:`glass_guidance.core.specialise.specialise` (compiled once
per machine), so the law kernel is a compile-time constant of the loop.
"""

# >>> bindings (generated per law kernel; see glass_guidance.core.specialise)
LAW = None
CACHE = False
# <<< bindings

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402


@nb.njit(cache=CACHE)
def evaluate(lp, cp, x, y, chi, speed, ideal):
    """``(chi_d, rate)`` of the law at every point of the flat arrays (one compiled loop)."""
    n = x.size
    chi_d = np.empty(n)
    rate = np.empty(n)
    for i in range(n):
        chi_d[i], rate[i] = LAW(lp, cp, x[i], y[i], chi[i], speed[i], ideal)
    return chi_d, rate
