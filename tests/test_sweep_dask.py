"""The same sweep on a real Dask ``LocalCluster`` (chunks as tasks) and after ``kill -9``."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from glass_guidance.sweep import parse_sweep, run_sweep

BASE = {
    "curve": {"type": "circle", "radius": 200.0},
    "guidance": {"law": "glass", "k": 0.02},
    "vehicle": {"model": "course-loop", "speed": 20.0, "k_chi": 50.0, "omega_max": 0.5,
                "feedforward": True},
    "initial": {"position": [450.0, -250.0]},
    "run": {"t_final": 12.0, "tube": 0.5, "dt": 0.02},
}
MC = {"n": 30, "seed": 11,
      "initial.position": {"dist": "annulus", "r_min": 150.0, "r_max": 260.0},
      "initial.course_deg": {"dist": "uniform", "low": -180.0, "high": 180.0}}


N_MC = 1000  # runs of the interrupted sweeps: 100 chunks of 10


def _mc_file(tmp_path: Path) -> Path:
    """The Monte Carlo example (noise, wind) cut to N_MC runs of 20 s: 100 chunks of 10, long
    enough that the interrupt lands mid-sweep on a fast machine (the tests poll every 10 ms and
    interrupt after two or three chunks; the sweep takes about a second more)."""
    text = Path(__file__).parent.joinpath("..", "examples", "sweep_mc.toml").resolve().read_text()
    assert "n = 2000" in text and "t_final = 60.0" in text
    f = tmp_path / "s.toml"
    f.write_text(text.replace("n = 2000", f"n = {N_MC}").replace("t_final = 60.0",
                                                                "t_final = 20.0"))
    return f


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as c:
        yield c


@pytest.mark.slow
def test_dask_cluster_gives_the_local_table(tmp_path, cluster):
    spec = parse_sweep({"base": BASE, "grid": {"guidance.k": [0.02, 0.05]}, "monte_carlo": MC})
    local = run_sweep(spec, tmp_path / "local", chunk_size=60, progress=False, report=False)
    dist = run_sweep(spec, tmp_path / "dask", scheduler=cluster.scheduler_address,
                     chunk_size=9, progress=False, report=False)
    assert local.n_computed == dist.n_computed == 60 and dist.n_chunks == 7
    a = pd.read_parquet(tmp_path / "local/runs.parquet")
    b = pd.read_parquet(tmp_path / "dask/runs.parquet")
    pd.testing.assert_frame_equal(a, b)


@pytest.mark.slow
def test_cli_scheduler_flag(tmp_path, cluster):
    from glass_guidance.cli.sweep import sweep

    f = tmp_path / "s.toml"
    f.write_text(Path(__file__).parent.joinpath("..", "examples", "sweep_mc.toml")
                 .resolve().read_text().replace("n = 2000", "n = 24")
                 .replace("t_final = 60.0", "t_final = 5.0"))
    res = CliRunner().invoke(sweep, [str(f), "--out", str(tmp_path / "o"), "--scheduler",
                                     cluster.scheduler_address, "--chunk-size", "5",
                                     "--no-progress"])
    assert res.exit_code == 0, res.output
    t = pd.read_parquet(tmp_path / "o/runs.parquet")
    assert t["run"].tolist() == list(range(24))
    assert (tmp_path / "o/summary.md").exists()
    res = CliRunner().invoke(sweep, [str(f), "--out", str(tmp_path / "o2"), "--scheduler",
                                     "nonsense", "--no-progress"])
    assert res.exit_code == 2 and "--scheduler" in res.output


@pytest.mark.slow
def test_kill_9_keeps_finished_chunks_and_rerun_completes(tmp_path):
    f = _mc_file(tmp_path)
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "glass_guidance.cli.sweep", str(f), "--out", str(out),
           "--chunk-size", "10", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    chunks = out / "chunks"
    deadline = time.time() + 240
    while time.time() < deadline:
        n = len(list(chunks.glob("runs-*.parquet"))) if chunks.exists() else 0
        if n >= 3:
            break
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    kept = sorted(chunks.glob("runs-*.parquet"))
    assert 3 <= len(kept) < N_MC // 10, "the sweep finished before it could be killed"
    assert not (out / "runs.parquet").exists()
    for p in kept:  # every kept chunk is complete and readable
        assert len(pd.read_parquet(p)) == 10
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    assert f"({N_MC - 10 * len(kept)} computed now" in rerun.stdout
    t = pd.read_parquet(out / "runs.parquet")
    assert t["run"].tolist() == list(range(N_MC))
    ref = run_sweep(parse_sweep(__import__("tomllib").loads(f.read_text()), str(f)),
                    tmp_path / "ref", chunk_size=500, progress=False, report=False)
    assert ref.n_computed == N_MC
    pd.testing.assert_frame_equal(t, pd.read_parquet(tmp_path / "ref/runs.parquet"))


@pytest.mark.slow
def test_ctrl_c_keeps_finished_chunks(tmp_path):
    f = _mc_file(tmp_path)
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "glass_guidance.cli.sweep", str(f), "--out", str(out),
           "--chunk-size", "10", "--no-progress"]
    # a shell that starts the test run in the background hands SIGINT down as ignored; give the
    # child the default disposition so Python turns the signal into KeyboardInterrupt
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    chunks = out / "chunks"
    deadline = time.time() + 240
    while time.time() < deadline and not (chunks.exists()
                                          and len(list(chunks.glob("runs-*.parquet"))) >= 2):
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "rerun to resume" in err
    kept = sorted(chunks.glob("runs-*.parquet"))
    assert 2 <= len(kept) < N_MC // 10, "the sweep finished before it could be interrupted"
    assert not list(chunks.glob(".*.tmp"))
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    t = pd.read_parquet(out / "runs.parquet")
    assert t["run"].tolist() == list(range(N_MC))
