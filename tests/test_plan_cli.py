"""``glass plan`` end to end: files written, plan.json consistent with the footprint, the
mission that ``glass run`` accepts and flies leg by leg, and bad inputs as one-line errors (exit 2,
nothing written)."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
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
    assert names == ["mission.toml", "plan.json", "plan.png"]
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


def test_mission_flies_every_layer_kinematic(building, tmp_path):
    """``glass run mission.toml`` flies the approach and one orbit per layer and reports each
    leg: the approach enters the tube at the plan's closed-form time, every layer leg stays in
    the tube and sweeps at least one whole orbit."""
    _, out = building
    scn = load_scenario(out / "mission.toml")
    plan = json.loads((out / "plan.json").read_text())
    assert scn.vehicle.model == "kinematic"
    assert [leg.name for leg in scn.legs] == ["approach"] + [
        f"layer {ly['index']}" for ly in plan["layers"]]
    res = CliRunner().invoke(main, ["run", str(out / "mission.toml"), "--out",
                                    str(tmp_path / "run"), "--no-figure"])
    assert res.exit_code == 0, res.output
    assert res.output.count("\n") == 1 + len(scn.legs)  # the flight, then a line per leg
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "ok"
    legs = summary["legs"]
    assert [leg["name"] for leg in legs] == [leg.name for leg in scn.legs]
    assert legs[0]["tube_entry_time_s"] == pytest.approx(
        plan["layers"][0]["predicted_tube_entry_time_s"], abs=0.05)
    for leg in legs[1:]:
        assert leg["status"] == "ok" and leg["tube_last_exit_time_s"] is None
        assert leg["orbits"] >= 1.0
        assert leg["end_s"] - leg["start_s"] == pytest.approx(leg["end_time_s"])
    assert summary["peak_turn_rate_rad_s"] <= 1.0 + 1e-3
    assert summary["end_time_s"] == pytest.approx(sum(leg.duration for leg in scn.legs))


def test_os4_mission_is_valid(tmp_path):
    res, out = _plan(tmp_path, EXAMPLES / "l_building.geojson", "--layers", "5:15:5",
                     "--no-figure")
    assert res.exit_code == 0, res.output
    assert "not convex" in res.output
    scn = load_scenario(out / "mission.toml")
    assert scn.vehicle.model == "os4"
    assert scn.initial.position[2] == pytest.approx(5.0)
    legs = scn.leg_scenarios()
    assert [name for name, _ in legs] == ["approach", "layer 1", "layer 2", "layer 3"]
    assert [leg.vehicle.target_altitude for _, leg in legs] == pytest.approx([5, 5, 10, 15])
    plan = json.loads((out / "plan.json").read_text())
    assert [leg.get("target_altitude_m") for leg in plan["mission"]["legs"]] == [
        None, None, 10.0, 15.0]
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
def test_os4_mission_flies(tmp_path):
    """The OS4 flies the whole inspection: the approach enters the tube within 3 s of the
    ideal closed form (its course loop lags), and each layer leg reaches its altitude within
    the leg, holds it, stays on the curve and sweeps a whole orbit."""
    res, out = _plan(tmp_path, EXAMPLES / "building.geojson", "--layers", "5:15:5",
                     "--no-figure")
    assert res.exit_code == 0, res.output
    run = CliRunner().invoke(main, ["run", str(out / "mission.toml"), "--out",
                                    str(tmp_path / "run"), "--no-figure"])
    assert run.exit_code == 0, run.output
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    plan = json.loads((out / "plan.json").read_text())
    assert s["status"] == "ok"
    legs = s["legs"]
    pred = plan["layers"][0]["predicted_tube_entry_time_s"]
    assert pred <= legs[0]["tube_entry_time_s"] <= pred + 3.0
    ts = pd.read_csv(tmp_path / "run" / "timeseries.csv")
    for leg, ly in zip(legs[1:], plan["layers"], strict=True):
        z = ly["altitude_abs_m"]
        settle = leg["altitude_settle_time_s"]
        assert settle is not None and settle < 0.5 * (leg["end_s"] - leg["start_s"])
        held = ts[(ts.t >= leg["start_s"] + settle) & (ts.t <= leg["end_s"])]
        assert np.abs(held["state_z"] - z).max() <= 0.5  # the tube, also in altitude
        assert leg["orbits"] >= 1.0
        assert leg["tube_last_exit_time_s"] is None
        assert leg["steady_state_error_m"] < 0.01


@pytest.mark.slow
def test_rotorpy_mission_flies(tmp_path):
    """The same mission on RotorPy's Hummingbird (its own SE3 controller), leg after leg from
    the state the previous leg ended in: at 3 m/s every layer leg reaches its altitude, stays
    in the tube and sweeps a whole orbit. (At 5 m/s the 3 m climb couples into RotorPy's
    horizontal tracking and |e| reaches 0.504 m, just out of the 0.5 m tube: measured.)"""
    pytest.importorskip("rotorpy")
    res, out = _plan(tmp_path, EXAMPLES / "building.geojson", "--layers", "3:6:3",
                     "--vehicle", "rotorpy", "--speed", "3", "--no-figure")
    assert res.exit_code == 0, res.output
    scn = load_scenario(out / "mission.toml")
    assert scn.vehicle.model == "rotorpy" and len(scn.legs) == 3
    run = CliRunner().invoke(main, ["run", str(out / "mission.toml"), "--out",
                                    str(tmp_path / "run"), "--no-figure"])
    assert run.exit_code == 0, run.output
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["status"] == "ok"
    for leg in s["legs"][1:]:
        assert leg["status"] == "ok" and leg["tube_last_exit_time_s"] is None
        assert leg["altitude_settle_time_s"] is not None and leg["orbits"] >= 1.0
        assert leg["steady_state_error_m"] < 0.01
    ts = pd.read_csv(tmp_path / "run" / "timeseries.csv")
    assert set(ts["target_altitude"]) == {3.0, 6.0}
    assert abs(ts["z"].iloc[-1] - 6.0) < 0.05
