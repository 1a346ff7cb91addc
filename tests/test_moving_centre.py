"""Standoff about a centre moving at a constant velocity: GLASS in the centre's frame."""

from __future__ import annotations

import math

import numpy as np
import pytest

from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.io.scenario import parse_scenario
from glass_guidance.sim import simulate

V = 20.0
K = 0.02
TUBE = 0.05


def _scenario(vc, model="course-loop", **vehicle):
    return parse_scenario({
        "curve": {"type": "circle", "radius": 200.0, "velocity": list(vc)},
        "guidance": {"law": "glass", "k": K},
        "vehicle": {"model": model, "speed": V, **vehicle},
        "initial": {"position": [450.0, -250.0]}, "run": {"t_final": 150.0, "tube": TUBE}})


@pytest.mark.parametrize("vc", [(5.0, 0.0), (-3.0, 4.0)])
def test_course_loop_holds_a_moving_circle(vc):
    """|v_c| = 5 m/s, V = 20 m/s, feed-forward: steady error < 1e-3 m (corrected), against
    metres uncorrected; the flown world-frame velocity is the heading at air speed V."""
    scn = _scenario(vc, feedforward=True)
    law, veh = scn.build()
    assert law.wind == veh.wind == (-vc[0], -vc[1])  # the centre's motion is a wind −v_c
    pos, _ = scn.start()
    res = simulate(law, veh, pos[None], t_final=150.0, tube=TUBE, dt=0.01, record=True,
                   record_dt=0.01, steady_window=20.0)
    m = res.metrics.iloc[0]
    assert m["status"] == "ok" and m["steady_state_error_m"] < 1e-3
    off_law = parse_scenario({**scn.to_dict(), "guidance": {"law": "glass", "k": K,
                                                             "wind_correction": False}}
                             ).build()[0]
    off = simulate(off_law, veh, pos[None], t_final=150.0, tube=TUBE, dt=0.01).metrics.iloc[0]
    assert off["steady_state_error_m"] > 0.5
    # world frame: x_w = x_rel + v_c t moves at V along the heading (still air)
    r = res.run(0)
    t, psi = r["t"], r["state_chi"]
    xw, yw = r["x"] + vc[0] * t, r["y"] + vc[1] * t
    np.testing.assert_allclose(np.gradient(xw, t)[1:-1], V * np.cos(psi)[1:-1], atol=0.02)
    np.testing.assert_allclose(np.gradient(yw, t)[1:-1], V * np.sin(psi)[1:-1], atol=0.02)


@pytest.mark.parametrize("vc", [(5.0, 0.0), (0.0, -5.0), (3.5, 3.5)])
def test_closed_form_in_the_relative_frame(vc):
    """Ideal kinematics: sinh(k e) = sinh(k e0) exp(−k s) in the relative path length s, so the
    tube is entered when s reaches L = V T_ε(V) (Theorem 3 at any speed): the time at which
    the flown relative path reaches L matches the simulated entry within 1 ms, and lies
    between Theorem 3 at V ± |v_c|."""
    scn = _scenario(vc, model="kinematic")
    law, veh = scn.build()
    pos, _ = scn.start()
    dt = 0.005
    res = simulate(law, veh, pos[None], t_final=60.0, tube=TUBE, dt=dt, record=True,
                   record_dt=dt)
    m = res.metrics.iloc[0]
    r = res.run(0)
    wx, wy = veh.wind
    vg = np.hypot(V * np.cos(r["chi_d"]) + wx, V * np.sin(r["chi_d"]) + wy)  # relative speed
    s = np.concatenate([[0.0], np.cumsum(0.5 * dt * (vg[1:] + vg[:-1]))])
    e0 = m["initial_error_m"]
    length = V * tube_entry_time(e0, K, V, TUBE)
    t_closed = float(np.interp(length, s, r["t"]))
    assert abs(t_closed - m["tube_entry_time_s"]) < 1e-3
    lo, hi = law.closed_form_tube_time_bounds(V, e0, TUBE)
    assert lo < m["tube_entry_time_s"] < hi
    w = math.hypot(*vc)
    assert math.isclose(float(lo), tube_entry_time(e0, K, V + w, TUBE))
