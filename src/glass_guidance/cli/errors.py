"""What every ``glass`` command shares: one-line user errors with exit status 2."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from glass_guidance.io.scenario import ScenarioError

__all__ = ["user_errors", "check_out_dir", "GlassGroup"]

class user_errors:  # noqa: N801 - used as a context manager
    """Turn ``ScenarioError``/``ValueError`` raised by user input into exit status 2."""

    def __enter__(self) -> None:
        return None

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is not None and issubclass(exc_type, ValueError):
            msg = str(exc).splitlines()[0] if str(exc) else exc_type.__name__
            click.echo(f"glass: error: {msg}", err=True)
            sys.exit(2)
        return False


class GlassGroup(click.Group):
    """Click group whose usage errors are one line (``glass: error: ...``), exit status 2."""

    def main(self, *args, **kwargs):  # noqa: D102
        standalone = kwargs.pop("standalone_mode", True)
        if not standalone:
            return super().main(*args, standalone_mode=False, **kwargs)
        try:
            rv = super().main(*args, standalone_mode=False, **kwargs)
        except click.UsageError as exc:
            cmd = exc.ctx.command_path if exc.ctx is not None else "glass"
            click.echo(f"glass: error: {exc.format_message()} (see '{cmd} --help')", err=True)
            sys.exit(2)
        except click.Abort:
            click.echo("glass: interrupted", err=True)
            sys.exit(130)
        except click.ClickException as exc:
            click.echo(f"glass: error: {exc.format_message()}", err=True)
            sys.exit(exc.exit_code)
        sys.exit(rv if isinstance(rv, int) else 0)


def check_out_dir(out: Path) -> None:
    """Reject an ``--out`` that exists and is not a directory (``ScenarioError``)."""
    if out.exists() and not out.is_dir():
        raise ScenarioError(f"--out: {out} exists and is not a directory")
