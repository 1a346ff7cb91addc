"""``glass plan`` end to end: files written, plan.json consistent with the footprint, layer
scenarios that ``glass run`` accepts and flies, and bad inputs as one-line errors (exit 2,
nothing written)."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

shapely = pytest.importorskip("shapely")
pytest.importorskip("pyproj")

from glass_guidance.analysis.closed_form import tube_entry_time  # noqa: E402
from glass_guidance.cli import main  # noqa: E402
from glass_guidance.geometry.curves import curve_from_params  # noqa: E402
from glass_guidance.io.scenario import load_scenario  # noqa: E402
from glass_guidance.planning.footprint import read_footprint  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ARGS = ["--standoff", "10", "--speed", "5", "--omega-max", "1"]


def _plan(tmp_path, src, *extra):
    out = tmp_path / "plan"
    res = CliRunner().invoke(main, ["plan", str(src), *ARGS, *extra, "--out", str(out)])
    return res, out


@pytest.fixture(scope="module")
def building(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("b")
    res, out = _plan(tmp, EXAMPLES / "building.geojson", "--camera-vfov", "60",
                     "--vehicle", "kinematic")
    assert res.exit_code == 0, res.output
    return res, out


def test_building_plan_files_and_metrics(building):
    res, out = building
    names = sorted(p.name for p in out.iterdir())
    assert names == ["layer_01.toml", "layer_02.toml", "layer_03.toml", "plan.json", "plan.png"]
    assert "tangent plane" in res.output  # the lon/lat projection is said
    plan = json.loads((out / "plan.json").read_text())
    assert plan["status"] == "ok"
    # metrics re-measured here from the written curve and the footprint read independently
    fp = read_footprint(EXAMPLES / "building.geojson")
    c = plan["curve"]
    assert c["type"] == "lame"
    g = np.linspace(-math.pi, math.pi, 10_000, endpoint=False)
    cp = [2, *c["center"], math.radians(c["rotation_deg"]), c["a"], c["b"], c["n"]]
    curve = curve_from_params(cp)
    r = curve.r(g)
    x, y = curve.center[0] + r * np.cos(g), curve.center[1] + r * np.sin(g)
    d = shapely.distance(shapely.points(x, y), fp.polygon)
    assert d.min() >= 10.0 - 0.01 and d.max() - 10.0 < 1.5
    assert c["metrics"]["max_excess_m"] == pytest.approx(d.max() - 10.0, abs=1e-3)
    circ = plan["best_circle"]["metrics"]
    assert circ["path_length_m"] == pytest.approx(203.3, abs=0.1)
    assert plan["saving"]["path_length_fraction"] >= 0.08
    assert c["metrics"]["min_radius_of_curvature_m"] >= 5.0
    # the rectangle's long side is 25 degrees from east in the example
    assert math.remainder(c["rotation_deg"] - 25.0, 180.0) == pytest.approx(0.0, abs=0.05)
    # layers: camera coverage of the 24 m building; predictions from the closed form
    assert plan["layer_source"]["method"] == "camera"
    zs = [ly["altitude_m"] for ly in plan["layers"]]
    h = plan["layer_source"]["image_height_m"]
    assert zs[0] - h / 2 == pytest.approx(0.0) and zs[-1] + h / 2 == pytest.approx(24.0)
    k, e0 = plan["gain"]["k"], plan["start"]["initial_error_m"]
    for ly in plan["layers"]:
        assert ly["yaw"] == "face-curve"
        assert ly["predicted_tube_entry_time_s"] == pytest.approx(
            float(tube_entry_time(e0, k, 5.0, 0.5)))
        assert ly["orbit_time_s"] == pytest.approx(c["metrics"]["path_length_m"] / 5.0)
    assert plan["gain"]["feasible"] and plan["gain"]["peak_turn_rate_rad_s"] <= 1.0 + 1e-9


def test_layer_scenario_runs_unchanged(building, tmp_path):
    _, out = building
    scn = load_scenario(out / "layer_02.toml")
    assert scn.vehicle.model == "kinematic"
    res = CliRunner().invoke(main, ["run", str(out / "layer_02.toml"), "--out",
                                    str(tmp_path / "run"), "--no-figure"])
    assert res.exit_code == 0, res.output
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    plan = json.loads((out / "plan.json").read_text())
    assert summary["status"] == "ok"
    # the kinematic run enters the tube at the plan's predicted (closed-form) time
    assert summary["tube_entry_time_s"] == pytest.approx(
        plan["layers"][1]["predicted_tube_entry_time_s"], abs=0.05)
    assert summary["peak_turn_rate_rad_s"] <= 1.0 + 1e-3


def test_os4_scenarios_are_valid(tmp_path):
    res, out = _plan(tmp_path, EXAMPLES / "l_building.geojson", "--layers", "5:15:5",
                     "--no-figure")
    assert res.exit_code == 0, res.output
    assert "not convex" in res.output
    for i, z in enumerate((5.0, 10.0, 15.0), 1):
        scn = load_scenario(out / f"layer_{i:02d}.toml")
        assert scn.vehicle.model == "os4"
        assert scn.vehicle.target_altitude == pytest.approx(z)
        assert scn.initial.position[2] == pytest.approx(z)
    plan = json.loads((out / "plan.json").read_text())
    fp = read_footprint(EXAMPLES / "l_building.geojson")
    assert not fp.convex
    assert plan["curve"]["metrics"]["min_distance_m"] >= 10.0 - 0.01
    assert plan["curve"]["metrics"]["max_excess_m"] < plan["best_circle"]["metrics"][
        "max_excess_m"]


@pytest.mark.parametrize("extra, text, match", [
    (["--standoff", "0"], None, "--standoff"),
    (["--speed", "-1"], None, "--speed"),
    (["--layers", "5:1:1"], None, "--layers"),
    (["--camera-vfov", "60"], "POLYGON ((0 0, 40 0, 40 20, 0 20, 0 0))", "height"),
    ([], "POLYGON ((0 0, 10 10, 10 0, 0 10, 0 0))", "self-intersecting"),
    ([], "POLYGON EMPTY", "empty"),
])
def test_bad_input_exit_2_nothing_written(tmp_path, extra, text, match):
    src = tmp_path / "f.wkt"
    src.write_text(text or "POLYGON ((0 0, 40 0, 40 20, 0 20, 0 0))")
    out = tmp_path / "plan"
    args = ["plan", str(src), *ARGS, *extra, "--out", str(out)]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("glass: error:") and match in lines[0]
    assert not out.exists()


def test_missing_geometry_packages_say_how_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "shapely", None)  # import shapely -> ImportError
    res, out = _plan(tmp_path, EXAMPLES / "building.geojson")
    assert res.exit_code == 2
    assert "pip install" in res.output and "[plan]" in res.output
    assert not out.exists()


@pytest.mark.slow
def test_os4_layer_flies(tmp_path):
    res, out = _plan(tmp_path, EXAMPLES / "building.geojson", "--layers", "8:8:1",
                     "--no-figure")
    assert res.exit_code == 0, res.output
    run = CliRunner().invoke(main, ["run", str(out / "layer_01.toml"), "--out",
                                    str(tmp_path / "run"), "--no-figure"])
    assert run.exit_code == 0, run.output
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    plan = json.loads((out / "plan.json").read_text())
    assert s["status"] == "ok"
    # the quadrotor lags the ideal closed form by its course loop, not by more than a few s
    pred = plan["layers"][0]["predicted_tube_entry_time_s"]
    assert pred <= s["tube_entry_time_s"] <= pred + 3.0
    assert abs(s["final_error_m"]) < 0.5


@pytest.mark.slow
def test_turn_limit_beyond_the_excess_bound_says_the_largest_feasible_radius(tmp_path):
    import re

    from glass_guidance.planning.fit import fit_standoff_curve

    src = tmp_path / "r.wkt"
    src.write_text("POLYGON ((-20 -10, 20 -10, 20 10, -20 10, -20 -10))")
    out = tmp_path / "plan"
    res = CliRunner().invoke(main, ["plan", str(src), "--standoff", "10", "--speed", "20",
                                    "--omega-max", "1", "--max-excess", "1.5", "--out",
                                    str(out)])
    assert res.exit_code == 2 and not out.exists()
    line = res.output.strip()
    assert line.startswith("glass: error: --omega-max:") and "\n" not in line
    r_ok = float(re.search(r"largest feasible V/omega_max is about ([0-9.]+) m", line)[1])
    assert 5.0 < r_ok < 20.0  # the free fit's corners (6.5 m) are below it, 20 m is above
    rect = np.array([[-20, -10], [20, -10], [20, 10], [-20, 10]], float)
    assert fit_standoff_curve(rect, 10.0, r_ok).metrics.max_excess_m <= 1.5
    assert fit_standoff_curve(rect, 10.0, 20.0).metrics.max_excess_m > 1.5
