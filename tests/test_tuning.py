"""Gain selection under a turn-rate limit."""

import math

import numpy as np
import pytest

from glass_guidance import Circle
from glass_guidance.analysis.closed_form import tube_entry_time
from glass_guidance.analysis.tuning import evaluate_gains, tune_law
from glass_guidance.laws.registry import make_law

CIRCLE = Circle(radius=200.0)
V, WMAX, START, EPS = 20.0, 0.5, (450.0, -250.0), 0.05


def _glass_peak_closed_form(k: float, e0: float, r: float = 200.0) -> float:
    # along GLASS's ideal trajectory on a circle the turn rate is V*kappa(e),
    # kappa = sech(k e) (1/(r + e) - k tanh(k e)); e sweeps monotonically from e0 to the tube
    e = np.linspace(EPS, e0, 400001)
    kappa = (1 / np.cosh(k * e)) * (1 / (r + e) - k * np.tanh(k * e))
    return float(V * np.max(np.abs(kappa)))


@pytest.mark.slow
def test_glass_best_gain_paper_outside_start():
    res = tune_law(make_law("glass", CIRCLE, 1), V, WMAX, [START], tube=EPS, t_final=80.0)
    e0 = math.hypot(*START) - 200.0
    # independent answer: the largest k whose closed-form peak turn rate is <= omega_max
    lo, hi = 0.01, 0.2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _glass_peak_closed_form(mid, e0) <= WMAX else (lo, mid)
    assert res.feasible
    assert res.gain == pytest.approx(lo, rel=2e-4)
    assert res.peak_turn_rate_rad_s <= WMAX
    assert res.peak_turn_rate_check_rad_s == pytest.approx(res.peak_turn_rate_rad_s, rel=1e-9)
    assert res.tube_time_s == pytest.approx(float(tube_entry_time(e0, res.gain, V, EPS)),
                                            abs=1e-3)
    # one step beyond the selected gain breaks the limit
    over = evaluate_gains(res.law, [res.gain * 1.002], V, [START], tube=EPS, t_final=80.0)
    assert over["peak_turn_rate_rad_s"].max() > WMAX
    assert "closed-form" in res.rate_method


@pytest.mark.slow
def test_rate_native_law_respects_limit_and_larger_limit_is_faster():
    law = make_law("l1", CIRCLE, -1)
    starts = [[450.0, 250.0], [60.0, 20.0]]
    a = tune_law(law, V, 0.5, starts, courses=[math.pi, 0.0], tube=0.5, t_final=120.0,
                 n_grid=13, n_refine=3)
    b = tune_law(law, V, 0.8, starts, courses=[math.pi, 0.0], tube=0.5, t_final=120.0,
                 n_grid=13, n_refine=3)
    assert a.feasible and b.feasible
    assert a.peak_turn_rate_rad_s <= 0.5 and b.peak_turn_rate_rad_s <= 0.8
    assert b.tube_time_s <= a.tube_time_s
    assert math.isnan(a.peak_turn_rate_check_rad_s) and "rate-native" in a.rate_method
    assert len(a.per_start) == 2


def test_infeasible_everywhere_is_reported_not_hidden():
    res = tune_law(make_law("glass", CIRCLE, 1), V, 1e-3, [START], tube=EPS, t_final=80.0,
                   n_grid=5, n_refine=1)
    assert not res.feasible
    assert res.peak_turn_rate_rad_s > 1e-3


@pytest.mark.parametrize("kw, match", [({"omega_max": 0.0}, "omega_max"),
                                       ({"speed": -1.0}, "speed"),
                                       ({"bounds": (1.0, 0.1)}, "bounds"),
                                       ({"objective": "median"}, "objective")])
def test_bad_arguments(kw, match):
    args = {"speed": V, "omega_max": WMAX, **kw}
    with pytest.raises(ValueError, match=match):
        tune_law(make_law("glass", CIRCLE, 1), args.pop("speed"), args.pop("omega_max"),
                 [START], **args)
