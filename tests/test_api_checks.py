"""The Python API checks its arguments as the scenario schema does, and the CLI never crashes.

Part 1: every public constructor and function gets arguments of the wrong kind (``TypeError``)
or out of range (``ValueError``); the message starts with the argument's name.
Part 2: the closed forms stay finite where their textbook form under/overflows.
Part 3: a few hundred malformed scenario, compare and sweep files (each field × negative, zero,
1e-308, 1e308, NaN, inf, wrong type, missing, ...) through the CLI in-process: exit status 0
or 2, never a traceback, and every error line names its file and a field.
"""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import tomli_w
from click.testing import CliRunner

from glass_guidance.analysis import closed_form as cf
from glass_guidance.cli import main
from glass_guidance.geometry import Circle, Ellipse, Lame
from glass_guidance.laws import LAWS, Glass
from glass_guidance.sim import initial_states, simulate, simulate_packed
from glass_guidance.vehicles import VEHICLES, CourseLoop, Kinematic

NAN, INF = math.nan, math.inf
CIRCLE = Circle(radius=200.0)
LAW = Glass(curve=CIRCLE, k=0.02)
VEH = Kinematic(speed=20.0)
START = [450.0, -250.0]


def _expect(fn: Callable[[], Any], exc: type[Exception], name: str) -> None:
    with pytest.raises(exc) as info:
        fn()
    assert type(info.value) is exc or (exc is ValueError and isinstance(info.value, ValueError))
    msg = str(info.value)
    assert re.match(rf"{re.escape(name)}\b", msg), msg
    assert "\n" not in msg


# ----------------------------------------------------------------------------- constructors
_CTOR = [
    ("rotation", ValueError, lambda: Ellipse(a=300.0, b=150.0, rotation=NAN)),
    ("rotation", ValueError, lambda: Circle(radius=1.0, rotation=INF)),
    ("rotation", TypeError, lambda: Circle(radius=1.0, rotation="0")),
    ("radius", TypeError, lambda: Circle(radius="200")),
    ("radius", TypeError, lambda: Circle(radius=None)),
    ("radius", TypeError, lambda: Circle(radius=True)),
    ("radius", TypeError, lambda: Circle(radius=[200.0])),
    ("radius", ValueError, lambda: Circle(radius=NAN)),
    ("radius", ValueError, lambda: Circle(radius=INF)),
    ("radius", ValueError, lambda: Circle(radius=-1.0)),
    ("radius", ValueError, lambda: Circle(radius=0.0)),
    ("radius", ValueError, lambda: Circle(radius=1e-308)),
    ("radius", ValueError, lambda: Circle(radius=1e308)),
    ("center", ValueError, lambda: Circle(radius=1.0, center=(NAN, 0.0))),
    ("center", ValueError, lambda: Circle(radius=1.0, center=(1e8, 0.0))),
    ("center", ValueError, lambda: Circle(radius=1.0, center=(0.0, -1e308))),
    ("center", ValueError, lambda: Circle(radius=1.0, center=(1.0, 2.0, 3.0))),
    ("center", TypeError, lambda: Circle(radius=1.0, center="ab")),
    ("center", TypeError, lambda: Circle(radius=1.0, center=5.0)),
    ("a", ValueError, lambda: Ellipse(a=0.0, b=1.0)),
    ("a", ValueError, lambda: Ellipse(a=1e9, b=1.0)),
    ("b", TypeError, lambda: Ellipse(a=1.0, b="1")),
    ("b", ValueError, lambda: Lame(a=1.0, b=NAN, n=4.0)),
    ("n", ValueError, lambda: Lame(a=1.0, b=1.0, n=1.9)),
    ("n", ValueError, lambda: Lame(a=1.0, b=1.0, n=NAN)),
    ("n", ValueError, lambda: Lame(a=1.0, b=1.0, n=INF)),
    ("n", TypeError, lambda: Lame(a=1.0, b=1.0, n="4")),
    ("curve", TypeError, lambda: Glass(curve="circle")),
    ("curve", TypeError, lambda: Glass(curve=None)),
    ("curve", TypeError, lambda: Glass(curve=CIRCLE.params())),
    ("k", TypeError, lambda: Glass(curve=CIRCLE, k=None)),
    ("k", TypeError, lambda: Glass(curve=CIRCLE, k="abc")),
    ("k", TypeError, lambda: Glass(curve=CIRCLE, k=True)),
    ("k", ValueError, lambda: Glass(curve=CIRCLE, k=NAN)),
    ("k", ValueError, lambda: Glass(curve=CIRCLE, k=INF)),
    ("k", ValueError, lambda: Glass(curve=CIRCLE, k=0.0)),
    ("k", ValueError, lambda: Glass(curve=CIRCLE, k=-0.02)),
    ("direction", ValueError, lambda: Glass(curve=CIRCLE, direction=0)),
    ("direction", ValueError, lambda: Glass(curve=CIRCLE, direction=2)),
    ("direction", ValueError, lambda: Glass(curve=CIRCLE, direction=True)),
    ("direction", ValueError, lambda: Glass(curve=CIRCLE, direction="ccw")),
    ("paper_sign", TypeError, lambda: Glass(curve=CIRCLE, paper_sign="yes")),
    ("speed", ValueError, lambda: Kinematic(speed=NAN)),
    ("speed", ValueError, lambda: Kinematic(speed=-20.0)),
    ("speed", TypeError, lambda: Kinematic(speed="20")),
    ("k_chi", TypeError, lambda: CourseLoop(speed=20.0, k_chi=None)),
    ("k_chi", ValueError, lambda: CourseLoop(speed=20.0, k_chi=0.0)),
    ("omega_max", ValueError, lambda: CourseLoop(speed=20.0, omega_max=NAN)),
    ("tau_filter", ValueError, lambda: CourseLoop(speed=20.0, tau_filter=-1.0)),
    ("feedforward", TypeError, lambda: CourseLoop(speed=20.0, feedforward="no")),
]


