"""``glass run``: one scenario."""

from __future__ import annotations

from pathlib import Path

import click

from glass_guidance.cli.errors import check_out_dir, output_errors, user_errors
from glass_guidance.io.scenario import load_scenario

__all__ = ["run_cmd"]


@click.command("run")
@click.argument("scenario", type=click.Path(path_type=Path, dir_okay=False))
@click.option("--out", "out", type=click.Path(path_type=Path, file_okay=False), required=True,
              help="Output directory (created if needed).")
@click.option("--no-figure", is_flag=True, help="Skip figure.png.")
def run_cmd(scenario: Path, out: Path, no_figure: bool) -> None:
    """Run one SCENARIO (TOML) and write summary.json, timeseries.csv, figure.png, scenario.toml.

    A multi-leg SCENARIO (``[[leg]]`` tables, e.g. the mission.toml of ``glass plan``) is flown
    leg after leg; summary.json then has one entry per leg under "legs" (times from the leg's
    start), and a line per leg is printed.

    DIR is checked before the simulation and created only once the results are complete; an
    interrupted or failed run leaves nothing in it. A figure that cannot be drawn is skipped
    with a warning on stderr (the data files are written, exit status 0).
    """
    from glass_guidance.io.writers import write_staged
    from glass_guidance.run import run_scenario, write_run

    with user_errors():
        check_out_dir(out)
        scn = load_scenario(scenario)
        result = run_scenario(scn)
    # stage everything inside DIR, then move it into place: no half-written DIR
    with output_errors(out):
        write_staged(out, lambda tmp: write_run(result, tmp, figure=not no_figure))
    s = result.summary
    if s["analytic_tube_entry_time_s"] is None:
        closed = "no closed form for this law"
    else:
        which = "applies to this vehicle" if s["analytic_applies"] else \
            "ideal kinematics, not this vehicle"
        closed = f"closed form {_fmt(s['analytic_tube_entry_time_s'])} s: {which}"
    click.echo(f"{scn.source}: status {s['status']}, tube entry "
               f"{_fmt(s['tube_entry_time_s'])} s ({closed}), final error "
               f"{_fmt(s['final_error_m'])} m -> {out}")
    for leg in s.get("legs", []) if scn.legs else []:
        alt = leg.get("altitude_settle_time_s", "absent")
        alt_txt = "" if alt == "absent" else f", altitude settled {_fmt(alt)} s"
        # a leg no longer than the steady window: its "steady" error is its mean |e|
        short = leg["end_s"] - leg["start_s"] <= scn.run.steady_window
        err = "mean |e| over the leg" if short else "steady error"
        click.echo(f"  {leg['name']} ({leg['start_s']:g}-{leg['end_s']:g} s): status "
                   f"{leg['status']}, tube entry {_fmt(leg['tube_entry_time_s'])} s{alt_txt}, "
                   f"{leg['orbits']:.2f} orbit(s), {err} {_fmt(leg['steady_state_error_m'])} m")


def _fmt(v: float | None) -> str:
    return "never" if v is None else f"{v:.4f}"
