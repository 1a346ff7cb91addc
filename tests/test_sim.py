import math

import numpy as np
import pytest

from glass_guidance.analysis.closed_form import (
    course_loop_bias,
    error_trajectory,
    tube_entry_time,
)
from glass_guidance.geometry import Circle, Ellipse, Lame
from glass_guidance.laws import Glass
from glass_guidance.sim import simulate
from glass_guidance.vehicles import CourseLoop, Kinematic

CIRCLE = Circle(radius=200.0)
CURVES = [CIRCLE, Ellipse(a=300.0, b=150.0, rotation=0.3, center=(10.0, 5.0)),
          Lame(a=300.0, b=150.0, n=4.0)]
# inside starts at d > |r'(γ)|: closer in, GLASS on a non-circular curve can be drawn to the
# centre (see test_centre_trap_is_reported)
STARTS = np.array([[120.0, -60.0], [450.0, -250.0], [-600.0, 300.0], [20.0, 110.0]])

# errata, Table 2 (ideal kinematics, eps = 0.05 m)
TABLE2 = {
    0.02: (22.956, 31.276), 0.04: (14.328, 22.641), 0.06: (11.689, 20.002),
    0.08: (10.444, 18.757), 0.10: (9.729, 18.042),
}
# errata, Table 3: authors' code with interpolated crossing (eps = 0.5 m)
TABLE3 = [((450.0, -250.0), 150.73, 25.969), ((450.0, -250.0), -119.27, 27.186),
          ((450.0, -250.0), 90.73, 26.356), ((50.0, -25.0), -20.15, 16.431),
          ((50.0, -25.0), 69.85, 17.272), ((50.0, -25.0), -80.15, 16.596)]


@pytest.mark.parametrize("curve", CURVES, ids=lambda c: type(c).__name__)
def test_tube_entry_matches_closed_form(curve):
    law = Glass(curve=curve, k=0.03)
    res = simulate(law, Kinematic(speed=20.0), STARTS, t_final=60.0, tube=0.05, record=False)
    e0 = res.metric("initial_error_m")
    t_ana = tube_entry_time(e0, 0.03, 20.0, 0.05)
    np.testing.assert_allclose(res.metric("tube_entry_time_s"), t_ana, atol=1e-3)
    assert (res.metrics["status"] == "ok").all()


@pytest.mark.parametrize("curve", CURVES, ids=lambda c: type(c).__name__)
def test_reduced_error_dynamics_and_monotone(curve):
    """Along ideal runs e(t) follows sinh(k e) = sinh(k e0) exp(-k V t) and is monotone."""
    k, v = 0.04, 15.0
    res = simulate(Glass(curve=curve, k=k, direction=-1), Kinematic(speed=v), STARTS,
                   t_final=40.0, tube=0.05, record=True)
    for i in range(len(STARTS)):
        ts = res.run(i)
        e = ts["e"]
        exact = error_trajectory(ts["t"], e[0], k, v)
        np.testing.assert_allclose(e, exact, atol=1e-6)
        de = np.diff(e)
        assert np.all(de * np.sign(e[0]) <= 1e-9), "error must decrease monotonically in |e|"
        assert np.all(np.sign(e[np.abs(e) > 1e-6]) == np.sign(e[0])), "no overshoot"


def test_cw_mirrors_ccw_trajectories():
    law_ccw = Glass(curve=CIRCLE, k=0.02, direction=1)
    law_cw = Glass(curve=CIRCLE, k=0.02, direction=-1)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    a = simulate(law_ccw, veh, [450.0, -250.0], [math.radians(90.73)], t_final=40.0, tube=0.5)
    b = simulate(law_cw, veh, [450.0, 250.0], [math.radians(-90.73)], t_final=40.0, tube=0.5)
    ra, rb = a.run(0), b.run(0)
    np.testing.assert_allclose(ra["x"], rb["x"], atol=1e-8)
    np.testing.assert_allclose(ra["y"], -rb["y"], atol=1e-8)
    np.testing.assert_allclose(ra["turn_rate"], -rb["turn_rate"], atol=1e-9)
    assert a.metric("tube_entry_time_s")[0] == pytest.approx(b.metric("tube_entry_time_s")[0],
                                                            abs=1e-9)


