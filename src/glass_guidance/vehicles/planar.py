"""Planar vehicles at constant speed: ideal kinematics and a rate-limited course loop.

Both move as ẋ = V cos χ + w_x, ẏ = V sin χ + w_y (math frame, χ CCW from +x), with an optional
constant wind w = (w_x, w_y) [m/s] (default zero). With wind, χ is the heading through the air mass
and V the air speed; the ground course differs from χ. The wind follows the other parameters in
the packed vector, and the kernels treat a shorter vector as windless (backward compatible).
The pose the law sees is the ground course and ground speed; a law that knows the wind (GLASS
with ``wind``, set from a scenario's ``[wind]`` section) commands the heading χ that flies its
ground course (``air_relative = True`` says the course state is such a heading).

* :class:`Kinematic` — ideal: for a course law χ = χ_d at every instant (the paper's "ideal
  dynamics"); for a rate-native law χ̇ = ω_cmd.
* :class:`CourseLoop` — χ̇ = sat(f + k_χ·wrap(χ_c − χ), ω_max) with χ_c the command, optionally
  passed through a first-order filter χ̇_f = wrap(χ_d − χ_f)/τ (then χ_c = χ_f), and an optional
  feed-forward f of the command's rate (χ̇_d, or χ̇_f when filtered). Without feed-forward the loop
  lags by χ̇_d/k_χ on the orbit and the error settles at ≈ (V/r_d)/(k_χ k_G) (errata item 5).
  Rate-native laws drive it as χ̇ = sat(ω_cmd, ω_max).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.angles import saturate, wrap_angle
from glass_guidance.core.limits import MAX_SPEED
from glass_guidance.core.plugin import check_params, param
from glass_guidance.geometry.kernels import norm2
from glass_guidance.vehicles.base import U_CHI_D, U_RATE, U_RATE_NATIVE, VEHICLES, Vehicle

__all__ = ["Kinematic", "CourseLoop"]


@nb.njit(cache=True)
def _ground_pose(s, v, wx, wy):
    # the law sees the ground course and ground speed (heading + wind triangle)
    if wx == 0.0 and wy == 0.0:
        return s[0], s[1], s[2], v
    gx = v * math.cos(s[2]) + wx
    gy = v * math.sin(s[2]) + wy
    return s[0], s[1], math.atan2(gy, gx), norm2(gx, gy)


@nb.njit(cache=True)
def kinematic_pose(vp, s):
    """Position, ground course and ground speed of a kinematic state ``[x, y, chi]``."""
    if vp.size > 2:
        return _ground_pose(s, vp[0], vp[1], vp[2])
    return s[0], s[1], s[2], vp[0]


@nb.njit(cache=True)
def course_loop_pose(vp, s):
    """Position, ground course and ground speed of a course-loop state ``[x, y, chi, chi_f]``."""
    if vp.size > 6:
        return _ground_pose(s, vp[0], vp[5], vp[6])
    return s[0], s[1], s[2], vp[0]


@nb.njit(cache=True)
def kinematic_rhs(vp, t, s, u, sdot, aux):
    """Ideal kinematics; ``vp = [V, w_x, w_y]`` (wind optional), state ``[x, y, chi]``."""
    v = vp[0]
    if u[U_RATE_NATIVE] > 0.5:
        chi = s[2]
    else:
        chi = u[U_CHI_D]
    wx = vp[1] if vp.size > 2 else 0.0
    wy = vp[2] if vp.size > 2 else 0.0
    sdot[0] = v * math.cos(chi) + wx
    sdot[1] = v * math.sin(chi) + wy
    sdot[2] = u[U_RATE]
    return u[U_RATE], 0.0


@nb.njit(cache=True)
def course_loop_rhs(vp, t, s, u, sdot, aux):
    """Rate-limited course loop; ``vp = [V, k_chi, omega_max, tau, feedforward, w_x, w_y]``
    (wind optional).

    State ``[x, y, chi, chi_f]`` (``chi_f`` is the filtered command, unused when τ = 0).
    """
    v = vp[0]
    k = vp[1]
    wmax = vp[2]
    tau = vp[3]
    chi = s[2]
    if u[U_RATE_NATIVE] > 0.5:
        raw = u[U_RATE]
        sdot[3] = 0.0
    else:
        if tau > 0.0:
            fdot = wrap_angle(u[U_CHI_D] - s[3]) / tau
            sdot[3] = fdot
            cmd = s[3]
            ff = fdot
        else:
            sdot[3] = 0.0
            cmd = u[U_CHI_D]
            ff = u[U_RATE]
        raw = vp[4] * ff + k * wrap_angle(cmd - chi)
    w = saturate(raw, wmax)
    wx = vp[5] if vp.size > 6 else 0.0
    wy = vp[6] if vp.size > 6 else 0.0
    sdot[0] = v * math.cos(chi) + wx
    sdot[1] = v * math.sin(chi) + wy
    sdot[2] = w
    return w, 1.0 if abs(raw) >= wmax else 0.0


def _wind_field() -> Any:
    return param((0.0, 0.0), unit="m/s", length=2, ge=-MAX_SPEED, le=MAX_SPEED,
                 doc="constant wind (w_x, w_y) added to the velocity")


def _speed_field() -> Any:
    return param(20.0, unit="m/s", gt=0, le=MAX_SPEED, doc="nominal (air) speed V")


@VEHICLES.register
@dataclass(frozen=True)
class Kinematic(Vehicle):
    """Ideal kinematics at constant speed ``speed`` [m/s]: χ = χ_d exactly.

    ``wind`` = (w_x, w_y) [m/s] adds a constant drift to the velocity (default none).
    """

    speed: float = _speed_field()
    wind: tuple[float, float] = _wind_field()

    name: ClassVar[str] = "kinematic"
    pose_kernel: ClassVar[Any] = kinematic_pose
    rhs_kernel: ClassVar[Any] = kinematic_rhs
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "chi")
    packed_layout: ClassVar[tuple[str, ...]] = ("speed", "w_x", "w_y")
    uses_geometry: ClassVar[bool] = False
    ideal_course: ClassVar[bool] = True
    #: the course state is a heading through the air mass (a wind-correcting law commands it)
    air_relative: ClassVar[bool] = True

    def __post_init__(self) -> None:
        check_params(self)

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array([float(self.speed), *self.wind])

    def initial_state(self, position, course, course_command):  # noqa: D102
        return np.array([position[0], position[1], course], dtype=float)

    def stiffness_bound(self) -> float:
        """0: with the command held the course has no dynamics (χ = χ_d, or χ̇ = ω_cmd)."""
        return 0.0


@VEHICLES.register
@dataclass(frozen=True)
class CourseLoop(Vehicle):
    """First-order, rate-limited course loop (paper's "nonideal" case).

    Parameters
    ----------
    speed : float
        Ground speed V [m/s].
    k_chi : float
        Course-loop gain k_χ [1/s].
    omega_max : float
        Turn-rate limit ω_max [rad/s]; ``inf`` for none.
    tau_filter : float
        Time constant τ [s] of the command filter; 0 disables it.
    feedforward : bool
        Feed the command's rate forward (removes the steady bias of errata item 5).
    wind : tuple of float
        Constant wind (w_x, w_y) [m/s] added to the velocity; default none.
    """

    speed: float = _speed_field()
    k_chi: float = param(50.0, unit="1/s", gt=0, doc="course-loop gain k_χ")
    omega_max: float = param(0.5, unit="rad/s", gt=0, allow_inf=True,
                             doc="turn-rate limit ω_max (inf: none)")
    tau_filter: float = param(0.0, unit="s", ge=0, doc="command-filter time constant τ (0: off)")
    feedforward: bool = param(False, doc="feed the command's rate forward")
    wind: tuple[float, float] = _wind_field()

    name: ClassVar[str] = "course-loop"
    pose_kernel: ClassVar[Any] = course_loop_pose
    rhs_kernel: ClassVar[Any] = course_loop_rhs
    state_names: ClassVar[tuple[str, ...]] = ("x", "y", "chi", "chi_f")
    packed_layout: ClassVar[tuple[str, ...]] = ("speed", "k_chi", "omega_max", "tau_filter",
                                                "feedforward", "w_x", "w_y")
    uses_geometry: ClassVar[bool] = False
    #: the course state is a heading through the air mass (a wind-correcting law commands it)
    air_relative: ClassVar[bool] = True

    def __post_init__(self) -> None:
        check_params(self)

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        return np.array([float(self.speed), float(self.k_chi), float(self.omega_max),
                         float(self.tau_filter), 1.0 if self.feedforward else 0.0, *self.wind])

    @classmethod
    def reads_command_rate(cls, vp: NDArray[np.float64]) -> bool:  # noqa: D102
        # the rate enters only as feed-forward (vp[4]) of an unfiltered command (vp[3] = τ = 0)
        vp = np.atleast_2d(vp)
        return bool(np.any((vp[:, 4] != 0.0) & ~(vp[:, 3] > 0.0)))

    def initial_state(self, position, course, course_command):  # noqa: D102
        return np.array([position[0], position[1], course, course_command], dtype=float)

    def default_dt(self) -> float:
        """min(0.01, 0.5 / stiffness) [s]: the loop's and the filter's fastest pole."""
        return min(0.01, 0.5 / self.stiffness_bound())

    def turn_rate_limit(self) -> float:  # noqa: D102
        return float(self.omega_max)

    def stiffness_bound(self) -> float:
        """max(k_χ, 1/τ) [1/s]: the course loop's and the command filter's poles (the
        Jacobian is triangular in (χ, χ_f); saturation only lowers the χ̇ row)."""
        tau = float(self.tau_filter)
        return max(float(self.k_chi), 1.0 / tau if tau > 0.0 else 0.0)
