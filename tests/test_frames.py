"""The NE/clockwise <-> ENU/CCW converter and its use at the edge of the autopilot laws."""

import math

import numpy as np
import pytest

from glass_guidance.core import frames
from glass_guidance.geometry import Circle
from glass_guidance.laws.l1_loiter import l1_loiter_accel_ne, l1_loiter_kernel
from glass_guidance.laws.npfg import Npfg, npfg_kernel, npfg_loiter_ne

RNG = np.random.default_rng(4)


def test_position_swap_and_inverse():
    x, y = RNG.normal(size=50), RNG.normal(size=50)
    n, e = frames.ne_from_enu(x, y)
    assert np.array_equal(n, y) and np.array_equal(e, x)
    x2, y2 = frames.enu_from_ne(n, e)
    assert np.array_equal(x2, x) and np.array_equal(y2, y)
    assert frames.ne_from_enu(3.0, 4.0) == (4.0, 3.0)


@pytest.mark.parametrize("chi_enu, chi_ne", [(0.0, math.pi / 2), (math.pi / 2, 0.0),
                                             (-math.pi / 2, -math.pi), (math.pi, -math.pi / 2)])
def test_course_cardinal_points(chi_enu, chi_ne):
    # East is 90 deg clockwise from North; North is CCW +90 deg from East
    assert frames.course_ne_from_enu(chi_enu) == pytest.approx(chi_ne, abs=1e-12)
    back = frames.course_enu_from_ne(chi_ne)
    assert math.isclose(float(frames.wrap_angle(back - chi_enu)), 0.0, abs_tol=1e-12)


def test_course_round_trip_and_seam():
    chi = np.concatenate([RNG.uniform(-10, 10, 200), [math.pi, -math.pi, math.pi / 2]])
    ne = frames.course_ne_from_enu(chi)
    assert np.all((ne >= -math.pi) & (ne < math.pi))
    back = frames.course_enu_from_ne(ne)
    assert np.allclose(frames.wrap_angle(back - chi), 0.0, atol=1e-12)
    # the course vector is the same physical direction in both frames
    vx, vy = np.cos(chi), np.sin(chi)
    vn, ve = frames.ne_from_enu(vx, vy)
    assert np.allclose(vn, np.cos(ne)) and np.allclose(ve, np.sin(ne))


def test_turn_rate_sign_matches_course_derivative():
    chi0, w, dt = 0.3, 0.2, 1e-6
    d_ne = frames.wrap_angle(frames.course_ne_from_enu(chi0 + w * dt)
                             - frames.course_ne_from_enu(chi0)) / dt
    assert d_ne == pytest.approx(frames.rate_ne_from_enu(w), rel=1e-6)
    assert frames.rate_enu_from_ne(frames.rate_ne_from_enu(w)) == w


def test_lateral_acceleration_and_direction():
    a = RNG.normal(size=10)
    assert np.array_equal(frames.lat_accel_right_from_left(a), -a)
    assert np.array_equal(frames.lat_accel_left_from_right(-a), a)
    assert frames.loiter_direction_ne_from_s(1.0) == -1.0   # CCW -> ArduPilot/PX4 -1
    assert frames.s_from_loiter_direction_ne(1.0) == -1.0   # clockwise -> s = -1


def test_cross_product_convention_of_a_ccw_orbit():
    # at (R, 0) flying north in ENU (a CCW orbit): ArduPilot's xtrack = u x v < 0 (not CW)
    un, ue = frames.ne_from_enu(1.0, 0.0)
    vn, ve = frames.ne_from_enu(0.0, 20.0)
    assert un * ve - ue * vn < 0.0


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_l1_on_orbit_gives_centripetal_accel_in_ne(direction):
    # ArduPilot frame: aircraft north of the centre on the circle, flying along dir
    R, V = 150.0, 18.0
    a, capture = l1_loiter_accel_ne(17.0, 0.75, direction, R, R, 0.0, 0.0, direction * V)
    assert a == pytest.approx(direction * V * V / R, rel=1e-12)
    assert capture == 0.0


def _packed(kern, period, damping, s):
    """The kernel's packed parameters in calm air (NPFG's layout carries its wind and limits)."""
    if kern is npfg_kernel:
        law = Npfg(curve=Circle(radius=1.0), direction=int(s), period=period, damping=damping)
        return law.params()
    return np.array([period, damping, s])


@pytest.mark.parametrize("s", [1.0, -1.0])
def test_l1_and_npfg_kernels_convert_at_the_edge(s):
    # library frame: on the circle at polar angle 0.7, flying tangentially in direction s
    R, V, g = 150.0, 18.0, 0.7
    cp = np.array([0.0, 5.0, -3.0, 0.0, R, R, 2.0])
    x, y = 5.0 + R * math.cos(g), -3.0 + R * math.sin(g)
    chi = g + s * math.pi / 2
    for kern in (l1_loiter_kernel, npfg_kernel):
        c, w = kern(_packed(kern, 17.0, 0.75, s), cp, x, y, chi, V, False)
        assert c == chi
        assert w == pytest.approx(s * V / R, rel=1e-9)   # CCW-positive turn rate


def test_npfg_bearing_points_at_the_path_far_away():
    # 10 km north of the centre (NE frame), bearing is straight at the path (south)
    _, bn, be = npfg_loiter_ne(10.0, 0.7071, 1.0, 100.0, 1e4, 0.0, 20.0, 0.0, 0.0)
    assert (bn, be) == pytest.approx((-1.0, 0.0), abs=1e-12)


@pytest.mark.parametrize("s", [1.0, -1.0])
def test_autopilot_kernels_equal_their_ne_core_at_random_states(s):
    # the library kernel must be exactly: swap to NE, dir = -s, core, omega = -a_right / V
    cp = np.array([0.0, 12.0, -7.0, 0.0, 180.0, 180.0, 2.0])
    for _ in range(200):
        x, y = RNG.uniform(-600, 600, 2)
        chi, v = RNG.uniform(-math.pi, math.pi), RNG.uniform(2.0, 30.0)
        an, ae = y - cp[2], x - cp[1]
        vn, ve = v * math.sin(chi), v * math.cos(chi)
        lp = np.array([RNG.uniform(5.0, 30.0), RNG.uniform(0.5, 1.2), s])
        a_l1, _ = l1_loiter_accel_ne(lp[0], lp[1], -s, cp[4], an, ae, vn, ve)
        a_np, _, _ = npfg_loiter_ne(lp[0], lp[1], -s, cp[4], an, ae, v, vn, ve)
        for kern, a in ((l1_loiter_kernel, a_l1), (npfg_kernel, a_np)):
            c, w = kern(_packed(kern, *lp), cp, x, y, chi, v, False)
            assert c == chi and w == pytest.approx(-a / v, rel=1e-12, abs=1e-15)
