"""The batch integrator: one compiled run loop per law × vehicle pair, compiled once per machine.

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
one law and one vehicle: the kernels become compile-time constants, so Numba inlines the stages
and the law kernel into the loop (as arguments, first-class functions stayed calls and measured
1.6x slower per stage). When every kernel is importable by name, the bound template is written
as a module into the compile cache (:mod:`glass_guidance.core.jit_cache`) and compiled with
``cache=True``: a second process loads it instead of compiling. The cache is keyed on the
sources compiled code depends on (:func:`~glass_guidance.core.jit_cache.compiled_sources`), so an
edited kernel is never run stale. Kernels defined outside the package (a user's plug-in, a
test's or a script's function) get the same loop executed in memory, compiled once per process
(:func:`~glass_guidance.core.specialise.cacheable`).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from glass_guidance.core.specialise import bound_source, specialise
from glass_guidance.laws.base import stateful_law_source
from glass_guidance.sim.compose import COMPOSE_SOURCE
from glass_guidance.sim.kernel import RunInputs, RunOptions, RunOutputs

__all__ = ["IntegratorKey", "integrator_key", "batch_kernel", "call_run_batch",
           "integrator_source", "slice_runs", "slice_outputs"]

_TEMPLATE = Path(__file__).with_name("integrator_template.py")


@dataclass(frozen=True)
class IntegratorKey:
    """What one compiled integrator is specialised on.

    Attributes
    ----------
    law : Dispatcher
        The law kernel (its ``stateful_kernel`` when ``stateful``).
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
        Inner stages pass the command's rate (False: some vehicle of the batch reads it, see
        :meth:`Vehicle.reads_command_rate`; then inner stages check only the command for NaN).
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


def _kernels(key: IntegratorKey) -> dict[str, Any]:
    kernels = {"LAW": key.law, "POSE": key.pose}
    if key.rhs is None:
        kernels.update(CTRL=key.controller, PLANT=key.plant)
    else:
        kernels["RHS"] = key.rhs
    return kernels


def _header(key: IntegratorKey) -> str:
    """The bindings after the kernels: the law's stateful signature, the composed right-hand
    side and the flags."""
    lines = ["import numba as nb", "from glass_guidance.sim.kernel import _geometry, _no_geometry",
             f"STAGE_RATE = {key.stage_rate}",
             f"GEO = {'_geometry' if key.uses_geometry else '_no_geometry'}"]
    lines += ["", stateful_law_source(key.stateful)]
    if key.rhs is None:
        lines += ["", COMPOSE_SOURCE.replace("cache=False", "cache=CACHE"), "RHS = rhs"]
    return "\n".join(lines) + "\n"


def integrator_source(key: IntegratorKey, cache: bool = True) -> str:
    """The template bound to ``key``: the text of one integrator."""
    return bound_source(_TEMPLATE, _kernels(key), _header(key), cache)


@functools.cache
def batch_kernel(key: IntegratorKey) -> Any:
    """The compiled batch integrator ``run_batch`` for ``key`` (built once per process)."""
    return specialise(_TEMPLATE, _kernels(key), _header(key))["run_batch"]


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


def call_run_batch(key: IntegratorKey, opts: RunOptions, runs: RunInputs, out: RunOutputs, *,
                   threads: int | None = None) -> None:
    """Run the integrator of ``key`` over slices of the runs on a pool of threads (the GIL is
    released).

    ``opts`` holds what the runs share, ``runs`` their inputs and ``out`` the arrays their
    results are written to (:mod:`glass_guidance.sim.kernel`). Runs are independent, so the
    split never changes a result.
    """
    from concurrent.futures import ThreadPoolExecutor

    run_batch = batch_kernel(key)
    n = runs.s0.shape[0]
    threads = threads or min(os.cpu_count() or 1, 8)
    threads = max(1, min(threads, n))
    if threads == 1:
        run_batch(opts, runs, out)
        return
    bounds = np.linspace(0, n, threads + 1).astype(np.int64)

    def part(i: int) -> None:
        a, b = bounds[i], bounds[i + 1]
        run_batch(opts, slice_runs(runs, a, b), slice_outputs(out, a, b, opts.do_rec))

    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(part, range(threads)))
