"""Plots: four panels with the right data, tube/limit lines, and no files, no simulations."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from glass_guidance import Circle, CourseLoop, Glass, simulate
from glass_guidance.plots import PANEL_TITLES, collect_runs, four_panel, scenario_figure
from glass_guidance.sim import kernel as sim_kernel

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
    monkeypatch.setattr(sim_kernel, "call_run_batch", forbidden)
    monkeypatch.setattr(sim_kernel, "batch_kernel", forbidden)
    yield tmp_path
    assert list(tmp_path.iterdir()) == []


def _data_lines(ax):
    """Lines of an axes that carry more than a handful of samples (not axhlines/markers)."""
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 10]


def test_four_panel_has_four_axes_with_the_runs_data(result, no_side_effects):
    fig = four_panel(result, CURVE, ["inside", "outside"], tube=0.5, omega_max=0.5)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 4
    assert [ax.get_title() for ax in fig.axes] == list(PANEL_TITLES)
    traj, err, rate, curv = fig.axes
    # trajectory: the standoff curve plus one line per run
    assert len(_data_lines(traj)) == 3
    for i, ax in enumerate((err, rate, curv)):
        assert len(_data_lines(ax)) == 2, PANEL_TITLES[i + 1]
    for i in range(2):
        ts = result.run(i).to_pandas()
        np.testing.assert_allclose(_data_lines(err)[i].get_ydata(), ts["e"])
        np.testing.assert_allclose(_data_lines(err)[i].get_xdata(), ts["t"])
        np.testing.assert_allclose(_data_lines(rate)[i].get_ydata(), ts["turn_rate"])
        np.testing.assert_allclose(_data_lines(curv)[i].get_xdata(), ts["e"])
        np.testing.assert_allclose(_data_lines(curv)[i].get_ydata(), ts["curvature"])
        np.testing.assert_allclose(_data_lines(traj)[i + 1].get_xdata(), ts["x"])
    # the standoff curve really is the curve
    pts = np.column_stack([_data_lines(traj)[0].get_xdata(), _data_lines(traj)[0].get_ydata()])
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), 200.0)


def test_tube_and_turn_rate_lines(result, no_side_effects):
    def hlines(ax):
        return sorted(float(ln.get_ydata()[0]) for ln in ax.get_lines()
                      if len(ln.get_ydata()) == 2 and ln.get_ydata()[0] == ln.get_ydata()[1])

    fig = four_panel(result, CURVE, tube=0.5, omega_max=0.4)
    assert hlines(fig.axes[1]) == [-0.5, 0.5]
    assert hlines(fig.axes[2]) == [-0.4, 0.4]
    bare = four_panel(result, CURVE, error_scale="linear")
    assert hlines(bare.axes[1]) == []
    assert hlines(bare.axes[2]) == []
    inf = four_panel(result, CURVE, omega_max=float("inf"))
    assert hlines(inf.axes[2]) == []


def test_four_panel_rejects_bad_input(result):
    with pytest.raises(ValueError, match="labels"):
        four_panel(result, CURVE, ["only one"])
    with pytest.raises(ValueError, match="error_scale"):
        four_panel(result, CURVE, error_scale="log")
    with pytest.raises(TypeError):
        four_panel([object()], CURVE)
    with pytest.raises(ValueError, match="no runs"):
        four_panel([], CURVE)


def test_collect_runs_mixes_results_and_series(result):
    runs = collect_runs([result, result.run(1)])
    assert len(runs) == 3
    np.testing.assert_allclose(runs[2]["e"], result.run(1)["e"])


def test_scenario_figure_single_run(result, no_side_effects):
    fig = scenario_figure(result.run(1), CURVE, tube=0.5, omega_max=0.5, title="x")
    assert len(fig.axes) == 6
    assert [ax.get_title() for ax in fig.axes[:4]] == list(PANEL_TITLES)
    assert all(_data_lines(ax) for ax in fig.axes[1:])
    course = _data_lines(fig.axes[4])
    np.testing.assert_allclose(np.radians(course[0].get_ydata()),
                               np.unwrap(result.run(1)["chi"]))
    with pytest.raises(ValueError, match="one run"):
        scenario_figure(result, CURVE)
