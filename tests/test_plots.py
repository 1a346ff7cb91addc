"""Plots: four panels with the right data, tube/limit lines, and no files, no simulations."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from glass_guidance import Circle, CourseLoop, Glass, simulate
from glass_guidance.plots import PANEL_TITLES, collect_runs, four_panel, scenario_figure
from glass_guidance.sim import integrator as sim_integrator

CURVE = Circle(radius=200.0)


@pytest.fixture(scope="module")
def result():
    return simulate(Glass(CURVE, k=0.02), CourseLoop(speed=20.0), [[45.0, -25.0], [450.0, -250.0]],
                    t_final=30.0, tube=0.5, record_dt=0.05)


@pytest.fixture
def no_side_effects(tmp_path, monkeypatch):
    """Plotting inside: cwd is an empty dir, saving and simulating raise."""
    monkeypatch.chdir(tmp_path)

    def forbidden(*args, **kwargs):
        raise AssertionError("plots must not write files or run simulations")

    monkeypatch.setattr(Figure, "savefig", forbidden)
    monkeypatch.setattr(sim_integrator, "call_run_batch", forbidden)
    monkeypatch.setattr(sim_integrator, "_compiled_kernel", forbidden)
    yield tmp_path
    assert list(tmp_path.iterdir()) == []


def _data_lines(ax):
    """Lines of an axes that carry more than a handful of samples (not axhlines/markers)."""
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 10]


def _signed_from_branches(lines, t):
    """e at the samples ``t`` from the solid (e > 0) and dashed (e < 0) |e| lines."""
    got = np.full(t.size, np.nan)
    for ln in lines:
        x, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        idx = np.minimum(np.searchsorted(t, x), t.size - 1)
        keep = (t[idx] == x) & np.isfinite(y)  # inserted zero crossings are not samples
        got[idx[keep]] = (1.0 if ln.get_linestyle() == "-" else -1.0) * y[keep]
    return got


def test_four_panel_has_four_axes_with_the_runs_data(result, no_side_effects):
    fig = four_panel(result, CURVE, ["inside", "outside"], tube=0.5, omega_max=0.5)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 4
    assert [ax.get_title() for ax in fig.axes] == list(PANEL_TITLES)
    traj, err, rate, curv = fig.axes
    # trajectory: the standoff curve plus one line per run
    assert len(_data_lines(traj)) == 3
    assert len(_data_lines(rate)) == 2
    for i in range(2):
        ts = result.run(i).to_pandas()
        np.testing.assert_allclose(_data_lines(rate)[i].get_ydata(), ts["turn_rate"])
        np.testing.assert_allclose(_data_lines(traj)[i + 1].get_xdata(), ts["x"])
    # error: |e| on a log axis, sign by line style; the inside run crosses zero (overshoot)
    assert err.get_yscale() == "log"
    for i, traj_line in enumerate(_data_lines(traj)[1:]):
        ts = result.run(i)
        mine = [ln for ln in _data_lines(err) if ln.get_color() == traj_line.get_color()]
        np.testing.assert_allclose(_signed_from_branches(mine, ts["t"]), ts["e"], rtol=1e-12)
        # curvature against |e|, the same branches
        mine = [ln for ln in _data_lines(curv) if ln.get_color() == traj_line.get_color()]
        k = np.concatenate([np.asarray(ln.get_ydata())[np.isfinite(ln.get_xdata())]
                            for ln in mine])
        assert set(np.round(ts["curvature"], 12)) <= set(np.round(k, 12))
    assert {ln.get_linestyle() for ln in _data_lines(err)} == {"-", "--"}
    # the standoff curve really is the curve
    pts = np.column_stack([_data_lines(traj)[0].get_xdata(), _data_lines(traj)[0].get_ydata()])
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), 200.0)


def test_no_symlog_axes_and_error_axes_are_log_filled(result, no_side_effects):
    figs = [four_panel(result, CURVE, tube=0.5, omega_max=0.5),
            scenario_figure(result.run(1), CURVE, tube=0.5, omega_max=0.5)]
    for fig in figs:
        assert all(ax.get_yscale() != "symlog" and ax.get_xscale() != "symlog"
                   for ax in fig.axes)
        err, curv = fig.axes[1], fig.axes[3]
        assert err.get_yscale() == "log" and curv.get_xscale() == "log"
        # no half-empty axis: the data reach both ends (top within a decade, bottom at the
        # floor or the smallest |e|)
        lo, hi = err.get_ylim()
        y = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in _data_lines(err)])
        y = y[np.isfinite(y) & (y > 0)]
        assert hi / y.max() < 10 ** 0.3
        assert lo <= max(y.min(), 0.5e-3) and lo >= 0.5e-3 / 10
        assert curv.get_xlim() == err.get_ylim()


def test_sign_split_inserts_zero_crossings():
    from glass_guidance.plots.series import sign_split

    t = np.array([0.0, 1.0, 2.0, 3.0])
    e = np.array([2.0, -2.0, -1.0, 3.0])
    x, out, ins, (k,) = sign_split(t, e, 10 * t)
    np.testing.assert_allclose(x, [0.0, 0.5, 1.0, 2.0, 2.25, 3.0])
    np.testing.assert_allclose(k, 10 * x)
    np.testing.assert_allclose(out, [2.0, 0.0, np.nan, np.nan, 0.0, 3.0])
    np.testing.assert_allclose(ins, [np.nan, 0.0, 2.0, 1.0, 0.0, np.nan])


def test_tube_and_turn_rate_lines(result, no_side_effects):
    def hlines(ax):
        return sorted(float(ln.get_ydata()[0]) for ln in ax.get_lines()
                      if len(ln.get_ydata()) == 2 and ln.get_ydata()[0] == ln.get_ydata()[1])

    fig = four_panel(result, CURVE, tube=0.5, omega_max=0.4)
    assert hlines(fig.axes[1]) == [0.5]  # |e| axis: the tube is one line at ε
    assert hlines(fig.axes[2]) == [-0.4, 0.4]
    lin = four_panel(result, CURVE, tube=0.5, error_scale="linear")
    assert hlines(lin.axes[1]) == [-0.5, 0.5]
    bare = four_panel(result, CURVE, error_scale="linear")
    assert hlines(bare.axes[1]) == []
    assert hlines(bare.axes[2]) == []
    inf = four_panel(result, CURVE, omega_max=float("inf"))
    assert hlines(inf.axes[2]) == []


def test_four_panel_rejects_bad_input(result):
    with pytest.raises(ValueError, match="labels"):
        four_panel(result, CURVE, ["only one"])
    with pytest.raises(ValueError, match="error_scale"):
        four_panel(result, CURVE, error_scale="symlog")
    with pytest.raises(ValueError, match="colors"):
        four_panel(result, CURVE, colors=["k"])
    with pytest.raises(TypeError):
        four_panel([object()], CURVE)
    with pytest.raises(ValueError, match="no runs"):
        four_panel([], CURVE)


def test_collect_runs_mixes_results_and_series(result):
    runs = collect_runs([result, result.run(1)])
    assert len(runs) == 3
    np.testing.assert_allclose(runs[2]["e"], result.run(1)["e"])


def _markers_display(ax):
    """Display coordinates of every marker-only artist (start points, the centre)."""
    pts = []
    for ln in ax.get_lines():
        if ln.get_marker() not in ("None", None, "") and ln.get_linestyle() in ("None", ""):
            xy = np.column_stack([ln.get_xdata(), ln.get_ydata()]).astype(float)
            pts.append(ax.transData.transform(xy))
    return np.concatenate(pts)


def test_legends_never_cover_an_axes_or_a_start_point(result, no_side_effects):
    figs = [(four_panel(result, CURVE, ["inside", "outside"], tube=0.5, omega_max=0.5), 2),
            (scenario_figure(result.run(1), CURVE, tube=0.5, omega_max=0.5), 1)]
    for fig, n_runs in figs:
        canvas = FigureCanvasAgg(fig)
        canvas.draw()  # layout done: the boxes are final
        r = canvas.get_renderer()
        legends = fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
        assert legends, "the figure has a legend"
        traj = fig.axes[0]
        starts = _markers_display(traj)
        assert len(starts) == n_runs + 1  # the start points and the centre
        for leg in legends:
            box = leg.get_window_extent(r)
            for ax in fig.axes:
                assert not box.overlaps(ax.get_window_extent(r)), ax.get_title()
            inside = ((starts[:, 0] >= box.x0) & (starts[:, 0] <= box.x1)
                      & (starts[:, 1] >= box.y0) & (starts[:, 1] <= box.y1))
            assert not inside.any()


@pytest.fixture(scope="module")
def locked():
    """Course loop with heading mismatch: locks on, and its course wraps ±180° several times."""
    return simulate(Glass(CURVE, k=0.02), CourseLoop(speed=20.0), [[450.0, -250.0]],
                    [np.radians(-119.27)], t_final=120.0, tube=0.5, record_dt=0.05)


def test_course_panel_lines_overlap_when_locked_on(locked, no_side_effects):
    from glass_guidance.core.angles import wrap_angle

    run = locked.run(0)
    fig = scenario_figure(run, CURVE, tube=0.5, omega_max=0.5)
    ax = fig.axes[4]
    assert ax.get_title() == "Course and command"
    chi_line, cmd_line = _data_lines(ax)
    chi, cmd = np.asarray(chi_line.get_ydata()), np.asarray(cmd_line.get_ydata())
    # the course is the recorded course, unwrapped (it turns more than a full circle here)
    np.testing.assert_allclose(np.radians(chi) - np.unwrap(run["chi"]),
                               np.round((np.radians(chi) - np.unwrap(run["chi"]))
                                        / (2 * np.pi)) * 2 * np.pi, atol=1e-9)
    assert np.ptp(chi) > 360.0
    # both lines are their angles modulo 360°
    np.testing.assert_allclose(wrap_angle(np.radians(cmd) - run["chi_d"]), 0.0, atol=1e-9)
    # locked on (after 40 s the tracking error is tiny): the two lines overlap, never 360° apart
    late = run["t"] > 40.0
    track = np.abs(wrap_angle(run["chi"] - run["chi_d"]))[late]
    assert track.max() < np.radians(1.0)
    np.testing.assert_allclose(cmd[late], chi[late], atol=1.0)
    # a trajectory without a command shows the course only
    bare = run.to_pandas().drop(columns=["chi_d"])
    from glass_guidance.sim.result import RunTimeSeries

    fig2 = scenario_figure(RunTimeSeries(bare), CURVE, tube=0.5)
    assert fig2.axes[4].get_title() == "Course"
    assert len(_data_lines(fig2.axes[4])) == 1


def test_look_angle_panel_has_no_wrap_jump(locked, no_side_effects):
    run = locked.run(0)
    lam = np.asarray(run["lambda"])
    raw = np.abs(np.diff(lam))
    assert raw.max() > np.pi  # the recorded look angle wraps (−90° -> −180° -> +180°)
    fig = scenario_figure(run, CURVE, tube=0.5, omega_max=0.5)
    (line,) = _data_lines(fig.axes[5])
    y = np.radians(np.asarray(line.get_ydata()))
    step = np.abs(np.diff(y))
    assert step.max() < 0.5  # no ±360° jump between samples
    # same angle modulo a full turn, and the settled value is the principal one (+90° CCW)
    from glass_guidance.core.angles import wrap_angle

    np.testing.assert_allclose(wrap_angle(y - lam), 0.0, atol=1e-9)
    assert abs(np.degrees(y[-1]) - 90.0) < 1.0


def test_unwrap_helpers():
    from glass_guidance.plots.series import common_unwrap_deg, unwrapped_deg

    a = np.radians([170.0, -170.0, np.nan, -150.0])
    np.testing.assert_allclose(unwrapped_deg(a), [170.0, 190.0, np.nan, 210.0])
    np.testing.assert_allclose(unwrapped_deg(a, "end"), [-190.0, -170.0, np.nan, -150.0])
    with pytest.raises(ValueError, match="anchor"):
        unwrapped_deg(a, "middle")
    chi = np.radians([179.0, -179.0, -178.0])
    chi_d = np.radians([-179.0, -177.0, -176.0])  # 2° ahead, across the wrap
    c, d = common_unwrap_deg(chi, chi_d)
    np.testing.assert_allclose(c, [179.0, 181.0, 182.0])
    np.testing.assert_allclose(d - c, 2.0, atol=1e-9)


# ------------------------------------------------------------------ comparison figures
@pytest.fixture(scope="module")
def compare_result():
    """GLASS and arcsine from 15 m: the arcsine law is undefined there (|k e_D| > 1)."""
    from glass_guidance.compare.runner import run_compare
    from glass_guidance.compare.spec import parse_compare

    return run_compare(parse_compare({
        "curve": {"type": "circle", "radius": 200.0},
        "vehicle": {"model": "course-loop", "speed": 20.0, "omega_max": 0.5,
                    "feedforward": True},
        "laws": {"names": ["glass", "arcsine"]},
        "gains": {"mode": "matched", "reference": "glass", "reference_gain": 0.02},
        "starts": {"mode": "grid", "range_m": [15.0], "bearing_deg": [-29.0, 100.0]},
        "run": {"t_final": 40.0, "tube": 0.5},
    }))


def _hline_values(ax):
    """Heights of the full-width horizontal lines (``axhline``: x from 0 to 1 in axes units)."""
    return sorted(float(ln.get_ydata()[0]) for ln in ax.get_lines()
                  if list(ln.get_xdata()) == [0, 1] and len(set(ln.get_ydata())) == 1)


def test_compare_figures_name_a_law_infeasible_everywhere(compare_result, no_side_effects):
    from glass_guidance.plots.compare import distribution_figure, trajectories_figure

    res = compare_result
    assert set(res.table.loc[res.table["law"] == "arcsine", "status"]) == {"infeasible"}
    traj = trajectories_figure(res)
    labels = [t.get_text() for leg in traj.legends for t in leg.get_texts()]
    assert "glass" in labels and "arcsine" not in labels  # no empty legend entry
    assert "arcsine (infeasible from all 2 starts)" in traj.get_suptitle()
    assert _hline_values(traj.axes[2]) == [-0.5, 0.5]  # ω_max on the turn-rate panel
    dist = distribution_figure(res)
    ecdf, box = dist.axes
    labels = [t.get_text() for leg in dist.legends for t in leg.get_texts()]
    assert not any(lab.startswith("arcsine") for lab in labels)
    assert "never entered: arcsine (infeasible from all 2 starts)" in ecdf.get_xlabel()
    assert [t.get_text() for t in box.get_xticklabels()] == ["glass"]  # no empty box
    assert "arcsine" in box.get_xlabel()
    assert _hline_values(box) == [0.5]  # ω_max on the peak-turn-rate panel too
    assert "ω_max = 0.5 rad/s" in labels


def test_compare_distribution_drops_an_empty_panel(compare_result, no_side_effects):
    import dataclasses

    from glass_guidance.plots.compare import distribution_figure

    tab = compare_result.table.copy()
    tab["tube_entry_time_s"] = np.nan  # nobody entered: the ECDF would be empty
    fig = distribution_figure(dataclasses.replace(compare_result, table=tab))
    assert [ax.get_title().split(" (")[0] for ax in fig.axes] == ["Peak turn rate per law"]


# ------------------------------------------------------------------ 6-DOF figure
@pytest.fixture(scope="module")
def os4_run():
    from glass_guidance.vehicles import OS4

    veh = OS4(mode="paper")
    res = simulate(Glass(Circle(radius=20.0), k=0.08), veh, [[40.0, 0.0, 2.0]], t_final=8.0,
                   tube=0.5, dt=0.05, record_dt=0.05)
    return res.run(0).to_pandas(), veh


def test_os4_figure_has_altitude_attitude_and_rotors_against_limits(os4_run, no_side_effects):
    from glass_guidance.plots.vehicle_states import PANELS, has_vehicle_states, vehicle_state_figure

    ts, veh = os4_run
    desc = veh.describe()
    assert has_vehicle_states(ts, desc)
    fig = vehicle_state_figure(ts, desc, title="os4")
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == list(PANELS)
    by = dict(zip(titles, fig.axes, strict=True))
    # channels found through the vehicle's declared names, not hard-coded columns
    rotors = [n for n in type(veh).aux_names if n.startswith("omega_") and n[-1].isdigit()]
    assert len(rotors) == 4
    lines = _data_lines(by["Rotor speeds"])
    for name, ln in zip(rotors, lines, strict=False):
        np.testing.assert_allclose(ln.get_ydata(), ts[name])
    assert _hline_values(by["Rotor speeds"]) == [desc["omega_min"], desc["omega_max"]]
    roll, roll_cmd = _data_lines(by["Roll"])[:2]
    state = "state_phi" if "state_phi" in ts else "phi"
    np.testing.assert_allclose(roll.get_ydata(), np.degrees(ts[state]))
    np.testing.assert_allclose(roll_cmd.get_ydata(), np.degrees(ts["phi_cmd"]))
    assert desc["target_altitude"] in _hline_values(by["Altitude"])
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    r = canvas.get_renderer()
    for ax in fig.axes:  # each legend beside its axes, over none
        box = ax.get_legend().get_window_extent(r)
        assert not any(box.overlaps(other.get_window_extent(r)) for other in fig.axes)


def test_vehicle_figure_for_external_and_planar_runs(result, no_side_effects):
    import pandas as pd

    from glass_guidance.plots.vehicle_states import has_vehicle_states, vehicle_state_figure

    t = np.linspace(0.0, 10.0, 101)
    ext = pd.DataFrame({"t": t, "x": t, "y": t, "z": 2.0 + 0 * t, "tilt": 0.1 + 0 * t,
                        "yaw": np.linspace(0, 7, t.size), "yaw_d": np.linspace(0.1, 7.1, t.size),
                        **{f"rotor_{k}": 400.0 + k + 0 * t for k in range(1, 5)}})
    fig = vehicle_state_figure(ext, {"model": "rotorpy", "target_altitude": 2.0,
                                     "rotor_speed_min": 0.0, "rotor_speed_max": 1500.0})
    assert [ax.get_title() for ax in fig.axes] == ["Altitude", "Yaw", "Rotor speeds", "Tilt"]
    assert _hline_values(fig.axes[2]) == [0.0, 1500.0]
    yaw, yaw_d = _data_lines(fig.axes[1])
    assert np.ptp(yaw.get_ydata()) > 360.0  # unwrapped, and the command on the same unwrap
    np.testing.assert_allclose(yaw_d.get_ydata() - yaw.get_ydata(), np.degrees(0.1))
    planar = result.run(0).to_pandas()
    desc = {"model": "course-loop"}
    assert not has_vehicle_states(planar, desc)
    assert vehicle_state_figure(planar, desc) is None


@pytest.mark.parametrize("example", ["table2_outside_k0.02.toml", "os4_paper.toml"])
def test_glass_run_draws_every_figure(tmp_path, example):
    """The run figures draw for a planar and a 6-DOF vehicle (a figure that fails is only a
    warning for users, so a test must make sure it does not)."""
    import warnings

    from glass_guidance.io.scenario import load_scenario
    from glass_guidance.io.writers import FigureWarning
    from glass_guidance.run import run_scenario, write_run

    scn = load_scenario(Path(__file__).resolve().parents[1] / "examples" / example)
    scn = scn.replace(run={"t_final": 4.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error", FigureWarning)
        files = write_run(run_scenario(scn), tmp_path)
    names = {f.name for f in files}
    assert "figure.png" in names
    assert ("figure_6dof.png" in names) == (scn.vehicle.position_dim == 3)


def _label_value(text: str) -> float:
    """The number a plain log-axis label reads as: ``10⁻¹``, ``2×10³``, ``−10²``, ``0.5``."""
    digits = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789")
    text = text.replace("−", "-")
    sign = -1.0 if text.startswith("-") and "10" in text else 1.0
    body = text[1:] if sign < 0 else text
    coeff, _, power = body.rpartition("×") if "×" in body else ("1", "", body)
    if power.startswith("10") and len(power) > 2:
        return sign * float(coeff) * 10.0 ** int(power[2:].translate(digits))
    return float(text)


def test_plain_log_labels_read_as_matplotlibs_mathtext_labels():
    import numpy as np
    from matplotlib.ticker import LogFormatterSciNotation

    from glass_guidance.plots.ticks import PlainLogFormatter, plain_text_label

    ax = Figure().add_subplot()
    ax.set_yscale("log")
    checked = 0
    for lo, hi, values in [
            (1e-300, 1e300, [10.0 ** k for k in range(-300, 301, 7)]),
            (0.1, 1.0, [0.2, 0.3, 0.5, 0.1, 1.0]),  # one decade: the minor ticks are labelled
            (1e3, 1e4, [2e3, 3e3, 5e3, 1e3, 1e4]),
            (1e-8, 1e-7, [2e-8, 5e-8, 1e-8])]:
        ax.set_ylim(lo, hi)
        theirs = LogFormatterSciNotation(labelOnlyBase=False)
        ours = PlainLogFormatter(labelOnlyBase=False)
        for f in (theirs, ours):
            f.set_axis(ax.yaxis)
            f.set_locs(np.array(values))
        for x in values:
            math_label, plain = theirs(x), ours(x)
            if not math_label:
                assert plain == ""
                continue
            assert "$" not in plain and "\\" not in plain, (x, math_label, plain)
            assert _label_value(plain) == pytest.approx(x, rel=1e-12), (x, math_label, plain)
            checked += 1
    assert checked > 90
    assert ours(-1e-7) == "−10⁻⁷"
    assert plain_text_label(r"$\mathdefault{10^{0.50}}$") == r"$\mathdefault{10^{0.50}}$"
    assert plain_text_label("no maths") == "no maths"


def test_the_run_figure_has_plain_log_labels(result):
    from glass_guidance.plots.ticks import PlainLogFormatter

    fig = scenario_figure(result.run(1), CURVE, tube=0.5)
    FigureCanvasAgg(fig).draw()
    err, curv = fig.axes[1], fig.axes[3]
    assert err.get_yscale() == "log" and curv.get_xscale() == "log"
    for axis in (err.yaxis, curv.xaxis):
        assert isinstance(axis.get_major_formatter(), PlainLogFormatter)
        assert isinstance(axis.get_minor_formatter(), PlainLogFormatter)
        labels = [t.get_text() for t in axis.get_ticklabels() if t.get_text()]
        assert labels and not any("$" in t for t in labels), labels
        assert any(t.startswith("10") for t in labels), labels
