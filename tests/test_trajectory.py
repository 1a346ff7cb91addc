"""Metrics of any trajectory (evaluate_trajectory, glass evaluate) against closed forms and the
simulator's own metrics."""

import matplotlib

matplotlib.use("Agg")
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from glass_guidance.analysis.trajectory import evaluate_trajectory
from glass_guidance.cli import main
from glass_guidance.geometry import Circle, Ellipse, Lame
from glass_guidance.io.scenario import load_scenario
from glass_guidance.run import run_scenario, write_run
from glass_guidance.sim.result import SUMMARY_METRICS

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

CURVES = {
    "circle": Circle(radius=100.0, center=(5.0, -3.0)),
    "ellipse": Ellipse(a=150.0, b=80.0, center=(10.0, 20.0), rotation=0.4),
    "lame": Lame(a=150.0, b=80.0, n=4.0, rotation=-0.3),
}


def polar_trajectory(curve, t, e, edot, omega=0.1, gamma0=0.3):
    """Positions and exact velocities of a point at error e(t) from ``curve`` along the ray
    γ = γ0 + ω t (CCW for ω > 0)."""
    g = gamma0 + omega * t
    r, r1, _ = curve.radius_derivatives(g)
    d = r + e
    ddot = r1 * omega + edot
    u = np.column_stack([np.cos(g), np.sin(g)])
    n = np.column_stack([-np.sin(g), np.cos(g)])
    pos = np.asarray(curve.center) + d[:, None] * u
    vel = ddot[:, None] * u + (d * omega)[:, None] * n
    return pos, vel


def exp_trajectory(curve, t, e0=50.0, tau=3.0):
    e = e0 * np.exp(-t / tau)
    return polar_trajectory(curve, t, e, -e / tau)


# ----------------------------------------------------------------------------- closed forms
@pytest.mark.parametrize("name", list(CURVES))
@pytest.mark.parametrize("jitter", [False, True])
@pytest.mark.parametrize("with_velocities", [False, True])
def test_exponential_approach_enters_at_closed_form_time(name, jitter, with_velocities):
    # e(t) = e0 exp(-t/τ): first |e| = ε at τ ln(e0/ε), whatever the curve and the sampling
    curve = CURVES[name]
    e0, tau, eps = 50.0, 3.0, 0.05
    t = np.arange(0.0, 30.0 + 1e-9, 0.1)
    if jitter:
        t = np.cumsum(np.random.default_rng(7).uniform(0.05, 0.15, t.size))
        t -= t[0]
    pos, vel = exp_trajectory(curve, t, e0, tau)
    m = evaluate_trajectory(t, pos, curve, tube=eps, steady_window=10.0,
                            velocities=vel if with_velocities else None)
    t_star = tau * math.log(e0 / eps)
    assert m.status == "ok"
    assert m.tube_entry_time_s == pytest.approx(t_star, abs=1e-5)
    assert m.tube_settle_time_s == m.tube_entry_time_s
    assert math.isnan(m.tube_last_exit_time_s)
    assert m.initial_error_m == pytest.approx(e0, rel=1e-12)
    assert m.final_error_m == pytest.approx(e0 * math.exp(-t[-1] / tau), rel=1e-9)
    # mean |e| over the samples of the last 10 s, from t0 = the first of them to T:
    # e0 τ (exp(-t0/τ) - exp(-T/τ)) / (T - t0)
    t_end, t0 = t[-1], t[t >= t[-1] - 10.0][0]
    ss = e0 * tau * (math.exp(-t0 / tau) - math.exp(-t_end / tau)) / (t_end - t0)
    assert m.steady_state_error_m == pytest.approx(ss, rel=3e-3)
    assert m.end_time_s == t[-1]


def test_velocities_make_the_crossing_exact_on_coarse_samples():
    # with exact ė the Hermite location is far better than the samples' spacing (0.5 s)
    curve = CURVES["circle"]
    t = np.arange(0.0, 30.0 + 1e-9, 0.5)
    pos, vel = exp_trajectory(curve, t)
    m = evaluate_trajectory(t, pos, curve, tube=0.05, velocities=vel)
    assert m.tube_entry_time_s == pytest.approx(3.0 * math.log(1000.0), abs=1e-4)


