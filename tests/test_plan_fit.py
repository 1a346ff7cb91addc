"""Standoff-curve fit around footprints: the rectangle acceptance test, rotation equivariance,
the closed-form best circle and the distance helper against shapely."""

from __future__ import annotations

import math

import numpy as np
import pytest

shapely = pytest.importorskip("shapely")
from shapely.affinity import rotate, translate  # noqa: E402
from shapely.geometry import Polygon  # noqa: E402

from glass_guidance.planning.fit import (  # noqa: E402
    fit_standoff_curve,
    signed_distance,
)

D, V, W = 10.0, 5.0, 1.0
RECT = np.array([[-20.0, -10.0], [20.0, -10.0], [20.0, 10.0], [-20.0, 10.0]])


def _samples(curve, n=10_000):
    g = np.linspace(-math.pi, math.pi, n, endpoint=False)
    r = curve.r(g)
    return curve.center[0] + r * np.cos(g), curve.center[1] + r * np.sin(g), g


def _shapely_distance(x, y, poly):
    return shapely.distance(shapely.points(x, y), poly)


@pytest.fixture(scope="module")
def rect_fit():
    return fit_standoff_curve(RECT, D, V / W)


def test_rectangle_acceptance(rect_fit):
    curve = rect_fit.curve
    x, y, g = _samples(curve)
    d = _shapely_distance(x, y, Polygon(RECT))
    assert d.min() >= D - 0.01                       # every sample at least D (1 cm)
    assert d.max() - D < 1.5                         # largest excess over D
    # path length by an independent sum of chords, against the best circle's closed form
    path = float(np.sum(np.hypot(np.diff(x, append=x[0]), np.diff(y, append=y[0]))))
    circle_path = 2 * math.pi * (math.hypot(20.0, 10.0) + D)
    assert circle_path == pytest.approx(203.3, abs=0.05)
    assert path <= 0.92 * circle_path
    # radius of curvature from the curve's own closed form (not the fit's sampler)
    kappa = curve.curvature(g)
    assert np.all(kappa >= 0)                       # convex (0 at the axes' ends for n > 2)
    assert 1.0 / kappa.max() >= V / W * (1 - 1e-6)
    assert rect_fit.status == "ok"
    assert curve.name == "lame" and curve.n > 2


def test_best_circle_closed_form(rect_fit):
    c = rect_fit.circle
    assert c.radius == pytest.approx(math.hypot(20.0, 10.0) + D, rel=1e-9)
    assert np.allclose(c.center, (0.0, 0.0), atol=1e-9)
    x, y, _ = _samples(c, 4000)
    d = _shapely_distance(x, y, Polygon(RECT))
    assert d.min() == pytest.approx(D, abs=1e-4)
    assert d.max() - D == pytest.approx(12.36, abs=0.01)
    assert rect_fit.circle_metrics.max_excess_m == pytest.approx(d.max() - D, abs=1e-3)


@pytest.mark.parametrize("shift", [(120.0, -45.0), (500_120.0, 4_499_955.0)])  # UTM-like
def test_rotated_rectangle_gives_the_rotated_curve(rect_fit, shift):
    ang = 37.0
    poly = translate(rotate(Polygon(RECT), ang, origin=(0, 0)), *shift)
    verts = np.asarray(poly.exterior.coords)  # with its closing vertex
    fit = fit_standoff_curve(verts, D, V / W)
    ref = rect_fit.curve
    c = fit.curve
    assert type(c) is type(ref)
    assert c.a == pytest.approx(ref.a, rel=1e-3) and c.b == pytest.approx(ref.b, rel=1e-3)
    assert c.n == pytest.approx(ref.n, rel=1e-2)
    th = math.radians(ang)
    exp_c = (math.cos(th) * ref.center[0] - math.sin(th) * ref.center[1] + shift[0],
             math.sin(th) * ref.center[0] + math.cos(th) * ref.center[1] + shift[1])
    assert np.allclose(c.center, exp_c, atol=1e-3)
    dr = math.remainder(c.rotation - ref.rotation - th, math.pi)
    assert abs(dr) < 1e-3
    # the reference curve's points, moved, lie on the fitted curve
    x, y, _ = _samples(ref, 2000)
    xr = math.cos(th) * x - math.sin(th) * y + shift[0]
    yr = math.sin(th) * x + math.cos(th) * y + shift[1]
    assert np.max(np.abs(c.error(xr, yr))) < 0.01


def test_curvature_limit_is_respected_when_it_binds():
    rmin = 12.0  # above the free Lamé fit's 6.5 m corner radius: the constraint binds
    fit = fit_standoff_curve(RECT, D, rmin)
    _, _, g = _samples(fit.curve)
    assert 1.0 / fit.curve.curvature(g).max() >= rmin * (1 - 1e-6)
    assert fit.metrics.min_distance_m >= D - 1e-3
    # a tighter limit cannot give a better curve than the free fit
    free = fit_standoff_curve(RECT, D, 5.0)
    assert fit.metrics.max_excess_m >= free.metrics.max_excess_m - 1e-3


def test_signed_distance_matches_shapely():
    rng = np.random.default_rng(3)
    hexagon = np.array([[math.cos(t) * 7 + 2, math.sin(t) * 4 - 1]
                        for t in np.linspace(0, 2 * math.pi, 7)[:-1]])
    pts = rng.uniform(-20, 20, size=(500, 2))
    d = signed_distance(pts[:, 0], pts[:, 1], hexagon)
    poly = Polygon(hexagon)
    ref = _shapely_distance(pts[:, 0], pts[:, 1], poly)
    inside = shapely.contains_xy(poly, pts[:, 0], pts[:, 1])
    assert np.allclose(d[~inside], ref[~inside], atol=1e-9)
    assert np.all(d[inside] < 0)
    ref_in = shapely.distance(shapely.points(pts[inside]), poly.exterior)
    assert np.allclose(-d[inside], ref_in, atol=1e-9)


def test_bad_arguments():
    with pytest.raises(ValueError, match="standoff"):
        fit_standoff_curve(RECT, 0.0, 5.0)
    with pytest.raises(ValueError, match="min_radius"):
        fit_standoff_curve(RECT, 10.0, -1.0)


def test_signed_distance_non_convex_matches_shapely():
    ell = np.array([[0, 0], [40, 0], [40, 15], [15, 15], [15, 35], [0, 35]], float)
    rng = np.random.default_rng(5)
    pts = rng.uniform(-15, 55, size=(800, 2))
    poly = Polygon(ell)
    d = signed_distance(pts[:, 0], pts[:, 1], ell)
    inside = shapely.contains_xy(poly, pts[:, 0], pts[:, 1])
    ref = shapely.distance(shapely.points(pts), poly.exterior)
    assert np.allclose(np.abs(d), ref, atol=1e-9)
    assert np.array_equal(d < 0, inside)


def test_l_shape_fit_keeps_standoff_to_the_footprint():
    ell = np.array([[0, 0], [40, 0], [40, 15], [15, 15], [15, 35], [0, 35]], float)
    fit = fit_standoff_curve(ell, D, V / W)
    x, y, g = _samples(fit.curve)
    d = _shapely_distance(x, y, Polygon(ell))
    assert d.min() >= D - 0.01
    assert 1.0 / fit.curve.curvature(g).max() >= V / W * (1 - 1e-6)
    assert fit.metrics.max_excess_m <= fit.circle_metrics.max_excess_m
    assert fit.metrics.path_length_m <= fit.circle_metrics.path_length_m
