"""Reproduction: the registry, and the produced tables checked against the errata's numbers.

The reference numbers below are typed in from the errata page (``docs/errata.md``) independently of
``glass_guidance.reproduce.references``, so a slip in either place fails the test.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from glass_guidance.reproduce import SECTIONS, ReproductionError, reproduce, resolve_section

# errata.md, Table 2: k_G -> (inside (45, -25), outside (450, -250)) [s]
TABLE2 = {0.02: (22.956, 31.276), 0.04: (14.328, 22.641), 0.06: (11.689, 20.002),
          0.08: (10.444, 18.757), 0.10: (9.729, 18.042)}
# errata.md, Table 3: χ0 [deg] -> (start, authors' code interpolated, paper T_sim) [s]
TABLE3 = {150.73: ("outside", 25.969, 25.978), -119.27: ("outside", 27.186, 26.363),
          90.73: ("outside", 26.356, 27.199), -20.15: ("inside", 16.431, 16.442),
          69.85: ("inside", 17.272, 17.287), -80.15: ("inside", 16.596, 16.598)}
TABLE3_TANA = {"outside": 25.519, "inside": 16.977}
# errata.md, comparative study (ideal kinematics): ε -> (GLASS, arcsine) [s]
COMPARE = {0.05: (74.376, 78.899), 0.5: (57.929, 62.884)}


# ------------------------------------------------------------------ registry (fast)
def _ok(out_dir, progress):
    (out_dir / "ok.txt").write_text("x")
    return "all **good**"


def _boom(out_dir, progress):
    raise RuntimeError("deliberate failure")


def test_registry_runs_in_order_and_survives_a_failing_section(tmp_path):
    sections = [("First", _ok), ("Broken", _boom), ("Missing module", "no_such_section_module"),
                ("Last", "tests_helper_not_there:section"), ("Again", _ok)]
    with pytest.raises(ReproductionError, match="3 section"):
        reproduce(tmp_path, progress=False, sections=sections)
    report = (tmp_path / "report.md").read_text()
    order = [report.index(f"## {i}. {t}") for i, (t, _) in enumerate(sections, 1)]
    assert order == sorted(order)
    assert "deliberate failure" in report
    assert report.count("all **good**") == 2
    status = json.loads((tmp_path / "reproduce.json").read_text())
    assert [s["ok"] for s in status["sections"]] == [True, False, False, False, True]
    # strict=False returns the report instead of raising
    path = reproduce(tmp_path / "lenient", progress=False, sections=sections[:2], strict=False)
    assert path.name == "report.md" and path.exists()


def test_sections_in_worker_processes_give_the_same_report(tmp_path):
    # jobs=2: the named sections run in two spawned workers, the callable one here; the report
    # keeps the registry's order, a failing worker section is reported, and the tables are the
    # ones the sections write in order in this process
    named = [("Table 1", "table1"), ("Sign", "paper_sign")]
    sections = [*named, ("Local", _ok), ("Missing module", "no_such_section_module")]
    with pytest.raises(ReproductionError, match="1 section"):
        reproduce(tmp_path / "par", progress=False, sections=sections, jobs=2)
    reproduce(tmp_path / "seq", progress=False, sections=named, jobs=1)
    report = (tmp_path / "par" / "report.md").read_text()
    order = [report.index(f"## {i}. {t}") for i, (t, _) in enumerate(sections, 1)]
    assert order == sorted(order)
    assert "2 sections at once" in report and "No module named" in report
    assert (tmp_path / "par" / "ok.txt").exists()
    for name in ("table1_initial_conditions", "paper_sign"):
        par = pd.read_csv(tmp_path / "par" / "tables" / f"{name}.csv")
        seq = pd.read_csv(tmp_path / "seq" / "tables" / f"{name}.csv")
        pd.testing.assert_frame_equal(par, seq)
    status = json.loads((tmp_path / "par" / "reproduce.json").read_text())
    assert status["jobs"] == 2 and [s["ok"] for s in status["sections"]] == [
        True, True, True, False]


def test_sections_run_here_when_no_worker_can_start(tmp_path, monkeypatch):
    # e.g. `python -` as the main script: spawned workers cannot import it and the pool breaks;
    # the sections then run in this process and the report is whole
    import concurrent.futures
    from concurrent.futures.process import BrokenProcessPool

    class _Broken:
        def __init__(self, *a, **k):
            pass

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def submit(self, *a, **k):
            raise BrokenProcessPool("no worker could start")

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", _Broken)
    reproduce(tmp_path, progress=False, sections=[("Table 1", "table1"), ("Local", _ok)], jobs=2)
    assert (tmp_path / "tables" / "table1_initial_conditions.csv").exists()
    status = json.loads((tmp_path / "reproduce.json").read_text())
    assert [s["ok"] for s in status["sections"]] == [True, True]


def test_registry_entries_resolve():
    for title, entry in SECTIONS:
        fn = resolve_section(entry)
        assert callable(fn), title
    assert resolve_section("glass_guidance.reproduce.table1:section") is resolve_section("table1")
    assert resolve_section(_ok) is _ok


# ------------------------------------------------------------------ full reproduction (slow)
@pytest.fixture(scope="module")
def out(tmp_path_factory):
    d = tmp_path_factory.mktemp("reproduce")
    report = reproduce(d, progress=False, jobs=2)  # as `glass reproduce` runs it
    assert report == d / "report.md"
    return d


def _csv(out, name):
    return pd.read_csv(out / "tables" / f"{name}.csv")


@pytest.mark.slow
def test_table2_matches_errata(out):
    df = _csv(out, "table2_tube_entry")
    assert len(df) == 10
    for row in df.itertuples():
        ref = TABLE2[round(row.k_G, 2)][0 if row.start == "inside" else 1]
        assert abs(row.T_sim_s - ref) <= 1e-3, row
        assert abs(row.T_closed_form_s - ref) <= 1e-3, row
        assert abs(row.T_sim_s - row.T_closed_form_s) <= 1e-6, row


@pytest.mark.slow
def test_table1_initial_conditions(out):
    df = _csv(out, "table1_initial_conditions").set_index("start")
    assert df.loc["outside", "d0_m"] == pytest.approx(514.78, abs=5e-3)
    assert df.loc["outside", "e0_m"] == pytest.approx(314.78, abs=5e-3)
    assert df.loc["inside", "e0_m"] == pytest.approx(-148.52, abs=5e-3)
    assert df.loc["inside", "gamma0_deg"] == pytest.approx(-29.05, abs=5e-3)


@pytest.mark.slow
def test_table3_matches_authors_code(out):
    df = _csv(out, "table3_heading_mismatch")
    assert len(df) == 6
    for row in df.itertuples():
        start, authors, paper = TABLE3[round(row.chi0_deg, 2)]
        assert row.case == start
        assert abs(row.T_sim_s - authors) <= 0.02, row
        assert row.T_sim_paper_s == pytest.approx(paper)
        assert row.T_ana_s == pytest.approx(TABLE3_TANA[start], abs=1e-3)
        # errata item 5: paper mode settles at the bias, feed-forward removes it
        assert row.final_error_m == pytest.approx(0.09995, abs=1e-4)
        assert abs(row.final_error_feedforward_m) < 1e-3
    outside = df[df.case == "outside"]
    assert outside.T_sim_eps005_s.isna().all()  # 0.05 m tube never entered (bias 0.1 m)
    assert df.T_sim_feedforward_eps005_s.notna().all()
    # erratum 3: the 90° mismatch (χ0 = −119.27°) takes longer than the 60° one
    by_chi = df.set_index(df.chi0_deg.round(2))
    assert by_chi.loc[-119.27, "T_sim_s"] > by_chi.loc[90.73, "T_sim_s"]


@pytest.mark.slow
def test_comparative_study_matches_errata(out):
    df = _csv(out, "comparative_study")
    ideal = df[df.vehicle == "ideal"]
    assert len(ideal) == 4
    for row in ideal.itertuples():
        ref = COMPARE[row.tube_m][0 if row.law == "GLASS" else 1]
        assert abs(row.T_sim_s - ref) <= 1e-3, row
        assert abs(row.T_closed_form_s - ref) <= 1e-3, row
    k_d = df[df.law == "arcsine"].gain.unique()
    assert k_d == pytest.approx([-1.43915], abs=1e-5)
    # GLASS is faster than arcsine for both tubes
    for eps in COMPARE:
        sub = ideal[ideal.tube_m == eps].set_index("law")
        assert sub.loc["GLASS", "T_sim_s"] < sub.loc["arcsine", "T_sim_s"]


@pytest.mark.slow
def test_curves_ideal_tube_entry_equals_closed_form(out):
    df = _csv(out, "curves_tube_entry")
    ideal = df[df.vehicle == "ideal"]
    assert set(ideal.curve) == {"ellipse", "lame"}
    assert set(ideal.side) == {"inside", "outside"}
    assert len(ideal) >= 8
    assert ideal.T_sim_s.notna().all()
    assert np.all(np.abs(ideal.T_sim_s - ideal.T_closed_form_s) <= 1e-3)


@pytest.mark.slow
def test_paper_sign_diverges(out):
    df = _csv(out, "paper_sign").set_index(["law", "start"])
    printed = df.loc["paper's printed sign"]
    fixed = df.loc["corrected sign"]
    assert printed.loc["outside", "final_error_m"] > 3 * printed.loc["outside", "e0_m"]
    assert printed.loc["inside", "min_range_m"] < 1.0  # driven into the centre
    assert printed.tube_entry_s.isna().all()
    assert np.all(np.abs(fixed.final_error_m) < 0.05)
    assert np.all(np.abs(df.e_check_diff_m) < 1e-3)  # simulation follows the closed forms
    inside = printed.loc["inside"]
    assert abs(inside.centre_time_sim_s - inside.centre_time_closed_form_s) < 0.01


@pytest.mark.slow
def test_outputs_and_report(out):
    figures = {p.name for p in (out / "figures").glob("*.png")}
    for name in ("ideal_outside", "ideal_inside", "course_loop_outside", "course_loop_inside",
                 "comparison_course_loop", "ellipse_ideal_outside", "lame_ideal_inside",
                 "ellipse_course_loop_outside", "lame_course_loop_inside",
                 "paper_sign_divergence"):
        assert f"{name}.png" in figures
        assert (out / "figures" / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for table in ("table1_initial_conditions", "table2_tube_entry", "table3_heading_mismatch",
                  "comparative_study", "curves_tube_entry", "paper_sign"):
        assert (out / "tables" / f"{table}.md").read_text().startswith("|")
    assert pd.read_parquet(out / "runs" / "table3_runs.parquet").shape[0] == 24
    report = (out / "report.md").read_text()
    assert "FAILED" not in report
    # the paper's and the errata's numbers appear beside ours
    for value in [*(f"{v:.3f}" for pair in TABLE2.values() for v in pair),
                  *(f"{v[1]:.3f}" for v in TABLE3.values()),
                  *(f"{v[2]:.3f}" for v in TABLE3.values()),
                  *(f"{v:.3f}" for pair in COMPARE.values() for v in pair), "0.09995"]:
        assert value in report, value
    for errata_item in ("Errata item 2", "Errata item 3", "Errata item 4", "Errata item 5"):
        assert errata_item.lower() in report.lower()
    status = json.loads((out / "reproduce.json").read_text())
    assert all(s["ok"] for s in status["sections"])
    assert math.isfinite(status["total_seconds"])
