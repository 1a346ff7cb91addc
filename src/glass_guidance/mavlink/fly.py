"""The ``glass fly`` bridge: GLASS (or any law of a scenario) from telemetry to MAVLink
setpoints, with failsafes.

One cycle at ``rate`` [Hz]: drain the link (HEARTBEAT, ``LOCAL_POSITION_NED``, ``ATTITUDE``,
``COMMAND_ACK``), check the failsafes, call :meth:`Guidance.update` in the NED frame on the
newest position and velocity, send ``SET_POSITION_TARGET_LOCAL_NED`` (``MAV_FRAME_LOCAL_NED``,
position ignored, velocity + acceleration feed-forward + yaw + yaw rate; see
:func:`~glass_guidance.mavlink.modes.setpoint_type_mask`) and log the cycle.

The scenario's curve is in the library frame (x East, y North, z up) about the autopilot's local
NED origin: a point (north, east) of the local frame is (x, y) = (east, north) in the scenario.
:class:`~glass_guidance.online.Guidance` with ``frame="ned"`` converts at its edge.

Failsafes (each ends the flight with a :class:`FlightEnd` naming why):

* telemetry (``LOCAL_POSITION_NED``) older than ``telemetry_timeout`` → stop streaming, command
  the hold mode, exit status 1;
* a ``COMMAND_ACK`` refusing a mode change → one line naming the command and the result, 1;
* range from the curve centre beyond ``fence`` → hold, 1;
* Ctrl-C (SIGINT) or SIGTERM → hold, 0;
* the vehicle leaves the guided mode (a pilot took over) → stop streaming at once, 0, no
  command sent;
* ``duration`` reached → hold, 0.

Arming and take-off stay with the operator unless ``arm_takeoff`` [m, up] is given: then, in
the guided mode, the bridge arms (``MAV_CMD_COMPONENT_ARM_DISARM``) and climbs — ArduPilot with
``MAV_CMD_NAV_TAKEOFF`` (param7 = the altitude above the local origin), PX4 with a
velocity-only offboard setpoint at ``climb_rate`` — to within 0.5 m of it before the guidance
starts (``duration`` counts from there).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from glass_guidance.mavlink import modes
from glass_guidance.mavlink.link import RESULT_NAMES, Link
from glass_guidance.online import Guidance

__all__ = ["FlightEnd", "FlyOptions", "Bridge", "LOG_COLUMNS"]

#: columns of the Parquet cycle log (one row per setpoint sent): wall clock [s], the vehicle's
#: time_boot [s], telemetry age, received NED state, setpoint (course, rate, velocity, NED
#: acceleration, yaw, yaw rate), e, range, status, latency (telemetry arrival -> setpoint
#: sent) and compute (cycle start -> setpoint sent) [s], the vehicle's mode
LOG_COLUMNS: tuple[str, ...] = (
    "wall_s", "t_s", "telemetry_age_s", "north_m", "east_m", "down_m", "vn_m_s", "ve_m_s",
    "vd_m_s", "yaw_rad", "course_sp_rad", "course_rate_sp_rad_s", "vn_sp_m_s", "ve_sp_m_s",
    "vd_sp_m_s", "an_sp_m_s2", "ae_sp_m_s2", "yaw_sp_rad", "yaw_rate_sp_rad_s", "error_m",
    "range_m", "status", "latency_s", "compute_s", "mode")


class FlightEnd(Exception):
    """The flight ended: ``status`` is the exit status, ``message`` one line."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass
class FlyOptions:
    """Settings of :class:`Bridge` (the ``glass fly`` options)."""

    autopilot: str = "px4"
    rate: float = 20.0
    duration: float | None = None
    telemetry_timeout: float = 0.5
    heartbeat_timeout: float = 10.0
    fence: float | None = None
    hold: str | None = None
    telemetry_rate: float = 50.0
    prestream: float = 0.5
    ack_timeout: float = 3.0
    target_system: int | None = None
    arm_takeoff: float | None = None
    climb_rate: float = 1.0
    takeoff_timeout: float = 60.0


