"""Sweep-file validation, run expansion and seeding (no simulation)."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from glass_guidance.sweep import SweepError, load_sweep, parse_sweep, run_inputs, run_seeds

BASE = {
    "curve": {"type": "circle", "radius": 200.0},
    "guidance": {"law": "glass", "k": 0.02},
    "vehicle": {"model": "course-loop", "speed": 20.0, "k_chi": 50.0, "omega_max": 0.5},
    "initial": {"position": [450.0, -250.0]},
    "run": {"t_final": 10.0, "tube": 0.5, "dt": 0.02},
}


def sweep(**extra):
    return {"base": BASE, **extra}


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        (sweep(grid={"guidance.kk": [1.0]}), "grid.guidance.kk: unknown field"),
        (sweep(grid={"nosection.k": [1.0]}), "grid.nosection.k: unknown field"),
        (sweep(monte_carlo={"n": 3, "vehicle.spd": {"dist": "uniform", "low": 1, "high": 2}}),
         "monte_carlo.vehicle.spd: unknown field"),
        (sweep(grid={"guidance.k": [0.1]}, extra_top=1), "extra_top: unknown field"),
        (sweep(grid={"guidance.k": []}), "grid.guidance.k: empty range"),
        (sweep(grid={"guidance.k": {"start": 0.1, "stop": 0.2, "num": 0}}), "empty range"),
        (sweep(grid={"guidance.k": {"start": 0.3, "stop": 0.2, "step": 0.1}}), "empty range"),
        (sweep(monte_carlo={"n": 2, "guidance.k": {"dist": "uniform", "low": 2, "high": 1}}),
         "monte_carlo.guidance.k: empty range"),
        (sweep(monte_carlo={"n": -5}), "monte_carlo.n: must not be negative"),
        (sweep(grid={"guidance.k": {"start": 0.1, "stop": 0.2, "num": -3}}),
         "grid.guidance.k.num: must not be negative"),
        (sweep(monte_carlo={"n": 2.5}), "monte_carlo.n: must be an integer"),
        (sweep(monte_carlo={"n": 4, "seed": 1.5}), "monte_carlo.seed: must be a non-negative int"),
        (sweep(monte_carlo={"n": 4, "seed": "abc"}), "monte_carlo.seed: must be a non-negative"),
        (sweep(grid={"guidance.k": [0.1]}, seed=True), "seed: must be a non-negative integer"),
        (sweep(grid={"guidance.k": [0.1, -1.0]}), "guidance.k"),
        (sweep(grid={"vehicle.k_chi": [0.0]}), "vehicle.k_chi"),
        (sweep(), "nothing to sweep"),
        (sweep(monte_carlo={"n": 2, "initial.position": {"dist": "gauss"}}),
         "monte_carlo.initial.position.dist: unknown distribution"),
        (sweep(grid={"vehicle.wind": [[1.0]]}), "vehicle.wind"),
        # every distribution's support must lie in the field's valid range (not just draw 0)
        (sweep(monte_carlo={"n": 2, "run.position_noise_std": {
            "dist": "uniform", "low": -0.01, "high": 0.3}}),
         "monte_carlo.run.position_noise_std (uniform low = -0.01): run.position_noise_std"),
        (sweep(monte_carlo={"n": 2, "vehicle.k_chi": {"dist": "uniform", "low": 0.0,
                                                       "high": 5.0}}),
         "monte_carlo.vehicle.k_chi (uniform low = 0.0): vehicle.k_chi"),
        (sweep(monte_carlo={"n": 2, "initial.position": {
            "dist": "uniform", "low": [300.0, -1e400], "high": [400.0, 0.0]}}),
         "monte_carlo.initial.position.low"),
        (sweep(monte_carlo={"n": 2, "vehicle.k_chi": {"dist": "choice",
                                                       "values": [20.0, 50.0, -1.0]}}),
         "monte_carlo.vehicle.k_chi (choice value -1.0): vehicle.k_chi"),
        (sweep(monte_carlo={"n": 2, "vehicle.wind": {"dist": "annulus", "r_min": 0.0,
                                                      "r_max": 1e400}}),
         "monte_carlo.vehicle.wind: empty range"),
        (sweep(monte_carlo={"n": 2, "initial.position": {"dist": "choice",
                                                          "values": [[300.0, 0.0], [1.0]]}}),
         "monte_carlo.initial.position (choice value [1.0])"),
        (sweep(monte_carlo={"n": 2, "vehicle.speed": {"dist": "normal", "mean": 20.0,
                                                       "std": 5.0}}),
         "monte_carlo.vehicle.speed: a normal distribution reaches beyond"),
        (sweep(monte_carlo={"n": 2, "run.position_noise_std": {"dist": "normal", "mean": 0.1,
                                                                "std": 0.05}}),
         "monte_carlo.run.position_noise_std: a normal distribution reaches beyond"),
        (sweep(monte_carlo={"n": 2, "vehicle.speed": {"dist": "normal", "mean": -1.0,
                                                       "std": 0.0}}),
         "monte_carlo.vehicle.speed (normal mean = -1.0)"),
    ],
)
def test_bad_sweep_files_are_rejected_with_one_line(data, needle):
    with pytest.raises(SweepError) as info:
        parse_sweep(data, "bad.toml")
    msg = str(info.value)
    assert needle in msg
    assert msg.startswith("bad.toml: ")
    assert "\n" not in msg


def test_cli_rejects_bad_file_with_status_2_before_running(tmp_path):
    from glass_guidance.cli.sweep import sweep as cmd

    bad = tmp_path / "bad.toml"
    bad.write_text('base = "nope.toml"\n[grid]\n"guidance.k" = [0.1]\n')
    out = tmp_path / "out"
    res = CliRunner().invoke(cmd, [str(bad), "--out", str(out)])
    assert res.exit_code == 2
    assert "base: file not found" in res.output
    assert not out.exists()
    bad.write_text('[monte_carlo]\nn = -1\n')
    res = CliRunner().invoke(cmd, [str(bad), "--out", str(out)])
    assert res.exit_code == 2 and "monte_carlo.n" in res.output and not out.exists()


def test_supports_inside_the_valid_range_are_accepted():
    spec = parse_sweep(sweep(monte_carlo={
        "n": 3,
        "initial.position": {"dist": "normal", "mean": [450.0, -250.0], "std": [10.0, 5.0]},
        "initial.course_deg": {"dist": "normal", "mean": 0.0, "std": 90.0},
        "vehicle.wind": {"dist": "annulus", "r_min": 0.0, "r_max": 3.0},
        "vehicle.speed": {"dist": "normal", "mean": 20.0, "std": 0.0},
        "vehicle.k_chi": {"dist": "loguniform", "low": 10.0, "high": 90.0},
        "run.position_noise_std": {"dist": "uniform", "low": 0.0, "high": 0.3}}))
    assert spec.n_runs == 3


def test_base_file_relative_to_sweep_and_inline_override(tmp_path):
    (tmp_path / "b.toml").write_text(
        '[curve]\ntype="circle"\nradius=100.0\n[guidance]\nlaw="glass"\n'
        '[vehicle]\nmodel="kinematic"\n[initial]\nposition=[300.0, 0.0]\n')
    (tmp_path / "s.toml").write_text(
        'base = "b.toml"\n[curve]\nradius = 150.0\n[grid]\n"guidance.k" = [0.01, 0.02]\n')
    spec = load_sweep(tmp_path / "s.toml")
    assert spec.base["curve"] == {"type": "circle", "radius": 150.0}
    assert spec.n_runs == 2


def test_grid_expansion_order_and_ranges():
    spec = parse_sweep(sweep(grid={
        "guidance.k": {"start": 0.01, "stop": 0.03, "step": 0.01},
        "vehicle.k_chi": {"start": 10.0, "stop": 40.0, "num": 4},
    }))
    assert spec.grid_shape == (3, 4) and spec.n_runs == 12
    vals, _ = run_inputs(spec, np.arange(12))
    assert [v["guidance.k"] for v in vals[:5]] == pytest.approx([0.01] * 4 + [0.02])
    assert [v["vehicle.k_chi"] for v in vals[:4]] == pytest.approx([10, 20, 30, 40])


def test_run_seeds_are_the_spawned_children():
    kids = np.random.SeedSequence(123).spawn(50)
    want = np.array([k.generate_state(1, np.uint64)[0] for k in kids], dtype=np.uint64)
    idx = np.array([49, 0, 7, 7, 31])
    assert np.array_equal(run_seeds(123, idx), want[idx])
    assert len(set(want.tolist())) == 50


def test_draws_depend_only_on_run_index_and_respect_supports():
    spec = parse_sweep(sweep(monte_carlo={
        "n": 500, "seed": 9,
        "initial.position": {"dist": "annulus", "r_min": 20.0, "r_max": 600.0},
        "initial.course_deg": {"dist": "uniform", "low": -180.0, "high": 180.0},
        "vehicle.speed": {"dist": "loguniform", "low": 10.0, "high": 30.0},
    }))
    vals, seeds = run_inputs(spec, np.arange(500))
    sub, sub_seeds = run_inputs(spec, np.array([499, 3, 250]))
    assert sub == [vals[499], vals[3], vals[250]]
    assert np.array_equal(sub_seeds, seeds[[499, 3, 250]])
    r = np.hypot(*np.array([v["initial.position"] for v in vals]).T)
    assert r.min() >= 20.0 and r.max() <= 600.0
    # uniform in area: the median radius is sqrt((20² + 600²)/2) ≈ 424 m, not 310 m
    assert 380 < np.median(r) < 470
    c = np.array([v["initial.course_deg"] for v in vals])
    assert c.min() >= -180 and c.max() <= 180 and abs(c.mean()) < 20
    other = parse_sweep(sweep(monte_carlo={**{"n": 500, "seed": 10}, "initial.position": {
        "dist": "annulus", "r_min": 20.0, "r_max": 600.0}}))
    assert run_inputs(other, np.array([0]))[0][0]["initial.position"] != vals[0]["initial.position"]


def test_common_random_numbers_repeat_draws_across_grid_points():
    spec = parse_sweep(sweep(grid={"guidance.k": [0.01, 0.02]}, monte_carlo={
        "n": 3, "common_random_numbers": True,
        "initial.course_deg": {"dist": "uniform", "low": -180.0, "high": 180.0}}))
    vals, seeds = run_inputs(spec, np.arange(6))
    assert [v["initial.course_deg"] for v in vals[:3]] == [v["initial.course_deg"]
                                                           for v in vals[3:]]
    assert np.array_equal(seeds[:3], seeds[3:])
