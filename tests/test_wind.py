"""Wind-corrected GLASS in a known steady wind: wind triangle, guarantee, scenario [wind]."""

from __future__ import annotations

import math

import numpy as np
import pytest

from glass_guidance.geometry import Circle, Ellipse
from glass_guidance.io.scenario import ScenarioError, parse_scenario
from glass_guidance.laws import Glass
from glass_guidance.sim import simulate
from glass_guidance.vehicles import CourseLoop, Kinematic

V = 20.0
CIRCLE = Circle(radius=200.0)
START = np.array([[450.0, -250.0]])
TUBE = 0.05
DIRECTIONS = np.radians(np.arange(8) * 45.0)


def _wind(speed: float, angle: float) -> tuple[float, float]:
    return (speed * math.cos(angle), speed * math.sin(angle))


def test_heading_flies_the_ground_course_and_its_rate_is_consistent():
    """The heading ψ_d produces the no-wind law's ground course χ_d; ψ̇_d is its derivative."""
    w = (7.0, -9.0)
    law = Glass(curve=Ellipse(a=300.0, b=150.0), k=0.03, direction=-1, wind=w)
    calm = Glass(curve=Ellipse(a=300.0, b=150.0), k=0.03, direction=-1)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-600, 600, 50), rng.uniform(-600, 600, 50)
    cmd = law.command(x, y, None, V)          # ideal: along the command, at air speed V
    chi = calm.command(x, y, None, V).course
    gx = V * np.cos(cmd.course) + w[0]
    gy = V * np.sin(cmd.course) + w[1]
    np.testing.assert_allclose(np.cos(np.arctan2(gy, gx) - chi), 1.0, atol=1e-12)
    # along the ideal motion (ground velocity (gx, gy)) ψ_d changes at the returned rate
    h = 1e-4
    ahead = law.command(x + h * gx, y + h * gy, None, V).course
    behind = law.command(x - h * gx, y - h * gy, None, V).course
    fd = np.angle(np.exp(1j * (ahead - behind))) / (2 * h)
    np.testing.assert_allclose(cmd.course_rate, fd, rtol=1e-5, atol=1e-8)
    # along a measured ground velocity (course given) the same law takes ground course/speed
    meas = law.command(x, y, np.arctan2(gy, gx), np.hypot(gx, gy))
    np.testing.assert_allclose(meas.course, cmd.course, atol=1e-12)
    np.testing.assert_allclose(meas.course_rate, cmd.course_rate, rtol=1e-9, atol=1e-12)


def test_no_wind_and_uncorrected_law_are_the_calm_law():
    calm = Glass(curve=CIRCLE, k=0.02)
    off = Glass(curve=CIRCLE, k=0.02, wind=(5.0, 3.0), wind_correction=False)
    assert np.array_equal(off.params(), calm.params())
    assert np.array_equal(calm.params()[3:], [0.0, 0.0])
    on = Glass(curve=CIRCLE, k=0.02, wind=(5.0, 3.0))
    assert np.array_equal(on.params()[3:], [5.0, 3.0])
    assert math.isfinite(float(calm.closed_form_tube_time(V, 300.0, 500.0, TUBE)))
    assert math.isnan(float(on.closed_form_tube_time(V, 300.0, 500.0, TUBE)))


@pytest.mark.parametrize("frac", [0.3, 0.6])
def test_tube_entry_time_lies_between_the_closed_forms(frac):
    """ė = −V_g tanh(k e), V − |w| ≤ V_g ≤ V + |w|: T between Theorem 3 at V ± |w|; the course
    loop with feed-forward holds the orbit to < 1e-3 m, the uncorrected law does not."""
    winds = [_wind(frac * V, a) for a in DIRECTIONS]
    e0 = CIRCLE.error(*START[0])
    times, steady, steady_off = [], [], []
    for w in winds:
        law = Glass(curve=CIRCLE, k=0.02, wind=w)
        lo, hi = law.closed_form_tube_time_bounds(V, e0, TUBE)
        kin = simulate(law, Kinematic(speed=V, wind=w), START, t_final=120.0, tube=TUBE,
                       dt=0.01).metrics.iloc[0]
        assert kin["status"] == "ok"
        assert lo < kin["tube_entry_time_s"] < hi
        loop = CourseLoop(speed=V, wind=w, feedforward=True)
        on = simulate(law, loop, START, t_final=200.0, tube=TUBE).metrics.iloc[0]
        off = simulate(Glass(curve=CIRCLE, k=0.02, wind=w, wind_correction=False), loop, START,
                       t_final=200.0, tube=TUBE).metrics.iloc[0]
        assert lo < on["tube_entry_time_s"] < hi
        times.append(kin["tube_entry_time_s"])
        steady.append(on["steady_state_error_m"])
        steady_off.append(off["steady_state_error_m"])
    assert max(steady) < 1e-3
    assert min(steady_off) > 100.0 * max(steady)
    # the wind direction matters: the times spread inside the bounds
    assert max(times) - min(times) > 1.0


