"""Fly a guidance law on a RotorPy multirotor (RotorPy's own 6-DOF model and main loop).

RotorPy is an optional extra (``pip install "glass-guidance[rotorpy]"``) and is imported only
when a flight starts. The law runs inside a RotorPy *controller*: RotorPy calls
``update(t, state, flat_output)`` once per simulation step (``t_step = 1 / rate_hz``) and holds
the returned motor speeds over the step. At each call the controller

1. feeds the true position and world velocity to :class:`glass_guidance.online.Guidance`
   (RotorPy's world frame is z-up with x and y horizontal, i.e. our ENU math frame: no
   conversion);
2. turns the setpoint into flat outputs for RotorPy's ``SE3Control``: position = the vehicle's
   own horizontal position and the altitude setpoint (so there is no horizontal position
   error), velocity = the setpoint velocity, acceleration = the setpoint's feed-forward
   V·χ̇_d along the left normal, yaw and yaw rate = the setpoint's (for an uncontrolled yaw:
   the vehicle's current yaw, rate 0). ``SE3Control`` then commands
   ``a = -k_p (x - x_flat) - k_d (v - v_sp) + a_ff``: a velocity loop with acceleration
   feed-forward horizontally, and vertically its position loop on the altitude setpoint plus
   the setpoint's vertical velocity. A setpoint with a non-finite command field (never
   expected: the guidance holds a finite fallback) is replaced by the last usable one.
3. returns ``SE3Control``'s full control dict (every key, so RotorPy's plotting and CSV tools
   work on the result).

The trajectory object RotorPy requires is a constant hover at the start (its flat outputs are
not used). No sensors or estimator are simulated: the controller sees the true state, and no
global random numbers are drawn except RotorPy's motor noise, which is zero for both airframes.

Flights chain: :attr:`FlightRecord.final_state` is RotorPy's full state at the last sample, and
``fly_rotorpy(..., initial_state=rec.final_state, t0=rec.t[-1])`` continues from it (the
vehicle's state exactly; the guidance's memory resets at each flight's start).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from glass_guidance.sim.external import register_flight
from glass_guidance.vehicles.rotorpy_vehicle import ROTORPY_INSTALL_HINT, RotorPy

__all__ = ["fly_rotorpy", "altitude_gains", "FlightRecord", "RotorPyNotInstalledError",
           "SETPOINT_CHANNELS", "STATE_KEYS"]

#: commanded channels recorded at every control update (one row per sample)
SETPOINT_CHANNELS = ("course", "course_rate", "vx", "vy", "vz", "ax", "ay", "az", "altitude",
                     "yaw", "yaw_rate", "error", "gamma", "range", "speed_used")

#: RotorPy exits that mean the vehicle was lost (our status ``lost-control``)
_LOST_EXITS = ("OVER_SPEED", "OVER_SPIN", "INF_VALUE", "NAN_VALUE", "FLY_AWAY", "COLLISION")


class RotorPyNotInstalledError(ImportError, ValueError):
    """RotorPy (the optional extra) is not installed; the message says how to install it."""


def _import_rotorpy() -> dict[str, Any]:
    try:
        from rotorpy.controllers.quadrotor_control import SE3Control
        from rotorpy.simulate import simulate
        from rotorpy.trajectories.hover_traj import HoverTraj
        from rotorpy.vehicles.multirotor import Multirotor
        from rotorpy.wind.default_winds import ConstantWind
        from rotorpy.world import World
    except ImportError as exc:
        raise RotorPyNotInstalledError(ROTORPY_INSTALL_HINT) from exc
    return {"SE3Control": SE3Control, "simulate": simulate, "HoverTraj": HoverTraj,
            "Multirotor": Multirotor, "ConstantWind": ConstantWind, "World": World}


def _airframe_params(airframe: str) -> dict[str, Any]:
    if airframe == "hummingbird":
        from rotorpy.vehicles.hummingbird_params import quad_params
    elif airframe == "crazyflie":
        from rotorpy.vehicles.crazyflie_params import quad_params
    else:  # the declaration's choices already exclude this
        raise ValueError(f"airframe must be 'hummingbird' or 'crazyflie', got {airframe!r}")
    return dict(quad_params)  # a copy: RotorPy's module dict stays untouched


def altitude_gains(airframe: str = "hummingbird") -> tuple[float, float]:
    """The vertical position and velocity gains (k_p, k_d) [1/s², 1/s] of RotorPy's
    ``SE3Control`` for ``airframe``: its altitude loop is z̈ = k_p (z_d − z) − k_d ż."""
    se3 = _import_rotorpy()["SE3Control"](_airframe_params(airframe))
    return float(se3.kp_pos[2]), float(se3.kd_pos[2])


def _body_yaw(q: ArrayLike) -> Any:
    """Heading of body x [rad, CCW from +x]: atan2(R[1, 0], R[0, 0]) of ``[i, j, k, w]``."""
    q = np.asarray(q, dtype=float)
    i, j, k, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2.0 * (i * j + w * k), 1.0 - 2.0 * (j * j + k * k))


class _NoSensor:
    """Stands in for RotorPy's IMU and motion capture: measures nothing (empty dicts)."""

    with_artifacts = False

    def measurement(self, *args: Any, **kwargs: Any) -> dict[str, Any]:
        return {}


