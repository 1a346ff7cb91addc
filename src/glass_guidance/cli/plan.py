"""``glass plan``: from a structure footprint to a standoff curve, layers, gains and scenarios."""

from __future__ import annotations

from pathlib import Path

import click

from glass_guidance.cli.errors import check_out_dir, output_errors, user_errors

__all__ = ["plan_cmd"]


def _start(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--start must be X,Y in metres, got {text!r}") from None
    return x, y


@click.command("plan")
@click.argument("footprint", type=click.Path(path_type=Path, dir_okay=False))
@click.option("--standoff", type=float, required=True, help="Standoff distance D [m].")
@click.option("--speed", type=float, required=True, help="Ground speed V [m/s].")
@click.option("--omega-max", type=float, required=True,
              help="Turn-rate limit [rad/s]; the curve keeps a radius of curvature >= V/omega.")
@click.option("--layers", default=None, help="Layer altitudes z0:z1:dz [m above ground].")
@click.option("--camera-vfov", type=float, default=None,
              help="Camera vertical field of view [deg]: layers from the camera.")
@click.option("--overlap", type=float, default=0.3, show_default=True,
              help="Overlap fraction of consecutive images (with --camera-vfov).")
@click.option("--height", type=float, default=None,
              help="Structure height H [m] (default: from the input, if it has one).")
@click.option("--start", default=None, help="Approach start X,Y [m] (default: 2 D outside the "
              "curve on its major axis).")
@click.option("--vehicle", type=click.Choice(["os4", "rotorpy", "kinematic"]), default="os4",
              show_default=True, help="Vehicle model of the layer scenarios.")
@click.option("--direction", type=click.Choice(["ccw", "cw"]), default="ccw", show_default=True)
@click.option("--tube", type=float, default=0.5, show_default=True,
              help="Tube half-width [m] of the predictions and scenarios.")
@click.option("--max-excess", type=float, default=None,
              help="Largest acceptable excess of distance over D [m]: refuse a turn-rate limit "
              "that forces more (and say the largest feasible V/omega).")
@click.option("--crs", type=click.Choice(["auto", "lonlat", "local"]), default="auto",
              show_default=True, help="GeoJSON coordinates: auto = lon/lat unless the file "
              "declares a local crs.")
@click.option("--out", "out", type=click.Path(path_type=Path, file_okay=False), required=True,
              help="Output directory (created if needed).")
@click.option("--no-figure", is_flag=True, help="Skip plan.png.")
def plan_cmd(footprint: Path, standoff: float, speed: float, omega_max: float,
             layers: str | None, camera_vfov: float | None, overlap: float,
             height: float | None, start: str | None, vehicle: str, direction: str,
             tube: float, max_excess: float | None, crs: str, out: Path,
             no_figure: bool) -> None:
    """Plan an inspection of FOOTPRINT (GeoJSON, WKT, CSV of vertices, .xyz/.csv/.ply cloud).

    Writes plan.json (curve, best circle, metrics, layers, gain, predicted times), plan.png
    and one scenario per layer (layer_XX.toml) that `glass run` flies: the approach and one
    orbit at the layer's altitude. Nothing is written if an input is bad.
    """
    from glass_guidance.planning.footprint import INSTALL_HINT

    try:
        import pyproj  # noqa: F401
        import shapely  # noqa: F401
    except ImportError:
        click.echo(f"glass: error: {INSTALL_HINT}", err=True)
        raise SystemExit(2) from None
    from glass_guidance.io.writers import write_staged
    from glass_guidance.planning.footprint import read_footprint
    from glass_guidance.planning.layers import parse_layers
    from glass_guidance.planning.plan import make_plan, write_plan

    with user_errors():
        check_out_dir(out)
        alts = parse_layers(layers) if layers is not None else None
        fp = read_footprint(footprint, crs=crs)
        plan = make_plan(fp, standoff=standoff, speed=speed, omega_max=omega_max, layers=alts,
                         camera_vfov_deg=camera_vfov, overlap=overlap, height=height,
                         start=_start(start), vehicle=vehicle, direction=direction, tube=tube,
                         max_excess=max_excess)
        from glass_guidance.io.scenario import parse_scenario

        for name, data in plan.scenarios.items():
            parse_scenario(data, name)
    with output_errors(out):
        write_staged(out, lambda tmp: write_plan(plan, tmp, figure=not no_figure))
    for note in plan.notes:
        click.echo(f"note: {note}")
    m, c = plan.metrics, plan.circle_metrics
    saving = 100.0 * (1.0 - m["path_length_m"] / c["path_length_m"])
    first = plan.layers[0]
    click.echo(
        f"{footprint}: status {plan.status}, {plan.curve.name} curve: distance "
        f"{m['min_distance_m']:.3f}..{m['max_distance_m']:.3f} m (excess {m['max_excess_m']:.2f}"
        f" m), path {m['path_length_m']:.1f} m, min radius of curvature "
        f"{m['min_radius_of_curvature_m']:.2f} m; best circle excess {c['max_excess_m']:.2f} m, "
        f"path {c['path_length_m']:.1f} m ({saving:.1f} % saved); {len(plan.layers)} layer(s), "
        f"k = {plan.gain['k']:.4g} 1/m, tube entry {first['predicted_tube_entry_time_s']:.1f} s, "
        f"orbit {first['orbit_time_s']:.1f} s -> {out}")
