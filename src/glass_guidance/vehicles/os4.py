"""The OS4 6-DOF quadrotor as a :class:`~glass_guidance.vehicles.base.Vehicle`.

Two compiled kernels, apart as in flight software: the controller (the course-to-attitude
cascade, paper and improved modes, :mod:`glass_guidance.vehicles.os4_control`, with a Python
face :class:`~glass_guidance.vehicles.os4_controller.OS4Controller`) maps the guidance input and
the state to rotor commands; the plant (rotor limits + rigid body,
:mod:`glass_guidance.vehicles.os4_model`, with the rotor numbering and the yaw-torque /
gyroscopic sign convention) integrates them. The simulator composes the two
(:mod:`glass_guidance.sim.compose`); the law only supplies the course command.

Defaults are the GLASS paper's values (m = 0.24 kg, I = diag(2.3, 2.3, 4.0)·1e-3 kg m², l = 0.20 m,
b = 3e-6 N s², d = 1e-7 N m s², J_r = 2e-5 kg m², Ω ∈ [0, 600] rad/s, z_d = 10 m) and the
authors' cascade gains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np
from numpy.typing import NDArray

from glass_guidance.core.limits import MAX_LENGTH, MAX_SPEED
from glass_guidance.core.plugin import check_params, param
from glass_guidance.geometry.kernels import norm2
from glass_guidance.vehicles.base import VEHICLES, AuxMetric, Vehicle
from glass_guidance.vehicles.os4_control import AUX_NAMES, N_PARAMS, PARAM_NAMES, os4_controller
from glass_guidance.vehicles.os4_model import (
    N_PLANT_PARAMS,
    N_STATE,
    S_CHI,
    S_CHIF,
    S_PSI,
    S_VX,
    S_VY,
    S_X,
    S_Y,
    S_Z,
    STATE_NAMES,
    os4_plant,
)

__all__ = ["OS4", "os4_pose", "MODES", "ROTOR_LIMITS"]

MODES = ("paper", "improved")
ROTOR_LIMITS = ("ideal-commands", "saturated")
_DEG = 180.0 / math.pi
_ROTORS = ("omega_1", "omega_2", "omega_3", "omega_4")


@nb.njit(cache=True)
def os4_pose(vp, s):
    """Planar pose of the quadrotor: (x, y, atan2(ẏ, ẋ), hypot(ẋ, ẏ))."""
    return s[S_X], s[S_Y], math.atan2(s[S_VY], s[S_VX]), norm2(s[S_VX], s[S_VY])


@VEHICLES.register
@dataclass(frozen=True)
class OS4(Vehicle):
    """OS4 quadrotor with the GLASS course-to-attitude cascade.

    Parameters
    ----------
    mode : {"improved", "paper"}
        ``"paper"``: the authors' cascade as in their script; ``"improved"``: feed-forward
        (course rate, acceleration, attitude), exact tilt/thrust inversion and a prioritising
        rotor mixer (default). Improved mode flies the law's own convergence: by default it
        adds neither a radial correction nor the phase lock, so a GLASS run converges as
        ė = −V tanh(k_G e) once the vehicle is up to speed.
    rotor_limits : {"saturated", "ideal-commands"} or None
        ``"saturated"``: forces and moments come from rotor speeds clipped to
        [omega_min, omega_max]; ``"ideal-commands"``: the commanded U1..U4 act on the body (the
        authors' script). ``None``: ideal-commands in paper mode, saturated in improved mode.
    phase_lock : bool or None
        Phase-locked tangential speed schedule (the authors' script, which assumes a circle);
        ``None``: on in paper mode, off in improved mode.
    speed : float
        Nominal tangential speed V0 [m/s].
    target_altitude : float
        z_d [m] (z up).
    mass, ixx, iyy, izz, arm, thrust_factor, drag_factor, rotor_inertia, gravity :
        m [kg], I_x, I_y, I_z [kg m²], l [m], b [N s²], d [N m s²], J_r [kg m²], g [m/s²].
    omega_min, omega_max : float
        Rotor speed limits [rad/s].
    k_chi, omega_course_max, tau_filter :
        Course channel gain [1/s], its rate limit [rad/s] and command-filter time constant [s].
    k_v, a_max, k_rad :
        Velocity-loop gain [1/s], acceleration limit [m/s²], radial-correction gain [1/s]
        (``None``: the authors' 0.8 in paper mode, 0 in improved mode).
    phi_max_deg, theta_max_deg : float
        Tilt limits [deg] of the commanded roll and pitch.
    k_gamma, v_min, v_max :
        Phase-lock gain [1/s] and tangential speed limits [m/s].
    k_z, k_vz :
        Altitude PD gains [1/s², 1/s].
    kp_phi, kd_phi, kp_theta, kd_theta, kp_psi, kd_psi :
        Attitude PD gains [1/s², 1/s]. Roll/pitch ``None``: the authors' 12, 6 in paper mode;
        48, 12 in improved mode (a faster attitude loop removes the slow, lightly damped mode
        that the acceleration feed-forward otherwise has with the authors' gains).
    az_max : float
        Vertical acceleration limit [m/s²] (improved mode).
    yaw_accel_max : float
        Yaw angular-acceleration command limit [rad/s²] (improved mode).
    tau_derivative : float
        Time constant τ_d [s] of the three cascaded filters of the course command's rate from
        which improved mode estimates χ̈_d and χ⃛_d for the attitude feed-forward (lag
        cancelled to O(τ_d³); the residual standoff error on a Lamé curve scales with τ_d²).
    initial_altitude : float
        z0 [m] used when a start position has only (x, y) (Python API; scenario files give
        ``[initial] position = [x, y, z]``).
    linear_drag : float
        Linear drag coefficient c [N s/m], ≥ 0: the force −c (v − w) on the velocity relative
        to the air (:mod:`~glass_guidance.vehicles.os4_model`); 0 (default): no drag, no wind.
    wind : tuple of float
        Constant horizontal wind (w_x, w_y) [m/s]; acts through ``linear_drag`` (> 0 needed).
        Scenario files set it from ``[wind] velocity``.
    wind_compensation : bool
        The velocity loop cancels the drag it predicts from the known wind (both modes).

    Notes
    -----
    Every field is declared once with its unit and range
    (:func:`~glass_guidance.core.plugin.param`); the scenario schema is derived from these
    declarations.
    """

    speed: float = param(2.0, unit="m/s", gt=0, le=MAX_SPEED, doc="nominal tangential speed V0")
    mode: str = param("improved", choices=MODES,
                      doc="cascade: the authors' (paper) or with feed-forward (improved)")
    rotor_limits: str | None = param(
        None, choices=ROTOR_LIMITS,
        doc="what the body feels: saturated rotors or the commanded U1..U4 (None: by mode)")
    phase_lock: bool | None = param(
        None, doc="phase-locked tangential speed (None: on in paper mode, off in improved)")
    target_altitude: float = param(10.0, unit="m", ge=-MAX_LENGTH, le=MAX_LENGTH,
                                   doc="altitude z_d (z up)")
    mass: float = param(0.24, unit="kg", gt=0, doc="mass m")
    ixx: float = param(2.3e-3, unit="kg m^2", gt=0, doc="roll inertia I_x")
    iyy: float = param(2.3e-3, unit="kg m^2", gt=0, doc="pitch inertia I_y")
    izz: float = param(4.0e-3, unit="kg m^2", gt=0, doc="yaw inertia I_z")
    arm: float = param(0.20, unit="m", gt=0, doc="arm length l")
    thrust_factor: float = param(3.0e-6, unit="N s^2", gt=0, doc="thrust factor b")
    drag_factor: float = param(1.0e-7, unit="N m s^2", gt=0, doc="drag factor d")
    rotor_inertia: float = param(2.0e-5, unit="kg m^2", ge=0, doc="rotor inertia J_r")
    gravity: float = param(9.81, unit="m/s^2", gt=0, doc="gravity g")
    omega_min: float = param(0.0, unit="rad/s", ge=0, doc="lowest rotor speed")
    omega_max: float = param(600.0, unit="rad/s", gt=0, doc="highest rotor speed")
    k_chi: float = param(3.0, unit="1/s", gt=0, doc="course-loop gain k_χ")
    omega_course_max: float = param(0.8, unit="rad/s", gt=0, doc="course-rate limit")
    tau_filter: float = param(0.6, unit="s", gt=0, doc="course-command filter time constant τ")
    k_v: float = param(2.5, unit="1/s", gt=0, doc="velocity-loop gain")
    a_max: float = param(8.0, unit="m/s^2", gt=0, doc="horizontal acceleration limit")
    k_rad: float | None = param(
        None, unit="1/s", ge=0,
        doc="radial-correction gain (None: 0.8 in paper mode, 0 in improved mode)")
    phi_max_deg: float = param(40.0, unit="deg", gt=0, lt=90, doc="roll command limit")
    theta_max_deg: float = param(40.0, unit="deg", gt=0, lt=90, doc="pitch command limit")
    k_gamma: float = param(0.6, unit="1/s", ge=0, doc="phase-lock gain k_γ")
    v_min: float = param(0.5, unit="m/s", ge=0, doc="lowest phase-locked speed")
    v_max: float = param(4.0, unit="m/s", gt=0, doc="highest phase-locked speed")
    k_z: float = param(2.0, unit="1/s^2", ge=0, doc="altitude gain")
    k_vz: float = param(4.0, unit="1/s", ge=0, doc="climb-rate gain")
    kp_phi: float | None = param(None, unit="1/s^2", ge=0,
                                 doc="roll P gain (None: 12 paper, 48 improved)")
    kd_phi: float | None = param(None, unit="1/s", ge=0,
                                 doc="roll D gain (None: 6 paper, 12 improved)")
    kp_theta: float | None = param(None, unit="1/s^2", ge=0,
                                   doc="pitch P gain (None: 12 paper, 48 improved)")
    kd_theta: float | None = param(None, unit="1/s", ge=0,
                                   doc="pitch D gain (None: 6 paper, 12 improved)")
    kp_psi: float = param(20.0, unit="1/s^2", ge=0, doc="yaw P gain")
    kd_psi: float = param(10.0, unit="1/s", ge=0, doc="yaw D gain")
    az_max: float = param(3.0, unit="m/s^2", gt=0,
                          doc="vertical acceleration limit (improved mode)")
    yaw_accel_max: float = param(2.0, unit="rad/s^2", gt=0,
                                 doc="yaw acceleration limit (improved mode)")
    tau_derivative: float = param(
        0.05, unit="s", gt=0,
        doc="filter time constant of the command-rate derivatives (improved mode)")
    initial_altitude: float = param(2.0, unit="m", scenario=False,
                                    doc="start altitude when a start has only (x, y)")
    linear_drag: float = param(0.0, unit="N s/m", ge=0,
                               doc="linear drag c on the air-relative velocity (0: none)")
    wind: tuple[float, float] = param((0.0, 0.0), unit="m/s", length=2,
                                      doc="constant horizontal wind (w_x, w_y)")
    wind_compensation: bool = param(True, doc="the velocity loop cancels the predicted drag")

    name: ClassVar[str] = "os4"
    position_dim: ClassVar[int] = 3
    pose_kernel: ClassVar[Any] = os4_pose
    controller_kernel: ClassVar[Any] = os4_controller
    plant_kernel: ClassVar[Any] = os4_plant
    state_names: ClassVar[tuple[str, ...]] = STATE_NAMES
    packed_layout: ClassVar[tuple[str, ...]] = PARAM_NAMES
    aux_names: ClassVar[tuple[str, ...]] = AUX_NAMES
    aux_metrics: ClassVar[tuple[AuxMetric, ...]] = (
        AuxMetric("altitude_error_m", ("altitude_error",), "steady_abs_mean", unit="m"),
        AuxMetric("peak_tilt_deg", ("tilt",), "max", scale=_DEG, unit="deg"),
        AuxMetric("peak_tilt_command_deg", ("tilt_cmd",), "max", scale=_DEG, unit="deg"),
        AuxMetric("rotor_speed_min_rad_s", _ROTORS, "min", unit="rad/s"),
        AuxMetric("rotor_speed_max_rad_s", _ROTORS, "max", unit="rad/s"),
        AuxMetric("rotor_command_speed_min_rad_s", ("omega_cmd_min",), "min", unit="rad/s"),
        AuxMetric("rotor_command_speed_max_rad_s", ("omega_cmd_max",), "max", unit="rad/s"),
        AuxMetric("rotor_saturated_fraction", ("rotor_saturated",), "mean"),
    )

    def __post_init__(self) -> None:
        check_params(self)
        if self.omega_min >= self.omega_max:
            raise ValueError(f"omega_min must be < omega_max, got {self.omega_min!r}")
        if self.v_min > self.v_max:
            raise ValueError(f"v_min must be <= v_max, got {self.v_min!r}")
        if self.linear_drag == 0.0 and any(w != 0.0 for w in self.wind):
            raise ValueError("wind: the OS4 feels wind only through its linear drag; set "
                             "linear_drag > 0 (e.g. 0.3 * mass N s/m), or wind = [0, 0]")
        t_max = 4.0 * self.thrust_factor * self.omega_max ** 2
        weight = self.mass * self.gravity
        if t_max <= weight:
            raise ValueError(
                f"omega_max: maximum thrust 4 b omega_max^2 = {t_max:.4g} N cannot lift "
                f"the weight m g = {weight:.4g} N")

    @property
    def resolved_rotor_limits(self) -> str:
        """The rotor-limit setting in effect (``None`` resolved by mode)."""
        if self.rotor_limits is not None:
            return self.rotor_limits
        return "ideal-commands" if self.mode == "paper" else "saturated"

    def attitude_gains(self) -> tuple[float, float, float, float]:
        """(kp_phi, kd_phi, kp_theta, kd_theta) in effect (``None`` resolved by mode)."""
        base = (12.0, 6.0, 12.0, 6.0) if self.mode == "paper" else (48.0, 12.0, 48.0, 12.0)
        given = (self.kp_phi, self.kd_phi, self.kp_theta, self.kd_theta)
        return tuple(float(b if g is None else g) for g, b in zip(given, base, strict=True))  # type: ignore

    @property
    def resolved_phase_lock(self) -> bool:
        """Whether the phase-locked speed schedule is on (``None``: in paper mode only)."""
        if self.phase_lock is None:
            return self.mode == "paper"
        return bool(self.phase_lock)

    @property
    def resolved_k_rad(self) -> float:
        """The radial-correction gain in effect [1/s] (``None``: 0.8 paper, 0 improved)."""
        if self.k_rad is None:
            return 0.8 if self.mode == "paper" else 0.0
        return float(self.k_rad)

    def hover_speed(self) -> float:
        """Rotor speed √(m g / 4b) [rad/s] in hover."""
        return math.sqrt(self.mass * self.gravity / (4.0 * self.thrust_factor))

    def params(self) -> NDArray[np.float64]:
        """Packed parameters: the plant block (``os4_model.P_*``), then the controller block
        (``os4_control.C_*``), with every ``None`` resolved by mode."""
        kpp, kdp, kpt, kdt = self.attitude_gains()
        plant = [self.mass, self.ixx, self.iyy, self.izz, self.arm, self.thrust_factor,
                 self.drag_factor, self.rotor_inertia, self.gravity, self.omega_min,
                 self.omega_max, 1.0 if self.resolved_rotor_limits == "saturated" else 0.0]
        control = [self.target_altitude, self.k_chi, self.omega_course_max, self.tau_filter,
                   self.speed, self.k_v, self.a_max, self.resolved_k_rad,
                   math.radians(self.phi_max_deg), math.radians(self.theta_max_deg),
                   1.0 if self.resolved_phase_lock else 0.0, self.k_gamma, self.v_min,
                   self.v_max, self.k_z, self.k_vz, kpp, kdp, kpt, kdt, self.kp_psi,
                   self.kd_psi, 1.0 if self.mode == "improved" else 0.0, self.az_max,
                   self.yaw_accel_max, self.tau_derivative]
        wind = [self.linear_drag, *self.wind, 1.0 if self.wind_compensation else 0.0]
        out = np.array(plant + control + wind, dtype=float)
        assert len(plant) == N_PLANT_PARAMS and out.size == N_PARAMS
        return out

    def initial_state(self, position, course, course_command):  # noqa: D102
        """At rest at (x, y[, z]) with ψ0 = χ0 = ``course`` and χ_f0 = ``course_command``."""
        pos = np.asarray(position, dtype=float).ravel()
        s = np.zeros(N_STATE)
        s[S_X] = pos[0]
        s[S_Y] = pos[1]
        s[S_Z] = pos[2] if pos.size > 2 else self.initial_altitude
        if not math.isfinite(s[S_Z]):
            raise ValueError("initial.position z must be finite")
        s[S_PSI] = course
        s[S_CHI] = course
        s[S_CHIF] = course_command
        return s

    def _fastest_loop_rate(self) -> float:
        """ω_fast [1/s]: the largest pole magnitude any single loop of the cascade can have
        (max(√k_p, k_d) of each second-order loop, k_v, k_χ, 1/τ) and the velocity-attitude
        cascade's (k_p (k_v + k_rad))^(1/3) (the last coefficient of its cubic
        s³ + k_d s² + k_p s + k_p (k_v + k_rad); the radial correction adds k_rad to the
        velocity gain)."""
        kpp, kdp, kpt, kdt = self.attitude_gains()
        return max(math.sqrt(max(kpp, kpt, self.kp_psi, self.k_z)), kdp, kdt, self.kd_psi,
                   self.k_vz, self.k_v, self.k_chi, 1.0 / self.tau_filter,
                   (max(kpp, kpt) * (self.k_v + self.resolved_k_rad)) ** (1.0 / 3.0))

    def default_dt(self) -> float:
        """RK4 step [s]: min(0.05, 0.5/ω_fast), ω_fast the fastest loop rate of the cascade.

        0.05 s with the paper's gains (halving it changes the steady error by ~1e-10 m,
        ``benchmarks/bench_os4.py``); smaller when the gains are raised.
        """
        return min(0.05, 0.5 / self._fastest_loop_rate())

    def stiffness_bound(self) -> float:
        """max(2 ω_fast, 2/τ_d) [1/s] (2/τ_d in improved mode only).

        Each loop's own poles are at most ω_fast; the cascade's couplings (velocity → attitude
        → velocity, course → yaw) move the largest by less than a factor 2 (measured with the
        guidance input held: 7.24 1/s in paper mode, 8.55 1/s in improved mode without its
        command-rate filters, against ω_fast = 10 and 12 1/s); the model inversion cancels the
        Euler-coupling and (improved mode) gyroscopic terms. The command-rate filters of
        improved mode are a triple pole at −1/τ_d with the command held (at rest in paper
        mode); closed through the law, the derivative estimate's gain 3/τ_d on the law's rate
        moves it to 26.8 1/s at τ_d = 0.05 s (``check_vehicle``), within 2/τ_d.
        """
        bound = 2.0 * self._fastest_loop_rate()
        if self.mode == "improved":
            bound = max(bound, 2.0 / self.tau_derivative)
        return bound

    def turn_rate_limit(self) -> float:  # noqa: D102
        return float(self.omega_course_max)

    def summary_labels(self) -> dict[str, Any]:
        """The mode, rotor-limit and phase-lock settings in effect (for run summaries)."""
        return {"os4_mode": self.mode, "rotor_limits": self.resolved_rotor_limits,
                "phase_lock": self.resolved_phase_lock}

    def describe(self) -> dict[str, Any]:  # noqa: D102
        d = super().describe()
        d["rotor_limits"] = self.resolved_rotor_limits
        d["phase_lock"] = self.resolved_phase_lock
        d["k_rad"] = self.resolved_k_rad
        d["kp_phi"], d["kd_phi"], d["kp_theta"], d["kd_theta"] = self.attitude_gains()
        return d
