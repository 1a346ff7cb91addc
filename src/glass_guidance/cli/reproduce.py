"""``glass reproduce``: the paper, regenerated."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import click

from glass_guidance.cli.errors import check_out_dir, output_errors, user_errors

__all__ = ["reproduce_cmd"]


@click.command("reproduce")
@click.option("--out", "out", type=click.Path(path_type=Path, file_okay=False), required=True,
              help="Output directory for tables, figures and report.md.")
@click.option("--no-progress", is_flag=True, help="Hide the progress bar.")
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=None,
              help="Sections run at once, each in its own process [default: one per CPU core].")
def reproduce_cmd(out: Path, no_progress: bool, jobs: int | None) -> None:
    """Regenerate the paper's tables and figures and a report comparing them with the paper."""
    import os

    from glass_guidance.reproduce import ReproductionError, reproduce

    with user_errors():
        check_out_dir(out)
    created = not out.exists()
    try:
        with output_errors(out):
            report = reproduce(out, progress=not no_progress, jobs=jobs or os.cpu_count() or 1)
    except ReproductionError as exc:  # a bug, not a user mistake: the report says which section
        click.echo(f"glass: reproduction incomplete: {exc} (see {out / 'report.md'})", err=True)
        sys.exit(1)
    except BaseException:
        if created and _holds_no_file(out):  # interrupted before the first file: leave no trace
            shutil.rmtree(out, ignore_errors=True)
        raise
    click.echo(f"report: {report}")


def _holds_no_file(d: Path) -> bool:
    try:
        return all(p.is_dir() for p in d.rglob("*"))
    except OSError:
        return False