def test_whole_tube_crossed_inside_one_interval():
    # e = 2 - t: in at 2 - ε, out at 2 + ε, both inside the interval [1.5, 2.5]
    curve = CURVES["ellipse"]
    t = np.arange(0.0, 4.0 + 1e-9, 0.5)
    pos, vel = polar_trajectory(curve, t, 2.0 - t, -np.ones_like(t))
    for v in (None, vel):
        m = evaluate_trajectory(t, pos, curve, tube=0.05, velocities=v)
        assert m.tube_entry_time_s == pytest.approx(1.95, abs=1e-9)
        assert m.tube_last_exit_time_s == pytest.approx(2.05, abs=1e-9)
        assert math.isnan(m.tube_settle_time_s)


def test_graze_between_samples_is_found():
    # e = ε/2 + (t-5)²: inside for |t-5| < sqrt(ε/2) = 0.158 s, no sample is inside
    curve = CURVES["circle"]
    eps = 0.05
    t = np.arange(0.0, 10.0 + 1e-9, 0.4)
    pos, vel = polar_trajectory(curve, t, eps / 2 + (t - 5.0) ** 2, 2.0 * (t - 5.0))
    assert np.all(np.abs(curve.error(pos[:, 0], pos[:, 1])) > eps)
    for v in (None, vel):
        m = evaluate_trajectory(t, pos, curve, tube=eps, velocities=v)
        assert m.tube_entry_time_s == pytest.approx(5.0 - math.sqrt(eps / 2), abs=1e-9)
        assert m.tube_last_exit_time_s == pytest.approx(5.0 + math.sqrt(eps / 2), abs=1e-9)


def test_oscillation_first_entry_and_last_exit():
    # e = A cos(νt): inside while |cos νt| <= ε/A, around νt = π/2 + kπ
    curve = CURVES["lame"]
    a, nu, eps = 2.0, 0.5, 0.1
    t = np.arange(0.0, 20.0 + 1e-9, 0.05)
    pos, vel = polar_trajectory(curve, t, a * np.cos(nu * t), -a * nu * np.sin(nu * t))
    half = math.asin(eps / a)
    k_last = math.floor((nu * t[-1] - math.pi / 2 - half) / math.pi)
    for v in (None, vel):
        m = evaluate_trajectory(t, pos, curve, tube=eps, velocities=v)
        assert m.tube_entry_time_s == pytest.approx((math.pi / 2 - half) / nu, abs=1e-6)
        assert m.tube_last_exit_time_s == pytest.approx(
            (math.pi / 2 + k_last * math.pi + half) / nu, abs=1e-6)
        assert math.isnan(m.tube_settle_time_s)  # cos(10) = -0.84: outside at the end


def test_times_are_those_of_the_samples_from_any_start():
    """A trajectory whose clock starts at 100 s reports its events at 100 s + those of the same
    trajectory from 0, also a start inside the tube (entered at the first sample)."""
    curve = CURVES["lame"]
    t = np.arange(0.0, 20.0 + 1e-9, 0.05)
    for e0 in (2.0, 0.01):  # outside, then inside the tube at the start
        pos, vel = polar_trajectory(curve, t, e0 * np.cos(0.5 * t), -0.5 * e0 * np.sin(0.5 * t))
        a = evaluate_trajectory(t, pos, curve, tube=0.1, velocities=vel)
        b = evaluate_trajectory(t + 100.0, pos, curve, tube=0.1, velocities=vel)
        assert b.tube_entry_time_s == pytest.approx(a.tube_entry_time_s + 100.0, abs=1e-9)
        assert b.end_time_s == pytest.approx(a.end_time_s + 100.0)
    assert a.tube_entry_time_s == 0.0 and b.tube_entry_time_s == 100.0


