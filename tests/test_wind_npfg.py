"""PX4 NPFG in a known wind: the no-wind reduction, the wind triangle, excess wind, bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from glass_guidance.geometry import Circle
from glass_guidance.io.scenario import parse_scenario
from glass_guidance.laws import Npfg
from glass_guidance.laws.npfg import (
    PERIOD_SAFETY_FACTOR,
    npfg_loiter_ne,
    npfg_loiter_wind_ne,
)
from glass_guidance.sim import simulate
from glass_guidance.vehicles import CourseLoop

V = 20.0
CIRCLE = Circle(radius=200.0)
START = [[514.78 * math.cos(math.radians(-29.05)), 514.78 * math.sin(math.radians(-29.05))]]


def test_in_calm_air_the_full_law_is_the_no_wind_law():
    rng = np.random.default_rng(0)
    for _ in range(500):
        an, ae = rng.uniform(-600, 600, 2)
        vn, ve = rng.normal(size=2) * 20.0
        d = float(rng.choice([1.0, -1.0]))
        calm, _, _ = npfg_loiter_ne(10.0, 0.7071, d, 200.0, an, ae, math.hypot(vn, ve), vn, ve)
        full = npfg_loiter_wind_ne(10.0, 0.7071, d, 200.0, an, ae, vn, ve, 0.0, 0.0, 0.0,
                                   math.inf)[0]
        assert math.isclose(calm, full, rel_tol=1e-12, abs_tol=1e-12)
    assert np.array_equal(Npfg(curve=CIRCLE).params()[3:], [0.0, 0.0, 0.0, math.inf])


def test_the_air_velocity_reference_solves_the_wind_triangle():
    """Feasible bearing: reference air speed V_a, reference + wind along the bearing (the
    ground velocity PX4 asks for); infeasible (|w| > V_a): the mitigation heading."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        an, ae = rng.uniform(-400, 400, 2)
        wn, we = rng.normal(size=2) * 5.0
        hd = rng.uniform(-math.pi, math.pi)
        vn, ve = V * math.cos(hd) + wn, V * math.sin(hd) + we
        _, va, rn, re, fb, ft = npfg_loiter_wind_ne(10.0, 0.7071, 1.0, 200.0, an, ae, vn, ve,
                                                    wn, we, 0.0, math.inf)
        assert math.isclose(va, V, rel_tol=1e-12)
        assert math.isclose(math.hypot(rn, re), V, rel_tol=1e-12)
        assert 0.0 <= fb <= 1.0 and 0.0 <= ft <= 1.0
        # the reference plus the wind flies the bearing b̂ (the calm law's at this ground speed)
        _, bn, be = npfg_loiter_ne(10.0, 0.7071, 1.0, 200.0, an, ae, math.hypot(vn, ve), vn,
                                   ve)
        gn, ge = rn + wn, re + we
        assert abs(gn * be - ge * bn) < 1e-9 * V and gn * bn + ge * be > 0.0
    # excess wind: 25 m/s toward North against a 20 m/s aircraft 100 m outside, north of the
    # centre (bearing: South, into the wind): finite, infeasible, heading straight into it
    a, va, rn, re, fb, ft = npfg_loiter_wind_ne(10.0, 0.7071, 1.0, 200.0, 300.0, 0.0,
                                                25.0 - V, 0.0, 25.0, 0.0, 0.0, math.inf)
    assert all(math.isfinite(v) for v in (a, rn, re)) and fb == 0.0
    assert math.isclose(rn, -V) and abs(re) < 1e-9


@pytest.mark.parametrize("w", [(5.0, 0.0), (0.0, 10.0), (-7.0, -7.0)])
def test_knowing_the_wind_removes_the_orbit_error(w):
    known = simulate(Npfg(curve=CIRCLE, wind=w), CourseLoop(speed=V, wind=w, feedforward=True),
                     START, t_final=200.0, tube=0.5, steady_window=40.0).metrics.iloc[0]
    blind = simulate(Npfg(curve=CIRCLE), CourseLoop(speed=V, wind=w, feedforward=True),
                     START, t_final=200.0, tube=0.5, steady_window=40.0).metrics.iloc[0]
    assert known["status"] == "ok" and known["steady_state_error_m"] < 1e-6
    assert blind["steady_state_error_m"] > 0.1


def test_period_lower_bound_and_acceleration_limit():
    args = (10.0, 0.7071, 1.0, 200.0, 300.0, 100.0, 0.0, 20.0, 0.0, 0.0)
    a0 = npfg_loiter_wind_ne(*args, 0.0, math.inf)[0]
    # τ_φ below the bound's reach changes nothing; above it the period grows (smaller gain)
    assert npfg_loiter_wind_ne(*args, 0.5, math.inf)[0] == a0
    tau = 10.0 * 0.7071 / (math.pi * PERIOD_SAFETY_FACTOR) * 2.0  # T_lb = 2 T
    a_slow = npfg_loiter_wind_ne(*args, tau, math.inf)[0]
    assert abs(a_slow) < abs(a0)
    assert abs(npfg_loiter_wind_ne(*args, 0.0, 0.5)[0]) == pytest.approx(min(abs(a0), 0.5))


def test_scenario_wind_reaches_npfg():
    law, veh = parse_scenario({
        "curve": {"type": "circle", "radius": 200.0}, "guidance": {"law": "npfg"},
        "vehicle": {"model": "course-loop"}, "initial": {"position": [450.0, -250.0]},
        "wind": {"velocity": [4.0, 3.0]}}).build()
    assert law.wind == veh.wind == (4.0, 3.0)
