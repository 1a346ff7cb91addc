"""Kernel additions for sweeps: constant wind on the planar vehicles, position noise."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from glass_guidance.geometry import Circle
from glass_guidance.laws import Glass
from glass_guidance.sim import simulate, simulate_packed
from glass_guidance.sim.simulate import initial_states
from glass_guidance.sweep import compute_runs, parse_sweep
from glass_guidance.vehicles import CourseLoop, Kinematic

LAW = Glass(Circle(radius=200.0), k=0.02)
STARTS = np.array([[450.0, -250.0], [50.0, -25.0], [-300.0, 120.0]])


@pytest.mark.parametrize("veh", [CourseLoop(), Kinematic()])
def test_packed_vectors_of_the_wrong_width_are_rejected(veh):
    s0 = initial_states(LAW, veh, STARTS, None)
    vp = veh.params()
    args = (type(LAW), type(veh), LAW.params(), LAW.curve.params())
    simulate_packed(*args, vp, s0, 0.5, 1.0, 0.01)  # the declared width runs
    with pytest.raises(ValueError, match="vehicle parameters"):
        simulate_packed(*args, vp[:-2], s0, 0.5, 1.0, 0.01)
    with pytest.raises(ValueError, match="law parameters"):
        simulate_packed(type(LAW), type(veh), LAW.params()[:2], LAW.curve.params(), vp, s0,
                        0.5, 1.0, 0.01)
    with pytest.raises(ValueError, match="initial states"):
        simulate_packed(*args, vp, s0[:, :-1], 0.5, 1.0, 0.01)


@pytest.mark.parametrize("cls", [CourseLoop, Kinematic])
def test_wind_drifts_the_ground_track(cls):
    w = (3.0, -2.0)
    veh = cls(speed=20.0, wind=w)
    assert np.allclose(veh.params()[-2:], w)
    r = simulate(LAW, veh, STARTS[:1], [2.0], t_final=10.0, tube=0.5, dt=0.005).run(0)
    t, x, y = r["t"], r["x"], r["y"]
    # air-relative velocity from the heading state (ideal: the flown course is the command)
    head = r["state_chi"] if cls is CourseLoop else r["chi_d"]
    ax = np.concatenate([[0], np.cumsum(0.5 * np.diff(t) * (np.cos(head[1:]) + np.cos(head[:-1])))])
    ay = np.concatenate([[0], np.cumsum(0.5 * np.diff(t) * (np.sin(head[1:]) + np.sin(head[:-1])))])
    np.testing.assert_allclose(x - x[0], 20.0 * ax + w[0] * t, atol=0.05)
    np.testing.assert_allclose(y - y[0], 20.0 * ay + w[1] * t, atol=0.05)
    calm = simulate(LAW, cls(speed=20.0), STARTS[:1], [2.0], t_final=10.0, tube=0.5,
                    dt=0.005).run(0)
    assert np.hypot(x[-1] - calm["x"][-1], y[-1] - calm["y"][-1]) > 1.0


def test_wind_rejects_bad_values():
    with pytest.raises(ValueError, match="wind"):
        CourseLoop(wind=(1.0, float("nan")))
    with pytest.raises(ValueError, match="wind"):
        Kinematic(wind=(1.0,))


def test_sweep_over_wind_field():
    spec = parse_sweep({
        "curve": {"type": "circle", "radius": 200.0}, "guidance": {"law": "glass", "k": 0.02},
        "vehicle": {"model": "course-loop", "feedforward": True},
        "initial": {"position": [450.0, -250.0]}, "run": {"t_final": 40.0, "tube": 0.5,
                                                          "dt": 0.02},
        "grid": {"vehicle.wind": [[0.0, 0.0], [4.0, 0.0], [0.0, -4.0]]}})
    t = compute_runs(spec, np.arange(3)).table
    assert t["vehicle.wind[0]"].tolist() == [0.0, 4.0, 0.0]
    calm = simulate(LAW, CourseLoop(feedforward=True), STARTS[:1], None, t_final=40.0,
                    tube=0.5, dt=0.02, record=False).metrics
    assert t["final_error_m"][0] == calm["final_error_m"][0]
    # a steady wind makes the orbit error oscillate: the final error differs from calm
    assert abs(t["final_error_m"][1] - t["final_error_m"][0]) > 0.05
    assert abs(t["final_error_m"][2] - t["final_error_m"][1]) > 0.05


# ----------------------------------------------------------------------------- position noise
def _packed(veh, starts, **kw):
    s0 = initial_states(LAW, veh, starts, None)
    return simulate_packed(type(LAW), type(veh), LAW.params(), LAW.curve.params(),
                           veh.params(), s0, 0.5, 20.0, 0.01, **kw)


def test_noise_off_by_default_and_zero_std_changes_nothing():
    veh = CourseLoop()
    a = _packed(veh, STARTS).metrics
    b = _packed(veh, STARTS, noise_std=np.zeros(3), noise_seed=np.arange(3, dtype=np.uint64))
    pd.testing.assert_frame_equal(a, b.metrics)


def test_noise_is_what_the_law_sees_and_depends_only_on_the_seed():
    from glass_guidance.sim.noise import noise_samples

    veh = CourseLoop()
    seeds = np.array([11, 2**63 + 5, 7], dtype=np.uint64)
    sig = np.array([2.0, 2.0, 0.5])
    res = _packed(veh, STARTS, noise_std=sig, noise_seed=seeds, record=True)
    for j in range(3):
        r = res.run(j)
        nz = noise_samples(seeds[j], len(r["t"]), sig[j])
        cmd = LAW.command(r["x"] + nz[:, 0], r["y"] + nz[:, 1], r["state_chi"], 20.0).course
        np.testing.assert_allclose(r["chi_d"], cmd, atol=1e-12)
        clean = LAW.command(r["x"], r["y"], r["state_chi"], 20.0).course
        assert np.max(np.abs(clean - cmd)) > 1e-4
    # the same run in another batch, order and thread count gives the same numbers
    again = _packed(veh, STARTS[[2, 0]], noise_std=sig[[2, 0]], noise_seed=seeds[[2, 0]],
                    threads=1)
    pd.testing.assert_frame_equal(again.metrics.iloc[[1, 0]].reset_index(drop=True),
                                  res.metrics.iloc[[0, 2]].reset_index(drop=True))
    other = _packed(veh, STARTS, noise_std=sig, noise_seed=seeds + np.uint64(1))
    assert not np.allclose(other.metrics["final_error_m"], res.metrics["final_error_m"])


def test_noise_rejects_bad_values():
    with pytest.raises(ValueError, match="noise_std"):
        _packed(CourseLoop(), STARTS, noise_std=np.array([1.0, -1.0, 0.0]),
                noise_seed=np.zeros(3, dtype=np.uint64))


def test_sweep_noise_field_spreads_the_error_and_is_chunking_independent():
    spec = parse_sweep({
        "curve": {"type": "circle", "radius": 200.0}, "guidance": {"law": "glass", "k": 0.02},
        "vehicle": {"model": "course-loop", "feedforward": True},
        "initial": {"position": [250.0, 0.0]}, "run": {"t_final": 20.0, "tube": 0.5,
                                                       "dt": 0.02},
        "grid": {"run.position_noise_std": [0.0, 5.0]}, "monte_carlo": {"n": 8, "seed": 3}})
    t = compute_runs(spec, np.arange(16)).table
    calm, noisy = t[t["run.position_noise_std"] == 0], t[t["run.position_noise_std"] == 5]
    assert calm["final_error_m"].std() == 0.0
    assert noisy["final_error_m"].std() > 0.05
    parts = pd.concat([compute_runs(spec, np.arange(a, b)).table for a, b in
                       ((0, 5), (5, 11), (11, 16))], ignore_index=True)
    pd.testing.assert_frame_equal(parts, t)