@pytest.mark.parametrize("with_velocities", [False, True])
def test_steady_orbit_rates_path_and_saturation(with_velocities):
    # on the circle at angular rate ω: χ̇ = ω, κ = 1/R, path R ω T, effort ω² T
    r, omega = 100.0, 0.2
    curve = Circle(radius=r, center=(3.0, 4.0))
    t = np.arange(0.0, 50.0 + 1e-9, 0.05)
    pos, vel = polar_trajectory(curve, t, np.zeros_like(t), np.zeros_like(t), omega=omega)
    v = vel if with_velocities else None
    m = evaluate_trajectory(t, pos, curve, tube=0.05, velocities=v, turn_rate_limit=omega)
    s = m.series
    assert m.tube_entry_time_s == 0.0 and m.tube_settle_time_s == 0.0
    assert math.isnan(m.tube_last_exit_time_s)
    assert m.steady_state_error_m < 1e-9
    assert np.allclose(s["turn_rate"], omega, rtol=1e-9)
    assert np.allclose(s["curvature"], 1.0 / r, rtol=1e-6)
    assert m.peak_turn_rate_rad_s == pytest.approx(omega, rel=1e-9)
    assert m.path_length_m == pytest.approx(r * omega * t[-1], rel=1e-6)
    assert m.turn_effort_rad2_s == pytest.approx(omega ** 2 * t[-1], rel=1e-9)
    assert m.min_range_m == pytest.approx(r, abs=1e-9)
    assert m.max_range_m == pytest.approx(r, abs=1e-9)
    assert np.allclose(s["lambda"], math.pi / 2, atol=1e-6)  # tangent, CCW
    assert m.saturated_fraction == 1.0
    m2 = evaluate_trajectory(t, pos, curve, tube=0.05, velocities=v, turn_rate_limit=2 * omega)
    assert m2.saturated_fraction == 0.0
    m3 = evaluate_trajectory(t, pos, curve, tube=0.05, velocities=v)
    assert math.isnan(m3.saturated_fraction)
    # the nominal speed divides instead of the measured one
    m4 = evaluate_trajectory(t, pos, curve, tube=0.05, velocities=v, speed=2 * r * omega)
    assert np.allclose(m4.series["curvature"], 0.5 / r, rtol=1e-6)


def test_turn_rate_never_overshoots_an_unresolved_saturated_turn():
    # a course held at -ω_max, then released much faster than the sampling: the estimate stays
    # within the limit (a cubic spline's second derivative rings past it)
    wmax, h = 0.5, 0.05
    t = np.arange(0.0, 10.0 + 1e-9, h)
    fine = np.linspace(0.0, 10.0, 200_001)
    rate = np.where(fine < 3.0, -wmax, -wmax * np.exp(-(fine - 3.0) / 0.01))
    chi = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(fine))])
    vx, vy = 20.0 * np.cos(chi), 20.0 * np.sin(chi)
    x = np.concatenate([[300.0], 300.0 + np.cumsum(0.5 * (vx[1:] + vx[:-1]) * np.diff(fine))])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * np.diff(fine))])
    idx = np.round(t / (fine[1] - fine[0])).astype(int)
    curve = Circle(radius=200.0)
    for v in (None, np.column_stack([vx[idx], vy[idx]])):
        m = evaluate_trajectory(t, np.column_stack([x[idx], y[idx]]), curve, tube=0.5,
                                velocities=v, turn_rate_limit=wmax)
        assert m.peak_turn_rate_rad_s <= wmax * (1 + 1e-6)
        assert m.peak_turn_rate_rad_s == pytest.approx(wmax, rel=1e-3)
        # samples strictly before the release are saturated
        assert m.saturated_fraction == pytest.approx(np.mean(t < 3.0 - h), abs=2.5 / t.size)


def test_cw_mirror_equals_ccw():
    # mirroring y -> -y turns a CCW approach about an ellipse into a CW one about the mirrored
    # ellipse; every metric is unchanged and the turn rate changes sign
    ell = Ellipse(a=150.0, b=80.0, center=(10.0, 20.0), rotation=0.4)
    mirror = Ellipse(a=150.0, b=80.0, center=(10.0, -20.0), rotation=-0.4)
    t = np.arange(0.0, 40.0 + 1e-9, 0.1)
    e = 3.0 * np.exp(-t / 5.0) * np.cos(1.3 * t) + 0.01
    ed = 3.0 * np.exp(-t / 5.0) * (-np.cos(1.3 * t) / 5.0 - 1.3 * np.sin(1.3 * t))
    pos, vel = polar_trajectory(ell, t, e, ed, omega=0.15)
    flip = np.array([1.0, -1.0])
    for v in (None, vel):
        a = evaluate_trajectory(t, pos, ell, tube=0.1, velocities=v, turn_rate_limit=0.2)
        b = evaluate_trajectory(t, pos * flip, mirror, tube=0.1,
                                velocities=None if v is None else v * flip, turn_rate_limit=0.2)
        assert not math.isnan(a.tube_last_exit_time_s)  # the case has an exit to compare
        for name in SUMMARY_METRICS:
            assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-9, abs=1e-9,
                                                     nan_ok=True), name
        assert np.allclose(b.series["turn_rate"], -a.series["turn_rate"], atol=1e-9)
        assert np.allclose(b.series["e"], a.series["e"], atol=1e-9)


