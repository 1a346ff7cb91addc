"""The batch integrator: one compiled run loop per vehicle for every built-in law, compiled once
per machine.

Fixed-step classical Runge–Kutta (RK4). Each run is integrated independently (slices of runs
go to a pool of threads, :func:`call_run_batch`), so a result never depends on how runs are
batched. Tube events (|e| = ε) are located inside the step by
:func:`glass_guidance.sim.events.tube_step` on the cubic Hermite interpolant of e(t) built from
e and ė at both ends of the step (ė from the exact state derivative), to ~1e-10 of the step.
The hot loop passes borrowed (not reference-counted) array views, see
:mod:`glass_guidance.sim.borrow`.

The run loop is :mod:`glass_guidance.sim.integrator_template` (``run_batch(opts, runs, out)``:
a :class:`~glass_guidance.sim.kernel.RunOptions`, :class:`~glass_guidance.sim.kernel.RunInputs`
and :class:`~glass_guidance.sim.kernel.RunOutputs`). :func:`batch_kernel` binds it to
one vehicle and to the built-in laws (:mod:`glass_guidance.laws.dispatch`; the law's index is
read at run time from :attr:`RunOptions.law <glass_guidance.sim.kernel.RunOptions.law>`), or to
one plug-in law:
the kernels become compile-time constants, so they are inlined into the loop (Numba inlines the
law kernels into the shared dispatch, :func:`~glass_guidance.laws.dispatch.law_dispatch`, and
LLVM the dispatch and the stages into the loop; as arguments, first-class functions stayed
calls and measured 1.6x slower per stage).
One integrator per vehicle, not per law × vehicle pair, because a process that flies several
laws on a vehicle (``glass compare``, the reproduction's comparison, tuning) then compiles
once (``benchmarks/bench_start.py --cold`` prints each law's first result on a fresh cache);
the results are equal to the bit to those of one integrator per pair. When every kernel is
importable by name, the bound template is written as a module into the compile cache
(:mod:`glass_guidance.core.jit_cache`) and compiled with ``cache=True``: a second process loads
it instead of compiling. The cache is keyed on the sources compiled code depends on
(:func:`~glass_guidance.core.jit_cache.compiled_sources`), so an edited kernel is never run
stale. A plug-in's kernels (a user's module or script) compiled with ``cache=True`` are
cached the same way, the text naming the hash of the plug-in's sources and the local modules
they import (:mod:`glass_guidance.core.plugin_sources`); kernels the cache cannot key (a
closure, a notebook's, one without ``cache=True``) get the same loop executed in memory,
compiled once per process (:func:`~glass_guidance.core.specialise.cacheable`).
"""

from __future__ import annotations

import dataclasses
import functools
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from glass_guidance.core.specialise import bound_source, caches, specialise
from glass_guidance.laws.base import LAWS
from glass_guidance.laws.dispatch import law_dispatch, law_index, law_table
from glass_guidance.sim.compose import COMPOSE_SOURCE
from glass_guidance.sim.kernel import RunInputs, RunOptions, RunOutputs

__all__ = ["IntegratorKey", "integrator_key", "batch_kernel", "call_run_batch",
           "integrator_source", "slice_runs", "slice_outputs", "compiled_key", "prepare",
           "default_threads"]

_TEMPLATE = Path(__file__).with_name("integrator_template.py")


@dataclass(frozen=True)
class IntegratorKey:
    """What one compiled integrator is specialised on.

    Attributes
    ----------
    law : Dispatcher or tuple
        The law kernel (its ``stateful_kernel`` when ``stateful``); in a compiled key
        (:func:`compiled_key`), the table of law kernels the integrator dispatches on.
    pose : Dispatcher
        The vehicle's pose kernel.
    rhs : Dispatcher or None
        The vehicle's fused right-hand side, or None when it is composed of
        ``controller`` and ``plant`` (:mod:`glass_guidance.sim.compose`).
    controller, plant : Dispatcher or None
        The vehicle's controller and plant kernels.
    uses_geometry : bool
        Inner stages fill the standoff geometry of ``u`` (vehicles that read it).
    stage_rate : bool
        Inner stages pass the command's rate (True: the law is rate-native or some vehicle of
        the batch reads the rate, see :meth:`Vehicle.reads_command_rate`; False: inner stages
        pass 0 and check only the command for NaN). A compile-time flag of an integrator
        specialised on one law, a run-time one (:attr:`RunOptions.stage_rate
        <glass_guidance.sim.kernel.RunOptions.stage_rate>`) of the integrator for every
        built-in law.
    stateful : bool
        The law kernel carries one scalar of memory (committed at step ends).
    """

    law: Any
    pose: Any
    rhs: Any
    controller: Any = None
    plant: Any = None
    uses_geometry: bool = True
    stage_rate: bool = True
    stateful: bool = False


def compiled_key(key: IntegratorKey) -> tuple[IntegratorKey, int]:
    """The integrator ``key`` runs on and the law's index in it; the compiled key's ``law`` is
    the table of law kernels it dispatches on. For a built-in law: the vehicle's integrator for
    every built-in law (:func:`~glass_guidance.laws.dispatch.law_table`; the command's rate a
    run-time flag). Else an integrator for that one law (a table of one, index 0)."""
    table = law_table(LAWS, stateful=True)
    index = law_index(table, key.law)
    if index >= 0:
        return dataclasses.replace(key, law=table, stage_rate=True, stateful=False), index
    return dataclasses.replace(key, law=((key.law, key.stateful),)), 0


