"""RotorPy as a second simulator: the vehicle declaration, the missing-extra message, and GLASS
flown on RotorPy's 6-DOF multirotor checked against the closed form.

The declaration tests run without RotorPy; every flight test skips when it is not installed.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.geometry.curves import Circle
from glass_guidance.laws.glass import Glass
from glass_guidance.vehicles.rotorpy_vehicle import ROTORPY_INSTALL_HINT, RotorPy

R, V, K, TUBE = 10.0, 3.0, 0.2, 0.5
START = (30.0, 0.0, 2.0)
CURVE = Circle(radius=R)
T_CLOSED = float(tube_entry_time(START[0] - R, K, V, TUBE))  # 9.35 s at full speed from t = 0


def _law(direction: int = 1) -> Glass:
    return Glass(curve=CURVE, direction=direction, k=K)


# ----------------------------------------------------------------------------- declaration
def test_declaration_defaults_and_flags() -> None:
    v = RotorPy()
    assert (v.name, v.airframe, v.speed, v.target_altitude, v.drag, v.wind, v.rate_hz) == (
        "rotorpy", "hummingbird", 3.0, 2.0, False, (0.0, 0.0, 0.0), 100.0)
    assert RotorPy.external is True
    assert v.default_dt() == pytest.approx(0.01)
    assert RotorPy(wind=[1, 0, 0], drag=True).wind == (1.0, 0.0, 0.0)  # lists normalised
    with pytest.raises(TypeError, match="flown by RotorPy"):
        v.params()


@pytest.mark.parametrize("kw, field", [
    ({"airframe": "x500"}, "airframe"),
    ({"speed": 0.0}, "speed"),
    ({"speed": -1.0}, "speed"),
    ({"speed": 25.0}, "speed"),
    ({"speed": 19.5, "drag": True, "wind": (1.0, 0.0, 0.0)}, "speed"),
    ({"rate_hz": 0.0}, "rate_hz"),
    ({"target_altitude": math.nan}, "target_altitude"),
    ({"drag": True, "wind": (1.0, 2.0)}, "wind"),
    ({"drag": "yes"}, "drag"),
    ({"wind": (1.0, 0.0, 0.0)}, "wind"),  # wind acts through drag only
])
def test_declaration_rejects_bad_values_naming_the_field(kw, field) -> None:
    with pytest.raises(ValueError, match=rf"^{field}\b") as info:
        RotorPy(**kw)
    assert "\n" not in str(info.value)


def test_declaration_does_not_import_rotorpy() -> None:
    code = ("import sys, glass_guidance.vehicles.rotorpy_vehicle as m, "
            "glass_guidance.sim.rotorpy_flight; m.RotorPy(); "
            "assert not [k for k in sys.modules if k.split('.')[0] == 'rotorpy'], 'imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_missing_extra_is_one_line_naming_the_install(monkeypatch) -> None:
    from glass_guidance.sim.rotorpy_flight import RotorPyNotInstalledError, fly_rotorpy

    for name in [k for k in sys.modules if k.split(".")[0] == "rotorpy"] + ["rotorpy"]:
        monkeypatch.setitem(sys.modules, name, None)  # makes every rotorpy import fail
    with pytest.raises(RotorPyNotInstalledError) as info:
        fly_rotorpy(_law(), RotorPy(), START, 1.0)
    assert isinstance(info.value, ImportError) and isinstance(info.value, ValueError)
    assert str(info.value) == ROTORPY_INSTALL_HINT
    assert 'pip install "glass-guidance[rotorpy]"' in str(info.value)


def test_bad_start_position_names_the_field() -> None:
    from glass_guidance.sim.rotorpy_flight import fly_rotorpy

    with pytest.raises(ValueError, match="^initial.position"):
        fly_rotorpy(_law(), RotorPy(), (30.0, 0.0), 1.0)


def test_example_is_the_cross_check_and_fits_the_declaration() -> None:
    from pathlib import Path

    import tomllib

    from glass_guidance.io.scenario import VehicleSpec, spec_for

    path = Path(__file__).resolve().parents[1] / "examples" / "rotorpy_circle.toml"
    data = tomllib.loads(path.read_text())
    vehicle = spec_for(RotorPy, VehicleSpec, "model").model_validate(data["vehicle"]).build()
    assert vehicle == RotorPy(airframe="hummingbird", speed=V, target_altitude=START[2])
    assert (data["curve"]["type"], data["curve"]["radius"]) == ("circle", R)
    assert (data["guidance"]["law"], data["guidance"]["k"]) == ("glass", K)
    assert data["guidance"]["direction"] == "ccw"
    assert data["initial"]["position"] == list(START)
    assert (data["run"]["t_final"], data["run"]["tube"]) == (60.0, TUBE)


# ----------------------------------------------------------------------------- flights
def _metrics(rec, steady_window: float) -> tuple[float, float]:
    """(first 0.5 m tube entry [s], steady mean |e| [m]) of a flown trajectory."""
    summary, _ = rec.evaluate(CURVE, tube=TUBE, steady_window=steady_window)
    assert summary["status"] == "ok"
    return summary["tube_entry_time_s"], summary["steady_state_error_m"]


def _fly(t_final: float, direction: int = 1, **vehicle):
    pytest.importorskip("rotorpy")
    from glass_guidance.sim.rotorpy_flight import fly_rotorpy

    return fly_rotorpy(_law(direction), RotorPy(**vehicle), START, t_final)


@pytest.fixture(scope="module")
def ccw_flight():
    """The cross-check: Hummingbird, drag off, CCW, 60 s from rest at (30, 0, 2) m."""
    return _fly(60.0)


@pytest.mark.slow  # shares the 60 s cross-check flight (about 10 s of RotorPy)
def test_cross_check_against_closed_form(ccw_flight) -> None:
    rec = ccw_flight
    assert (rec.status, rec.rotorpy_exit) == ("ok", "TIMEOUT")
    assert rec.t[-1] == pytest.approx(60.0, abs=1e-6)
    assert np.allclose(np.diff(rec.t), 0.01)
    t_in, steady = _metrics(rec, 20.0)
    # from rest the vehicle first has to accelerate: later than the closed form, by < 0.5 s
    assert T_CLOSED < t_in < T_CLOSED + 0.5
    assert steady < 5e-3
    s = rec.summary(20.0)
    assert s["flown_speed_m_s"] == pytest.approx(V, rel=0.01)
    assert s["altitude_error_m"] < 0.01


@pytest.mark.slow  # shares the 60 s cross-check flight (about 10 s of RotorPy)
def test_record_is_the_flown_state(ccw_flight) -> None:
    rec = ccw_flight
    n = rec.t.size
    assert rec.positions.shape == rec.velocities.shape == (n, 3)
    assert rec.rotor_speeds.shape == (n, 4) and rec.guidance_status.shape == (n,)
    # the guidance was fed the recorded state: its error is the curve's error there
    e = CURVE.error(rec.positions[:, 0], rec.positions[:, 1])
    assert np.allclose(rec.setpoints["error"], e, atol=1e-9)
    # the setpoint is speed V along the commanded course, feed-forward V·χ̇_d along its normal
    sp = rec.setpoints
    assert np.allclose(np.hypot(sp["vx"], sp["vy"]), V)
    assert np.allclose(np.arctan2(sp["vy"], sp["vx"]), sp["course"])
    assert np.allclose(sp["vx"] * sp["ax"] + sp["vy"] * sp["ay"], 0.0, atol=1e-9)
    assert np.allclose(np.hypot(sp["ax"], sp["ay"]), V * np.abs(sp["course_rate"]))
    # the vehicle turns to the commanded yaw: small yaw error on the orbit
    steady = rec.t > 40.0
    yaw_err = np.angle(np.exp(1j * (rec.yaw[steady] - sp["yaw"][steady])))
    assert np.max(np.abs(yaw_err)) < 0.05
    summary, ts = rec.evaluate(CURVE, tube=TUBE, steady_window=20.0)
    for col in ("t", "x", "y", "z", "e", "gamma", "chi", "turn_rate", "curvature", "chi_d",
                "yaw", "yaw_d", "tilt", "rotor_4"):
        assert col in ts.columns
    assert len(ts) == n and np.allclose(ts["e"], e, atol=1e-9)
    assert summary["initial_error_m"] == pytest.approx(START[0] - R)
    assert summary["rotorpy_exit"] == "TIMEOUT" and summary["wall_time_s"] > 0.0
    # on the orbit the flown turn rate is V / r
    assert np.allclose(ts["turn_rate"][steady], V / R, rtol=0.01)


@pytest.mark.slow  # shares the 60 s cross-check flight (about 10 s of RotorPy)
def test_cw_mirrors_ccw(ccw_flight) -> None:
    cw = _fly(20.0, direction=-1)
    ccw = ccw_flight
    n = cw.t.size
    assert np.allclose(cw.t, ccw.t[:n])
    # mirror image in y (the airframe is only nearly symmetric: Ixx != Iyy, rotor spin)
    assert np.max(np.abs(cw.positions[:, 1] + ccw.positions[:n, 1])) < 0.02
    assert np.max(np.abs(cw.positions[:, 0] - ccw.positions[:n, 0])) < 0.02
    assert _metrics(cw, 5.0)[0] == pytest.approx(_metrics(ccw, 20.0)[0], abs=0.01)


@pytest.mark.slow  # shares the 60 s cross-check flight (about 10 s of RotorPy)
def test_drag_slows_the_vehicle_and_delays_the_tube(ccw_flight) -> None:
    drag = _fly(20.0, drag=True)
    assert drag.status == "ok"
    speed = drag.summary(5.0)["flown_speed_m_s"]
    assert 0.8 * V < speed < 0.97 * V  # rotor drag against a velocity loop without integrator
    t_drag, _ = _metrics(drag, 5.0)
    t_free, _ = _metrics(ccw_flight, 20.0)
    # the error converges at the flown speed: the tube time grows roughly like V / V_flown
    assert t_drag - t_free == pytest.approx(t_free * (V / speed - 1.0), rel=0.3)


def test_wind_acts_through_drag() -> None:
    calm = _fly(15.0, drag=True)
    windy = _fly(15.0, drag=True, wind=(1.0, 0.0, 0.0))
    assert windy.status == "ok"
    gap = np.max(np.linalg.norm(windy.positions - calm.positions, axis=1))
    assert gap > 0.05


def test_crazyflie_enters_the_tube_near_the_closed_form() -> None:
    rec = _fly(20.0, airframe="crazyflie")
    assert rec.status == "ok"
    t_in, _ = _metrics(rec, 5.0)
    assert T_CLOSED < t_in < T_CLOSED + 0.5


def test_controller_returns_every_control_key() -> None:
    pytest.importorskip("rotorpy")
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.vehicles.hummingbird_params import quad_params

    from glass_guidance.online import Guidance
    from glass_guidance.sim.rotorpy_flight import GuidedSE3Controller

    g = Guidance(_law(), frame="enu", speed=V, min_speed=0.5, yaw="face-curve", altitude=2.0)
    g.reset()
    ctrl = GuidedSE3Controller(g, SE3Control(quad_params))
    state = {"x": np.array(START), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]),
             "w": np.zeros(3), "wind": np.zeros(3), "rotor_speeds": np.full(4, 470.0)}
    out = ctrl.update(0.0, state, {})
    assert {"cmd_motor_speeds", "cmd_motor_thrusts", "cmd_thrust", "cmd_moment", "cmd_q",
            "cmd_w", "cmd_v", "cmd_acc"} <= set(out)
    assert np.all(np.isfinite(out["cmd_motor_speeds"]))


def test_chained_flights_reproduce_one_flight() -> None:
    """Two 8 s flights, the second from the first's final_state with t0 = 8 s, reproduce one
    16 s flight: RotorPy integrates step by step, so the state carries over exactly (measured
    difference 0.0 in positions and velocities; times within 2e-13 s, RotorPy's running sum of
    steps), and the guidance memory reset at the second start does not matter while moving."""
    full = _fly(16.0)
    from glass_guidance.sim.rotorpy_flight import STATE_KEYS, fly_rotorpy

    first = _fly(8.0)
    assert set(first.final_state) == set(STATE_KEYS)
    assert np.array_equal(first.final_state["x"], first.positions[-1])
    second = fly_rotorpy(_law(), RotorPy(), None, 8.0, initial_state=first.final_state, t0=8.0)
    assert second.status == "ok"
    n = first.t.size
    assert second.t[0] == pytest.approx(8.0, abs=1e-9) and second.t.size == n
    assert np.allclose(second.t, full.t[n - 1:], atol=1e-9)  # the joint sample is repeated
    assert np.max(np.abs(second.positions - full.positions[n - 1:])) < 1e-9
    assert np.max(np.abs(second.velocities - full.velocities[n - 1:])) < 1e-9
    assert np.max(np.abs(second.rotor_speeds - full.rotor_speeds[n - 1:])) < 1e-6
    with pytest.raises(ValueError, match="^initial_state"):
        fly_rotorpy(_law(), RotorPy(), None, 8.0, initial_state={"x": [0.0, 0.0, 1.0]})