@pytest.mark.parametrize(("name", "exc", "fn"), _CTOR,
                         ids=[f"{n}-{i}" for i, (n, _, _) in enumerate(_CTOR)])
def test_constructors_name_the_bad_argument(name, exc, fn):
    _expect(fn, exc, name)


_GAIN_BAD = [(None, TypeError), ("abc", TypeError), ([1.0], TypeError), (NAN, ValueError),
             (INF, ValueError)]


@pytest.mark.parametrize("law", sorted(LAWS.names()))
@pytest.mark.parametrize(("value", "exc"), _GAIN_BAD, ids=["None", "str", "list", "nan", "inf"])
def test_every_laws_gain_is_checked(law, value, exc):
    cls = LAWS[law]
    _expect(lambda: cls(curve=CIRCLE, **{cls.gain_field: value}), exc, cls.gain_field)


# ----------------------------------------------------------------------------- simulate
OS4 = VEHICLES["os4"]()
_SIM: list[tuple[str, type[Exception], dict[str, Any]]] = [
    ("law", TypeError, {"law": "glass"}),
    ("law", TypeError, {"law": None}),
    ("vehicle", TypeError, {"vehicle": "kinematic"}),
    ("vehicle", TypeError, {"vehicle": None}),
    ("positions", TypeError, {"positions": "abc"}),
    ("positions", TypeError, {"positions": None}),
    ("positions", TypeError, {"positions": [[1.0, 2.0], [3.0]]}),
    ("positions", TypeError, {"positions": [True, False]}),
    ("positions", ValueError, {"positions": np.zeros((0, 2))}),
    ("positions", ValueError, {"positions": [[1.0]]}),
    ("positions", ValueError, {"positions": [450.0]}),
    ("positions", ValueError, {"positions": [450.0, -250.0, 10.0]}),
    ("positions", ValueError, {"positions": [[450.0, -250.0, 10.0]]}),
    ("positions", ValueError, {"positions": np.zeros((1, 1, 2)) + 5.0}),
    ("positions", ValueError, {"positions": [NAN, 0.0]}),
    ("positions", ValueError, {"positions": [INF, 0.0]}),
    ("positions", ValueError, {"positions": [1e8, 0.0]}),
    ("positions", ValueError, {"positions": [0.0, -1e308]}),
    ("positions", ValueError, {"positions": [0.0, 0.0]}),
    ("positions", ValueError, {"positions": [1e-300, 0.0]}),
    # a 3-D vehicle takes [x, y, z] or planar [x, y] starts (at its initial altitude), no more
    ("positions", ValueError, {"vehicle": OS4, "positions": [40.0, 0.0, 2.0, 1.0]}),
    ("positions", ValueError, {"vehicle": OS4, "positions": [[40.0, 0.0, 2.0, 1.0]]}),
    ("courses", ValueError, {"courses": [1.0, 2.0]}),
    ("courses", ValueError, {"courses": [[1.0]]}),
    ("courses", ValueError, {"courses": INF}),
    ("courses", ValueError, {"positions": [START, START], "courses": [0.0, 1.0, 2.0]}),
    ("courses", TypeError, {"courses": "north"}),
    ("t_final", ValueError, {"t_final": NAN}),
    ("t_final", ValueError, {"t_final": INF}),
    ("t_final", ValueError, {"t_final": 0.0}),
    ("t_final", ValueError, {"t_final": -1.0}),
    ("t_final", TypeError, {"t_final": "1"}),
    ("t_final", TypeError, {"t_final": None}),
    ("tube", ValueError, {"tube": NAN}),
    ("tube", ValueError, {"tube": 0.0}),
    ("tube", ValueError, {"tube": -0.5}),
    ("tube", ValueError, {"tube": INF}),
    ("tube", TypeError, {"tube": "0.5"}),
    ("tube", TypeError, {"tube": [0.5, 0.5]}),
    ("dt", ValueError, {"dt": NAN}),
    ("dt", ValueError, {"dt": 0.0}),
    ("dt", ValueError, {"dt": -0.01}),
    ("dt", ValueError, {"dt": INF}),
    ("dt", TypeError, {"dt": "0.01"}),
    ("record", TypeError, {"record": "yes"}),
    ("record", TypeError, {"record": 1}),
    ("record_dt", ValueError, {"record_dt": 0.0}),
    ("record_dt", ValueError, {"record_dt": -0.05}),
    ("record_dt", ValueError, {"record_dt": NAN}),
    ("record_dt", ValueError, {"record_dt": INF}),
    ("record_dt", TypeError, {"record_dt": "0.05"}),
    ("steady_window", ValueError, {"steady_window": NAN}),
    ("steady_window", ValueError, {"steady_window": -1.0}),
    ("steady_window", ValueError, {"steady_window": 0.0}),
    ("steady_window", ValueError, {"steady_window": INF}),
    ("steady_window", TypeError, {"steady_window": None}),
    ("noise_std", ValueError, {"noise_std": -1.0}),
    ("noise_std", ValueError, {"noise_std": NAN}),
    ("noise_std", ValueError, {"noise_std": INF}),
    ("noise_std", ValueError, {"noise_std": [0.1, 0.2]}),
    ("noise_std", TypeError, {"noise_std": "big"}),
    ("noise_seed", ValueError, {"noise_seed": -1}),
    ("noise_seed", ValueError, {"noise_seed": 1.5}),
    ("noise_seed", ValueError, {"noise_seed": [1, 2]}),
]


