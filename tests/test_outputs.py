"""Output directories: checked before any work, nothing left behind by a failure or an
interruption, stale staging ignored, files honour the umask, a figure never costs the data."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
import pytest
from click.testing import CliRunner

from glass_guidance.cli import main
from glass_guidance.io.writers import (
    FigureWarning,
    OutputDirError,
    atomic_write,
    check_out_dir,
    remove_stale_staging,
    write_csv,
    write_figure_safely,
    write_json,
    write_parquet,
    write_staged,
    write_text,
)

SCENARIO = """
[curve]
type = "circle"
radius = 200.0
[guidance]
law = "glass"
k = 0.02
[vehicle]
model = "kinematic"
speed = 20.0
[initial]
position = [450.0, -250.0]
[run]
t_final = {t_final}
tube = 0.5
record_dt = {record_dt}
"""

COMPARE = """
[curve]
type = "circle"
radius = 200.0
[vehicle]
model = "kinematic"
speed = 20.0
[laws]
names = ["glass", "arcsine"]
[gains]
mode = "matched"
reference = "glass"
reference_gain = 0.02
[starts]
range_m = [450.0]
bearing_deg = [-29.0]
[run]
t_final = 4.0
tube = 0.5
"""

SWEEP = SCENARIO + """
[grid]
"guidance.k" = [0.02, 0.04]
"""

ROOT = os.geteuid() == 0 if hasattr(os, "geteuid") else False


def _files(tmp_path: Path) -> dict[str, Path]:
    scn = tmp_path / "s.toml"
    scn.write_text(SCENARIO.format(t_final=4.0, record_dt=0.05))
    cmp = tmp_path / "c.toml"
    cmp.write_text(COMPARE)
    swp = tmp_path / "w.toml"
    swp.write_text(SWEEP.format(t_final=2.0, record_dt=0.05))
    traj = tmp_path / "t.csv"
    pd.DataFrame({"t": [0.0, 1.0, 2.0], "x": [450.0, 460.0, 470.0],
                  "y": [-250.0, -240.0, -230.0]}).to_csv(traj, index=False)
    return {"scenario": scn, "compare": cmp, "sweep": swp, "trajectory": traj}


def _args(cmd: str, f: dict[str, Path], out: Path) -> list[str]:
    return {
        "run": ["run", str(f["scenario"]), "--out", str(out)],
        "evaluate": ["evaluate", str(f["trajectory"]), "--scenario", str(f["scenario"]),
                     "--out", str(out)],
        "compare": ["compare", str(f["compare"]), "--out", str(out), "--no-progress"],
        "sweep": ["sweep", str(f["sweep"]), "--out", str(out), "--no-progress"],
        "reproduce": ["reproduce", "--out", str(out), "--no-progress"],
        "tune": ["tune", str(f["scenario"]), "--omega-max", "0.5", "--write", str(out)],
    }[cmd]


#: the function doing each command's work: it must not be reached with a bad --out
WORK = {
    "run": ("glass_guidance.run", "run_scenario"),
    "evaluate": ("glass_guidance.analysis.trajectory", "evaluate_trajectory"),
    "compare": ("glass_guidance.compare.runner", "run_compare"),
    "sweep": ("glass_guidance.sweep", "run_sweep"),
    "reproduce": ("glass_guidance.reproduce", "reproduce"),
    "tune": ("glass_guidance.analysis.tuning", "tune_law"),
}
COMMANDS = list(WORK)


def _no_work(monkeypatch, cmd: str) -> None:
    import importlib

    mod, name = WORK[cmd]

    def boom(*a, **k):
        raise AssertionError(f"{cmd}: work started despite a bad output path")

    monkeypatch.setattr(importlib.import_module(mod), name, boom)


def _one_error_line(res, *needles: str) -> None:
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1, res.output
    assert lines[0].startswith("glass: error: ")
    assert "Traceback" not in res.output
    for n in needles:
        assert n in lines[0], res.output


@pytest.mark.parametrize("cmd", COMMANDS)
def test_out_that_is_a_file_is_refused_before_any_work(tmp_path, monkeypatch, cmd):
    f = _files(tmp_path)
    target = tmp_path / "taken"
    target.write_text("precious\n")
    if cmd == "tune":  # --write takes a file: a directory in the way is the mistake
        target.unlink()
        target.mkdir()
    _no_work(monkeypatch, cmd)
    res = CliRunner().invoke(main, _args(cmd, f, target))
    _one_error_line(res, "--write" if cmd == "tune" else "--out", str(target))
    if cmd == "tune":
        assert list(target.iterdir()) == []
    else:
        assert target.read_text() == "precious\n"


@pytest.mark.parametrize("cmd", COMMANDS)
def test_out_under_a_regular_file_is_refused_before_any_work(tmp_path, monkeypatch, cmd):
    f = _files(tmp_path)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    out = blocker / "deeper" / "out"
    _no_work(monkeypatch, cmd)
    res = CliRunner().invoke(main, _args(cmd, f, out))
    _one_error_line(res, "--write" if cmd == "tune" else "--out", "is not a directory")
    assert blocker.read_text() == "x"


@pytest.mark.skipif(ROOT, reason="root writes into 0o500 directories; covered by the "
                    "path-under-a-file case")
@pytest.mark.parametrize("cmd", COMMANDS)
def test_out_in_an_unwritable_directory_is_refused_before_any_work(tmp_path, monkeypatch, cmd):
    f = _files(tmp_path)
    locked = tmp_path / "ro"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        _no_work(monkeypatch, cmd)
        res = CliRunner().invoke(main, _args(cmd, f, locked / "out"))
        _one_error_line(res, "not writable")
        if cmd != "tune":  # --out is the unwritable directory itself
            res = CliRunner().invoke(main, _args(cmd, f, locked))
            _one_error_line(res, "not writable")
        assert list(locked.iterdir()) == []
    finally:
        locked.chmod(0o700)


def test_check_out_dir_creates_nothing(tmp_path):
    check_out_dir(tmp_path / "a" / "b" / "c")
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "f").write_text("")
    with pytest.raises(OutputDirError, match=r"--out: .*f exists and is not a directory"):
        check_out_dir(tmp_path / "f")
    with pytest.raises(OutputDirError, match="cannot be created"):
        check_out_dir(tmp_path / "f" / "x" / "y")


# ----------------------------------------------------------------------------- failures
def test_failing_run_leaves_no_directory(tmp_path, monkeypatch):
    import glass_guidance.run as run_pkg

    f = _files(tmp_path)
    out = tmp_path / "new" / "out"

    def fails(*a, **k):
        raise RuntimeError("simulated failure inside the simulator")

    monkeypatch.setattr(run_pkg, "run_scenario", fails)
    res = CliRunner().invoke(main, _args("run", f, out))
    assert res.exit_code != 0
    assert not (tmp_path / "new").exists()


def test_failure_while_writing_leaves_nothing_new_behind(tmp_path, monkeypatch):
    import glass_guidance.run as run_pkg

    f = _files(tmp_path)
    real = run_pkg.write_run

    def half_then_fail(result, out_dir, figure=True):
        real(result, out_dir, figure=False)  # the data files are in the staging dir...
        raise OSError(28, "No space left on device")  # ... and then the disk is full

    monkeypatch.setattr(run_pkg, "write_run", half_then_fail)
    out = tmp_path / "fresh"
    res = CliRunner().invoke(main, _args("run", f, out))
    assert res.exit_code == 1, res.output
    assert res.output.strip().splitlines()[-1].startswith(f"glass: error: --out {out}: cannot "
                                                          "write")
    assert "Traceback" not in res.output
    assert not out.exists()
    # an existing directory keeps what it held, and gets no staging directory
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    res = CliRunner().invoke(main, _args("run", f, out))
    assert res.exit_code == 1
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


def test_write_staged_removes_what_it_created_on_interrupt(tmp_path):
    out = tmp_path / "a" / "b"

    def interrupted(staging: Path) -> list[Path]:
        write_text("x", staging / "one.txt")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_staged(out, interrupted)
    assert list(tmp_path.iterdir()) == []
    files = write_staged(out, lambda s: [write_text("y", s / "two.txt")])
    assert files == [out / "two.txt"] and [p.name for p in out.iterdir()] == ["two.txt"]


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_stale_staging_of_a_killed_process_is_removed_by_the_next_run(tmp_path):
    f = _files(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    stale = out / f".staging-{_dead_pid()}-0123abcd"  # what kill -9 during writing leaves
    stale.mkdir()
    (stale / "summary.json").write_text("{half")
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    live = out / f".staging-{other.pid}-89abcdef"  # a concurrent writer (alive): kept
    live.mkdir()
    foreign = out / ".staging-notours"  # not our naming: ignored
    foreign.mkdir()
    try:
        res = CliRunner().invoke(main, _args("run", f, out) + ["--no-figure"])
    finally:
        other.kill()
        other.wait()
    assert res.exit_code == 0, res.output
    assert not stale.exists() and live.exists() and foreign.exists()
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"
    assert remove_stale_staging(out) == [live]  # its writer has died meanwhile
    assert foreign.exists() and not live.exists()


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-c", "from glass_guidance.cli import main; main()", *args]


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_while_a_long_run_writes_leaves_no_staging_and_no_directory(tmp_path, sig,
                                                                             code):
    scn = tmp_path / "long.toml"
    # ~30k samples: writing timeseries.csv takes long enough to be interrupted in the middle
    scn.write_text(SCENARIO.format(t_final=300.0, record_dt=0.01))
    out = tmp_path / "out"
    # a shell that starts the test run in the background hands SIGINT down as ignored; give the
    # child the default disposition, as an interactive user's process has
    proc = subprocess.Popen(_cli("run", str(scn), "--out", str(out), "--no-figure"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 240.0
    staged = False
    while proc.poll() is None and time.monotonic() < deadline:
        if out.is_dir() and any(p.name.startswith(".staging-") for p in out.iterdir()):
            staged = True
            time.sleep(0.05)  # well inside the writing phase
            proc.send_signal(sig)
            break
        time.sleep(0.002)
    _, err = proc.communicate(timeout=120)
    assert staged, f"the run finished before it could be interrupted: {err}"
    assert proc.returncode == code, err
    assert "Traceback" not in err
    assert not out.exists(), list(out.rglob("*"))


# ----------------------------------------------------------------------------- umask
@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_written_files_honour_the_umask(tmp_path, mask, mode):
    df = pd.DataFrame({"a": [1.0, 2.0]})
    old = os.umask(mask)
    try:
        paths = [write_json({"a": 1}, tmp_path / "a.json"), write_text("x", tmp_path / "b.md"),
                 write_csv(df, tmp_path / "c.csv"), write_parquet(df, tmp_path / "d.parquet"),
                 atomic_write(tmp_path / "e.bin", lambda p: p.write_bytes(b"1")),
                 write_figure_safely(lambda: plt.figure(figsize=(1, 1)), tmp_path / "f.png")]
        files = write_staged(tmp_path / "staged", lambda s: [write_text("y", s / "g.txt")])
    finally:
        os.umask(old)
    for p in [*paths, *files]:
        assert stat.S_IMODE(p.stat().st_mode) == mode, p


def test_glass_run_files_are_0644_under_umask_022(tmp_path):
    f = _files(tmp_path)
    old = os.umask(0o022)
    try:
        res = CliRunner().invoke(main, _args("run", f, tmp_path / "out"))
    finally:
        os.umask(old)
    assert res.exit_code == 0, res.output
    files = sorted((tmp_path / "out").iterdir())
    assert [p.name for p in files] == ["figure.png", "scenario.toml", "summary.json",
                                       "timeseries.csv"]
    assert {stat.S_IMODE(p.stat().st_mode) for p in files} == {0o644}


# ----------------------------------------------------------------------------- figures
def _unsaveable_figure(*a, **k):
    return plt.figure(figsize=(1e6, 1e6))  # builds; matplotlib refuses to render it


def _raises(*a, **k):
    raise OverflowError("cannot convert float infinity to integer")


@pytest.mark.parametrize("figure", [_raises, _unsaveable_figure])
def test_run_whose_figure_fails_keeps_its_data_and_warns_in_one_line(tmp_path, monkeypatch,
                                                                      figure):
    import glass_guidance.plots as plots

    f = _files(tmp_path)
    out = tmp_path / "out"
    monkeypatch.setattr(plots, "scenario_figure", figure)
    res = CliRunner().invoke(main, _args("run", f, out))
    assert res.exit_code == 0, res.output
    warn = [ln for ln in res.output.splitlines() if ln.startswith("glass: warning: ")]
    assert len(warn) == 1 and "figure.png not written" in warn[0], res.output
    assert "Traceback" not in res.output
    assert sorted(p.name for p in out.iterdir()) == ["scenario.toml", "summary.json",
                                                    "timeseries.csv"]
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"
    assert len(pd.read_csv(out / "timeseries.csv")) == 81  # 4 s at 0.05 s


def test_huge_radius_cannot_cost_the_data(tmp_path):
    scn = tmp_path / "huge.toml"
    text = SCENARIO.format(t_final=4.0, record_dt=0.5).replace("radius = 200.0",
                                                              "radius = 1e308")
    scn.write_text(text.replace("[450.0, -250.0]", "[1.5e308, 0.0]"))
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["run", str(scn), "--out", str(out)])
    assert "Traceback" not in res.output
    if res.exit_code == 2:  # magnitudes bounded at validation: one line, nothing written
        _one_error_line(res)
        assert not out.exists()
        return
    assert res.exit_code == 0, res.output
    assert {"summary.json", "timeseries.csv", "scenario.toml"} <= {p.name
                                                                  for p in out.iterdir()}
    others = [ln for ln in res.output.splitlines()
              if ln.startswith("glass: warning: ") or "Warning" in ln]
    assert all(ln.startswith("glass: warning: figure.png") for ln in others), res.output


def test_write_figure_safely_returns_none_and_warns(tmp_path):
    with pytest.warns(FigureWarning, match="x.png not written.*OverflowError"):
        assert write_figure_safely(_raises, tmp_path / "x.png") is None
    with pytest.warns(FigureWarning, match="y.png not written.*ValueError"):
        assert write_figure_safely(_unsaveable_figure, tmp_path / "y.png") is None
    assert list(tmp_path.iterdir()) == []
    assert plt.get_fignums() == []  # the failed figure was closed


def test_compare_whose_figures_fail_keeps_its_tables(tmp_path, monkeypatch):
    import glass_guidance.plots.compare as pc

    f = _files(tmp_path)
    out = tmp_path / "out"
    monkeypatch.setattr(pc, "trajectories_figure", _raises)
    res = CliRunner().invoke(main, _args("compare", f, out))
    assert res.exit_code == 0, res.output
    warn = [ln for ln in res.output.splitlines() if ln.startswith("glass: warning: ")]
    assert len(warn) == 1 and "trajectories.png" in warn[0]
    names = {p.name for p in out.iterdir()}
    assert {"results.parquet", "results.csv", "gains.csv", "summary.md",
            "distributions.png"} <= names and "trajectories.png" not in names
    assert "trajectories.png" not in (out / "summary.md").read_text()
    assert len(pd.read_parquet(out / "results.parquet")) == 2


def test_sweep_whose_report_fails_keeps_its_table(tmp_path, monkeypatch):
    import glass_guidance.sweep.report as rep

    f = _files(tmp_path)
    out = tmp_path / "out"
    monkeypatch.setattr(rep, "write_report", _raises)
    res = CliRunner().invoke(main, _args("sweep", f, out))
    assert res.exit_code == 0, res.output
    warn = [ln for ln in res.output.splitlines() if ln.startswith("glass: warning: ")]
    assert len(warn) == 1 and "runs.parquet is complete" in warn[0], res.output
    assert pd.read_parquet(out / "runs.parquet")["run"].tolist() == [0, 1]


def _csv_cases():
    import numpy as np

    rng = np.random.default_rng(7)
    wide = rng.standard_normal(500) * 10.0 ** rng.integers(-320, 300, 500)
    special = np.array([0.0, -0.0, 0.1, 1e16, 1e15, 1e-5, 1e-4, 5e-324, 1.7976931348623157e308,
                        np.nan, np.inf, -np.inf, 123456789012345680.0, 2.5, -3.0] * 4)
    n = special.size
    return {
        "floats": {"t": np.arange(n) * 0.05, "e": special, "x": wide[:n]},
        "with ints and bools": {"leg": np.arange(n) % 3, "flag": np.arange(n) % 2 == 0,
                                "u": np.arange(n, dtype=np.uint8), "e": special[::-1]},
        "float32 (pandas formats it)": {"a": special[np.abs(special) < 1e30].astype(np.float32)},
        "strings (pandas quotes them)": {"name": np.array(['a,b', 'c"d', "plain"] * 20),
                                         "v": np.arange(60.0)},
        "a name with a comma": {"x,y": np.arange(3.0)},
        "no rows": {"t": np.zeros(0), "e": np.zeros(0)},
    }


@pytest.mark.parametrize("case", list(_csv_cases()))
def test_write_csv_of_columns_is_byte_for_byte_pandas(tmp_path, case):
    from glass_guidance.sim.result import RunTimeSeries

    cols = _csv_cases()[case]
    ours = write_csv(cols, tmp_path / "ours.csv").read_bytes()
    series = write_csv(RunTimeSeries(cols), tmp_path / "series.csv").read_bytes()
    theirs = write_csv(pd.DataFrame(cols), tmp_path / "pandas.csv").read_bytes()
    assert ours == theirs == series
    back = pd.read_csv(tmp_path / "ours.csv")
    for name, col in cols.items():  # and it reads back to the same numbers
        if col.dtype.kind == "f":
            assert back[name].to_numpy(col.dtype).tobytes() == col.tobytes()


def test_write_csv_matches_pandas_on_the_tables_it_hands_over(tmp_path):
    import numpy as np

    from glass_guidance.sim.result import RunTimeSeries

    cases = {
        "one column with NaN": {"e": np.array([1.0, np.nan, 2.0])},
        "integer names": {0: np.arange(3.0), 1: np.arange(3)},
    }
    for name, cols in cases.items():
        ours = write_csv(cols, tmp_path / "ours.csv").read_bytes()
        assert ours == write_csv(pd.DataFrame(cols), tmp_path / "pd.csv").read_bytes(), name
    frame = pd.DataFrame({0: [1, 2], "n": pd.array([1, None], dtype="Int64"), "s": ["a", "b"]})
    frame.columns = ["a", "a", "s"]  # duplicate names: a frame's own writer
    held = write_csv(RunTimeSeries(frame), tmp_path / "held.csv").read_bytes()
    assert held == write_csv(frame, tmp_path / "frame.csv").read_bytes()
