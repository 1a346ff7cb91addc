"""On-disk state of a sweep: manifest, one atomically written Parquet file per finished chunk,
and the assembled table.

Layout of ``OUT``::

    sweep.json                          manifest (spec, digest, number of runs)
    .glass-sweep.lock                   exclusive lock of the process writing (holds its pid)
    chunks/runs-<start>-<stop>.parquet  rows of runs [start, stop), written temp + rename
    timeseries/ts-<start>-<stop>.parquet  (only with keep_timeseries) written before its chunk
    runs.parquet                        every run exactly once, sorted by run index

A chunk file exists only once complete, so after Ctrl-C or ``kill -9`` the finished chunks are
exactly the files present; a rerun computes the complement (whatever the chunk size). A series
file without its chunk file (killed between the two writes) is deleted when the store is opened
again, so the series of a resumed sweep never hold a run twice.

One process at a time writes into ``OUT``: :meth:`SweepStore.acquire` takes an exclusive
``flock`` on ``OUT/.glass-sweep.lock`` (released when the process ends, however it ends, so a
``kill -9`` leaves no stale lock); a second process is refused with one line naming the pid.
Overlapping chunk files (left by two processes with different chunk sizes before the lock
existed, or by older versions) are repaired when the store is opened for a run
(:meth:`SweepStore.repair`): one set of chunks covering each run at most once is kept,
preferring the current chunk size, and the others are deleted (their runs are either in the
kept chunks or recomputed).
"""

from __future__ import annotations

import json
import os
import re
import warnings
from bisect import bisect_right
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from glass_guidance.io.writers import GlassWarning, atomic_write, write_json
from glass_guidance.sweep.spec import SweepError, SweepSpec

__all__ = ["SweepStore", "missing_ranges", "select_chunks", "ChunkRepairWarning", "LOCK_NAME"]

#: lock file inside ``OUT`` (``flock``; its text is the pid of the holder)
LOCK_NAME = ".glass-sweep.lock"

_CHUNK_RE = re.compile(r"^runs-(\d{10})-(\d{10})\.parquet$")
_TS_RE = re.compile(r"^ts-(\d{10})-(\d{10})\.parquet$")
MANIFEST_VERSION = 1


def missing_ranges(done: list[tuple[int, int]], n: int, chunk_size: int
                   ) -> list[tuple[int, int]]:
    """Split the complement of the ``done`` ranges in [0, n) into chunks of ≤ ``chunk_size``."""
    out: list[tuple[int, int]] = []
    pos = 0
    for a, b in sorted(done) + [(n, n)]:
        while pos < a:
            stop = min(a, pos + chunk_size)
            out.append((pos, stop))
            pos = stop
        pos = max(pos, b)
    return out


class ChunkRepairWarning(GlassWarning):
    """Overlapping chunk files were found and some were dropped (their runs are recomputed
    or held by the kept chunks)."""


def select_chunks(ranges: list[tuple[int, int]], chunk_size: int | None = None
                  ) -> list[tuple[int, int]]:
    """Non-overlapping subset of the run ranges ``[a, b)`` that covers the most runs.

    Among the subsets covering the most runs, the one with the most ranges of length
    ``chunk_size`` (the current chunk size), then the fewest ranges, is chosen (weighted
    interval scheduling, O(m log m)). Returned sorted.
    """
    rs = sorted(set(ranges), key=lambda r: (r[1], r[0]))
    if not rs:
        return []
    ends = [b for _, b in rs]
    # best[i]: (covered runs, ranges of the current size, -ranges) using the first i ranges
    best: list[tuple[int, int, int]] = [(0, 0, 0)]
    take: list[bool] = []
    for i, (a, b) in enumerate(rs):
        j = bisect_right(ends, a, 0, i)  # ranges 0..j-1 end at or before a
        prev = best[j]
        with_it = (prev[0] + b - a, prev[1] + (b - a == chunk_size), prev[2] - 1)
        take.append(with_it > best[i])
        best.append(max(with_it, best[i]))
    out = []
    i = len(rs)
    while i > 0:
        if take[i - 1]:
            a, b = rs[i - 1]
            out.append((a, b))
            i = bisect_right(ends, a, 0, i - 1)
        else:
            i -= 1
    return sorted(out)