@pytest.mark.parametrize(("name", "exc", "change"), _SIM,
                         ids=[f"{n}-{i}" for i, (n, _, _) in enumerate(_SIM)])
def test_simulate_names_the_bad_argument(name, exc, change):
    kw: dict[str, Any] = {"law": LAW, "vehicle": VEH, "positions": START, "t_final": 1.0,
                          **change}
    _expect(lambda: simulate(kw.pop("law"), kw.pop("vehicle"), kw.pop("positions"), **kw),
            exc, name)


@pytest.mark.parametrize(("name", "exc", "change"),
                         [c for c in _SIM if c[0] in ("law", "vehicle", "positions", "courses")],
                         ids=lambda v: str(v)[:40])
def test_initial_states_names_the_bad_argument(name, exc, change):
    kw = {"law": LAW, "vehicle": VEH, "positions": START, **change}
    _expect(lambda: initial_states(kw["law"], kw["vehicle"], kw["positions"],
                                   kw.get("courses")), exc, name)


_PACKED = [
    ("t_final", ValueError, {"t_final": NAN}),
    ("t_final", TypeError, {"t_final": "10"}),
    ("dt", ValueError, {"dt": 0.0}),
    ("record_dt", ValueError, {"record_dt": NAN}),
    ("record_dt", ValueError, {"record_dt": -1.0}),
    ("steady_window", ValueError, {"steady_window": -1.0}),
    ("speed", ValueError, {"speed": -1.0}),
    ("speed", ValueError, {"speed": [20.0, 20.0, 20.0]}),
    ("tube", ValueError, {"tube": [0.1, 0.2, 0.3]}),
    ("tube", ValueError, {"tube": 0.0}),
    ("threads", ValueError, {"threads": 0}),
    ("threads", ValueError, {"threads": 1.5}),
    ("threads", ValueError, {"threads": True}),
    ("noise_seed", ValueError, {"noise_seed": -3}),
    ("noise_std", ValueError, {"noise_std": -0.1}),
    ("record", TypeError, {"record": "no"}),
]


