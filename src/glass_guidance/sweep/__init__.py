"""Sweeps and Monte Carlo studies: seeded, chunked, resumable, local or on a Dask cluster.

Public API: :func:`load_sweep` / :func:`parse_sweep` (validated :class:`SweepSpec`),
:func:`run_sweep` (resumable run into a directory), :func:`compute_runs` (any subset of runs as
one table; the shared runner), :func:`run_seeds` (per-run seeds).
"""

from glass_guidance.sweep.api import DEFAULT_CHUNK_SIZE, SweepOutcome, run_sweep
from glass_guidance.sweep.expand import run_inputs, run_seeds
from glass_guidance.sweep.load import load_sweep, parse_sweep
from glass_guidance.sweep.runner import METRIC_COLUMNS, ChunkResult, compute_runs
from glass_guidance.sweep.spec import Distribution, SweepError, SweepSpec

__all__ = ["load_sweep", "parse_sweep", "SweepSpec", "SweepError", "Distribution", "run_sweep",
           "SweepOutcome", "DEFAULT_CHUNK_SIZE", "compute_runs", "ChunkResult", "METRIC_COLUMNS",
           "run_inputs", "run_seeds"]