class _NoEstimator:
    """Stands in for RotorPy's estimator: estimates nothing."""

    def step(self, *args: Any, **kwargs: Any) -> dict[str, Any]:
        return {}


class GuidedSE3Controller:
    """RotorPy controller: :class:`~glass_guidance.online.Guidance` setpoints into ``SE3Control``.

    Parameters
    ----------
    guidance : Guidance
        The guidance object (ENU frame), already reset.
    se3 : rotorpy.controllers.quadrotor_control.SE3Control
        RotorPy's geometric controller (its default gains for the airframe).
    t0 : float
        Time offset [s] added to RotorPy's time for the guidance (a chained flight's start).

    Attributes
    ----------
    log : list of tuple
        One row per call: the :data:`SETPOINT_CHANNELS` values fed to ``SE3Control``.
    statuses : list of str
        The guidance status of each call.
    """

    def __init__(self, guidance: Any, se3: Any, t0: float = 0.0) -> None:
        self.guidance = guidance
        self.t0 = float(t0)
        self.se3 = se3
        self.log: list[tuple[float, ...]] = []
        self.statuses: list[str] = []
        self._held: dict[str, Any] | None = None

    def update(self, t: float, state: dict[str, Any], flat_output: dict[str, Any]
               ) -> dict[str, Any]:
        """RotorPy's controller interface: the full control dict for the true ``state``."""
        x = state["x"]
        sp = self.guidance.update(self.t0 + float(t), x, state["v"])
        row = (sp.course, sp.course_rate, *sp.velocity, *sp.acceleration, sp.altitude, sp.yaw,
               sp.yaw_rate, sp.error, sp.gamma, sp.range, sp.speed_used)
        self.log.append(tuple(float(v) for v in row))
        self.statuses.append(str(sp.status))
        usable = all(math.isfinite(v) for v in (*sp.velocity, *sp.acceleration, sp.altitude,
                                                sp.yaw, sp.yaw_rate))
        if usable:
            yaw, yaw_rate = float(sp.yaw), float(sp.yaw_rate)
            if not getattr(sp, "yaw_controlled", True):  # yaw left free: no yaw error
                yaw, yaw_rate = _body_yaw(state["q"]), 0.0
            self._held = {
                "x": np.array([x[0], x[1], sp.altitude]),
                "x_dot": np.array(sp.velocity, dtype=float),
                "x_ddot": np.array(sp.acceleration, dtype=float),
                "x_dddot": np.zeros(3), "x_ddddot": np.zeros(3),
                "yaw": yaw, "yaw_dot": yaw_rate, "yaw_ddot": 0.0,
            }
        elif self._held is None:  # nothing to hold yet: hover where the vehicle is
            self._held = {"x": np.array(x, dtype=float), "x_dot": np.zeros(3),
                          "x_ddot": np.zeros(3), "x_dddot": np.zeros(3), "x_ddddot": np.zeros(3),
                          "yaw": 0.0, "yaw_dot": 0.0, "yaw_ddot": 0.0}
        else:  # hold the last usable command, with the current horizontal position
            self._held = dict(self._held, x=np.array([x[0], x[1], self._held["x"][2]]))
        return self.se3.update(t, state, self._held)


