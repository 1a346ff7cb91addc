"""Concurrent and huge studies: one writer per sweep directory, overlapping chunks repaired on
resume, sizes above the limit refused from the counts before anything is allocated."""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import pandas as pd
import pytest
import tomli_w
from click.testing import CliRunner

from glass_guidance.cli import main
from glass_guidance.io.limits import MAX_RUNS, StudySizeError
from glass_guidance.sweep import SweepError, parse_sweep, run_sweep
from glass_guidance.sweep.store import LOCK_NAME, ChunkRepairWarning, select_chunks

BASE = {
    "curve": {"type": "circle", "radius": 200.0},
    "guidance": {"law": "glass", "k": 0.02},
    "vehicle": {"model": "kinematic", "speed": 20.0},
    "initial": {"position": [450.0, -250.0]},
    "run": {"t_final": 2.0, "tube": 0.5},
}
SWEEP = {"name": "lock", **BASE, "grid": {"guidance.k": [0.01 * (i + 1) for i in range(12)]}}

#: process A: runs the sweep, and after each chunk waits for the test's "go" file
HOLDER = r"""
import json, pathlib, sys, time
from glass_guidance.sweep import parse_sweep, run_sweep
spec = parse_sweep(json.loads(sys.argv[1]))
go = pathlib.Path(sys.argv[3])
def hold(a, b):
    print(f"chunk {a} {b}", flush=True)
    t = time.monotonic()
    while not go.exists() and time.monotonic() - t < 120:
        time.sleep(0.01)
run_sweep(spec, sys.argv[2], chunk_size=int(sys.argv[4]), progress=False, report=False,
          on_chunk=hold)
print("done", flush=True)
"""


def _table(out: Path) -> pd.DataFrame:
    return pd.read_parquet(out / "runs.parquet")


