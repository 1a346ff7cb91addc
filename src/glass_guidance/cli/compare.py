"""``glass tune SCENARIO.toml`` and ``glass compare COMPARE.toml --out DIR``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

import click

__all__ = ["tune", "compare"]


@click.command("tune")
@click.argument("scenario", type=click.Path(path_type=Path, dir_okay=False))
@click.option("--omega-max", type=float, default=None,
              help="Turn-rate limit [rad/s] (default: the scenario vehicle's limit).")
@click.option("--objective", type=click.Choice(["max", "mean"]), default="max",
              show_default=True, help="Tube-entry time over the starts to minimise.")
@click.option("--low", type=float, default=None, help="Lower end of the |gain| search range.")
@click.option("--high", type=float, default=None, help="Upper end of the |gain| search range.")
@click.option("--write", "write", type=click.Path(path_type=Path, dir_okay=False), default=None,
              help="Write the scenario with the tuned gain to this TOML file.")
def tune(scenario: Path, omega_max: float | None, objective: Literal["max", "mean"],
         low: float | None, high: float | None, write: Path | None) -> None:
    """Best gain of the SCENARIO's law: fastest tube entry from its start whose commanded turn
    rate along the ideal (kinematic) trajectory never exceeds the limit."""
    from glass_guidance.analysis.tuning import tune_law
    from glass_guidance.cli.errors import check_out_file, output_errors, user_errors
    from glass_guidance.io.scenario import load_scenario
    from glass_guidance.laws.registry import LAW_INFO

    with user_errors():
        if write is not None:
            check_out_file(write, "--write")  # before tuning: a bad path costs nothing
        scn = load_scenario(scenario)
        scn.check_fixed("glass tune")
        law, vehicle = scn.build()
        if law.name not in LAW_INFO:
            raise ValueError(f"guidance.law: {law.name!r} has no registered gain to tune")
        if omega_max is None:
            omega_max = float(vehicle.turn_rate_limit())
            if not math.isfinite(omega_max):
                raise ValueError("--omega-max: required (the scenario vehicle has no turn-rate "
                                 "limit)")
        if not (math.isfinite(omega_max) and omega_max > 0):
            raise ValueError(f"--omega-max: must be a finite number > 0 (got {omega_max})")
        bounds = None
        if low is not None or high is not None:
            lo_d, hi_d = LAW_INFO[law.name].bounds
            bounds = (lo_d if low is None else low, hi_d if high is None else high)
            if not (0 < bounds[0] < bounds[1] and math.isfinite(bounds[1])):
                raise ValueError(f"--low/--high: need 0 < low < high (got {bounds})")
        pos, course = scn.start()
        res = tune_law(law, float(vehicle.speed), omega_max, [pos[:2]],
                       None if course is None else [course], tube=scn.run.tube,
                       t_final=scn.run.t_final, bounds=bounds, objective=objective)
    info = LAW_INFO[law.name]
    verdict = "feasible" if res.feasible else "NO feasible gain; least violation shown"
    click.echo(f"{scn.source}: law {law.name}, best {res.gain_name} = {res.gain:.6g} "
               f"{info.gain_unit} ({verdict} under omega_max = {omega_max:g} rad/s)")
    click.echo(f"  tube-entry time {res.tube_time_s:.4f} s (tube {scn.run.tube:g} m), peak turn "
               f"rate {res.peak_turn_rate_rad_s:.5f} rad/s")
    click.echo(f"  turn rate evaluated as: {res.rate_method}; ideal kinematics at "
               f"V = {vehicle.speed:g} m/s, {len(res.evaluations)} gains tried")
    if not law.rate_native:
        click.echo(f"  re-check with law.command(x, y).course_rate on the recorded trajectory: "
                   f"peak {res.peak_turn_rate_check_rad_s:.5f} rad/s")
    if write is not None:
        import tomli_w

        from glass_guidance.io.writers import write_text

        tuned = scn.replace(guidance={res.gain_name: res.gain})
        with output_errors(write, "--write"):
            write_text(tomli_w.dumps(tuned.to_dict()), write)
        click.echo(f"  tuned scenario -> {write}")


@click.command("compare")
@click.argument("compare_file", metavar="COMPARE.toml",
                type=click.Path(path_type=Path, dir_okay=False))
@click.option("--out", "out", type=click.Path(path_type=Path, file_okay=False), required=True,
              help="Output directory (created if needed).")
@click.option("--no-figures", is_flag=True, help="Skip the figures.")
@click.option("--no-progress", is_flag=True, help="Hide the progress bar.")
def compare(compare_file: Path, out: Path, no_figures: bool, no_progress: bool) -> None:
    """Run every selected law on the same vehicle, curve and starts; write results.parquet/csv
    (one row per law x start), gains.csv, summary.md and figures into DIR.

    DIR is checked first and filled only once everything is computed (nothing is left behind
    by a failure or Ctrl-C); a figure that cannot be drawn is skipped with a warning on stderr
    (exit status 0). At most 10^7 runs (starts x laws)."""
    from glass_guidance.cli.errors import check_out_dir, output_errors, user_errors
    from glass_guidance.compare.runner import run_compare, write_compare
    from glass_guidance.compare.spec import load_compare
    from glass_guidance.io.writers import write_staged

    with user_errors():
        check_out_dir(out)
        spec = load_compare(compare_file)
        result = run_compare(spec, progress=not no_progress)
    with output_errors(out):
        write_staged(out, lambda tmp: write_compare(result, tmp, figures=not no_figures))
    tab = result.table
    entered = tab.groupby("law", sort=False)["tube_entry_time_s"].apply(
        lambda s: f"{int(s.notna().sum())}/{len(s)}")
    click.echo(f"{spec.source}: {len(tab)} rows ({result.info['gain_mode']} gains); entered "
               f"the tube: " + ", ".join(f"{k} {v}" for k, v in entered.items()) + f" -> {out}")
