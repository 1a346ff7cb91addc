"""Flights flown piece by piece: multi-leg missions, a centre track, a wind estimate in flight.

The properties: a flight cut into pieces whose parameters do not change is step for step the
flight in one piece (state, law and noise carry over); a track's world positions are the
relative ones plus the centre's displacement; on every straight segment of the track GLASS
with feed-forward settles below 1e-3 m; the mirror image (y -> -y, CW) flies the mirror
flight; the law on the estimated wind stays within its stated bound while the uncorrected law
does not; bad legs and tracks are one-line errors.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from glass_guidance.cli import main
from glass_guidance.io.scenario import ScenarioError, load_scenario, parse_scenario
from glass_guidance.run import run_scenario
from glass_guidance.run.piecewise import plan_pieces

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

BASE = {
    "curve": {"type": "circle", "radius": 200.0},
    "guidance": {"law": "glass", "k": 0.02},
    "vehicle": {"model": "course-loop", "speed": 20.0, "k_chi": 50.0, "omega_max": 0.5,
                "feedforward": True},
    "initial": {"position": [450.0, -250.0]},
    "run": {"tube": 0.05},
}


def _scn(**changes):
    data = {k: dict(v) for k, v in BASE.items()}
    for k, v in changes.items():  # a new law or model replaces the section
        keep = k != "leg" and not {"law", "model", "type"} & set(v)
        data[k] = {**data.get(k, {}), **v} if keep else v
    return parse_scenario(data, "test.toml")


@pytest.mark.parametrize("noise", [0.0, 0.7])
def test_legs_without_changes_are_the_flight_in_one_piece(noise):
    # boundaries on the step grid of a binary step (1/64 s): the same steps to the last bit;
    # the middle leg is one step long
    run = {"tube": 0.05, "dt": 1 / 64, "position_noise_std": noise}
    one = run_scenario(_scn(run={**run, "t_final": 60.0}))
    legs = [{"duration": 17.25}, {"duration": 1 / 64}, {"duration": 42.734375, "name": "rest"}]
    three = run_scenario(_scn(run=run, leg=legs))
    a, b = one.timeseries, three.timeseries
    assert three.summary["pieces"] == 3
    assert len(a) == len(b)
    np.testing.assert_allclose(b["t"], a["t"], rtol=0, atol=1e-9)
    for col in ("x", "y", "e", "state_chi", "state_chi_f"):
        assert np.array_equal(a[col].to_numpy(), b[col].to_numpy()), col
    s1, s3 = one.summary, three.summary
    for key in ("tube_entry_time_s", "tube_settle_time_s", "final_error_m", "min_range_m"):
        if s1[key] is None:
            assert s3[key] is None
        else:
            assert s3[key] == pytest.approx(s1[key], abs=1e-3), key
    assert s3["steady_state_error_m"] == pytest.approx(s1["steady_state_error_m"], rel=5e-3)
    assert [leg["name"] for leg in s3["legs"]] == ["leg 1", "leg 2", "rest"]
    assert sum(leg["end_time_s"] for leg in s3["legs"]) == pytest.approx(60.0)


def test_os4_legs_change_altitude_and_carry_the_state():
    common = {"vehicle": {"model": "os4", "speed": 2.0, "target_altitude": 5.0},
              "curve": {"type": "circle", "radius": 5.0}, "guidance": {"law": "glass", "k": 0.5},
              "initial": {"position": [9.0, 0.0, 5.0]}, "run": {"tube": 0.05, "dt": 1 / 128}}
    one = run_scenario(parse_scenario({**common, "run": {**common["run"], "t_final": 12.0}}))
    split = run_scenario(parse_scenario({**common, "leg": [
        {"duration": 6.0}, {"duration": 6.0}]}))
    assert np.array_equal(one.timeseries["state_z"], split.timeseries["state_z"])
    climb = run_scenario(parse_scenario({**common, "leg": [
        {"duration": 6.0}, {"duration": 10.0, "vehicle": {"target_altitude": 8.0}}]}))
    ts = climb.timeseries
    first = ts[ts.t <= 6.0]
    assert np.array_equal(first["state_z"], one.timeseries["state_z"][:len(first)])
    leg2 = climb.summary["legs"][1]
    assert leg2["changes"] == {"vehicle": {"target_altitude": 8.0}}
    assert leg2["altitude_settle_time_s"] is not None and leg2["altitude_settle_time_s"] < 8.0
    assert abs(ts["state_z"].iloc[-1] - 8.0) < 0.05
    assert set(ts["target_altitude"]) == {5.0, 8.0}


def test_track_world_positions_and_segments_settle():
    res = run_scenario(load_scenario(EXAMPLES / "moving_track.toml"))
    scn, ts = res.scenario, res.timeseries
    assert res.summary["status"] == "ok"
    track = scn.track
    assert track is not None and scn.curve.center == track.xy[0].tolist()
    off = track.offset(ts["t"].to_numpy())
    np.testing.assert_allclose(ts["x_world"] - ts["x"], off[:, 0], atol=1e-9)
    np.testing.assert_allclose(ts["y_world"] - ts["y"], off[:, 1], atol=1e-9)
    # the last 5 s of each straight segment (and of the hold after the track ends)
    ends = [*track.t[1:].tolist(), float(ts["t"].iloc[-1])]
    for end in ends:
        window = ts[(ts.t > end - 5.0) & (ts.t <= end)]
        assert np.abs(window["e"]).max() < 1e-3, end
    # a segment's vertex moves the centre: the world orbit is not the relative one
    assert np.abs(ts["x_world"] - ts["x"]).max() == pytest.approx(300.0, abs=1e-6)


def test_one_segment_track_is_the_constant_velocity_flight(tmp_path):
    (tmp_path / "t.csv").write_text("t,x,y\n0,0,0\n80,400,0\n")
    curve = {"type": "circle", "radius": 200.0}
    moving = run_scenario(parse_scenario({**BASE, "curve": {**curve, "velocity": [5.0, 0.0]},
                                          "run": {"tube": 0.05, "t_final": 80.0}}))
    track = run_scenario(parse_scenario({**BASE, "curve": {**curve, "track": "t.csv"},
                                         "run": {"tube": 0.05, "t_final": 80.0}},
                                        str(tmp_path / "s.toml")))
    assert np.array_equal(moving.timeseries["e"], track.timeseries["e"])
    np.testing.assert_allclose(track.timeseries["x_world"], moving.timeseries["x_world"],
                               atol=1e-9)


def test_track_mirror_flies_the_mirror_flight(tmp_path):
    rows = [(0, 0, 0), (40, 200, 60), (70, 200, -90)]
    for name, sy in (("ccw", 1), ("cw", -1)):
        (tmp_path / f"{name}.csv").write_text(
            "t,x,y\n" + "".join(f"{t},{x},{sy * y}\n" for t, x, y in rows))
    out = {}
    for name, sy in (("ccw", 1), ("cw", -1)):
        data = {**BASE, "curve": {"type": "circle", "radius": 200.0, "track": f"{name}.csv"},
                "guidance": {"law": "glass", "k": 0.02, "direction": name},
                "initial": {"position": [450.0, -250.0 * sy]},
                "run": {"tube": 0.05, "t_final": 90.0}}
        out[name] = run_scenario(parse_scenario(data, str(tmp_path / "s.toml"))).timeseries
    np.testing.assert_allclose(out["cw"]["e"], out["ccw"]["e"], atol=1e-7)
    np.testing.assert_allclose(out["cw"]["y_world"], -out["ccw"]["y_world"], atol=1e-6)


@pytest.mark.slow
def test_glass_on_the_estimated_wind_holds_its_bound():
    """Stated bound: with the estimate (τ = 5 s, 0.3 m/s velocity noise) |e| < 0.1 m over the
    last 40 s (measured 0.03 m) and the final estimate within 0.3 m/s of the true 8 m/s wind;
    without noise the estimate is within 1e-3 m/s and |e| < 1e-3 m; the uncorrected law
    oscillates by more than 1 m."""
    wind = {"velocity": [5.657, 5.657]}
    base = {"run": {"t_final": 150.0, "tube": 0.05}}
    noisy = run_scenario(_scn(wind={**wind, "estimate": True, "measurement_noise_std": 0.3,
                                    "seed": 1}, **base))
    clean = run_scenario(_scn(wind={**wind, "estimate": True}, **base))
    plain = run_scenario(_scn(wind=wind, guidance={"wind_correction": False}, **base))
    for res, bound in ((noisy, 0.1), (clean, 1e-3)):
        ts = res.timeseries
        tail = ts[ts.t > 110.0]
        assert np.abs(tail["e"]).max() < bound
        assert res.summary["status"] == "ok"
        lo, hi = res.summary["analytic_tube_entry_time_bounds_s"]
        assert lo <= res.summary["tube_entry_time_s"] <= hi
    err = np.hypot(*(np.array(noisy.summary["final_wind_estimate_m_s"]) - 5.657))
    assert err < 0.3
    assert np.hypot(*(np.array(clean.summary["final_wind_estimate_m_s"]) - 5.657)) < 1e-3
    tail = plain.timeseries[plain.timeseries.t > 110.0]
    assert np.abs(tail["e"]).max() > 1.0
    # the law held the estimate from no wind on
    assert noisy.timeseries[["wind_estimate_x", "wind_estimate_y"]].iloc[0].tolist() == [0, 0]


def test_pieces_cut_at_legs_vertices_and_estimate_steps(tmp_path):
    (tmp_path / "t.csv").write_text("t,x,y\n0,0,0\n2.5,1,0\n4,1,1\n")
    scn = parse_scenario({**BASE, "curve": {"type": "circle", "radius": 200.0,
                                            "track": "t.csv"},
                          "wind": {"velocity": [1.0, 0.0], "estimate": True,
                                   "estimate_dt": 1.0},
                          "leg": [{"duration": 3.0}, {"duration": 2.0}]},
                         str(tmp_path / "s.toml"))
    pieces = plan_pieces(scn, estimate=True)
    cuts = [p.t0 for p in pieces] + [pieces[-1].t1]
    assert cuts == pytest.approx([0, 1, 2, 2.5, 3, 4, 5])
    assert [p.leg for p in pieces] == [0, 0, 0, 0, 1, 1]
    assert [p.segment for p in pieces] == [0, 0, 0, 1, 1, 2]


@pytest.mark.parametrize("change, match", [
    ({"leg": [{"duration": 5.0, "guidance": {"law": "l1"}}]}, "leg 1: guidance.law: a leg"),
    ({"leg": [{"duration": 5.0, "vehicle": {"speed": -1.0}}]}, "leg 1: vehicle.speed"),
    ({"leg": [{"duration": 5.0, "wind": {"estimate": True}}]}, "wind.estimate: a leg can"),
    ({"leg": [{"duration": 0.0}]}, "leg 1: duration"),
    ({"leg": [{"duration": 5.0, "curve": {"radius": 3.0}}]}, "leg 1: curve: unknown field"),
    ({"leg": [{"duration": 5.0}], "run": {"tube": 0.05, "t_final": 9.0}}, "differs from"),
    ({"wind": {"velocity": [1.0, 0.0], "estimate": True},
      "guidance": {"law": "l1", "period": 20.0}}, "wind.estimate: law 'l1'"),
    ({"wind": {"velocity": [1.0, 0.0], "estimate": True},
      "guidance": {"wind_correction": False}}, "wind.estimate: law 'glass'"),
])
def test_bad_legs_and_estimates_are_one_line_errors(change, match):
    with pytest.raises(ScenarioError, match=match) as info:
        _scn(**change)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("text, match", [
    (None, "file not found"),
    ("time,x,y\n0,0,0\n1,1,1\n", "header t,x,y"),
    ("t,x,y\n0,0,0\n", "at least two rows"),
    ("t,x,y\n1,0,0\n2,1,1\n", "start at t = 0"),
    ("t,x,y\n0,0,0\n2,1,1\n2,3,3\n", r"strictly increasing \(row 3\)"),
    ("t,x,y\n0,0,0\n1,a,1\n", "three numbers"),
    ("t,x,y\n0,0,0\n1,nan,1\n", "non-finite"),
    ("t,x,y\n0,0,0\n1,30,0\n", "must be below"),  # 30 m/s centre: |w - v_c| >= V
])
def test_bad_tracks_are_one_line_errors(tmp_path, text, match):
    if text is not None:
        (tmp_path / "t.csv").write_text(text)
    data = {**BASE, "curve": {"type": "circle", "radius": 200.0, "track": "t.csv"}}
    with pytest.raises(ScenarioError, match=match) as info:
        parse_scenario(data, str(tmp_path / "s.toml"))
    assert "\n" not in str(info.value)


def test_track_with_velocity_or_other_centre_is_refused(tmp_path):
    (tmp_path / "t.csv").write_text("t,x,y\n0,5,5\n10,6,6\n")
    src = str(tmp_path / "s.toml")
    curve = {"type": "circle", "radius": 200.0, "track": "t.csv"}
    with pytest.raises(ScenarioError, match="either curve.velocity or curve.track"):
        parse_scenario({**BASE, "curve": {**curve, "velocity": [1.0, 0.0]}}, src)
    with pytest.raises(ScenarioError, match="differs from the track's first point"):
        parse_scenario({**BASE, "curve": {**curve, "center": [0.0, 0.0]}}, src)
    scn = parse_scenario({**BASE, "curve": {**curve, "center": [5.0, 5.0]}}, src)
    assert scn.build()[0].curve.center == (5.0, 5.0)


def test_cli_runs_a_mission_and_writes_its_legs(tmp_path):
    scn = tmp_path / "m.toml"
    scn.write_text(
        '[curve]\ntype = "circle"\nradius = 200.0\n[guidance]\nlaw = "glass"\nk = 0.02\n'
        '[vehicle]\nmodel = "kinematic"\nspeed = 20.0\n[initial]\nposition = [450.0, -250.0]\n'
        '[run]\ntube = 0.05\n[[leg]]\nname = "approach"\nduration = 30.0\n'
        '[[leg]]\nname = "orbit"\nduration = 70.0\n[leg.guidance]\nk = 0.05\n')
    out = tmp_path / "run"
    res = CliRunner().invoke(main, ["run", str(scn), "--out", str(out), "--no-figure"])
    assert res.exit_code == 0, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 3 and lines[1].lstrip().startswith("approach (0-30 s)")
    summary = json.loads((out / "summary.json").read_text())
    assert [leg["name"] for leg in summary["legs"]] == ["approach", "orbit"]
    assert summary["legs"][1]["changes"] == {"guidance": {"k": 0.05}}
    assert summary["legs"][1]["orbits"] == pytest.approx(70.0 * 20.0 / (2 * math.pi * 200.0),
                                                         rel=1e-3)
    written = load_scenario(out / "scenario.toml")  # the resolved mission reads back
    assert [leg.name for leg in written.legs] == ["approach", "orbit"]
    bad = tmp_path / "bad.toml"
    bad.write_text(scn.read_text().replace("duration = 70.0", "duration = -1.0"))
    res = CliRunner().invoke(main, ["run", str(bad), "--out", str(tmp_path / "bad")])
    assert res.exit_code == 2 and res.output.count("\n") == 1
    assert "leg 2: duration" in res.output and not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_rotorpy_legs_continue_the_flight():
    """Legs on RotorPy (another simulator) continue from its final state: two unchanged legs
    fly the one-leg flight, and the leg metrics' times are from each leg's start."""
    pytest.importorskip("rotorpy")
    common = {"curve": {"type": "circle", "radius": 10.0}, "guidance": {"law": "glass", "k": 0.2},
              "vehicle": {"model": "rotorpy", "speed": 3.0, "target_altitude": 2.0},
              "initial": {"position": [30.0, 0.0, 2.0]}, "run": {"tube": 0.5}}
    one = run_scenario(parse_scenario({**common, "run": {"tube": 0.5, "t_final": 16.0}}))
    two = run_scenario(parse_scenario({**common, "leg": [{"duration": 8.0},
                                                         {"duration": 8.0}]}))
    a, b = one.timeseries, two.timeseries
    assert len(a) == len(b)
    np.testing.assert_allclose(b[["x", "y", "z"]], a[["x", "y", "z"]], rtol=0, atol=1e-9)
    entry = one.summary["tube_entry_time_s"]
    assert two.summary["tube_entry_time_s"] == pytest.approx(entry, abs=1e-6)
    legs = two.summary["legs"]
    assert legs[0]["end_time_s"] == pytest.approx(8.0)
    assert legs[1]["end_time_s"] == pytest.approx(8.0)
    assert set(b["leg"]) == {0, 1}


@pytest.mark.parametrize("text, field", [
    ('[[leg]]\nduration = 30.0\n', "[[leg]]"),
    ('[wind]\nvelocity = [2.0, 0.0]\nestimate = true\n', "wind.estimate"),
])
def test_one_run_tools_refuse_a_changing_flight(tmp_path, text, field):
    """glass tune, a sweep and a flight stack fly one fixed run: a mission, a track or an
    estimate is a one-line error naming the field, never silently a different flight."""
    from glass_guidance.online import Guidance
    from glass_guidance.sweep.expand import build_scenario

    src = tmp_path / "s.toml"
    src.write_text('[curve]\ntype = "circle"\nradius = 200.0\n[guidance]\nlaw = "glass"\n'
                   'k = 0.02\n[vehicle]\nmodel = "course-loop"\nspeed = 20.0\n'
                   '[initial]\nposition = [450.0, -250.0]\n[run]\ntube = 0.05\n' + text)
    res = CliRunner().invoke(main, ["tune", str(src)])
    assert res.exit_code == 2 and res.output.count("\n") == 1 and field in res.output
    with pytest.raises(ScenarioError, match=re.escape(field)):
        build_scenario(load_scenario(src).to_dict(), str(src))
    if field == "[[leg]]":
        with pytest.raises(ScenarioError, match=re.escape(field)):
            Guidance.from_scenario(src)
    else:  # a flight stack may estimate the wind itself
        assert Guidance.from_scenario(src).estimating_wind


def test_flight_stack_refuses_a_moving_centre(tmp_path):
    src = tmp_path / "s.toml"
    src.write_text((EXAMPLES / "moving_centre.toml").read_text())
    from glass_guidance.online import Guidance

    with pytest.raises(ScenarioError, match="curve.velocity: Guidance.from_scenario"):
        Guidance.from_scenario(src)