def test_table2_within_1ms():
    for k, (t_in, t_out) in TABLE2.items():
        res = simulate(Glass(curve=CIRCLE, k=k), Kinematic(speed=20.0),
                       [[45.0, -25.0], [450.0, -250.0]], t_final=40.0, tube=0.05, record=False)
        np.testing.assert_allclose(res.metric("tube_entry_time_s"), [t_in, t_out], atol=1e-3)


def test_table3_within_20ms_and_bias():
    law = Glass(curve=CIRCLE, k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    pos = np.array([p for p, _, _ in TABLE3])
    chi = np.radians([c for _, c, _ in TABLE3])
    res = simulate(law, veh, pos, chi, t_final=120.0, tube=0.5, record=False)
    np.testing.assert_allclose(res.metric("tube_entry_time_s"), [t for *_, t in TABLE3],
                               atol=0.02)
    # errata item 5: steady bias (V/r_d)/(k_chi k_G) without feed-forward
    bias = course_loop_bias(20.0, 200.0, 50.0, 0.02)
    assert bias == pytest.approx(0.09995, abs=1e-4)
    np.testing.assert_allclose(res.metric("final_error_m"), bias, rtol=1e-3)
    assert np.all(res.metric("peak_turn_rate_rad_s") <= 0.5 + 1e-12)
    sat = res.metric("saturated_fraction")
    assert np.all(sat[[1, 2, 4, 5]] > 0), "heading-mismatch rows start at the rate limit"
    assert np.all(sat[[0, 3]] == 0), "on-command rows never saturate"


def test_feedforward_removes_bias_and_enters_small_tube():
    law = Glass(curve=CIRCLE, k=0.02)
    pos = np.array([p for p, _, _ in TABLE3])
    chi = np.radians([c for _, c, _ in TABLE3])
    off = simulate(law, CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5), pos, chi,
                   t_final=120.0, tube=0.05, record=False)
    on = simulate(law, CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5, feedforward=True),
                  pos, chi, t_final=120.0, tube=0.05, record=False)
    # without feed-forward the error settles at +0.0999 m: outside starts never enter the 0.05 m
    # tube, inside starts cross it on their way to the bias and leave again
    assert np.all(np.isnan(off.metric("tube_entry_time_s")[:3]))
    assert np.all(np.isfinite(off.metric("tube_last_exit_time_s")[3:]))
    assert np.all(np.isnan(off.metric("tube_settle_time_s")))
    assert np.all(np.abs(on.metric("final_error_m")) < 1e-3)
    assert np.all(np.isfinite(on.metric("tube_entry_time_s")))


@pytest.mark.parametrize("ff", [False, True])
def test_filtered_course_loop_bias_matches_closed_form(ff):
    law = Glass(curve=CIRCLE, k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=3.0, omega_max=0.8, tau_filter=0.6, feedforward=ff)
    res = simulate(law, veh, [450.0, -250.0], t_final=200.0, tube=0.5, record=False)
    bias = course_loop_bias(20.0, 200.0, 3.0, 0.02, tau=0.6, feedforward=ff)
    assert res.metric("final_error_m")[0] == pytest.approx(bias, rel=1e-3)


def test_event_located_inside_step():
    """The entry time does not move with the step (it is not snapped to step boundaries)."""
    law = Glass(curve=CIRCLE, k=0.02)
    t = [simulate(law, Kinematic(speed=20.0), [450.0, -250.0], t_final=40.0, tube=0.05, dt=dt,
                  record=False).metric("tube_entry_time_s")[0] for dt in (0.1, 0.0137, 0.005)]
    assert max(t) - min(t) < 1e-4
    assert t[0] == pytest.approx(31.2756, abs=1e-3)


def test_one_run_equals_batch_run():
    law = Glass(curve=CURVES[2], k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=10.0, omega_max=0.5, feedforward=True)
    chi = np.array([0.3, -2.0, 1.0, 3.0])
    batch = simulate(law, veh, STARTS, chi, t_final=30.0, tube=0.5, record=False)
    for i in range(len(STARTS)):
        one = simulate(law, veh, STARTS[i], chi[i:i + 1], t_final=30.0, tube=0.5, record=False)
        assert one.metrics.iloc[0].equals(batch.metrics.iloc[i])


