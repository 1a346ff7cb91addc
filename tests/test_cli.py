import json
from pathlib import Path

import pandas as pd
import pytest
import tomllib
from click.testing import CliRunner

from glass_guidance.cli import main

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

def _is_scenario(path: Path) -> bool:
    doc = tomllib.loads(path.read_text())
    return {"curve", "guidance", "vehicle", "initial"} <= set(doc) and not (
        {"grid", "monte_carlo", "sweep", "compare", "laws", "starts"} & set(doc))


SCENARIOS = sorted(p for p in EXAMPLES.glob("*.toml") if _is_scenario(p))

GOOD = """
[curve]
type = "circle"
radius = 200.0
[guidance]
law = "glass"
k = 0.02
direction = "ccw"
[vehicle]
model = "kinematic"
speed = 20.0
[initial]
position = [450.0, -250.0]
[run]
t_final = 40.0
tube = 0.05
"""


def _run(tmp_path, text, name="s.toml"):
    f = tmp_path / name
    f.write_text(text)
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["run", str(f), "--out", str(out)])
    return res, out


def test_run_writes_outputs(tmp_path):
    res, out = _run(tmp_path, GOOD)
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    for key in ("tube_entry_time_s", "tube_last_exit_time_s", "analytic_tube_entry_time_s",
                "initial_error_m", "final_error_m", "peak_turn_rate_rad_s",
                "saturated_fraction", "path_length_m"):
        assert key in summary
    assert summary["tube_entry_time_s"] == pytest.approx(31.276, abs=1e-3)
    assert summary["tube_entry_time_s"] == pytest.approx(summary["analytic_tube_entry_time_s"],
                                                         abs=1e-3)
    assert summary["tube_last_exit_time_s"] is None
    ts = pd.read_csv(out / "timeseries.csv")
    assert {"t", "x", "y", "chi", "chi_d", "lambda", "gamma", "d", "e", "turn_rate",
            "curvature"} <= set(ts.columns)
    assert (out / "figure.png").stat().st_size > 1000
    # the resolved scenario repeats the run
    res2 = CliRunner().invoke(main, ["run", str(out / "scenario.toml"), "--out",
                                     str(tmp_path / "again")])
    assert res2.exit_code == 0
    again = json.loads((tmp_path / "again" / "summary.json").read_text())
    assert again["tube_entry_time_s"] == summary["tube_entry_time_s"]


BAD = [
    ("unknown key", GOOD.replace('radius = 200.0', 'radius = 200.0\nradious = 3.0'),
     "curve.radious: unknown field"),
    ("missing field", GOOD.replace('radius = 200.0', ''), "curve.radius: missing"),
    ("mistyped field", GOOD.replace('radius = 200.0', 'radius = "big"'), "curve.radius"),
    ("non-positive radius", GOOD.replace('radius = 200.0', 'radius = -5.0'), "curve.radius"),
    ("zero gain", GOOD.replace('k = 0.02', 'k = 0.0'), "guidance.k"),
    ("zero speed", GOOD.replace('speed = 20.0', 'speed = 0.0'), "vehicle.speed"),
    ("nan", GOOD.replace('speed = 20.0', 'speed = nan'), "vehicle.speed"),
    ("inf", GOOD.replace('t_final = 40.0', 't_final = inf'), "run.t_final"),
    ("start at centre", GOOD.replace('[450.0, -250.0]', '[0.0, 0.0]'), "initial.position"),
    ("ellipse semi-axis", GOOD.replace('type = "circle"\nradius = 200.0',
                                       'type = "ellipse"\na = 3.0\nb = 0.0'), "curve.b"),
    ("lame n < 2", GOOD.replace('type = "circle"\nradius = 200.0',
                                'type = "lame"\na = 3.0\nb = 2.0\nn = 1.5'), "curve.n"),
    ("unknown law", GOOD.replace('law = "glass"', 'law = "magic"'), "guidance.law"),
    ("unknown section", GOOD + "\n[extra]\nx = 1\n", "[extra]"),
    ("bad direction", GOOD.replace('direction = "ccw"', 'direction = "up"'),
     "guidance.direction"),
    ("course-loop key on kinematic", GOOD.replace('speed = 20.0', 'speed = 20.0\nk_chi = 5.0'),
     "vehicle.k_chi"),
    ("malformed toml", GOOD.replace('[run]', '[run'), "not valid TOML"),
    ("huge t_final", GOOD.replace('t_final = 40.0', 't_final = 1e12'), "run.t_final"),
    ("dt > t_final", GOOD.replace('tube = 0.05', 'tube = 0.05\ndt = 100.0'), "run.dt"),
    ("arcsine infeasible", GOOD.replace('law = "glass"\nk = 0.02', 'law = "arcsine"\nk = -9.0'),
     "guidance.k"),
]


@pytest.mark.parametrize("text,needle", [(t, n) for _, t, n in BAD], ids=[b[0] for b in BAD])
def test_bad_input_exit_2_one_line_nothing_written(tmp_path, text, needle):
    res, out = _run(tmp_path, text)
    assert res.exit_code == 2, res.output
    err = res.stderr if hasattr(res, "stderr") else res.output
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert len(lines) == 1, err
    assert needle in lines[0]
    assert "Traceback" not in res.output
    assert not out.exists()


def test_missing_file(tmp_path):
    res = CliRunner().invoke(main, ["run", str(tmp_path / "nope.toml"), "--out",
                                    str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "file not found" in res.output
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_example_runs(tmp_path, path):
    res = CliRunner().invoke(main, ["run", str(path), "--out", str(tmp_path / "o"),
                                    "--no-figure"])
    assert res.exit_code == 0, res.output
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["status"] == "ok"


def test_usage_errors_are_one_line(tmp_path):
    res = CliRunner().invoke(main, ["run", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.strip().splitlines() if ln]
    assert len(lines) == 1 and "Missing argument" in lines[0]


CONSOLE = """
import atexit, sys, tempfile
from pathlib import Path
tmp = tempfile.TemporaryDirectory()  # removed by its exit handler: the handlers must run
Path(sys.argv[1]).write_text(tmp.name)
atexit.register(lambda: print("handler ran", flush=False))
sys.argv = ["glass", *sys.argv[2:]]
from glass_guidance.cli import console
console()
"""


@pytest.mark.parametrize("args, status", [(["--version"], 0), (["run", "missing.toml",
                                                                  "--out", "o"], 2)])
def test_the_console_script_exits_with_mains_status_after_the_exit_handlers(tmp_path, args,
                                                                             status):
    import subprocess
    import sys

    note = tmp_path / "tmpdir.txt"
    p = subprocess.run([sys.executable, "-c", CONSOLE, str(note), *args], cwd=tmp_path,
                       capture_output=True, text=True)
    assert p.returncode == status
    assert "handler ran" in p.stdout  # printed by a handler, flushed before the exit
    assert not Path(note.read_text()).exists()  # the temporary directory was cleaned up
    if status == 0:
        assert p.stdout.startswith("glass, version")
    else:
        assert p.stderr.startswith("glass: error: missing.toml")


def test_the_console_script_keeps_its_status_with_a_closed_stdout(tmp_path):
    import subprocess
    import sys

    code = "import sys; sys.argv = ['glass', '--version']; " \
           "from glass_guidance.cli import console; console()"
    p = subprocess.run(["sh", "-c", f'"{sys.executable}" -c "{code}" >&-'], cwd=tmp_path,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "Traceback" not in p.stderr