def test_altitude_column_is_ignored_by_planar_metrics():
    curve = CURVES["circle"]
    t = np.arange(0.0, 30.0 + 1e-9, 0.1)
    pos, vel = exp_trajectory(curve, t)
    z = 10.0 + np.sin(t)
    a = evaluate_trajectory(t, pos, curve, tube=0.05)
    b = evaluate_trajectory(t, np.column_stack([pos, z]), curve, tube=0.05,
                            velocities=np.column_stack([vel, np.cos(t)]))
    assert b.tube_entry_time_s == pytest.approx(a.tube_entry_time_s, abs=1e-6)
    assert b.altitude_min_m == pytest.approx(z.min()) and b.altitude_max_m == z.max()
    assert math.isnan(a.altitude_min_m)
    assert "z" in b.series and "z" not in a.series


def test_start_from_rest_has_no_course_until_moving():
    # 2 s hovering, then an orbit: the hover has no course and no turn rate, the status is ok
    r, omega = 100.0, 0.2
    curve = Circle(radius=r)
    t = np.arange(0.0, 20.0 + 1e-9, 0.05)
    g = np.where(t < 2.0, 0.0, omega * (t - 2.0))
    pos = r * np.column_stack([np.cos(g), np.sin(g)])
    vel = np.where((t < 2.0)[:, None], 0.0,
                   r * omega * np.column_stack([-np.sin(g), np.cos(g)]))
    m = evaluate_trajectory(t, pos, curve, tube=0.05, velocities=vel)
    assert m.status == "ok"
    assert m.series["turn_rate"][t < 2.0].isna().all()
    assert m.series["chi"][t < 2.0].isna().all()
    assert m.peak_turn_rate_rad_s == pytest.approx(omega, rel=1e-9)


def test_as_dict_order_and_plain_values():
    curve = CURVES["circle"]
    t = np.arange(0.0, 30.0 + 1e-9, 0.1)
    pos, _ = exp_trajectory(curve, t)
    d = evaluate_trajectory(t, pos, curve, tube=0.05).as_dict()
    assert tuple(d)[:len(SUMMARY_METRICS)] == SUMMARY_METRICS
    assert d["status"] == "ok"
    assert d["tube_last_exit_time_s"] is None and d["saturated_fraction"] is None
    assert all(v is None or type(v) is float for k, v in d.items() if k != "status")
    json.dumps(d)
    assert set(evaluate_trajectory(t, pos, curve, tube=0.05).series.columns) >= {
        "t", "x", "y", "e", "d", "gamma", "chi", "turn_rate", "curvature"}


# ----------------------------------------------------------------------------- bad input
def _ok_case():
    curve = CURVES["circle"]
    t = np.arange(0.0, 10.0 + 1e-9, 0.1)
    pos, vel = exp_trajectory(curve, t)
    return curve, t, pos, vel


@pytest.mark.parametrize("bad_t, match", [
    (lambda t: t[::-1], r"^t: .*strictly increasing \(t\[0\] = 10\.0, t\[1\] = 9\.9\)$"),
    (lambda t: np.where(np.arange(t.size) == 5, t[4], t), r"^t: .*strictly increasing"),
    (lambda t: np.where(np.arange(t.size) == 3, np.nan, t), r"^t: sample 3 is not finite"),
    (lambda t: t[:, None], r"^t: expected a 1-D array"),
])
def test_bad_times_are_one_line_errors(bad_t, match):
    curve, t, pos, _ = _ok_case()
    with pytest.raises(ValueError, match=match) as info:
        evaluate_trajectory(bad_t(t), pos, curve, tube=0.05)
    assert "\n" not in str(info.value)


def test_other_bad_inputs():
    curve, t, pos, vel = _ok_case()
    with pytest.raises(ValueError, match=r"^t: at least 2 samples"):
        evaluate_trajectory(t[:1], pos[:1], curve, tube=0.05)
    with pytest.raises(ValueError, match=r"^positions: expected an \(N, 2\) or \(N, 3\)"):
        evaluate_trajectory(t, pos[:, :1], curve, tube=0.05)
    with pytest.raises(ValueError, match=r"^positions: expected 101 rows"):
        evaluate_trajectory(t, pos[:-1], curve, tube=0.05)
    with pytest.raises(ValueError, match=r"^velocities: expected 101 rows"):
        evaluate_trajectory(t, pos, curve, tube=0.05, velocities=vel[:-2])
    with pytest.raises(ValueError, match=r"^tube: must be a finite number > 0"):
        evaluate_trajectory(t, pos, curve, tube=0.0)
    with pytest.raises(ValueError, match=r"^steady_window:"):
        evaluate_trajectory(t, pos, curve, tube=0.05, steady_window=-1.0)
    with pytest.raises(ValueError, match=r"^turn_rate_limit:"):
        evaluate_trajectory(t, pos, curve, tube=0.05, turn_rate_limit=0.0)
    with pytest.raises(ValueError, match=r"^curve:"):
        evaluate_trajectory(t, pos, "circle", tube=0.05)


