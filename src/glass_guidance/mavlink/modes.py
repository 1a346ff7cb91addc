"""Flight modes of PX4 and ArduPilot Copter as MAVLink carries them, and the setpoint mask.

PX4 packs its mode into ``HEARTBEAT.custom_mode`` as a little-endian union (2 reserved bytes,
then the main mode, then the sub mode): ``custom_mode = main << 16 | sub << 24``. Main modes:
AUTO = 4, OFFBOARD = 6; AUTO's sub mode LOITER = 3 (PX4's ``px4_custom_mode.h``). It is set
with ``MAV_CMD_DO_SET_MODE`` (param1 = ``MAV_MODE_FLAG_CUSTOM_MODE_ENABLED``, param2 = main,
param3 = sub).

ArduPilot Copter puts its mode number straight into ``custom_mode`` (GUIDED = 4, LOITER = 5,
BRAKE = 17, ArduCopter's ``Mode::Number``), set with ``MAV_CMD_DO_SET_MODE`` param2 = number.

No pymavlink import here: the numbers are plain constants (the mask is built from pymavlink's
``POSITION_TARGET_TYPEMASK_*`` in :func:`setpoint_type_mask`).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Mode", "AUTOPILOTS", "guided_mode", "hold_modes", "pilot_mode", "mode_by_name",
           "mode_from_command", "mode_name", "setpoint_type_mask", "PX4_MAIN_POSCTL",
           "PX4_MAIN_AUTO", "PX4_MAIN_OFFBOARD", "PX4_SUB_AUTO_LOITER", "COPTER_GUIDED",
           "COPTER_LOITER", "COPTER_BRAKE", "CUSTOM_MODE_ENABLED"]

PX4_MAIN_POSCTL = 3
PX4_MAIN_AUTO = 4
PX4_MAIN_OFFBOARD = 6
PX4_SUB_AUTO_LOITER = 3
COPTER_GUIDED = 4
COPTER_LOITER = 5
COPTER_BRAKE = 17
#: ``MAV_MODE_FLAG_CUSTOM_MODE_ENABLED`` (common.xml)
CUSTOM_MODE_ENABLED = 1

AUTOPILOTS: tuple[str, ...] = ("px4", "ardupilot")


@dataclass(frozen=True)
class Mode:
    """One autopilot mode: its ``HEARTBEAT.custom_mode`` and the ``DO_SET_MODE`` parameters."""

    name: str
    custom_mode: int
    param2: float
    param3: float = 0.0


def _px4(name: str, main: int, sub: int = 0) -> Mode:
    return Mode(name, (main << 16) | (sub << 24), float(main), float(sub))


_MODES: dict[str, dict[str, Mode]] = {
    "px4": {"OFFBOARD": _px4("OFFBOARD", PX4_MAIN_OFFBOARD),
            "AUTO_LOITER": _px4("AUTO_LOITER", PX4_MAIN_AUTO, PX4_SUB_AUTO_LOITER),
            "POSCTL": _px4("POSCTL", PX4_MAIN_POSCTL)},
    "ardupilot": {"GUIDED": Mode("GUIDED", COPTER_GUIDED, float(COPTER_GUIDED)),
                  "LOITER": Mode("LOITER", COPTER_LOITER, float(COPTER_LOITER)),
                  "BRAKE": Mode("BRAKE", COPTER_BRAKE, float(COPTER_BRAKE))},
}


def guided_mode(autopilot: str) -> Mode:
    """The mode that follows external setpoints: PX4 OFFBOARD, ArduPilot GUIDED."""
    return _MODES[autopilot]["OFFBOARD" if autopilot == "px4" else "GUIDED"]


def hold_modes(autopilot: str) -> dict[str, Mode]:
    """The hold modes by name: PX4 ``AUTO_LOITER``; ArduPilot ``LOITER`` and ``BRAKE``."""
    return {k: v for k, v in _MODES[autopilot].items()
            if k not in ("OFFBOARD", "GUIDED", "POSCTL")}


def pilot_mode(autopilot: str) -> Mode:
    """A mode a pilot switches to when taking over (PX4 POSCTL = main 3; ArduPilot LOITER);
    the test vehicle uses it to emulate a takeover."""
    return _MODES[autopilot]["POSCTL" if autopilot == "px4" else "LOITER"]


def mode_by_name(autopilot: str, name: str) -> Mode:
    """A mode of ``autopilot`` by name (``ValueError`` naming the choices)."""
    try:
        return _MODES[autopilot][name.upper()]
    except KeyError:
        raise ValueError(f"{autopilot} mode {name!r}: one of "
                         f"{', '.join(_MODES[autopilot])}") from None


def mode_from_command(autopilot: str, param2: float, param3: float) -> Mode | None:
    """The mode a ``DO_SET_MODE`` asks for (``None`` when not one of ours)."""
    for m in _MODES[autopilot].values():
        if int(m.param2) == int(param2) and (autopilot != "px4" or int(m.param3) == int(param3)):
            return m
    return None


def mode_name(autopilot: str, custom_mode: int) -> str:
    """The name of a ``HEARTBEAT.custom_mode`` (``"custom 0x..."`` when not one of ours)."""
    for m in _MODES[autopilot].values():
        if m.custom_mode == custom_mode:
            return m.name
    return f"custom {custom_mode:#x}"


def setpoint_type_mask(*, yaw: bool, yaw_rate: bool) -> int:
    """``SET_POSITION_TARGET_LOCAL_NED.type_mask`` for velocity + acceleration (+ yaw, + yaw
    rate), position ignored: the ``POSITION_TARGET_TYPEMASK`` bits of MAVLink's common.xml
    (a set bit ignores its field; FORCE_SET is not set, so the accelerations are accelerations).
    """
    from pymavlink import mavutil

    m = mavutil.mavlink
    mask = (m.POSITION_TARGET_TYPEMASK_X_IGNORE | m.POSITION_TARGET_TYPEMASK_Y_IGNORE
            | m.POSITION_TARGET_TYPEMASK_Z_IGNORE)
    if not yaw:
        mask |= m.POSITION_TARGET_TYPEMASK_YAW_IGNORE
    if not yaw_rate:
        mask |= m.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
    return int(mask)