def test_metrics_path_length_and_last_exit():
    law = Glass(curve=CIRCLE, k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    res = simulate(law, veh, [450.0, -250.0], [math.radians(90.73)], t_final=60.0, tube=0.5)
    m = res.metrics.iloc[0]
    assert m["path_length_m"] == pytest.approx(20.0 * 60.0, rel=1e-9)
    ts = res.run(0)
    w = ts["turn_rate"]
    effort = np.trapezoid(w**2, ts["t"])
    assert m["turn_effort_rad2_s"] == pytest.approx(effort, rel=1e-2)
    assert m["peak_turn_rate_rad_s"] == pytest.approx(np.abs(w).max(), rel=1e-9)


def test_paper_sign_diverges():
    law = Glass(curve=CIRCLE, k=0.02, paper_sign=True)
    res = simulate(law, Kinematic(speed=20.0), [[300.0, 0.0], [100.0, 0.0]], t_final=30.0,
                   tube=0.05, record=True)
    for i in range(2):
        e = res.run(i)["e"]
        assert abs(e[-1]) > abs(e[0]) + 50.0
        assert np.all(np.diff(np.abs(e)) >= -1e-9), "|e| grows monotonically"


def test_start_at_centre_rejected():
    with pytest.raises(ValueError, match="centre"):
        simulate(Glass(curve=CIRCLE, k=0.02), Kinematic(speed=20.0), [0.0, 0.0])


def test_arcsine_infeasible_is_a_status():
    from glass_guidance.laws import Arcsine

    law = Arcsine(curve=CIRCLE, k=-1.43915)
    res = simulate(law, Kinematic(speed=20.0), [[650.0, 0.0], [60.0, 0.0]], t_final=20.0,
                   tube=0.05, record=False)
    assert list(res.metrics["status"]) == ["ok", "infeasible"]


def test_centre_trap_is_reported():
    """Inside a Lamé curve, close to the centre (d < |r'|), the GLASS branch can point inward:
    the constraint (hence ė = −V tanh(k e)) still holds, but r(γ) falls as fast as d and the
    vehicle heads for the centre, where γ is undefined. Within two steps of it the step cannot
    resolve γ̇ = V sin λ / d: the run stops with the status that says so, and every metric
    refers to the stop time."""
    law = Glass(curve=Lame(a=300.0, b=150.0, n=4.0), k=0.04, direction=-1)
    res = simulate(law, Kinematic(speed=15.0), [45.0, -25.0], t_final=40.0, tube=0.05, dt=0.01)
    m = res.metrics.iloc[0]
    assert m["status"] == "step-too-coarse"
    assert m["end_time_s"] < 40.0
    assert m["min_range_m"] < 2 * 15.0 * 0.01
    # the stop time is the time of the last integrated state: path = V t exactly (kinematic)
    assert m["path_length_m"] == pytest.approx(15.0 * m["end_time_s"], rel=1e-12)
    ts = res.run(0)
    assert ts["t"][-1] == pytest.approx(m["end_time_s"])
    exact = error_trajectory(ts["t"], ts["e"][0], 0.04, 15.0)
    np.testing.assert_allclose(ts["e"][:-50], exact[:-50], atol=1e-3)


def test_event_when_one_step_crosses_the_whole_tube():
    """Heading straight at the centre from just outside: e jumps across ±ε within one step at
    dt = 0.01 s; the entry (and the exit on the far side) are still located inside the step."""
    law = Glass(curve=CIRCLE, k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5)
    t = {}
    for dt in (0.01, 0.0001):
        m = simulate(law, veh, [203.1, 0.0], [math.pi], t_final=20.0, tube=0.05, dt=dt,
                     record=False).metrics.iloc[0]
        t[dt] = (m["tube_entry_time_s"], m["tube_last_exit_time_s"])
    assert t[0.01][0] == pytest.approx(t[0.0001][0], abs=1e-6)
    assert t[0.01][0] < 0.2
    assert t[0.01][1] == pytest.approx(t[0.0001][1], abs=1e-4)


def test_borrowed_view_shares_data_shape_and_strides():
    import numba as nb

    from glass_guidance.sim.borrow import borrowed

    @nb.njit
    def fill(a):
        b = borrowed(a)
        row = b[1]
        for i in range(row.size):
            row[i] = 10.0 * i
        return b.shape[0], b.strides[0], row.sum()

    a = np.zeros((3, 4))
    n, stride, total = fill(a)
    assert (n, stride, total) == (3, 32, 60.0)
    np.testing.assert_array_equal(a[1], [0.0, 10.0, 20.0, 30.0])
    assert not a[0].any() and not a[2].any()


def test_course_loop_reads_the_command_rate_only_as_unfiltered_feedforward():
    rows = lambda *vs: np.vstack([v.params() for v in vs])  # noqa: E731
    plain = CourseLoop(speed=20.0)
    ff = CourseLoop(speed=20.0, feedforward=True)
    filtered_ff = CourseLoop(speed=20.0, feedforward=True, tau_filter=0.2)
    assert not CourseLoop.reads_command_rate(rows(plain, filtered_ff))
    assert CourseLoop.reads_command_rate(rows(plain, ff))
    assert Kinematic.reads_command_rate(rows(Kinematic(speed=20.0)))  # integrates it
    assert CourseLoop.reads_command_rate(ff.params())  # one unpacked row


@pytest.mark.parametrize("feedforward, tau", [(False, 0.0), (True, 0.0), (True, 0.2)])
def test_skipping_the_unread_stage_rate_changes_no_result(monkeypatch, feedforward, tau):
    # the inner stages drop the law's rate only where the vehicle never reads it: without
    # feed-forward or with a filtered command, forcing the full computation gives bit-identical
    # metrics and records; with unfiltered feed-forward, dropping the rate changes the run (so
    # the vehicle's answer is what matters)
    law = Glass(Circle(radius=200.0), k=0.02)
    veh = CourseLoop(speed=20.0, k_chi=50.0, omega_max=0.5, feedforward=feedforward,
                     tau_filter=tau)
    reads = CourseLoop.reads_command_rate(veh.params())
    assert reads == (feedforward and tau == 0.0)
    starts = np.array([[450.0, -250.0], [60.0, 30.0], [0.0, 205.0]])
    kw = dict(t_final=40.0, tube=0.5, dt=0.02, record=True)
    auto = simulate(law, veh, starts, **kw)
    monkeypatch.setattr(CourseLoop, "reads_command_rate", classmethod(lambda cls, vp: not reads))
    forced = simulate(law, veh, starts, **kw)
    same = auto.metrics.equals(forced.metrics) and np.array_equal(
        auto.records, forced.records, equal_nan=True)
    assert same != reads


def test_one_run_and_a_batch_share_one_compiled_integrator():
    # a single run's parameters are broadcast (read-only) views; the simulator hands the kernel
    # writeable arrays so that one run and a batch do not compile the integrator twice (the
    # compiled integrator is shared by the session: compare its signatures before and after)
    from glass_guidance.sim.integrator import batch_kernel, integrator_key

    law = Glass(Circle(radius=200.0), k=0.02)
    veh = CourseLoop(speed=20.0, tau_filter=0.1)
    run_batch = batch_kernel(integrator_key(type(law).kernel, CourseLoop, stage_rate=False))
    simulate(law, veh, [300.0, 0.0], t_final=1.0, tube=0.5, record=False)
    after_one = set(run_batch.signatures)
    simulate(law, veh, [[300.0, 0.0], [0.0, 350.0]], t_final=1.0, tube=0.5, record=True)
    assert set(run_batch.signatures) == after_one


def test_statuses_are_decided_from_what_they_name():
    """A fast vehicle far from the centre is not "reached-centre"; a diverging integration is
    "diverged", not "ok"."""
    from glass_guidance.sim.layout import STATUSES

    law = Glass(curve=CIRCLE, k=0.02)
    fast = simulate(law, Kinematic(speed=9000.0), [[900.0, 0.0]], t_final=1.0, tube=0.05,
                    dt=0.02)
    m = fast.metrics.iloc[0]
    assert m["status"] in STATUSES and m["status"] != "reached-centre"
    assert m["status"] == "ok" or m["min_range_m"] < 2 * 9000.0 * 0.02
    # an RK4 step far past the course loop's stability bound is refused, naming run.dt
    with pytest.raises(ValueError, match=r"run\.dt: .* dt <= 0\.00262 s"):
        simulate(law, CourseLoop(speed=20.0, k_chi=1000.0, omega_max=float("inf")),
                 [[450.0, -250.0]], t_final=20.0, tube=0.05, dt=0.01, record=False)
    # the default step of the same vehicle is stable and the run converges
    ok = simulate(law, CourseLoop(speed=20.0, k_chi=1000.0, omega_max=float("inf")),
                  [[450.0, -250.0]], t_final=60.0, tube=0.05, record=False)
    assert ok.metrics["status"].iloc[0] == "ok"
    assert np.isfinite(ok.metrics["tube_entry_time_s"].iloc[0])


def test_a_diverging_state_is_not_ok():
    """A run whose ground speed grows without bound stops as "diverged" at the time it
    crossed the bound (100 V + 100 m/s), with every metric at that time."""
    from dataclasses import dataclass
    from typing import Any, ClassVar

    import numba as nb

    @nb.njit
    def pose(vp, s):
        return s[0], s[1], s[2], s[3]

    @nb.njit
    def rhs(vp, t, s, u, sdot, aux):
        sdot[0] = s[3] * math.cos(u[0])
        sdot[1] = s[3] * math.sin(u[0])
        sdot[2] = u[1]
        sdot[3] = s[3]  # the speed grows as e^t
        return u[1], 0.0

    @dataclass(frozen=True)
    class Runaway(Kinematic):
        pose_kernel: ClassVar[Any] = pose
        rhs_kernel: ClassVar[Any] = rhs
        state_names: ClassVar[tuple[str, ...]] = ("x", "y", "chi", "v")

        def initial_state(self, position, course, course_command):
            return np.array([position[0], position[1], course, self.speed])

    res = simulate(Glass(curve=CIRCLE, k=0.02), Runaway(speed=20.0), [[450.0, -250.0]],
                   t_final=20.0, tube=0.05, record=False, dt=0.01)
    m = res.metrics.iloc[0]
    assert m["status"] == "diverged"
    assert m["end_time_s"] == pytest.approx(math.log((100 * 20.0 + 100.0) / 20.0), abs=0.02)


def test_metrics_by_name_equal_the_table_and_the_series_its_frame():
    from glass_guidance.sim.result import RunTimeSeries, series_frame

    law = Glass(curve=Circle(radius=200.0), k=0.02)
    res = simulate(law, CourseLoop(speed=20.0), [[450.0, -250.0], [150.0, 0.0]], t_final=30.0,
                   record=True, record_dt=0.5)
    table = res.metrics
    assert res.metrics is table, "the table is made once"
    assert list(table.columns) == [*res.metric_names, "status"]
    for name in res.metric_names:
        np.testing.assert_array_equal(res.metric(name), table[name].to_numpy())
    assert list(res.metric("status")) == list(table["status"]) == ["ok", "ok"]
    with pytest.raises(KeyError):
        res.metric("no_such_metric")
    run = res.run(1)
    n = run["t"].size
    frame = series_frame(res.time[:n], res.records[1, :n], res.channels, 20.0)
    assert run.columns == tuple(frame.columns) and len(run) == n and "lambda" in run
    for name in run.columns:
        np.testing.assert_array_equal(run[name], frame[name].to_numpy())
    df = run.to_pandas()
    assert df.equals(frame) and run.data is df
    df.loc[0, "e"] = 123.0  # once made, the frame is the series
    assert run["e"][0] == 123.0
    with pytest.raises(ValueError, match="one length"):
        RunTimeSeries({"t": np.zeros(3), "e": np.zeros(2)})


def test_columns_handed_out_are_read_only_and_follow_the_table():
    res = simulate(Glass(curve=Circle(radius=200.0), k=0.02), CourseLoop(speed=20.0),
                   [[450.0, -250.0]], t_final=10.0, record=True)
    run = res.run(0)
    with pytest.raises(ValueError, match="read-only"):
        run["x"][0] += 1000.0
    with pytest.raises(ValueError, match="read-only"):
        res.metric("final_error_m")[0] = 0.0
    assert res.records[0, 0, 0] == run["x"][0] == 450.0
    res.metrics.loc[0, "final_error_m"] = 123.0  # an edit to the table is what metric() reads
    assert res.metric("final_error_m")[0] == 123.0
