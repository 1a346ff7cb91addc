"""The batch integrator: one compiled run loop per law × vehicle pair, compiled once per machine.

Fixed-step classical Runge–Kutta (RK4). Each run is integrated independently (slices of runs
go to a pool of threads, :func:`call_run_batch`), so a result never depends on how runs are
batched. Tube events (|e| = ε) are located inside the step by
:func:`glass_guidance.sim.events.tube_step` on the cubic Hermite interpolant of e(t) built from
e and ė at both ends of the step (ė from the exact state derivative), to ~1e-10 of the step.
The hot loop passes borrowed (not reference-counted) array views, see
:mod:`glass_guidance.sim.borrow`.

The run loop is :mod:`glass_guidance.sim.integrator_template`. :func:`batch_kernel` binds it to
one law and one vehicle: the kernels become compile-time constants, so Numba inlines the stages
and the law kernel into the loop (as arguments, first-class functions stayed calls and measured
1.6x slower per stage). When every kernel is importable by name, the bound template is written
as a module into the compile cache (:mod:`glass_guidance.core.jit_cache`) and compiled with
``cache=True``: a second process loads it instead of compiling. The cache is keyed on the
package's sources, so an edited kernel is never run stale. Kernels defined elsewhere (a test's
or a user's local function) get the same loop executed in memory, compiled once per process.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.util
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from glass_guidance.core import jit_cache
from glass_guidance.sim.compose import COMPOSE_SOURCE

__all__ = ["IntegratorKey", "integrator_key", "batch_kernel", "call_run_batch",
           "integrator_source"]

_TEMPLATE = Path(__file__).with_name("integrator_template.py")
_BEGIN = "# >>> bindings"
_END = "# <<< bindings"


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


def _template_body() -> str:
    text = _TEMPLATE.read_text()
    return text[text.index(_END) + len(_END):]


def _importable(fn: Any) -> tuple[str, str] | None:
    """``(module, name)`` of a compiled kernel importable by name, else None."""
    py = getattr(fn, "py_func", None)
    if py is None:
        return None
    mod, name = py.__module__, py.__qualname__
    if "<" in name or "." in name or mod == "__main__":
        return None
    try:
        found = getattr(importlib.import_module(mod), name, None)
    except ImportError:
        return None
    return (mod, name) if found is fn else None


def _bindings(key: IntegratorKey, cache: bool, names: dict[str, tuple[str, str]] | None) -> str:
    """The bindings block: the kernels (imported by name, or left to the namespace), the law's
    stateful signature, the composed right-hand side and the flags."""
    lines = []
    if names is not None:
        for var, (mod, name) in names.items():
            lines.append(f"from {mod} import {name} as {var}")
    lines += ["import numba as nb", "from glass_guidance.sim.kernel import _geometry, _no_geometry",
              f"CACHE = {cache}", f"STAGE_RATE = {key.stage_rate}",
              f"GEO = {'_geometry' if key.uses_geometry else '_no_geometry'}"]
    if key.stateful:
        lines.append("LAW_S = LAW")
    else:
        lines += ["", "",
                  "@nb.njit(inline='always')",
                  "def LAW_S(lp, cp, x, y, chi, speed, ideal, state):",
                  "    chi_d, rate = LAW(lp, cp, x, y, chi, speed, ideal)",
                  "    return chi_d, rate, state", ""]
    if key.rhs is None:
        lines += ["", COMPOSE_SOURCE.replace("cache=False", f"cache={cache}"), "RHS = rhs"]
    return "\n".join(lines) + "\n"


def integrator_source(key: IntegratorKey, cache: bool = True) -> str:
    """The template bound to ``key`` (kernels imported by name): the text of one integrator."""
    return _bindings(key, cache, _names(key)) + _template_body()


def _names(key: IntegratorKey) -> dict[str, tuple[str, str]] | None:
    kernels = {"LAW": key.law, "POSE": key.pose}
    if key.rhs is None:
        kernels.update(CTRL=key.controller, PLANT=key.plant)
    else:
        kernels["RHS"] = key.rhs
    names = {var: _importable(fn) for var, fn in kernels.items()}
    if any(v is None for v in names.values()):
        return None
    return names  # type: ignore[return-value]


def _load_cached(key: IntegratorKey) -> Any | None:
    """The integrator module from the compile cache (written on first use), or None."""
    root = jit_cache.cache_dir()
    names = _names(key)
    if root is None or names is None:
        return None
    text = integrator_source(key, cache=True)
    digest = hashlib.sha256(text.encode()).hexdigest()[:24]
    folder = root / "integrators"
    path = folder / f"integrator_{digest}.py"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if not path.exists():
            tmp = folder / f".{path.name}.{os.getpid()}.tmp"
            tmp.write_text(text)
            os.replace(tmp, path)  # atomic: concurrent processes write the same text
    except OSError:
        return None
    name = f"glass_guidance_integrator_{digest}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    sys.modules[name] = module
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    return module


def _in_memory(key: IntegratorKey) -> Any:
    """The integrator executed in memory (kernels bound as objects, compiled per process)."""
    namespace: dict[str, Any] = {"LAW": key.law, "POSE": key.pose, "RHS": key.rhs,
                                 "CTRL": key.controller, "PLANT": key.plant,
                                 "__name__": "glass_guidance_integrator_local"}
    code = _bindings(key, False, None) + _template_body()
    exec(compile(code, "<glass_guidance integrator>", "exec"), namespace)  # noqa: S102
    return namespace["run_batch"]


@functools.cache
def batch_kernel(key: IntegratorKey) -> Any:
    """The compiled batch integrator ``run_batch`` for ``key`` (built once per process)."""
    module = _load_cached(key)
    return module.run_batch if module is not None else _in_memory(key)


def _plain(fn: Any) -> Any:
    # ``law_object.kernel`` is a bound method (a Dispatcher is a descriptor): key on the
    # dispatcher itself, or every new law object would recompile the integrator
    return getattr(fn, "__func__", fn)


def integrator_key(law_kernel: Any, vehicle_type: type, *, stage_rate: bool = True,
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


def call_run_batch(key: IntegratorKey, ideal: bool, rate_native: float, *args: Any,
                   threads: int | None = None) -> None:
    """Run the integrator of ``key`` over slices of the runs on a pool of threads (the GIL is
    released).

    ``args`` are ``run_batch``'s arguments after ``ideal`` and ``rate_native``: ``lp, cp, vp,
    s0, eps, n_steps, dt, rec_every, do_rec, rec, t_ss, naux, met, aux_max, aux_min, aux_mean,
    aux_ss, n_done, noise_std, noise_seed, v_max`` (per-run arrays first in each). Runs are
    independent, so the split never changes a result.
    """
    from concurrent.futures import ThreadPoolExecutor

    (lp, cp, vp, s0, eps, n_steps, dt, rec_every, do_rec, rec, t_ss, naux, met, aux_max,
     aux_min, aux_mean, aux_ss, n_done, noise_std, noise_seed, v_max) = args
    run_batch = batch_kernel(key)
    n = s0.shape[0]
    threads = threads or min(os.cpu_count() or 1, 8)
    threads = max(1, min(threads, n))
    if threads == 1:
        run_batch(ideal, rate_native, *args)
        return
    bounds = np.linspace(0, n, threads + 1).astype(np.int64)

    def part(i: int) -> None:
        a, b = bounds[i], bounds[i + 1]
        run_batch(ideal, rate_native, lp[a:b], cp[a:b], vp[a:b], s0[a:b], eps[a:b], n_steps, dt,
                  rec_every, do_rec, rec[a:b] if do_rec else rec, t_ss, naux, met[a:b],
                  aux_max[a:b], aux_min[a:b], aux_mean[a:b], aux_ss[a:b], n_done[a:b],
                  noise_std[a:b], noise_seed[a:b], v_max[a:b])

    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(part, range(threads)))
