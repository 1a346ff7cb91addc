"""The stateful guidance object: setpoints, statuses, yaw, frames, the L1 latch, and the same
tube-entry time as the batch simulator when it closes the loop in plain Python."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from glass_guidance.core import frames
from glass_guidance.core.angles import wrap_angle
from glass_guidance.geometry.curves import Circle, Ellipse, Lame
from glass_guidance.laws.arcsine import Arcsine
from glass_guidance.laws.glass import Glass
from glass_guidance.laws.l1_loiter import (
    L1Loiter,
    l1_loiter_kernel,
    l1_loiter_latched_kernel,
    l1_prevent_indecision,
)
from glass_guidance.online import STATUSES, YAW_BEHAVIOURS, Guidance, Setpoint
from glass_guidance.sim.events import hermite_root
from glass_guidance.sim.simulate import initial_states, simulate
from glass_guidance.vehicles.base import U_CHI_D, U_LEN, U_RATE, U_RATE_NATIVE
from glass_guidance.vehicles.planar import CourseLoop, Kinematic

V = 20.0
RNG = np.random.default_rng(10)
ELLIPSE = Ellipse(a=250.0, b=150.0)
CIRCLE = Circle(radius=200.0)
LAME = Lame(a=220.0, b=160.0, n=4.0)
COMMAND_FIELDS = ("course", "course_rate", "yaw", "yaw_rate")
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _ang(a: float, b: float) -> float:
    """Signed difference of two angles [rad], wrapped."""
    return float(wrap_angle(a - b))


def _command_finite(sp: Setpoint) -> bool:
    vals = [getattr(sp, f) for f in COMMAND_FIELDS] + [*sp.velocity, *sp.acceleration]
    return all(math.isfinite(v) for v in vals)


def _random_states(n: int, scale: float = 450.0):
    for _ in range(n):
        x, y = RNG.uniform(-scale, scale, 2)
        chi = RNG.uniform(-math.pi, math.pi)
        spd = RNG.uniform(5.0, 30.0)
        yield float(x), float(y), float(chi), float(spd)


# ----------------------------------------------------------------------------- the setpoint
@pytest.mark.parametrize("curve", [CIRCLE, ELLIPSE, LAME], ids=["circle", "ellipse", "lame"])
def test_setpoint_is_the_law_command_with_its_feedforward(curve):
    law = Glass(curve, k=0.03)
    g = Guidance(law, speed=V)
    for x, y, chi, spd in _random_states(20):
        sp = g.update(1.5, (x, y), (spd * math.cos(chi), spd * math.sin(chi)))
        ref = law.command(x, y, chi, spd)
        assert sp.status == "ok" and isinstance(sp, Setpoint)
        assert _ang(sp.course, float(ref.course)) == pytest.approx(0.0, abs=1e-12)
        assert sp.course_rate == pytest.approx(float(ref.course_rate), rel=1e-9, abs=1e-15)
        assert sp.speed_used == pytest.approx(spd, rel=1e-14)
        # velocity: nominal speed along the course; feed-forward V·χ̇_d along the left normal
        vx, vy, vz = sp.velocity
        assert (vx, vy, vz) == pytest.approx((V * math.cos(sp.course), V * math.sin(sp.course),
                                              0.0), abs=1e-12)
        ax, ay, az = sp.acceleration
        assert ax * vx + ay * vy == pytest.approx(0.0, abs=1e-9)
        assert vx * ay - vy * ax == pytest.approx(V * V * sp.course_rate, rel=1e-9, abs=1e-12)
        assert sp.error == pytest.approx(float(curve.error(x, y)), abs=1e-9)
        assert sp.range == pytest.approx(math.hypot(x, y), rel=1e-14)
        assert _ang(sp.gamma, math.atan2(y, x)) == pytest.approx(0.0, abs=1e-14)
        assert sp.t == 1.5 and math.isnan(sp.altitude) and sp.yaw_controlled
        assert all(type(v) is float for v in (sp.course, sp.yaw, sp.error, *sp.velocity))


def test_acceleration_is_the_rate_of_the_velocity_setpoint():
    # along the measured motion, d/dt of the velocity setpoint equals the feed-forward
    g = Guidance(Glass(ELLIPSE, k=0.03), speed=V)
    h = 1e-4
    for x, y, chi, spd in _random_states(10):
        vel = (spd * math.cos(chi), spd * math.sin(chi))
        sp = g.update(0.0, (x, y), vel)
        fwd = g.update(0.0, (x + h * vel[0], y + h * vel[1]), vel)
        bwd = g.update(0.0, (x - h * vel[0], y - h * vel[1]), vel)
        fd = [(a - b) / (2 * h) for a, b in zip(fwd.velocity, bwd.velocity, strict=True)]
        assert fd == pytest.approx(list(sp.acceleration), rel=1e-4, abs=1e-7)


def test_speed_threshold_from_hover():
    law = Glass(ELLIPSE, k=0.03)
    g = Guidance(law, speed=V, min_speed=0.5)
    x, y = 420.0, -130.0
    # hover (and just below the threshold): the law at the nominal speed, along its command
    ideal = law.command(x, y, None, V)
    for v in ((0.0, 0.0), (0.3, -0.35)):
        sp = g.update(0.0, (x, y, 5.0), (*v, 0.0))
        assert sp.status == "ok" and sp.speed_used == V
        assert _ang(sp.course, float(ideal.course)) == pytest.approx(0.0, abs=1e-12)
        assert sp.course_rate == pytest.approx(float(ideal.course_rate), rel=1e-12)
        assert math.hypot(*sp.velocity[:2]) == pytest.approx(V)
    # above it: the measured speed and course
    chi, spd = 2.0, 3.0
    sp = g.update(0.0, (x, y), (spd * math.cos(chi), spd * math.sin(chi)))
    ref = law.command(x, y, chi, spd)
    assert sp.speed_used == pytest.approx(spd)
    assert sp.course_rate == pytest.approx(float(ref.course_rate), rel=1e-9)
    assert sp.course_rate != pytest.approx(float(ideal.course_rate), rel=1e-3)
    assert math.hypot(*sp.velocity[:2]) == pytest.approx(V)  # the setpoint keeps V


def test_rate_native_law_setpoint():
    law = L1Loiter(Circle(radius=100.0))
    g = Guidance(law, speed=V, stateful=False)
    for x, y, chi, spd in _random_states(10, 300.0):
        sp = g.update(0.0, (x, y), (spd * math.cos(chi), spd * math.sin(chi)))
        ref = law.command(x, y, chi, spd)
        assert _ang(sp.course, chi) == pytest.approx(0.0, abs=1e-12)  # the current course
        assert sp.course_rate == pytest.approx(float(ref.course_rate), rel=1e-12)
        vx, vy, _ = sp.velocity
        ax, ay, _ = sp.acceleration
        assert vx * ay - vy * ax == pytest.approx(V * V * sp.course_rate, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("curve", [CIRCLE, ELLIPSE, LAME], ids=["circle", "ellipse", "lame"])
def test_cw_mirrors_ccw(curve):
    # the curves are symmetric about the x axis: mirror the state and the direction
    ccw = Guidance(Glass(curve, k=0.03, direction=1), speed=V, yaw="face-curve")
    cw = Guidance(Glass(curve, k=0.03, direction=-1), speed=V, yaw="face-curve")
    for x, y, chi, spd in _random_states(15):
        a = ccw.update(0.0, (x, y), (spd * math.cos(chi), spd * math.sin(chi)))
        b = cw.update(0.0, (x, -y), (spd * math.cos(chi), -spd * math.sin(chi)))
        assert _ang(b.course, -a.course) == pytest.approx(0.0, abs=1e-10)
        assert b.course_rate == pytest.approx(-a.course_rate, rel=1e-9, abs=1e-12)
        assert _ang(b.yaw, -a.yaw) == pytest.approx(0.0, abs=1e-10)
        assert b.yaw_rate == pytest.approx(-a.yaw_rate, rel=1e-9, abs=1e-12)
        assert b.velocity == pytest.approx((a.velocity[0], -a.velocity[1], 0.0), abs=1e-9)
        assert b.acceleration == pytest.approx((a.acceleration[0], -a.acceleration[1], 0.0),
                                               abs=1e-9)
        assert b.error == pytest.approx(a.error, abs=1e-9)
        assert _ang(b.gamma, -a.gamma) == pytest.approx(0.0, abs=1e-12)


# ----------------------------------------------------------------------------- frames
@pytest.mark.parametrize("yaw", YAW_BEHAVIOURS)
@pytest.mark.parametrize("law", [Glass(Ellipse(a=250.0, b=150.0, center=(30.0, -40.0),
                                               rotation=0.4), k=0.03, direction=-1),
                                 L1Loiter(Circle(radius=120.0, center=(10.0, 20.0)))],
                         ids=["glass-ellipse", "l1"])
def test_ned_update_is_the_converted_enu_update(law, yaw):
    enu = Guidance(law, frame="enu", speed=V, yaw=yaw, altitude=12.0)
    ned = Guidance(law, frame="ned", speed=V, yaw=yaw, altitude=12.0)
    for x, y, chi, spd in _random_states(12):
        z, vz = RNG.uniform(0.0, 20.0), RNG.uniform(-1.0, 1.0)
        vel = (spd * math.cos(chi), spd * math.sin(chi), vz)
        a = enu.update(0.5, (x, y, z), vel)
        b = ned.update(0.5, frames.ned_from_enu(x, y, z), frames.ned_from_enu(*vel))
        assert a.status == b.status == "ok"
        for name in ("course", "yaw", "gamma"):
            back = float(frames.course_enu_from_ne(getattr(b, name)))
            assert _ang(back, getattr(a, name)) == pytest.approx(0.0, abs=1e-12), name
        for name in ("course_rate", "yaw_rate"):
            assert float(frames.rate_enu_from_ne(getattr(b, name))) == pytest.approx(
                getattr(a, name), rel=1e-12, abs=1e-15), name
        assert frames.enu_from_ned(*b.velocity) == pytest.approx(a.velocity, abs=1e-12)
        assert frames.enu_from_ned(*b.acceleration) == pytest.approx(a.acceleration, abs=1e-12)
        assert a.velocity[2] == pytest.approx(min(max(12.0 - z, -2.0), 2.0))  # k_z = 1
        for name in ("error", "range", "speed_used", "altitude"):
            assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-13), name


def test_frame_conversions_3d_round_trip():
    v = tuple(RNG.normal(size=3))
    n, e, d = frames.ned_from_enu(*v)
    assert (n, e, d) == (v[1], v[0], -v[2])
    assert frames.enu_from_ned(n, e, d) == v


# ----------------------------------------------------------------------------- statuses
def test_status_at_centre_is_finite_and_keeps_moving():
    curve = Ellipse(a=250.0, b=150.0, center=(30.0, -40.0))
    g = Guidance(Glass(curve, k=0.03), speed=V, yaw="face-curve")
    first = g.update(0.0, (200.0, 100.0), (10.0, 5.0))
    sp = g.update(0.1, (30.0, -40.0), (10.0, 5.0))
    assert sp.status == "at-centre" and not sp.ok
    assert _command_finite(sp)
    assert _ang(sp.course, math.atan2(5.0, 10.0)) == pytest.approx(0.0, abs=1e-12)
    assert math.hypot(*sp.velocity[:2]) == pytest.approx(V)  # leaves the centre at speed V
    assert sp.course_rate == 0.0 and sp.yaw_rate == 0.0 and sp.yaw == first.yaw
    assert sp.range == 0.0
    # hovering at the centre: the last course setpoint
    sp = g.update(0.2, (30.0, -40.0), (0.0, 0.0))
    assert sp.status == "at-centre" and _command_finite(sp)
    assert _ang(sp.course, math.atan2(5.0, 10.0)) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("t, pos, vel", [
    (0.0, (math.nan, 1.0), (1.0, 0.0)),
    (0.0, (100.0, 1.0, math.inf), (1.0, 0.0, 0.0)),
    (0.0, (100.0, 1.0), (1.0, -math.inf)),
    (math.nan, (100.0, 1.0), (1.0, 0.0)),
])
def test_status_invalid_input(t, pos, vel):
    g = Guidance(Glass(ELLIPSE, k=0.03), speed=V, yaw="face-centre", altitude=5.0)
    good = g.update(0.0, (300.0, 50.0), (0.0, 20.0))
    sp = g.update(t, pos, vel)
    assert sp.status == "invalid-input" and sp.status_code == STATUSES.index("invalid-input")
    assert _command_finite(sp)
    assert sp.velocity == (0.0, 0.0, 0.0) and sp.acceleration == (0.0, 0.0, 0.0)
    assert sp.course == good.course and sp.yaw == good.yaw
    assert all(math.isnan(v) for v in (sp.error, sp.gamma, sp.range, sp.speed_used))
    assert g.update(0.1, (300.0, 50.0), (0.0, 20.0)) == good._replace(t=0.1)  # recovers


def test_status_infeasible_arcsine_inside_its_bound():
    law = Arcsine(Circle(radius=200.0), k=-1.4)
    g = Guidance(law, speed=V)
    assert not math.isfinite(float(law.command(30.0, 0.0, 0.0, V).course))
    ok = g.update(0.0, (400.0, 0.0), (0.0, 20.0))
    sp = g.update(0.0, (30.0, 0.0), (0.0, 20.0))
    assert ok.status == "ok" and sp.status == "infeasible"
    assert _command_finite(sp) and sp.course_rate == 0.0
    assert _ang(sp.course, math.pi / 2) == pytest.approx(0.0, abs=1e-12)
    assert math.isfinite(sp.error) and sp.error == pytest.approx(-170.0)


def test_never_ok_with_nan_over_random_states():
    g = Guidance(Glass(LAME, k=0.05), speed=V, yaw="face-curve", altitude=5.0)
    for x, y, chi, spd in _random_states(200, 600.0):
        sp = g.update(0.0, (x, y, 3.0), (spd * math.cos(chi), spd * math.sin(chi), 0.0))
        assert sp.status == "ok"
        assert all(math.isfinite(v) for v in sp if isinstance(v, float))


# ----------------------------------------------------------------------------- yaw
def test_face_curve_on_a_circle_is_face_centre():
    law = Glass(Circle(radius=150.0, center=(20.0, 10.0)), k=0.03)
    fc = Guidance(law, speed=V, yaw="face-curve")
    ce = Guidance(law, speed=V, yaw="face-centre")
    for x, y, chi, spd in _random_states(10):
        vel = (spd * math.cos(chi), spd * math.sin(chi))
        a, b = fc.update(0.0, (x, y), vel), ce.update(0.0, (x, y), vel)
        assert _ang(a.yaw, b.yaw) == pytest.approx(0.0, abs=1e-12)
        assert a.yaw_rate == pytest.approx(b.yaw_rate, rel=1e-12, abs=1e-15)
        assert _ang(b.yaw, math.atan2(10.0 - y, 20.0 - x)) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("curve", [Ellipse(a=250.0, b=120.0, center=(30.0, -40.0), rotation=0.3),
                                   Lame(a=220.0, b=160.0, n=4.0)], ids=["ellipse", "lame"])
def test_face_curve_looks_along_the_inward_normal(curve):
    g = Guidance(Glass(curve, k=0.03), speed=V, yaw="face-curve")
    gc = Guidance(Glass(curve, k=0.03), speed=V, yaw="face-centre")
    cx, cy = curve.center
    h = 1e-4
    differs = 0.0
    for x, y, chi, spd in _random_states(12):
        vel = (spd * math.cos(chi), spd * math.sin(chi))
        sp = g.update(0.0, (x, y), vel)
        gam = math.atan2(y - cy, x - cx)
        # tangent of the curve point at the LOS angle, by central differences
        def point(q):
            r = float(curve.r(q))
            return np.array([cx + r * math.cos(q), cy + r * math.sin(q)])
        tangent = (point(gam + 1e-6) - point(gam - 1e-6)) / 2e-6
        look = np.array([math.cos(sp.yaw), math.sin(sp.yaw)])
        assert look @ tangent == pytest.approx(0.0, abs=1e-6 * np.linalg.norm(tangent))
        assert look @ (point(gam) - (cx, cy)) < 0.0  # inward
        # yaw rate: the derivative of the yaw along the measured motion
        fwd = g.update(0.0, (x + h * vel[0], y + h * vel[1]), vel)
        bwd = g.update(0.0, (x - h * vel[0], y - h * vel[1]), vel)
        assert _ang(fwd.yaw, bwd.yaw) / (2 * h) == pytest.approx(sp.yaw_rate, rel=1e-5,
                                                                  abs=1e-9)
        differs = max(differs, abs(_ang(sp.yaw, gc.update(0.0, (x, y), vel).yaw)))
    assert differs > 0.05  # not the centre direction


def test_face_centre_yaw_rate_is_the_los_rate():
    g = Guidance(Glass(ELLIPSE, k=0.03), speed=V, yaw="face-centre")
    h = 1e-3
    for x, y, chi, spd in _random_states(8):
        vel = (spd * math.cos(chi), spd * math.sin(chi))
        sp = g.update(0.0, (x, y), vel)
        fwd = g.update(0.0, (x + h * vel[0], y + h * vel[1]), vel)
        bwd = g.update(0.0, (x - h * vel[0], y - h * vel[1]), vel)
        assert _ang(fwd.yaw, bwd.yaw) / (2 * h) == pytest.approx(sp.yaw_rate, rel=1e-5)


def test_yaw_hold_tangent_uncontrolled():
    law = Glass(ELLIPSE, k=0.03)
    hold = Guidance(law, speed=V, yaw="hold")
    first = hold.update(0.0, (300.0, 0.0), (0.0, 15.0))
    assert _ang(first.yaw, math.pi / 2) == pytest.approx(0.0, abs=1e-12)  # measured course
    later = hold.update(1.0, (-200.0, 300.0), (-15.0, 0.0))
    assert later.yaw == first.yaw and later.yaw_rate == 0.0
    hold.reset()
    assert _ang(hold.update(2.0, (-200.0, 300.0), (-15.0, 0.0)).yaw, math.pi) == \
        pytest.approx(0.0, abs=1e-12)
    hold.reset()  # from hover: the course setpoint
    sp = hold.update(0.0, (300.0, 0.0), (0.0, 0.0))
    assert sp.yaw == sp.course
    hold.reset(yaw=0.7)
    assert hold.update(0.0, (300.0, 0.0), (0.0, 15.0)).yaw == pytest.approx(0.7)

    tan = Guidance(law, speed=V, yaw="tangent")
    unc = Guidance(law, speed=V, yaw="uncontrolled")
    for x, y, chi, spd in _random_states(5):
        vel = (spd * math.cos(chi), spd * math.sin(chi))
        a = tan.update(0.0, (x, y), vel)
        assert a.yaw == a.course and a.yaw_rate == a.course_rate and a.yaw_controlled
        b = unc.update(0.0, (x, y), vel)
        assert not b.yaw_controlled and b.yaw_rate == 0.0
        assert _ang(b.yaw, chi) == pytest.approx(0.0, abs=1e-12)


def test_altitude_hold():
    g = Guidance(Glass(CIRCLE, k=0.03), speed=V, altitude=10.0, k_z=0.5, vz_max=1.5)
    assert g.update(0.0, (300.0, 0.0, 8.0), (0.0, 20.0, 0.0)).velocity[2] == pytest.approx(1.0)
    assert g.update(0.0, (300.0, 0.0, 30.0), (0.0, 20.0, 0.0)).velocity[2] == -1.5
    sp = g.update(0.0, (300.0, 0.0), (0.0, 20.0))  # no measured z: no vertical command
    assert sp.velocity[2] == 0.0 and sp.altitude == 10.0
    ned = Guidance(Glass(CIRCLE, k=0.03), frame="ned", speed=V, altitude=10.0, k_z=0.5)
    sp = ned.update(0.0, (0.0, 300.0, -8.0), (20.0, 0.0, 0.0))
    assert sp.velocity[2] == pytest.approx(-1.0) and sp.altitude == 10.0  # climb = −down
    free = Guidance(Glass(CIRCLE, k=0.03), speed=V)
    sp = free.update(0.0, (300.0, 0.0, 8.0), (0.0, 20.0, 0.0))
    assert sp.velocity[2] == 0.0 and math.isnan(sp.altitude) and sp.status == "ok"


def test_from_scenario_and_bad_options():
    g = Guidance.from_scenario(EXAMPLES / "ellipse_cw_course_loop.toml", frame="ned",
                               yaw="tangent")
    assert g.law.name == "glass" and g.law.direction == -1 and g.speed == 20.0
    assert g.altitude is None and g.frame == "ned"
    os4 = Guidance.from_scenario(EXAMPLES / "os4_improved.toml")
    assert os4.altitude == pytest.approx(10.0) and os4.speed == pytest.approx(2.0)
    law = Glass(CIRCLE, k=0.03)
    for kwargs, field in [({}, "speed"), ({"speed": -1.0}, "speed"),
                          ({"speed": V, "frame": "nwu"}, "frame"),
                          ({"speed": V, "yaw": "spin"}, "yaw"),
                          ({"speed": V, "min_speed": math.nan}, "min_speed"),
                          ({"speed": V, "altitude": math.inf}, "altitude")]:
        with pytest.raises(ValueError, match=field):
            Guidance(law, **kwargs)


# ----------------------------------------------------------------------------- L1 latch
def test_latched_l1_kernel_without_state_is_the_stateless_kernel():
    law = L1Loiter(Circle(radius=100.0, center=(5.0, -3.0)))
    lp, cp = law.params(), law.curve.params()
    for x, y, chi, spd in _random_states(200, 300.0):
        for ideal in (False, True):
            a = l1_loiter_kernel(lp, cp, x, y, chi, spd, ideal)
            b = l1_loiter_latched_kernel(lp, cp, x, y, chi, spd, ideal, 0.0)
            assert b[:2] == a  # bit for bit


def test_prevent_indecision_conditions():
    big = 0.95 * math.pi
    assert l1_prevent_indecision(big, -big, math.pi) == -big  # flip while pointing away
    assert l1_prevent_indecision(big, big, math.pi) == big  # no flip
    assert l1_prevent_indecision(big, -big, 0.5 * math.pi) == big  # not pointing away
    assert l1_prevent_indecision(0.8 * math.pi, -big, math.pi) == 0.8 * math.pi  # |ν| small
    assert l1_prevent_indecision(big, 0.0, math.pi) == big  # after a reset


def _l1_pointing_out(stateful: bool, seed: int, dt: float = 0.02) -> list[float]:
    # ArduPilot L1 on r = 100 m, start (300, 0) pointing straight out (course = γ = 0); the
    # measured course has 0.03 rad of white noise; ideal rate kinematics χ̇ = ω_cmd at 50 Hz.
    # Returns ω_cmd over the turn-around (until the course is within 90° of the centre).
    g = Guidance(L1Loiter(Circle(radius=100.0)), speed=V, stateful=stateful)
    noise = np.random.default_rng(seed).normal(0.0, 0.03, 2000)
    x, y, chi = 300.0, 0.0, 0.0
    rates = []
    for k in range(2000):
        if abs(_ang(chi, math.atan2(-y, -x))) <= math.pi / 2:
            break
        m = chi + noise[k]
        sp = g.update(k * dt, (x, y), (V * math.cos(m), V * math.sin(m)))
        assert sp.status == "ok"
        rates.append(sp.course_rate)
        x += V * math.cos(chi) * dt
        y += V * math.sin(chi) * dt
        chi += sp.course_rate * dt
    return rates


def test_l1_latch_keeps_the_turn_direction_pointing_out():
    flips_free, flips_latched = [], []
    for seed in range(5):
        for stateful, out in ((False, flips_free), (True, flips_latched)):
            signs = np.sign(_l1_pointing_out(stateful, seed))
            assert len(signs) > 50 and np.all(signs != 0)
            out.append(int(np.count_nonzero(signs[1:] != signs[:-1])))
    assert sum(f > 0 for f in flips_free) >= 3  # the memoryless law dithers
    assert flips_latched == [0] * 5  # the latch holds the first decision


def test_reset_clears_the_latch():
    g = Guidance(L1Loiter(Circle(radius=100.0)), speed=V)
    assert g.stateful and g.law_state == 0.0
    g.update(0.0, (300.0, 0.0), (V, 1e-3))
    assert abs(g.law_state) > 0.9 * math.pi
    g.reset()
    assert g.law_state == 0.0


# ----------------------------------------------------------------------------- vs simulate
def _python_loop_tube_entry(law, vehicle, start, course, tube, t_final):
    """RK4 in plain Python with Guidance.update at every stage (as the batch integrator
    evaluates the law), the vehicle's compiled rhs; first tube entry by Hermite location."""
    g = Guidance(law, speed=vehicle.speed, min_speed=0.5)
    vp = vehicle.params()
    rhs = type(vehicle).rhs_kernel
    s = initial_states(law, vehicle, np.asarray([start]), [course])[0].copy()
    dt = vehicle.default_dt()
    n = int(math.ceil(t_final / dt - 1e-9))
    dt = t_final / n
    u = np.zeros(U_LEN)
    u[U_RATE_NATIVE] = 1.0 if law.rate_native else 0.0
    aux = np.zeros(1)
    r1 = law.curve.dr

    def deriv(t, state):
        chi = state[2]
        sp = g.update(t, (state[0], state[1]), (vehicle.speed * math.cos(chi),
                                                 vehicle.speed * math.sin(chi)))
        assert sp.status == "ok"
        u[U_CHI_D] = sp.course
        u[U_RATE] = sp.course_rate
        k = np.empty_like(state)
        rhs(vp, t, state, u, k, aux)
        return k, sp

    def e_edot(state, k, sp):
        px, py = state[0] - law.curve.center[0], state[1] - law.curve.center[1]
        ddot = (px * k[0] + py * k[1]) / sp.range
        gdot = (px * k[1] - py * k[0]) / sp.range ** 2
        return sp.error, ddot - float(r1(sp.gamma)) * gdot

    k1, sp = deriv(0.0, s)
    e0, de0 = e_edot(s, k1, sp)
    if abs(e0) <= tube:
        return 0.0
    for i in range(n):
        t = i * dt
        k2, _ = deriv(t + 0.5 * dt, s + 0.5 * dt * k1)
        k3, _ = deriv(t + 0.5 * dt, s + 0.5 * dt * k2)
        k4, _ = deriv(t + dt, s + dt * k3)
        s = s + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        k1, sp = deriv(t + dt, s)
        e1, de1 = e_edot(s, k1, sp)
        if abs(e1) <= tube or e0 * e1 < 0.0:
            target = tube if e0 > 0.0 else -tube
            return t + dt * hermite_root(e0, de0, e1, de1, dt, target, 0.0, 1.0)
        e0, de0 = e1, de1
    return math.nan


