"""The built-in laws behind one branch on an index, so one compiled loop serves them all.

A template specialised on a law kernel (:mod:`glass_guidance.core.specialise`) compiles once
per kernel. Bound instead to every built-in law at once, with the law's index read at run time,
it compiles once for all of them: a process that flies or evaluates several laws (``glass
compare``, tuning, the reproduction's comparison) pays one compilation, not one per law. The
results are the same to the bit; the branch on a run-wide index costs nothing measurable.

Only the package's own laws are in the table (:func:`~glass_guidance.core.specialise.cacheable`
kernels): a user's plug-in law keeps a template specialised on it, compiled in memory, so the
compile cache never holds code inlining a module its key does not cover.
"""

from __future__ import annotations

import functools
from typing import Any

from glass_guidance.core.plugin import Registry
from glass_guidance.core.specialise import cacheable

__all__ = ["law_table", "law_index", "table_kernels", "dispatch_source"]


def law_table(laws: Registry[Any], stateful: bool) -> tuple[tuple[Any, bool], ...]:
    """``(kernel, has memory)`` of every law of the registry ``laws`` (the package's
    :data:`~glass_guidance.laws.base.LAWS`) whose kernel is the package's own, in name order.
    ``stateful``: each law's ``stateful_kernel`` where it has one (the simulator's signature),
    else every law's ``kernel`` (:meth:`~glass_guidance.laws.base.GuidanceLaw.command`'s)."""
    return _table(tuple(cls for _, cls in sorted(laws.items())), stateful)


@functools.cache
def _table(classes: tuple[Any, ...], stateful: bool) -> tuple[tuple[Any, bool], ...]:
    table = []
    for cls in classes:
        memory = stateful and cls.stateful_kernel is not None
        kernel = cls.stateful_kernel if memory else cls.kernel
        kernel = getattr(kernel, "__func__", kernel)
        if kernel is not None and cacheable(kernel):
            table.append((kernel, memory))
    return tuple(table)


def law_index(laws: Registry[Any], kernel: Any, stateful: bool) -> int:
    """Index of ``kernel`` in :func:`law_table` (``laws``, ``stateful``), or −1 if it is not
    there."""
    kernel = getattr(kernel, "__func__", kernel)
    for i, (k, _) in enumerate(law_table(laws, stateful)):
        if k is kernel:
            return i
    return -1


def table_kernels(laws: Registry[Any], stateful: bool) -> dict[str, Any]:
    """The bindings ``{"LAW0": kernel, ...}`` :func:`dispatch_source` calls."""
    return {f"LAW{i}": k for i, (k, _) in enumerate(law_table(laws, stateful))}


def dispatch_source(laws: Registry[Any], stateful: bool) -> str:
    """Python text of ``LAW_ID``: law ``law`` of :func:`law_table` (``laws``, ``stateful``),
    inlined.

    ``stateful``: ``LAW_ID(law, lp, cp, x, y, chi, speed, ideal, state) -> (chi_d, rate,
    state)``, a law without memory passing the state through; else ``LAW_ID(law, lp, cp, x,
    y, chi, speed, ideal) -> (chi_d, rate)``. An index outside the table commands NaN.
    """
    args = "lp, cp, x, y, chi, speed, ideal"
    state = ", state" if stateful else ""
    lines = ["import math", "import numba as nb", "", "",
             "@nb.njit(forceinline=True)", f"def LAW_ID(law, {args}{state}):"]
    for i, (_, memory) in enumerate(law_table(laws, stateful)):
        lines.append(f"    if law == {i}:")
        if memory:
            lines.append(f"        return LAW{i}({args}, state)")
        else:
            lines += [f"        chi_d, rate = LAW{i}({args})", f"        return chi_d, rate{state}"]
    lines.append(f"    return math.nan, math.nan{state}")
    return "\n".join(lines) + "\n"