def test_non_finite_samples_stop_the_evaluation_with_a_status():
    curve, t, pos, vel = _ok_case()
    ref = evaluate_trajectory(t[:40], pos[:40], curve, tube=0.05)
    for p, v in ((np.where(np.arange(t.size)[:, None] == 40, np.nan, pos), None),
                 (pos, np.where(np.arange(t.size)[:, None] == 40, np.inf, vel))):
        m = evaluate_trajectory(t, p, curve, tube=0.05, velocities=v)
        assert m.status == "non-finite"
        assert m.end_time_s == t[39]
        assert len(m.series) == 40
        assert m.max_range_m == ref.max_range_m
    only_one = np.where(np.arange(t.size)[:, None] >= 1, np.nan, pos)
    m = evaluate_trajectory(t, only_one, curve, tube=0.05)
    assert m.status == "non-finite" and math.isnan(m.tube_entry_time_s)
    assert m.initial_error_m == pytest.approx(50.0)


def test_sample_at_the_centre_is_a_status():
    curve, t, pos, _ = _ok_case()
    pos = pos.copy()
    pos[60] = curve.center
    m = evaluate_trajectory(t, pos, curve, tube=0.05)
    assert m.status == "reached-centre" and m.end_time_s == t[59]


# ----------------------------------------------------------------------------- the CLI
SCENARIO = """
[curve]
type = "ellipse"
a = 150.0
b = 80.0
center = [10.0, 20.0]
rotation_deg = {rot}
[guidance]
law = "glass"
k = 0.02
direction = "ccw"
[vehicle]
model = "course-loop"
speed = 20.0
omega_max = 0.5
[initial]
position = [450.0, -250.0]
[run]
tube = 0.05
steady_window = 10.0
"""


def _cli_case(tmp_path, frame="enu"):
    curve = Ellipse(a=150.0, b=80.0, center=(10.0, 20.0), rotation=0.4)
    t = np.arange(0.0, 30.0 + 1e-9, 0.1)
    pos, vel = exp_trajectory(curve, t)
    if frame == "ned":  # x north, y east, z down
        df = pd.DataFrame({"t": t, "x": pos[:, 1], "y": pos[:, 0], "z": -5.0,
                           "vx": vel[:, 1], "vy": vel[:, 0], "vz": 0.0})
    else:
        df = pd.DataFrame({"t": t, "x": pos[:, 0], "y": pos[:, 1]})
    csv = tmp_path / f"traj_{frame}.csv"
    df.to_csv(csv, index=False)
    scn = tmp_path / "s.toml"
    scn.write_text(SCENARIO.format(rot=math.degrees(0.4)))
    return csv, scn, df


@pytest.mark.parametrize("frame", ["enu", "ned"])
def test_cli_evaluate_writes_summary_and_figure(tmp_path, frame):
    csv, scn, _ = _cli_case(tmp_path, frame)
    out = tmp_path / "out"
    args = ["evaluate", str(csv), "--scenario", str(scn), "--out", str(out)]
    res = CliRunner().invoke(main, args + (["--frame", "ned"] if frame == "ned" else []))
    assert res.exit_code == 0, res.output
    s = json.loads((out / "summary.json").read_text())
    assert tuple(s)[:len(SUMMARY_METRICS)] == SUMMARY_METRICS
    assert s["status"] == "ok"
    assert s["tube_entry_time_s"] == pytest.approx(3.0 * math.log(1000.0), abs=1e-5)
    assert s["turn_rate_limit_rad_s"] == 0.5 and s["tube_m"] == 0.05
    assert s["velocities"] is (frame == "ned")
    if frame == "ned":
        assert s["altitude_min_m"] == 5.0  # z down = -5 m is 5 m up
    assert (out / "figure.png").stat().st_size > 10_000