def _chunks(out: Path) -> list[str]:
    return sorted(p.name for p in (out / "chunks").iterdir())


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The reference: the sweep computed in one chunk."""
    out = tmp_path_factory.mktemp("clean") / "o"
    run_sweep(parse_sweep(SWEEP), out, chunk_size=12, progress=False, report=False)
    return _table(out)


def _start_holder(tmp_path: Path, out: Path, chunk_size: int):
    go = tmp_path / "go"
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, json.dumps(SWEEP), str(out),
                             str(go), str(chunk_size)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()  # blocks until A has finished its first chunk
    assert line.startswith("chunk 0 "), proc.stderr.read()
    return proc, go


def test_second_sweep_on_the_same_out_exits_2_with_one_line_while_the_first_runs(tmp_path,
                                                                                 clean):
    out = tmp_path / "o"
    proc, go = _start_holder(tmp_path, out, chunk_size=4)
    try:
        before = _chunks(out)
        f = tmp_path / "w.toml"
        f.write_text(tomli_w.dumps(SWEEP))
        t0 = time.perf_counter()
        res = CliRunner().invoke(main, ["sweep", str(f), "--out", str(out), "--chunk-size", "3",
                                        "--no-progress"])
        wait_s = time.perf_counter() - t0
        assert res.exit_code == 2, res.output
        assert res.output.strip() == (f"glass: error: --out {out}: another glass sweep is "
                                      f"writing there (pid {proc.pid})")
        assert wait_s < 5.0  # refused at once, not queued behind the first
        with pytest.raises(SweepError, match=f"another glass sweep .*pid {proc.pid}"):
            run_sweep(parse_sweep(SWEEP), out, chunk_size=5, progress=False, report=False)
        assert _chunks(out) == before  # the refused process wrote nothing
        go.touch()
        assert proc.communicate(timeout=120)[0].strip().endswith("done")
        assert proc.returncode == 0
    finally:
        proc.kill()
        proc.wait()
    assert not (out / LOCK_NAME).exists()  # released and removed at the end
    pd.testing.assert_frame_equal(_table(out), clean)
    res = CliRunner().invoke(main, ["sweep", str(f), "--out", str(out), "--no-progress"])
    assert res.exit_code == 0 and "(0 computed now" in res.output, res.output


def test_a_sweep_killed_with_sigkill_leaves_no_lock_behind(tmp_path, clean):
    out = tmp_path / "o"
    proc, _ = _start_holder(tmp_path, out, chunk_size=5)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (out / LOCK_NAME).exists()  # the file stays; its flock died with the process
    res = run_sweep(parse_sweep(SWEEP), out, chunk_size=3, progress=False, report=False)
    assert res.n_computed == 12 - 5
    pd.testing.assert_frame_equal(_table(out), clean)


# ----------------------------------------------------------------------------- overlaps
def _overlapping_dir(tmp_path: Path, keep_timeseries: bool = False) -> tuple[Path, Path]:
    """``x`` computed with chunk size 3 and ``y`` with 4 (what two unlocked processes with
    different chunk sizes leave when they share a directory, once the chunks are merged)."""
    spec = parse_sweep(SWEEP)
    x, y = tmp_path / "x", tmp_path / "y"
    run_sweep(spec, x, chunk_size=3, keep_timeseries=keep_timeseries, progress=False,
              report=False)
    run_sweep(spec, y, chunk_size=4, keep_timeseries=keep_timeseries, progress=False,
              report=False)
    (x / "runs.parquet").unlink()
    return x, y


def _copy(src: Path, dst: Path, a: int, b: int) -> None:
    name = f"{a:010d}-{b:010d}.parquet"
    shutil.copy(src / "chunks" / f"runs-{name}", dst / "chunks" / f"runs-{name}")
    ts = src / "timeseries" / f"ts-{name}"
    if ts.exists():
        shutil.copy(ts, dst / "timeseries" / f"ts-{name}")


def test_resume_repairs_overlapping_chunks_preferring_the_current_chunk_size(tmp_path, clean):
    x, y = _overlapping_dir(tmp_path, keep_timeseries=True)
    for a, b in ((0, 4), (4, 8), (8, 12)):
        _copy(y, x, a, b)
    with pytest.warns(ChunkRepairWarning, match="4 chunk file.*overlapped"):
        res = run_sweep(parse_sweep(SWEEP), x, chunk_size=4, keep_timeseries=True,
                        progress=False, report=False)
    assert res.n_computed == 0  # every run was on disk once the extras were dropped
    assert _chunks(x) == [f"runs-{a:010d}-{b:010d}.parquet" for a, b in ((0, 4), (4, 8),
                                                                         (8, 12))]
    t = _table(x)
    assert t["run"].tolist() == list(range(12))
    pd.testing.assert_frame_equal(t, clean)
    ts = pd.concat(pd.read_parquet(p) for p in sorted((x / "timeseries").iterdir()))
    assert ts.groupby("run")["t"].apply(lambda s: s.is_unique).all()  # each series once
    assert sorted(ts["run"].unique()) == list(range(12))


def test_resume_keeps_the_widest_cover_and_recomputes_the_rest(tmp_path, clean):
    x, y = _overlapping_dir(tmp_path)
    (x / "chunks" / f"runs-{9:010d}-{12:010d}.parquet").unlink()  # crashed before [9, 12)
    _copy(y, x, 4, 8)  # a second process with chunk size 4 wrote [4, 8) meanwhile
    with pytest.warns(ChunkRepairWarning, match=r"dropped runs \[4, 8\)"):
        res = run_sweep(parse_sweep(SWEEP), x, chunk_size=4, progress=False, report=False)
    assert res.n_computed == 3  # [0, 9) kept in chunks of 3 (widest cover), [9, 12) computed
    pd.testing.assert_frame_equal(_table(x), clean)


def test_cli_says_on_stderr_what_it_repaired(tmp_path, clean):
    x, y = _overlapping_dir(tmp_path)
    _copy(y, x, 4, 8)
    f = tmp_path / "w.toml"
    f.write_text(tomli_w.dumps(SWEEP))
    res = CliRunner().invoke(main, ["sweep", str(f), "--out", str(x), "--no-progress"])
    assert res.exit_code == 0, res.output
    warn = [ln for ln in res.output.splitlines() if ln.startswith("glass: warning: ")]
    assert len(warn) == 1 and "overlapped" in warn[0] and "[4, 8)" in warn[0]
    pd.testing.assert_frame_equal(_table(x), clean)


def _covered(rs) -> int:
    return sum(b - a for a, b in rs)


def _disjoint(rs) -> bool:
    rs = sorted(rs)
    return all(b0 <= a1 for (_, b0), (a1, _) in zip(rs, rs[1:], strict=False))


def test_select_chunks_is_the_best_disjoint_cover():
    rng = random.Random(3)
    for _ in range(300):
        n = rng.randint(1, 30)
        ranges = set()
        for _ in range(rng.randint(0, 8)):
            a = rng.randrange(n)
            ranges.add((a, rng.randint(a + 1, n)))
        size = rng.randint(1, 6)
        got = select_chunks(list(ranges), size)
        assert set(got) <= ranges and _disjoint(got)
        best = max(((_covered(s), sum(b - a == size for a, b in s))
                    for k in range(len(ranges) + 1)
                    for s in itertools.combinations(sorted(ranges), k) if _disjoint(s)),
                   default=(0, 0))
        assert (_covered(got), sum(b - a == size for a, b in got)) == best


# ----------------------------------------------------------------------------- size limits
def _refused_fast(data: dict, needle: str) -> str:
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        with pytest.raises(SweepError) as exc:
            parse_sweep(data, "w.toml")
        seconds = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    msg = str(exc.value)
    assert needle in msg and "\n" not in msg and msg.startswith("w.toml: "), msg
    assert "exceed the limit of 10^7 runs" in msg
    assert seconds < 2.0 and peak < 20e6, (seconds, peak)  # counted, never allocated
    return msg


@pytest.mark.parametrize("axis, needle", [
    ({"start": 0.0, "stop": 1e11, "step": 1.0}, "grid.guidance.k: 100000000001 points"),
    ({"start": 0.1, "stop": 1.0, "num": 10**11}, "grid.guidance.k: 100000000000 points"),
    ({"start": 0.1, "stop": 1.0, "num": 10**11, "log": True},
     "grid.guidance.k: 100000000000 points"),
    ({"start": 0.0, "stop": 1e300, "step": 1e-300}, "grid.guidance.k: more than 1e308 points"),
])
def test_a_grid_axis_above_the_limit_is_refused_before_allocation(axis, needle):
    _refused_fast({**BASE, "grid": {"guidance.k": axis}}, needle)


def test_a_grid_product_and_a_monte_carlo_above_the_limit_are_refused():
    grid = {"guidance.k": {"start": 0.01, "stop": 0.1, "num": 10**4},
            "vehicle.speed": {"start": 5.0, "stop": 30.0, "num": 10**4}}
    msg = _refused_fast({**BASE, "grid": grid}, "sweep: 100000000 runs")
    assert "grid.guidance.k 10000 x grid.vehicle.speed 10000" in msg
    mc = {"n": MAX_RUNS + 1, "initial.course_deg": {"dist": "uniform", "low": 0.0,
                                                    "high": 90.0}}
    _refused_fast({**BASE, "monte_carlo": mc}, "sweep: 10000001 runs")
    _refused_fast({**BASE, "grid": {"guidance.k": [0.01, 0.02]}, "monte_carlo": {**mc, "n":
                   MAX_RUNS // 2 + 1}}, "sweep: 10000002 runs")
    # the limit itself is allowed
    assert parse_sweep({**BASE, "monte_carlo": {**mc, "n": MAX_RUNS}}).n_runs == MAX_RUNS


def test_cli_refuses_a_huge_grid_in_one_line_and_writes_nothing(tmp_path):
    f = tmp_path / "w.toml"
    f.write_text(tomli_w.dumps({**BASE, "grid": {"guidance.k": {"start": 0.0, "stop": 1e11,
                                                                "step": 1.0}}}))
    out = tmp_path / "o"
    t0 = time.perf_counter()
    res = CliRunner().invoke(main, ["sweep", str(f), "--out", str(out), "--no-progress"])
    assert time.perf_counter() - t0 < 2.0
    assert res.exit_code == 2
    assert res.output.strip() == (f"glass: error: {f}: grid.guidance.k: 100000000001 points "
                                  "exceed the limit of 10^7 runs")
    assert not out.exists()


COMPARE = {
    "curve": {"type": "circle", "radius": 200.0},
    "vehicle": {"model": "kinematic", "speed": 20.0},
    "laws": {"names": ["glass", "arcsine"]},
    "gains": {"mode": "matched", "reference": "glass", "reference_gain": 0.02},
    "starts": {"mode": "grid", "range_m": [450.0], "bearing_deg": [-29.0]},
    "run": {"t_final": 2.0, "tube": 0.5},
}
HUGE_STARTS = {"mode": "grid", "range_m": [100.0 + i for i in range(10**4)],
               "bearing_deg": [0.01 * i for i in range(10**4)],
               "heading_deg": [0.1 * i for i in range(10**3)]}


def test_run_compare_refuses_too_many_starts_before_making_them():
    from glass_guidance.compare.runner import run_compare
    from glass_guidance.compare.spec import StartsSpec, parse_compare

    spec = parse_compare(COMPARE, "c.toml")
    huge = dataclasses.replace(spec, starts=StartsSpec.model_validate(HUGE_STARTS))
    t0 = time.perf_counter()
    with pytest.raises(StudySizeError) as exc:
        run_compare(huge)
    assert time.perf_counter() - t0 < 2.0
    assert str(exc.value) == ("c.toml: starts: 200000000000 runs (range_m 10000 x bearing_deg "
                              "10000 x heading_deg 1000 starts x 2 laws) exceed the limit of "
                              "10^7 runs")


def test_cli_compare_refuses_too_many_starts_in_one_line(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text(tomli_w.dumps({**COMPARE, "starts": HUGE_STARTS}))
    out = tmp_path / "o"
    t0 = time.perf_counter()
    res = CliRunner().invoke(main, ["compare", str(f), "--out", str(out), "--no-progress"])
    assert time.perf_counter() - t0 < 5.0
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and "starts: 200000000000 runs" in lines[0], res.output
    assert not out.exists()
