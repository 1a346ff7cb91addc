"""The vector batch path against the scalar path: same statuses, same events, same metrics.

Every case runs the same random batch twice through :func:`simulate` (``record=False``), once
on the vector path and once with ``GLASS_GUIDANCE_VECTOR=off``, and compares every metric
column. The two differ only by the last bits of the elementary functions, so event times agree
to ~1e-12 s and the other metrics to ~1e-12 relative.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from glass_guidance import Circle, Glass, Kinematic, simulate
from glass_guidance.geometry import Ellipse, Lame
from glass_guidance.geometry.kernels import CIRCLE, ELLIPSE
from glass_guidance.sim import simulate_packed
from glass_guidance.sim import vector as vec
from glass_guidance.sim.layout import METRIC_NAMES
from glass_guidance.sim.vector_lanes import _CIRCLE, _ELLIPSE
from glass_guidance.vehicles import CourseLoop

TIME_TOL = 1e-9  # s; measured ~5e-13
REL_TOL = 1e-9


def _starts(n, seed, r_min=20.0, r_max=600.0):
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(r_min**2, r_max**2, n))
    a = rng.uniform(-math.pi, math.pi, n)
    return np.c_[r * np.cos(a), r * np.sin(a)], rng.uniform(-math.pi, math.pi, n)


def _both(monkeypatch, law, veh, n=600, seed=1, t_final=40.0, dt=0.05, tube=0.5, **kw):
    pos, crs = _starts(n, seed)
    monkeypatch.setenv("GLASS_GUIDANCE_VECTOR", "on")
    fast = simulate(law, veh, pos, crs, t_final=t_final, dt=dt, tube=tube, record=False, **kw)
    monkeypatch.setenv("GLASS_GUIDANCE_VECTOR", "off")
    slow = simulate(law, veh, pos, crs, t_final=t_final, dt=dt, tube=tube, record=False, **kw)
    monkeypatch.delenv("GLASS_GUIDANCE_VECTOR")
    return fast, slow


def _assert_same(fast, slow):
    assert fast.info.extra["path"] == "vector"
    assert slow.info.extra["path"] == "scalar"
    a, b = fast.metrics, slow.metrics
    assert list(a["status"]) == list(b["status"])
    for col in METRIC_NAMES:
        x, y = a[col].to_numpy(), b[col].to_numpy()
        assert np.array_equal(np.isnan(x), np.isnan(y)), col
        ok = ~np.isnan(x)
        tol = TIME_TOL if col.endswith("time_s") else REL_TOL * np.maximum(1.0, np.abs(y[ok]))
        assert np.all(np.abs(x[ok] - y[ok]) <= tol), (col, np.max(np.abs(x[ok] - y[ok])))
    return a


def test_the_lane_kernels_know_the_curve_kinds():
    assert (_CIRCLE, _ELLIPSE) == (CIRCLE, ELLIPSE)


def test_benchmark_course_loop_matches_the_scalar_path(monkeypatch):
    law = Glass(Circle(radius=200.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    fast, slow = _both(monkeypatch, law, veh, n=2000, t_final=60.0)
    a = _assert_same(fast, slow)
    assert fast.info.extra["scalar_runs"] == int((a["status"] != "ok").sum())
    assert np.isfinite(a["tube_entry_time_s"]).mean() > 0.9  # the comparison has events


def test_results_do_not_depend_on_threads_or_batching(monkeypatch):
    law = Glass(Circle(radius=200.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    pos, crs = _starts(101, 3)  # not a multiple of the block
    kw = dict(t_final=20.0, dt=0.05, tube=0.5, record=False)
    monkeypatch.setenv("GLASS_GUIDANCE_VECTOR", "on")
    whole = simulate(law, veh, pos, crs, **kw).metrics
    s0 = np.array([veh.initial_state(p, c, c) for p, c in zip(pos, crs, strict=True)])
    parts = [simulate_packed(Glass, CourseLoop, law.params(), law.curve.params(), veh.params(),
                             s0[a:b], 0.5, 20.0, 0.05, speed=20.0, threads=t).metrics
             for a, b, t in ((0, 7, 1), (7, 101, 2))]
    joined = np.vstack([p[list(METRIC_NAMES)].to_numpy() for p in parts])
    assert np.array_equal(whole[list(METRIC_NAMES)].to_numpy(), joined, equal_nan=True)


@pytest.mark.slow
@pytest.mark.parametrize("options", [
    dict(feedforward=True),
    dict(feedforward=True, tau_filter=0.1),
    dict(wind=(3.0, -2.0)),
], ids=["feedforward", "filter", "wind"])
def test_course_loop_variants_match(monkeypatch, options):
    law = Glass(Circle(radius=150.0, center=(10.0, -20.0)), k=0.03, direction=-1)
    veh = CourseLoop(speed=18.0, k_chi=20.0, omega_max=0.6, **options)
    _assert_same(*_both(monkeypatch, law, veh, dt=0.02))


@pytest.mark.slow
def test_kinematic_on_an_ellipse_matches(monkeypatch):
    law = Glass(Ellipse(a=250.0, b=120.0, rotation=math.radians(30.0)), k=0.02)
    _assert_same(*_both(monkeypatch, law, Kinematic(speed=15.0), dt=0.02))


@pytest.mark.slow
def test_course_loop_on_an_ellipse_matches(monkeypatch):
    law = Glass(Ellipse(a=250.0, b=120.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    _assert_same(*_both(monkeypatch, law, veh))


@pytest.mark.slow
def test_a_batch_of_circles_and_ellipses_runs_by_kind(monkeypatch):
    circle = Glass(Circle(radius=200.0), k=0.02)
    ellipse = Glass(Ellipse(a=250.0, b=120.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    pos, crs = _starts(90, 5)
    s0 = np.array([veh.initial_state(p, c, c) for p, c in zip(pos, crs, strict=True)])
    cp = np.array([(circle if i % 3 else ellipse).curve.params() for i in range(90)])
    out = {}
    for mode in ("on", "off"):
        monkeypatch.setenv("GLASS_GUIDANCE_VECTOR", mode)
        out[mode] = simulate_packed(Glass, CourseLoop, circle.params(), cp, veh.params(), s0,
                                    0.5, 30.0, 0.05, speed=20.0)
    _assert_same(out["on"], out["off"])
    alone = simulate(ellipse, veh, pos[::3], crs[::3], t_final=30.0, dt=0.05, tube=0.5,
                     record=False).metrics
    assert np.allclose(out["on"].metrics["tube_entry_time_s"].to_numpy()[::3],
                       alone["tube_entry_time_s"].to_numpy(), rtol=0, atol=1e-12,
                       equal_nan=True)


def _plan_key(law_type, veh_type, lp, cp, vp, n=4):
    # the one vector key the plan gives n runs of packed rows lp, cp, vp
    from glass_guidance.sim.kernel import RunInputs
    from glass_guidance.sim.simulate import _batch_key

    lp, cp, vp = (np.tile(rows, (n, 1)) for rows in (lp, cp, vp))
    runs = RunInputs(*(np.zeros((n, 1)) for _ in RunInputs._fields))._replace(
        lp=lp, cp=cp, vp=vp, noise_std=np.zeros(n))
    plan, why = vec.vector_plan(_batch_key(law_type, veh_type, vp), _FakeOpts(), runs)
    assert plan is not None, why
    (vkey,) = plan.values()
    return vkey


def _plan_flags(law, veh):
    vkey = _plan_key(type(law), type(veh), law.params(), law.curve.params(), veh.params())
    return vkey.read_rate, vkey.filtered, vkey.law_dir is not None, vkey.calm


class _FakeOpts:
    do_rec = False
    rate_native = False
    naux = 0
    ideal = False
    n_steps = 10**6  # big enough for the auto mode


def test_the_plan_leaves_out_what_no_run_reads():
    # the law's rate is computed only for a vehicle that reads it (feed-forward without a
    # filter, ideal kinematics) or a curve other than a circle; the filter only if a run has one
    circle = Glass(Circle(radius=200.0), k=0.02)
    ellipse = Glass(Ellipse(a=250.0, b=120.0), k=0.02)
    # (the third flag: the direction forms, for a circle, no rate read and no filter; the
    # fourth: calm air, the ground speed read from the pose)
    assert _plan_flags(circle, CourseLoop(speed=20.0)) == (False, False, True, True)
    assert _plan_flags(circle, CourseLoop(speed=20.0, wind=(3.0, 1.0))) == (
        False, False, True, False)
    assert _plan_flags(circle, CourseLoop(speed=20.0, feedforward=True)) == (
        True, False, False, True)
    assert _plan_flags(circle, CourseLoop(speed=20.0, feedforward=True, tau_filter=0.1)) == (
        False, True, False, True)
    assert _plan_flags(ellipse, CourseLoop(speed=20.0)) == (True, False, False, True)
    assert _plan_flags(circle, Kinematic(speed=20.0)) == (True, False, False, True)
    assert _plan_flags(circle, Kinematic(speed=20.0, wind=(0.0, 2.0)))[3] is False


def test_the_direction_forms_give_the_angle_forms_rates():
    # GLASS's command about a circle as a direction, and the course loop's rates from it,
    # against the angle forms (atan_exp's course, wrap of the heading error), over random
    # states on both sides of the curve, both directions and both signs of the law
    import numba as nb

    from glass_guidance.sim import vector_lanes as vl

    @nb.njit(error_model="numpy")
    def both(k, s, sgn, r, px, py, chi, v, kchi, wmax, wx, wy, out):
        for i in range(px.size):
            lp = (k, s[i], sgn[i], 0.0, 0.0, 0.0, 0.0, 0.0)
            cp = (0.0, 0.0, 0.0, 0.0, r, r, 2.0, 0.0)
            vp = (v, kchi, wmax, 0.0, 0.0, wx, wy, 0.0)
            d, g, e, r1, r2 = vl.circle_polar(cp, px[i], py[i])
            chi_d, rate = vl.glass_lane(lp, d, g, e, r1, r2, chi[i], v, False, True, False)
            a = vl.course_loop_lane(vp, px[i], py[i], chi[i], 0.0, chi_d, rate, False)
            ux, uy = vl.glass_round_direction(lp, px[i], py[i], e)
            sn, cs = vl.course_loop_heading(vp, px[i], py[i], chi[i], 0.0)
            b = vl.course_loop_direction_lane(vp, px[i], py[i], chi[i], 0.0, sn, cs, ux, uy)
            for m in range(6):
                out[i, 0, m] = a[m]
                out[i, 1, m] = b[m]

    rng = np.random.default_rng(7)
    n = 20000
    rad = 200.0 * np.exp(rng.uniform(-3.0, 1.5, n))  # inside and outside the 200 m circle
    ang = rng.uniform(-np.pi, np.pi, n)
    px, py = rad * np.cos(ang), rad * np.sin(ang)
    chi = rng.uniform(-40.0, 40.0, n)
    s, sgn = rng.choice([-1.0, 1.0], n), rng.choice([-1.0, 1.0], n)
    # and at the heading error's branch cut: far outside on the x axis heading away, where
    # the command is a half turn (the angle form wraps it to −π: so must the direction form)
    px[:4], py[:4], chi[:4], s[:4], sgn[:4] = 2100.0, 0.0, 0.0, [1, -1, 1, -1], 1.0
    out = np.empty((n, 2, 6))
    both(0.02, s, sgn, 200.0, px, py, chi, 20.0, 2.0, 1e9, 3.0, -1.0, out)
    a, b = out[:, 0], out[:, 1]
    assert np.array_equal(a[:, [0, 1, 3]], b[:, [0, 1, 3]])  # the same sine and cosine
    # the turn rate k_chi · (heading error): the two errors agree to rounding (the gain of 2
    # and the unreachable limit keep it unsaturated, so every error is compared)
    assert np.max(np.abs(a[:, 2] - b[:, 2])) <= 2.0 * 4e-15 * np.pi
    assert np.array_equal(a[:, 5], b[:, 5])


def test_a_batch_mixing_filters_and_feedforward_matches(monkeypatch):
    # one batch whose runs differ in τ and feed-forward: the general lane (rate read, filter
    # selected per lane) against the scalar path
    law = Glass(Circle(radius=200.0), k=0.02)
    vehs = [CourseLoop(speed=20.0, k_chi=20.0, omega_max=0.5, feedforward=ff, tau_filter=tau)
            for ff, tau in ((False, 0.0), (True, 0.0), (True, 0.2), (False, 0.2))]
    pos, crs = _starts(64, 7)
    s0 = np.array([vehs[i % 4].initial_state(p, c, c)
                   for i, (p, c) in enumerate(zip(pos, crs, strict=True))])
    vp = np.array([vehs[i % 4].params() for i in range(64)])
    out = {}
    for mode in ("on", "off"):
        monkeypatch.setenv("GLASS_GUIDANCE_VECTOR", mode)
        out[mode] = simulate_packed(Glass, CourseLoop, law.params(), law.curve.params(), vp,
                                    s0, 0.5, 30.0, 0.02, speed=20.0)
    _assert_same(out["on"], out["off"])


def test_a_heading_leaving_the_trig_range_at_the_last_step_goes_scalar(monkeypatch):
    # starts turned so that the heading passes TRIG_LIMIT (1e6 rad) within the one step: the
    # call-free sine and cosine give NaN rates at the last step end, which reach no state; the
    # lanes must still go to the scalar path (whose libm has no such limit), not end ok
    x0, h = 30.0, 2.0 * math.atan(math.exp(0.02 * (30.0 - 200.0)))
    delta = 1e6 + np.linspace(0.05, 0.95, 8) * 4.4e-4 - (h + 0.0013211819379491396)
    pos = np.c_[x0 * np.cos(delta), x0 * np.sin(delta)]
    law = Glass(Circle(radius=200.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=20.0, omega_max=1e9)
    out = {}
    for mode in ("on", "off"):
        monkeypatch.setenv("GLASS_GUIDANCE_VECTOR", mode)
        out[mode] = simulate(law, veh, pos, h + delta, t_final=0.05, dt=0.05, tube=0.5,
                             record=False)
    assert out["on"].info.extra["scalar_runs"] == 8
    _assert_same(out["on"], out["off"])


def _packed_pair(monkeypatch, lp, vp, n=200, t_final=30.0):
    # both paths on packed rows the dataclasses would not build (simulate_packed's caller's)
    law = Glass(Circle(radius=200.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=20.0, omega_max=0.5)
    pos, crs = _starts(n, 5)
    s0 = np.array([veh.initial_state(p, c, c) for p, c in zip(pos, crs, strict=True)])
    out = {}
    for mode in ("on", "off"):
        monkeypatch.setenv("GLASS_GUIDANCE_VECTOR", mode)
        out[mode] = simulate_packed(Glass, CourseLoop, np.tile(lp, (n, 1)),
                                    law.curve.params(), np.tile(vp, (n, 1)), s0, 0.5, t_final,
                                    0.05, speed=20.0)
    monkeypatch.delenv("GLASS_GUIDANCE_VECTOR")
    return out["on"], out["off"]


def test_packed_rows_outside_the_forms_assumptions_match_the_scalar_path(monkeypatch):
    law = Glass(Circle(radius=200.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=20.0, omega_max=0.5)
    # a negative airspeed: the ground speed of a calm batch is |V|, not V
    vp = veh.params().copy()
    vp[0] = -vp[0]
    _assert_same(*_packed_pair(monkeypatch, law.params(), vp))
    # a direction or sign other than ±1: the angle form, which takes any value
    for slot, value in ((1, 0.5), (1, 0.0), (2, 0.5)):
        lp = law.params().copy()
        lp[slot] = value
        assert _plan_direct(lp, veh.params()) is False
        _assert_same(*_packed_pair(monkeypatch, lp, veh.params()))
    assert _plan_direct(law.params(), veh.params()) is True


def _plan_direct(lp, vp):
    return _plan_key(Glass, CourseLoop, lp, Circle(radius=200.0).params(), vp).law_dir is not None


def test_auto_sends_only_big_batches_to_the_vector_path(monkeypatch):
    # below AUTO_MIN_RUN_STEPS the vector integrator's compile would not pay: the scalar path
    # runs it, says why, and gives the same metrics
    law = Glass(Circle(radius=200.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    monkeypatch.setenv("GLASS_GUIDANCE_VECTOR", "auto")
    steps = 400  # t_final 20 s at dt 0.05 s
    small = -(-vec.AUTO_MIN_RUN_STEPS // (steps + 1)) - 1
    pos, crs = _starts(small + 1, 11)
    kw = dict(t_final=20.0, dt=0.05, tube=0.5, record=False)
    below = simulate(law, veh, pos[:small], crs[:small], **kw)
    assert below.info.extra["path"] == "scalar"
    assert "small batch" in below.info.extra["why_scalar"]
    at = simulate(law, veh, pos, crs, **kw)
    assert at.info.extra["path"] == "vector"
    x = at.metrics["tube_entry_time_s"].to_numpy()[:small]
    y = below.metrics["tube_entry_time_s"].to_numpy()
    assert np.array_equal(np.isnan(x), np.isnan(y))
    assert np.nanmax(np.abs(x - y)) <= TIME_TOL


def test_runs_that_stop_early_get_the_scalar_status(monkeypatch):
    # the paper's printed sign diverges: the runs end on the vector path's stop conditions and
    # are handed to the scalar path, which names the status
    law = Glass(Circle(radius=200.0), k=0.02, paper_sign=True)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    fast, slow = _both(monkeypatch, law, veh, n=64, t_final=200.0)
    a = _assert_same(fast, slow)
    assert fast.info.extra["scalar_runs"] == int((a["status"] != "ok").sum()) > 0


@pytest.mark.parametrize("why, make", [
    ("recording", lambda: dict(record=True)),
    ("measurement noise", lambda: dict(record=False, noise_std=0.1, noise_seed=1)),
])
def test_options_the_vector_path_does_not_cover_run_scalar(why, make):
    law = Glass(Circle(radius=200.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    res = simulate(law, veh, [[400.0, 0.0], [0.0, 300.0]], t_final=2.0, **make())
    assert res.info.extra["path"] == "scalar" and res.info.extra["why_scalar"] == why


def test_glass_correcting_a_known_wind_runs_scalar():
    # the lane kernel is the calm-air GLASS: a law that corrects for a wind must not use it
    law = Glass(Circle(radius=200.0), k=0.02, wind=(3.0, 1.0))
    res = simulate(law, CourseLoop(speed=20.0), [[400.0, 0.0], [0.0, 300.0]], t_final=2.0,
                   record=False)
    assert res.info.extra["path"] == "scalar" and "wind" in res.info.extra["why_scalar"]


def test_a_lame_curve_runs_scalar():
    law = Glass(Lame(a=200.0, b=150.0, n=4.0), k=0.02)
    res = simulate(law, Kinematic(speed=20.0), [[400.0, 0.0], [0.0, 300.0]], t_final=2.0,
                   record=False)
    assert res.info.extra["path"] == "scalar"
    assert "Lam" in res.info.extra["why_scalar"]


def test_a_law_without_a_lane_kernel_runs_scalar():
    from glass_guidance.laws import Lyapunov

    law = Lyapunov(Circle(radius=200.0))
    res = simulate(law, Kinematic(speed=20.0), [[400.0, 0.0], [0.0, 300.0]], t_final=2.0,
                   record=False)
    assert res.info.extra["path"] == "scalar"


def test_the_block_loops_are_simd():
    law = Glass(Circle(radius=200.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    simulate(law, veh, [[400.0, 0.0], [0.0, 300.0]], t_final=1.0, record=False)
    run_blocks = vec.block_kernel(vec.VectorKey(
        *_lanes_of(law, veh), stage_rate=False, ideal=False, n_law=3, n_vehicle=7))
    module = run_blocks.py_func.__globals__
    import numba as nb
    from numba import types

    # compiled here, with its own options (it is Numba-inlined into the cached run_blocks; a
    # function loaded from the compile cache has no assembly to inspect)
    options = {k: v for k, v in module["run_block"].targetoptions.items() if k != "nopython"}
    run_block = nb.njit(**options)(module["run_block"].py_func)
    sig = (types.float64[::1], types.int64, types.float64, types.float64)
    run_block.compile(sig)
    asm = run_block.inspect_asm(sig)
    # the law's square roots and divisions run on packed registers
    assert re.search(r"vsqrtpd\s[^\n]*%[yz]mm", asm)
    assert re.search(r"vdivpd\s[^\n]*%[yz]mm", asm)


def _lanes_of(law, veh):
    from glass_guidance.sim import vector_lanes as vl

    rhs = vl.LANES["glass_guidance.vehicles.planar.course_loop_rhs"]
    return (vl.LANES["glass_guidance.laws.glass.glass_kernel"], rhs[2], rhs[1],
            vl.POLAR_LANES[CIRCLE])
