import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from glass_guidance.analysis.closed_form import (
    arcsine_gain_bound,
    arcsine_tube_time,
    error_trajectory,
    look_angle_slope_bound,
    lyapunov,
    lyapunov_rate,
    tube_entry_time,
)


def test_tube_time_matches_integration_of_reduced_dynamics():
    k, v, eps = 0.02, 20.0, 0.05
    for e0 in (314.78, -148.52, 3.0, -0.3):
        sol = solve_ivp(lambda t, e: -v * np.tanh(k * e), (0, 200), [e0], rtol=1e-12,
                        atol=1e-12, events=lambda t, e: abs(e[0]) - eps)
        assert tube_entry_time(e0, k, v, eps) == pytest.approx(sol.t_events[0][0], abs=1e-6)
    assert tube_entry_time(0.01, k, v, eps) == 0.0


def test_tube_time_table2_and_far_field():
    assert tube_entry_time(314.7815, 0.02, 20, 0.05) == pytest.approx(31.276, abs=1e-3)
    assert tube_entry_time(1e6, 1.0, 20, 0.05) == pytest.approx(
        (1e6 - math.log(math.sinh(0.05)) - math.log(2)) / 20, rel=1e-12)


def test_error_trajectory_solves_ode():
    t = np.linspace(0, 30, 7)
    e = error_trajectory(t, 200.0, 0.03, 15.0)
    h = 1e-6
    de = (error_trajectory(t + h, 200.0, 0.03, 15.0) - error_trajectory(t - h, 200.0, 0.03, 15.0))
    np.testing.assert_allclose(de / (2 * h), -15.0 * np.tanh(0.03 * e), rtol=1e-6)


def test_lyapunov():
    k = 0.05
    for e in (-40.0, -1.0, 0.5, 30.0, 1e5):
        val = quad(lambda s: math.tanh(k * s), 0, e)[0] if abs(e) < 1e3 else None
        if val is not None:
            assert lyapunov(e, k) == pytest.approx(val, rel=1e-9)
        assert lyapunov(e, k) > 0
        assert lyapunov_rate(e, k, 20.0) < 0
    assert lyapunov(0.0, k) == 0.0
    assert np.isfinite(lyapunov(1e300, 1.0))


def test_slope_bound_holds():
    k = 0.1
    for a in (0.0, 0.5, -3.0):
        e = np.linspace(-100, 100, 20001)
        lam = np.arccos(-np.tanh(k * e) / math.sqrt(1 + a * a))
        slope = np.abs(np.gradient(lam, e))
        assert slope.max() <= look_angle_slope_bound(k, a) * (1 + 1e-6)


def test_arcsine_bound_and_time():
    assert arcsine_gain_bound(-9 / 13) == pytest.approx(13 / 9)
    assert arcsine_tube_time(650, 200, -1.43915, 20, 0.05) == pytest.approx(78.899, abs=1e-3)
    assert arcsine_tube_time(650, 200, -1.43915, 20, 0.5) == pytest.approx(62.884, abs=1e-3)
    with pytest.raises(ValueError):
        arcsine_tube_time(150, 200, -1.0, 20, 0.05)


def test_arcsine_time_rejects_diverging_gain():
    with pytest.raises(ValueError, match="k_D < 0"):
        arcsine_tube_time(650, 200, 1.0, 20, 0.05)