@pytest.mark.parametrize(("name", "exc", "change"), _PACKED,
                         ids=[f"{n}-{i}" for i, (n, _, _) in enumerate(_PACKED)])
def test_simulate_packed_names_the_bad_argument(name, exc, change):
    s0 = initial_states(LAW, VEH, [START, [100.0, 50.0]])
    kw: dict[str, Any] = {"tube": 0.5, "t_final": 1.0, "dt": 0.01, **change}
    _expect(lambda: simulate_packed(Glass, Kinematic, LAW.params(), CIRCLE.params(),
                                    VEH.params(), s0, kw.pop("tube"), kw.pop("t_final"),
                                    kw.pop("dt"), **kw), exc, name)


def test_record_dt_beyond_t_final_records_start_and_end():
    res = simulate(LAW, VEH, START, t_final=1.0, record_dt=1e308)
    assert res.time.tolist() == [0.0, 1.0]


_CMD = [
    ("x", TypeError, {"x": "a"}),
    ("x", TypeError, {"x": None}),
    ("x", ValueError, {"x": INF}),
    ("y", TypeError, {"y": [1.0, "b"]}),
    ("y", ValueError, {"y": -INF}),
    ("course", TypeError, {"course": "c"}),
    ("course", ValueError, {"course": INF}),
    ("speed", ValueError, {"speed": 0.0}),
    ("speed", ValueError, {"speed": -20.0}),
    ("speed", ValueError, {"speed": INF}),
    ("speed", TypeError, {"speed": "fast"}),
    ("x, y", ValueError, {"x": [1.0, 2.0], "y": [1.0, 2.0, 3.0]}),
    ("x, y", ValueError, {"x": [1.0, 2.0], "speed": [1.0, 2.0, 3.0]}),
]


@pytest.mark.parametrize("law", ["glass", "arcsine", "l1"])
@pytest.mark.parametrize(("name", "exc", "change"), _CMD,
                         ids=[f"{n}-{i}" for i, (n, _, _) in enumerate(_CMD)])
def test_command_names_the_bad_argument(law, name, exc, change):
    kw: dict[str, Any] = {"x": 450.0, "y": -250.0, "course": None, "speed": 20.0, **change}
    obj = LAWS[law](curve=CIRCLE)
    _expect(lambda: obj.command(**kw), exc, name)


