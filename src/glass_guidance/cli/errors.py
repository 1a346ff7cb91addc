"""What every ``glass`` command shares: one-line user errors with exit status 2, one-line
warnings, output directories checked before any work, and clean interruption.

Exit statuses: 0 done (warnings, e.g. a figure that could not be drawn, go to stderr as
``glass: warning: ...`` lines and do not change it); 1 an output could not be written or a
reproduction section failed; 2 a user mistake (bad file, value, option or ``--out``), reported
before anything is written; 130 interrupted (Ctrl-C), 143 terminated (SIGTERM). An
interrupted or failed command leaves no staging directory and no directory it created.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Literal

import click

from glass_guidance.core.interrupts import interrupts_outside_compiled_code, surfaced_interrupts
from glass_guidance.io.writers import GlassWarning
from glass_guidance.io.writers import check_out_dir as _check_out_dir

__all__ = ["user_errors", "output_errors", "check_out_dir", "check_out_file", "GlassGroup",
           "Terminated"]


class Terminated(KeyboardInterrupt):
    """Raised in the main thread when the process receives SIGTERM (cleanup runs as for
    Ctrl-C; the exit status is 143)."""


class user_errors:  # noqa: N801 - used as a context manager
    """Turn ``ScenarioError``/``ValueError`` raised by user input into exit status 2."""

    def __enter__(self) -> None:
        return None

    def __exit__(self, exc_type, exc, tb) -> Literal[False]:
        if exc_type is not None and issubclass(exc_type, ValueError):
            msg = str(exc).splitlines()[0] if str(exc) else exc_type.__name__
            click.echo(f"glass: error: {msg}", err=True)
            sys.exit(2)
        return False


@contextmanager
def output_errors(out: Path, option: str = "--out") -> Iterator[None]:
    """An ``OSError`` while writing into ``out`` (disk full, permissions changed under us)
    becomes one line ``glass: error: --out DIR: cannot write ...`` with exit status 1."""
    try:
        yield
    except OSError as exc:
        where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        click.echo(f"glass: error: {option} {out}: cannot write{where} "
                   f"({exc.strerror or exc})", err=True)
        sys.exit(1)


def check_out_dir(out: Path, option: str = "--out") -> None:
    """Reject an ``--out`` that cannot be created or written, or is not a directory
    (``ValueError``, one line); creates nothing."""
    _check_out_dir(out, option)


def check_out_file(path: Path, option: str) -> None:
    """Reject an output *file* path that is a directory or whose directory cannot be made or
    written (``ValueError``, one line); creates nothing."""
    if path.is_dir():
        raise ValueError(f"{option}: {path} is a directory")
    _check_out_dir(path.parent, option)


@contextmanager
def _cli_environment() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` (so ``finally`` blocks clean up), and neither it nor
    Ctrl-C is raised inside a compiled call's callback (see
    :func:`~glass_guidance.core.interrupts.interrupts_outside_compiled_code`); GlassWarnings
    print as one ``glass: warning: ...`` line each, every time."""
    with interrupts_outside_compiled_code(Terminated), warnings.catch_warnings():
        warnings.simplefilter("always", GlassWarning)
        show = warnings.showwarning

        def one_line(message, category, filename, lineno, file=None, line=None):  # noqa: ANN001
            if issubclass(category, GlassWarning):
                click.echo(f"glass: warning: {str(message).splitlines()[0]}", err=True)
            else:
                show(message, category, filename, lineno, file, line)

        warnings.showwarning = one_line
        yield


class GlassGroup(click.Group):
    """Click group whose usage errors are one line (``glass: error: ...``), exit status 2."""

    def invoke(self, ctx: click.Context) -> Any:  # noqa: D102
        # a Ctrl-C that compiled code reported as SystemError is an interruption (exit 130)
        with surfaced_interrupts():
            return super().invoke(ctx)

    def main(self, *args, **kwargs):  # noqa: D102
        standalone = kwargs.pop("standalone_mode", True)
        if not standalone:
            with _cli_environment():
                return super().main(*args, standalone_mode=False, **kwargs)
        try:
            with _cli_environment():
                rv = super().main(*args, standalone_mode=False, **kwargs)
        except click.UsageError as exc:
            cmd = exc.ctx.command_path if exc.ctx is not None else "glass"
            click.echo(f"glass: error: {exc.format_message()} (see '{cmd} --help')", err=True)
            sys.exit(2)
        except click.Abort as exc:
            if isinstance(exc.__cause__, Terminated):
                click.echo("glass: terminated", err=True)
                sys.exit(143)
            click.echo("glass: interrupted", err=True)
            sys.exit(130)
        except click.ClickException as exc:
            click.echo(f"glass: error: {exc.format_message()}", err=True)
            sys.exit(exc.exit_code)
        sys.exit(rv if isinstance(rv, int) else 0)
