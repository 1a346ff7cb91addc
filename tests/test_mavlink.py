"""MAVLink pieces without a network: the setpoint mask, the mode numbers, the test vehicle's
reading of setpoints, its RK4 step, signing keys, the missing-extra message."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from click.testing import CliRunner

pytest.importorskip("pymavlink")

from pymavlink import mavutil  # noqa: E402

from glass_guidance.mavlink import modes  # noqa: E402
from glass_guidance.mavlink.link import MISSING_EXTRA, load_signing_key  # noqa: E402
from glass_guidance.mavlink.sim_vehicle import SimVehicle, rk4_step  # noqa: E402
from glass_guidance.vehicles import CourseLoop, Kinematic  # noqa: E402

M = mavutil.mavlink
SCENARIO = str(Path(__file__).resolve().parents[1] / "examples"
               / "fly_circle.toml")


def test_type_mask_bits_are_common_xml_values():
    # POSITION_TARGET_TYPEMASK in common.xml: X=1, Y=2, Z=4, VX=8, VY=16, VZ=32, AX=64, AY=128,
    # AZ=256, FORCE_SET=512, YAW=1024, YAW_RATE=2048 (a set bit ignores the field)
    spec = {"X": 1, "Y": 2, "Z": 4, "VX": 8, "VY": 16, "VZ": 32, "AX": 64, "AY": 128, "AZ": 256,
            "FORCE_SET": 512, "YAW": 1024, "YAW_RATE": 2048}
    for name, bit in spec.items():
        const = getattr(M, f"POSITION_TARGET_TYPEMASK_{name}" + ("" if name == "FORCE_SET"
                                                                 else "_IGNORE"))
        assert const == bit, name
    full = modes.setpoint_type_mask(yaw=True, yaw_rate=True)
    assert full == 1 | 2 | 4  # only the position ignored
    free = modes.setpoint_type_mask(yaw=False, yaw_rate=False)
    assert free == 1 | 2 | 4 | 1024 | 2048
    # velocity, acceleration and yaw are all used; FORCE_SET (acceleration as force) is off
    for bit in (8, 16, 32, 64, 128, 256, 512):
        assert not full & bit and not free & bit


def test_px4_custom_mode_packing_and_ardupilot_numbers():
    off = modes.guided_mode("px4")
    assert off.custom_mode >> 16 & 0xFF == 6 and off.custom_mode >> 24 == 0
    loiter = modes.hold_modes("px4")["AUTO_LOITER"]
    assert loiter.custom_mode == (4 << 16) | (3 << 24)
    assert (loiter.param2, loiter.param3) == (4.0, 3.0)
    assert modes.guided_mode("ardupilot").custom_mode == 4
    assert {k: v.custom_mode for k, v in modes.hold_modes("ardupilot").items()} == {
        "LOITER": 5, "BRAKE": 17}
    for ap in modes.AUTOPILOTS:  # DO_SET_MODE parameters map back to the mode
        for m in (modes.guided_mode(ap), *modes.hold_modes(ap).values()):
            assert modes.mode_from_command(ap, m.param2, m.param3) == m
            assert modes.mode_name(ap, m.custom_mode) == m.name


def _fake_vehicle(model=None, autopilot="px4"):
    link = SimpleNamespace(m=M, unsigned_rejected=0)
    return SimVehicle(link, model or CourseLoop(speed=5.0, feedforward=True), (0.0, 0.0), 0.0,
                      autopilot=autopilot)


def _setpoint(mask, v_ned, a_ned=(0.0, 0.0, 0.0), yaw=0.3, frame=M.MAV_FRAME_LOCAL_NED):
    return SimpleNamespace(type_mask=mask, coordinate_frame=frame, vx=v_ned[0], vy=v_ned[1],
                           vz=v_ned[2], afx=a_ned[0], afy=a_ned[1], afz=a_ned[2], yaw=yaw)


def test_test_vehicle_reads_setpoints_by_type_mask():
    sim = _fake_vehicle()
    # NED velocity north 3, east 4 -> ENU course atan2(north, east); NED acceleration turning
    # right (clockwise from above) -> negative ENU course rate
    v = (3.0, 4.0, -1.0)
    chi_ned = math.atan2(4.0, 3.0)
    a_right = (-math.sin(chi_ned) * 2.0, math.cos(chi_ned) * 2.0, 0.0)  # 2 m/s^2 to the right
    sim._setpoint(_setpoint(modes.setpoint_type_mask(yaw=True, yaw_rate=True), v, a_right), 0.0)
    assert sim.cmd.chi == pytest.approx(math.atan2(3.0, 4.0))
    assert sim.cmd.rate == pytest.approx(-2.0 / 5.0)  # a/V, clockwise = negative in ENU
    assert sim.cmd.vz_up == pytest.approx(1.0) and sim.cmd.yaw_ned == pytest.approx(0.3)
    # acceleration ignored (AX|AY) or flagged as force: no feed-forward; yaw ignored: none
    for extra in (M.POSITION_TARGET_TYPEMASK_AX_IGNORE | M.POSITION_TARGET_TYPEMASK_AY_IGNORE,
                  M.POSITION_TARGET_TYPEMASK_FORCE_SET):
        sim._setpoint(_setpoint(7 | extra | 1024, v, a_right), 0.0)
        assert sim.cmd.rate == 0.0 and math.isnan(sim.cmd.yaw_ned)
    # vertical velocity ignored -> no climb
    sim._setpoint(_setpoint(7 | M.POSITION_TARGET_TYPEMASK_VZ_IGNORE, v), 0.0)
    assert sim.cmd.vz_up == 0.0
    # velocity ignored, or another frame: the setpoint is not flown
    n = sim.counters.setpoints
    sim._setpoint(_setpoint(7 | 8 | 16, v), 0.0)
    sim._setpoint(_setpoint(7, v, frame=M.MAV_FRAME_BODY_NED), 0.0)
    assert sim.counters.setpoints == n and sim.counters.setpoints_ignored == 2


def test_test_vehicle_holds_until_guided_and_after_setpoint_timeout():
    sim = _fake_vehicle(Kinematic(speed=5.0))
    sim._send_heartbeat = lambda: None
    sim._setpoint(_setpoint(7, (0.0, 5.0, 0.0)), wall=100.0)  # east at 5 m/s
    sim.advance(1.0, wall=100.1)
    assert sim.state[0] == 0.0 and sim.state[1] == 0.0  # in hold: not moving
    sim.set_mode(sim.guided, "test")
    sim.advance(2.0, wall=100.2)
    assert sim.state[0] == pytest.approx(5.0) and sim.state[1] == pytest.approx(0.0, abs=1e-12)
    sim.advance(3.0, wall=100.2 + sim.setpoint_timeout + 0.01)  # setpoints stopped
    assert sim.mode == sim.hold and sim.state[0] == pytest.approx(5.0)


def test_rk4_step_matches_the_course_loop_solution():
    # constant command: chi(t) = chi_c + (chi0 - chi_c) exp(-k t) (unsaturated loop)
    veh = CourseLoop(speed=5.0, k_chi=2.0, omega_max=math.inf)
    vp, s = veh.params(), veh.initial_state((0.0, 0.0), 0.0, 0.0)
    u = np.zeros(7)
    u[0] = 0.2
    aux = np.zeros(1)
    for i in range(100):
        s = rk4_step(type(veh).rhs_kernel, vp, 0.01 * i, s, u, aux, 0.01)
    assert s[2] == pytest.approx(0.2 * (1.0 - math.exp(-2.0)), rel=1e-8)


def test_signing_key_formats(tmp_path):
    raw = bytes(range(32))
    (tmp_path / "raw").write_bytes(raw)
    (tmp_path / "hex").write_text(raw.hex() + "\n")
    (tmp_path / "pass").write_text("correct horse battery staple\n")
    assert load_signing_key(tmp_path / "raw") == raw
    assert load_signing_key(tmp_path / "hex") == raw
    import hashlib

    assert load_signing_key(tmp_path / "pass") == hashlib.sha256(
        b"correct horse battery staple").digest()
    (tmp_path / "empty").write_text("  \n")
    with pytest.raises(ValueError, match="empty key file"):
        load_signing_key(tmp_path / "empty")


@pytest.mark.parametrize("args", [["fly", "examples/fly_circle.toml", "--connect",
                                   "udpout:127.0.0.1:9", "--autopilot", "px4"],
                                  ["sim-vehicle", "--scenario", "examples/fly_circle.toml"]])
def test_missing_extra_is_one_line_exit_2(monkeypatch, args):
    from pathlib import Path

    from glass_guidance.cli import main

    monkeypatch.chdir(Path(__file__).resolve().parents[1])
    for name in [n for n in sys.modules if n.startswith("pymavlink")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "pymavlink", None)  # import fails as if not installed
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert lines == [f"glass: error: {MISSING_EXTRA}"]
    assert "pip install 'glass-guidance[mavlink]'" in lines[0]


def test_sim_vehicle_refuses_models_it_cannot_fly():
    from glass_guidance.geometry import Circle
    from glass_guidance.vehicles import OS4, RotorPy

    with pytest.raises(ValueError, match="--model rotorpy: the test vehicle flies"):
        _fake_vehicle(RotorPy())
    with pytest.raises(ValueError, match="--model os4: its controller reads the standoff"):
        _fake_vehicle(OS4())  # no curve given
    link = SimpleNamespace(m=M, unsigned_rejected=0)
    with pytest.raises(ValueError, match="--landed: not for the os4 model"):
        SimVehicle(link, OS4(), (0.0, 0.0), 0.0, curve=Circle(radius=10.0), landed=True)


def test_os4_test_vehicle_gets_the_standoff_geometry():
    from glass_guidance.geometry import Ellipse
    from glass_guidance.vehicles import OS4

    curve = Ellipse(a=20.0, b=10.0, center=(3.0, -2.0))
    link = SimpleNamespace(m=M, unsigned_rejected=0)
    sim = SimVehicle(link, OS4(), (30.0, 5.0, 2.0), 0.0, curve=curve)
    assert sim.z == pytest.approx(2.0)
    u = np.zeros(7)
    sim._fill_geometry(np.array([30.0, 5.0]), u)
    gamma = math.atan2(7.0, 27.0)
    assert u[4] == pytest.approx(gamma) and u[5] == pytest.approx(math.hypot(27.0, 7.0))
    assert u[3] == pytest.approx(float(curve.error(30.0, 5.0)))
    assert u[6] == pytest.approx(float(curve.dr(gamma)))


class _FakeMav:
    def __init__(self):
        self.sent = []

    def set_position_target_local_ned_send(self, *args):
        self.sent.append(args)


def _bridge(yaw="face-curve"):
    from glass_guidance.mavlink.fly import Bridge, FlyOptions
    from glass_guidance.online import Guidance

    mav = _FakeMav()
    link = SimpleNamespace(m=M, mav=mav, unsigned_rejected=0)
    g = Guidance.from_scenario(SCENARIO, frame="ned", yaw=yaw)
    return Bridge(link, g, FlyOptions()), mav


def test_bridge_sends_the_guidance_setpoint_in_local_ned():
    from glass_guidance.online import Guidance

    bridge, mav = _bridge()
    # at north -40, east 60 (x = 60, y = -40 in our frame), flying north at 5 m/s
    bridge.tel.pos, bridge.tel.vel, bridge.tel.t, bridge.tel.wall = (-40.0, 60.0, -10.0), (
        5.0, 0.0, 0.0), 3.0, 100.0
    bridge._cycle(100.01)
    (tb, sysid, comp, frame, mask, x, y, z, vx, vy, vz, ax, ay, az, yaw, yaw_rate), = mav.sent
    assert frame == M.MAV_FRAME_LOCAL_NED == 1 and mask == 7 and tb == 3000
    enu = Guidance.from_scenario(SCENARIO, frame="enu").update(
        3.0, (60.0, -40.0, 10.0), (0.0, 5.0, 0.0))
    # the same command, seen in NED: (north, east, down) = (y, x, -z)
    assert (vx, vy, vz) == pytest.approx((enu.velocity[1], enu.velocity[0], -enu.velocity[2]))
    assert (ax, ay) == pytest.approx((enu.acceleration[1], enu.acceleration[0]))
    assert yaw == pytest.approx(math.remainder(math.pi / 2 - enu.yaw, math.tau))
    assert yaw_rate == pytest.approx(-enu.yaw_rate)
    from glass_guidance.mavlink.fly import LOG_COLUMNS

    row = dict(zip(LOG_COLUMNS, bridge.rows[-1], strict=True))
    assert row["error_m"] == pytest.approx(enu.error) and row["status"] == "ok"
    assert row["telemetry_age_s"] == pytest.approx(0.01)


def test_bridge_yaw_hold_keeps_the_measured_heading():
    bridge, mav = _bridge(yaw="hold")
    bridge.tel.pos, bridge.tel.vel, bridge.tel.t, bridge.tel.wall = (-40.0, 60.0, -10.0), (
        5.0, 0.0, 0.0), 3.0, 100.0
    bridge.tel.yaw = 0.7  # NED heading [rad], not the course (0: north)
    bridge.engage_guidance()
    bridge._cycle(100.0)
    assert mav.sent[-1][14] == pytest.approx(0.7) and mav.sent[-1][15] == 0.0


def test_bridge_telemetry_timeout_commands_hold():
    from glass_guidance.mavlink.fly import FlightEnd

    bridge, mav = _bridge()
    sent = []
    bridge.link.command_long = lambda *a: sent.append(a)
    bridge.tel.pos, bridge.tel.wall = (-40.0, 60.0, -10.0), 100.0
    with pytest.raises(FlightEnd, match="telemetry lost") as exc:
        bridge._cycle(100.0 + bridge.o.telemetry_timeout + 1e-3)
    assert exc.value.status == 1 and mav.sent == []
    (_, _, cmd, base, main, sub), = sent
    assert cmd == M.MAV_CMD_DO_SET_MODE and (base, main, sub) == (1, 4, 3)  # AUTO_LOITER