@dataclass(frozen=True)
class FlightRecord:
    """One RotorPy flight, sampled at the control rate (world frame x East, y North, z up).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times [s], step ``1 / rate_hz``.
    positions, velocities : ndarray, shape (N, 3)
        Position [m] and world velocity [m/s].
    quaternions : ndarray, shape (N, 4)
        Attitude, RotorPy's scalar-last ``[i, j, k, w]``.
    yaw : ndarray, shape (N,)
        Body x-axis heading [rad, CCW from +x].
    rotor_speeds : ndarray, shape (N, n_rotors)
        Actual rotor speeds [rad/s].
    setpoints : dict of ndarray
        The commands of each sample, keys :data:`SETPOINT_CHANNELS` (SI units, radians).
    guidance_status : ndarray of str, shape (N,)
        The guidance status of each sample (``"ok"``, ``"infeasible"``, ...).
    rotorpy_exit : str
        RotorPy's ``ExitStatus`` name (``"TIMEOUT"`` for a flight to ``t_final``).
    status : str
        ``"ok"``; ``"lost-control"`` when RotorPy aborted (over-speed, over-spin, NaN/inf motor
        speeds); otherwise the first non-ok guidance status.
    wall_time_s : float
        Wall-clock time of RotorPy's loop [s].
    vehicle : RotorPy
        The vehicle flown.
    extra : dict
        ``initial_yaw_rad``, ``t_step_s`` and ``aero`` (RotorPy's aerodynamics flag).
    final_state : dict
        RotorPy's full state at the last sample (keys :data:`STATE_KEYS`: ``x, v, q, w, wind,
        rotor_speeds``, copies), to continue with ``fly_rotorpy(..., initial_state=...)``.
    """

    t: NDArray[np.float64]
    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]
    quaternions: NDArray[np.float64]
    yaw: NDArray[np.float64]
    rotor_speeds: NDArray[np.float64]
    setpoints: dict[str, NDArray[np.float64]]
    guidance_status: NDArray[np.str_]
    rotorpy_exit: str
    status: str
    wall_time_s: float
    vehicle: RotorPy
    extra: dict[str, Any] = field(default_factory=dict)
    final_state: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    @classmethod
    def chain(cls, records: Sequence[FlightRecord]) -> FlightRecord:
        """One record of consecutive flights, each continued from the one before
        (``initial_state=previous.final_state``): a later flight's first sample is the
        previous flight's last and is dropped. The status is the first that is not ``ok``,
        RotorPy's exit and the vehicle (for the steady-window figures) are the last flight's,
        the wall time is the sum."""
        if not records:
            raise ValueError("chain: no flight records")

        def cat(get: Any) -> NDArray[Any]:
            return np.concatenate([get(r) if i == 0 else get(r)[1:]
                                   for i, r in enumerate(records)])

        last = records[-1]
        return cls(
            t=cat(lambda r: r.t), positions=cat(lambda r: r.positions),
            velocities=cat(lambda r: r.velocities), quaternions=cat(lambda r: r.quaternions),
            yaw=cat(lambda r: r.yaw), rotor_speeds=cat(lambda r: r.rotor_speeds),
            setpoints={k: cat(lambda r, k=k: r.setpoints[k]) for k in SETPOINT_CHANNELS},
            guidance_status=cat(lambda r: r.guidance_status),
            rotorpy_exit=last.rotorpy_exit,
            status=next((r.status for r in records if r.status != "ok"), "ok"),
            wall_time_s=float(sum(r.wall_time_s for r in records)), vehicle=last.vehicle,
            extra={**records[0].extra, "flights": len(records)}, final_state=last.final_state)

    @property
    def ground_speed(self) -> NDArray[np.float64]:
        """Horizontal ground speed [m/s] of each sample."""
        return np.hypot(self.velocities[:, 0], self.velocities[:, 1])

    @property
    def tilt(self) -> NDArray[np.float64]:
        """Angle between body z and world z [rad] of each sample."""
        q = self.quaternions
        # R[2, 2] of a unit quaternion [i, j, k, w]
        r22 = 1.0 - 2.0 * (q[:, 0] ** 2 + q[:, 1] ** 2)
        return np.arccos(np.clip(r22, -1.0, 1.0))

    def _steady(self, steady_window: float) -> NDArray[np.bool_]:
        return self.t >= self.t[-1] - steady_window

    def summary(self, steady_window: float = 20.0) -> dict[str, Any]:
        """Vehicle-specific metrics of the flight (SI units; the geometry metrics come from
        :func:`glass_guidance.analysis.trajectory.evaluate_trajectory` on ``t, positions``).

        Parameters
        ----------
        steady_window : float
            Final window [s] of the steady-state figures (flown speed, altitude error).
        """
        w = self._steady(steady_window)
        rs = self.rotor_speeds
        vp = self.vehicle
        return {
            "status": self.status,
            "rotorpy_exit": self.rotorpy_exit,
            "flown_speed_m_s": float(np.mean(self.ground_speed[w])),
            "commanded_speed_m_s": float(vp.speed),
            "altitude_error_m": float(np.mean(np.abs(self.positions[w, 2]
                                                     - vp.target_altitude))),
            "peak_tilt_deg": float(np.degrees(np.max(self.tilt))),
            "rotor_speed_min_rad_s": float(np.min(rs)),
            "rotor_speed_max_rad_s": float(np.max(rs)),
            "guidance_not_ok_fraction": float(np.mean(self.guidance_status != "ok")),
            "wall_time_s": float(self.wall_time_s),
        }

    def evaluate(self, curve: Any, *, tube: float, steady_window: float = 20.0
                 ) -> tuple[dict[str, Any], pd.DataFrame]:
        """Summary metrics and time series of the flight about ``curve``.

        The geometry metrics (tube entry with in-sample Hermite location, last exit, steady
        error, turn rate, ...) come from
        :func:`glass_guidance.analysis.trajectory.evaluate_trajectory` on the flown
        ``t, positions, velocities`` (course undefined below the guidance's ``min_speed``,
        curvature χ̇ / V with the nominal V), exactly as for any recorded trajectory.

        Parameters
        ----------
        curve : Curve
            The standoff curve (the law's).
        tube : float
            Tube half-width ε [m].
        steady_window : float
            Final window [s] of the steady-state figures.

        Returns
        -------
        summary : dict
            ``SUMMARY_METRICS`` (NaN → ``None``), ``status`` (the flight's status when it is not
            ``ok``, else the evaluation's), ``altitude_min_m``, ``altitude_max_m`` and
            :meth:`summary` (flown speed, altitude error, tilt, rotor range, RotorPy exit, wall
            time).
        timeseries : pandas.DataFrame
            One row per sample: the evaluation's columns ``t, x, y, z, vx, vy, speed, e, edot,
            d, gamma, chi, lambda, turn_rate, curvature``, then ``vz``, the commands ``chi_d,
            chi_d_rate, vx_d, vy_d, vz_d, ax_d, ay_d, yaw_d, yaw_rate_d``, the attitude ``yaw,
            tilt`` [rad] and ``rotor_1..n`` [rad/s]. SI units, radians, math frame.
        """
        from glass_guidance.analysis.trajectory import evaluate_trajectory

        m = evaluate_trajectory(self.t, self.positions, curve, tube=tube,
                                steady_window=steady_window, velocities=self.velocities,
                                speed=float(self.vehicle.speed),
                                min_speed=RotorPy.min_speed)
        summary = m.as_dict()
        if self.status != "ok":
            summary["status"] = self.status
        summary.update({k: v for k, v in self.summary(steady_window).items() if k != "status"})
        ts = m.series.copy()
        n = len(ts)  # the evaluation stops early only at a non-finite sample
        sp = self.setpoints
        extra = {"vz": self.velocities[:n, 2], "chi_d": sp["course"][:n],
                 "chi_d_rate": sp["course_rate"][:n], "vx_d": sp["vx"][:n],
                 "vy_d": sp["vy"][:n], "vz_d": sp["vz"][:n], "ax_d": sp["ax"][:n],
                 "ay_d": sp["ay"][:n], "yaw_d": sp["yaw"][:n], "yaw_rate_d": sp["yaw_rate"][:n],
                 "yaw": self.yaw[:n], "tilt": self.tilt[:n]}
        for i in range(self.rotor_speeds.shape[1]):
            extra[f"rotor_{i + 1}"] = self.rotor_speeds[:n, i]
        return summary, pd.concat([ts, pd.DataFrame(extra, index=ts.index)], axis=1)