def _kernels(key: IntegratorKey) -> dict[str, Any]:
    # key: a compiled key (its law a table)
    kernels = {"LAW_ID": law_dispatch(key.law), "POSE": key.pose}
    if key.rhs is None:
        kernels.update(CTRL=key.controller, PLANT=key.plant)
    else:
        kernels["RHS"] = key.rhs
    return kernels


def _header(key: IntegratorKey) -> str:
    """The bindings after the kernels of a compiled key: the flags and the composed right-hand
    side (the dispatch on its table of laws is a kernel, :func:`law_dispatch`)."""
    lines = [f"STAGE_RATE = {key.stage_rate}", f"USES_GEOMETRY = {key.uses_geometry}"]
    if key.rhs is None:
        lines += ["", "import numba as nb", COMPOSE_SOURCE.replace("cache=False", "cache=CACHE"),
                  "RHS = rhs"]
    return "\n".join(lines) + "\n"


def integrator_source(key: IntegratorKey, cache: bool = True) -> str:
    """The template bound to ``key`` (after :func:`compiled_key`): the text of one integrator.

    ``cache``: the text of the cached module, its kernels imported by name (the law dispatch
    from its own cached module, :func:`~glass_guidance.laws.dispatch.law_dispatch`), when every
    kernel can be cached (:func:`~glass_guidance.core.specialise.caches`); otherwise, or if
    False, the text run in memory, the kernels left to its namespace.
    """
    key = compiled_key(key)[0]
    kernels = _kernels(key)
    return bound_source(_TEMPLATE, kernels, _header(key), cache and caches(kernels))


def batch_kernel(key: IntegratorKey) -> Any:
    """The compiled batch integrator ``run_batch`` ``key`` runs on (built once per process).

    It reads the law's index from its options: pass it those of :func:`prepare` (left at −1,
    every run would be "infeasible")."""
    return _compiled_kernel(compiled_key(key)[0])


@functools.cache
def _compiled_kernel(key: IntegratorKey) -> Any:
    return specialise(_TEMPLATE, _kernels(key), _header(key))["run_batch"]


def prepare(key: IntegratorKey, opts: RunOptions) -> tuple[Any, RunOptions]:
    """The compiled integrator ``key`` runs on and ``opts`` with what it reads at run time (the
    law's index and the stage-rate flag), from one look-up, so the two agree."""
    compiled, index = compiled_key(key)
    return _compiled_kernel(compiled), opts._replace(law=index, stage_rate=key.stage_rate)


def _plain(fn: Any) -> Any:
    # ``law_object.kernel`` is a bound method (a Dispatcher is a descriptor): key on the
    # dispatcher itself, or every new law object would recompile the integrator
    return getattr(fn, "__func__", fn)


def integrator_key(law_kernel: Any, vehicle_type: Any, *, stage_rate: bool = True,
                   stateful: bool = False) -> IntegratorKey:
    """The :class:`IntegratorKey` of a law kernel flown by ``vehicle_type``."""
    ctrl = getattr(vehicle_type, "controller_kernel", None)
    plant = getattr(vehicle_type, "plant_kernel", None)
    if (ctrl is None) != (plant is None):
        raise TypeError(f"{vehicle_type.__name__} declares only one of controller_kernel and "
                        "plant_kernel")
    rhs = None if ctrl is not None else _plain(vehicle_type.rhs_kernel)
    return IntegratorKey(_plain(law_kernel), _plain(vehicle_type.pose_kernel), rhs,
                         None if ctrl is None else _plain(ctrl),
                         None if plant is None else _plain(plant),
                         bool(vehicle_type.uses_geometry), bool(stage_rate), bool(stateful))


def slice_runs(runs: RunInputs, a: int, b: int) -> RunInputs:
    """Runs ``a:b`` of a batch's inputs (views)."""
    return RunInputs(*(x[a:b] for x in runs))


def slice_outputs(out: RunOutputs, a: int, b: int, do_rec: bool) -> RunOutputs:
    """Rows ``a:b`` of a batch's outputs (views; the record only when recording)."""
    rows = {name: getattr(out, name)[a:b] for name in RunOutputs._fields[:-1]}
    return out._replace(**rows, rec=out.rec[a:b] if do_rec else out.rec)


@functools.cache
def default_threads() -> int:
    """Worker threads of a batch when none are asked for: one per core, at most 8 (asked
    once per process: ``os.cpu_count`` reads a file each time)."""
    return min(os.cpu_count() or 1, 8)


def call_run_batch(key: IntegratorKey, opts: RunOptions, runs: RunInputs, out: RunOutputs, *,
                   threads: int | None = None) -> None:
    """Run the integrator of ``key`` over slices of the runs on a pool of threads (the GIL is
    released).

    ``opts`` holds what the runs share, ``runs`` their inputs and ``out`` the arrays their
    results are written to (:mod:`glass_guidance.sim.kernel`). Runs are independent, so the
    split never changes a result.
    """
    from concurrent.futures import ThreadPoolExecutor

    run_batch, opts = prepare(key, opts)
    n = runs.s0.shape[0]
    threads = max(1, min(threads or default_threads(), n))
    if threads == 1:
        run_batch(opts, runs, out)
        return
    bounds = np.linspace(0, n, threads + 1).astype(np.int64)

    def part(i: int) -> None:
        a, b = bounds[i], bounds[i + 1]
        run_batch(opts, slice_runs(runs, a, b), slice_outputs(out, a, b, opts.do_rec))

    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(part, range(threads)))