# ----------------------------------------------------------------------------- closed forms
_GOOD = {
    "tube_entry_time": {"e0": 314.78, "k": 0.02, "speed": 20.0, "tube": 0.05},
    "error_trajectory": {"t": [0.0, 1.0], "e0": 314.78, "k": 0.02, "speed": 20.0},
    "lyapunov": {"e": [1.0, -3.0], "k": 0.02},
    "lyapunov_rate": {"e": [1.0, -3.0], "k": 0.02, "speed": 20.0},
    "look_angle_slope_bound": {"k": 0.02, "a": [0.0, 1.0]},
    "arcsine_gain_bound": {"e_d0": -0.5},
    "arcsine_tube_time": {"d0": 650.0, "r_d": 200.0, "k_d": -1.4, "speed": 20.0, "tube": 0.05},
    "course_loop_bias": {"speed": 20.0, "r_d": 200.0, "k_chi": 50.0, "k": 0.02, "tau": 0.0,
                         "feedforward": False},
}
#: arguments that must be > 0 (the others: any finite number)
_POSITIVE = {"k", "speed", "tube", "r_d", "k_chi", "d0"}
_SIGNED_SPEED = {"error_trajectory"}  # the paper's printed sign is V -> -V


def _closed_form_cases() -> Iterator[tuple[str, str, Any, type[Exception]]]:
    for fn, good in _GOOD.items():
        for arg in good:
            if arg == "feedforward":
                yield fn, arg, "yes", TypeError
                yield fn, arg, 1, TypeError
                continue
            yield fn, arg, NAN, ValueError
            yield fn, arg, "abc", TypeError
            yield fn, arg, None, TypeError
            if arg not in ("k_chi",):
                yield fn, arg, INF, ValueError
            if arg in _POSITIVE and not (arg == "speed" and fn in _SIGNED_SPEED):
                yield fn, arg, 0.0, ValueError
                yield fn, arg, -1.0, ValueError
            if arg == "tau":
                yield fn, arg, -0.1, ValueError
    yield "arcsine_tube_time", "k_d", 1.0, ValueError
    yield "arcsine_tube_time", "d0", 150.0, ValueError
    yield "tube_entry_time", "e0", [1.0, 2.0, 3.0], ValueError  # shapes: "e0, speed, tube"
    yield "course_loop_bias", "k_chi", 0.01, ValueError  # lag of more than half a turn


_CF = list(_closed_form_cases())


@pytest.mark.parametrize(("fn", "arg", "value", "exc"), _CF,
                         ids=[f"{f}-{a}-{v!r}" for f, a, v, _ in _CF])
def test_closed_forms_name_the_bad_argument(fn, arg, value, exc):
    kw = {**_GOOD[fn], arg: value}
    if fn == "tube_entry_time" and isinstance(value, list):
        kw["speed"] = [20.0, 20.0]
    func = getattr(cf, fn)
    name = "k_chi" if (fn, arg, value) == ("course_loop_bias", "k_chi", 0.01) else arg
    _expect(lambda: func(**kw), exc, name)


def test_closed_forms_accept_their_good_arguments():
    for fn, good in _GOOD.items():
        assert np.all(np.isfinite(getattr(cf, fn)(**good))), fn


# ----------------------------------------------------------------------------- log space
@pytest.mark.parametrize("k", [1e-300, 1e-200, 1e-30, 1e-8])
@pytest.mark.parametrize("tube", [1e-308, 5e-324, 1e-30, 0.05])
def test_tube_time_is_finite_for_tiny_gains_and_tubes(k, tube):
    e0, v = 314.78, 20.0
    t = float(cf.tube_entry_time(e0, k, v, tube))
    # k e0 << 1: sinh(x) = x (1 + x²/6 + ...), so k V T = ln(e0/ε) + (k e0)²/6 - (k ε)²/6
    expect = (math.log(e0) - math.log(tube) + (k * e0) ** 2 / 6) / k / v
    assert math.isfinite(t) and t == pytest.approx(expect, rel=1e-12)


