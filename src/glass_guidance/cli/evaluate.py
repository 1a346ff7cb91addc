"""``glass evaluate``: the metrics of ``summary.json`` for a trajectory from anywhere (a CSV)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import click
import numpy as np

from glass_guidance.cli.errors import check_out_dir, user_errors

__all__ = ["evaluate", "read_trajectory_csv"]

_FRAMES = ("enu", "ned")


def read_trajectory_csv(path: Path, frame: str = "enu") -> tuple[
        np.ndarray, np.ndarray, np.ndarray | None]:
    """Sample times [s], positions (N, 2|3) [m] and velocities (N, 2|3) [m/s] or ``None``, in the
    math frame, from a CSV with columns ``t, x, y[, z]`` and optionally ``vx, vy[, vz]``.

    ``frame = "ned"``: the columns are north, east, down (x = north, y = east, z = down), converted
    here with :mod:`glass_guidance.core.frames` (east → x, north → y, up = −down).

    Raises
    ------
    ValueError
        One line naming the file and the column: unreadable file, missing or non-numeric column.
    """
    import pandas as pd

    from glass_guidance.core.frames import enu_from_ne

    try:
        df = pd.read_csv(path, skipinitialspace=True)
    except FileNotFoundError:
        raise ValueError(f"{path}: file not found") from None
    except OSError as exc:
        raise ValueError(f"{path}: cannot read file ({exc.strerror or exc})") from None
    except pd.errors.EmptyDataError:
        raise ValueError(f"{path}: empty file (expected columns t, x, y[, z])") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        msg = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"{path}: not a readable CSV ({msg})") from None
    df.columns = [str(c).strip() for c in df.columns]

    def column(name: str) -> np.ndarray:
        try:
            return pd.to_numeric(df[name], errors="raise").to_numpy(dtype=float)
        except (ValueError, TypeError):
            raise ValueError(f"{path}: column {name!r}: not numeric") from None

    for name in ("t", "x", "y"):
        if name not in df.columns:
            found = ", ".join(df.columns[:8]) + (", ..." if len(df.columns) > 8 else "")
            raise ValueError(f"{path}: missing column {name!r} (need t, x, y[, z]; optional vx, "
                             f"vy[, vz]; found {found})")
    t = column("t")
    p = [column(c) for c in ("x", "y", "z") if c in df.columns]
    has_v = [c for c in ("vx", "vy") if c in df.columns]
    if len(has_v) == 1 or ("vz" in df.columns and not has_v):
        missing = ({"vx", "vy"} - set(has_v)).pop()
        raise ValueError(f"{path}: missing column {missing!r} (velocities need vx and vy)")
    v = [column(c) for c in ("vx", "vy", "vz") if c in df.columns] if has_v else None
    if frame == "ned":
        p[0], p[1] = enu_from_ne(p[0], p[1])
        if len(p) == 3:
            p[2] = -p[2]
        if v is not None:
            v[0], v[1] = enu_from_ne(v[0], v[1])
            if len(v) == 3:
                v[2] = -v[2]
    return t, np.column_stack(p), None if v is None else np.column_stack(v)


@click.command("evaluate")
@click.argument("trajectory", type=click.Path(path_type=Path, dir_okay=False))
@click.option("--scenario", "scenario", type=click.Path(path_type=Path, dir_okay=False),
              required=True, help="Scenario TOML giving the curve, run.tube, run.steady_window "
              "and the vehicle's turn-rate limit.")
@click.option("--out", "out", type=click.Path(path_type=Path, file_okay=False), required=True,
              help="Output directory (created if needed).")
@click.option("--frame", type=click.Choice(_FRAMES), default="enu", show_default=True,
              help="Frame of the CSV columns: 'enu' = the math frame (x East, y North, z up); "
              "'ned' = a PX4/ArduPilot local frame (x North, y East, z down, and vx, vy, vz "
              "likewise), converted to the math frame on reading.")
@click.option("--no-figure", is_flag=True, help="Skip figure.png.")
def evaluate(trajectory: Path, scenario: Path, out: Path, frame: str, no_figure: bool) -> None:
    """Metrics of a recorded TRAJECTORY (CSV, .tlog or .ulg) about a scenario's standoff curve.

    The CSV has a header and columns t, x, y[, z] [s, m] and optionally vx, vy[, vz] [m/s]
    (velocities make ė exact at the samples; without them it is estimated from the samples).
    t must be strictly increasing. Writes DIR/summary.json (the metrics of `glass run`'s
    summary, null where undefined) and DIR/figure.png. The timeseries.csv of a `glass run`
    evaluates as it is. For a PX4/ArduPilot log use --frame ned (x north, y east, z down).
    A MAVLink .tlog (LOCAL_POSITION_NED; the guided stretch when the log has the vehicle's
    HEARTBEATs) or a PX4 .ulg (vehicle_local_position) is read as NED and converted (needs
    glass-guidance[mavlink]); times count from its first sample.
    """
    from glass_guidance.analysis.trajectory import evaluate_trajectory
    from glass_guidance.io.scenario import load_scenario

    with user_errors():
        check_out_dir(out)
        scn = load_scenario(scenario)
        curve = scn.curve.build()
        limit = scn.vehicle.build().turn_rate_limit()
        if trajectory.suffix.lower() in (".tlog", ".ulg"):  # flight logs: NED, converted
            from glass_guidance.mavlink.logs import read_flight_log

            t, pos, vel = read_flight_log(trajectory)
            frame = "ned"
        else:
            t, pos, vel = read_trajectory_csv(trajectory, frame)  # type: ignore[assignment]
        try:
            metrics = evaluate_trajectory(t, pos, curve, tube=scn.run.tube,
                                          steady_window=scn.run.steady_window, velocities=vel,
                                          turn_rate_limit=limit)
        except ValueError as exc:
            raise ValueError(f"{trajectory}: {exc}") from None
    summary: dict[str, Any] = metrics.as_dict()
    summary.update({
        "trajectory": str(trajectory), "scenario": str(scenario), "frame": frame,
        "samples": int(len(metrics.series)), "velocities": vel is not None,
        "tube_m": scn.run.tube, "steady_window_s": scn.run.steady_window,
        "turn_rate_limit_rad_s": limit if math.isfinite(limit) else None,
        "curve": scn.curve.model_dump(),
    })
    from glass_guidance.cli.errors import output_errors
    from glass_guidance.io.writers import write_figure_safely, write_json, write_staged

    def write(tmp: Path) -> list[Path]:
        files = [write_json(summary, tmp / "summary.json")]
        if not no_figure:
            fig = write_figure_safely(lambda: _figure(metrics, curve, scn.run.tube, limit,
                                                      trajectory.name), tmp / "figure.png")
            files += [fig] if fig is not None else []
        return files

    with output_errors(out):
        write_staged(out, write)
    click.echo(f"{trajectory}: status {metrics.status}, tube entry "
               f"{_fmt(summary['tube_entry_time_s'])} s, steady error "
               f"{_fmt(summary['steady_state_error_m'])} m -> {out}")


def _figure(metrics: Any, curve: Any, tube: float, limit: float, title: str) -> Any:
    from glass_guidance.plots import scenario_figure
    from glass_guidance.sim.result import RunTimeSeries

    return scenario_figure(RunTimeSeries(metrics.series), curve, tube=tube, omega_max=limit,
                           title=title, label="trajectory")


def _fmt(v: float | None) -> str:
    return "never" if v is None else f"{v:.6g}"