@pytest.mark.parametrize("direction", [1, -1], ids=["ccw", "cw"])
@pytest.mark.parametrize("curve, start", [
    (Circle(radius=200.0), (450.0, -250.0)),
    (Ellipse(a=250.0, b=150.0, center=(20.0, -10.0), rotation=0.3), (-420.0, 260.0)),
    (Lame(a=220.0, b=160.0, n=4.0), (60.0, 40.0)),
], ids=["circle", "ellipse", "lame"])
@pytest.mark.parametrize("vehicle", [Kinematic(speed=V),
                                     CourseLoop(speed=V, k_chi=5.0, omega_max=0.6,
                                                feedforward=True)],
                         ids=["kinematic", "course-loop"])
def test_python_loop_matches_simulate_tube_entry(curve, start, direction, vehicle):
    # the course loop starts 1 rad off the command, so its lag shapes the approach
    law = Glass(curve, k=0.03, direction=direction)
    tube, t_final = 0.5, 60.0
    course = float(law.initial_course(*start, V)) + 1.0
    ref = simulate(law, vehicle, start, [course], t_final=t_final, tube=tube,
                   record=False).metrics
    t_ref = float(ref["tube_entry_time_s"][0])
    assert ref["status"][0] == "ok" and 1.0 < t_ref < t_final
    t_py = _python_loop_tube_entry(law, vehicle, start, course, tube, t_final)
    assert t_py == pytest.approx(t_ref, abs=1e-3)
