"""The OS4 flies the law it is given: GLASS's own convergence on the small-quad case.

Circle r = 10 m about the origin, V = 3 m/s, k_G = 0.2 1/m, CCW, start (30, 0, 2) m at rest,
target altitude 2 m (``examples/os4_small_quad.toml``), improved mode with its defaults (no
radial correction, no phase lock).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.geometry import Circle, Ellipse, Lame
from glass_guidance.laws import Glass
from glass_guidance.sim import simulate
from glass_guidance.vehicles.os4 import OS4

K_G = 0.2
SPEED = 3.0
START = (30.0, 0.0, 2.0)
TUBE = 0.5


def _quad(**kw) -> OS4:
    return OS4(speed=SPEED, target_altitude=2.0, **kw)


def _fly(curve, direction=1, t_final=60.0, record=False, **kw):
    return simulate(Glass(curve=curve, k=K_G, direction=direction), _quad(**kw), [START],
                    t_final=t_final, tube=TUBE, record=record)


def _crossing(t, e, level):
    """First time e(t) falls to ``level`` (linear interpolation between samples)."""
    i = int(np.argmax(e <= level))
    assert i > 0
    return t[i - 1] + (level - e[i - 1]) / (e[i] - e[i - 1]) * (t[i] - t[i - 1])


def test_tube_entry_from_rest_is_the_closed_form_plus_the_speed_up():
    closed = float(tube_entry_time(20.0, K_G, SPEED, TUBE))
    assert closed == pytest.approx(9.3457, abs=1e-4)
    m = _fly(Circle(radius=10.0)).metrics.iloc[0]
    assert m["status"] == "ok"
    # the closed form assumes full speed from t = 0: from rest the vehicle is later, by about
    # the velocity loop's lag V/k_v over V = 1/k_v = 0.4 s
    assert 0.0 < m["tube_entry_time_s"] - closed < 0.6
    assert m["steady_state_error_m"] < 1e-6
    assert m["altitude_error_m"] < 1e-6
    assert np.isnan(m["tube_last_exit_time_s"])  # no overshoot out of the tube


def test_converges_as_the_law_once_up_to_speed():
    """From e = 10 m (the vehicle is at speed) the error follows ė = −V tanh(k_G e): the time
    to each level equals the closed form's."""
    res = simulate(Glass(Circle(radius=10.0), k=K_G), _quad(), [START], t_final=20.0,
                   tube=TUBE, dt=0.025)
    run = res.run(0)
    t, e = run["t"], run["e"]
    t10 = _crossing(t, e, 10.0)
    for level in (5.0, 2.0, 0.5, 0.05):
        flown = _crossing(t, e, level) - t10
        assert flown == pytest.approx(float(tube_entry_time(10.0, K_G, SPEED, level)),
                                      abs=2e-3), level


def test_radial_correction_and_phase_lock_stay_options():
    """With the authors' radial correction and phase lock switched back on, the quad converges
    much faster than GLASS (the cascade's own convergence, not the law's)."""
    closed = float(tube_entry_time(20.0, K_G, SPEED, TUBE))
    m = _fly(Circle(radius=10.0), k_rad=0.8, phase_lock=True, t_final=30.0).metrics.iloc[0]
    assert m["status"] == "ok"
    assert m["tube_entry_time_s"] < 0.5 * closed


@pytest.mark.slow
@pytest.mark.parametrize("direction", [1, -1], ids=["ccw", "cw"])
@pytest.mark.parametrize("curve", [Circle(radius=10.0), Ellipse(a=12.0, b=8.0),
                                   Lame(a=15.0, b=10.0, n=4.0)],
                         ids=["circle", "ellipse", "lame"])
def test_steady_error_below_a_millimetre_on_every_curve(curve, direction):
    res = _fly(curve, direction)
    m = res.metrics.iloc[0]
    assert m["status"] == "ok"
    assert m["steady_state_error_m"] < 1e-3
    assert m["altitude_error_m"] < 1e-3
    assert m["rotor_saturated_fraction"] == 0.0
    assert m["peak_tilt_command_deg"] <= 40.0 + 1e-9
    # the curve's curvature stays within the vehicle's course-rate limit here
    assert m["saturated_fraction"] == 0.0


@pytest.mark.slow
def test_cw_mirrors_ccw_on_a_symmetric_curve():
    """The Lamé curve is symmetric about the x axis, and so is the start: CW is CCW mirrored."""
    curve = Lame(a=15.0, b=10.0, n=4.0)
    ccw = _fly(curve, 1, t_final=30.0, record=True).run(0)
    cw = _fly(curve, -1, t_final=30.0, record=True).run(0)
    np.testing.assert_allclose(cw["x"], ccw["x"], atol=1e-6)  # rounding is not mirrored
    np.testing.assert_allclose(cw["y"], -ccw["y"], atol=1e-6)
    np.testing.assert_allclose(cw["e"], ccw["e"], atol=1e-6)


@pytest.mark.slow
def test_small_quad_example_runs_the_acceptance_case():
    from pathlib import Path

    from glass_guidance.io.scenario import load_scenario
    from glass_guidance.run import run_scenario

    path = Path(__file__).parents[1] / "examples" / "os4_small_quad.toml"
    result = run_scenario(load_scenario(path))
    s = result.summary
    closed = float(tube_entry_time(20.0, K_G, SPEED, TUBE))
    assert s["status"] == "ok"
    assert s["analytic_tube_entry_time_s"] == pytest.approx(closed, rel=1e-12)
    assert 0.0 < s["tube_entry_time_s"] - closed < 0.6
    assert s["steady_state_error_m"] < 1e-6
    assert s["os4_mode"] == "improved" and s["phase_lock"] is False
    assert math.isclose(result.vehicle.resolved_k_rad, 0.0)
