"""``glass reproduce``: the paper, regenerated."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from glass_guidance.cli.errors import check_out_dir, user_errors

__all__ = ["reproduce_cmd"]


@click.command("reproduce")
@click.option("--out", "out", type=click.Path(path_type=Path, file_okay=False), required=True,
              help="Output directory for tables, figures and report.md.")
@click.option("--no-progress", is_flag=True, help="Hide the progress bar.")
def reproduce_cmd(out: Path, no_progress: bool) -> None:
    """Regenerate the paper's tables and figures and a report comparing them with the paper."""
    from glass_guidance.reproduce import ReproductionError, reproduce

    with user_errors():
        check_out_dir(out)
    try:
        report = reproduce(out, progress=not no_progress)
    except ReproductionError as exc:  # a bug, not a user mistake: the report says which section
        click.echo(f"glass: reproduction incomplete: {exc} (see {out / 'report.md'})", err=True)
        sys.exit(1)
    click.echo(f"report: {report}")
