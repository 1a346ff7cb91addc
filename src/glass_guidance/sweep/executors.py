"""Executors: who computes the missing chunks.

* :func:`run_local` — this machine: chunks one after the other, each a vectorised batch spread
  over the cores by the compiled kernel (``workers`` = number of kernel threads).
* :func:`run_dask` — a Dask cluster: each chunk is one task; results stream back to this
  process, which writes them (workers need no shared filesystem). At most a few chunks per
  worker thread are in flight, so memory stays flat however many runs there are.

Both write every finished chunk atomically as soon as it arrives; an interruption loses only the
chunks in flight.
"""

from __future__ import annotations

import os
import socket
from collections.abc import Callable
from typing import Any

import numpy as np

from glass_guidance.sweep.runner import compute_runs
from glass_guidance.sweep.spec import SweepError, SweepSpec
from glass_guidance.sweep.store import SweepStore

__all__ = ["run_local", "run_dask", "compute_chunk", "check_scheduler"]

ChunkHook = Callable[[int, int], None]


_SCHEMES = ("tcp", "tls", "ucx", "inproc", "ws", "wss")


def check_scheduler(scheduler: Any, timeout: float = 5.0) -> None:
    """Reject a bad ``--scheduler`` before anything is written.

    ``None`` and a ``distributed.Client`` pass; ``"local"`` needs ``distributed``;
    ``SCHEME://HOST:PORT`` needs a known scheme, and for ``tcp://`` a scheduler that accepts a
    connection within ``timeout`` seconds.

    Raises
    ------
    SweepError
        One line naming ``--scheduler``.
    """
    if scheduler is None:
        return
    try:
        import distributed
    except ImportError:  # pragma: no cover
        raise SweepError("--scheduler: needs dask[distributed] (pip install "
                         "'glass-guidance[dask]')") from None
    if isinstance(scheduler, distributed.Client) or scheduler == "local":
        return
    want = "expected tcp://HOST:PORT or 'local'"
    if not isinstance(scheduler, str) or "://" not in scheduler:
        raise SweepError(f"--scheduler: {want}, got {scheduler!r}")
    scheme, _, rest = scheduler.partition("://")
    if scheme not in _SCHEMES:
        raise SweepError(f"--scheduler: unknown protocol {scheme!r} in {scheduler!r} ({want})")
    if scheme != "tcp":
        return
    rest = rest.rstrip("/")
    host, sep, port = rest.rpartition(":")
    if not sep or "]" in port:  # no port: Dask's default scheduler port
        host, port = rest, "8786"
    host = host.strip("[]")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise SweepError(f"--scheduler: {want}, got {scheduler!r}")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise SweepError(f"--scheduler: cannot connect to {scheduler} "
                         f"({exc.strerror or exc})") from None


def compute_chunk(spec: SweepSpec, start: int, stop: int, keep_timeseries: bool = False
                  ) -> tuple[int, int, Any, Any]:
    """Compute runs [start, stop): the Dask task (a plain, picklable function).

    Uses as many kernel threads as the Dask worker has (so a cluster is not oversubscribed).
    """
    threads = None
    try:
        from distributed import get_worker

        w = get_worker()
        threads = int(getattr(w, "nthreads", None) or w.state.nthreads)
    except (ImportError, ValueError, AttributeError):
        pass
    res = compute_runs(spec, np.arange(start, stop), keep_timeseries, threads=threads)
    return start, stop, res.table, res.timeseries


def _bar(spec: SweepSpec, store: SweepStore, progress: bool) -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=spec.n_runs, initial=store.n_done(), unit="run", disable=not progress,
                desc=spec.name, dynamic_ncols=True, smoothing=0.05)


def run_local(spec: SweepSpec, store: SweepStore, ranges: list[tuple[int, int]], *,
              workers: int | None = None, progress: bool = True,
              on_chunk: ChunkHook | None = None) -> int:
    """Compute ``ranges`` here; returns the number of runs computed."""
    if workers is not None and workers < 1:
        raise SweepError(f"--workers: must be >= 1 (got {workers})")
    done = 0
    bar = _bar(spec, store, progress)
    try:
        for a, b in ranges:
            res = compute_runs(spec, np.arange(a, b), store.keep_timeseries, threads=workers)
            store.write_chunk(a, b, res.table, res.timeseries)
            done += b - a
            bar.update(b - a)
            if on_chunk is not None:
                on_chunk(a, b)
    finally:
        bar.close()
    return done


def run_dask(spec: SweepSpec, store: SweepStore, ranges: list[tuple[int, int]], scheduler: Any,
             *, workers: int | None = None, progress: bool = True,
             on_chunk: ChunkHook | None = None, max_in_flight: int | None = None) -> int:
    """Compute ``ranges`` as Dask tasks on ``scheduler``.

    Parameters
    ----------
    scheduler : str or distributed.Client
        ``tcp://HOST:PORT`` of a running scheduler, ``"local"`` to start a
        ``LocalCluster`` with ``workers`` single-threaded processes, or a ``Client``.
    """
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:  # pragma: no cover
        raise SweepError("--scheduler: needs dask[distributed] (pip install "
                         "'glass-guidance[dask]')") from None
    cluster = None
    own = not isinstance(scheduler, Client)
    if isinstance(scheduler, Client):
        client = scheduler
    elif scheduler == "local":
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        if not (isinstance(scheduler, str) and "://" in scheduler):
            raise SweepError(f"--scheduler: expected tcp://HOST:PORT or 'local', got "
                             f"{scheduler!r}")
        try:
            client = Client(scheduler, timeout="20s")
        except OSError as exc:
            raise SweepError(f"--scheduler: cannot connect to {scheduler} ({exc})") from None
    done = 0
    bar = _bar(spec, store, progress)
    todo = iter(ranges)
    futures = []
    try:
        nthreads = sum(client.nthreads().values()) or 1
        window = max_in_flight or max(2, 2 * nthreads)
        digest = spec.digest()[:16]
        ac = as_completed()

        def submit() -> bool:
            nxt = next(todo, None)
            if nxt is None:
                return False
            a, b = nxt
            f = client.submit(compute_chunk, spec, a, b, store.keep_timeseries,
                              key=f"glass-sweep-{digest}-{a}-{b}", pure=False, retries=1)
            futures.append(f)
            ac.add(f)
            return True

        for _ in range(window):
            if not submit():
                break
        for fut in ac:
            a, b, table, ts = fut.result()
            store.write_chunk(a, b, table, ts)
            fut.release()
            done += b - a
            bar.update(b - a)
            if on_chunk is not None:
                on_chunk(a, b)
            submit()
    finally:
        bar.close()
        for f in futures:
            if not f.done():
                f.cancel()
        if own:
            client.close()
        if cluster is not None:
            cluster.close()
    return done