def _hover_speed(params: dict[str, Any]) -> float:
    return math.sqrt(params["mass"] * 9.81 / (params["num_rotors"] * params["k_eta"]))


#: the entries of a RotorPy state (:attr:`FlightRecord.final_state`, ``initial_state``)
STATE_KEYS = ("x", "v", "q", "w", "wind", "rotor_speeds")


def _check_start(start_position: ArrayLike | None, t_final: float, initial_state: Any,
                 t0: float) -> tuple[NDArray[np.float64], float, float]:
    """The start position (from ``initial_state`` when given), flight time and time offset."""
    if initial_state is not None:
        if not isinstance(initial_state, dict) or set(STATE_KEYS) - set(initial_state):
            raise ValueError("initial_state must be a RotorPy state dict with keys "
                             f"{', '.join(STATE_KEYS)} (a FlightRecord's final_state)")
        ok = all(np.all(np.isfinite(np.asarray(initial_state[k], dtype=float)))
                 for k in STATE_KEYS)
        if not ok or np.shape(initial_state["x"]) != (3,):
            raise ValueError("initial_state must hold finite values, x of shape (3,)")
        start_position = initial_state["x"]
    p0 = np.asarray(start_position, dtype=float)
    if p0.shape != (3,) or not np.all(np.isfinite(p0)):
        raise ValueError(f"initial.position must be three finite numbers [x, y, z] m for the "
                         f"rotorpy vehicle, got {start_position!r}")
    t_final = float(t_final)
    if not (math.isfinite(t_final) and t_final > 0.0):
        raise ValueError(f"t_final must be a finite number > 0, got {t_final!r}")
    t0 = float(t0)
    if not math.isfinite(t0):
        raise ValueError(f"t0 must be a finite number [s], got {t0!r}")
    return p0, t_final, t0


