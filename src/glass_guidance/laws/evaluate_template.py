"""A law kernel evaluated over flat arrays: the template of :meth:`GuidanceLaw.command`.

Bound by :func:`glass_guidance.core.specialise.specialise` (compiled once per machine) to the
compiled dispatch on every built-in law, ``LAW_ID(law, ...)`` branching on the law's index
(:func:`glass_guidance.laws.dispatch.law_dispatch`: the simulator's table, with its stateful
signature, a law with memory called with the state of a reset), or to that of one plug-in
law; either way the law kernels are compile-time constants of the loop.
"""

# >>> bindings (generated; see glass_guidance.laws.base.evaluate_kernel)
LAW_ID = None
CACHE = False
# <<< bindings

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402


@nb.njit(cache=CACHE)
def evaluate(law, lp, cp, x, y, chi, speed, ideal):
    """``(chi_d, rate)`` of law ``law`` (its index for ``LAW_ID``) at every point of the flat
    arrays (one compiled loop)."""
    n = x.size
    chi_d = np.empty(n)
    rate = np.empty(n)
    for i in range(n):
        chi_d[i], rate[i], _ = LAW_ID(law, lp, cp, x[i], y[i], chi[i], speed[i], ideal, 0.0)
    return chi_d, rate
