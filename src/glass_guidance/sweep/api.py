"""``run_sweep``: the Python API behind ``glass sweep``.

::

    from glass_guidance.sweep import load_sweep, run_sweep
    outcome = run_sweep(load_sweep("examples/sweep_mc.toml"), "out/mc")
    print(outcome.table_path, outcome.n_computed)
"""

from __future__ import annotations

import shutil
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from glass_guidance.core.interrupts import interrupts_outside_compiled_code, raise_if_interrupt
from glass_guidance.io.writers import FigureWarning, check_out_dir
from glass_guidance.sweep.executors import ChunkHook, check_scheduler, run_dask, run_local
from glass_guidance.sweep.spec import SweepError, SweepSpec
from glass_guidance.sweep.store import SweepStore

__all__ = ["run_sweep", "SweepOutcome", "DEFAULT_CHUNK_SIZE"]

DEFAULT_CHUNK_SIZE = 2000


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did and wrote.

    Attributes
    ----------
    n_runs, n_computed, n_chunks :
        Runs in the sweep, runs computed by this call (0 if everything was on disk), chunks
        computed by this call.
    wall_s : float
        Wall time of the computation [s] (excluding assembly, report and figures).
    """

    out: Path
    table_path: Path
    summary_path: Path | None
    n_runs: int
    n_computed: int
    n_chunks: int
    wall_s: float
    figures: list[Path] = field(default_factory=list)


@interrupts_outside_compiled_code()
def run_sweep(spec: SweepSpec, out: str | Path, *, scheduler: Any = None,
              chunk_size: int | None = None, workers: int | None = None,
              keep_timeseries: bool = False, progress: bool = True, report: bool = True,
              on_chunk: ChunkHook | None = None) -> SweepOutcome:
    """Run (or resume) a sweep into ``out``: chunks, ``runs.parquet``, ``summary.md``, figures.

    Parameters
    ----------
    spec : SweepSpec
        Validated sweep (:func:`~glass_guidance.sweep.load_sweep`).
    out : path
        Output directory; if it holds this sweep already, only missing chunks are computed.
    scheduler : str or distributed.Client, optional
        ``None``: this machine. ``tcp://HOST:PORT``, ``"local"`` or a ``Client``: Dask.
    chunk_size : int, optional
        Runs per chunk (unit of work, of atomic writing and of resuming).
    workers : int, optional
        Kernel threads (local) or ``LocalCluster`` processes (``scheduler="local"``).
    keep_timeseries : bool
        Also store every run's time series (``timeseries/``; memory and disk grow with it).
    progress : bool
        Show a progress bar with ETA.
    report : bool
        Write ``summary.md`` and the figures.
    on_chunk : callable, optional
        Called as ``on_chunk(start, stop)`` after each chunk is on disk.

    Raises
    ------
    SweepError
        Bad ``chunk_size``/``workers``/``scheduler``/``out`` (before anything is written), or
        another process is writing into ``out`` (``--out DIR: another glass sweep is writing
        there (pid N)``): one process at a time holds the directory's lock, until it returns.
    ValueError
        ``out`` cannot be created or written, or is not a directory.

    Notes
    -----
    Overlapping chunk files left in ``out`` by older crashes are repaired first
    (:meth:`SweepStore.repair`, with a ``ChunkRepairWarning``). If this call created ``out``
    and fails before a chunk is finished, it removes ``out`` again. A report or figure that
    cannot be written is a ``FigureWarning``: ``runs.parquet`` is complete either way.
    """
    if chunk_size is None:
        chunk_size = DEFAULT_CHUNK_SIZE
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise SweepError(f"--chunk-size: must be a positive integer (got {chunk_size!r})")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise SweepError(f"--workers: must be a positive integer (got {workers!r})")
    check_scheduler(scheduler)
    check_out_dir(out)
    store = SweepStore(out, spec, keep_timeseries)
    created = _missing_dirs(store.out)
    try:
        store.acquire()
        store.open()
        store.repair(chunk_size)
        return _run(spec, store, chunk_size, scheduler, workers, progress, report, on_chunk)
    except BaseException:
        # made by this call and nothing finished: leave no trace (only while holding the lock,
        # never under another process's feet)
        if created and store.locked and store.n_done() == 0:
            shutil.rmtree(created[-1], ignore_errors=True)
        raise
    finally:
        store.release()


def _missing_dirs(path: Path) -> list[Path]:
    """``path`` and its missing parents, innermost first (what ``mkdir -p`` would create)."""
    out = []
    while not path.exists() and path.parent != path:
        out.append(path)
        path = path.parent
    return out


def _run(spec: SweepSpec, store: SweepStore, chunk_size: int, scheduler: Any,
         workers: int | None, progress: bool, report: bool,
         on_chunk: ChunkHook | None) -> SweepOutcome:
    ranges = store.missing(chunk_size)
    t0 = time.perf_counter()
    if not ranges:
        n = 0
    elif scheduler is None:
        n = run_local(spec, store, ranges, workers=workers, progress=progress,
                      on_chunk=on_chunk)
    else:
        n = run_dask(spec, store, ranges, scheduler, workers=workers, progress=progress,
                     on_chunk=on_chunk)
    wall = time.perf_counter() - t0
    table = store.assemble()
    outcome = SweepOutcome(store.out, table, None, spec.n_runs, n, len(ranges), wall)
    if report:
        from glass_guidance.sweep.report import band_runs, write_report
        from glass_guidance.sweep.runner import compute_runs

        try:
            idx = band_runs(spec)
            series = (compute_runs(spec, idx, keep_timeseries=True).timeseries if idx.size
                      else None)
            outcome.summary_path, outcome.figures = write_report(spec, store, outcome, series)
        except (OSError, KeyboardInterrupt):
            raise
        except Exception as exc:  # noqa: BLE001 - a figure must never cost the table
            raise_if_interrupt(exc)
            msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            warnings.warn(f"summary.md/figures not written: {type(exc).__name__}"
                          f"{': ' + msg if msg else ''}; runs.parquet is complete",
                          FigureWarning, stacklevel=3)
    return outcome
