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
* circles and ellipses (a batch with a Lamé curve runs scalar); about a circle, GLASS on a
  course loop that reads neither the law's rate nor a filtered command runs in the direction
  form of :data:`~glass_guidance.sim.vector_lanes.DIRECTION_LANES` (the same command, with
  fewer elementary functions);
* no recorded time series, no measurement noise;
* batches big enough to pay for the vector integrator's one-time compile: at least
  :data:`AUTO_MIN_RUN_STEPS` run-steps (runs × steps). The vector integrator of one law ×
  vehicle × curve kind takes 5–8 s to compile on a cold 2-core machine (once per machine;
  loaded in well under a second after that), on top of the scalar one, which every batch needs
  anyway for the runs that leave the ``ok`` path and which integrates that many run-steps in
  about a second.

Runs that do not end ``ok`` on the vector path (the law undefined, the centre, a non-finite or
diverging state, an argument beyond the call-free maths' range) are run again on the scalar
path, which gives them their status and metrics; so every status keeps its meaning and every
``ok`` run's metrics agree with the scalar path's to the last bits of the elementary functions.
``$GLASS_GUIDANCE_VECTOR`` chooses: ``auto`` (the default, the rules above), ``on`` (the vector
path for every batch it covers, whatever its size) or ``off`` (the scalar path, for
comparisons).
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
from glass_guidance.sim.integrator import slice_outputs, slice_runs
from glass_guidance.sim.kernel import RunInputs, RunOptions, RunOutputs
from glass_guidance.sim.vector_lanes import (
    BLOCK,
    DIRECTION_LANES,
    LANES,
    PARAM_SLOTS,
    POLAR_LANES,
)

__all__ = ["AUTO_MIN_RUN_STEPS", "VectorKey", "vector_plan", "block_kernel", "call_batch"]

#: Smallest batch (runs × steps) the ``auto`` mode sends to the vector path.
AUTO_MIN_RUN_STEPS = 2_000_000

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
    read_rate: bool = True  # the vehicle reads the law's rate (False: it is not computed)
    filtered: bool = True  # some run filters its command (False: the filter is left out)
    calm: bool = False  # no run has wind: the ground speed is the pose's (no square root)
    law_dir: Any = None  # the direction forms of law and vehicle (both or neither)
    rhs_dir: Any = None


@functools.cache
def block_kernel(key: VectorKey) -> Any:
    """The compiled ``run_blocks`` for ``key`` (built once per process, cached per machine)."""
    direct = key.law_dir is not None
    # without the direction forms their bindings repeat the plain lanes (compiled out)
    kernels = {"LAW": key.law, "POSE": key.pose, "RHS": key.rhs, "POLAR": key.polar,
               "LAW_DIR": key.law_dir if direct else key.law,
               "HEADING": key.rhs_dir[0] if direct else key.pose,
               "RHS_DIR": key.rhs_dir[1] if direct else key.rhs}
    header = (f"STAGE_RATE = {key.stage_rate}\nIDEAL = {key.ideal}\nNL = {key.n_law}\n"
              f"NV = {key.n_vehicle}\nROUND = {key.polar is POLAR_LANES[CIRCLE]}\n"
              f"READ_RATE = {key.read_rate}\nFILTERED = {key.filtered}\nCALM = {key.calm}\n"
              f"DIRECT = {direct}\n")
    return specialise(_TEMPLATE, kernels, header)["run_blocks"]


def _name(fn: Any) -> str | None:
    found = importable_name(fn)
    return None if found is None else ".".join(found)


def vector_plan(key: _integrator.IntegratorKey, opts: RunOptions, runs: RunInputs
                ) -> tuple[dict[int, VectorKey] | None, str]:
    """The vector keys of a batch by curve kind, or None and the reason it runs scalar."""
    lp, cp, vp = runs.lp, runs.cp, runs.vp
    mode = os.environ.get("GLASS_GUIDANCE_VECTOR", "").strip().lower()
    if mode in ("off", "0", "scalar"):
        return None, "GLASS_GUIDANCE_VECTOR=off"
    if opts.do_rec:
        return None, "recording"
    if np.any(runs.noise_std > 0.0):
        return None, "measurement noise"
    if opts.rate_native or key.stateful or opts.naux or key.rhs is None:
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
    # what it covers, but too small to pay for the compile (checked last: the reasons above
    # name what the vector path lacks)
    size = runs.s0.shape[0] * (opts.n_steps + 1)
    if mode not in ("on", "1", "vector") and size < AUTO_MIN_RUN_STEPS:
        return None, (f"small batch ({size:,} run-steps < {AUTO_MIN_RUN_STEPS:,}: the vector "
                      "integrator's compile would not pay)")
    rows = list(veh[4])
    wind = bool(np.any(vp[:, rows] != 0.0))
    pose = veh[3] if wind else veh[2]
    filtered = veh[5](vp)
    # the law's rate is left out when the vehicle does not read it (the integrator key's
    # stage_rate) and it is finite whenever the course is (a circle, parameters of sane
    # magnitude): the scalar path stops a run on a non-finite rate, read or not
    read_rate = key.stage_rate or not bool(np.all(np.abs(lp) < 1e50)
                                          and np.all(np.abs(vp) < 1e50))
    # the law's shorter forms about a circle without the rate (the angle form's shortcut, the
    # direction form) hold only for the runs the law's predicate accepts
    law_dir = DIRECTION_LANES.get(_name(key.law) or "")
    read_rate = read_rate or (law_dir is not None and not law_dir[1](lp))
    law_form = None if law_dir is None else law_dir[0]
    keys = {}
    for k in kinds:
        reads_rate = read_rate or int(k) != CIRCLE
        # the direction forms: a circle, a vehicle reading neither rate nor filter
        direct = not (reads_rate or filtered or opts.ideal)
        rhs_dir = DIRECTION_LANES.get(_name(key.rhs) or "") if direct else None
        both = direct and law_form is not None and rhs_dir is not None
        keys[int(k)] = VectorKey(law, pose, veh[1], POLAR_LANES[int(k)], bool(key.stage_rate),
                                 bool(opts.ideal), lp.shape[1], vp.shape[1], reads_rate,
                                 filtered, not wind, law_form if both else None,
                                 rhs_dir if both else None)
    return keys, ""


def _run_vector(vkey: VectorKey, opts: RunOptions, runs: RunInputs, out: RunOutputs,
                redo: NDArray[np.int64], threads: int) -> None:
    run_blocks = block_kernel(vkey)
    n = runs.s0.shape[0]
    threads = max(1, min(threads, -(-n // BLOCK)))
    if threads == 1:
        run_blocks(opts, runs, out, redo)
        return
    from concurrent.futures import ThreadPoolExecutor

    blocks = -(-n // BLOCK)
    bounds = [min(n, BLOCK * (blocks * i // threads)) for i in range(threads + 1)]

    def part(i: int) -> None:
        a, b = bounds[i], bounds[i + 1]
        if b > a:
            run_blocks(opts, slice_runs(runs, a, b), slice_outputs(out, a, b, False),
                       redo[a:b])

    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(part, range(threads)))


def _take_runs(runs: RunInputs, idx: NDArray[np.intp]) -> RunInputs:
    # the runs ``idx`` of a batch (contiguous copies)
    return RunInputs(*(np.ascontiguousarray(x[idx]) for x in runs))


def _take_outputs(out: RunOutputs, idx: NDArray[np.intp]) -> RunOutputs:
    # the rows ``idx`` of the outputs (copies; the record is never per run on the vector path)
    return out._replace(**{name: np.ascontiguousarray(getattr(out, name)[idx])
                           for name in RunOutputs._fields[:-1]})


def _put_outputs(out: RunOutputs, idx: NDArray[np.intp], part: RunOutputs) -> None:
    # write the rows of ``part`` back into rows ``idx`` of ``out``
    for full, rows in zip(out[:-1], part[:-1], strict=True):
        full[idx] = rows


def call_batch(key: _integrator.IntegratorKey, opts: RunOptions, runs: RunInputs,
               out: RunOutputs, *, threads: int | None = None) -> dict[str, Any]:
    """Run a batch on the vector path when it allows, else on the scalar path.

    Same arguments as :func:`glass_guidance.sim.integrator.call_run_batch`. Returns what ran:
    ``{"path": "vector" | "scalar", "scalar_runs": runs integrated on the scalar path,
    "why_scalar": the reason a batch ran scalar ("" for the vector path)}``.
    """
    n = runs.s0.shape[0]
    nthreads = threads or _integrator.default_threads()
    plan, why = vector_plan(key, opts, runs)
    if plan is None:
        _integrator.call_run_batch(key, opts, runs, out, threads=threads)
        return {"path": "scalar", "scalar_runs": n, "why_scalar": why}
    redo = np.zeros(n, dtype=np.int64)
    kind = runs.cp[:, 0]
    for k, vkey in plan.items():
        if len(plan) == 1:
            _run_vector(vkey, opts, runs, out, redo, nthreads)
            continue
        idx = np.flatnonzero(kind == k)
        sub_out = _take_outputs(out, idx)
        sub_redo = redo[idx]
        _run_vector(vkey, opts, _take_runs(runs, idx), sub_out, sub_redo, nthreads)
        _put_outputs(out, idx, sub_out)
        redo[idx] = sub_redo
    idx = np.flatnonzero(redo)
    if idx.size:  # the runs that left the ok path: the scalar path decides their status
        sub_out = _take_outputs(out, idx)
        _integrator.call_run_batch(key, opts, _take_runs(runs, idx), sub_out, threads=threads)
        _put_outputs(out, idx, sub_out)
    return {"path": "vector", "scalar_runs": int(idx.size), "why_scalar": ""}
