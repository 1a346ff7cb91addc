"""The built-in laws behind one branch on an index, so one compiled loop serves them all.

A template specialised on a law kernel (:mod:`glass_guidance.core.specialise`) compiles once
per kernel. Bound instead to every built-in law at once, with the law's index read at run time,
it compiles once for all of them: a process that flies or evaluates several laws (``glass
compare``, tuning, the reproduction's comparison) pays one compilation, not one per law. The
results are the same to the bit.

The table holds the laws the package itself defines and registers, whose kernels are the
package's own (:func:`~glass_guidance.core.specialise.cacheable`), each kernel once, in name
order: a user's registration never changes it, so an index read at run time always names the
law the table was compiled with. A law class defined elsewhere that flies a built-in kernel (a
subclass that inherits it) runs on that kernel's entry; any other law gets a template of its
own, the same dispatch over a table of one law (index 0), cached when the cache can key the
plug-in's sources (:func:`~glass_guidance.core.specialise.cacheable`), else compiled in memory,
so the compile cache never holds code inlining a module its key does not cover. Callers bind
the table's compiled dispatch into what they compile (:func:`law_dispatch`) and look indices up
in that same table (:func:`law_index`; :func:`command_index` for a law's plain ``kernel``).

The branch itself, ``LAW_ID``, is compiled once per table (:func:`law_dispatch`): a module of
its own, cached once per machine for the built-in table, and bound into every loop that flies
or evaluates a law (the integrators of every vehicle, :meth:`GuidanceLaw.command
<glass_guidance.laws.base.GuidanceLaw.command>`, the online update). It is ``forceinline``, so
LLVM still inlines it, and the law kernels in it, into each loop; Numba types and lowers the
laws once, not once per loop (on a cold cache that was 2.0–2.6 s a loop).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from glass_guidance.core.plugin import Registry
from glass_guidance.core.specialise import cacheable, specialise

__all__ = ["LawTable", "law_table", "law_index", "command_index", "table_kernels",
           "dispatch_source", "law_dispatch"]

_TEMPLATE = Path(__file__).with_name("dispatch_template.py")

#: ``((kernel, has memory), ...)``: what one dispatching loop is compiled with
LawTable = tuple[tuple[Any, bool], ...]

_PACKAGE = __name__.split(".")[0] + "."


def law_table(laws: Registry[Any], stateful: bool) -> LawTable:
    """``(kernel, has memory)`` of the package's own laws in the registry ``laws`` (the
    package's :data:`~glass_guidance.laws.base.LAWS`), each kernel once, in name order.
    ``stateful``: each law's ``stateful_kernel`` where it has one (the simulator's signature),
    else every law's ``kernel`` (:meth:`~glass_guidance.laws.base.GuidanceLaw.command`'s)."""
    return _table(_own(laws), stateful)


def _own(laws: Registry[Any]) -> tuple[Any, ...]:
    # the law classes of ``laws`` the package itself defines, in name order
    return tuple(cls for _, cls in sorted(laws.items())
                 if getattr(cls, "__module__", "").startswith(_PACKAGE))


@functools.cache
def _table(classes: tuple[Any, ...], stateful: bool) -> LawTable:
    table: list[tuple[Any, bool]] = []
    for cls in classes:
        memory = stateful and cls.stateful_kernel is not None
        kernel = cls.stateful_kernel if memory else cls.kernel
        kernel = getattr(kernel, "__func__", kernel)
        if kernel is not None and cacheable(kernel) and all(k is not kernel for k, _ in table):
            table.append((kernel, memory))
    return tuple(table)


def command_index(laws: Registry[Any], table: LawTable, kernel: Any) -> int:
    """Index in ``table`` (the stateful table of ``laws``, :func:`law_table` with
    ``stateful=True``) that serves a law's command kernel ``kernel`` (:attr:`GuidanceLaw.kernel
    <glass_guidance.laws.base.GuidanceLaw.kernel>`), or −1 if none does.

    A law without memory has ``kernel`` itself in the table. A law with memory has its
    ``stateful_kernel`` there, which with the state of a reset (0.0) must command what its
    ``kernel`` does (see :attr:`GuidanceLaw.stateful_kernel
    <glass_guidance.laws.base.GuidanceLaw.stateful_kernel>`); its entry serves ``kernel`` only
    when one class of the package declares both kernels itself (a subclass that replaces
    ``kernel`` but inherits the memory kernel is not paired with it), so one table serves the
    simulator and the command."""
    kernel = getattr(kernel, "__func__", kernel)
    index = law_index(table, kernel)
    if index >= 0:
        return index
    for cls in _own(laws):
        if cls.stateful_kernel is None or getattr(cls.kernel, "__func__", cls.kernel) \
                is not kernel:
            continue
        owners = [next((c for c in cls.__mro__ if attr in vars(c)), None)
                  for attr in ("kernel", "stateful_kernel")]
        if owners[0] is owners[1]:
            return law_index(table, cls.stateful_kernel)
    return -1


def law_index(table: LawTable, kernel: Any) -> int:
    """Index of ``kernel`` in ``table``, or −1 if it is not there."""
    kernel = getattr(kernel, "__func__", kernel)
    for i, (k, _) in enumerate(table):
        if k is kernel:
            return i
    return -1


def table_kernels(table: LawTable) -> dict[str, Any]:
    """The bindings ``{"LAW0": kernel, ...}`` that :func:`dispatch_source` calls."""
    return {f"LAW{i}": k for i, (k, _) in enumerate(table)}


def dispatch_source(table: LawTable) -> str:
    """Python text of ``LAW_ID(law, lp, cp, x, y, chi, speed, ideal, state) -> (chi_d, rate,
    state)``: law ``law`` of ``table``, inlined, a law without memory passing the state
    through. An index outside the table commands NaN. The text compiles with
    ``cache=CACHE``, the flag the bindings of a template set (the module of its own of
    :func:`law_dispatch`).
    """
    args = "lp, cp, x, y, chi, speed, ideal"
    lines = ["import math", "import numba as nb", "", "",
             "@nb.njit(forceinline=True, cache=CACHE)", f"def LAW_ID(law, {args}, state):"]
    for i, (_, memory) in enumerate(table):
        lines.append(f"    if law == {i}:")
        if memory:
            lines.append(f"        return LAW{i}({args}, state)")
        else:
            lines += [f"        chi_d, rate = LAW{i}({args})", "        return chi_d, rate, state"]
    lines.append("    return math.nan, math.nan, state")
    return "\n".join(lines) + "\n"


@functools.cache
def law_dispatch(table: LawTable) -> Any:
    """The compiled ``LAW_ID`` of ``table`` (:func:`dispatch_source`),
    built once per process: a module of its own, cached once per machine when every kernel of
    ``table`` is :func:`~glass_guidance.core.specialise.cacheable` (compiled in memory
    otherwise). Bound into a template as the
    kernel ``LAW_ID``; it is ``forceinline``, so LLVM inlines it into the loop that calls it."""
    return specialise(_TEMPLATE, table_kernels(table), dispatch_source(table))["LAW_ID"]
