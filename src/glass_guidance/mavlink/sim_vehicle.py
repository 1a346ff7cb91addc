"""A MAVLink **test vehicle** for trying ``glass fly`` without an autopilot. It is not an
autopilot and flies nothing real.

It integrates one of the library's vehicle models (``kinematic``, ``course-loop``, ``os4``:
their compiled right-hand sides — fused, or controller and plant composed — stepped with
classical RK4 from Python at the model's default step) in real time, or ``speedup`` times
faster, and speaks the subset of MAVLink that ``glass fly``
uses, the way PX4 or ArduPilot Copter would:

* HEARTBEAT at 1 Hz (``MAV_TYPE_QUADROTOR``, ``MAV_AUTOPILOT_PX4`` or ``_ARDUPILOTMEGA``, armed,
  custom mode = the current mode, see :mod:`glass_guidance.mavlink.modes`), and at once after a
  mode change;
* ``LOCAL_POSITION_NED`` and ``ATTITUDE`` at the rates asked with
  ``MAV_CMD_SET_MESSAGE_INTERVAL`` (default 10 Hz);
* ``MAV_CMD_DO_SET_MODE`` → ``COMMAND_ACK``: the guided mode (PX4 OFFBOARD — accepted only
  while setpoints arrive, as PX4 does —, ArduPilot GUIDED) and the hold modes (PX4
  AUTO_LOITER, ArduPilot LOITER and BRAKE); other commands are acked UNSUPPORTED;
* ``SET_POSITION_TARGET_LOCAL_NED`` in ``MAV_FRAME_LOCAL_NED`` obeying ``type_mask``: the
  velocity gives the course command atan2(v_E... ) and, unless its bits are set, the
  acceleration gives the course-rate feed-forward (v × a)/|v|² and the yaw the reported
  heading; the course command is extrapolated with that rate between setpoints. The planar
  models fly at their constant speed V (the commanded speed is not followed) and their
  altitude follows the commanded vertical velocity exactly. ``os4`` is the paper's quadrotor
  with its own cascade: it holds its own target altitude, and its controller reads the
  standoff geometry (e, γ, d, r'), which the test vehicle computes from the scenario's curve
  (no autopilot has such an input: this is what ``glass run`` flies, over MAVLink);
* hold (the vehicle stops where it is, as a multicopter holding position) when setpoints stop
  for ``setpoint_timeout`` [s] in the guided mode (PX4's offboard-loss failsafe);
* with ``landed``: it starts disarmed on the ground (altitude 0) and moves only once armed
  (``MAV_CMD_COMPONENT_ARM_DISARM``); it climbs with vertical velocity setpoints or, as
  ArduPilot, with ``MAV_CMD_NAV_TAKEOFF`` in GUIDED (param7 = altitude [m], at
  :data:`TAKEOFF_CLIMB_RATE`), and flies horizontally only above 0.5 m.

With a signing key it signs what it sends and ignores everything not signed with that key.
Fault injection for tests: ``refuse_mode`` (the guided mode is denied), ``stop_telemetry_after``
(seconds of guided flight after which it stops sending anything, as a cut downlink) and
``takeover_after`` (seconds of guided flight after which a "pilot" switches to PX4 POSCTL /
ArduPilot LOITER). ``events`` writes one JSON line per event (mode changes with the vehicle's
``time_boot_ms`` and wall time, the downlink cut, the end with counters).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from glass_guidance.core.angles import wrap_angle
from glass_guidance.core.frames import course_ne_from_enu, enu_from_ned, ned_from_enu
from glass_guidance.mavlink import modes
from glass_guidance.mavlink.link import Link
from glass_guidance.vehicles.base import U_CHI_D, U_D, U_E, U_GAMMA, U_LEN, U_R1, U_RATE, Vehicle

__all__ = ["SimVehicle", "SUPPORTED_MODELS", "TAKEOFF_CLIMB_RATE", "rk4_step"]

#: climb rate of the emulated ArduPilot take-off [m/s]
TAKEOFF_CLIMB_RATE = 1.5
#: the models the test vehicle can fly (compiled models; os4 reads the standoff geometry)
SUPPORTED_MODELS: tuple[str, ...] = ("kinematic", "course-loop", "os4")


def rk4_step(rhs: Any, vp: np.ndarray, t: float, s: np.ndarray, u: np.ndarray,
             aux: np.ndarray, dt: float, geometry: Any = None) -> np.ndarray:
    """One classical RK4 step of a vehicle's compiled ``rhs`` with the command in ``u`` held;
    ``geometry(s, u)``, if given, refills the geometry entries of ``u`` at every stage."""
    k1, k2, k3, k4 = (np.empty_like(s) for _ in range(4))
    stages = ((0.0, s, k1), (0.5, None, k2), (0.5, None, k3), (1.0, None, k4))
    prev = k1
    for i, (c, si, k) in enumerate(stages):
        if si is None:
            si = s + (dt if i == 3 else 0.5 * dt) * prev
        if geometry is not None:
            geometry(si, u)
        rhs(vp, t + c * dt, si, u, k, aux)
        prev = k
    return s + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@dataclass
class _Command:
    chi: float = math.nan          # ENU course command [rad]
    rate: float = 0.0              # ENU course-rate feed-forward [rad/s]
    t: float = 0.0                 # vehicle time of reception [s]
    vz_up: float = 0.0             # commanded climb rate [m/s]
    yaw_ned: float = math.nan      # commanded yaw [rad, NED]
    wall: float = -math.inf        # wall time of reception [s]


@dataclass
class _Counters:
    setpoints: int = 0
    setpoints_ignored: int = 0
    commands: int = 0
    telemetry_sent: int = 0
    extra: dict[str, int] = field(default_factory=dict)


class SimVehicle:
    """The test vehicle (see the module docstring).

    Parameters
    ----------
    link : Link
        Its MAVLink link (listening, e.g. ``udpin:127.0.0.1:14540``).
    vehicle : Vehicle
        A planar model of :data:`SUPPORTED_MODELS`.
    position, course : start position (x, y) ENU [m] and course [rad, ENU].
    altitude : float
        Start altitude [m, up].
    autopilot : {"px4", "ardupilot"}
    speedup : float
        Simulated seconds per wall second, > 0.
    """

    def __init__(self, link: Link, vehicle: Vehicle, position: Any, course: float, *,
                 altitude: float = 10.0, autopilot: str = "px4", speedup: float = 1.0,
                 setpoint_timeout: float = 0.5, refuse_mode: bool = False,
                 stop_telemetry_after: float | None = None, takeover_after: float | None = None,
                 events: IO[str] | None = None, landed: bool = False,
                 curve: Any = None) -> None:
        if vehicle.name not in SUPPORTED_MODELS or vehicle.external:
            raise ValueError(f"--model {vehicle.name}: the test vehicle flies "
                             f"{', '.join(SUPPORTED_MODELS)} only")
        self._cp = None
        if vehicle.uses_geometry:
            if curve is None:
                raise ValueError(f"--model {vehicle.name}: its controller reads the standoff "
                                 "geometry; the test vehicle needs the scenario's curve")
            if landed:
                raise ValueError(f"--landed: not for the {vehicle.name} model (it starts at "
                                 "its altitude)")
            self._cp = curve.params()
        if not speedup > 0.0 or not math.isfinite(speedup):
            raise ValueError(f"--speedup must be a finite number > 0, got {speedup!r}")
        self.link = link
        self.m = link.m
        self.vehicle = vehicle
        self.autopilot = autopilot
        self.speedup = float(speedup)
        self.setpoint_timeout = float(setpoint_timeout)
        self.refuse_mode = refuse_mode
        self.stop_telemetry_after = stop_telemetry_after
        self.takeover_after = takeover_after
        self.events = events
        from glass_guidance.sim.compose import vehicle_rhs

        self._rhs = vehicle_rhs(type(vehicle))  # fused, or controller + plant composed
        self._vp = vehicle.params()
        self._dt = vehicle.default_dt()
        names = vehicle.state_names
        # a vehicle with its own altitude (os4): z and vz are states; planar: z kept here
        self._iz = names.index("z") if "z" in names else None
        self._ivz = names.index("vz") if "vz" in names else None
        pos = np.asarray(position, float)
        self.state = vehicle.initial_state(pos if self._iz is not None else pos[:2], course,
                                           course)
        self._z = 0.0 if landed else float(altitude)
        self.armed = not landed
        self._takeoff_to: float | None = None
        self.t = 0.0
        self.guided = modes.guided_mode(autopilot)
        self.hold = next(iter(modes.hold_modes(autopilot).values()))
        self.mode = self.hold
        self._guided_since: float | None = None
        self.cmd = _Command()
        self.counters = _Counters()
        self.downlink = True
        self._u = np.zeros(U_LEN)
        self._u[3:] = math.nan
        self._aux = np.zeros(max(1, len(vehicle.aux_names)))
        self._geometry = self._fill_geometry if self._cp is not None else None
        self._rates = {"LOCAL_POSITION_NED": 10.0, "ATTITUDE": 10.0}
        self._next_send = {k: 0.0 for k in self._rates}
        self._gcs: tuple[int, int] = (0, 0)
        mav_autopilot = (self.m.MAV_AUTOPILOT_PX4 if autopilot == "px4"
                         else self.m.MAV_AUTOPILOT_ARDUPILOTMEGA)
        self._hb = (self.m.MAV_TYPE_QUADROTOR, mav_autopilot)
        # compile (or load) the kernels now, not on the first guided step (a telemetry stall)
        self._u[U_CHI_D] = course
        rk4_step(self._rhs, self._vp, 0.0, self.state.copy(), self._u, self._aux, self._dt,
                 self._geometry)
        type(vehicle).pose_kernel(self._vp, self.state)
        wrap_angle(0.0)

    @property
    def z(self) -> float:
        """Altitude [m, up]."""
        return float(self.state[self._iz]) if self._iz is not None else self._z

    @z.setter
    def z(self, value: float) -> None:
        if self._iz is None:
            self._z = value

    def _fill_geometry(self, s: np.ndarray, u: np.ndarray) -> None:
        # the standoff geometry a geometry-reading controller (os4) takes: e, gamma, d, r'
        from glass_guidance.geometry.kernels import curve_polar

        cp = self._cp
        assert cp is not None
        px, py = s[0] - cp[1], s[1] - cp[2]
        gamma = math.atan2(py, px)
        r, r1, _ = curve_polar(cp, gamma)
        d = math.hypot(px, py)
        u[U_E], u[U_GAMMA], u[U_D], u[U_R1] = d - r, gamma, d, r1

    # ------------------------------------------------------------------ events and modes
    def _event(self, event: str, **fields: Any) -> None:
        if self.events is None:
            return
        rec = {"event": event, "wall": time.time(), "t": self.t,
               "time_boot_ms": int(self.t * 1000.0), **fields}
        self.events.write(json.dumps(rec) + "\n")
        self.events.flush()

    def set_mode(self, mode: modes.Mode, by: str) -> None:
        """Switch mode (hold modes stop the vehicle) and announce it with a HEARTBEAT."""
        if mode == self.mode:
            return
        self.mode = mode
        self._guided_since = self.t if mode == self.guided else None
        self._takeoff_to = None
        self._event("mode", mode=mode.name, by=by)
        self._send_heartbeat()

    def _send_heartbeat(self) -> None:
        if not self.downlink:
            return
        base = self.m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | self.m.MAV_MODE_FLAG_GUIDED_ENABLED
        if self.armed:
            base |= self.m.MAV_MODE_FLAG_SAFETY_ARMED
        self.link.heartbeat(*self._hb, base_mode=base, custom_mode=self.mode.custom_mode)

    # ------------------------------------------------------------------ incoming messages
    def handle(self, msg: Any, wall: float) -> None:
        """React to one received message."""
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            self._gcs = (msg.get_srcSystem(), msg.get_srcComponent())
        elif kind == "SET_POSITION_TARGET_LOCAL_NED":
            self._setpoint(msg, wall)
        elif kind == "COMMAND_LONG":
            self._command(msg)

    def _setpoint(self, msg: Any, wall: float) -> None:
        m = self.m
        mask = int(msg.type_mask)
        vel_bits = (m.POSITION_TARGET_TYPEMASK_VX_IGNORE | m.POSITION_TARGET_TYPEMASK_VY_IGNORE)
        if msg.coordinate_frame != m.MAV_FRAME_LOCAL_NED or mask & vel_bits:
            self.counters.setpoints_ignored += 1  # only local-NED velocity setpoints fly here
            return
        ve, vn, vu = enu_from_ned(msg.vx, msg.vy, msg.vz)
        horizontal = math.hypot(ve, vn) >= 1e-6  # else: hold the horizontal position
        rate = 0.0
        acc_bits = (m.POSITION_TARGET_TYPEMASK_AX_IGNORE | m.POSITION_TARGET_TYPEMASK_AY_IGNORE
                    | m.POSITION_TARGET_TYPEMASK_FORCE_SET)
        if horizontal and not mask & acc_bits:
            ae, an, _ = enu_from_ned(msg.afx, msg.afy, msg.afz)
            rate = (ve * an - vn * ae) / (ve * ve + vn * vn)
        yaw = math.nan if mask & m.POSITION_TARGET_TYPEMASK_YAW_IGNORE else float(msg.yaw)
        climb = 0.0 if mask & m.POSITION_TARGET_TYPEMASK_VZ_IGNORE else float(vu)
        chi = math.atan2(vn, ve) if horizontal else math.nan
        self.cmd = _Command(chi, rate, self.t, climb, yaw, wall)
        self.counters.setpoints += 1

    def _command(self, msg: Any) -> None:
        m = self.m
        self.counters.commands += 1
        result = m.MAV_RESULT_UNSUPPORTED
        if msg.command == m.MAV_CMD_DO_SET_MODE:
            mode = modes.mode_from_command(self.autopilot, msg.param2, msg.param3)
            result = m.MAV_RESULT_DENIED
            if mode == self.guided:
                fresh = time.monotonic() - self.cmd.wall <= self.setpoint_timeout
                if not self.refuse_mode and (fresh or self.autopilot == "ardupilot"):
                    result = m.MAV_RESULT_ACCEPTED
            elif mode is not None:
                result = m.MAV_RESULT_ACCEPTED
            self._ack(msg, result)
            if result == m.MAV_RESULT_ACCEPTED and mode is not None:
                self.set_mode(mode, "command")
            return
        if msg.command == m.MAV_CMD_COMPONENT_ARM_DISARM:
            arm = msg.param1 > 0.5
            result = m.MAV_RESULT_ACCEPTED if arm or self.z <= 0.1 else m.MAV_RESULT_DENIED
            self._ack(msg, result)
            if result == m.MAV_RESULT_ACCEPTED and arm != self.armed:
                self.armed = arm
                self._event("armed" if arm else "disarmed")
                self._send_heartbeat()
            return
        if msg.command == m.MAV_CMD_NAV_TAKEOFF and self.autopilot == "ardupilot":
            # ArduCopter: in GUIDED and armed, climb to param7 [m] above the local origin
            ok = self.armed and self.mode == self.guided and msg.param7 > self.z
            if ok:
                self._takeoff_to = float(msg.param7)
                self._event("takeoff", altitude=self._takeoff_to)
            self._ack(msg, m.MAV_RESULT_ACCEPTED if ok else m.MAV_RESULT_DENIED)
            return
        if msg.command == m.MAV_CMD_SET_MESSAGE_INTERVAL:
            name = {m.MAVLINK_MSG_ID_LOCAL_POSITION_NED: "LOCAL_POSITION_NED",
                    m.MAVLINK_MSG_ID_ATTITUDE: "ATTITUDE"}.get(int(msg.param1))
            if name is not None and msg.param2 > 0:
                self._rates[name] = 1e6 / float(msg.param2)
                result = m.MAV_RESULT_ACCEPTED
            else:
                result = m.MAV_RESULT_DENIED
        self._ack(msg, result)

    def _ack(self, msg: Any, result: int) -> None:
        if self.downlink:
            self.link.mav.command_ack_send(msg.command, result, 0, 0, msg.get_srcSystem(),
                                           msg.get_srcComponent())

    # ------------------------------------------------------------------ dynamics
    def advance(self, t_target: float, wall: float) -> None:
        """Integrate to vehicle time ``t_target`` [s] (RK4 at the model's default step)."""
        if (self.mode == self.guided and self.cmd.wall > -math.inf
                and wall - self.cmd.wall > self.setpoint_timeout):
            self.set_mode(self.hold, "setpoint-timeout")
        while self.t < t_target:
            dt = min(self._dt, t_target - self.t)
            if dt <= 1e-9:
                self.t = t_target
                break
            if self._takeoff_to is not None:  # ArduPilot take-off: straight up
                self.z = min(self._takeoff_to, self.z + dt * TAKEOFF_CLIMB_RATE)
                if self.z >= self._takeoff_to:
                    self._takeoff_to = None
            elif self._active():
                self.z = max(0.0, self.z + dt * self.cmd.vz_up)
            if self._active() and self._flying_horizontally():
                self._u[U_CHI_D] = wrap_angle(self.cmd.chi + self.cmd.rate * (self.t - self.cmd.t))
                self._u[U_RATE] = self.cmd.rate
                self.state = rk4_step(self._rhs, self._vp, self.t, self.state, self._u,
                                      self._aux, dt, self._geometry)
            self.t += dt

    def _active(self) -> bool:
        # following setpoints: armed, in the guided mode, with a setpoint received
        return self.armed and self.mode == self.guided and self.cmd.wall > -math.inf

    def _flying_horizontally(self) -> bool:
        # airborne (above 0.5 m) with a horizontal velocity setpoint
        return self.z > 0.5 and not math.isnan(self.cmd.chi)

    def velocity_enu(self) -> tuple[float, float, float]:
        """Ground velocity (x, y, z up) [m/s]: zero in hold."""
        if self._takeoff_to is not None:
            return 0.0, 0.0, TAKEOFF_CLIMB_RATE
        if not self._active():
            return 0.0, 0.0, 0.0
        vz = self.cmd.vz_up if self.z > 0.0 or self.cmd.vz_up > 0.0 else 0.0
        if self._ivz is not None:
            vz = float(self.state[self._ivz])
        if not self._flying_horizontally():
            return 0.0, 0.0, vz
        x, y, chi, v = type(self.vehicle).pose_kernel(self._vp, self.state)
        return v * math.cos(chi), v * math.sin(chi), vz

    # ------------------------------------------------------------------ outgoing messages
    def telemetry(self, wall: float) -> None:
        """Send what is due: HEARTBEAT (1 Hz), LOCAL_POSITION_NED, ATTITUDE."""
        if self.downlink and self.link.heartbeat_due(wall):
            self._send_heartbeat()
        if not self.downlink:
            return
        tb = int(self.t * 1000.0)
        for name, rate in self._rates.items():
            if wall < self._next_send[name]:
                continue
            self._next_send[name] = max(self._next_send[name] + 1.0 / rate, wall)
            vx, vy, vz = self.velocity_enu()
            if name == "LOCAL_POSITION_NED":
                n, e, d = ned_from_enu(float(self.state[0]), float(self.state[1]), self.z)
                vn, ve, vd = ned_from_enu(vx, vy, vz)
                self.link.mav.local_position_ned_send(tb, n, e, d, vn, ve, vd)
                self.counters.telemetry_sent += 1
            else:
                yaw = self.cmd.yaw_ned
                if math.isnan(yaw):
                    yaw = float(course_ne_from_enu(float(self.state[2])))
                self.link.mav.attitude_send(tb, 0.0, 0.0, yaw, 0.0, 0.0, 0.0)

    def _faults(self) -> None:
        if self._guided_since is None:
            return
        flown = self.t - self._guided_since
        if (self.stop_telemetry_after is not None and self.downlink
                and flown >= self.stop_telemetry_after):
            self._event("downlink-cut")
            self.downlink = False
        if self.takeover_after is not None and flown >= self.takeover_after:
            self.set_mode(modes.pilot_mode(self.autopilot), "pilot")

    # ------------------------------------------------------------------ main loop
    def run(self, duration: float | None = None) -> None:
        """Serve until ``duration`` wall seconds have passed (``None``: until interrupted)."""
        wall0 = time.monotonic()
        self._event("start", mode=self.mode.name, model=self.vehicle.name)
        try:
            while True:
                wall = time.monotonic()
                if duration is not None and wall - wall0 >= duration:
                    break
                msg = self.link.recv(timeout=0.002)
                while msg is not None:
                    self.handle(msg, time.monotonic())
                    msg = self.link.recv(timeout=0.0)
                wall = time.monotonic()
                self.advance(self.speedup * (wall - wall0), wall)
                self._faults()
                self.telemetry(wall)
        finally:
            c = self.counters
            self._event("end", mode=self.mode.name, setpoints=c.setpoints,
                        setpoints_ignored=c.setpoints_ignored, commands=c.commands,
                        telemetry_sent=c.telemetry_sent,
                        rejected_unsigned=self.link.unsigned_rejected)


def open_events(path: Path | None) -> IO[str] | None:
    """The event file (line-buffered), or ``None``."""
    return None if path is None else open(path, "w", buffering=1)  # noqa: SIM115
