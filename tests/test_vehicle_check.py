"""check_vehicle: every registered vehicle passes, and each check catches the defect it targets."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np
import pytest

from glass_guidance.analysis.vehicle_check import CHECK_NAMES, RK4_LHP_RADIUS, check_vehicle
from glass_guidance.core.angles import wrap_angle
from glass_guidance.vehicles import OS4, VEHICLES, CourseLoop, Kinematic, Vehicle
from glass_guidance.vehicles.base import U_CHI_D, U_E, U_RATE, U_RATE_NATIVE
from glass_guidance.vehicles.planar import course_loop_pose, course_loop_rhs


def _compiled_names() -> list[Any]:
    out = []
    for name in VEHICLES.names():
        if getattr(VEHICLES[name], "external", False):
            # flown by another simulator (e.g. RotorPy): no compiled kernels to check
            out.append(pytest.param(name, marks=pytest.mark.skip(
                reason=f"{name} is flown by an external simulator")))
        else:
            out.append(name)
    return out


@pytest.mark.parametrize("name", _compiled_names())
def test_every_registered_vehicle_passes(name):
    vehicle = VEHICLES[name]()
    rep = check_vehicle(vehicle)
    assert rep.ok, rep.failures
    assert [c.name for c in rep.checks] == list(CHECK_NAMES)
    orbit = rep.details["orbit"]
    assert set(orbit["runs"]) == {"ccw", "cw"}
    st = rep.details["stiffness"]
    assert len(st["closed_loop_1_s"]) >= 6  # Jacobians along both orbits were taken
    assert vehicle.default_dt() * vehicle.stiffness_bound() <= RK4_LHP_RADIUS


def test_measurements_match_closed_forms():
    # course loop: with the command held the Jacobian has the pole -k_chi exactly; closed through
    # GLASS, (x, y, chi) has lambda^2 + k lambda + k V k_G = 0 on the orbit, so its spectral
    # radius is k/2 + sqrt(k^2/4 - k V k_G); without feed-forward the orbit settles at
    # e = (V/r)/(k_chi k_G) (errata item 5), the same in both directions
    v = CourseLoop(k_chi=20.0)
    rep = check_vehicle(v)
    assert rep.ok, rep.failures
    orbit = rep.details["orbit"]
    r, k = orbit["radius_m"], orbit["k_G"]
    assert r == pytest.approx(200.0) and k == pytest.approx(1.6 / 200.0)
    st = rep.details["stiffness"]
    assert st["vehicle_max_1_s"] == pytest.approx(20.0, rel=1e-6)
    rho = 10.0 + math.sqrt(100.0 - 20.0 * v.speed * k)
    assert np.allclose(st["closed_loop_1_s"], rho, rtol=1e-4)
    # the law's share: V k_G sech(k_G e) + V tanh(k_G e)/d on the lagging orbit, within 0.5 %
    assert np.allclose(st["law_share_1_s"], v.speed * k, rtol=5e-3)
    bias = (v.speed / r) / (20.0 * k)
    for run in orbit["runs"].values():
        assert run["steady_state_error_m"] == pytest.approx(bias, rel=0.05)
    # ideal kinematics: nothing of its own; the closed loop is GLASS's rate V k_G
    rep = check_vehicle(Kinematic(), n_random=40)
    st = rep.details["stiffness"]
    assert st["vehicle_max_1_s"] == 0.0
    assert np.allclose(st["closed_loop_1_s"], 20.0 * 1.6 / 200.0, rtol=1e-6)


def test_os4_measured_stiffness_includes_the_yaw_loop():
    # the yaw PD loop is a block of the held-input Jacobian: its pole (kd + sqrt(kd^2 - 4 kp))/2
    # is an exact eigenvalue, so the measured spectral radius cannot lie below it
    v = OS4()
    rep = check_vehicle(v, orbit=False, n_random=40)
    yaw = (v.kd_psi + math.sqrt(v.kd_psi ** 2 - 4.0 * v.kp_psi)) / 2.0
    rho = rep.details["stiffness"]["vehicle_max_1_s"]
    assert yaw <= rho <= v.stiffness_bound()
    assert rep.details["start"] == "at rest"
    assert rep.ok, rep.failures


# --- deliberately broken vehicles: each fails the check that targets its defect -------------


@nb.njit
def _rhs_no_limit(vp, t, s, u, sdot, aux):
    # the course loop without its saturation
    course_loop_rhs(vp, t, s, u, sdot, aux)
    raw = vp[1] * wrap_angle(u[U_CHI_D] - s[2])
    if u[U_RATE_NATIVE] > 0.5:
        raw = u[U_RATE]
    sdot[2] = raw
    return raw, 0.0


@nb.njit
def _rhs_nan(vp, t, s, u, sdot, aux):
    # NaN for course errors beyond 2 rad (e.g. an acos of an unclipped argument)
    w, flag = course_loop_rhs(vp, t, s, u, sdot, aux)
    if abs(wrap_angle(u[U_CHI_D] - s[2])) > 2.0:
        sdot[2] = math.nan
    return w, flag


@nb.njit
def _rhs_lost(vp, t, s, u, sdot, aux):
    # reports "lost" whenever it turns hard
    w, flag = course_loop_rhs(vp, t, s, u, sdot, aux)
    return w, -1.0 if flag > 0.5 else 0.0


@nb.njit
def _rhs_reads_geometry(vp, t, s, u, sdot, aux):
    # a standoff-error correction although it declares uses_geometry = False
    w, flag = course_loop_rhs(vp, t, s, u, sdot, aux)
    sdot[2] += 1e-3 * u[U_E]
    return w, flag


@nb.njit
def _pose_fast(vp, s):
    # reports twice the speed it flies
    x, y, chi, v = course_loop_pose(vp, s)
    return x, y, chi, 2.0 * v


@dataclass(frozen=True)
class _NoLimit(CourseLoop):
    rhs_kernel: ClassVar[Any] = _rhs_no_limit


@dataclass(frozen=True)
class _NaNRhs(CourseLoop):
    rhs_kernel: ClassVar[Any] = _rhs_nan


@dataclass(frozen=True)
class _LostFlag(CourseLoop):
    rhs_kernel: ClassVar[Any] = _rhs_lost


@dataclass(frozen=True)
class _ReadsGeometry(CourseLoop):
    rhs_kernel: ClassVar[Any] = _rhs_reads_geometry


@dataclass(frozen=True)
class _FastPose(CourseLoop):
    pose_kernel: ClassVar[Any] = _pose_fast


@dataclass(frozen=True)
class _DishonestBound(CourseLoop):
    def stiffness_bound(self) -> float:
        return 0.1 * float(self.k_chi)


@dataclass(frozen=True)
class _NoBound(CourseLoop):
    stiffness_bound = Vehicle.stiffness_bound


@dataclass(frozen=True)
class _LongStep(CourseLoop):
    def default_dt(self) -> float:
        return 0.1  # 0.1 s x k_chi = 50 1/s: RK4 unstable


@dataclass(frozen=True)
class _DuplicateState(CourseLoop):
    state_names: ClassVar[tuple[str, ...]] = ("x", "x", "chi", "chi_f")


@dataclass(frozen=True)
class _SwappedStart(CourseLoop):
    def initial_state(self, position, course, course_command):
        return np.array([position[1], position[0], course, course_command], dtype=float)


@pytest.mark.parametrize(("vehicle", "failing"), [
    (_DuplicateState(), ["state_layout"]),
    (_SwappedStart(), ["initial_state"]),
    (_FastPose(), ["initial_pose"]),
    (_NaNRhs(), ["rhs_finite"]),
    (_LostFlag(), ["rate_flag"]),
    (_NoLimit(), ["turn_rate_limit"]),
    (_ReadsGeometry(), ["input_declarations"]),
    (_DishonestBound(), ["stiffness_bound"]),
    (_NoBound(), ["stiffness_bound", "step_stability"]),
    (_LongStep(), ["step_stability"]),
], ids=lambda p: type(p).__name__ if isinstance(p, Vehicle) else None)
def test_a_broken_vehicle_fails_the_right_check(vehicle, failing):
    rep = check_vehicle(vehicle, orbit=False, n_random=60)
    assert rep.failed() == failing, rep.table()
    assert rep.vehicle == f"course-loop ({type(vehicle).__name__})"


def test_the_orbit_check_fails_for_a_sluggish_course_loop():
    # k_chi = 0.05 1/s: the loop's lag leaves a steady error of the order (V/r)/(k_chi k_G)
    rep = check_vehicle(CourseLoop(k_chi=0.05))
    assert rep.failed() == ["trimmed_orbit"], rep.table()
    assert rep["trimmed_orbit"].value > 10.0 * rep["trimmed_orbit"].limit


def test_the_dishonest_bound_is_measured_against_the_true_pole():
    rep = check_vehicle(_DishonestBound(), orbit=False, n_random=40)
    c = rep["stiffness_bound"]
    assert c.limit == pytest.approx(5.0) and c.value == pytest.approx(50.0, rel=1e-6)


def test_strict_raises_one_line_naming_the_check():
    with pytest.raises(AssertionError, match=r"failed its checks: turn_rate_limit: ") as err:
        check_vehicle(_NoLimit(), orbit=False, n_random=40, strict=True)
    assert "\n" not in str(err.value)
    with pytest.raises(AssertionError, match="stiffness_bound"):
        check_vehicle(_DishonestBound(), orbit=False, n_random=40).assert_ok()


def test_an_external_vehicle_is_refused():
    @dataclass(frozen=True)
    class Flown(Vehicle):
        name: ClassVar[str] = "flown"
        external: ClassVar[bool] = True

    with pytest.raises(ValueError, match="external simulator"):
        check_vehicle(Flown())
