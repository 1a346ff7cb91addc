import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from glass_guidance.core.angles import wrap_angle
from glass_guidance.geometry import Circle, Ellipse, Lame
from glass_guidance.laws import Arcsine, Glass, matched_arcsine_gain

CURVES = {
    "circle": Circle(radius=200.0),
    "ellipse": Ellipse(a=300.0, b=150.0, center=(20.0, -10.0), rotation=0.4),
    "lame": Lame(a=300.0, b=150.0, n=4.0, rotation=-0.2),
}

ranges = st.one_of(st.floats(1e-3, 1e-2), st.floats(1e-2, 1e4), st.floats(1e5, 1e6))


@settings(max_examples=300, deadline=None)
@given(
    name=st.sampled_from(sorted(CURVES)),
    d=ranges,
    bearing=st.floats(-math.pi, math.pi),
    k=st.floats(1e-3, 1.0),
    s=st.sampled_from([1, -1]),
)
def test_glass_constraint_residual(name, d, bearing, k, s):
    """cos λ − a sin λ = σ(e) = −tanh(k e) on random states, near and far from the centre."""
    curve = CURVES[name]
    cx, cy = curve.center
    x, y = cx + d * math.cos(bearing), cy + d * math.sin(bearing)
    law = Glass(curve=curve, k=k, direction=s)
    chi_d = float(law.command(x, y).course)
    px, py = x - cx, y - cy
    dd = math.hypot(px, py)
    g = math.atan2(py, px)
    r, r1, _ = curve.radius_derivatives(g)
    a = float(r1) / dd
    e = dd - float(r)
    lam = chi_d - g
    residual = math.cos(lam) - a * math.sin(lam) - (-math.tanh(k * e))
    # floating point: the left side is a sum of terms of size up to |a| (near the centre of an
    # ellipse |a| ~ 1e5), so the raw residual is bounded relative to 1 + |a| ...
    assert abs(residual) <= 1e-12 * (1.0 + abs(a))
    # ... and the same constraint divided by √(1+a²), cos(λ + atan a) = σ/√(1+a²), holds to 1e-12
    sq = math.sqrt(1.0 + a * a)
    assert abs(math.cos(lam + math.atan(a)) - (-math.tanh(k * e)) / sq) <= 1e-12
    # orbit direction: the vehicle progresses in the sense s (γ̇ has the sign of s); sin λ
    # reaches 0 only where tanh(k e) rounds to ±1
    assert s * math.sin(lam) > -1e-9


def test_glass_rate_matches_finite_difference():
    rng = np.random.default_rng(3)
    for curve in CURVES.values():
        law = Glass(curve=curve, k=0.03, direction=-1)
        x = rng.uniform(-500, 500, 20)
        y = rng.uniform(-500, 500, 20)
        chi = rng.uniform(-math.pi, math.pi, 20)
        v = 20.0
        h = 1e-6
        c0 = law.command(x, y, chi, v)
        cp = law.command(x + v * np.cos(chi) * h, y + v * np.sin(chi) * h, chi, v)
        cm = law.command(x - v * np.cos(chi) * h, y - v * np.sin(chi) * h, chi, v)
        fd = wrap_angle(cp.course - cm.course) / (2 * h)
        np.testing.assert_allclose(c0.course_rate, fd, rtol=1e-6, atol=1e-9)


def test_ideal_rate_is_rate_along_command():
    law = Glass(curve=CURVES["lame"], k=0.05)
    x, y = np.array([400.0, 20.0]), np.array([100.0, -30.0])
    ideal = law.command(x, y, None, 15.0)
    along = law.command(x, y, ideal.course, 15.0)
    np.testing.assert_allclose(ideal.course_rate, along.course_rate, rtol=1e-12, atol=1e-15)


def test_cw_mirrors_ccw():
    curve = Circle(radius=200.0)
    ccw = Glass(curve=curve, k=0.02, direction=1)
    cw = Glass(curve=curve, k=0.02, direction=-1)
    x, y = np.array([450.0, 45.0, -300.0]), np.array([-250.0, -25.0, 10.0])
    a = ccw.command(x, y, None, 20.0)
    b = cw.command(x, -y, None, 20.0)
    np.testing.assert_allclose(wrap_angle(a.course + b.course), 0.0, atol=1e-12)
    np.testing.assert_allclose(a.course_rate, -b.course_rate, rtol=1e-12)


def test_far_field_heads_inward_and_is_finite():
    law = Glass(curve=Circle(radius=200.0), k=0.5)
    c = law.command(1e6, 0.0, None, 20.0)
    assert np.isfinite(c.course_rate)
    assert abs(wrap_angle(float(c.course) - math.pi)) < 1e-6  # straight at the centre


def test_invalid_gain_and_direction():
    with pytest.raises(ValueError, match="k must"):
        Glass(curve=Circle(radius=1.0), k=0.0)
    with pytest.raises(ValueError, match="direction"):
        Glass(curve=Circle(radius=1.0), k=1.0, direction=2)


def test_matched_arcsine_gain_paper_value_and_same_heading():
    kd = matched_arcsine_gain(0.007, 650.0, 200.0)
    assert kd == pytest.approx(-1.43915, abs=5e-6)
    circle = Circle(radius=200.0)
    g = Glass(curve=circle, k=0.007).command(650.0, 0.0).course
    a = Arcsine(curve=circle, k=kd).command(650.0, 0.0).course
    assert float(wrap_angle(g - a)) == pytest.approx(0.0, abs=1e-12)


def test_arcsine_feasibility():
    circle = Circle(radius=200.0)
    law = Arcsine(curve=circle, k=-1.43915)
    law.check_feasible(650.0, 0.0)
    with pytest.raises(ValueError, match=r"\|k_D e_D\(0\)\| must be < 1"):
        law.check_feasible(50.0, 0.0)  # e_D = 3: infeasible inside
    c = law.command(50.0, 0.0)
    assert np.isnan(c.course)
    with pytest.raises(ValueError, match="circles only"):
        Arcsine(curve=Ellipse(a=2.0, b=1.0), k=-1.0)


def test_arcsine_error_dynamics():
    """ḋ = −V k_D e_D along the arcsine command."""
    circle = Circle(radius=200.0)
    kd = -0.8
    law = Arcsine(curve=circle, k=kd)
    d = np.array([250.0, 400.0, 650.0])
    chi = law.command(d, 0.0 * d).course
    ddot = 20.0 * np.cos(chi - 0.0)
    np.testing.assert_allclose(ddot, -20.0 * kd * (200.0 / d - 1.0), rtol=1e-12)
