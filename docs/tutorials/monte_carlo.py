"""Tutorial: a seeded Monte-Carlo study, locally and on a Dask cluster.

A sweep is a base scenario plus a ``[grid]`` and/or a ``[monte_carlo]`` section whose keys
are dotted scenario fields. Here: GLASS on the paper's course loop from random starts
(uniform in area 20–600 m from the centre), random initial courses, a random constant wind and
GPS-like noise on the position the law sees. Every run draws from its own seed
(``SeedSequence(seed).spawn(n)[i]``), so the table depends on the seed only — not on the chunk
size, the number of workers or where the chunks ran — and an interrupted sweep resumes.

Run it from the repository root: ``python docs/tutorials/monte_carlo.py``; it writes to
``out/tutorials/monte_carlo/`` (or ``$GLASS_TUTORIAL_OUT/monte_carlo``).
"""

import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from glass_guidance.sweep import parse_sweep, run_sweep

OUT = Path(os.environ.get("GLASS_TUTORIAL_OUT", "out/tutorials")) / "monte_carlo"

SWEEP = {  # what a sweep TOML file holds (see examples/sweep_mc.toml)
    "name": "tutorial-mc",
    "curve": {"type": "circle", "radius": 200.0},
    "guidance": {"law": "glass", "k": 0.02},
    "vehicle": {"model": "course-loop", "speed": 20.0, "k_chi": 50.0, "omega_max": 0.5,
                "feedforward": True},
    "initial": {"position": [450.0, -250.0]},  # replaced by the draws
    "run": {"t_final": 40.0, "tube": 0.5, "dt": 0.02},
    "monte_carlo": {
        "n": 400,
        "seed": 2026,
        "initial.position": {"dist": "annulus", "r_min": 20.0, "r_max": 600.0},
        "initial.course_deg": {"dist": "uniform", "low": -180.0, "high": 180.0},
        "vehicle.wind": {"dist": "annulus", "r_min": 0.0, "r_max": 2.0},
        "run.position_noise_std": {"dist": "uniform", "low": 0.0, "high": 0.3},
    },
}


def main() -> None:
    shutil.rmtree(OUT, ignore_errors=True)
    spec = parse_sweep(SWEEP, source="tutorial-mc")

    # 1. locally, in chunks of 100 runs (each chunk is written atomically as it finishes)
    local = run_sweep(spec, OUT / "local", chunk_size=100, progress=False)
    table = pd.read_parquet(local.table_path)
    print(f"local: {local.n_computed} runs in {local.wall_s:.2f} s -> {local.table_path}")
    entered = table["tube_entry_time_s"].notna()
    print(f"entered the 0.5 m tube: {entered.mean():.1%}; tube entry median "
          f"{table['tube_entry_time_s'].median():.2f} s, 95th percentile "
          f"{table['tube_entry_time_s'].quantile(0.95):.2f} s; statuses "
          f"{table['status'].value_counts().to_dict()}")
    assert len(table) == 400 and (table["status"] == "ok").all()

    # 2. running the same command again resumes: nothing left to compute
    again = run_sweep(spec, OUT / "local", chunk_size=100, progress=False)
    assert again.n_computed == 0

    # 3. on Dask: here an in-process cluster (threads, so nothing is compiled twice); for a
    #    real cluster pass its address, e.g. run_sweep(spec, out, scheduler="tcp://HOST:8786"),
    #    or on the command line: glass sweep SWEEP.toml --out DIR --scheduler tcp://HOST:8786
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        dask = run_sweep(spec, OUT / "dask", scheduler=client, chunk_size=50, progress=False)
    table_dask = pd.read_parquet(dask.table_path)
    print(f"dask : {dask.n_computed} runs in {dask.wall_s:.2f} s ({dask.n_chunks} chunks)")
    # the same seeds give the same runs, whatever the chunking or the executor
    cols = ["tube_entry_time_s", "final_error_m", "peak_turn_rate_rad_s"]
    a = table.sort_values("run")[cols].to_numpy()
    b = table_dask.sort_values("run")[cols].to_numpy()
    assert np.array_equal(a, b, equal_nan=True)
    print("local and Dask tables are identical")


if __name__ == "__main__":
    main()