@pytest.mark.parametrize("tube", [1e-308, 5e-324, 1e-100])
def test_tube_time_tiny_tube_matches_the_textbook_form_in_logs(tube):
    e0, k, v = 314.78, 0.02, 20.0
    expect = (math.log(math.sinh(k * e0)) - math.log(k) - math.log(tube)) / (k * v)
    assert float(cf.tube_entry_time(e0, k, v, tube)) == pytest.approx(expect, rel=1e-13)


def test_tube_time_agrees_with_the_textbook_form_where_that_is_exact():
    rng = np.random.default_rng(4)
    e0 = rng.uniform(-600.0, 600.0, 200)
    k = 0.05
    tube = rng.uniform(0.01, 2.0, 200)
    t = cf.tube_entry_time(e0, k, 20.0, tube)
    ref = np.where(np.abs(e0) > tube,
                   np.log(np.sinh(k * np.abs(e0)) / np.sinh(k * tube)) / (k * 20.0), 0.0)
    np.testing.assert_allclose(t, ref, rtol=1e-11, atol=1e-12)


def test_error_trajectory_far_field_and_tiny_gain():
    # far field: sinh overflows in the textbook form; e(t) = e0 - V t while k e >> 1
    e = cf.error_trajectory([0.0, 10.0, 100.0], 1e6, 1.0, 20.0)
    np.testing.assert_allclose(e, [1e6, 1e6 - 200.0, 1e6 - 2000.0], rtol=1e-15)
    # tiny gain: ė = -V tanh(k e) ≈ -V k e, e(t) = e0 exp(-k V t)
    e = cf.error_trajectory([0.0, 1e299], 300.0, 1e-300, 20.0)
    np.testing.assert_allclose(e, [300.0, 300.0 * math.exp(-1e-300 * 20.0 * 1e299)],
                               rtol=1e-12)
    # the paper's printed sign (speed -> -V) grows the error
    assert cf.error_trajectory(2.0, 300.0, 0.02, -20.0) > 300.0


def test_lyapunov_tiny_and_huge_arguments():
    assert float(cf.lyapunov(314.0, 1e-300)) == pytest.approx(0.5 * 1e-300 * 314.0**2)
    assert float(cf.lyapunov(1e300, 1.0)) == pytest.approx(1e300)
    e = np.array([3.0, 40.0, -200.0])
    np.testing.assert_allclose(cf.lyapunov(e, 0.05), np.log(np.cosh(0.05 * e)) / 0.05,
                               rtol=1e-12)
    x = 0.05 * 0.1  # ln cosh x = x²/2 − x⁴/12 + x⁶/45 − ... (cosh(x) − 1 is not exact here)
    assert float(cf.lyapunov(0.1, 0.05)) == pytest.approx((x**2 / 2 - x**4 / 12 + x**6 / 45)
                                                          / 0.05, rel=1e-14)


@pytest.mark.parametrize(("speed", "r_d", "k_chi", "k", "tau", "ff"), [
    (20.0, 200.0, 50.0, 0.02, 0.0, False),
    (20.0, 200.0, 3.0, 0.02, 0.6, True),
    (20.0, 200.0, 3.0, 0.02, 0.6, False),
    (20.0, 200.0, 50.0, 1e-300, 0.0, False),
    (20.0, 200.0, 50.0, 1e300, 0.0, False),
    (20.0, 200.0, 0.2, 0.02, 0.0, False),
])
def test_course_loop_bias_solves_its_equation(speed, r_d, k_chi, k, tau, ff):
    e = cf.course_loop_bias(speed, r_d, k_chi, k, tau=tau, feedforward=ff)
    lag = tau + (0.0 if ff else 1.0 / k_chi)
    assert math.isfinite(e) and e > 0
    assert math.tanh(k * e) == pytest.approx(math.sin(speed / (r_d + e) * lag), rel=1e-12)


