"""The OS4 6-DOF quadrotor as a :class:`~glass_guidance.vehicles.base.Vehicle`.

Plant: :mod:`glass_guidance.vehicles.os4_model` (equations, rotor numbering and the yaw-torque /
gyroscopic sign convention). Autopilot cascade (paper and improved modes):
:mod:`glass_guidance.vehicles.os4_control`. Both run inside one compiled ``rhs`` so the generic
simulator flies the quadrotor like any other vehicle; the law only supplies the course command.

Defaults are the GLASS paper's values (m = 0.24 kg, I = diag(2.3, 2.3, 4.0)·1e-3 kg m², l = 0.20 m,
b = 3e-6 N s², d = 1e-7 N m s², J_r = 2e-5 kg m², Ω ∈ [0, 600] rad/s, z_d = 10 m) and the
authors' cascade gains (baselines.md §6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numba as nb
import numpy as np
from numpy.typing import NDArray

from glass_guidance.vehicles.base import Vehicle
from glass_guidance.vehicles.os4_control import AUX_NAMES, N_PARAMS, os4_rhs
from glass_guidance.vehicles.os4_model import (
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
)

__all__ = ["OS4", "os4_pose", "MODES", "ROTOR_LIMITS"]

MODES = ("paper", "improved")
ROTOR_LIMITS = ("ideal-commands", "saturated")


@nb.njit(cache=True)
def os4_pose(vp, s):
    """Planar pose of the quadrotor: (x, y, atan2(ẏ, ẋ), hypot(ẋ, ẏ))."""
    return s[S_X], s[S_Y], math.atan2(s[S_VY], s[S_VX]), math.hypot(s[S_VX], s[S_VY])


def _finite(name: str, value: float, positive: bool = False, nonneg: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if positive and v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonneg and v < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


@dataclass(frozen=True)
class OS4(Vehicle):
    """OS4 quadrotor with the GLASS course-to-attitude cascade.

    Parameters
    ----------
    mode : {"improved", "paper"}
        ``"paper"``: the authors' cascade as in their script; ``"improved"``: feed-forward,
        exact tilt/thrust inversion and a prioritising rotor mixer (default).
    rotor_limits : {"saturated", "ideal-commands"} or None
        ``"saturated"``: forces and moments come from rotor speeds clipped to
        [omega_min, omega_max]; ``"ideal-commands"``: the commanded U1..U4 act on the body (the
        authors' script). ``None``: ideal-commands in paper mode, saturated in improved mode.
    phase_lock : bool or None
        Phase-locked tangential speed schedule (errata item 6); ``None`` means on.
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
        Velocity-loop gain [1/s], acceleration limit [m/s²], radial-correction gain [1/s].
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
    initial_altitude : float
        z0 [m] used when a start position has only (x, y).
    """

    speed: float = 2.0
    mode: str = "improved"
    rotor_limits: str | None = None
    phase_lock: bool | None = None
    target_altitude: float = 10.0
    mass: float = 0.24
    ixx: float = 2.3e-3
    iyy: float = 2.3e-3
    izz: float = 4.0e-3
    arm: float = 0.20
    thrust_factor: float = 3.0e-6
    drag_factor: float = 1.0e-7
    rotor_inertia: float = 2.0e-5
    gravity: float = 9.81
    omega_min: float = 0.0
    omega_max: float = 600.0
    k_chi: float = 3.0
    omega_course_max: float = 0.8
    tau_filter: float = 0.6
    k_v: float = 2.5
    a_max: float = 8.0
    k_rad: float = 0.8
    phi_max_deg: float = 40.0
    theta_max_deg: float = 40.0
    k_gamma: float = 0.6
    v_min: float = 0.5
    v_max: float = 4.0
    k_z: float = 2.0
    k_vz: float = 4.0
    kp_phi: float | None = None
    kd_phi: float | None = None
    kp_theta: float | None = None
    kd_theta: float | None = None
    kp_psi: float = 20.0
    kd_psi: float = 10.0
    az_max: float = 3.0
    yaw_accel_max: float = 2.0
    initial_altitude: float = 2.0

    name: ClassVar[str] = "os4"
    pose_kernel: ClassVar[Any] = os4_pose
    rhs_kernel: ClassVar[Any] = os4_rhs
    state_names: ClassVar[tuple[str, ...]] = STATE_NAMES
    aux_names: ClassVar[tuple[str, ...]] = AUX_NAMES

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"vehicle.mode must be one of {MODES}, got {self.mode!r}")
        if self.rotor_limits is not None and self.rotor_limits not in ROTOR_LIMITS:
            raise ValueError(
                f"vehicle.rotor_limits must be one of {ROTOR_LIMITS}, got {self.rotor_limits!r}")
        for name in ("speed", "mass", "ixx", "iyy", "izz", "arm", "thrust_factor",
                     "drag_factor", "gravity", "omega_max", "k_chi", "omega_course_max",
                     "tau_filter", "k_v", "a_max", "phi_max_deg", "theta_max_deg", "v_max",
                     "az_max", "yaw_accel_max"):
            _finite(f"vehicle.{name}", getattr(self, name), positive=True)
        for name in ("rotor_inertia", "omega_min", "k_rad", "k_gamma", "v_min", "k_z", "k_vz",
                     "kp_psi", "kd_psi"):
            _finite(f"vehicle.{name}", getattr(self, name), nonneg=True)
        for name in ("kp_phi", "kd_phi", "kp_theta", "kd_theta"):
            if getattr(self, name) is not None:
                _finite(f"vehicle.{name}", getattr(self, name), nonneg=True)
        _finite("vehicle.target_altitude", self.target_altitude)
        _finite("vehicle.initial_altitude", self.initial_altitude)
        if self.omega_min >= self.omega_max:
            raise ValueError(f"vehicle.omega_min must be < omega_max, got {self.omega_min!r}")
        if self.v_min > self.v_max:
            raise ValueError(f"vehicle.v_min must be <= v_max, got {self.v_min!r}")
        if max(self.phi_max_deg, self.theta_max_deg) >= 90.0:
            raise ValueError("vehicle.phi_max_deg and theta_max_deg must be < 90")
        t_max = 4.0 * self.thrust_factor * self.omega_max ** 2
        weight = self.mass * self.gravity
        if t_max <= weight:
            raise ValueError(
                f"vehicle.omega_max: maximum thrust 4 b omega_max^2 = {t_max:.4g} N cannot lift "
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
        """Whether the phase-locked speed schedule is on."""
        return True if self.phase_lock is None else bool(self.phase_lock)

    def hover_speed(self) -> float:
        """Rotor speed √(m g / 4b) [rad/s] in hover."""
        return math.sqrt(self.mass * self.gravity / (4.0 * self.thrust_factor))

    def params(self) -> NDArray[np.float64]:  # noqa: D102
        kpp, kdp, kpt, kdt = self.attitude_gains()
        vals = [self.mass, self.ixx, self.iyy, self.izz, self.arm, self.thrust_factor,
                self.drag_factor, self.rotor_inertia, self.gravity, self.omega_min,
                self.omega_max,
                self.target_altitude, self.k_chi, self.omega_course_max, self.tau_filter,
                self.speed, self.k_v, self.a_max, self.k_rad, math.radians(self.phi_max_deg),
                math.radians(self.theta_max_deg), 1.0 if self.resolved_phase_lock else 0.0,
                self.k_gamma, self.v_min, self.v_max, self.k_z, self.k_vz, kpp, kdp, kpt, kdt,
                self.kp_psi, self.kd_psi,
                1.0 if self.mode == "improved" else 0.0,
                1.0 if self.resolved_rotor_limits == "saturated" else 0.0,
                self.az_max, self.yaw_accel_max]
        out = np.array(vals, dtype=float)
        assert out.size == N_PARAMS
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

    def default_dt(self) -> float:
        """RK4 step [s]: min(0.05, 0.5/ω_fast), ω_fast the fastest loop rate of the cascade.

        0.05 s with the paper's gains (halving it changes the steady error by ~1e-10 m,
        ``benchmarks/bench_os4.py``); smaller when the gains are raised.
        """
        kpp, kdp, kpt, kdt = self.attitude_gains()
        fast = max(math.sqrt(max(kpp, kpt, self.kp_psi, self.k_z)), kdp, kdt, self.kd_psi,
                   self.k_vz, self.k_v, self.k_chi, 1.0 / self.tau_filter)
        return min(0.05, 0.5 / fast)

    def turn_rate_limit(self) -> float:  # noqa: D102
        return float(self.omega_course_max)

    def extra_summary(self, result: Any, i: int) -> dict[str, Any]:
        """OS4 metrics of run ``i`` of a SimResult (SI units; NaN where undefined).

        ``altitude_error_m`` is the mean |z − z_d| over the result's steady window (from the
        recorded series; NaN when not recorded). ``peak_tilt_deg`` is the largest |φ| or |θ|
        flown, ``peak_tilt_command_deg`` the largest commanded. Rotor speeds are the realised
        (clipped) speeds; ``rotor_command_speed_*`` the speeds the allocation asked for (signed
        √ of Ω², so below 0 or above ``omega_max`` means a limit was hit).
        ``rotor_saturated_fraction`` is the fraction of samples at which the requested speeds
        left [omega_min, omega_max].
        """
        return os4_summary(result, i, self)

    def describe(self) -> dict[str, Any]:  # noqa: D102
        d: dict[str, Any] = {"model": self.name}
        for f in fields(self):
            d[f.name] = getattr(self, f.name)
        d["rotor_limits"] = self.resolved_rotor_limits
        d["phase_lock"] = self.resolved_phase_lock
        d["kp_phi"], d["kd_phi"], d["kp_theta"], d["kd_theta"] = self.attitude_gains()
        return d


def os4_summary(result: Any, i: int, vehicle: OS4) -> dict[str, Any]:
    """Named OS4 metrics of run ``i`` (see :meth:`OS4.extra_summary`)."""
    st = result.aux_stats
    w_max = max(float(st[f"omega_{k}"][0][i]) for k in range(1, 5))
    w_min = min(float(st[f"omega_{k}"][1][i]) for k in range(1, 5))
    alt = math.nan
    if result.records is not None:
        ts = result.run(i).to_pandas()
        window = float(result.info.get("steady_window", 20.0))
        last = ts[ts["t"] >= ts["t"].iloc[-1] - window - 1e-9]
        alt = float(np.mean(np.abs(last["altitude_error"])))
    return {
        "steady_state_error_m": float(result.metrics["steady_state_error_m"].iloc[i]),
        "altitude_error_m": alt,
        "peak_tilt_deg": math.degrees(float(st["tilt"][0][i])),
        "peak_tilt_command_deg": math.degrees(float(st["tilt_cmd"][0][i])),
        "rotor_speed_min_rad_s": w_min,
        "rotor_speed_max_rad_s": w_max,
        "rotor_command_speed_min_rad_s": float(st["omega_cmd_min"][1][i]),
        "rotor_command_speed_max_rad_s": float(st["omega_cmd_max"][0][i]),
        "rotor_saturated_fraction": float(st["rotor_saturated"][2][i]),
        "os4_mode": vehicle.mode,
        "rotor_limits": vehicle.resolved_rotor_limits,
        "phase_lock": vehicle.resolved_phase_lock,
    }
