"""The vectorised batch path: runs advance in blocks, SIMD across runs.

:func:`call_batch` is what :func:`glass_guidance.sim.simulate.simulate_packed` calls: it runs
a batch on the vector path (:mod:`glass_guidance.sim.vector_template`, bound per law ×
vehicle × curve kind to the lane kernels of :mod:`glass_guidance.sim.vector_lanes` and compiled
once per machine through :func:`glass_guidance.core.specialise.specialise`) when the batch
allows it, and on the scalar path (:func:`glass_guidance.sim.integrator.call_run_batch`)
otherwise. The vector path covers:

* laws and vehicles whose kernels have lane kernels (:data:`~glass_guidance.sim.vector_lanes.
  LANES`): GLASS (corrected or paper sign, both directions) on the course loop (with or without
  feed-forward, command filter and wind) and on ideal kinematics;
* circles and ellipses (a batch with a Lamé curve runs scalar);
* no recorded time series, no measurement noise.

Runs that do not end ``ok`` on the vector path (the law undefined, the centre, a non-finite or
diverging state, an argument beyond the call-free maths' range) are run again on the scalar
path, which gives them their status and metrics; so every status keeps its meaning and every
``ok`` run's metrics agree with the scalar path's to the last bits of the elementary functions.
``$GLASS_GUIDANCE_VECTOR=off`` forces the scalar path (for comparisons).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.specialise import importable_name, specialise
from glass_guidance.geometry.kernels import CIRCLE
from glass_guidance.sim import integrator as _integrator
from glass_guidance.sim.vector_lanes import BLOCK, LANES, PARAM_SLOTS, POLAR_LANES

__all__ = ["VectorKey", "vector_plan", "block_kernel", "call_batch"]

_TEMPLATE = Path(__file__).with_name("vector_template.py")


@dataclass(frozen=True)
class VectorKey:
    """What one compiled vector integrator is specialised on (lane kernels and flags)."""

    law: Any
    pose: Any
    rhs: Any
    polar: Any
    stage_rate: bool
    ideal: bool
    n_law: int
    n_vehicle: int


@functools.cache
def block_kernel(key: VectorKey) -> Any:
    """The compiled ``run_blocks`` for ``key`` (built once per process, cached per machine)."""
    kernels = {"LAW": key.law, "POSE": key.pose, "RHS": key.rhs, "POLAR": key.polar}
    header = (f"STAGE_RATE = {key.stage_rate}\nIDEAL = {key.ideal}\nNL = {key.n_law}\n"
              f"NV = {key.n_vehicle}\nROUND = {key.polar is POLAR_LANES[CIRCLE]}\n")
    return specialise(_TEMPLATE, kernels, header)["run_blocks"]


def _name(fn: Any) -> str | None:
    found = importable_name(fn)
    return None if found is None else ".".join(found)


def vector_plan(key: _integrator.IntegratorKey, ideal: bool, rate_native: float,
                lp: NDArray[np.float64], cp: NDArray[np.float64], vp: NDArray[np.float64],
                record: bool, naux: int, noise_std: NDArray[np.float64]
                ) -> tuple[dict[int, VectorKey] | None, str]:
    """The vector keys of a batch by curve kind, or None and the reason it runs scalar."""
    if os.environ.get("GLASS_GUIDANCE_VECTOR", "").strip().lower() in ("off", "0", "scalar"):
        return None, "GLASS_GUIDANCE_VECTOR=off"
    if record:
        return None, "recording"
    if np.any(noise_std > 0.0):
        return None, "measurement noise"
    if rate_native or key.stateful or naux or key.rhs is None:
        return None, "law or vehicle without lane kernels"
    law = LANES.get(_name(key.law) or "")
    veh = LANES.get(_name(key.rhs) or "")
    if law is None or veh is None or _name(key.pose) != veh[0]:
        return None, "law or vehicle without lane kernels"
    if lp.shape[1] > 3 and np.any(lp[:, 3:] != 0.0):
        return None, "law parameters the lane kernel does not read (GLASS's known wind)"
    if max(lp.shape[1], vp.shape[1], cp.shape[1]) > PARAM_SLOTS:
        return None, "more packed parameters than the lane kernels' slots"
    kinds = np.unique(cp[:, 0])
    if not all(float(k) in POLAR_LANES for k in kinds):
        return None, "curve without a lane kernel (Lamé)"
    rows = list(veh[4])
    wind = bool(np.any(vp[:, rows] != 0.0))
    pose = veh[3] if wind else veh[2]
    return {int(k): VectorKey(law, pose, veh[1], POLAR_LANES[int(k)], bool(key.stage_rate),
                              bool(ideal), lp.shape[1], vp.shape[1]) for k in kinds}, ""


def _run_vector(vkey: VectorKey, lp: Any, cp: Any, vp: Any, s0: Any, eps: Any, v_max: Any,
                n_steps: int, dt: float, t_ss: float, met: Any, done: Any, redo: Any,
                threads: int) -> None:
    run_blocks = block_kernel(vkey)
    n = s0.shape[0]
    threads = max(1, min(threads, -(-n // BLOCK)))
    if threads == 1:
        run_blocks(lp, cp, vp, s0, eps, v_max, n_steps, dt, t_ss, met, done, redo)
        return
    from concurrent.futures import ThreadPoolExecutor

    blocks = -(-n // BLOCK)
    bounds = [min(n, BLOCK * (blocks * i // threads)) for i in range(threads + 1)]

    def part(i: int) -> None:
        a, b = bounds[i], bounds[i + 1]
        if b > a:
            run_blocks(lp[a:b], cp[a:b], vp[a:b], s0[a:b], eps[a:b], v_max[a:b], n_steps, dt,
                       t_ss, met[a:b], done[a:b], redo[a:b])

    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(part, range(threads)))


def call_batch(key: _integrator.IntegratorKey, ideal: bool, rate_native: float, *args: Any,
               threads: int | None = None) -> dict[str, Any]:
    """Run a batch on the vector path when it allows, else on the scalar path.

    Same arguments as :func:`glass_guidance.sim.integrator.call_run_batch`. Returns what ran:
    ``{"path": "vector" | "scalar", "scalar_runs": runs integrated on the scalar path,
    "why_scalar": the reason a batch ran scalar ("" for the vector path)}``.
    """
    (lp, cp, vp, s0, eps, n_steps, dt, rec_every, do_rec, rec, t_ss, naux, met, aux_max,
     aux_min, aux_mean, aux_ss, n_done, noise_std, noise_seed, v_max) = args
    n = s0.shape[0]
    nthreads = threads or min(os.cpu_count() or 1, 8)
    plan, why = vector_plan(key, ideal, rate_native, lp, cp, vp, do_rec, naux, noise_std)
    if plan is None:
        _integrator.call_run_batch(key, ideal, rate_native, *args, threads=threads)
        return {"path": "scalar", "scalar_runs": n, "why_scalar": why}
    redo = np.zeros(n, dtype=np.int64)
    kind = cp[:, 0]
    for k, vkey in plan.items():
        if len(plan) == 1:
            _run_vector(vkey, lp, cp, vp, s0, eps, v_max, n_steps, dt, t_ss, met, n_done, redo,
                        nthreads)
            continue
        idx = np.flatnonzero(kind == k)
        sub_met = met[idx]
        sub_done = n_done[idx]
        sub_redo = redo[idx]
        _run_vector(vkey, lp[idx], cp[idx], vp[idx], s0[idx], eps[idx], v_max[idx], n_steps,
                    dt, t_ss, sub_met, sub_done, sub_redo, nthreads)
        met[idx] = sub_met
        n_done[idx] = sub_done
        redo[idx] = sub_redo
    idx = np.flatnonzero(redo)
    if idx.size:  # the runs that left the ok path: the scalar path decides their status
        sub = [np.ascontiguousarray(a[idx]) for a in (met, aux_max, aux_min, aux_mean, aux_ss,
                                                      n_done)]
        _integrator.call_run_batch(
            key, ideal, rate_native, np.ascontiguousarray(lp[idx]),
            np.ascontiguousarray(cp[idx]), np.ascontiguousarray(vp[idx]),
            np.ascontiguousarray(s0[idx]), np.ascontiguousarray(eps[idx]), n_steps, dt,
            rec_every, do_rec, rec, t_ss, naux, *sub[:5], sub[5],
            np.ascontiguousarray(noise_std[idx]), np.ascontiguousarray(noise_seed[idx]),
            np.ascontiguousarray(v_max[idx]), threads=threads)
        for full, part in zip((met, aux_max, aux_min, aux_mean, aux_ss, n_done), sub,
                              strict=True):
            full[idx] = part
    return {"path": "vector", "scalar_runs": int(idx.size), "why_scalar": ""}