def test_cw_mirrors_ccw_in_a_mirrored_wind():
    w = (6.0, 4.0)
    ccw = Glass(curve=CIRCLE, k=0.02, direction=1, wind=w)
    cw = Glass(curve=CIRCLE, k=0.02, direction=-1, wind=(w[0], -w[1]))
    x, y = np.array([450.0, 30.0, -250.0]), np.array([-250.0, 60.0, 310.0])
    a = ccw.command(x, y, None, V)
    b = cw.command(x, -y, None, V)
    np.testing.assert_allclose(b.course, -a.course, atol=1e-12)
    np.testing.assert_allclose(b.course_rate, -a.course_rate, atol=1e-12)


def test_wind_at_or_above_air_speed_is_a_status_or_an_error():
    law = Glass(curve=CIRCLE, k=0.02, wind=(V, 0.0))
    res = simulate(law, Kinematic(speed=V, wind=(V, 0.0)), START, t_final=10.0, tube=TUBE)
    assert res.metrics["status"].iloc[0] == "infeasible"
    assert np.isnan(law.command(450.0, -250.0, None, V).course)
    with pytest.raises(ValueError, match="air speed"):
        law.closed_form_tube_time_bounds(V, 300.0, TUBE)


# ----------------------------------------------------------------------------- scenarios
BASE = {"curve": {"type": "circle", "radius": 200.0}, "guidance": {"law": "glass", "k": 0.02},
        "vehicle": {"model": "course-loop", "feedforward": True},
        "initial": {"position": [450.0, -250.0]}, "run": {"t_final": 120.0, "tube": 0.05}}


def test_scenario_wind_sets_vehicle_and_law():
    scn = parse_scenario({**BASE, "wind": {"velocity": [5.0, -3.0]}})
    law, veh = scn.build()
    assert law.wind == (5.0, -3.0) and veh.wind == (5.0, -3.0)
    assert law.wind_correction
    assert scn.to_dict()["wind"] == {"velocity": [5.0, -3.0]}
    assert parse_scenario(scn.to_dict()).build() == (law, veh)  # resolved file round-trips
    off = parse_scenario({**BASE, "guidance": {"law": "glass", "wind_correction": False},
                          "wind": {"velocity": [5.0, -3.0]}}).build()[0]
    assert off.wind == (5.0, -3.0) and np.array_equal(off.params()[3:], [0.0, 0.0])
    # [vehicle] wind stays a drift the law does not know; with [wind] they add up
    law, veh = parse_scenario({**BASE, "vehicle": {**BASE["vehicle"], "wind": [1.0, 1.0]},
                               "wind": {"velocity": [5.0, -3.0]}}).build()
    assert veh.wind == (6.0, -2.0) and law.wind == (5.0, -3.0)
    law, veh = parse_scenario({**BASE, "vehicle": {**BASE["vehicle"], "wind": [1.0, 1.0]}}
                              ).build()
    assert veh.wind == (1.0, 1.0) and law.wind == (0.0, 0.0)
    # baselines do not know the wind; the vehicle drifts anyway
    law, veh = parse_scenario({**BASE, "guidance": {"law": "l1"},
                               "wind": {"velocity": [5.0, -3.0]}}).build()
    assert veh.wind == (5.0, -3.0)


@pytest.mark.parametrize("extra, match", [
    ({"wind": {"velocity": [25.0, 0.0]}}, "wind.velocity: .*below the vehicle's air speed"),
    ({"wind": {"velocity": [1.0]}}, "wind.velocity"),
    ({"wind": {"speed": 3.0}}, "wind.speed: unknown field"),
    ({"curve": {"type": "circle", "radius": 200.0, "velocity": [0.0, 21.0]}},
     "curve.velocity: .*below the vehicle's air speed"),
    ({"vehicle": {"model": "rotorpy", "drag": True},
      "initial": {"position": [30.0, 0.0, 2.0]},
      "curve": {"type": "circle", "radius": 200.0, "velocity": [1.0, 0.0]}},
     "curve.velocity: .*another simulator"),
])
def test_scenario_wind_errors(extra, match):
    with pytest.raises(ScenarioError, match=match):
        parse_scenario({**BASE, **extra})


def test_a_batch_flies_the_same_corrected_law_as_one_run():
    """Every simulator path (one recorded run, an unrecorded batch) flies the wind-corrected
    law: a batch's metrics equal the single runs'."""
    w = (6.0, -4.0)
    law = Glass(curve=CIRCLE, k=0.02, wind=w)
    veh = CourseLoop(speed=V, wind=w, feedforward=True)
    starts = np.array([[450.0, -250.0], [60.0, 30.0], [-300.0, 120.0]])
    batch = simulate(law, veh, starts, t_final=80.0, tube=TUBE, record=False).metrics
    for j in range(len(starts)):
        one = simulate(law, veh, starts[j:j + 1], t_final=80.0, tube=TUBE, record=True
                       ).metrics.iloc[0]
        assert batch["steady_state_error_m"][j] < 1e-3
        assert math.isclose(batch["tube_entry_time_s"][j], one["tube_entry_time_s"],
                            rel_tol=1e-9)
