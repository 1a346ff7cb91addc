import math

import numpy as np
import pytest

from glass_guidance.geometry import Circle, Ellipse, Lame

CURVES = [
    Circle(radius=200.0, center=(5.0, -3.0)),
    Ellipse(a=300.0, b=150.0, rotation=0.3),
    Lame(a=300.0, b=150.0, n=4.0, center=(10.0, 20.0), rotation=-0.4),
    Lame(a=3.0, b=1.5, n=2.5),
]
# angles away from the axes, where the Lamé r''' is singular for n < 3
GAMMA = np.array([-2.7, -1.9, -0.8, 0.35, 1.1, 2.2, 3.0])


@pytest.mark.parametrize("curve", CURVES, ids=lambda c: type(c).__name__)
def test_derivatives_match_finite_differences(curve):
    r, r1, r2 = curve.radius_derivatives(GAMMA)
    h = 1e-5 * max(r.max(), 1.0) / max(r.max(), 1.0)
    fd1 = (curve.r(GAMMA + h) - curve.r(GAMMA - h)) / (2 * h)
    h2 = 1e-4
    fd2 = (curve.r(GAMMA + h2) - 2 * curve.r(GAMMA) + curve.r(GAMMA - h2)) / h2**2
    np.testing.assert_allclose(r1, fd1, rtol=1e-6, atol=1e-6 * r.max())
    np.testing.assert_allclose(r2, fd2, rtol=1e-4, atol=1e-4 * r.max())


@pytest.mark.parametrize("curve", CURVES, ids=lambda c: type(c).__name__)
def test_points_lie_on_curve(curve):
    pts = curve.points(97)
    np.testing.assert_allclose(curve.error(pts[:, 0], pts[:, 1]), 0.0, atol=1e-9)


def test_ellipse_axes_and_lame_n2_is_ellipse():
    e = Ellipse(a=300.0, b=150.0)
    assert e.r(0.0) == pytest.approx(300.0)
    assert e.r(math.pi / 2) == pytest.approx(150.0)
    g = np.linspace(-3, 3, 31)
    for f in (0, 1, 2):
        np.testing.assert_allclose(Lame(a=300.0, b=150.0, n=2.0).radius_derivatives(g)[f],
                                   e.radius_derivatives(g)[f], atol=1e-9)


def test_lame_corner_point():
    lame = Lame(a=300.0, b=150.0, n=4.0)
    g = math.atan2(150.0, 300.0)  # direction of the bounding-box corner
    x, y = lame.r(g) * math.cos(g), lame.r(g) * math.sin(g)
    assert abs(x / 300.0) ** 4 + abs(y / 150.0) ** 4 == pytest.approx(1.0)


def test_rotation_rotates_the_curve():
    e0 = Ellipse(a=300.0, b=150.0)
    e1 = Ellipse(a=300.0, b=150.0, rotation=0.5)
    g = np.linspace(-3, 3, 13)
    np.testing.assert_allclose(e1.r(g + 0.5), e0.r(g), rtol=1e-12)


def test_curvature_circle_and_ellipse_vertices():
    assert np.allclose(Circle(radius=50.0).curvature(np.linspace(-3, 3, 7)), 1 / 50.0)
    e = Ellipse(a=300.0, b=150.0)
    assert e.curvature(0.0) == pytest.approx(300.0 / 150.0**2)
    assert e.curvature(math.pi / 2) == pytest.approx(150.0 / 300.0**2)


@pytest.mark.parametrize("kw", [{"radius": 0.0}, {"radius": -1.0}, {"radius": math.nan}])
def test_circle_rejects(kw):
    with pytest.raises(ValueError, match="radius"):
        Circle(**kw)


def test_lame_rejects_small_exponent():
    with pytest.raises(ValueError, match="n must"):
        Lame(a=1.0, b=1.0, n=1.9)