class SweepStore:
    """Directory holding one sweep's results (see the module docstring)."""

    def __init__(self, out: str | os.PathLike, spec: SweepSpec, keep_timeseries: bool = False):
        self.out = Path(out)
        self.spec = spec
        self.keep_timeseries = keep_timeseries
        self.chunk_dir = self.out / "chunks"
        self.ts_dir = self.out / "timeseries"
        self._lock_fd: int | None = None

    # ------------------------------------------------------------------ lock
    def acquire(self) -> None:
        """Take the exclusive lock of ``OUT`` (created if needed) for this process.

        Raises
        ------
        SweepError
            ``--out DIR: another glass sweep is writing there (pid N)``.
        """
        if self._lock_fd is not None:
            return
        try:
            import fcntl
        except ImportError:  # pragma: no cover - no flock (Windows): no lock
            return
        self.out.mkdir(parents=True, exist_ok=True)
        path = self.out / LOCK_NAME
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                try:
                    pid = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                finally:
                    os.close(fd)
                raise SweepError(f"--out {self.out}: another glass sweep is writing there "
                                 f"(pid {pid})") from None
            except BaseException:
                os.close(fd)
                raise
            try:  # the holder before us may have removed the file: lock the one on disk
                same = os.path.samestat(os.fstat(fd), os.stat(path))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._lock_fd = fd

    @property
    def locked(self) -> bool:
        """Whether this store holds the directory's lock."""
        return self._lock_fd is not None

    def release(self) -> None:
        """Remove the lock file and release the lock (a no-op if not held)."""
        fd, self._lock_fd = self._lock_fd, None
        if fd is None:
            return
        try:
            (self.out / LOCK_NAME).unlink(missing_ok=True)
        finally:
            os.close(fd)  # closing the descriptor releases the flock

    def __enter__(self) -> SweepStore:
        self.acquire()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.release()

    # ------------------------------------------------------------------ manifest
    def open(self) -> None:
        """Create the directory or check that it holds this very sweep; drop stale temp files
        and series files whose chunk never finished.

        Raises
        ------
        SweepError
            ``--out`` holds a different sweep (or is not a directory).
        """
        if self.out.exists() and not self.out.is_dir():
            raise SweepError(f"--out: {self.out} exists and is not a directory")
        manifest = self.out / "sweep.json"
        want = {"version": MANIFEST_VERSION, "digest": self.spec.digest(),
                "n_runs": self.spec.n_runs, "keep_timeseries": self.keep_timeseries}
        if manifest.exists():
            have = json.loads(manifest.read_text())
            for key in ("digest", "n_runs", "keep_timeseries"):
                if have.get(key) != want[key]:
                    raise SweepError(
                        f"--out: {self.out} holds results of a different sweep ({key} differs); "
                        "use a new --out directory or delete it")
        else:
            if self.out.exists() and any(p.name != LOCK_NAME for p in self.out.iterdir()):
                raise SweepError(f"--out: {self.out} is not empty and holds no sweep.json")
            write_json({**want, "source": self.spec.source, "spec": self.spec.to_dict()},
                       manifest)
        self.chunk_dir.mkdir(parents=True, exist_ok=True)
        if self.keep_timeseries:
            self.ts_dir.mkdir(parents=True, exist_ok=True)
        for d in (self.chunk_dir, self.ts_dir, self.out):
            if d.is_dir():
                for f in d.glob(".*.tmp"):
                    f.unlink(missing_ok=True)
        self._drop_orphan_series()

    def _drop_orphan_series(self) -> None:
        if self.ts_dir.is_dir():
            done = set(self.done_ranges())
            for f in self.ts_dir.iterdir():
                m = _TS_RE.match(f.name)
                if m and (int(m.group(1)), int(m.group(2))) not in done:
                    f.unlink(missing_ok=True)  # orphan: its runs will be computed again

    def repair(self, chunk_size: int | None = None) -> list[tuple[int, int]]:
        """Delete chunk files that overlap others (or reach past the last run), keeping the
        set that covers the most runs once, preferring chunks of ``chunk_size``.

        Emits one :class:`ChunkRepairWarning` saying what was dropped; returns the dropped
        ranges (empty when the chunks were already disjoint). Call with the lock held.
        """
        ranges = self.done_ranges()
        n = self.spec.n_runs
        valid = [(a, b) for a, b in ranges if 0 <= a < b <= n]
        keep = set(select_chunks(valid, chunk_size))
        dropped = [r for r in ranges if r not in keep]
        if not dropped:
            return []
        for a, b in dropped:
            self.chunk_path(a, b).unlink(missing_ok=True)
        self._drop_orphan_series()
        shown = ", ".join(f"[{a}, {b})" for a, b in dropped[:4])
        more = f" and {len(dropped) - 4} more" if len(dropped) > 4 else ""
        kept_runs = sum(b - a for a, b in keep)
        warnings.warn(f"--out {self.out}: {len(dropped)} chunk file(s) overlapped others "
                      f"(left by an interrupted or concurrent older sweep): dropped runs "
                      f"{shown}{more}; kept {len(keep)} chunks holding {kept_runs} of {n} "
                      "runs once each, the rest is recomputed", ChunkRepairWarning,
                      stacklevel=2)
        return dropped

    # ------------------------------------------------------------------ chunks
    def chunk_path(self, start: int, stop: int) -> Path:
        """File of the rows of runs [start, stop)."""
        return self.chunk_dir / f"runs-{start:010d}-{stop:010d}.parquet"

    def done_ranges(self) -> list[tuple[int, int]]:
        """Run ranges whose chunk file is complete, sorted."""
        out = []
        if self.chunk_dir.is_dir():
            for f in self.chunk_dir.iterdir():
                m = _CHUNK_RE.match(f.name)
                if m:
                    out.append((int(m.group(1)), int(m.group(2))))
        return sorted(out)

    def n_done(self) -> int:
        """Number of runs with a finished chunk."""
        return sum(b - a for a, b in self.done_ranges())

    def missing(self, chunk_size: int) -> list[tuple[int, int]]:
        """Chunks still to compute."""
        return missing_ranges(self.done_ranges(), self.spec.n_runs, chunk_size)

    def write_chunk(self, start: int, stop: int, table: Any, timeseries: Any = None) -> None:
        """Write a finished chunk atomically (series first: the chunk file marks completion)."""
        if timeseries is not None and self.keep_timeseries:
            atomic_write(self.ts_dir / f"ts-{start:010d}-{stop:010d}.parquet",
                         lambda p: timeseries.to_parquet(p, index=False, engine="pyarrow"))
        atomic_write(self.chunk_path(start, stop),
                     lambda p: table.to_parquet(p, index=False, engine="pyarrow"))

    # ------------------------------------------------------------------ assembly
    def assemble(self) -> Path:
        """Stream every chunk, in run order, into ``runs.parquet`` (checks exactly-once).

        Raises
        ------
        RuntimeError
            If chunks are missing or overlap.
        """
        ranges = self.done_ranges()
        pos = 0
        for a, b in ranges:
            if a != pos:
                raise RuntimeError(f"sweep chunks {'overlap' if a < pos else 'missing'} at run "
                                   f"{min(a, pos)}")
            pos = b
        if pos != self.spec.n_runs:
            raise RuntimeError(f"sweep incomplete: {pos} of {self.spec.n_runs} runs on disk")

        def write(tmp: Path) -> None:
            writer = None
            try:
                for a, b in ranges:
                    t = pq.read_table(self.chunk_path(a, b))
                    runs = t.column("run").to_numpy()
                    if len(runs) != b - a or runs[0] != a or runs[-1] != b - 1:
                        raise RuntimeError(f"chunk {a}-{b} holds the wrong runs")
                    if writer is None:
                        writer = pq.ParquetWriter(tmp, t.schema)
                    elif t.schema != writer.schema:
                        t = t.cast(writer.schema)
                    writer.write_table(t)
            finally:
                if writer is not None:
                    writer.close()

        return atomic_write(self.out / "runs.parquet", write)

    def read_columns(self, columns: list[str] | None = None) -> pa.Table:
        """Columns of the assembled table (only the ones asked for: memory stays small)."""
        path = self.out / "runs.parquet"
        if columns is not None:
            names = set(pq.read_schema(path).names)
            columns = [c for c in columns if c in names]
        return pq.read_table(path, columns=columns)