@dataclass
class _Telemetry:
    pos: tuple[float, float, float] | None = None
    vel: tuple[float, float, float] = (0.0, 0.0, 0.0)
    t: float = math.nan
    wall: float = -math.inf
    yaw: float = math.nan
    custom_mode: int | None = None
    armed: bool = False
    heartbeat_wall: float = -math.inf


@dataclass
class _Stats:
    setpoints: int = 0
    first_setpoint_wall: float = math.nan
    last_setpoint_wall: float = math.nan
    latencies: list[float] = field(default_factory=list)


class Bridge:
    """Guidance → MAVLink for one vehicle (see the module docstring)."""

    def __init__(self, link: Link, guidance: Guidance, options: FlyOptions) -> None:
        if guidance.frame != "ned":
            raise ValueError("the bridge needs a Guidance in the 'ned' frame")
        if not options.rate > 0.0:
            raise ValueError(f"--rate must be > 0 Hz, got {options.rate!r}")
        self.link = link
        self.m = link.m
        self.g = guidance
        self.o = options
        self.guided = modes.guided_mode(options.autopilot)
        holds = modes.hold_modes(options.autopilot)
        self.hold = holds[options.hold.upper()] if options.hold else next(iter(holds.values()))
        self.tel = _Telemetry()
        self.stats = _Stats()
        self.rows: list[tuple[Any, ...]] = []
        self.target = (1, 1)
        self.streaming = False
        self._was_guided = False
        self._pending_ack: dict[int, float] = {}
        self._yaw_mask = modes.setpoint_type_mask(yaw=True, yaw_rate=True)
        self._free_yaw_mask = modes.setpoint_type_mask(yaw=False, yaw_rate=False)
        self._climbing = options.arm_takeoff is not None
        self._arm_sent = self._takeoff_sent = False
        self._climb_start = time.monotonic()
        self._climbed_at: float | None = None

    # ------------------------------------------------------------------ link helpers
    def _companion_heartbeat(self, wall: float) -> None:
        if self.link.heartbeat_due(wall):
            self.link.heartbeat(self.m.MAV_TYPE_ONBOARD_CONTROLLER, self.m.MAV_AUTOPILOT_INVALID)

    def _handle(self, msg: Any, wall: float) -> None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.get_srcSystem() == self.target[0] and msg.type not in (
                    self.m.MAV_TYPE_GCS, self.m.MAV_TYPE_ONBOARD_CONTROLLER):
                self.tel.custom_mode = int(msg.custom_mode)
                self.tel.armed = bool(msg.base_mode & self.m.MAV_MODE_FLAG_SAFETY_ARMED)
                self.tel.heartbeat_wall = wall
        elif kind == "LOCAL_POSITION_NED":
            self.tel.pos = (float(msg.x), float(msg.y), float(msg.z))
            self.tel.vel = (float(msg.vx), float(msg.vy), float(msg.vz))
            self.tel.t = msg.time_boot_ms / 1000.0
            self.tel.wall = wall
        elif kind == "ATTITUDE":
            self.tel.yaw = float(msg.yaw)
        elif kind == "COMMAND_ACK":
            if msg.command in self._pending_ack:
                del self._pending_ack[msg.command]
                if msg.result != self.m.MAV_RESULT_ACCEPTED and msg.command in (
                        self.m.MAV_CMD_DO_SET_MODE, self.m.MAV_CMD_COMPONENT_ARM_DISARM,
                        self.m.MAV_CMD_NAV_TAKEOFF):
                    what = self._asked if msg.command == self.m.MAV_CMD_DO_SET_MODE else \
                        {self.m.MAV_CMD_NAV_TAKEOFF: f"to {self.o.arm_takeoff:g} m"}.get(
                            msg.command, "arm")
                    raise FlightEnd(1, f"{self.link.command_name(msg.command)} "
                                       f"({what}) refused by the vehicle: "
                                       f"{RESULT_NAMES.get(msg.result, msg.result)}")

    def _drain(self, until: float) -> None:
        """Handle messages until wall time ``until`` (monotonic)."""
        while True:
            left = until - time.monotonic()
            msg = self.link.recv(timeout=max(0.0, left))
            if msg is None:
                return
            self._handle(msg, time.monotonic())

    def _set_mode(self, mode: modes.Mode) -> None:
        self._asked = mode.name
        self.link.command_long(self.target[0], self.target[1], self.m.MAV_CMD_DO_SET_MODE,
                               modes.CUSTOM_MODE_ENABLED, mode.param2, mode.param3)
        self._pending_ack[self.m.MAV_CMD_DO_SET_MODE] = time.monotonic()

    # ------------------------------------------------------------------ phases
    def connect(self) -> None:
        """Wait for the vehicle's HEARTBEAT (sending ours at 1 Hz) and ask for telemetry."""
        deadline = time.monotonic() + self.o.heartbeat_timeout
        while True:
            now = time.monotonic()
            if now > deadline:
                hint = (" (only unsigned or wrongly signed messages arrived: is the vehicle "
                        "signing with this key?)" if self.link.unsigned_rejected else "")
                raise FlightEnd(1, f"no HEARTBEAT from a vehicle within "
                                   f"{self.o.heartbeat_timeout:g} s{hint}")
            self._companion_heartbeat(now)
            msg = self.link.recv(timeout=0.05)
            if msg is not None and msg.get_type() == "HEARTBEAT" and msg.type not in (
                    self.m.MAV_TYPE_GCS, self.m.MAV_TYPE_ONBOARD_CONTROLLER):
                if self.o.target_system is None or msg.get_srcSystem() == self.o.target_system:
                    self.target = (msg.get_srcSystem(), msg.get_srcComponent())
                    self.tel.custom_mode = int(msg.custom_mode)
                    self.tel.armed = bool(msg.base_mode & self.m.MAV_MODE_FLAG_SAFETY_ARMED)
                    self.tel.heartbeat_wall = time.monotonic()
                    break
        for msg_id in (self.m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, self.m.MAVLINK_MSG_ID_ATTITUDE):
            self.link.set_message_interval(*self.target, msg_id, self.o.telemetry_rate)
        deadline = time.monotonic() + max(2.0, self.o.heartbeat_timeout)
        while self.tel.pos is None:
            if time.monotonic() > deadline:
                raise FlightEnd(1, "no LOCAL_POSITION_NED from the vehicle (is it "
                                   "position-controlled?)")
            self._drain(time.monotonic() + 0.05)

    def _cycle(self, wall: float) -> None:
        tel = self.tel
        t_start = time.monotonic()
        age = wall - tel.wall
        if age > self.o.telemetry_timeout:
            self.streaming = False
            self._set_mode(self.hold)
            unsigned = (" (unsigned or wrongly signed telemetry was refused)"
                        if self.link.unsigned_rejected else "")
            raise FlightEnd(1, f"telemetry lost: no LOCAL_POSITION_NED for {age:.2f} s "
                               f"(> {self.o.telemetry_timeout:g} s){unsigned}; commanded "
                               f"{self.hold.name}")
        p = tel.pos
        assert p is not None  # connect() waited for the first position
        if self._climbing:
            self._climb(wall, p)
            return
        sp = self.g.update(tel.t, p, tel.vel)
        if self.o.fence is not None and sp.range > self.o.fence:
            self.streaming = False
            self._set_mode(self.hold)
            raise FlightEnd(1, f"geofence: {sp.range:.1f} m from the curve centre "
                               f"(> --fence {self.o.fence:g} m); commanded {self.hold.name}")
        yaw_on = sp.yaw_controlled
        mask = self._yaw_mask if yaw_on else self._free_yaw_mask
        v, a = sp.velocity, sp.acceleration
        tb = int(max(0.0, tel.t) * 1000.0) & 0xFFFFFFFF
        self.link.mav.set_position_target_local_ned_send(
            tb, self.target[0], self.target[1], self.m.MAV_FRAME_LOCAL_NED, mask,
            0.0, 0.0, 0.0, v[0], v[1], v[2], a[0], a[1], a[2],
            sp.yaw if yaw_on else 0.0, sp.yaw_rate if yaw_on else 0.0)
        sent = time.monotonic()
        st = self.stats
        st.setpoints += 1
        if st.setpoints == 1:
            st.first_setpoint_wall = sent
        st.last_setpoint_wall = sent
        st.latencies.append(sent - tel.wall)
        vel = tel.vel
        mode = "" if tel.custom_mode is None else modes.mode_name(self.o.autopilot,
                                                                    tel.custom_mode)
        self.rows.append((time.time(), tel.t, age, *p, *vel, tel.yaw, sp.course, sp.course_rate,
                          *v, a[0], a[1], sp.yaw, sp.yaw_rate, sp.error, sp.range, sp.status,
                          sent - tel.wall, sent - t_start, mode))

    def engage_guidance(self) -> None:
        """Reset the guidance as the guided mode starts; yaw behaviour ``"hold"`` keeps the
        vehicle's measured heading (``ATTITUDE.yaw``) when one has arrived."""
        yaw = self.tel.yaw if self.g.yaw == "hold" and math.isfinite(self.tel.yaw) else None
        self.g.reset(yaw=yaw)

    def _climb(self, wall: float, p: tuple[float, float, float]) -> None:
        """Take-off phase of ``--arm-takeoff``: arm, climb (ArduPilot: ``NAV_TAKEOFF``; PX4:
        a vertical velocity setpoint), then hand over to the guidance."""
        alt = self.o.arm_takeoff
        assert alt is not None
        m = self.m
        guided = self.tel.custom_mode == self.guided.custom_mode
        if guided and not self.tel.armed and not self._arm_sent:
            self.link.command_long(*self.target, m.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
            self._pending_ack[m.MAV_CMD_COMPONENT_ARM_DISARM] = wall
            self._arm_sent = True
        if self.o.autopilot == "ardupilot":
            if self.tel.armed and guided and not self._takeoff_sent:
                self.link.command_long(*self.target, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0,
                                       alt)
                self._pending_ack[m.MAV_CMD_NAV_TAKEOFF] = wall
                self._takeoff_sent = True
        else:  # PX4 offboard: velocity only (3527 = position, acceleration, yaw ignored)
            mask = (modes.setpoint_type_mask(yaw=False, yaw_rate=False)
                    | m.POSITION_TARGET_TYPEMASK_AX_IGNORE | m.POSITION_TARGET_TYPEMASK_AY_IGNORE
                    | m.POSITION_TARGET_TYPEMASK_AZ_IGNORE)
            vd = -self.o.climb_rate if self.tel.armed else 0.0
            self.link.mav.set_position_target_local_ned_send(
                int(max(0.0, self.tel.t) * 1000.0) & 0xFFFFFFFF, *self.target,
                m.MAV_FRAME_LOCAL_NED, mask, 0.0, 0.0, 0.0, 0.0, 0.0, vd, 0.0, 0.0, 0.0, 0.0, 0.0)
        if self.tel.armed and -p[2] >= alt - 0.5:
            self._climbing = False
            self._climbed_at = wall
        elif wall - self._climb_start > self.o.takeoff_timeout:
            self._set_mode(self.hold)
            raise FlightEnd(1, f"take-off: {-p[2]:.1f} m reached, not {alt:g} m, within "
                               f"{self.o.takeoff_timeout:g} s; commanded {self.hold.name}")

    def fly(self) -> FlightEnd:
        """Stream setpoints, engage the guided mode and fly until a failsafe, the duration or
        an interrupt; returns the :class:`FlightEnd` (exit status 0 or 1 and its line).

        PX4 gets ``prestream`` seconds of setpoints before OFFBOARD is asked (it refuses
        OFFBOARD without a setpoint stream); ArduPilot is switched to GUIDED first.
        """
        period = 1.0 / self.o.rate
        start = time.monotonic()
        self._climb_start = start
        asked = False
        engaged_at: float | None = None
        nxt = start
        try:
            if self.o.autopilot == "ardupilot":
                self._set_mode(self.guided)
                asked = True
            while True:
                wall = time.monotonic()
                self._companion_heartbeat(wall)
                in_guided = self.tel.custom_mode == self.guided.custom_mode
                if in_guided and not self._was_guided:
                    self._was_guided = True
                    engaged_at = wall
                    self.engage_guidance()
                elif self._was_guided and not in_guided:
                    self.streaming = False
                    name = modes.mode_name(self.o.autopilot, self.tel.custom_mode or 0)
                    return FlightEnd(0, f"the vehicle left {self.guided.name} (now {name}): "
                                        "a pilot took over; stopped streaming")
                if not asked and wall - start >= self.o.prestream:
                    self._set_mode(self.guided)
                    asked = True
                for cmd, t_sent in list(self._pending_ack.items()):
                    if wall - t_sent > self.o.ack_timeout:
                        raise FlightEnd(1, f"{self.link.command_name(cmd)} ({self._asked}): "
                                           f"no COMMAND_ACK within {self.o.ack_timeout:g} s")
                if asked and not self._was_guided and wall - start > self.o.prestream + \
                        self.o.ack_timeout + 2.0:
                    raise FlightEnd(1, f"the vehicle did not enter {self.guided.name}")
                since = engaged_at if self.o.arm_takeoff is None else self._climbed_at
                if (self.o.duration is not None and since is not None
                        and wall - since >= self.o.duration):
                    self.streaming = False
                    self._set_mode(self.hold)
                    return FlightEnd(0, f"duration {self.o.duration:g} s flown; commanded "
                                        f"{self.hold.name}")
                self.streaming = True
                self._cycle(wall)
                nxt += period
                if nxt < time.monotonic():  # late: do not try to catch up
                    nxt = time.monotonic()
                self._drain(nxt)
        except KeyboardInterrupt:
            self.streaming = False
            self._set_mode(self.hold)
            return FlightEnd(0, f"interrupted; commanded {self.hold.name}")

    def finish(self, end: FlightEnd, linger: float = 0.3) -> None:
        """After the flight: keep the link alive ``linger`` seconds so a hold command's ack
        arrives (not for a pilot takeover)."""
        if end.status == 0 and "pilot" in end.message:
            return
        deadline = time.monotonic() + linger
        while time.monotonic() < deadline:
            try:
                msg = self.link.recv(timeout=0.02)
            except KeyboardInterrupt:
                return
            if msg is not None and msg.get_type() == "COMMAND_ACK" and \
                    msg.command == self.m.MAV_CMD_DO_SET_MODE:
                return

    def summary(self) -> dict[str, float]:
        """Measured numbers: setpoints sent, achieved rate [Hz], latency telemetry → setpoint
        (median and 95th percentile) [s]."""
        import numpy as np

        st = self.stats
        span = st.last_setpoint_wall - st.first_setpoint_wall
        lat = np.asarray(st.latencies) if st.latencies else np.array([math.nan])
        return {"setpoints": st.setpoints,
                "rate_hz": (st.setpoints - 1) / span if span > 0 else math.nan,
                "latency_median_s": float(np.median(lat)),
                "latency_p95_s": float(np.percentile(lat, 95))}

    def write_log(self, path: Path) -> Path:
        """The cycle log as Parquet (columns :data:`LOG_COLUMNS`)."""
        import pandas as pd

        from glass_guidance.io.writers import write_parquet

        return write_parquet(pd.DataFrame(self.rows, columns=list(LOG_COLUMNS)), path)