def _start_state(guidance: Any, p0: NDArray[np.float64], t0: float, wind: NDArray[np.float64],
                 params: dict[str, Any], initial_state: dict[str, Any] | None
                 ) -> tuple[dict[str, Any], float]:
    """RotorPy's initial state and the initial yaw [rad]: the given state (the wind replaced
    by the vehicle's), or rest at ``p0``, level, hover rotor speeds, yawed to the guidance's
    first yaw setpoint. The guidance is reset either way."""
    if initial_state is not None:
        state = {k: np.array(initial_state[k], dtype=float) for k in STATE_KEYS}
        state["wind"] = wind.copy()
        yaw0 = float(_body_yaw(state["q"]))
    else:
        first = guidance.update(t0, tuple(p0), (0.0, 0.0, 0.0))
        yaw0 = first.yaw if math.isfinite(first.yaw) else first.course
        yaw0 = yaw0 if math.isfinite(yaw0) else 0.0
        state = {
            "x": p0.copy(), "v": np.zeros(3),
            "q": np.array([0.0, 0.0, math.sin(0.5 * yaw0), math.cos(0.5 * yaw0)]),
            "w": np.zeros(3), "wind": wind.copy(),
            "rotor_speeds": np.full(params["num_rotors"], _hover_speed(params)),
        }
    guidance.reset()
    return state, yaw0


def _flight_status(exit_name: str, statuses: NDArray[np.str_]) -> str:
    if exit_name in _LOST_EXITS:
        return "lost-control"
    bad = statuses[statuses != "ok"]
    return str(bad[0]) if bad.size else "ok"


def _record(out: tuple[Any, ...], controller: GuidedSE3Controller, vehicle: RotorPy,
            t0: float, wall: float, extra: dict[str, Any]) -> FlightRecord:
    """The :class:`FlightRecord` of RotorPy's ``simulate`` output (times offset by ``t0``)."""
    t_arr, state, exit_status = out[0], out[1], out[8]
    n = t_arr.size
    log = np.asarray(controller.log, dtype=float).reshape(-1, len(SETPOINT_CHANNELS))[:n]
    statuses = np.asarray(controller.statuses[:n], dtype=str)
    q = np.asarray(state["q"], dtype=float)
    exit_name = getattr(exit_status, "name", str(exit_status))
    final = {k: np.array(state[k][-1], dtype=float) for k in STATE_KEYS}
    return FlightRecord(
        t=t0 + np.asarray(t_arr, dtype=float),
        positions=np.asarray(state["x"], dtype=float),
        velocities=np.asarray(state["v"], dtype=float),
        quaternions=q, yaw=_body_yaw(q),
        rotor_speeds=np.asarray(state["rotor_speeds"], dtype=float),
        setpoints={name: log[:, i] for i, name in enumerate(SETPOINT_CHANNELS)},
        guidance_status=statuses, rotorpy_exit=exit_name,
        status=_flight_status(exit_name, statuses), wall_time_s=wall, vehicle=vehicle,
        extra=extra, final_state=final,
    )


