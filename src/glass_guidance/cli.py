"""Command-line interface ``glass`` (thin: parse, call the API, write, exit codes).

User mistakes (bad files, bad values) print one line ``glass: error: ...`` to stderr and exit
with status 2, before anything is written.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import click

from glass_guidance import __version__
from glass_guidance.io.scenario import ScenarioError, load_scenario

__all__ = ["main", "user_errors"]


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


class _Glass(click.Group):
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


@click.group(cls=_Glass, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="glass")
def main() -> None:
    """GLASS standoff-inspection guidance: run scenarios, reproduce the paper, compare, sweep."""


def _check_out_dir(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise ScenarioError(f"--out: {out} exists and is not a directory")


@main.command("run")
@click.argument("scenario", type=click.Path(path_type=Path, dir_okay=False))
@click.option("--out", "out", type=click.Path(path_type=Path, file_okay=False), required=True,
              help="Output directory (created if needed).")
@click.option("--no-figure", is_flag=True, help="Skip figure.png.")
def run_cmd(scenario: Path, out: Path, no_figure: bool) -> None:
    """Run one SCENARIO (TOML) and write summary.json, timeseries.csv, figure.png, scenario.toml."""
    from glass_guidance.scenario_run import run_scenario, write_run

    with user_errors():
        _check_out_dir(out)
        scn = load_scenario(scenario)
        result = run_scenario(scn)
    # stage everything next to the target, then move it into place: no half-written DIR
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out, prefix=".staging-") as tmp:
        files = write_run(result, tmp, figure=not no_figure)
        for f in files:
            f.replace(out / f.name)
    s = result.summary
    click.echo(f"{scn.source}: status {s['status']}, tube entry "
               f"{_fmt(s['tube_entry_time_s'])} s (ideal-kinematics closed form "
               f"{_fmt(s['analytic_tube_entry_time_s'])} s), final error "
               f"{_fmt(s['final_error_m'])} m -> {out}")


def _fmt(v: float | None) -> str:
    return "never" if v is None else f"{v:.4f}"


@main.command("reproduce")
@click.option("--out", "out", type=click.Path(path_type=Path, file_okay=False), required=True,
              help="Output directory for tables, figures and report.md.")
@click.option("--no-progress", is_flag=True, help="Hide the progress bar.")
def reproduce_cmd(out: Path, no_progress: bool) -> None:
    """Regenerate the paper's tables and figures and a report comparing them with the paper."""
    from glass_guidance.reproduce import ReproductionError, reproduce

    with user_errors():
        _check_out_dir(out)
    try:
        report = reproduce(out, progress=not no_progress)
    except ReproductionError as exc:  # a bug, not a user mistake: the report says which section
        click.echo(f"glass: reproduction incomplete: {exc} (see {out / 'report.md'})", err=True)
        sys.exit(1)
    click.echo(f"report: {report}")


from glass_guidance.cli_sweep import sweep as _sweep  # noqa: E402

main.add_command(_sweep)

from glass_guidance.cli_compare import compare as _compare  # noqa: E402
from glass_guidance.cli_compare import tune as _tune  # noqa: E402

main.add_command(_tune)
main.add_command(_compare)

if __name__ == "__main__":  # pragma: no cover
    main()