# ----------------------------------------------------------------------------- CLI fuzz
_BAD: list[tuple[str, Any]] = [
    ("neg", -1.0), ("zero", 0.0), ("tiny", 1e-308), ("huge", 1e308), ("nan", NAN),
    ("inf", INF), ("str", "abc"), ("nanstr", "nan"), ("list", [1.0]), ("bool", True),
    ("table", {"x": 1.0}),
]
_SCENARIO = {
    "curve": {"type": "circle", "radius": 200.0, "center": [0.0, 0.0], "rotation_deg": 0.0},
    "guidance": {"law": "glass", "k": 0.02, "direction": "ccw"},
    "vehicle": {"model": "kinematic", "speed": 20.0},
    "initial": {"position": [450.0, -250.0], "course_deg": 10.0},
    "run": {"t_final": 1.0, "tube": 0.05, "dt": 0.01, "record_dt": 0.05, "steady_window": 0.5,
            "position_noise_std": 0.0},
}
_SCENARIO_LAME = {
    **_SCENARIO, "curve": {"type": "lame", "a": 300.0, "b": 150.0, "n": 4.0},
    "vehicle": {"model": "course-loop", "speed": 20.0, "k_chi": 5.0, "omega_max": 0.5,
                "tau_filter": 0.1, "feedforward": True},
}
_SCENARIO_ARCSINE = {**_SCENARIO, "guidance": {"law": "arcsine", "k": -1.0, "direction": "cw"}}
_SCENARIO_L1 = {**_SCENARIO, "guidance": {"law": "l1", "period": 17.0, "damping": 0.75}}
_COMPARE = {
    "curve": {"type": "circle", "radius": 200.0},
    "vehicle": {"model": "kinematic", "speed": 20.0},
    "laws": {"names": ["glass"], "direction": "ccw", "params": {"glass": {"k": 0.03}}},
    "gains": {"mode": "matched", "reference": "glass", "reference_gain": 0.02, "dt": 0.01},
    "starts": {"mode": "grid", "range_m": [514.78], "bearing_deg": [-29.0],
               "heading_deg": [180.0], "showcase": 0},
    "run": {"t_final": 1.0, "tube": 0.5, "dt": 0.01, "steady_window": 0.5},
}
_COMPARE_RANDOM = {**_COMPARE, "starts": {"mode": "random", "range_m": [300.0, 400.0],
                                         "bearing_deg": [0.0, 90.0], "n": 2, "seed": 1}}
_SWEEP = {"name": "s", "base": "base.toml", "seed": 1, "run": {"t_final": 1.0},
          "grid": {"guidance.k": [0.02, 0.04]}}
_SWEEP_MC = {"base": "base.toml", "run": {"t_final": 1.0},
             "monte_carlo": {"n": 2, "seed": 1,
                             "guidance.k": {"dist": "uniform", "low": 0.01, "high": 0.05}}}
#: per command: (name, file, the sections mutated: None = all; the second file of each command
#: differs from the first in those sections only)
_BASES = {"run": [("circle", _SCENARIO, None), ("lame", _SCENARIO_LAME, ("curve", "vehicle")),
                  ("arcsine", _SCENARIO_ARCSINE, ("guidance",)),
                  ("l1", _SCENARIO_L1, ("guidance",))],
          "compare": [("grid", _COMPARE, None), ("random", _COMPARE_RANDOM, ("starts",))],
          "sweep": [("grid", _SWEEP, None), ("mc", _SWEEP_MC, ("monte_carlo",))]}

#: holes in files this test does not own, each reported to their owner (strict: a fix turns the
#: case into an XPASS failure, so the entry is removed with the fix)
#: cases known to fail, by id, with the reason (none: each kind is closed)
_KNOWN: dict[str, str] = {}