@register_flight("rotorpy")
def fly_rotorpy(law: Any, vehicle: RotorPy, start_position: ArrayLike | None, t_final: float, *,
                yaw: str = "face-curve", initial_state: dict[str, Any] | None = None,
                t0: float = 0.0) -> FlightRecord:
    """Fly ``law`` on a RotorPy multirotor from ``start_position`` (or ``initial_state``)
    for ``t_final`` s.

    Parameters
    ----------
    law : GuidanceLaw
        Any registered law on any curve (math frame).
    vehicle : RotorPy
        Airframe, speed, altitude setpoint, drag, wind and control rate.
    start_position : array_like, shape (3,), or None
        Start (x, y, z) [m], x East, y North, z up. The vehicle starts at rest, level, rotors
        at hover speed, yawed to the guidance's first yaw setpoint. Ignored (may be None) when
        ``initial_state`` is given.
    t_final : float
        Flight time [s], > 0 (the record's times run from ``t0`` to ``t0 + t_final``).
    yaw : str
        Yaw behaviour of :class:`~glass_guidance.online.Guidance` (``"face-curve"``, ...).
    initial_state : dict, optional
        A full RotorPy state (keys :data:`STATE_KEYS`, e.g. a previous flight's
        :attr:`FlightRecord.final_state`) to continue from; its ``wind`` is replaced by the
        vehicle's. Chaining flights reproduces one long flight to rounding (tested): the
        vehicle's state carries over exactly, while the guidance's memory (last course and
        yaw, the held heading, L1's latch) resets at the start of each flight.
    t0 : float
        Start time [s] of this flight: the guidance and the record see ``t0 + t``.

    Returns
    -------
    FlightRecord

    Raises
    ------
    RotorPyNotInstalledError
        RotorPy is not installed (an ``ImportError`` and a ``ValueError``).
    ValueError
        A bad start position, initial state, flight time or ``t0``.
    """
    p0, t_final, t0 = _check_start(start_position, t_final, initial_state, t0)
    rp = _import_rotorpy()
    from glass_guidance.online import Guidance

    params = _airframe_params(vehicle.airframe)
    t_step = 1.0 / float(vehicle.rate_hz)
    guidance = Guidance(law, frame="enu", speed=float(vehicle.speed),
                        min_speed=RotorPy.min_speed, yaw=yaw,
                        altitude=float(vehicle.target_altitude))
    wind = np.array(vehicle.wind, dtype=float)
    state0, yaw0 = _start_state(guidance, p0, t0, wind, params, initial_state)
    multirotor = rp["Multirotor"](params, initial_state=state0,
                                  control_abstraction="cmd_motor_speeds",
                                  aero=bool(vehicle.drag))
    controller = GuidedSE3Controller(guidance, rp["SE3Control"](params), t0=t0)
    reach = float(np.max(np.abs(p0))) + 1.0
    world = rp["World"].empty((-reach, reach, -reach, reach, -reach, reach))
    sensor = _NoSensor()
    wall0 = time.perf_counter()
    # RotorPy stops at the first sample with t >= t_final; its time is a running sum of t_step,
    # so half a step of slack makes the last sample t_final (not one step beyond)
    out = rp["simulate"](world, state0, multirotor, controller,
                         rp["HoverTraj"](x0=p0.copy()), rp["ConstantWind"](*wind), sensor,
                         sensor, _NoEstimator(), t_final - 0.5 * t_step, t_step, 0.25, False,
                         terminate=False)
    wall = time.perf_counter() - wall0
    return _record(out, controller, vehicle, t0, wall,
                   {"initial_yaw_rad": float(yaw0), "t_step_s": t_step,
                    "aero": bool(vehicle.drag)})
