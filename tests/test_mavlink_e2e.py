"""``glass fly`` against ``glass sim-vehicle`` over UDP on 127.0.0.1 (each test on its own free
ports, bounded in time, every process killed in ``finally``): the flight onto the circle
against ``glass run``, each failsafe, ArduPilot modes and MAVLink 2 signing."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("pymavlink")

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "examples" / "fly_circle.toml"
GLASS = [sys.executable, "-c", "from glass_guidance.cli import main; main()"]


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _events(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _wait_for(pred, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _kill(p: subprocess.Popen) -> None:
    if p.poll() is None:
        p.terminate()  # SIGTERM: the vehicle writes its end event
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=5)


@contextmanager
def sim_vehicle(tmp_path: Path, *args: str, duration: float = 55.0, scenario: Path = SCENARIO
                ) -> Iterator[tuple[str, Path, subprocess.Popen]]:
    """A test vehicle on a free loopback port; yields (fly's --connect URL, events, process)."""
    port = _free_udp_port()
    events = tmp_path / f"events-{port}.jsonl"
    p = subprocess.Popen([*GLASS, "sim-vehicle", "--listen", f"udpin:127.0.0.1:{port}",
                          "--scenario", str(scenario), "--events", str(events),
                          "--duration", str(duration), *args],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: any(e["event"] == "start" for e in _events(events))
                  or p.poll() is not None, 30.0, "the test vehicle")
        assert p.poll() is None, p.stderr.read() if p.stderr else ""
        yield f"udpout:127.0.0.1:{port}", events, p
    finally:
        _kill(p)


def _fly(url: str, *args: str, timeout: float = 45.0, scenario: Path = SCENARIO
         ) -> subprocess.CompletedProcess:
    return subprocess.run([*GLASS, "fly", str(scenario), "--connect", url, *args],
                          capture_output=True, text=True, timeout=timeout)


def _modes(events: list[dict]) -> list[tuple[str, str]]:
    return [(e["mode"], e["by"]) for e in events if e["event"] == "mode"]


def _glass_run_tube_entry(scenario: Path = SCENARIO) -> float:
    from glass_guidance.io.scenario import load_scenario
    from glass_guidance.run import run_scenario

    return float(run_scenario(load_scenario(scenario)).summary["tube_entry_time_s"])


@pytest.mark.slow
def test_fly_enters_the_tube_as_glass_run_does(tmp_path):
    log, tlog = tmp_path / "fly.parquet", tmp_path / "fly.tlog"
    with sim_vehicle(tmp_path) as (url, events, veh):
        res = _fly(url, "--autopilot", "px4", "--duration", "16", "--log", str(log),
                   "--tlog", str(tlog))
        _wait_for(lambda: _modes(_events(events))[-1:] == [("AUTO_LOITER", "command")], 5.0,
                  "the hold")
    assert res.returncode == 0, res.stderr
    assert "duration 16 s flown; commanded AUTO_LOITER" in res.stdout
    ev = _events(events)
    assert _modes(ev) == [("OFFBOARD", "command"), ("AUTO_LOITER", "command")]
    t_engaged = next(e for e in ev if e.get("mode") == "OFFBOARD")["time_boot_ms"] / 1000.0

    df = pd.read_parquet(log)
    flown = df[df.t_s >= t_engaged].drop_duplicates("t_s")
    from glass_guidance.analysis.trajectory import evaluate_trajectory
    from glass_guidance.io.scenario import load_scenario

    curve = load_scenario(SCENARIO).curve.build()
    pos = np.column_stack([flown.east_m, flown.north_m])  # NED -> our frame: x east, y north
    got = evaluate_trajectory(flown.t_s.to_numpy() - t_engaged, pos, curve, tube=0.5)
    want = _glass_run_tube_entry()
    assert got.tube_entry_time_s == pytest.approx(want, abs=0.5)
    # the scenario orbits counter-clockwise in our frame: x vy - y vx > 0 on the circle
    last = flown.iloc[-20:]
    assert np.all(last.east_m * last.vn_m_s - last.north_m * last.ve_m_s > 0)
    assert np.all(np.abs(last.error_m) < 0.5)
    # the achieved rate: 20 Hz within 5 %; setpoints only from fresh telemetry
    engaged = df[df["mode"] == "OFFBOARD"]
    rate = (len(engaged) - 1) / (engaged.wall_s.iloc[-1] - engaged.wall_s.iloc[0])
    assert rate == pytest.approx(20.0, rel=0.05)
    assert engaged.telemetry_age_s.max() < 0.1

    # the recorded .tlog evaluates to the same flight (its guided stretch)
    from click.testing import CliRunner

    from glass_guidance.cli import main

    out = tmp_path / "eval"
    r = CliRunner().invoke(main, ["evaluate", str(tlog), "--scenario", str(SCENARIO), "--out",
                                  str(out), "--no-figure"])
    assert r.exit_code == 0, r.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frame"] == "ned"
    assert summary["tube_entry_time_s"] == pytest.approx(want, abs=0.5)


def test_telemetry_loss_holds_within_0_6_s(tmp_path):
    log = tmp_path / "fly.parquet"
    with sim_vehicle(tmp_path, "--stop-telemetry-after", "1.5") as (url, events, veh):
        res = _fly(url, "--autopilot", "px4", "--log", str(log), "--duration", "20")
        _wait_for(lambda: _modes(_events(events))[-1:] == [("AUTO_LOITER", "command")], 5.0,
                  "the hold")
    assert res.returncode == 1
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("glass: error: telemetry lost")
    ev = _events(events)
    hold = [e for e in ev if e["event"] == "mode" and e["mode"] == "AUTO_LOITER"][-1]
    cut = next(e for e in ev if e["event"] == "downlink-cut")
    df = pd.read_parquet(log)
    # the wall time the last telemetry arrived: latency_s is the time from a telemetry's arrival
    # to the setpoint that answers it, and wall_s is read just after that send, so each row
    # dates its telemetry's arrival a little late (wall_s - telemetry_age_s would be later still,
    # by the cycle's work, which made the lower bound below fail by 0.03 ms once under load).
    # Several cycles answer the last telemetry after the cut: the earliest estimate of each
    # telemetry (t_s, the vehicle's time) is the closest
    arrival = (df.wall_s - df.latency_s).groupby(df.t_s).min()
    last_telemetry = float(arrival.max())
    assert last_telemetry <= cut["wall"] + 0.01
    # the hold comes after the 0.5 s timeout (1 ms for the clock reads around a setpoint's send,
    # which only make the interval look shorter) and by the next 20 Hz cycle after it
    assert 0.5 - 1e-3 <= hold["wall"] - last_telemetry <= 0.6


def test_ctrl_c_leaves_the_vehicle_in_hold(tmp_path):
    with sim_vehicle(tmp_path) as (url, events, veh):
        # SIGINT's default disposition, even when the test run was started in the background
        p = subprocess.Popen([*GLASS, "fly", str(SCENARIO), "--connect", url, "--autopilot",
                              "px4"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        try:
            _wait_for(lambda: ("OFFBOARD", "command") in _modes(_events(events)), 30.0,
                      "OFFBOARD")
            time.sleep(0.5)
            p.send_signal(signal.SIGINT)
            out, err = p.communicate(timeout=10)
        finally:
            _kill(p)
        _wait_for(lambda: _modes(_events(events))[-1:] == [("AUTO_LOITER", "command")], 5.0,
                  "the hold")
    assert p.returncode == 0, err
    assert "interrupted; commanded AUTO_LOITER" in out


def test_a_refused_mode_change_is_reported(tmp_path):
    with sim_vehicle(tmp_path, "--refuse-mode") as (url, events, veh):
        res = _fly(url, "--autopilot", "px4", "--duration", "5")
    assert res.returncode == 1
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "MAV_CMD_DO_SET_MODE (OFFBOARD) refused by the vehicle: DENIED" in lines[0]
    assert _modes(_events(events)) == []


def test_pilot_takeover_stops_streaming_at_once(tmp_path):
    log = tmp_path / "fly.parquet"
    with sim_vehicle(tmp_path, "--takeover-after", "1.0") as (url, events, veh):
        res = _fly(url, "--autopilot", "px4", "--duration", "20", "--log", str(log))
        time.sleep(0.3)
        ev = _events(events)
    assert res.returncode == 0, res.stderr
    assert "a pilot took over; stopped streaming" in res.stdout
    assert _modes(ev) == [("OFFBOARD", "command"), ("POSCTL", "pilot")]  # no hold commanded
    takeover = ev[[e.get("by") for e in ev].index("pilot")]
    df = pd.read_parquet(log)
    assert df.wall_s.iloc[-1] - takeover["wall"] < 0.1  # at most one cycle after


@pytest.mark.slow
def test_ardupilot_guided_then_brake_and_the_geofence(tmp_path):
    # the fence trips on the first cycle, so no setpoint follows GUIDED: a vehicle failsafe
    # longer than a loaded CI machine's mode round trip, so the hold seen is the one fly sends
    with sim_vehicle(tmp_path, "--autopilot", "ardupilot", "--setpoint-timeout", "5") as (
            url, events, veh):
        res = _fly(url, "--autopilot", "ardupilot", "--duration", "1.5", "--hold", "BRAKE")
        _wait_for(lambda: len(_modes(_events(events))) == 2, 5.0, "the brake")
        assert res.returncode == 0, res.stderr
        assert _modes(_events(events)) == [("GUIDED", "command"), ("BRAKE", "command")]
        # the geofence: beyond 40 m from the centre (the start is 72 m out) -> hold, exit 1
        res = _fly(url, "--autopilot", "ardupilot", "--fence", "40")
        _wait_for(lambda: len(_modes(_events(events))) == 4, 5.0, "the fence hold")
    assert res.returncode == 1
    assert res.stderr.startswith("glass: error: geofence:")
    assert _modes(_events(events))[2:] == [("GUIDED", "command"), ("LOITER", "command")]


def _key(tmp_path: Path) -> tuple[Path, bytes]:
    key = bytes(range(100, 132))
    path = tmp_path / "key.bin"
    path.write_bytes(key)
    return path, key


def test_signed_flight_works_and_the_key_is_never_logged(tmp_path):
    path, key = _key(tmp_path)
    log, tlog = tmp_path / "fly.parquet", tmp_path / "fly.tlog"
    with sim_vehicle(tmp_path, "--autopilot", "ardupilot", "--signing-key", str(path)) as (
            url, events, veh):
        res = _fly(url, "--autopilot", "ardupilot", "--duration", "1.5", "--signing-key",
                   str(path), "--log", str(log), "--tlog", str(tlog))
        _wait_for(lambda: len(_modes(_events(events))) == 2, 5.0, "the hold")
    _kill(veh)
    veh_out = veh.stdout.read() + veh.stderr.read()
    assert res.returncode == 0, res.stderr
    ev = _events(events)
    assert _modes(ev) == [("GUIDED", "command"), ("LOITER", "command")]
    end = ev[-1]
    assert end["event"] == "end" and end["rejected_unsigned"] == 0 and end["setpoints"] > 20
    for blob in (res.stdout, res.stderr, veh_out, events.read_text(), str(pd.read_parquet(log))):
        assert key.hex() not in blob and repr(key) not in blob
    assert key not in log.read_bytes()


@pytest.mark.slow
def test_unsigned_setpoints_have_no_effect_on_a_signed_vehicle(tmp_path):
    path, _ = _key(tmp_path)
    with sim_vehicle(tmp_path, "--autopilot", "ardupilot", "--signing-key", str(path)) as (
            url, events, veh):
        res = _fly(url, "--autopilot", "ardupilot", "--duration", "1.5")
    assert res.returncode == 1  # its mode change is never acknowledged
    assert "no COMMAND_ACK" in res.stderr
    ev = _events(events)
    assert _modes(ev) == []
    end = ev[-1]
    assert end["event"] == "end"
    assert end["setpoints"] == 0 and end["commands"] == 0 and end["rejected_unsigned"] > 10


def test_fly_with_a_key_refuses_unsigned_telemetry(tmp_path):
    path, _ = _key(tmp_path)
    with sim_vehicle(tmp_path) as (url, events, veh):
        res = _fly(url, "--autopilot", "px4", "--signing-key", str(path),
                   "--heartbeat-timeout", "2")
    assert res.returncode == 1
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "only unsigned or wrongly signed messages arrived" in lines[0]


@pytest.mark.slow
@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_arm_takeoff_from_the_ground(tmp_path, autopilot):
    log = tmp_path / "fly.parquet"
    with sim_vehicle(tmp_path, "--autopilot", autopilot, "--landed") as (url, events, veh):
        res = _fly(url, "--autopilot", autopilot, "--arm-takeoff", "5", "--duration", "1.5",
                   "--log", str(log))
        _wait_for(lambda: len(_modes(_events(events))) == 2, 5.0, "the hold")
        ev = _events(events)
    assert res.returncode == 0, res.stderr
    kinds = [e["event"] if e["event"] != "mode" else e["mode"] for e in ev]
    guided = "GUIDED" if autopilot == "ardupilot" else "OFFBOARD"
    want = ["start", guided, "armed"] + (["takeoff"] if autopilot == "ardupilot" else [])
    assert kinds[:len(want)] == want
    df = pd.read_parquet(log)
    # the guidance starts only once within 0.5 m of the take-off altitude, then holds it
    assert -df.down_m.iloc[0] >= 4.5
    assert abs(df.down_m.iloc[-1] + 5.0) < 0.3
    start = df[["north_m", "east_m"]].iloc[0].to_numpy()
    assert np.allclose(start, [-40.0, 60.0], atol=1e-6)  # no horizontal motion in the climb


@pytest.mark.slow
def test_os4_over_mavlink_enters_the_tube_as_glass_run_does(tmp_path):
    scenario = ROOT / "examples" / "os4_small_quad.toml"
    log = tmp_path / "fly.parquet"
    with sim_vehicle(tmp_path, scenario=scenario) as (url, events, veh):
        fly = subprocess.Popen([*GLASS, "fly", str(scenario), "--connect", url, "--autopilot",
                                "px4", "--duration", "11", "--log", str(log)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            want = _glass_run_tube_entry(scenario)  # meanwhile, in this process
            out, err = fly.communicate(timeout=45)
        finally:
            _kill(fly)
        ev = _events(events)
    assert fly.returncode == 0, err
    t_engaged = next(e for e in ev if e.get("mode") == "OFFBOARD")["time_boot_ms"] / 1000.0
    df = pd.read_parquet(log)
    flown = df[df.t_s >= t_engaged].drop_duplicates("t_s")
    from glass_guidance.analysis.trajectory import evaluate_trajectory
    from glass_guidance.io.scenario import load_scenario

    curve = load_scenario(scenario).curve.build()
    got = evaluate_trajectory(flown.t_s.to_numpy() - t_engaged,
                              np.column_stack([flown.east_m, flown.north_m]), curve, tube=0.5)
    assert got.tube_entry_time_s == pytest.approx(want, abs=0.5)
    assert np.allclose(-flown.down_m.iloc[-10:], 2.0, atol=0.1)  # its own altitude hold


def test_no_vehicle_is_one_line_exit_1():
    res = _fly(f"udpout:127.0.0.1:{_free_udp_port()}", "--autopilot", "px4",
               "--heartbeat-timeout", "1")
    assert res.returncode == 1
    assert res.stderr.strip().splitlines() == [
        "glass: error: no HEARTBEAT from a vehicle within 1 s; no setpoints sent"]