def _paths(d: dict[str, Any], pre: tuple[str, ...] = ()) -> Iterator[tuple[tuple[str, ...], Any]]:
    for k, v in d.items():
        yield pre + (k,), v
        if isinstance(v, dict):
            yield from _paths(v, pre + (k,))


def _mutations(base: dict[str, Any], only: tuple[str, ...] | None
               ) -> Iterator[tuple[str, dict[str, Any]]]:
    for path, orig in list(_paths(base)):
        if only is not None and path[0] not in only:
            continue
        values = list(_BAD)
        if isinstance(orig, int) and not isinstance(orig, bool):
            values += [("int-neg", -1), ("int-zero", 0), ("int-huge", 2**63 - 1),
                       ("int-big", 10**30)]
        if isinstance(orig, list):
            values += [("elem-nan", [NAN] * len(orig)), ("elem-huge", [1e308] * len(orig)),
                       ("elem-tiny", [1e-300] * len(orig)), ("long", [*orig, 1.0]),
                       ("empty", []), ("elem-str", ["abc"] * len(orig))]
        for label, value in [*values, ("missing", None)]:
            data = copy.deepcopy(base)
            table = data
            for key in path[:-1]:
                table = table[key]
            if value is None:
                del table[path[-1]]
            else:
                table[path[-1]] = value
            yield f"{'.'.join(path)}={label}", data


_FUZZ = [(cmd, bname, case, data) for cmd, bases in _BASES.items() for bname, base, only in bases
         for case, data in _mutations(base, only)]
#: an error line: the file, then a field (``section.key``, ``[section]``, a top-level key)
_FIELD = r"(\[\w+\]|\w+(\.[\w\[\]]+)+|name|base|seed|description)"


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("fuzz")
    (d / "base.toml").write_text(tomli_w.dumps(_SCENARIO))
    return d


def _fuzz_params() -> list[Any]:
    """Every case; nine in ten are marked slow (the fast suite keeps a spread tenth)."""
    out = []
    for i, f in enumerate(_FUZZ):
        key = f"{f[0]}:{f[1]}:{f[2]}"
        marks = [] if i % 10 == 0 else [pytest.mark.slow]
        if key in _KNOWN:
            marks.append(pytest.mark.xfail(strict=True, reason=_KNOWN[key]))
        out.append(pytest.param(*f, marks=marks, id=key))
    return out


@pytest.mark.parametrize(("cmd", "bname", "case", "data"), _fuzz_params())
def test_cli_never_crashes_and_names_file_and_field(cmd, bname, case, data, fuzz_dir):
    f = fuzz_dir / f"{cmd}-{bname}-{re.sub(r'[^A-Za-z0-9_.-]', '_', case)}.toml"
    f.write_text(tomli_w.dumps(data))
    extra = {"run": ["--no-figure"], "compare": ["--no-figures", "--no-progress"],
             "sweep": ["--no-progress"]}[cmd]
    res = CliRunner().invoke(main, [cmd, str(f), "--out", str(f.with_suffix(".out")), *extra])
    assert "Traceback" not in res.output
    assert res.exit_code in (0, 2), f"{type(res.exception).__name__}: {res.exception}"
    if res.exit_code == 2:
        line = next(x for x in res.output.splitlines() if x.startswith("glass: error:"))
        prefix = rf"glass: error: {re.escape(str(f))}: "
        assert re.match(prefix, line), line
        rest = line[len(f"glass: error: {f}: "):]
        if cmd == "sweep":  # sweeps say where in the sweep file before the field
            assert re.search(_FIELD, rest), line
        else:
            assert re.match(_FIELD + ":", rest) or re.match(r"\[\w+\] must be", rest), line


def test_fuzz_tries_a_few_hundred_inputs():
    counts = {cmd: sum(1 for c, *_ in _FUZZ if c == cmd) for cmd in _BASES}
    assert sum(counts.values()) >= 600 and min(counts.values()) >= 100, counts
