"""Flight logs: a tiny PX4 ULog written here by the published ULog file format, read back by
the real pyulog, and ``glass evaluate`` on it against ``glass run``."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

pytest.importorskip("pyulog")
pytest.importorskip("pymavlink")

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "examples" / "fly_circle.toml"

_FIELDS = ("x", "y", "z", "vx", "vy", "vz")


def _msg(kind: bytes, payload: bytes) -> bytes:
    # ULog message header: uint16 msg_size (payload only), uint8 msg_type
    return struct.pack("<HB", len(payload), kind[0]) + payload


def write_ulog(path: Path, t_us: np.ndarray, ned: np.ndarray, *, extra_topic: bool = True
               ) -> None:
    """A minimal valid ULog (version 1): header, flag bits, formats, one subscription of
    ``vehicle_local_position`` (timestamp + x, y, z, vx, vy, vz as float) and its data."""
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", int(t_us[0])))
    out += _msg(b"B", bytes(8) + bytes(8) + struct.pack("<3Q", 0, 0, 0))  # flag bits
    fmt = "vehicle_local_position:uint64_t timestamp;" + "".join(f"float {f};" for f in _FIELDS)
    out += _msg(b"F", fmt.encode())
    if extra_topic:  # an unrelated topic first, so the reader must pick by name
        out += _msg(b"F", b"battery_status:uint64_t timestamp;float voltage_v;")
        out += _msg(b"A", struct.pack("<BH", 0, 0) + b"battery_status")
    out += _msg(b"I", bytes([len("char[3] ver")]) + b"char[3] ver" + b"1.0")  # an info message
    out += _msg(b"A", struct.pack("<BH", 0, 1) + b"vehicle_local_position")
    for i, ts in enumerate(t_us):
        if extra_topic and i % 10 == 0:
            out += _msg(b"D", struct.pack("<HQf", 0, int(ts), 16.0))
        out += _msg(b"D", struct.pack("<HQ6f", 1, int(ts), *ned[i]))
    path.write_bytes(bytes(out))


@pytest.fixture(scope="module")
def glass_run():
    from glass_guidance.io.scenario import load_scenario
    from glass_guidance.run import run_scenario

    return run_scenario(load_scenario(SCENARIO))


def _ned_log(ts) -> tuple[np.ndarray, np.ndarray]:
    t = ts.t.to_numpy()
    x, y = ts.x.to_numpy(), ts.y.to_numpy()
    vx, vy = np.gradient(x, t), np.gradient(y, t)
    # our frame -> NED: north = y, east = x, down = -altitude
    ned = np.column_stack([y, x, np.full_like(x, -10.0), vy, vx, np.zeros_like(x)])
    return (1_000_000 + np.round(t * 1e6)).astype(np.int64), ned


def test_the_written_ulog_is_valid_for_pyulog(tmp_path, glass_run):
    from pyulog import ULog

    t_us, ned = _ned_log(glass_run.timeseries)
    path = tmp_path / "flight.ulg"
    write_ulog(path, t_us, ned)
    ulog = ULog(str(path))
    names = sorted(d.name for d in ulog.data_list)
    assert names == ["battery_status", "vehicle_local_position"]
    d = next(d for d in ulog.data_list if d.name == "vehicle_local_position").data
    assert np.array_equal(d["timestamp"], t_us)
    for i, f in enumerate(_FIELDS):
        np.testing.assert_allclose(d[f], ned[:, i].astype(np.float32))


def test_read_ulog_converts_ned_to_our_frame(tmp_path, glass_run):
    from glass_guidance.mavlink.logs import read_flight_log

    ts = glass_run.timeseries
    t_us, ned = _ned_log(ts)
    path = tmp_path / "flight.ulg"
    write_ulog(path, t_us, ned)
    t, pos, vel = read_flight_log(path)
    np.testing.assert_allclose(t, ts.t.to_numpy() - ts.t.iloc[0], atol=1e-6)
    np.testing.assert_allclose(pos[:, 0], ts.x, atol=1e-4)  # east -> x
    np.testing.assert_allclose(pos[:, 1], ts.y, atol=1e-4)  # north -> y
    np.testing.assert_allclose(pos[:, 2], 10.0)  # up = -down
    assert np.all(pos[:, 0] * vel[:, 1] - pos[:, 1] * vel[:, 0] > 0)  # CCW stays CCW


def test_glass_evaluate_on_a_ulog_matches_glass_run(tmp_path, glass_run):
    from glass_guidance.cli import main

    t_us, ned = _ned_log(glass_run.timeseries)
    path = tmp_path / "flight.ulg"
    write_ulog(path, t_us, ned)
    out = tmp_path / "eval"
    res = CliRunner().invoke(main, ["evaluate", str(path), "--scenario", str(SCENARIO),
                                    "--out", str(out), "--no-figure"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    want = glass_run.summary["tube_entry_time_s"]
    assert summary["tube_entry_time_s"] == pytest.approx(want, abs=0.06)  # one sample
    assert summary["frame"] == "ned" and summary["samples"] == len(t_us)


def test_flight_log_errors_are_one_line(tmp_path):
    from glass_guidance.cli import main

    bad = tmp_path / "bad.ulg"
    bad.write_bytes(b"not a ulog at all")
    res = CliRunner().invoke(main, ["evaluate", str(bad), "--scenario", str(SCENARIO),
                                    "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert res.output.strip().count("\n") == 0 and "bad.ulg" in res.output
    other = tmp_path / "other.ulg"
    write_ulog(other, np.array([1, 2, 3]), np.zeros((3, 6)), extra_topic=False)
    # a log without the topic: rewrite the format name
    data = other.read_bytes().replace(b"vehicle_local_position", b"vehicle_local_positiom")
    other.write_bytes(data)
    res = CliRunner().invoke(main, ["evaluate", str(other), "--scenario", str(SCENARIO),
                                    "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "no vehicle_local_position topic" in res.output
    assert not (tmp_path / "o").exists()
