"""Sweep runs: correctness, determinism across chunking/threads, resume, outputs."""

from __future__ import annotations

import json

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


def test_invalid_draws_become_invalid_rows_not_crashes():
    spec = parse_sweep({"base": BASE, "monte_carlo": {
        "n": 40, "seed": 1, "vehicle.speed": {"dist": "normal", "mean": 2.0, "std": 3.0}}})
    t = compute_runs(spec, np.arange(40)).table
    bad = t["vehicle.speed"] <= 0
    assert bad.any() and (~bad).any()
    assert (t.loc[bad, "status"] == "invalid").all()
    assert t.loc[bad, "message"].str.contains("vehicle.speed").all()
    assert (t.loc[~bad, "status"] == "ok").all()
    assert t.loc[bad, "tube_entry_time_s"].isna().all()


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
