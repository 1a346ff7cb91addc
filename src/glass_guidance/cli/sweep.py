"""``glass sweep SWEEP.toml --out DIR``: grid and/or seeded Monte Carlo sweeps (resumable)."""

from __future__ import annotations

from pathlib import Path

import click

__all__ = ["sweep"]


@click.command("sweep")
@click.argument("sweep_file", metavar="SWEEP.toml",
                type=click.Path(path_type=Path, dir_okay=False))
@click.option("--out", "out", type=click.Path(path_type=Path, file_okay=False), required=True,
              help="Output directory; rerunning with the same DIR resumes (computes only what "
                   "is missing).")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="Run chunks as tasks on this Dask scheduler ('local': start a LocalCluster).")
@click.option("--chunk-size", type=int, default=None,
              help="Runs per chunk (unit of work and of resuming; default 2000).")
@click.option("--workers", type=int, default=None,
              help="Kernel threads here, or LocalCluster processes with --scheduler local.")
@click.option("--keep-timeseries", is_flag=True,
              help="Also store every run's time series under DIR/timeseries/.")
@click.option("--no-progress", is_flag=True, help="Hide the progress bar.")
def sweep(sweep_file: Path, out: Path, scheduler: str | None, chunk_size: int | None,
          workers: int | None, keep_timeseries: bool, no_progress: bool) -> None:
    """Run the grid / Monte Carlo sweep SWEEP.toml into DIR: runs.parquet (one row per run),
    summary.md and figures.

    One process at a time writes into DIR (a second one exits with status 2); at most 10^7
    runs. Chunk files that overlap (left by older crashes) are repaired with a warning."""
    from glass_guidance.cli.errors import Terminated, check_out_dir, output_errors, user_errors
    from glass_guidance.core.interrupts import surfaced_interrupts
    from glass_guidance.sweep import load_sweep, run_sweep

    with user_errors():
        check_out_dir(out)
        spec = load_sweep(sweep_file)
        if chunk_size is not None and chunk_size < 1:
            raise ValueError(f"--chunk-size: must be a positive integer (got {chunk_size})")
        if workers is not None and workers < 1:
            raise ValueError(f"--workers: must be a positive integer (got {workers})")
        from glass_guidance.sweep.executors import check_scheduler

        check_scheduler(scheduler)  # before the store writes anything into DIR
    try:
        # run_sweep takes DIR's lock, then rejects a foreign DIR before running anything
        with surfaced_interrupts(), user_errors(), output_errors(out):
            res = run_sweep(spec, out, scheduler=scheduler, chunk_size=chunk_size,
                            workers=workers, keep_timeseries=keep_timeseries,
                            progress=not no_progress)
    except KeyboardInterrupt as exc:
        kept = (f"finished chunks are kept in {out} (rerun to resume)" if out.exists()
                else "no chunk had finished, nothing was kept")
        how = "terminated" if isinstance(exc, Terminated) else "interrupted"
        click.echo(f"glass: {how}; {kept}", err=True)
        raise SystemExit(143 if isinstance(exc, Terminated) else 130) from None
    click.echo(f"{spec.source}: {res.n_runs} runs ({res.n_computed} computed now, "
               f"{res.wall_s:.2f} s) -> {res.table_path}, {res.summary_path}")


if __name__ == "__main__":  # pragma: no cover
    from glass_guidance.cli.errors import _cli_environment

    with _cli_environment():  # the signal handling of ``glass sweep``
        sweep()
