"""glass compare: spec validation, start sets, one row per law x start, outputs, CLI."""

import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from glass_guidance.cli import main
from glass_guidance.compare.runner import TABLE_COLUMNS, run_compare, write_compare
from glass_guidance.compare.spec import parse_compare

BASE = {
    "curve": {"type": "circle", "radius": 200.0},
    "vehicle": {"model": "kinematic", "speed": 20.0},
    "laws": {"names": ["glass", "arcsine"]},
    "gains": {"mode": "matched", "reference": "glass", "reference_gain": 0.005},
    "starts": {"mode": "grid", "range_m": [15.0, 650.0], "bearing_deg": [-29.0, 100.0]},
    "run": {"t_final": 120.0, "tube": 0.5},
}


def _with(**changes):
    data = {k: dict(v) for k, v in BASE.items()}
    for path, value in changes.items():
        sec, _, key = path.partition("__")
        if key:
            data[sec][key] = value
        else:
            data[sec] = value
    return data


@pytest.mark.parametrize("changes, field", [
    ({"extra": {}}, "[extra]: unknown section"),
    ({"laws__names": ["glass", "pothen"]}, "laws"),
    ({"gains__mode": "best"}, "gains.mode"),
    ({"gains__reference_gain": None}, "gains"),
    ({"starts__mode": "random"}, "starts"),
    ({"starts__showcase": 99}, "starts.showcase"),
    ({"starts__range_m": [-5.0]}, "starts.range_m"),
    ({"curve": {"type": "lame", "a": 300.0, "b": 200.0, "n": 4.0}}, "laws.names"),
    ({"vehicle": {"model": "jet"}}, "vehicle.model"),
    ({"run__tube": 0.0}, "run.tube"),
    ({"gains__fixed": ["frew"]}, "gains"),
])
def test_bad_compare_files_name_the_field(changes, field):
    data = _with(**changes)
    if data["gains"].get("reference_gain", 0) is None:
        del data["gains"]["reference_gain"]
    with pytest.raises(ValueError) as exc:
        parse_compare(data, "c.toml")
    msg = str(exc.value)
    assert field in msg and "\n" not in msg


def test_grid_and_random_start_sets():
    spec = parse_compare(_with(starts__heading_deg=[180.0, 90.0]))
    st = spec.starts_table()
    assert len(st["x"]) == 2 * 2 * 2
    assert np.allclose(np.hypot(st["x"], st["y"]), st["range_m"])
    # heading is the look angle: 180 deg flies at the centre
    i = int(np.flatnonzero(st["heading_deg"] == 180.0)[0])
    vx, vy = math.cos(st["course"][i]), math.sin(st["course"][i])
    assert vx * st["x"][i] + vy * st["y"][i] == pytest.approx(-st["range_m"][i])
    rnd = {"mode": "random", "range_m": [50.0, 600.0], "bearing_deg": [-180.0, 180.0],
           "heading_deg": [-180.0, 180.0], "n": 40, "seed": 3}
    a = parse_compare(_with(starts=rnd)).starts_table()
    b = parse_compare(_with(starts=rnd)).starts_table()
    c = parse_compare(_with(starts={**rnd, "seed": 4})).starts_table()
    assert np.array_equal(a["x"], b["x"]) and not np.array_equal(a["x"], c["x"])
    assert a["range_m"].min() >= 50.0 and a["range_m"].max() <= 600.0


@pytest.mark.slow
def test_matched_run_one_row_per_law_and_start_with_statuses(tmp_path):
    spec = parse_compare(_with())
    res = run_compare(spec)
    tab = res.table
    assert list(tab.columns) == list(TABLE_COLUMNS)
    assert len(tab) == 2 * 4 and set(tab["law"]) == {"glass", "arcsine"}
    # matched: equal near-orbit convergence rate V k_G = 0.1 1/s
    assert np.allclose(res.gains["near_orbit_rate_1_s"], 20.0 * 0.005)
    assert res.gains.set_index("law").loc["arcsine", "gain"] == pytest.approx(-1.0)
    # arcsine is undefined at 15 m (|k e_D| = 12.3 > 1): a row with that status, not a crash
    ark = tab[(tab["law"] == "arcsine") & (tab["range0_m"] == 15.0)]
    assert len(ark) == 2 and set(ark["status"]) == {"infeasible"}
    gl = tab[tab["law"] == "glass"]
    assert set(gl["status"]) == {"ok"} and np.all(np.isfinite(gl["tube_entry_time_s"]))
    files = write_compare(res, tmp_path)
    names = {f.name for f in files}
    assert {"results.parquet", "results.csv", "gains.csv", "summary.md", "trajectories.png",
            "distributions.png", "compare.toml"} <= names
    back = pd.read_parquet(tmp_path / "results.parquet")
    assert len(back) == len(tab) and list(back["status"]) == list(tab["status"])
    md = (tmp_path / "summary.md").read_text()
    assert "Gains: matched" in md and "| arcsine |" in md and "infeasible 2" in md
    # the resolved input reproduces the same spec
    import tomllib

    again = parse_compare(tomllib.loads((tmp_path / "compare.toml").read_text()))
    assert again.to_dict() == spec.to_dict()


