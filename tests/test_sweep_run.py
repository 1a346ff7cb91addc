"""Sweep runs: correctness, determinism across chunking/threads, resume, outputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.sweep import SweepError, compute_runs, parse_sweep, run_sweep

BASE = {
    "curve": {"type": "circle", "radius": 200.0},
    "guidance": {"law": "glass", "k": 0.02},
    "vehicle": {"model": "course-loop", "speed": 20.0, "k_chi": 50.0, "omega_max": 0.5,
                "feedforward": True},
    "initial": {"position": [450.0, -250.0]},
    "run": {"t_final": 12.0, "tube": 0.5, "dt": 0.02},
}


def mc_spec(n=60, seed=5, **extra):
    return parse_sweep({"base": BASE, "grid": {"guidance.k": [0.02, 0.08]}, "monte_carlo": {
        "n": n, "seed": seed,
        "initial.position": {"dist": "annulus", "r_min": 150.0, "r_max": 260.0},
        "initial.course_deg": {"dist": "uniform", "low": -180.0, "high": 180.0}}, **extra})


def read(out):
    return pd.read_parquet(out / "runs.parquet")


def test_rows_match_closed_form_on_ideal_kinematics():
    base = {**BASE, "vehicle": {"model": "kinematic", "speed": 20.0},
            "run": {"t_final": 40.0, "tube": 0.5, "dt": 0.01}}
    spec = parse_sweep({"base": base, "grid": {"guidance.k": [0.02, 0.04, 0.08],
                                               "initial.position": [[450.0, -250.0],
                                                                    [50.0, -25.0]]}})
    t = compute_runs(spec, np.arange(spec.n_runs)).table
    assert list(t["run"]) == list(range(6))
    assert (t["status"] == "ok").all()
    want = [float(tube_entry_time(e0, k, 20.0, 0.5)) for e0, k in
            zip(t["initial_error_m"], t["guidance.k"], strict=True)]
    np.testing.assert_allclose(t["tube_entry_time_s"], want, atol=2e-3)
    np.testing.assert_allclose(t["analytic_tube_entry_time_s"], want, rtol=1e-12)
    assert t["initial.position[0]"].tolist() == [450.0, 50.0] * 3


def test_same_seed_same_table_whatever_chunk_size_and_threads(tmp_path):
    spec = mc_spec()
    a = run_sweep(spec, tmp_path / "a", chunk_size=7, workers=1, progress=False, report=False)
    b = run_sweep(spec, tmp_path / "b", chunk_size=50, workers=2, progress=False, report=False)
    assert a.n_chunks == 18 and b.n_chunks == 3
    ta, tb = read(tmp_path / "a"), read(tmp_path / "b")
    pd.testing.assert_frame_equal(ta, tb)
    assert ta["run"].tolist() == list(range(120))
    assert ta["seed"].is_unique
    # a different root seed changes the draws
    c = compute_runs(mc_spec(seed=6), np.arange(5)).table
    assert not np.allclose(c["initial.course_deg"], ta["initial.course_deg"][:5])


def test_interrupted_sweep_resumes_computing_only_what_is_missing(tmp_path):
    spec = mc_spec()
    ref = run_sweep(spec, tmp_path / "ref", chunk_size=120, progress=False, report=False)
    out = tmp_path / "run"
    seen = []

    def stop_after_three(a, b):
        seen.append((a, b))
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, chunk_size=16, progress=False, on_chunk=stop_after_three)
    files = sorted(p.name for p in (out / "chunks").iterdir())
    assert len(files) == 3 and not (out / "runs.parquet").exists()
    mtimes = {p: p.stat().st_mtime_ns for p in (out / "chunks").iterdir()}
    # resume with another chunk size: only the 72 missing runs are computed
    again = run_sweep(spec, out, chunk_size=25, progress=False)
    assert again.n_computed == 120 - 48
    assert all(p.stat().st_mtime_ns == m for p, m in mtimes.items())
    t = read(out)
    assert t["run"].tolist() == list(range(120))
    pd.testing.assert_frame_equal(t, read(tmp_path / "ref"))
    # a third run finds everything on disk
    assert run_sweep(spec, out, progress=False, report=False).n_computed == 0
    assert ref.n_computed == 120


def test_outputs_summary_figures_and_manifest(tmp_path):
    spec = mc_spec(n=10)
    res = run_sweep(spec, tmp_path / "o", chunk_size=8, progress=False)
    out = tmp_path / "o"
    md = (out / "summary.md").read_text()
    assert "runs: 20 = grid 2 × 10 Monte Carlo draws" in md
    assert "| ok | 20 |" in md
    assert {p.name for p in res.figures} == {"ecdf.png", "error_bands.png"}
    assert all(p.stat().st_size > 5000 for p in res.figures)
    assert len(pd.read_csv(out / "runs.csv")) == 20
    meta = pq.read_schema(out / "runs.parquet").names
    for col in ("run", "seed", "grid_index", "mc_index", "guidance.k", "initial.position[0]",
                "tube_entry_time_s", "analytic_tube_entry_time_s", "final_error_m", "status"):
        assert col in meta
    assert json.loads((out / "sweep.json").read_text())["n_runs"] == 20
    # a different sweep may not write into the same directory
    with pytest.raises(SweepError, match="different sweep"):
        run_sweep(mc_spec(n=10, seed=99), out, progress=False)


def test_grid_heatmap_and_timeseries(tmp_path):
    spec = parse_sweep({"base": BASE, "grid": {"guidance.k": [0.02, 0.04],
                                               "vehicle.k_chi": [10.0, 50.0, 90.0]}})
    res = run_sweep(spec, tmp_path / "g", keep_timeseries=True, chunk_size=4, progress=False)
    assert [p.name for p in res.figures] == ["heatmap_tube_time.png"]
    ts = pd.concat(pd.read_parquet(p) for p in sorted((tmp_path / "g/timeseries").iterdir()))
    assert sorted(ts["run"].unique()) == list(range(6))
    last = ts.groupby("run")["t"].max()
    assert np.allclose(last, 12.0)


def test_unbounded_draws_on_a_bounded_field_are_rejected_before_running():
    with pytest.raises(SweepError) as exc:
        parse_sweep({"base": BASE, "monte_carlo": {
            "n": 40, "seed": 1, "vehicle.speed": {"dist": "normal", "mean": 2.0, "std": 3.0}}})
    msg = str(exc.value)
    assert "monte_carlo.vehicle.speed" in msg and "reaches beyond" in msg
    assert "greater than 0" in msg and "\n" not in msg


def test_invalid_inputs_that_slip_through_become_invalid_rows_not_crashes():
    # the runner stays robust for specs built without validation (e.g. by hand)
    from glass_guidance.sweep.spec import Distribution, SweepSpec

    dist = Distribution.parse("vehicle.speed", {"dist": "normal", "mean": 2.0, "std": 3.0})
    spec = SweepSpec(base=BASE, mc_n=40, mc_fields={"vehicle.speed": dist}, seed=1)
    t = compute_runs(spec, np.arange(40)).table
    bad = t["vehicle.speed"] <= 0
    assert bad.any() and (~bad).any()
    assert (t.loc[bad, "status"] == "invalid").all()
    assert t.loc[bad, "message"].str.contains("vehicle.speed").all()
    assert (t.loc[~bad, "status"] == "ok").all()
    assert t.loc[bad, "tube_entry_time_s"].isna().all()


OS4 = {"base": str(Path(__file__).parent.parent / "examples" / "os4_paper.toml")}


def test_os4_grid_sweep_runs_and_matches_glass_run():
    from glass_guidance.io.scenario import parse_scenario
    from glass_guidance.run import run_scenario

    spec = parse_sweep({**OS4, "run": {"t_final": 3.0}, "grid": {"guidance.k": [0.04, 0.08],
                                               "initial.position": [[40.0, 0.0, 2.0],
                                                                    [40.0, 0.0, 30.0]]}})
    base = spec.base
    assert base["vehicle"]["model"] == "os4"
    t = compute_runs(spec, np.arange(spec.n_runs)).table
    assert (t["status"] == "ok").all(), t["message"].tolist()
    assert t["initial.position[2]"].tolist() == [2.0, 30.0] * 2
    for _, row in t.iterrows():
        scn = parse_scenario({**base, "guidance": {**base["guidance"], "k": row["guidance.k"]},
                              "initial": {"position": [40.0, 0.0, row["initial.position[2]"]]}},
                             "os4")
        want = run_scenario(scn).summary
        # z reaches the vehicle's initial state: the starts at 2 m and 30 m differ, and each
        # row is the single-scenario run
        for name in ("final_error_m", "path_length_m", "steady_state_error_m"):
            assert row[name] == pytest.approx(want[name], rel=1e-9, abs=1e-12)
    assert t["path_length_m"][0] != t["path_length_m"][1]


def test_os4_annulus_draws_keep_the_base_altitude():
    spec = parse_sweep({**OS4, "run": {"t_final": 2.0}, "monte_carlo": {
        "n": 4, "seed": 3, "initial.position": {"dist": "annulus", "r_min": 30.0,
                                                "r_max": 50.0}}})
    t = compute_runs(spec, np.arange(4)).table
    assert (t["status"] == "ok").all(), t["message"].tolist()
    assert (t["initial.position[2]"] == 2.0).all()
    r = np.hypot(t["initial.position[0]"], t["initial.position[1]"])
    assert ((r >= 30.0) & (r <= 50.0)).all()


def test_resume_drops_series_files_of_unfinished_chunks(tmp_path):
    spec = parse_sweep({"base": BASE, "grid": {"guidance.k": [0.02, 0.04, 0.06, 0.08]}})
    out = tmp_path / "o"
    run_sweep(spec, out, keep_timeseries=True, chunk_size=4, progress=False, report=False)
    ts_dir, chunk = out / "timeseries", out / "chunks" / "runs-0000000000-0000000004.parquet"
    # simulate a kill between the series file and the chunk file of chunk [0, 4) ...
    chunk.unlink()
    (out / "runs.parquet").unlink()
    # ... and of a chunk [2, 3) that an earlier, smaller chunk size left behind
    ts = pd.read_parquet(ts_dir / "ts-0000000000-0000000004.parquet")
    ts[ts["run"] == 2].to_parquet(ts_dir / "ts-0000000002-0000000003.parquet", index=False)
    res = run_sweep(spec, out, keep_timeseries=True, chunk_size=3, progress=False,
                    report=False)
    assert res.n_computed == 4
    names = sorted(p.name for p in ts_dir.iterdir())
    chunks = sorted(p.name for p in (out / "chunks").iterdir())
    assert [n.replace("ts-", "runs-") for n in names] == chunks
    both = pd.concat(pd.read_parquet(p) for p in sorted(ts_dir.iterdir()))
    assert both.groupby("run")["t"].apply(lambda t: t.is_unique).all()
    pd.testing.assert_frame_equal(both.reset_index(drop=True), ts)


def test_cli_rejects_draws_outside_a_fields_range_and_writes_nothing(tmp_path):
    from click.testing import CliRunner

    from glass_guidance.cli import main

    f = tmp_path / "s.toml"
    scenario = ('[curve]\ntype = "circle"\nradius = 200.0\n[guidance]\nlaw = "glass"\n'
                '[vehicle]\nmodel = "course-loop"\n[initial]\nposition = [450.0, -250.0]\n'
                '[run]\nt_final = 4.0\n')
    for mc, field in [('"run.position_noise_std" = { dist = "uniform", low = -0.01, '
                       'high = 0.3 }', "run.position_noise_std"),
                      ('"vehicle.k_chi" = { dist = "choice", values = [20.0, -1.0] }',
                       "vehicle.k_chi"),
                      ('"vehicle.speed" = { dist = "normal", mean = 20.0, std = 3.0 }',
                       "reaches beyond")]:
        f.write_text(scenario + f"[monte_carlo]\nn = 5\n{mc}\n")
        out = tmp_path / "o"
        r = CliRunner().invoke(main, ["sweep", str(f), "--out", str(out), "--no-progress"])
        assert r.exit_code == 2, r.output
        assert field in r.output and len(r.output.strip().splitlines()) == 1
        assert not out.exists()


@pytest.mark.parametrize("scheduler, needle", [
    ("foo", "expected tcp://HOST:PORT"),
    ("http://127.0.0.1:1", "unknown protocol 'http'"),
    ("tcp://127.0.0.1:notaport", "expected tcp://HOST:PORT"),
    (None, "cannot connect"),
])
def test_cli_bad_scheduler_exits_2_and_writes_nothing(tmp_path, scheduler, needle):
    import socket

    from click.testing import CliRunner

    from glass_guidance.cli import main

    if scheduler is None:  # a free port: nothing listens there
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            scheduler = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    out = tmp_path / "o"
    r = CliRunner().invoke(main, ["sweep", "examples/sweep_grid.toml", "--out", str(out),
                                  "--scheduler", scheduler, "--no-progress"])
    assert r.exit_code == 2, r.output
    assert "--scheduler" in r.output and needle in r.output
    assert not out.exists()
    # the API refuses it too, before the directory is made
    with pytest.raises(SweepError, match="--scheduler"):
        run_sweep(parse_sweep({"base": BASE, "grid": {"guidance.k": [0.02]}}), out,
                  scheduler=scheduler, progress=False)
    assert not out.exists()


def test_glass_sweep_command_end_to_end(tmp_path):
    from click.testing import CliRunner

    from glass_guidance.cli import main

    f = tmp_path / "s.toml"
    f.write_text(
        '[curve]\ntype = "circle"\nradius = 200.0\n[guidance]\nlaw = "glass"\n'
        '[vehicle]\nmodel = "course-loop"\nfeedforward = true\n'
        '[initial]\nposition = [450.0, -250.0]\n[run]\nt_final = 8.0\ntube = 0.5\ndt = 0.02\n'
        '[grid]\n"guidance.k" = [0.02, 0.04]\n"vehicle.k_chi" = [20.0, 50.0]\n')
    out = tmp_path / "o"
    r = CliRunner().invoke(main, ["sweep", str(f), "--out", str(out), "--chunk-size", "3",
                                  "--workers", "1", "--no-progress"])
    assert r.exit_code == 0, r.output
    assert "4 runs (4 computed now" in r.output
    assert (out / "figures" / "heatmap_tube_time.png").exists()
    assert len(list((out / "chunks").glob("runs-*.parquet"))) == 2
    r = CliRunner().invoke(main, ["sweep", str(f), "--out", str(out), "--no-progress"])
    assert r.exit_code == 0 and "(0 computed now" in r.output
    r = CliRunner().invoke(main, ["sweep", str(f), "--out", str(tmp_path / "x"),
                                  "--chunk-size", "0"])
    assert r.exit_code == 2 and "--chunk-size" in r.output and not (tmp_path / "x").exists()
