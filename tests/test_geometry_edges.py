"""Geometry at its edges: Lamé curves of any exponent, points at and next to the centre.

The Lamé reference is exact: for an integer exponent n and the float values c, s of cos θ and
sin θ, r^-n = |c/a|^n + |s/b|^n and its θ-derivatives are rationals, evaluated here in integer
arithmetic and rounded once; the kernel evaluates a different (factored) form in floats.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from glass_guidance.geometry import Circle, Ellipse, Lame
from glass_guidance.geometry import kernels as gk
from glass_guidance.laws import LAWS
from glass_guidance.sim import initial_states, simulate
from glass_guidance.sim import kernel as sim_kernel
from glass_guidance.vehicles import Kinematic

EPS = np.finfo(float).eps


def lame_reference(a: int, b: int, n: int, theta: float) -> tuple[float, float, float]:
    """r, r', r'' [m, m/rad, m/rad²] of the Lamé polar form with integer a, b, n, exactly.

    With c = pc/q, s = ps/q (q a power of two), C = |pc| b and S = |ps| a, every term of
    F = r^-n, F' and F'' carries the common factor (a b q)^-n, which cancels in r'/r = −F'/(nF)
    and r''/r = ((n+1) F'^2 − n F F'') / (n F)^2: both are ratios of (big) integers.
    """
    pc, qc = math.cos(theta).as_integer_ratio()
    ps, qs = math.sin(theta).as_integer_ratio()
    q = max(qc, qs)
    pc, ps = pc * (q // qc), ps * (q // qs)
    big_c, big_s = abs(pc) * b, abs(ps) * a
    sc, ss = (pc > 0) - (pc < 0), (ps > 0) - (ps < 0)
    cn2, sn2 = big_c ** (n - 2), big_s ** (n - 2)
    f0 = cn2 * big_c * big_c + sn2 * big_s * big_s
    # u = c/a, u' = -s/a, w = s/b, w' = c/b, each times a b q
    f1 = n * (-cn2 * big_c * sc * (ps * b) + sn2 * big_s * ss * (pc * a))
    f2 = n * (n - 1) * (cn2 * (ps * b) ** 2 + sn2 * (pc * a) ** 2) - n * f0
    lead = max(big_c, big_s)
    r = (a * b * q / lead) * math.exp(-math.log(f0 / lead**n) / n)  # f0/lead^n in [1, 2]
    r1 = -r * (f1 / f0) / n
    r2 = r * (((n + 1) * f1 * f1 - n * f2 * f0) / (n * n * f0 * f0))
    return r, r1, r2


def _angles(a: float, b: float, count: int) -> np.ndarray:
    """``count`` generic angles plus the axes and the bounding-box corner directions."""
    corner = math.atan2(b, a)
    special = [0.0, math.pi / 2, -math.pi / 2, math.pi, corner, math.pi - corner, -corner,
               corner + 1e-9, corner - 3e-4, corner + 0.05]
    return np.concatenate([np.linspace(-math.pi, math.pi, count, endpoint=False) + 0.0123,
                           special])


@pytest.mark.parametrize("n", [2, 4, 10, 46, 107, 500, 10000])
@pytest.mark.parametrize(("a", "b"), [(200, 100), (150, 300)])
def test_lame_matches_exact_reference_for_every_exponent(n, a, b):
    gam = _angles(a, b, 8 if n >= 10000 else 40)
    got = np.array(Lame(a=float(a), b=float(b), n=float(n)).radius_derivatives(gam))
    ref = np.array([lame_reference(a, b, n, g) for g in gam]).T
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got[0], ref[0], rtol=8 * EPS)
    # derivatives relative to their size or to r (where they pass through 0); r''
    # is ill-conditioned in θ by a factor ~ n near the corners
    tol = 32 * EPS * max(1.0, n / 16)
    for i in (1, 2):
        err = np.abs(got[i] - ref[i]) / (np.abs(ref[i]) + ref[0])
        assert err.max() < tol, (i, err.max())


@pytest.mark.parametrize("n", [46.5, 107.25, 3.3, 1e3 + 0.5])
def test_lame_fractional_exponent_matches_finite_differences(n):
    lame = Lame(a=300.0, b=150.0, n=n, rotation=0.4, center=(10.0, -5.0))
    corner = math.atan2(150.0, 300.0) + 0.4
    g = np.linspace(-3.0, 3.0, 61)
    g = g[np.abs(np.angle(np.exp(1j * (g[:, None] - corner - np.array([0, np.pi]))))).min(1)
          > 0.1]  # off the corners, where r''' ~ n² makes differences useless
    r, r1, r2 = lame.radius_derivatives(g)
    h = 1e-4
    fd1 = (lame.r(g + h) - lame.r(g - h)) / (2 * h)
    fd2 = (lame.r(g + h) - 2 * r + lame.r(g - h)) / h**2
    np.testing.assert_allclose(r1, fd1, atol=1e-5 * r.max())
    np.testing.assert_allclose(r2, fd2, atol=1e-3 * r.max())


@pytest.mark.parametrize("n", [1e6, 1e12, 1e100, 1e300])
def test_huge_exponent_tends_to_the_rectangle(n):
    a, b = 300.0, 150.0
    lame = Lame(a=a, b=b, n=n)
    g = np.linspace(-3.1, 3.1, 157)
    c, s = np.cos(g), np.sin(g)
    x_side = np.abs(c) * b > np.abs(s) * a  # the ray leaves through x = ±a
    # the rectangle in polar form: a/|cos| with r'/r = tan, r''/r = 1 + 2 tan² (x sides)
    t = np.where(x_side, s / c, -c / s)
    rect = np.where(x_side, a / np.abs(c), b / np.abs(s))
    r, r1, r2 = lame.radius_derivatives(g)
    far = np.abs(np.arctan2(np.abs(s) * a, np.abs(c) * b) - math.pi / 4) > 0.02  # off corners
    rel = math.log(2.0) / n + 4 * EPS  # r = rect · (1 + q^n)^(-1/n), q <= 1
    np.testing.assert_allclose(r, rect, rtol=rel)
    np.testing.assert_allclose(r1[far], (rect * t)[far], rtol=1e-9)
    np.testing.assert_allclose(r2[far], (rect * (1 + 2 * t * t))[far], rtol=1e-9)
    assert np.all(np.isfinite(r)) and np.all(np.isfinite(r1))


@pytest.mark.parametrize("n", [2.0, 4.0, 46.0, 107.0, 500.0, 1e4, 1e5])
def test_lame_points_lie_on_curve_and_curve_is_convex(n):
    lame = Lame(a=200.0, b=100.0, n=n)
    g = np.linspace(-math.pi, math.pi, 2001)
    r, r1, r2 = lame.radius_derivatives(g)
    assert np.all(np.isfinite(r) & np.isfinite(r1) & np.isfinite(r2))
    x, y = r * np.cos(g), r * np.sin(g)
    with np.errstate(divide="ignore"):  # log|x/a| at x = 0 is -inf, whose power is 0
        lhs = np.logaddexp(n * np.log(np.abs(x) / 200.0), n * np.log(np.abs(y) / 100.0))
    np.testing.assert_allclose(lhs, 0.0, atol=8 * n * EPS)  # log(|x/a|^n + |y/b|^n) = 0
    # a superellipse with n >= 1 is convex: r² + 2r'² − r r'' >= 0
    kappa_num = r * r + 2 * r1 * r1 - r * r2
    assert np.all(kappa_num >= -1e-9 * (r * r + r1 * r1))
    assert np.all(lame.curvature(g) > -1e-12)


def test_lame_n2_is_the_ellipse_at_the_axes():
    g = np.array([0.0, math.pi / 2, math.pi, -math.pi / 2, 0.7])
    got = np.array(Lame(a=300.0, b=150.0, n=2.0).radius_derivatives(g))
    ref = np.array(Ellipse(a=300.0, b=150.0).radius_derivatives(g))
    np.testing.assert_allclose(got, ref, rtol=1e-13, atol=1e-10)


@pytest.mark.parametrize("n", [46.0, 107.0, 500.0])
def test_glass_flies_high_exponent_lame_curves(n):
    """Formerly ZeroDivisionError from n ≈ 46 on: the law now converges onto the curve."""
    law = LAWS["glass"](curve=Lame(a=300.0, b=150.0, n=n), k=0.05)
    res = simulate(law, Kinematic(speed=20.0), [600.0, 40.0], t_final=40.0, tube=0.5,
                   record=False)
    m = res.metrics.iloc[0]
    assert m["status"] == "ok"
    assert m["tube_entry_time_s"] < 40.0
    assert abs(m["final_error_m"]) < 0.5


# ----------------------------------------------------------------------------- the centre
def test_centre_fraction_is_the_simulators():
    assert sim_kernel.CENTRE_FRACTION == gk.CENTRE_FRACTION


@pytest.mark.parametrize("curve", [Circle(radius=200.0, center=(5.0, -3.0)),
                                   Ellipse(a=300.0, b=150.0, rotation=0.3),
                                   Lame(a=300.0, b=150.0, n=1e4, rotation=-0.2)],
                         ids=lambda c: c.name)
def test_at_centre_is_the_kernels_criterion(curve):
    cx, cy = curve.center
    g = np.linspace(-3.0, 3.0, 13)
    r = curve.r(g)
    for frac, expect in ((0.0, True), (1e-300, True), (0.999e-6, True), (1.001e-6, False),
                         (1e-3, False), (1.0, False)):
        x, y = cx + frac * r * np.cos(g), cy + frac * r * np.sin(g)
        assert np.all(curve.at_centre(x, y) == expect), frac


@pytest.mark.parametrize("name", sorted(LAWS.names()))
def test_every_law_commands_nan_at_the_centre_and_finite_next_to_it(name):
    cls = LAWS[name]
    law = cls(curve=Circle(radius=200.0, center=(10.0, 20.0)))
    x = np.array([10.0, 10.0 + 1e-300, 10.0, 10.0 + 1e-4, 10.0 + 1e-3, 450.0])
    y = np.array([20.0, 20.0, 20.0 - 1e-10, 20.0, 20.0, -250.0])
    for course in (None, np.full(6, 0.3)):
        cmd = law.command(x, y, course, 20.0)
        assert np.all(np.isnan(cmd.course[:4])) and np.all(np.isnan(cmd.course_rate[:4]))
        # outside the 1e-6 r disc the law is evaluated (the arcsine law may be infeasible)
        if name != "arcsine":
            assert np.all(np.isfinite(cmd.course[4:]))


def test_command_nan_inputs_give_nan_and_leave_the_rest_alone():
    law = LAWS["glass"](curve=Ellipse(a=300.0, b=150.0), k=0.02)
    x = np.array([450.0, math.nan, 450.0])
    y = np.array([-250.0, 0.0, -250.0])
    cmd = law.command(x, y, None, [20.0, 20.0, math.nan])
    assert np.isfinite(cmd.course[0]) and np.all(np.isnan(cmd.course[1:]))
    assert cmd.course[0] == law.command(450.0, -250.0, None, 20.0).course


@pytest.mark.parametrize("offset", [0.0, 1e-300, 1e-200, 1e-160, 1e-9, 1.9e-4])
def test_start_at_the_centre_is_a_value_error_not_a_crash(offset):
    law = LAWS["glass"](curve=Circle(radius=200.0))
    veh = Kinematic(speed=20.0)
    for fn in (lambda: simulate(law, veh, [offset, 0.0], t_final=1.0),
               lambda: initial_states(law, veh, [[450.0, -250.0], [0.0, offset]])):
        with pytest.raises(ValueError, match=r"^positions: start \d .*curve centre"):
            fn()


def test_start_just_outside_the_centre_disc_runs_and_says_where_it_went():
    law = LAWS["glass"](curve=Circle(radius=200.0))
    res = simulate(law, Kinematic(speed=20.0), [2.1e-4, 0.0], t_final=1.0, record=False)
    assert res.metrics["status"].iloc[0] in {"ok", "step-too-coarse", "reached-centre"}
    assert np.isfinite(res.metrics["initial_error_m"].iloc[0])


@pytest.mark.parametrize("off", [1e-300, 1e-170, 1e-100, 1.0, 1e160, 1e200])
def test_polar_state_range_has_no_under_or_overflow(off):
    cp = Circle(radius=200.0).params()
    for px, py in ((off, 0.0), (0.0, -off), (off, off)):
        d, g, e, r, _, _ = gk.polar_state(cp, px, py)
        assert d == pytest.approx(math.hypot(px, py), rel=1e-15)
        assert g == pytest.approx(math.atan2(py, px), rel=1e-15)
        assert e == d - r


def test_norm2_is_hypot_within_an_ulp_over_the_whole_range():
    from glass_guidance.geometry.kernels import norm2

    rng = np.random.default_rng(7)
    mag = 10.0 ** rng.uniform(-320, 308, 20_000)  # subnormal to near overflow
    xs = mag * rng.choice([-1.0, 1.0], mag.size)
    with np.errstate(over="ignore"):  # some products overflow to inf: hypot's inf case
        ys = xs * 10.0 ** rng.uniform(-20, 20, mag.size) * rng.choice([-1.0, 1.0], mag.size)
    ys[::7] = 0.0
    for x, y in zip(xs, ys, strict=True):
        want = math.hypot(x, y)
        got = norm2(x, y)
        if math.isinf(want):
            assert got == want
        else:
            assert abs(got - want) <= math.ulp(want), (x, y)
    for x, y in [(0.0, 0.0), (-0.0, 0.0), (math.inf, 1.0), (-math.inf, math.nan),
                 (math.nan, 2.0), (1e300, 1e300), (3e-300, 4e-300), (3.0, 4.0)]:
        assert norm2(x, y) == math.hypot(x, y) or (math.isnan(norm2(x, y))
                                                  and math.isnan(math.hypot(x, y)))
