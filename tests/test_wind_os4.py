"""The OS4's wind model (linear drag on the air-relative velocity) and its compensation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from glass_guidance.io.scenario import ScenarioError, load_scenario, parse_scenario
from glass_guidance.run import run_scenario
from glass_guidance.vehicles import OS4
from glass_guidance.vehicles.os4_model import N_STATE, S_VX, S_VY, S_VZ, plant_rhs

EXAMPLE = Path(__file__).parents[1] / "examples" / "os4_small_quad_wind.toml"


def test_drag_is_linear_in_the_air_relative_velocity():
    calm, windy = OS4(), OS4(linear_drag=0.072, wind=(2.0, -1.0))
    rng = np.random.default_rng(3)
    s = rng.normal(size=N_STATE) * 0.3
    a, b = np.zeros(N_STATE), np.zeros(N_STATE)
    plant_rhs(calm.params(), s, 2.5, 0.01, -0.02, 0.001, 10.0, a)
    plant_rhs(windy.params(), s, 2.5, 0.01, -0.02, 0.001, 10.0, b)
    beta = 0.072 / windy.mass
    np.testing.assert_allclose(b[[S_VX, S_VY, S_VZ]] - a[[S_VX, S_VY, S_VZ]],
                               -beta * (s[[S_VX, S_VY, S_VZ]] - [2.0, -1.0, 0.0]), rtol=1e-12)
    other = np.setdiff1d(np.arange(N_STATE), [S_VX, S_VY, S_VZ])
    assert np.array_equal(a[other], b[other])


def test_wind_needs_drag_and_the_law_is_not_corrected_on_a_multirotor():
    with pytest.raises(ValueError, match="linear_drag"):
        OS4(wind=(2.0, 0.0))
    data = load_scenario(EXAMPLE).to_dict()
    data["vehicle"]["linear_drag"] = 0.0
    with pytest.raises(ScenarioError, match="linear_drag"):
        parse_scenario(data)
    law, veh = load_scenario(EXAMPLE).build()
    assert veh.wind == (2.0, 0.0) and law.wind == (0.0, 0.0)  # the course is the ground velocity


def test_small_quad_holds_the_circle_in_a_2_m_s_wind():
    """2 m/s wind on the 3 m/s small quad (c/m = 0.3 1/s): compensated, |e| < 1e-5 m over the
    last 20 s (measured 1.1e-7 m) and tube entry within 0.2 s of the calm flight; without the
    compensation the velocity loop lags the drag and |e| reaches decimetres."""
    scn = load_scenario(EXAMPLE)
    on = run_scenario(scn)
    data = scn.to_dict()
    data["vehicle"]["wind_compensation"] = False
    off = run_scenario(parse_scenario(data))
    calm_data = scn.to_dict()
    calm_data.pop("wind")
    calm_data["vehicle"]["linear_drag"] = 0.0
    calm = run_scenario(parse_scenario(calm_data))
    last = on.timeseries["t"] > 40.0
    assert on.summary["status"] == "ok"
    assert np.abs(on.timeseries["e"][last]).max() < 1e-5
    assert abs(on.summary["tube_entry_time_s"] - calm.summary["tube_entry_time_s"]) < 0.2
    assert np.abs(off.timeseries["e"][off.timeseries["t"] > 40.0]).max() > 0.1