def test_cli_evaluate_bad_input_is_one_line_exit_2(tmp_path):
    csv, scn, df = _cli_case(tmp_path)
    df.iloc[[3, 4]] = df.iloc[[4, 3]].to_numpy()  # two samples swapped: t not increasing
    df.to_csv(csv, index=False)
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["evaluate", str(csv), "--scenario", str(scn),
                                    "--out", str(out)])
    assert res.exit_code == 2
    assert res.output.count("\n") == 1
    assert res.output.startswith(f"glass: error: {csv}: t: sample times must be strictly")
    assert not out.exists()
    df.drop(columns="y").to_csv(csv, index=False)
    res = CliRunner().invoke(main, ["evaluate", str(csv), "--scenario", str(scn),
                                    "--out", str(out)])
    assert res.exit_code == 2 and "missing column 'y'" in res.output
    assert not out.exists()


# ----------------------------------------------------------------------------- the simulator
ACCEPTANCE = ["table2_outside_k0.02", "table3_row2_outside_paper", "ellipse_cw_course_loop",
              "lame_inside_kinematic", "os4_improved"]


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    runs = {}
    for name in ACCEPTANCE:
        scn = load_scenario(EXAMPLES / f"{name}.toml")
        out = tmp_path_factory.mktemp(name)
        write_run(run_scenario(scn), out, figure=False)
        runs[name] = (scn, json.loads((out / "summary.json").read_text()),
                      pd.read_csv(out / "timeseries.csv"))
    return runs


@pytest.mark.slow
@pytest.mark.parametrize("name", ACCEPTANCE)
@pytest.mark.parametrize("with_velocities", [False, True])
def test_timeseries_of_a_run_gives_its_summary(simulated, name, with_velocities):
    scn, summary, ts = simulated[name]
    _, vehicle = scn.build()
    planar = "state_vx" not in ts
    vel = None
    if with_velocities and planar:  # the planar vehicles fly at V along χ
        vel = vehicle.speed * np.column_stack([np.cos(ts["chi"]), np.sin(ts["chi"])])
    elif with_velocities:
        vel = ts[["state_vx", "state_vy"]]
    m = evaluate_trajectory(ts["t"], ts[["x", "y"]], scn.curve.build(), tube=scn.run.tube,
                            steady_window=scn.run.steady_window, velocities=vel,
                            turn_rate_limit=vehicle.turn_rate_limit()).as_dict()
    assert m["status"] == summary["status"] == "ok"
    assert m["tube_entry_time_s"] == pytest.approx(summary["tube_entry_time_s"], abs=1e-3)
    assert m["tube_settle_time_s"] == pytest.approx(summary["tube_settle_time_s"], abs=1e-3)
    assert (m["tube_last_exit_time_s"] is None) == (summary["tube_last_exit_time_s"] is None)
    assert m["steady_state_error_m"] == pytest.approx(summary["steady_state_error_m"],
                                                      rel=5e-3, abs=1e-9)
    for key in ("min_range_m", "max_range_m", "initial_error_m", "final_error_m"):
        assert m[key] == pytest.approx(summary[key], abs=1e-3), key
    assert m["end_time_s"] == summary["end_time_s"]
    assert m["path_length_m"] == pytest.approx(summary["path_length_m"], rel=1e-5)
    if not planar:  # the OS4's turn_rate channel is its course reference's rate, not the track's
        return
    # the samples (every 5 steps) can only miss a peak, and a saturated course stays at ω_max
    assert m["peak_turn_rate_rad_s"] <= summary["peak_turn_rate_rad_s"] * (1 + 1e-6)
    assert m["peak_turn_rate_rad_s"] == pytest.approx(summary["peak_turn_rate_rad_s"], rel=5e-3)
    assert m["turn_effort_rad2_s"] == pytest.approx(summary["turn_effort_rad2_s"], rel=3e-3)
    if math.isfinite(vehicle.turn_rate_limit()):
        assert m["saturated_fraction"] == pytest.approx(summary["saturated_fraction"],
                                                        abs=1e-3)


@pytest.mark.slow
def test_glass_evaluate_on_a_glass_run_output(simulated, tmp_path):
    name = "table3_row2_outside_paper"
    _, summary, ts = simulated[name]
    csv = tmp_path / "timeseries.csv"
    ts.to_csv(csv, index=False)
    res = CliRunner().invoke(main, ["evaluate", str(csv), "--scenario",
                                    str(EXAMPLES / f"{name}.toml"), "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["tube_entry_time_s"] == pytest.approx(summary["tube_entry_time_s"], abs=1e-3)
