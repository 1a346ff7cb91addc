"""glass compare in wind: wind cases from speed × direction lists, a summary per law and case."""

from __future__ import annotations

import numpy as np
import pytest

from glass_guidance.compare.runner import WIND_COLUMNS, run_compare, write_compare
from glass_guidance.compare.spec import parse_compare
from glass_guidance.io.scenario import ScenarioError


def _spec(**wind):
    return {
        "curve": {"type": "circle", "radius": 200.0},
        "vehicle": {"model": "course-loop", "speed": 20.0, "feedforward": True},
        "laws": {"names": ["glass", "l1"]},
        "gains": {"mode": "matched", "reference_gain": 0.02, "fixed": ["l1"]},
        "starts": {"range_m": [400.0], "bearing_deg": [-30.0]},
        "run": {"t_final": 100.0, "tube": 0.5, "steady_window": 20.0},
        "wind": {"speed_m_s": [0.0, 5.0], "direction_deg": [0.0, 90.0], **wind},
    }


def test_wind_cases_and_summary(tmp_path):
    spec = parse_compare(_spec())
    assert spec.wind_cases() == [(0.0, 0.0), (5.0, 0.0), (5.0, 90.0)]  # calm once
    res = run_compare(spec)
    tab = res.table
    assert len(tab) == 2 * 3 and set(WIND_COLUMNS) <= set(tab.columns)
    glass = tab[tab["law"] == "glass"]
    assert glass["wind_correction"].tolist() == [False, True, True]  # calm: nothing to correct
    assert (glass["steady_state_error_m"] < 1e-3).all()
    l1 = tab[tab["law"] == "l1"]
    # the baseline sees the ground velocity only: wind leaves an orbit error
    assert (l1["steady_state_error_m"].to_numpy()[1:] > 10 * glass["steady_state_error_m"]
            .to_numpy()[1:]).all()
    off = run_compare(parse_compare(_spec(correction=False))).table
    off_glass = off[off["law"] == "glass"]["steady_state_error_m"].to_numpy()
    assert off_glass[0] == glass["steady_state_error_m"].to_numpy()[0]  # calm: the same run
    assert (off_glass[1:] > 0.5).all()
    files = write_compare(res, tmp_path, figures=False)
    names = {f.name for f in files}
    assert {"wind_summary.csv", "summary.md"} <= names
    text = (tmp_path / "summary.md").read_text()
    assert "## In wind" in text and text.count("| glass | 5 |") == 2
    # a resolved compare file keeps its wind cases
    assert parse_compare(res.spec.to_dict()).wind_cases() == spec.wind_cases()


def test_without_wind_section_the_table_is_unchanged():
    data = _spec()
    data.pop("wind")
    res = run_compare(parse_compare(data))
    assert not set(WIND_COLUMNS) & set(res.table.columns)
    assert np.isfinite(res.table["tube_entry_time_s"]).all()


@pytest.mark.parametrize("wind, match", [
    ({"speed_m_s": [0.0, 20.0]}, "wind.speed_m_s: 20 m/s must be below"),
    ({"speed_m_s": [-1.0]}, "wind.speed_m_s"),
    ({"speed_m_s": [5.0], "toward": [1.0]}, "wind.toward: unknown field"),
])
def test_wind_errors(wind, match):
    data = _spec()
    data["wind"] = wind
    with pytest.raises(ScenarioError, match=match):
        parse_compare(data)
