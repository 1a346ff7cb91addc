"""Flight logs as trajectories for :func:`~glass_guidance.analysis.evaluate_trajectory`.

* ``.tlog`` (a MAVLink telemetry log: 8-byte big-endian µs timestamps before each message, as
  MAVProxy, QGroundControl and ``glass fly --tlog`` write it), read with pymavlink:
  ``LOCAL_POSITION_NED`` (``time_boot_ms``, x/y/z = north/east/down, vx/vy/vz). When the log
  holds the vehicle's HEARTBEATs and the vehicle was in its guided mode at some point (PX4
  OFFBOARD, ArduPilot Copter GUIDED), only the samples received while it was in that mode
  count (the first guided stretch): the flight the guidance flew, not the hold before it.
* ``.ulg`` (a PX4 ULog), read with pyulog: the ``vehicle_local_position`` topic (``timestamp``
  [µs], x/y/z north/east/down [m], vx/vy/vz [m/s]).

Both return times in seconds from the first sample kept (strictly increasing: repeated or
backwards samples are dropped) and positions and velocities converted from NED to the
library frame with :mod:`glass_guidance.core.frames` (x = east, y = north, z = −down).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from glass_guidance.core.frames import enu_from_ned
from glass_guidance.core.interrupts import raise_if_interrupt
from glass_guidance.mavlink import modes

__all__ = ["read_tlog", "read_ulog", "read_flight_log", "FLIGHT_LOG_SUFFIXES"]

#: file suffixes :func:`read_flight_log` reads
FLIGHT_LOG_SUFFIXES: tuple[str, ...] = (".tlog", ".ulg")

Trajectory = tuple[np.ndarray, np.ndarray, np.ndarray]


def _finish(path: Path, t: list[float], ned: list[tuple[float, ...]], what: str) -> Trajectory:
    if len(t) < 2:
        raise ValueError(f"{path}: fewer than 2 {what} samples")
    ta = np.asarray(t, dtype=float)
    a = np.asarray(ned, dtype=float)
    keep = np.ones(ta.size, dtype=bool)
    last = -math.inf
    for i, ti in enumerate(ta):  # strictly increasing: drop repeats and resets
        if ti > last:
            last = ti
        else:
            keep[i] = False
    ta, a = ta[keep], a[keep]
    if ta.size < 2:
        raise ValueError(f"{path}: fewer than 2 {what} samples with increasing times")
    pos = np.column_stack(enu_from_ned(a[:, 0], a[:, 1], a[:, 2]))
    vel = np.column_stack(enu_from_ned(a[:, 3], a[:, 4], a[:, 5]))
    return ta - ta[0], pos, vel


def _guided_custom_modes() -> dict[int, int]:
    from pymavlink import mavutil

    m = mavutil.mavlink
    return {m.MAV_AUTOPILOT_PX4: modes.guided_mode("px4").custom_mode,
            m.MAV_AUTOPILOT_ARDUPILOTMEGA: modes.guided_mode("ardupilot").custom_mode}


def read_tlog(path: str | Path) -> Trajectory:
    """Times [s], positions (N, 3) and velocities (N, 3) ENU of a ``.tlog``'s
    ``LOCAL_POSITION_NED`` (the guided stretch, see the module docstring)."""
    from glass_guidance.mavlink.link import require_pymavlink

    mavutil = require_pymavlink()
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"{p}: file not found")
    guided_modes = _guided_custom_modes()
    try:
        log = mavutil.mavlink_connection(str(p), dialect="common")
    except OSError as exc:
        raise ValueError(f"{p}: cannot read ({exc.strerror or exc})") from None
    all_t: list[float] = []
    all_s: list[tuple[float, ...]] = []
    g_t: list[float] = []
    g_s: list[tuple[float, ...]] = []
    state = "before"  # before, in, after the first guided stretch
    try:
        while True:
            msg = log.recv_match(type=["LOCAL_POSITION_NED", "HEARTBEAT"])
            if msg is None:
                break
            if msg.get_type() == "HEARTBEAT":
                guided = guided_modes.get(msg.autopilot)
                if guided is None:
                    continue  # a GCS / companion heartbeat
                if msg.custom_mode == guided and state == "before":
                    state = "in"
                elif msg.custom_mode != guided and state == "in":
                    state = "after"
                continue
            sample = (msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz)
            all_t.append(msg.time_boot_ms / 1000.0)
            all_s.append(sample)
            if state == "in":
                g_t.append(msg.time_boot_ms / 1000.0)
                g_s.append(sample)
    finally:
        log.close()
    if state != "before" and len(g_t) >= 2:
        return _finish(p, g_t, g_s, "LOCAL_POSITION_NED")
    return _finish(p, all_t, all_s, "LOCAL_POSITION_NED")


def read_ulog(path: str | Path) -> Trajectory:
    """Times [s], positions (N, 3) and velocities (N, 3) ENU of a PX4 ULog's
    ``vehicle_local_position`` topic (the first instance)."""
    try:
        from pyulog import ULog
    except ImportError:
        from glass_guidance.mavlink.link import MISSING_EXTRA

        raise ValueError(MISSING_EXTRA.replace("pymavlink", "pyulog")) from None
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"{p}: file not found")
    try:
        ulog = ULog(str(p), ["vehicle_local_position"])
    except Exception as exc:  # noqa: BLE001 - pyulog raises many kinds for a bad file
        raise_if_interrupt(exc)
        raise ValueError(f"{p}: not a readable ULog ({type(exc).__name__}: {exc})") from None
    topics = [d for d in ulog.data_list if d.name == "vehicle_local_position"]
    if not topics:
        raise ValueError(f"{p}: no vehicle_local_position topic in the ULog")
    d = min(topics, key=lambda x: x.multi_id).data
    need = ("timestamp", "x", "y", "z", "vx", "vy", "vz")
    missing = [k for k in need if k not in d]
    if missing:
        raise ValueError(f"{p}: vehicle_local_position lacks field {missing[0]!r}")
    t = (np.asarray(d["timestamp"], dtype=float) / 1e6).tolist()
    rows = list(zip(*(np.asarray(d[k], dtype=float) for k in need[1:]), strict=True))
    return _finish(p, t, rows, "vehicle_local_position")


def read_flight_log(path: str | Path) -> Trajectory:
    """:func:`read_tlog` or :func:`read_ulog` by the file's suffix."""
    suffix = Path(path).suffix.lower()
    if suffix == ".tlog":
        return read_tlog(path)
    if suffix == ".ulg":
        return read_ulog(path)
    raise ValueError(f"{path}: not a flight log (expected {', '.join(FLIGHT_LOG_SUFFIXES)})")
