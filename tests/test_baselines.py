"""Baseline laws: protocol checks, convergence in both directions, near-orbit rates, registry."""

import dataclasses
import math

import numpy as np
import pytest

from glass_guidance import Circle, Ellipse, Kinematic, Lame, simulate
from glass_guidance.analysis.law_check import check_law
from glass_guidance.laws.registry import (
    LAW_INFO,
    LAWS,
    make_law,
    matched_law,
    near_orbit_rate,
)

CIRCLE = Circle(radius=200.0, center=(40.0, -30.0))
V = 20.0


@pytest.mark.parametrize("name", list(LAWS))
def test_protocol_checks_without_simulation(name):
    rep = check_law(make_law(name, CIRCLE, 1), convergence=False, n_random=300)
    assert rep.ok, rep.failures


@pytest.mark.slow
@pytest.mark.parametrize("name", list(LAWS))
def test_converges_from_inside_and_outside_both_directions(name):
    rep = check_law(make_law(name, CIRCLE, 1), convergence=True, n_random=20, strict=True)
    assert len(rep.convergence) == 4
    by = {(c["direction"], c["start"]): c for c in rep.convergence}
    # CW mirrors CCW: identical tube times from mirrored geometry is not guaranteed (the start is
    # not mirrored), but both directions must converge; the error never exceeds the tube at the end
    for c in rep.convergence:
        assert c["status"] == "ok" and abs(c["final_error_m"]) < 1.0
    assert set(by) == {(1, "inside"), (1, "outside"), (-1, "inside"), (-1, "outside")}


@pytest.mark.parametrize("name", list(LAWS))
def test_cw_run_is_the_mirror_image_of_the_ccw_run(name):
    law = make_law(name, Circle(radius=200.0), 1)
    start = np.array([420.0, -150.0])
    a = simulate(law, Kinematic(speed=V), start, t_final=40.0, tube=0.5, record_dt=0.5)
    b = simulate(dataclasses.replace(law, direction=-1), Kinematic(speed=V), start * [1, -1],
                 t_final=40.0, tube=0.5, record_dt=0.5)
    ra, rb = a.run(0), b.run(0)
    assert len(ra["x"]) == len(rb["x"]) > 50
    assert np.allclose(ra["x"], rb["x"], atol=1e-6) and np.allclose(ra["y"], -rb["y"], atol=1e-6)
    assert np.allclose(ra["turn_rate"], -rb["turn_rate"], atol=1e-9)
    np.testing.assert_allclose(a.metrics.tube_entry_time_s, b.metrics.tube_entry_time_s,
                               atol=1e-6, equal_nan=True)


@pytest.mark.parametrize("name", ["glass", "arcsine", "lyapunov", "nelson"])
def test_first_order_near_orbit_rate(name):
    law = matched_law(name, CIRCLE, 1, rate=0.15, speed=V)
    assert near_orbit_rate(law, V) == pytest.approx(0.15, rel=1e-12)
    cx, cy = CIRCLE.center
    res = simulate(law, Kinematic(speed=V), [cx + 202.0, cy], t_final=20.0, tube=1e-6,
                   record_dt=0.1)
    run = res.run(0)
    t, e = run["t"], run["e"]
    i1, i2 = np.searchsorted(t, [5.0, 15.0])
    rate = math.log(e[i1] / e[i2]) / (t[i2] - t[i1])
    assert rate == pytest.approx(0.15, rel=0.02)


@pytest.mark.parametrize("name", ["l1", "npfg"])
def test_second_order_near_orbit_dynamics(name):
    # linearisation claimed in the docstrings: e'' + 2 zeta w e' + w^2 e = 0, w = 2 pi / T
    law = make_law(name, CIRCLE, -1, period=12.0)
    zeta = law.damping
    w = 2 * math.pi / law.period
    cx, cy = CIRCLE.center
    e0 = 1.0
    res = simulate(law, Kinematic(speed=V), [cx, cy + 200.0 + e0], courses=[0.0], t_final=30.0,
                   tube=1e-6, record_dt=0.05)
    run = res.run(0)
    t, e = run["t"], run["e"]
    wd = w * math.sqrt(1 - zeta**2)
    ref = e0 * np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta * w / wd * np.sin(wd * t))
    assert np.max(np.abs(e - ref)) < 0.02 * e0
    rho = near_orbit_rate(law, V)
    assert rho == pytest.approx(zeta * w)


def test_matched_laws_share_one_near_orbit_rate():
    rates = [near_orbit_rate(matched_law(n, CIRCLE, 1, rate=0.3, speed=V), V) for n in LAWS]
    assert np.allclose(rates, 0.3, rtol=1e-12)
    glass = make_law("glass", CIRCLE, 1, k=0.02)
    assert near_orbit_rate(glass, V) == pytest.approx(V * 0.02)


@pytest.mark.parametrize("curve", [Ellipse(a=300.0, b=150.0), Lame(a=300.0, b=200.0, n=4.0)])
def test_which_laws_support_ellipses_and_lame_curves(curve):
    for name, info in LAW_INFO.items():
        kind = type(curve).__name__.lower()
        if kind in info.curves:
            assert check_law(make_law(name, curve, -1), convergence=False, n_random=100).ok
        else:
            with pytest.raises(ValueError, match="circle"):
                make_law(name, curve, 1)


def test_registry_errors_name_the_field():
    with pytest.raises(ValueError, match="unknown law 'pothen'"):
        make_law("pothen", CIRCLE)
    with pytest.raises(ValueError, match=r"l1\.gain: unknown parameter"):
        make_law("l1", CIRCLE, gain=3.0)
    with pytest.raises(ValueError, match="period"):
        make_law("npfg", CIRCLE, period=-1.0)


def test_frew_field_closed_forms():
    # c = 2: |v_d| = V, radial speed -V (d^2 - r^2)/(d^2 + r^2), heading rate 4 V r^3/(d^2+r^2)^2
    law = make_law("lyapunov", Circle(radius=200.0), 1)
    d = np.array([20.0, 150.0, 200.0, 650.0])
    c = law.command(d, 0 * d, None, V)
    lam = c.course  # gamma = 0
    assert np.allclose(V * np.cos(lam), -V * (d**2 - 200**2) / (d**2 + 200**2))
    assert np.allclose(c.course_rate, 4 * V * 200**3 / (d**2 + 200**2) ** 2)


def test_ideal_rate_is_the_derivative_along_the_field():
    # finite-difference check of each course law's analytic rate along its own field
    for name in ("glass", "arcsine", "lyapunov", "nelson"):
        law = make_law(name, CIRCLE, -1)
        x, y = 400.0, 120.0
        c = law.command(x, y, None, V)
        h = 1e-5
        x2 = x + V * math.cos(c.course) * h
        y2 = y + V * math.sin(c.course) * h
        c2 = law.command(x2, y2, None, V)
        fd = float(np.angle(np.exp(1j * (c2.course - c.course)))) / h
        assert fd == pytest.approx(float(c.course_rate), rel=1e-4, abs=1e-9), name


def test_checker_catches_a_diverging_law():
    # the paper's printed sign (errata item 1) diverges: the checker must say so
    from glass_guidance import Glass

    rep = check_law(Glass(curve=Circle(radius=200.0), k=0.02, paper_sign=True), n_random=20,
                    t_final=40.0)
    assert not rep.ok
    assert any("convergence" in f for f in rep.failures)
    with pytest.raises(AssertionError, match="failed its checks"):
        check_law(Glass(curve=Circle(radius=200.0), k=0.02, paper_sign=True), n_random=20,
                  t_final=40.0, strict=True)
