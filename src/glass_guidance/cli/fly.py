"""``glass fly``: a scenario's guidance law flown over MAVLink (PX4 OFFBOARD, ArduPilot GUIDED)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from glass_guidance.cli.errors import check_out_file, user_errors

__all__ = ["fly"]


@click.command("fly")
@click.argument("scenario", type=click.Path(path_type=Path, dir_okay=False))
@click.option("--connect", "connect", required=True,
              help="pymavlink URL of the vehicle: udpin:0.0.0.0:14540, udpout:HOST:PORT, "
              "tcp:HOST:PORT, /dev/ttyACM0 ...")
@click.option("--autopilot", type=click.Choice(["px4", "ardupilot"]), required=True,
              help="px4: stream, then OFFBOARD; ardupilot: GUIDED (Copter), then stream.")
@click.option("--rate", type=float, default=20.0, show_default=True,
              help="Setpoint rate [Hz].")
@click.option("--duration", type=float, default=None,
              help="Fly this many seconds in the guided mode, then hold (default: until Ctrl-C).")
@click.option("--log", "log", type=click.Path(path_type=Path, dir_okay=False), default=None,
              help="Parquet log of every cycle (time, received state, setpoint, e, status).")
@click.option("--tlog", type=click.Path(path_type=Path, dir_okay=False), default=None,
              help="Record the received MAVLink stream as a .tlog (glass evaluate reads it).")
@click.option("--telemetry-timeout", type=float, default=0.5, show_default=True,
              help="Failsafe: hold and exit 1 when LOCAL_POSITION_NED is older than this [s].")
@click.option("--fence", type=float, default=None,
              help="Failsafe: hold and exit 1 beyond this distance from the curve centre [m].")
@click.option("--hold", type=click.Choice(["AUTO_LOITER", "LOITER", "BRAKE"],
                                          case_sensitive=False), default=None,
              help="Hold mode (px4: AUTO_LOITER; ardupilot: LOITER (default) or BRAKE).")
@click.option("--altitude", type=float, default=None,
              help="Target altitude [m, up] (default: the scenario vehicle's target_altitude, "
              "else no vertical command).")
@click.option("--yaw", type=click.Choice(["face-centre", "face-curve", "hold", "tangent",
                                          "uncontrolled"]), default="face-curve",
              show_default=True, help="Yaw behaviour of the setpoints.")
@click.option("--heartbeat-timeout", type=float, default=10.0, show_default=True,
              help="Give up when no vehicle HEARTBEAT arrives within this many seconds.")
@click.option("--signing-key", type=click.Path(path_type=Path, dir_okay=False), default=None,
              help="MAVLink 2 signing key file (32 bytes, 64 hex digits or a passphrase): sign "
              "what is sent, refuse telemetry not signed with it.")
@click.option("--arm-takeoff", "arm_takeoff", type=float, default=None, metavar="ALT",
              help="Arm and climb to ALT [m, up] in the guided mode before the guidance starts "
              "(default: arming and take-off stay with the operator).")
def fly(scenario: Path, connect: str, autopilot: str, rate: float, duration: float | None,
        log: Path | None, tlog: Path | None, telemetry_timeout: float, fence: float | None,
        hold: str | None, altitude: float | None, yaw: str, heartbeat_timeout: float,
        signing_key: Path | None, arm_takeoff: float | None) -> None:
    """Fly SCENARIO's guidance law on a PX4 or ArduPilot vehicle over MAVLink.

    Streams SET_POSITION_TARGET_LOCAL_NED (MAV_FRAME_LOCAL_NED, position ignored: velocity,
    acceleration feed-forward, yaw and yaw rate) at --rate from LOCAL_POSITION_NED telemetry.
    FRAME: the scenario's curve is in the library frame about the autopilot's local NED
    origin, x = east, y = north (a centre at north 10 m, east 30 m is center = [30, 10]).
    Arming and take-off stay with the operator unless --arm-takeoff ALT. Exit 0: duration
    flown, Ctrl-C (the vehicle is left in hold) or a pilot took over (streaming stopped); 1: a
    failsafe (telemetry lost, geofence: hold commanded), a refused mode change or no vehicle;
    2: a user mistake.
    """
    from glass_guidance.mavlink.fly import Bridge, FlightEnd, FlyOptions
    from glass_guidance.mavlink.link import load_signing_key, open_link, require_pymavlink
    from glass_guidance.online import Guidance

    with user_errors():
        require_pymavlink()
        for path, opt in ((log, "--log"), (tlog, "--tlog")):
            if path is not None:
                check_out_file(path, opt)
        if hold is not None:
            ok = ("AUTO_LOITER",) if autopilot == "px4" else ("LOITER", "BRAKE")
            if hold.upper() not in ok:
                raise ValueError(f"--hold {hold}: {autopilot} holds in {' or '.join(ok)}")
        for name, value in (("--rate", rate), ("--telemetry-timeout", telemetry_timeout),
                            ("--heartbeat-timeout", heartbeat_timeout)):
            if not value > 0.0:
                raise ValueError(f"{name} must be > 0, got {value:g}")
        if arm_takeoff is not None and not arm_takeoff > 0.0:
            raise ValueError(f"--arm-takeoff must be > 0 m, got {arm_takeoff:g}")
        options: dict[str, Any] = {"yaw": yaw}
        if altitude is not None:
            options["altitude"] = altitude
        guidance = Guidance.from_scenario(scenario, frame="ned", **options)
        if arm_takeoff is not None and guidance.altitude is None:  # hold the take-off height
            guidance = Guidance.from_scenario(scenario, frame="ned", altitude=arm_takeoff,
                                              **options)
        key = None if signing_key is None else load_signing_key(signing_key)
        link = open_link(connect, source_system=245, source_component=191, signing_key=key)
        if tlog is not None:
            link.record_tlog(tlog)
        bridge = Bridge(link, guidance, FlyOptions(
            autopilot=autopilot, rate=rate, duration=duration,
            telemetry_timeout=telemetry_timeout, heartbeat_timeout=heartbeat_timeout,
            fence=fence, hold=hold, arm_takeoff=arm_takeoff))
    try:
        try:
            bridge.connect()
            end = bridge.fly()
        except FlightEnd as exc:
            end = exc
        bridge.finish(end)
    finally:
        link.close()
        if log is not None:
            bridge.write_log(log)
    s = bridge.summary()
    stats = "no setpoints sent"
    if s["setpoints"]:
        stats = (f"{s['setpoints']} setpoints at {s['rate_hz']:.1f} Hz, latency "
                 f"telemetry->setpoint median {1e3 * s['latency_median_s']:.1f} ms "
                 f"(p95 {1e3 * s['latency_p95_s']:.1f} ms)")
    if end.status == 0:
        click.echo(f"glass fly: {end.message}; {stats}")
        return
    click.echo(f"glass: error: {end.message}; {stats}", err=True)
    raise SystemExit(end.status)