@pytest.mark.slow
def test_tuned_mode_respects_the_limit_and_names_the_mode(tmp_path):
    data = _with(laws__names=["glass", "nelson"], gains={"mode": "tuned", "omega_max": 0.5},
                 starts={"range_m": [514.78], "bearing_deg": [-29.05]})
    res = run_compare(parse_compare(data))
    assert set(res.gains["gain_mode"]) == {"tuned"}
    assert res.gains["feasible_under_limit"].all()
    # kinematic vehicle = the tuning model, so the simulated peak respects the limit
    assert (res.table["peak_turn_rate_rad_s"] <= 0.5 + 1e-9).all()
    assert res.gains.set_index("law").loc["glass", "gain"] == pytest.approx(0.05644, rel=1e-3)
    write_compare(res, tmp_path, figures=False)
    assert "Gains: tuned" in (tmp_path / "summary.md").read_text()


@pytest.mark.slow
def test_fixed_gains_keep_the_published_values():
    data = _with(laws__names=["glass", "lyapunov", "l1"],
                 gains={"mode": "matched", "rate": 0.3, "fixed": ["lyapunov", "l1"]},
                 starts={"range_m": [400.0], "bearing_deg": [10.0]})
    res = run_compare(parse_compare(data))
    g = res.gains.set_index("law")
    assert g.loc["lyapunov", "gain"] == 2.0 and g.loc["l1", "gain"] == 17.0
    assert list(g["gain_mode"]) == ["matched", "fixed", "fixed"]
    assert g.loc["glass", "near_orbit_rate_1_s"] == pytest.approx(0.3)
    assert set(res.table.loc[res.table["law"] == "l1", "gain_mode"]) == {"fixed"}


@pytest.mark.parametrize("changes, want", [
    ({"laws__names": ["glass", "pid"]}, "c.toml: laws.names: unknown law 'pid' (expected one "
                                        "of glass, arcsine, lyapunov, nelson, l1, npfg)"),
    ({"laws__names": ["glass", "glass"]}, "c.toml: laws.names: law 'glass' listed twice"),
    ({"laws__params": {"pid": {"k": 1.0}}}, "c.toml: laws.params: unknown law 'pid'"),
    ({"gains__fixed": ["pid"]}, "c.toml: gains.fixed: unknown law 'pid'"),
    ({"gains__reference": "pid"}, "c.toml: gains.reference: unknown reference law 'pid'"),
])
def test_unknown_law_names_the_field_and_only_the_bad_value(changes, want):
    with pytest.raises(ValueError) as exc:
        parse_compare(_with(**changes), "c.toml")
    msg = str(exc.value)
    assert msg.startswith(want), msg
    assert "(file)" not in msg and "{" not in msg and "got" not in msg


def test_start_courses_are_wrapped_like_the_rest_of_the_package():
    from glass_guidance.core.angles import wrap_angle

    spec = parse_compare(_with(starts={"mode": "grid", "range_m": [300.0],
                                       "bearing_deg": [-170.0, 0.0, 170.0],
                                       "heading_deg": [10.0, 180.0, -180.0]}))
    st = spec.starts_table()
    c = st["course"]
    assert np.all((c >= -math.pi) & (c < math.pi))
    raw = np.radians(st["bearing_deg"]) + np.radians(st["heading_deg"])
    np.testing.assert_array_equal(c, wrap_angle(raw))
    # -170 + (-180) = -350 deg -> +10 deg; 0 + 180 -> -180 (the half-open interval)
    assert math.degrees(c[2]) == pytest.approx(10.0)
    assert math.degrees(c[4]) == pytest.approx(-180.0)
    nan = parse_compare(_with()).starts_table()["course"]
    assert np.isnan(nan).all()


def test_cli_compare_bad_file_exits_2(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[curve]\ntype = "circle"\nradius = 200.0\n[vehicle]\nmodel = "kinematic"\n'
                 '[starts]\nrange_m = [100.0]\n[laws]\nnames = ["glas"]\n')
    r = CliRunner().invoke(main, ["compare", str(f), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2
    assert "laws" in r.output and "glas" in r.output
    assert not (tmp_path / "o").exists()


def test_cli_tune_needs_a_limit(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[curve]\ntype = "circle"\nradius = 200.0\n[guidance]\nlaw = "glass"\n'
                 '[vehicle]\nmodel = "kinematic"\n[initial]\nposition = [450.0, -250.0]\n')
    r = CliRunner().invoke(main, ["tune", str(f)])
    assert r.exit_code == 2 and "--omega-max" in r.output


@pytest.mark.slow
def test_cli_tune_example_gives_glass_best_gain(tmp_path):
    out = tmp_path / "tuned.toml"
    r = CliRunner().invoke(main, ["tune", "examples/tune_glass_outside.toml", "--write", str(out)])
    assert r.exit_code == 0, r.output
    assert "best k = 0.0564" in r.output and "closed-form" in r.output
    assert 'law = "glass"' in out.read_text() and "k = 0.0564" in out.read_text()
